"""The reduced temporary project shared by the slow workflow tests (determinism, interrupted runs,
the Slurm benchmark). Not collected.

The shipped synthetic discharge, dynamometer and geartrain logs (so the servo, geartrain and
battery fits run), no drive-line or flight logs, and a trade space of wing C at two capacities for
one objective (2 cases) on the tests' reduced trim box and 84-node surrogate grid
(``simulation.trim.REDUCED_TRIM``, ``REDUCED_SURROGATE``), with two Strouhal targets and one bench
capacity. The overrides are a ``--configfile`` that Snakemake deep-merges over the shipped config
(config/mission.yaml), so rule names and every other setting stay the shipped ones. The reference
run is built once per test session (:func:`run_once`, shared by the pytest-xdist workers).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))

#: Overrides (``--configfile``, deep-merged over config/mission.yaml) that shrink the vehicle stage
#: to 2 trade-space cases instead of 120 (the trim box, search and surrogate grid those of the
#: tests' vehicle context, tests/conftest.py).
REDUCED_CONFIG = """\
mission:
  tradespace: {wings: [C], capacities_mAh: [800, 900], objectives: [max_lift]}
  strouhal_sweep: {targets: {lo: 0.34, hi: 0.36, n: 2}}
  bench: {capacities_mAh: [850]}
  trim:   # the tests' reduced box and search (simulation.trim.REDUCED_TRIM)
    airspeed_m_s: {lo: 4.0, hi: 10.0}
    body_angle_rad: {lo: 0.2, hi: 0.5}
    flap_frequency_Hz: {lo: 4.0, hi: 6.0}
    amplitude_rad: {lo: 0.3, hi: 0.436}
    search:
      starts: {body_angle_rad: 2, flap_frequency_Hz: 2, amplitude_rad: 2}
      airspeed_scan: 7
      n_starts: 2
  surrogate:   # the tests' 84-node stand-in grid (simulation.trim.REDUCED_SURROGATE), 320 shipped
    nodes: {airspeed_m_s: 7, body_angle_rad: 2, flap_frequency_Hz: 3, amplitude_rad: 2}
    method: linear
    frequency_power: 1.0
    correct: false
uncertainty:   # one propagation job (1 wing-and-servo x 2 battery draws on the wing's expanded
  # table: its 2 step tables of 84 cycles, no cycle solve per draw); the attribution off (its cost)
  propagation: {draws_wing: 0, wing_with_servo: true, draws_servo: 1, draws_battery: 2}
  attribution: {enabled: false}
