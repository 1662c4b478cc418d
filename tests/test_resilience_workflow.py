"""Interrupted, concurrent and repeated runs of the reduced workflow (tests/reduced_project.py).

- Determinism: two clean runs in two folders give byte-identical parameter files, trade space,
  QC records and report tables after dropping timestamps; figures compared by their pixels (PNG
  text chunks, where matplotlib writes its version and dates, dropped).
- Interrupted runs: snakemake and its jobs are SIGKILLed during the fits and again during the
  trade space; each time the README's recovery (``snakemake --unlock``, then the same command)
  is followed, and the final results equal the uninterrupted run's.
- Concurrency: a second snakemake started while one is going gets Snakemake's lock message and
  changes no file.
"""

from __future__ import annotations

import base64
import contextlib
import os
import signal
import subprocess

import pytest

import reduced_project as rp

pytestmark = [pytest.mark.slow, pytest.mark.e2e]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    def build(folder):
        proj = rp.make(folder)
        res = rp.run(proj)
        return {"returncode": res.returncode, "stderr": res.stderr[-4000:]}

    folder, res = rp.run_once(tmp_path_factory, "reference", build)
    assert res["returncode"] == 0, res["stderr"]
    return folder / "proj"


def _compare(a, b) -> list[str]:
    da, db = rp.digests(a), rp.digests(b)
    return sorted(k for k in da.keys() | db.keys() if da.get(k) != db.get(k))


def _running(prefix: str):
    """A kill point: a job writing an output under ``prefix`` is running, as Snakemake's own
    incomplete-output markers say (``.snakemake/incomplete/``: the output path, URL-safe base64,
    split into folders when long). Independent of rule names and of Snakemake's console format."""

    def ready(proj) -> bool:
        base = proj / ".snakemake" / "incomplete"
        if not base.is_dir():
            return False
        for marker in base.rglob("*"):
            if marker.is_file():
                code = "".join(part.removeprefix("@") for part in marker.relative_to(base).parts)
                try:
                    path = base64.urlsafe_b64decode(code.encode()).decode()
                except (ValueError, UnicodeDecodeError):
                    continue
                if path.startswith(prefix) or path.startswith(f"{proj.resolve()}/{prefix}"):
                    return True
        return False

    return ready


def test_two_clean_runs_give_identical_results(reference, tmp_path):
    again = rp.make(tmp_path)
    res = rp.run(again)
    assert res.returncode == 0, res.stderr[-4000:]
    files = rp.digests(reference)
    kinds = {"params": 0, "sim": 0, "qc": 0, "reports": 0, "figures": 0}
    for path in files:
        for k in kinds:
            if f"/{k}/" in f"/{path}":
                kinds[k] += 1
    # the comparison covers every stage's outputs, not an empty folder: the 9 per-run fits, the
    # group fits of the three models and the selected files, the QC records, the trade space
    runs = [p for p in files if p.startswith("results/params/") and "/runs/" in p]
    assert len(runs) == 9, runs
    assert {f"results/params/{m}.json" for m in ("servo", "geartrain", "battery")} <= files.keys()
    assert kinds["sim"] >= 6 and kinds["qc"] >= 9, kinds
    if rp.TARGETS == ["all"]:
        assert kinds["reports"] >= 2 and kinds["figures"] >= 3, kinds
    assert _compare(reference, again) == []


def test_killed_runs_recover_to_the_uninterrupted_results(reference, tmp_path):
    proj = rp.make(tmp_path)
    before_raw = rp.raw_digests(proj)
    cycles = 0
    # 1. SIGKILL while a fit runs
    proc = rp.start(proj, proj / "snakemake.out")
    rp.kill_when(proc, proj, _running("results/params/"))
    cycles += 1
    stale = rp.run(proj)
    assert stale.returncode != 0 and "cannot be locked" in stale.stdout + stale.stderr
    assert rp.run(proj, "--unlock").returncode == 0
    # 2. restart; while a trade-space case runs, freeze the run and start a second one beside it
    (proj / "snakemake.out").unlink()
    proc = rp.start(proj, proj / "snakemake.out")
    try:
        _wait(proc, proj, _running("results/sim/cases/"))
        os.killpg(proc.pid, signal.SIGSTOP)
        frozen = rp.digests(proj, ("results", "reports", "logs"))
        second = rp.run(proj)
        assert second.returncode != 0
        assert "cannot be locked" in second.stdout + second.stderr, second.stderr[-2000:]
        assert rp.digests(proj, ("results", "reports", "logs")) == frozen
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # SIGKILL ends stopped processes too
        proc.wait()
    cycles += 1
    assert rp.run(proj, "--unlock").returncode == 0
    # 3. the README's rerun completes, and nothing differs from the uninterrupted run
    res = rp.run(proj)
    assert res.returncode == 0, res.stderr[-4000:]
    assert _compare(reference, proj) == []
    assert rp.raw_digests(proj) == before_raw
    assert cycles == 2
    print(f"kill-and-rerun cycles survived: {cycles} (SIGKILL during a fit; SIGSTOP during a "
          "trade-space case, a second run refused by the lock, then SIGKILL); results identical "
          "to the uninterrupted run")
    nothing = subprocess.run(
        rp.command("-n"), cwd=proj, capture_output=True, text=True, env=rp.env()
    )
    assert "Nothing to be done" in nothing.stdout + nothing.stderr


def _wait(proc, proj, ready, timeout: float = 1200) -> None:
    import time

    t0 = time.monotonic()
    while not ready(proj):
        if proc.poll() is not None:
            raise AssertionError(f"the run ended (exit {proc.returncode}) before the kill point")
        if time.monotonic() - t0 > timeout:
            raise AssertionError("the kill point was not reached in time")
        time.sleep(0.2)
