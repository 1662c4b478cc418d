"""Steady-cruise segment detection in flight-recorder logs, and harmonic (sine) fits of plunge.

A flight log is a long-format table (``time_s, signal, value``, docs/data-contract.md section 5) in which
each signal keeps its own clock. Segment detection puts the *state* signals (roll, pitch, heading,
climb) on a common grid, smooths them over a window longer than a flapping period (a flapping
vehicle's attitude oscillates at the flap frequency), and keeps the stretches where every available
state is inside its band for at least a minimum duration. Turns (heading rate out of band), banks,
climbs, dives and gusts (attitude or climb out of band) split or remove stretches.

References
----------
[Roberts2019] (Roberts et al.), section "Validation of system-level simulation": flight data are
"post-processed to isolate stable cruising flight data"; "test data containing significant turning,
weather-induced deflections, or other deviations from stable flight are removed".
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.optimize import minimize_scalar


@dataclass(frozen=True)
class SteadyBands:
    """Bands a steady-cruise stretch must stay inside (all SI).

    Parameters
    ----------
    max_abs_roll_rad : float
        Largest bank angle magnitude. [rad]
    pitch_min_rad, pitch_max_rad : float
        Pitch band. [rad]
    max_abs_heading_rate_rad_s : float
        Largest heading-rate magnitude (a turn exceeds it). [rad/s]
    max_abs_climb_m_s : float
        Largest climb-rate magnitude. [m/s]
    min_duration_s : float
        Shortest stretch kept. [s]
    smooth_s : float
        Moving-average window applied to the state signals before the bands. [s]
    edge_s : float
        Time removed at each end of a stretch (transients next to a manoeuvre). [s]
    grid_Hz : float
        Rate of the common grid the state signals are interpolated onto. [Hz]
    """

    max_abs_roll_rad: float = 0.15
    pitch_min_rad: float = -0.3
    pitch_max_rad: float = 0.7
    max_abs_heading_rate_rad_s: float = 0.15
    max_abs_climb_m_s: float = 0.6
    min_duration_s: float = 5.0
    smooth_s: float = 1.0
    edge_s: float = 0.5
    grid_Hz: float = 20.0


@dataclass
class SegmentSearch:
    """Result of :func:`find_steady_segments`."""

    segments: list[tuple[float, float]]
    checked: list[str] = field(default_factory=list)  # state signals whose band was applied
    unchecked: list[str] = field(default_factory=list)  # bands not applied (signal absent)


@dataclass(frozen=True)
class HarmonicFit:
    """Periodic fit ``y(t) = c + sum_k a_k cos(2 pi k f t) + b_k sin(2 pi k f t)``.

    Attributes
    ----------
    frequency_Hz : float
        Fundamental frequency. [Hz]
    amplitude : float
        Half the peak-to-peak of the fitted waveform (the sine amplitude for a pure sine). [unit of y]
    mean : float
        Mid-point of the fitted waveform's extremes, ``(max + min)/2``. [unit of y]
    rms_residual : float
        Root-mean-square residual of the fit. [unit of y]
    coefficients : ndarray
        ``[c, a_1, b_1, ..., a_n, b_n]``.
    t0_s : float
        Time origin of the phase (the first sample). [s]
    """

    frequency_Hz: float
    amplitude: float
    mean: float
    rms_residual: float
    coefficients: np.ndarray
    t0_s: float

    def waveform(self, phase: np.ndarray) -> np.ndarray:
        """The fitted waveform at cycle phase ``phase`` in [0, 1) from ``t0_s``. [unit of y]"""
        return _harmonic_eval(np.asarray(phase, dtype=float), self.coefficients)


def signal_series(table: pd.DataFrame, name: str) -> tuple[np.ndarray, np.ndarray] | None:
    """Time and value arrays of one signal of a long-format flight table, sorted by time.

    Returns ``None`` when the signal has no finite sample.
    """
    rows = table[table["signal"] == name]
    t = rows["time_s"].to_numpy(dtype=float)
    y = rows["value"].to_numpy(dtype=float)
    ok = np.isfinite(t) & np.isfinite(y)
    if not ok.any():
        return None
    order = np.argsort(t[ok], kind="stable")
    return t[ok][order], y[ok][order]


def split_signals(table: pd.DataFrame) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """All signals of a long-format flight table as ``{name: (time_s, value)}``, sorted by time,
    non-finite samples dropped (one pass over the table)."""
    out = {}
    for name, rows in table.groupby("signal", sort=False, observed=True):
        t = rows["time_s"].to_numpy(dtype=float)
        y = rows["value"].to_numpy(dtype=float)
        ok = np.isfinite(t) & np.isfinite(y)
        if ok.any():
            order = np.argsort(t[ok], kind="stable")
            out[str(name)] = (t[ok][order], y[ok][order])
    return out


def moving_mean(y: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average over ``n`` samples, NaN-aware (NaN where the window holds none)."""
    if n <= 1:
        return np.asarray(y, dtype=float)
    y = np.asarray(y, dtype=float)
    good = np.isfinite(y)
    kernel = np.ones(int(n))
    # zero padding keeps the output as long as y also when y is shorter than the window
    # (np.convolve's "same" returns the longer of the two lengths)
    pad = np.zeros(int(n))
    m = slice(int(n), int(n) + y.size)
    s = np.convolve(np.concatenate([pad, np.where(good, y, 0.0), pad]), kernel, mode="same")[m]
    c = np.convolve(np.concatenate([pad, good.astype(float), pad]), kernel, mode="same")[m]
    with np.errstate(invalid="ignore", divide="ignore"):
        out = s / c
    out[c < 0.5 * n] = np.nan
    return out


