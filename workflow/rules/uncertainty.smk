# Uncertainty: Fisher identifiability and leave-one-log-out checks per fit group, and how each
# selected parameter is drawn (docs/uncertainty.md). One job per fit group for both checks, so
# the groups run in parallel and a job reruns only when its group's logs or fits change. Input
# functions in common.smk.


wildcard_constraints:
    umodel="|".join((*MODELS, "wing")),


rule uncertainty_group:
    input:
        unpack(uncertainty_group_inputs),
        configs=["config/vehicle.yaml"],
    output:
        ident="results/validation/identifiability/{umodel}/{group}.json",
        heldout="results/validation/heldout/{umodel}/{group}.csv",
    log:
        "logs/uncertainty/{umodel}/{group}.log",
    benchmark:
        "benchmarks/results/uncertainty/{umodel}/{group}.tsv"
    script:
        "../scripts/uncertainty_group.py"


rule uncertainty_identifiability:
    input:
        identifiability_files(),
    output:
        "results/validation/identifiability.csv",
    log:
        "logs/uncertainty/identifiability.log",
    script:
        "../scripts/uncertainty_collect.py"


rule uncertainty_heldout:
    input:
        heldout_collect_inputs,
    output:
        "results/validation/heldout_{umodel}.csv",
    log:
        "logs/uncertainty/heldout_{umodel}.log",
    script:
        "../scripts/uncertainty_collect.py"


rule uncertainty_distribution:
    input:
        distribution_inputs,
    output:
        "results/validation/parameter_distribution.csv",
    log:
        "logs/uncertainty/distribution.log",
    script:
        "../scripts/uncertainty_distribution.py"


# The wing's step tables (docs/uncertainty.md, "The wing's table expansion"): one cycle table per
# varied wing parameter, one standard deviation forward of the trade space's table; shared by the
# propagation (a wing draw's table is their first-order expansion) and the attribution (its
# forward differences of the wing parameters).
rule uncertainty_wing_steps:
    input:
        **VEHICLE_PARAMS,
        params=distribution_inputs,
        configs=VEHICLE_CONFIGS,
    output:
        "results/sim/uncertainty/wing_steps/{wing}.npz",
    log:
        "logs/uncertainty/wing_steps/{wing}.log",
    benchmark:
        "benchmarks/results/uncertainty/wing_steps/{wing}.tsv"
    script:
        "../scripts/uncertainty_wing_steps.py"


# Sampled propagation through the vehicle model's fast path (docs/uncertainty.md,
# "Propagation"): one job per wing x wing draw, its cycle table (the trade space's for a wing held
# at its fitted values or drawn with the servo on its expansion) re-derived for every
# servo-and-geartrain draw, their trim curves and the missions of every battery draw; then the
# per-case bands.
rule uncertainty_propagation:
    input:
        unpack(wing_steps_input),
        **VEHICLE_PARAMS,
        table="results/sim/tables/{wing}.npz",
        params=distribution_inputs,
        configs=VEHICLE_CONFIGS,
    output:
        draws="results/sim/uncertainty/draws/{wing}_{m}.csv",
        histories="results/sim/uncertainty/histories/{wing}_{m}.csv",
    wildcard_constraints:
        m=r"\d+",
    log:
        "logs/uncertainty/propagation/{wing}_{m}.log",
    benchmark:
        "benchmarks/results/uncertainty/propagation/{wing}_{m}.tsv"
    script:
        "../scripts/uncertainty_propagation.py"


rule uncertainty_tradespace:
    input:
        draws=propagation_files(),
        histories=propagation_files("histories"),
        tradespace="results/sim/tradespace.csv",
    output:
        csv="results/sim/tradespace_uncertainty.csv",
        optimum="results/sim/tradespace_uncertainty_optimum.csv",
        endurance="results/figures/uncertainty/endurance_bands.png",
        lift="results/figures/uncertainty/net_lift_bands.png",
        history="results/figures/uncertainty/net_lift_discharge_bands.png",
    log:
        "logs/uncertainty/tradespace.log",
    script:
        "../scripts/uncertainty_tradespace.py"


# Variance attribution (docs/uncertainty.md section 5): grouped Sobol' indices of a linearised
# surrogate of each wing's representative case; one job per wing, on the trade space's table and
# the wing's step tables (no cycle table built: the servo and geartrain steps re-derive the
# table, the wing steps are the step tables).
rule uncertainty_attribution_wing:
    input:
        **VEHICLE_PARAMS,
        table="results/sim/tables/{wing}.npz",
        steps="results/sim/uncertainty/wing_steps/{wing}.npz",
        params=distribution_inputs,
        configs=VEHICLE_CONFIGS,
    output:
        "results/validation/variance_attribution/{wing}.csv",
    log:
        "logs/uncertainty/attribution/{wing}.log",
    benchmark:
        "benchmarks/results/uncertainty/attribution/{wing}.tsv"
    script:
        "../scripts/uncertainty_attribution.py"


rule uncertainty_attribution:
    input:
        attribution_files(),
    output:
        csv="results/validation/variance_attribution.csv",
        figure="results/figures/uncertainty/variance_attribution.png",
    log:
        "logs/uncertainty/attribution.log",
    script:
        "../scripts/uncertainty_attribution_collect.py"
