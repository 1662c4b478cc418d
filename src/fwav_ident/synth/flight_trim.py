"""Trimmed operating points of the synthetic flights, from the vehicle model and the lab's truths.

The synthetic flight logs (:mod:`fwav_ident.synth.flight`) fly the same vehicle model the flight
validation runs, with the synthetic lab's true parameters: wing C's true ``GJ_Nm2``, ``gk_k2``,
``EI_Nm2`` (the wing-bench logs' ``synthetic.truth.wing``), the servo truth of the dynamometer
logs and the geartrain truth of the geartrain sweep. For each flight phase the body angle and the
airspeed are solved so that the cycle-mean lift carries the weight (``L = m g / cos(roll)``) and
the wing thrust equals tail + body drag (steady flight), at the commanded flap frequency and
amplitude and the pack voltage of the phase. The generator's cycle uses 24 strips x 128 steps
(tolerance 1e-6), finer than the validation's config cycle, so the validation compares with data
it could match but not by construction.

The result of a phase: body angle, airspeed, the achieved stroke and the pack current over one
cycle (waveforms the flight signals are built from), lift, thrust surplus and the servo's
saturated fraction.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

G = 9.80665
#: Generator cycle (finer than the validation's 16 x 64).
TRIM_SOLVER = {"n_strips": 24, "n_steps": 128, "structure": "fd", "tolerance": 1e-6,
               "drive": "servo"}
#: The wing the example flights fly (its bench logs carry the same truth).
FLOWN_WING = "C"


@dataclass(frozen=True)
class Trim:
    """One trimmed flight phase (SI)."""

    body_angle_rad: float
    airspeed_m_s: float
    lift_N: float
    net_thrust_N: float
    mean_current_A: float
    achieved_amplitude_rad: float
    saturated_fraction: float
    phase: tuple          # one cycle, fraction of the period, from the stroke's upward zero
    current_A: tuple      # pack current over that cycle
    iterations: int


def _vehicle_cfg() -> dict:
    path = Path(__file__).resolve().parents[3] / "config" / "vehicle.yaml"
    return yaml.safe_load(path.read_text(encoding="utf-8"))


def truths() -> dict:
    """The lab's truths the flights are flown with: wing, servo, geartrain."""
    from fwav_ident.synth import dynamometer, geartrain, wing_bench

    cfg = _vehicle_cfg()
    return {"wing": {"name": FLOWN_WING, **wing_bench.wing_truth(FLOWN_WING, cfg)},
            "servo": dict(dynamometer.TRUTH), "geartrain": dict(geartrain.TRUTH),
            "solver": {k: TRIM_SOLVER[k] for k in ("n_strips", "n_steps", "tolerance")}}


@functools.lru_cache(maxsize=16)
def trim(mass_kg: float, roll_rad: float, flap_frequency_Hz: float, amplitude_rad: float,
         mean_angle_rad: float, voltage_V: float, airspeed_guess_m_s: float = 5.0,
         body_guess_rad: float = 0.4) -> Trim:
    """Body angle and airspeed of steady flight (``L cos(roll) = m g``, ``T = D``).

    Newton iteration on (body angle, airspeed) with finite-difference Jacobians of the cycle's
    lift and net thrust; 1e-4 N on both.

    Raises
    ------
    RuntimeError
        When the iteration does not reach steady flight within 12 steps (the commanded
        stroke cannot carry the weight at any airspeed in 2-9 m/s).
    """
    from fwav_ident.models.bench import single_blas_thread
    from fwav_ident.models.cycle import CycleInput, solve_cycle
    from fwav_ident.synth import dynamometer, geartrain, wing_bench

    cfg = _vehicle_cfg()
    t = wing_bench.wing_truth(FLOWN_WING, cfg)
    wing = wing_bench.truth_wing(FLOWN_WING, cfg, t)
    opt = wing_bench.truth_options(cfg, t, **TRIM_SOLVER)
    need = mass_kg * G / np.cos(roll_rad)

    def solve(x, initial=None):
        inp = CycleInput(airspeed_m_s=float(x[1]), body_angle_rad=float(x[0]),
                         flap_frequency_Hz=flap_frequency_Hz, amplitude_rad=amplitude_rad,
                         voltage_V=voltage_V, mean_angle_rad=mean_angle_rad)
        return solve_cycle(inp, wing, dynamometer.TRUTH, geartrain.TRUTH, opt, initial=initial)

    def resid(r):
        return np.array([r.lift_N - need, r.net_thrust_N])

    x = np.array([body_guess_rad, airspeed_guess_m_s])
    with single_blas_thread():
        r = solve(x)
        for _ in range(12):
            f = resid(r)
            if np.max(np.abs(f)) < 1e-4 and r.converged:
                break
            h = np.array([1e-3, 1e-2])
            J = np.column_stack([(resid(solve(x + np.eye(2)[i] * h[i], r)) - f) / h[i]
                                 for i in range(2)])
            step = np.linalg.solve(J, -f)
            step *= min(1.0, 0.15 / max(abs(step[0]), 1e-12), 1.0 / max(abs(step[1]), 1e-12))
            x = np.array([np.clip(x[0] + step[0], -0.2, 1.0), np.clip(x[1] + step[1], 2.0, 9.0)])
            r = solve(x, r)
        else:
            raise RuntimeError(f"synthetic flight trim: no steady flight found (last body angle "
                               f"{x[0]:.3f} rad, airspeed {x[1]:.3f} m/s, lift - weight, thrust - "
                               f"drag = {resid(r).round(4).tolist()} N)")
    # the servo drive starts the commanded stroke at its upward zero (phase 0 of the flight
    # signals' sine); an unsaturated servo follows it exactly
    n = len(r.current_A)
    cur = np.asarray(r.current_A, dtype=float)
    return Trim(body_angle_rad=float(x[0]), airspeed_m_s=float(x[1]), lift_N=float(r.lift_N),
                net_thrust_N=float(r.net_thrust_N), mean_current_A=float(r.mean_current_A),
                achieved_amplitude_rad=float(r.achieved_amplitude_rad),
                saturated_fraction=float(r.saturated_fraction),
                phase=tuple((np.arange(n) / n).tolist()), current_A=tuple(cur.tolist()),
                iterations=int(r.iterations))
