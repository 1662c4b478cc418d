"""The stage layer keeps I/O and orchestration: the physics lives in models/ and simulation/.

docs/architecture.md's layer table says ``pipeline/`` holds stage functions with explicit paths
that call the analysis of the lower layers; a stage module that imports a model equation (or an
optimiser) computes physics itself. ``models/`` holds the pure forms: it parses no configuration.
"""

from __future__ import annotations

import ast
from pathlib import Path

import fwav_ident

ROOT = Path(fwav_ident.__file__).parent

#: What the stage layer may take from ``models/``: readers of a config section, not physics.
CONFIG_READERS = {"cycle_options_from_config"}


def _imports(path: Path) -> list[tuple[int, str, str]]:
    """``(line, module, name)`` of every ``from X import name`` and ``import X`` of a file."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            out += [(node.lineno, node.module, a.name) for a in node.names]
        elif isinstance(node, ast.Import):
            out += [(node.lineno, a.name, "") for a in node.names]
    return out


def test_stage_modules_import_no_model_equation_and_no_optimiser():
    offenders = []
    for path in sorted((ROOT / "pipeline").glob("*.py")):
        for line, module, name in _imports(path):
            physics = module.startswith("fwav_ident.models") and name not in CONFIG_READERS
            if physics or module.split(".")[0] in ("scipy", "lmfit"):
                offenders.append(f"pipeline/{path.name}:{line}: from {module} import {name}")
    assert offenders == []


def test_model_modules_read_no_configuration_file():
    offenders = []
    for path in sorted((ROOT / "models").glob("*.py")):
        for line, module, _name in _imports(path):
            top = module.split(".")[0]
            if top in ("yaml", "jsonschema") or module.startswith("fwav_ident.pipeline"):
                offenders.append(f"models/{path.name}:{line}: {module}")
        tree = ast.parse(path.read_text(encoding="utf-8"))
        defined = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
        offenders += [f"models/{path.name}: defines {n}" for n in sorted(defined)
                      if n in ("wing_from_config", "empty_weight_N")]
    assert offenders == []


def test_the_detector_sees_a_model_import(tmp_path):
    bad = tmp_path / "stage.py"
    bad.write_text("from fwav_ident.models.driveline import harmonic_response\n"
                   "import scipy.optimize\n")
    found = _imports(bad)
    assert (1, "fwav_ident.models.driveline", "harmonic_response") in found
    assert (2, "scipy.optimize", "") in found
