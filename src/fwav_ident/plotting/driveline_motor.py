"""Figures of the gear-ratio and spring analyses with motor-side losses (returns Figures only).

The loss-component figure stacks, at the adapted resonance, the shares of the electrical input
power that go to copper, motor mechanical, load-side and aerodynamic power, so the efficiency (the
aerodynamic share) and the reason for its optimum are read off one panel.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

#: Loss components of the stacked figure: column, label, colour (Okabe-Ito).
COMPONENTS = (("P_copper_W", "copper R<i^2>", "#D55E00"),
              ("P_motor_mech_W", "motor mechanical (N^2 B_m, N T_c)", "#E69F00"),
              ("P_load_W", "load-side viscous (B_load)", "#56B4E9"),
              ("P_aero_W", "aerodynamic (useful)", "#009E73"))
LIMIT_MARKERS = {"current": "s", "stroke": "^", "voltage": "D", "band": "x"}


def gear_figure(df: pd.DataFrame, title: str) -> Figure:
    """Efficiency and input power vs gear ratio at the adapted resonance, per spring case.

    Parameters
    ----------
    df : pandas.DataFrame
        ``spring_case, gear_ratio, efficiency, P_el_W, feasible, binding_limit`` rows.
    title : str
        Figure title.
    """
    fig = Figure(figsize=(10, 3.8), layout="constrained")
    ax_e, ax_p = fig.subplots(1, 2)
    styles = {"fixed": ("-", "#0072B2"), "adapted": ("--", "#CC79A7")}
    for case, s in df.groupby("spring_case", sort=False):
        ls, col = styles.get(case, ("-", "#6e7781"))
        ax_e.plot(s["gear_ratio"], s["efficiency"], ls, color=col, label=f"{case} spring")
        ax_p.plot(s["gear_ratio"], s["P_el_W"] * 1e3, ls, color=col, label=f"{case} spring")
        feas = s["feasible"].astype(bool)
        ax_e.plot(s["gear_ratio"][feas], s["efficiency"][feas], "o", color=col, ms=3)
        for lim, mk in LIMIT_MARKERS.items():
            sel = ~feas & (s["binding_limit"] == lim)
            if sel.any():
                ax_e.plot(s["gear_ratio"][sel], s["efficiency"][sel], mk, color=col, mfc="none",
                          ms=6, label=f"{case}: infeasible, {lim} limit")
    ax_e.set_xlabel("gear ratio N [-]")
    ax_e.set_ylabel("efficiency P_aero/P_el [-] (dots: feasible)")
    ax_p.set_yscale("log")
    ax_p.set_xlabel("gear ratio N [-]")
    ax_p.set_ylabel("electrical input power [mW] (log)")
    ax_e.legend(fontsize=7)
    ax_p.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    return fig


def spring_figure(df: pd.DataFrame, title: str) -> Figure:
    """Efficiency vs spring stiffness at a fixed gear ratio (adapted resonance, fixed frequency)."""
    fig = Figure(figsize=(10, 3.8), layout="constrained")
    ax_e, ax_f = fig.subplots(1, 2)
    styles = {"adapted resonance": ("-", "#0072B2"), "fixed frequency": ("--", "#6e7781")}
    for case, s in df.groupby("case", sort=False):
        ls, col = styles.get(case, ("-", "#6e7781"))
        k = s["spring_Nm_per_rad"] * 1e3
        feas = s["feasible"].astype(bool)
        ax_e.plot(k, s["efficiency"], ls, color=col, label=case)
        ax_e.plot(k[feas], s["efficiency"][feas], "o", color=col, ms=3)
        ax_f.plot(k, s["f_Hz"], ls, color=col, label=case)
    ax_e.set_xlabel("spring stiffness [mN m/rad]")
    ax_e.set_ylabel("efficiency [-] (dots: feasible)")
    ax_f.set_xlabel("spring stiffness [mN m/rad]")
    ax_f.set_ylabel("flapping frequency [Hz]")
    ax_e.legend(fontsize=7)
    ax_f.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    return fig


def loss_stack_figure(df: pd.DataFrame, title: str) -> Figure:
    """Shares of the input power by loss component vs gear ratio, stacked (the top is 1).

    Parameters
    ----------
    df : pandas.DataFrame
        One spring case: ``gear_ratio, P_el_W`` and the columns of :data:`COMPONENTS`,
        ``feasible``.
    title : str
        Figure title.
    """
    fig = Figure(figsize=(10, 3.8), layout="constrained")
    ax_s, ax_a = fig.subplots(1, 2)
    s = df.sort_values("gear_ratio")
    N = s["gear_ratio"].to_numpy()
    shares = [s[c].to_numpy() / s["P_el_W"].to_numpy() for c, _, _ in COMPONENTS]
    ax_s.stackplot(N, *shares, labels=[lab for _, lab, _ in COMPONENTS],
                   colors=[col for _, _, col in COMPONENTS], alpha=0.85)
    k = int(np.argmax(shares[-1]))
    ax_s.axvline(N[k], color="k", lw=0.8, ls=":")
    ax_s.text(N[k], 0.02, f" best N = {N[k]:g}", fontsize=7)
    infeasible = ~s["feasible"].astype(bool).to_numpy()
    if infeasible.any():
        ax_s.fill_between(N, 0, 1, where=infeasible, color="k", alpha=0.12, step="mid",
                          label="infeasible")
    ax_s.set_ylim(0, 1)
    ax_s.set_xlabel("gear ratio N [-]")
    ax_s.set_ylabel("share of the electrical input power [-]")
    ax_s.legend(fontsize=7, loc="center right")
    for (c, lab, col) in COMPONENTS:
        ax_a.plot(N, s[c] * 1e3, color=col, label=lab)
    ax_a.set_yscale("log")
    ax_a.set_xlabel("gear ratio N [-]")
    ax_a.set_ylabel("power [mW] (log)")
    ax_a.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    return fig
