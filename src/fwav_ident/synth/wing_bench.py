"""Synthetic wing-bench logs: wings A-D flapping on a load cell (docs/data-contract.md section 6).

For each wing of ``config/vehicle.yaml`` the lab writes three wind-tunnel logs (3, 5 and 7 m/s)
and one still-air log. Every log runs the same six dwells, 3 frequencies (3, 4, 5 Hz) x 2
amplitudes (0.35, 0.5 rad), each framed by rests of 2.5 s with the wing stopped at the stroke's
mean angle (``stand.tare: rests``).

Physics: the vehicle model's own cycle solver with the prescribed stroke
(:func:`fwav_ident.models.bench.solve_prescribed`) at a finer discretisation than the fit uses
(32 strips x 256 steps; the fit uses 16 x 64), flexible structure ``fd``, at the true wing
parameters below. The load cell measures the root reaction of both wings: aerodynamic force plus
the wings' inertial force (about 1-3 N peak-to-peak along the body's up axis at these dwells, as
large as the aerodynamic lift; its cycle mean is zero). During a rest the cell carries the
stopped wing's steady aerodynamic load (tunnel running), which the rest tare removes together
with the zero; the fit models the same difference.

Each dwell starts with two cycles whose amplitude ramps up (raised cosine; forces scaled with
it, not solved: they are the transient the dwell finder drops) followed by 12 steady cycles.

Truth (``synthetic.truth.wing``), chosen from structure, not from any published lift:

- ``GJ_Nm2``: the first torsion mode of a uniform cantilever, ``f_t = sqrt(GJ / I_p) / (4 R)``,
  put at :data:`TORSION_MODE_HZ` = 7 Hz for every wing (1.75 x the 4 Hz flight-test flapping
  frequency, 1.4 x the bench's highest 5 Hz), with ``I_p`` the polar inertia per span about the
  spar: structural ``m' (gyration c)^2`` plus the flat plate's added inertia about its leading
  edge ``pi rho (c/2)^4 (1/8 + 1)`` at the mean chord. So ``GJ = I_p (4 R f_t)^2``, which gives
  about 0.15 N m^2 for wing C and scales as ``R^2 I_p`` (roughly ``R^6`` for this geometrically
  similar family: 0.046 for A ... 0.25 for D).
- ``gk_k2`` = 2.5 for every wing (an aerofoil property; middle of its 1-5 range).
- ``EI_Nm2``: the config value (the same carbon rod in every wing; not identified).

Sensor effects (stated, realistic for a 6-axis Nano17-class cell on a flapping rig): white
noise 0.02 N RMS per axis at 200 Hz; zero offset (lift 0.8 N, thrust -0.3 N) plus a slow drift
(linear 0.05 N over the log plus a 0.01 N sine of 300 s period), removed by the rest tare;
encoder angle quantised to 0.1 deg with 0.05 deg noise. Columns use instrument names mapped in
the sidecar: ``t [s]``, ``Fz [N]`` (cell z down: ``scale: -1``), ``Fx [N]`` (forward),
``enc [deg]``.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from fwav_ident.models.bench import single_blas_thread, solve_prescribed
from fwav_ident.models.cycle import cycle_options_from_config
from fwav_ident.models.wing import Wing
from fwav_ident.synth.csvwrite import write_log
from fwav_ident.vehicle_config import wing_from_config

GENERATOR = "fwav_ident.synth.wing_bench"
SERVO_MODEL = "example-futaba-s9352hv"
WINGS = ("A", "B", "C", "D")
AIRSPEEDS_M_S = (3.0, 5.0, 7.0)
FREQUENCIES_HZ = (3.0, 4.0, 5.0)
AMPLITUDES_RAD = (0.35, 0.5)
MOUNT_ANGLE_RAD = 0.3
MEAN_ANGLE_RAD = 0.05
TORSION_MODE_HZ = 7.0
GK_K2_TRUTH = 2.5
FS_HZ = 200.0
REST_S = 2.5
RAMP_CYCLES = 2
STEADY_CYCLES = 12
#: Discretisation of the generator (the fit's default is 16 x 64).
TRUTH_SOLVER = {"n_strips": 32, "n_steps": 256, "structure": "fd", "tolerance": 1e-6}
NOISE = {"force_N": 0.02, "angle_deg": 0.05, "angle_quantum_deg": 0.1}
ZERO = {"lift_N": 0.8, "thrust_N": -0.3}
DRIFT = {"linear_N": 0.05, "sine_N": 0.01, "sine_period_s": 300.0}

COLUMNS: dict[str, dict] = {
    "time": {"name": "t [s]", "unit": "s"},
    "lift": {"name": "Fz [N]", "unit": "N", "scale": -1},
    "thrust": {"name": "Fx [N]", "unit": "N"},
    "angle": {"name": "enc [deg]", "unit": "deg"},
}


def torsion_gj(wing: Wing, mode_Hz: float = TORSION_MODE_HZ, rho: float = 1.225) -> float:
    """Torsional stiffness that puts the first torsion mode of ``wing`` at ``mode_Hz``. [N m^2]

    Parameters
    ----------
    wing : Wing
        Geometry and mass (``gyration_frac`` about the spar).
    mode_Hz : float
        First torsion frequency of a uniform cantilever, ``sqrt(GJ/I_p)/(4R)``. [Hz]
    rho : float
        Air density of the added inertia. [kg/m^3]

    Returns
    -------
    float
        ``GJ = I_p (4 R f)^2`` with ``I_p`` structural plus added polar inertia per span at the
        mean chord. [N m^2]
    """
    c = 0.5 * (wing.root_chord_m + wing.tip_chord_m)
    m_span = wing.mass_kg / wing.semispan_m
    i_struct = m_span * (wing.gyration_frac * c) ** 2
    i_added = np.pi * rho * (0.5 * c) ** 4 * (1.0 / 8.0 + 1.0)
    return float((i_struct + i_added) * (4.0 * wing.semispan_m * mode_Hz) ** 2)


def wing_truth(name: str, vehicle_cfg: dict) -> dict[str, float]:
    """True ``GJ_Nm2``, ``gk_k2``, ``EI_Nm2`` of a wing (see the module docstring)."""
    w = wing_from_config(name, vehicle_cfg)
    return {"GJ_Nm2": round(torsion_gj(w), 4), "gk_k2": GK_K2_TRUTH, "EI_Nm2": w.EI_root_Nm2}


def truth_options(vehicle_cfg: dict, truth: dict[str, float], **solver) -> dict:
    """Cycle options of the generator at ``truth`` (aero ``gk_k2`` replaced)."""
    opt = cycle_options_from_config(vehicle_cfg, **{**TRUTH_SOLVER, **solver})
    opt["aero"] = {**opt["aero"], "gk_k2": float(truth["gk_k2"])}
    return opt


def truth_wing(name: str, vehicle_cfg: dict, truth: dict[str, float]) -> Wing:
    """The config wing with the true ``GJ_Nm2`` and ``EI_Nm2``."""
    return replace(
        wing_from_config(name, vehicle_cfg),
        GJ_Nm2=float(truth["GJ_Nm2"]),
        EI_root_Nm2=float(truth["EI_Nm2"]),
    )


def _envelope(n_cycles_ramp: int, theta: np.ndarray) -> np.ndarray:
    """Raised-cosine amplitude ramp over the first ``n_cycles_ramp`` cycles of phase ``theta``."""
    x = np.clip(theta / (2 * np.pi * n_cycles_ramp), 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * x)


def bench_log(
    wing: Wing,
    options: dict,
    airspeed_m_s: float,
    rng: np.random.Generator,
    dwells=None,
    mount_angle_rad: float = MOUNT_ANGLE_RAD,
    mean_rad: float = MEAN_ANGLE_RAD,
) -> pd.DataFrame:
    """Canonical wing-bench table (``time_s, lift_N, thrust_N, angle_rad``) with sensor effects.

    Parameters
    ----------
    wing : Wing
        The wing at its true parameters.
    options : dict
        Cycle options of the generator (:func:`truth_options`).
    airspeed_m_s : float
        Tunnel speed, 0 for still air. [m/s]
    rng : numpy.random.Generator
        Noise source.
    dwells : sequence of (float, float), optional
        ``(frequency_Hz, amplitude_rad)`` per dwell; default the 3 x 2 design.
    mount_angle_rad, mean_rad : float
        Mount angle and mean stroke angle (the wing rests there). [rad]

    Returns
    -------
    DataFrame
        Canonical columns in SI (lift positive up, thrust positive forward, both wings).
    """
    if dwells is None:
        dwells = [(f, a) for f in FREQUENCIES_HZ for a in AMPLITUDES_RAD]
    _, rest = solve_prescribed(
        airspeed_m_s,
        mount_angle_rad,
        FREQUENCIES_HZ[0],
        0.0,
        wing,
        mean_rad=mean_rad,
        options=options,
    )
    rest_l, rest_t = rest.mean_lift_N, rest.mean_thrust_N
    dt = 1.0 / FS_HZ
    parts_t, parts_a, parts_l, parts_x = [], [], [], []
    t0 = 0.0

    def add_rest():
        nonlocal t0
        tr = t0 + np.arange(int(round(REST_S * FS_HZ))) * dt
        parts_t.append(tr)
        parts_a.append(np.full(tr.size, mean_rad))
        parts_l.append(np.full(tr.size, rest_l))
        parts_x.append(np.full(tr.size, rest_t))
        t0 = tr[-1] + dt

    add_rest()
    for f, amp in dwells:
        _, rr = solve_prescribed(
            airspeed_m_s, mount_angle_rad, f, amp, wing, mean_rad=mean_rad, options=options
        )
        n_c = RAMP_CYCLES + STEADY_CYCLES
        td = t0 + np.arange(int(round(n_c / f * FS_HZ))) * dt
        theta = 2 * np.pi * f * (td - t0)
        env = _envelope(RAMP_CYCLES, theta)
        grid = 2 * np.pi * np.arange(rr.t_s.size) / rr.t_s.size
        th = np.mod(theta, 2 * np.pi)
        lift = np.interp(th, grid, rr.lift_N, period=2 * np.pi)
        thrust = np.interp(th, grid, rr.thrust_N, period=2 * np.pi)
        parts_t.append(td)
        parts_a.append(mean_rad + env * amp * np.sin(theta))
        parts_l.append(rest_l + env * (lift - rest_l))
        parts_x.append(rest_t + env * (thrust - rest_t))
        t0 = td[-1] + dt
        add_rest()
    t = np.concatenate(parts_t)
    drift = DRIFT["linear_N"] * t / t[-1] + DRIFT["sine_N"] * np.sin(
        2 * np.pi * t / DRIFT["sine_period_s"]
    )
    n = t.size
    lift = (
        np.concatenate(parts_l) + ZERO["lift_N"] + drift + NOISE["force_N"] * rng.standard_normal(n)
    )
    thrust = (
        np.concatenate(parts_x)
        + ZERO["thrust_N"]
        - 0.5 * drift
        + NOISE["force_N"] * rng.standard_normal(n)
    )
    q = np.deg2rad(NOISE["angle_quantum_deg"])
    angle = np.concatenate(parts_a) + np.deg2rad(NOISE["angle_deg"]) * rng.standard_normal(n)
    angle = np.round(angle / q) * q
    return pd.DataFrame({"time_s": t, "lift_N": lift, "thrust_N": thrust, "angle_rad": angle})


def _instrument_table(df: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame(
        {
            COLUMNS["time"]["name"]: df["time_s"].round(4),
            COLUMNS["lift"]["name"]: -df["lift_N"],
            COLUMNS["thrust"]["name"]: df["thrust_N"],
            COLUMNS["angle"]["name"]: np.rad2deg(df["angle_rad"]).round(2),
        }
    )


def write_wing_bench_examples(
    out_dir: str | os.PathLike,
    seed: int = 2026,
    vehicle_cfg: dict | None = None,
    wings: tuple[str, ...] = WINGS,
) -> list[Path]:
    """Write the wing-bench example logs of every wing into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Target folder (``raw_data/wing_bench``).
    seed : int
        Base seed; each log derives its own.
    vehicle_cfg : dict, optional
        Parsed ``config/vehicle.yaml``; default the repository's.
    wings : tuple of str
        Wings to write.

    Returns
    -------
    list of Path
        CSV and sidecar paths.
    """
    with single_blas_thread():
        return _write_examples(Path(out_dir), seed, vehicle_cfg, wings)


def _write_examples(out: Path, seed: int, vehicle_cfg: dict | None, wings) -> list[Path]:
    if vehicle_cfg is None:
        import yaml

        cfg_path = Path(__file__).resolve().parents[3] / "config" / "vehicle.yaml"
        vehicle_cfg = yaml.safe_load(cfg_path.read_text(encoding="utf-8"))
    written: list[Path] = []
    for iw, name in enumerate(wings):
        truth = wing_truth(name, vehicle_cfg)
        wing = truth_wing(name, vehicle_cfg, truth)
        opt = truth_options(vehicle_cfg, truth)
        for iu, speed in enumerate((0.0, *AIRSPEEDS_M_S)):
            s = seed + 17 * iw + iu
            df = bench_log(wing, opt, speed, np.random.default_rng(s))
            stem = f"wing{name}_still_air" if speed == 0 else f"wing{name}_tunnel_{speed:g}ms"
            sidecar = {
                "kind": "wing_bench",
                "rig": "synthetic wing bench: wing pair on a 6-axis load cell, servo-driven",
                "notes": (
                    f"{len(FREQUENCIES_HZ) * len(AMPLITUDES_RAD)} dwells (3/4/5 Hz x "
                    "0.35/0.5 rad), 2.5 s rests; generated at 32 strips x 256 steps; "
                    "load-cell noise 0.02 N RMS, zero drift 0.05 N linear + 0.01 N slow "
                    "sine; encoder 0.1 deg"
                ),
                "servo": {"model": SERVO_MODEL},
                "wing": {"name": name},
                "stand": {
                    "airspeed_m_s": float(speed),
                    "mount_angle_rad": MOUNT_ANGLE_RAD,
                    "load_cell": "ATI Nano17 (synthetic)",
                    "tare": "rests",
                },
                "columns": COLUMNS,
                "synthetic": {"generator": GENERATOR, "seed": s, "truth": {"wing": truth}},
            }
            written.extend(
                write_log(
                    out / f"{stem}.csv",
                    _instrument_table(df),
                    sidecar,
                    comments=[f"synthetic wing bench, wing {name}, airspeed {speed:g} m/s"],
                    float_format="%.5g",
                )
            )
    return written
