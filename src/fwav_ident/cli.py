"""fwav-ident: run one stage of the pipeline by hand, check logs, write sidecars, see the status.

Each command is a thin layer over a function of fwav_ident.pipeline. Only `ingest --out DIR`
and `synth --out DIR` write files, and only where they are told to.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

DEFAULT_CONFIG = "config/config.yaml"


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("fwav-ident")
    except PackageNotFoundError:  # running from a source tree that is not installed
        return "unknown"


def _synth(args: argparse.Namespace) -> int:
    from fwav_ident.synth.lab import write_examples

    written = write_examples(args.out, seed=args.seed, kinds=args.kind or None,
                             realdata_dir=args.realdata)
    for kind, paths in written.items():
        print(f"{kind}: {len(paths)} file(s)")
    return 0


def _discover(args: argparse.Namespace) -> int:
    from fwav_ident.pipeline.discover import discover

    print("status\tkind\trun_id\tpath\treason")
    for e in discover(args.raw_data, root=Path(args.raw_data).parent):
        print(f"{e.status}\t{e.kind}\t{e.run_id}\t{e.path}\t{e.reason}")
    return 0


def _defaults(config: str | None, kind: str) -> dict:
    from fwav_ident.pipeline.check import config_defaults

    if config is None and Path(DEFAULT_CONFIG).is_file():
        config = DEFAULT_CONFIG
    return config_defaults(config, kind)


def _ingest(args: argparse.Namespace) -> int:
    from fwav_ident.pipeline.check import problem_line
    from fwav_ident.pipeline.discover import run_id_for
    from fwav_ident.pipeline.ingest import ingest_log

    log = Path(args.log)
    kind = args.kind or log.parent.name
    run_id = run_id_for(kind, log)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="fwav-ingest-"))
    try:
        rec = ingest_log(str(log), kind, run_id, _defaults(args.config, kind),
                         str(out / "ingest" / kind / f"{run_id}.parquet"),
                         str(out / "qc" / kind / f"{run_id}.json"))
    finally:
        if not args.out:
            shutil.rmtree(out, ignore_errors=True)
    print(json.dumps({k: rec[k] for k in ("run_id", "status", "n_samples", "duration_s")}))
    for p in rec["problems"]:
        print(f"  {problem_line(p)}")
    if args.out:
        print(f"wrote {out / 'qc' / kind / f'{run_id}.json'} and its table")
    return 0 if rec["status"] != "rejected" else 1


def _check(args: argparse.Namespace) -> int:
    from fwav_ident.pipeline.check import check_log, expand, problem_line

    logs = expand(args.paths)
    if not logs:
        print("fwav-ident check: no logs found in " + " ".join(args.paths), file=sys.stderr)
        return 1
    counts = {"accepted": 0, "rejected": 0, "excluded": 0}
    for log in logs:
        kind = args.kind or log.parent.name
        try:
            v = check_log(log, kind, _defaults(args.config, kind))
        except ValueError as exc:
            print(f"{log}: rejected\n  error: {exc}")
            counts["rejected"] += 1
            continue
        counts[v.status] = counts.get(v.status, 0) + 1
        shown = [p for p in v.problems if args.verbose or p["severity"] != "info"
                 or p.get("code") == "excluded"]
        print(f"{v.path}: {v.status}")
        for p in shown:
            print(f"  {problem_line(p)}")
    print(f"{len(logs)} log(s): " + ", ".join(f"{n} {s}" for s, n in counts.items()))
    return 1 if counts["rejected"] else 0


def _sidecar(args: argparse.Namespace) -> int:
    from fwav_ident.pipeline.sidecar_template import template

    sys.stdout.write(template(args.kind, args.log))
    return 0


def _status(args: argparse.Namespace) -> int:
    from fwav_ident.pipeline import status

    for line in status.brief(args.root):
        print(line)
    if args.brief:
        return 0
    st = status.log_status(args.root)
    if st is not None:
        for run, reason in st.warned:
            print(f"  warned {run}: {reason}")
    exe = shutil.which("snakemake", path=str(Path(sys.executable).parent)) or shutil.which(
        "snakemake")
    if exe is None:
        print("outputs: snakemake not found; run from the project's environment")
        return 1
    try:
        summary = status.snakemake_summary(exe, args.root)
    except RuntimeError as exc:
        print(f"outputs: {exc}")
        return 1
    for line in status.outputs_lines(summary):
        print(line)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``fwav-ident`` (every argument has a help text)."""
    parser = argparse.ArgumentParser(prog="fwav-ident", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="stage", required=True, metavar="COMMAND")

    p = sub.add_parser("check", help="the ingest verdict on logs, writing nothing (exit 1 if any "
                                     "is rejected)",
                       description="Give the verdict of the ingest stage on each log (same codes "
                                   "and messages), without running the workflow and without "
                                   "writing anything. Exit status 0 when no log is rejected, 1 "
                                   "otherwise, for a pre-commit hook.")
    p.add_argument("paths", nargs="+", metavar="PATH",
                   help="a log (its sidecar <stem>.yaml beside it), a kind folder or a raw_data "
                        "folder")
    p.add_argument("--kind", help="log kind (default: the name of each log's folder)")
    p.add_argument("--config", help=f"config whose defaults.<kind> apply, as in the workflow "
                                    f"(default: {DEFAULT_CONFIG} when it exists)")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="also show info problems (the use window applied, clock details)")
    p.set_defaults(func=_check)

    p = sub.add_parser("sidecar", help="print a commented sidecar template for a kind",
                       description="Print a commented YAML sidecar template for KIND; with LOG, "
                                   "the columns its header names unambiguously are mapped.")
    p.add_argument("kind", metavar="KIND",
                   help="dynamometer, geartrain_sweep, driveline_sweep, discharge or flight")
    p.add_argument("log", nargs="?", metavar="LOG",
                   help="a CSV log whose header row is read to pre-map the columns")
    p.set_defaults(func=_sidecar)

    p = sub.add_parser("status", help="accepted, rejected and warned logs; outputs to rebuild",
                       description="Logs from the inventory (results/qc/inventory.tsv) and "
                                   "outputs from Snakemake's own --summary.")
    p.add_argument("--root", default=".", help="the project folder (default: the current one)")
    p.add_argument("--brief", action="store_true",
                   help="only the inventory counts and what was produced (no Snakemake call)")
    p.set_defaults(func=_status)

    p = sub.add_parser("synth", help="write the synthetic lab's example logs")
    p.add_argument("--out", default="raw_data", help="raw_data-shaped output folder "
                                                     "(default: raw_data)")
    p.add_argument("--seed", type=int, default=2026,
                   help="seed of the synthetic lab's noise (default: 2026)")
    p.add_argument("--kind", action="append", help="only this kind (repeatable)")
    p.add_argument("--realdata", help="folder with battery/enertech-* to convert beside the "
                                      "examples")
    p.set_defaults(func=_synth)

    p = sub.add_parser("discover", help="list the files of a raw_data folder with their run ids "
                                        "(TSV with a header)")
    p.add_argument("raw_data", nargs="?", default="raw_data",
                   help="the raw_data folder (default: raw_data)")
    p.set_defaults(func=_discover)

    p = sub.add_parser("ingest", help="ingest one log and print its QC verdict",
                       description="Ingest one log. Without --out nothing is kept (the table and "
                                   "QC record go to a temporary folder that is deleted); the "
                                   "workflow's results/ are never written unless named.")
    p.add_argument("log", metavar="LOG", help="the log; its sidecar <stem>.yaml beside it")
    p.add_argument("--kind", help="log kind (default: the log's folder name)")
    p.add_argument("--config", default=None,
                   help=f"config whose defaults.<kind> apply (default: {DEFAULT_CONFIG} when it "
                        "exists)")
    p.add_argument("--out", default=None,
                   help="keep the QC record and table under DIR/qc/<kind>/ and DIR/ingest/<kind>/")
    p.set_defaults(func=_ingest)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``fwav-ident`` command."""
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
