"""Flight stage: steady segments of each flight log, and the vehicle model at the measured conditions.

Two functions with explicit paths, called by ``workflow/scripts/flight_*.py``:

- :func:`analyse_flight_log`: ingest parquet + QC record -> ``results/flight/<run_id>.json``
  (data-contract.md section 5, "Flight segments file"), with the measured one-cycle plunge waveform
  of each segment under ``cycles``.
- :func:`validate_flight_log`: that file + fitted servo/geartrain parameter files -> the coupled
  model (``simulation.cycle.solve_cycle``) at each segment's measured battery voltage, flap
  frequency, airspeed and pitch -> ``results/validation/flight/<run_id>.json``: measured vs
  simulated plunge over one cycle (seed 000 Fig. 19) and measured vs predicted lift per segment
  (seed 000 Table 3).

Every declared output is written, also for a rejected log or a log without plunge or airspeed: the
file then says what is missing and why the comparison was skipped.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fwav_ident.fitting.paramfile import atomic_write_text, json_safe
from fwav_ident.signal.segments import SteadyBands
from fwav_ident.validation import metrics
from fwav_ident.validation.flight import PlungeOptions, analyse_flight

#: Conditions a coupled-model run needs from a segment.
CONDITIONS = ("voltage_V", "flap_frequency_Hz", "airspeed_m_s", "pitch_rad", "plunge_amplitude_rad")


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


def _write_json(obj: dict, path: str | Path) -> None:
    atomic_write_text(path, json.dumps(json_safe(obj), indent=2, allow_nan=False) + "\n")


def semi_span(wing: str | None, cfg: dict) -> float | None:
    """Semi-span of the flown wing from ``wings.<wing>.semi_span_m`` in the flight config. [m]"""
    if wing is None:
        return None
    entry = cfg.get("wings", {}).get(str(wing))
    return float(entry["semi_span_m"]) if entry and "semi_span_m" in entry else None


def analyse_flight_log(table_path: str | Path, qc_path: str | Path, config: dict[str, Any],
                       out: str | Path) -> dict:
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
    span = semi_span(wing, config)
    analysed, cycles = analyse_flight(table, run_id=run_id, mass_kg=float(vehicle.get("mass_kg", np.nan)),
                                      semi_span_m=span, bands=_bands(config), options=_plunge_options(config))
    command = (meta.get("command") or {}).get("flap_frequency_Hz")
    result = {**base, "semi_span_m": span, "commanded_flap_frequency_Hz": command, **analysed,
              "cycles": cycles}
    result["run_id"] = run_id
    _write_json(result, out)
    return result


# --------------------------------------------------------------------------------------------------
# Coupled vehicle model at the measured conditions
# --------------------------------------------------------------------------------------------------


def _skip(flight: dict, reason: str, **extra) -> dict:
    return {"run_id": flight.get("run_id"), "status": "skipped", "reason": reason,
            "segments": [], "cycle": None, "lift_metrics": None, **extra}


def segment_conditions(seg: dict) -> tuple[dict | None, list[str]]:
    """The conditions a coupled-model run takes from a segment, and the names of those missing."""
    missing = [k for k in CONDITIONS if seg.get(k) is None]
    return (None if missing else {k: float(seg[k]) for k in CONDITIONS}), missing


def run_vehicle_model(conditions: dict, *, wing: str, servo: dict, geartrain: dict,
                      options: dict) -> dict:
    """One converged flapping cycle of the coupled model at measured conditions.

    Adapter to ``fwav_ident.simulation.cycle.solve_cycle`` (issue 4), imported lazily so that the
    flight analysis works without the vehicle model.

    Returns
    -------
    dict
        ``{"lift_N": cycle-mean lift, "phase": [...], "plunge_rad": [...]}`` (one cycle of the
        achieved plunge angle, phase in [0, 1)).
    """
    from fwav_ident.simulation import cycle as cyc  # noqa: PLC0415 (optional dependency)

    build = getattr(cyc, "cycle_input_from_conditions", None)
    wing_obj = cyc.wing_from_config(wing, options) if hasattr(cyc, "wing_from_config") else wing
    if build is not None:
        cin = build(**conditions, options=options)
    else:
        cin = cyc.CycleInput(
            voltage=conditions["voltage_V"], frequency=conditions["flap_frequency_Hz"],
            airspeed=conditions["airspeed_m_s"], pitch=conditions["pitch_rad"],
            amplitude=conditions["plunge_amplitude_rad"],
        )
    res = cyc.solve_cycle(cin, wing_obj, servo, geartrain, options)
    get = res.get if isinstance(res, dict) else (lambda k, d=None: getattr(res, k, d))
    phase = np.asarray(get("phase"), dtype=float)
    plunge = np.asarray(get("plunge_rad", get("phi")), dtype=float)
    return {"lift_N": float(get("lift_N", get("mean_lift_N"))), "phase": phase.tolist(),
            "plunge_rad": plunge.tolist()}


def _resample_cycle(phase: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    grid = np.linspace(0.0, 1.0, n, endpoint=False)
    p = np.mod(phase, 1.0)
    order = np.argsort(p)
    return np.interp(grid, p[order], values[order], period=1.0)


def compare_cycle(measured: dict, simulated: dict) -> dict:
    """Measured vs simulated plunge over one cycle, phase-aligned, with metrics (seed 000 Fig. 19)."""
    m = np.asarray(measured["plunge_rad"], dtype=float)
    n = m.size
    s = _resample_cycle(np.asarray(simulated["phase"]), np.asarray(simulated["plunge_rad"]), n)
    s_aligned, shift = metrics.align_cycle(m, s)
    return {"phase": np.linspace(0.0, 1.0, n, endpoint=False).tolist(), "measured_rad": m.tolist(),
            "simulated_rad": s_aligned.tolist(), "phase_shift_samples": shift,
            "amplitude_measured_rad": float(0.5 * np.ptp(m)), "amplitude_simulated_rad": float(0.5 * np.ptp(s)),
            "metrics": metrics.summary(m, s_aligned)}


def validate_flight_log(flight_path: str | Path, servo_path: str | Path | None,
                        geartrain_path: str | Path | None, config: dict[str, Any], out: str | Path,
                        *, simulate=run_vehicle_model) -> dict:
    """Run the coupled model at each segment's measured conditions and compare (Fig. 19, Table 3).

    Parameters
    ----------
    flight_path : path
        ``results/flight/<run_id>.json``.
    servo_path, geartrain_path : path or None
        ``results/params/servo.json`` and ``geartrain.json``.
    config : dict
        Flight config; ``validation.{enabled, max_segments, allow_failed_fits, cycle}``.
    out : path
        ``results/validation/flight/<run_id>.json``.
    simulate : callable, optional
        ``simulate(conditions, wing=, servo=, geartrain=, options=) -> {"lift_N", "phase",
        "plunge_rad"}``; the default calls the vehicle model (tests inject a stand-in).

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
    else:
        result = _compare_segments(flight, servo_path, geartrain_path, vcfg, load_param_file, simulate)
    _write_json(result, out)
    return result


