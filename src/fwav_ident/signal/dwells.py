"""Dwells of a wing-bench log: cycles, rests, rest-based tare and per-dwell reductions.

A wing-bench log (docs/data-contract.md section 6) holds a flapping wing pair on a load cell,
driven through a sequence of dwells (one frequency and amplitude each), every dwell framed by
rests of at least 2 s with the wing stopped. This module turns the canonical table
(``time_s, lift_N, thrust_N, angle_rad[, airspeed_m_s]``) into the per-dwell quantities the wing
fit uses:

- :func:`find_rests`: stretches where the plunge angle does not move;
- :func:`find_dwells`: cycles cut at the plunge angle's upward zero crossings (zero = the median
  angle of the moving stretch, so a stroke with a non-zero mean is cut at its centre), a dwell =
  a run of cycles whose frequency and amplitude stay within ``rel_tol`` (2 %) of the run's
  median, its first ``drop_cycles`` (2) cycles dropped as transient;
- :func:`tare_by_rests`: the load-cell zero (offset + slow drift) interpolated linearly between
  the rest means and subtracted (``stand.tare: rests``); taring a flapping dwell itself would
  remove its mean lift;
- :func:`dwell_records`: per dwell, the plunge fundamental (sine fit), the cycle-mean lift and
  thrust with their noise (standard error over cycles) and the lift ensemble-averaged over the
  plunge phase with its noise.

In a tunnel the stopped wing still carries a steady aerodynamic load, which the rest tare removes
with the drift; the record therefore also keeps the mean angle of the rests (``rest_angle_rad``)
so that a model can subtract the same stopped-wing load (see :mod:`fwav_ident.fitting.wing`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from fwav_ident.signal.sinefit import fit_sine

#: Default tolerance of a dwell: cycle frequency and amplitude within 2 % of the run's median.
DWELL_REL_TOL = 0.02
#: Cycles dropped at the start of each dwell (transient).
DROP_CYCLES = 2
#: A rest is at least this long (the contract asks >= 2 s; a little slack for edge trimming). [s]
MIN_REST_S = 1.5
#: Window over which the angle's range decides "stopped". [s]
REST_WINDOW_S = 0.25
#: Largest angle range within ``REST_WINDOW_S`` of a stopped wing. [rad]
REST_TOL_RAD = 0.01


@dataclass(frozen=True)
class Dwell:
    """One dwell found by :func:`find_dwells` (after dropping its transient cycles).

    Attributes
    ----------
    t_start_s, t_end_s : float
        First and last upward zero crossing of the kept cycles. [s]
    frequency_Hz : float
        Kept cycles divided by their duration. [Hz]
    amplitude_rad : float
        Median half peak-to-peak of the kept cycles. [rad]
    n_cycles : int
        Number of kept cycles.
    centre_rad : float
        The angle the cycles were cut at (median of the moving stretch). [rad]
    """

    t_start_s: float
    t_end_s: float
    frequency_Hz: float
    amplitude_rad: float
    n_cycles: int
    centre_rad: float = 0.0


@dataclass
class DwellRecord:
    """Per-dwell input of the wing fit (see :func:`dwell_records`).

    Attributes
    ----------
    airspeed_m_s, mount_angle_rad : float
        Free-stream speed (0 in still air) and mount (body) angle of the flapping axis. [m/s], [rad]
    frequency_Hz, amplitude_rad, phase_rad, mean_rad : float
        Plunge fundamental ``phi = mean + amplitude sin(2 pi f (t - t_start) + phase)``.
        [Hz], [rad], [rad], [rad]
    rest_angle_rad : float
        Mean plunge angle of the rests framing the dwell (where the wing was stopped). [rad]
    lift_N, thrust_N : float
        Cycle-mean lift (positive up) and thrust (positive forward) after the rest tare. [N]
    lift_sigma_N, thrust_sigma_N : float
        Standard errors of those means over the dwell's cycles. [N]
    phase_bins_rad : ndarray
        Centres of the plunge-phase bins, ``theta = 2 pi f (t - t_start) + phase`` mod 2 pi. [rad]
    lift_phase_N, lift_phase_sigma_N : ndarray
        Ensemble-averaged lift per phase bin and its standard error. [N]
    n_cycles : int
        Cycles averaged.
    t_start_s, t_end_s : float
        Span of the dwell in the log. [s]
    source : str
        Log (or run) the dwell came from.
    """

    airspeed_m_s: float
    mount_angle_rad: float
    frequency_Hz: float
    amplitude_rad: float
    phase_rad: float
    mean_rad: float
    rest_angle_rad: float
    lift_N: float
    thrust_N: float
    lift_sigma_N: float
    thrust_sigma_N: float
    phase_bins_rad: np.ndarray = field(repr=False)
    lift_phase_N: np.ndarray = field(repr=False)
    lift_phase_sigma_N: np.ndarray = field(repr=False)
    n_cycles: int = 0
    t_start_s: float = 0.0
    t_end_s: float = 0.0
    source: str = ""

    @property
    def still_air(self) -> bool:
        """True for a dwell without free stream (predicted, not fitted)."""
        return self.airspeed_m_s <= 0.0


def _as_arrays(time_s, y, name: str) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(time_s, dtype=float)
    v = np.asarray(y, dtype=float)
    if t.shape != v.shape or t.ndim != 1:
        raise ValueError(
            f"time_s and {name} must be 1-D of equal length, got {t.shape} and {v.shape}"
        )
    if t.size < 4 or not np.all(np.diff(t) > 0):
        raise ValueError("time_s must be strictly increasing with at least 4 samples")
    return t, v


def _moving_range(t: np.ndarray, v: np.ndarray, window_s: float) -> np.ndarray:
    """Range (max - min) of ``v`` over the centred window ``window_s`` at every sample."""
    dt = float(np.median(np.diff(t)))
    half = max(1, int(round(0.5 * window_s / dt)))
    s = pd.Series(v)
    w = 2 * half + 1
    hi = s.rolling(w, center=True, min_periods=1).max().to_numpy()
    lo = s.rolling(w, center=True, min_periods=1).min().to_numpy()
    return hi - lo


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Half-open index runs ``[i, j)`` where ``mask`` is true."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def find_rests(
    time_s,
    angle_rad,
    *,
    min_rest_s: float = MIN_REST_S,
    window_s: float = REST_WINDOW_S,
    tol_rad: float = REST_TOL_RAD,
) -> list[tuple[float, float]]:
    """Stretches where the wing is stopped (angle range below ``tol_rad`` for ``min_rest_s``).

    Parameters
    ----------
    time_s, angle_rad : array_like
        Sample times [s] and plunge angle [rad].
    min_rest_s : float
        Shortest rest kept. [s]
    window_s : float
        Window of the moving angle range. [s]
    tol_rad : float
        Largest angle range within the window of a stopped wing. [rad]

    Returns
    -------
    list of (float, float)
        Start and end time of each rest. [s]
    """
    t, a = _as_arrays(time_s, angle_rad, "angle_rad")
    still = _moving_range(t, a, window_s) < tol_rad
    out = []
    for i, j in _runs(still):
        if t[j - 1] - t[i] >= min_rest_s:
            out.append((float(t[i]), float(t[j - 1])))
    return out


def _cycles(t: np.ndarray, a: np.ndarray, centre: float, hyst: float):
    """Upward crossings of ``centre`` with hysteresis; return crossing times and amplitudes."""
    x = a - centre
    crossings = []
    armed = False
    for k in range(1, x.size):
        if x[k - 1] < -hyst:
            armed = True
        if armed and x[k - 1] < 0.0 <= x[k]:
            frac = -x[k - 1] / (x[k] - x[k - 1])
            crossings.append((k, t[k - 1] + frac * (t[k] - t[k - 1])))
            armed = False
    if len(crossings) < 2:
        return np.empty(0), np.empty(0)
    idx = np.array([c[0] for c in crossings])
    tc = np.array([c[1] for c in crossings])
    amp = np.array(
        [0.5 * (a[i:j].max() - a[i:j].min()) for i, j in zip(idx[:-1], idx[1:], strict=True)]
    )
    return tc, amp


def find_dwells(
    time_s,
    angle_rad,
    *,
    rel_tol: float = DWELL_REL_TOL,
    drop_cycles: int = DROP_CYCLES,
    min_cycles: int = 3,
    min_amplitude_rad: float = 0.02,
) -> list[Dwell]:
    """Dwells of a plunge-angle record (docs/data-contract.md section 6).

    Parameters
    ----------
    time_s, angle_rad : array_like
        Sample times [s] and plunge angle [rad].
    rel_tol : float
        Largest relative deviation of a cycle's frequency and amplitude from the median of the
        run it joins.
    drop_cycles : int
        Cycles dropped at the start of each run (transient).
    min_cycles : int
        Fewest kept cycles of a dwell.
    min_amplitude_rad : float
        Smallest half peak-to-peak of a moving stretch (below it the wing counts as stopped). [rad]

    Returns
    -------
    list of Dwell
        In time order; empty when the log has none.
    """
    t, a = _as_arrays(time_s, angle_rad, "angle_rad")
    still = _moving_range(t, a, REST_WINDOW_S) < REST_TOL_RAD
    dwells: list[Dwell] = []
    for i, j in _runs(~still):
        seg_a = a[i:j]
        if j - i < 8 or 0.5 * (seg_a.max() - seg_a.min()) < min_amplitude_rad:
            continue
        centre = float(np.median(seg_a))
        hyst = 0.25 * min_amplitude_rad
        tc, amp = _cycles(t[i:j], seg_a, centre, hyst)
        if tc.size < 2:
            continue
        period = np.diff(tc)
        groups: list[list[int]] = []
        for k in range(period.size):
            if groups:
                g = groups[-1]
                p0, a0 = np.median(period[g]), np.median(amp[g])
                if abs(period[k] / p0 - 1) <= rel_tol and abs(amp[k] / a0 - 1) <= rel_tol:
                    g.append(k)
                    continue
            groups.append([k])
        for g in groups:
            kept = g[drop_cycles:]
            if len(kept) < min_cycles:
                continue
            t0, t1 = float(tc[kept[0]]), float(tc[kept[-1] + 1])
            dwells.append(
                Dwell(
                    t_start_s=t0,
                    t_end_s=t1,
                    frequency_Hz=len(kept) / (t1 - t0),
                    amplitude_rad=float(np.median(amp[kept])),
                    n_cycles=len(kept),
                    centre_rad=centre,
                )
            )
    return dwells


def tare_by_rests(
    time_s, force_N, angle_rad, *, min_rest_s: float = MIN_REST_S, edge_fraction: float = 0.2
) -> np.ndarray:
    """Subtract the load-cell zero interpolated between the rests (``stand.tare: rests``).

    Parameters
    ----------
    time_s, force_N, angle_rad : array_like
        Sample times [s], load-cell force [N] and plunge angle [rad].
    min_rest_s : float
        Shortest rest used. [s]
    edge_fraction : float
        Fraction of each rest discarded at either end (the wing settling) before its mean.

    Returns
    -------
    ndarray
        ``force_N`` minus the zero, which is linear between rest centres and constant beyond the
        first and last rest. [N]

    Raises
    ------
    ValueError
        When the log has no rest of at least ``min_rest_s``.
    """
    t, f = _as_arrays(time_s, force_N, "force_N")
    rests = find_rests(t, angle_rad, min_rest_s=min_rest_s)
    if not rests:
        raise ValueError(
            f"no rest of at least {min_rest_s:g} s with the wing stopped: "
            "stand.tare 'rests' needs a rest before and after each dwell"
        )
    centres, zeros = [], []
    for r0, r1 in rests:
        d = (r1 - r0) * edge_fraction
        m = (t >= r0 + d) & (t <= r1 - d) & np.isfinite(f)
        centres.append(0.5 * (r0 + r1))
        zeros.append(float(np.mean(f[m])))
    return f - np.interp(t, centres, zeros)


def _rest_angle(t: np.ndarray, a: np.ndarray, rests, t0: float, t1: float) -> float:
    """Mean angle of the rests just before and after ``[t0, t1]`` (nearest one when only one)."""
    before = [r for r in rests if r[1] <= t0]
    after = [r for r in rests if r[0] >= t1]
    picked = ([before[-1]] if before else []) + ([after[0]] if after else [])
    if not picked:
        return float("nan")
    vals = [np.mean(a[(t >= r0) & (t <= r1)]) for r0, r1 in picked]
    return float(np.mean(vals))


def dwell_records(
    table: pd.DataFrame,
    *,
    airspeed_m_s: float | None = None,
    mount_angle_rad: float = 0.0,
    n_bins: int = 32,
    tare: bool = True,
    source: str = "",
    dwells: list[Dwell] | None = None,
    sigma_floor_N: float = 1e-4,
) -> list[DwellRecord]:
    """Reduce a canonical wing-bench table to one :class:`DwellRecord` per dwell.

    Parameters
    ----------
    table : DataFrame
        ``time_s, lift_N, thrust_N, angle_rad`` and optionally ``airspeed_m_s``.
    airspeed_m_s : float, optional
        Tunnel speed (the sidecar's ``stand.airspeed_m_s``); the column's dwell mean wins when
        the table has one. [m/s]
    mount_angle_rad : float
        Mount (body) angle of the flapping axis (``stand.mount_angle_rad``). [rad]
    n_bins : int
        Plunge-phase bins of the ensemble average.
    tare : bool
        Apply :func:`tare_by_rests` to lift and thrust first (set False when the table is
        already tared).
    source : str
        Name stored in each record.
    dwells : list of Dwell, optional
        Dwells to reduce (default :func:`find_dwells`).
    sigma_floor_N : float
        Smallest noise estimate (keeps weights finite on noise-free data). [N]

    Returns
    -------
    list of DwellRecord

    Raises
    ------
    ValueError
        When a required column is missing, or no airspeed is given either way.
    """
    missing = [c for c in ("time_s", "lift_N", "thrust_N", "angle_rad") if c not in table]
    if missing:
        raise ValueError(f"{source or 'wing-bench table'}: missing column(s) {missing}")
    has_col = "airspeed_m_s" in table and table["airspeed_m_s"].notna().any()
    if airspeed_m_s is None and not has_col:
        raise ValueError(
            f"{source or 'wing-bench table'}: no airspeed (neither "
            "stand.airspeed_m_s nor an airspeed_m_s column)"
        )
    t = table["time_s"].to_numpy(float)
    a = table["angle_rad"].to_numpy(float)
    lift = table["lift_N"].to_numpy(float)
    thrust = table["thrust_N"].to_numpy(float)
    if tare:
        lift = tare_by_rests(t, lift, a)
        thrust = tare_by_rests(t, thrust, a)
    rests = find_rests(t, a)
    found = find_dwells(t, a) if dwells is None else dwells
    edges = np.linspace(0.0, 2 * np.pi, n_bins + 1)
    out = []
    for d in found:
        m = (t >= d.t_start_s) & (t < d.t_end_s)
        tm = t[m]
        sf = fit_sine(tm, a[m], d.frequency_Hz, t_ref=d.t_start_s)
        cyc = np.minimum(((tm - d.t_start_s) * d.frequency_Hz).astype(int), d.n_cycles - 1)
        cl = np.array([lift[m][cyc == k].mean() for k in range(d.n_cycles)])
        ct = np.array([thrust[m][cyc == k].mean() for k in range(d.n_cycles)])
        sq = np.sqrt(d.n_cycles)
        theta = np.mod(2 * np.pi * d.frequency_Hz * (tm - d.t_start_s) + sf.phase_rad, 2 * np.pi)
        b = np.minimum(np.digitize(theta, edges) - 1, n_bins - 1)
        key = cyc * n_bins + b
        cnt = np.bincount(key, minlength=d.n_cycles * n_bins).reshape(d.n_cycles, n_bins)
        tot = np.bincount(key, weights=lift[m], minlength=d.n_cycles * n_bins)
        with np.errstate(invalid="ignore", divide="ignore"):
            per = tot.reshape(d.n_cycles, n_bins) / cnt  # per-cycle bin means (nan where empty)
        n_ok = np.sum(cnt > 0, axis=0)
        lp = (
            np.nanmean(np.where(cnt > 0, per, np.nan), axis=0)
            if n_ok.all()
            else np.array(
                [np.nanmean(per[cnt[:, k] > 0, k]) if n_ok[k] else np.nan for k in range(n_bins)]
            )
        )
        ls = np.array(
            [
                np.std(per[cnt[:, k] > 0, k], ddof=1) / np.sqrt(n_ok[k]) if n_ok[k] > 1 else np.nan
                for k in range(n_bins)
            ]
        )
        v = float(np.mean(table["airspeed_m_s"].to_numpy(float)[m])) if has_col else airspeed_m_s
        out.append(
            DwellRecord(
                airspeed_m_s=float(v),
                mount_angle_rad=float(mount_angle_rad),
                frequency_Hz=d.frequency_Hz,
                amplitude_rad=sf.amplitude,
                phase_rad=sf.phase_rad,
                mean_rad=sf.offset,
                rest_angle_rad=_rest_angle(t, a, rests, d.t_start_s, d.t_end_s),
                lift_N=float(cl.mean()),
                thrust_N=float(ct.mean()),
                lift_sigma_N=max(float(np.std(cl, ddof=1) / sq), sigma_floor_N),
                thrust_sigma_N=max(float(np.std(ct, ddof=1) / sq), sigma_floor_N),
                phase_bins_rad=0.5 * (edges[:-1] + edges[1:]),
                lift_phase_N=lp,
                lift_phase_sigma_N=np.fmax(np.nan_to_num(ls, nan=sigma_floor_N), sigma_floor_N),
                n_cycles=d.n_cycles,
                t_start_s=d.t_start_s,
                t_end_s=d.t_end_s,
                source=source,
            )
        )
    return out
