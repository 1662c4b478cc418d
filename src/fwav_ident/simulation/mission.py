"""Mission time stepping: the battery discharge marched with trimmed flapping cycles (docs/equations.md section 9).

Each mission step of length ``dt``:

1. the loaded pack voltage ``V_n = n_s*(V_oc(SOC) - (r0/Q_Ah)*<i>_{n-1} - v_p)`` (the previous
   step's cycle-mean current; at the first step passes of trim and voltage replace the
   open-circuit guess until the voltage changes by less than ``FIRST_STEP_TOL``);
2. if ``V_n`` is below the cutoff (``n_s * 3.0 V``) the battery is discharged: the *time to
   discharge* is interpolated linearly in voltage between the last two steps and the mission ends;
3. the continuous trim (:mod:`fwav_ident.simulation.trim`) at ``V_n``, solved afresh at every
   step, or interpolated between the trims of a voltage curve
   (:mod:`fwav_ident.simulation.trimtable`, the trade space's fast path); history independent; a step at which no trim holds the weight in steady flight does not
   count as flight (the vehicle keeps flapping at its best-effort trim so that the time to
   discharge is still found); the trim's status and active constraints go into the history;
4. SOC and polarisation advance with ``<i>`` and ``<g(i)>`` of the trimmed cycle
   (:func:`fwav_ident.models.battery.step`) over the next step's length (:func:`next_step`).

The step is adaptive: ``dt_s`` is the longest step; the next one is shortened so that the loaded
pack voltage changes by at most ``max_dV_frac`` of itself from one step to the next (the voltage
at the next step depends only on the step length once this step's current is known, so the bound
is met exactly, not predicted), but never below ``min_dt_s``; with ``max_dL_frac`` the bound is
tightened to ``max_dL_frac / s``, ``s`` the lift's relative change per relative voltage change
over the last step at an unchanged status and active set. Where the pack voltage falls fast
(the first seconds of polarisation, the cutoff tail) the steps become short, so that the trimmed
lift, which follows the voltage, changes by well under 1 % per step (docs/mission.md, "Two time
scales"). ``max_dV_frac = None`` gives uniform steps of ``dt_s``.

In bench mode (docs/model-forms.md section 5) there is no forward speed, no trim and no Strouhal bound: the
servos flap at the commanded frequency and amplitude and only the voltage cutoff ends the run.

Whether the cycle averages come from a direct solve at every call
(:class:`~fwav_ident.simulation.cyclecache.DirectPoints`) or from the fast path's surrogate
(:class:`~fwav_ident.simulation.surrogate.Surrogate`) is decided by the evaluator handed in; the
marching is the same for both paths. On the fast path an optional ``verify`` solver re-solves the
trimmed point directly at every accepted trim change (the active constraints change, or the point
moves by more than ``verify_move`` of the box since the last verification) and the history records
the relative differences in lift and current.

References
----------
[Roberts2019, Fig. 1] workflow [Roberts2019, sec. Methodology; sec. Discussion] (time to
discharge versus endurance), [Roberts2019, sec. Validation] (bench test); docs/equations.md sections 3.5, 9 and 11.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fwav_ident.models import battery
from fwav_ident.simulation.cyclecache import CycleAverages
from fwav_ident.simulation.trim import VARIABLES, TrimBounds, TrimConstraints, trim

#: Per-step quantities stored in a mission history.
HISTORY_FIELDS = ("t_s", "soc", "v_p_V", "voltage_V", "mean_current_A", "rate_term_mean_V",
                  "lift_N", "thrust_N", "drag_N", "net_lift_N", "mean_power_W", "strouhal",
                  "achieved_amplitude_rad", "airspeed_m_s", "body_angle_rad", "tail_angle_rad",
                  "flap_frequency_Hz", "amplitude_rad", "flying", "status", "active",
                  "verified", "verify_lift_rel", "verify_current_rel", "corrected",
                  "first_verify_lift_rel", "first_verify_current_rel")


#: Relative change of the first step's loaded voltage at which its passes stop, and their
#: largest number (docs/mission.md, "Two time scales"). [-]
FIRST_STEP_TOL = 1e-4
FIRST_STEP_PASSES = 8


@dataclass(frozen=True)
class BatterySpec:
    """A pack of the rate-kernel battery (docs/model-forms.md section 3).

    Attributes
    ----------
    Q_Ah : float
        Rated capacity. [A h]
    n_s : int
        Cells in series. [-]
    K1, K2, tau_b, r0 : float
        Fitted rate-kernel parameters ([V], [-], [s], [ohm A h]).
    ocv : dict
        ``ocv_e0 ... ocv_c3``.
    cutoff_V_per_cell : float
        Voltage per cell below which the pack counts as discharged. [V]
    soc0 : float
        Initial state of charge. [-]
    """

    Q_Ah: float
    n_s: int
    K1: float
    K2: float
    tau_b: float
    r0: float
    ocv: Mapping[str, float] = field(default_factory=dict)
    cutoff_V_per_cell: float = 3.0
    soc0: float = 1.0

    @classmethod
    def from_values(cls, values: Mapping[str, float], Q_Ah: float, n_s: int,
                    cutoff_V_per_cell: float = 3.0, soc0: float = 1.0) -> BatterySpec:
        """From a battery parameter file's ``values()`` (K1, K2, tau_b, r0, ocv_*)."""
        ocv = {k: float(v) for k, v in values.items() if k.startswith("ocv_")}
        return cls(Q_Ah=float(Q_Ah), n_s=int(n_s), K1=float(values["K1"]), K2=float(values["K2"]),
                   tau_b=float(values["tau_b"]), r0=float(values["r0"]), ocv=ocv,
                   cutoff_V_per_cell=float(cutoff_V_per_cell), soc0=float(soc0))

    @property
    def cutoff_V(self) -> float:
        return self.n_s * self.cutoff_V_per_cell

    def voltage(self, soc: float, v_p: float, current_A: float) -> float:
        return float(battery.terminal_voltage(soc, v_p, current_A, self.Q_Ah, self.n_s, self.r0,
                                              **self.ocv))


