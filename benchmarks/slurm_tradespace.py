"""The trade space through a real Slurm cluster (sbatch) beside the same run on the local executor.

    python benchmarks/slurm_tradespace.py [--wings C] [--capacities 800 1200] [--out FILE]

Needs a running Slurm (``bash .ci/slurm/setup.sh``) and snakemake-executor-plugin-slurm in a venv of
its own (``--slurm-python``, default ``.venv-slurm/bin/python``; the project's venv stays without
it, so that local runs do not load it); run by ``.ci/slurm/run.sh`` (which `.ci/run` calls when
``FWAV_SLURM=1``). In a temporary copy of the
workflow with the shipped discharge, dynamometer and geartrain logs, the fits run once locally;
then two copies of that project build the cycle tables, every trade-space case and the collected
trade space, one with ``--profile profiles/default`` (local, 2 cores) and one with
``--profile profiles/slurm``. Prints the jobs each ran (and the Slurm job ids with their final
state from ``scontrol``), both wall times and whether every result file is identical after
dropping timestamps. Exit status 1 when results differ or no job went through sbatch.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

import reduced_project as rp  # noqa: E402

FITS = ["results/params/servo.json", "results/params/geartrain.json", "results/params/battery.json"]
TRADESPACE = ["results/sim/tradespace.csv", "results/sim/table2_initial_conditions.csv"]


def _config(wings: list[str], capacities: list[int]) -> str:
    base = rp.REDUCED_CONFIG.splitlines()
    out = [
        f"  tradespace: {{wings: [{', '.join(wings)}], "
        f"capacities_mAh: [{', '.join(map(str, capacities))}],"
        " objectives: [max_lift, endurance]}"
        if line.strip().startswith("tradespace:")
        else line
        for line in base
    ]
    return "\n".join(out) + "\n"


def _snakemake(
    proj: Path, profile: str, targets: list[str], log: Path, python: str | None = None
) -> tuple[float, str]:
    """Run snakemake with a profile (``python``: run it as ``python -m snakemake``)."""
    cmd = [
        *([python, "-m", "snakemake"] if python else [rp.SNAKEMAKE]),
        "--profile",
        f"profiles/{profile}",
        "--configfile",
        rp.REDUCED_FILE,
        "--",
        *targets,
    ]
    t0 = time.monotonic()
    res = subprocess.run(cmd, cwd=proj, capture_output=True, text=True, env=rp.env(), timeout=7200)
    wall = time.monotonic() - t0
    out = res.stdout + res.stderr
    log.write_text(f"$ {' '.join(cmd)}\n{out}")
    if res.returncode != 0:
        raise SystemExit(
            f"{profile} run failed (exit {res.returncode}); its output: {log}\n{out[-3000:]}"
        )
    return wall, out


def _slurm_states(job_ids: list[str]) -> dict[str, str]:
    states = {}
    for jid in job_ids:
        res = subprocess.run(["scontrol", "show", "job", jid], capture_output=True, text=True)
        m = re.search(r"JobState=(\S+)", res.stdout)
        states[jid] = m.group(1) if m else "unknown (" + (res.stderr.strip() or "no record") + ")"
    return states


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wings", nargs="+", default=["C"])  # 4 cases: a few minutes
    ap.add_argument("--capacities", nargs="+", type=int, default=[800, 1200])
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks/results/slurm_tradespace.txt")
    ap.add_argument("--keep", action="store_true", help="keep the temporary projects")
    ap.add_argument(
        "--slurm-python",
        default=str(REPO / ".venv-slurm/bin/python"),
        help="Python of the venv that holds snakemake-executor-plugin-slurm (.ci/slurm/run.sh)",
    )
    args = ap.parse_args(argv)
    if shutil.which("sbatch") is None:
        raise SystemExit("sbatch not found: run `bash .ci/slurm/setup.sh` first")
    # absolute(), not resolve(): a venv's python is a link to the base interpreter
    slurm_python = str(Path(args.slurm_python).absolute())
    if not Path(slurm_python).exists():
        raise SystemExit(f"{args.slurm_python} not found: run `bash .ci/slurm/run.sh`")

    tmp = Path(tempfile.mkdtemp(prefix="fwav-slurm-"))
    lines: list[str] = []

    def say(text: str = "") -> None:
        print(text, flush=True)
        lines.append(text)

    base = rp.make(tmp, "base")
    (base / rp.REDUCED_FILE).write_text(_config(args.wings, args.capacities))
    n_cases = len(args.wings) * len(args.capacities) * 2
    say(
        f"trade space: wings {' '.join(args.wings)} x capacities "
        f"{' '.join(map(str, args.capacities))} mAh "
        f"x 2 objectives = {n_cases} cases (reduced trim box, 84-node surrogate grid: "
        "tests/reduced_project.py)"
    )
    wall_fits, _ = _snakemake(base, "default", FITS, tmp / "fits.log")
    say(f"fits (local, once, shared by both runs): {wall_fits:.1f} s")
    local, slurm = tmp / "local", tmp / "slurm"
    shutil.copytree(base, local, symlinks=True)
    shutil.copytree(base, slurm, symlinks=True)

    wall_local, out_local = _snakemake(local, "default", TRADESPACE, tmp / "local.log")
    n_local = len(re.findall(r"Finished jobid", out_local))
    wall_slurm, out_slurm = _snakemake(
        slurm, "slurm", TRADESPACE, tmp / "slurm.log", python=slurm_python
    )
    job_ids = re.findall(r"submitted with SLURM jobid (\d+)", out_slurm)
    if not job_ids:
        job_ids = re.findall(r"SLURM jobid (\d+)", out_slurm)
    states = _slurm_states(job_ids)

    say(f"local executor (profiles/default, 2 cores): {n_local} jobs, wall {wall_local:.1f} s")
    say(f"slurm executor (profiles/slurm, sbatch):    {len(job_ids)} jobs, wall {wall_slurm:.1f} s")
    by_state: dict[str, int] = {}
    for s in states.values():
        by_state[s] = by_state.get(s, 0) + 1
    say(
        "slurm job states (scontrol): " + ", ".join(f"{k} {v}" for k, v in sorted(by_state.items()))
    )
    # the rule of each submission, from its log folder .snakemake/slurm_logs/rule_<name>/
    rules = re.findall(r"SLURM jobid \d+ \(log: \S*?slurm_logs/rule_([^/\s]+)/", out_slurm)
    say("rules submitted: " + ", ".join(f"{r} {rules.count(r)}" for r in sorted(set(rules))))
    say("first submissions as logged by snakemake:")
    for line in [ln for ln in out_slurm.splitlines() if "SLURM jobid" in ln][:3]:
        say("    " + re.sub(r"\(log: .*/(\.snakemake/slurm_logs/.*)\)", r"(log: \1)", line.strip()))

    d_local = {k: v for k, v in rp.digests(local, ("results/sim",)).items()}
    d_slurm = {k: v for k, v in rp.digests(slurm, ("results/sim",)).items()}
    differ = sorted(k for k in d_local.keys() | d_slurm.keys() if d_local.get(k) != d_slurm.get(k))
    say(
        f"results/sim files compared (timestamps dropped): {len(d_local)} local, "
        f"{len(d_slurm)} slurm; "
        f"{'all identical' if not differ else f'{len(differ)} differ: ' + ', '.join(differ[:10])}"
    )
    say(
        f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[1]:.1f} (5 min) at the end"
    )
    say(
        f"slurm {os.popen('sinfo -V').read().strip()}; "
        f"plugin {_version('snakemake-executor-plugin-slurm', slurm_python)} (in its own venv; "
        f"the project's venv: {_version('snakemake-executor-plugin-slurm')}), "
        f"snakemake {_version('snakemake')}"
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print(f"written {args.out}")
    if not args.keep:
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        print(f"projects kept in {tmp}")
    ok = bool(job_ids) and not differ and all(s == "COMPLETED" for s in states.values())
    return 0 if ok else 1


def _version(dist: str, python: str | None = None) -> str:
    """Version of ``dist`` in this interpreter, or in ``python``'s environment."""
    code = (
        "from importlib.metadata import PackageNotFoundError, version\n"
        f"try:\n    print(version({dist!r}))\n"
        "except PackageNotFoundError:\n    print('not installed')"
    )
    res = subprocess.run([python or sys.executable, "-c", code], capture_output=True, text=True)
    return res.stdout.strip() or "unknown"


if __name__ == "__main__":
    sys.exit(main())
