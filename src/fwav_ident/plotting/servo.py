"""Diagnostic figures of a servo fit ([Roberts2019, Figs. 2 and 3]).

Figures are built on :class:`matplotlib.figure.Figure` objects directly (no pyplot state); the
caller saves and closes them.
"""

from __future__ import annotations

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

from fwav_ident.models import servo

#: Paper's optimum speeds at the start (8.4 V) and end (6.0 V) of a discharge, [Roberts2019, sec. Actuator model]. [rad/s]
PAPER_OPTIMA = {"power": (12.9, 6.6), "efficiency": (16.5, 12.1)}
PAPER_VOLTAGES = (8.4, 6.0)
DISCHARGE_VOLTAGES = np.round(np.arange(6.0, 8.41, 0.4), 2)
_MAX_POINTS = 4000


def _values(param):
    return {k: v["value"] for k, v in param["parameters"].items()}


def _i0(p, voltage, param):
    if "i0_v" in p:
        v_ref = param.get("constants", {}).get("v_ref", {}).get("value", servo.V_REF_DEFAULT)
        return servo.no_load_current(voltage, p["i0"], p["i0_v"], v_ref)
    return p["i0"]


def _clusters(voltage, gap=0.3):
    order = np.argsort(voltage)
    labels = np.empty(voltage.size, dtype=int)
    labels[order] = np.concatenate([[0], np.cumsum(np.diff(voltage[order]) > gap)])
    return labels


def _samples(runs):
    """(voltage cluster mean, table slice) for every voltage cluster of every run."""
    out = []
    for run in runs:
        t = run.table
        v = t["voltage_V"].to_numpy(float)
        labels = _clusters(v)
        for k in np.unique(labels):
            out.append((float(np.mean(v[labels == k])), t[labels == k]))
    return sorted(out, key=lambda x: x[0])


def _thin(n, rng_seed=0):
    if n <= _MAX_POINTS:
        return np.arange(n)
    return np.sort(np.random.default_rng(rng_seed).choice(n, _MAX_POINTS, replace=False))


