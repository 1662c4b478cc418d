# Fit: one sub-model per kind with lmfit -> results/params/<model>/{runs/<run>,<group>}.json.
# One group-fit rule per model (generated below), because the alternative forms a model writes
# are fixed outputs of its rule.


# Per-run fits: one job per group (and one for the logs of a kind in no group) fits each of its
# logs on its own, results/params/<model>/runs/<run_id>.json. Batched so that a log adds no job of
# its own beyond its ingest (docs/resilience.md, "Scale"); adding a log reruns the per-run fits of
# its group, which its group fit reruns too.
for _model in MODELS:
    for _batch, _runs in run_batches(_model).items():

        rule:
            name:
                f"fit_runs_{_model}" + (f"_{_batch}" if _batch else "")
            input:
                qc=qc_of(kind_of(_model), _runs),
                tables=tables_of(kind_of(_model), _runs),
            output:
                [f"results/params/{_model}/runs/{r}.json" for r in _runs],
            params:
                model=_model,
                options=(config.get("fit") or {}).get(_model, {}),
            log:
                # the logs in no group: beside the groups' folder, so no group id takes the name
                f"logs/fit/runs/{_model}/{_batch}.log" if _batch else f"logs/fit/runs/{_model}.log",
            benchmark:
                (f"benchmarks/results/fit/{_model}/runs/{_batch}.tsv" if _batch
                 else f"benchmarks/results/fit/{_model}/runs.tsv")
            script:
                "../scripts/fit_runs.py"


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
