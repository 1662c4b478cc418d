# Parse-time discovery of the logs, groups and targets. Logic lives in fwav_ident.pipeline;
# this file only connects it to Snakemake (input functions, wildcard constraints).
from pathlib import Path

from fwav_ident.nomenclature import KINDS, MODELS, group_key_of
from fwav_ident.pipeline import discover as _discover
from fwav_ident.pipeline.config import coerce_flags, validate_config_cached

coerce_flags(config)
# validated once per distinct configuration (schemas and validator included in the key)
validate_config_cached(config, ".snakemake/fwav-ident/config-valid.txt")

RAW = config.get("raw_data", "raw_data")
ENTRIES = _discover.discover(RAW, root=".")
LOGS = {f"{e.kind}/{e.run_id}": e for e in ENTRIES if e.is_log}
# The grouping keys of each sidecar are kept in .snakemake/ between runs (keyed by the sidecar's
# size, times and inode), so an unchanged sidecar is parsed once, not at every start.
GROUPS = _discover.groups(ENTRIES, ".", config.get("defaults"),
                          cache=".snakemake/fwav-ident/grouping.json")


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
    """The raw log and, when present, its sidecar (so editing one reruns the job).

    Snakemake fills ``{name}`` in every path an input function returns with the job's wildcards
    and has no escape for a literal brace, so a file whose name holds braces is left out of the
    inputs (the job still runs; it reads the path from ``params.log_path``, but editing that file
    does not rerun it).
    """
    entry = LOGS[f"{wildcards.kind}/{wildcards.run_id}"]
    files = {}
    for key, path in (("log", entry.path), ("sidecar", entry.sidecar)):
        if path and "{" not in path and "}" not in path:
            files[key] = path
    return files


def ingest_log_path(wildcards):
    """The raw log's path, verbatim (params of a function are not filled with wildcards)."""
    return LOGS[f"{wildcards.kind}/{wildcards.run_id}"].path


def ingest_defaults(wildcards):
    return config.get("defaults", {}).get(wildcards.kind, {})


def kind_of(model):
    return group_key_of(model)[0]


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


def run_batches(model):
    """``{group: [run_id, ...]}`` of one model's per-run fit jobs, and ``{"": [...]}`` for the logs
    of its kind in no group (rules ``fit_runs_<model>_<group>`` and ``fit_runs_<model>``)."""
    batches = {g: list(runs) for g, runs in GROUPS[model].items()}
    grouped = {r for runs in batches.values() for r in runs}
    ungrouped = [r for r in runs_of(kind_of(model)) if r not in grouped]
    if ungrouped:
        batches[""] = ungrouped
    return batches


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
        if model in MODELS:
            targets.append(f"results/params/{model}.json")
    return targets + wing_targets() + wing_all_run_targets() + battery_validation_files()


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
    from fwav_ident.pipeline.ingest import rejection_summary

    inv = Path("results/qc/inventory.tsv")
    if not inv.exists():
        return "fwav-ident: no inventory written yet"
    n_rej, n_logs, ids = rejection_summary(inv)
    if not n_rej:
        return f"fwav-ident: all {n_logs} logs accepted or excluded (results/qc/inventory.tsv)"
    return (f"fwav-ident: {n_rej} of {n_logs} logs rejected (see results/qc/inventory.tsv): "
            + ", ".join(ids))


# ---- wing identification: groups of wing_bench logs by wing.name (the fit rule is its own) ----
WING_GROUPS = sorted(GROUPS.get("wing", {}))


def wing_run_targets(group):
    """Per-run wing fits of one group, ``results/params/wing/runs/<run_id>.json``."""
    return [f"results/params/wing/runs/{r}.json" for r in GROUPS.get("wing", {}).get(group, [])]


def wing_targets():
    """The joint wing fit of every wing with bench logs, ``results/params/wing/<wing>.json``."""
    return [f"results/params/wing/{g}.json" for g in WING_GROUPS]


def wing_all_run_targets():
    return [f for g in WING_GROUPS for f in wing_run_targets(g)]


