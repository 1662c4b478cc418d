"""Synthetic drive-line sweeps: constant-current stepped-frequency sweeps on the [ISMA2018] rig.

Each log is a stepped sweep over 16–26 Hz (docs/equations.md section 11 items 25 and 30): the motor current is held at
a constant amplitude for a dwell at each frequency (lowered near the resonance of the lightly damped
inertia beams, as the source did to protect the rig), the equation of motion of
:mod:`fwav_ident.models.driveline` is integrated dwell by dwell with ``solve_ivp`` carrying the
state over, and the signals are sampled as the rig's sensors do ([ISMA2018, sec. 2.1.4]): a
12-bit AS5600 angle plus noise, a ±3 A Hall sensor on a 14-bit ADC plus noise, the terminal
voltage, a 1 kHz clock with jitter and dropped samples.

The rig constants follow docs/equations.md section 4.5: one spring ``K_s = 9.815e-3 N m/rad`` and one
drive-line inertia ``J0 = 2.691e-7 kg m^2`` reproduce all eight natural frequencies of [ISMA2018]
Tables 1–2 with the tabulated ``J`` read as the load inertia; the motor is the source's
(R = 1.4 ohm, K_t = 8.1e-4 N m/A) with gear ratio 13.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from fwav_ident.models.driveline import aero_damping, natural_frequency

#: Rig constants (docs/equations.md section 4.5 and [ISMA2018, sec. 2.2.2]).
SPRING_NM_PER_RAD = 9.815e-3
DRIVELINE_INERTIA_KG_M2 = 2.691e-7
GEAR_RATIO = 13.0
MOTOR_RESISTANCE_OHM = 1.4
TORQUE_CONSTANT_NM_PER_A = 8.1e-4
AIR_DENSITY_KG_M3 = 1.225

#: Sensor model (docs/equations.md section 11 items 31; docs/equations.md section 4.5 on the ADC resolution).
SAMPLE_RATE_HZ = 1000.0
ANGLE_LSB_RAD = 2 * np.pi / 4096          # AS5600, 12 bit per revolution
ANGLE_NOISE_RAD = 0.002
CURRENT_LSB_A = 6.0 / 2**14               # ±3 A over 14 bit
CURRENT_NOISE_A = 0.5e-3
VOLTAGE_LSB_V = 10.0 / 2**12
VOLTAGE_NOISE_V = 2e-3
JITTER_S = 30e-6
DROP_FRACTION = 0.003


@dataclass(frozen=True)
class SweepSpec:
    """One synthetic sweep: load, truth and excitation."""

    stem: str
    load: dict
    B_l: float
    C_D: float
    current_A: float
    current_low_A: float | None = None     # used within ``low_band_Hz`` of f0
    low_band_Hz: float = 2.5
    frequencies_Hz: tuple[float, ...] = tuple(np.round(np.arange(16.0, 26.01, 0.5), 3))
    dwell_s: float = 2.5
    vendor_columns: bool = False           # non-canonical names/units, no frequency column


def _beam(name, inertia, length):
    return {"type": "inertia_beam", "name": name, "inertia_kg_m2": inertia, "length_m": length}


def _wing(name, inertia, length, chord):
    return {"type": "wing_1dof", "name": name, "inertia_kg_m2": inertia, "length_m": length,
            "mean_chord_m": chord, "r3_hat": 0.57, "n_wings": 2}


#: The shipped examples: [ISMA2018, Table 1] beams 1–3 and Table 2 wings 4–5 (1-DOF, 90 deg).
EXAMPLES: tuple[SweepSpec, ...] = (
    SweepSpec("beam1_sweep", _beam("example-beam1", 2.82e-7, 0.080), 5.0e-6, 0.0, 0.20, 0.05),
    SweepSpec("beam2_sweep", _beam("example-beam2", 2.37e-7, 0.075), 5.0e-6, 0.0, 0.20, 0.05),
    SweepSpec("beam3_sweep", _beam("example-beam3", 2.03e-7, 0.068), 5.0e-6, 0.0, 0.20, 0.05,
              vendor_columns=True),
    SweepSpec("wing4_sweep_lo", _wing("example-wing4", 3.64e-7, 0.0633, 0.020), 6.0e-6, 3.4, 0.15),
    SweepSpec("wing4_sweep_hi", _wing("example-wing4", 3.64e-7, 0.0633, 0.020), 6.0e-6, 3.4, 0.30),
    SweepSpec("wing5_sweep_lo", _wing("example-wing5", 3.40e-7, 0.0600, 0.019), 6.0e-6, 3.4, 0.15),
    SweepSpec("wing5_sweep_hi", _wing("example-wing5", 3.40e-7, 0.0600, 0.019), 6.0e-6, 3.4, 0.30,
              vendor_columns=False),
)


def truth(spec: SweepSpec) -> dict[str, float]:
    """True ``J_s, B_l, C_D`` of a sweep (``J_s = J_L + J0``)."""
    return {"J_s": float(f"{spec.load['inertia_kg_m2'] + DRIVELINE_INERTIA_KG_M2:.6g}"),
            "B_l": spec.B_l, "C_D": spec.C_D}


def b_aero(spec: SweepSpec) -> float:
    """Aerodynamic damping of a sweep's load (0 for a beam). [kg m^2]"""
    if spec.load["type"] == "inertia_beam":
        return 0.0
    ld = spec.load
    return float(aero_damping(rho=AIR_DENSITY_KG_M3, R_w=ld["length_m"], c_mean=ld["mean_chord_m"],
                              r3_hat=ld["r3_hat"], C_D=spec.C_D, n_wings=ld["n_wings"]))


