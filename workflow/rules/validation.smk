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


rule validate_published:
    input:
        tradespace="results/sim/tradespace.csv",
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