@dataclass(frozen=True)
class MissionSettings:
    """Settings of one mission.

    Attributes
    ----------
    dt_s : float
        Mission (battery) step; with ``max_dV_frac`` the longest step. [s]
    max_time_s : float
        Safety stop. [s]
    bench : bool
        Stationary flapping at a fixed commanded point (no trim, no Strouhal bound).
    verify_move : float
        Scaled move of the trimmed point (fraction of each variable's range) beyond which the
        fast path's ``verify`` solver re-solves it. [-]
    verify_tol : tuple of float
        Lift and current relative differences of a verification beyond which a ``corrector``
        re-trims (the surrogate's stated error, docs/mission.md). [-]
    max_dV_frac : float or None
        Largest change of the loaded pack voltage from one step to the next, as a fraction of
        the voltage (``None``: uniform steps of ``dt_s``); the default is config/mission.yaml's
        ``mission.step.max_dV_frac``. [-]
    min_dt_s : float
        Shortest adaptive step (``mission.step.min_dt_s``). [s]
    max_dL_frac : float or None
        Target of the trimmed lift's change per step (``mission.step.max_dL_frac``): the voltage
        bound is tightened where the last step's lift moved by more than ``max_dL_frac /
        max_dV_frac`` times the voltage's relative change (``None``: the voltage bound alone). [-]
    """

    dt_s: float = 1.0
    max_time_s: float = 7200.0
    bench: bool = False
    verify_move: float = 0.05
    verify_tol: tuple[float, float] = (0.005, 0.01)
    max_dV_frac: float | None = 0.002
    min_dt_s: float = 0.1
    max_dL_frac: float | None = 0.005

    def __post_init__(self):
        if not self.dt_s > 0:
            raise ValueError(f"MissionSettings: dt_s must be > 0 s, got {self.dt_s}")
        if self.max_dV_frac is not None:
            if not 0 < self.max_dV_frac < 1:
                raise ValueError("MissionSettings: max_dV_frac must lie in (0, 1), got "
                                 f"{self.max_dV_frac}")
            if not 0 < self.min_dt_s <= self.dt_s:
                raise ValueError(f"MissionSettings: min_dt_s must lie in (0, dt_s = {self.dt_s}] "
                                 f"s, got {self.min_dt_s}")


