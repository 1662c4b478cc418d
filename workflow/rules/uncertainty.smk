# Uncertainty: Fisher identifiability and leave-one-log-out checks per fit group, and how each
# selected parameter is drawn (docs/uncertainty.md). One job per group and check, so the groups
# run in parallel and a job reruns only when its group's logs or fits change.


def uncertainty_group_inputs(wildcards):
    """QC records, tables and parameter files (all forms) of one group of one model."""
    model, group = wildcards.umodel, wildcards.group
    kind = kind_of(model)
    runs = GROUPS[model].get(group, [])
    params = ([f"results/params/wing/{group}.json"] if model == "wing"
              else group_outputs(model, group))
    return {"qc": qc_of(kind, runs), "tables": tables_of(kind, runs), "params": params}


def uncertainty_groups(model):
    return sorted(GROUPS.get(model, {}))


def identifiability_files():
    return [f"results/validation/identifiability/{m}/{g}.json"
            for m in (*MODELS, "wing") for g in uncertainty_groups(m)]


def heldout_files(model):
    """Per-group held-out tables of groups with two or more logs."""
    return [f"results/validation/heldout/{model}/{g}.csv" for g in uncertainty_groups(model)
            if len(GROUPS[model][g]) >= 2]


def heldout_collect_inputs(wildcards):
    return heldout_files(wildcards.umodel)


def uncertainty_models():
    return [m for m in (*MODELS, "wing") if heldout_files(m)]


def distribution_inputs(wildcards):
    models = config.get("models") or {}
    files = [f"results/params/{m}.json" for m in MODELS if m in models]
    return files + [f"results/params/wing/{w}.json" for w in (models.get("wing") or [])
                    if w in WING_GROUPS]


def uncertainty_targets():
    return (["results/validation/identifiability.csv",
             "results/validation/parameter_distribution.csv"]
            + [f"results/validation/heldout_{m}.csv" for m in uncertainty_models()])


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


rule identifiability:
    input:
        identifiability_files(),
    output:
        "results/validation/identifiability.csv",
    log:
        "logs/uncertainty/identifiability.log",
    script:
        "../scripts/uncertainty_collect.py"


rule heldout:
    input:
        heldout_collect_inputs,
    output:
        "results/validation/heldout_{umodel}.csv",
    log:
        "logs/uncertainty/heldout_{umodel}.log",
    script:
        "../scripts/uncertainty_collect.py"


rule parameter_distribution:
    input:
        distribution_inputs,
    output:
        "results/validation/parameter_distribution.csv",
    log:
        "logs/uncertainty/parameter_distribution.log",
    script:
        "../scripts/uncertainty_distribution.py"
