"""The reader contract that the property tests and the fuzz targets check (not collected).

Contract (docs/data-contract.md section 5, failure policy in docs/architecture.md): whatever bytes a
log or sidecar holds, a reader either returns a :class:`fwav_ident.io.ReadResult` or raises
:class:`fwav_ident.exceptions.LogRejected` whose every problem has a one-line message and a code.
Any other exception, a call slower than :data:`TIME_BUDGET_S`, or a peak memory above
:data:`MEMORY_BASE_MB` + :data:`MEMORY_PER_BYTE` x the input size is a violation.

Each target takes ``bytes`` (what a fuzzer or a strategy produces) and a scratch folder, writes the
file(s) a lab would copy into ``raw_data/<kind>/`` and calls the reader the ingest job calls.
"""

from __future__ import annotations

import os
import resource
import signal
import sys
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent
REALDATA = TESTS / "data" / "realdata"

#: Longest a reader may take on one fuzzed input [s] (the inputs are at most a few hundred kB).
TIME_BUDGET_S = 20.0
#: Memory allowance of one call [MB], plus :data:`MEMORY_PER_BYTE` times the input size.
MEMORY_BASE_MB = 300.0
MEMORY_PER_BYTE = 20.0

#: A discharge sidecar that the shipped CSV seeds satisfy (default columns, default dialect).
DISCHARGE_SIDECAR = (
    "kind: discharge\nbattery: {type: fuzz-2s, cells_series: 2, capacity_mAh: 370}\n"
)
#: A flight sidecar with every required key.
FLIGHT_SIDECAR = "kind: flight\nvehicle: {mass_kg: 0.375}\n"
#: Separator between sidecar text and log bytes in a combined (sidecar + CSV) input.
SPLIT = b"\n%%LOG%%\n"


class ContractViolation(AssertionError):
    """A reader broke the contract: an exception other than LogRejected, a hang or too much
    memory."""


class _Hang(BaseException):
    """Raised by the alarm inside a reader that exceeded its time budget."""


