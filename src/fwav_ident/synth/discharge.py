"""Synthetic discharge tests of a 2-cell 370 mAh LiPo ([Roberts2019]'s identification pack, Fig. 7).

Three stationary flapping loads (mean current 2.0, 3.2 and 4.5 A with the 4 Hz flap ripple and its
8 Hz harmonic, as two servos draw it) and one pulse-and-rest test, each from full charge to
3.0 V/cell under load. The battery is the ``rate-kernel`` model (docs/model-forms.md section 3) with a
4.20 V LiPo OCV curve; the truth goes into each sidecar's ``synthetic.truth.battery``.

The "physical" response is simulated on a 200 Hz grid of the continuous current and sampled at a
jittered 20 Hz clock, so the fit's zero-order-hold discretisation of the logged samples is an
approximation of the truth, as it is for a real log. Sensor noise: voltage sigma 3 mV, current
sigma 10 mA; a few samples are dropped.

What limits a round trip is not the noise but the 20 Hz clock: the higher harmonics of the rate
term of a 4 Hz + 8 Hz ripple alias onto its mean (up to about 1.5 mV of pack voltage at 4.5 A),
and the jittered clock makes the zero-order-hold Coulomb count drift by a few hundredths of a per
cent of capacity, which the OCV knee amplifies to several mV near cutoff. Over seeds 0-9 the
fit recovers K2, tau_b and r0 within 1 % and K1 (the 1 C value, extrapolated from 2-12 C) within
3 %.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from fwav_ident.models.battery import (
    first_order_response,
    open_circuit_voltage,
    rate_term,
    state_of_charge,
)
from fwav_ident.synth.csvwrite import write_log

GENERATOR = "fwav_ident.synth.discharge"
BATTERY_TYPE = "example-turnigy-2s-370"
N_S = 2
CAPACITY_MAH = 370.0
CUTOFF_V_PER_CELL = 3.0

#: True parameters of the example pack (per cell; 4.20 V at full charge, 2.75 V empty).
TRUTH: dict[str, float] = {
    "K1": 0.012,
    "K2": 1.25,
    "tau_b": 25.0,
    "r0": 0.008,
    "ocv_e0": 0.8,
    "ocv_e1": 25.0,
    "ocv_c0": 3.55,
    "ocv_c1": 0.75,
    "ocv_c2": -0.85,
    "ocv_c3": 0.75,
}

FS_HZ = 20.0
FINE_HZ = 200.0
FLAP_HZ = 4.0
SIGMA_V = 0.003
SIGMA_I = 0.010

#: Stationary flapping tests: (name, mean current [A]).
FLAPPING_LOADS: tuple[tuple[str, float], ...] = (("flap-2.0A", 2.0), ("flap-3.2A", 3.2),
                                                 ("flap-4.5A", 4.5))


def flapping_current(t, mean_A, phase=0.0):
    """Pack current of two servos flapping at 4 Hz: mean, fundamental and stroke harmonic.

    Parameters
    ----------
    t : array_like
        Time. [s]
    mean_A : float
        Mean current. [A]
    phase : float
        Phase of the 8 Hz harmonic. [rad]

    Returns
    -------
    numpy.ndarray
        Current, positive when discharging (stays above 0.1*mean). [A]
    """
    w = 2 * np.pi * FLAP_HZ * np.asarray(t, dtype=float)
    return mean_A * (1.0 + 0.35 * np.sin(w) + 0.45 * np.sin(2 * w + phase))


def pulse_current(t):
    """Pulse-and-rest profile: repeating 0.37/1.5/3.0/4.5/0.75 A pulses of 40/20/15/10/30 s, 45 s rests.

    Parameters
    ----------
    t : array_like
        Time. [s]

    Returns
    -------
    numpy.ndarray
        Current. [A]
    """
    levels = ((0.37, 40.0), (1.5, 20.0), (3.0, 15.0), (4.5, 10.0), (0.75, 30.0))
    rest = 45.0
    edges, amps = [0.0], []
    for lvl, dur in levels:
        amps += [lvl, 0.0]
        edges += [edges[-1] + dur, edges[-1] + dur + rest]
    period = edges[-1]
    tt = np.mod(np.asarray(t, dtype=float), period)
    idx = np.searchsorted(np.asarray(edges[1:]), tt, side="right")
    return np.asarray(amps)[np.minimum(idx, len(amps) - 1)]


def _true_response(current_fn, truth, max_s):
    """Simulate the pack on a fine grid up to the loaded cutoff; returns fine t and interpolants."""
    q = CAPACITY_MAH / 1000.0
    t = np.arange(0.0, max_s, 1.0 / FINE_HZ)
    i = current_fn(t)
    soc = state_of_charge(t, i, q, 1.0)
    v_p = first_order_response(t, rate_term(i, q, truth["K1"], truth["K2"]), truth["tau_b"])
    ocv = {k: v for k, v in truth.items() if k.startswith("ocv_")}
    v = N_S * (open_circuit_voltage(soc, **ocv) - truth["r0"] / q * i - v_p)
    n_avg = int(FINE_HZ)                            # the load cuts off on a 1 s mean voltage
    v_mean = np.convolve(v, np.ones(n_avg) / n_avg, mode="valid")
    below = np.flatnonzero(v_mean < N_S * CUTOFF_V_PER_CELL)
    end = t[below[0] + n_avg - 1] + 2.0 if below.size else t[-1]
    return end, t, soc, v_p


def _sample(current_fn, truth, max_s, rng):
    """Jittered 20 Hz samples of the true current and voltage, with noise and dropped samples."""
    q = CAPACITY_MAH / 1000.0
    end, tf, soc_f, vp_f = _true_response(current_fn, truth, max_s)
    n = int(end * FS_HZ)
    ts = np.arange(n) / FS_HZ + rng.uniform(-0.004, 0.004, n)
    ts[0] = 0.0
    ts = ts[ts < tf[-1]]
    i = current_fn(ts)
    ocv = {k: v for k, v in truth.items() if k.startswith("ocv_")}
    soc = np.interp(ts, tf, soc_f)
    v_p = np.interp(ts, tf, vp_f)
    v = N_S * (open_circuit_voltage(soc, **ocv) - truth["r0"] / q * i - v_p)
    v_meas = v + rng.normal(0.0, SIGMA_V, ts.size)
    i_meas = i + rng.normal(0.0, SIGMA_I, ts.size)
    keep = np.ones(ts.size, dtype=bool)
    keep[rng.choice(np.arange(10, ts.size - 10), size=6, replace=False)] = False
    gap = int(rng.integers(100, ts.size - 100))
    keep[gap:gap + 8] = False                       # a 0.4 s logger stall
    return ts[keep], v_meas[keep], i_meas[keep]


def _sidecar(name, seed, columns, notes, serial):
    side = {
        "kind": "discharge",
        "recorded": "2026-11-02T10:00:00Z",
        "rig": "synthetic bench: programmable load + 20 Hz logger",
        "notes": notes,
        "battery": {"type": BATTERY_TYPE, "cells_series": N_S, "capacity_mAh": CAPACITY_MAH,
                    "mass_g": 24.0, "serial": serial, "initial_soc": 1.0,
                    "cutoff_V_per_cell": CUTOFF_V_PER_CELL},
        "synthetic": {"generator": GENERATOR, "seed": int(seed),
                      "truth": {"battery": dict(TRUTH)}},
    }
    if columns:
        side["columns"] = columns
    return side


def write_discharge_examples(out_dir, seed=0):
    """Write the example discharge logs (CSV + sidecar) of the 2S 370 mAh pack.

    Parameters
    ----------
    out_dir : path-like
        Target folder, normally ``raw_data/discharge``.
    seed : int
        Seed of the noise, jitter and dropped samples.

    Returns
    -------
    list of pathlib.Path
        The CSV files written (each with its ``.yaml`` sidecar).
    """
    out = Path(out_dir)
    rng = np.random.default_rng(seed)
    written = []
    comments = ["Logger: synthetic 20 Hz bench logger, firmware 1.4",
                "Pack: 2S 370 mAh LiPo, discharged from full charge to 3.0 V/cell",
                f"Generated by {GENERATOR} (seed {seed})"]
    for k, (name, mean_A) in enumerate(FLAPPING_LOADS):
        phase = 0.3 * k

        def fn(t, m=mean_A, p=phase):
            return flapping_current(t, m, p)

        max_s = 1.3 * 3600 * CAPACITY_MAH / 1000.0 / mean_A
        t, v, i = _sample(fn, TRUTH, max_s, rng)
        stem = f"{BATTERY_TYPE}_{name}"
        notes = (f"stationary flapping test at {FLAP_HZ:g} Hz, mean current {mean_A:g} A "
                 "with the flap-frequency ripple")
        if k == 0:                                   # instrument names and units, current in mA
            df = pd.DataFrame({"Time (ms)": np.round(t * 1000.0, 1), "Vpack [V]": v,
                               "Ibatt [mA]": i * 1000.0})
            cols = {"time": {"name": "Time (ms)", "unit": "ms"},
                    "voltage": {"name": "Vpack [V]", "unit": "V"},
                    "current": {"name": "Ibatt [mA]", "unit": "mA"}}
        else:
            df = pd.DataFrame({"time_s": t, "voltage_V": v, "current_A": i})
            cols = None
        csv, _ = write_log(out / f"{stem}.csv", df, _sidecar(name, seed, cols, notes, f"P0{k + 1}"),
                           comments + [f"Test: {notes}"])
        written.append(csv)
    max_s = 1.3 * 3600 * CAPACITY_MAH / 1000.0 / 0.5
    t, v, i = _sample(pulse_current, TRUTH, max_s, rng)
    df = pd.DataFrame({"t [s]": t, "U [mV]": v * 1000.0, "I [A]": i})
    cols = {"time": {"name": "t [s]", "unit": "s"}, "voltage": {"name": "U [mV]", "unit": "mV"},
            "current": {"name": "I [A]", "unit": "A"}}
    notes = ("pulse-and-rest test: 0.37/1.5/3.0/4.5/0.75 A (1 to 12 C) pulses of 40/20/15/10/30 s "
             "with 45 s rests")
    csv, _ = write_log(out / f"{BATTERY_TYPE}_pulse-rest.csv", df,
                       _sidecar("pulse-rest", seed, cols, notes, "P04"),
                       comments + [f"Test: {notes}"])
    written.append(csv)
    return written
