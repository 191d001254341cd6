"""The shipped packages follow the tree: every package under ``nsrt_sim/``, ``analytic/`` and
``validation/``, found by setuptools, plus ``nsrt_sim.models``, which is the repository's
top-level ``models/`` folder (the parameter sets and the committed MJCF files).

Everything else of the build is in ``pyproject.toml``; this file exists only because
``[tool.setuptools.packages.find]`` cannot add a package that is a folder elsewhere.
"""

from pathlib import Path

from setuptools import find_packages, setup

#: The top-level packages of the tree (their sub-packages are found).
TOP_LEVEL = ("nsrt_sim", "analytic", "validation")
#: The data package mapped onto the repository's ``models/`` folder, and its files.
MODELS = "nsrt_sim.models"
MODEL_FILES = ["*.toml", "*.xml"]


def packages() -> list[str]:
    """Every package of :data:`TOP_LEVEL` (a folder with an ``__init__.py``) and
    :data:`MODELS`."""
    found = find_packages(where=str(Path(__file__).resolve().parent),
                          include=[p for top in TOP_LEVEL for p in (top, f"{top}.*")])
    return sorted(found) + [MODELS]


if __name__ == "__main__":
    setup(packages=packages(), package_dir={MODELS: "models"},
          package_data={MODELS: MODEL_FILES})