@contextmanager
def time_budget(seconds: float | None):
    """Raise :class:`ContractViolation` when the body runs longer than ``seconds`` (main thread)."""
    if seconds is None:
        yield
        return

    def _alarm(signum, frame):
        raise _Hang()

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    except _Hang:
        raise ContractViolation(
            f"no answer within the time budget of {seconds:.0f} s (a hang)"
        ) from None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far [MB] (Linux reports kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _write(folder: Path, kind: str, name: str, data: bytes, sidecar: str | bytes | None) -> Path:
    d = folder / kind
    d.mkdir(parents=True, exist_ok=True)
    for old in d.iterdir():
        old.unlink()
    log = d / name
    log.write_bytes(data)
    if sidecar is not None:
        side = sidecar.encode("utf-8") if isinstance(sidecar, str) else sidecar
        log.with_suffix(".yaml").write_bytes(side)
    return log


# ------------------------------------------------------------------------------------- targets
def target_csv(data: bytes, folder: Path):
    """The bench CSV reader on fuzzed CSV bytes, with a valid discharge sidecar."""
    from fwav_ident.io.csvlog import read_csv_log
    from fwav_ident.io.sidecar import load_sidecar

    log = _write(folder, "discharge", "fz.csv", data, DISCHARGE_SIDECAR)
    meta, _used, _problems = load_sidecar(log, "discharge", {})
    return read_csv_log(log, "discharge", meta)


def target_csv_sidecar(data: bytes, folder: Path):
    """Sidecar and CSV both fuzzed: ``<sidecar>SPLIT<csv>`` (no SPLIT: the whole input is the
    CSV)."""
    from fwav_ident.io.csvlog import read_csv_log
    from fwav_ident.io.sidecar import load_sidecar

    side, sep, csv_bytes = data.partition(SPLIT)
    if not sep:
        side, csv_bytes = DISCHARGE_SIDECAR.encode(), data
    log = _write(folder, "discharge", "fz.csv", csv_bytes, side)
    meta, _used, _problems = load_sidecar(log, "discharge", {})
    return read_csv_log(log, "discharge", meta)


def target_sidecar(data: bytes, folder: Path):
    """The sidecar loader (YAML, schema, defaults) on fuzzed YAML, for every kind in turn."""
    from fwav_ident.io.sidecar import load_sidecar
    from fwav_ident.nomenclature import KINDS

    kind = KINDS[data[0] % len(KINDS)] if data else KINDS[0]
    ext = ".tlog" if kind == "flight" else ".csv"
    log = _write(folder, kind, "fz" + ext, b"", data[1:])
    return load_sidecar(log, kind, {})


def _flight(ext: str, reader_name: str) -> Callable[[bytes, Path], object]:
    def target(data: bytes, folder: Path):
        from fwav_ident.io import dataflash, mavlink, mcap_reader

        reader = {
            "read_tlog": mavlink.read_tlog,
            "read_dataflash": dataflash.read_dataflash,
            "read_mcap": mcap_reader.read_mcap,
        }[reader_name]
        log = _write(folder, "flight", "fz" + ext, data, FLIGHT_SIDECAR)
        return reader(log, signals=None)

    target.__name__ = f"target_{ext[1:]}"
    target.__doc__ = f"``{reader_name}`` on fuzzed {ext} bytes."
    return target


target_tlog = _flight(".tlog", "read_tlog")
target_bin = _flight(".bin", "read_dataflash")
target_mcap = _flight(".mcap", "read_mcap")


def target_run_id(data: bytes, folder: Path):
    """Run-id sanitising of an arbitrary file name (no file is written)."""
    from fwav_ident.pipeline.discover import run_id_for, sanitize_group

    name = data.decode("utf-8", errors="replace").replace("/", "_").replace("\x00", "_") or "x"
    out = [
        run_id_for(kind, Path(name + ext))
        for kind, ext in (("discharge", ".csv"), ("flight", ".tlog"), ("flight", ".BIN"))
    ]
    return out, sanitize_group(name)


TARGETS: dict[str, Callable[[bytes, Path], object]] = {
    "csv": target_csv,
    "csv_sidecar": target_csv_sidecar,
    "sidecar": target_sidecar,
    "tlog": target_tlog,
    "bin": target_bin,
    "mcap": target_mcap,
    "run_id": target_run_id,
}


def ingest(folder: Path, kind: str, name: str, data: bytes, sidecar: str | bytes | None) -> dict:
    """The ingest job on one log (``raw_data/<kind>/<name>`` under ``folder``) with the shipped
    config's ``qc`` limits and ``defaults.<kind>``; returns its QC record (never raises)."""
    import yaml

    from fwav_ident.pipeline.ingest import ingest_log

    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text(encoding="utf-8"))
    log = _write(folder / "raw_data", kind, name, data, sidecar)
    out = folder / "out"
    out.mkdir(parents=True, exist_ok=True)
    return ingest_log(
        str(log),
        kind,
        "r",
        (config.get("defaults") or {}).get(kind),
        str(out / "t.parquet"),
        str(out / "qc.json"),
        limits=config.get("qc"),
    )


# ------------------------------------------------------------------------------------ contract
def check(
    target: str,
    data: bytes,
    folder: Path,
    *,
    budget_s: float | None = TIME_BUDGET_S,
    memory: bool = True,
) -> str:
    """Run one target on ``data`` under the contract; return ``accepted`` or ``rejected``.

    ``budget_s=None`` sets no alarm (under libFuzzer, whose own ``-timeout`` uses SIGALRM).

    Raises
    ------
    ContractViolation
        For any exception other than ``LogRejected`` (chained), a rejection without a message or
        code, a hang beyond ``budget_s`` or a peak memory beyond the allowance.
    """
    from fwav_ident.exceptions import LogRejected

    folder.mkdir(parents=True, exist_ok=True)
    before = peak_rss_mb()
    try:
        with time_budget(budget_s):
            TARGETS[target](data, folder)
        outcome = "accepted"
    except LogRejected as exc:
        if not exc.problems or not all(p.message.strip() and p.code for p in exc.problems):
            raise ContractViolation(
                f"{target}: a rejection without message or code: {exc.problems!r}"
            ) from exc
        if not any(p.severity == "error" for p in exc.problems):
            raise ContractViolation(
                f"{target}: a rejection with no error among {exc.problems!r}"
            ) from exc
        outcome = "rejected"
    except ContractViolation:
        raise
    except RecursionError as exc:
        raise ContractViolation(
            f"{target}: RecursionError (input nested too deep for the reader)"
        ) from exc
    except Exception as exc:
        raise ContractViolation(f"{target}: {type(exc).__name__}: {exc}"[:600]) from exc
    if memory:
        after = peak_rss_mb()
        allowance = MEMORY_BASE_MB + MEMORY_PER_BYTE * len(data) / 2**20
        if after - before > allowance:
            raise ContractViolation(
                f"{target}: peak memory grew by {after - before:.0f} MB on a "
                f"{len(data)}-byte input (allowance {allowance:.0f} MB)"
            )
    return outcome


