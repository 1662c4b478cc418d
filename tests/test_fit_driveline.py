"""Drive-line identification: sine fits, dwell segmentation, round trip, [ISMA2018, Table 1]."""

from __future__ import annotations

import copy
import json
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from conftest import REPO
from fwav_ident.exceptions import FitError
from fwav_ident.fitting.driveline import fit_driveline
from fwav_ident.fitting.paramfile import RunData
from fwav_ident.signal.sinefit import (
    detect_dwells,
    dwell_sine_fits,
    dwells_from_column,
    dwells_from_length,
    fit_sine,
)
from fwav_ident.synth import driveline as synth

# one xdist worker runs this module (make test: --dist loadgroup), so its module-scoped
# fixtures are built once per session, not once per worker
pytestmark = pytest.mark.xdist_group("fit_driveline")

FORM = "quadratic-damping"
RAW = REPO / "raw_data" / "driveline_sweep"


def _run(spec, rng, run_id=None):
    df = synth.simulate_sweep(spec, rng, rtol=1e-8)
    return RunData(run_id or spec.stem, df, synth.sidecar(spec, 0), f"synthetic/{spec.stem}.csv", "")


def _short(spec, **kw):
    """A cheaper sweep for tests: 1 Hz steps over 16-26 Hz (the shipped files use 0.5 Hz)."""
    return replace(spec, frequencies_Hz=tuple(np.arange(16.0, 26.01, 1.0)), **kw)


@pytest.fixture(scope="module")
def sweeps():
    """Synthetic sweeps at the rig's sensor noise, simulated once per module (seeded)."""
    specs = {"beam2": _short(synth.EXAMPLES[1]), "beam3": _short(synth.EXAMPLES[2]),
             "wing4_lo": _short(synth.EXAMPLES[3]), "wing4_hi": _short(synth.EXAMPLES[4])}
    return {k: (spec, _run(spec, np.random.default_rng([20261213, j])))
            for j, (k, spec) in enumerate(specs.items())}


def _fresh(run):
    return RunData(run.run_id, run.table, copy.deepcopy(run.metadata), run.path, run.sha256)


# --------------------------------------------------------------------------- sine fits
def test_fit_sine_recovers_amplitude_phase_offset_with_jitter_and_gaps(rng):
    t = np.sort(rng.uniform(0, 1.0, 900))
    y = 0.7 * np.sin(2 * np.pi * 21.3 * t + 0.4) + 0.05 + rng.normal(0, 0.002, t.size)
    s = fit_sine(t, y, 21.3, t_ref=0.0)
    assert s.amplitude == pytest.approx(0.7, abs=5e-4)
    assert s.phase_rad == pytest.approx(0.4, abs=2e-3)
    assert s.offset == pytest.approx(0.05, abs=5e-4)
    assert s.rms_residual == pytest.approx(0.002, rel=0.15)
    with pytest.raises(ValueError, match="at least 4"):
        fit_sine(t[:3], y[:3], 21.3)


def test_three_segmentations_agree(sweeps):
    spec, run = sweeps["beam2"]
    df = run.table
    t, i = df["time_s"].to_numpy(), df["current_A"].to_numpy()
    col = dwells_from_column(t, df["drive_frequency_Hz"].to_numpy())
    by_len = dwells_from_length(t, i, spec.dwell_s)
    det = detect_dwells(t, i)
    want = np.asarray(spec.frequencies_Hz)
    np.testing.assert_allclose([d[2] for d in col], want, atol=1e-9)
    np.testing.assert_allclose([d[2] for d in by_len], want, atol=2e-3)
    np.testing.assert_allclose([d[2] for d in det], want, atol=2e-2)
    a = dwell_sine_fits(df, settle_fraction=0.5)
    b = dwell_sine_fits(df.drop(columns="drive_frequency_Hz"), dwell_s=spec.dwell_s)
    assert a.attrs["segmentation"] == "column" and b.attrs["segmentation"] == "dwell_s"
    np.testing.assert_allclose(a["amplitude_rad"], b["amplitude_rad"], rtol=2e-3)
    dwell_currents = synth.dwell_currents(spec)
    np.testing.assert_allclose(a["current_amplitude_A"], dwell_currents, rtol=5e-3)
    assert dwell_currents.min() < dwell_currents.max()  # the current is lowered near resonance


def test_near_limit_dwells_are_flagged_and_left_out(rng):
    spec = _short(synth.EXAMPLES[0], current_low_A=0.13)  # ~85 deg at resonance
    run = _run(spec, rng)
    d = dwell_sine_fits(run.table)
    assert d["near_limit"].any() and not d["near_limit"].all()
    out = fit_driveline([run], {})[FORM]
    codes = [f["code"] for f in out["flags"]]
    assert "near_stroke_limit" in codes
    assert out["statistics"]["n_dwells"] == int((~d["near_limit"]).sum())


