"""The conclusions table of the drive-line analyses: seed 001's claims beside our numbers.

One row per claim with columns ``claim, paper, ours, agrees`` (``yes``, ``no``, ``partly`` or
``n/a``) and ``source`` (where the claim is in seed 001). Built from the tables the analysis
stages wrote; it computes nothing physical itself.
"""

from __future__ import annotations

import math

import pandas as pd


def _ok(x) -> bool:
    return x is not None and math.isfinite(x)


def _pct(x: float) -> str:
    return f"{100 * x:+.2f} %" if _ok(x) else "n/a"


def _g(x, fmt="g") -> str:
    return format(x, fmt) if _ok(x) else "none feasible"


def _row(claim, paper, ours, agrees, source):
    return {"claim": claim, "paper": paper, "ours": ours, "agrees": agrees, "source": source}


def build_claims(ext: pd.DataFrame, summ: pd.DataFrame, torque: dict, sens: dict, cfg: dict) -> pd.DataFrame:
    """Assemble the table (see module docstring)."""
    rows = []
    tol = float(cfg.get("claim_tolerance", 0.01))
    if len(ext):
        dev = ext["min_power_rel_dev"].abs().max()
        rows.append(_row("minimum input power at the natural frequency (constant wing velocity)",
                         "f_min_power = f0 for wings 4 and 5",
                         f"largest |f_min_power/f0 - 1| over {ext['load'].nunique()} load(s) x "
                         f"{ext['velocity_amplitude_m_s'].nunique()} velocities: {_pct(dev)}",
                         "yes" if dev <= tol else "no", "S1 3.2.1, L397 (item 33)"))
        dev_e = ext["max_efficiency_rel_dev"].abs().max()
        rows.append(_row("efficiency best at the natural frequency (same curves)",
                         "same conclusion as for the input power",
                         f"largest |f_max_efficiency/f0 - 1|: {_pct(dev_e)}",
                         "yes" if dev_e <= tol else "no", "S1 3.2.2"))
    wings = summ[summ["load_type"].isin(["wing_1dof", "wing_2dof"])] if len(summ) else summ
    if len(wings):
        ratio = (wings["f_peak_Hz"] / wings["f0_Hz"])
        pred = (wings["f_peak_predicted_Hz"] / wings["f0_Hz"])
        below = bool((ratio < 1).all())
        rows.append(_row("peak amplitude frequency below the natural frequency for damped (wing) loads",
                         "below (3.2.1); 'above' in 3.1.2-3.1.3 (contradictory)",
                         "f_peak/f0 = " + ", ".join(f"{a}: {r:.4f} (f0*sqrt(1-2 zeta^2): {q:.4f})"
                                                    for a, r, q in zip(wings["load"], ratio, pred, strict=True)),
                         "partly" if below else "no",
                         "S1 3.1.2, 3.1.3, 3.2.1 (equations.md 4.5 flags)"))
    cases = {c["case"]: c for c in torque.get("cases", [])}
    if "at f0" in cases:
        at = cases["at f0"]
        off = [c for k, c in cases.items() if k != "at f0"]
        rows.append(_row("at f0 the spring cancels the inertial torque; the advantage fades off resonance",
                         "cancellation at f0 (Fig. 12)",
                         f"first-harmonic |spring + inertial| / inertial: {at['spring_inertia_residual']:.2e} "
                         f"at f0; " + ", ".join(f"{c['spring_inertia_residual']:.3f} at {c['case']}" for c in off),
                         "yes" if at["spring_inertia_residual"] < 0.01 else "no", "S1 3.2.3"))
        rows.append(_row("inertial torque substantially higher than damping torque",
                         "inertial >> damping (wing 4 at f0)",
                         f"inertial / (friction + aero) first-harmonic amplitude at f0: "
                         f"{at['inertial_over_damping']:.2f}",
                         "yes" if at["inertial_over_damping"] > 2 else "no", "S1 3.2.3"))
    chosen = sens["chosen_reading"]
    other = [k for k in sens["readings"] if k != chosen]
    r = sens["readings"][chosen]
    n_best = r["best_gear_ratio"]
    e13 = r["efficiency_at"].get("13")
    near = _ok(n_best) and 12 <= n_best <= 14
    rows.append(_row("gear ratio close to 13 gives the best efficiency",
                     "N about 13 (the motor can supply the torque)",
                     f"reading {chosen}: best feasible N = {_g(n_best)} (efficiency {_g(r['best_gear_efficiency'], '.3f')}); "
                     f"efficiency at N = 13: {e13:.3f}; feasible N: {_span(r['feasible_gear_ratios'])}",
                     "yes" if near else "no", "S1 3.2.4, L455-468 (item 32)"))
    e10, e15 = r["efficiency_at"].get("10"), r["efficiency_at"].get("15")
    rows.append(_row("gear ratio 10-15 acceptable without detrimental effect on efficiency",
                     "efficiency at 10 and 15 close to that at 13",
                     f"efficiency at N = 10 / 13 / 15: {e10:.3f} / {e13:.3f} / {e15:.3f} "
                     f"({_pct(e10 / e13 - 1)} / {_pct(e15 / e13 - 1)} vs 13)",
                     "yes" if max(abs(e10 / e13 - 1), abs(e15 / e13 - 1)) < 0.05 else "no",
                     "S1 3.2.4"))
    for o in other:
        ro = sens["readings"][o]
        rows.append(_row(f"gear-ratio optimum under the other rotor-inertia reading ({o})",
                         "N about 13",
                         f"J_m = {ro['J_m_kg_m2']:.2g} kg m^2: best feasible N = {_g(ro['best_gear_ratio'])} "
                         f"(feasible N: {_span(ro['feasible_gear_ratios'])}); "
                         f"J_s at the sidecar N = {ro['J_s_at_reference_N_kg_m2']:.3g} vs identified "
                         f"{ro['J_s_identified_kg_m2']:.3g} kg m^2 "
                         f"({'consistent' if ro['consistent_with_reference_N'] else 'inconsistent'})",
                         "yes" if _ok(ro["best_gear_ratio"]) and 12 <= ro["best_gear_ratio"] <= 14 else "no",
                         "S1 L247-250 vs equations.md 4.5"))
    mf = sens.get("motor_side_friction") or {}
    if mf:
        frac = mf.get("fraction_for_target")
        rows.append(_row("what would put the gear-ratio optimum near 13",
                         "(not discussed)",
                         "with constant B_l the resonant efficiency rises with N (copper loss ~ 1/N^2) until "
                         "f0 leaves the band; an optimum at N = 13 needs "
                         + (f"{100 * frac:.1f} % of B_l on the motor side (scaling with N^2)" if _ok(frac)
                            else "an N-dependent loss our model does not have"),
                         "n/a", "this work"))
    rg, rs = r["gear_efficiency_range"], r["spring_efficiency_range"]
    if rg is not None and rs is not None:
        rows.append(_row("gear ratio matters more than spring stiffness",
                         "larger efficiency change over the gear ratios than over the springs",
                         f"efficiency range over feasible gear ratios {rg:.3f}, over feasible springs {rs:.3g}",
                         "yes" if rg > rs else "no", "S1 3.2.4"))
    return pd.DataFrame(rows, columns=["claim", "paper", "ours", "agrees", "source"])


def _span(values) -> str:
    return f"{min(values):g}-{max(values):g}" if values else "none"
