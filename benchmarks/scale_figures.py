"""The figures of the reliability-and-scale work, measured afresh into benchmarks/results/scale.txt.

Each step runs one existing benchmark or test and appends what it printed, under the exact
command, its wall time and the machine's load, to the results file (so a partial run keeps the
steps it finished):

    .venv/bin/python benchmarks/scale_figures.py                 # every step (an hour or more)
    .venv/bin/python benchmarks/scale_figures.py --steps dag readers fuzz
    .venv/bin/python benchmarks/scale_figures.py --list

Steps: ``dag`` (DAG build at 20/320/500 logs and the no-op dry run, bench_scale.py), ``dag500``
(the DAG build at 500 logs alone, to repeat it beside ``dag_before`` at a like load), ``readers``
(the flight readers against bare DFReader / mcap / pymavlink loops, bench_flight_ingest.py),
``fuzz`` (a short coverage-guided fuzzing run, make fuzz), ``incremental`` (jobs planned per
added log, the slow test), ``corpus`` (the hostile-lab corpus end to end, inputs by outcome),
``resilience`` (kill-and-rerun cycles, the lock, determinism), ``dag_before`` (the DAG build
of the workflow before the per-group per-run fits and the grouping cache), ``run500`` (a 500-log
lab end to end: wall time, peak memory, jobs per second).
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import re
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PY = sys.executable
PYTEST = [PY, "-m", "pytest", "-p", "no:xdist", "-q", "-s", "-p", "no:cacheprovider"]

STEPS: dict[str, tuple[list[str], dict[str, str]]] = {
    "dag": ([PY, "benchmarks/bench_scale.py", "--sizes", "20", "320", "500", "--noop"], {}),
    "dag500": ([PY, "benchmarks/bench_scale.py", "--sizes", "500"], {}),
    "readers": ([PY, "benchmarks/bench_flight_ingest.py"], {}),
    "fuzz": (["make", "fuzz"], {"FUZZ_TOTAL": "120"}),
    "incremental": ([*PYTEST, "-m", "slow", "tests/test_workflow_reliability.py", "-k",
                     "incremental"], {}),
    "corpus": ([*PYTEST, "-m", "e2e", "tests/test_corpus_workflow.py"], {}),
    "resilience": ([*PYTEST, "-m", "e2e", "tests/test_resilience_workflow.py"], {}),
    # the same DAG build for the workflow this work started from (main at f913266), to compare
    "dag_before": (["bash", "-c", "d=$(mktemp -d) && git archive f913266 Snakefile workflow "
                    "config profiles | tar -x -C $d && \"$0\" benchmarks/bench_scale.py "
                    "--source $d --sizes 20 500; s=$?; rm -rf $d; exit $s", PY], {}),
    "run500": ([PY, "benchmarks/bench_scale.py", "--sizes", "500", "--run",
                "--reduced-tradespace", "--repeat", "1"], {}),
}

#: Lines of pytest's output that carry no figure: its progress dots (``....s.. [ 40%]``) and
#: header lines.
_PROGRESS = re.compile(r"^[.sxXFE]+\s*(\[\s*\d+%\])?$")
_NOISE = ("PASSED", "platform ", "rootdir:", "plugins:", "collected ", "cachedir:")


def _keep(line: str) -> bool:
    text = line.strip()
    return bool(text) and not _PROGRESS.match(text) and not text.startswith(_NOISE)


def run_step(name: str, out: Path) -> int:
    cmd, env = STEPS[name]
    shown = " ".join(f"{k}={v}" for k, v in env.items()) + (" " if env else "")
    shown += " ".join(Path(c).name if c == PY else c for c in cmd)
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    env = {**os.environ, **env, "MPLBACKEND": "Agg"}
    res = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    lines = [ln for ln in (res.stdout + res.stderr).splitlines() if _keep(ln)]
    if name == "fuzz" or len(lines) > 80:
        lines = lines[-80:]
    stamp = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    block = [
        f"== {name}: $ {shown}",
        f"   {stamp}; {wall:.0f} s wall; exit {res.returncode}; load average {load:.1f} at the "
        f"start on {os.cpu_count()} CPUs",
        *("   " + ln for ln in lines),
        "",
    ]
    with out.open("a", encoding="utf-8") as fh:
        fh.write("\n".join(block) + "\n")
    print("\n".join(block), flush=True)
    return res.returncode


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--steps", nargs="+", choices=list(STEPS), default=list(STEPS))
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks/results/scale.txt")
    ap.add_argument("--list", action="store_true", help="print the steps and their commands")
    args = ap.parse_args(argv)
    if args.list:
        for name, (cmd, env) in STEPS.items():
            print(f"{name:<12} {' '.join(f'{k}={v}' for k, v in env.items())} {' '.join(cmd)}")
        return 0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    worst = 0
    for name in args.steps:
        worst = max(worst, run_step(name, args.out))
    return worst


if __name__ == "__main__":
    sys.exit(main())
