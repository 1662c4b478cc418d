"""Flight-reader speed against bare pymavlink / mcap loops over the same files, in one run.

Run: ``.venv/bin/python benchmarks/bench_flight_ingest.py [--repeat 5]``

Prints, for ``ardusub-small.tlog``, packets/s and decoded messages/s of ``read_tlog`` and the
ratio of its time to (a) a bare ``mavmmaplog.recv_match(type=...)`` loop over the same message
types and (b) a bare loop decoding every message; the same for DataFlash and a synthetic MCAP.

The bare loops, exactly (the reader's own work beyond them is the ratio):

- DataFlash, "bare DFReader loop + fields": ``DFReader_binary(path, zero_time_base=True)`` (the
  reader's options; opening parses the FMT records and initialises the clock),
  ``recv_match(type=<the types the default sources use>, strict=True)`` to the end, and per
  message ``getattr`` of ``TimeUS`` and of each field the default sources read, appended to a list
  per (type, field); a float array per list at the end. That is the least work that yields the
  same numbers. "bare DFReader loop" is the same without the fields (the figure printed before).
- MCAP, "bare stream + json + fields": mcap's ``NonSeekingReader.iter_messages(
  log_time_order=False)`` over every message (in the synthetic file every topic is one the
  default sources use), ``json.loads`` of each payload, and ``log_time`` and each field the
  default sources read on that topic appended to a list per (topic, field); a float array per
  list at the end. "bare stream + json" is the same without the fields (the figure before).

Times are the best of ``--repeat`` interleaved rounds of CPU time (``time.process_time``: the
readers are single-threaded, and the machine is shared, so wall time would measure the others).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FLIGHT = REPO / "tests" / "data" / "realdata" / "flight"


def best(fns, repeat: int) -> list[float]:
    """Best CPU time [s] of each function over ``repeat`` rounds, the functions interleaved."""
    times = [[] for _ in fns]
    for _ in range(repeat):
        for fn, acc in zip(fns, times, strict=True):
            t0 = time.process_time()
            fn()
            acc.append(time.process_time() - t0)
    return [min(acc) for acc in times]


def bench_tlog(repeat: int) -> None:
    from fwav_ident.io.flight_common import import_mavutil
    from fwav_ident.io.mavlink import CLOCK_TYPES, DEFAULT_SOURCES, read_tlog, scan_framing

    mavutil = import_mavutil()
    path = FLIGHT / "ardusub-small.tlog"
    types = {s.msg for c in DEFAULT_SOURCES.values() for s in c} | set(CLOCK_TYPES)
    n_packets = len(scan_framing(path.read_bytes())["offsets"])

    def bare(filtered: bool):
        log = mavutil.mavmmaplog(str(path))
        n = 0
        while (log.recv_match(type=types) if filtered else log.recv_match()) is not None:
            n += 1
        log.close()
        return n

    n_decoded = bare(True)
    read_tlog(path)   # warm-up: imports, unit table
    t_read, t_bare, t_all = best([lambda: read_tlog(path), lambda: bare(True), lambda: bare(False)],
                                 repeat)
    print(f"tlog  {path.name}: {n_packets} packets, {n_decoded} of the needed types")
    print(f"  read_tlog                 {t_read:7.3f} s  {n_packets / t_read:9.0f} packets/s  "
          f"{n_decoded / t_read:9.0f} decoded msgs/s")
    print(f"  bare mmap loop, same types {t_bare:7.3f} s  ratio read_tlog / bare = {t_read / t_bare:.2f}")
    print(f"  bare mmap loop, all types  {t_all:7.3f} s  ratio read_tlog / bare = {t_read / t_all:.2f}")


def bench_dataflash(repeat: int) -> None:
    from fwav_ident.io.dataflash import DEFAULT_SOURCES, read_dataflash
    from fwav_ident.io.flight_common import import_dfreader

    DFReader = import_dfreader()
    path = FLIGHT / "ardusub-small.BIN"
    types = {s.msg for c in DEFAULT_SOURCES.values() for s in c}

    fields: dict[str, list[str]] = {}
    for c in DEFAULT_SOURCES.values():
        for src in c:
            fields.setdefault(src.msg, ["TimeUS"])
            if src.field not in fields[src.msg]:
                fields[src.msg].append(src.field)

    def bare(with_fields: bool):
        import numpy as np

        r = DFReader.DFReader_binary(str(path), zero_time_base=True)
        cols: dict[tuple[str, str], list] = {}
        while (m := r.recv_match(type=types, strict=True)) is not None:
            if with_fields:
                for f in fields[m.get_type()]:
                    if f in m.fmt.colhash:
                        cols.setdefault((m.get_type(), f), []).append(getattr(m, f))
        r.close()
        return {k: np.array(v, dtype=np.float64) for k, v in cols.items()}

    read_dataflash(path)
    t_read, t_fields, t_bare = best(
        [lambda: read_dataflash(path), lambda: bare(True), lambda: bare(False)], repeat)
    print(f"bin   {path.name}: read_dataflash {t_read:.3f} s")
    print(f"  bare DFReader loop + fields {t_fields:.3f} s  ratio {t_read / t_fields:.2f}")
    print(f"  bare DFReader loop          {t_bare:.3f} s  ratio {t_read / t_bare:.2f}")


def bench_mcap(repeat: int) -> None:
    from mcap.reader import NonSeekingReader

    from fwav_ident.io.mcap_reader import DEFAULT_SOURCES, read_mcap
    from fwav_ident.synth.flight import write_flight_examples

    with tempfile.TemporaryDirectory() as tmp:
        path = next(p for p in write_flight_examples(Path(tmp), 1) if p.suffix == ".mcap")

        fields: dict[str, list[str]] = {}
        for c in DEFAULT_SOURCES.values():
            for src in c:
                if src.encoding == "json" and src.field not in fields.setdefault(src.topic, []):
                    fields[src.topic].append(src.field)

        def bare(with_fields: bool):
            import json

            import numpy as np

            cols: dict[tuple[str, str], list] = {}
            with path.open("rb") as fh:
                for _, ch, m in NonSeekingReader(fh).iter_messages(log_time_order=False):
                    obj = json.loads(m.data)
                    if with_fields:
                        cols.setdefault((ch.topic, "log_time"), []).append(m.log_time)
                        for f in fields.get(ch.topic, ()):
                            cols.setdefault((ch.topic, f), []).append(obj.get(f))
            return {k: np.array(v, dtype=np.float64) for k, v in cols.items()}

        read_mcap(path)
        t_read, t_fields, t_bare = best(
            [lambda: read_mcap(path), lambda: bare(True), lambda: bare(False)], repeat)
        n = int(read_mcap(path).info["n_samples"])
        print(f"mcap  {path.name} ({path.stat().st_size / 1e6:.2f} MB, {n} samples): read_mcap "
              f"{t_read:.3f} s")
        print(f"  bare stream + json + fields {t_fields:.3f} s  ratio {t_read / t_fields:.2f}")
        print(f"  bare stream + json          {t_bare:.3f} s  ratio {t_read / t_bare:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    bench_tlog(args.repeat)
    bench_dataflash(args.repeat)
    bench_mcap(args.repeat)


if __name__ == "__main__":
    main()
