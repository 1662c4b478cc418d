"""Discovery of logs under raw_data/: ids, ignored files, collisions, groups (docs/data-contract.md section 1)."""

from __future__ import annotations

from fwav_ident.pipeline.discover import discover, groups, sanitize_group, sanitize_id


def _touch(path, text=""):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_ids_are_sanitised_and_flight_ids_carry_the_extension(tmp_path):
    raw = tmp_path / "raw_data"
    _touch(raw / "flight" / "2023-04-18 11-03-34.tlog")
    _touch(raw / "flight" / "2023-04-18 11-03-34.bin")
    _touch(raw / "flight" / "2023-04-18 11-03-34.yaml", "kind: flight\n")
    _touch(raw / "discharge" / "pack a (4 Hz).csv")
    entries = {e.path: e for e in discover(raw)}
    assert entries["raw_data/flight/2023-04-18 11-03-34.tlog"].run_id == "2023-04-18_11-03-34_tlog"
    assert entries["raw_data/flight/2023-04-18 11-03-34.bin"].run_id == "2023-04-18_11-03-34_bin"
    # both flight logs share the one sidecar, which gets no row of its own
    assert entries["raw_data/flight/2023-04-18 11-03-34.bin"].sidecar == "raw_data/flight/2023-04-18 11-03-34.yaml"
    assert "raw_data/flight/2023-04-18 11-03-34.yaml" not in entries
    assert entries["raw_data/discharge/pack a (4 Hz).csv"].run_id == "pack_a__4_Hz_"


def test_non_logs_are_ignored_hidden_and_lock_files_skipped_subfolders_not_searched(tmp_path):
    raw = tmp_path / "raw_data"
    _touch(raw / "discharge" / "LICENSE.pybamm")
    _touch(raw / "discharge" / "photo.jpg")
    _touch(raw / "discharge" / ".hidden.csv")
    _touch(raw / "discharge" / "~$lock.csv")
    _touch(raw / "discharge" / "run.csv~")
    _touch(raw / "discharge" / "orphan.yaml")
    _touch(raw / "discharge" / "old" / "nested.csv")
    _touch(raw / "README.md")
    entries = {e.path: e for e in discover(raw)}
    assert entries["raw_data/discharge/LICENSE.pybamm"].status == "ignored"
    assert entries["raw_data/discharge/LICENSE.pybamm"].run_id == "LICENSE.pybamm"
    assert entries["raw_data/discharge/photo.jpg"].status == "ignored"
    assert "sidecar without a log" in entries["raw_data/discharge/orphan.yaml"].reason
    assert entries["raw_data/README.md"].status == "ignored"
    for skipped in (".hidden.csv", "~$lock.csv", "run.csv~", "old/nested.csv"):
        assert f"raw_data/discharge/{skipped}" not in entries


def test_two_files_mapping_to_one_run_id_are_both_rejected_naming_each_other(tmp_path):
    raw = tmp_path / "raw_data"
    _touch(raw / "discharge" / "pack a.csv")
    _touch(raw / "discharge" / "pack_a.csv")
    _touch(raw / "flight" / "f1.bin")
    _touch(raw / "flight" / "f1.BIN")
    entries = {e.path: e for e in discover(raw)}
    a, b = entries["raw_data/discharge/pack a.csv"], entries["raw_data/discharge/pack_a.csv"]
    assert a.status == b.status == "rejected"
    assert "raw_data/discharge/pack_a.csv" in a.reason and "raw_data/discharge/pack a.csv" in b.reason
    assert entries["raw_data/flight/f1.bin"].status == "rejected"
    assert "f1.BIN" in entries["raw_data/flight/f1.bin"].reason


