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


@pytest.fixture(scope="session", autouse=True)
def _cwd_outside_the_repository(tmp_path_factory):
    # MuJoCo writes MUJOCO_LOG.TXT into the working directory on a warning, and the CLI's
    # default --out folders are relative: run every test from a scratch folder (no test
    # uses a path relative to the working directory).
    import os

    old = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("cwd"))
    yield
    os.chdir(old)


@pytest.fixture(params=["numpy", "numba"])
def analytic_path(request, monkeypatch):
    """Run a test on both implementations of the analytic model's forces-only calls: the
    vectorised numpy path and the compiled per-sample loop (analytic.reference), switched by
    the documented environment variable NSRT_SIM_NO_NUMBA. The compiled one is skipped when
    numba (the [fast] extra) is not installed."""
    from analytic.reference import NO_NUMBA_ENV, numba_available

    if request.param == "numba":
        if not numba_available():
            pytest.skip("numba not installed (pip install -e '.[fast]')")
        monkeypatch.delenv(NO_NUMBA_ENV, raising=False)
    else:
        monkeypatch.setenv(NO_NUMBA_ENV, "1")
    return request.param
