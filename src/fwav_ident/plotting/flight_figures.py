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


def lift_figure(validation: dict | None, flight: dict):
    """Measured (mass and climb rate) vs predicted (coupled model) lift per segment; weight as a line."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.0, 3.4), layout="constrained")
    ax = fig.add_subplot()
    segs = flight.get("segments") or []
    idx = np.arange(len(segs))
    meas = np.array([s.get("lift_N") if s.get("lift_N") is not None else np.nan for s in segs], dtype=float)
    ax.plot(idx, meas, **{**MEASURED, "markersize": 6}, label="measured: m (g + dclimb/dt)/cos(roll)")
    pred = {r["index"]: r.get("lift_predicted_N") for r in (validation or {}).get("segments", [])}
    p = np.array([pred.get(i) if pred.get(i) is not None else np.nan for i in idx], dtype=float)
    if np.isfinite(p).any():
        ax.plot(idx, p, **{**MODEL, "linestyle": "none", "marker": "s"}, label="predicted (coupled model)")
    if flight.get("mass_kg"):
        ax.axhline(9.80665 * float(flight["mass_kg"]), color="0.5", lw=0.8, ls=":", label="weight m g")
    ax.set_xlabel("steady segment [-]")
    ax.set_ylabel("cycle-mean lift [N]")
    if len(idx):
        ax.set_xticks(idx)
    else:
        ax.text(0.5, 0.5, "no steady segment", ha="center", va="center", transform=ax.transAxes)
    ax.legend(loc="best")
    return fig
