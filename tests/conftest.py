"""Fixtures shared by the test modules: the two shipped parameter sets (frozen, read-only)."""

import pytest

from nsrt_sim.params import load_params


@pytest.fixture(scope="session")
def nsrt():
    return load_params("nsrt")


@pytest.fixture(scope="session")
def tsai():
    return load_params("tsai2000")
