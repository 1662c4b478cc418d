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
