"""Synthetic gear-swap sweeps: one wing, spring and motor at gear ratios 10, 13 and 16.

Each sweep is the constant-current stepped sweep of :mod:`fwav_ident.synth.driveline` (same rig,
sensors and noise), simulated with the form ``quadratic-damping-motor``
(:mod:`fwav_ident.models.driveline_motor`, docs/model-forms.md section 7): the wing, the spring
and the motor stay, only the gear pair changes (a realistic rig change), at two current levels
per gear ratio, so that the amplitude dependence separates Coulomb, viscous and aerodynamic
damping and the gear ratios separate the load-side from the motor-side terms.

True values and where their magnitudes come from
------------------------------------------------
* ``R = 1.4 ohm``, ``K_t = 8.1e-4 N m/A``: the motor of [ISMA2018, section 2.2.2] (a 2.6 g, 7 mm
  motor).
* ``J_m = 5e-10 kg m^2``: the rotor inertia of [ISMA2018, section 2.2.2] under the project's
  reading 0.5 g mm^2 (config ``driveline.motor_inertia``; docs/equations.md section 4.5).
* ``J_load = J_L + J_G`` with ``J_G = J0 - 13**2*J_m = 1.846e-7 kg m^2``: the drive-line inertia
  ``J0 = 2.691e-7 kg m^2`` that reproduces the natural frequencies of [ISMA2018, Tables 1-2]
  (docs/equations.md section 4.5) less the reflected rotor at ``N = 13``, so at ``N = 13`` the
  sweeps have the same ``J_s`` as the N = 13 example sweeps.
* No-load current ``I_nl = 40 mA`` at the supply ``3.7 V`` (one LiPo cell): 1.5 % of the stall
  current ``3.7 V / 1.4 ohm = 2.6 A``, within the 1-2 % ratio of no-load to stall current that
  D. Didel's comparison of small coreless motors lists for good 8-26 mm motors (Portescap MS08,
  Maxon; didel.com/microkit/moteurs/Motors.html); smaller motors are worse (15-30 % at 4-10 mm),
  so 40 mA is on the low side for 7 mm. Stated in the sidecar as ``drive.no_load_current_A``.
* Split of the no-load friction ``K_t*I_nl = T_c + B_m*w_nl`` (``w_nl = (3.7 - 1.4*0.04)/K_t =
  4499 rad/s``): ``T_c = 1.0e-5 N m`` (brushes, 31 %) and ``B_m = 5.0e-9 N m s/rad`` (bearings and
  air at motor speed, 69 %). The split is an assumption (no source gives it for this motor); it
  reproduces ``I_nl = 40.1 mA``.
* ``B_load = 1.0e-6 N m s/rad`` (hinge and output bearings): with ``N**2*B_m = 8.45e-7`` at
  ``N = 13`` the motor's share of the viscous damping is 46 % (within the 30-70 % aimed at); the
  total viscous damping at N = 13, 1.85e-6, is a third of the N = 13 examples' ``B_l = 6e-6``.
* ``C_D = 3.4`` as the N = 13 wing examples (a 90 deg flat plate).
* ``w_eps = 0.3 rad/s``: smoothing speed of the simulated sign, of the order of the fit's (0.02 x
  the smallest dwell's stroke-speed amplitude, 15-25 rad/s on these sweeps).

The Coulomb torque is 4-8 % of the drive torque (``T_c/(K_t I)`` at 0.30 and 0.15 A).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from fwav_ident.models import driveline_motor as dm
from fwav_ident.models.driveline import aero_damping
from fwav_ident.synth import driveline as base

MOTOR_INERTIA_KG_M2 = 5.0e-10
GEAR_INERTIA_KG_M2 = float(f"{base.DRIVELINE_INERTIA_KG_M2 - 13.0**2 * MOTOR_INERTIA_KG_M2:.4g}")
NO_LOAD_CURRENT_A = 0.040
SUPPLY_VOLTAGE_V = 3.7
COULOMB_TORQUE_NM = 1.0e-5
MOTOR_VISCOUS_NM_S = 5.0e-9
LOAD_VISCOUS_NM_S = 1.0e-6
DRAG_COEFFICIENT = 3.4
TRUTH_W_EPS_RAD_S = 0.3
GEAR_RATIOS = (10.0, 13.0, 16.0)
CURRENTS_A = {"lo": 0.15, "hi": 0.30}


@dataclass(frozen=True)
class MotorSweepSpec:
    """One gear-swap sweep: load, gear ratio, current and truth of the motor form."""

    stem: str
    load: dict
    gear_ratio: float
    current_A: float
    B_load: float = LOAD_VISCOUS_NM_S
    B_m: float = MOTOR_VISCOUS_NM_S
    T_c: float = COULOMB_TORQUE_NM
    J_m: float = MOTOR_INERTIA_KG_M2
    C_D: float = DRAG_COEFFICIENT
    w_eps: float = TRUTH_W_EPS_RAD_S
    frequencies_Hz: tuple[float, ...] = tuple(np.round(np.arange(16.0, 26.01, 0.5), 3))
    dwell_s: float = 2.5


def _specs(
    stem: str, name: str, inertia: float, length: float, chord: float
) -> list[MotorSweepSpec]:
    load = {
        "type": "wing_1dof",
        "name": name,
        "inertia_kg_m2": inertia,
        "length_m": length,
        "mean_chord_m": chord,
        "r3_hat": 0.57,
        "n_wings": 2,
    }
    return [
        MotorSweepSpec(f"{stem}_N{int(n)}_{lvl}", load, n, cur)
        for n in GEAR_RATIOS
        for lvl, cur in CURRENTS_A.items()
    ]


#: The gear-swap examples of wings 4 and 5 ([ISMA2018, Table 2] inertia and geometry).
EXAMPLES: tuple[MotorSweepSpec, ...] = tuple(
    _specs("wing4_gears", "example-wing4-gears", 3.64e-7, 0.0633, 0.020)
    + _specs("wing5_gears", "example-wing5-gears", 3.40e-7, 0.0600, 0.019)
)


def truth(spec: MotorSweepSpec) -> dict[str, float]:
    """True parameters of a sweep (``J_load = J_L + J_G``; ``J_s`` at its gear ratio)."""
    j_load = float(f"{spec.load['inertia_kg_m2'] + GEAR_INERTIA_KG_M2:.6g}")
    return {
        "J_load": j_load,
        "J_m": spec.J_m,
        "B_load": spec.B_load,
        "B_m": spec.B_m,
        "T_c": spec.T_c,
        "C_D": spec.C_D,
        "w_eps": spec.w_eps,
        "J_s": float(f"{float(dm.total_inertia(spec.gear_ratio, j_load, spec.J_m)):.6g}"),
    }


def b_aero(spec: MotorSweepSpec) -> float:
    """Aerodynamic damping of the wing pair. [kg m^2]"""
    ld = spec.load
    return float(
        aero_damping(
            base.AIR_DENSITY_KG_M3,
            ld["length_m"],
            ld["mean_chord_m"],
            ld["r3_hat"],
            spec.C_D,
            ld["n_wings"],
        )
    )


def simulate_sweep(
    spec: MotorSweepSpec, rng: np.random.Generator, *, substeps: int = 10
) -> pd.DataFrame:
    """Integrate one sweep and sample it with the rig's sensors (see :func:`simulate_sweeps`)."""
    return simulate_sweeps([spec], [rng], substeps=substeps)[0]


