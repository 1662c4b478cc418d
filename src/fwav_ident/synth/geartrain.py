"""Synthetic geartrain-sweep logs: an unloaded servo following a 1–4 Hz chirp (docs/model-forms.md
section 2).

The log starts with one stationary second (the idle power), then the commanded sinusoid of
amplitude 0.6 rad fades in over half a second while its frequency rises linearly from 1 to 4 Hz
(continuous phase), fades out, and rests. The servo follows the command exactly (unloaded); its
electrical power is

    P_el = p_idle                                         at rest
    P_el = p_idle + p0 + p1*|phi_ddot| + p2*phi_ddot**2   while the command is on

Sensor effects (fixed by the issue): 500 Hz, a 12-bit absolute encoder (AS5600-like, counts wrap
at 4096; the mounting offset puts the wrap inside the stroke), current noise σ = 8 mA, voltage
noise σ = 5 mV on a supply that sags through 50 mΩ leads. Columns carry instrument names
(``Time [s]``, ``Vbus [V]``, ``Ibus [mA]``, ``AS5600 raw``, ``f_cmd [Hz]``), mapped in the sidecar.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from fwav_ident.models import geartrain
from fwav_ident.synth.csvwrite import write_log

#: True parameters (form ``quadratic-acceleration``; ``p_idle`` is the power at rest).
TRUTH: dict[str, float] = {"p0": 0.6, "p1": 4.0e-3, "p2": 2.0e-5, "p_idle": 0.9}

SERVO_MODEL = "example-futaba-s9352hv"
GENERATOR = "fwav_ident.synth.geartrain"
FS_HZ = 500.0
COUNTS_PER_REV = 4096
ENCODER_OFFSET_COUNTS = 4000          # stroke centre near the wrap, so the raw counts wrap
AMPLITUDE_RAD = 0.6
F_START_HZ, F_END_HZ = 1.0, 4.0
T_REST0, T_FADE, T_SWEEP, T_REST1 = 1.0, 0.5, 16.0, 0.5
SUPPLY_V = 7.4
LEAD_RESISTANCE_OHM = 0.05
NOISE = {"current_A": 0.008, "voltage_V": 0.005}

COLUMNS: dict[str, dict[str, str]] = {
    "time": {"name": "Time [s]", "unit": "s"},
    "voltage": {"name": "Vbus [V]", "unit": "V"},
    "current": {"name": "Ibus [mA]", "unit": "mA"},
    "encoder_count": {"name": "AS5600 raw"},
    "drive_frequency": {"name": "f_cmd [Hz]", "unit": "Hz"},
}


def _fade(t, t0, duration):
    """Raised-cosine envelope 0 -> 1 over ``[t0, t0+duration]`` and its two derivatives."""
    x = np.clip((t - t0) / duration, 0.0, 1.0)
    inside = (x > 0) & (x < 1)
    e = 0.5 - 0.5 * np.cos(np.pi * x)
    de = np.where(inside, 0.5 * np.pi / duration * np.sin(np.pi * x), 0.0)
    dde = np.where(inside, 0.5 * (np.pi / duration) ** 2 * np.cos(np.pi * x), 0.0)
    return e, de, dde


def chirp_motion(fs=FS_HZ, amplitude=AMPLITUDE_RAD):
    """Exact angle, acceleration and commanded frequency of the sweep.

    Returns
    -------
    dict of numpy.ndarray
        ``time_s`` [s], ``angle_rad`` [rad], ``acceleration_rad_s2`` [rad/s^2],
        ``drive_frequency_Hz`` [Hz] (0 at rest), ``moving`` (bool: the command is on).
    """
    t_on = T_REST0
    t_off = t_on + 2 * T_FADE + T_SWEEP
    t = np.arange(0.0, t_off + T_REST1, 1.0 / fs)
    tau = np.clip(t - t_on, 0.0, t_off - t_on)
    rate = (F_END_HZ - F_START_HZ) / (t_off - t_on)
    moving = (t > t_on) & (t < t_off)
    f = np.where(moving, F_START_HZ + rate * tau, 0.0)
    theta = 2 * np.pi * (F_START_HZ * tau + 0.5 * rate * tau**2)
    dtheta = 2 * np.pi * (F_START_HZ + rate * tau)
    ddtheta = 2 * np.pi * rate
    e_in, de_in, dde_in = _fade(t, t_on, T_FADE)
    e_out, de_out, dde_out = _fade(t, t_off - T_FADE, T_FADE)
    e = e_in * (1 - e_out)
    de = de_in * (1 - e_out) - e_in * de_out
    dde = dde_in * (1 - e_out) - 2 * de_in * de_out - e_in * dde_out
    s, c = np.sin(theta), np.cos(theta)
    angle = amplitude * e * s
    acc = amplitude * (dde * s + 2 * de * dtheta * c + e * (ddtheta * c - dtheta**2 * s))
    acc = np.where(moving, acc, 0.0)
    return {"time_s": t, "angle_rad": angle, "acceleration_rad_s2": acc,
            "drive_frequency_Hz": f, "moving": moving}


def electrical_power(acc, moving, truth=TRUTH):
    """Electrical power of the unloaded servo. [W]"""
    p_acc = geartrain.acceleration_power(acc, truth["p0"], truth["p1"], truth["p2"])
    return truth["p_idle"] + np.where(moving, p_acc, 0.0)


def encoder_counts(angle, counts_per_rev=COUNTS_PER_REV, offset=ENCODER_OFFSET_COUNTS):
    """Raw counts of an absolute encoder that wraps at ``counts_per_rev`` (12 bit: 4096)."""
    raw = np.floor(angle / (2 * np.pi) * counts_per_rev + offset + 0.5).astype(np.int64)
    return np.mod(raw, counts_per_rev)


def synth_table(rng, truth=TRUTH):
    """Noisy instrument export of one sweep, and the exact signals (SI) for tests."""
    m = chirp_motion()
    p_el = electrical_power(m["acceleration_rad_s2"], m["moving"], truth)
    # terminal voltage with lead drop: V = Vs - R*I, I = P/V  ->  V^2 - Vs V + R P = 0
    volt = 0.5 * (SUPPLY_V + np.sqrt(SUPPLY_V**2 - 4 * LEAD_RESISTANCE_OHM * p_el))
    current = p_el / volt
    n = volt.size
    df = pd.DataFrame({
        COLUMNS["time"]["name"]: m["time_s"],
        COLUMNS["voltage"]["name"]: volt + rng.normal(0.0, NOISE["voltage_V"], n),
        COLUMNS["current"]["name"]: (current + rng.normal(0.0, NOISE["current_A"], n)) * 1e3,
        COLUMNS["encoder_count"]["name"]: encoder_counts(m["angle_rad"]),
        COLUMNS["drive_frequency"]["name"]: m["drive_frequency_Hz"],
    })
    return df, m


def sidecar(seed, truth=TRUTH):
    """Sidecar of the example sweep (no ``idle_power_W``: the fit measures it)."""
    return {
        "kind": "geartrain_sweep",
        "recorded": "2026-03-15T09:10:00Z",
        "rig": "synthetic unloaded servo stand, AS5600 encoder at the output shaft",
        "notes": "linear chirp 1-4 Hz, 0.6 rad amplitude, after one stationary second",
        "servo": {"model": SERVO_MODEL},
        "encoder": {"counts_per_rev": COUNTS_PER_REV},
        "command": {"amplitude_rad": AMPLITUDE_RAD},
        "columns": COLUMNS,
        "synthetic": {"generator": GENERATOR, "seed": int(seed),
                      "truth": {"geartrain": dict(truth)}},
    }


def write_geartrain_examples(out_dir: str | os.PathLike, seed: int, truth=TRUTH) -> list[Path]:
    """Write the example geartrain sweep (CSV + sidecar) into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Folder to write into (e.g. ``raw_data/geartrain_sweep``); created if missing.
    seed : int
        Seed of the sensor noise.
    truth : dict, optional
        ``p0, p1, p2, p_idle``, written to ``synthetic.truth.geartrain``.

    Returns
    -------
    list of Path
        The CSV written (its sidecar beside it).
    """
    rng = np.random.default_rng(seed)
    df, _ = synth_table(rng, truth)
    comments = [
        "Unloaded servo frequency sweep (synthetic)",
        f"Servo: {SERVO_MODEL}; supply {SUPPLY_V:.1f} V; encoder 12 bit, raw counts",
        f"Sample rate {FS_HZ:.0f} Hz; chirp {F_START_HZ:g}-{F_END_HZ:g} Hz after 1 s at rest",
    ]
    csv_path, _ = write_log(Path(out_dir) / "example-s9352hv_sweep.csv", df, sidecar(seed, truth),
                            comments)
    return [csv_path]
