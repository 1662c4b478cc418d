"""Scale of the workflow: DAG build time at 20, 320 and 500 logs, and optionally a full run.

Generates a lab in a temporary project: copies of the shipped example logs under new names (mixed
kinds: dynamometer, geartrain sweep, drive-line sweep, discharge, flight, in the shipped
proportions), 5 % of them defective (text in a numeric column, a truncated sidecar, a one-line
stub), and times ``snakemake -n`` (parse + DAG + dry-run job list) on it.

    .venv/bin/python benchmarks/bench_scale.py                  # DAG build at 20/320/500 logs
    .venv/bin/python benchmarks/bench_scale.py --sizes 20 --noop  # + dry run with nothing to do
    .venv/bin/python benchmarks/bench_scale.py --sizes 500 --run  # + end-to-end run (long)
    .venv/bin/python benchmarks/bench_scale.py --startup --sizes   # per-job start-up only

``--run --reduced-tradespace`` runs it with the slow tests' reduced trade space
(tests/reduced_project.py: two trade-space cases instead of 120), so that the run measures the
per-log stages.

``--noop`` first marks every output up to date (:func:`mark_done`) and then times a dry run
with nothing to do. ``--startup`` prints the CPU time a workflow job spends before its own
work (Python, Snakemake's script preamble, the package's entry module) per entry module, and one
whole ingest of a shipped CSV log. ``--run`` runs the whole workflow (``--cores 2``) and prints
its wall and CPU time, jobs per second, the peak resident memory of the whole process tree
(sampled) and of its largest process (``ru_maxrss``), and the inventory's statuses; when
Snakemake exits non-zero it also prints the lines of its log that say why (job errors, an
exception in Snakemake, a signal, a lock) and keeps the whole log as
``benchmarks/results/scale_run<n>.log``. ``--run`` and ``--startup`` first compile the package's
bytecode, as ``make run`` does, so that the jobs do not each compile the modules they import.

Batching the per-log jobs with Snakemake job groups (``group:`` / ``--group-components``) does
not help a local run: Snakemake 9 ignores group definitions in local execution ("Group jobs:
inactive (local execution)", snakemake/workflow.py; only pipe and service groups form there),
and even on a cluster each job of a group still runs its own script process, so the per-job
start-up (mostly importing pandas, see ``--startup``) stays.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
KINDS = ("dynamometer", "geartrain_sweep", "driveline_sweep", "discharge", "flight")


def _sources() -> dict[str, list[tuple[Path, Path | None]]]:
    out: dict[str, list[tuple[Path, Path | None]]] = {}
    for kind in KINDS:
        logs = sorted(
            p
            for p in (REPO / "raw_data" / kind).iterdir()
            if p.suffix in (".csv", ".tlog", ".bin", ".BIN", ".mcap")
        )
        out[kind] = [
            (p, p.with_suffix(".yaml") if p.with_suffix(".yaml").is_file() else None) for p in logs
        ]
    return out


def make_project(root: Path, n_logs: int, defective: float = 0.05, source: Path = REPO) -> Path:
    """A project under ``root`` with ``n_logs`` logs (copies of the shipped ones), some bad.

    ``source``: where the Snakefile, workflow/, config/ and profiles/ are copied from (default
    this checkout; e.g. an exported older revision, to compare)."""
    proj = root / f"lab{n_logs}"
    proj.mkdir(parents=True)
    shutil.copy(source / "Snakefile", proj / "Snakefile")
    for d in ("workflow", "config", "profiles"):
        shutil.copytree(source / d, proj / d)
    src = _sources()
    # interleaved in the shipped proportions, so a small lab holds every kind
    pool = sorted(
        ((k, log, side) for k in KINDS for log, side in src[k]),
        key=lambda e: ([x[0] for x in src[e[0]]].index(e[1]) + 0.5) / len(src[e[0]]),
    )
    n_bad = int(round(defective * n_logs))
    for i in range(n_logs):
        kind, log, side = pool[i % len(pool)]
        folder = proj / "raw_data" / kind
        folder.mkdir(parents=True, exist_ok=True)
        name = f"{log.stem}_n{i:04d}"
        dst = folder / f"{name}{log.suffix}"
        if i < n_bad:
            flavour = i % 3
            if flavour == 0 and log.suffix == ".csv":
                dst.write_text(log.read_text().replace("\n", "\n1.0,n/a,oops\n", 1))
            elif flavour == 1:
                dst.write_bytes(log.read_bytes()[:200])
            else:
                dst.write_bytes(log.read_bytes())
                (folder / f"{name}.yaml").write_text("kind: " + kind + "\nnotes: [unclosed\n")
                continue
        else:
            try:
                os.link(log, dst)  # a hard link: a real file inside raw_data/, no copy
            except OSError:
                shutil.copy(log, dst)
        if side is not None:
            (folder / f"{name}.yaml").write_text(side.read_text())
    return proj


CPU = {"last": 0.0}


def _snakemake(proj: Path, *args: str) -> tuple[float, subprocess.CompletedProcess]:
    """Run snakemake; return its wall time [s] (CPU time, user + system, in ``CPU["last"]``)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run(
        [SNAKEMAKE, "--cores", "2", *args], cwd=proj, capture_output=True, text=True
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    CPU["last"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, res


def mark_done(proj: Path) -> None:
    """Create every missing output listed by ``snakemake --summary`` (empty), then order their
    times with ``snakemake --touch``: the state of a finished run, without running it."""
    _, res = _snakemake(proj, "--summary")
    lines = res.stdout.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("output_file"))
    for line in lines[start + 1 :]:
        fields = line.split("\t")
        if len(fields) < 5 or fields[4] != "missing":
            continue
        out = proj / fields[0]
        if fields[2] == "fit_figures":
            out.mkdir(parents=True, exist_ok=True)
        else:
            out.parent.mkdir(parents=True, exist_ok=True)
            out.touch()
    _snakemake(proj, "--touch", "--quiet", "all")


def _least(proj: Path, repeat: int, *args: str) -> tuple[float, float, subprocess.CompletedProcess]:
    """Run snakemake ``repeat`` times; wall and CPU time [s] of the run of least CPU time (on a
    shared machine CPU time still varies by tens of percent between identical runs)."""
    best = None
    for _ in range(max(1, repeat)):
        dt, res = _snakemake(proj, *args)
        if best is None or CPU["last"] < best[1]:
            best = (dt, CPU["last"], res)
    return best


def _floor(root: Path) -> tuple[float, float]:
    """Wall and CPU time [s] of ``snakemake -n`` on a one-rule Snakefile with nothing to do."""
    proj = root / "floor"
    proj.mkdir()
    (proj / "Snakefile").write_text('rule a:\n    output: "a"\n    shell: "touch a"\n')
    (proj / "a").touch()
    dt, cpu, _res = _least(proj, 3, "-n", "--quiet", "rules")
    return dt, cpu


def _floor_with_params(root: Path) -> tuple[float, float]:
    """The same after the rule, now with a ``params:`` entry, really ran: a dry run of a finished
    workflow checks each job's recorded params, and Snakemake imports pandas for that check
    whenever pandas is installed (as it is here)."""
    proj = root / "floor_params"
    proj.mkdir()
    (proj / "Snakefile").write_text(
        'rule a:\n    output: "a"\n    params: x=1\n    shell: "touch a"\n'
    )
    _snakemake(proj)
    dt, cpu, _res = _least(proj, 3, "-n", "--quiet", "rules")
    return dt, cpu


#: Workflow entry modules (workflow/scripts/ imports one each) and the rules that use them.
ENTRY_MODULES = {
    "fwav_ident.pipeline.ingest": "ingest (one job per log)",
    "fwav_ident.pipeline.fit": "fit_runs_*, fit_group_*, fit_figures, fit_select",
    "fwav_ident.pipeline.wing": "fit_wing_*",
    "fwav_ident.pipeline.flight": "flight_*",
    "fwav_ident.pipeline.flight_wing": "flight_calibrate_wing_* (a flown wing without bench logs)",
    "fwav_ident.pipeline.vehicle": "vehicle_*",
    "fwav_ident.pipeline.driveline": "driveline_*",
    "fwav_ident.pipeline.uncertainty": "uncertainty_*",
    "fwav_ident.pipeline.validate": "validate_*",
    "fwav_ident.pipeline.report": "report",
}


def compile_bytecode() -> None:
    """Compile the package's sources ahead, as ``make run`` does (Makefile, BYTECODE): with
    PYTHONDONTWRITEBYTECODE set nothing caches an editable package's bytecode, and every job would
    compile the modules it imports again."""
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(REPO / "src")], check=True,
                   stdout=subprocess.DEVNULL)


