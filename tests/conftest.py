"""Shared fixtures: seeded generators and paths built from ``__file__``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent
DATA = TESTS / "data"
REALDATA = DATA / "realdata"


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator: every test that draws noise takes it from here."""
    return np.random.default_rng(20261213)


@pytest.fixture
def repo() -> Path:
    return REPO


@pytest.fixture
def realdata() -> Path:
    return REALDATA


@pytest.fixture(scope="session")
def vehicle_ctx():
    """Vehicle context for the integration tests of the vehicle model: config/vehicle.yaml,
    config/mission.yaml with the reduced trim box and surrogate grid, and the synthetic lab's known
    servo, geartrain and battery parameters (the fits recover them)."""
    import copy

    import yaml

    from fwav_ident.simulation import tradespace
    from fwav_ident.simulation.trim import REDUCED_SURROGATE, REDUCED_TRIM
    from fwav_ident.synth.discharge import TRUTH as battery
    from fwav_ident.synth.dynamometer import TRUTH as servo
    from fwav_ident.synth.geartrain import TRUTH as geartrain

    def load(name):
        return yaml.safe_load((REPO / "config" / name).read_text(encoding="utf-8"))

    mission = copy.deepcopy(load("mission.yaml")["mission"])
    mission["trim"] = copy.deepcopy(REDUCED_TRIM)
    mission["surrogate"] = {**mission["surrogate"], **copy.deepcopy(REDUCED_SURROGATE)}
    return tradespace.Context(servo=servo, geartrain=geartrain, battery=battery, n_s=2,
                              vehicle=load("vehicle.yaml")["vehicle"], mission=mission)
