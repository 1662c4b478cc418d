"""Bad-input corpus of the ``wing_bench`` log kind (docs/data-contract.md section 6).

Same mechanism as the CSV corpus (``test_bad_input_csv``): every case is generated in
``tmp_path/wing_bench/`` and run the way the pipeline runs it, here through the whole ingest stage
(:func:`fwav_ident.pipeline.ingest.ingest_log`: sidecar, reader, wing-bench QC), so the status and
the problems are those of the QC record. Each case asserts the status, the code of the (first)
error or of the expected warning, and what its message names.
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import pytest

from csvlog_helpers import write_csv, write_yaml
from fwav_ident.pipeline.ingest import ingest_log
from wing_bench_helpers import DWELLS, META, RATE_HZ, REST_S, DwellSpec, wing_bench_columns


@dataclass
class Case:
    """A generated wing-bench log and what ingesting it must give."""

    log: object
    status: str = "rejected"
    code: str | None = None
    words: tuple[str, ...] = ()
    where: dict = field(default_factory=dict)
    check: object = None  # optional callable(record, table)


def _meta(**changes):
    meta = copy.deepcopy(META)
    for dotted, value in changes.items():
        *parents, leaf = dotted.split("__")
        d = meta
        for p in parents:
            d = d.setdefault(p, {})
        if value is None:
            d.pop(leaf, None)
        else:
            d[leaf] = value
    return meta


def _log(tmp, rng, name="bench", meta=None, cols=None, dwells=DWELLS):
    folder = tmp / "wing_bench"
    write_yaml(folder / f"{name}.yaml", META if meta is None else meta)
    if cols is None:
        cols, _ = wing_bench_columns(rng, dwells)
    return write_csv(folder / f"{name}.csv", cols)


def _run(tmp, log, run_id="bench"):
    out_table = tmp / "results" / "ingest" / "wing_bench" / f"{run_id}.parquet"
    out_qc = tmp / "results" / "qc" / "wing_bench" / f"{run_id}.json"
    record = ingest_log(str(log), "wing_bench", run_id, {}, str(out_table), str(out_qc))
    assert json.loads(out_qc.read_text()) == json.loads(json.dumps(record, default=str))
    return record, pd.read_parquet(out_table)


# --------------------------------------------------------------------------------------- cases
def valid_canonical(tmp, rng):
    def check(rec, table):
        assert list(table.columns) == ["time_s", "lift_N", "thrust_N", "angle_rad"]
        assert len(table) == rec["n_samples"] > 0
        assert len(rec["dwells"]) == len(DWELLS)
        for found, spec in zip(rec["dwells"], DWELLS, strict=True):
            assert found["frequency_Hz"] == pytest.approx(spec.frequency_Hz, rel=5e-3)
            assert found["amplitude_rad"] == pytest.approx(spec.amplitude_rad, rel=0.02)
            whole = int(round(spec.frequency_Hz * spec.duration_s))
            assert whole - 5 <= found["n_cycles"] <= whole - 2  # first two cycles dropped
            assert found["airspeed_m_s"] == 5.0
        starts = [REST_S, 2 * REST_S + DWELLS[0].duration_s]
        for found, t0, spec in zip(rec["dwells"], starts, DWELLS, strict=True):
            # the last crossing is where the stroke ends at rest: within a sample of it (noise)
            assert (
                t0 < found["t_start_s"] < found["t_end_s"] <= t0 + spec.duration_s + 1.0 / RATE_HZ
            )
        assert len(rec["rests"]) == len(DWELLS) + 1

    return Case(_log(tmp, rng), status="accepted", check=check)


def valid_mapped_encoder_and_airspeed_column(tmp, rng):
    """A load cell Fz in mN with sign -1, an AS5600 that wraps, the tunnel speed as a column."""
    cols, _ = wing_bench_columns(rng)
    n = cols["time_s"].size
    counts = np.round((cols["angle_rad"] + 2.0) * 4096 / (2 * np.pi))
    speed = np.where(cols["time_s"] < 14.0, 3.0, 7.0) + rng.normal(0, 0.01, n)
    raw = {
        "t_ms": cols["time_s"] * 1000,
        "Fz": -1000 * cols["lift_N"],
        "Fx": cols["thrust_N"],
        "Pos": np.mod(counts, 4096),
        "U": speed,
    }
    meta = _meta(
        stand__airspeed_m_s=None,
        encoder={"counts_per_rev": 4096},
        columns={
            "time": {"name": "t_ms", "unit": "ms"},
            "lift": {"name": "Fz", "unit": "mN", "scale": -1},
            "thrust": {"name": "Fx", "unit": "N"},
            "encoder_count": {"name": "Pos"},
            "airspeed": {"name": "U", "unit": "m/s"},
        },
    )

    def check(rec, table):
        np.testing.assert_allclose(table["lift_N"], cols["lift_N"], rtol=1e-9, atol=1e-12)
        assert {"encoder_count", "angle_rad", "airspeed_m_s"} <= set(table.columns)
        assert [round(d["airspeed_m_s"]) for d in rec["dwells"]] == [3, 7]
        assert [round(d["frequency_Hz"]) for d in rec["dwells"]] == [4, 3]

    return Case(_log(tmp, rng, meta=meta, cols=raw), status="accepted", check=check)


def valid_instrument_names_angle_in_degrees(tmp, rng):
    """The synthetic lab's layout: "t [s]", "Fz [N]" (cell z down), "Fx [N]", "enc [deg]"."""
    cols, _ = wing_bench_columns(rng)
    raw = {
        "t [s]": cols["time_s"],
        "Fz [N]": -cols["lift_N"],
        "Fx [N]": cols["thrust_N"],
        "enc [deg]": np.rad2deg(cols["angle_rad"]),
    }
    meta = _meta(
        columns={
            "time": {"name": "t [s]", "unit": "s"},
            "lift": {"name": "Fz [N]", "unit": "N", "scale": -1},
            "thrust": {"name": "Fx [N]", "unit": "N"},
            "angle": {"name": "enc [deg]", "unit": "deg"},
        }
    )

    def check(rec, table):
        np.testing.assert_allclose(table["angle_rad"], cols["angle_rad"], rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(table["lift_N"], cols["lift_N"], rtol=1e-9)
        assert [round(d["amplitude_rad"], 2) for d in rec["dwells"]] == [0.4, 0.3]

    return Case(_log(tmp, rng, meta=meta, cols=raw), status="accepted", check=check)


def no_plunge_signal(tmp, rng):
    cols, _ = wing_bench_columns(rng)
    del cols["angle_rad"]
    return Case(
        _log(tmp, rng, cols=cols),
        code="missing_column",
        words=(
            "bench.csv",
            "angle_rad or encoder_count",
            "wing_bench log",
            "found columns ['time_s', 'lift_N', 'thrust_N']",
        ),
        where={"column": "angle_rad or encoder_count"},
    )


def lift_in_wrong_dimension(tmp, rng):
    meta = _meta(columns={"lift": {"name": "lift_N", "unit": "m"}})
    return Case(
        _log(tmp, rng, meta=meta),
        code="wrong_dimension",
        words=("bench.csv", "lift_N", "'m'", "'N'"),
        where={"column": "lift_N", "key": "columns.lift.unit"},
    )


def thrust_in_wrong_dimension(tmp, rng):
    meta = _meta(columns={"thrust": {"name": "thrust_N", "unit": "N*m"}})
    return Case(
        _log(tmp, rng, meta=meta),
        code="wrong_dimension",
        words=("thrust_N", "'N*m'", "'N'"),
        where={"column": "thrust_N"},
    )


def airspeed_missing_without_column(tmp, rng):
    return Case(
        _log(tmp, rng, meta=_meta(stand__airspeed_m_s=None)),
        code="missing_field",
        words=(
            "bench.yaml",
            "stand.airspeed_m_s is missing",
            "bench.csv has no airspeed column",
            "0 for still air",
        ),
        where={"key": "stand.airspeed_m_s"},
    )


def still_air_zero_airspeed(tmp, rng):
    def check(rec, table):
        assert [d["airspeed_m_s"] for d in rec["dwells"]] == [0.0, 0.0]

    return Case(_log(tmp, rng, meta=_meta(stand__airspeed_m_s=0.0)), status="accepted", check=check)


def no_dwell_never_flapping(tmp, rng):
    cols, _ = wing_bench_columns(rng, dwells=())
    t = np.arange(0, 30, 1 / 200)
    cols = {
        "time_s": t,
        "lift_N": 0.05 + rng.normal(0, 5e-3, t.size),
        "thrust_N": rng.normal(0, 5e-3, t.size),
        "angle_rad": rng.normal(0, 1e-3, t.size),
    }
    return Case(
        _log(tmp, rng, cols=cols),
        code="no_dwell",
        words=(
            "bench.csv",
            "no dwell found in angle_rad",
            "0.000..29.995 s",
            "the wing never flaps",
        ),
        where={"column": "angle_rad"},
    )


def no_dwell_unsteady(tmp, rng):
    """Flapping throughout, every cycle at another frequency (3-5 Hz): no steady run of cycles."""
    f = rng.uniform(3.0, 5.0, 80)  # one frequency per cycle [Hz]
    edges = np.concatenate(([0.0], np.cumsum(1.0 / f)))
    t = np.arange(0, edges[-1], 1 / 200)
    k = np.minimum(np.searchsorted(edges, t, side="right") - 1, f.size - 1)
    phase = 2 * np.pi * (k + (t - edges[k]) * f[k])
    cols = {
        "time_s": t,
        "lift_N": 0.3 + rng.normal(0, 5e-3, t.size),
        "thrust_N": rng.normal(0, 5e-3, t.size),
        "angle_rad": 0.4 * np.sin(phase),
    }
    return Case(
        _log(tmp, rng, cols=cols),
        code="no_dwell",
        words=(
            "no dwell found",
            "moves",
            "no run of cycles holds one frequency and amplitude",
            "within 2 %",
        ),
        where={"column": "angle_rad", "time_s": 0.0},
    )


def no_rest_with_tare_rests(tmp, rng):
    cols, _ = wing_bench_columns(rng, dwells=(DwellSpec(4.0, 0.4, 20.0),), rest_s=0.5)
    return Case(
        _log(tmp, rng, cols=cols),
        code="no_rest",
        words=("stand.tare is 'rests'", "no rest with the wing stopped", "stand.tare: none"),
    )


def no_rest_needed_without_tare(tmp, rng):
    cols, _ = wing_bench_columns(rng, dwells=(DwellSpec(4.0, 0.4, 20.0),), rest_s=0.5)

    def check(rec, table):
        assert len(rec["dwells"]) == 1 and rec["rests"] == []

    return Case(
        _log(tmp, rng, meta=_meta(stand__tare="none"), cols=cols), status="accepted", check=check
    )


def dwell_without_rest_after(tmp, rng):
    cols, _ = wing_bench_columns(rng)
    t = cols["time_s"]
    keep = t <= REST_S * 2 + DWELLS[0].duration_s + DWELLS[1].duration_s  # cut before the last rest
    cols = {k: v[keep] for k, v in cols.items()}
    return Case(
        _log(tmp, rng, cols=cols),
        status="accepted",
        code="dwell_without_rest",
        words=("dwell 1", "3 Hz", "no rest with the wing stopped after it"),
        where={"column": "angle_rad"},
    )


def drive_frequency_logged(tmp, rng):
    cols, spans = wing_bench_columns(rng)
    command = np.zeros_like(cols["time_s"])
    for (t0, t1), spec in zip(spans, DWELLS, strict=True):
        command[(cols["time_s"] >= t0 - 1.0) & (cols["time_s"] <= t1)] = spec.frequency_Hz

    def check(rec, table):
        assert [d["drive_frequency_Hz"] for d in rec["dwells"]] == [4.0, 3.0]

    return Case(
        _log(tmp, rng, cols={**cols, "drive_frequency_Hz": command}), status="accepted", check=check
    )


def stroke_not_following_command(tmp, rng):
    cols, spans = wing_bench_columns(rng)
    command = np.zeros_like(cols["time_s"])
    (t0, t1), (u0, u1) = spans
    command[(cols["time_s"] >= t0) & (cols["time_s"] <= t1)] = 4.0
    command[(cols["time_s"] >= u0) & (cols["time_s"] <= u1)] = 3.5  # the servo lagged: 3 Hz
    return Case(
        _log(tmp, rng, cols={**cols, "drive_frequency_Hz": command}),
        status="accepted",
        code="dwell_frequency_mismatch",
        words=("dwell 1", "flaps at 3 Hz", "drive_frequency_Hz is 3.5 Hz", "-14.3 %", "within 2 %"),
        where={"column": "drive_frequency_Hz"},
    )


def wing_name_missing(tmp, rng):
    return Case(
        _log(tmp, rng, meta=_meta(wing__name=None)),
        code="missing_field",
        words=("bench.yaml", "wing.name", "required"),
        where={"key": "wing.name"},
    )


def mount_angle_missing(tmp, rng):
    return Case(
        _log(tmp, rng, meta=_meta(stand__mount_angle_rad=None)),
        code="missing_field",
        words=("stand.mount_angle_rad",),
        where={"key": "stand.mount_angle_rad"},
    )


def mount_angle_in_degrees(tmp, rng):
    return Case(
        _log(tmp, rng, meta=_meta(stand__mount_angle_rad=20)),
        code="bad_value",
        words=("stand.mount_angle_rad is 20", "<= 1.57"),
        where={"key": "stand.mount_angle_rad"},
    )


def misspelt_stand_key(tmp, rng):
    return Case(
        _log(tmp, rng, meta=_meta(stand__airspeed_ms=5.0)),
        code="unknown_key",
        words=("stand.airspeed_ms", "did you mean airspeed_m_s"),
        where={"key": "stand.airspeed_ms"},
    )


def column_of_another_kind(tmp, rng):
    return Case(
        _log(tmp, rng, meta=_meta(columns={"torque": {"name": "lift_N"}})),
        code="unknown_key",
        words=("columns.torque", "allowed keys under columns"),
        where={"key": "columns.torque"},
    )


def unknown_tare_mode(tmp, rng):
    return Case(
        _log(tmp, rng, meta=_meta(stand__tare="auto")),
        code="bad_value",
        words=("stand.tare is 'auto'", "rests"),
        where={"key": "stand.tare"},
    )


CASES = {
    f.__name__: f
    for f in (
        valid_canonical,
        valid_mapped_encoder_and_airspeed_column,
        valid_instrument_names_angle_in_degrees,
        no_plunge_signal,
        lift_in_wrong_dimension,
        thrust_in_wrong_dimension,
        airspeed_missing_without_column,
        still_air_zero_airspeed,
        no_dwell_never_flapping,
        no_dwell_unsteady,
        no_rest_with_tare_rests,
        no_rest_needed_without_tare,
        dwell_without_rest_after,
        drive_frequency_logged,
        stroke_not_following_command,
        wing_name_missing,
        mount_angle_missing,
        mount_angle_in_degrees,
        misspelt_stand_key,
        column_of_another_kind,
        unknown_tare_mode,
    )
}


def _assert_problem(problem: dict, case: Case) -> None:
    for word in case.words:
        assert word in problem["message"], (word, problem["message"])
    for key, value in case.where.items():
        assert problem["where"].get(key) == value, (key, problem["where"])
    assert "\n" not in problem["message"] and "\t" not in problem["message"]
    assert problem["where"].get("file", "").endswith((".csv", ".yaml"))


@pytest.mark.parametrize("name", list(CASES))
def test_wing_bench_input(tmp_path, rng, name):
    case = CASES[name](tmp_path, rng)
    record, table = _run(tmp_path, case.log)
    assert record["status"] == case.status, record["problems"]
    if case.status == "rejected":
        errors = [p for p in record["problems"] if p["severity"] == "error"]
        assert errors and errors[0]["code"] == case.code, errors
        _assert_problem(errors[0], case)
        assert len(table) == 0 and list(table.columns)[:4] == [
            "time_s",
            "lift_N",
            "thrust_N",
            "angle_rad",
        ]
        return
    shown = [p for p in record["problems"] if p["severity"] in ("error", "warning")]
    if case.code is None:
        assert shown == []
    else:
        assert [p["code"] for p in shown] == [case.code]
        assert shown[0]["severity"] == "warning"
        _assert_problem(shown[0], case)
    assert list(table.columns)[0] == "time_s"
    if case.check is not None:
        case.check(record, table)
