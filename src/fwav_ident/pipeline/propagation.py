"""Workflow stage of the sampled propagation (docs/uncertainty.md, "Propagation").

- :func:`wing_steps_job`: the step tables of one wing (rule ``uncertainty_wing_steps``): one
  cycle table per varied wing parameter, one standard deviation forward, shared by the
  propagation's table expansion and the attribution's forward differences
  (``results/sim/uncertainty/wing_steps/<wing>.npz``);
- :func:`propagation_job`: one wing draw of one wing (rule ``uncertainty_propagation``): its
  cycle table, re-derived for every servo-and-geartrain draw with their trim curves, then the
  missions of every battery draw and case, ``results/sim/uncertainty/draws/<wing>_<m>.csv`` (one
  row per case and draw);
- :func:`collect`: the per-case statistics with bootstrap confidence intervals of the quantiles
  (``results/sim/tradespace_uncertainty.csv``), the capacity optimum's spread
  (``results/sim/tradespace_uncertainty_optimum.csv``) and the figures (rule
  ``uncertainty_tradespace``).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from fwav_ident.atomic import write_text as atomic_write_text
from fwav_ident.plotting import uncertainty as plots

log = logging.getLogger(__name__)

#: Outputs summarised per case (``flies`` as the probability ``p_flies``).
SUMMARISED = ("max_net_lift_N", "discharge_time_s", "endurance_s")
#: Statistics per output; ``q05_lo``/``q05_hi`` and ``q95_lo``/``q95_hi`` are the bootstrap 95 %
#: confidence interval of the quantile.
STATS = ("mean", "std", "q05", "q05_lo", "q05_hi", "q95", "q95_lo", "q95_hi")
#: Columns of results/sim/tradespace_uncertainty.csv (docs/data-contract.md section 5), in order.
#: The trim at full charge summarised per case (mean and standard deviation over the draws that
#: have one).
TRIM_SUMMARISED = ("trim_airspeed_m_s", "trim_flap_frequency_Hz", "trim_amplitude_rad",
                   "trim_body_angle_rad")
UNCERTAINTY_COLUMNS = (("wing", "capacity_mAh", "objective", "n_draws")
                       + tuple(f"{o}_{s}" for o in SUMMARISED for s in STATS)
                       + ("p_flies", "p_flies_lo", "p_flies_hi")
                       + tuple(f"{t}_{s}" for t in TRIM_SUMMARISED for s in ("mean", "std")))
#: Fraction of the draws in which a capacity must be optimal to be in the optimum's spread.
OPTIMUM_FRACTION = 0.10


def _write_csv(path, df: pd.DataFrame) -> None:
    atomic_write_text(path, df.to_csv(index=False, float_format="%.6g", lineterminator="\n"))


def wing_step_sd(config: Mapping[str, Any]) -> float:
    """``uncertainty.wing_steps.step_sd`` (default 1): the wing step tables' step [sd]."""
    u = dict(config.get("uncertainty") or {})
    return float(dict(u.get("wing_steps") or {}).get("step_sd", 1.0))


def wing_steps_job(wing: str, servo_path, geartrain_path, battery_path, wing_paths, param_paths,
                   config: Mapping[str, Any], out_npz) -> dict[str, float]:
    """The step tables of ``wing`` (:func:`~fwav_ident.uncertainty.wingtable.build_expansion`
    without the nominal table, which is the trade space's). A wing drawn from a prior, or
    without a block, gets a file without step tables (its draws build their own tables)."""
    from fwav_ident.pipeline.uncertainty import load_blocks
    from fwav_ident.pipeline.vehicle import load_context
    from fwav_ident.simulation.bandtable import BandwidthTable
    from fwav_ident.uncertainty.wingtable import WingExpansion, build_expansion, expansion_for

    t0 = time.process_time()
    ctx = load_context(servo_path, geartrain_path, battery_path, config, wing_paths)
    blocks, _ = load_blocks(list(param_paths), dict(config))
    steps = expansion_for(blocks, wing, wing_step_sd(config))
    placeholder = BandwidthTable(lambda p, v: None, ctx.K2, ctx.servo, 1.0, 1.0)
    exp = (build_expansion(ctx, wing, steps, nominal=placeholder) if steps
           else WingExpansion(placeholder, {}, {}))
    arrays = exp.to_arrays()
    arrays["expand"] = np.array(steps is not None)
    _write_npz(out_npz, arrays)
    log.info("wing %s: step tables %s (%d cycle solves), %.1f s CPU", wing,
             {n: f"{h:.4g}" for n, (h, _) in exp.steps.items()} or "none (prior-drawn or held)",
             sum(t.n_solves for _, t in exp.steps.values()), time.process_time() - t0)
    return {n: h for n, (h, _) in exp.steps.items()}