def simulate_sweeps(specs, rngs, *, substeps: int = 10) -> list[pd.DataFrame]:
    """Integrate several sweeps together and sample each with the rig's sensors.

    Parameters
    ----------
    specs : sequence of MotorSweepSpec
        Sweeps sharing one frequency list and dwell length (their loads, gear ratios, currents
        and truths may differ).
    rngs : sequence of numpy.random.Generator
        One noise source per sweep (drawn in the order of :mod:`fwav_ident.synth.driveline`:
        clock jitter per dwell, then sensor noise and dropouts).
    substeps : int, optional
        Integration steps per 1 kHz sample. [-]

    Returns
    -------
    list of pandas.DataFrame
        ``time_s, current_A, angle_rad, voltage_V, drive_frequency_Hz`` as measured, per sweep.

    Notes
    -----
    Classical fourth-order Runge-Kutta with a fixed step of ``1/(1 kHz * substeps)`` (0.1 ms),
    vectorised over the sweeps, dwell after dwell with the state carried over; the stroke at the
    jittered sample times is the cubic Hermite interpolant of angle and speed. The step is about
    the time the smoothed sign takes to turn over at a speed reversal, so each reversal is
    resolved to a few steps; the integration error is far below the 0.002 rad angle noise.
    """
    freqs, dwell = specs[0].frequencies_Hz, specs[0].dwell_s
    if any(s.frequencies_Hz != freqs or s.dwell_s != dwell for s in specs):
        raise ValueError("simulate_sweeps: the sweeps must share frequencies_Hz and dwell_s")
    trs = [truth(s) for s in specs]
    J = np.array([t["J_s"] for t in trs])
    n = np.array([s.gear_ratio for s in specs])
    bv = np.array([float(dm.viscous_damping(s.gear_ratio, s.B_load, s.B_m)) for s in specs])
    ntc = n * np.array([s.T_c for s in specs])
    eps = np.array([s.w_eps for s in specs])
    ba = np.array([b_aero(s) for s in specs])
    drive = n * base.TORQUE_CONSTANT_NM_PER_A * np.array([s.current_A for s in specs])
    K = base.SPRING_NM_PER_RAD
    times = [[base.sample_times(r, k * dwell, dwell) for k in range(len(freqs))] for r in rngs]
    dt = 1.0 / (base.SAMPLE_RATE_HZ * substeps)
    n_steps = int(round(dwell / dt))

    def acc(phi, v, s):
        return (drive * s - bv * v - ntc * np.tanh(v / eps) - ba * np.abs(v) * v - K * phi) / J

    phi, v = np.zeros(len(specs)), np.zeros(len(specs))
    parts: list[list[pd.DataFrame]] = [[] for _ in specs]
    for k, f in enumerate(freqs):
        t0, w = k * dwell, 2 * np.pi * f
        sines = np.sin(w * dt * 0.5 * np.arange(2 * n_steps + 1))
        P, Vs = np.empty((n_steps + 1, len(specs))), np.empty((n_steps + 1, len(specs)))
        P[0], Vs[0] = phi, v
        for j in range(n_steps):
            s0, sh, s1 = sines[2 * j], sines[2 * j + 1], sines[2 * j + 2]
            k1p, k1v = v, acc(phi, v, s0)
            k2p, k2v = v + 0.5 * dt * k1v, acc(phi + 0.5 * dt * k1p, v + 0.5 * dt * k1v, sh)
            k3p, k3v = v + 0.5 * dt * k2v, acc(phi + 0.5 * dt * k2p, v + 0.5 * dt * k2v, sh)
            k4p, k4v = v + dt * k3v, acc(phi + dt * k3p, v + dt * k3v, s1)
            phi = phi + dt / 6.0 * (k1p + 2 * k2p + 2 * k3p + k4p)
            v = v + dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
            P[j + 1], Vs[j + 1] = phi, v
        for m, spec in enumerate(specs):
            tk = times[m][k]
            x = np.clip((tk - t0) / dt, 0.0, n_steps - 1e-9)
            j = np.floor(x).astype(int)
            u = x - j
            h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
            h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
            ang = h00 * P[j, m] + h10 * dt * Vs[j, m] + h01 * P[j + 1, m] + h11 * dt * Vs[j + 1, m]
            spd = (1 - u) * Vs[j, m] + u * Vs[j + 1, m]
            i = spec.current_A * np.sin(w * (tk - t0))
            parts[m].append(
                pd.DataFrame(
                    {
                        "time_s": tk,
                        "current_A": i,
                        "angle_rad": ang,
                        "voltage_V": base.MOTOR_RESISTANCE_OHM * i
                        + base.TORQUE_CONSTANT_NM_PER_A * spec.gear_ratio * spd,
                        "drive_frequency_Hz": f,
                    }
                )
            )
    return [
        base.apply_sensors(pd.concat(p, ignore_index=True), r)
        for p, r in zip(parts, rngs, strict=True)
    ]