# --------------------------------------------------------------------------------------- seeds
def _head(path: Path, n_bytes: int) -> bytes:
    with open(path, "rb") as fh:
        return fh.read(n_bytes)


def _csv_head(path: Path, n_lines: int = 40) -> bytes:
    lines = path.read_bytes().splitlines(keepends=True)
    return b"".join(lines[:n_lines])


def _small_mcap(chunked: bool) -> bytes:
    """A 2 s MCAP with JSON /battery and /attitude channels at 50 Hz (the synthetic lab's
    layout)."""
    import tempfile

    from fwav_ident.io.mcap_writer import write_mcap_json

    n = 100
    channels = {
        "/battery": [(0.02 * k, {"voltage": 8.0 - 0.001 * k, "current": 2.0}) for k in range(n)],
        "/attitude": [
            (0.02 * k + 0.001, {"roll": 0.0, "pitch": 0.1, "yaw": 0.01 * k}) for k in range(n)
        ],
    }
    with tempfile.TemporaryDirectory() as tmp:
        path = write_mcap_json(Path(tmp) / "seed.mcap", channels, chunked=chunked)
        return path.read_bytes()


def seeds(target: str) -> list[bytes]:
    """Seed inputs of a target from the shipped logs (raw_data/) and the real ones (tests/data).

    Kept small (heads of the files) so a fuzzer mutates them quickly.
    """
    raw = REPO / "raw_data"
    if target == "csv":
        out = [_csv_head(p) for p in sorted((raw / "discharge").glob("*.csv"))]
        out.append(
            b"time_s,voltage_V,current_A\n"
            + b"".join(f"{k * 0.05:.2f},{8.2 - 0.001 * k:.4f},0.37\n".encode() for k in range(40))
        )
        return out
    if target == "csv_sidecar":
        out = []
        for kind in ("discharge", "dynamometer", "geartrain_sweep", "driveline_sweep"):
            for p in sorted((raw / kind).glob("*.csv"))[:2]:
                side = (
                    p.with_suffix(".yaml")
                    .read_bytes()
                    .replace(f"kind: {kind}".encode(), b"kind: discharge")
                )
                out.append(side + SPLIT + _csv_head(p))
        return out
    if target == "sidecar":
        from fwav_ident.nomenclature import KINDS

        out = []
        for kind in KINDS:
            for p in sorted((raw / kind).glob("*.yaml"))[:3]:
                out.append(bytes([KINDS.index(kind)]) + p.read_bytes())
        out.append(bytes([KINDS.index("discharge")]) + DISCHARGE_SIDECAR.encode())
        return out
    if target == "tlog":
        return [
            _head(REALDATA / "flight" / "pymavlink-battery_status.tlog", 4096),
            _head(REALDATA / "flight" / "ardusub-small.tlog", 8192),
            _head(raw / "flight" / "rr2_example_f1.tlog", 8192),
        ]
    if target == "bin":
        return [
            _head(REALDATA / "flight" / "pymavlink-test.BIN", 32768),
            _head(REALDATA / "flight" / "ardusub-small.BIN", 65536),
        ]
    if target == "mcap":
        return [
            _small_mcap(chunked=False),
            _small_mcap(chunked=True),
            (REALDATA / "mcap" / "rosbag2-test_bag_for_seek_0.mcap").read_bytes(),
            (REALDATA / "mcap" / "rosbag2-cdr_test_0.mcap").read_bytes(),
        ]
    if target == "run_id":
        return [p.name.encode() for p in sorted(raw.rglob("*")) if p.is_file()] + [
            "电池放电试验数据二〇二六年十二月十七日第一回目".encode(),
            b"a" * 240,
            b"fz_wildcard_{run_id}",
            b"-leading dash",
            "rtl\u202egol".encode(),
            b"tab\there",
        ]
    raise KeyError(target)


def prepare_environment() -> None:
    """Process-wide settings every target needs: headless matplotlib, MAVLink 2 before any
    import."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 1000))
    from fwav_ident.io.flight_common import import_mavutil

    import_mavutil()
