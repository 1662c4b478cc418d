"""Many missions on trim curves at once: the battery discharge marched as numpy arrays.

The propagation runs, per wing-and-servo draw, the ``K`` battery draws x 30 cases of a wing on
one set of trim curves (docs/uncertainty.md, "Cost"). Each such mission is
:func:`fwav_ident.simulation.mission.run_mission` with a curve trimmer and no verification: a
scalar loop of a few hundred steps whose cost is Python's, not the physics'. :func:`march`
advances all of them together, one array element per mission (its battery, weight and curve),
with the same operations in the same order:

1. the loaded pack voltage from the last step's current; a mission whose voltage is at or below
   its cutoff ends, the discharge time interpolated linearly in voltage over the last step;
2. the trim at that voltage, interpolated between the two bracketing nodes of the mission's curve
   (:class:`~fwav_ident.simulation.trimtable.CurveTrimmer`: every cycle average and trim variable
   as ``(1-w)*a + w*b``, the end node's trim outside the nodes, ``flying`` and the status of
   :func:`~fwav_ident.simulation.trimtable.flying_status`, the nearer node's active constraints);
   at the first step the passes of trim and voltage (``FIRST_STEP_TOL``, ``FIRST_STEP_PASSES``);
3. the adaptive next step (:func:`~fwav_ident.simulation.mission.next_step`: the voltage bound
   tightened by the last step's lift sensitivity at an unchanged status and active set, shrunk
   until it holds or reaches ``min_dt_s``) and the battery state after it.

The histories (time, state, voltage, lift, net lift, flying, status) come back as arrays per
mission, and with them the flight endurance
(:func:`~fwav_ident.simulation.mission.flying_time`) and the trim at full charge. Tested equal to
``tradespace.run_case`` with the curve trimmer (tests/test_uncertainty_curvemarch.py).

References
----------
docs/mission.md ("Two time scales", "Trim over the voltage"); docs/uncertainty.md ("Cost").
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from fwav_ident.models import battery
from fwav_ident.simulation.cyclecache import NUMERIC_FIELDS
from fwav_ident.simulation.mission import (
    FIRST_STEP_PASSES,
    FIRST_STEP_TOL,
    BatterySpec,
    MissionSettings,
)
from fwav_ident.simulation.trim import VARIABLES, TrimConstraints, TrimResult
from fwav_ident.simulation.trimtable import ADMISSIBLE

_OCV_KEYS = ("ocv_e0", "ocv_e1", "ocv_c0", "ocv_c1", "ocv_c2", "ocv_c3")
_OCV_DEFAULTS = {k: float(p.default) for k, p in
                 inspect.signature(battery.open_circuit_voltage).parameters.items()
                 if k in _OCV_KEYS}
_F = {f: i for i, f in enumerate(NUMERIC_FIELDS)}
#: Status codes of the march (index into this tuple).
STATUSES = ("ok", "below_weight", "lift_above_weight", "strouhal_infeasible", "no_steady_flight")
_OK, _BELOW, _ABOVE = 0, 1, 2
assert STATUSES[:3] == ADMISSIBLE      # the admissible statuses are the codes <= _ABOVE


@dataclass
class Curves:
    """Trim curves on shared voltage nodes, as arrays (one row per curve).

    Attributes
    ----------
    volts : numpy.ndarray
        Descending voltage nodes, shape ``(n,)``. [V]
    values : numpy.ndarray
        Cycle averages (:data:`~fwav_ident.simulation.cyclecache.NUMERIC_FIELDS`) per curve and
        node, shape ``(c, n, f)``. [SI]
    points : numpy.ndarray
        Trim variables (:data:`~fwav_ident.simulation.trim.VARIABLES`), shape ``(c, n, 4)``. [SI]
    K2 : numpy.ndarray
        The rate moment's exponent per curve and node, shape ``(c, n)``. [-]
    status, endurance, active : numpy.ndarray
        Per curve and node: status code (index of :data:`STATUSES`), whether the node's trim
        is an endurance trim, and a code of its active constraints, shape ``(c, n)``.
    """

    volts: np.ndarray
    values: np.ndarray
    points: np.ndarray
    K2: np.ndarray
    status: np.ndarray
    endurance: np.ndarray
    active: np.ndarray

    @classmethod
    def from_results(cls, volts: Sequence[float], curves: Sequence[Sequence[TrimResult]]
                     ) -> Curves:
        """From curves of :class:`~fwav_ident.simulation.trim.TrimResult` on the nodes ``volts``."""
        actives: dict[tuple, int] = {}
        rows = [[r for r in c] for c in curves]
        if any(len(c) != len(volts) for c in rows):
            raise ValueError("Curves: one trim per voltage node on every curve")
        for r in (r for c in rows for r in c):
            if r.status not in STATUSES:
                raise ValueError(f"Curves: unknown trim status {r.status!r}")
        return cls(
            volts=np.asarray(volts, dtype=float),
            values=np.array([[[float(getattr(r.averages, f)) for f in NUMERIC_FIELDS] for r in c]
                             for c in rows], dtype=float),
            points=np.array([[[float(r.point[k]) for k in VARIABLES] for r in c] for c in rows],
                            dtype=float),
            K2=np.array([[float(r.averages.K2) for r in c] for c in rows], dtype=float),
            status=np.array([[STATUSES.index(r.status) for r in c] for c in rows], dtype=int),
            endurance=np.array([[r.objective == "endurance" for r in c] for c in rows],
                               dtype=bool),
            active=np.array([[actives.setdefault(tuple(r.active), len(actives)) for r in c]
                             for c in rows], dtype=int))


@dataclass
class Marched:
    """Outcome of :func:`march`, one entry per mission.

    Attributes
    ----------
    discharge_time_s : numpy.ndarray
        Voltage-cutoff time (``nan`` if ``max_time_s`` came first). [s]
    endurance_s : numpy.ndarray
        :func:`~fwav_ident.simulation.mission.flying_time` of the history. [s]
    last_dt_s : numpy.ndarray
        The step length after the last recorded step (``flying_time``'s ``dt_s``). [s]
    n_steps : numpy.ndarray
        Recorded steps.
    history : dict
        ``t_s, soc, v_p_V, voltage_V, mean_current_A, lift_N, net_lift_N, flying, status``, each
        of shape ``(steps, missions)``; entries past a mission's ``n_steps`` are not used.
    initial : dict
        The trim at full charge (after the first step's passes): ``voltage_V``, the cycle
        averages and the trim variables. [SI]
    """

    discharge_time_s: np.ndarray
    endurance_s: np.ndarray
    last_dt_s: np.ndarray
    n_steps: np.ndarray
    history: dict[str, np.ndarray]
    initial: dict[str, np.ndarray]

    def mission_history(self, i: int) -> dict[str, np.ndarray]:
        """Mission ``i``'s history arrays (its recorded steps only)."""
        n = int(self.n_steps[i])
        return {k: v[:n, i] for k, v in self.history.items()}


def _packs(packs: Sequence[BatterySpec]) -> dict[str, np.ndarray]:
    p = {k: np.array([float(getattr(b, k)) for b in packs]) for k in
         ("Q_Ah", "n_s", "K1", "tau_b", "r0", "cutoff_V", "soc0")}
    for k in _OCV_KEYS:
        p[k] = np.array([float(b.ocv.get(k, _OCV_DEFAULTS[k])) for b in packs])
    return p


def _voltage(p: Mapping[str, np.ndarray], soc, v_p, current):
    """:func:`fwav_ident.models.battery.terminal_voltage` of every mission's pack. [V]"""
    return battery.terminal_voltage(soc, v_p, current, p["Q_Ah"], p["n_s"], p["r0"],
                                    **{k: p[k] for k in _OCV_KEYS})


def _trim(cv: Curves, curve: np.ndarray, V: np.ndarray, weight: np.ndarray, tol: np.ndarray,
          endurance: np.ndarray):
    """The curve trimmer at ``V`` per mission: averages ``(m, f)``, point ``(m, 4)``, K2,
    flying, status code, active code."""
    vasc = -cv.volts
    n = vasc.size
    x = -V
    j = np.clip(np.searchsorted(vasc, x, side="right") - 1, 0, n - 1)
    end = (j >= n - 1) | (x <= vasc[0])
    je = np.where(x <= vasc[0], 0, n - 1)
    j1 = np.minimum(j + 1, n - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.where(end, 0.0, (x - vasc[j]) / (vasc[j1] - vasc[j]))
    wc = w[:, None]
    vals = np.where(end[:, None], cv.values[curve, je],
                    (1.0 - wc) * cv.values[curve, j] + wc * cv.values[curve, j1])
    pts = np.where(end[:, None], cv.points[curve, je],
                   (1.0 - wc) * cv.points[curve, j] + wc * cv.points[curve, j1])
    K2 = np.where(end, cv.K2[curve, je], cv.K2[curve, j])
    near = np.where(end, je, np.where(w < 0.5, j, j1))
    other = np.where(end, je, np.where(w < 0.5, j1, j))
    sn, so = cv.status[curve, near], cv.status[curve, other]
    adm = (sn <= _ABOVE) & (so <= _ABOVE)
    lift = vals[:, _F["lift_N"]]
    end_obj = endurance & cv.endurance[curve, near] & adm
    fly_end = (np.abs(lift - weight) <= tol) | ((sn == _ABOVE) & (lift >= weight))
    fly_adm = lift >= weight - tol
    flying = np.where(end_obj, fly_end, adm & fly_adm)
    status = np.where(end_obj, np.where(fly_end, sn, _BELOW),
                      np.where(adm, np.where(fly_adm, _OK, _BELOW),
                               np.where(sn > _ABOVE, sn, so)))
    return vals, pts, K2, flying, status, cv.active[curve, near]


def march(curves: Curves, curve: Sequence[int], packs: Sequence[BatterySpec],
          constraints: Sequence[TrimConstraints], settings: MissionSettings) -> Marched:
    """March every mission from full charge to its voltage cutoff (module docstring).

    Parameters
    ----------
    curves : Curves
        The trim curves.
    curve : sequence of int
        Per mission, its curve (row of ``curves``).
    packs : sequence of BatterySpec
        Per mission, its battery.
    constraints : sequence of TrimConstraints
        Per mission, its objective, weight and lift tolerance (``flying`` and the status).
    settings : MissionSettings
        The missions' step settings (trim mode; bench mode is not marched here).

    Returns
    -------
    Marched
    """
    if settings.bench:
        raise ValueError("march: trim mode only (bench missions run through run_mission)")
    m = len(packs)
    if not (len(curve) == len(constraints) == m):
        raise ValueError("march: one curve, pack and constraint set per mission")
    c = np.asarray(curve, dtype=int)
    p = _packs(packs)
    weight = np.array([float(k.weight_N) for k in constraints])
    tol = np.array([float(k.lift_tol_N) for k in constraints])
    endurance = np.array([k.objective == "endurance" for k in constraints], dtype=bool)
    cutoff = p["cutoff_V"]
    soc, v_p, i_prev = p["soc0"].copy(), np.zeros(m), np.zeros(m)
    t, dt = np.zeros(m), np.full(m, float(settings.dt_s))
    V_last = np.full(m, np.nan)
    discharge = np.full(m, np.nan)
    alive = np.ones(m, dtype=bool)
    n_steps = np.zeros(m, dtype=int)
    prev = None        # (lift, voltage, status, active) of the last recorded step
    n_rec = 0
    keys = ("t_s", "soc", "v_p_V", "voltage_V", "mean_current_A", "lift_N", "net_lift_N",
            "flying", "status")
    hist: dict[str, list] = {k: [] for k in keys}
    initial: dict[str, np.ndarray] = {}
    i_cur, i_rm = _F["mean_current_A"], _F["rate_moment"]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        while True:
            alive &= t <= settings.max_time_s + 1e-9
            if not alive.any():
                break
            V = _voltage(p, soc, v_p, i_prev)
            cut = alive & (V <= cutoff)
            if cut.any():
                interp = t - dt + dt * (V_last - cutoff) / (V_last - V)
                discharge = np.where(cut, np.where(np.isnan(V_last) | (V_last <= V), t, interp),
                                     discharge)
                alive &= ~cut
                if not alive.any():
                    break
            vals, pts, K2, flying, status, active = _trim(curves, c, V, weight, tol, endurance)
            if n_rec == 0:
                passing = alive.copy()
                for _ in range(FIRST_STEP_PASSES):
                    V_new = _voltage(p, soc, v_p, vals[:, i_cur])
                    converged = np.abs(V_new - V) <= FIRST_STEP_TOL * np.abs(V_new)
                    V = np.where(passing, V_new, V)
                    passing &= ~(V <= cutoff)
                    if not passing.any():
                        break
                    r = _trim(curves, c, V, weight, tol, endurance)
                    vals, pts, K2, flying, status, active = (
                        np.where(passing[:, None], r[0], vals),
                        np.where(passing[:, None], r[1], pts),
                        *(np.where(passing, a, b) for a, b in zip(r[2:], (K2, flying, status,
                                                                        active), strict=True)))
                    passing &= ~converged
                    if not passing.any():
                        break
                initial = {"voltage_V": V.copy(),
                           **{f: vals[:, i].copy() for f, i in _F.items()},
                           **{k: pts[:, i].copy() for i, k in enumerate(VARIABLES)}}
            current = vals[:, i_cur]
            g_mean = p["K1"] * p["Q_Ah"] ** (-K2) * vals[:, i_rm]
            lift = vals[:, _F["lift_N"]]
            for k, v in (("t_s", t), ("soc", soc), ("v_p_V", v_p), ("voltage_V", V),
                         ("mean_current_A", current), ("lift_N", lift),
                         ("net_lift_N", lift - weight), ("flying", flying),
                         ("status", status)):
                hist[k].append(np.where(alive, v, np.nan) if k not in ("flying", "status")
                               else v.copy())
            sens = np.full(m, np.nan)
            if prev is not None:
                l0, v0, s0, a0 = prev
                same = (s0 == status) & (a0 == active)
                dv = np.where(v0 != 0, np.abs(V / v0 - 1.0), 0.0)
                okk = same & (dv > 0) & (l0 != 0) & np.isfinite(l0) & np.isfinite(lift)
                sens = np.where(okk, np.abs(lift / l0 - 1.0) / dv, np.nan)
            prev = (lift, V, status, active)
            dt_new, soc_new, vp_new = _next_step(p, settings, soc, v_p, V, current, g_mean, sens)
            dt = np.where(alive, dt_new, dt)
            soc = np.where(alive, soc_new, soc)
            v_p = np.where(alive, vp_new, v_p)
            i_prev = np.where(alive, current, i_prev)
            V_last = np.where(alive, V, V_last)
            n_steps += alive
            t = np.where(alive, t + dt, t)
            n_rec += 1
    h = {k: np.array(v) if v else np.zeros((0, m)) for k, v in hist.items()}
    h["flying"] = h["flying"].astype(bool)
    h["status"] = h["status"].astype(int)
    out = Marched(discharge, np.zeros(m), dt, n_steps, h, initial)
    out.endurance_s = np.array([_flying_time(out, i) for i in range(m)])
    return out


def _next_step(p, settings: MissionSettings, soc, v_p, V, current, g_mean, sens):
    """:func:`fwav_ident.simulation.mission.next_step` per mission: ``dt, soc, v_p``."""
    def advance(dt):
        s, vp = battery.step(soc, v_p, dt, current, g_mean, p["Q_Ah"], p["tau_b"])
        return s, vp, np.abs(_voltage(p, s, vp, current) - V)

    dt = np.full(soc.shape, float(settings.dt_s))
    s, vp, dv = advance(dt)
    frac = settings.max_dV_frac
    if frac is None:
        return dt, s, vp
    frac = np.full(soc.shape, float(frac))
    if settings.max_dL_frac is not None:
        tight = sens > 0
        frac = np.where(tight, np.minimum(frac, settings.max_dL_frac / np.where(tight, sens, 1.0)),
                        frac)
    bound = frac * np.abs(V)
    todo = ~((dv <= bound) | (dt <= settings.min_dt_s))
    for _ in range(30):
        if not todo.any():
            break
        dt_try = np.maximum(settings.min_dt_s,
                            dt * np.minimum(0.9, np.maximum(0.1, 0.95 * bound / dv)))
        dt = np.where(todo, dt_try, dt)
        s2, vp2, dv2 = advance(dt)
        s, vp, dv = (np.where(todo, s2, s), np.where(todo, vp2, vp), np.where(todo, dv2, dv))
        todo &= ~((dv <= bound) | (dt <= settings.min_dt_s))
    return dt, s, vp


def _flying_time(out: Marched, i: int) -> float:
    from fwav_ident.simulation.mission import flying_time

    h = out.mission_history(i)
    return flying_time(h, float(out.discharge_time_s[i]), float(out.last_dt_s[i]))
