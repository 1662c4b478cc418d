"""The invariants' check on case histories (validation/invariants.py): known answers on
constructed histories, one that holds and one that breaks each invariant."""

from __future__ import annotations

import numpy as np
import pytest

from fwav_ident.validation import invariants

ACT = "steady_flight+strouhal_min+servo_bandwidth+amplitude_rad_hi"


def case(lift, weight, *, wing="C", capacity=800, objective="max_lift", active=ACT,
         status=None, verify=None):
    lift = np.asarray(lift, dtype=float)
    n = lift.size
    volt = np.linspace(8.3, 6.1, n)
    flying = lift >= weight
    status = status or ["ok" if f else "below_weight" for f in flying]
    active = active if isinstance(active, list) else [active] * n
    ver = np.zeros(n, bool)
    ver[0] = True
    dl = np.zeros(n)
    dl[0] = 0.001 if verify is None else verify
    return {"wing": wing, "capacity_mAh": capacity, "objective": objective,
            "history": {"t_s": list(2.0 * np.arange(n)), "voltage_V": list(volt),
                        "lift_N": list(lift), "flying": flying.tolist(), "status": status,
                        "active": active, "verified": ver.tolist(), "verify_lift_rel": list(dl),
                        "verify_current_rel": list(dl)}}


def verdicts(records):
    df = invariants.check_cases(records)
    return {(r.invariant, r.objective): r for r in df.itertuples()}


def test_a_smoothly_falling_lift_passes_every_invariant():
    lift = np.linspace(3.6, 3.0, 100)  # 0.2 % per step, below the 1 % jump tolerance
    v = verdicts([case(lift, 3.2), case(lift, 3.9, capacity=1800)])
    assert v[("lift_never_rises", "max_lift")].verdict == "pass"
    assert v[("grounded_at_full_charge_never_flies", "max_lift")].verdict == "pass"
    assert v[("no_lift_jump_without_active_change", "max_lift")].verdict == "pass"
    assert v[("physical_limit_at_full_charge", "max_lift")].verdict == "pass"
    assert v[("verified_against_direct", "max_lift")].verdict == "pass"


def test_a_lift_that_rises_as_the_voltage_falls_fails_invariant_1():
    # +1.15 % over the lowest lift before it, spread over 10 steps
    lift = np.r_[np.linspace(3.5, 3.49, 10), np.linspace(3.49, 3.53, 10)]
    row = verdicts([case(lift, 3.0)])[("lift_never_rises", "max_lift")]
    assert row.verdict == "fail" and row.worst == pytest.approx(3.53 / 3.49 - 1, rel=1e-6)
    ok = verdicts([case(np.r_[3.5, 3.51, np.linspace(3.5, 3.4, 8)], 3.0)])
    assert ok[("lift_never_rises", "max_lift")].verdict == "pass"  # +0.29 %: inside 0.5 %


def test_a_case_grounded_at_full_charge_that_flies_later_fails_invariant_2():
    row = verdicts([case([3.0, 3.05, 3.3, 3.3], 3.2)])[
        ("grounded_at_full_charge_never_flies", "max_lift")]
    assert row.verdict == "fail" and row.n_violations == 1
    vacuous = verdicts([case([3.3, 3.3], 3.2)])[("grounded_at_full_charge_never_flies",
                                                  "max_lift")]
    assert vacuous.verdict == "n/a" and "vacuous" in vacuous.where


def test_a_lift_jump_counts_only_without_a_change_of_the_active_set():
    lift = [3.5, 3.5, 3.3, 3.3]  # -5.7 % from step 1 to 2
    same = verdicts([case(lift, 3.0)])[("no_lift_jump_without_active_change", "max_lift")]
    assert same.verdict == "fail" and same.n_violations == 1
    act = [ACT, ACT, "steady_flight+strouhal_min+actuator_margin", "steady_flight"]
    changed = verdicts([case(lift, 3.0, active=act)])[
        ("no_lift_jump_without_active_change", "max_lift")]
    assert changed.verdict == "pass"


def test_a_config_bound_at_full_charge_is_partly_and_no_limit_fails():
    both = verdicts([case([3.3, 3.2], 3.0, active="steady_flight+strouhal_min+"
                          "flap_frequency_Hz_lo")])
    assert both[("physical_limit_at_full_charge", "max_lift")].verdict == "partly"
    none = verdicts([case([3.3, 3.2], 3.0, active="steady_flight+airspeed_m_s_hi")])
    assert none[("physical_limit_at_full_charge", "max_lift")].verdict == "fail"


def test_a_verified_difference_beyond_the_stated_error_fails():
    row = verdicts([case([3.3, 3.2], 3.0, verify=0.02)])[("verified_against_direct",
                                                          "max_lift")]
    assert row.verdict == "fail" and row.worst == pytest.approx(0.02)


def test_endurance_has_no_best_lift_row_and_empty_input_is_an_error():
    v = verdicts([case([3.0, 3.0], 3.0, objective="endurance",
                       active="steady_flight+lift_equals_weight+strouhal_min")])
    assert v[("lift_never_rises", "endurance")].verdict == "n/a"
    with pytest.raises(ValueError, match="no case records"):
        invariants.check_cases([])
    with pytest.raises(ValueError, match="unknown keys"):
        invariants.check_cases([case([3.3], 3.0)], {"lift_rise": 0.1})


def test_stage_writes_the_table_and_the_report_shows_it_with_summary_checks(tmp_path):
    import json
    import re

    from fwav_ident.pipeline.report import build_report
    from fwav_ident.pipeline.validate import tradespace_invariants
    from test_report import FIXED_INFO, fabricate_results

    paths = []
    for r in (case(np.linspace(3.6, 3.0, 50), 3.2),
              case([3.5, 3.5, 3.3, 3.3], 3.0, capacity=1800)):  # one lift jump
        p = tmp_path / "cases" / f"{r['wing']}_{r['capacity_mAh']}_{r['objective']}.json"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(r, default=float), encoding="utf-8")
        paths.append(str(p))
    inputs = fabricate_results(tmp_path)
    out = tmp_path / "results" / "validation" / "tradespace_invariants.csv"
    df = tradespace_invariants(paths, str(out))
    assert out.is_file() and list(df.columns) == list(invariants.COLUMNS)
    inputs.vehicle_tables.append(str(out))
    html = build_report(inputs, tmp_path / "rep", info=FIXED_INFO).read_text()
    part = html[html.index('id="tradespace-invariants"'):]
    assert "1 / 52" in part  # the jump: 1 violation over 49 + 3 step pairs of the two cases
    summary = re.search(r'<section id="summary">(.*?)</section>', html, re.S).group(1)
    rows = re.findall(r'<tr class="verdict-(\w+)">(.*?)</tr>', summary, re.S)
    jump = [v for v, text in rows if "step-to-step lift change" in text]
    assert jump == ["fail"]
    assert html.count('data-source="' + str(out)) == 0  # not repeated as a plain vehicle table
    bad = tmp_path / "cases" / "broken.json"
    bad.write_text("{}", encoding="utf-8")
    with pytest.raises(ValueError, match="broken.json.*without"):
        tradespace_invariants([str(bad)], str(out))