def _cpu_of(code: str, repeat: int = 3) -> float:
    """Least CPU time [s] (user + system) of a fresh ``python -c code`` over ``repeat`` runs."""
    best = float("inf")
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run([sys.executable, "-c", code], cwd=REPO, check=True, capture_output=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        best = min(best, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime))
    return best


def startup() -> None:
    """Print the start-up CPU time of a workflow job per entry module, and one CSV ingest."""
    print(f"{'CPU s':>7}  job start-up (least of 3; PYTHONDONTWRITEBYTECODE="
          f"{os.environ.get('PYTHONDONTWRITEBYTECODE', '')!r})")
    print(f"{_cpu_of('pass'):>7.2f}  bare Python")
    print(f"{_cpu_of('import snakemake.script'):>7.2f}  + Snakemake's script preamble")
    for mod, rules in ENTRY_MODULES.items():
        print(f"{_cpu_of(f'import snakemake.script, {mod}'):>7.2f}  + {mod} ({rules})")
    log = "raw_data/discharge/example-turnigy-2s-370_flap-2.0A.csv"
    with tempfile.TemporaryDirectory() as tmp:
        code = ("import snakemake.script, yaml\n"
                "from fwav_ident.pipeline.ingest import ingest_log\n"
                "qc = yaml.safe_load(open('config/config.yaml'))['qc']\n"
                f"ingest_log({log!r}, 'discharge', 'x', {{}}, {tmp + '/t.parquet'!r}, "
                f"{tmp + '/q.json'!r}, limits=qc)\n")
        print(f"{_cpu_of(code):>7.2f}  one whole ingest job's Python work ({log})")


