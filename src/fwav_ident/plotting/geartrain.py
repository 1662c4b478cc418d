"""Diagnostic figures of a geartrain fit ([Roberts2019, Figs. 4 and 5]).

The acceleration is recomputed with the window, polyorder and mode the fit recorded in the
parameter file's ``signal_processing`` (so the figure shows what was fitted). Figures are built on
:class:`matplotlib.figure.Figure` directly (no pyplot state).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from fwav_ident.models import geartrain
from fwav_ident.plotting.report_style import MEASURED, MODEL
from fwav_ident.signal.savgol import savgol_derivative

_MAX_POINTS = 6000


def _angle(run):
    t = run.table
    if "angle_rad" in t.columns and t["angle_rad"].notna().any():
        return t["angle_rad"].to_numpy(float)
    cpr = float(run.metadata["encoder"]["counts_per_rev"])
    return np.unwrap(t["encoder_count"].to_numpy(float), period=cpr) * (2 * np.pi / cpr)


def _processing(param, run_id):
    for row in param.get("signal_processing", []):
        if row.get("run_id") == run_id:
            return row
    rows = param.get("signal_processing") or [{}]
    return rows[0]


def sweep_signals(run, param):
    """``(time, angle, acceleration, power above idle, p_idle)`` of one run, SI units."""
    tab = run.table
    time = tab["time_s"].to_numpy(float)
    angle = _angle(run)
    ok = np.isfinite(time) & np.isfinite(angle)
    time, angle = time[ok], angle[ok]
    step = float(np.median(np.diff(time)))
    grid = time[0] + step * np.arange(int(np.floor((time[-1] - time[0]) / step)) + 1)
    angle = np.interp(grid, time, angle)
    sp = _processing(param, run.run_id)
    acc = savgol_derivative(angle, 1.0 / step, 2, window=int(sp.get("window_samples", 41)),
                            polyorder=int(sp.get("polyorder", 4)), mode=sp.get("mode", "interp"))
    power = np.interp(grid, time, (tab["voltage_V"] * tab["current_A"]).to_numpy(float)[ok])
    p_idle = float(sp.get("p_idle_W", param["parameters"]["p_idle"]["value"]))
    return grid, angle, acc, power - p_idle, p_idle


def sweep_figure(runs, param) -> Figure:
    """Encoder angle and acceleration magnitude against time (cf. Fig. 4)."""
    fig = Figure(figsize=(8.0, 5.0))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for run in runs:
        t, angle, acc, _, _ = sweep_signals(run, param)
        rest = np.median(angle[t < t[0] + 1.0])
        ax1.plot(t, angle - rest, linewidth=0.8, label=run.run_id)
        ax2.plot(t, np.abs(acc), linewidth=0.6)
    sp = _processing(param, runs[0].run_id) if runs else {}
    ax1.set_ylabel("angle φ − φ_rest [rad]")
    ax1.set_title("Frequency sweep: encoder angle and Savitzky–Golay acceleration magnitude "
                  f"(window {sp.get('window_samples', '?')} samples, order {sp.get('polyorder', '?')})",
                  fontsize=9)
    ax1.legend(fontsize=7)
    ax2.set_ylabel("|φ̈| [rad/s²]")
    ax2.set_xlabel("time [s]")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    return fig


def power_figure(runs, param) -> Figure:
    """Electrical power above idle against ``|acceleration|``, with the fitted quadratic (cf. Fig. 5).

    Shows samples of the moving part (a thinned scatter), their means in 25 bins, and the fit.
    """
    p = {k: v["value"] for k, v in param["parameters"].items()}
    acc_all, pow_all = [], []
    for run in runs:
        t, _, acc, power, _ = sweep_signals(run, param)
        sp = _processing(param, run.run_id)
        h = int(sp.get("window_samples", 41)) // 2
        moving = np.abs(acc) > 0
        if "drive_frequency_Hz" in run.table.columns and run.table["drive_frequency_Hz"].notna().any():
            f = np.interp(t, run.table["time_s"].to_numpy(float),
                          run.table["drive_frequency_Hz"].to_numpy(float))
            moving = f > 0
        idx = np.flatnonzero(moving)
        idx = idx[(idx > idx[0] + h) & (idx < idx[-1] - h)] if idx.size > 2 * h + 2 else idx
        acc_all.append(np.abs(acc[idx]))
        pow_all.append(power[idx])
    a = np.concatenate(acc_all) if acc_all else np.array([])
    y = np.concatenate(pow_all) if pow_all else np.array([])
    fig = Figure(figsize=(6.5, 4.5))
    ax = fig.add_subplot()
    if a.size:
        sel = np.arange(a.size)
        if a.size > _MAX_POINTS:
            sel = np.random.default_rng(0).choice(a.size, _MAX_POINTS, replace=False)
        ax.plot(a[sel], y[sel], ".", color="0.6", markersize=2, alpha=0.4, label="samples")
        edges = np.linspace(0.0, np.max(a), 26)
        k = np.clip(np.digitize(a, edges) - 1, 0, 24)
        centres = [np.mean(a[k == i]) for i in range(25) if np.any(k == i)]
        means = [np.mean(y[k == i]) for i in range(25) if np.any(k == i)]
        style = {**MEASURED, "markersize": 5}
        ax.plot(centres, means, label="bin means", **style)
        grid = np.linspace(0.0, np.max(a), 200)
        ax.plot(grid, geartrain.acceleration_power(grid, p["p0"], p["p1"], p["p2"]),
                label=f"fit: {p['p0']:.3g} + {p['p1']:.3g}|φ̈| + {p['p2']:.3g}φ̈²", **MODEL)
    ax.set_xlabel("|φ̈| [rad/s²]")
    ax.set_ylabel("P_el − p_idle [W]")
    ax.set_title(f"Geartrain acceleration power (p_idle = {p['p_idle']:.3g} W)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def geartrain_figures(runs, param) -> dict[str, Figure]:
    """All geartrain figures: ``sweep`` (Fig. 4) and ``power_acceleration`` (Fig. 5).

    Parameters
    ----------
    runs : list of RunData
        The group's geartrain_sweep runs.
    param : dict
        The group's parameter file (form ``quadratic-acceleration``).

    Returns
    -------
    dict of str to matplotlib.figure.Figure
    """
    return {"sweep": sweep_figure(runs, param), "power_acceleration": power_figure(runs, param)}
