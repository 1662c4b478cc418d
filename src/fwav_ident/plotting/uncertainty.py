"""Figures of the sampled propagation and the variance attribution (docs/uncertainty.md
sections 4 and 5): trade-space outputs vs capacity and the net lift over the discharge with the
90 % band of the parameter draws, and the grouped total Sobol' indices as bars."""

from __future__ import annotations

import numpy as np
import pandas as pd

from fwav_ident.atomic import save_figure


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _band(summary: pd.DataFrame, column: str, out_png, *, objective: str, ylabel: str,
          title: str, label: str, nominal: pd.DataFrame | None = None,
          zero_line: bool = False) -> None:
    """``<column>_mean`` vs capacity per wing with the band ``<column>_q05``..``_q95``; with
    ``nominal`` (the trade space's table) its ``column`` per wing as a dotted line."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    s = summary[summary["objective"] == objective]
    for wing, g in s.groupby("wing"):
        g = g.sort_values("capacity_mAh")
        line, = ax.plot(g["capacity_mAh"], g[f"{column}_mean"], marker="o", ms=3,
                        label=label.format(wing=wing))
        ax.fill_between(g["capacity_mAh"], g[f"{column}_q05"], g[f"{column}_q95"],
                        color=line.get_color(), alpha=0.25, lw=0)
        if nominal is not None:
            n = nominal[(nominal["wing"] == wing) & (nominal["objective"] == objective)]
            ax.plot(n["capacity_mAh"], n[column], ls=":", color=line.get_color(),
                    label=f"wing {wing}, trade space (whole steps)")
    if zero_line:
        ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("rated capacity [mA h]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(out_png, fig)


def endurance_band(summary: pd.DataFrame, out_png, nominal: pd.DataFrame | None = None,
                   objective: str = "max_lift") -> None:
    """Endurance vs capacity per wing with the 90 % band (5-95 % quantiles) of the draws [s]."""
    _band(summary, "endurance_s", out_png, objective=objective, nominal=nominal,
          ylabel="endurance [s]", label="wing {wing} (mean)",
          title=f"Endurance ({objective} trims), 90 % band of the parameter draws")


def lift_band(summary: pd.DataFrame, out_png, objective: str = "max_lift") -> None:
    """Maximum net lift over the discharge vs capacity per wing with the 90 % band [N]."""
    _band(summary, "max_net_lift_N", out_png, objective=objective, zero_line=True,
          ylabel="max net lift over the discharge [N]", label="wing {wing}",
          title="Net lift (L - W), 90 % band of the parameter draws")


def attribution_bars(df: pd.DataFrame, out_png) -> None:
    """Bar figure of the grouped total Sobol' indices [-] per wing and output, with their
    confidence half-widths as error bars."""
    from fwav_ident.uncertainty.attribution import GROUPS

    plt = _pyplot()
    outputs = list(dict.fromkeys(df["output"]))
    fig, axes = plt.subplots(1, max(len(outputs), 1), figsize=(4.2 * max(len(outputs), 1), 3.6),
                             squeeze=False)
    wings = sorted(set(df["wing"]))
    width = 0.8 / max(len(GROUPS), 1)
    for ax, o in zip(axes[0], outputs, strict=False):
        d = df[df["output"] == o]
        for j, G in enumerate(GROUPS):
            sel = [d[(d["wing"] == w) & (d["group"] == G)] for w in wings]
            ax.bar(np.arange(len(wings)) + (j - 1.5) * width, [float(x["ST"].sum()) for x in sel],
                   width, yerr=[float(x["ST_conf"].sum()) for x in sel], label=G)
        ax.set_xticks(np.arange(len(wings)), [f"wing {w}" for w in wings])
        ax.set_ylim(0, 1.1)
        ax.set_ylabel("total Sobol' index [-]")
        ax.set_title(o)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    save_figure(out_png, fig)


def history_band(bands: dict, out_png) -> None:
    """Net lift ``L - W`` over the discharge [N] of one case per wing: the median over the draws
    and their 90 % band (5-95 % quantiles at common times), one panel per wing.

    ``bands`` maps ``(wing, capacity_mAh)`` to the frame of
    :func:`fwav_ident.pipeline.propagation.history_band`; the time where the first draw's
    discharge ends is marked. The band's width ``q95 - q05`` [mN] is drawn on a second axis
    (dashed): on tightly determined fits the band is far narrower than the line.
    """
    plt = _pyplot()
    keys = sorted(bands)
    n = max(len(keys), 1)
    cols = 2 if n > 1 else 1
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.2 * rows), squeeze=False)
    for ax, (wing, q) in zip(axes.flat, keys, strict=False):
        b = bands[(wing, q)]
        if len(b):
            n_all = int(b["n_draws"].max())
            line, = ax.plot(b["t_s"], b["median"], label="median of the draws")
            ax.fill_between(b["t_s"], b["q05"], b["q95"], color=line.get_color(), alpha=0.25,
                            lw=0, label=f"90 % band ({n_all} draws)")
            short = b["n_draws"] < n_all
            if short.any():
                t0 = float(b.loc[short, "t_s"].iloc[0])
                ax.axvline(t0, color="grey", ls=":", lw=0.8,
                           label="first draw's discharge ends")
            tw = ax.twinx()
            tw.plot(b["t_s"], 1e3 * (b["q95"] - b["q05"]), color="grey", ls="--", lw=0.9)
            tw.set_ylabel("band width q95 - q05 [mN] (dashed)", fontsize=7, color="grey")
            tw.tick_params(axis="y", labelsize=7, colors="grey")
            tw.set_ylim(bottom=0.0)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_title(f"wing {wing}, {q} mAh (max_lift trims)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("net lift L - W [N]")
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(keys):]:
        ax.set_visible(False)
    fig.suptitle("Net lift over the discharge, 90 % band of the parameter draws", fontsize=10)
    fig.tight_layout()
    save_figure(out_png, fig)