"""
REDUCED_FILE = "reduced.yaml"
#: Targets of the reduced run: everything (fits, trade space, report with its tables);
#: ``FWAV_REDUCED_TARGETS`` (space-separated) narrows them for a quicker local check.
TARGETS = os.environ.get("FWAV_REDUCED_TARGETS", "all").split()
#: Numerical libraries run single-threaded in the tests, as in the profile (results independent
#: of the machine's core count).
THREADS_ENV = {
    k: "1"
    for k in (
        "OMP_NUM_THREADS",
        "OPENBLAS_NUM_THREADS",
        "MKL_NUM_THREADS",
        "NUMEXPR_NUM_THREADS",
        "VECLIB_MAXIMUM_THREADS",
    )
}

# Keys whose value is a wall-clock time, a measured duration of the computation or the machine,
# dropped before comparing. Exact names only: data fields such as time_s, duration_s or
# time_to_cutoff_model_s must still compare.
_VOLATILE_KEYS = frozenset(
    {
        "created",
        "timestamp",
        "generated",
        "generated_at",
        "started",
        "finished",
        "date",
        "wall_time_s",
        "elapsed_s",
        "runtime_s",
        "cpu_time_s",
        "host",
        "hostname",
    }
)
_ISO_TIME = re.compile(r"\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}:\d{2}(\.\d+)?(Z|[+-]\d{2}:?\d{2})?")


def make(
    tmp_path: Path,
    name: str = "proj",
    *,
    kinds=("discharge", "dynamometer", "geartrain_sweep"),
    discharge_glob: str = "example-*",
) -> Path:
    """Copy the workflow, config and the chosen shipped logs into ``tmp_path/name``."""
    proj = tmp_path / name
    proj.mkdir(parents=True)
    shutil.copy(REPO / "Snakefile", proj / "Snakefile")
    for folder in ("workflow", "config", "profiles"):
        shutil.copytree(REPO / folder, proj / folder)
    for kind in kinds:
        dest = proj / "raw_data" / kind
        dest.mkdir(parents=True)
        pattern = discharge_glob if kind == "discharge" else "*"
        for src in sorted((REPO / "raw_data" / kind).glob(pattern)):
            if src.suffix in (".csv", ".yaml"):
                shutil.copy(src, dest / src.name)
    (proj / REDUCED_FILE).write_text(REDUCED_CONFIG)
    return proj


def env() -> dict[str, str]:
    e = dict(os.environ, MPLBACKEND="Agg", PYTHONHASHSEED="0", **THREADS_ENV)
    e.pop("PYTEST_XDIST_WORKER", None)
    return e


def command(*args: str, cores: int = 2, targets=None) -> list[str]:
    """The snakemake command line of the reduced run (``args`` before the overrides)."""
    return [
        SNAKEMAKE,
        "--cores",
        str(cores),
        "--keep-going",
        "--rerun-incomplete",
        *args,
        "--configfile",
        REDUCED_FILE,
        "--",
        *(TARGETS if targets is None else targets),
    ]


def run(proj: Path, *args: str, timeout: float = 1800) -> subprocess.CompletedProcess:
    """Run the reduced workflow to completion (extra snakemake ``args`` before the targets)."""
    return subprocess.run(
        command(*args), cwd=proj, capture_output=True, text=True, timeout=timeout, env=env()
    )


def start(proj: Path, log: Path) -> subprocess.Popen:
    """Start the reduced workflow in the background (own process group), output to ``log``."""
    with log.open("w") as fh:  # the child keeps its own copy of the descriptor
        return subprocess.Popen(
            command(),
            cwd=proj,
            stdout=fh,
            stderr=subprocess.STDOUT,
            env=env(),
            start_new_session=True,
        )


def kill_when(proc: subprocess.Popen, proj: Path, ready, timeout: float = 1200) -> float:
    """SIGKILL snakemake and its jobs (the whole process group) once ``ready(proj)`` holds.

    Returns the seconds waited. Raises AssertionError when the run ends first or times out.
    """
    t0 = time.monotonic()
    while not ready(proj):
        if proc.poll() is not None:
            raise AssertionError(f"the run ended (exit {proc.returncode}) before the kill point")
        if time.monotonic() - t0 > timeout:
            os.killpg(proc.pid, signal.SIGKILL)
            raise AssertionError("the kill point was not reached in time")
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    return time.monotonic() - t0


def _normalise_json(value):
    if isinstance(value, dict):
        return {
            k: ("<dropped>" if k in _VOLATILE_KEYS else _normalise_json(v))
            for k, v in sorted(value.items())
        }
    if isinstance(value, list):
        return [_normalise_json(v) for v in value]
    if isinstance(value, str):
        return _ISO_TIME.sub("<time>", value)
    return value


def normalised(path: Path, root: Path | None = None) -> bytes:
    """A results file's bytes after dropping timestamps and figure metadata.

    JSON: the keys of :data:`_VOLATILE_KEYS` are dropped, ISO timestamps in strings replaced.
    CSV/TSV/HTML/text: ISO timestamps replaced. PNG: the pixel data only (text chunks,
    which hold matplotlib's Software/CreationDate, dropped). Parquet: the table's values. The
    project folder ``root``, where a file names it, becomes ``<proj>``.
    """
    data = path.read_bytes()
    if root is not None and path.suffix.lower() not in (".png", ".parquet", ".npz"):
        data = data.replace(str(root.resolve()).encode(), b"<proj>").replace(
            str(root).encode(), b"<proj>"
        )
    suffix = path.suffix.lower()
    if suffix == ".json":
        try:
            return json.dumps(_normalise_json(json.loads(data)), sort_keys=True).encode()
        except json.JSONDecodeError:
            pass
    if suffix == ".png":
        return _png_pixels(data)
    if suffix == ".parquet":
        import pandas as pd

        return pd.read_parquet(path).to_csv(index=False).encode()
    if suffix == ".npz":
        import numpy as np

        with np.load(path, allow_pickle=False) as z:
            return b"".join(k.encode() + z[k].tobytes() for k in sorted(z.files))
    if suffix in (".svg", ".pdf"):
        data = re.sub(rb"<dc:date>.*?</dc:date>|/CreationDate \(.*?\)", b"", data)
    return _ISO_TIME.sub("<time>", data.decode("utf-8", errors="replace")).encode()


def _png_pixels(data: bytes) -> bytes:
    """The IHDR and IDAT chunks of a PNG (pixels); tEXt/iTXt/zTXt/tIME chunks are metadata."""
    out, pos = [], 8
    while pos + 8 <= len(data):
        length = int.from_bytes(data[pos : pos + 4], "big")
        ctype = data[pos + 4 : pos + 8]
        if ctype in (b"IHDR", b"IDAT", b"PLTE", b"IEND"):
            out.append(data[pos + 4 : pos + 8 + length])
        pos += 12 + length
    return b"".join(out)


def digests(proj: Path, folders=("results", "reports")) -> dict[str, str]:
    """Normalised sha256 of every file under ``results/`` and ``reports/`` of a project."""
    out = {}
    for folder in folders:
        base = proj / folder
        if not base.exists():
            continue
        for p in sorted(base.rglob("*")):
            if p.is_file() and not p.name.startswith("."):
                out[p.relative_to(proj).as_posix()] = hashlib.sha256(
                    normalised(p, proj)
                ).hexdigest()
    return out


def raw_digests(proj: Path) -> dict[str, str]:
    return {
        p.relative_to(proj).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted((proj / "raw_data").rglob("*"))
        if p.is_file()
    }


def run_once(tmp_path_factory, name: str, build) -> tuple[Path, dict]:
    """Run ``build(folder) -> dict`` once per test session, even across pytest-xdist workers.

    Under xdist every worker would otherwise build a module fixture again (a whole workflow run):
    the first one to take the lock builds into a folder shared by the session's workers, the
    others wait and read its JSON result.
    """
    import fcntl

    run_uid = os.environ.get("PYTEST_XDIST_TESTRUNUID")
    base = tmp_path_factory.getbasetemp()
    shared = (base.parent / f"shared-{run_uid}" if run_uid else base / "shared") / name
    shared.mkdir(parents=True, exist_ok=True)
    done = shared / "done.json"
    with open(shared.with_suffix(".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if not done.exists():
                result = build(shared)
                done.write_text(json.dumps(result))
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    return shared, json.loads(done.read_text())
