"""One caption per report figure: what the figure shows and what to look for in it.

:func:`figure_caption` picks the caption by section and file stem; a figure without its own
caption gets its stem and the section's general advice. Captions never restate one another: each
says what is particular to its figure. Facts that depend on the run (which wing never flies in
Fig. 16) are passed in by the report from the tables it shows, never computed here.
"""

from __future__ import annotations

from pathlib import Path

#: (section, stem) -> caption; a stem ending in ``*`` matches by prefix.
CAPTIONS: dict[tuple[str, str], str] = {
    # --- fit diagnostics (section 2)
    ("servo", "torque_speed"): (
        "Measured output torque against speed, one colour per supply voltage, with the fitted "
        "bandwidth line of each voltage drawn thin and behind the samples ([Roberts2019, Fig. 2]). "
        "Look at the dark samples (saturated, full command): they trace the boundary the fit "
        "describes and should lie along their voltage's line; the light samples (partial command) "
        "sit below it by construction and do not enter the boundary fit."),
    ("servo", "power_efficiency"): (
        "Output power (solid) and efficiency (dashed) along the fitted boundary of each voltage; "
        "circles: power peaks, squares: efficiency peaks, black markers: the operating points the "
        "paper states. Look at how far the peaks move with voltage and whether the paper's points "
        "fall on the curves."),
    ("servo", "current"): (
        "Supply current against output torque per voltage, with the fitted straight line of each. "
        "Look for curvature or a voltage-dependent offset left in the scatter around the lines: "
        "the current model is linear in torque."),
    ("geartrain", "sweep"): (
        "One frequency sweep of the geartrain rig: encoder angle (top) and the Savitzky-Golay "
        "acceleration magnitude (bottom) against time ([Roberts2019, Fig. 4]). Look at whether the "
        "acceleration envelope grows smoothly with frequency; spikes mean the derivative window is "
        "too short for the encoder noise."),
    ("geartrain", "power_acceleration"): (
        "Electrical power above idle against |angular acceleration| with the fitted quadratic "
        "([Roberts2019, Fig. 5]). Look at the residual curvature: the cloud should follow the "
        "quadratic over the whole range, not only at low acceleration."),
    ("battery", "voltage_*"): (
        "Pack voltage of one discharge, measured and modelled, with the residual below "
        "([Roberts2019, Fig. 7]). Look at the knee before the cutoff: a model that reaches the "
        "cutoff early or late there misjudges the endurance the mission computes from it."),
    ("battery", "capacity_vs_rate"): (
        "Charge delivered to the cutoff against mean discharge rate, measured (markers) and model "
        "(line). Look at the slope: it is the rate derating the vehicle model applies to each "
        "battery capacity."),
    ("driveline", "amplitude_phase"): (
        "Stroke amplitude (top) and lag behind the current (bottom) against drive frequency for "
        "each sweep of the group; open markers: measured dwells, lines: the model at each dwell's "
        "measured current. The model line is jagged (a sawtooth) where the sweep steps its current "
        "amplitude from dwell to dwell: each point is the model at that dwell's own current, so "
        "the line jumps with the current, not with the fit (the dotted grey steps, right axis, are "
        "the dwell currents). Look at the markers against the line near "
        "the dashed natural frequency."),
    # --- drive-line analyses (section 5)
    ("driveline_analyses", "frequency_response"): (
        "Constant-current sweeps of every fitted load, one panel per load type present "
        "([ISMA2018, Figs. 7-9]); markers: measured dwells, lines: the model at each dwell's "
        "current (jagged where the current steps between dwells), thin lines: the model at the "
        "sweep's full current; crosses: dwells near the 90 deg stroke limit. Look at whether the "
        "dotted peak sits below the dashed natural frequency for the damped (wing) loads."),
    ("driveline_analyses", "power"): (
        "Electrical input power against frequency at constant wing-velocity amplitude "
        "([ISMA2018, Fig. 10]); dotted where a current or stroke limit is exceeded. Look at where "
        "each curve's minimum sits against the dashed natural frequency."),
    ("driveline_analyses", "efficiency"): (
        "Efficiency (aerodynamic over electrical power) at constant wing velocity "
        "([ISMA2018, Fig. 11]). Look at whether the maximum coincides with the power minimum of "
        "the previous figure."),
    ("driveline_analyses", "torques"): (
        "Torque contributions over one steady cycle at the natural frequency and off resonance "
        "([ISMA2018, Fig. 12]). Look at the spring and inertial torques at f0: they cancel, so the "
        "motor supplies only friction and aerodynamic torque there."),
    ("driveline_analyses", "gear_ratio"): (
        "Efficiency at the adapted natural frequency against gear ratio ([ISMA2018, Fig. 13]); "
        "dots mark feasible points (current, stroke and supply limits, useful band). Look at where "
        "the feasible maximum falls against the paper's N = 13."),
    ("driveline_analyses", "spring"): (
        "Efficiency against spring stiffness at a fixed gear ratio ([ISMA2018, Fig. 14]). Look at "
        "how flat the curve is: at resonance the spring moves the frequency, hardly the losses."),
    ("driveline_analyses", "grid"): (
        "Efficiency on the gear-ratio x spring grid at the adapted natural frequency; blank cells "
        "are infeasible. Look at the shape of the feasible region: its border is the binding "
        "limit."),
    ("driveline_analyses", "loss_components"): (
        "Where the input power goes at the adapted resonance, per gear ratio (identified "
        "motor-side losses). Look at which loss grows with N: it sets the gear-ratio optimum. "
        "Without a converged motor-form fit the panel says so instead."),
    # --- vehicle model (section 4)
    ("vehicle", "fig09_net_lift_wingA"): (
        "Net lift (lift minus weight) of wing A over the discharge for each battery capacity "
        "([Roberts2019, Fig. 9]). Look at the sign at the start: below zero, no capacity flies."),
    ("vehicle", "fig10_net_lift_wingB"): (
        "Net lift of wing B over the discharge per capacity ([Roberts2019, Fig. 10]). Look at when "
        "each curve crosses zero: that time is its endurance in Fig. 16."),
    ("vehicle", "fig11_net_lift_wingC"): (
        "Net lift of wing C, the flight-test wing, per capacity ([Roberts2019, Fig. 11]). Look at "
        "the capacity whose curve stays above zero longest."),
    ("vehicle", "fig12_net_lift_wingD"): (
        "Net lift of wing D per capacity ([Roberts2019, Fig. 12]). Look at the start of each curve "
        "against wing C's: the difference is what the other wing costs or gains at full charge."),
    ("vehicle", "fig13_lift_vs_strouhal_wingC"): (
        "Cycle-mean lift of wing C against the trim Strouhal number ([Roberts2019, Fig. 13]). Look "
        "at the Strouhal number of the maximum and compare it with the flight segments' Strouhal "
        "numbers in section 6."),
    ("vehicle", "fig14_bending_wingC"): (
        "Spar bending of wing C over the span and one cycle, at two stiffnesses "
        "([Roberts2019, Fig. 14]). Look at the tip deflection and its phase against the stroke."),
    ("vehicle", "fig15_discharge_time"): (
        "Time to the battery's voltage cutoff against rated capacity, one line per wing "
        "([Roberts2019, Fig. 15]). Look at the spread between wings at one capacity: this figure "
        "says how long the battery lasts, not whether the vehicle flies (that is Fig. 16)."),
    ("vehicle", "fig16_endurance"): (
        "Flight endurance (time during which a trim holds the weight) against rated capacity, one "
        "line per wing ([Roberts2019, Fig. 16]). Look at the capacity of each wing's maximum: "
        "beyond it the battery's weight costs more flight time than its charge adds."),
    # --- uncertainty (docs/uncertainty.md sections 4 and 5)
    ("uncertainty", "endurance_bands"): (
        "Flight endurance against rated capacity with the 90 % band (5-95 % quantiles) of the "
        "parameter draws, the nominal trade space dotted. Look at the band's width against the "
        "distance between capacities: where bands of neighbouring capacities overlap, the fits "
        "cannot tell which pack flies longer."),
    ("uncertainty", "net_lift_bands"): (
        "Maximum net lift (lift minus weight) over the discharge against rated capacity, 90 % band "
        "of the parameter draws. Look at where a band reaches zero: there the vehicle flies in "
        "some draws only, and the sampled band, not the linearised one, is the prediction."),
    ("uncertainty", "net_lift_discharge_bands"): (
        "Net lift (lift minus weight) over the discharge of one max_lift case per wing: the "
        "median of the parameter draws and their 90 % band (5-95 % quantiles at common times; "
        "the draws vary the wing, servo, geartrain and battery), its width on the right axis "
        "(dashed, mN). Look at where the band crosses zero: the spread of that time is the "
        "endurance's spread."),
    ("uncertainty", "variance_attribution"): (
        "Grouped total Sobol' index of each sub-model's parameters (servo, geartrain, battery, "
        "wing) for one case per wing, on a linearised surrogate of the fast path. Look at the "
        "tallest bar: its sub-model's measurement would narrow the prediction most."),
}

