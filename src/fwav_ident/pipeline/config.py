"""Load and validate the workflow configuration against strict JSON schemas.

The main file is checked by ``schemas/config.json``; each stage section (``vehicle``, ``mission``,
``driveline``, ``flight``) by ``schemas/config_<section>.json`` and each ``fit.<model>`` by
``schemas/fit_<model>.json`` when those schemas exist. Every error is reported, with its path.
"""

from __future__ import annotations

import hashlib
import json
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from fwav_ident.exceptions import ConfigError

STAGE_SECTIONS = ("vehicle", "mission", "driveline", "flight", "report", "uncertainty")


@cache
def load_schema(name: str) -> dict[str, Any] | None:
    """A schema shipped in ``fwav_ident/schemas`` (``None`` if the package has no such file)."""
    path = resources.files("fwav_ident").joinpath("schemas", name)
    if not path.is_file():
        return None
    return json.loads(path.read_text(encoding="utf-8"))


#: Top-level switches that may be given on the command line (``--config strict=true``).
FLAGS = ("strict", "allow_failed_fits")
_TRUE, _FALSE = {"true", "yes", "1", "on"}, {"false", "no", "0", "off"}


def coerce_flags(config: dict[str, Any]) -> None:
    """Turn ``--config strict=true`` (which Snakemake passes as a string) into a boolean, in place.

    Any other string is left alone, so the schema still rejects ``strict=maybe``.
    """
    for key in FLAGS:
        value = config.get(key)
        if isinstance(value, str) and value.strip().lower() in _TRUE | _FALSE:
            config[key] = value.strip().lower() in _TRUE


def _errors(instance: Any, schema: dict[str, Any], where: str) -> list[str]:
    from jsonschema import Draft202012Validator

    validator = Draft202012Validator(schema)
    out = []
    for err in sorted(validator.iter_errors(instance), key=lambda e: list(e.absolute_path)):
        path = ".".join(str(p) for p in err.absolute_path)
        out.append(f"{where}{'.' + path if path else ''}: {err.message}")
    return out


def validate_config(config: dict[str, Any], *, source: str = "config") -> None:
    """Raise :class:`ConfigError` listing every schema violation of ``config``."""
    errors = _errors(config, load_schema("config.json"), source)
    for section in STAGE_SECTIONS:
        schema = load_schema(f"config_{section}.json")
        if section in config and schema is not None:
            errors += _errors({section: config[section]}, schema, source)
    for model, options in (config.get("fit") or {}).items():
        schema = load_schema(f"fit_{model}.json")
        if schema is not None:
            errors += _errors(options, schema, f"{source}.fit.{model}")
    if errors:
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(errors))


def _config_key(config: dict[str, Any]) -> str | None:
    """SHA-256 of the configuration's canonical JSON, the shipped schemas and this module's source
    (so a changed schema or validator invalidates it); None for a configuration JSON cannot hold."""
    try:
        text = json.dumps(config, sort_keys=True, separators=(",", ":"), allow_nan=True)
    except (TypeError, ValueError):
        return None
    h = hashlib.sha256(text.encode())
    try:
        schemas = resources.files("fwav_ident").joinpath("schemas")
        for item in sorted((i for i in schemas.iterdir() if i.name.endswith(".json")),
                           key=lambda i: i.name):
            h.update(item.name.encode() + b"\0" + item.read_bytes() + b"\0")
        h.update(Path(__file__).read_bytes())
    except OSError:  # sources not readable as files: no cache
        return None
    return h.hexdigest()


def validate_config_cached(config: dict[str, Any], cache: str | Path, *,
                           source: str = "config") -> None:
    """:func:`validate_config`, skipped when this exact configuration passed it before.

    ``cache`` is a small file holding the key (:func:`_config_key`) of the last configuration that
    passed; a configuration that fails is never recorded, so it is reported at every start. Saves
    importing jsonschema and validating (about 0.1 s of CPU) at every Snakemake start, dry runs
    included. An unreadable or unwritable cache only means validating again.
    """
    path = Path(cache)
    key = _config_key(config)
    if key is not None:
        try:
            if path.read_text(encoding="ascii").strip() == key:
                return
        except (OSError, ValueError):
            pass
    validate_config(config, source=source)
    if key is not None:
        from fwav_ident.atomic import write_text

        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            write_text(path, key + "\n")
        except OSError:  # a read-only working directory: validated again next time
            pass
