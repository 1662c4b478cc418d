"""Figures of the drive line: frequency response ([ISMA2018, Figs. 7–9]) and analyses (Figs. 10–14).

Builders return matplotlib Figures and never write files. Every load keeps the colour
:func:`fwav_ident.plotting.report_style.load_colour` gives it (the report's single palette);
measured points are markers, model predictions lines.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from fwav_ident.models.driveline import harmonic_response
from fwav_ident.plotting.report_style import load_colour as _report_load_colour
from fwav_ident.signal.sinefit import dwell_sine_fits
from fwav_ident.simulation.driveline import drive_parameters

#: Panel order and titles of the frequency-response figure ([ISMA2018, sec. 2.1.3]).
LOAD_TYPES: dict[str, str] = {
    "inertia_beam": "Load 1: inertia beams (Fig. 7)",
    "wing_2dof": "Load 2: wings, 2 DOF (Fig. 8)",
    "wing_1dof": "Load 3: wings, 1 DOF at 90 deg (Fig. 9)",
}


def load_colour(name: str) -> str:
    """Colour of a load: the report's palette (:func:`fwav_ident.plotting.report_style.load_colour`),
    so a load has one colour in every figure and table."""
    return _report_load_colour(name)


def model_curve(p: dict, frequency_Hz, current_amplitude):
    """Harmonic-balance amplitude [rad] and lag [rad] of a parameter set over frequency."""
    return harmonic_response(2 * np.pi * np.asarray(frequency_Hz), current_amplitude, p["J_s"],
                             p["B_l"], p["B_aero"], p["K_s"], p["N"], p["K_t"])


def _mark_frequencies(ax, f0, f_peak, colour):
    ax.axvline(f0, color=colour, linestyle="--", linewidth=0.8)
    if f_peak is not None and np.isfinite(f_peak):
        ax.axvline(f_peak, color=colour, linestyle=":", linewidth=0.8)


def frequency_response_figure(loads: list[dict]) -> Figure:
    """Stroke amplitude vs drive frequency, measured and model, one panel per load type.

    Parameters
    ----------
    loads : list of dict
        Per load: ``name, load_type, points`` (DataFrame of dwells with ``frequency_Hz,
        amplitude_rad, model_amplitude_rad, near_limit``), ``curve_f_Hz, curve_amplitude_rad``
        (model at the sweep's full current), ``f0_Hz``, ``f_peak_Hz``.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per load type present (no empty panel; a figure without any load says so).
        Dashed verticals: natural frequency; dotted: peak frequency of the full-current model.
    """
    present = {ld["load_type"] for ld in loads}
    types = {k: v for k, v in LOAD_TYPES.items() if k in present}
    types.update({k: k for k in sorted(present - set(LOAD_TYPES))})
    if not types:
        fig = Figure(figsize=(6, 1.5))
        fig.text(0.5, 0.5, "no fitted drive-line load: no frequency response to draw",
                 ha="center", va="center", fontsize=9)
        return fig
    fig = Figure(figsize=(4 * len(types) + 0.5, 3.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(types), sharey=True, squeeze=False)[0])
    for ax, (ltype, title) in zip(axes, types.items(), strict=True):
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("drive frequency [Hz]")
        group = [ld for ld in loads if ld["load_type"] == ltype]
        for ld in group:
            c = load_colour(ld["name"])
            pts = ld["points"]
            for _, run in pts.groupby("run_id"):
                run = run.sort_values("frequency_Hz")
                ax.plot(run["frequency_Hz"], np.degrees(run["amplitude_rad"]), "o", color=c, ms=3.5)
                ax.plot(run["frequency_Hz"], np.degrees(run["model_amplitude_rad"]), "-", color=c, lw=1.2)
            lim = pts[pts["near_limit"].astype(bool)]
            if len(lim):
                ax.plot(lim["frequency_Hz"], np.degrees(lim["amplitude_rad"]), "x", color="k", ms=6)
            ax.plot(ld["curve_f_Hz"], np.degrees(ld["curve_amplitude_rad"]), "-", color=c, lw=0.7,
                    alpha=0.5)
            _mark_frequencies(ax, ld["f0_Hz"], ld.get("f_peak_Hz"), c)
            ax.plot([], [], "s", color=c, label=f"{ld['name']} (f0 {ld['f0_Hz']:.2f} Hz)")
        ax.plot([], [], "o", color="#57606a", ms=3.5, label="measured dwells")
        ax.plot([], [], "-", color="#57606a", lw=1.2, label="model at each dwell's current")
        ax.plot([], [], "-", color="#57606a", lw=0.7, alpha=0.5, label="model at full current")
        if any(ld["points"]["near_limit"].astype(bool).any() for ld in group):
            ax.plot([], [], "x", color="k", ms=6, label="near the stroke limit")
        ax.legend(loc="upper right", fontsize=7)
    for ax in axes:
        ax.axhline(90.0, color="#6e7781", lw=0.8)
        ax.set_ylim(0, 100)
    axes[0].set_ylabel("stroke amplitude [deg] (grey: 90 deg limit)")
    fig.suptitle("Constant-current sweeps: dashed f0, dotted peak of the full-current model",
                 fontsize=9)
    return fig


def driveline_figures(runs, d: dict) -> dict[str, Figure]:
    """Diagnostic figures of one group fit (called by ``pipeline.fit.figures``).

    Parameters
    ----------
    runs : list of RunData
        The group's accepted sweeps.
    d : dict
        The group's parameter file.

    Returns
    -------
    dict
        ``{"amplitude_phase": Figure}``: amplitude and phase lag vs frequency per sweep, measured
        and model (at each dwell's measured current), with the dwell current on a right axis (the
        model line jumps where the current steps).
    """
    p = drive_parameters(d)
    c = load_colour(p.get("load_name") or d.get("group") or "")
    fig = Figure(figsize=(7, 6), layout="constrained")
    ax_a, ax_p = fig.subplots(2, 1, sharex=True)
    ax_i = ax_a.twinx()  # the dwell current: where it steps, the model line jumps (sawtooth)
    ax_i.set_ylabel("dwell current amplitude [A] (grey steps)", color="#6e7781")
    markers = "osd^v<>"
    for k, run in enumerate(runs):
        dw = dwell_sine_fits(run.table, dwell_s=(run.metadata.get("excitation") or {}).get("dwell_s"))
        if dw.empty:
            continue
        dw = dw.sort_values("frequency_Hz")
        amp, lag = model_curve(p, dw["frequency_Hz"], dw["current_amplitude_A"])
        m = markers[k % len(markers)]
        ax_a.plot(dw["frequency_Hz"], np.degrees(amp), "-", color=c, lw=1,
                  alpha=1.0 - 0.5 * k / max(len(runs), 1),
                  label=f"{run.run_id}: model at each dwell's current")
        ax_a.plot(dw["frequency_Hz"], np.degrees(dw["amplitude_rad"]), m, color=c, ms=4,
                  mfc="none", label=f"{run.run_id}: measured dwells")
        ax_i.step(dw["frequency_Hz"], dw["current_amplitude_A"], where="mid", color="#6e7781",
                  lw=0.8, ls=":")
        ax_p.plot(dw["frequency_Hz"], np.degrees(dw["phase_lag_rad"]), m, color=c, ms=4, mfc="none")
        ax_p.plot(dw["frequency_Hz"], np.degrees(lag), "-", color=c, lw=1)
    for ax in (ax_a, ax_p):
        _mark_frequencies(ax, p["f0_Hz"], None, c)
    ax_a.set_ylabel("stroke amplitude [deg]")
    ax_p.set_ylabel("lag behind current [deg]")
    ax_p.set_xlabel("drive frequency [Hz]")
    ax_a.legend(fontsize=7)
    ax_a.set_title(f"{d.get('group')}: J_s = {p['J_s']:.4g} kg m², B_l = {p['B_l']:.3g} N m s/rad, "
                   f"C_D = {p['C_D']:.3g}, f0 = {p['f0_Hz']:.3f} Hz", fontsize=9)
    return {"amplitude_phase": fig}


def constant_velocity_figure(curves: pd.DataFrame, quantity: str, ylabel: str, title: str) -> Figure:
    """Input power (Fig. 10) or efficiency (Fig. 11) vs frequency at constant wing velocity.

    Parameters
    ----------
    curves : pandas.DataFrame
        Long table with ``load, velocity_amplitude_m_s, frequency_Hz, f0_Hz, feasible`` and the
        column ``quantity``.
    quantity : str
        Column to plot (``P_el_W`` or ``efficiency``).
    """
    loads = list(dict.fromkeys(curves["load"]))
    fig = Figure(figsize=(5 * max(len(loads), 1), 3.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, max(len(loads), 1), squeeze=False)[0])
    for ax, load in zip(axes, loads, strict=False):
        c = load_colour(load)
        sub = curves[curves["load"] == load]
        vs = sorted(sub["velocity_amplitude_m_s"].unique())
        for j, v in enumerate(vs):
            s = sub[sub["velocity_amplitude_m_s"] == v].sort_values("frequency_Hz")
            alpha = 0.35 + 0.65 * (j + 1) / len(vs)
            y = s[quantity].where(s["feasible"].astype(bool))
            ax.plot(s["frequency_Hz"], y, "-", color=c, alpha=alpha, label=f"{v:g} m/s")
            ax.plot(s["frequency_Hz"], s[quantity], ":", color=c, alpha=alpha, lw=0.8)
        ax.axvline(sub["f0_Hz"].iloc[0], color=c, linestyle="--", lw=0.8)
        ax.set_title(f"{load} (dashed: f0; dotted: beyond a limit)", fontsize=9)
        ax.set_xlabel("drive frequency [Hz]")
        ax.set_ylabel(ylabel)
        ax.legend(title="wing velocity")
    fig.suptitle(title, fontsize=9)
    return fig


def torque_figure(torques: pd.DataFrame) -> Figure:
    """Torque contributions over one steady cycle, at f0 and off resonance (Fig. 12)."""
    cases = list(dict.fromkeys(torques["case"]))
    fig = Figure(figsize=(4.2 * len(cases), 3.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(cases), sharey=True, squeeze=False)[0])
    styles = {"inertial": ("#0072B2", "-"), "spring": ("#009E73", "-"), "friction": ("#CC79A7", "--"),
              "aero": ("#E69F00", "--"), "motor": ("#000000", "-")}
    for ax, case in zip(axes, cases, strict=True):
        s = torques[torques["case"] == case]
        period = 1.0 / s["frequency_Hz"].iloc[0]
        for name, (col, ls) in styles.items():
            ax.plot(s["time_s"] / period, 1e3 * s[f"{name}_Nm"], ls, color=col, label=name)
        ax.set_title(f"{case}: {s['frequency_Hz'].iloc[0]:.2f} Hz", fontsize=9)
        ax.set_xlabel("time [cycles]")
    axes[0].set_ylabel("torque at the load [mN m]")
    axes[0].legend()
    fig.suptitle(f"Torque contributions, {torques['load'].iloc[0]}, constant wing velocity", fontsize=9)
    return fig


def sensitivity_figure(df: pd.DataFrame, x: str, xlabel: str, title: str, band_Hz=None) -> Figure:
    """Efficiency at the adapted natural frequency vs a design parameter (Figs. 13–14).

    Parameters
    ----------
    df : pandas.DataFrame
        ``reading, <x>, efficiency, f0_Hz, feasible, chosen`` (one curve per motor-inertia reading).
    band_Hz : (float, float), optional
        Useful flapping band, shaded on the natural-frequency panel. [Hz]
    """
    fig = Figure(figsize=(9, 3.6), layout="constrained")
    ax_e, ax_f = fig.subplots(1, 2)
    for reading, s in df.groupby("reading", sort=False):
        chosen = bool(s["chosen"].iloc[0])
        ls, lab = ("-", f"{reading} (chosen)") if chosen else ("--", f"{reading}")
        feas = s["feasible"].astype(bool)
        ax_e.plot(s[x], s["efficiency"], ls, color="#0072B2" if chosen else "#6e7781", label=lab)
        ax_e.plot(s[x][feas], s["efficiency"][feas], "o", color="#0072B2" if chosen else "#6e7781", ms=3)
        ax_f.plot(s[x], s["f0_Hz"], ls, color="#0072B2" if chosen else "#6e7781", label=lab)
    if band_Hz is not None:
        ax_f.axhspan(band_Hz[0], band_Hz[1], color="#009E73", alpha=0.12, label="useful band")
    ax_e.set_xlabel(xlabel)
    ax_e.set_ylabel("efficiency P_aero/P_el [-] (dots: feasible)")
    ax_f.set_xlabel(xlabel)
    ax_f.set_ylabel("adapted natural frequency [Hz]")
    ax_e.legend(title="rotor-inertia reading")
    ax_f.legend()
    fig.suptitle(title, fontsize=9)
    return fig


def grid_figure(N, K_s, efficiency, feasible) -> Figure:
    """Efficiency over the gear-ratio × spring-stiffness grid (infeasible points hatched out)."""
    fig = Figure(figsize=(5.5, 4.2), layout="constrained")
    ax = fig.subplots()
    eff = np.where(feasible, efficiency, np.nan)
    m = ax.pcolormesh(np.asarray(K_s) * 1e3, N, eff, shading="auto", cmap="viridis")
    fig.colorbar(m, ax=ax, label="efficiency [-]")
    ax.set_xlabel("spring stiffness [mN m/rad]")
    ax.set_ylabel("gear ratio [-]")
    ax.set_title("Efficiency at the adapted natural frequency (blank: infeasible)", fontsize=9)
    return fig
