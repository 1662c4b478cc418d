"""Fit stage: accepted logs -> parameter files (docs/data-contract.md section 5).

A group fit receives the QC records and tables of every log the sidecars put in the group, keeps
the accepted ones, calls ``fitting.<model>.fit_<model>`` once (joint fit), and writes the default
form to ``results/params/<model>/<group>.json`` and each alternative form to
``<group>.<form>.json``, with the AIC/BIC of every form in each file's ``comparison``.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import importlib
import json
import shutil
from pathlib import Path
from typing import Any

import pandas as pd

from fwav_ident import __version__
from fwav_ident.atomic import save_figure, write_json, write_text
from fwav_ident.exceptions import FitError
from fwav_ident.fitting.paramfile import RunData, failed, json_safe, write_param_file
from fwav_ident.nomenclature import MODELS
from fwav_ident.pipeline.qc import STAGE_FAILED

#: Units of every parameter of each default form (docs/model-forms.md); used for failed-fit files.
FORM_UNITS: dict[str, dict[str, str]] = {
    "servo": {"a0": "N m", "a1": "N m/V", "b0": "rad/s", "b1": "rad/s/V", "i0": "A", "k_tau": "N m/A"},
    "geartrain": {"p0": "W", "p1": "W s^2/rad", "p2": "W s^4/rad^2", "p_idle": "W"},
    "battery": {"K1": "V", "K2": "-", "tau_b": "s", "r0": "ohm A h", "ocv_e0": "V", "ocv_e1": "-",
                "ocv_c0": "V", "ocv_c1": "V", "ocv_c2": "V", "ocv_c3": "V"},
    "driveline": {"J_s": "kg m^2", "B_l": "N m s/rad", "C_D": "-", "f0_Hz": "Hz"},
}


def fitter(model: str):
    """The ``fit_<model>(runs, options) -> {form: dict}`` function of ``fitting.<model>``."""
    module = importlib.import_module(f"fwav_ident.fitting.{model}")
    return getattr(module, f"fit_{model}")


def config_sha256(config: dict[str, Any]) -> str:
    """Digest of the configuration as used (canonical JSON)."""
    text = json.dumps(json_safe(config), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def load_runs(qc_paths: list[str], table_paths: list[str]) -> tuple[list[RunData], list[dict]]:
    """Accepted runs as :class:`RunData`, and the QC records of all candidates."""
    runs, records = [], []
    for qp, tp in zip(qc_paths, table_paths, strict=True):
        rec = json.loads(Path(qp).read_text(encoding="utf-8"))
        records.append(rec)
        if rec["status"] == "accepted":
            runs.append(RunData(rec["run_id"], pd.read_parquet(tp), rec["metadata"], rec["path"],
                                rec["sha256"]))
    return runs, records


def provenance(sources, cfg_hash: str) -> dict[str, Any]:
    """A parameter file's ``provenance``: its source logs (``{path, sha256}``), the package
    version, the configuration digest and the creation time (UTC)."""
    return {"sources": list(sources), "package_version": __version__,
            "config_sha256": cfg_hash,
            "created": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")}


def _finish(d: dict[str, Any], model: str, group: str, runs: list[RunData], cfg_hash: str) -> dict:
    d = dict(d)
    d["model"], d["group"] = model, group
    d["runs"] = [r.run_id for r in runs]
    d["provenance"] = provenance([{"path": r.path, "sha256": r.sha256} for r in runs], cfg_hash)
    return d


def fit_group(model: str, group: str, qc_paths: list[str], table_paths: list[str],
              config: dict[str, Any], out_default: str, out_alternatives: dict[str, str] | None = None,
              ) -> dict[str, dict]:
    """Fit one group jointly and write its parameter files; returns ``{form: dict}``.

    A group without accepted logs, or whose fit cannot be set up, still gets its files, with
    ``statistics.success = false`` and a flag saying why (never a default value).
    """
    runs, records = load_runs(qc_paths, table_paths)
    default_form = MODELS[model][2]
    options = dict((config.get("fit") or {}).get(model) or {})
    if model == "battery" and "alternative_forms" not in options:
        # the battery fit fits only the forms the workflow writes
        options["alternative_forms"] = list((out_alternatives or {}).keys())
    cfg_hash = config_sha256(config)
    wanted = {default_form: out_default, **(out_alternatives or {})}
    if not runs:
        why = (f"no accepted {MODELS[model][0]} logs in group {group!r} "
               f"({len(records)} candidate(s): "
               + ", ".join(f"{r['run_id']} {r['status']}" for r in records) + ")")
        forms = {f: failed(model, f, FORM_UNITS[model] if f == default_form else {}, why)
                 for f in wanted}
    else:
        try:
            forms = fitter(model)(runs, options)
        except FitError as exc:
            forms = {f: failed(model, f, FORM_UNITS[model] if f == default_form else {},
                               f"{exc}", code="fit_setup_failed") for f in wanted}
        except Exception as exc:  # a failure is confined to this group's files (docs/qc-codes.md)
            why = _failure_reason(exc)
            forms = {f: failed(model, f, FORM_UNITS[model] if f == default_form else {}, why,
                               code=STAGE_FAILED) for f in wanted}
    comparison = [{"form": f, "aic": d["statistics"].get("aic"), "bic": d["statistics"].get("bic"),
                   "path": wanted.get(f, "")} for f, d in forms.items() if f in wanted]
    out = {}
    for form, path in wanted.items():
        if form not in forms:
            forms[form] = failed(model, form, {}, f"form {form!r} is not produced by fit_{model}",
                                 code="unknown_form")
        d = _finish(forms[form], model, group, runs, cfg_hash)
        d["comparison"] = [c for c in comparison if c["form"] != form] if len(comparison) > 1 else []
        write_param_file(d, path)
        out[form] = d
    return out


def _failure_reason(exc: BaseException) -> str:
    """The reason of a failed fit file: the exception's type and its message on one line."""
    return f"the fit failed with {type(exc).__name__}: {' '.join(str(exc).split())[:300]}"


