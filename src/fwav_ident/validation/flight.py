"""Flight-recorder analysis: steady-cruise segments and what each one measured.

For each steady segment (``signal.segments.find_steady_segments``): flapping frequency and plunge
amplitude per wing, mean airspeed, Strouhal number, electrical power, a lift estimate, attitude and
battery state. Every function is pure (tables in, dicts out); ``pipeline.flight`` does the I/O.

References
----------
[Roberts2019] (Roberts et al.), "Validation of system-level simulation", Figs. 17–19 and Table 3;
docs/model-forms.md section 5 (Strouhal from the achieved amplitude, eq. 30); docs/equations.md section 8.1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from fwav_ident.models.kinematics import strouhal_number
from fwav_ident.nomenclature import FLIGHT_SIGNALS
from fwav_ident.signal.segments import (
    HarmonicFit,
    SteadyBands,
    find_steady_segments,
    fit_periodic,
    split_signals,
)
from fwav_ident.validation import metrics

#: Standard gravity. [m/s^2]
G0 = 9.80665

#: Signals a full analysis uses, and what each one enables.
NEEDED_FOR = {
    "plunge_left_rad": "plunge amplitude and frequency (left wing)",
    "plunge_right_rad": "plunge amplitude and frequency (right wing)",
    "airspeed_m_s": "airspeed and Strouhal number",
    "voltage_V": "battery voltage and electrical power",
    "current_A": "current and electrical power",
    "roll_rad": "bank-angle band and lift estimate",
    "pitch_rad": "pitch band and trim",
    "heading_rad": "turn detection (else yaw)",
    "climb_m_s": "climb band and lift estimate (else altitude)",
}


@dataclass(frozen=True)
class PlungeOptions:
    """Options of the plunge fit.

    Parameters
    ----------
    f_min_Hz, f_max_Hz : float
        Search band of the flapping frequency. [Hz]
    n_harmonics : int
        Harmonics of the periodic fit (1 = pure sine).
    min_cycles : float
        Fewest flapping cycles a segment must hold for a plunge fit. [-]
    min_airspeed_m_s : float
        Below it the Strouhal number is not computed (``U`` in a denominator). [m/s]
    cycle_points : int
        Points of the one-cycle waveform written for the Fig. 19 comparison.
    """

    f_min_Hz: float = 0.5
    f_max_Hz: float = 30.0
    n_harmonics: int = 3
    min_cycles: float = 5.0
    min_airspeed_m_s: float = 0.5
    cycle_points: int = 100


def lift_from_climb(mass, climb_acceleration, roll, g=G0):
    """Aerodynamic lift of a flapping vehicle in near-steady flight, from its mass and climb rate.

    Parameters
    ----------
    mass : array_like
        Vehicle mass including battery, wings and recorder. [kg]
    climb_acceleration : array_like
        Mean time derivative of the climb rate over the segment, ``d(climb)/dt``. [m/s^2]
    roll : array_like
        Mean bank angle. [rad]
    g : float, optional
        Gravitational acceleration. [m/s^2]

    Returns
    -------
    ndarray
        Cycle-averaged lift ``L = m (g + dclimb/dt) / cos(roll)``. [N]

    Notes
    -----
    Vertical force balance on the vehicle: the lift vector (normal to the flight path, tilted by the
    bank angle) carries the weight and accelerates the vertical motion; thrust and drag are taken as
    horizontal (small flight-path angle), so a constant climb *rate* costs no lift, only its change
    does (the climb's power is paid by thrust). Valid for a steady segment with a small
    flight-path angle; the within-cycle oscillation of the vertical acceleration averages out over
    the segment, so ``dclimb/dt`` is the slope of a straight line fitted to the climb rate.

    References
    ----------
    [Roberts2019], "Validation of system-level simulation" (lift estimated "based on climb rate
    measurements and vehicle mass", after Gerdes et al.).
    """
    return np.asarray(mass, dtype=float) * (g + np.asarray(climb_acceleration, dtype=float)) / np.cos(roll)


def _window(series: dict, name: str, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray] | None:
    if name not in series:
        return None
    t, y = series[name]
    i0, i1 = np.searchsorted(t, [t0, t1], side="left")[0], np.searchsorted(t, t1, side="right")
    return (t[i0:i1], y[i0:i1]) if i1 - i0 >= 2 else None


def _mean(table, name, t0, t1) -> float | None:
    w = _window(table, name, t0, t1)
    return float(np.mean(w[1])) if w is not None else None


def _slope(table, name, t0, t1) -> float | None:
    w = _window(table, name, t0, t1)
    if w is None or np.ptp(w[0]) <= 0:
        return None
    return float(np.polyfit(w[0] - w[0][0], w[1], 1)[0])


def _power(table, t0, t1) -> float | None:
    v = _window(table, "voltage_V", t0, t1)
    i = _window(table, "current_A", t0, t1)
    if v is None or i is None:
        return None
    # Put the current on the voltage samples (each signal keeps its own clock).
    return float(np.mean(v[1] * np.interp(v[0], i[0], i[1])))


def _plunge(table, name, t0, t1, opt: PlungeOptions, f_guess) -> HarmonicFit | None:
    """Periodic fit of one wing's plunge in a segment; ``None`` when the segment holds too few
    samples or cycles for one (too sparse a signal is a missing measurement, not a crash)."""
    w = _window(table, name, t0, t1)
    if w is None or (t1 - t0) * opt.f_min_Hz < 1.0:
        return None
    try:
        fit = fit_periodic(w[0], w[1], f_min=opt.f_min_Hz, f_max=opt.f_max_Hz,
                           n_harmonics=opt.n_harmonics, f_guess=f_guess)
    except (ValueError, np.linalg.LinAlgError):
        return None
    return fit if (t1 - t0) * fit.frequency_Hz >= opt.min_cycles else None


def _mean_of(*values):
    vals = [v for v in values if v is not None]
    return float(np.mean(vals)) if vals else None


def analyse_segment(table: pd.DataFrame | dict, t0: float, t1: float, *, mass_kg: float,
                    semi_span_m: float | None, options: PlungeOptions) -> tuple[dict, dict]:
    """Measurements of one steady segment, in the contract's segment shape, plus the cycle waveforms.

    ``table`` is the long-format flight table or its ``split_signals`` dict.

    Returns
    -------
    segment : dict
        Keys of docs/data-contract.md section 5 (``None`` where a signal is missing), plus
        ``plunge_mean_rad``, ``roll_rad``, ``climb_m_s``, ``climb_acceleration_m_s2``, ``n_cycles``.
    cycles : dict
        ``{"left"|"right": {"frequency_Hz", "phase", "plunge_rad", "t0_s"}}``, the fitted one-cycle
        plunge waveform of each wing ([Roberts2019, Fig. 19], measured side).
    """
    if isinstance(table, pd.DataFrame):
        table = split_signals(table)
    left = _plunge(table, "plunge_left_rad", t0, t1, options, None)
    right = _plunge(table, "plunge_right_rad", t0, t1, options, None)
    freq = _mean_of(*(w.frequency_Hz for w in (left, right) if w is not None))
    amp = _mean_of(*(w.amplitude for w in (left, right) if w is not None))
    mean_plunge = _mean_of(*(w.mean for w in (left, right) if w is not None))
    airspeed = _mean(table, "airspeed_m_s", t0, t1)
    voltage = _mean(table, "voltage_V", t0, t1)
    current = _mean(table, "current_A", t0, t1)
    roll = _mean(table, "roll_rad", t0, t1)
    pitch = _mean(table, "pitch_rad", t0, t1)
    climb = _mean(table, "climb_m_s", t0, t1)
    accel = _slope(table, "climb_m_s", t0, t1)
    if accel is None:  # second derivative of altitude: the slope of its fitted parabola
        w = _window(table, "altitude_m", t0, t1)
        if w is not None and w[0].size >= 3 and np.ptp(w[0]) > 0:
            accel = float(2.0 * np.polyfit(w[0] - w[0][0], w[1], 2)[0])
    st = None
    if None not in (freq, amp, mean_plunge, airspeed, semi_span_m) and airspeed >= options.min_airspeed_m_s:
        st = strouhal_number(freq, semi_span_m, amp, mean_plunge, airspeed)  # docs/model-forms.md section 5, eq. 30
    lift = None
    if accel is not None:
        lift = float(lift_from_climb(mass_kg, accel, roll if roll is not None else 0.0))
    segment = {
        "t_start_s": round(float(t0), 3), "t_end_s": round(float(t1), 3),
        "flap_frequency_Hz": freq,
        "plunge_amplitude_rad": amp,
        "plunge_amplitude_left_rad": left.amplitude if left else None,
        "plunge_amplitude_right_rad": right.amplitude if right else None,
        "airspeed_m_s": airspeed, "strouhal": st, "lift_N": lift,
        "power_W": _power(table, t0, t1), "voltage_V": voltage, "current_A": current,
        "pitch_rad": pitch,
        "plunge_mean_rad": mean_plunge, "roll_rad": roll, "climb_m_s": climb,
        "climb_acceleration_m_s2": accel,
        "n_cycles": float((t1 - t0) * freq) if freq else None,
    }
    phase = np.linspace(0.0, 1.0, options.cycle_points, endpoint=False)
    cycles = {
        side: {"frequency_Hz": fit.frequency_Hz, "t0_s": fit.t0_s, "phase": phase.tolist(),
               "plunge_rad": fit.waveform(phase).tolist(), "rms_residual_rad": fit.rms_residual}
        for side, fit in (("left", left), ("right", right)) if fit is not None
    }
    return segment, cycles


def analyse_flight(table: pd.DataFrame, *, run_id: str, mass_kg: float, semi_span_m: float | None,
                   bands: SteadyBands, options: PlungeOptions) -> tuple[dict, dict]:
    """Steady segments of one flight log and their measurements (docs/data-contract.md section 5).

    Parameters
    ----------
    table : DataFrame
        Long-format flight table (``time_s, signal, value``). [SI]
    run_id : str
        Id of the log.
    mass_kg : float
        Vehicle mass (sidecar ``vehicle.mass_kg``). [kg]
    semi_span_m : float or None
        Semi-span of the flown wing (config); ``None`` leaves the Strouhal number out. [m]
    bands : SteadyBands
        Steady-flight bands.
    options : PlungeOptions
        Plunge-fit options.

    Returns
    -------
    result : dict
        ``{"run_id", "segments", "missing", "criteria_checked", "criteria_unchecked", "notes"}``.
    cycles : dict
        Per segment index (as a string), the fitted one-cycle plunge waveforms.
    """
    series = split_signals(table)
    missing = [s for s in FLIGHT_SIGNALS if s not in series]
    search = find_steady_segments(series, bands)
    segments, cycles, notes = [], {}, []
    for t0, t1 in search.segments:
        seg, cyc = analyse_segment(series, t0, t1, mass_kg=mass_kg, semi_span_m=semi_span_m, options=options)
        if cyc:
            cycles[str(len(segments))] = cyc
        segments.append(seg)
    if search.unchecked:
        notes.append("steadiness not checked for: " + ", ".join(search.unchecked) + " (signal absent)")
    for name in missing:
        if name in NEEDED_FOR:
            notes.append(f"{name} missing: no {NEEDED_FOR[name]}")
    if semi_span_m is None:
        notes.append("wing semi-span not configured: no Strouhal number")
    if not search.segments:
        notes.append("no steady segment found within the configured bands")
    result = {
        "run_id": run_id,
        "segments": segments,
        "missing": missing,
        "criteria_checked": search.checked,
        "criteria_unchecked": search.unchecked,
        "notes": notes,
    }
    return result, cycles


def _resample_cycle(phase: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    grid = np.linspace(0.0, 1.0, n, endpoint=False)
    p = np.mod(phase, 1.0)
    order = np.argsort(p)
    return np.interp(grid, p[order], values[order], period=1.0)


def compare_cycle(measured: dict, simulated: dict) -> dict:
    """Measured vs simulated plunge over one cycle, phase-aligned, with metrics.

    ``measured["plunge_rad"]``: one ensemble-averaged cycle [rad]; ``simulated``: ``phase`` [-]
    (fraction of the period) and ``plunge_rad`` [rad]. [Roberts2019, Fig. 19]
    """
    m = np.asarray(measured["plunge_rad"], dtype=float)
    n = m.size
    s = _resample_cycle(np.asarray(simulated["phase"]), np.asarray(simulated["plunge_rad"]), n)
    s_aligned, shift = metrics.align_cycle(m, s)
    return {"phase": np.linspace(0.0, 1.0, n, endpoint=False).tolist(), "measured_rad": m.tolist(),
            "simulated_rad": s_aligned.tolist(), "phase_shift_samples": shift,
            "amplitude_measured_rad": float(0.5 * np.ptp(m)),
            "amplitude_simulated_rad": float(0.5 * np.ptp(s)),
            "metrics": metrics.summary(m, s_aligned)}
