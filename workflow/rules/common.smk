# Parse-time discovery of the logs, groups and targets. Logic lives in fwav_ident.pipeline;
# this file only connects it to Snakemake (input functions, wildcard constraints).
from pathlib import Path

from fwav_ident.nomenclature import KINDS, MODELS
from fwav_ident.pipeline import discover as _discover
from fwav_ident.pipeline.config import validate_config
from fwav_ident.pipeline.ingest import rejection_summary

validate_config(config)

RAW = config.get("raw_data", "raw_data")
ENTRIES = _discover.discover(RAW, root=".")
LOGS = {e.kind + "/" + e.run_id: e for e in ENTRIES if e.is_log}
GROUPS = _discover.groups(ENTRIES, ".", config.get("defaults"))


wildcard_constraints:
    kind="|".join(KINDS),
    model="|".join(MODELS),
    run_id=r"[A-Za-z0-9._-]+",
    group=r"[A-Za-z0-9_-]+",


def runs_of(kind):
    """Run ids of the discovered logs of one kind."""
    return sorted(e.run_id for e in ENTRIES if e.is_log and e.kind == kind)


def qc_of(kind, run_ids):
    return [f"results/qc/{kind}/{r}.json" for r in run_ids]


def tables_of(kind, run_ids):
    return [f"results/ingest/{kind}/{r}.parquet" for r in run_ids]


def all_qc():
    return [f"results/qc/{e.kind}/{e.run_id}.json" for e in ENTRIES if e.is_log]


def ingest_inputs(wildcards):
    """The raw log and, when present, its sidecar (so editing a sidecar reruns the job)."""
    entry = LOGS[f"{wildcards.kind}/{wildcards.run_id}"]
    files = {"log": entry.path}
    if entry.sidecar:
        files["sidecar"] = entry.sidecar
    return files


def ingest_defaults(wildcards):
    return config.get("defaults", {}).get(wildcards.kind, {})


def kind_of(model):
    return MODELS[model][0]


def group_members(wildcards):
    """QC records and tables of every log whose sidecar names this group."""
    kind = kind_of(wildcards.model)
    members = GROUPS[wildcards.model].get(wildcards.group, [])
    return {"qc": qc_of(kind, members), "tables": tables_of(kind, members)}


def group_members_of(model):
    """Input function of one model's group-fit rule (the rule has no {model} wildcard)."""

    def members(wildcards):
        kind = kind_of(model)
        runs = GROUPS[model].get(wildcards.group, [])
        return {"qc": qc_of(kind, runs), "tables": tables_of(kind, runs)}

    members.__name__ = f"group_members_{model}"
    return members


def fit_options(wildcards):
    return (config.get("fit") or {}).get(wildcards.model, {})


def run_inputs(wildcards):
    kind = kind_of(wildcards.model)
    return {"qc": f"results/qc/{kind}/{wildcards.run_id}.json",
            "table": f"results/ingest/{kind}/{wildcards.run_id}.parquet"}


def alternative_forms(model):
    return list((config.get("alternative_forms") or {}).get(model, []))


def group_outputs(model, group):
    files = [f"results/params/{model}/{group}.json"]
    files += [f"results/params/{model}/{group}.{form}.json" for form in alternative_forms(model)]
    return files


def battery_group_files(wildcards):
    return group_outputs("battery", wildcards.group)


def battery_validation_files():
    return [f"results/validation/battery/{g}.csv" for g in GROUPS["battery"]]


def fit_targets():
    """Every per-run fit, every group fit (all forms), its figures, and the selected groups."""
    targets = []
    for model in MODELS:
        kind = kind_of(model)
        targets += [f"results/params/{model}/runs/{r}.json" for r in runs_of(kind)]
        for group in GROUPS[model]:
            targets += group_outputs(model, group)
            targets.append(f"results/figures/{model}/{group}")
    for model, group in (config.get("models") or {}).items():
        targets.append(f"results/params/{model}.json")
    return targets + battery_validation_files()


def selected_group_file(wildcards):
    group = config["models"][wildcards.model]
    if group not in GROUPS[wildcards.model]:
        raise ValueError(
            f"config models.{wildcards.model} names group {group!r}, but no log in "
            f"{RAW}/{kind_of(wildcards.model)}/ belongs to it; groups found: "
            f"{', '.join(GROUPS[wildcards.model]) or 'none'}"
        )
    return f"results/params/{wildcards.model}/{group}.json"


def summary_line():
    inv = Path("results/qc/inventory.tsv")
    if not inv.exists():
        return "fwav-ident: no inventory written yet"
    n_rej, n_logs, ids = rejection_summary(inv)
    if not n_rej:
        return f"fwav-ident: all {n_logs} logs accepted or excluded (results/qc/inventory.tsv)"
    return (f"fwav-ident: {n_rej} of {n_logs} logs rejected (see results/qc/inventory.tsv): "
            + ", ".join(ids))
