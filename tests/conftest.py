"""Fixtures shared by the test modules: the two shipped parameter sets (frozen, read-only)."""

import pytest

from nsrt_sim.params import load_params, without_drive


@pytest.fixture(scope="session")
def nsrt():
    """The NSRT set with prismatic legs (its [drive] table ignored, as the engines'
    comparisons run it); the drive-train tests load the table themselves."""
    return without_drive(load_params("nsrt"))


@pytest.fixture(scope="session")
def tsai():
    return load_params("tsai2000")