def dwell_currents(spec: SweepSpec) -> np.ndarray:
    """Current amplitude of each dwell (lowered near f0 when ``current_low_A`` is set). [A]"""
    f0 = float(natural_frequency(SPRING_NM_PER_RAD, truth(spec)["J_s"]))
    f = np.asarray(spec.frequencies_Hz)
    if spec.current_low_A is None:
        return np.full(f.shape, spec.current_A)
    return np.where(np.abs(f - f0) <= spec.low_band_Hz, spec.current_low_A, spec.current_A)


def simulate_sweep(spec: SweepSpec, rng: np.random.Generator, *, rtol: float = 1e-10) -> pd.DataFrame:
    """Integrate a sweep dwell by dwell and sample it with the rig's sensors (canonical names).

    ``rtol`` is the integrator's relative tolerance (1e-10 for the shipped files; 1e-8 already
    keeps the integration error far below the sensor noise).

    Returns
    -------
    pandas.DataFrame
        ``time_s, current_A, angle_rad, voltage_V, drive_frequency_Hz`` as measured.
    """
    tr = truth(spec)
    Bl, Ba = tr["B_l"], b_aero(spec)
    return integrate_and_sample(spec.frequencies_Hz, dwell_currents(spec), spec.dwell_s,
                                J_s=tr["J_s"], K_s=SPRING_NM_PER_RAD, N=GEAR_RATIO,
                                damping=lambda v: (Bl * v, Ba * abs(v) * v), rng=rng, rtol=rtol)


