"""The conclusions table of the drive-line analyses: [ISMA2018]'s claims beside our numbers.

One row per claim with columns ``claim, paper, ours, agrees`` (``yes``, ``no``, ``partly`` or
``n/a``), ``source`` (where the claim is in [ISMA2018]), ``basis`` (the weakest basis of the
loss terms the row rests on: ``identified``, ``datasheet`` or ``assumed``) and ``basis_terms``
(each term with its basis). Built from the tables the analysis stages wrote; it computes nothing
physical itself.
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


COLUMNS = ["claim", "paper", "ours", "agrees", "source", "basis", "basis_terms"]
#: Terms of the default form the frequency-response, power and torque rows rest on.
DEFAULT_BASIS = ("identified", "J_s, B_l, C_D identified (quadratic-damping)")
_RANK = {"assumed": 0, "datasheet": 1, "identified": 2}


def _row(claim, paper, ours, agrees, source, basis=DEFAULT_BASIS):
    return {"claim": claim, "paper": paper, "ours": ours, "agrees": agrees, "source": source,
            "basis": basis[0], "basis_terms": basis[1]}


def motor_basis(basis: dict[str, str], terms=("J_load", "J_m", "B_load", "B_m", "T_c", "C_D")):
    """(weakest basis, "term basis, ...") of the motor-form terms a row rests on."""
    used = {t: basis.get(t, "assumed") for t in terms}
    weakest = min(used.values(), key=lambda b: _RANK.get(b, 0))
    return weakest, ", ".join(f"{t} {b}" for t, b in used.items()) + " (quadratic-damping-motor)"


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
                         "yes" if dev <= tol else "no", "[ISMA2018, sec. 3.2.1] (item 33)"))
        dev_e = ext["max_efficiency_rel_dev"].abs().max()
        rows.append(_row("efficiency best at the natural frequency (same curves)",
                         "same conclusion as for the input power",
                         f"largest |f_max_efficiency/f0 - 1|: {_pct(dev_e)}",
                         "yes" if dev_e <= tol else "no", "[ISMA2018, sec. 3.2.2]"))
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
                         "[ISMA2018, secs. 3.1.2, 3.1.3, 3.2.1] (docs/equations.md section 4.5 flags)"))
    cases = {c["case"]: c for c in torque.get("cases", [])}
    if "at f0" in cases:
        at = cases["at f0"]
        off = [c for k, c in cases.items() if k != "at f0"]
        rows.append(_row("at f0 the spring cancels the inertial torque; the advantage fades off resonance",
                         "cancellation at f0 (Fig. 12)",
                         f"first-harmonic |spring + inertial| / inertial: {at['spring_inertia_residual']:.2e} "
                         f"at f0; " + ", ".join(f"{c['spring_inertia_residual']:.3f} at {c['case']}" for c in off),
                         "yes" if at["spring_inertia_residual"] < 0.01 else "no", "[ISMA2018, sec. 3.2.3]"))
        rows.append(_row("inertial torque substantially higher than damping torque",
                         "inertial >> damping (wing 4 at f0)",
                         f"inertial / (friction + aero) first-harmonic amplitude at f0: "
                         f"{at['inertial_over_damping']:.2f}",
                         "yes" if at["inertial_over_damping"] > 2 else "no", "[ISMA2018, sec. 3.2.3]"))
    if sens.get("form") == "quadratic-damping-motor":
        rows += motor_rows(sens)
        return pd.DataFrame(rows, columns=COLUMNS)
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
                     "yes" if near else "no", "[ISMA2018, sec. 3.2.4] (item 32)"))
    e10, e15 = r["efficiency_at"].get("10"), r["efficiency_at"].get("15")
    rows.append(_row("gear ratio 10-15 acceptable without detrimental effect on efficiency",
                     "efficiency at 10 and 15 close to that at 13",
                     f"efficiency at N = 10 / 13 / 15: {e10:.3f} / {e13:.3f} / {e15:.3f} "
                     f"({_pct(e10 / e13 - 1)} / {_pct(e15 / e13 - 1)} vs 13)",
                     "yes" if max(abs(e10 / e13 - 1), abs(e15 / e13 - 1)) < 0.05 else "no",
                     "[ISMA2018, sec. 3.2.4]"))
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
                         "[ISMA2018, sec. 2.2.1] vs docs/equations.md section 4.5"))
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
                         "yes" if rg > rs else "no", "[ISMA2018, sec. 3.2.4]"))
    return pd.DataFrame(rows, columns=COLUMNS)


def _span(values) -> str:
    return f"{min(values):g}-{max(values):g}" if values else "none"


def _limits_text(binding: dict[str, str], feasible: list) -> str:
    """Infeasible gear ratios grouped by their binding limit ("N 1: current; N 30-40: band")."""
    ok = {f"{n:g}" for n in feasible}
    runs: list[list[str]] = []
    prev = None
    for n, lim in binding.items():
        key = None if n in ok else lim
        if key is not None and key == prev:
            runs[-1][1] = n
        elif key is not None:
            runs.append([n, n, lim])
        prev = key
    return "; ".join(f"N {a}{'' if a == b else '-' + b}: {lim}" for a, b, lim in runs) or "none"


def motor_rows(sens: dict) -> list[dict]:
    """Rows of the gear-ratio and spring claims from the motor-form sensitivity summary."""
    rows = []
    basis = motor_basis(sens.get("basis") or {})
    fixed, adapted = sens["cases"]["fixed"], sens["cases"]["adapted"]
    n_best, e_best = fixed["best_gear_ratio"], fixed["best_gear_efficiency"]
    n_opt = sens["unconstrained_optimum"]["gear_ratio"]
    eff = fixed["efficiency_at"]
    e13 = eff.get("13")
    near = _ok(n_best) and 12 <= n_best <= 14
    lim = sens["limits"]
    rows.append(_row(
        "gear ratio close to 13 gives the best efficiency",
        "N about 13 (the motor can supply the torque)",
        f"identified motor-side losses, {sens['velocity_amplitude_m_s']:g} m/s: best feasible N = "
        f"{_g(n_best)} (efficiency {_g(e_best, '.3f')}) with the rig spring, {_g(adapted['best_gear_ratio'])} "
        f"with the spring adapted to hold f0; optimum without limits N = {_g(n_opt, '.1f')}; efficiency at "
        f"N = 13: {_g(e13, '.3f')}; feasible N: {_span(fixed['feasible_gear_ratios'])}",
        "yes" if near else "no", "[ISMA2018, section 3.2.4]", basis))
    e10, e15 = eff.get("10"), eff.get("15")
    if _ok(e10) and _ok(e15) and _ok(e13):
        rows.append(_row(
            "gear ratio 10-15 acceptable without detrimental effect on efficiency",
            "efficiency at 10 and 15 close to that at 13",
            f"efficiency at N = 10 / 13 / 15: {e10:.3f} / {e13:.3f} / {e15:.3f} "
            f"({_pct(e10 / e13 - 1)} / {_pct(e15 / e13 - 1)} vs 13)",
            "yes" if max(abs(e10 / e13 - 1), abs(e15 / e13 - 1)) < 0.05 else "no",
            "[ISMA2018, section 3.2.4]", basis))
    rows.append(_row(
        "the motor can supply the torque at the chosen gear ratio",
        "verified for N about 13",
        f"limits: current {lim['current_limit_A']:g} A, stroke {math.degrees(lim['stroke_limit_rad']):.0f} deg, "
        f"supply {lim['supply_voltage_V']:g} V ({lim['supply_voltage_source']}), band "
        f"{lim['f_band_Hz'][0]:g}-{lim['f_band_Hz'][1]:g} Hz; infeasible gear ratios by binding limit (rig spring): "
        + _limits_text(fixed["binding_limit"], fixed["feasible_gear_ratios"])
        + f"; N = 13 {'feasible' if fixed['feasible_at'].get('13') else 'infeasible'} (closest limit "
        + f"{fixed['binding_limit'].get('13', 'n/a')})",
        "yes" if fixed["feasible_at"].get("13") else "no", "[ISMA2018, section 3.2.4]", basis))
    rs, rs_fix = sens.get("spring_efficiency_range"), sens.get("spring_efficiency_range_fixed_frequency")
    rg = fixed.get("gear_efficiency_range")
    rows.append(_row(
        "the spring stiffness changes the efficiency (Fig. 14)",
        "a smaller but non-zero effect",
        f"at N = {sens['spring_gear_ratio']:g} and each spring's adapted resonance the efficiency range over "
        f"feasible springs is {_g(rs, '.2g')}: at resonance the motor supplies only the damping torque, which "
        f"depends on the stroke-speed amplitude and N, not on the frequency, so at a fixed wing velocity every "
        f"loss is independent of K_s (the spring moves f0, the stroke and the feasibility); flapping at the "
        f"rig's f0 instead, the range is {_g(rs_fix, '.3f')}",
        "no" if rs is not None and rs < 1e-6 else "partly", "[ISMA2018, section 3.2.4]", basis))
    if rg is not None and rs is not None:
        rows.append(_row("gear ratio matters more than spring stiffness",
                         "larger efficiency change over the gear ratios than over the springs",
                         f"efficiency range over feasible gear ratios {rg:.3f}, over feasible springs "
                         f"{rs:.2g}", "yes" if rg > rs else "no", "[ISMA2018, section 3.2.4]", basis))
    gb = sens["grid_best"]
    rows.append(_row("best gear ratio and spring on the 50 x 50 grid", "(not in the paper)",
                     f"N = {gb['gear_ratio']:.2f}, K_s = {gb['spring_Nm_per_rad'] * 1e3:.3f} mN m/rad, "
                     f"efficiency {gb['efficiency']:.3f} ({sens['grid_points']} points)",
                     "n/a", "this work", basis))
    fit = sens.get("fit") or {}
    comp = [c for c in fit.get("comparison", []) if c.get("form") == "quadratic-damping"]
    if comp and _ok(fit.get("aic")) and _ok(comp[0].get("aic")):
        d_aic = fit["aic"] - comp[0]["aic"]
        d_bic = fit["bic"] - comp[0]["bic"]
        rows.append(_row("motor-side losses explain the sweeps better than a load-side B_l",
                         "(one constant B_l)",
                         f"quadratic-damping-motor vs quadratic-damping on the same dwells of "
                         f"{sens['load']} ({fit.get('n_gear_ratios')} gear ratios): dAIC = {d_aic:.1f}, "
                         f"dBIC = {d_bic:.1f}; correlation B_load,B_m {_g(fit.get('correlation_B_load_B_m'), '+.3f')}",
                         "n/a", "this work", basis))
    if not near:
        rows.append(_row(
            "which measurement would settle the optimum",
            "(not discussed)",
            "the optimum is set by the motor terms N^2 B_m and N T_c against the copper loss; a no-load test "
            "of the motor alone (current vs speed at three or more supply voltages) measures T_c (intercept) "
            "and B_m (slope) independently of the gear, and sweeps at gear ratios beyond 16 would show the "
            "efficiency turning over; with the printed no-load current alone the split is not known",
            "n/a", "this work", basis))
    return rows
