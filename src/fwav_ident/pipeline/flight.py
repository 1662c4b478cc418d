"""Flight stage: steady segments of each flight log, and the vehicle model at the measured conditions.

Two functions with explicit paths, called by ``workflow/scripts/flight_*.py``:

- :func:`analyse_flight_log`: ingest parquet + QC record -> ``results/flight/<run_id>.json``
  (docs/data-contract.md section 5, "Flight segments file"), with the measured one-cycle plunge waveform
  of each segment under ``cycles``.
- :func:`validate_flight_log`: that file + fitted servo/geartrain parameter files -> the coupled
  model (:func:`fwav_ident.simulation.flight_conditions.run_vehicle_model`) at each segment's
  measured battery voltage, flap frequency, airspeed and pitch, with the wing calibrated or
  predicted as :mod:`fwav_ident.validation.flight_calibration` decides (a wing without bench
  logs reads its flight calibration file, :mod:`fwav_ident.pipeline.flight_wing`) ->
  ``results/validation/flight/<run_id>.json``: measured vs
  simulated plunge over one cycle ([Roberts2019, Fig. 19]) and measured vs predicted lift per segment
  ([Roberts2019, Table 3]).

Every declared output is written, also for a rejected log or a log without plunge or airspeed: the
file then says what is missing and why the comparison was skipped.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fwav_ident import atomic
from fwav_ident.signal.segments import SteadyBands
from fwav_ident.simulation.flight_conditions import run_vehicle_model, segment_conditions
from fwav_ident.validation import metrics
from fwav_ident.validation.flight import PlungeOptions, analyse_flight, compare_cycle


def load_flight_config(path: str | Path) -> dict[str, Any]:
    """Read ``config/flight.yaml``, validate it against ``schemas/config_flight.json`` and return
    its ``flight`` section (what :func:`analyse_flight_log` and :func:`validate_flight_log` take).

    Raises
    ------
    ConfigError
        Naming the file, the key and what was expected.
    """
    import jsonschema
    import yaml

    from fwav_ident.exceptions import ConfigError

    text = Path(path).read_text(encoding="utf-8")
    try:
        cfg = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: YAML syntax error: {exc}") from exc
    schema = json.loads((Path(__file__).resolve().parents[1] / "schemas" / "config_flight.json").read_text())
    errors = sorted(jsonschema.Draft202012Validator(schema).iter_errors(cfg), key=lambda e: list(e.path))
    if errors:
        e = errors[0]
        where = ".".join(str(p) for p in e.path) or "(top level)"
        raise ConfigError(f"{path}: {where}: {e.message}")
    return cfg.get("flight", {})


def _bands(cfg: dict) -> SteadyBands:
    return SteadyBands(**cfg.get("segments", {}))


def _plunge_options(cfg: dict) -> PlungeOptions:
    return PlungeOptions(**cfg.get("plunge", {}))


def _why(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"


def _write_json(obj: dict, path: str | Path) -> None:
    atomic.write_json(path, obj)


def semi_span(wing: str | None, cfg: dict, vehicle_cfg: dict | None = None) -> float | None:
    """Semi-span ``R`` of the flown wing. [m]

    ``flight.wings.<wing>.semi_span_m`` when the flight config sets it, else the vehicle model's
    geometry ``vehicle.wings.<wing>.semispan_m`` (config/vehicle.yaml), else ``None``.
    """
    if wing is None:
        return None
    entry = (cfg.get("wings") or {}).get(str(wing))
    if entry and "semi_span_m" in entry:
        return float(entry["semi_span_m"])
    vcfg = (vehicle_cfg or {}).get("vehicle", vehicle_cfg or {})
    ventry = (vcfg.get("wings") or {}).get(str(wing)) or {}
    return float(ventry["semispan_m"]) if "semispan_m" in ventry else None


def analyse_flight_log(table_path: str | Path, qc_path: str | Path, config: dict[str, Any],
                       out: str | Path, vehicle_cfg: dict | None = None) -> dict:
    """Analyse one flight log and write ``results/flight/<run_id>.json``.

    Parameters
    ----------
    table_path : path
        Long-format ingest table ``results/ingest/flight/<run_id>.parquet``.
    qc_path : path
        Its QC record ``results/qc/flight/<run_id>.json`` (status, sidecar metadata as used).
    config : dict
        The flight config (``config/flight.yaml``, validated).
    out : path
        Output JSON.
    vehicle_cfg : dict, optional
        The vehicle config (``config/vehicle.yaml``), for the wing's semi-span.

    Returns
    -------
    dict
        What was written. A log that was not accepted yields no segments and ``skipped`` with the
        QC status and reason; every canonical signal absent from the table is listed in ``missing``.
    """
    qc = json.loads(Path(qc_path).read_text(encoding="utf-8"))
    run_id = qc.get("run_id", Path(table_path).stem)
    meta = qc.get("metadata", {}) or {}
    vehicle = meta.get("vehicle", {}) or {}
    wing = vehicle.get("wing")
    base = {"run_id": run_id, "kind": "flight", "status": qc.get("status"), "wing": wing,
            "mass_kg": vehicle.get("mass_kg"), "source": {"table": str(table_path), "qc": str(qc_path)}}
    if qc.get("status") != "accepted":
        from fwav_ident.nomenclature import FLIGHT_SIGNALS

        reasons = "; ".join(p.get("message", "") for p in qc.get("problems", []) if p.get("severity") == "error")
        result = {**base, "segments": [], "missing": list(FLIGHT_SIGNALS), "cycles": {},
                  "skipped": f"log {qc.get('status')}: {reasons or 'see QC record'}"}
        _write_json(result, out)
        return result
    table = pd.read_parquet(table_path)
    span = semi_span(wing, config, vehicle_cfg)
    try:
        analysed, cycles = analyse_flight(table, run_id=run_id, mass_kg=float(vehicle.get("mass_kg", np.nan)),
                                          semi_span_m=span, bands=_bands(config),
                                          options=_plunge_options(config))
    except Exception as exc:  # confined to this log: the file says why, the report lists it
        from fwav_ident.nomenclature import FLIGHT_SIGNALS

        reason = f"flight analysis failed: {_why(exc)}"
        result = {**base, "segments": [], "missing": list(FLIGHT_SIGNALS), "cycles": {}, "skipped": reason,
                  "failed": {"stage": "flight_analyse", "reason": reason}}
        _write_json(result, out)
        return result
    command = (meta.get("command") or {}).get("flap_frequency_Hz")
    result = {**base, "semi_span_m": span, "commanded_flap_frequency_Hz": command, **analysed,
              "cycles": cycles}
    result["run_id"] = run_id
    _write_json(result, out)
    return result


# --------------------------------------------------------------------------------------------------
# Coupled vehicle model at the measured conditions (the physics: simulation.flight_conditions)
# --------------------------------------------------------------------------------------------------


def _skip(flight: dict, reason: str, **extra) -> dict:
    return {"run_id": flight.get("run_id"), "status": "skipped", "reason": reason,
            "segments": [], "cycle": None, "lift_metrics": None, **extra}


def validate_flight_log(flight_path: str | Path, servo_path: str | Path | None,
                        geartrain_path: str | Path | None, config: dict[str, Any], out: str | Path,
                        *, vehicle_cfg: dict | None = None, simulate=run_vehicle_model,
                        wing_paths: list[str | Path] | None = None, band: dict | None = None,
                        bands_csv: str | Path | None = None) -> dict:
    """Run the coupled model at each segment's measured conditions and compare (Fig. 19, Table 3).

    Parameters
    ----------
    flight_path : path
        ``results/flight/<run_id>.json``.
    servo_path, geartrain_path : path or None
        ``results/params/servo.json`` and ``geartrain.json``.
    config : dict
        Flight config; ``validation.{enabled, max_segments, allow_failed_fits,
        commanded_amplitude_rad, cycle}``.
    out : path
        ``results/validation/flight/<run_id>.json``.
    vehicle_cfg : dict, optional
        ``config/vehicle.yaml`` (wing geometry and solver options); without it the comparison is
        skipped with that reason.
    simulate : callable, optional
        ``simulate(conditions, wing=, servo=, geartrain=, vehicle_cfg=, options=, wing_params=)
        -> {"lift_N", "power_W", "current_A", "phase", "plunge_rad", ...}``; default
        :func:`fwav_ident.simulation.flight_conditions.run_vehicle_model` (tests may
        inject a stand-in).
    wing_paths : list of path, optional
        Identified wing files ``results/params/wing/<wing>.json``; the one whose group is the
        flown wing sets its parameters (basis ``identified``). Without it the wing is calibrated
        on the log's first cruise segments or keeps its config values
        (:mod:`fwav_ident.validation.flight_calibration`).
    band : dict, optional
        Options of the predicted band (:func:`fwav_ident.pipeline.flight_band.band_options`):
        the joint parameter distribution through the model at every prediction segment, per
        row under ``band`` and summarised under the file's ``band``. None: no band.
    bands_csv : path, optional
        ``results/validation/flight_bands/<run_id>.csv``, written (header only without a band)
        when given.

    Returns
    -------
    dict
        What was written: ``status`` (``compared``, ``partial`` or ``skipped``), ``reason``,
        per-segment rows, the one-cycle plunge comparison and lift metrics.
    """
    from fwav_ident.fitting.paramfile import load_param_file

    flight = json.loads(Path(flight_path).read_text(encoding="utf-8"))
    vcfg = config.get("validation", {})
    if not vcfg.get("enabled", True):
        result = _skip(flight, "flight validation disabled in config (validation.enabled: false)")
    elif flight.get("skipped"):
        result = _skip(flight, flight["skipped"])
    elif not flight.get("segments"):
        result = _skip(flight, "no steady segment: nothing to compare")
    elif not vehicle_cfg or not flight.get("wing"):
        result = _skip(flight, "no vehicle configuration (config/vehicle.yaml) or no wing in the sidecar")
    else:
        try:
            result = _compare_segments(flight, servo_path, geartrain_path, vcfg, load_param_file, simulate,
                                       vehicle_cfg, wing_paths or [], band)
        except Exception as exc:  # confined to this log: the file says why, the report lists it
            reason = f"flight validation failed: {_why(exc)}"
            result = _skip(flight, reason, failed={"stage": "flight_validate", "reason": reason})
    _write_json(result, out)
    if bands_csv is not None:
        from fwav_ident.pipeline.flight_band import write_band_csv

        write_band_csv(bands_csv, str(result.get("run_id")), result.get("segments") or [],
                       result.get("band"))
    return result


def _load_params(path, allow_failed, loader) -> tuple[dict | None, str | None]:
    if path is None or not Path(path).exists():
        return None, f"parameter file {path} not produced"
    try:
        return loader(path, allow_failed=allow_failed), None
    except ValueError as exc:
        return None, str(exc)


def _identified_wing(wing: str, paths, loader, allow: bool
                     ) -> tuple[dict | None, str | None, dict | None]:
    """The flown wing's file among ``paths``: its values, path and contents (None when none).

    A bench fit gives ``GJ_Nm2``, ``gk_k2`` and ``EI_Nm2``; a flight-calibrated file
    (``basis: flight_calibrated``, :mod:`fwav_ident.pipeline.flight_wing`) the same, and its
    contents name the calibration segments. A bench fit that is refused (failed, without
    ``allow_failed_fits``) is skipped; a failed flight calibration is returned with values None
    (the wing keeps its config values and the validation says why).
    """
    from fwav_ident.fitting.paramfile import values
    from fwav_ident.pipeline.flight_wing import file_basis

    for p in paths:
        if not Path(p).is_file():
            continue
        try:
            raw = json.loads(Path(p).read_text(encoding="utf-8"))
        except ValueError:
            continue
        if str(raw.get("group")) != str(wing):
            continue
        try:
            d = loader(p, allow_failed=allow)
        except ValueError:
            if file_basis(raw) == "flight_calibrated":
                return None, str(p), raw
            continue
        return {k: float(v) for k, v in values(d).items()
                if k in ("GJ_Nm2", "gk_k2", "EI_Nm2") and v is not None}, str(p), d
    return None, None, None


def usable_segments(flight: dict, vcfg: dict) -> tuple[list[dict], list, list[int]]:
    """The segments a validation runs (the first ``max_segments``), their model conditions
    (:func:`~fwav_ident.simulation.flight_conditions.segment_conditions`) and the indices of
    those with every condition a model run needs."""
    segs = flight.get("segments", [])[: int(vcfg.get("max_segments", 5))]
    conds = [segment_conditions(s) for s in segs]
    return segs, conds, [i for i, (c, _m) in enumerate(conds) if c is not None]


def segment_run(simulate, seg: dict, cond: dict, **kwargs) -> dict:
    """The coupled model at one segment's measured conditions (plunge mean and climb added)."""
    extra = {k: seg[k] for k in ("plunge_mean_rad", "climb_m_s") if seg.get(k) is not None}
    return simulate({**cond, **extra}, **kwargs)