def on_grid(t: np.ndarray, y: np.ndarray, grid: np.ndarray, max_gap_s: float) -> np.ndarray:
    """Linear interpolation onto ``grid``; NaN outside the samples and inside gaps > ``max_gap_s``."""
    out = np.interp(grid, t, y, left=np.nan, right=np.nan)
    if t.size > 1:
        idx = np.clip(np.searchsorted(t, grid), 1, t.size - 1)
        gap = t[idx] - t[idx - 1]
        out[gap > max_gap_s] = np.nan
    return out


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges ``[i0, i1)`` where ``mask`` is True."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.diff(m.astype(int))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def find_steady_segments(table: pd.DataFrame | dict, bands: SteadyBands) -> SegmentSearch:
    """Steady-cruise stretches of a long-format flight table.

    Parameters
    ----------
    table : DataFrame or dict
        Long format, columns ``time_s, signal, value`` with canonical signal names, or its
        :func:`split_signals` dict. [SI]
    bands : SteadyBands
        Bands and durations.

    Returns
    -------
    SegmentSearch
        ``segments`` as ``(t_start_s, t_end_s)``; ``checked``/``unchecked`` name the criteria that
        were (not) applied because their signal was (not) present.

    Notes
    -----
    Criteria: ``|roll| <= max_abs_roll_rad``; ``pitch_min_rad <= pitch <= pitch_max_rad``;
    ``|d heading/dt| <= max_abs_heading_rate_rad_s`` (heading, else yaw, unwrapped); ``|climb| <=
    max_abs_climb_m_s`` (climb, else the derivative of altitude). Each state is smoothed by a
    centred moving average of ``smooth_s`` first; a rate is the derivative of the smoothed signal,
    smoothed again. A criterion whose signal is absent is not applied
    and is listed in ``unchecked``; when no criterion can be applied the span covered by the
    remaining signals is returned as one segment. Grid points without data fail every applied
    criterion, so a data gap splits a segment.
    """
    series = split_signals(table) if isinstance(table, pd.DataFrame) else table
    if not series:
        return SegmentSearch([], [], ["roll", "pitch", "heading_rate", "climb"])
    t_lo = min(v[0][0] for v in series.values())
    t_hi = max(v[0][-1] for v in series.values())
    dt = 1.0 / bands.grid_Hz
    grid = np.arange(t_lo, t_hi + 0.5 * dt, dt)
    n_smooth = max(1, int(round(bands.smooth_s * bands.grid_Hz)))
    max_gap = max(1.0, 2.0 * bands.smooth_s)

    def state(name: str, derivative: bool = False, wraps: bool = False) -> np.ndarray | None:
        if name not in series:
            return None
        t, y = series[name]
        if wraps:
            y = np.unwrap(y)
        smooth = moving_mean(on_grid(t, y, grid, max_gap), n_smooth)
        if not derivative:
            return smooth
        # Rate of the smoothed signal, smoothed again: differentiating raw samples would amplify
        # sensor noise and clock jitter by 1/dt.
        return moving_mean(np.gradient(smooth, dt), n_smooth)

    criteria: list[tuple[str, np.ndarray | None, float, float]] = [
        ("roll", state("roll_rad"), -bands.max_abs_roll_rad, bands.max_abs_roll_rad),
        ("pitch", state("pitch_rad"), bands.pitch_min_rad, bands.pitch_max_rad),
    ]
    rate = state("heading_rad", derivative=True, wraps=True)
    if rate is None:
        rate = state("yaw_rad", derivative=True, wraps=True)
    criteria.append(("heading_rate", rate, -bands.max_abs_heading_rate_rad_s, bands.max_abs_heading_rate_rad_s))
    climb = state("climb_m_s")
    if climb is None:
        climb = state("altitude_m", derivative=True)
    criteria.append(("climb", climb, -bands.max_abs_climb_m_s, bands.max_abs_climb_m_s))

    mask = np.ones(grid.size, dtype=bool)
    checked, unchecked = [], []
    for name, values, lo, hi in criteria:
        if values is None:
            unchecked.append(name)
            continue
        checked.append(name)
        with np.errstate(invalid="ignore"):
            mask &= np.isfinite(values) & (values >= lo) & (values <= hi)

    segments = []
    for i0, i1 in _runs(mask):
        t0 = grid[i0] + bands.edge_s
        t1 = grid[i1 - 1] - bands.edge_s
        if t1 - t0 >= bands.min_duration_s - 1e-9:
            segments.append((float(t0), float(t1)))
    return SegmentSearch(segments, checked, unchecked)


