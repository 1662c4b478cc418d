"""Synthetic dynamometer logs of a Futaba-S9352HV-class servo (docs/model-forms.md section 1).

At each bench-supply voltage the technician runs one load sweep:

1. free run at full command for 1 s;
2. full command while the brake torque rises from zero to stall: the servo stays on its
   bandwidth line, ``saturated = 1``;
3. brake released, then partial commands (30–85 % of the line's speed at that torque) while the
   brake steps the load up again: samples *below* the line, ``saturated = 0``.

Sensor effects (fixed by the issue): torque noise σ = 5 mN m, speed σ = 0.05 rad/s, current
σ = 10 mA, voltage σ = 5 mV, 200 Hz with sample-time jitter (σ = 0.2 ms, timestamps logged as
measured), a few dropped samples, and a 30 mΩ lead resistance so the servo's supply voltage
sags with current (the fit uses the logged voltage of every sample). Columns carry instrument
names and units (``Time (ms)``, ``Torque [mN*m]``, ``Speed [rpm]``, ``Supply [mV]``,
``Current [mA]``), mapped in the sidecar.

The true parameters give ``omega_0`` = 25.8 rad/s at 8.4 V and 13.2 rad/s at 6.0 V
(docs/equations.md section 1.2, check D8) and a stall torque of 1.50–2.51 N m over 6.0–8.4 V.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from fwav_ident.models import servo
from fwav_ident.synth.csvwrite import write_log

#: True parameters of the synthetic servo (form ``linear-bandwidth``).
TRUTH: dict[str, float] = {"a0": -1.02, "a1": 0.42, "b0": -18.3, "b1": 5.25,
                           "i0": 0.35, "k_tau": 0.45}

#: Bench-supply set points of the example sweeps. [V]
VOLTAGES_V: tuple[float, ...] = (6.0, 6.6, 7.4, 8.2)

#: Group of the examples (``servo.model``; examples start with ``example-``).
SERVO_MODEL = "example-futaba-s9352hv"

FS_HZ = 200.0
NOISE = {"torque_Nm": 0.005, "speed_rad_s": 0.05, "current_A": 0.010, "voltage_V": 0.005}
JITTER_S = 2e-4
LEAD_RESISTANCE_OHM = 0.03
N_DROPPED = 6
GENERATOR = "fwav_ident.synth.dynamometer"

#: Instrument column names and units, as the sidecar maps them.
COLUMNS: dict[str, dict[str, str]] = {
    "time": {"name": "Time (ms)", "unit": "ms"},
    "voltage": {"name": "Supply [mV]", "unit": "mV"},
    "current": {"name": "Current [mA]", "unit": "mA"},
    "torque": {"name": "Torque [mN*m]", "unit": "mN*m"},
    "speed": {"name": "Speed [rpm]", "unit": "rpm"},
}
RAD_S_PER_RPM = 2.0 * np.pi / 60.0


def _current(torque, voltage, truth):
    """Supply current of the truth: form ``linear-bandwidth``, or ``-i0v`` when it has ``i0_v``."""
    i0 = truth["i0"]
    if "i0_v" in truth:
        i0 = servo.no_load_current(voltage, truth["i0"], truth["i0_v"],
                                   truth.get("v_ref", servo.V_REF_DEFAULT))
    return servo.supply_current(torque, i0, truth["k_tau"])


def sweep_profile(v_set, truth=TRUTH, fs=FS_HZ, rng=None, *, t_free=1.0, t_ramp=8.0,
                  t_partial=6.0):
    """Noise-free sweep at one supply set point, in SI units.

    Parameters
    ----------
    v_set : float
        Bench-supply set point (before the lead drop). [V]
    truth : dict
        ``a0, a1, b0, b1, i0, k_tau`` of the servo; with ``i0_v`` (and optionally ``v_ref``) the
        no-load current follows form ``linear-bandwidth-i0v``.
    fs : float
        Nominal sample rate. [Hz]
    rng : numpy.random.Generator
        Draws the partial-command levels.
    t_free, t_ramp, t_partial : float
        Durations of the three phases. [s]

    Returns
    -------
    pandas.DataFrame
        ``time_s`` (nominal), ``voltage_V`` (servo terminal), ``current_A``, ``torque_Nm``,
        ``speed_rad_s``, ``saturated``.
    """
    rng = np.random.default_rng(0) if rng is None else rng
    n_free, n_ramp, n_part = (int(round(t * fs)) for t in (t_free, t_ramp, t_partial))
    bw = {k: truth[k] for k in ("a0", "a1", "b0", "b1")}
    # a fixed-point iteration for the lead drop: V = v_set - R*I(tau), with tau from the line
    frac = np.concatenate([np.zeros(n_free), np.linspace(0.0, 1.0, n_ramp)])
    volt = np.full(frac.size, float(v_set))
    for _ in range(4):
        tau = servo.stall_torque(volt, bw["a0"], bw["a1"]) * frac
        volt = v_set - LEAD_RESISTANCE_OHM * _current(tau, volt, truth)
    tau = servo.stall_torque(volt, bw["a0"], bw["a1"]) * frac
    speed = servo.max_speed(tau, volt, **bw)
    sat = np.ones(frac.size, dtype=int)
    # partial command: load steps up to 80 % of stall, command 30-85 % of the line's speed
    n_steps = 12
    levels = np.repeat(np.linspace(0.05, 0.8, n_steps), int(np.ceil(n_part / n_steps)))[:n_part]
    command = np.repeat(rng.uniform(0.3, 0.85, n_steps), int(np.ceil(n_part / n_steps)))[:n_part]
    v_p = np.full(n_part, float(v_set))
    for _ in range(4):
        tau_p = servo.stall_torque(v_p, bw["a0"], bw["a1"]) * levels
        v_p = v_set - LEAD_RESISTANCE_OHM * _current(tau_p, v_p, truth)
    tau_p = servo.stall_torque(v_p, bw["a0"], bw["a1"]) * levels
    speed_p = command * servo.max_speed(tau_p, v_p, **bw)
    torque = np.concatenate([tau, tau_p])
    volt = np.concatenate([volt, v_p])
    n = torque.size
    return pd.DataFrame({
        "time_s": np.arange(n) / fs,
        "voltage_V": volt,
        "current_A": _current(torque, volt, truth),
        "torque_Nm": torque,
        "speed_rad_s": np.concatenate([speed, speed_p]),
        "saturated": np.concatenate([sat, np.zeros(n_part, dtype=int)]),
    })


def add_sensor_effects(clean, rng, fs=FS_HZ, n_dropped=N_DROPPED):
    """Noise on every channel, timestamp jitter and dropped samples (SI in, SI out)."""
    df = clean.copy()
    n = len(df)
    df["time_s"] = df["time_s"] + rng.normal(0.0, JITTER_S, n)
    for col, sigma in NOISE.items():
        df[col] = df[col] + rng.normal(0.0, sigma, n)
    drop = rng.choice(np.arange(1, n - 1), size=n_dropped, replace=False)
    df = df.drop(index=df.index[drop]).reset_index(drop=True)
    df["time_s"] = df["time_s"] - df["time_s"].iloc[0]
    return df


def to_instrument(df):
    """Canonical SI table -> the instrument's export (names and units of :data:`COLUMNS`)."""
    return pd.DataFrame({
        COLUMNS["time"]["name"]: df["time_s"].to_numpy() * 1e3,
        COLUMNS["voltage"]["name"]: df["voltage_V"].to_numpy() * 1e3,
        COLUMNS["current"]["name"]: df["current_A"].to_numpy() * 1e3,
        COLUMNS["torque"]["name"]: df["torque_Nm"].to_numpy() * 1e3,
        COLUMNS["speed"]["name"]: df["speed_rad_s"].to_numpy() / RAD_S_PER_RPM,
        "saturated": df["saturated"].to_numpy().astype(int),
    })


