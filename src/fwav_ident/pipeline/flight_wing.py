"""A wing without bench logs calibrated on its flight logs: ``results/params/wing/<wing>.json``.

:func:`calibrate_wing_from_flights` (rule ``flight_calibrate_wing_<wing>``) takes the segments
files ``results/flight/<run_id>.json`` of every flight log that flew the wing, the fitted servo and
geartrain files and the configs, and writes the wing's parameter file with ``basis:
flight_calibrated`` (docs/model-forms.md section 6, "Flight-calibrated wing file"):

- ``GJ_Nm2`` fitted **jointly** to the lift (from climb and weight) and pack current of the first
  ``flight.validation.calibration.segments`` usable cruise segments of each log
  (:func:`fwav_ident.validation.flight_calibration.calibrate_gj` over all of them at once), with
  a Gauss-Newton standard error from the relative residuals;
- ``gk_k2`` and ``EI_Nm2`` at their config values, not varied: one lift and one current per
  segment cannot separate ``gk_k2`` from ``GJ_Nm2``, so ``gk_k2`` is flagged ``flat_profile``
  with the ``fit.wing`` bounds as its range (the uncertainty stage and the flight band draw it
  from the log-uniform prior over them);
- ``calibration``: the segments used, per log and index, measured and model values at the
  optimum. The flight validation of each log reads this file, marks those segments
  ``calibration`` and leaves them out of the wing's validation; the vehicle stage reads the file
  like a bench fit, and the trade space says ``flight_calibrated`` for the wing.

Why joint and not a weighted mean of per-log fits: the logs fly the same wing, and every segment's
relative residuals have the same noise model, so one least-squares cost over all calibration
segments weights each log by the segments it contributes; a mean of per-log optima would need a
per-log standard error that a single segment (two residuals, one parameter) barely defines.

A wing whose logs give no usable calibration segment, or whose servo or geartrain file is
unusable, gets a failed file (``statistics.success`` false) with the reason: the vehicle stage then
keeps the wing's config values (``wing_not_identified``), and so does its flight validation.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

import numpy as np

from fwav_ident.fitting.paramfile import (
    SCHEMA_VERSION,
    constant_entry,
    failed,
    information_criteria,
    load_param_file,
    parameter_entry,
    write_param_file,
)

log = logging.getLogger(__name__)

#: Basis of a parameter file: a file without ``basis`` is a bench fit (``identified``).
BASIS_KEY = "basis"
#: Step in ``log(GJ)`` of the central difference behind the standard error.
LOG_STEP = 0.02


def file_basis(d: dict[str, Any]) -> str:
    """``identified`` (a bench fit, no ``basis`` key) or the file's ``basis``."""
    return str(d.get(BASIS_KEY) or "identified")


def calibration_segments(flight: dict[str, Any], vcfg: dict[str, Any]) -> list[int]:
    """Indices (into ``flight["segments"]``) of the calibration segments of one segments file.

    The first ``calibration.segments`` segments, among the first ``max_segments`` with the
    conditions a model run needs, that have a measured lift (the same selection as the flight
    validation, :func:`fwav_ident.pipeline.flight.usable_segments`).
    """
    from fwav_ident.pipeline.flight import usable_segments
    from fwav_ident.validation.flight_calibration import DEFAULT_CALIBRATION

    cal = {**DEFAULT_CALIBRATION, **(vcfg.get("calibration") or {})}
    segs, _conds, usable = usable_segments(flight, vcfg)
    with_lift = [i for i in usable if segs[i].get("lift_N") is not None
                 and np.isfinite(float(segs[i]["lift_N"]))]
    return with_lift[: max(int(cal["segments"]), 0)]


def _residuals(items, pred) -> np.ndarray:
    """Relative residuals of lift and (measured) current, as :func:`calibrate_gj` weighs them."""
    r = []
    for it, (lm, im) in zip(items, pred, strict=True):
        r.append((float(lm) - it["lift_N"]) / it["lift_N"])
        if it["current_A"] is not None and np.isfinite(it["current_A"]):
            r.append((float(im) - it["current_A"]) / it["current_A"])
    return np.asarray(r, dtype=float)