@dataclass
class MissionResult:
    """Time history and end times of one mission.

    ``discharge_time_s`` is the voltage-cutoff time; ``endurance_s`` the flight endurance, the
    time during which a trim held the weight (:func:`flying_time`); ``first_grounded_s`` the first
    step at which no trim held it (``nan`` if it flew to the cutoff).
    """

    history: dict[str, list]
    discharge_time_s: float
    endurance_s: float
    end_reason: str
    first_grounded_s: float
    n_steps: int
    n_evaluations: int
    wall_time_s: float
    initial_trim: dict[str, Any] | None

    def summary(self, weight_N: float) -> dict[str, Any]:
        """Scalars of the trade-space table (docs/data-contract.md section 5)."""
        h = self.history
        ok = np.asarray(h["strouhal"], dtype=float)
        net = np.asarray(h["net_lift_N"], dtype=float)
        fly = np.asarray(h["flying"], dtype=bool)
        finite = np.isfinite(net)
        return {
            "max_net_lift_N": float(np.max(net[finite])) if finite.any() else float("nan"),
            "discharge_time_s": self.discharge_time_s,
            "endurance_s": self.endurance_s,
            "strouhal_min": float(np.min(ok[fly])) if fly.any() else float("nan"),
            "strouhal_max": float(np.max(ok[fly])) if fly.any() else float("nan"),
            "weight_N": float(weight_N),
        }


def _record(h: dict[str, list], t, soc, v_p, V, a: CycleAverages | None, g_mean, point, weight_N,
            flying, status="", active=(), check=None, corrected=False, first=None):
    nan = float("nan")
    vals = {"t_s": t, "soc": soc, "v_p_V": v_p, "voltage_V": V,
            "mean_current_A": a.mean_current_A if a else nan, "rate_term_mean_V": g_mean,
            "lift_N": a.lift_N if a else nan, "thrust_N": a.thrust_N if a else nan,
            "drag_N": a.drag_N if a else nan,
            "net_lift_N": (a.lift_N - weight_N) if a else nan,
            "mean_power_W": a.mean_power_W if a else nan, "strouhal": a.strouhal if a else nan,
            "achieved_amplitude_rad": a.achieved_amplitude_rad if a else nan, "flying": bool(flying)}
    for name in ("airspeed_m_s", "body_angle_rad", "tail_angle_rad", "flap_frequency_Hz",
                 "amplitude_rad"):
        vals[name] = point.get(name, nan) if point else nan
    vals.update(status=status, active="+".join(active), verified=check is not None,
                verify_lift_rel=check[0] if check else nan,
                verify_current_rel=check[1] if check else nan, corrected=bool(corrected),
                first_verify_lift_rel=first[0] if first else nan,
                first_verify_current_rel=first[1] if first else nan)
    for k in HISTORY_FIELDS:
        h[k].append(vals[k] if k in ("flying", "status", "active", "verified", "corrected")
                    else float(vals[k]))


