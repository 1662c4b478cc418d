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
