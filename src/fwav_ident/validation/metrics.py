"""Measured-versus-predicted metrics shared by the validation comparisons.

Pure functions of arrays: no I/O. ``measured`` and ``predicted`` are in the same unit, and every
metric returns that unit unless its name says otherwise.
"""

from __future__ import annotations

import numpy as np


def _pair(measured, predicted) -> tuple[np.ndarray, np.ndarray]:
    m = np.asarray(measured, dtype=float)
    p = np.asarray(predicted, dtype=float)
    if m.shape != p.shape:
        raise ValueError(f"measured and predicted differ in shape: {m.shape} vs {p.shape}")
    ok = np.isfinite(m) & np.isfinite(p)
    return m[ok], p[ok]


def bias(measured, predicted) -> float:
    """Mean of ``predicted - measured`` over the finite pairs (NaN when there are none). [unit]"""
    m, p = _pair(measured, predicted)
    return float(np.mean(p - m)) if m.size else float("nan")


def rmse(measured, predicted) -> float:
    """Root-mean-square of ``predicted - measured``. [unit]"""
    m, p = _pair(measured, predicted)
    return float(np.sqrt(np.mean((p - m) ** 2))) if m.size else float("nan")


def nrmse(measured, predicted) -> float:
    """RMSE divided by the peak-to-peak range of ``measured``. [-]"""
    m, p = _pair(measured, predicted)
    if m.size == 0 or np.ptp(m) == 0:
        return float("nan")
    return float(np.sqrt(np.mean((p - m) ** 2)) / np.ptp(m))


def r_squared(measured, predicted) -> float:
    """Coefficient of determination ``1 - SS_res/SS_tot`` of ``predicted`` for ``measured``. [-]"""
    m, p = _pair(measured, predicted)
    if m.size < 2:
        return float("nan")
    ss_tot = float(np.sum((m - m.mean()) ** 2))
    return float(1.0 - np.sum((m - p) ** 2) / ss_tot) if ss_tot > 0 else float("nan")


def relative_error(measured, predicted) -> np.ndarray:
    """Element-wise ``(predicted - measured)/measured`` (NaN where ``measured`` is 0). [-]"""
    m = np.asarray(measured, dtype=float)
    p = np.asarray(predicted, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(m != 0, (p - m) / m, np.nan)


def align_cycle(reference: np.ndarray, other: np.ndarray) -> tuple[np.ndarray, int]:
    """Circularly shift one sampled cycle onto another (maximum cross-correlation).

    Parameters
    ----------
    reference, other : ndarray
        One period each, sampled at the same phases (equal lengths).

    Returns
    -------
    shifted : ndarray
        ``other`` rolled by ``shift`` samples.
    shift : int
        The roll applied (samples).

    Notes
    -----
    Measured and simulated plunge cycles start at arbitrary phases; the comparison of [Roberts2019]
    Fig. 19 is of the shape, so the phase origin is removed before computing errors.
    """
    a = np.asarray(reference, dtype=float) - np.mean(reference)
    b = np.asarray(other, dtype=float) - np.mean(other)
    if a.shape != b.shape:
        raise ValueError(f"cycles differ in length: {a.size} vs {b.size}")
    xcorr = np.fft.irfft(np.fft.rfft(a) * np.conj(np.fft.rfft(b)), a.size)
    shift = int(np.argmax(xcorr))
    return np.roll(np.asarray(other, dtype=float), shift), shift


def summary(measured, predicted) -> dict[str, float]:
    """``n``, ``bias``, ``rmse``, ``nrmse`` and ``r2`` of a comparison, as a JSON-ready dict."""
    m, p = _pair(measured, predicted)
    return {
        "n": int(m.size),
        "bias": bias(m, p),
        "rmse": rmse(m, p),
        "nrmse": nrmse(m, p),
        "r2": r_squared(m, p),
    }


def error_summary(measured, predicted) -> dict[str, float]:
    """``n``, ``bias``, ``rmse`` and ``mean_relative_error`` (of ``(p - m)/m``) of a comparison.

    For few points or a nearly constant measured quantity (lift per flight segment), where
    ``nrmse`` and ``r2`` of :func:`summary` are meaningless.
    """
    m, p = _pair(measured, predicted)
    rel = relative_error(m, p)
    return {"n": int(m.size), "bias": bias(m, p), "rmse": rmse(m, p),
            "mean_relative_error": float(np.nanmean(rel)) if np.isfinite(rel).any() else float("nan")}