def run_mission(evaluate, pack: BatterySpec, bounds: TrimBounds | None,
                constraints: TrimConstraints, settings: MissionSettings,
                bench_point: Mapping[str, float] | None = None, verify=None,
                trimmer=None, corrector=None) -> MissionResult:
    """March one mission from full charge to the voltage cutoff.

    Parameters
    ----------
    evaluate : callable
        Trim mode: a points evaluator ``evaluate(X, voltage_V) -> dict`` (direct path or
        surrogate, :mod:`fwav_ident.simulation.trim`). Bench mode: ``evaluate(key, point,
        voltage_V) -> CycleAverages`` (a bandwidth table or a direct evaluator).
    pack : BatterySpec
        The battery of the case.
    bounds : TrimBounds or None
        Box of the continuous trim (ignored in bench mode).
    constraints : TrimConstraints
        Objective, weight, Strouhal bounds (ignored in bench mode).
    settings : MissionSettings
        Step, time limit, bench flag.
    bench_point : dict, optional
        Cycle inputs (without voltage) of the bench mode; required when ``settings.bench``.
    verify : callable, optional
        ``verify(point, voltage_V) -> CycleAverages``, a direct solve of the trimmed point at each
        accepted trim change (fast path).
    trimmer : callable, optional
        ``trimmer(voltage_V) -> TrimResult`` in place of a trim on ``evaluate`` at every step
        (a :class:`~fwav_ident.simulation.trimtable.CurveTrimmer`: trims tabulated over the
        voltage); ``evaluate`` is then not used in trim mode.
    corrector : object, optional
        With ``verify``: ``corrector.shift(point, voltage_V)`` (the exact-minus-surrogate
        differences at a point) and ``corrector.trim(voltage_V, shift, start) -> TrimResult`` (the
        trim on the surrogate shifted by them, :class:`~fwav_ident.simulation.surrogate.Corrected`).
        A verification beyond ``settings.verify_tol`` re-trims there on the shifted surrogate and
        verifies that trim again; the shift then holds (each step trimmed on the shifted
        surrogate from the last point) until the next verification (docs/mission.md,
        "Verification").

    Returns
    -------
    MissionResult
        ``discharge_time_s`` is the voltage-cutoff time (``nan`` if ``max_time_s`` came first);
        ``endurance_s`` the time during which a trim held the weight in steady flight (the
        discharge time if the vehicle flew to the cutoff, 0 if it never flew; ``nan`` in bench
        mode), see :func:`flying_time`; ``first_grounded_s`` the first step without such a trim.
    """
    if settings.bench and bench_point is None:
        raise ValueError("run_mission: bench mode needs bench_point (frequency, amplitude, ...)")
    if not settings.bench and bounds is None:
        raise ValueError("run_mission: trim mode needs the trim bounds")
    wall0 = time.perf_counter()
    h: dict[str, list] = {k: [] for k in HISTORY_FIELDS}
    soc, v_p, i_prev = pack.soc0, 0.0, 0.0
    t, dt = 0.0, settings.dt_s
    endurance = None
    discharge = float("nan")
    reason = "max_time"
    n_eval, n_steps = 0, 0
    V_last = None
    initial = None
    last_verified: tuple[np.ndarray, tuple] | None = None
    held_shift = None     # the corrector's shift since the last failed verification
    bench_key = ("bench",) + tuple(sorted((bench_point or {}).items()))

    def solve_step(V):
        nonlocal n_eval
        if settings.bench:
            n_eval += 1
            return evaluate(bench_key, bench_point, V), dict(bench_point), True, "bench", ()
        if held_shift is not None:
            res = corrector.trim(V, held_shift[0], held_shift[1])
            held_shift[1] = res.point
        else:
            res = (trimmer(V) if trimmer is not None
                   else trim(evaluate, bounds, constraints, V, K2=pack.K2))
        n_eval += res.n_evals
        return res.averages, res.point, res.flying, res.status, res.active

    def check(point, a, active, V):
        """Direct solve of an accepted trim change: relative lift and current differences."""
        nonlocal last_verified
        if verify is None or settings.bench:
            return None
        z = bounds.scale([point[n] for n in VARIABLES])
        if (last_verified is not None and last_verified[1] == active
                and np.max(np.abs(z - last_verified[0])) <= settings.verify_move):
            return None
        last_verified = (z, active)
        d = verify(point, V)
        return (float((a.lift_N - d.lift_N) / d.lift_N),
                float((a.mean_current_A - d.mean_current_A) / d.mean_current_A))

    def beyond(chk):
        return chk is not None and (abs(chk[0]) > settings.verify_tol[0]
                                    or abs(chk[1]) > settings.verify_tol[1])

    while t <= settings.max_time_s + 1e-9:
        V = pack.voltage(soc, v_p, i_prev)
        if V <= pack.cutoff_V:
            if V_last is None or V_last <= V:
                discharge = t
            else:
                discharge = t - dt + dt * (V_last - pack.cutoff_V) / (V_last - V)
            reason = "voltage_cutoff"
            break
        a, point, flying, status, active = solve_step(V)
        if n_steps == 0:
            # first step: replace the open-circuit guess by the loaded voltage, passes until the
            # voltage agrees with the trim's current (one pass left the recorded voltage up to 1 %
            # below the next step's, which sees the lower current of the trim at that voltage)
            for _ in range(FIRST_STEP_PASSES):
                V_new = pack.voltage(soc, v_p, a.mean_current_A)
                converged = abs(V_new - V) <= FIRST_STEP_TOL * abs(V_new)
                V = V_new
                if V <= pack.cutoff_V:
                    break
                a, point, flying, status, active = solve_step(V)
                if converged:
                    break
        if initial is None:
            initial = {"voltage_V": V, **point, **a.as_dict(), "status": status,
                       "active": "+".join(active)}
        if not flying and endurance is None and not settings.bench:
            endurance = t
        g_mean = a.rate_term_mean(pack.Q_Ah, pack.K1)
        chk = check(point, a, active, V)
        first = None
        if chk is not None and held_shift is not None and not beyond(chk):
            held_shift = None    # a new verification within the stated error: back to the curve
        if corrector is not None and beyond(chk):
            # model management: shift the surrogate by the exact-minus-surrogate differences at
            # the point, re-trim there once, verify that trim; the shift holds until the next
            # verification
            shift = corrector.shift(point, V)
            res = corrector.trim(V, shift, point)
            n_eval += res.n_evals
            first = chk
            a, point, flying, status, active = (res.averages, res.point, res.flying, res.status,
                                                res.active)
            last_verified = None
            chk = check(point, a, active, V)
            held_shift = [shift, point]
            g_mean = a.rate_term_mean(pack.Q_Ah, pack.K1)
            if not flying and endurance is None and not settings.bench:
                endurance = t
        _record(h, t, soc, v_p, V, a, g_mean, point, constraints.weight_N, flying, status,
                active, chk, first is not None, first)
        dt, soc, v_p = next_step(pack, settings, soc, v_p, V, a.mean_current_A, g_mean,
                                 _lift_sensitivity(h))
        i_prev, V_last = a.mean_current_A, V
        t += dt
        n_steps += 1
    endurance_s = float("nan") if settings.bench else flying_time(h, discharge, dt)
    return MissionResult(history=h, discharge_time_s=float(discharge), endurance_s=endurance_s,
                         first_grounded_s=float("nan") if settings.bench or endurance is None
                         else float(endurance),
                         end_reason=reason, n_steps=n_steps, n_evaluations=n_eval,
                         wall_time_s=time.perf_counter() - wall0, initial_trim=initial)


