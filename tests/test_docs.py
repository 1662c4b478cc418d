"""The documentation: generated tables are current, every code is registered, the site builds.

Like a `snakemake --lint` or a docs check on a pull request, these fail when the code changed and
the documentation did not: run ``python -m fwav_ident.docs_gen`` to regenerate the tables.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fwav_ident import docs_gen, qc_codes

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SRC = ROOT / "src" / "fwav_ident"

#: A problem code passed as a string literal to a Problem or to a reader's problem helpers.
CODE_LITERAL = re.compile(
    r"\b(?:Problem|problem|reject|error|fail|warn|UnitProblem)\(\s*(?:[\w.\[\]]+\s*,\s*)?"
    r'(?:"(?:error|warning|info)"\s*,\s*)?"([a-z][a-z0-9_]+)"')
SEVERITIES = {"error", "warning", "info"}


def test_generated_tables_are_current():
    problems = docs_gen.run(sorted(DOCS.glob("*.md")), check=True)
    assert not problems, "\n".join(problems) + "\nrun `python -m fwav_ident.docs_gen`"


def test_generated_blocks_exist_where_other_pages_cite_them():
    contract = (DOCS / "data-contract.md").read_text(encoding="utf-8")
    forms = (DOCS / "model-forms.md").read_text(encoding="utf-8")
    for kind in ("dynamometer", "geartrain_sweep", "driveline_sweep", "discharge", "flight"):
        assert f"<!-- BEGIN GENERATED: sidecar-keys {kind} -->" in contract
    assert "<!-- BEGIN GENERATED: qc-codes -->" in contract
    for model in ("servo", "geartrain", "battery", "driveline quadratic-damping"):
        assert f"<!-- BEGIN GENERATED: parameters {model} -->" in forms


def test_check_mode_detects_a_stale_block(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("<!-- BEGIN GENERATED: parameters servo -->\nold\n"
                    "<!-- END GENERATED: parameters servo -->\n", encoding="utf-8")
    assert docs_gen.run([page], check=True) == [f"{page}: generated block 'parameters servo' "
                                                "is stale"]
    assert docs_gen.run([page], check=False) == []
    text = page.read_text(encoding="utf-8")
    assert "| `linear-bandwidth` | `k_tau` | N m/A |" in text
    assert docs_gen.run([page], check=True) == []


def test_generators_are_tolerant_of_what_does_not_exist_yet():
    assert "No schema" in docs_gen.sidecar_keys("no_such_kind")
    assert "declares no parameters" in docs_gen.parameters("no_such_model")
    problems: list[str] = []
    text = "<!-- BEGIN GENERATED: nonsense x -->\nkeep\n<!-- END GENERATED: nonsense x -->"
    assert docs_gen.render(text, problems, "p.md") == text
    assert problems and "unknown generated block 'nonsense'" in problems[0]


def test_every_code_in_the_source_is_registered():
    found: dict[str, set[str]] = {}
    for path in SRC.rglob("*.py"):
        for m in CODE_LITERAL.finditer(path.read_text(encoding="utf-8")):
            found.setdefault(m.group(1), set()).add(str(path.relative_to(ROOT)))
    missing = {c: sorted(f) for c, f in found.items()
               if c not in SEVERITIES and not qc_codes.registered(c)}
    assert len(found) > 30   # the scan finds the codes at all
    assert not missing, f"add these codes to fwav_ident/qc_codes.py: {missing}"


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("sphinx-build", path=str(Path(sys.executable).parent)) is None,
                    reason="the docs extra (sphinx) is not installed")
def test_site_builds_offline_without_warnings(tmp_path):
    exe = shutil.which("sphinx-build", path=str(Path(sys.executable).parent))
    proc = subprocess.run([exe, "-W", "--keep-going", "-q", "-b", "html", str(DOCS),
                           str(tmp_path / "html")], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert (tmp_path / "html" / "index.html").is_file()
    assert (tmp_path / "html" / "api.html").is_file()