def test_groups_read_from_sidecars_and_defaults(tmp_path):
    raw = tmp_path / "raw_data"
    _touch(raw / "discharge" / "run_a.csv")
    _touch(raw / "discharge" / "run_a.yaml", "kind: discharge\nbattery: {type: pack.370 v2}\n")
    _touch(raw / "discharge" / "run_b.csv")  # no sidecar: the defaults name the group
    _touch(raw / "discharge" / "run_c.csv")
    _touch(raw / "discharge" / "run_c.yaml", "kind: [unclosed\n")  # unreadable: falls back to defaults
    g = groups(discover(raw), tmp_path, {"discharge": {"battery": {"type": "lab-default"}}})
    assert g["battery"] == {"lab-default": ["run_b", "run_c"], "pack_370_v2": ["run_a"]}
    assert g["servo"] == {}


def test_sanitisers():
    assert sanitize_id("a b/c:d.e-f_g") == "a_b_c_d.e-f_g"
    assert sanitize_group("example.pack v1") == "example_pack_v1"
    assert sanitize_group("runs") != "runs"


def test_grouping_cache_parses_an_unchanged_sidecar_once(tmp_path, monkeypatch):
    import fwav_ident.pipeline.discover as disc

    raw = tmp_path / "raw_data"
    _touch(raw / "discharge" / "run_a.csv")
    _touch(raw / "discharge" / "run_a.yaml", "kind: discharge\nbattery: {type: pack-a}\n")
    _touch(raw / "discharge" / "run_b.csv")
    _touch(raw / "discharge" / "run_b.yaml", "kind: discharge\nbattery: {type: [not, a, name]}\n")
    _touch(raw / "discharge" / "run_c.csv")
    _touch(raw / "discharge" / "run_c.yaml", "kind: discharge\n")  # no key: the default applies
    cache = tmp_path / ".snakemake" / "grouping.json"
    defaults = {"discharge": {"battery": {"type": "lab-default"}}}
    entries = discover(raw)
    plain = groups(entries, tmp_path, defaults)
    assert plain["battery"] == {"lab-default": ["run_c"], "pack-a": ["run_a"]}
    assert groups(entries, tmp_path, defaults, cache=cache) == plain
    assert cache.is_file()

    parsed = []
    real = disc.read_sidecar_for_grouping
    monkeypatch.setattr(disc, "read_sidecar_for_grouping",
                        lambda e, root: parsed.append(e.sidecar) or real(e, root))
    assert groups(entries, tmp_path, defaults, cache=cache) == plain
    assert parsed == []  # every sidecar unchanged: none parsed again
    # the defaults are applied afresh, not cached
    other = groups(entries, tmp_path, {"discharge": {"battery": {"type": "other"}}}, cache=cache)
    assert other["battery"] == {"other": ["run_c"], "pack-a": ["run_a"]} and parsed == []

    side = raw / "discharge" / "run_a.yaml"
    side.write_text("kind: discharge\nbattery: {type: pack-z}\n")  # same size, new content
    g = groups(entries, tmp_path, defaults, cache=cache)
    assert parsed == ["raw_data/discharge/run_a.yaml"]
    assert g["battery"] == {"lab-default": ["run_c"], "pack-z": ["run_a"]}


def test_grouping_cache_that_is_broken_or_forged_is_not_trusted(tmp_path):
    import json

    raw = tmp_path / "raw_data"
    _touch(raw / "discharge" / "run_a.csv")
    _touch(raw / "discharge" / "run_a.yaml", "kind: discharge\nbattery: {type: pack-a}\n")
    entries = discover(raw)
    cache = tmp_path / "grouping.json"
    want = groups(entries, tmp_path, None)
    for text in ("{not json", "[]", json.dumps({"version": 999, "sidecars": {}})):
        cache.write_text(text)
        assert groups(entries, tmp_path, None, cache=cache) == want
    groups(entries, tmp_path, None, cache=cache)
    data = json.loads(cache.read_text())
    rec = data["sidecars"]["raw_data/discharge/run_a.yaml"]
    rec["keys"]["battery.type"] = ["x" * 5000]  # not a shape the cache ever holds
    cache.write_text(json.dumps(data))
    assert groups(entries, tmp_path, None, cache=cache) == want