def fit_run(model: str, qc_path: str, table_path: str, config: dict[str, Any], out: str) -> dict:
    """Fit one log on its own (default form) and write ``results/params/<model>/runs/<run_id>.json``."""
    rec = json.loads(Path(qc_path).read_text(encoding="utf-8"))
    group = rec["run_id"]
    if rec["status"] != "accepted":
        d = failed(model, MODELS[model][2], FORM_UNITS[model],
                   f"log {rec['run_id']} is {rec['status']}: nothing to fit", code="log_not_accepted")
        d = _finish(d, model, group, [], config_sha256(config))
        write_param_file(d, out)
        return d
    return fit_group(model, group, [qc_path], [table_path], config, out)[MODELS[model][2]]


def fit_runs(model: str, qc_paths: list[str], table_paths: list[str], config: dict[str, Any],
             outs: list[str]) -> list[dict]:
    """:func:`fit_run` on each log of a batch (one workflow job per group, ``fit_runs_<model>_*``).

    A failure is confined to its log: any exception while fitting one log writes that log's file
    as a failed fit with the reason (code ``stage_failed``), and the others are still fitted.
    """
    done = []
    for qc_path, table_path, out in zip(qc_paths, table_paths, outs, strict=True):
        try:
            done.append(fit_run(model, qc_path, table_path, config, out))
        except Exception as exc:  # noqa: BLE001 - one log's failure must not stop the batch
            d = failed(model, MODELS[model][2], FORM_UNITS[model], _failure_reason(exc),
                       code=STAGE_FAILED)
            d = _finish(d, model, Path(out).stem, [], config_sha256(config))
            write_param_file(d, out)
            done.append(d)
    return done


def select_group(model: str, src: str, out: str) -> None:
    """Copy the configured group's file to ``results/params/<model>.json`` (atomically)."""
    text = Path(src).read_text(encoding="utf-8")
    json.loads(text)  # refuse to publish a broken file
    write_text(out, text)


def figures(model: str, param_path: str, qc_paths: list[str], table_paths: list[str],
            out_dir: str) -> list[str]:
    """Diagnostic figures of one group fit, as PNG files in ``out_dir``; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")

    from fwav_ident.fitting.paramfile import load_param_file

    out = Path(out_dir)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    d = load_param_file(param_path, allow_failed=True)
    runs, _ = load_runs(qc_paths, table_paths)
    written = []
    if runs and d["statistics"].get("success"):
        module = importlib.import_module(f"fwav_ident.plotting.{model}")
        figs = getattr(module, f"{model}_figures")(runs, d)
        for name, fig in figs.items():
            path = out / f"{name}.png"
            save_figure(path, fig)
            written.append(str(path))
    write_json(out / "index.json", {"model": model, "group": d.get("group"),
                                    "figures": [Path(w).name for w in written]})
    return written
