"""Unit conversion: the exact fast path agrees with pint, and everything else still goes to pint."""

from __future__ import annotations

import pytest

from fwav_ident.io import units


@pytest.mark.parametrize("pair", sorted(units._EXACT))
def test_fast_factor_equals_pint_bit_for_bit(pair):
    unit, target = pair
    ureg = units.registry()
    src, dst = ureg.Unit(unit), ureg.Unit(target)
    assert src.dimensionality == dst.dimensionality
    zero = ureg.Quantity(0.0, src).to(dst).magnitude
    one = ureg.Quantity(1.0, src).to(dst).magnitude
    assert zero == 0.0
    assert units._EXACT[pair] == one - zero  # exact: results do not depend on the path taken
    assert units.factor_offset(unit, target) == (one - zero, 0.0)


def test_other_units_go_through_pint():
    factor, offset = units.factor_offset("degF", "degC")
    assert factor == pytest.approx(5.0 / 9.0, rel=1e-12)
    assert offset == pytest.approx(-160.0 / 9.0, rel=1e-12)
    assert units.factor_offset("ozf*in", "N*m")[0] == pytest.approx(0.00706155181422, rel=1e-9)


@pytest.mark.parametrize("unit, target, code", [("furlongs_per_blorp", "s", "unknown_unit"),
                                                 ("V", "A", "wrong_dimension"),
                                                 ("ms", "V", "wrong_dimension")])
def test_bad_units_still_rejected(unit, target, code):
    with pytest.raises(units.UnitProblem) as exc:
        units.factor_offset(unit, target)
    assert exc.value.code == code
    assert repr(unit) in str(exc.value)


def test_shipped_spellings_do_not_build_the_registry():
    """A CSV job whose columns use the shipped spellings never pays for pint's registry."""
    units.registry.cache_clear()
    units.factor_offset.cache_clear()
    for pair in (("ms", "s"), ("mN*m", "N*m"), ("rpm", "rad/s"), ("deg", "rad"), ("s", "s")):
        units.factor_offset(*pair)
    assert units.registry.cache_info().currsize == 0
