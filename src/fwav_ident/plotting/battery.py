"""Diagnostic figures of a battery fit ([Roberts2019, Fig. 7]): voltage over each discharge, capacity vs rate.

Figures are built on :class:`matplotlib.figure.Figure` objects directly (no pyplot state); the
caller saves and closes them. The model is simulated on each log's raw current samples with the
parameter file's form and values (:func:`fwav_ident.models.battery_alt.simulate_form`); only the
display is averaged over ``DISPLAY_WINDOW_S`` windows.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter, ScalarFormatter

from fwav_ident.models import battery as rk
from fwav_ident.models import battery_alt as alt
from fwav_ident.plotting.report_style import MEASURED, MODEL

#: Averaging window of the plotted curves (removes the flap ripple from the display). [s]
DISPLAY_WINDOW_S = 1.0
#: How far past the log's end the model is continued to find its own cutoff (fraction of length).
EXTEND_FRACTION = 0.25


def _values(param: dict) -> dict[str, float]:
    return {k: v["value"] for k, v in param["parameters"].items()}


def _run_arrays(run, param: dict) -> dict:
    """Raw arrays and pack data of one run (sidecar first, parameter-file constants second)."""
    bat = run.metadata.get("battery", {})
    const = {k: v["value"] for k, v in param.get("constants", {}).items()}
    tab = run.table
    return {"t": tab["time_s"].to_numpy(float), "v": tab["voltage_V"].to_numpy(float),
            "i": tab["current_A"].to_numpy(float),
            "Q": float(bat.get("capacity_mAh", const.get("capacity_mAh", 1000.0))) / 1000.0,
            "n_s": int(bat.get("cells_series", const.get("n_s", 1))),
            "soc0": float(bat.get("initial_soc", 1.0)),
            "cutoff": float(bat.get("cutoff_V_per_cell", const.get("cutoff_V_per_cell", 3.0)))}


def _window_means(t: np.ndarray, *xs: np.ndarray, width: float = DISPLAY_WINDOW_S):
    idx = np.floor((t - t[0]) / width).astype(np.int64)
    _, inv = np.unique(idx, return_inverse=True)
    n = np.bincount(inv).astype(float)
    return [np.bincount(inv, weights=x) / n for x in (t, *xs)]


def _extended(a: dict) -> tuple[np.ndarray, np.ndarray]:
    """Time and current continued past the log with the mean current of its last 10 s."""
    t, i = a["t"], a["i"]
    dt = float(np.median(np.diff(t)))
    n_more = int(np.ceil(EXTEND_FRACTION * (t[-1] - t[0]) / dt))
    tail = float(np.mean(i[t >= t[-1] - 10.0]))
    return (np.concatenate([t, t[-1] + dt * np.arange(1, n_more + 1)]),
            np.concatenate([i, np.full(n_more, tail)]))


def _delivered_mAh(t: np.ndarray, i: np.ndarray, t_end: float) -> float:
    """Charge delivered from the start to ``t_end`` (zero-order hold, as the model counts). [mA h]"""
    if not np.isfinite(t_end):
        return float("nan")
    keep = t < t_end
    dt = np.diff(np.append(t[keep], t_end))
    return float(np.sum(i[keep] * dt) / 3.6)


def voltage_figure(run, param: dict) -> Figure:
    """Measured and model pack voltage over one discharge, with the residual below (cf. Fig. 7).

    Parameters
    ----------
    run : RunData
        One accepted discharge log.
    param : dict
        Parameter file of the group (any battery form).

    Returns
    -------
    matplotlib.figure.Figure
    """
    a = _run_arrays(run, param)
    p = _values(param)
    sim = alt.simulate_form(param["form"], a["t"], a["i"], a["Q"], a["n_s"], a["soc0"], **p)
    tw, vw, mw, iw = _window_means(a["t"], a["v"], sim["v_pack_V"], a["i"])
    cutoff = a["n_s"] * a["cutoff"]
    below = np.flatnonzero(vw <= cutoff)
    above = np.arange(tw.size) < (below[0] if below.size else tw.size)
    res_mV = 1000.0 * (mw - vw)
    rmse = float(np.sqrt(np.mean(res_mV[above] ** 2))) if np.any(above) else float("nan")

    fig = Figure(figsize=(7.0, 5.2), layout="constrained")
    ax, axr = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1))
    ax.plot(tw, vw, label=f"measured ({DISPLAY_WINDOW_S:g} s means)",
            **{**MEASURED, "markersize": 1.5})
    ax.plot(tw, mw, label=f"model, form {param['form']}", **MODEL)
    ax.axhline(cutoff, color="0.5", linestyle="--", linewidth=1.0,
               label=f"cutoff {a['cutoff']:g} V/cell")
    ax.set_ylabel(f"pack voltage, {a['n_s']} cell(s) [V]")
    ax.set_title(f"{run.run_id}\nmean current {np.mean(a['i']):.2f} A "
                 f"({np.mean(a['i']) / a['Q']:.1f} C), RMSE {rmse:.1f} mV above cutoff",
                 fontsize=9)
    ax.legend(loc="lower left")
    ax2 = ax.twinx()
    ax2.plot(tw, iw, color="0.75", linewidth=0.6, zorder=0)
    ax2.set_ylabel("current [A]", color="0.4")
    ax2.grid(False)
    axr.plot(tw[above], res_mV[above], color=MODEL["color"], linewidth=0.8)
    axr.axhline(0.0, color="0.3", linewidth=0.8)
    axr.set_ylabel("model − measured [mV]")
    axr.set_xlabel("time [s]")
    return fig


def _constant_current_capacity(form: str, p: dict, c_rate: float, soc0: float,
                               cutoff: float) -> float:
    """Model charge delivered to the cutoff by one cell at a constant C-rate. [fraction of rated]"""
    q = 1.0
    duration = 1.5 * 3600.0 * soc0 / c_rate
    t = np.linspace(0.0, duration, 3001)
    sim = alt.simulate_form(form, t, np.full_like(t, c_rate * q), q, 1, soc0, **p)
    t_end = rk.time_to_cutoff(t, sim["v_cell_V"], cutoff)
    return c_rate * t_end / 3600.0 if np.isfinite(t_end) else float("nan")


def capacity_rate_figure(runs, param: dict) -> Figure:
    """Delivered capacity to the cutoff against mean C-rate, measured and model.

    Parameters
    ----------
    runs : list of RunData
    param : dict
        Parameter file of the group.

    Returns
    -------
    matplotlib.figure.Figure
        Points per log (measured, and the model driven by the log's own current) and the model's
        constant-current curve, as a fraction of rated capacity.
    """
    p = _values(param)
    fig = Figure(figsize=(6.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    rates, soc0s, cutoffs = [], [], []
    for k, run in enumerate(runs):
        a = _run_arrays(run, param)
        t_meas = rk.time_to_cutoff(*_window_means(a["t"], a["v"]), a["n_s"] * a["cutoff"])
        te, ie = _extended(a)
        sim = alt.simulate_form(param["form"], te, ie, a["Q"], a["n_s"], a["soc0"], **p)
        t_model = rk.time_to_cutoff(*_window_means(te, sim["v_pack_V"]), a["n_s"] * a["cutoff"])
        keep = a["t"] < t_meas if np.isfinite(t_meas) else slice(None)
        c_rate = float(np.mean(a["i"][keep])) / a["Q"]
        rated = 1000.0 * a["Q"]
        ax.plot(c_rate, _delivered_mAh(a["t"], a["i"], t_meas) / rated,
                label="measured" if k == 0 else None, **{**MEASURED, "markersize": 6})
        ax.plot(c_rate, _delivered_mAh(te, ie, t_model) / rated, marker="x", linestyle="none",
                color=MODEL["color"], markersize=8,
                label="model, log's own current" if k == 0 else None)
        ax.annotate(run.run_id, (c_rate, _delivered_mAh(a["t"], a["i"], t_meas) / rated),
                    fontsize=6, xytext=(4, -8), textcoords="offset points")
        rates.append(c_rate)
        soc0s.append(a["soc0"])
        cutoffs.append(a["cutoff"])
    if rates:
        grid = np.geomspace(0.3 * min(rates), 1.5 * max(rates), 25)
        cap = [_constant_current_capacity(param["form"], p, c, soc0s[0], cutoffs[0]) for c in grid]
        ax.plot(grid, cap, label="model, constant current", **MODEL)
    ax.set_xscale("log")
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("mean discharge rate [C = 1/h]")
    ax.set_ylabel("delivered to cutoff / rated capacity [-]")
    ax.set_title(f"{param.get('group') or 'battery'}: capacity derating with rate")
    ax.legend()
    return fig


def battery_figures(runs, params: dict) -> dict[str, Figure]:
    """All diagnostic figures of one battery group fit.

    Parameters
    ----------
    runs : list of RunData
        The group's accepted discharge logs.
    params : dict
        The group's parameter file (default or alternative form).

    Returns
    -------
    dict of str to matplotlib.figure.Figure
        ``voltage_<run_id>`` per log and ``capacity_vs_rate``.
    """
    figs = {f"voltage_{run.run_id}": voltage_figure(run, params) for run in runs}
    figs["capacity_vs_rate"] = capacity_rate_figure(runs, params)
    return figs