def _jobs(res: subprocess.CompletedProcess) -> int:
    m = re.search(r"^total\s+(\d+)", res.stdout + res.stderr, re.M)
    return int(m.group(1)) if m else 0


def _tree_rss(proc) -> int:
    """Resident memory [bytes] of a process and all its descendants (0 when it has ended)."""
    import psutil

    try:
        procs = [proc, *proc.children(recursive=True)]
    except psutil.Error:
        return 0
    total = 0
    for p in procs:
        try:
            total += p.memory_info().rss
        except psutil.Error:
            pass
    return total


def _full_run(proj: Path, n: int, reduced: bool) -> None:
    """Run the whole workflow (``--cores 2 --keep-going``); print wall and CPU time, jobs per
    second, the peak resident memory of the whole process tree (sampled every 0.5 s) and of the
    largest single process (``ru_maxrss``)."""
    import psutil

    for p in (proj / "results", proj / "reports"):
        shutil.rmtree(p, ignore_errors=True)
    extra: list[str] = []
    if reduced:
        sys.path.insert(0, str(REPO / "tests"))
        import reduced_project as rp

        (proj / rp.REDUCED_FILE).write_text(rp.REDUCED_CONFIG)
        extra = ["--configfile", rp.REDUCED_FILE]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    log = proj / "run.log"
    with open(log, "w") as out:
        sm = subprocess.Popen(
            [SNAKEMAKE, "--cores", "2", "--keep-going", *extra], cwd=proj, stdout=out,
            stderr=subprocess.STDOUT,
        )
        watched = psutil.Process(sm.pid)
        peak_tree = 0
        while sm.poll() is None:
            peak_tree = max(peak_tree, _tree_rss(watched))
            time.sleep(0.5)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    text = log.read_text(errors="replace")
    done = len(re.findall(r"^Finished jobid", text, re.M))
    failed = len(re.findall(r"^Error in (rule|group) ", text, re.M))
    inv = proj / "results" / "qc" / "inventory.tsv"
    statuses: dict[str, int] = {}
    if inv.is_file():
        lines = inv.read_text(encoding="utf-8").splitlines()
        col = lines[0].split("\t").index("status")
        for line in lines[1:]:
            st = line.split("\t")[col]
            statuses[st] = statuses.get(st, 0) + 1
    print(
        f"{n:>6} full run{' (reduced trade space, tests/reduced_project.py)' if reduced else ''}: "
        f"{wall:.1f} s wall, {cpu:.0f} s CPU, exit {sm.returncode}, {done} jobs finished, "
        f"{failed} failed, {done / wall:.2f} jobs/s; peak memory of the process tree "
        f"{peak_tree / 2**20:.0f} MiB, of one process {after.ru_maxrss / 1024:.0f} MiB; "
        f"inventory: " + ", ".join(f"{k} {v}" for k, v in sorted(statuses.items()))
    )
    if sm.returncode != 0:
        _why_it_failed(text, log, n)