def _load_params(path, allow_failed, loader) -> tuple[dict | None, str | None]:
    if path is None or not Path(path).exists():
        return None, f"parameter file {path} not produced"
    try:
        return loader(path, allow_failed=allow_failed), None
    except ValueError as exc:
        return None, str(exc)


def _compare_segments(flight, servo_path, geartrain_path, vcfg, loader, simulate) -> dict:
    allow = bool(vcfg.get("allow_failed_fits", False))
    servo, why_s = _load_params(servo_path, allow, loader)
    gear, why_g = _load_params(geartrain_path, allow, loader)
    if servo is None or gear is None:
        return _skip(flight, "; ".join(w for w in (why_s, why_g) if w))
    rows, first_cycle = [], None
    options = dict(vcfg.get("cycle", {}))
    for idx, seg in enumerate(flight["segments"][: int(vcfg.get("max_segments", 5))]):
        cond, missing = segment_conditions(seg)
        row = {"index": idx, "t_start_s": seg["t_start_s"], "t_end_s": seg["t_end_s"], "conditions": cond,
               "lift_measured_N": seg.get("lift_N"), "lift_predicted_N": None,
               "plunge_amplitude_measured_rad": seg.get("plunge_amplitude_rad"),
               "plunge_amplitude_simulated_rad": None}
        if cond is None:
            rows.append({**row, "status": "skipped", "reason": "missing " + ", ".join(missing)})
            continue
        try:
            sim = simulate(cond, wing=flight.get("wing"), servo=servo, geartrain=gear, options=options)
        except Exception as exc:  # the model's failure is reported, never replaced by a default
            rows.append({**row, "status": "failed", "reason": f"{type(exc).__name__}: {exc}"})
            continue
        row.update(status="compared", reason="", lift_predicted_N=sim["lift_N"],
                   plunge_amplitude_simulated_rad=float(0.5 * np.ptp(sim["plunge_rad"])))
        if row["lift_measured_N"] is not None:
            row["lift_error_rel"] = float(metrics.relative_error(row["lift_measured_N"], sim["lift_N"]))
        measured = (flight.get("cycles", {}).get(str(idx)) or {})
        side = measured.get("left") or measured.get("right")
        if first_cycle is None and side is not None:
            first_cycle = {"segment": idx, **compare_cycle(side, sim)}
        rows.append(row)
    done = [r for r in rows if r["status"] == "compared"]
    lm = [(r["lift_measured_N"], r["lift_predicted_N"]) for r in done if r["lift_measured_N"] is not None]
    status = "compared" if done and len(done) == len(rows) else ("partial" if done else "skipped")
    reasons = sorted({r["reason"] for r in rows if r["status"] != "compared"})
    return {"run_id": flight["run_id"], "status": status, "reason": "; ".join(reasons),
            "wing": flight.get("wing"), "params": {"servo": str(servo_path), "geartrain": str(geartrain_path)},
            "segments": rows, "cycle": first_cycle,
            "lift_metrics": metrics.summary(*zip(*lm, strict=True)) if lm else None}


def flight_figures(flight_path: str | Path, validation_path: str | Path, plunge_png: str | Path,
                   lift_png: str | Path) -> None:
    """Render the Fig. 19 and Table 3 analogues of one flight log as PNG files (nothing computed)."""
    import matplotlib

    matplotlib.use("Agg")
    from fwav_ident.plotting.flight_figures import lift_figure, plunge_cycle_figure

    flight = json.loads(Path(flight_path).read_text(encoding="utf-8"))
    validation = json.loads(Path(validation_path).read_text(encoding="utf-8"))
    for fig, path in ((plunge_cycle_figure(flight, validation), plunge_png),
                      (lift_figure(validation, flight), lift_png)):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(path).with_name(f".{Path(path).name}.tmp.png")
        fig.savefig(tmp, dpi=110)
        tmp.replace(path)
