# Fit: one sub-model per kind with lmfit -> results/params/<model>/{runs/<run>,<group>}.json.
# One group-fit rule per model (generated below), because the alternative forms a model writes
# are fixed outputs of its rule.


rule fit_run:
    input:
        unpack(run_inputs),
    output:
        "results/params/{model}/runs/{run_id}.json",
    params:
        options=fit_options,
    log:
        "logs/fit/run/{model}/{run_id}.log",
    benchmark:
        "benchmarks/results/fit/{model}/runs/{run_id}.tsv"
    script:
        "../scripts/fit_run.py"


for _model in MODELS:

    rule:
        name:
            f"fit_group_{_model}"
        input:
            unpack(group_members_of(_model)),
        output:
            default=f"results/params/{_model}/{{group}}.json",
            alternatives=[
                f"results/params/{_model}/{{group}}.{form}.json"
                for form in alternative_forms(_model)
            ],
        params:
            model=_model,
            forms=alternative_forms(_model),
            options=(config.get("fit") or {}).get(_model, {}),
        log:
            f"logs/fit/group/{_model}/{{group}}.log",
        benchmark:
            f"benchmarks/results/fit/{_model}/{{group}}.tsv"
        script:
            "../scripts/fit_group.py"


rule fit_figures:
    input:
        unpack(group_members),
        params="results/params/{model}/{group}.json",
    output:
        directory("results/figures/{model}/{group}"),
    log:
        "logs/fit/figures/{model}/{group}.log",
    script:
        "../scripts/fit_figures.py"


rule fit_select:
    input:
        selected_group_file,
    output:
        "results/params/{model}.json",
    log:
        "logs/fit/select/{model}.log",
    script:
        "../scripts/fit_select.py"


rule fit_wing:
    input:
        unpack(wing_members),
        configs=["config/vehicle.yaml"],
    output:
        "results/params/wing/{group}.json",
    params:
        options=(config.get("fit") or {}).get("wing", {}),
    log:
        "logs/fit/wing/{group}.log",
    benchmark:
        "benchmarks/results/fit/wing/{group}.tsv"
    script:
        "../scripts/fit_wing.py"
