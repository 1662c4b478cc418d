"""Dwell finder, rest tare and per-dwell reductions of wing-bench logs (signal/dwells.py)."""

import numpy as np
import pandas as pd
import pytest

from fwav_ident.signal.dwells import dwell_records, find_dwells, find_rests, tare_by_rests

FS = 200.0


def _log(rng, plan, rest_s=2.5, drift=0.05, noise=0.0):
    """Rest, dwell, rest, ... with plan = [(f, A, seconds)]; lift = 0.3 + 0.2 sin(2 theta)."""
    t_parts, a_parts, lift_parts = [], [], []
    t0 = 0.0
    for f, amp, dur in plan:
        tr = t0 + np.arange(0, rest_s, 1 / FS)
        t_parts.append(tr)
        a_parts.append(np.zeros_like(tr))
        lift_parts.append(np.zeros_like(tr))
        t0 = tr[-1] + 1 / FS
        td = t0 + np.arange(0, dur, 1 / FS)
        th = 2 * np.pi * f * (td - t0)
        t_parts.append(td)
        a_parts.append(amp * np.sin(th))
        lift_parts.append(0.3 + 0.2 * np.sin(2 * th))
        t0 = td[-1] + 1 / FS
    tr = t0 + np.arange(0, rest_s, 1 / FS)
    t_parts.append(tr)
    a_parts.append(np.zeros_like(tr))
    lift_parts.append(np.zeros_like(tr))
    t = np.concatenate(t_parts)
    a = np.concatenate(a_parts)
    lift = np.concatenate(lift_parts)
    zero = drift * t / t[-1] + 0.1
    return t, a, lift, lift + zero + noise * rng.standard_normal(t.size)


def test_find_dwells_frequency_amplitude_and_transient_drop():
    rng = np.random.default_rng(1)
    plan = [(3.0, 0.5, 4.0), (4.0, 0.3, 4.0), (5.0, 0.4, 3.0)]
    t, a, _, _ = _log(rng, plan)
    dw = find_dwells(t, a)
    assert len(dw) == 3
    for d, (f, amp, dur) in zip(dw, plan, strict=True):
        assert d.frequency_Hz == pytest.approx(f, rel=2e-3)
        assert d.amplitude_rad == pytest.approx(amp, rel=2e-2)
        # whole cycles in the dwell minus the first crossing's cycle minus two dropped cycles
        assert d.n_cycles in (round(f * dur) - 3, round(f * dur) - 2)


def test_find_dwells_splits_an_amplitude_step_without_rest():
    t = np.arange(0, 8, 1 / FS)
    a = np.where(t < 4, 0.4, 0.5) * np.sin(2 * np.pi * 3 * t)
    dw = find_dwells(t, a)
    assert [round(d.amplitude_rad, 2) for d in dw] == [0.4, 0.5]


def test_find_dwells_none_in_a_still_log():
    t = np.arange(0, 10, 1 / FS)
    assert find_dwells(t, 1e-4 * np.sin(t)) == []


def test_rests_and_tare_remove_offset_and_drift_but_keep_mean_lift():
    rng = np.random.default_rng(2)
    t, a, lift, meas = _log(rng, [(3.0, 0.5, 4.0), (4.0, 0.3, 4.0)])
    assert len(find_rests(t, a)) == 3
    tared = tare_by_rests(t, meas, a)
    # drift is linear so the interpolated zero is exact away from the end rests
    m = (t > 2.5) & (t < t[-1] - 2.5)
    assert np.max(np.abs(tared[m] - lift[m])) < 2e-3


def test_tare_without_rest_raises():
    t = np.arange(0, 5, 1 / FS)
    with pytest.raises(ValueError, match="no rest"):
        tare_by_rests(t, np.zeros_like(t), 0.4 * np.sin(2 * np.pi * 3 * t))


def test_dwell_records_means_noise_and_phase_average():
    rng = np.random.default_rng(3)
    sigma = 0.05
    t, a, _, meas = _log(rng, [(4.0, 0.5, 6.0)], noise=sigma)
    table = pd.DataFrame({"time_s": t, "lift_N": meas, "thrust_N": 0.5 * meas, "angle_rad": a})
    (rec,) = dwell_records(table, airspeed_m_s=5.0, mount_angle_rad=0.3, n_bins=16)
    assert rec.frequency_Hz == pytest.approx(4.0, rel=1e-3)
    assert rec.amplitude_rad == pytest.approx(0.5, rel=1e-3)
    assert abs(np.mod(rec.phase_rad + np.pi, 2 * np.pi) - np.pi) < 0.02
    assert rec.lift_N == pytest.approx(0.3, abs=4 * rec.lift_sigma_N + 2e-3)
    # standard error of a cycle mean of 50 samples over ~21 cycles
    expected = sigma / np.sqrt(FS / 4.0) / np.sqrt(rec.n_cycles)
    assert rec.lift_sigma_N == pytest.approx(expected, rel=0.5)
    truth = 0.3 + 0.2 * np.sin(2 * (rec.phase_bins_rad))
    # bin means of a sinusoid are attenuated by sinc(bin width) at harmonic 2
    att = np.sinc(2 / 16)
    pred = 0.3 + att * (truth - 0.3)
    assert np.max(np.abs(rec.lift_phase_N - pred) / rec.lift_phase_sigma_N) < 5
    assert rec.still_air is False


def test_dwell_records_needs_airspeed():
    t = np.arange(0, 1, 1 / FS)
    table = pd.DataFrame({"time_s": t, "lift_N": t, "thrust_N": t, "angle_rad": t})
    with pytest.raises(ValueError, match="no airspeed"):
        dwell_records(table, source="x.csv")
