"""Workflow stage of the parameter uncertainty (docs/uncertainty.md).

- :func:`check_group`: the Fisher check of every form of one fit group
  (``results/validation/identifiability/<model>/<group>.json``, collected by
  :func:`collect_identifiability` into ``results/validation/identifiability.csv``) and its
  leave-one-log-out refits (``results/validation/heldout/<model>/<group>.csv``, collected per
  model by :func:`collect_heldout` into ``results/validation/heldout_<model>.csv``);
- :func:`distribution_table`: how every selected parameter is drawn (normal, profile, prior,
  held) with its spread, ``results/validation/parameter_distribution.csv``.

A group whose logs or fit are unusable still gets its files, with the reason in a ``note``
column, so one bad group never stops the others (failure policy).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from fwav_ident.fitting.paramfile import atomic_write_text, json_safe, load_param_file
from fwav_ident.pipeline.fit import load_runs

#: Columns of the collected identifiability table.
IDENT_COLUMNS = ["model", "group", "form", "n_logs", "n_parameters", "rank", "condition",
                 "identifiable", "weak_combination", "relative_sd", "parameters",
                 "suggested_test", "note"]


def uncertainty_options(config: dict[str, Any]) -> dict[str, Any]:
    """``uncertainty`` of the config over its defaults."""
    from fwav_ident.uncertainty.heldout import DEFAULT_MAX_NFEV
    from fwav_ident.uncertainty.sampler import DEFAULT_SEED

    u = dict(config.get("uncertainty") or {})
    held = {"enabled": True, "wing": True, "max_nfev": DEFAULT_MAX_NFEV, "linearised": ["wing"],
            **(u.get("heldout") or {})}
    prop = {"enabled": True, "bootstrap": 999, **(u.get("propagation") or {})}
    return {"seed": DEFAULT_SEED, "method": "sobol", "n_draws": 64, **u, "heldout": held,
            "propagation": prop}


def _problems(model: str, runs, files: list[dict], config: dict[str, Any]) -> list:
    """The :class:`~fwav_ident.uncertainty.problems.FitProblem` of every parameter file."""
    from fwav_ident.uncertainty import problems as pb

    options = (config.get("fit") or {}).get(model) or {}
    if model == "driveline":
        points, mask, opts = pb.driveline_points(runs, options)
        return [pb.driveline_problem(points, mask, opts, d) for d in files]
    if model == "wing":
        return [pb.wing_problem(runs, d, config["vehicle"], options) for d in files]
    make = {"battery": pb.battery_problem, "servo": pb.servo_problem,
            "geartrain": pb.geartrain_problem}[model]
    return [make(runs, d, options) for d in files]


def _load(model, qc_paths, table_paths, param_paths):
    runs, _ = load_runs(list(qc_paths), list(table_paths))
    files = [load_param_file(p, allow_failed=True) for p in param_paths]
    good = [d for d in files if (d.get("statistics") or {}).get("success")]
    skipped = [f"{d.get('form')}: fit did not succeed" for d in files if d not in good]
    return runs, good, skipped


def check_group(model: str, group: str, qc_paths: list[str], table_paths: list[str],
                param_paths: list[str], config: dict[str, Any], out_json: str,
                out_csv: str) -> tuple[dict, Any]:
    """Fisher check and leave-one-log-out refits of every form of one group.

    Writes ``out_json`` (``rows`` of the identifiability table, :data:`IDENT_COLUMNS`, and per
    form the eigenvalues, relative standard deviations and suggested tests) and ``out_csv`` (the
    held-out rows; a ``note`` row when the group has fewer than two logs, its fits failed, or the
    checks are switched off). Both share the data preparation and, for the models listed in
    ``uncertainty.heldout.linearised``, the Jacobian.
    """
    import pandas as pd

    from fwav_ident.uncertainty import fisher
    from fwav_ident.uncertainty.heldout import leave_one_out

    opts = uncertainty_options(config)["heldout"]
    ident: dict[str, Any] = {"model": model, "group": group, "rows": [], "forms": {}}
    rows: list[dict] = []
    notes: list[str] = []
    held_on = opts["enabled"] and not (model == "wing" and not opts["wing"])
    if not held_on:
        notes.append("held-out checks switched off (config uncertainty.heldout)")
    try:
        runs, files, skipped = _load(model, qc_paths, table_paths, param_paths)
        if not runs:
            raise ValueError("no accepted logs")
        notes += skipped
        for pr, d in zip(_problems(model, runs, files, config), files, strict=True):
            blocks = fisher.jacobian_blocks(pr)
            res = fisher.fisher_check(pr, blocks=blocks)
            ident["rows"] += fisher.rows(pr, res)
            ident["forms"][pr.form] = {
                "names": res.names, "eigenvalues": res.eigenvalues, "rank": res.rank,
                "condition": res.condition, "sigma2": res.sigma2, "unit": pr.unit,
                "relative_sd": res.relative_sd, "weak": res.weak,
                "suggested_tests": fisher.suggest(pr, res)}
            if not held_on:
                continue
            if len(pr.run_ids) < 2:
                notes.append(f"{pr.form}: {len(pr.run_ids)} fitted log(s), nothing to leave out")
                continue
            lin = model in (opts.get("linearised") or [])
            rows += leave_one_out(pr, max_nfev=int(opts["max_nfev"]),
                                  statistics=d.get("statistics"), blocks=blocks if lin else None)
        for s in skipped:
            ident["rows"].append({"model": model, "group": group, "form": s.split(":")[0],
                                  "note": s})
    except Exception as exc:  # confined to this group's files (failure policy)
        why = f"not checked: {type(exc).__name__}: {exc}"[:300]
        ident["rows"].append({"model": model, "group": group, "form": "", "note": why})
        notes.append(why)
    atomic_write_text(out_json, json.dumps(json_safe(ident), indent=2) + "\n")
    df = pd.DataFrame(rows)
    note = "; ".join(dict.fromkeys(notes))
    if df.empty:
        df = pd.DataFrame([{"model": model, "group": group, "note": note}])
    else:
        df["note"] = note
    atomic_write_text(out_csv, df.to_csv(index=False, lineterminator="\n"))
    return ident, df


def collect_identifiability(json_paths: list[str], out_csv: str):
    """All groups' Fisher rows in one table, ``results/validation/identifiability.csv``."""
    import pandas as pd

    rows = []
    for p in json_paths:
        rows += json.loads(Path(p).read_text(encoding="utf-8"))["rows"]
    df = pd.DataFrame(rows, columns=IDENT_COLUMNS)
    atomic_write_text(out_csv, df.to_csv(index=False, lineterminator="\n"))
    return df


