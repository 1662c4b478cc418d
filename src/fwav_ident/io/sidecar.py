"""Sidecar metadata: find, parse, merge with config defaults and validate (docs/data-contract.md sections 1 and 3).

A log ``raw_data/<kind>/<name>.<ext>`` carries its metadata in ``<name>.yaml`` beside it (the
``.tlog`` and ``.bin`` of one flight share one sidecar). Values from config ``defaults.<kind>`` are
deep-merged *under* the sidecar (the sidecar wins), and the contract's own defaults under those.
The merged dict is validated against ``schemas/sidecar_<kind>.json`` (JSON Schema draft 2020-12,
``additionalProperties: false`` everywhere), so a misspelt key is an error, never ignored.

Every schema violation becomes its own :class:`~fwav_ident.exceptions.Problem`, naming the sidecar
file, the YAML line, the dotted key, what was found and what was expected.
"""

from __future__ import annotations

import copy
import datetime as dt
import difflib
import json
import re
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from fwav_ident.exceptions import LogRejected, Problem, printable
from fwav_ident.nomenclature import KINDS

#: Defaults the contract itself sets (below config ``defaults.<kind>``), as dotted paths.
CONTRACT_DEFAULTS: dict[str, dict[str, Any]] = {
    "discharge": {"battery": {"initial_soc": 1.0, "cutoff_V_per_cell": 3.0}},
}

_SCHEMA_BASE = "https://fwav-ident.invalid/schemas/"
_JSON_TYPES = {dict: "a mapping", list: "a list", str: "a string", bool: "a boolean",
               int: "an integer", float: "a number", type(None): "empty (null)"}
_EXPECTED = {"object": "a mapping", "array": "a list", "string": "a string", "boolean": "a boolean (true/false)",
             "integer": "an integer", "number": "a bare number (in the unit the key names)", "null": "null"}


def sidecar_path(log_path: str | Path) -> Path:
    """The sidecar of a log: ``<stem>.yaml`` in the same folder (``x.tlog``, ``x.bin`` -> ``x.yaml``)."""
    p = Path(log_path)
    return p.with_name(p.stem + ".yaml")


# --------------------------------------------------------------------------------------- YAML
class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads YAML 1.2 floats such as ``1e5`` and ``3.6E-7`` as numbers."""


_Loader.yaml_implicit_resolvers = copy.deepcopy(yaml.SafeLoader.yaml_implicit_resolvers)
_FLOAT12 = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT12, list("-+0123456789."))

if getattr(yaml, "__with_libyaml__", False):
    class _FastLoader(yaml.CSafeLoader):
        """The same loader on libyaml's parser (about 10x faster; discovery parses every sidecar)."""

    _FastLoader.yaml_implicit_resolvers = copy.deepcopy(_Loader.yaml_implicit_resolvers)
else:  # pragma: no cover - PyYAML built without libyaml
    _FastLoader = _Loader


#: Largest sidecar read [bytes]; a sidecar is a few hundred bytes of metadata.
MAX_SIDECAR_BYTES = 256 * 1024
#: Deepest nesting of mappings and lists in a sidecar (the schemas need 4).
MAX_YAML_DEPTH = 32
#: Most nodes a sidecar may hold once its aliases are expanded ("billion laughs" guard).
MAX_YAML_NODES = 20_000


def _limit_error(path: Path, code: str, text: str, line: int | None = None) -> LogRejected:
    at = f" line {line}" if line else ""
    return LogRejected(Problem("error", code, f"{printable(path.name)}{at}: {text}",
                               {"file": str(path), **({"line": line} if line else {})}))


def _check_events(text: str, path: Path) -> None:
    """Reject a document nested deeper than :data:`MAX_YAML_DEPTH` before it is composed
    (the composer recurses; the event parser does not)."""
    depth = 0
    for event in yaml.parse(text, Loader=_FastLoader):
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_YAML_DEPTH:
                line = event.start_mark.line + 1 if event.start_mark else None
                raise _limit_error(path, "yaml_too_deep", f"mappings and lists nested more than "
                                   f"{MAX_YAML_DEPTH} levels deep (the depth limit of a sidecar; "
                                   "expected a few levels of keys)", line)
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1


