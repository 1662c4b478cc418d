"""Logs and outputs at a glance: ``fwav-ident status`` and the last lines of ``make run``.

Reads what the workflow itself keeps, never a parallel bookkeeping: the inventory
(``results/qc/inventory.tsv``, `docs/data-contract.md` section 5) for the logs, and Snakemake's
own ``--summary`` for which outputs are missing or would be rebuilt.
"""

from __future__ import annotations

import subprocess
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

INVENTORY = "results/qc/inventory.tsv"
REPORT = "reports/validation/index.html"


@dataclass
class LogStatus:
    """Counts of the inventory.

    Attributes
    ----------
    counts : dict
        ``{status: number of rows}`` for accepted, rejected, excluded, ignored.
    warned : list of tuple
        ``(kind/run_id, reason)`` of accepted logs with warnings.
    rejected : list of tuple
        ``(kind/run_id, reason)`` of rejected logs.
    """

    counts: dict[str, int]
    warned: list[tuple[str, str]] = field(default_factory=list)
    rejected: list[tuple[str, str]] = field(default_factory=list)


def log_status(root: str | Path = ".") -> LogStatus | None:
    """The inventory's counts, or None when no inventory has been written yet."""
    path = Path(root) / INVENTORY
    if not path.is_file():
        return None
    df = pd.read_csv(path, sep="\t", dtype=str, keep_default_na=False)
    counts = {s: int((df["status"] == s).sum()) for s in ("accepted", "rejected", "excluded",
                                                          "ignored")}
    ids = df["kind"] + "/" + df["run_id"]
    warned = [(i, r) for i, s, r in zip(ids, df["status"], df["reason"], strict=True)
              if s == "accepted" and r]
    rejected = [(i, r) for i, s, r in zip(ids, df["status"], df["reason"], strict=True)
                if s == "rejected"]
    return LogStatus(counts, warned, rejected)


def produced(root: str | Path = ".") -> dict[str, int]:
    """Number of files under each folder of ``results/`` (hidden and temporary files left out)."""
    base = Path(root) / "results"
    out: dict[str, int] = {}
    if not base.is_dir():
        return out
    for top in sorted(p for p in base.iterdir() if p.is_dir()):
        n = sum(1 for f in top.rglob("*") if f.is_file() and not f.name.startswith("."))
        if n:
            out[top.name] = n
    return out


def brief(root: str | Path = ".") -> list[str]:
    """The few lines ``make run`` ends with: what was produced, the report, rejected and warned."""
    lines = []
    made = produced(root)
    if made:
        parts = ", ".join(f"{k} {v}" for k, v in made.items())
        lines.append(f"fwav-ident: {sum(made.values())} result files under results/ ({parts})")
    else:
        lines.append("fwav-ident: no results yet")
    report = Path(root) / REPORT
    lines.append(f"fwav-ident: report {REPORT}" if report.is_file()
                 else "fwav-ident: no report yet (it is the workflow's last job)")
    st = log_status(root)
    if st is None:
        lines.append("fwav-ident: no inventory yet")
        return lines
    c = st.counts
    n_logs = c["accepted"] + c["rejected"] + c["excluded"]
    lines.append(f"fwav-ident: {n_logs} logs: {c['accepted']} accepted ({len(st.warned)} with "
                 f"warnings), {c['rejected']} rejected, {c['excluded']} excluded; "
                 f"{c['ignored']} other files ignored ({INVENTORY})")
    for run, reason in st.rejected:
        lines.append(f"fwav-ident: rejected {run}: {_short(reason)}")
    return lines


def _short(text: str, width: int = 160) -> str:
    return text if len(text) <= width else text[: width - 3] + "..."


def snakemake_summary(snakemake: str, root: str | Path = ".") -> pd.DataFrame:
    """Snakemake's own ``--summary`` of the workflow in ``root`` as a table.

    Columns ``output_file, date, rule, log-file(s), status, plan``.

    Raises
    ------
    RuntimeError
        When Snakemake fails (a locked directory, a broken config), with its last message.
    """
    proc = subprocess.run([snakemake, "--summary", "--cores", "1"], cwd=root,
                          capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        tail = " ".join(proc.stderr.strip().splitlines()[-3:])
        raise RuntimeError(f"snakemake --summary failed: {tail}")
    rows = [line.split("\t") for line in proc.stdout.splitlines() if "\t" in line]
    if not rows:
        return pd.DataFrame(columns=["output_file", "date", "rule", "log-file(s)", "status",
                                     "plan"])
    header, *body = rows
    body = [r + [""] * (len(header) - len(r)) for r in body]
    return pd.DataFrame([r[: len(header)] for r in body], columns=header)


def outputs_lines(summary: pd.DataFrame, show: int = 10) -> list[str]:
    """Lines on the outputs: how many are current, and which would be rebuilt and why."""
    if summary.empty:
        return ["outputs: none declared"]
    plan = Counter(summary["plan"])
    lines = ["outputs: " + ", ".join(f"{n} {p}" for p, n in sorted(plan.items()))]
    stale = summary[summary["plan"] != "no update"]
    if len(stale):
        why = Counter(stale["status"])
        lines.append("  to rebuild: " + ", ".join(f"{n} {s}" for s, n in sorted(why.items())))
        for r in stale.head(show).itertuples(index=False):
            lines.append(f"    {r[0]}  ({r[2]}: {r[4]})")
        if len(stale) > show:
            lines.append(f"    ... and {len(stale) - show} more")
    return lines