# ---- flight-calibrated wings: a flown wing without bench logs (rules in flight.smk) ----
# The flight logs by the wing they flew (sidecar vehicle.wing). A wing among them without a
# wing-bench group gets results/params/wing/<wing>.json from its flight logs' cruise segments
# (basis flight_calibrated, fwav_ident.pipeline.flight_wing), when flight.validation.calibration
# is enabled; the vehicle stage and the flight validation read it like a bench fit.
FLIGHT_WING_RUNS = GROUPS.get("flight_wing", {})
_FLIGHT_CAL = ((config.get("flight") or {}).get("validation") or {}).get("calibration") or {}
FLIGHT_CALIBRATED_WINGS = sorted(
    w for w in FLIGHT_WING_RUNS if w not in WING_GROUPS and _FLIGHT_CAL.get("enabled", True)
)
FLIGHT_WING_OF = {r: w for w, runs in FLIGHT_WING_RUNS.items() for r in runs}


def wing_param_files(wings):
    """``results/params/wing/<wing>.json`` of the given wings that have one: a bench fit
    (WING_GROUPS) or a flight calibration (FLIGHT_CALIBRATED_WINGS)."""
    have = set(WING_GROUPS) | set(FLIGHT_CALIBRATED_WINGS)
    return [f"results/params/wing/{w}.json" for w in (wings or []) if w in have]


def flight_calibration_targets():
    return [f"results/params/wing/{w}.json" for w in FLIGHT_CALIBRATED_WINGS]


# ---- driveline stage: constants and input functions (rules in driveline.smk) ----
DRIVELINE_LOADS = sorted(GROUPS.get("driveline", {}))
DL_SIM = "results/sim/driveline"
DL_FIG = "results/figures/driveline"


def driveline_params(loads):
    """Group parameter files of the given loads."""
    return [f"results/params/driveline/{g}.json" for g in loads]


def driveline_reference_load():
    """The configured reference load, else the first group named like a wing, else the first."""
    ref = config["driveline"]["reference_load"]
    if ref in DRIVELINE_LOADS:
        return ref
    wings = [g for g in DRIVELINE_LOADS if "wing" in g.lower()]
    return (wings or DRIVELINE_LOADS)[0]


def driveline_sensitivity_load():
    """The configured sensitivity load (the one fitted over several gear ratios), else the
    reference load."""
    load = config["driveline"].get("sensitivity_load")
    return load if load in DRIVELINE_LOADS else driveline_reference_load()


def driveline_motor_params(loads):
    """The quadratic-damping-motor files of the given loads, when config fits that form."""
    if "quadratic-damping-motor" not in alternative_forms("driveline"):
        return []
    return [f"results/params/driveline/{g}.quadratic-damping-motor.json" for g in loads]


def driveline_members(kind_files):
    """QC records or tables of every run of every drive-line group."""
    runs = sorted({r for g in DRIVELINE_LOADS for r in GROUPS["driveline"][g]})
    return kind_files("driveline_sweep", runs)


def driveline_targets(loads=DRIVELINE_LOADS):
    """Every output of the drive-line analyses (empty when no drive-line log exists)."""
    if not loads:
        return []
    return [
        f"{DL_SIM}/frequency_response_points.csv",
        f"{DL_SIM}/resonance_summary.csv",
        f"{DL_SIM}/power_curves.csv",
        f"{DL_SIM}/power_extrema.csv",
        f"{DL_SIM}/torques.csv",
        f"{DL_SIM}/sensitivity.json",
        "results/validation/driveline_conclusions.csv",
        f"{DL_FIG}/frequency_response.png",
        f"{DL_FIG}/power.png",
        f"{DL_FIG}/efficiency.png",
        f"{DL_FIG}/torques.png",
        f"{DL_FIG}/gear_ratio.png",
        f"{DL_FIG}/spring.png",
        f"{DL_FIG}/grid.png",
        f"{DL_FIG}/loss_components.png",
    ]


# ---- flight stage: constants and input functions (rules in flight.smk) ----
def flight_params(wildcards):
    """The fitted servo and geartrain files the coupled model needs (when config selects them),
    and the wings' files: the bench fits of the wings config `models: wing:` lists, and the
    flight calibration of the log's wing when it has no bench logs. The flown wing's file sets its
    parameters (a flight calibration also names the log's calibration segments), else it is
    calibrated on the log's cruise segments. The calibration reads the segments files, not the
    validations, so the graph stays acyclic: flight_analyse -> flight_calibrate_wing_<wing> ->
    flight_validate (and -> vehicle tables)."""
    models = config.get("models") or {}
    files = {m: f"results/params/{m}.json" for m in ("servo", "geartrain") if m in models}
    flown = FLIGHT_WING_OF.get(wildcards.run_id)
    files["wings"] = (wing_param_files([w for w in (models.get("wing") or [])
                                        if w in WING_GROUPS])
                      + [f"results/params/wing/{w}.json" for w in FLIGHT_CALIBRATED_WINGS
                         if w == flown])
    return files


