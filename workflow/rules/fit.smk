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


# The wing (docs/model-forms.md section 6): one rule per wing.name group, because its per-run fits
# (results/params/wing/runs/<run_id>.json, one per log of the group) are written by the same job:
# they start from the joint optimum and reuse its converged cycles, which a job of their own could
# not (docs/wing-identification.md, "Per-run fits").
for _wing_group in WING_GROUPS:

    rule:
        name:
            f"fit_wing_{_wing_group}"
        input:
            qc=qc_of("wing_bench", GROUPS["wing"][_wing_group]),
            tables=tables_of("wing_bench", GROUPS["wing"][_wing_group]),
            configs=["config/vehicle.yaml"],
        output:
            joint=f"results/params/wing/{_wing_group}.json",
            runs=wing_run_targets(_wing_group),
        params:
            options=(config.get("fit") or {}).get("wing", {}),
        log:
            f"logs/fit/wing/{_wing_group}.log",
        benchmark:
            f"benchmarks/results/fit/wing/{_wing_group}.tsv"
        script:
            "../scripts/fit_wing.py"
