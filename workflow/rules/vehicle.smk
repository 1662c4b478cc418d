# Vehicle stage: per-wing cycle tables, one job per wing for its trade-space cases, collection,
# bench / Fig. 13 / Fig. 14 runs, published-vs-ours table and figures. Logic: fwav_ident.pipeline.vehicle.
# Config: config/mission.yaml (mission:) and config/vehicle.yaml (vehicle:), loaded by the Snakefile.

rule vehicle_cycle_table:
    input:
        **VEHICLE_PARAMS,
        configs=VEHICLE_CONFIGS,
    output:
        "results/sim/tables/{wing}.npz",
    log:
        "logs/vehicle/cycle_table/{wing}.log",
    benchmark:
        "benchmarks/results/vehicle/table_{wing}.tsv"
    script:
        "../scripts/vehicle_cycle_table.py"


# All cases of one wing in one job: the trim curves over the voltage are shared by its missions
# (one max_lift curve per wing, one endurance curve per capacity; simulation/trimtable.py), and
# one Python start-up per wing instead of one per case. File names per case are unchanged.
rule vehicle_wing_cases:
    input:
        **VEHICLE_PARAMS,
        table="results/sim/tables/{wing}.npz",
        configs=VEHICLE_CONFIGS,
    output:
        vehicle_wing_case_files("{wing}"),
    log:
        "logs/vehicle/wing_cases/{wing}.log",
    benchmark:
        "benchmarks/results/vehicle/cases_{wing}.tsv"
    script:
        "../scripts/vehicle_wing_cases.py"


rule vehicle_tradespace:
    input:
        cases=vehicle_cases(),
    output:
        tradespace="results/sim/tradespace.csv",
        table2="results/sim/table2_initial_conditions.csv",
    log:
        "logs/vehicle/tradespace.log",
    script:
        "../scripts/vehicle_tradespace.py"


rule vehicle_bench:
    input:
        **VEHICLE_PARAMS,
        configs=VEHICLE_CONFIGS,
    output:
        "results/sim/bench.json",
    log:
        "logs/vehicle/bench.log",
    benchmark:
        "benchmarks/results/vehicle/bench.tsv"
    script:
        "../scripts/vehicle_bench.py"


rule vehicle_strouhal_sweep:
    input:
        **VEHICLE_PARAMS,
        table=f"results/sim/tables/{_SWEEP_WING}.npz",
        configs=VEHICLE_CONFIGS,
    output:
        "results/sim/strouhal_sweep.csv",
    log:
        "logs/vehicle/strouhal_sweep.log",
    script:
        "../scripts/vehicle_strouhal_sweep.py"


rule vehicle_bending:
    input:
        **VEHICLE_PARAMS,
        table=f"results/sim/tables/{_BEND_WING}.npz",
        configs=VEHICLE_CONFIGS,
    output:
        "results/sim/bending.json",
    log:
        "logs/vehicle/bending.log",
    benchmark:
        "benchmarks/results/vehicle/bending.tsv"
    script:
        "../scripts/vehicle_bending.py"


rule vehicle_figures:
    input:
        cases=vehicle_cases(),
        tradespace="results/sim/tradespace.csv",
        sweep="results/sim/strouhal_sweep.csv",
        bending="results/sim/bending.json",
    output:
        report(vehicle_figures(), caption="../report/vehicle.rst", category="Vehicle"),
    log:
        "logs/vehicle/figures.log",
    script:
        "../scripts/vehicle_figures.py"


rule vehicle_all:
    input:
        "results/sim/tradespace.csv",
        "results/sim/table2_initial_conditions.csv",
        "results/validation/published_comparison.csv",
        "results/validation/published_sensitivity.csv",
        "results/figures/validation/published_sensitivity.png",
        "results/validation/tradespace_invariants.csv",
        "results/sim/bench.json",
        vehicle_figures(),
