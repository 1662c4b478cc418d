"""The hostile-lab corpus (tests/malformed_corpus.py, >= 150 malformed inputs) end to end through
Snakemake in a temporary project: the workflow completes, every good log is fitted, every bad one
is rejected (or ignored, excluded, skipped) with its reason, no reason quotes file content, and
raw_data/ is never written.

One snakemake run serves every per-case test (built once per session, shared by the xdist
workers). Its targets are the inventory, the QC summary and the per-run fit of every accepted CSV
log: a bad input costs only its ingest job. A case the current code still gets wrong would be a
strict xfail naming the remaining defect (``Case.today``). The inputs that once
stopped the whole workflow at DAG build (``DAG_KILLERS``) are corpus cases like the others.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

import malformed_corpus as mc
from conftest import REPO

pytestmark = [pytest.mark.slow, pytest.mark.e2e]

SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
_LEAKS = ("root:x", "s3cr3t", "api_key", "/bin/bash")
_BUILT: dict[str, object] = {}


def _project(base: Path) -> Path:
    proj = base / "proj"
    proj.mkdir(parents=True)
    shutil.copy(REPO / "Snakefile", proj / "Snakefile")
    for folder in ("workflow", "config", "profiles"):
        shutil.copytree(REPO / folder, proj / folder)
    return proj


def _cases_for_collection() -> list[mc.Case]:
    """The case list without writing files (same generator, into a throw-away folder)."""
    import tempfile

    if "cases" not in _BUILT:
        with tempfile.TemporaryDirectory() as tmp:
            _BUILT["cases"] = mc.build(Path(tmp) / "raw_data", Path(tmp) / "outside")
    return _BUILT["cases"]  # type: ignore[return-value]


CASES = _cases_for_collection()


def _digests(folder: Path) -> dict[str, str]:
    import hashlib

    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file() and not p.is_symlink() and not p.is_fifo():
            out[p.relative_to(folder).as_posix()] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def _build_and_run(base: Path) -> dict:
    proj = _project(base)
    cases = mc.build(proj / "raw_data", base / "outside")
    before = _digests(proj / "raw_data")
    from fwav_ident.pipeline.discover import discover

    entries = discover(proj / "raw_data", root=proj)
    by_path = {e.path: e for e in entries}
    fits = []
    model_of = {"discharge": "battery", "dynamometer": "servo", "geartrain_sweep": "geartrain"}
    for c in cases:
        e = by_path.get(f"raw_data/{c.path}")
        if c.expect == "accepted" and e is not None and e.kind in model_of:
            fits.append(f"results/params/{model_of[e.kind]}/runs/{e.run_id}.json")
    import reduced_project as rp

    res = subprocess.run(
        [
            SNAKEMAKE,
            "--cores",
            "2",
            "--keep-going",
            "--rerun-incomplete",
            "results/qc/inventory.tsv",
            "results/qc/summary.json",
            *fits,
        ],
        cwd=proj,
        capture_output=True,
        text=True,
        timeout=3600,
        env=rp.env(),
    )
    return {
        "returncode": res.returncode,
        "output": (res.stdout + res.stderr)[-4000:],
        "before": before,
        "entries": {e.path: [e.kind, e.run_id] for e in entries},
    }


@pytest.fixture(scope="module")
def corpus_run(tmp_path_factory):
    import reduced_project as rp

    base, out = rp.run_once(tmp_path_factory, "corpus", _build_and_run)
    proj = base / "proj"
    inv = None
    if (proj / "results/qc/inventory.tsv").exists():
        inv = pd.read_csv(
            proj / "results/qc/inventory.tsv", sep="\t", dtype=str, keep_default_na=False, quoting=3
        )
    return {
        "proj": proj,
        "out": out,
        "inv": inv,
        "before": out["before"],
        "by_path": {p: tuple(v) for p, v in out["entries"].items()},
    }


def test_the_corpus_is_large_and_varied():
    assert len(CASES) >= 150
    bad = [c for c in CASES if c.expect != "accepted"]
    assert len(bad) >= 130
    assert {c.path.split("/")[0] for c in CASES} >= {"discharge", "flight", "dynamometer"}


def test_the_workflow_completes_and_raw_data_is_untouched(corpus_run):
    out = corpus_run["out"]
    assert out["returncode"] == 0, out["output"]
    assert corpus_run["inv"] is not None
    assert _digests(corpus_run["proj"] / "raw_data") == corpus_run["before"]


def _row(corpus_run, case: mc.Case):
    inv = corpus_run["inv"]
    assert inv is not None, "no inventory written"
    entry = corpus_run["by_path"].get(f"raw_data/{case.path}")
    wanted = f"raw_data/{case.path}"
    rows = inv[
        inv["path"].map(
            lambda p: p == wanted or p.replace("\\t", "\t").replace("\\n", "\n") == wanted
        )
    ]
    if rows.empty and entry is not None:
        rows = inv[(inv["run_id"] == entry[1]) & (inv["kind"] == entry[0])]
    return rows, entry


def _check(corpus_run, case: mc.Case) -> None:
    rows, entry = _row(corpus_run, case)
    if case.expect == "absent":
        assert rows.empty, rows.to_dict("records")
        return
    assert len(rows) == 1, f"{case.path}: {len(rows)} inventory rows"
    row = rows.iloc[0]
    status, reason = row["status"], row["reason"]
    assert not any(s in reason for s in _LEAKS), (
        f"{case.path}: reason quotes file content: {reason[:200]}"
    )
    qc = corpus_run["proj"] / f"results/qc/{row['kind']}/{row['run_id']}.json"
    codes = set()
    if qc.exists():
        codes = {p["code"] for p in json.loads(qc.read_text())["problems"]}
    assert "reader_crash" not in codes, f"{case.path}: {reason[:300]}"
    if case.expect == "accepted":
        assert status == "accepted", f"{case.path}: {status}: {reason[:300]}"
        if row["kind"] in ("discharge", "dynamometer", "geartrain_sweep"):
            model = {
                "discharge": "battery",
                "dynamometer": "servo",
                "geartrain_sweep": "geartrain",
            }[row["kind"]]
            fit = corpus_run["proj"] / f"results/params/{model}/runs/{row['run_id']}.json"
            assert fit.exists(), f"{case.path}: no per-run fit"
            assert json.loads(fit.read_text())["statistics"]["success"] is True
    elif case.expect == "rejected":
        assert status == "rejected" and reason.strip(), f"{case.path}: {status}: {reason[:300]}"
    elif case.expect == "flagged":
        assert status == "rejected" or (status == "accepted" and reason.strip()), (
            f"{case.path}: {status}"
        )
    elif case.expect == "any":
        assert status in ("accepted", "rejected"), status
        assert status == "accepted" or reason.strip()
    else:
        assert status == case.expect and reason.strip(), f"{case.path}: {status}: {reason[:300]}"


@pytest.mark.parametrize(
    "case",
    [
        pytest.param(
            c,
            id=c.path.encode("unicode_escape").decode()[:60],
            marks=[pytest.mark.xfail(strict=True, reason=c.today)] if c.today else [],
        )
        for c in CASES
    ],
)
def test_each_corpus_input_gets_its_outcome(corpus_run, case):
    _check(corpus_run, case)


def test_corpus_outcomes_by_kind_of_input(corpus_run):
    """Inputs by expected and actual outcome (printed: the closing figures of the corpus)."""
    table: dict[tuple[str, str], int] = {}
    for case in CASES:
        rows, _entry = _row(corpus_run, case)
        got = "no row" if rows.empty else str(rows.iloc[0]["status"])
        table[(case.expect, got)] = table.get((case.expect, got), 0) + 1
    print(f"corpus: {len(CASES)} inputs; expected outcome -> inventory status: count")
    for (expect, got), n in sorted(table.items()):
        print(f"    {expect:<9} -> {got:<9} {n}")
    assert sum(table.values()) == len(CASES)
    # an input expected in the inventory never lacks a row, one skipped silently never has one
    assert not any(got == "no row" for (expect, got) in table if expect != "absent"), table
    assert all(got == "no row" for (expect, got) in table if expect == "absent"), table
