"""Workflow side of the flight validation's predicted band (validation/flight_band.py).

- :func:`band_options`: ``flight.validation.band`` over its defaults, with the seed and method
  of config ``uncertainty`` and the ``fit.wing`` bounds (what :func:`predicted_band` takes; the
  rule ``flight_validate`` passes them, ``None`` switches the band off);
- :func:`predicted_band`: the draws, the coupled model at every prediction segment per draw, and
  the per-segment statistics, attached to the validation rows (``row["band"]``);
- :func:`write_band_csv`: ``results/validation/flight_bands/<run_id>.csv``.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from fwav_ident.validation import flight_band as fb

log = logging.getLogger(__name__)


def band_options(flight_cfg: Mapping[str, Any] | None, uncertainty_cfg: Mapping[str, Any] | None,
                 fit_wing_cfg: Mapping[str, Any] | None = None) -> dict[str, Any] | None:
    """Options of the predicted band, or ``None`` when ``flight.validation.band.enabled`` is off.

    Parameters
    ----------
    flight_cfg : dict
        The ``flight`` config section (``validation.band``: ``enabled``, ``draws``, ``level``).
    uncertainty_cfg : dict
        The ``uncertainty`` config section (``seed``, ``method``: those of the propagation).
    fit_wing_cfg : dict, optional
        ``fit.wing`` (its ``bounds`` set the prior of a wing without identification).
    """
    from fwav_ident.fitting.wing import DEFAULT_OPTIONS as WING_OPTIONS
    from fwav_ident.pipeline.uncertainty import uncertainty_options

    b = {**fb.DEFAULT_BAND, **(((flight_cfg or {}).get("validation") or {}).get("band") or {})}
    if not b["enabled"]:
        return None
    u = uncertainty_options({"uncertainty": dict(uncertainty_cfg or {})})
    bounds = {**WING_OPTIONS["bounds"], **((fit_wing_cfg or {}).get("bounds") or {})}
    return {**b, "seed": int(u["seed"]), "method": str(u["method"]),
            "wing_bounds": {k: [float(x) for x in v] for k, v in bounds.items()}}


def predicted_band(opts: Mapping[str, Any], *, servo: dict, geartrain: dict, wing: str,
                   basis: str, wing_file: dict | None, wing_params: Mapping[str, float],
                   rows: Sequence[dict], run: Callable[..., dict],
                   calibration: Mapping[str, Any] | None = None,
                   amplitude_commanded_as_measured: bool = False) -> dict[str, Any]:
    """The band of every compared prediction segment; attaches ``row["band"]`` to ``rows``.

    Parameters
    ----------
    opts : dict
        From :func:`band_options`.
    servo, geartrain : dict
        The parameter files the validation used.
    wing, basis, wing_file, wing_params
        The flown wing, its basis, its bench fit (or None) and the values the validation used.
    rows : list of dict
        The validation rows (``index``, ``role``, ``status``, measured values).
    run : callable
        ``run(idx, wing_params, servo=, geartrain=) -> model output`` at segment ``idx``'s
        measured conditions.
    calibration : dict, optional
        For a ``flight_calibrated`` wing: ``segments`` (indices), ``lift`` and ``current``
        (measured, per calibration segment) and ``config`` (``flight.validation.calibration``).
    amplitude_commanded_as_measured : bool
        The model is commanded at the measured plunge amplitude (``commanded_amplitude_rad``
        null): the amplitude's band is kept but is no prediction, so it gets no
        ``inside_band`` verdict (``None``).

    Returns
    -------
    dict
        ``level``, ``draws``, ``n_failed``, ``seed``, ``method``, ``wing_basis``,
        ``drawn_blocks`` (blocks with a drawn parameter), ``notes`` (how each block is drawn),
        ``cpu_s``.
    """
    from fwav_ident.uncertainty.sampler import with_values
    from fwav_ident.validation import flight_calibration as fc

    t0 = time.process_time()
    base = {"GJ_Nm2": float(wing_params.get("GJ_Nm2", np.nan)),
            "gk_k2": float(wing_params.get("gk_k2", np.nan))}
    blocks = fb.flight_blocks(servo, geartrain, wing=wing, basis=basis, wing_file=wing_file,
                              wing_values=base, wing_bounds=opts["wing_bounds"])
    draws = fb.band_draws(blocks, int(opts["draws"]), seed=int(opts["seed"]),
                          method=str(opts["method"]))
    targets = [int(r["index"]) for r in rows
               if r.get("status") == "compared" and r.get("role") == "prediction"]

    def outputs(sim: Mapping[str, Any]) -> dict[str, float]:
        return {"lift_N": sim["lift_N"], "current_A": sim.get("current_A"),
                "power_W": sim.get("power_W"),
                "plunge_amplitude_rad": float(0.5 * np.ptp(sim["plunge_rad"]))}

    def evaluate(draw: dict) -> dict[int, dict[str, float]]:
        s, g = with_values(servo, draw["servo"]), with_values(geartrain, draw["geartrain"])
        wp = fb.wing_params_of(draw, wing, wing_params)
        if basis == "flight_calibrated" and calibration:
            idx = list(calibration["segments"])
            cal = fc.calibrate_gj(
                calibration["lift"], calibration["current"],
                lambda gj: [(r["lift_N"], r.get("current_A", np.nan))
                            for r in (run(i, {**wp, "GJ_Nm2": gj}, servo=s, geartrain=g)
                                      for i in idx)], calibration.get("config"))
            wp["GJ_Nm2"] = cal["GJ_Nm2"]
        return {i: outputs(run(i, wp, servo=s, geartrain=g)) for i in targets}

    bands, n_failed = fb.segment_bands(evaluate, draws, rows, level=float(opts["level"]))
    for r in rows:
        if int(r["index"]) in bands:
            r["band"] = bands[int(r["index"])]
            if amplitude_commanded_as_measured:
                r["band"]["plunge_amplitude"]["inside_band"] = None
    info = {"level": float(opts["level"]), "draws": int(opts["draws"]), "n_failed": n_failed,
            "seed": int(opts["seed"]), "method": str(opts["method"]), "wing_basis": basis,
            "drawn_blocks": [b.key for b in blocks if b.drawn],
            "notes": [f"{b.key}: {n}" for b in blocks for n in b.notes]
            + (["plunge_amplitude: the model is commanded at the measured amplitude, so its band "
                "is not a prediction (no inside_band verdict)"]
               if amplitude_commanded_as_measured else []),
            "cpu_s": round(time.process_time() - t0, 2)}
    log.info("flight band: %d draws x %d segments, %d failed, %.1f s CPU", info["draws"],
             len(targets), n_failed, info["cpu_s"])
    return info


def write_band_csv(path, run_id: str, rows: Sequence[Mapping[str, Any]],
                   band: Mapping[str, Any] | None) -> None:
    """``results/validation/flight_bands/<run_id>.csv``: header only when there is no band."""
    import pandas as pd

    from fwav_ident.atomic import write_text

    df = pd.DataFrame(fb.csv_rows(run_id, rows, band or {}), columns=list(fb.COLUMNS))
    write_text(path, df.to_csv(index=False, float_format="%.8g", lineterminator="\n"))
