"""Unit conversion at the edges, through pint.

Sidecars name units as strings (``ms``, ``mN*m``, ``rpm``, ``ozf*in``, ``degC``); readers convert
every column to its canonical SI unit with :func:`convert` and report unknown units or units of the
wrong dimension as :class:`UnitProblem`.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

#: Exact ``(unit, target) -> factor`` of the spellings the shipped logs and sidecars use, so a job
#: that meets only these never builds the pint registry (about 1-3 s of CPU per process: pint's
#: import and its definition files). Every entry equals pint's own answer bit for bit
#: (tests/test_io_units.py); any other pair goes through pint.
_EXACT: dict[tuple[str, str], float] = {
    **{(u, u): 1.0 for u in ("s", "V", "A", "N*m", "rad/s", "rad", "Hz", "N", "m/s", "m")},
    ("ms", "s"): 1e-3, ("us", "s"): 1e-6, ("min", "s"): 60.0,
    ("mA", "A"): 1e-3, ("mV", "V"): 1e-3, ("mN*m", "N*m"): 1e-3, ("mN", "N"): 1e-3,
    ("deg", "rad"): np.pi / 180.0, ("mrad", "rad"): 1e-3,
    ("rpm", "rad/s"): 2.0 * np.pi / 60.0, ("deg/s", "rad/s"): np.pi / 180.0,
    ("kHz", "Hz"): 1e3, ("mm", "m"): 1e-3, ("cm", "m"): 1e-2,
}


class UnitProblem(ValueError):
    """``code`` is ``unknown_unit`` or ``wrong_dimension``; the message says what was expected."""

    def __init__(self, code: str, message: str):
        self.code = code
        super().__init__(message)


@lru_cache(maxsize=1)
def registry():
    """The package's single pint registry (created on first use)."""
    import pint

    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    ureg.define("counts = [] = count")
    return ureg


@lru_cache(maxsize=256)
def factor_offset(unit: str, target: str) -> tuple[float, float]:
    """Return ``(factor, offset)`` with ``target_value = raw * factor + offset``.

    Raises
    ------
    UnitProblem
        If ``unit`` is not known to pint, or has another dimension than ``target``.
    """
    if (unit, target) in _EXACT:
        return _EXACT[(unit, target)], 0.0
    import pint

    ureg = registry()
    try:
        src = ureg.Unit(unit)
    except (pint.UndefinedUnitError, pint.errors.DefinitionSyntaxError, ValueError, TypeError,
            AttributeError, AssertionError) as exc:
        raise UnitProblem("unknown_unit", f"unit {unit!r} is not known to the units library "
                          f"(expected a unit convertible to {target!r}, e.g. {target})") from exc
    dst = ureg.Unit(target)
    if src.dimensionality != dst.dimensionality:
        raise UnitProblem("wrong_dimension", f"unit {unit!r} has dimension {src.dimensionality}, "
                          f"expected a unit of {dst.dimensionality} convertible to {target!r}")
    zero = ureg.Quantity(0.0, src).to(dst).magnitude
    one = ureg.Quantity(1.0, src).to(dst).magnitude
    return float(one - zero), float(zero)


def convert(values, unit: str, target: str) -> np.ndarray:
    """Convert ``values`` from ``unit`` to ``target`` (vectorised, float64)."""
    factor, offset = factor_offset(unit, target)
    arr = np.asarray(values, dtype=np.float64)
    if factor == 1.0 and offset == 0.0:
        return arr
    return arr * factor + offset