def sidecar(seed, v_set, truth=TRUTH):
    """Sidecar of one example log (docs/data-contract.md section 3)."""
    return {
        "kind": "dynamometer",
        "recorded": "2026-03-14T10:22:00Z",
        "rig": "synthetic ARL-style dynamometer (hysteresis brake, inline torque cell)",
        "notes": f"bench supply set to {v_set:.1f} V; 30 mOhm leads, so the logged supply sags "
                 "with current",
        "servo": {"model": SERVO_MODEL},
        "columns": COLUMNS,
        "synthetic": {"generator": GENERATOR, "seed": int(seed),
                      "truth": {"servo": dict(truth)}},
    }


def write_dynamometer_examples(out_dir: str | os.PathLike, seed: int,
                               voltages=VOLTAGES_V, truth=TRUTH) -> list[Path]:
    """Write one example dynamometer log (CSV + sidecar) per supply voltage.

    Parameters
    ----------
    out_dir : path-like
        Folder to write into (e.g. ``raw_data/dynamometer``); created if missing.
    seed : int
        Seed of every random draw (noise, jitter, dropped samples, command levels).
    voltages : sequence of float, optional
        Bench-supply set points. [V]
    truth : dict, optional
        True servo parameters, written to ``synthetic.truth.servo``.

    Returns
    -------
    list of Path
        The CSV files written (sidecars beside them).
    """
    out_dir = Path(out_dir)
    rng = np.random.default_rng(seed)
    paths = []
    for v_set in voltages:
        clean = sweep_profile(v_set, truth, FS_HZ, rng)
        noisy = add_sensor_effects(clean, rng)
        name = f"example-s9352hv_{v_set:.1f}".replace(".", "V")
        comments = [
            "ARL-style servo dynamometer export (synthetic)",
            f"Servo: {SERVO_MODEL}; supply set point {v_set:.2f} V",
            f"Sample rate {FS_HZ:.0f} Hz; saturated = 1 while the servo is at full command",
        ]
        csv_path, _ = write_log(out_dir / f"{name}.csv", to_instrument(noisy),
                                sidecar(seed, v_set, truth), comments)
        paths.append(csv_path)
    return paths
