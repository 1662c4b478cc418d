"""Figure of the one-at-a-time sensitivity of the published comparison (a tornado per quantity)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402


def _label(parameter: str, unit: str, method: str) -> str:
    fixed = " (fixed point)" if str(method).startswith("cycle of the baseline") else ""
    return f"{parameter}{fixed}"


def sensitivity_figure(sens: pd.DataFrame, ncols: int = 3) -> plt.Figure:
    """One panel per swept quantity: the range of ours over each parameter's values (bar), the
    baseline (black tick) and the paper's value (red dashed line).

    Parameters
    ----------
    sens : pandas.DataFrame
        results/validation/published_sensitivity.csv.
    ncols : int
        Panels per row.
    """
    groups = [(k, g) for k, g in sens.groupby(["item", "quantity"], sort=False)
              if g["ours"].notna().any()]
    n = max(len(groups), 1)
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.6 * ncols, 2.3 * nrows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.axis("off")
    for ax, ((item, quantity), g) in zip(axes.flat, groups, strict=False):
        labels = []
        for y, ((parameter, method), p) in enumerate(g.groupby(["parameter", "method"],
                                                                 sort=False)):
            vals = p["ours"].to_numpy(dtype=float)
            ok = np.isfinite(vals)
            if ok.any():
                lo, hi = float(np.min(vals[ok])), float(np.max(vals[ok]))
                ax.barh(y, hi - lo if hi > lo else 0.0, left=lo, height=0.6, color="#8fb3d9")
                for v, o in zip(p["value"], vals, strict=True):
                    if np.isfinite(o):
                        ax.annotate(f"{v:g}", (o, y), fontsize=6, ha="center", va="center")
            b = p[p["is_baseline"]]["ours"]
            if len(b) and np.isfinite(b.iloc[0]):
                ax.plot([b.iloc[0]] * 2, [y - 0.35, y + 0.35], color="k", lw=1.5)
            labels.append(_label(parameter, p["parameter_unit"].iloc[0], method))
        paper = g["paper"].dropna()
        if len(paper):
            ax.axvline(float(paper.iloc[0]), color="tab:red", ls="--", lw=1.2, label="paper")
        ax.set_yticks(range(len(labels)))
        ax.set_yticklabels(labels, fontsize=7)
        unit = g["unit"].iloc[0]
        ax.set_title(f"{item}: {quantity}", fontsize=7.5)
        ax.set_xlabel(f"ours [{unit}]", fontsize=7)
        ax.tick_params(axis="x", labelsize=7)
    fig.suptitle("One-at-a-time sensitivity (bar: range over the swept values, black: baseline, "
                 "red dashed: [Roberts2019])", fontsize=8)
    fig.tight_layout()
    return fig
