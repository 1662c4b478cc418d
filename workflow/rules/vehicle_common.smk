# Vehicle stage: constants and input functions (rules in vehicle.smk). Self-contained (it needs
# only the mission config), so benchmarks/bench_vehicle.py can run the trade space on its own.
VEHICLE_PARAMS = {
    "servo": "results/params/servo.json",
    "geartrain": "results/params/geartrain.json",
    "battery": "results/params/battery.json",
}
# Identified wings (docs/model-forms.md section 6): config `models: wing:` lists the vehicle wings
# whose file results/params/wing/<wing>.json the vehicle model reads: the bench fit of a wing with
# wing-bench logs (identified), else the flight calibration of a wing with flight logs
# (flight_calibrated); a listed wing with neither keeps its config values (flagged
# wing_not_identified). WING_GROUPS and FLIGHT_CALIBRATED_WINGS come from common.smk; a
# stand-alone vehicle workflow (benchmarks/bench_vehicle.py) has neither.
VEHICLE_PARAMS["wings"] = [
    f"results/params/wing/{w}.json" for w in ((config.get("models") or {}).get("wing") or [])
    if w in {*globals().get("WING_GROUPS", ()), *globals().get("FLIGHT_CALIBRATED_WINGS", ())}
]
VEHICLE_CONFIGS = ["config/mission.yaml", "config/vehicle.yaml"]
_TS = config["mission"]["tradespace"]
_SWEEP_WING = config["mission"].get("strouhal_sweep", {}).get("wing", "C")
_BEND_WING = config["mission"].get("bending", {}).get("wing", "C")
_SENS = config["mission"].get("sensitivity", {})
_SENS_WINGS = sorted({*_SENS.get("lift_wings", ["B", "C"]), *_SENS.get("endurance_wings", ["C"]),
                      _SWEEP_WING} & set(_TS["wings"]))
_FIG_NO = {"A": 9, "B": 10, "C": 11, "D": 12}


wildcard_constraints:
    wing=r"[A-Za-z0-9]+",
    capacity=r"\d+",
    objective="max_lift|endurance",


def vehicle_cases():
    return expand("results/sim/cases/{wing}_{capacity}_{objective}.json",
                  wing=_TS["wings"], capacity=_TS["capacities_mAh"], objective=_TS["objectives"])


def vehicle_wing_case_files(wing):
    return expand("results/sim/cases/{wing}_{capacity}_{objective}.json", wing=wing,
                  capacity=_TS["capacities_mAh"], objective=_TS["objectives"])


def vehicle_figures():
    figs = [f"results/figures/vehicle/fig{_FIG_NO.get(w, 0):02d}_net_lift_wing{w}.png"
            for w in _TS["wings"] if "max_lift" in _TS["objectives"]]
    return figs + [f"results/figures/vehicle/{n}.png" for n in
                   ("fig13_lift_vs_strouhal_wingC", "fig14_bending_wingC",
                    "fig15_discharge_time", "fig16_endurance")]
