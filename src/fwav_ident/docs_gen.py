"""Regenerate the documentation tables that are written from the code.

``python -m fwav_ident.docs_gen`` rewrites, in ``docs/*.md``, every block between

    <!-- BEGIN GENERATED: NAME ARGS -->
    <!-- END GENERATED: NAME ARGS -->

from its source in the package; ``python -m fwav_ident.docs_gen --check`` rewrites nothing and
exits 1 naming every stale block (``tests/test_docs.py`` runs the check). Blocks:

``sidecar-keys KIND``
    every key of ``schemas/sidecar_<KIND>.json`` (type, required, allowed values, description);
``qc-codes``
    the problem-code registry :data:`fwav_ident.qc_codes.CODES`;
``parameters MODEL [FORM]``
    the parameter names and units a model's forms declare (``PARAMETER_UNITS`` of
    ``fwav_ident.fitting.<MODEL>`` or ``fwav_ident.models.<MODEL>``), with the fit's bounds
    (``BOUNDS``) where it has them.

The generators are tolerant: a schema or a declaration that does not exist (yet) gives a one-line
note instead of a table, and an unknown block name is reported, not fatal, by the rewrite.
"""

from __future__ import annotations

import argparse
import importlib
import json
import re
import sys
from collections.abc import Callable, Iterable
from importlib import resources
from pathlib import Path
from typing import Any

from fwav_ident import atomic

BLOCK = re.compile(r"(?P<begin><!-- BEGIN GENERATED: (?P<spec>[^>]*?) -->)\n(?P<body>.*?)"
                   r"(?P<end><!-- END GENERATED: (?P=spec) -->)", re.S)


# ---------------------------------------------------------------------------------------------
# sidecar keys
# ---------------------------------------------------------------------------------------------

def load_schema(name: str) -> dict[str, Any] | None:
    """A JSON schema of the package by file name (None when it does not exist)."""
    try:
        text = resources.files("fwav_ident.schemas").joinpath(name).read_text(encoding="utf-8")
    except (FileNotFoundError, OSError):
        return None
    return json.loads(text)


def resolve_ref(node: dict[str, Any], common: dict[str, Any]) -> dict[str, Any]:
    """A schema node with its ``$ref`` (into ``sidecar_common.json``) merged in."""
    ref = node.get("$ref")
    if not ref:
        return node
    doc, _, pointer = ref.partition("#")
    base = common if doc == "sidecar_common.json" or not doc else (load_schema(doc) or {})
    target: Any = base
    for part in [p for p in pointer.split("/") if p]:
        target = target.get(part, {}) if isinstance(target, dict) else {}
    merged = {**resolve_ref(target, common), **{k: v for k, v in node.items() if k != "$ref"}}
    return merged


def type_of(node: dict[str, Any]) -> str:
    """The JSON type of a schema node, in words."""
    if "const" in node:
        return f"`{node['const']}`"
    t = node.get("type", "")
    if isinstance(t, list):
        t = " or ".join(t)
    if t == "array" and isinstance(node.get("items"), dict) and node["items"].get("type"):
        t = f"list of {node['items']['type']}"
    return t or "any"


def allowed(node: dict[str, Any]) -> str:
    """The allowed values or range of a schema node, in words."""
    parts = []
    if "enum" in node:
        parts.append(", ".join(f"`{v}`" for v in node["enum"]))
    for key, word in (("minimum", ">="), ("exclusiveMinimum", ">"), ("maximum", "<="),
                      ("exclusiveMaximum", "<")):
        if key in node:
            parts.append(f"{word} {node[key]}")
    if node.get("minLength") and node.get("type") == "string":
        parts.append("non-empty")
    if node.get("maxLength") == 1:
        parts.append("one character")
    return "; ".join(parts)


def _conditional(node: dict[str, Any]) -> set[str]:
    then = node.get("then") or {}
    return set(then.get("required", []))


def _rows(node: dict[str, Any], common: dict[str, Any], prefix: str,
          required_parent: bool) -> Iterable[tuple[str, str, str, str, str]]:
    props = node.get("properties") or {}
    required = set(node.get("required", []))
    conditional = _conditional(node)
    for key, child in props.items():
        child = resolve_ref(child, common)
        dotted = f"{prefix}{key}"
        if key in required and required_parent:
            req = "yes"
        elif key in required:
            req = "yes, when the parent is given"
        elif key in conditional:
            req = "conditionally"
        else:
            req = ""
        sub = child.get("properties")
        refs = {v.get("$ref") for v in (sub or {}).values()}
        if sub and len(refs) == 1 and None not in refs:
            # a mapping of keys of one shared shape (columns:, signals:): one row, keys listed
            names = ", ".join(f"`{k}`" for k in sub)
            yield (dotted, "mapping", req, f"keys {names}", child.get("description", ""))
            continue
        if sub:
            yield (dotted, "mapping", req, "", child.get("description", ""))
            yield from _rows(child, common, dotted + ".", req == "yes")
        else:
            yield (dotted, type_of(child), req, allowed(child), child.get("description", ""))


def sidecar_keys(kind: str) -> str:
    """Markdown table of every key a ``kind`` sidecar accepts, from its JSON schema."""
    name = f"sidecar_{kind}.json"
    schema = load_schema(name)
    if schema is None:
        return f"_No schema `{name}` in this version of the package._"
    common = load_schema("sidecar_common.json") or {}
    lines = [f"From `src/fwav_ident/schemas/{name}`. Unknown keys at any depth are an error.", "",
             "| key | type | required | allowed | description |", "|---|---|---|---|---|"]
    for row in _rows(schema, common, "", True):
        lines.append("| " + " | ".join(_cell(c) for c in
                                        (f"`{row[0]}`", row[1], row[2], row[3], row[4])) + " |")
    return "\n".join(lines)


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


