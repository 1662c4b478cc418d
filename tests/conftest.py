"""Shared fixtures: seeded generators and paths built from ``__file__``."""

from __future__ import annotations

import os
import sys
from pathlib import Path

# One BLAS/OpenMP thread in every test process and in the subprocesses the tests start (Snakemake,
# Sphinx), as in the workflow's jobs (Snakefile) unless the caller chose otherwise. Set before
# numpy is imported: OpenBLAS reads it once at load time. The cycle solver's Anderson step solves
# many small least-squares problems (1056 x 5); with two OpenBLAS threads per process (two xdist
# workers on two cores) the hand-offs cost more than the work: 60 cycle solves of wing C took
# 2.05 s of CPU with the default threads and 0.85-0.92 s with one, the same lift to the last bit.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
             "VECLIB_MAXIMUM_THREADS"):
    os.environ.setdefault(_var, "1")
if "numpy" in sys.modules:   # a plugin imported it first: limit the loaded BLAS instead
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=int(os.environ["OPENBLAS_NUM_THREADS"]), user_api="blas")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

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
