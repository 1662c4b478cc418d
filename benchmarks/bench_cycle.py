"""Wall time of one converged flapping cycle of the vehicle model, per structural model.

Prints, for wing C of config/vehicle.yaml at the paper's flight-test point ([Roberts2019, sec. Validation]) (4 Hz, 0.35 rad,
5 m/s, commanded half-amplitude 0.4 rad, 7.8 V) the wall time of
:func:`fwav_ident.models.cycle.solve_cycle` with the rigid, finite-element ("fd") and
per-harmonic BVP ("bvp") structure, and at a torque-saturated point (weaker servo) with the rigid
and fd structure, with the iterations and the outputs.

Servo and geartrain values are representative (the synthetic lab's truth for the servo, a
small quadratic loss for the geartrain); the timing does not depend on them materially.

With ``--twist`` it prints instead the sensitivity of the flight-test-point lift to the torsional
stiffness ``GJ`` and to the Goman–Khrabrov ``k2`` (the table of docs/vehicle-model.md), with the
mission's cycle options, the synthetic lab's servo and geartrain truths and 8.2 V.

Run:  .venv/bin/python benchmarks/bench_cycle.py [--bvp-steps 32] [--twist]
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
import yaml

from fwav_ident.models.cycle import CycleInput, cycle_options_from_config, solve_cycle
from fwav_ident.vehicle_config import wing_from_config

REPO = Path(__file__).resolve().parents[1]
SERVO = {"a0": -1.02, "a1": 0.42, "b0": -18.3, "b1": 5.25, "i0": 0.35, "k_tau": 0.45}
WEAK = {**SERVO, "a0": -0.6, "a1": 0.2, "b0": -5.0, "b1": 2.0}
GEARTRAIN = {"p0": 0.12, "p1": 2.0e-3, "p2": 1.5e-5}
POINT = CycleInput(airspeed_m_s=5.0, body_angle_rad=0.35, flap_frequency_Hz=4.0,
                   amplitude_rad=0.4, voltage_V=7.8)


def _time(fn, repeats):
    best = np.inf
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def twist_sensitivity(vehicle) -> None:
    """Lift and net thrust at the flight-test point vs GJ and GK k2 (docs/vehicle-model.md)."""
    from fwav_ident.synth.dynamometer import TRUTH as servo
    from fwav_ident.synth.geartrain import TRUTH as geartrain

    mission = yaml.safe_load((REPO / "config" / "mission.yaml").read_text())["mission"]
    point = dataclasses.replace(POINT, amplitude_rad=0.436, voltage_V=8.2)
    base = wing_from_config("C", vehicle)

    def run(wing, structure="fd", **aero):
        opt = cycle_options_from_config(vehicle, structure=structure, **mission["cycle_overrides"])
        opt["aero"] = {**opt["aero"], **aero}
        with np.errstate(all="ignore"):
            return solve_cycle(point, wing, dict(servo), dict(geartrain), opt)

    print(f"wing C, U 5 m/s, 0.35 rad, 4 Hz, half-amplitude 0.436 rad, 8.2 V; configured GJ "
          f"{base.GJ_Nm2} N m^2")
    print(f"{'case':<22}{'lift N':>8}{'net T N':>9}{'tip twist mean rad':>20}{'conv':>6}")
    cases = [(f"GJ {gj:g}", dataclasses.replace(base, GJ_Nm2=gj), "fd", {})
             for gj in (0.025, 0.05, 0.1, 0.15, 0.2, 0.25, 0.5, 5.0)]
    cases += [("rigid", base, "rigid", {})]
    cases += [(f"GJ {base.GJ_Nm2:g}, k2 {k2:g}", base, "fd", {"gk_k2": k2}) for k2 in (1.0, 3.0, 5.0)]
    for label, wing, structure, aero in cases:
        r = run(wing, structure, **aero)
        tw = "-" if r.twist_tip_rad is None else f"{np.mean(r.twist_tip_rad):+.3f}"
        print(f"{label:<22}{r.lift_N:>8.3f}{r.net_thrust_N:>+9.3f}{tw:>20}{r.converged!s:>6}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bvp-steps", type=int, default=32, help="cycle steps for the BVP run")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--twist", action="store_true", help="GJ / k2 sensitivity instead of timings")
    args = ap.parse_args()
    vehicle = yaml.safe_load((REPO / "config" / "vehicle.yaml").read_text())
    if args.twist:
        twist_sensitivity(vehicle)
        return
    wing = wing_from_config("C", vehicle)
    print(f"{'case':<10}{'structure':<10}{'n_steps':>8}{'wall [s]':>10}{'iter':>6}"
          f"{'lift N':>9}{'thrust N':>10}{'amp rad':>9}{'St':>7}{'I A':>7}{'conv':>6}")
    for case, servo in (("nominal", SERVO), ("saturated", WEAK)):
        # the BVP path has no Anderson acceleration: saturated cycles take ~100 relaxation
        # iterations of ~0.5 s each, so it is timed on the nominal point only
        for structure in ("rigid", "fd", "bvp") if case == "nominal" else ("rigid", "fd"):
            n_steps = args.bvp_steps if structure == "bvp" else 64
            opt = cycle_options_from_config(vehicle, structure=structure, n_steps=n_steps)
            reps = 1 if structure == "bvp" else args.repeats
            wall, r = _time(lambda o=opt, s=servo: solve_cycle(POINT, wing, s, GEARTRAIN, o),
                            reps)
            print(f"{case:<10}{structure:<10}{n_steps:>8}{wall:>10.4f}{r.iterations:>6}"
                  f"{r.lift_N:>9.3f}{r.thrust_N:>10.3f}{r.achieved_amplitude_rad:>9.3f}"
                  f"{r.strouhal:>7.3f}{r.mean_current_A:>7.2f}{r.converged!s:>6}")
    opt = cycle_options_from_config(vehicle, structure="fd")
    wall, _ = _time(lambda: solve_cycle(POINT, wing, SERVO, GEARTRAIN, opt), args.repeats)
    print(f"\n120 fd cycles (one per trade-space mission, cached thereafter): "
          f"{120 * wall:.1f} s on one core")


if __name__ == "__main__":
    main()