def torque_speed_figure(runs, param) -> Figure:
    """Measured torque against speed with the fitted bandwidth line per voltage (cf. Fig. 2)."""
    p = _values(param)
    bw = {k: p[k] for k in ("a0", "a1", "b0", "b1")}
    groups = _samples(runs)
    cmap = colormaps["viridis"]
    fig = Figure(figsize=(7.0, 4.8))
    ax = fig.add_subplot()
    for i, (v, tab) in enumerate(groups):
        colour = cmap(i / max(len(groups) - 1, 1))
        idx = _thin(len(tab))
        w = np.abs(tab["speed_rad_s"].to_numpy(float)[idx])
        tau = np.abs(tab["torque_Nm"].to_numpy(float)[idx])
        # the fitted line first and thin, so the saturated samples it describes stay visible on it
        w0 = float(servo.free_speed(v, bw["b0"], bw["b1"]))
        grid = np.linspace(0.0, max(w0, 0.0), 50)
        ax.plot(grid, servo.available_torque(grid, v, **bw), "--", color=colour, linewidth=0.9,
                zorder=1, label=f"{v:.2f} V fit")
        if "saturated" in tab.columns:
            sat = tab["saturated"].to_numpy(float)[idx] > 0.5
            ax.plot(w[~sat], tau[~sat], ".", color=colour, alpha=0.15, markersize=2, zorder=2)
            ax.plot(w[sat], tau[sat], ".", color=colour, alpha=0.8, markersize=3, zorder=3)
        else:
            ax.plot(w, tau, ".", color=colour, alpha=0.3, markersize=2, zorder=2)
    ax.set_xlabel("output speed |ω| [rad/s]")
    ax.set_ylabel("output torque |τ| [N m]")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.set_title(f"Torque–speed bandwidth ({param.get('form', '')}); "
                 "dark: saturated (full command), light: partial command; dashed: fit")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def power_efficiency_figure(param) -> Figure:
    """Output power (solid) and efficiency (dashed) along the bandwidth line, 6.0–8.4 V (cf. Fig. 3).

    The model's optimum speeds are marked with dots (power) and squares (efficiency); the paper's
    12.9 -> 6.6 rad/s (power, stars) and 16.5 -> 12.1 rad/s (efficiency, crosses) are placed on
    this model's 8.4 V and 6.0 V curves for comparison [Roberts2019, sec. Actuator model].
    """
    p = _values(param)
    bw = {k: p[k] for k in ("a0", "a1", "b0", "b1")}
    cmap = colormaps["plasma"]
    fig = Figure(figsize=(7.5, 4.8))
    ax = fig.add_subplot()
    ax2 = ax.twinx()
    n = len(DISCHARGE_VOLTAGES)
    for i, v in enumerate(DISCHARGE_VOLTAGES):
        colour = cmap(0.85 * i / max(n - 1, 1))
        w0 = float(servo.free_speed(v, bw["b0"], bw["b1"]))
        if w0 <= 0:
            continue
        w = np.linspace(0.0, w0, 300)
        tau = servo.available_torque(w, v, **bw)
        i0 = _i0(p, v, param)
        ax.plot(w, servo.output_power(tau, w), "-", color=colour, label=f"{v:.1f} V")
        ax2.plot(w, servo.efficiency(tau, w, v, i0, p["k_tau"]), "--", color=colour)
        w_p, w_e = servo.optimum_speeds(v, **bw, i0=i0, k_tau=p["k_tau"])
        t_p = servo.available_torque(w_p, v, **bw)
        t_e = servo.available_torque(w_e, v, **bw)
        ax.plot([w_p], [servo.output_power(t_p, w_p)], "o", color=colour, markersize=5)
        ax2.plot([w_e], [servo.efficiency(t_e, w_e, v, i0, p["k_tau"])], "s", color=colour,
                 markersize=5)
    # the paper's optimum speeds, placed on this model's curves at the same voltages
    for w_paper, v_paper in zip(PAPER_OPTIMA["power"], PAPER_VOLTAGES, strict=True):
        t = servo.available_torque(w_paper, v_paper, **bw)
        ax.plot([w_paper], [servo.output_power(t, w_paper)], "*", color="k", markersize=11,
                markerfacecolor="none")
    for w_paper, v_paper in zip(PAPER_OPTIMA["efficiency"], PAPER_VOLTAGES, strict=True):
        t = servo.available_torque(w_paper, v_paper, **bw)
        ax2.plot([w_paper], [servo.efficiency(t, w_paper, v_paper, _i0(p, v_paper, param),
                                              p["k_tau"])], "P", color="k", markersize=9,
                 markerfacecolor="none")
    ax.plot([], [], "*", color="k", markerfacecolor="none", markersize=11,
            label="paper P opt. 12.9/6.6 rad/s (8.4/6.0 V)")
    ax.plot([], [], "P", color="k", markerfacecolor="none", markersize=9,
            label="paper η opt. 16.5/12.1 rad/s (8.4/6.0 V)")
    ax.set_xlabel("output speed ω [rad/s]")
    ax.set_ylabel("output power P_out [W] (solid; dots: model optimum)")
    ax2.set_ylabel("efficiency η [-] (dashed; squares: model optimum)")
    ax.set_xlim(left=0)
    ax.set_ylim(0, ax.get_ylim()[1] * 1.3)
    ax2.set_ylim(0, 1.3)
    ax.set_title("Power and efficiency on the bandwidth line over a 2S discharge")
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    ax.grid(alpha=0.3)
    return fig


def current_figure(runs, param) -> Figure:
    """Supply current against ``|torque|`` with the fitted current model."""
    p = _values(param)
    fig = Figure(figsize=(6.5, 4.5))
    ax = fig.add_subplot()
    groups = _samples(runs)
    cmap = colormaps["viridis"]
    tmax = 0.0
    for i, (v, tab) in enumerate(groups):
        colour = cmap(i / max(len(groups) - 1, 1))
        idx = _thin(len(tab))
        tau = np.abs(tab["torque_Nm"].to_numpy(float)[idx])
        tmax = max(tmax, float(np.max(tau)))
        ax.plot(tau, tab["current_A"].to_numpy(float)[idx], ".", color=colour, alpha=0.2,
                markersize=2)
        grid = np.linspace(0.0, float(np.max(tau)), 20)
        ax.plot(grid, servo.supply_current(grid, _i0(p, v, param), p["k_tau"]), "-",
                color=colour, label=f"{v:.2f} V fit")
    ax.set_xlabel("output torque |τ| [N m]")
    ax.set_ylabel("supply current I [A]")
    ax.set_xlim(0, tmax * 1.02 if tmax > 0 else 1)
    ax.set_title(f"Current model: i0 = {p['i0']:.3g} A, k_tau = {p['k_tau']:.3g} N m/A")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def servo_figures(runs, param) -> dict[str, Figure]:
    """All servo figures: ``torque_speed`` (Fig. 2), ``power_efficiency`` (Fig. 3), ``current``.

    Parameters
    ----------
    runs : list of RunData
        The group's dynamometer runs (canonical tables).
    param : dict
        The group's parameter file (either servo form).

    Returns
    -------
    dict of str to matplotlib.figure.Figure
    """
    return {"torque_speed": torque_speed_figure(runs, param),
            "power_efficiency": power_efficiency_figure(param),
            "current": current_figure(runs, param)}
