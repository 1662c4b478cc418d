"""Convert the Enertech pouch-cell discharge curves (PyBaMM data) into discharge logs.

The source files (``tests/data/realdata/battery/enertech-{1C,2C}_discharge_U.txt``, copied from
PyBaMM under BSD-3) are two tab-separated columns, time [s] at 1 Hz and terminal voltage [V], of
one 2.28 A h lithium-ion polymer pouch cell discharged at constant current from full charge to
3.0 V (Ai, Kraft, Sturm, Jossen & Wu, J. Electrochem. Soc. 167 (2020) 013512,
doi:10.1149/2.0122001JES). The current was not logged: it is the stated C-rate times 2.28 A h
(2.28 A and 4.56 A). The first sample (t = 0) is the rest voltage, identical in both files
(4.1811 V); it is written with current 0, so that a zero-order-hold model switches the load on
between the first and the second sample, as the voltage shows.

This module is a converter, not a generator: the CSVs it writes are real measurements and carry
no ``synthetic`` key.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from fwav_ident import atomic
from fwav_ident.synth.csvwrite import write_log

BATTERY_TYPE = "enertech-pouch-2280"
CAPACITY_MAH = 2280.0
SOURCES: tuple[tuple[str, float], ...] = (("enertech-1C_discharge_U.txt", 1.0),
                                          ("enertech-2C_discharge_U.txt", 2.0))
CITATION = ("Ai, Kraft, Sturm, Jossen & Wu, J. Electrochem. Soc. 167 (2020) 013512, "
            "doi:10.1149/2.0122001JES; data file from PyBaMM (BSD-3, LICENSE.pybamm)")

README = """# Enertech pouch-cell discharges (real data)

`enertech-pouch-2280_1C.csv` and `enertech-pouch-2280_2C.csv` are the measured terminal voltage of
an Enertech lithium-ion polymer pouch cell (2.28 A h nominal, one cell) in constant-current
discharge at 1 C and 2 C, from full charge to 3.0 V, sampled at 1 Hz.

- Source: PyBaMM's `enertech-1C_discharge_U.txt` and `enertech-2C_discharge_U.txt` (BSD-3 licence,
  `LICENSE.pybamm` beside this file), from Ai, W., Kraft, L., Sturm, J., Jossen, A. & Wu, B. (2020),
  "Electrochemical Thermal-Mechanical Modelling of Stress Inhomogeneity in Lithium-Ion Pouch Cells",
  J. Electrochem. Soc. 167(1), 013512, doi:10.1149/2.0122001JES.
- **The current was not logged.** The `current_A` column is the stated C-rate times the nominal
  2.28 A h: 2.28 A (1 C) and 4.56 A (2 C). The first sample (t = 0 s, 4.1811 V in both files) is the
  rest voltage before the load; it carries current 0 A, so the load switches on between the
  first and second samples.
- Converted by `fwav_ident.synth.enertech.convert_enertech` (time and voltage copied unchanged).
- Two constant-current rates cannot separate `K1`, `K2`, `r0` and `tau_b` of the rate-kernel model
  (docs/model-forms.md section 3): expect identifiability flags; the fit is judged by the voltage RMSE and the
  time to 3.0 V of each curve.
"""


def read_enertech(path):
    """Read one PyBaMM Enertech file: two whitespace-separated columns, time [s], voltage [V].

    Parameters
    ----------
    path : path-like
        The ``.txt`` file.

    Returns
    -------
    time_s, voltage_V : numpy.ndarray
        [s], [V]

    Raises
    ------
    ValueError
        If a line does not hold two numbers (the file and line are named).
    """
    rows = []
    for n, line in enumerate(Path(path).read_text(encoding="utf-8").splitlines(), start=1):
        if not line.strip():
            continue
        parts = line.split()
        try:
            rows.append((float(parts[0]), float(parts[1])))
        except (IndexError, ValueError) as exc:
            raise ValueError(f"{path}, line {n}: found {line!r}; expected two numbers "
                             "'time_s<TAB>voltage_V'") from exc
    arr = np.asarray(rows, dtype=float)
    return arr[:, 0], arr[:, 1]


def convert_enertech(realdata_dir, out_dir):
    """Write the two Enertech curves as discharge logs (CSV + sidecar), README and licence.

    Parameters
    ----------
    realdata_dir : path-like
        Folder holding ``enertech-*_discharge_U.txt`` and ``LICENSE.pybamm``.
    out_dir : path-like
        Target folder, normally ``raw_data/discharge``.

    Returns
    -------
    list of pathlib.Path
        The CSV files written.
    """
    src, out = Path(realdata_dir), Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, c_rate in SOURCES:
        t, v = read_enertech(src / name)
        current = np.full_like(t, c_rate * CAPACITY_MAH / 1000.0)
        current[0] = 0.0
        df = pd.DataFrame({"time_s": t, "voltage_V": v, "current_A": current})
        label = f"{c_rate:g}C"
        notes = (f"real data: constant-current discharge at {label} of an Enertech 2.28 A h Li-ion "
                 f"polymer pouch cell, 1 Hz. current_A is not measured: it is {c_rate:g} x 2.28 A h "
                 f"= {current[-1]:g} A (0 A at t = 0 s, the rest sample). Source: {CITATION}")
        side = {"kind": "discharge", "rig": "laboratory of Ai et al. (2020), see notes",
                "notes": notes,
                "battery": {"type": BATTERY_TYPE, "cells_series": 1,
                            "capacity_mAh": CAPACITY_MAH, "initial_soc": 1.0,
                            "cutoff_V_per_cell": 3.0}}
        comments = [f"Converted from PyBaMM {name} (BSD-3, see LICENSE.pybamm)",
                    f"Current = {c_rate:g} C x 2.28 A h (not logged in the source)"]
        csv, _ = write_log(out / f"{BATTERY_TYPE}_{label}.csv", df, side, comments,
                           float_format="%.10g")
        written.append(csv)
    atomic.write_bytes(out / "LICENSE.pybamm", (src / "LICENSE.pybamm").read_bytes())
    original = (src / "README.enertech.md").read_text(encoding="utf-8")
    quoted = "\n".join(f"> {line}".rstrip() for line in original.splitlines())
    atomic.write_text(out / "README.enertech.md",
                      README + "\n## PyBaMM's README of the source files\n\n" + quoted + "\n")
    return written