def _expanded_shape(node, limit: int) -> tuple[int, int]:
    """``(nodes, depth)`` of ``node`` with every alias expanded, found without expanding
    (memoised per node); counting stops once above ``limit``. A recursive alias (a node inside
    itself) counts as unbounded."""
    memo: dict[int, tuple[int, int]] = {}
    active: set[int] = set()

    def shape(n) -> tuple[int, int]:
        key = id(n)
        if key in memo:
            return memo[key]
        if key in active:
            return limit + 1, limit + 1
        active.add(key)
        total, height = 1, 1
        if isinstance(n, yaml.MappingNode):
            children = [c for pair in n.value for c in pair]
        elif isinstance(n, yaml.SequenceNode):
            children = n.value
        else:
            children = []
        for c in children:
            size, h = shape(c)
            total += size
            height = max(height, h + 1)
            if total > limit or height > MAX_YAML_DEPTH:
                break
        active.discard(key)
        memo[key] = (total, height)
        return total, height

    return shape(node)


def _parse_yaml(text: str, path: Path) -> tuple[Any, dict[str, int]]:
    """Parse ``text`` within the limits; return the data and a map dotted key -> 1-based line.

    Raises
    ------
    LogRejected
        ``yaml_syntax``, ``yaml_too_deep`` (more than :data:`MAX_YAML_DEPTH` levels),
        ``yaml_alias_limit`` (more than :data:`MAX_YAML_NODES` nodes with aliases expanded),
        ``duplicate_key``.
    """
    try:
        _check_events(text, path)
        loader = _FastLoader(text)
        try:
            node = loader.get_single_node()
            nodes, depth = _expanded_shape(node, MAX_YAML_NODES) if node is not None else (0, 0)
            if nodes > MAX_YAML_NODES:
                raise _limit_error(path, "yaml_alias_limit", f"more than {MAX_YAML_NODES} values once "
                                   f"its aliases (*name) are expanded, or an alias inside itself (the "
                                   "alias-expansion limit of a sidecar; expected plain metadata keys)")
            if depth > MAX_YAML_DEPTH:
                raise _limit_error(path, "yaml_too_deep", f"nested more than {MAX_YAML_DEPTH} levels "
                                   "deep once its aliases are expanded (the depth limit of a sidecar)")
            data = loader.construct_document(node) if node is not None else None
        finally:
            loader.dispose()
        lines: dict[str, int] = {}
        problems: list[Problem] = []
        _walk_nodes(node, "", lines, problems, path)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        line = mark.line + 1 if mark is not None else None
        what = printable(" ".join(str(getattr(exc, "problem", None) or exc).split())[:200])
        if "nesting depth" in what:  # libyaml's own guard (1000 levels), before ours
            raise _limit_error(path, "yaml_too_deep", f"mappings and lists nested more than "
                               f"{MAX_YAML_DEPTH} levels deep (the depth limit of a sidecar; "
                               "expected a few levels of keys)", line) from exc
        at = f" line {line}" if line else ""
        raise LogRejected(Problem("error", "yaml_syntax",
                                  f"{printable(path.name)}{at}: YAML syntax error: {what} (expected a YAML "
                                  "mapping of keys)",
                                  {"file": str(path), **({"line": line} if line else {})})) from exc
    except RecursionError as exc:  # not expected after the depth check; never let it escape
        raise _limit_error(path, "yaml_too_deep", "nested too deeply to parse (the depth limit of a "
                           "sidecar)") from exc
    if problems:
        raise LogRejected(problems)
    return data, lines


def read_sidecar_text(path: Path) -> str:
    """The text of a sidecar, at most :data:`MAX_SIDECAR_BYTES` (UTF-8, a BOM accepted).

    Raises
    ------
    LogRejected
        ``sidecar_unreadable`` or ``sidecar_too_large``.
    """
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_SIDECAR_BYTES + 1)
    except OSError as exc:
        raise LogRejected(Problem("error", "sidecar_unreadable", f"{printable(path.name)}: cannot be "
                                  f"read ({exc.strerror or exc})", {"file": str(path)})) from exc
    if len(raw) > MAX_SIDECAR_BYTES:
        raise _limit_error(path, "sidecar_too_large", f"larger than {MAX_SIDECAR_BYTES // 1024} KiB "
                           "(the size limit of a sidecar; expected a few lines of metadata)")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise LogRejected(Problem("error", "sidecar_unreadable", f"{printable(path.name)} line {line}: "
                                  f"cannot be read as UTF-8 text (byte 0x{raw[exc.start]:02x} at offset "
                                  f"{exc.start})", {"file": str(path), "line": line,
                                                    "offset": exc.start})) from exc