#: Lines of Snakemake's log that say why a run stopped (job errors, an exception in Snakemake
#: itself, a signal, a lock).
_FAILURE_LINES = re.compile(
    r"^(Error in (rule|group) .*|.*(Error|Exception)\b.*|Traceback .*|Terminating processes.*|"
    r"Will exit after.*|Exiting because.*|.*[Kk]illed.*|.*LockException.*|.*Directory cannot be "
    r"locked.*|Shutting down.*|.*Too many open files.*|.*No space left.*)$", re.M)


def _why_it_failed(text: str, log: Path, n: int) -> None:
    """Print the lines of a failed run's log that say why, and keep the whole log under
    benchmarks/results/ (the temporary project is deleted)."""
    lines = [m.group(0) for m in _FAILURE_LINES.finditer(text)]
    kept = REPO / "benchmarks" / "results" / f"scale_run{n}.log"
    kept.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy(log, kept)
    print(f"       why (the {min(len(lines), 20)} last of {len(lines)} such lines of Snakemake's "
          f"log, kept whole in {kept.relative_to(REPO)}):")
    for line in lines[-20:] or text.splitlines()[-20:]:
        print(f"         {line[:300]}")


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--sizes", type=int, nargs="*", default=[20, 320, 500])
    ap.add_argument("--noop", action="store_true", help="also time a dry run with nothing to do")
    ap.add_argument("--run", action="store_true", help="also run the workflow end to end (long)")
    ap.add_argument("--reduced-tradespace", action="store_true",
                    help="--run with the slow tests' reduced trade space "
                    "(tests/reduced_project.py)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary projects")
    ap.add_argument("--startup", action="store_true", help="also print per-job start-up CPU time")
    ap.add_argument("--source", type=Path, default=REPO,
                    help="folder with the Snakefile, workflow/, config/, profiles/ to time "
                    "(default this checkout)")
    ap.add_argument("--floor", action="store_true",
                    help="print Snakemake's own floors even with no --sizes")
    ap.add_argument("--repeat", type=int, default=3, help="dry runs per figure (least CPU kept)")
    args = ap.parse_args()
    if args.startup or args.run:
        compile_bytecode()
    if args.startup:
        startup()
    if not args.sizes and not args.floor:
        return
    root = Path(tempfile.mkdtemp(prefix="fwav-scale-"))
    try:
        print(
            f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs "
            "(wall time grows with it; "
            "CPU time is the cost of the run itself)"
        )
        floor = _floor(root)
        print(
            f"Snakemake's own start-up (one-rule Snakefile, snakemake -n): {floor[0]:.2f} s wall, "
            f"{floor[1]:.2f} s CPU: the least any dry run costs"
        )
        floor_noop = _floor_with_params(root)
        print(
            f"the same after its job, with params, ran (Snakemake's params check imports pandas): "
            f"{floor_noop[0]:.2f} s wall, {floor_noop[1]:.2f} s CPU: the least a no-op dry run "
            "costs"
        )
        print(
            f"{'logs':>6} {'wall s':>8} {'CPU s':>7} {'jobs':>6}"
            "  (snakemake -n: parse + DAG + job list)"
        )
        for n in args.sizes:
            proj = make_project(root, n, source=args.source)
            dt, cpu, res = _least(proj, args.repeat, "-n", "--quiet", "rules")
            if res.returncode != 0:
                print(res.stderr[-2000:])
                raise SystemExit(f"dry run failed at {n} logs")
            _, full = _snakemake(proj, "-n")
            print(f"{n:>6} {dt:>8.2f} {cpu:>7.2f} {_jobs(full):>6}")
            if args.noop:
                mark_done(proj)
                dt2, cpu2, res2 = _least(proj, args.repeat, "-n", "--quiet", "rules")
                print(
                    f"{n:>6} {dt2:>8.2f} {cpu2:>7.2f} {'-':>6}  (nothing to do; "
                    f"exit {res2.returncode}; Snakemake's floor {floor_noop[1]:.2f} s CPU of it, "
                    f"the workflow's parse + DAG {cpu2 - floor_noop[1]:.2f} s)"
                )
            if args.run:
                _full_run(proj, n, args.reduced_tradespace)
    finally:
        if args.keep:
            print(f"projects kept in {root}")
        else:
            shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