def _write_npz(path, arrays: Mapping[str, np.ndarray]) -> None:
    from fwav_ident import atomic

    atomic.write_npz(path, arrays)


def load_expansion(table, steps_path):
    """The :class:`~fwav_ident.uncertainty.wingtable.WingExpansion` of a saved step-table file
    around ``table`` (the trade space's); ``None`` for a wing without an expansion."""
    from fwav_ident.uncertainty.wingtable import WingExpansion

    with np.load(steps_path) as z:
        arrays = {k: z[k] for k in z.files}
    if not bool(arrays.pop("expand", True)):
        return None
    return WingExpansion.from_arrays(table, arrays)


def propagation_job(wing: str, m: int, servo_path, geartrain_path, battery_path, wing_paths,
                    param_paths, config: Mapping[str, Any], out_csv, table_path=None,
                    steps_path=None, histories_csv=None) -> pd.DataFrame:
    """Wing draw ``m`` of wing ``wing``: every case of the design for its servo-and-geartrain and
    battery draws. ``table_path`` is the trade space's cycle table of the wing (the held wing's
    table, ``draws_wing: 0``; a wing draw builds its own); with ``wing_with_servo``,
    ``steps_path`` holds the wing's step tables (rule ``uncertainty_wing_steps``) of its
    expansion. ``histories_csv`` receives the net lift over the discharge of the ``max_lift``
    cases per draw."""
    from fwav_ident.pipeline.uncertainty import load_blocks, uncertainty_options
    from fwav_ident.pipeline.vehicle import load_context, load_table
    from fwav_ident.uncertainty.propagation import Design, nested_draws, propagate_wing
    from fwav_ident.uncertainty.sampler import JointSampler

    t0 = time.process_time()
    ctx = load_context(servo_path, geartrain_path, battery_path, config, wing_paths)
    blocks, notes = load_blocks(list(param_paths), dict(config))
    for n in notes:
        log.warning("parameter file not drawn: %s", n["detail"])
    opts = uncertainty_options(dict(config))
    design = Design.from_config(config)
    if not 0 <= int(m) < design.n_wing_tables:
        raise ValueError(f"wing draw {m} of wing {wing}: expected 0..{design.n_wing_tables - 1}"
                         " (config uncertainty.propagation.draws_wing)")
    sampler = JointSampler(blocks, seed=int(opts["seed"]), method=str(opts["method"]))
    wings, servos, batteries = nested_draws(sampler, wing, design)
    table = expansion = None
    if design.draws_wing == 0 and table_path:
        table = load_table(table_path, ctx, wing)
        if table.n_rederivable == 0:
            log.warning("cycle table %s was saved without the arrays a re-derivation needs: "
                        "building it again", table_path)
        elif design.wing_with_servo and steps_path:
            expansion = load_expansion(table, steps_path)
            if expansion is None:
                log.warning("wing %s has no table expansion (prior-drawn or held): a cycle "
                            "table per wing draw", wing)
    histories: list | None = [] if histories_csv else None
    rows, counts = propagate_wing(ctx, wing, int(m), wings[int(m)], servos, batteries, design,
                                  table=table, expansion=expansion, histories=histories)
    df = pd.DataFrame(rows)
    _write_csv(out_csv, df)
    if histories_csv:
        _write_csv(histories_csv, pd.DataFrame(histories, columns=list(HISTORY_COLUMNS)))
    log.info("wing %s draw %d (%s): %d cases x %d draws, %d cycle solves, %d expanded table "
             "points, %d endurance and %d max_lift nodes trimmed in full, %.1f s CPU (tables "
             "%.1f s, trim curves %.1f s, missions %.1f s)", wing, m, design.label,
             len(design.capacities) * len(design.objectives),
             design.draws_servo * design.draws_battery, counts["cycle_solves"],
             counts.get("expanded_points", 0), counts["full_trims"], counts["lift_full_trims"],
             time.process_time() - t0, counts["cpu_tables_s"], counts["cpu_curves_s"],
             counts["cpu_missions_s"])
    return df