def parse_bounded(path: str | Path) -> Any:
    """Read and parse one sidecar within the size, depth and alias limits (no validation).

    Raises
    ------
    LogRejected
        As :func:`read_sidecar_text` and :func:`_parse_yaml`.
    """
    path = Path(path)
    return _parse_yaml(read_sidecar_text(path), path)[0]


def _walk_nodes(node, prefix: str, lines: dict[str, int], problems: list[Problem], path: Path) -> None:
    """Record the line of every key and reject duplicated keys (PyYAML would keep the last silently)."""
    if not isinstance(node, yaml.MappingNode):
        return
    seen: set[str] = set()
    for key_node, value_node in node.value:
        key = f"{prefix}{key_node.value}"
        line = key_node.start_mark.line + 1
        if key in seen:
            problems.append(Problem("error", "duplicate_key",
                                    f"{printable(path.name)} line {line}: key {key} appears twice (expected each key once)",
                                    {"file": str(path), "line": line, "key": key}))
        seen.add(key)
        lines.setdefault(key, line)
        _walk_nodes(value_node, key + ".", lines, problems, path)


def _normalise(value: Any) -> Any:
    """Make YAML data JSON-like: timestamps to ISO strings (UTC as ``Z``), keys to strings."""
    if isinstance(value, dict):
        return {str(k): _normalise(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_normalise(v) for v in value]
    if isinstance(value, dt.datetime):
        text = value.isoformat()
        return text[:-6] + "Z" if text.endswith("+00:00") else text
    if isinstance(value, dt.date):
        return value.isoformat()
    return value


# ------------------------------------------------------------------------------ merging defaults
def deep_merge(base: dict, over: dict) -> dict:
    """Return ``base`` updated by ``over`` recursively (``over`` wins; neither input is modified)."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def leaves_from(defaults: dict, own: dict, prefix: str = "") -> list[str]:
    """Dotted paths of the leaves of ``defaults`` that ``own`` does not set (taken from defaults)."""
    used: list[str] = []
    for key, value in defaults.items():
        path = f"{prefix}{key}"
        if key not in own:
            if isinstance(value, dict) and value:
                used.extend(leaves_from(value, {}, path + "."))
            else:
                used.append(path)
        elif isinstance(value, dict) and isinstance(own[key], dict):
            used.extend(leaves_from(value, own[key], path + "."))
    return used


# -------------------------------------------------------------------------------------- schemas
@cache
def _schema_text(name: str) -> dict:
    return json.loads(resources.files("fwav_ident.schemas").joinpath(name).read_text(encoding="utf-8"))


def schema_for(kind: str) -> dict:
    """The JSON schema of a sidecar of ``kind`` (a dict; references resolve via :func:`validator_for`)."""
    if kind not in KINDS:
        raise ValueError(f"unknown log kind {kind!r}, expected one of {', '.join(KINDS)}")
    return copy.deepcopy(_schema_text(f"sidecar_{kind}.json"))


@cache
def validator_for(kind: str):
    """A draft 2020-12 validator for ``kind``, with ``sidecar_common.json`` resolvable."""
    from jsonschema import Draft202012Validator
    from jsonschema.validators import extend
    from referencing import Registry, Resource

    common = _schema_text("sidecar_common.json")
    registry = Registry().with_resource(_SCHEMA_BASE + "sidecar_common.json", Resource.from_contents(common))
    schema = schema_for(kind)
    Draft202012Validator.check_schema(schema)
    # an integer field takes an integer only: ``cells_series: 2.0`` or ``1.0e+308`` is a wrong type
    checker = Draft202012Validator.TYPE_CHECKER.redefine(
        "integer", lambda _checker, value: isinstance(value, int) and not isinstance(value, bool))
    strict = extend(Draft202012Validator, type_checker=checker)
    return strict(schema, registry=registry)


def _dotted(parts) -> str:
    return ".".join(str(p) for p in parts) or "(top level)"


def _found(value: Any) -> str:
    text = repr(value) if not isinstance(value, (dict, list)) else _JSON_TYPES[type(value)]
    return f"{_JSON_TYPES.get(type(value), type(value).__name__)} ({text[:60]})"


def _schema_problems(error, ctx: _Context) -> list[Problem]:
    """Translate one jsonschema error into one Problem per offending key."""
    path = list(error.absolute_path)
    key = _dotted(path)
    v = error.validator
    if v == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        out = []
        for extra in sorted(set(error.instance) - set(allowed)):
            full = _dotted([*path, extra])
            hint = difflib.get_close_matches(extra, allowed, n=1)
            did = f" (did you mean {hint[0]}?)" if hint else ""
            out.append(ctx.problem("unknown_key", full, f"unknown key {full}{did}; allowed keys "
                                   f"{'under ' + key if path else 'at the top level'}: {', '.join(allowed)}"))
        return out
    if v == "required":
        missing = [k for k in error.validator_value if k not in error.instance]
        return [ctx.problem("missing_field", _dotted([*path, k]),
                            f"required field {_dotted([*path, k])} is missing "
                            f"(not in the sidecar nor in config defaults.{ctx.kind})") for k in missing]
    if v == "type":
        expected = error.validator_value
        expected = [expected] if isinstance(expected, str) else expected
        want = " or ".join(_EXPECTED.get(t, t) for t in expected)
        return [ctx.problem("wrong_type", key, f"{key} is {_found(error.instance)}, expected {want}",
                            found=type(error.instance).__name__, expected=expected)]
    if v == "const" and path == ["kind"]:
        return [ctx.problem("kind_mismatch", key, f"kind is {error.instance!r} but the log is in the "
                            f"{ctx.kind}/ folder (expected kind: {ctx.kind})")]
    if v == "enum":
        return [ctx.problem("bad_value", key, f"{key} is {error.instance!r}, expected one of "
                            f"{', '.join(map(str, error.validator_value))}")]
    if v in ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum", "minLength", "maxLength", "minItems"):
        words = {"minimum": ">=", "maximum": "<=", "exclusiveMinimum": ">", "exclusiveMaximum": "<",
                 "minLength": "length >=", "maxLength": "length <=", "minItems": "items >="}
        return [ctx.problem("bad_value", key, f"{key} is {error.instance!r}, expected {words[v]} "
                            f"{error.validator_value}")]
    return [ctx.problem("schema_violation", key, f"{key}: {' '.join(error.message.split())}")]


class _Context:
    """Where problems of one sidecar point to: its file, lines and which keys came from defaults."""

    def __init__(self, path: Path, kind: str, lines: dict[str, int], from_defaults: set[str], exists: bool):
        self.path, self.kind, self.lines = path, kind, lines
        self.from_defaults, self.exists = from_defaults, exists

    def problem(self, code: str, key: str, text: str, **extra: Any) -> Problem:
        where: dict[str, Any] = {"file": str(self.path), "key": key, **extra}
        line = self.lines.get(key)
        if line is None and "." in key:  # a missing child: point at its parent
            line = self.lines.get(key.rsplit(".", 1)[0])
        name = printable(self.path.name)
        origin = name if self.exists else f"{name} (missing)"
        if line is not None:
            where["line"] = line
            origin += f" line {line}"
        if any(key == d or key.startswith(d + ".") for d in self.from_defaults):
            origin += f" (value from config defaults.{self.kind})"
        elif any(d.startswith(key + ".") for d in self.from_defaults):
            origin += f" (partly from config defaults.{self.kind})"
        return Problem("error", code, f"{origin}: {text}", where)


def _check_recorded(meta: dict, ctx: _Context) -> list[Problem]:
    value = meta.get("recorded")
    if not isinstance(value, str):
        return []  # a wrong type is reported by the schema
    try:
        dt.datetime.fromisoformat(value)
    except ValueError:
        return [ctx.problem("wrong_type", "recorded", f"recorded is {value!r}, expected an ISO-8601 "
                            "timestamp such as 2026-03-14T10:22:00Z", found="str", expected="iso8601")]
    return []


def validate_metadata(meta: dict, kind: str, ctx: _Context) -> list[Problem]:
    """All schema problems of the merged metadata (kind mismatch first), in document order."""
    problems: list[Problem] = []
    if "kind" in meta and meta["kind"] != kind:
        problems.append(ctx.problem("kind_mismatch", "kind", f"kind is {meta['kind']!r} but the log is in "
                                    f"the {kind}/ folder (expected kind: {kind})"))
    errors = sorted(validator_for(kind).iter_errors(meta), key=lambda e: (list(map(str, e.absolute_path)),
                                                                           e.validator))
    seen: set[tuple[str, str]] = set()
    for err in errors:
        if list(err.absolute_path) == ["kind"] and problems and problems[0].code == "kind_mismatch":
            continue
        for problem in _schema_problems(err, ctx):
            if (problem.code, problem.where["key"]) not in seen:  # "required" repeats per missing key
                seen.add((problem.code, problem.where["key"]))
                problems.append(problem)
    problems.extend(_check_recorded(meta, ctx))
    return problems


# ------------------------------------------------------------------------------------ public API
def load_sidecar(log_path: str | Path, kind: str,
                 defaults: dict | None = None) -> tuple[dict, list[str], list[Problem]]:
    """Read, merge and validate the sidecar of ``log_path``.

    Parameters
    ----------
    log_path : str or Path
        The log (``raw_data/<kind>/<name>.<ext>``); its sidecar is ``<name>.yaml`` beside it.
    kind : str
        The log kind, i.e. the folder the log is in (``nomenclature.KINDS``).
    defaults : dict, optional
        Config ``defaults.<kind>``, deep-merged under the sidecar (the sidecar wins). The contract's
        own defaults (:data:`CONTRACT_DEFAULTS`) are merged under those.

    Returns
    -------
    metadata : dict
        The merged, validated metadata (JSON-compatible; ``recorded`` is an ISO-8601 string).
    defaults_used : list of str
        Dotted paths of the values taken from defaults, e.g. ``battery.cutoff_V_per_cell``.
    problems : list of Problem
        Non-fatal findings (a missing sidecar fully covered by defaults is a warning).

    Raises
    ------
    LogRejected
        With every problem found: ``sidecar_missing``, ``yaml_syntax``, ``duplicate_key``,
        ``unknown_key``, ``wrong_type``, ``kind_mismatch``, ``missing_field``, ``bad_value``.
    """
    log_path = Path(log_path)
    path = sidecar_path(log_path)
    exists = path.is_file()
    own: Any = {}
    lines: dict[str, int] = {}
    if exists:
        own, lines = _parse_yaml(read_sidecar_text(path), path)
        own = {} if own is None else _normalise(own)
        if not isinstance(own, dict):
            raise LogRejected(Problem("error", "wrong_type", f"{printable(path.name)}: the sidecar is {_found(own)}, "
                                      "expected a mapping of keys (kind: ..., ...)",
                                      {"file": str(path), "key": "(top level)"}))
    base = deep_merge(CONTRACT_DEFAULTS.get(kind, {}), _normalise(defaults or {}))
    meta = deep_merge(base, own)
    defaults_used = leaves_from(base, own)
    problems: list[Problem] = []
    if not exists:
        meta.setdefault("kind", kind)
    ctx = _Context(path, kind, lines, set(defaults_used), exists)
    errors = validate_metadata(meta, kind, ctx)
    if not exists:
        if errors:
            missing = [p.where.get("key") for p in errors if p.code == "missing_field"]
            need = f" (missing: {', '.join(missing)})" if missing else ""
            head = Problem("error", "sidecar_missing", f"no sidecar {printable(path.name)} next to {printable(log_path.name)}, and "
                           f"config defaults.{kind} do not supply every required field{need}",
                           {"file": str(path)})
            raise LogRejected([head, *errors])
        problems.append(Problem("warning", "sidecar_missing", f"no sidecar {printable(path.name)} next to "
                                f"{printable(log_path.name)}; all metadata taken from config defaults.{kind}",
                                {"file": str(path)}))
    if errors:
        raise LogRejected(errors)
    return meta, defaults_used, problems
