"""The battery model against the discharge logs it was fitted to (``results/validation/battery``).

Pure: parameter-file dicts in, tables out; :func:`fwav_ident.pipeline.validate.battery` reads and
writes the files. The numbers are the fits' own per-log statistics (RMSE above the cutoff, time
to cutoff measured and predicted), so a form that fits one log well and another badly shows it.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

COLUMNS = ["run_id", "form", "n_points", "rmse_mV", "rmse_mV_per_cell",
           "time_to_cutoff_measured_s", "time_to_cutoff_model_s", "time_to_cutoff_error_pct"]


def per_run_table(param: dict[str, Any]) -> pd.DataFrame:
    """Per-log validation table of a battery parameter file (for ``results/validation/battery``).

    Parameters
    ----------
    param : dict
        A parameter file written by :func:`fwav_ident.fitting.battery.fit_battery` (any form).

    Returns
    -------
    pandas.DataFrame
        One row per log: ``run_id, form, n_points, rmse_mV, rmse_mV_per_cell,
        time_to_cutoff_measured_s, time_to_cutoff_model_s, time_to_cutoff_error_pct``.
    """
    rows = []
    for run_id, st in (param.get("statistics", {}).get("per_run") or {}).items():
        def num(key, scale=1.0, st=st):
            v = st.get(key)
            return float("nan") if v is None else scale * float(v)
        rows.append({"run_id": run_id, "form": param.get("form"), "n_points": st.get("n_points"),
                     "rmse_mV": num("rmse_V", 1000.0),
                     "rmse_mV_per_cell": num("rmse_V_per_cell", 1000.0),
                     "time_to_cutoff_measured_s": num("time_to_cutoff_measured_s"),
                     "time_to_cutoff_model_s": num("time_to_cutoff_model_s"),
                     "time_to_cutoff_error_pct": num("time_to_cutoff_error", 100.0)})
    return pd.DataFrame(rows, columns=COLUMNS)


def comparison_table(param_files: list[dict[str, Any]]) -> pd.DataFrame:
    """Measured vs model per discharge log, for every form of one battery group.

    Parameters
    ----------
    param_files : list of dict
        Battery parameter files of one group (the default form and its alternatives), failed
        fits included.

    Returns
    -------
    pandas.DataFrame
        ``group`` then the columns of :func:`per_run_table`, then ``success`` (the fit's).
    """
    frames = []
    for d in param_files:
        table = per_run_table(d)
        table.insert(0, "group", d.get("group"))
        table["success"] = bool(d.get("statistics", {}).get("success"))
        frames.append(table)
    if not frames:
        return pd.DataFrame(columns=["group", *COLUMNS, "success"])
    return pd.concat(frames, ignore_index=True)
