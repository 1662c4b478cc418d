"""Fit options: validate ``fit.<model>`` against its strict schema and merge over the defaults."""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

from fwav_ident.exceptions import ConfigError


def check_options(model: str, options: dict[str, Any] | None, defaults: dict[str, Any]) -> dict[str, Any]:
    """Validate ``options`` against ``schemas/fit_<model>.json`` and merge them over ``defaults``.

    Raises
    ------
    ConfigError
        Listing every violation with its key.
    """
    import jsonschema

    text = resources.files("fwav_ident.schemas").joinpath(f"fit_{model}.json").read_text("utf-8")
    errors = sorted(jsonschema.Draft202012Validator(json.loads(text)).iter_errors(options or {}), key=str)
    if errors:
        raise ConfigError(f"config fit.{model}: " + "; ".join(
            f"{'.'.join(map(str, e.absolute_path)) or '(top)'}: {e.message}" for e in errors))
    return {**defaults, **(options or {})}
