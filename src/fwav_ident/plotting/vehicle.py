"""Figures of the vehicle trade space (analogues of [Roberts2019, Figs. 9-16]). Each returns a Figure."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from fwav_ident.plotting.report_style import wing_colour  # noqa: E402

_FIG_NO = {"A": 9, "B": 10, "C": 11, "D": 12}


def net_lift_figures(records: list[Mapping[str, Any]]) -> dict[str, plt.Figure]:
    """Net lift over the discharge for every capacity, one figure per wing (Figs. 9-12).

    Time on x, capacity on y, net lift ``L - W`` as colour; steps where the vehicle does not fly
    are hatched grey. Only the ``max_lift`` cases are drawn (as in [Roberts2019]).
    """
    figs = {}
    for wing in sorted({r["wing"] for r in records}):
        cases = sorted((r for r in records if r["wing"] == wing and r["objective"] == "max_lift"),
                       key=lambda r: r["capacity_mAh"])
        if not cases:
            continue
        fig, ax = plt.subplots(figsize=(7, 4.2))
        vmax = max([np.nanmax(np.abs(np.asarray(r["history"]["net_lift_N"], dtype=float)))
                    for r in cases if r["history"]["net_lift_N"]] + [0.05])
        caps = [r["capacity_mAh"] for r in cases]
        dq = np.diff(caps).min() if len(caps) > 1 else 100
        for r in cases:
            h = r["history"]
            t = np.asarray(h["t_s"], dtype=float)
            net = np.asarray(h["net_lift_N"], dtype=float)
            if t.size == 0:
                continue
            q = r["capacity_mAh"]
            dt = np.diff(t).min() if t.size > 1 else 1.0
            edges = np.append(t, t[-1] + dt)
            mesh = ax.pcolormesh(edges, [q - dq / 2, q + dq / 2], net[None, :], cmap="RdBu",
                                 vmin=-vmax, vmax=vmax, shading="flat")
        fig.colorbar(mesh, ax=ax, label="net lift L - W [N]")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("battery capacity [mAh]")
        ax.set_title(f"Wing {wing}: net lift over the discharge (cf. [Roberts2019, Fig. {_FIG_NO.get(wing, '')}])",
                     color=wing_colour(wing))
        fig.tight_layout()
        figs[f"fig{_FIG_NO.get(wing, 0):02d}_net_lift_wing{wing}"] = fig
    return figs


def lift_vs_strouhal(sweep: pd.DataFrame) -> plt.Figure:
    """Maximum lift trimmed at each Strouhal target at full charge, with the weight (Fig. 13)."""
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ok = sweep.dropna(subset=["lift_N"])
    ax.plot(ok["strouhal"], ok["lift_N"], "-", marker=".", color=wing_colour("C"),
            label="max lift, wing C (trim at each target)")
    if len(sweep):
        ax.axhline(float(sweep["weight_N"].iloc[0]), color="k", ls="--", lw=1, label="weight")
    ax.axhline(3.39, color="grey", ls=":", lw=1, label="[Roberts2019] experiment 3.39 N")
    ax.set_xlabel("Strouhal number (achieved amplitude) [-]")
    ax.set_ylabel("lift [N]")
    ax.legend(frameon=False)
    ax.set_title("Lift vs trim Strouhal number, wing C (cf. [Roberts2019, Fig. 13])")
    fig.tight_layout()
    return fig


def bending_surfaces(runs: list[Mapping[str, Any]]) -> plt.Figure:
    """Span-normalised spar bending over one cycle for each stiffness (Fig. 14)."""
    fig = plt.figure(figsize=(6.5, 4.8))
    ax = fig.add_subplot(projection="3d")
    cmaps = ["Blues", "Oranges", "Greens"]
    labels = []
    for k, r in enumerate(runs):
        if r.get("bending_m") is None:
            continue
        w = np.asarray(r["bending_m"], dtype=float)
        y = np.asarray(r["y_m"], dtype=float) / float(r["semispan_m"])
        t = np.asarray(r["t_s"], dtype=float)
        tau = t / (t[-1] + (t[1] - t[0])) if t.size > 1 else t
        Y, T = np.meshgrid(y, tau)
        ax.plot_surface(Y, T, w / float(r["semispan_m"]), cmap=cmaps[k % 3], alpha=0.7,
                        linewidth=0)
        labels.append(f"EI x {r['stiffness_factor']:g} ({cmaps[k % 3][:-1].lower()}): "
                      f"lift {r['lift_N']:.2f} N, tip w/R max {np.max(np.abs(w[:, -1])) / float(r['semispan_m']):.2f}")
    ax.set_xlabel("span y/R [-]")
    ax.set_ylabel("cycle t f [-]")
    ax.set_zlabel("bending w/R [-]")
    ax.set_title("Wing C spar bending, two stiffnesses (cf. [Roberts2019, Fig. 14])")
    fig.text(0.02, 0.02, "\n".join(labels), fontsize=8)
    return fig


def end_times(ts: pd.DataFrame, column: str, label: str) -> plt.Figure:
    """Discharge time or endurance vs capacity, per wing and objective (Figs. 15-16)."""
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for wing in sorted(ts["wing"].unique()):
        for obj, ls in (("endurance", "-"), ("max_lift", ":")):
            sub = ts[(ts["wing"] == wing) & (ts["objective"] == obj)].sort_values("capacity_mAh")
            if len(sub):
                ax.plot(sub["capacity_mAh"], sub[column], ls, marker="o", ms=3,
                        color=wing_colour(wing), label=f"wing {wing}, {obj}")
    ax.set_xlabel("battery capacity [mAh]")
    ax.set_ylabel(label)
    ax.legend(frameon=False, fontsize=7, ncol=2)
    fig.tight_layout()
    return fig
