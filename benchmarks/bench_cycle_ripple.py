"""Ripple of the exact cycle-mean lift along the flapping frequency, and what it responds to.

At a fixed commanded Strouhal number (default 0.30), body angle 0.325 rad and the 50 deg stroke,
the airspeed grows with the frequency (``U = f 2R sin(Phi)/St``), so a rigid wing is
self-similar: every angle, reduced frequency and Goman-Khrabrov time constant (in cycle
fractions) is the same at every frequency and ``L/U^2`` is constant apart from the Reynolds
number. Any ripple of ``L/U^2`` along the frequency therefore comes from the flexible wing
(loads grow as ``f^2`` against a fixed stiffness) and whatever it couples to.

For each knob the sweep prints the largest residual of the lift from a cubic in ``f`` over the
sweep (the brief's measure of the ripple), the total variation of ``d ln(L/U^2)/df`` (zero for a
straight line, small for a smooth curve: it separates a wavy curve from a merely curved one),
the converged count and the CPU per cycle solve (``time.process_time``).

Knobs: solver tolerance, strips, steps per cycle, the number of structural harmonics carried
(``structure._unresolved`` patched for this run only), rigid wing, stall switched off
(``alpha* = 10 rad``), the GK steepness ``a1`` and lags ``k1``, ``k2``, the torsional and bending
stiffness and the Kelvin-Voigt damping; and, as a diagnostic only, the stall lag's rate
``alpha_e_dot`` low-passed to harmonics <= 2 inside ``aero.gk_periodic`` (patched for the run).

Inputs: config/vehicle.yaml and config/mission.yaml (``cycle_overrides``), the fitted wing file
(``--wing-file``, default ``results/params/wing/<wing>.json``: its ``GJ_Nm2``, ``EI_Nm2`` and
``gk_k2``; the configured values when missing) and the fitted servo and geartrain
(``results/params``, else the synthetic lab's truths). The voltage is high (30 V) so the servo
never saturates: an unsaturated cycle does not depend on the voltage.

With ``--steps-convergence F1,F2`` it prints instead the cycle-mean lift at those frequencies
for 32-512 steps per cycle (every harmonic up to ``n_steps/4`` carried, as shipped, and capped
at 8), tolerance 1e-5, with the CPU per solve: the lift of the flexible, stalled cycle is not
converged at the mission's 32 steps where the ripple is.

Run:  .venv/bin/python benchmarks/bench_cycle_ripple.py [--wing D] [--step 0.025]
      [--only base,rigid] [--show-residuals] [--steps-convergence 2.5,3.2]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path
from unittest import mock

import numpy as np
import yaml

from fwav_ident.models import aero, structure
from fwav_ident.models.cycle import CycleInput, cycle_options_from_config, solve_cycle
from fwav_ident.vehicle_config import wing_from_config

REPO = Path(__file__).resolve().parents[1]


def _values(path: Path) -> dict | None:
    if not path.exists():
        return None
    from fwav_ident.fitting.paramfile import values
    return values(json.loads(path.read_text()))


def _drive(params: Path) -> tuple[dict, dict]:
    servo, gear = _values(params / "servo.json"), _values(params / "geartrain.json")
    if servo is None or gear is None:
        from fwav_ident.synth.dynamometer import TRUTH as servo_truth
        from fwav_ident.synth.geartrain import TRUTH as gear_truth
        servo, gear = dict(servo_truth), dict(gear_truth)
    return servo, gear


def _harmonics(h_max):
    """A replacement of ``structure._unresolved`` carrying harmonics ``<= min(n_t/4, h_max)``."""
    def unresolved(n_t, n_h):
        return ~(np.arange(n_h) <= min(n_t // 4, h_max))
    return unresolved


def _gk_lowpass(h_max):
    """A replacement of ``aero.gk_periodic`` whose stall-lag rate ``alpha_e_dot`` keeps only the
    harmonics ``<= h_max`` (a diagnostic of what the lag term ``tau2 alpha_e_dot`` feeds the
    steep separation law; not a model option)."""
    gk = aero.gk_periodic

    def lowpassed(alpha_e, alpha_e_dot, *args):
        spec = np.fft.rfft(alpha_e_dot, axis=0)
        spec[h_max + 1:] = 0.0
        return gk(alpha_e, np.fft.irfft(spec, alpha_e_dot.shape[0], axis=0), *args)
    return lowpassed


def sweep(freqs, wing, opt, servo, gear, *, st, body, amp, voltage, h_max=None,
          gk_lowpass=None):
    """Cycle-mean lift [N] and convergence over ``freqs`` [Hz]; CPU seconds of the sweep."""
    patch = (mock.patch.object(structure, "_unresolved", _harmonics(h_max))
             if h_max is not None else mock.patch.object(structure, "_unresolved",
                                                         structure._unresolved))
    patch_gk = (mock.patch.object(aero, "gk_periodic", _gk_lowpass(gk_lowpass))
                if gk_lowpass is not None else mock.patch.object(aero, "gk_periodic",
                                                                 aero.gk_periodic))
    lift, conv = [], []
    t0 = time.process_time()
    with patch, patch_gk, np.errstate(all="ignore"):
        for f in freqs:
            u = f * 2.0 * wing.semispan_m * np.sin(amp) / st
            inp = CycleInput(airspeed_m_s=u, body_angle_rad=body, flap_frequency_Hz=f,
                             amplitude_rad=amp, voltage_V=voltage)
            r = solve_cycle(inp, wing, dict(servo), dict(gear), opt)
            lift.append(r.lift_N)
            conv.append(r.converged and r.saturated_fraction == 0.0)
    return np.array(lift), np.array(conv), time.process_time() - t0


def ripple_measures(freqs, lift, wing, st, amp):
    """Largest relative residual from a cubic in f, and the total variation of the slope of
    ``ln(L/U^2)`` [1/Hz summed]."""
    res = lift / np.polyval(np.polyfit(freqs, lift, 3), freqs) - 1.0
    u = freqs * 2.0 * wing.semispan_m * np.sin(amp) / st
    slope = np.gradient(np.log(lift / u**2), freqs)
    return float(np.max(np.abs(res))), float(np.sum(np.abs(np.diff(slope)))), res


def steps_convergence(freqs, wing, opts, fine, servo, gear, args) -> None:
    """Cycle-mean lift vs steps per cycle at each frequency, relative to 512 steps."""
    print(f"{'f Hz':>6}{'harmonics':>11}" + "".join(f"{n:>23}" for n in (32, 64, 128, 256, 512)))
    for f in freqs:
        for h_max, label in ((None, "n/4"), (8, "<= 8")):
            rows = []
            for n in (32, 64, 128, 256, 512):
                lift, ok, cpu = sweep([f], wing, opts(n_steps=n, **fine), servo, gear,
                                      st=args.strouhal, body=args.body, amp=args.amplitude,
                                      voltage=30.0, h_max=h_max)
                rows.append((float(lift[0]), bool(ok[0]), cpu))
            ref = rows[-1][0]
            cells = "".join(f"{lift:.4f} {100 * (lift / ref - 1):+.2f}%{'' if ok else '!'} "
                            f"{1e3 * cpu:.0f}ms".rjust(23) for lift, ok, cpu in rows)
            print(f"{f:>6g}{label:>11}{cells}", flush=True)
    print("cells: lift N, change from 512 steps, CPU per solve ('!' = not converged)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wing", default="D")
    ap.add_argument("--wing-file", type=Path, default=None)
    ap.add_argument("--params", type=Path, default=REPO / "results" / "params")
    ap.add_argument("--fmin", type=float, default=2.0)
    ap.add_argument("--fmax", type=float, default=3.5)
    ap.add_argument("--step", type=float, default=0.025)
    ap.add_argument("--strouhal", type=float, default=0.30)
    ap.add_argument("--body", type=float, default=0.325)
    ap.add_argument("--amplitude", type=float, default=0.436)
    ap.add_argument("--only", default="", help="comma-separated knob names")
    ap.add_argument("--steps-convergence", default="",
                    help="comma-separated frequencies [Hz]: lift vs steps per cycle instead")
    ap.add_argument("--show-residuals", action="store_true",
                    help="print the base sweep's residual every 0.1 Hz")
    args = ap.parse_args()

    vehicle = yaml.safe_load((REPO / "config" / "vehicle.yaml").read_text())
    mission = yaml.safe_load((REPO / "config" / "mission.yaml").read_text())["mission"]
    servo, gear = _drive(args.params)
    wing = wing_from_config(args.wing, vehicle)
    wp = _values(args.wing_file or args.params / "wing" / f"{args.wing}.json") or {}
    wing = dataclasses.replace(wing, GJ_Nm2=float(wp.get("GJ_Nm2", wing.GJ_Nm2)),
                               EI_root_Nm2=float(wp.get("EI_Nm2", wing.EI_root_Nm2)))
    k2 = float(wp.get("gk_k2", vehicle["vehicle"]["aero"]["gk_k2"]))

    def opts(aero=None, **over):
        opt = cycle_options_from_config(vehicle, **{**mission["cycle_overrides"], **over})
        opt["aero"] = {**opt["aero"], "gk_k2": k2, **(aero or {})}
        return opt

    fine = {"tolerance": 1e-5, "max_iter": 300}
    if args.steps_convergence:
        steps_convergence([float(x) for x in args.steps_convergence.split(",")], wing, opts,
                          fine, servo, gear, args)
        return
    R = dataclasses.replace
    knobs = {
        "base": (wing, opts(), None),
        "tol 1e-5": (wing, opts(**fine), None),
        "strips 16": (wing, opts(n_strips=16, **fine), None),
        "steps 64": (wing, opts(n_steps=64, **fine), None),
        "steps 128": (wing, opts(n_steps=128, **fine), None),
        "harmonics <= 2": (wing, opts(**fine), 2),
        "harmonics <= 4": (wing, opts(**fine), 4),
        "steps 64 harm <= 8": (wing, opts(n_steps=64, **fine), 8),
        "steps 128 harm <= 8": (wing, opts(n_steps=128, **fine), 8),
        "rigid": (wing, opts(structure="rigid"), None),
        "no stall": (wing, opts({"gk_alpha_star_rad": 10.0}, **fine), None),
        "a1 10": (wing, opts({"gk_a1_per_rad": 10.0}, **fine), None),
        "a1 40": (wing, opts({"gk_a1_per_rad": 40.0}, **fine), None),
        "k1 1.5": (wing, opts({"gk_k1": 1.5}, **fine), None),
        "k1 6": (wing, opts({"gk_k1": 6.0}, **fine), None),
        "k2 0": (wing, opts({"gk_k2": 0.0}, **fine), None),
        "k2 1": (wing, opts({"gk_k2": 1.0}, **fine), None),
        "k2 5": (wing, opts({"gk_k2": 5.0}, **fine), None),
        "GJ x0.8": (R(wing, GJ_Nm2=0.8 * wing.GJ_Nm2), opts(**fine), None),
        "GJ x1.25": (R(wing, GJ_Nm2=1.25 * wing.GJ_Nm2), opts(**fine), None),
        "EI x0.8": (R(wing, EI_root_Nm2=0.8 * wing.EI_root_Nm2), opts(**fine), None),
        "EI x1.25": (R(wing, EI_root_Nm2=1.25 * wing.EI_root_Nm2), opts(**fine), None),
        "Kelvin-Voigt x5": (R(wing, kelvin_voigt_s=5 * wing.kelvin_voigt_s), opts(**fine), None),
    }
    lowpass = {"steps 32 GK rate <= 2": (wing, opts(**fine), None, 2),
               "steps 128 GK rate <= 2": (wing, opts(n_steps=128, **fine), None, 2)}
    knobs = {**{k: (*v, None) for k, v in knobs.items()}, **lowpass}
    only = [k.strip() for k in args.only.split(",") if k.strip()]
    freqs = np.round(np.arange(args.fmin, args.fmax + 0.5 * args.step, args.step), 6)
    print(f"wing {args.wing}: GJ {wing.GJ_Nm2:.4g} N m^2, EI {wing.EI_root_Nm2:.4g} N m^2, "
          f"gk_k2 {k2:.4g}; St {args.strouhal}, body {args.body} rad, half-amplitude "
          f"{args.amplitude} rad, {freqs[0]:g}-{freqs[-1]:g} Hz step {args.step:g} "
          f"({freqs.size} solves per knob), mission cycle options")
    print(f"{'knob':<22}{'cubic res max %':>16}{'TV slope 1/Hz':>15}{'ok':>8}"
          f"{'CPU ms/solve':>14}")
    for name, (w, opt, h_max, gk_h) in knobs.items():
        if only and name not in only:
            continue
        lift, ok, cpu = sweep(freqs, w, opt, servo, gear, st=args.strouhal, body=args.body,
                              amp=args.amplitude, voltage=30.0, h_max=h_max, gk_lowpass=gk_h)
        r_max, tv, res = ripple_measures(freqs, lift, w, args.strouhal, args.amplitude)
        print(f"{name:<22}{100 * r_max:>16.3f}{tv:>15.3f}{int(ok.sum()):>5}/{ok.size:<3}"
              f"{1e3 * cpu / freqs.size:>13.1f}", flush=True)
        if args.show_residuals and name == "base":
            k = max(int(round(0.1 / args.step)), 1)
            print("  residual % every 0.1 Hz:",
                  " ".join(f"{100 * x:+.2f}" for x in res[::k]))


if __name__ == "__main__":
    main()