def integrate_and_sample(frequencies_Hz, currents_A, dwell_s, *, J_s, K_s, N, damping, rng,
                         rtol=1e-10, K_t=TORQUE_CONSTANT_NM_PER_A, R=MOTOR_RESISTANCE_OHM,
                         atol=1e-13) -> pd.DataFrame:
    """Integrate a stepped constant-current sweep dwell by dwell and sample it like the rig.

    Parameters
    ----------
    frequencies_Hz, currents_A : sequence of float
        Drive frequency [Hz] and current amplitude [A] of each dwell.
    dwell_s : float
        Dwell length. [s]
    J_s, K_s, N : float
        Inertia at the load [kg m^2], spring [N m/rad], gear ratio [-].
    damping : callable
        The damping torques at the load as a function of the stroke speed (scalar), as a tuple
        of terms (subtracted in order). [N m]
    rng : numpy.random.Generator
        Source of the clock jitter, sensor noise and dropped samples.
    rtol, atol : float, optional
        Integrator tolerances.
    K_t, R : float, optional
        Torque constant [N m/A] and resistance [ohm] (terminal voltage ``R i + K_t N phi_dot``).

    Returns
    -------
    pandas.DataFrame
        ``time_s, current_A, angle_rad, voltage_V, drive_frequency_Hz`` as measured.
    """
    J, K = J_s, K_s
    gain = N * K_t
    y = np.zeros(2)
    parts = []
    for k, (f, amp) in enumerate(zip(frequencies_Hz, currents_A, strict=True)):
        t0 = k * dwell_s
        w = 2 * np.pi * f

        def rhs(t, s, w=w, amp=amp, t0=t0):
            i = amp * np.sin(w * (t - t0))
            x = gain * i
            for term in damping(s[1]):
                x = x - term
            return [s[1], (x - K * s[0]) / J]

        tk = sample_times(rng, t0, dwell_s)
        sol = solve_ivp(rhs, (t0, t0 + dwell_s), y, method="DOP853", rtol=rtol, atol=atol,
                        dense_output=True)
        phi, dphi = sol.sol(tk)
        y = sol.y[:, -1]
        i = amp * np.sin(w * (tk - t0))
        parts.append(pd.DataFrame({"time_s": tk, "current_A": i, "angle_rad": phi,
                                   "voltage_V": R * i + K_t * N * dphi, "drive_frequency_Hz": f}))
    return apply_sensors(pd.concat(parts, ignore_index=True), rng)


def sample_times(rng: np.random.Generator, t0: float, dwell_s: float) -> np.ndarray:
    """Sample times of one dwell: the 1 kHz clock with jitter (non-decreasing). [s]"""
    n = int(round(dwell_s * SAMPLE_RATE_HZ))
    tk = t0 + np.arange(n) / SAMPLE_RATE_HZ
    tk = np.clip(tk + np.clip(rng.normal(0, JITTER_S, n), -4 * JITTER_S, 4 * JITTER_S),
                 t0, t0 + dwell_s)
    return np.maximum.accumulate(tk)


