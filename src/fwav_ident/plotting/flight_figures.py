"""Figures of the flight validation ([Roberts2019, Fig. 19] and Table 3 analogues), from results files.

Builders take the dicts of ``results/flight/<run_id>.json`` and
``results/validation/flight/<run_id>.json`` and return matplotlib Figures; angles are shown in
degrees (converted here, at the edge).
"""

from __future__ import annotations

import numpy as np

from fwav_ident.plotting.report_style import MEASURED, MODEL, wing_colour


def plunge_cycle_figure(flight: dict, validation: dict | None):
    """Measured (and simulated, when compared) plunge angle over one flapping cycle.

    The measured curve is the harmonic fit of the first analysed segment; look at the amplitude
    (peak-to-peak) and at the shape of the downstroke, as in [Roberts2019, Fig. 19].
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.0, 3.4), layout="constrained")
    ax = fig.add_subplot()
    colour = wing_colour(flight.get("wing") or "")
    cyc = (validation or {}).get("cycle")
    if cyc:
        ph = np.asarray(cyc["phase"])
        ax.plot(ph, np.degrees(cyc["measured_rad"]), color=colour, lw=2.0,
                label=f"measured, segment {cyc['segment']}")
        ax.plot(ph, np.degrees(cyc["simulated_rad"]), **{**MODEL, "linestyle": "--"},
                label="simulated (coupled model)")
    else:
        for key, sides in sorted((flight.get("cycles") or {}).items())[:3]:
            for side, c in sides.items():
                ax.plot(c["phase"], np.degrees(c["plunge_rad"]), color=colour,
                        ls="-" if side == "left" else ":", label=f"segment {key}, {side} wing")
        reason = (validation or {}).get("reason") or "no coupled-model run"
        ax.set_title(f"simulation skipped: {reason}"[:90], fontsize=8)
    if not ax.lines:
        ax.text(0.5, 0.5, "no plunge signal in this log", ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel("cycle phase [-]")
    ax.set_ylabel("plunge angle [deg]")
    ax.set_xlim(0, 1)
    if ax.lines:
        ax.legend(loc="best")
    return fig


def _panel(ax, idx, meas, rows, key_pred, quantity, segs_label):
    """Measured points, predicted points and, where a band was computed, its central band as an
    error bar beside each measured point (offset to the right)."""
    ax.plot(idx, meas, **{**MEASURED, "markersize": 6}, label=segs_label)
    pred = np.array([(rows.get(i) or {}).get(key_pred) for i in idx], dtype=float)
    if np.isfinite(pred).any():
        ax.plot(idx, pred, **{**MODEL, "linestyle": "none", "marker": "s"},
                label="predicted (coupled model)")
    bands = [((rows.get(i) or {}).get("band") or {}).get(quantity) for i in idx]
    have = [i for i, b in zip(idx, bands, strict=True) if b and np.isfinite(b["band_lo"])]
    if have:
        b = [bands[list(idx).index(i)] for i in have]
        mean = np.array([x["mean"] for x in b])
        lo = mean - np.array([x["band_lo"] for x in b])
        hi = np.array([x["band_hi"] for x in b]) - mean
        level = (rows.get(have[0]) or {}).get("band_level", 0.9)
        ax.errorbar(np.asarray(have) + 0.18, mean, yerr=[np.clip(lo, 0, None), np.clip(hi, 0, None)],
                    fmt="D", ms=4, color=MODEL.get("color", "#1f77b4"), capsize=4, lw=1.2,
                    label=f"predicted {100 * level:.0f} % band (parameter draws)")


def lift_figure(validation: dict | None, flight: dict):
    """Measured vs predicted cycle-mean lift and pack current per segment, with the predicted band.

    Left: lift estimated from mass and climb rate against the coupled model, the weight as a
    line; right: the segment's mean pack current. Where the validation computed a predicted band
    (the parameter draws, docs/flight-validation.md), it stands beside each measured point as an
    error bar from its lower to its upper quantile.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.4, 3.4), layout="constrained")
    ax, ax_i = fig.subplots(1, 2)
    segs = flight.get("segments") or []
    idx = np.arange(len(segs))
    level = ((validation or {}).get("band") or {}).get("level", 0.9)
    rows = {r["index"]: {**r, "band_level": level} for r in (validation or {}).get("segments", [])}

    def measured(key):
        return np.array([s.get(key) if s.get(key) is not None else np.nan for s in segs],
                        dtype=float)

    _panel(ax, idx, measured("lift_N"), rows, "lift_predicted_N", "lift",
           "measured: m (g + dclimb/dt)/cos(roll)")
    if flight.get("mass_kg"):
        ax.axhline(9.80665 * float(flight["mass_kg"]), color="0.5", lw=0.8, ls=":", label="weight m g")
    ax.set_ylabel("cycle-mean lift [N]")
    _panel(ax_i, idx, measured("current_A"), rows, "current_predicted_A", "current",
           "measured: segment mean")
    ax_i.set_ylabel("mean pack current [A]")
    for a in (ax, ax_i):
        a.set_xlabel("steady segment [-]")
        if len(idx):
            a.set_xticks(idx)
        else:
            a.text(0.5, 0.5, "no steady segment", ha="center", va="center", transform=a.transAxes)
        if a.lines:
            a.legend(loc="best", fontsize=7)
    return fig