def _design(phase: np.ndarray, n_harmonics: int) -> np.ndarray:
    cols = [np.ones_like(phase)]
    for k in range(1, n_harmonics + 1):
        cols += [np.cos(2 * np.pi * k * phase), np.sin(2 * np.pi * k * phase)]
    return np.column_stack(cols)


def _harmonic_eval(phase: np.ndarray, coef: np.ndarray) -> np.ndarray:
    return _design(phase, (coef.size - 1) // 2) @ coef


def _lstsq(t: np.ndarray, y: np.ndarray, f: float, n_harmonics: int) -> tuple[np.ndarray, float]:
    X = _design(f * t, n_harmonics)
    # Normal equations: the trigonometric columns are nearly orthogonal over many cycles, so the
    # small Gram matrix is well conditioned and this is ~50x faster than an SVD of the tall X.
    coef = np.linalg.solve(X.T @ X, X.T @ y)
    r = y - X @ coef
    return coef, float(np.mean(r * r))


def spectral_peak(t: np.ndarray, y: np.ndarray, f_min: float, f_max: float) -> float:
    """Frequency of the largest spectral peak in ``[f_min, f_max]`` (Hann window, zero padding,
    parabolic interpolation), after resampling onto a uniform grid at the median sample interval. [Hz]
    """
    dt = float(np.median(np.diff(t)))
    tu = np.arange(t[0], t[-1], dt)
    yu = np.interp(tu, t, y)
    yu = (yu - yu.mean()) * np.hanning(yu.size)
    n = int(2 ** np.ceil(np.log2(8 * yu.size)))
    spec = np.abs(np.fft.rfft(yu, n))
    freq = np.fft.rfftfreq(n, dt)
    band = np.flatnonzero((freq >= f_min) & (freq <= min(f_max, 0.5 / dt)))
    if band.size == 0:
        raise ValueError(f"no spectral line between {f_min} and {f_max} Hz at sample interval {dt:g} s")
    k = band[np.argmax(spec[band])]
    if 0 < k < spec.size - 1:
        a, b, c = np.log(spec[k - 1 : k + 2] + 1e-300)
        denom = a - 2 * b + c
        shift = 0.5 * (a - c) / denom if denom != 0 else 0.0
        return float(freq[k] + np.clip(shift, -0.5, 0.5) * (freq[1] - freq[0]))
    return float(freq[k])


def fit_periodic(
    t: np.ndarray,
    y: np.ndarray,
    *,
    f_min: float = 0.5,
    f_max: float = 30.0,
    n_harmonics: int = 3,
    f_guess: float | None = None,
) -> HarmonicFit:
    """Fit a periodic signal (a wing's plunge angle) with a few harmonics at its spectral peak.

    Parameters
    ----------
    t : array_like
        Sample times (need not be uniform). [s]
    y : array_like
        Signal. [any unit, e.g. rad]
    f_min, f_max : float
        Search band of the fundamental. [Hz]
    n_harmonics : int
        Harmonics in the waveform (1 = pure sine).
    f_guess : float, optional
        Start frequency (e.g. the commanded flap frequency); default: the spectral peak. [Hz]

    Returns
    -------
    HarmonicFit

    Notes
    -----
    The fundamental is located by the periodogram and refined by minimising the least-squares
    residual of the harmonic model over a bracket of two frequency bins; the linear coefficients are
    solved exactly at each trial frequency. Amplitude is half the peak-to-peak of the *fitted*
    waveform, which is unbiased by white measurement noise (the raw max − min is not) and still
    follows a non-sinusoidal stroke up to ``n_harmonics``.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.size < 4 * (2 * n_harmonics + 1):
        raise ValueError(f"too few samples for a periodic fit: {t.size} (need {4 * (2 * n_harmonics + 1)})")
    t0 = float(t[0])
    tr = t - t0
    duration = float(tr[-1])
    f0 = f_guess if f_guess is not None else spectral_peak(t, y, f_min, f_max)
    df = 2.0 / max(duration, 1e-9)
    lo, hi = max(f_min, f0 - df), min(f_max, f0 + df)
    res = minimize_scalar(lambda f: _lstsq(tr, y, f, n_harmonics)[1], bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-6 * f0})
    f = float(res.x)
    coef, mse = _lstsq(tr, y, f, n_harmonics)
    wave = _harmonic_eval(np.linspace(0.0, 1.0, 721), coef)
    return HarmonicFit(
        frequency_Hz=f,
        amplitude=float(0.5 * (wave.max() - wave.min())),
        mean=float(0.5 * (wave.max() + wave.min())),
        rms_residual=float(np.sqrt(mse)),
        coefficients=coef,
        t0_s=t0,
    )
