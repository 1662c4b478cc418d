# Report: results files -> reports/validation/index.html (figures beside it in figures/).
# The report renders, it computes nothing (fwav_ident.pipeline.report). Every results file it
# shows is an input here, so changing one rebuilds the report.
from pathlib import Path as _Path

from snakemake.exceptions import WorkflowError

from fwav_ident.pipeline.report import classify_results


def _rule_inputs(name):
    """Inputs of an aggregate rule of another stage (empty when that stage is not included)."""
    try:
        return [str(p) for p in getattr(rules, name).input]
    except (AttributeError, KeyError, WorkflowError):
        return []


def report_inputs(wildcards):
    """Named input lists of build_report (ReportInputs field names)."""
    params, runs, figures = [], [], []
    for model in MODELS:
        for group in GROUPS[model]:
            params += group_outputs(model, group)
            figures.append(f"results/figures/{model}/{group}")
        runs += [f"results/params/{model}/runs/{r}.json" for r in runs_of(kind_of(model))]
    flights = runs_of("flight")
    other = classify_results(_rule_inputs("vehicle_all"), _rule_inputs("driveline_all"))
    return {
        "inventory": "results/qc/inventory.tsv",
        "qc": all_qc(),
        "params": params,
        "selected_params": [f"results/params/{m}.json" for m in (config.get("models") or {})],
        "run_params": runs,
        "fit_figures": figures,
        "battery_validation": other["battery_validation"] + battery_validation_files(),
        "vehicle_tables": other["vehicle_tables"],
        "vehicle_figures": other["vehicle_figures"],
        "driveline_tables": other["driveline_tables"],
        "driveline_figures": other["driveline_figures"],
        "flight": [f"results/flight/{r}.json" for r in flights],
        "flight_validation": [f"results/validation/flight/{r}.json" for r in flights],
        "flight_figures": [f"results/figures/flight/{r}/{n}.png" for r in flights for n in ("plunge_cycle", "lift")],
        "config_files": sorted(str(p) for p in _Path("config").glob("*.yaml")),
    }


rule report:
    input:
        unpack(report_inputs),
    output:
        html="reports/validation/index.html",
        standalone=report("reports/validation/standalone.html", caption="../report/validation_report.rst",
                          category="0 Validation report"),
        manifest="reports/validation/inputs.json",
    params:
        command="snakemake --cores 2 reports/validation/index.html",
    log:
        "logs/report/report.log",
    benchmark:
        "benchmarks/results/report/report.tsv"
    script:
        "../scripts/report_build.py"