# ---------------------------------------------------------------------------------------------
# QC codes
# ---------------------------------------------------------------------------------------------

def qc_codes() -> str:
    """Markdown table of the problem-code registry."""
    from fwav_ident import qc_codes as registry

    lines = ["| code | severity | recorded by | meaning |", "|---|---|---|---|"]
    for c in registry.codes():
        lines.append(f"| `{c.code}` | {_cell(c.severity)} | {c.source} | {_cell(c.meaning)} |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------------------------

def _module(name: str):
    try:
        return importlib.import_module(name)
    except ImportError:
        return None


def parameter_declarations(model: str) -> dict[str, dict[str, str]]:
    """``{form: {parameter: unit}}`` as the code declares it for ``model`` (empty if none).

    Looked up, in this order, in ``fwav_ident.fitting.<model>`` and ``fwav_ident.models.<model>``:
    ``PARAMETER_UNITS`` (``{form: {name: unit}}``), ``FORMS`` as ``{form: (fn, names, units)}``
    (the battery's alternatives in ``models.battery_alt``), and ``FORM`` with ``UNITS``.
    """
    found: dict[str, dict[str, str]] = {}
    for modname in (f"fwav_ident.fitting.{model}", f"fwav_ident.models.{model}",
                    f"fwav_ident.models.{model}_alt"):
        mod = _module(modname)
        if mod is None:
            continue
        units = getattr(mod, "PARAMETER_UNITS", None)
        if isinstance(units, dict):
            for form, table in units.items():
                if isinstance(table, dict):
                    found.setdefault(form, dict(table))
        forms = getattr(mod, "FORMS", None)
        if isinstance(forms, dict):
            for form, entry in forms.items():
                if isinstance(entry, tuple) and len(entry) >= 3 and isinstance(entry[2], dict):
                    found.setdefault(form, dict(entry[2]))
        form, table = getattr(mod, "FORM", None), getattr(mod, "UNITS", None)
        if isinstance(form, str) and isinstance(table, dict):
            found.setdefault(form, dict(table))
    return found


def _bounds(model: str) -> dict[str, tuple[float, float]]:
    mod = _module(f"fwav_ident.fitting.{model}")
    bounds = getattr(mod, "BOUNDS", None) if mod is not None else None
    return dict(bounds) if isinstance(bounds, dict) else {}


def parameters(model: str, form: str | None = None) -> str:
    """Markdown table of the parameters of a model's forms (one form, or all)."""
    decl = parameter_declarations(model)
    if form is not None:
        decl = {form: decl[form]} if form in decl else {}
    if not decl:
        what = f"form `{form}` of " if form else ""
        return f"_The code declares no parameters for {what}model `{model}` in this version._"
    bounds = _bounds(model)
    lines = [f"As declared in the code (`fwav_ident.fitting.{model}` / `fwav_ident.models`):", "",
             "| form | parameter | unit | fit bounds |", "|---|---|---|---|"]
    for f, table in decl.items():
        for name, unit in table.items():
            b = bounds.get(name)
            btxt = f"[{b[0]:g}, {b[1]:g}]" if isinstance(b, tuple) and len(b) == 2 else ""
            lines.append(f"| `{f}` | `{name}` | {_cell(unit)} | {btxt} |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# the rewrite
# ---------------------------------------------------------------------------------------------

GENERATORS: dict[str, Callable[..., str]] = {
    "sidecar-keys": sidecar_keys,
    "qc-codes": qc_codes,
    "parameters": parameters,
}


def render(text: str, problems: list[str] | None = None, where: str = "") -> str:
    """Return ``text`` with every generated block rewritten from the code."""
    def one(m: re.Match[str]) -> str:
        name, *args = m.group("spec").split()
        gen = GENERATORS.get(name)
        if gen is None:
            if problems is not None:
                problems.append(f"{where}: unknown generated block {name!r}; known: "
                                f"{', '.join(GENERATORS)}")
            return m.group(0)
        return f"{m.group('begin')}\n{gen(*args).rstrip()}\n{m.group('end')}"
    return BLOCK.sub(one, text)


def docs_dir() -> Path:
    """The repository's ``docs/`` folder (the package is installed editable from ``src/``)."""
    return Path(__file__).resolve().parents[2] / "docs"


def run(paths: Iterable[Path], check: bool) -> list[str]:
    """Rewrite (or, with ``check``, only compare) the files; return the stale or bad blocks."""
    problems: list[str] = []
    for path in paths:
        old = path.read_text(encoding="utf-8")
        new = render(old, problems, str(path))
        if new != old:
            stale = [m.group("spec") for m, n in zip(BLOCK.finditer(old), BLOCK.finditer(new),
                                                      strict=False) if m.group(0) != n.group(0)]
            if check:
                problems.extend(f"{path}: generated block '{s}' is stale" for s in stale or ["?"])
            else:
                atomic.write_text(path, new)
    return problems


def main(argv: list[str] | None = None) -> int:
    """Command line: rewrite the generated blocks of ``docs/*.md``, or check them."""
    parser = argparse.ArgumentParser(prog="python -m fwav_ident.docs_gen",
                                     description="Regenerate the tables in docs/*.md that are "
                                                 "written from the code.")
    parser.add_argument("files", nargs="*", type=Path,
                        help="Markdown files to process (default: every docs/*.md)")
    parser.add_argument("--check", action="store_true",
                        help="change nothing; exit 1 and name each stale block")
    args = parser.parse_args(argv)
    files = args.files or sorted(docs_dir().glob("*.md"))
    problems = run(files, args.check)
    for p in problems:
        print(p, file=sys.stderr)
    if args.check and problems:
        print("run `python -m fwav_ident.docs_gen` to regenerate", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