def sidecar(spec: MotorSweepSpec, seed: int) -> dict:
    """The sweep's sidecar, with the optional ``drive.no_load_current_A``, ``supply_voltage_V``."""
    return {
        "kind": "driveline_sweep",
        "recorded": "2026-05-06T09:00:00Z",
        "rig": "synthetic drive-line rig after ISMA2018 (NRF52, PmodHB3, L18P003S05, AS5600), "
        f"gear pair N = {spec.gear_ratio:g}",
        "operator": "synthetic lab",
        "notes": (
            "Generated constant-current stepped sweep of a gear-swap series (same wing, "
            "spring and motor; form quadratic-damping-motor); magnitudes and sources in "
            "fwav_ident.synth.driveline_motor."
        ),
        "load": dict(spec.load),
        "drive": {
            "gear_ratio": spec.gear_ratio,
            "spring_Nm_per_rad": base.SPRING_NM_PER_RAD,
            "motor_resistance_ohm": base.MOTOR_RESISTANCE_OHM,
            "torque_constant_Nm_per_A": base.TORQUE_CONSTANT_NM_PER_A,
            "no_load_current_A": NO_LOAD_CURRENT_A,
            "supply_voltage_V": SUPPLY_VOLTAGE_V,
        },
        "excitation": {"current_amplitude_A": spec.current_A, "dwell_s": spec.dwell_s},
        "air": {"density_kg_m3": base.AIR_DENSITY_KG_M3},
        "synthetic": {
            "generator": "fwav_ident.synth.driveline_motor",
            "seed": int(seed),
            "truth": {"driveline": truth(spec)},
        },
    }


def _comments(spec: MotorSweepSpec) -> list[str]:
    return [
        f"drive-line gear-swap sweep {spec.stem}: load {spec.load['name']} "
        f"({spec.load['type']}), gear ratio {spec.gear_ratio:g}",
        f"constant current amplitude {spec.current_A:g} A",
        f"{len(spec.frequencies_Hz)} dwells of {spec.dwell_s:g} s, "
        f"{spec.frequencies_Hz[0]:g}-{spec.frequencies_Hz[-1]:g} Hz, logged at 1 kHz",
    ]


def write_sweeps(out_dir, specs, seed: int, first_index: int) -> list:
    """Simulate the sweeps together and write each (CSV + sidecar); returns the CSV paths.

    Sweep ``k`` draws its noise from ``default_rng([seed, first_index + k])``.
    """
    from pathlib import Path

    from fwav_ident.synth.csvwrite import write_log

    specs = list(specs)
    if not specs:
        return []
    rngs = [np.random.default_rng([int(seed), int(first_index + k)]) for k in range(len(specs))]
    out = []
    for spec, df in zip(specs, simulate_sweeps(specs, rngs), strict=True):
        csv, _ = write_log(
            Path(out_dir) / f"{spec.stem}.csv",
            df,
            sidecar(spec, seed),
            _comments(spec),
            float_format="%.8g",
        )
        out.append(csv)
    return out