def _file_calibration(run_id, wing_file: dict, wing_path: str, usable) -> dict:
    """The calibration of a flight-calibrated wing file as this log's validation reports it."""
    cal = wing_file.get("calibration") or {}
    mine = [int(s["index"]) for s in cal.get("segments", [])
            if str(s.get("run_id")) == str(run_id) and int(s["index"]) in usable]
    gj = (wing_file.get("parameters", {}).get("GJ_Nm2") or {})
    return {"GJ_Nm2": gj.get("value"), "GJ_stderr_Nm2": gj.get("stderr"), "segments": mine,
            "file": wing_path, "combine": cal.get("combine"), "logs": wing_file.get("runs", []),
            "n_segments_total": len(cal.get("segments", [])),
            "evaluations": cal.get("evaluations"), "at_bound": cal.get("at_bound"),
            "cost": cal.get("cost"), "held": cal.get("held")}


def _compare_segments(flight, servo_path, geartrain_path, vcfg, loader, simulate, vehicle_cfg,
                      wing_paths=(), band=None) -> dict:
    from fwav_ident.pipeline.flight_wing import file_basis
    from fwav_ident.validation import flight_calibration as fc

    allow = bool(vcfg.get("allow_failed_fits", False))
    servo, why_s = _load_params(servo_path, allow, loader)
    gear, why_g = _load_params(geartrain_path, allow, loader)
    if servo is None or gear is None:
        return _skip(flight, "; ".join(w for w in (why_s, why_g) if w))
    wing = flight.get("wing")
    cal_cfg = {**fc.DEFAULT_CALIBRATION, **(vcfg.get("calibration") or {})}
    tol = {**fc.DEFAULT_TOLERANCE, **(vcfg.get("tolerance") or {})}
    wing_params, wing_file, wing_doc = _identified_wing(wing, wing_paths, loader, allow)
    segs, conds, usable = usable_segments(flight, vcfg)
    from_file = wing_doc is not None and file_basis(wing_doc) == "flight_calibrated"
    calibration = None
    if from_file and wing_params is None:
        # the wing's flight calibration (rule flight_calibrate_wing_<wing>) failed: config values
        basis = "wing_not_identified"
        calibration = {"failed": " ".join(str((wing_doc.get("statistics") or {}).get(
            "message", "flight calibration failed")).split())[:300], "file": wing_file}
        roles = {i: "prediction" for i in usable}
    elif from_file:
        # calibrated jointly on all logs of the wing: this log's calibration segments are the
        # file's, the others are predictions (docs/flight-validation.md)
        basis = "flight_calibrated"
        calibration = _file_calibration(flight.get("run_id"), wing_doc, wing_file, usable)
        roles = {i: ("calibration" if i in calibration["segments"] else "prediction")
                 for i in usable}
    else:
        basis = fc.wing_basis(wing_params, len(usable), cal_cfg)
        roles = dict(zip(usable, fc.segment_roles(len(usable), basis, cal_cfg), strict=True))

    def run(idx, params, servo=servo, geartrain=gear):
        return segment_run(simulate, segs[idx], conds[idx][0], wing=wing, servo=servo,
                           geartrain=geartrain, vehicle_cfg=vehicle_cfg, options=vcfg,
                           wing_params=params)

    if basis == "flight_calibrated" and not from_file:
        cal_idx = [i for i in usable if roles[i] == "calibration"]
        try:
            calibration = fc.calibrate_gj(
                [segs[i].get("lift_N") for i in cal_idx], [segs[i].get("current_A") for i in cal_idx],
                lambda gj: [(r["lift_N"], r.get("current_A", np.nan))
                            for r in (run(i, {"GJ_Nm2": gj}) for i in cal_idx)], cal_cfg)
            calibration["segments"] = cal_idx
            wing_params = {"GJ_Nm2": calibration["GJ_Nm2"]}
        except Exception as exc:  # no calibration: the wing keeps config values, and says why
            basis, calibration = "wing_not_identified", {"failed": _why(exc)}
            roles = {i: "prediction" for i in usable}
    rows, first_cycle = [], None
    for idx, seg in enumerate(segs):
        cond, missing = conds[idx]
        row = {"index": idx, "t_start_s": seg["t_start_s"], "t_end_s": seg["t_end_s"], "conditions": cond,
               "role": roles.get(idx, "prediction"),
               "lift_measured_N": seg.get("lift_N"), "lift_predicted_N": None,
               "current_measured_A": seg.get("current_A"), "current_predicted_A": None,
               "plunge_amplitude_measured_rad": seg.get("plunge_amplitude_rad"),
               "plunge_amplitude_simulated_rad": None}
        if cond is None:
            rows.append({**row, "status": "skipped", "reason": "missing " + ", ".join(missing)})
            continue
        try:
            sim = run(idx, wing_params)
        except Exception as exc:  # the model's failure is reported, never replaced by a default
            rows.append({**row, "status": "failed", "reason": f"{type(exc).__name__}: {exc}"})
            continue
        row.update(status="compared", reason="", lift_predicted_N=sim["lift_N"],
                   current_predicted_A=sim.get("current_A"),
                   plunge_amplitude_simulated_rad=float(0.5 * np.ptp(sim["plunge_rad"])),
                   power_measured_W=seg.get("power_W"), power_predicted_W=sim.get("power_W"),
                   strouhal_measured=seg.get("strouhal"), strouhal_simulated=sim.get("strouhal"),
                   feasible=sim.get("feasible"), converged=sim.get("converged"))
        if row["lift_measured_N"] is not None:
            row["lift_error_rel"] = float(metrics.relative_error(row["lift_measured_N"], sim["lift_N"]))
        row["verdict"] = fc.verdicts(row, tol)
        measured = (flight.get("cycles", {}).get(str(idx)) or {})
        side = measured.get("left") or measured.get("right")
        if first_cycle is None and side is not None and row["role"] == "prediction":
            first_cycle = {"segment": idx, **compare_cycle(side, sim)}
        rows.append(row)
    band_info = None
    if band is not None and (basis != "flight_calibrated" or "GJ_Nm2" in (calibration or {})):
        band_info = _band(band, servo, gear, wing, basis, wing_file, wing_params, rows, run,
                          calibration, segs, cal_cfg, loader, allow,
                          vcfg.get("commanded_amplitude_rad"))
    done = [r for r in rows if r["status"] == "compared"]
    # the wing's validation: prediction segments only (a calibration segment cannot validate)
    lm = [(r["lift_measured_N"], r["lift_predicted_N"]) for r in done
          if r["lift_measured_N"] is not None and r["role"] == "prediction"]
    status = "compared" if done and len(done) == len(rows) else ("partial" if done else "skipped")
    reasons = sorted({r["reason"] for r in rows if r["status"] != "compared"})
    return {"run_id": flight["run_id"], "status": status, "reason": "; ".join(reasons),
            "wing": wing, "wing_basis": basis, "wing_params": wing_params,
            "wing_params_file": wing_file, "calibration": calibration,
            "params": {"servo": str(servo_path), "geartrain": str(geartrain_path)},
            "segments": rows, "cycle": first_cycle, "verdict": fc.summary(done, tol),
            "band": band_info,
            "lift_metrics": metrics.error_summary(*zip(*lm, strict=True)) if lm else None}


