"""Coverage-guided fuzzing (atheris, libFuzzer) of every reader, for a bounded time.

    python tests/fuzz/fuzz.py --total 50               # every target, 50 s in all (what CI runs)
    python tests/fuzz/fuzz.py --seconds 600 csv tlog   # 600 s per target (`make fuzz`)

Each target (tests/fuzz_harness.py ``TARGETS``) runs in its own process, seeded from the shipped
logs (raw_data/) and the real ones (tests/data/realdata/), under the reader contract: only
``LogRejected`` with a message may escape, no input may take longer than the time budget, and
memory stays within 300 MB + 20 x the input size above the process's own footprint. A violation is
saved under tests/artifacts/fuzz/<target>/ with its signature; fuzzing goes on.

The time given to a target is its wall time, start-up (imports, instrumentation) included, so
``--total`` bounds the whole run. The exit status is 1 when a violation turns up whose signature
is not in :data:`KNOWN`. Prints executions, executions per second and violations per target.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
TESTS = HERE.parent
sys.path.insert(0, str(TESTS))

ARTIFACTS = TESTS / "artifacts" / "fuzz"
MAX_LEN = 1 << 17  # 128 kB inputs: the seeds are heads of the logs

#: Violation signatures (target, exception type) accepted without failing the run. Empty: every
#: shape found so far is fixed and pinned as a regression test in tests/test_fuzz_regressions.py;
#: a shape found later and not yet fixed is added here with its strict-xfail regression test.
KNOWN: set[tuple[str, str]] = set()


_FLIGHT = {"tlog", "bin", "mcap"}
_SIDECAR = ["yaml", "fwav_ident.io.sidecar"]
#: Modules each target exercises, imported under instrumentation.
_MODULES = {
    "csv": [*_SIDECAR, "fwav_ident.io.csvlog"],
    "csv_sidecar": [*_SIDECAR, "fwav_ident.io.csvlog"],
    "sidecar": _SIDECAR,
    "tlog": ["fwav_ident.io.mavlink"],
    "bin": ["pymavlink.DFReader", "fwav_ident.io.dataflash"],
    "mcap": ["fwav_ident.io.mcap_reader"],
    "run_id": ["fwav_ident.pipeline.discover"],
}


def _signature(target: str, exc: BaseException) -> tuple[str, str, str]:
    """(target, exception type, innermost project or library frame) of a violation's cause."""
    cause = exc.__cause__ or exc
    frames = traceback.extract_tb(cause.__traceback__)
    where = next(
        (
            f"{Path(f.filename).name}:{f.name}"
            for f in reversed(frames)
            if "fuzz_harness" not in f.filename
        ),
        "?",
    )
    kind = type(cause).__name__ if cause is not exc else "ContractViolation"
    return target, kind, where


def _child(target: str, deadline: float, out: Path) -> None:
    """Run one target under libFuzzer until the wall-clock ``deadline`` (``time.time()``), start-up
    included (libFuzzer exits the process)."""
    import importlib

    import atheris

    from fuzz_harness import (
        MEMORY_BASE_MB,
        MEMORY_PER_BYTE,
        TIME_BUDGET_S,
        peak_rss_mb,
        prepare_environment,
        seeds,
    )

    if target in _FLIGHT:
        prepare_environment()  # imports pymavlink.mavutil and its generated dialect uninstrumented
    else:
        os.environ.setdefault("MPLBACKEND", "Agg")
    with atheris.instrument_imports(
        include=["fwav_ident", "yaml", "pymavlink.DFReader", "mcap", "mcap_ros2"]
    ):
        for module in _MODULES[target]:  # only what the target calls: a short start-up
            importlib.import_module(module)
        from fuzz_harness import ContractViolation, check

    corpus = Path(tempfile.mkdtemp(prefix=f"fuzz-{target}-"))
    for k, seed in enumerate(seeds(target)):
        (corpus / f"seed{k}").write_bytes(seed[:MAX_LEN])
    scratch = Path(tempfile.mkdtemp(prefix=f"fuzz-{target}-scratch-"))
    crash_dir = ARTIFACTS / target
    seen: set[tuple[str, str, str]] = set()

    def one_input(data: bytes) -> None:
        try:
            check(target, data, scratch, budget_s=None, memory=False)
        except ContractViolation as exc:
            sig = _signature(target, exc)
            if sig in seen:
                return
            seen.add(sig)
            crash_dir.mkdir(parents=True, exist_ok=True)
            name = "crash-" + hashlib.sha256(data).hexdigest()[:16]
            (crash_dir / name).write_bytes(data)
            with out.open("a") as fh:
                fh.write(
                    json.dumps(
                        {
                            "target": target,
                            "type": sig[1],
                            "where": sig[2],
                            "message": str(exc)[:300],
                            "input": str(crash_dir / name),
                        }
                    )
                    + "\n"
                )

    rss_limit = int(peak_rss_mb() + MEMORY_BASE_MB + MEMORY_PER_BYTE * MAX_LEN / 2**20)
    seconds = deadline - time.time()
    atheris.Setup(
        [
            sys.argv[0],
            str(corpus),
            f"-max_total_time={max(int(seconds), 1)}",
            f"-timeout={int(TIME_BUDGET_S)}",
            f"-rss_limit_mb={rss_limit}",
            f"-max_len={MAX_LEN}",
            "-print_final_stats=1",
            "-close_fd_mask=1",
            f"-seed={int(os.environ.get('FUZZ_SEED', '0'))}",  # 0: libFuzzer picks one
            f"-artifact_prefix={crash_dir}/",
        ],
        one_input,
    )
    crash_dir.mkdir(parents=True, exist_ok=True)
    atheris.Fuzz()