#: Columns of results/sim/uncertainty/histories/<wing>_<m>.csv.
HISTORY_COLUMNS = ("wing", "capacity_mAh", "objective", "draw", "t_s", "net_lift_N")


def history_band(histories: pd.DataFrame, wing: str, capacity_mAh: int, n_times: int = 200,
                 objective: str = "max_lift") -> pd.DataFrame:
    """Net lift over the discharge of one case: quantiles over the draws at common times.

    Each draw's mission history is interpolated linearly onto ``n_times`` times from 0 to the
    longest discharge (the missions' steps vary in length); a draw whose discharge has ended
    does not count at later times. Columns ``t_s, n_draws`` (draws still discharging),
    ``q05, median, q95, mean`` [N].
    """
    g = histories[(histories["wing"] == wing) & (histories["capacity_mAh"] == int(capacity_mAh))
                  & (histories["objective"] == objective)]
    draws = [d.sort_values("t_s") for _, d in g.groupby("draw")]
    cols = ["t_s", "n_draws", "q05", "median", "q95", "mean"]
    if not draws:
        return pd.DataFrame(columns=cols)
    t_end = max(float(d["t_s"].iloc[-1]) for d in draws)
    t = np.linspace(0.0, t_end, int(n_times))
    y = np.full((len(draws), t.size), np.nan)
    for i, d in enumerate(draws):
        ti, ni = d["t_s"].to_numpy(float), d["net_lift_N"].to_numpy(float)
        inside = t <= ti[-1]
        y[i, inside] = np.interp(t[inside], ti, ni)
    n = np.sum(np.isfinite(y), axis=0)
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            q = np.nanquantile(y, [0.05, 0.5, 0.95], axis=0)
            mean = np.nanmean(y, axis=0)
    return pd.DataFrame({"t_s": t, "n_draws": n, "q05": q[0], "median": q[1], "q95": q[2],
                         "mean": mean}, columns=cols)


