"""Validation stage: model against measurement or publication -> ``results/validation/``.

One stage function per topic, each reading the files the earlier stages wrote and handing them to
the pure comparison in ``fwav_ident.validation.<topic>``; this module only reads and writes
(docs/data-contract.md section 5, output table):

- :func:`battery` -> ``results/validation/battery/<group>.csv``
  (:mod:`fwav_ident.validation.battery`)
- :func:`driveline_conclusions` -> ``results/validation/driveline_conclusions.csv``
  (:mod:`fwav_ident.validation.driveline`)
- :func:`tradespace_invariants` -> ``results/validation/tradespace_invariants.csv``
  (:mod:`fwav_ident.validation.invariants`)

The flight comparison (``results/validation/flight/<run_id>.json``) and the published
comparison (``results/validation/published_comparison.csv``) join here when their stage code
leaves ``pipeline.flight`` and ``pipeline.vehicle``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from fwav_ident.atomic import write_csv
from fwav_ident.fitting.paramfile import load_param_file


def battery(param_paths: list[str], out_csv: str) -> pd.DataFrame:
    """Measured vs model per discharge log, for every form of one battery group.

    Writes ``results/validation/battery/<group>.csv``: RMSE above cutoff and time to cutoff
    (measured, model, error in %) per log and form, from the fits' own per-run statistics.
    """
    from fwav_ident.validation.battery import comparison_table

    df = comparison_table([load_param_file(p, allow_failed=True) for p in param_paths])
    write_csv(out_csv, df)
    return df


def driveline_conclusions(extrema_csv: str, summary_csv: str, torque_json: str,
                          sensitivity_json: str, out_csv: str,
                          config: dict[str, Any]) -> pd.DataFrame:
    """[ISMA2018]'s claims beside our numbers (``results/validation/driveline_conclusions.csv``),
    each with the ``basis`` of the loss terms it rests on."""
    from fwav_ident.validation.driveline import build_claims

    cfg = config.get("driveline", config)
    ext = pd.read_csv(extrema_csv)
    summ = pd.read_csv(summary_csv)
    torque = json.loads(Path(torque_json).read_text(encoding="utf-8"))
    sens = json.loads(Path(sensitivity_json).read_text(encoding="utf-8"))
    df = build_claims(ext, summ, torque, sens, cfg)
    write_csv(out_csv, df)
    return df


def tradespace_invariants(case_paths: list[str], out_csv: str) -> pd.DataFrame:
    """The trade space's invariants on the run's own mission histories
    (``results/validation/tradespace_invariants.csv``, docs/mission.md "Invariants on the
    shipped run")."""
    from fwav_ident.validation.invariants import check_cases

    records = []
    for p in case_paths:
        try:
            records.append(json.loads(Path(p).read_text(encoding="utf-8")))
        except (OSError, ValueError) as exc:
            raise ValueError(f"{p}: cannot read the case record ({exc}); expected the JSON "
                             "that rule vehicle_wing_cases writes") from exc
        missing = [k for k in ("wing", "capacity_mAh", "objective", "history")
                   if k not in records[-1]]
        if missing:
            raise ValueError(f"{p}: case record without {missing}; expected the keys that "
                             "rule vehicle_wing_cases writes")
    df = check_cases(records)
    write_csv(out_csv, df)
    return df