def _stderr_gj(gj: float, items, predict, r0: np.ndarray) -> tuple[float | None, str]:
    """Gauss-Newton standard error of ``GJ_Nm2`` from the residuals' slope in ``log(GJ)``.

    ``s^2 = sum(r^2) / (m - 1)``, ``var(log GJ) = s^2 / (J . J)``; none with fewer than two
    residuals or a zero slope (the reason is returned).
    """
    m = r0.size
    if m < 2:
        return None, f"{m} residual(s) for one parameter: no degree of freedom left"
    up = _residuals(items, predict(gj * np.exp(LOG_STEP)))
    lo = _residuals(items, predict(gj * np.exp(-LOG_STEP)))
    jac = (up - lo) / (2 * LOG_STEP)
    jj = float(jac @ jac)
    if not np.isfinite(jj) or jj <= 0:
        return None, "the residuals do not change with GJ_Nm2"
    s2 = float(r0 @ r0) / (m - 1)
    return float(gj * np.sqrt(s2 / jj)), ""


def _failed(wing: str, reason: str, cfg_hash: str, sources, runs, constants=None) -> dict:
    from fwav_ident.fitting.wing import FORM, UNITS
    from fwav_ident.pipeline.fit import provenance

    d = failed("wing", FORM, UNITS, reason, code="no_data", constants=constants)
    d.update(group=str(wing), runs=list(runs), basis="flight_calibrated",
             calibration={"combine": "joint", "segments": [], "failed": reason},
             provenance=provenance(sources, cfg_hash))
    return d


