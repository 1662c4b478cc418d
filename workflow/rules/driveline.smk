# Drive-line analyses: fitted loads -> results/sim/driveline/* and figures (the conclusions table
# is validation.smk's validate_driveline). Logic lives in fwav_ident.pipeline.driveline;
# these rules only connect files. Needs from common.smk: GROUPS["driveline"] (group ids =
# load.name), qc_of, tables_of. Config: the `driveline` section of config/driveline.yaml.

rule driveline_all:
    input:
        driveline_targets(),


rule driveline_frequency_response:
    input:
        params=driveline_params(DRIVELINE_LOADS),
        qc=driveline_members(qc_of),
        tables=driveline_members(tables_of),
    output:
        points=f"{DL_SIM}/frequency_response_points.csv",
        summary=f"{DL_SIM}/resonance_summary.csv",
        figure=report(f"{DL_FIG}/frequency_response.png", category="Drive line"),
    log:
        "logs/driveline/frequency_response.log",
    script:
        "../scripts/driveline_frequency_response.py"


rule driveline_power_efficiency:
    input:
        params=driveline_params(DRIVELINE_LOADS),
    output:
        curves=f"{DL_SIM}/power_curves.csv",
        extrema=f"{DL_SIM}/power_extrema.csv",
        power=report(f"{DL_FIG}/power.png", category="Drive line"),
        efficiency=report(f"{DL_FIG}/efficiency.png", category="Drive line"),
    log:
        "logs/driveline/power_efficiency.log",
    benchmark:
        "benchmarks/results/driveline/power_efficiency.tsv"
    script:
        "../scripts/driveline_power_efficiency.py"


rule driveline_torques:
    input:
        params=driveline_params([driveline_reference_load()] if DRIVELINE_LOADS else []),
    output:
        csv=f"{DL_SIM}/torques.csv",
        summary=f"{DL_SIM}/torques.json",
        figure=report(f"{DL_FIG}/torques.png", category="Drive line"),
    log:
        "logs/driveline/torques.log",
    script:
        "../scripts/driveline_torques.py"


rule driveline_sensitivity:
    input:
        params=driveline_params([driveline_sensitivity_load()] if DRIVELINE_LOADS else []),
        motor=driveline_motor_params([driveline_sensitivity_load()] if DRIVELINE_LOADS else []),
    output:
        gear=f"{DL_SIM}/gear_ratio.csv",
        spring=f"{DL_SIM}/spring.csv",
        grid=f"{DL_SIM}/grid.csv",
        summary=f"{DL_SIM}/sensitivity.json",
        fig_gear=report(f"{DL_FIG}/gear_ratio.png", category="Drive line"),
        fig_spring=report(f"{DL_FIG}/spring.png", category="Drive line"),
        fig_grid=report(f"{DL_FIG}/grid.png", category="Drive line"),
        fig_losses=report(f"{DL_FIG}/loss_components.png", category="Drive line"),
    log:
        "logs/driveline/sensitivity.log",
    benchmark:
        "benchmarks/results/driveline/sensitivity.tsv"
    script:
        "../scripts/driveline_sensitivity.py"