def apply_sensors(df: pd.DataFrame, rng: np.random.Generator) -> pd.DataFrame:
    """Sensor noise and quantisation, rounded clock, dropped samples and one 25 ms dropout."""
    n = len(df)
    df["angle_rad"] = _quantise(df["angle_rad"] + rng.normal(0, ANGLE_NOISE_RAD, n), ANGLE_LSB_RAD)
    df["current_A"] = _quantise(df["current_A"] + rng.normal(0, CURRENT_NOISE_A, n), CURRENT_LSB_A)
    df["voltage_V"] = _quantise(df["voltage_V"] + rng.normal(0, VOLTAGE_NOISE_V, n), VOLTAGE_LSB_V)
    df["time_s"] = np.round(df["time_s"].to_numpy(), 6)
    keep = rng.random(n) >= DROP_FRACTION
    burst = int(rng.integers(n // 4, 3 * n // 4))
    keep[burst:burst + 25] = False                       # one 25 ms radio/USB dropout
    df = df[keep].reset_index(drop=True)
    return df[~df["time_s"].duplicated()].reset_index(drop=True)


def _quantise(x, lsb):
    return np.round(np.asarray(x, dtype=float) / lsb) * lsb


def sidecar(spec: SweepSpec, seed: int) -> dict:
    """The sweep's sidecar (docs/data-contract.md section 3, driveline example)."""
    sc = {"kind": "driveline_sweep", "recorded": "2026-05-04T09:00:00Z",
          "rig": "synthetic drive-line rig after [ISMA2018] (NRF52, PmodHB3, L18P003S05, AS5600)",
          "operator": "synthetic lab",
          "notes": ("Generated constant-current stepped sweep; K_s and J0 from docs/equations.md section 4.5, "
                    "load inertia from [ISMA2018, Tables 1-2]."),
          "load": dict(spec.load),
          "drive": {"gear_ratio": GEAR_RATIO, "spring_Nm_per_rad": SPRING_NM_PER_RAD,
                    "motor_resistance_ohm": MOTOR_RESISTANCE_OHM,
                    "torque_constant_Nm_per_A": TORQUE_CONSTANT_NM_PER_A},
          "excitation": {"current_amplitude_A": spec.current_A, "dwell_s": spec.dwell_s},
          "air": {"density_kg_m3": AIR_DENSITY_KG_M3}}
    if spec.vendor_columns:
        sc["columns"] = {"time": {"name": "Time (ms)", "unit": "ms"},
                         "current": {"name": "I_motor [mA]", "unit": "mA"},
                         "angle": {"name": "Stroke [deg]", "unit": "deg"},
                         "voltage": {"name": "U_motor [mV]", "unit": "mV"}}
    sc["synthetic"] = {"generator": "fwav_ident.synth.driveline", "seed": int(seed),
                       "truth": {"driveline": truth(spec)}}
    return sc


def _vendor_table(df: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame({"Time (ms)": np.round(df["time_s"] * 1e3, 3),
                         "I_motor [mA]": np.round(df["current_A"] * 1e3, 4),
                         "Stroke [deg]": np.round(np.degrees(df["angle_rad"]), 4),
                         "U_motor [mV]": np.round(df["voltage_V"] * 1e3, 2)})


def _comments(spec: SweepSpec) -> list[str]:
    return [f"drive-line sweep {spec.stem}: load {spec.load['name']} ({spec.load['type']})",
            f"constant current amplitude {spec.current_A:g} A"
            + (f", lowered to {spec.current_low_A:g} A within {spec.low_band_Hz:g} Hz of resonance"
               if spec.current_low_A else ""),
            f"{len(spec.frequencies_Hz)} dwells of {spec.dwell_s:g} s, "
            f"{spec.frequencies_Hz[0]:g}-{spec.frequencies_Hz[-1]:g} Hz, logged at 1 kHz"]


def write_sweep(out_dir: str | os.PathLike, spec: SweepSpec, seed: int, index: int = 0) -> Path:
    """Simulate and write one sweep (CSV + sidecar); returns the CSV path."""
    from fwav_ident.synth.csvwrite import write_log

    rng = np.random.default_rng([int(seed), int(index)])
    df = simulate_sweep(spec, rng)
    table = _vendor_table(df) if spec.vendor_columns else df
    csv, _ = write_log(Path(out_dir) / f"{spec.stem}.csv", table, sidecar(spec, seed),
                       _comments(spec), float_format="%.8g")
    return csv


def write_driveline_examples(out_dir: str | os.PathLike, seed: int = 1,
                             specs: tuple[SweepSpec, ...] = EXAMPLES,
                             motor_specs: tuple | None = None) -> list[Path]:
    """Write the example drive-line sweeps into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Target folder (``raw_data/driveline_sweep`` for the shipped examples).
    seed : int, optional
        Seed of the sensor noise (each file draws from ``default_rng([seed, index])``).
    specs : tuple of SweepSpec, optional
        The sweeps to write; default :data:`EXAMPLES`.
    motor_specs : tuple of MotorSweepSpec, optional
        Gear-swap sweeps (form ``quadratic-damping-motor``); default
        :data:`fwav_ident.synth.driveline_motor.EXAMPLES`, ``()`` for none.

    Returns
    -------
    list of Path
        The CSV files written (each with its ``.yaml`` sidecar), followed by the gear-swap sweeps
        of :mod:`fwav_ident.synth.driveline_motor` (noise indices after those of ``specs``) when
        ``motor_specs`` is not empty.
    """
    from fwav_ident.synth import driveline_motor

    motor = driveline_motor.EXAMPLES if motor_specs is None else motor_specs
    out = [write_sweep(out_dir, s, seed, k) for k, s in enumerate(specs)]
    return out + driveline_motor.write_sweeps(out_dir, motor, seed, len(specs))


if __name__ == "__main__":  # pragma: no cover - regenerate the shipped examples
    import sys

    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("raw_data/driveline_sweep")
    for p in write_driveline_examples(target, seed=1):
        print(p, p.stat().st_size)
