"""Trade-space results of one wing against the cycle's steps per period (discretisation check).

The trade space solves its cycles at ``mission.cycle_overrides`` (8 strips, 32 steps per
period) for speed. This prints, for one wing (``--wing``, default D: the lowest flapping
frequencies, where the flexible, stalled cycle converges slowest in the steps per period,
``benchmarks/bench_cycle_ripple.py --steps-convergence``), a few capacities and both objectives,
the case results (maximum net lift, discharge and endurance times, the trim at full charge) with
the wing's table and trim curves rebuilt at each of ``--steps`` (default 32 and 64), and the CPU
time of the table and of the curves and missions. Everything else is the shipped configuration
and the run's parameter files (``results/params``: run ``make run`` first).

Run:  .venv/bin/python benchmarks/bench_cycle_steps.py [--wing D] [--steps 32,64]
      [--capacities 400,900,1400]
Nothing is asserted.
"""

from __future__ import annotations

import argparse
import copy
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]


def context(n_steps: int):
    """The shipped context with the trade-space cycles at ``n_steps`` steps per period."""
    from fwav_ident.pipeline.vehicle import load_context

    cfg: dict = {}
    for f in ("config/config.yaml", "config/vehicle.yaml", "config/mission.yaml"):
        cfg.update(yaml.safe_load((REPO / f).read_text(encoding="utf-8")))
    cfg = copy.deepcopy(cfg)
    cfg["mission"].setdefault("cycle_overrides", {})["n_steps"] = int(n_steps)
    params = {m: REPO / f"results/params/{m}.json" for m in ("servo", "geartrain", "battery")}
    missing = [str(p) for p in params.values() if not p.is_file()]
    if missing:
        raise SystemExit(f"bench_cycle_steps: run the workflow first (missing {missing})")
    wings = sorted((REPO / "results/params/wing").glob("*.json"))
    return load_context(params["servo"], params["geartrain"], params["battery"], cfg, wings)


def run(wing: str, n_steps: int, capacities: list[int]) -> None:
    from fwav_ident.simulation import tradespace
    from fwav_ident.simulation.trimtable import CurveTrimmer

    ctx = context(n_steps)
    c0 = time.process_time()
    table = tradespace.build_table(ctx, wing)
    sur = tradespace.surrogate(ctx, table, wing)
    c1 = time.process_time()
    objectives = ["max_lift", "endurance"]
    volts, curves = tradespace.wing_curves(ctx, wing, sur, capacities, objectives)
    for q in capacities:
        for obj in objectives:
            c = ctx.constraints(obj, ctx.weight_N(wing, q))
            curve = curves[(obj, None if obj == "max_lift" else q)]
            rec = tradespace.run_case(ctx, wing, q, obj, trimmer=CurveTrimmer(volts, curve, c))
            t = rec.get("initial_trim") or {}
            print(f"{wing} {n_steps:4d} steps {q:5d} mAh {obj:9s}: max net lift "
                  f"{rec['max_net_lift_N']:8.4f} N, discharge {rec['discharge_time_s']:7.1f} s, "
                  f"endurance {rec['endurance_s']:7.1f} s; at full charge "
                  f"{t.get('flap_frequency_Hz', float('nan')):.3f} Hz, lift "
                  f"{t.get('lift_N', float('nan')):.4f} N, status {t.get('status')}", flush=True)
    print(f"{wing} {n_steps:4d} steps: table {table.n_solves} cycle solves {c1 - c0:.1f} s CPU, "
          f"curves and missions {time.process_time() - c1:.1f} s CPU", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--wing", default="D")
    ap.add_argument("--steps", default="32,64")
    ap.add_argument("--capacities", default="400,900,1400")
    a = ap.parse_args()
    caps = [int(x) for x in a.capacities.split(",")]
    for n in (int(x) for x in a.steps.split(",")):
        run(a.wing, n, caps)


if __name__ == "__main__":
    main()