def _band(opts, servo, gear, wing, basis, wing_file, wing_params, rows, run, calibration, segs,
          cal_cfg, loader, allow, commanded) -> dict:
    """The predicted band (:func:`fwav_ident.pipeline.flight_band.predicted_band`); a failure
    is confined to the band (the file says why, the comparison stands)."""
    from fwav_ident.pipeline.flight_band import predicted_band

    try:
        cal = None
        idx = list((calibration or {}).get("segments") or [])
        if basis == "flight_calibrated" and idx:
            # GJ re-calibrated in every draw on this log's calibration segments (a log without
            # any, calibrated jointly through the other logs, keeps the file's GJ in its draws)
            cal = {"segments": idx, "lift": [segs[i].get("lift_N") for i in idx],
                   "current": [segs[i].get("current_A") for i in idx], "config": cal_cfg}
        wfile = (loader(wing_file, allow_failed=allow) if wing_file and basis == "identified"
                 else None)
        return predicted_band(opts, servo=servo, geartrain=gear, wing=str(wing), basis=basis,
                              wing_file=wfile, wing_params=wing_params or {}, rows=rows, run=run,
                              calibration=cal, amplitude_commanded_as_measured=not commanded)
    except Exception as exc:  # the band is extra: its failure never hides the comparison
        return {"failed": f"predicted band failed: {_why(exc)}"}