def calibrate_wing_from_flights(wing: str, flight_paths: list[str], qc_paths: list[str],
                                servo_path, geartrain_path, flight_cfg: dict[str, Any],
                                vehicle_cfg: dict[str, Any], out_path, *,
                                fit_wing: dict[str, Any] | None = None,
                                config: dict[str, Any] | None = None,
                                simulate=None) -> dict[str, Any]:
    """Calibrate ``GJ_Nm2`` of ``wing`` on the cruise segments of its flight logs; write the file.

    Parameters
    ----------
    wing : str
        The wing (sidecar ``vehicle.wing`` of the logs, a wing of config/vehicle.yaml).
    flight_paths, qc_paths : list of str
        ``results/flight/<run_id>.json`` and ``results/qc/flight/<run_id>.json`` of its logs, in
        the same order (a skipped log or one that flew another wing contributes nothing).
    servo_path, geartrain_path : path
        ``results/params/servo.json`` and ``geartrain.json``.
    flight_cfg : dict
        The ``flight`` config; ``validation.{max_segments, allow_failed_fits, calibration,
        commanded_amplitude_rad, cycle}``.
    vehicle_cfg : dict
        The ``vehicle`` config (geometry, mass, aero, cycle options).
    out_path : path
        ``results/params/wing/<wing>.json``.
    fit_wing : dict, optional
        The ``fit.wing`` options: their ``bounds`` of ``gk_k2`` are its range in the file.
    config : dict, optional
        Workflow config whose digest goes into the provenance (default ``vehicle_cfg``).
    simulate : callable, optional
        The coupled model (default
        :func:`fwav_ident.simulation.flight_conditions.run_vehicle_model`; tests inject a
        stand-in).

    Returns
    -------
    dict
        The parameter file as written (docs/data-contract.md section 5, basis
        ``flight_calibrated``).
    """
    from fwav_ident.fitting.wing import DEFAULT_OPTIONS as WING_OPTIONS
    from fwav_ident.fitting.wing import FORM
    from fwav_ident.pipeline.discover import sanitize_group
    from fwav_ident.pipeline.fit import config_sha256, provenance
    from fwav_ident.pipeline.flight import segment_run, usable_segments
    from fwav_ident.progress import Progress
    from fwav_ident.simulation.flight_conditions import run_vehicle_model
    from fwav_ident.validation import flight_calibration as fc
    from fwav_ident.vehicle_config import wing_from_config

    simulate = simulate or run_vehicle_model
    vcfg = dict(flight_cfg.get("validation") or {})
    cal_cfg = {**fc.DEFAULT_CALIBRATION, **(vcfg.get("calibration") or {})}
    cfg_hash = config_sha256(config if config is not None else vehicle_cfg)
    sources, runs, items, names = [], [], [], set()
    for fpath, qpath in zip(flight_paths, qc_paths, strict=True):
        qc = json.loads(Path(qpath).read_text(encoding="utf-8"))
        flight = json.loads(Path(fpath).read_text(encoding="utf-8"))
        # the group is the sanitised sidecar name (pipeline.discover); the file keeps the name
        # the logs give, as the bench fit does (the flight validation matches on it)
        if qc.get("status") != "accepted" or flight.get("skipped") \
                or sanitize_group(str(flight.get("wing"))) != sanitize_group(str(wing)):
            continue
        names.add(str(flight.get("wing")))
        idx = calibration_segments(flight, vcfg)
        if not idx:
            continue
        segs, conds, _usable = usable_segments(flight, vcfg)
        runs.append(str(flight.get("run_id")))
        sources.append({"path": qc.get("path", ""), "sha256": qc.get("sha256", "")})
        for i in idx:
            s = segs[i]
            cur = s.get("current_A")
            items.append({"run_id": str(flight["run_id"]), "index": int(i),
                          "t_start_s": s.get("t_start_s"), "t_end_s": s.get("t_end_s"),
                          "lift_N": float(s["lift_N"]),
                          "current_A": None if cur is None else float(cur),
                          "segment": s, "conditions": conds[i][0]})
    if len(names) == 1:
        wing = names.pop()
    try:
        wing_obj = wing_from_config(str(wing), vehicle_cfg)
    except Exception as exc:  # noqa: BLE001 - the file says why
        d = _failed(wing, f"wing {wing!r}: {exc}", cfg_hash, sources, runs)
        write_param_file(d, out_path)
        return d
    constants = {
        "wing_name": constant_entry(str(wing), "-"),
        "semispan_m": constant_entry(wing_obj.semispan_m, "m"),
        "root_chord_m": constant_entry(wing_obj.root_chord_m, "m"),
        "tip_chord_m": constant_entry(wing_obj.tip_chord_m, "m"),
        "mass_kg": constant_entry(wing_obj.mass_kg, "kg"),
        "elastic_axis_frac": constant_entry(wing_obj.elastic_axis_frac, "-"),
        "cg_offset_frac": constant_entry(wing_obj.cg_offset_frac, "-"),
    }
    if not items:
        d = _failed(wing, f"no usable calibration segment (measured lift and the conditions of a "
                    f"model run) in the {len(flight_paths)} flight log(s) of wing {wing}",
                    cfg_hash, sources, runs, constants)
        write_param_file(d, out_path)
        return d
    allow = bool(vcfg.get("allow_failed_fits", False))
    try:
        servo = load_param_file(servo_path, allow_failed=allow)
        gear = load_param_file(geartrain_path, allow_failed=allow)
    except (OSError, TypeError, ValueError) as exc:
        d = _failed(wing, f"servo or geartrain file unusable: {exc}", cfg_hash, sources, runs,
                    constants)
        write_param_file(d, out_path)
        return d

    def predict(gj: float) -> list[tuple[float, float]]:
        out = []
        for it in items:
            r = segment_run(simulate, it["segment"], it["conditions"], wing=str(wing),
                            servo=servo, geartrain=gear, vehicle_cfg=vehicle_cfg, options=vcfg,
                            wing_params={"GJ_Nm2": gj})
            out.append((r["lift_N"], r.get("current_A", np.nan)))
        return out

    bar = Progress(2, f"flight calibration of wing {wing} ({len(items)} segments of "
                      f"{len(runs)} logs)", unit="steps")
    with bar:
        try:
            res = fc.calibrate_gj([it["lift_N"] for it in items],
                                  [it["current_A"] for it in items], predict, cal_cfg)
        except Exception as exc:  # noqa: BLE001 - the file says why, the wing keeps config values
            d = _failed(wing, f"flight calibration failed: {type(exc).__name__}: {exc}",
                        cfg_hash, sources, runs, constants)
            write_param_file(d, out_path)
            return d
        bar.update(note="calibration")
        gj = float(res["GJ_Nm2"])
        r0 = _residuals(items, list(zip(res["lift_model_N"], res["current_model_A"],
                                        strict=True)))
        se, why = _stderr_gj(gj, items, predict, r0)
        bar.update(note="standard error")
    bounds = {**WING_OPTIONS["bounds"], **((fit_wing or {}).get("bounds") or {})}
    gk = float(((vehicle_cfg.get("vehicle", vehicle_cfg)).get("aero") or {}).get("gk_k2", 1.0))
    lo, hi = (float(b) for b in cal_cfg["GJ_bounds_Nm2"])
    params = {
        "GJ_Nm2": parameter_entry(gj, "N m^2", stderr=se, vary=True, min=lo, max=hi,
                                  description="calibrated on flight cruise segments"),
        "gk_k2": parameter_entry(gk, "-", vary=False, min=float(bounds["gk_k2"][0]),
                                 max=float(bounds["gk_k2"][1]),
                                 description="config value (not separable from GJ_Nm2 in flight)"),
        "EI_Nm2": parameter_entry(wing_obj.EI_root_Nm2, "N m^2", vary=False,
                                  description="config value"),
    }
    flags = [{"parameter": "gk_k2", "code": "flat_profile",
              "message": f"one lift and one current per flight segment cannot separate gk_k2 from "
                         f"GJ_Nm2: held at its config value {gk:.4g}; its range is the fit.wing "
                         f"bounds [{bounds['gk_k2'][0]:g}, {bounds['gk_k2'][1]:g}]"}]
    if res["at_bound"]:
        flags.append({"parameter": "GJ_Nm2", "code": "at_bound",
                      "message": f"GJ_Nm2 = {gj:.4g} sits at a bound of the calibration range "
                                 f"[{lo:g}, {hi:g}] N m^2: the segments do not pin it inside"})
    if se is None:
        flags.append({"parameter": "GJ_Nm2", "code": "no_stderr",
                      "message": f"GJ_Nm2: no standard error ({why})"})
    ic = information_criteria(r0, 1)
    seg_rows = [{k: it[k] for k in ("run_id", "index", "t_start_s", "t_end_s")}
                | {"lift_measured_N": it["lift_N"], "lift_model_N": float(lm),
                   "current_measured_A": it["current_A"], "current_model_A": float(im)}
                for it, lm, im in zip(items, res["lift_model_N"], res["current_model_A"],
                                      strict=True)]
    d = {"schema_version": SCHEMA_VERSION, "model": "wing", "form": FORM, "group": str(wing),
         "parameters": params, "constants": constants,
         "statistics": {"n_points": ic["n_points"], "rmse": ic["rmse"], "r2": None,
                        "aic": ic["aic"], "bic": ic["bic"],
                        "nfev": int(res["evaluations"]) + (2 if r0.size >= 2 else 0),
                        "success": True, "residual": "relative lift and pack current [-]",
                        "n_segments": len(items), "n_logs": len(runs)},
         "correlation": {}, "flags": flags, "comparison": [], "runs": runs,
         "provenance": provenance(sources, cfg_hash),
         "basis": "flight_calibrated",
         "calibration": {"combine": "joint", "segments": seg_rows, "cost": res["cost"],
                         "evaluations": res["evaluations"], "at_bound": res["at_bound"],
                         "GJ_bounds_Nm2": [lo, hi], "held": res["held"],
                         "config": {k: cal_cfg[k] for k in ("segments", "xatol_rel",
                                                           "max_evaluations")}}}
    log.info("wing %s flight-calibrated on %d segments of %d logs: GJ_Nm2 = %.4g (stderr %s)",
             wing, len(items), len(runs), gj, "none" if se is None else f"{se:.3g}")
    write_param_file(d, out_path)
    return d