def next_step(pack: BatterySpec, settings: MissionSettings, soc: float, v_p: float,
              voltage_V: float, current_A: float, g_mean: float,
              lift_sensitivity: float = float("nan")) -> tuple[float, float, float]:
    """Length of the next mission step and the battery state at its end.

    Parameters
    ----------
    pack : BatterySpec
    settings : MissionSettings
        ``dt_s`` (the longest step) [s], ``max_dV_frac`` [-], ``min_dt_s`` [s].
    soc, v_p : float
        State of charge [-] and polarisation per cell [V] at this step.
    voltage_V : float
        Loaded pack voltage of this step. [V]
    current_A, g_mean : float
        This step's cycle-mean current [A] and rate term [V].
    lift_sensitivity : float, optional
        ``|dL/L| / |dV/V|`` of the last step [-] (``nan``: unknown); with
        ``settings.max_dL_frac`` the voltage bound becomes
        ``min(max_dV_frac, max_dL_frac / lift_sensitivity)``.

    Returns
    -------
    dt, soc, v_p : float
        The step [s] and the state after it. The next step's voltage
        ``pack.voltage(soc, v_p, current_A)`` differs from ``voltage_V`` by at most
        ``max_dV_frac * voltage_V``, unless ``dt`` is ``min_dt_s`` (the part of the change that
        comes from the current's change since the last step does not shrink with the step).
    """
    def advance(dt):
        s, p = battery.step(soc, v_p, dt, current_A, g_mean, pack.Q_Ah, pack.tau_b)
        s, p = float(s), float(p)
        return s, p, abs(pack.voltage(s, p, current_A) - voltage_V)

    dt = settings.dt_s
    s, p, dv = advance(dt)
    frac = settings.max_dV_frac
    if frac is None:
        return dt, s, p
    if settings.max_dL_frac is not None and lift_sensitivity > 0:
        frac = min(frac, settings.max_dL_frac / lift_sensitivity)
    bound = frac * abs(voltage_V)
    for _ in range(30):  # shrink until the bound holds (each try: one battery step, no trim)
        if dv <= bound or dt <= settings.min_dt_s:
            break
        dt = max(settings.min_dt_s, dt * min(0.9, max(0.1, 0.95 * bound / dv)))
        s, p, dv = advance(dt)
    return dt, s, p


