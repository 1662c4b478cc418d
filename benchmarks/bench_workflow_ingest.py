"""Fresh `snakemake` of the ingest stage on the shipped raw_data/, on 2 cores: wall time.

Copies the workflow and raw_data/ into a temporary project (so nothing here is touched), runs
`snakemake --cores 2 results/qc/inventory.tsv results/qc/summary.json` and prints the wall time,
the number of logs and the rows ingested.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    snakemake = str(Path(sys.executable).with_name("snakemake"))
    with tempfile.TemporaryDirectory() as tmp:
        proj = Path(tmp)
        for name in ("Snakefile", "workflow", "config", "profiles", "raw_data"):
            src = REPO / name
            (shutil.copytree if src.is_dir() else shutil.copy)(src, proj / name)
        t0 = time.perf_counter()
        res = subprocess.run([snakemake, "--cores", "2", "results/qc/inventory.tsv",
                              "results/qc/summary.json"], cwd=proj, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if res.returncode != 0:
            sys.exit(res.stderr[-3000:])
        inv = pd.read_csv(proj / "results/qc/inventory.tsv", sep="\t", dtype=str, keep_default_na=False)
        logs = inv[inv["status"] != "ignored"]
        rows = sum(len(pd.read_parquet(p)) for p in (proj / "results/ingest").rglob("*.parquet"))
    print(f"fresh ingest stage: {len(logs)} logs, {rows} rows, wall {wall:.1f} s on 2 cores "
          f"(includes Snakemake start-up and DAG building)")


if __name__ == "__main__":
    main()
