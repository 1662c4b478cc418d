"""``fwav-ident <stage> ...``: run one stage without Snakemake."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def _synth(args: argparse.Namespace) -> int:
    from fwav_ident.synth.lab import write_examples

    written = write_examples(args.out, seed=args.seed, kinds=args.kind or None,
                             realdata_dir=args.realdata)
    for kind, paths in written.items():
        print(f"{kind}: {len(paths)} file(s)")
    return 0


def _discover(args: argparse.Namespace) -> int:
    from fwav_ident.pipeline.discover import discover

    for e in discover(args.raw_data, root=Path(args.raw_data).parent):
        print(f"{e.status}\t{e.kind}\t{e.run_id}\t{e.path}\t{e.reason}")
    return 0


def _ingest(args: argparse.Namespace) -> int:
    import yaml

    from fwav_ident.pipeline.discover import run_id_for
    from fwav_ident.pipeline.ingest import ingest_log

    log = Path(args.log)
    kind = args.kind or log.parent.name
    defaults = {}
    if args.config:
        defaults = (yaml.safe_load(Path(args.config).read_text()) or {}).get("defaults", {}).get(kind, {})
    run_id = run_id_for(kind, log)
    out = Path(args.out)
    rec = ingest_log(str(log), kind, run_id, defaults, str(out / "ingest" / kind / f"{run_id}.parquet"),
                     str(out / "qc" / kind / f"{run_id}.json"))
    print(json.dumps({k: rec[k] for k in ("run_id", "status", "n_samples", "duration_s")}))
    for p in rec["problems"]:
        print(f"  {p['severity']}: {p['code']}: {p['message']}")
    return 0 if rec["status"] != "rejected" else 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="fwav-ident", description=__doc__)
    sub = parser.add_subparsers(dest="stage", required=True)

    p = sub.add_parser("synth", help="write the synthetic lab's example logs")
    p.add_argument("--out", default="raw_data", help="raw_data-shaped output folder")
    p.add_argument("--seed", type=int, default=2026)
    p.add_argument("--kind", action="append", help="only this kind (repeatable)")
    p.add_argument("--realdata", help="folder with battery/enertech-* to convert beside the examples")
    p.set_defaults(func=_synth)

    p = sub.add_parser("discover", help="list the logs of a raw_data folder with their run ids")
    p.add_argument("raw_data", nargs="?", default="raw_data")
    p.set_defaults(func=_discover)

    p = sub.add_parser("ingest", help="ingest one log (QC record and table under --out)")
    p.add_argument("log")
    p.add_argument("--kind", help="log kind (default: the log's folder name)")
    p.add_argument("--config", help="config.yaml whose defaults.<kind> apply", default=None)
    p.add_argument("--out", default="results")
    p.set_defaults(func=_ingest)

    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
