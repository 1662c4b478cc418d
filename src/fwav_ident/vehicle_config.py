"""The vehicle section of the configuration (``config/vehicle.yaml``) turned into model objects.

Config parsing lives here, not in ``models/``: :mod:`fwav_ident.models.wing` holds the pure
:class:`~fwav_ident.models.wing.Wing` and its physics, this module reads ``vehicle.wings.<name>``
and ``vehicle.body`` and reports a wrong entry with its key path.
"""

from __future__ import annotations

from dataclasses import fields

from fwav_ident.exceptions import ConfigError
from fwav_ident.models.wing import Wing, empty_weight

__all__ = ["wing_from_config", "empty_weight_N"]


def wing_from_config(name: str, vehicle_cfg: dict) -> Wing:
    """Build wing ``name`` from the ``vehicle`` mapping of ``config/vehicle.yaml``.

    Parameters
    ----------
    name : str
        Key under ``vehicle.wings``.
    vehicle_cfg : dict
        The mapping under the top-level ``vehicle:`` key (or the whole file; ``vehicle`` is
        unwrapped if present).

    Returns
    -------
    Wing

    Raises
    ------
    ConfigError
        Unknown wing name or an entry that is not a valid :class:`Wing` field.
    """
    cfg = vehicle_cfg.get("vehicle", vehicle_cfg)
    wings = cfg.get("wings", {})
    if name not in wings:
        raise ConfigError(f"config/vehicle.yaml: vehicle.wings has no wing {name!r}; "
                          f"found {sorted(wings)}")
    entry = {k: v for k, v in wings[name].items() if k != "source"}
    allowed = {f.name for f in fields(Wing)} - {"name"}
    unknown = sorted(set(entry) - allowed)
    if unknown:
        raise ConfigError(f"config/vehicle.yaml: vehicle.wings.{name} has unknown keys {unknown}; "
                          f"expected a subset of {sorted(allowed)}")
    return Wing(name=name, **{k: float(v) for k, v in entry.items()})


def empty_weight_N(wing: Wing, vehicle_cfg: dict) -> float:
    """Vehicle weight without battery when flying ``wing`` (both wings).

    ``W_0 = baseline_weight_N - 2 g m_baseline_wing + 2 g m_wing`` with the baseline of
    [Roberts2019, sec. Results]
    (2.65 N with wing C, all flight systems, no battery; see config/vehicle.yaml ``body``).

    Parameters
    ----------
    wing : Wing
        The wing flown.
    vehicle_cfg : dict
        The ``vehicle`` mapping of config/vehicle.yaml.

    Returns
    -------
    float
        Weight without battery. [N]
    """
    cfg = vehicle_cfg.get("vehicle", vehicle_cfg)
    body = cfg["body"]
    base = wing_from_config(body["baseline_wing"], cfg)
    return float(empty_weight(wing.mass_kg, float(body["baseline_weight_N"]), base.mass_kg,
                              float(body.get("gravity_m_s2", 9.80665))))