# --------------------------------------------------------------------------- round trip
def _check_recovery(out, tr):
    p = out["parameters"]
    assert out["statistics"]["success"]
    assert p["J_s"]["value"] == pytest.approx(tr["J_s"], rel=0.006)
    assert p["B_l"]["value"] == pytest.approx(tr["B_l"], rel=0.10)
    f0_true = np.sqrt(synth.SPRING_NM_PER_RAD / tr["J_s"]) / (2 * np.pi)
    assert p["f0_Hz"]["value"] == pytest.approx(f0_true, rel=0.003)
    if tr["C_D"]:
        assert p["C_D"]["value"] == pytest.approx(tr["C_D"], rel=0.05)
    else:
        assert p["C_D"]["value"] == 0.0 and p["C_D"]["vary"] is False


def test_round_trip_inertia_beam(sweeps):
    spec, run = sweeps["beam2"]
    out = fit_driveline([run], {})[FORM]
    _check_recovery(out, synth.truth(spec))


def test_round_trip_wing_joint_over_two_sweeps(sweeps):
    (lo, run_lo), (_, run_hi) = sweeps["wing4_lo"], sweeps["wing4_hi"]
    out = fit_driveline([run_lo, run_hi], {})[FORM]
    _check_recovery(out, synth.truth(lo))
    assert out["statistics"]["n_dwells"] == 2 * len(lo.frequencies_Hz)


def test_time_integration_fit_agrees_on_a_beam(sweeps):
    run = sweeps["beam3"][1]
    hb = fit_driveline([run], {})[FORM]["parameters"]
    ti = fit_driveline([run], {"model_amplitude": "time-integration"})[FORM]["parameters"]
    for k in ("J_s", "B_l"):
        assert ti[k]["value"] == pytest.approx(hb[k]["value"], rel=1e-4)


def test_parameter_file_content_and_schema(sweeps):
    from jsonschema import Draft202012Validator

    from fwav_ident.fitting.paramfile import json_safe

    out = fit_driveline([sweeps["wing4_hi"][1]], {})[FORM]
    units = {"J_s": "kg m^2", "B_l": "N m s/rad", "C_D": "-", "f0_Hz": "Hz"}
    assert {k: v["unit"] for k, v in out["parameters"].items()} == units
    assert out["parameters"]["f0_Hz"]["derived"] is True
    assert out["parameters"]["f0_Hz"]["stderr"] > 0
    for k in ("K_s", "N", "K_t", "R", "J_L", "rho", "R_w", "c_mean", "r3_hat", "n_wings"):
        assert out["constants"][k]["value"] is not None, k
    schema = json.loads((REPO / "src/fwav_ident/schemas/paramfile.json").read_text())
    errors = list(Draft202012Validator(schema).iter_errors(json_safe(out)))
    assert not errors, errors[:3]


def test_missing_sidecar_constant_is_a_fit_error(sweeps):
    run = _fresh(sweeps["beam3"][1])
    del run.metadata["drive"]["spring_Nm_per_rad"]
    with pytest.raises(FitError, match="K_s"):
        fit_driveline([run], {})


# ------------------------------------------------------------ [ISMA2018, Table 1] (shipped logs)
def _ingested(stem, tmp_path):
    from fwav_ident.pipeline.ingest import ingest_log

    rec = ingest_log(str(RAW / f"{stem}.csv"), "driveline_sweep", stem,
                     {"air": {"density_kg_m3": 1.225}}, str(tmp_path / f"{stem}.parquet"),
                     str(tmp_path / f"{stem}.json"))
    assert rec["status"] == "accepted", rec["problems"]
    return RunData(stem, pd.read_parquet(tmp_path / f"{stem}.parquet"), rec["metadata"], rec["path"],
                   rec["sha256"])


@pytest.mark.parametrize("stem, f0", [("beam1_sweep", 21.24), ("beam2_sweep", 22.16),
                                      ("beam3_sweep", 22.95)])
def test_seed001_table1_beams_natural_frequency(stem, f0, tmp_path):
    """Sweeps from K_s = 9.815e-3 and J0 = 2.691e-7 give the Table 1 f0 within 0.05 Hz
    (beam3 is the vendor-format log: ms, mA, deg, no frequency column)."""
    out = fit_driveline([_ingested(stem, tmp_path)], {})[FORM]
    assert out["parameters"]["f0_Hz"]["value"] == pytest.approx(f0, abs=0.05)