def _run_target(target: str, seconds: float) -> dict:
    """Run the child for ``target`` (restarted after a libFuzzer timeout or out-of-memory stop)."""
    out = Path(tempfile.mkstemp(prefix=f"fuzz-{target}-", suffix=".jsonl")[1])
    deadline = time.monotonic() + seconds
    execs, stops = 0, []
    while (left := deadline - time.monotonic()) > 1:
        env = dict(os.environ, MPLBACKEND="Agg", PYTHONHASHSEED="0")
        res = subprocess.run(
            [
                sys.executable,
                __file__,
                "--child",
                target,
                "--deadline",
                f"{time.time() + left:.3f}",
                "--out",
                str(out),
            ],
            capture_output=True,
            text=True,
            env=env,
            timeout=left + 900,
        )
        m = re.findall(r"stat::number_of_executed_units:\s*(\d+)", res.stderr)
        done = re.findall(r"#(\d+)\s+(?:DONE|NEW|REDUCE|pulse|INITED)", res.stderr)
        execs += int(m[-1]) if m else (int(done[-1]) if done else 0)
        if "libFuzzer: timeout" in res.stderr:
            stops.append("timeout")
        elif "libFuzzer: out-of-memory" in res.stderr:
            stops.append("out-of-memory")
        elif res.returncode != 0 and "DONE" not in res.stderr:
            stops.append(
                f"exit {res.returncode}: " + res.stderr.strip().splitlines()[-1][:200]
                if res.stderr.strip()
                else f"exit {res.returncode}"
            )
        if "DONE" in res.stderr or res.returncode == 0:
            break
    found = [json.loads(line) for line in out.read_text().splitlines() if line.strip()]
    out.unlink()
    return {
        "target": target,
        "seconds": seconds,
        "executions": execs,
        "violations": found,
        "stops": stops,
    }


def main(argv: list[str] | None = None) -> int:
    from fuzz_harness import TARGETS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("targets", nargs="*", help=f"targets (default: all of {', '.join(TARGETS)})")
    ap.add_argument(
        "--seconds",
        type=float,
        default=float(os.environ.get("FUZZ_SECONDS", 60)),
        help="wall time per target [s] (default FUZZ_SECONDS or 60)",
    )
    ap.add_argument(
        "--total",
        type=float,
        default=float(os.environ.get("FUZZ_TOTAL", 0)) or None,
        help="wall time of the whole run [s], shared by the targets (overrides --seconds)",
    )
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--deadline", type=float, help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        _child(args.child, args.deadline, Path(args.out))
        return 0
    targets = args.targets or list(TARGETS)
    unknown = [t for t in targets if t not in TARGETS]
    if unknown:
        ap.error(f"unknown target(s) {', '.join(unknown)}; expected some of {', '.join(TARGETS)}")
    new, t0 = 0, time.monotonic()
    print(f"{'target':<12} {'seconds':>7} {'execs':>8} {'execs/s':>8}  violations")
    for k, target in enumerate(targets):
        if args.total:
            args.seconds = max((args.total - (time.monotonic() - t0)) / (len(targets) - k), 2.0)
        r = _run_target(target, args.seconds)
        sigs = [f"{v['type']} at {v['where']}" for v in r["violations"]] + r["stops"]
        unexpected = [v for v in r["violations"] if (target, v["type"]) not in KNOWN] + r["stops"]
        new += len(unexpected)
        rate = r["executions"] / max(args.seconds, 1e-9)
        print(
            f"{target:<12} {args.seconds:>7.0f} {r['executions']:>8d} {rate:>8.1f}  "
            f"{'; '.join(sigs) or 'none'}",
            flush=True,
        )
        for v in unexpected:
            if isinstance(v, dict):
                print(f"    NEW: {v['message']}\n         input saved as {v['input']}")
            else:
                print(f"    NEW: {v}")
    print(
        f"fuzz: {'no new violation' if not new else f'{new} new violation(s)'} in "
        f"{time.monotonic() - t0:.0f} s (regression tests: tests/test_fuzz_regressions.py)"
    )
    return 1 if new else 0


if __name__ == "__main__":
    sys.exit(main())
