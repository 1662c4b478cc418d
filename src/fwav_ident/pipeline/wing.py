"""Workflow stage of the wing fit (form ``torsion-gk``, docs/model-forms.md section 6).

:func:`fit_wing_group` takes the canonical parquet tables and QC records of the accepted
``wing_bench`` logs of one ``wing.name`` (docs/data-contract.md section 6), reduces every log to
its dwells (:func:`fwav_ident.signal.dwells.dwell_records`), fits the wing jointly
(:func:`fwav_ident.fitting.wing.fit_wing`) and writes ``results/params/wing/<wing>.json``;
optionally one file per tunnel log (per-run fits) beside it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fwav_ident.exceptions import FitError
from fwav_ident.fitting.paramfile import RunData, failed, write_param_file
from fwav_ident.fitting.wing import FORM, UNITS, fit_wing
from fwav_ident.models.cycle import cycle_options_from_config
from fwav_ident.pipeline.fit import _finish, config_sha256, load_runs
from fwav_ident.progress import progress
from fwav_ident.signal.dwells import DwellRecord, dwell_records
from fwav_ident.vehicle_config import wing_from_config


def run_dwells(run: RunData) -> list[DwellRecord]:
    """Dwell records of one accepted wing-bench log (airspeed, mount and tare from its sidecar).

    Raises
    ------
    FitError
        When the sidecar lacks ``stand.mount_angle_rad``, or neither ``stand.airspeed_m_s`` nor
        an ``airspeed_m_s`` column gives the airspeed.
    """
    stand = run.metadata.get("stand") or {}
    if "mount_angle_rad" not in stand:
        raise FitError(f"{run.path or run.run_id}: sidecar has no stand.mount_angle_rad")
    try:
        return dwell_records(run.table, airspeed_m_s=stand.get("airspeed_m_s"),
                             mount_angle_rad=float(stand["mount_angle_rad"]),
                             tare=stand.get("tare") == "rests", source=run.run_id)
    except ValueError as exc:
        raise FitError(f"{run.path or run.run_id}: {exc}") from exc


def _wing_name(runs: list[RunData]) -> str:
    names = sorted({str((r.metadata.get("wing") or {}).get("name", "")) for r in runs})
    if len(names) != 1 or not names[0]:
        raise FitError(f"wing fit: the logs name wings {names}; one group is one wing.name")
    return names[0]


def fit_wing_group(parquets: list[str], qc_records: list[str], vehicle_cfg: dict[str, Any],
                   out_path: str, *, options: dict[str, Any] | None = None,
                   per_run_dir: str | None = None, config: dict[str, Any] | None = None
                   ) -> dict[str, Any]:
    """Fit one wing from its bench logs and write its parameter file.

    Parameters
    ----------
    parquets, qc_records : list of str
        Canonical tables and QC records of the group's logs, in the same order (rejected logs
        are skipped, as in the other fit stages).
    vehicle_cfg : dict
        Parsed ``config/vehicle.yaml`` (geometry, mass, priors, cycle and aero options).
    out_path : str
        ``results/params/wing/<wing>.json``.
    options : dict, optional
        ``fit.wing`` options (:data:`fwav_ident.fitting.wing.DEFAULT_OPTIONS`).
    per_run_dir : str, optional
        Folder for the per-run fits, ``<run_id>.json`` of every log of the group
        (``results/params/wing/runs/``, docs/data-contract.md section 5); none when omitted.
        Each starts from the joint optimum and reuses the joint fit's converged cycles as warm
        starts. A still-air log is fitted to its own dwells (flag ``still_air_only``); a log
        whose dwells do not bound a parameter says so (``flat_profile``, held at config). A log
        without usable dwells gets a failed file with the reason.
    config : dict, optional
        Workflow config whose digest goes into the provenance (default ``vehicle_cfg``).

    Returns
    -------
    dict
        The joint parameter file as written. A group without accepted logs or usable dwells gets
        a failed file (``statistics.success = false``) with the reason.
    """
    runs, records = load_runs(qc_records, parquets)
    cfg_hash = config_sha256(config if config is not None else vehicle_cfg)
    group = "unknown"
    try:
        if not runs:
            raise FitError("no accepted wing_bench logs (" + ", ".join(
                f"{r['run_id']} {r['status']}" for r in records) + ")")
        group = _wing_name(runs)
        wing = wing_from_config(group, vehicle_cfg)
        cyc = cycle_options_from_config(vehicle_cfg)
        per_run = {r.run_id: run_dwells(r) for r in runs}
        dwells = [d for ds in per_run.values() for d in ds]
        warm: dict = {}
        d = fit_wing(dwells, wing, cyc, options=options, warm=warm)
    except FitError as exc:
        d = failed("wing", FORM, UNITS, str(exc), code="fit_setup_failed")
        per_run, warm = {}, {}
    d = _finish(d, "wing", group, runs, cfg_hash)
    write_param_file(d, out_path)
    if per_run_dir is not None:
        write_run_fits(records, runs, per_run, d, per_run_dir, cfg_hash,
                       fit=lambda ds: fit_wing(ds, wing, cyc, options=options, warm=warm,
                                               start=_start_values(d)))
    return d


def _start_values(joint: dict) -> dict[str, float] | None:
    """The joint fit's varied parameters (start of the per-run fits), if it succeeded."""
    if not (joint.get("statistics") or {}).get("success"):
        return None
    return {n: float(p["value"]) for n, p in joint.get("parameters", {}).items() if p.get("vary")}


def write_run_fits(records: list[dict], runs: list[RunData], per_run: dict, joint: dict,
                   folder: str, cfg_hash: str, *, fit) -> list[Path]:
    """Write ``<folder>/<run_id>.json`` for every log of the group (per-run fits).

    A log the joint fit could not use (rejected, no dwells, the joint fit's set-up failed) gets
    a failed file naming the reason, so every declared output exists.
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    by_id = {r.run_id: r for r in runs}
    written = []
    for rec in progress(records, f"fit wing {joint.get('group', '?')}: per-run fits", unit="logs"):
        rid = rec["run_id"]
        run = by_id.get(rid)
        try:
            if run is None:
                raise FitError(f"log {rec.get('status')}: not fitted")
            if rid not in per_run:
                raise FitError("the group's fit set-up failed: " + "; ".join(
                    f["message"] for f in joint.get("flags", [])))
            one = fit(per_run[rid])
        except FitError as exc:
            one = failed("wing", FORM, UNITS, str(exc), code="fit_setup_failed")
        path = out / f"{rid}.json"
        write_param_file(_finish(one, "wing", rid, [run] if run else [], cfg_hash), path)
        written.append(path)
    return written
