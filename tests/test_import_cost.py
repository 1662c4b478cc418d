"""Start-up cost of a workflow job: each of the ~160 jobs of a run is a fresh Python process, so a
heavy module imported where it is not needed is paid ~160 times (benchmarks/bench_scale.py prints
the figures). These tests pin which heavy modules the cheap, numerous jobs load."""

from __future__ import annotations

import json
import subprocess
import sys

from conftest import REPO

HEAVY = ("pint", "matplotlib", "scipy.optimize", "lmfit", "jinja2", "pymavlink", "mcap",
         "importlib.metadata")


def _loaded(code: str) -> list[str]:
    probe = (f"import sys, json\n{code}\n"
             f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))")
    res = subprocess.run([sys.executable, "-c", probe], cwd=REPO, capture_output=True, text=True,
                         timeout=120, check=True)
    return json.loads(res.stdout.splitlines()[-1])


def test_importing_the_ingest_and_qc_entry_points_loads_no_heavy_module():
    assert _loaded("import fwav_ident.pipeline.ingest, fwav_ident.pipeline.qc") == []


def test_ingesting_a_shipped_csv_log_never_builds_the_units_registry(tmp_path):
    """The 48 ingest jobs of a run: a CSV log whose units are the shipped spellings (ms, mN*m,
    rpm, deg, ...) is converted by the exact table, without pint (1-3 s of CPU per process)."""
    code = (
        "import yaml\n"
        "from fwav_ident.pipeline.ingest import ingest_log\n"
        "qc = yaml.safe_load(open('config/config.yaml'))['qc']\n"
        "for kind, stem in [('dynamometer', 'example-s9352hv_6V0'),\n"
        "                   ('discharge', 'example-turnigy-2s-370_flap-2.0A')]:\n"
        f"    rec = ingest_log(f'raw_data/{{kind}}/{{stem}}.csv', kind, 'x', {{}},\n"
        f"                     r'{tmp_path}/t.parquet', r'{tmp_path}/q.json', limits=qc)\n"
        "    assert rec['status'] == 'accepted', rec['problems']\n"
    )
    assert _loaded(code) == []
