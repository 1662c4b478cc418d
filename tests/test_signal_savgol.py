"""Savitzky–Golay derivatives against closed forms and quantised encoder data (docs/equations.md
section 2.2)."""

from __future__ import annotations

import numpy as np
import pytest

from fwav_ident.signal.savgol import default_window, savgol_derivative

COUNTS_PER_REV = 4096
AMPLITUDE_RAD = np.deg2rad(25.0)


def _sine(f_hz, fs, duration=5.0, amplitude=AMPLITUDE_RAD):
    t = np.arange(0.0, duration, 1.0 / fs)
    w = 2.0 * np.pi * f_hz
    return t, amplitude * np.sin(w * t), -(w**2) * amplitude * np.sin(w * t)


def _quantise(phi):
    step = 2.0 * np.pi / COUNTS_PER_REV
    return np.round(phi / step) * step


def _rel_rms(estimate, truth, window):
    inner = slice(window // 2, -(window // 2))
    err = estimate[inner] - truth[inner]
    return float(np.sqrt(np.mean(err**2)) / np.sqrt(np.mean(truth[inner] ** 2)))


@pytest.mark.parametrize("f_hz", [1.0, 2.0, 4.0])
def test_second_derivative_of_exact_sine(f_hz):
    fs = 500.0
    _, phi, acc = _sine(f_hz, fs)
    win = default_window(fs, 4.0)
    est = savgol_derivative(phi, fs, deriv=2, window=win)
    # polyorder 4 over a third of the shortest period: truncation error below 0.25 % at the top
    # frequency (measured 0.17 %), smaller below
    assert _rel_rms(est, acc, win) < 2.5e-3


def test_truncation_error_scales_with_fourth_power_of_frequency():
    fs = 500.0
    win = default_window(fs, 4.0)
    errs = []
    for f_hz in (2.0, 4.0):
        _, phi, acc = _sine(f_hz, fs)
        errs.append(_rel_rms(savgol_derivative(phi, fs, 2, window=win), acc, win))
    # the leading error term of an order-4 second-derivative filter is O((omega*T)^4)
    assert 12.0 < errs[1] / errs[0] < 20.0


def test_first_derivative_units_follow_delta():
    fs = 200.0
    t = np.arange(0.0, 2.0, 1.0 / fs)
    x = 3.0 * t**2  # derivative 6 t, exact for a polynomial of order <= polyorder
    est = savgol_derivative(x, fs, deriv=1, window=21, polyorder=4)
    np.testing.assert_allclose(est, 6.0 * t, rtol=0, atol=1e-9)


def test_window_seconds_rounds_to_odd_samples():
    fs = 500.0
    _, phi, _ = _sine(2.0, fs)
    a = savgol_derivative(phi, fs, 2, window_s=0.1)  # 50 samples -> 51
    b = savgol_derivative(phi, fs, 2, window=51)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    "f_hz",
    [
        pytest.param(1.0, marks=pytest.mark.xfail(
            strict=True,
            reason="docs/equations.md section 2.2 claims 0.2-1 % at 1 Hz with window 101-151; "
                   "measured 3.4 % "
                   "(101) and 1.4 % (151) for a 25 deg sine at 1 kHz, 12-bit")),
        2.0,
        4.0,
    ],
)
def test_quantised_encoder_best_error_below_one_percent(f_hz):
    """docs/equations.md section 2.2: +-25 deg sine, 1 kHz, 12 bit: best error 0.2-1 % for windows
    101-151."""
    fs = 1000.0
    _, phi, acc = _sine(f_hz, fs)
    q = _quantise(phi)
    errors = [_rel_rms(savgol_derivative(q, fs, 2, window=w), acc, w) for w in (101, 151)]
    assert min(errors) < 0.01


def test_quantised_encoder_at_4hz_window_101_beats_151():
    fs = 1000.0
    _, phi, acc = _sine(4.0, fs)
    q = _quantise(phi)
    e101 = _rel_rms(savgol_derivative(q, fs, 2, window=101), acc, 101)
    e151 = _rel_rms(savgol_derivative(q, fs, 2, window=151), acc, 151)
    assert e101 < e151
    assert e101 < 0.01


def test_default_window_is_a_third_of_the_shortest_period():
    assert default_window(1000.0, 4.0) == 83
    assert default_window(500.0, 4.0) == 43
    assert default_window(500.0, 4.0, fraction=0.4) == 51
    assert default_window(100.0, 50.0) == 7  # floor for polyorder 4


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"window": 40}, "odd"),
        ({"window": 5, "polyorder": 5}, "below the window"),
        ({"window": 11, "polyorder": 1}, "polyorder must be an integer >= deriv"),
        ({"window": 11, "mode": "wrap"}, "not supported"),
        ({}, "window is required"),
        ({"window": 11, "window_s": 0.1}, "not both"),
        ({"window": 2001}, "longer than the signal"),
    ],
)
def test_invalid_arguments_are_named(kwargs, match):
    _, phi, _ = _sine(2.0, 500.0, duration=2.0)
    with pytest.raises(ValueError, match=match):
        savgol_derivative(phi, 500.0, 2, **kwargs)


def test_non_finite_signal_rejected():
    x = np.zeros(100)
    x[10] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        savgol_derivative(x, 100.0, 1, window=11)


def test_default_window_rejects_bad_input():
    with pytest.raises(ValueError, match="f_max_Hz"):
        default_window(500.0, 0.0)