def collect_heldout(csv_paths: list[str], out_csv: str):
    """One model's held-out rows of every group, ``results/validation/heldout_<model>.csv``."""
    import pandas as pd

    frames = [pd.read_csv(p) for p in csv_paths]
    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    atomic_write_text(out_csv, df.to_csv(index=False, lineterminator="\n"))
    return df


def load_blocks(param_paths: list[str], config: dict[str, Any]) -> tuple[list, list[dict]]:
    """The blocks of the selected parameter files, and a ``refused`` note per unusable file.

    Wings listed in config ``models.wing`` without a file get the prior over the ``fit.wing``
    bounds (block note ``wing_not_identified``).
    """
    from fwav_ident.fitting.wing import DEFAULT_OPTIONS as WING_OPTIONS
    from fwav_ident.uncertainty.distribution import block_from_paramfile, prior_block

    blocks, notes = [], []
    seen_wings = set()
    for p in param_paths:
        d = load_param_file(p, allow_failed=True)
        try:
            blocks.append(block_from_paramfile(d, where=str(p)))
            if d.get("model") == "wing":
                seen_wings.add(str(d.get("group")))
        except ValueError as exc:
            notes.append({"block": d.get("model"), "group": d.get("group"), "method": "refused",
                          "detail": str(exc)[:300]})
    bounds = {**WING_OPTIONS["bounds"], **(((config.get("fit") or {}).get("wing") or {})
                                          .get("bounds") or {})}
    for w in (config.get("models") or {}).get("wing") or []:
        if str(w) in seen_wings:
            continue
        wing_cfg = ((config.get("vehicle") or {}).get("wings") or {}).get(str(w), {})
        aero = (config.get("vehicle") or {}).get("aero") or {}
        values = {"GJ_Nm2": wing_cfg.get("GJ_Nm2"), "gk_k2": aero.get("gk_k2")}
        blocks.append(prior_block(f"wing/{w}", "wing", str(w), "torsion-gk", values,
                                  {"GJ_Nm2": tuple(bounds["GJ_Nm2"]),
                                   "gk_k2": tuple(bounds["gk_k2"])},
                                  "wing_not_identified: log-uniform prior over the fit.wing "
                                  "bounds"))
    return blocks, notes


def distribution_table(param_paths: list[str], config: dict[str, Any], out_csv: str):
    """How each parameter of the selected files is drawn; ``parameter_distribution.csv``.

    Wings listed in config ``models.wing`` without a file are drawn from the prior over the
    ``fit.wing`` bounds (block note ``wing_not_identified``).
    """
    import pandas as pd

    from fwav_ident.uncertainty.distribution import summary_rows

    blocks, notes = load_blocks(param_paths, config)
    rows = summary_rows(blocks) + notes
    for b in blocks:
        for n in b.notes:
            rows.append({"block": b.key, "group": b.group, "form": b.form, "parameter": "",
                         "method": "note", "detail": n})
    df = pd.DataFrame(rows, columns=["block", "group", "form", "parameter", "method", "value",
                                     "sd", "detail"])
    atomic_write_text(out_csv, df.to_csv(index=False, lineterminator="\n"))
    return df
