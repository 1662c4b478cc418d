"""The predicted band beside each measured flight segment.

The flight validation compares one prediction per steady segment with the measurement
(:mod:`fwav_ident.pipeline.flight`). This module carries the identified parameters' uncertainty
into that prediction: the joint parameter distribution of the sub-models the coupled model at
the segment's measured conditions depends on (servo, geartrain, the flown wing; the pack
voltage is measured, so the battery does not enter) is drawn with
:class:`~fwav_ident.uncertainty.sampler.JointSampler` (seed and method of config
``uncertainty``), every draw runs the coupled model at each prediction segment, and each
compared quantity gets its mean, standard deviation and central band (90 % by default) over the
draws, with whether the measurement falls inside it (docs/flight-validation.md, "Predicted
band").

How the flown wing is drawn follows its basis (docs/model-forms.md section 6):

- ``identified``: its bench fit's block (normal or profile likelihood, as every fit);
- ``wing_not_identified``: a log-uniform prior over the ``fit.wing`` bounds of ``GJ_Nm2`` and
  ``gk_k2``, so the band is as wide as the bounds and never falsely narrow;
- ``flight_calibrated``: ``gk_k2`` from that prior (one lift and one current cannot separate it
  from ``GJ_Nm2``), and ``GJ_Nm2`` **re-calibrated in every draw** on the calibration segments
  with that draw's servo, geartrain and ``gk_k2``: the calibrated wing is conditioned on the
  servo and geartrain it was calibrated with, not drawn independently of them.

Pure: the evaluation of one draw is a callable supplied by the caller.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from fwav_ident.uncertainty.distribution import Block, block_from_paramfile, prior_block
from fwav_ident.uncertainty.sampler import JointSampler

#: ``flight.validation.band`` defaults: number of draws and the central probability of the band.
DEFAULT_BAND: dict[str, Any] = {"enabled": True, "draws": 32, "level": 0.90}
#: Quantities of a band: ``name: (key of the model output, key of the measured value in a
#: validation row, unit)``.
QUANTITIES: dict[str, tuple[str, str, str]] = {
    "lift": ("lift_N", "lift_measured_N", "N"),
    "current": ("current_A", "current_measured_A", "A"),
    "power": ("power_W", "power_measured_W", "W"),
    "plunge_amplitude": ("plunge_amplitude_rad", "plunge_amplitude_measured_rad", "rad"),
}
#: Columns of ``results/validation/flight_bands/<run_id>.csv`` (docs/data-contract.md section 5).
COLUMNS = ("run_id", "segment", "role", "quantity", "unit", "measured", "nominal", "mean", "std",
           "band_lo", "band_hi", "level", "inside_band", "n_draws", "n_failed", "wing_basis",
           "drawn_blocks")
#: Wing parameters a draw passes to the coupled model.
WING_KEYS = ("GJ_Nm2", "gk_k2", "EI_Nm2")


def flight_blocks(servo: Mapping, geartrain: Mapping, *, wing: str, basis: str,
                  wing_file: Mapping | None, wing_values: Mapping[str, float],
                  wing_bounds: Mapping[str, Sequence[float]]) -> list[Block]:
    """The blocks a flight segment's prediction depends on.

    Parameters
    ----------
    servo, geartrain : dict
        Parameter files of the fitted servo and geartrain (docs/data-contract.md section 5).
    wing : str
        The flown wing.
    basis : str
        ``identified``, ``flight_calibrated`` or ``wing_not_identified``.
    wing_file : dict or None
        The wing's bench fit (basis ``identified``).
    wing_values : dict
        ``GJ_Nm2`` [N m^2] and ``gk_k2`` [-] the validation used (config or calibrated values);
        the prior blocks carry them as their nominal values.
    wing_bounds : dict
        ``{GJ_Nm2: [lo, hi], gk_k2: [lo, hi]}``: config ``fit.wing.bounds``.

    Returns
    -------
    list of Block
        ``servo``, ``geartrain`` and ``wing/<wing>``.
    """
    blocks = [block_from_paramfile(dict(servo), key="servo"),
              block_from_paramfile(dict(geartrain), key="geartrain")]
    key = f"wing/{wing}"
    if basis == "identified" and wing_file is not None:
        blocks.append(block_from_paramfile(dict(wing_file), key=key))
    elif basis == "flight_calibrated":
        blocks.append(prior_block(key, "wing", str(wing), "torsion-gk", dict(wing_values),
                                  {"gk_k2": tuple(wing_bounds["gk_k2"])},
                                  "flight_calibrated: gk_k2 from a log-uniform prior over the "
                                  "fit.wing bounds, GJ_Nm2 re-calibrated in every draw"))
    else:
        blocks.append(prior_block(key, "wing", str(wing), "torsion-gk", dict(wing_values),
                                  {n: tuple(wing_bounds[n]) for n in ("GJ_Nm2", "gk_k2")},
                                  "wing_not_identified: log-uniform prior over the fit.wing "
                                  "bounds"))
    return blocks


def band_draws(blocks: Sequence[Block], n: int, *, seed: int, method: str = "sobol",
               ) -> list[dict[str, dict[str, float]]]:
    """``n`` seeded draws ``{block key: {parameter: value}}`` of ``blocks``."""
    return JointSampler(blocks, seed=int(seed), method=str(method)).draws(int(n))


def wing_params_of(draw: Mapping[str, Mapping[str, float]], wing: str,
                   base: Mapping[str, float]) -> dict[str, float]:
    """The wing parameters of a draw over ``base`` (those of :data:`WING_KEYS` only)."""
    d = draw.get(f"wing/{wing}") or {}
    out = {k: float(v) for k, v in base.items() if k in WING_KEYS and v is not None}
    out.update({k: float(d[k]) for k in WING_KEYS if k in d and d[k] is not None
                and np.isfinite(d[k])})
    return out


def band_statistics(x: Sequence[float], level: float = 0.90) -> dict[str, float]:
    """Mean, standard deviation (ddof 1) and central ``level`` band of the finite ``x``.

    Returns ``nan`` statistics for an empty sample; one value gives a zero-width band.
    """
    v = np.asarray(x, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"mean": float("nan"), "std": float("nan"), "band_lo": float("nan"),
                "band_hi": float("nan"), "n": 0}
    a = 0.5 * (1.0 - float(level))
    return {"mean": float(np.mean(v)), "std": float(np.std(v, ddof=1)) if v.size > 1 else 0.0,
            "band_lo": float(np.quantile(v, a)), "band_hi": float(np.quantile(v, 1.0 - a)),
            "n": int(v.size)}


def inside(measured: float | None, lo: float, hi: float) -> bool | None:
    """Whether ``measured`` lies in ``[lo, hi]``; ``None`` when either is missing."""
    if measured is None or not all(np.isfinite([measured, lo, hi])):
        return None
    return bool(lo <= float(measured) <= hi)


def segment_bands(evaluate: Callable[[dict], Mapping[int, Mapping[str, float]]],
                  draws: Sequence[dict], rows: Sequence[Mapping[str, Any]], *,
                  level: float = 0.90) -> tuple[dict[int, dict], int]:
    """Run ``evaluate`` over the draws and summarise each prediction segment's quantities.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(draw) -> {segment index: {lift_N, current_A, power_W, plunge_amplitude_rad}}``
        for the prediction segments; an exception marks the draw failed (it is left out and
        counted).
    draws : sequence of dict
        From :func:`band_draws`.
    rows : sequence of dict
        The validation rows (``index``, ``role``, ``status``, the measured values).
    level : float
        Central probability of the band. [-]

    Returns
    -------
    bands : dict
        ``{segment index: {quantity: {measured, mean, std, band_lo, band_hi, inside_band, n}}}``
        of every compared prediction segment.
    n_failed : int
        Draws whose evaluation raised.
    """
    wanted = [r for r in rows if r.get("status") == "compared" and r.get("role") == "prediction"]
    per: dict[int, dict[str, list[float]]] = {int(r["index"]): {q: [] for q in QUANTITIES}
                                              for r in wanted}
    n_failed = 0
    for d in draws:
        try:
            out = evaluate(d)
        except Exception:  # a draw the model cannot run is counted, never replaced by a value
            n_failed += 1
            continue
        for i, vals in per.items():
            sim = out.get(i) or {}
            for q, (key, _m, _u) in QUANTITIES.items():
                vals[q].append(float(sim[key]) if sim.get(key) is not None else float("nan"))
    bands: dict[int, dict] = {}
    for r in wanted:
        i = int(r["index"])
        bands[i] = {}
        for q, (_key, meas_key, unit) in QUANTITIES.items():
            s = band_statistics(per[i][q], level)
            m = r.get(meas_key)
            bands[i][q] = {"unit": unit, "measured": m, **s,
                           "inside_band": inside(m, s["band_lo"], s["band_hi"])}
    return bands, n_failed


def csv_rows(run_id: str, rows: Sequence[Mapping[str, Any]], band: Mapping[str, Any],
             ) -> list[dict[str, Any]]:
    """Rows of ``results/validation/flight_bands/<run_id>.csv`` (:data:`COLUMNS`): one per
    prediction segment with a band (``row["band"]``) and quantity."""
    nominal_key = {"lift": "lift_predicted_N", "current": "current_predicted_A",
                   "power": "power_predicted_W",
                   "plunge_amplitude": "plunge_amplitude_simulated_rad"}
    out = []
    for r in rows:
        for q, s in (r.get("band") or {}).items():
            out.append({"run_id": run_id, "segment": int(r["index"]), "role": r.get("role"),
                        "quantity": q, "unit": s["unit"], "measured": s["measured"],
                        "nominal": r.get(nominal_key[q]), "mean": s["mean"], "std": s["std"],
                        "band_lo": s["band_lo"], "band_hi": s["band_hi"],
                        "level": band.get("level"), "inside_band": s["inside_band"],
                        "n_draws": s["n"], "n_failed": band.get("n_failed"),
                        "wing_basis": band.get("wing_basis"),
                        "drawn_blocks": ";".join(band.get("drawn_blocks") or [])})
    return out
