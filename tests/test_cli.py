"""The command line: ``check`` gives the ingest stage's verdict on the whole rejection corpus, and
the other commands do what their help says (nothing written unless asked).
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest
import yaml

import test_bad_input_csv as corpus
from csvlog_helpers import discharge_columns, write_csv, write_yaml
from fwav_ident import cli
from fwav_ident.pipeline.check import problem_line
from fwav_ident.pipeline.discover import discover, run_id_for
from fwav_ident.pipeline.ingest import ingest_log
from test_io_flight_bad import small_tlog

FLIGHT_META = {"kind": "flight", "vehicle": {"mass_kg": 0.375, "wing": "C"}}


def _config(tmp_path, kind, defaults):
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump({"defaults": {kind: defaults}}), encoding="utf-8")
    return path


def _ingest_stage(tmp_path, log, kind, defaults):
    """What the ingest rule records for the log (into a folder of its own)."""
    out = tmp_path / "stage"
    run_id = run_id_for(kind, log)
    return ingest_log(str(log), kind, run_id, defaults, str(out / f"{run_id}.parquet"),
                      str(out / f"{run_id}.json"))


def _check(capsys, *argv):
    rc = cli.main(["check", *map(str, argv)])
    return rc, capsys.readouterr().out.splitlines()


def _expected_lines(log, rec):
    shown = [p for p in rec["problems"] if p["severity"] != "info" or p["code"] == "excluded"]
    return [f"{log}: {rec['status']}", *(f"  {problem_line(p)}" for p in shown)]


@pytest.mark.parametrize("name", list(corpus.CASES))
def test_check_matches_ingest_on_the_csv_corpus(tmp_path, rng, capsys, name):
    case = corpus.CASES[name](tmp_path, rng)
    rec = _ingest_stage(tmp_path, case.log, case.kind, case.defaults)
    assert rec["status"] == case.status
    if case.status == "rejected":
        assert [p["code"] for p in rec["problems"] if p["severity"] == "error"][0] == case.code
    rc, lines = _check(capsys, case.log, "--config", _config(tmp_path, case.kind, case.defaults))
    assert lines[:-1] == _expected_lines(case.log, rec)
    assert rc == (1 if case.status == "rejected" else 0)
    assert lines[-1] == f"1 log(s): {int(case.status == 'accepted')} accepted, " \
                        f"{int(case.status == 'rejected')} rejected, 0 excluded"


def _flight_case(folder, name):
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    if name == "clean.tlog":
        small_tlog(path)
    elif name == "cut.tlog":
        small_tlog(path)
        path.write_bytes(path.read_bytes()[:-25])
    elif name.startswith("empty"):
        path.write_bytes(b"")
    else:
        path.write_bytes(np.random.default_rng(7).integers(0, 256, 20000, dtype=np.uint8).tobytes())
    write_yaml(path.with_suffix(".yaml"), FLIGHT_META)
    return path


FLIGHT_CASES = {"clean.tlog": ("accepted", None), "cut.tlog": ("accepted", "truncated"),
                "empty.bin": ("rejected", "empty_file"), "empty.mcap": ("rejected", "empty_file"),
                "garbage.tlog": ("rejected", "unreadable"),
                "garbage.bin": ("rejected", "unreadable"),
                "garbage.mcap": ("rejected", "unreadable")}


@pytest.mark.parametrize("name", list(FLIGHT_CASES))
def test_check_matches_ingest_on_flight_logs(tmp_path, capsys, name):
    status, code = FLIGHT_CASES[name]
    log = _flight_case(tmp_path / "raw" / "flight", name)
    rec = _ingest_stage(tmp_path, log, "flight", {})
    assert rec["status"] == status
    if code is not None:
        assert code in [p["code"] for p in rec["problems"]]
    rc, lines = _check(capsys, log, "--config", _config(tmp_path, "flight", {}))
    assert lines[:-1] == _expected_lines(log, rec)
    assert rc == (1 if status == "rejected" else 0)


def test_check_gives_the_discovery_verdict_on_a_run_id_collision(tmp_path, rng, capsys):
    folder = tmp_path / "raw" / "discharge"
    for name in ("pack a", "pack_a"):
        write_csv(folder / f"{name}.csv", discharge_columns(rng, 200))
        write_yaml(folder / f"{name}.yaml", corpus.DISCHARGE_META)
    reasons = {e.path: e.reason for e in discover(tmp_path / "raw") if e.status == "rejected"}
    assert len(reasons) == 2
    rc, lines = _check(capsys, folder, "--config", _config(tmp_path, "discharge", {}))
    assert rc == 1
    assert lines[-1] == "2 log(s): 0 accepted, 2 rejected, 0 excluded"
    for path, reason in reasons.items():
        i = lines.index(f"{tmp_path / path}: rejected")
        assert lines[i + 1] == f"  error: {reason}"


def test_check_folder_mixes_verdicts_and_exit_status(tmp_path, rng, capsys):
    folder = tmp_path / "raw" / "discharge"
    write_csv(folder / "good.csv", discharge_columns(rng, 200))
    write_yaml(folder / "good.yaml", corpus.DISCHARGE_META)
    write_csv(folder / "left_out.csv", discharge_columns(rng, 200))
    write_yaml(folder / "left_out.yaml", {**corpus.DISCHARGE_META,
                                          "exclude": {"reason": "cell swelled"}})
    rc, lines = _check(capsys, folder, "--config", _config(tmp_path, "discharge", {}))
    assert rc == 0
    assert lines.count("  info: excluded: cell swelled") == 1
    assert lines[-1] == "2 log(s): 1 accepted, 0 rejected, 1 excluded"


def test_ingest_without_out_writes_nothing(tmp_path, rng, capsys, monkeypatch):
    folder = tmp_path / "raw_data" / "discharge"
    write_csv(folder / "pack1.csv", discharge_columns(rng, 200))
    write_yaml(folder / "pack1.yaml", {**corpus.DISCHARGE_META, "exclude": {"reason": "bad cell"}})
    monkeypatch.chdir(tmp_path)
    before = sorted(p for p in tmp_path.rglob("*"))
    assert cli.main(["ingest", "raw_data/discharge/pack1.csv"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert json.loads(out[0])["status"] == "excluded"
    assert out[1:] == ["  info: excluded: bad cell"]
    assert sorted(p for p in tmp_path.rglob("*")) == before
    assert cli.main(["ingest", "raw_data/discharge/pack1.csv", "--out", "mine"]) == 0
    assert (tmp_path / "mine" / "qc" / "discharge" / "pack1.json").is_file()
    assert not (tmp_path / "results").exists()


def test_sidecar_template_maps_the_header_and_loads_once_filled_in(tmp_path, rng, capsys):
    folder = tmp_path / "raw" / "discharge"
    cols = discharge_columns(rng, 300)
    raw = {"Time (ms)": cols["time_s"] * 1e3, "Voltage [V]": cols["voltage_V"],
           "Ibatt [mA]": cols["current_A"] * 1e3, "Note": ["x"] * 300}
    log = write_csv(folder / "cycler.csv", raw, delimiter=";")
    assert cli.main(["sidecar", "discharge", str(log)]) == 0
    text = capsys.readouterr().out
    meta = yaml.safe_load(text)
    assert meta["columns"] == {"time": {"name": "Time (ms)", "unit": "ms"},
                               "voltage": {"name": "Voltage [V]", "unit": "V"},
                               "current": {"name": "Ibatt [mA]", "unit": "mA"}}
    assert meta["csv"] == {"delimiter": ";"}
    side = folder / "cycler.yaml"
    side.write_text(text, encoding="utf-8")           # unedited: the REQUIRED fields are empty
    rc, lines = _check(capsys, log, "--config", _config(tmp_path, "discharge", {}))
    assert rc == 1 and "wrong_type" in "\n".join(lines)
    meta["battery"].update(type="t-2s", cells_series=2, capacity_mAh=450)
    side.write_text(yaml.safe_dump(meta), encoding="utf-8")
    rc, lines = _check(capsys, log, "--config", _config(tmp_path, "discharge", {}))
    assert (rc, lines[0]) == (0, f"{log}: accepted")


def test_sidecar_template_leaves_an_ambiguous_header_unmapped(tmp_path, capsys):
    log = write_csv(tmp_path / "x.csv", {"Time (s)": [0, 1], "V1 [V]": [1, 2], "Voltage": [1, 2],
                                         "Volts": [1, 2], "I [A]": [0, 1]})
    cli.main(["sidecar", "discharge", str(log)])
    meta = yaml.safe_load(capsys.readouterr().out)
    assert meta["columns"] == {"time": {"name": "Time (s)", "unit": "s"},
                               "current": {"name": "I [A]", "unit": "A"}}


def _actions(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield sub, None
                yield from _actions(sub)
        else:
            yield parser, action


def test_every_argument_has_help_and_no_markup():
    for parser, action in _actions(cli.build_parser()):
        texts = [parser.description or ""] if action is None else [action.help or ""]
        if action is not None and not isinstance(action, argparse._HelpAction):
            assert action.help, (parser.prog, action.dest)
        for text in texts:
            assert "``" not in text and ":func:" not in text, (parser.prog, text)


def test_version_and_discover_header(capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.startswith("fwav-ident ")
    (tmp_path / "raw_data" / "discharge").mkdir(parents=True)
    (tmp_path / "raw_data" / "discharge" / "notes.txt").write_text("x")
    assert cli.main(["discover", str(tmp_path / "raw_data")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "status\tkind\trun_id\tpath\treason"
    assert lines[1].startswith("ignored\tdischarge\tnotes.txt\t")


def test_status_brief_reads_the_inventory(tmp_path, capsys):
    inv = tmp_path / "results" / "qc" / "inventory.tsv"
    inv.parent.mkdir(parents=True)
    inv.write_text("run_id\tkind\tpath\tsha256\tstatus\treason\n"
                   "a\tdischarge\traw_data/discharge/a.csv\tx\taccepted\t\n"
                   "b\tdischarge\traw_data/discharge/b.csv\tx\taccepted\tvoltage_V: 3 non-finite\n"
                   "c\tdischarge\traw_data/discharge/c.csv\tx\trejected\tc.csv line 4: text\n"
                   "d\tdischarge\traw_data/discharge/README\t\tignored\tnot a log\n")
    assert cli.main(["status", "--brief", "--root", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == ["fwav-ident: 1 result files under results/ (qc 1)",
                     "fwav-ident: no report yet (it is the workflow's last job)",
                     "fwav-ident: 3 logs: 2 accepted (1 with warnings), 1 rejected, 0 excluded; "
                     "1 other files ignored (results/qc/inventory.tsv)",
                     "fwav-ident: rejected discharge/c: c.csv line 4: text"]