def _lift_sensitivity(h: Mapping[str, list]) -> float:
    """``|dL/L| / |dV/V|`` between the last two steps of a history at an unchanged status and
    active set (``nan`` otherwise). [-]"""
    if len(h["t_s"]) < 2 or (h["status"][-1], h["active"][-1]) != (h["status"][-2],
                                                                  h["active"][-2]):
        return float("nan")
    (l0, l1), (v0, v1) = h["lift_N"][-2:], h["voltage_V"][-2:]
    dv = abs(v1 / v0 - 1.0) if v0 else 0.0
    if not (dv > 0 and l0 and math.isfinite(l0) and math.isfinite(l1)):
        return float("nan")
    return abs(l1 / l0 - 1.0) / dv


def flying_time(history: Mapping[str, list], discharge_time_s: float, dt_s: float) -> float:
    """Flight endurance: total time of the steps at which a trim held the weight. [s]

    Each step lasts until the next one (steps may differ in length, :func:`next_step`); the last
    step ends at the voltage cutoff (or after ``dt_s`` when the mission stopped for another
    reason). When the vehicle flies from full charge
    until it loses the weight for good, this is the time of that loss; a vehicle that only flies
    once the servo saturates (lift can rise as the voltage sags) is credited with that time only.
    """
    t = np.asarray(history["t_s"], dtype=float)
    if t.size == 0:
        return 0.0
    end = discharge_time_s if math.isfinite(discharge_time_s) else t[-1] + dt_s
    edges = np.append(t, max(end, t[-1]))       # step k lasts from edges[k] to edges[k + 1]
    # each run of flying steps counts as its end minus its start, not as a sum of step lengths:
    # a vehicle that flies from t = 0 to the cutoff (or to its first grounded step) is credited
    # with exactly that time, whatever the rounding of the steps in between
    flips = np.diff(np.concatenate(([0], np.asarray(history["flying"], dtype=bool).astype(np.int8),
                                     [0])))
    return float(np.sum(edges[flips == -1] - edges[flips == 1]))


def step_settings(settings: MissionSettings, mission: Mapping[str, Any]) -> MissionSettings:
    """``settings`` with the adaptive step of a mission config (``mission.step``: ``max_dV_frac``
    [-], ``min_dt_s`` [s], ``max_dL_frac`` [-]; a missing key keeps the value of ``settings``)."""
    step = dict(mission.get("step") or {})
    unknown = sorted(set(step) - {"max_dV_frac", "min_dt_s", "max_dL_frac"})
    if unknown:
        raise ValueError(f"mission.step: unknown keys {unknown}; expected max_dV_frac, "
                         "min_dt_s, max_dL_frac")
    frac = step.get("max_dV_frac", settings.max_dV_frac)
    lift = step.get("max_dL_frac", settings.max_dL_frac)
    return dataclasses.replace(settings, max_dV_frac=None if frac is None else float(frac),
                               min_dt_s=float(step.get("min_dt_s", settings.min_dt_s)),
                               max_dL_frac=None if lift is None else float(lift))


def truncate_settings(settings: MissionSettings, max_time_s: float) -> MissionSettings:
    """The same settings with a shorter time limit (truncated missions in tests and benchmarks)."""
    return dataclasses.replace(settings, max_time_s=float(max_time_s))
