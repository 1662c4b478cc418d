"""Synthetic flights: write with synth.flight, read back with the readers, compare with the truth."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from fwav_ident.io.mavlink import read_tlog
from fwav_ident.io.mcap_reader import read_mcap
from fwav_ident.nomenclature import FLIGHT_SIGNALS
from fwav_ident.synth.flight import NOISE, example_profiles, write_flight_examples

# one xdist worker runs this module (make test: --dist loadgroup), so its module-scoped
# fixtures are built once per session, not once per worker
pytestmark = pytest.mark.xdist_group("io_flight_synth")

SEED = 11
READERS = {".tlog": read_tlog, ".mcap": read_mcap}
#: Quantisation of the MAVLink encoding on top of the sensor noise (VFR_HUD heading in whole
#: degrees, BATTERY_STATUS in mV and cA).
QUANT = {"heading_rad": np.radians(0.5), "voltage_V": 1e-3, "current_A": 5e-3}


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    out = tmp_path_factory.mktemp("flight")
    paths = write_flight_examples(out, SEED)
    profiles = example_profiles(SEED)
    return [(p, profiles[p.name], READERS[p.suffix](p)) for p in paths]


def series(res, signal):
    sub = res.table[res.table["signal"] == signal]
    return sub["time_s"].to_numpy(), sub["value"].to_numpy()


def test_examples_written_with_sidecars(flights):
    assert sorted(p.name for p, _, _ in flights) == ["rr2_example_f1.tlog", "rr2_example_f2.mcap"]
    for path, profile, _ in flights:
        assert path.stat().st_size < 2_000_000
        meta = yaml.safe_load(path.with_suffix(".yaml").read_text())
        assert meta["kind"] == "flight"
        assert meta["vehicle"] == {"mass_kg": 0.375, "wing": "C", "battery_capacity_mAh": 850}
        assert meta["command"] == {"flap_frequency_Hz": 4.0}
        syn = meta["synthetic"]
        assert syn["generator"] == "fwav_ident.synth.flight" and syn["seed"] == SEED
        truth = syn["truth"]["flight"]
        assert truth["flap_frequency_Hz"] == profile.flap_frequency_Hz
        assert truth["segments"] == profile.truth()["segments"] and len(truth["segments"]) == 2
        assert all(isinstance(v, float | int | list) for v in truth.values())


def test_all_signals_read_without_problems(flights):
    for path, profile, res in flights:
        assert res.info["missing"] == [], path
        assert [p for p in res.problems if p.severity != "info"] == [], path
        for signal in FLIGHT_SIGNALS:
            t, _ = series(res, signal)
            assert 0.99 * 100 * profile.duration_s < t.size < 100 * profile.duration_s  # a few dropped
            assert res.info["sample_rate_Hz"][signal] == pytest.approx(100.0, rel=0.01)
            assert t[0] == pytest.approx(profile.t_start_s, abs=0.01)


def wrapped(d):
    return np.angle(np.exp(1j * d))


@pytest.mark.parametrize("signal", FLIGHT_SIGNALS)
def test_recovered_series_match_generator(flights, signal):
    for path, profile, res in flights:
        t, v = series(res, signal)
        resid = v - profile.clean(t)[signal]
        if signal in ("yaw_rad", "heading_rad"):
            resid = wrapped(resid)
        tol = NOISE[signal] + QUANT.get(signal, 0.0)
        assert np.sqrt(np.mean(resid ** 2)) < 1.3 * tol, (path.name, signal)
        assert np.abs(resid).max() < 6 * tol, (path.name, signal)


@pytest.mark.parametrize("signal", ["current_A", "plunge_left_rad", "plunge_right_rad", "voltage_V"])
def test_time_alignment(flights, signal):
    """A clock error dt shows as a residual proportional to the signal's slope: fit dt."""
    for path, profile, res in flights:
        t, v = series(res, signal)
        clean = profile.clean(t)[signal]
        slope = (profile.clean(t + 1e-4)[signal] - profile.clean(t - 1e-4)[signal]) / 2e-4
        dt = -np.sum((v - clean) * slope) / np.sum(slope ** 2)
        # tlog current comes over the host clock (link jitter of up to 2 ms around the median)
        assert abs(dt) < 1e-3, (path.name, signal, dt)


def test_flight_quantities_recovered(flights):
    for path, profile, res in flights:
        truth = profile.truth()
        (a0, a1), (b0, b1) = truth["segments"]
        for signal, key in (("plunge_left_rad", "plunge_amplitude_left_rad"),
                            ("plunge_right_rad", "plunge_amplitude_right_rad")):
            t, v = series(res, signal)
            w = 2 * np.pi * truth["flap_frequency_Hz"] * t
            design = np.column_stack([np.sin(w), np.cos(w), np.ones_like(t)])
            coef, *_ = np.linalg.lstsq(design, v, rcond=None)
            assert np.hypot(coef[0], coef[1]) == pytest.approx(truth[key], abs=0.005), path.name
        t, v = series(res, "airspeed_m_s")
        seg = ((t > a0) & (t < a1)) | ((t > b0) & (t < b1))
        assert v[seg].mean() == pytest.approx(truth["airspeed_m_s"], abs=0.02)
        t, roll = series(res, "roll_rad")
        assert np.abs(roll[(t > a0) & (t < a1)]).max() < 0.03
        assert roll[(t > a1) & (t < b0)].max() == pytest.approx(profile.turn_roll_rad, abs=0.03)
        t, volt = series(res, "voltage_V")
        assert volt[t < t[0] + 1].mean() == pytest.approx(8.2, abs=0.1)
        assert volt[t > t[-1] - 1].mean() == pytest.approx(7.4, abs=0.1)
        # the pack current of the trimmed vehicle model (cruise mean in the truth)
        t, cur = series(res, "current_A")
        seg = ((t > a0) & (t < a1)) | ((t > b0) & (t < b1))
        assert cur[seg].mean() == pytest.approx(truth["current_A"], abs=0.05)


def test_same_seed_same_files(tmp_path):
    a = write_flight_examples(tmp_path / "a", 3)
    b = write_flight_examples(tmp_path / "b", 3)
    for pa, pb in zip(a, b, strict=True):
        assert pa.name == pb.name and pa.with_suffix(".yaml").read_text() == pb.with_suffix(".yaml").read_text()
        ra, rb = READERS[pa.suffix](pa), READERS[pb.suffix](pb)
        np.testing.assert_array_equal(ra.table["value"].to_numpy(), rb.table["value"].to_numpy())