def bootstrap_quantile_ci(x: np.ndarray, q: float, *, n_resamples: int, seed: int,
                          level: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of the ``q`` quantile of ``x`` (seeded resample
    of the draws with replacement). A constant sample gives a zero-width interval."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, x.size, size=(int(n_resamples), x.size))
    qs = np.quantile(x[idx], q, axis=1)
    a = 0.5 * (1 - level)
    return float(np.quantile(qs, a)), float(np.quantile(qs, 1 - a))


def summarise(draws: pd.DataFrame, *, n_resamples: int = 999, seed: int = 0) -> pd.DataFrame:
    """Per case: mean, standard deviation, 5 % and 95 % quantiles of :data:`SUMMARISED` with
    bootstrap confidence intervals of the quantiles, and the probability to fly (with its
    bootstrap interval). Columns :data:`UNCERTAINTY_COLUMNS`."""
    rows = []
    for (wing, q, obj), g in draws.groupby(["wing", "capacity_mAh", "objective"], sort=True):
        r: dict[str, Any] = {"wing": wing, "capacity_mAh": int(q), "objective": obj,
                             "n_draws": int(len(g))}
        for o in SUMMARISED:
            x = g[o].to_numpy(dtype=float)
            f = x[np.isfinite(x)]
            r[f"{o}_mean"] = float(np.mean(f)) if f.size else np.nan
            r[f"{o}_std"] = float(np.std(f, ddof=1)) if f.size > 1 else 0.0 if f.size else np.nan
            for name, p in (("q05", 0.05), ("q95", 0.95)):
                r[f"{o}_{name}"] = float(np.quantile(f, p)) if f.size else np.nan
                r[f"{o}_{name}_lo"], r[f"{o}_{name}_hi"] = bootstrap_quantile_ci(
                    f, p, n_resamples=n_resamples, seed=seed)
        fl = g["flies"].to_numpy(dtype=float)
        r["p_flies"] = float(np.mean(fl))
        rng = np.random.default_rng(seed)
        means = fl[rng.integers(0, fl.size, size=(int(n_resamples), fl.size))].mean(axis=1)
        r["p_flies_lo"], r["p_flies_hi"] = (float(np.quantile(means, 0.025)),
                                            float(np.quantile(means, 0.975)))
        for t in TRIM_SUMMARISED:
            x = g[t].to_numpy(dtype=float) if t in g else np.array([])
            f = x[np.isfinite(x)]
            r[f"{t}_mean"] = float(np.mean(f)) if f.size else np.nan
            r[f"{t}_std"] = float(np.std(f, ddof=1)) if f.size > 1 else 0.0 if f.size else np.nan
        rows.append(r)
    return pd.DataFrame(rows, columns=list(UNCERTAINTY_COLUMNS))


def capacity_optimum(draws: pd.DataFrame, output: str = "endurance_s",
                     fraction: float = OPTIMUM_FRACTION) -> pd.DataFrame:
    """Per wing and objective, how often each capacity maximises ``output`` over the draws.

    Rows ``wing, objective, capacity_mAh, fraction_optimal, in_spread`` (``in_spread``: optimal in
    at least ``fraction`` of the draws). Draws in which no capacity flies (``output`` not > 0)
    count as ``capacity_mAh`` 0 (``none flies``).
    """
    rows = []
    for (wing, obj), g in draws.groupby(["wing", "objective"], sort=True):
        best = []
        for _, d in g.groupby("draw"):
            v = d[output].to_numpy(dtype=float)
            ok = np.isfinite(v) & (v > 0)
            best.append(int(d["capacity_mAh"].to_numpy()[np.argmax(np.where(ok, v, -np.inf))])
                        if ok.any() else 0)
        caps, counts = np.unique(best, return_counts=True)
        for c, n in zip(caps, counts, strict=True):
            f = n / len(best)
            rows.append({"wing": wing, "objective": obj, "capacity_mAh": int(c),
                         "fraction_optimal": float(f), "in_spread": bool(f >= fraction),
                         "n_draws": len(best)})
    return pd.DataFrame(rows, columns=["wing", "objective", "capacity_mAh", "fraction_optimal",
                                       "in_spread", "n_draws"])


def collect(draw_csvs: Sequence[str], config: Mapping[str, Any], out_csv, optimum_csv,
            figure_endurance, figure_lift, tradespace_csv=None, history_csvs: Sequence[str] = (),
            figure_history=None) -> pd.DataFrame:
    """Summaries, capacity optimum and figures of all propagation jobs; with ``history_csvs``
    the figure of the net lift over the discharge of each wing's representative case with its
    90 % band (``figure_history``; the case of :func:`attribution_case`)."""
    from fwav_ident.pipeline.uncertainty import uncertainty_options

    opts = uncertainty_options(dict(config))
    n_boot = int((opts.get("propagation") or {}).get("bootstrap", 999))
    draws = pd.concat([pd.read_csv(p) for p in draw_csvs], ignore_index=True)
    summary = summarise(draws, n_resamples=n_boot, seed=int(opts["seed"]))
    _write_csv(out_csv, summary)
    _write_csv(optimum_csv, capacity_optimum(draws))
    nominal = pd.read_csv(tradespace_csv) if tradespace_csv else None
    plots.endurance_band(summary, figure_endurance, nominal,
                         objective="endurance" if "endurance" in set(summary["objective"])
                         else "max_lift")
    plots.lift_band(summary, figure_lift)
    if figure_history:
        hist = (pd.concat([pd.read_csv(p) for p in history_csvs], ignore_index=True)
                if history_csvs else pd.DataFrame(columns=list(HISTORY_COLUMNS)))
        bands = {}
        for wing in sorted(set(hist["wing"])):
            caps = sorted(set(hist.loc[hist["wing"] == wing, "capacity_mAh"].astype(int)))
            q = attribution_case(config, wing)[0]
            q = min(caps, key=lambda c: abs(c - q))       # the nearest propagated capacity
            bands[(wing, q)] = history_band(hist, wing, q)
        plots.history_band(bands, figure_history)
    return summary


# ---- variance attribution (docs/uncertainty.md section 5) -----------------------------------

#: Columns of results/validation/variance_attribution.csv.
ATTRIBUTION_COLUMNS = ("wing", "capacity_mAh", "objective", "output", "group", "S1", "S1_conf",
                       "ST", "ST_conf", "share", "mean", "linearised_sd", "n_outer_models")
#: Outputs attributed.
ATTRIBUTED = ("endurance_s", "max_net_lift_N")


def attribution_case(config: Mapping[str, Any], wing: str) -> tuple[int, str]:
    """The representative case of a wing: ``uncertainty.attribution.cases.<wing>`` or
    ``uncertainty.attribution.capacity_mAh`` (default 900) with the ``max_lift`` objective."""
    a = dict((config.get("uncertainty") or {}).get("attribution") or {})
    c = (a.get("cases") or {}).get(wing)
    if c:
        return int(c[0]), str(c[1]) if len(c) > 1 else "max_lift"
    return int(a.get("capacity_mAh", 900)), "max_lift"


def attribution_job(wing: str, servo_path, geartrain_path, battery_path, wing_paths, param_paths,
                    config: Mapping[str, Any], out_csv, table_path=None, steps_path=None
                    ) -> pd.DataFrame:
    """Linearised sensitivities of one wing's representative case on the fast path and the
    grouped Sobol' indices of its linear surrogate (:mod:`fwav_ident.uncertainty.attribution`).

    ``table_path`` is the trade space's cycle table of the wing, ``steps_path`` its step tables
    (rule ``uncertainty_wing_steps``): with both, no cycle table is built (a wing step is its
    step table); without, each is built here."""
    from fwav_ident.pipeline.uncertainty import load_blocks, uncertainty_options
    from fwav_ident.pipeline.vehicle import load_context, load_table
    from fwav_ident.uncertainty.attribution import fast_path_evaluator, grouped_sobol
    from fwav_ident.uncertainty.propagation import (
        OUTER_BLOCKS,
        linearised,
        outer_keys,
        parameter_moments,
    )

    t0 = time.process_time()
    ctx = load_context(servo_path, geartrain_path, battery_path, config, wing_paths)
    blocks, _ = load_blocks(list(param_paths), dict(config))
    blocks = [b for b in blocks if b.key in (*outer_keys(wing), "battery")]
    opts = uncertainty_options(dict(config))
    a = dict((config.get("uncertainty") or {}).get("attribution") or {})
    q, obj = attribution_case(config, wing)
    table = load_table(table_path, ctx, wing) if table_path else None
    if table is not None and table.n_rederivable == 0:
        table = None
    expansion = load_expansion(table, steps_path) if table is not None and steps_path else None
    evaluate = fast_path_evaluator(ctx, wing, [(q, obj)], table=table, expansion=expansion)
    names = [f"{q}_{obj}:{o}" for o in ATTRIBUTED]
    # steps: one standard deviation for the outer blocks (smaller ones would measure the cycle
    # solver's tolerance), a quarter for the battery (missions only; on the shipped fits a full
    # one crosses a kink of the endurance in ocv_c2 and overstates its slope 20x)
    lin = linearised(evaluate, blocks, names, forward=(*OUTER_BLOCKS, f"wing/{wing}"),
                     step_sd={"battery": float(a.get("battery_step_sd", 0.25)),
                              f"wing/{wing}": wing_step_sd(config)})
    labels, _, cov = parameter_moments(blocks)
    rows = []
    for o, name in zip(ATTRIBUTED, names, strict=True):
        for r in grouped_sobol(lin["gradient"][name], labels, cov, n=int(a.get("n_base", 1024)),
                               seed=int(opts["seed"])):
            rows.append({"wing": wing, "capacity_mAh": q, "objective": obj, "output": o, **r,
                         "mean": lin["mean"][name], "linearised_sd": lin["std"][name],
                         "n_outer_models": evaluate.n_outer})
    df = pd.DataFrame(rows, columns=list(ATTRIBUTION_COLUMNS) + ["variance"])
    _write_csv(out_csv, df)
    log.info("wing %s %d mAh %s: %d fast-path evaluations (%d outer models, %d cycle tables "
             "built, %d expanded), %.1f s CPU", wing, q, obj, lin["n_evaluations"],
             evaluate.n_outer, evaluate.n_tables, evaluate.n_expanded, time.process_time() - t0)
    return df


def collect_attribution(csvs: Sequence[str], out_csv, out_png) -> pd.DataFrame:
    """``results/validation/variance_attribution.csv`` and its bar figure."""
    df = pd.concat([pd.read_csv(p) for p in csvs], ignore_index=True)
    _write_csv(out_csv, df)
    plots.attribution_bars(df, out_png)
    return df
