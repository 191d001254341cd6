"""What ``pip install .`` ships follows the tree: the build of the repository holds
every module of ``nsrt_sim/``, ``analytic/`` and ``validation/`` and every parameter set and
committed MJCF file of ``models/`` as ``nsrt_sim/models/`` (the discovery of ``setup.py``),
and nothing of the tests, docs or benchmarks."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _setup_module():
    spec = importlib.util.spec_from_file_location("nsrt_setup", ROOT / "setup.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # defines the discovery; setup() runs only as __main__
    return module


def _tree_modules() -> set[str]:
    """Every ``.py`` file of the shipped top-level folders, as a wheel path."""
    return {p.relative_to(ROOT).as_posix() for top in ("nsrt_sim", "analytic", "validation")
            for p in (ROOT / top).rglob("*.py") if "__pycache__" not in p.parts}


def _model_files() -> set[str]:
    return {f"nsrt_sim/models/{p.name}" for pattern in ("*.toml", "*.xml")
            for p in (ROOT / "models").glob(pattern)}


def test_every_folder_with_modules_is_a_package_the_discovery_finds():
    # a folder of modules without an __init__.py would be left out of the wheel
    found = set(_setup_module().packages())
    folders = {".".join(Path(m).parent.parts) for m in _tree_modules()}
    assert folders <= found, sorted(folders - found)
    assert found - folders == {"nsrt_sim.models"}, sorted(found - folders)


def test_the_build_ships_the_tree_and_the_models(tmp_path):
    # build_py lays out what the wheel holds besides its metadata (pip's wheel is build_py's
    # output zipped); it needs no network and no wheel package
    proc = subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib",
                           str(tmp_path)], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    names = {p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_file()}
    assert _tree_modules() <= names, sorted(_tree_modules() - names)[:10]
    assert _model_files(), "models/ holds the parameter sets"
    assert _model_files() <= names, sorted(_model_files() - names)
    assert {n.split("/")[0] for n in names} == {"nsrt_sim", "analytic", "validation"}
