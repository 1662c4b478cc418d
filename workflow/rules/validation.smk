# Validation: model against measurement or publication -> results/validation/<topic>...
# One rule per topic, named validate_<topic>, script workflow/scripts/validate_<topic>.py, log
# logs/validation/<topic>[/<wildcard>].log; logic in fwav_ident.pipeline.validate (I/O) and
# fwav_ident.validation.<topic> (the comparison). Needs from common.smk: battery_group_files, DL_SIM; from
# vehicle_common.smk: vehicle_cases, VEHICLE_PARAMS.


rule validate_battery:
    input:
        battery_group_files,
    output:
        "results/validation/battery/{group}.csv",
    log:
        "logs/validation/battery/{group}.log",
    script:
        "../scripts/validate_battery.py"


rule validate_driveline:
    input:
        extrema=f"{DL_SIM}/power_extrema.csv",
        summary=f"{DL_SIM}/resonance_summary.csv",
        torques=f"{DL_SIM}/torques.json",
        sensitivity=f"{DL_SIM}/sensitivity.json",
    output:
        "results/validation/driveline_conclusions.csv",
    log:
        "logs/validation/driveline.log",
    script:
        "../scripts/validate_driveline.py"


# One-at-a-time sweeps of the comparison's quantities on the trade space's tables (fast path,
# mission.sensitivity of config/mission.yaml): the mechanism column of published_comparison.csv.
rule validate_sensitivity:
    input:
        **VEHICLE_PARAMS,
        tables=expand("results/sim/tables/{wing}.npz", wing=_SENS_WINGS),
        tradespace="results/sim/tradespace.csv",
        configs=VEHICLE_CONFIGS,
    output:
        csv="results/validation/published_sensitivity.csv",
        figure=report("results/figures/validation/published_sensitivity.png",
                      caption="../report/sensitivity.rst", category="Validation"),
    log:
        "logs/validation/sensitivity.log",
    benchmark:
        "benchmarks/results/validation/sensitivity.tsv"
    script:
        "../scripts/validate_sensitivity.py"


rule validate_published:
    input:
        tradespace="results/sim/tradespace.csv",
        sensitivity="results/validation/published_sensitivity.csv",
        sweep="results/sim/strouhal_sweep.csv",
        bending="results/sim/bending.json",
        bench="results/sim/bench.json",
        cases=vehicle_cases(),
        wings=VEHICLE_PARAMS["wings"],
    output:
        "results/validation/published_comparison.csv",
    log:
        "logs/validation/published.log",
    script:
        "../scripts/validate_published.py"


# The trade space's invariants on the run's own mission histories (validation/invariants.py,
# docs/mission.md "Invariants on the shipped run"): reads the case files only, about 4 s.
rule validate_invariants:
    input:
        cases=vehicle_cases(),
    output:
        "results/validation/tradespace_invariants.csv",
    log:
        "logs/validation/invariants.log",
    script:
        "../scripts/validate_invariants.py"