#: Sentence added to Fig. 16's caption, per wing at zero endurance at every capacity.
ZERO_ENDURANCE = ("{wings} at 0 s at every capacity: no trim holds the weight even at the start "
                  "of the discharge (net lift below zero throughout, Figs. 9-12), so the vehicle "
                  "never flies with {it} - a result of the model, not missing data.")


#: Caption of the one-at-a-time sensitivity figure (results/figures/validation/).
SENSITIVITY_CAPTION = (
    "One panel per compared quantity: each bar spans ours while one parameter alone takes its "
    "swept values (numbers on the bar: the value), the black tick is our baseline and the red "
    "dashed line [Roberts2019]'s number. Look for a bar that reaches the red line: that "
    "parameter alone can explain the difference; a bar far shorter than the gap means the "
    "difference lies elsewhere. Wing parameters (GJ, gk_k2, marked fixed point) are re-solved at "
    "the baseline's trim point, not re-trimmed.")


def _lookup(section: str, stem: str) -> str | None:
    if (section, stem) in CAPTIONS:
        return CAPTIONS[(section, stem)]
    for (sec, pattern), text in CAPTIONS.items():
        if sec == section and pattern.endswith("*") and stem.startswith(pattern[:-1]):
            return text
    return None


def figure_caption(section: str, path: str | Path, fallback: str, *, prefix: str = "",
                   zero_endurance_wings: list[str] | None = None) -> str:
    """The caption of one figure.

    Parameters
    ----------
    section : str
        ``servo``, ``geartrain``, ``battery``, ``driveline`` (fit figures), ``driveline_analyses``,
        ``vehicle`` or ``realdata``.
    path : path
        The figure file (its stem selects the caption).
    fallback : str
        The section's general advice, used when the figure has no caption of its own.
    prefix : str, optional
        Put before the caption (e.g. ``"servo fit of group X: "``).
    zero_endurance_wings : list of str, optional
        Wings whose endurance is zero at every capacity (from ``tradespace.csv``), named in
        Fig. 16's caption.
    """
    stem = Path(path).stem
    text = _lookup(section, stem)
    if text is None:
        text = f"{stem.replace('_', ' ')}. {fallback}"
    if stem == "fig16_endurance" and zero_endurance_wings:
        wings = sorted(zero_endurance_wings)
        names = (f"Wing {wings[0]} sits" if len(wings) == 1 else
                 "Wings " + ", ".join(wings[:-1]) + " and " + wings[-1] + " sit")
        text += " " + ZERO_ENDURANCE.format(wings=names,
                                            it="it" if len(wings) == 1 else "them")
    return prefix + text
