"""Savitzky–Golay derivatives of uniformly sampled signals (docs/equations.md section 2.2).

The geartrain fit differentiates the wing-root encoder angle twice; quantisation noise of a
12-bit encoder makes plain finite differences useless, a local polynomial fit over about a third
of the shortest drive period removes it ([Roberts2019, sec. Actuator model], ref. 33: Savitzky &
Golay,
Anal. Chem. 36 (1964) 1627).
"""

from __future__ import annotations

import numpy as np
from scipy.signal import savgol_filter

#: Modes of :func:`scipy.signal.savgol_filter` accepted here. ``wrap`` is left out on purpose:
#: a sweep is not periodic over the log (docs/equations.md section 2.2).
MODES: tuple[str, ...] = ("interp", "mirror", "nearest", "constant")


def default_window(fs, f_max_Hz, fraction=1.0 / 3.0):
    """Odd window length of about ``fraction`` of the shortest period.

    Parameters
    ----------
    fs : float
        Sample rate. [Hz]
    f_max_Hz : float
        Highest signal frequency of interest (the top of the drive sweep). [Hz]
    fraction : float, optional
        Window duration as a fraction of ``1/f_max_Hz``; docs/equations.md section 2.2 recommends
        0.3–0.4.
        [-]

    Returns
    -------
    int
        Odd window length in samples, at least 7 (enough for polyorder 4 with margin).

    Notes
    -----
    At 500 Hz and 4 Hz this gives 43 samples (0.086 s); at 1 kHz, 83.

    Raises
    ------
    ValueError
        If ``fs``, ``f_max_Hz`` or ``fraction`` is not positive and finite.
    """
    for name, v in (("fs", fs), ("f_max_Hz", f_max_Hz), ("fraction", fraction)):
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"default_window: {name} must be positive and finite, got {v!r}")
    n = int(round(fraction * fs / f_max_Hz))
    n = max(n, 7)
    return n if n % 2 == 1 else n + 1


def _resolve_window(fs, window_s, window):
    if window is not None and window_s is not None:
        raise ValueError("savgol_derivative: give window (samples) or window_s (seconds), not both")
    if window is None:
        if window_s is None:
            raise ValueError("savgol_derivative: a window is required (window or window_s)")
        if not np.isfinite(window_s) or window_s <= 0:
            raise ValueError(f"savgol_derivative: window_s must be positive, got {window_s!r}")
        window = int(round(window_s * fs))
        if window % 2 == 0:
            window += 1
    if int(window) != window or window < 1:
        raise ValueError(f"savgol_derivative: window must be a positive integer, got {window!r}")
    window = int(window)
    if window % 2 == 0:
        raise ValueError(f"savgol_derivative: window must be odd, got {window}")
    return window


def savgol_derivative(x, fs, deriv, window_s=None, window=None, polyorder=4, mode="interp"):
    """Smoothed derivative of a uniformly sampled signal by a Savitzky–Golay filter.

    Parameters
    ----------
    x : array_like
        Signal samples, uniformly spaced in time (1-D).
    fs : float
        Sample rate. [Hz]
    deriv : int
        Order of the derivative (0 smooths only). The output unit is the unit of ``x`` per
        ``s**deriv`` (rad -> rad/s^2 for ``deriv=2``).
    window_s : float, optional
        Window duration; rounded to the nearest odd number of samples. [s]
    window : int, optional
        Window length in samples; must be odd. Give exactly one of ``window`` and ``window_s``.
    polyorder : int, optional
        Order of the local polynomial; must be below the window length and at least ``deriv``.
    mode : {"interp", "mirror", "nearest", "constant"}, optional
        Edge handling of :func:`scipy.signal.savgol_filter`. ``interp`` fits the last window's
        polynomial to the edge samples; edge values are less accurate in every mode, so callers
        trim half a window at each end.

    Returns
    -------
    numpy.ndarray
        The derivative, same length as ``x``.

    Raises
    ------
    ValueError
        For a non-1-D or non-finite signal, a bad sample rate, an even or too short window
        (``polyorder >= window`` or, with ``interp``, a window longer than the signal), a bad
        derivative order or an unknown mode; the message names the value found and the one
        expected.

    Notes
    -----
    ``delta = 1/fs`` scales the derivative to physical units (docs/equations.md section 2.2).
    Non-uniform
    sampling must be resampled first: the filter assumes a constant step.

    References
    ----------
    A. Savitzky, M. J. E. Golay, Anal. Chem. 36 (1964) 1627; scipy.signal.savgol_filter.
    """
    arr = np.asarray(x, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"savgol_derivative: expected a 1-D signal, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"savgol_derivative: signal holds {int(np.sum(~np.isfinite(arr)))} "
                         "non-finite samples; expected finite values")
    if not np.isfinite(fs) or fs <= 0:
        raise ValueError(f"savgol_derivative: fs must be positive and finite, got {fs!r}")
    if int(deriv) != deriv or deriv < 0:
        raise ValueError(f"savgol_derivative: deriv must be a non-negative integer, got {deriv!r}")
    if mode not in MODES:
        raise ValueError(f"savgol_derivative: mode {mode!r} not supported, expected one of {MODES}")
    win = _resolve_window(fs, window_s, window)
    if int(polyorder) != polyorder or polyorder < deriv:
        raise ValueError(f"savgol_derivative: polyorder must be an integer >= deriv ({deriv}), "
                         f"got {polyorder!r}")
    if polyorder >= win:
        raise ValueError(f"savgol_derivative: polyorder {polyorder} must be below the window "
                         f"length {win}")
    if mode == "interp" and win > arr.size:
        raise ValueError(f"savgol_derivative: window {win} samples is longer than the signal "
                         f"({arr.size} samples); expected window <= signal length")
    return savgol_filter(arr, window_length=win, polyorder=int(polyorder), deriv=int(deriv),
                         delta=1.0 / fs, mode=mode)
