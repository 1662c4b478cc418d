"""Sine fits at a known frequency, and the dwells of a stepped-frequency sweep.

A constant-current drive-line sweep ([ISMA2018, sec. 2.2.2]) holds each drive frequency for a
dwell. Each dwell is reduced to the steady amplitude and phase of the current and of the stroke
angle by linear least squares on ``[sin, cos, 1]`` over the steady part of the dwell (the start is
discarded so that the transient from the previous dwell has decayed).

Dwells are found, in order of preference, from the ``drive_frequency_Hz`` column (a new dwell
wherever its value changes), from the sidecar's ``excitation.dwell_s`` (fixed-length dwells from
the start of the log, the frequency of each estimated from the current), or by detection (the
frequency of the current estimated in short windows, consecutive windows of equal frequency
merged).

References
----------
[ISMA2018, sec. 2.2.1] ("these inputs are then fitted with a sine function") and Fig. 6.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import minimize_scalar

#: Mechanical stroke limit of the rig ([ISMA2018, sec. 2.1.1]). [rad]
STROKE_LIMIT_RAD = np.pi / 2


@dataclass(frozen=True)
class SineFit:
    """Result of :func:`fit_sine`: ``y ~ amplitude*sin(2 pi f (t - t_ref) + phase) + offset``."""

    amplitude: float
    phase_rad: float
    offset: float
    rms_residual: float
    n_samples: int


def fit_sine(time_s, y, frequency_Hz, *, t_ref=None) -> SineFit:
    """Least-squares sine of known frequency (amplitude, phase, offset).

    Parameters
    ----------
    time_s : array_like
        Sample times (need not be uniform: jitter and dropped samples are fine). [s]
    y : array_like
        Signal samples. [any unit]
    frequency_Hz : float
        Known frequency. [Hz]
    t_ref : float, optional
        Time origin of the phase; default ``time_s[0]``. [s]

    Returns
    -------
    SineFit
        Amplitude [unit of y] (non-negative), phase [rad] in ``(-pi, pi]``, offset, RMS residual.

    Raises
    ------
    ValueError
        With fewer than 4 finite samples.
    """
    t = np.asarray(time_s, dtype=float)
    v = np.asarray(y, dtype=float)
    ok = np.isfinite(t) & np.isfinite(v)
    t, v = t[ok], v[ok]
    if t.size < 4:
        raise ValueError(f"sine fit at {frequency_Hz:g} Hz needs at least 4 finite samples, got {t.size}")
    t0 = t[0] if t_ref is None else float(t_ref)
    arg = 2.0 * np.pi * frequency_Hz * (t - t0)
    A = np.column_stack([np.sin(arg), np.cos(arg), np.ones_like(arg)])
    coef, *_ = np.linalg.lstsq(A, v, rcond=None)
    res = v - A @ coef
    return SineFit(amplitude=float(np.hypot(coef[0], coef[1])),
                   phase_rad=float(np.arctan2(coef[1], coef[0])), offset=float(coef[2]),
                   rms_residual=float(np.sqrt(np.mean(res**2))), n_samples=int(t.size))


def estimate_frequency(time_s, y, *, f_min=1.0, f_max=None) -> float:
    """Frequency of the dominant sinusoid of ``y`` (FFT peak refined by least squares). [Hz]

    Parameters
    ----------
    time_s, y : array_like
        Samples (non-uniform times allowed; the FFT uses linear interpolation onto a grid).
    f_min, f_max : float, optional
        Search band [Hz]; default up to the Nyquist frequency of the median step.

    Returns
    -------
    float
        The frequency minimising the residual of a sine fit near the FFT peak. [Hz]
    """
    t = np.asarray(time_s, dtype=float)
    v = np.asarray(y, dtype=float)
    dt = float(np.median(np.diff(t)))
    grid = np.arange(t[0], t[-1], dt)
    vg = np.interp(grid, t, v)
    vg = vg - vg.mean()
    nfft = 8 * grid.size
    spec = np.abs(np.fft.rfft(vg * np.hanning(grid.size), nfft))
    freq = np.fft.rfftfreq(nfft, dt)
    band = (freq >= f_min) & (freq <= (f_max if f_max else 0.5 / dt))
    f_peak = float(freq[band][np.argmax(spec[band])])
    width = 1.0 / (t[-1] - t[0])
    res = minimize_scalar(lambda f: fit_sine(t, v, f).rms_residual,
                          bounds=(max(f_peak - width, f_min), f_peak + width), method="bounded",
                          options={"xatol": 1e-6 * f_peak})
    return float(res.x)


def dwells_from_column(time_s, drive_frequency_Hz) -> list[tuple[int, int, float]]:
    """Dwells as ``(start, stop, frequency_Hz)`` index ranges where the commanded frequency is constant.

    Parameters
    ----------
    time_s : array_like
        Sample times. [s]
    drive_frequency_Hz : array_like
        Commanded drive frequency per sample (NaN samples are skipped). [Hz]
    """
    f = np.asarray(drive_frequency_Hz, dtype=float)
    n = f.size
    change = np.flatnonzero(np.abs(np.diff(f)) > 1e-9 * np.nanmax(np.abs(f)) + 1e-12) + 1
    edges = np.concatenate([[0], change, [n]])
    out = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        fv = f[a:b]
        fv = fv[np.isfinite(fv)]
        if fv.size and fv[0] > 0:
            out.append((int(a), int(b), float(np.median(fv))))
    return out


def dwells_from_length(time_s, current_A, dwell_s) -> list[tuple[int, int, float]]:
    """Fixed-length dwells from the start of the log, each frequency estimated from the current.

    Parameters
    ----------
    time_s : array_like
        Sample times. [s]
    current_A : array_like
        Motor current. [A]
    dwell_s : float
        Dwell length. [s]
    """
    t = np.asarray(time_s, dtype=float)
    i = np.asarray(current_A, dtype=float)
    k = np.floor((t - t[0]) / dwell_s + 1e-9).astype(int)
    out = []
    for j in np.unique(k):
        idx = np.flatnonzero(k == j)
        if idx.size < 16 or t[idx[-1]] - t[idx[0]] < 0.5 * dwell_s:
            continue
        mid = idx[idx.size // 2:]
        out.append((int(idx[0]), int(idx[-1] + 1), estimate_frequency(t[mid], i[mid])))
    return out


def detect_dwells(time_s, current_A, *, window_s=0.25, rel_tol=0.01) -> list[tuple[int, int, float]]:
    """Dwells found from the current alone (windowed frequency estimates, equal ones merged).

    Parameters
    ----------
    time_s, current_A : array_like
        Samples. [s], [A]
    window_s : float, optional
        Window length of the frequency estimates. [s]
    rel_tol : float, optional
        Relative frequency difference that starts a new dwell. [-]
    """
    t = np.asarray(time_s, dtype=float)
    i = np.asarray(current_A, dtype=float)
    starts = np.arange(t[0], t[-1] - window_s, window_s)
    est = []
    for s in starts:
        idx = np.flatnonzero((t >= s) & (t < s + window_s))
        est.append((idx, estimate_frequency(t[idx], i[idx]) if idx.size > 16 else np.nan))
    out: list[tuple[int, int, float]] = []
    cur: list = []
    for idx, f in est:
        if cur and np.isfinite(f) and abs(f - cur[-1][1]) <= rel_tol * f:
            cur.append((idx, f))
            continue
        if len(cur) >= 2:
            out.append((int(cur[0][0][0]), int(cur[-1][0][-1] + 1), float(np.median([c[1] for c in cur]))))
        cur = [(idx, f)] if np.isfinite(f) else []
    if len(cur) >= 2:
        out.append((int(cur[0][0][0]), int(cur[-1][0][-1] + 1), float(np.median([c[1] for c in cur]))))
    return out


def find_dwells(table: pd.DataFrame, *, dwell_s=None) -> tuple[list[tuple[int, int, float]], str]:
    """Dwells of a sweep table and how they were found (``column``, ``dwell_s`` or ``detected``)."""
    t = table["time_s"].to_numpy(dtype=float)
    if "drive_frequency_Hz" in table.columns and table["drive_frequency_Hz"].notna().any():
        return dwells_from_column(t, table["drive_frequency_Hz"].to_numpy(dtype=float)), "column"
    i = table["current_A"].to_numpy(dtype=float)
    if dwell_s:
        return dwells_from_length(t, i, float(dwell_s)), "dwell_s"
    return detect_dwells(t, i), "detected"


def dwell_sine_fits(table: pd.DataFrame, *, dwell_s=None, settle_fraction=0.5, min_cycles=5,
                    limit_fraction=0.9, stroke_limit_rad=STROKE_LIMIT_RAD) -> pd.DataFrame:
    """Steady amplitude and phase of current and stroke angle for every dwell of a sweep.

    Parameters
    ----------
    table : pandas.DataFrame
        Canonical table with ``time_s``, ``current_A``, ``angle_rad`` and optionally
        ``drive_frequency_Hz`` and ``voltage_V``.
    dwell_s : float, optional
        Dwell length from the sidecar (used when there is no frequency column). [s]
    settle_fraction : float, optional
        Fraction of each dwell discarded at its start as transient. [-]
    min_cycles : float, optional
        Dwells whose steady part holds fewer drive periods are dropped. [-]
    limit_fraction : float, optional
        Amplitudes above ``limit_fraction*stroke_limit_rad`` are flagged ``near_limit``. [-]
    stroke_limit_rad : float, optional
        Mechanical stroke limit. [rad]

    Returns
    -------
    pandas.DataFrame
        One row per dwell: ``frequency_Hz, t_start_s, t_end_s, n_samples, current_amplitude_A,
        amplitude_rad, phase_lag_rad`` (stroke lag behind current, wrapped to ``(-pi/2, 3pi/2]``),
        ``angle_offset_rad, angle_rms_residual_rad, current_rms_residual_A, near_limit`` and
        ``voltage_amplitude_V`` when the table has voltage; attribute ``attrs["segmentation"]``.
    """
    dwells, how = find_dwells(table, dwell_s=dwell_s)
    t_all = table["time_s"].to_numpy(dtype=float)
    cols = {c: table[c].to_numpy(dtype=float) for c in ("current_A", "angle_rad", "voltage_V")
            if c in table.columns}
    rows = []
    for a, b, f in dwells:
        t = t_all[a:b]
        t_start = t[0] + settle_fraction * (t[-1] - t[0])
        keep = t >= t_start
        if (t[-1] - t_start) * f < min_cycles:
            continue
        ts = t[keep]
        fi = fit_sine(ts, cols["current_A"][a:b][keep], f, t_ref=ts[0])
        fa = fit_sine(ts, cols["angle_rad"][a:b][keep], f, t_ref=ts[0])
        lag = np.mod(fi.phase_rad - fa.phase_rad + np.pi / 2, 2 * np.pi) - np.pi / 2
        row = {"frequency_Hz": f, "t_start_s": float(ts[0]), "t_end_s": float(ts[-1]),
               "n_samples": fa.n_samples, "current_amplitude_A": fi.amplitude,
               "amplitude_rad": fa.amplitude, "phase_lag_rad": float(lag),
               "angle_offset_rad": fa.offset, "angle_rms_residual_rad": fa.rms_residual,
               "current_rms_residual_A": fi.rms_residual,
               "near_limit": bool(fa.amplitude + abs(fa.offset) > limit_fraction * stroke_limit_rad)}
        if "voltage_V" in cols:
            row["voltage_amplitude_V"] = fit_sine(ts, cols["voltage_V"][a:b][keep], f).amplitude
        rows.append(row)
    out = pd.DataFrame(rows)
    out.attrs["segmentation"] = how
    return out