def flight_calibration_inputs(wing):
    """Input function of one wing's flight calibration: its logs' segments files and QC records,
    and the servo and geartrain files."""

    def inputs(wildcards):
        runs = FLIGHT_WING_RUNS.get(wing, [])
        models = config.get("models") or {}
        files = {m: f"results/params/{m}.json" for m in ("servo", "geartrain") if m in models}
        files["flight"] = [f"results/flight/{r}.json" for r in runs]
        files["qc"] = qc_of("flight", runs)
        return files

    inputs.__name__ = f"flight_calibration_inputs_{wing}"
    return inputs


def flight_targets():
    """Every flight log's segments file, validation file and figures."""
    targets = flight_calibration_targets()
    for r in runs_of("flight"):
        targets += [f"results/flight/{r}.json", f"results/validation/flight/{r}.json",
                    f"results/validation/flight_bands/{r}.csv",
                    f"results/figures/flight/{r}/plunge_cycle.png",
                    f"results/figures/flight/{r}/lift.png"]
    return targets


# ---- uncertainty stage: input functions (rules in uncertainty.smk) ----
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
    return files + wing_param_files(models.get("wing"))


def propagation_files(kind="draws"):
    """Draw tables (``kind="draws"``) or step histories (``"histories"``) of the sampled
    propagation: one per wing x wing draw (one for a held wing, draws_wing: 0)."""
    p = (config.get("uncertainty") or {}).get("propagation") or {}
    wings = p.get("wings", config["mission"]["tradespace"]["wings"])
    w_ = int(p.get("draws_wing", 0 if p.get("wing_with_servo", False) else 4))
    return [f"results/sim/uncertainty/{kind}/{w}_{m}.csv" for w in wings
            for m in range(max(w_, 1))]


def wing_steps_input(wildcards):
    """The wing's step tables when the propagation draws the wing with the servo."""
    p = (config.get("uncertainty") or {}).get("propagation") or {}
    if p.get("wing_with_servo", False):
        return {"steps": f"results/sim/uncertainty/wing_steps/{wildcards.wing}.npz"}
    return {}


def propagation_enabled():
    p = (config.get("uncertainty") or {}).get("propagation") or {}
    return bool(p.get("enabled", True)) and bool(propagation_files())


def attribution_files():
    """Per-wing attribution tables (config uncertainty.attribution.wings, default the trade
    space's wings)."""
    a = (config.get("uncertainty") or {}).get("attribution") or {}
    wings = a.get("wings", config["mission"]["tradespace"]["wings"])
    return [f"results/validation/variance_attribution/{w}.csv" for w in wings]


def uncertainty_targets():
    prop = (["results/sim/tradespace_uncertainty.csv"] if propagation_enabled() else [])
    a = (config.get("uncertainty") or {}).get("attribution") or {}
    if a.get("enabled", False) and attribution_files():
        prop.append("results/validation/variance_attribution.csv")
    return (["results/validation/identifiability.csv",
             "results/validation/parameter_distribution.csv"]
            + [f"results/validation/heldout_{m}.csv" for m in uncertainty_models()] + prop)


# ---- report stage: constants and input functions (rules in report.smk) ----
from pathlib import Path as _Path

from snakemake.exceptions import WorkflowError

from fwav_ident.pipeline.report import classify_results


def _rule_inputs(name):
    """Inputs of an aggregate rule of another stage (empty when that stage is not included)."""
    try:
        return [str(p) for p in getattr(rules, name).input]
    except (AttributeError, KeyError, WorkflowError):
        return []


def _rule_names():
    """Names of the rules of this workflow (a reduced workflow may leave stages out)."""
    return {r.name for r in workflow.rules}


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
        "params": params + wing_targets() + flight_calibration_targets(),
        "selected_params": [f"results/params/{m}.json" for m in (config.get("models") or {})
                            if m in MODELS],
        "run_params": runs + wing_all_run_targets(),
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
        "uncertainty": uncertainty_targets() if "uncertainty_group" in _rule_names() else [],
        "sensitivity": other["sensitivity"],
    }