def flight_figures(flight_path: str | Path, validation_path: str | Path, plunge_png: str | Path,
                   lift_png: str | Path) -> None:
    """Render the Fig. 19 and Table 3 analogues of one flight log as PNG files (nothing computed)."""
    import matplotlib

    matplotlib.use("Agg")
    from fwav_ident.plotting.flight_figures import lift_figure, plunge_cycle_figure

    flight = json.loads(Path(flight_path).read_text(encoding="utf-8"))
    validation = json.loads(Path(validation_path).read_text(encoding="utf-8"))
    for make, path in ((lambda: plunge_cycle_figure(flight, validation), plunge_png),
                       (lambda: lift_figure(validation, flight), lift_png)):
        try:
            fig = make()
        except Exception as exc:  # confined to this log: a figure that says why it is empty
            fig = _failed_figure(f"{Path(path).stem} of {flight.get('run_id')}: {_why(exc)}")
        atomic.save_figure(path, fig, dpi=110, bbox_inches=None)


def _failed_figure(text: str):
    """A figure that only says why it could not be drawn."""
    import textwrap

    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 2))
    ax.axis("off")
    ax.text(0.5, 0.5, "figure not drawn:\n" + "\n".join(textwrap.wrap(text, 70)), ha="center", va="center",
            fontsize=9, color="#cf222e", transform=ax.transAxes)
    return fig
