"""The import paths and files the documentation is generated from, in one place.

Pure Python (no Sphinx import): read by ``docs/conf.py``, the build-time generator
(``docs/_ext/nsrt_generate.py``) and ``tests/test_docs.py``. A module that moves (a study
out of ``validation``, the CLI into a package) is renamed here and in the API pages that
document it (``docs/api/*.rst``, their ``currentmodule`` lines).
"""

from __future__ import annotations

#: ``module:function`` returning the ``argparse.ArgumentParser`` of ``nsrt-sim``
#: (the CLI reference, sphinx-argparse).
CLI_PARSER = "nsrt_sim.cli:build_parser"

#: Parameter-file key lists: (title, ``module:attribute`` of a ``dict[str, frozenset[str]]``
#: mapping a table name, ``""`` for the top level, to its keys; the documented TOML files
#: whose comments describe the keys, relative to the repository, the first one's
#: description of a key winning).
KEY_LISTS = (
    ("Platform parameter file", "nsrt_sim.params.keys:KNOWN_KEYS",
     ("models/nsrt.toml", "models/tsai2000.toml")),
    ("Tolerance specification", "nsrt_sim.params.tolerances:KNOWN_KEYS",
     ("models/nsrt_tolerances.toml",)),
)

#: Tables whose keys the loader does not list in :data:`KEY_LISTS` (another module checks
#: them): the ``module:function`` that reads the table, whose docstring the page quotes; the
#: keys are those the documented files set.
OWN_KEY_TABLES = {
    "workspace": "nsrt_sim.params.workspace:workspace_from_table",
    "joint_limits": "nsrt_sim.params.workspace:joint_limits_from_table",
}

#: ``module:function`` returning the validation case catalog for a parameter file, and the
#: ``module:attribute`` of that file (the validation page's case table).
VALIDATION_CATALOG = "validation.cases:catalog"
VALIDATION_PARAMS = "nsrt_sim.params:DEFAULT_PARAMS"
#: The module whose ``TOL_*`` constants are the validation tolerances (each documented by
#: its ``#:`` comment).
VALIDATION_TOLERANCES = "validation.cases"

#: ``module:attribute`` of the result fields' units and descriptions (field to (unit, text)).
RESULT_FIELDS = "nsrt_sim.results:FIELD_UNITS"

#: Benchmark results (``python -m benchmarks``), relative to the repository.
BENCHMARK_FILES = ("benchmarks/results.json", "benchmarks/montecarlo.json",
                   "benchmarks/studies.json")

#: The stiffness study's headline figures on NSRT (``figures.json`` of ``nsrt-sim
#: stiffness --mujoco``, committed), relative to the repository: the tables of
#: docs/guide/stiffness.md.
STIFFNESS_FIGURES = "docs/data/stiffness_nsrt.json"

#: The calibration figures on NSRT (``python -m nsrt_sim.studies.calibration.figures``,
#: committed), relative to the repository: the table of docs/guide/calibrate.md.
CALIBRATION_FIGURES = "docs/data/calibration_nsrt.json"
#: The control study's NSRT figures (``control.json`` of ``nsrt-sim control``, written by
#: ``python -m nsrt_sim.studies.control.docs``, committed), relative to the repository: the
#: figures of docs/guide/control.md.
CONTROL_FIGURES = "docs/data/control_nsrt.json"
#: The same on the compliant plant (``python -m nsrt_sim.studies.control.docs
#: --plant-compliant``).
CONTROL_COMPLIANT_FIGURES = "docs/data/control_nsrt_compliant.json"

#: The change log, relative to the repository; the page says so when it does not exist.
CHANGELOG = "CHANGELOG.md"

#: The modules whose public entry points the API pages must document (checked by
#: ``tests/test_docs.py`` against the API pages' ``currentmodule`` lines).
API_MODULES = (
    "analytic",
    "nsrt_sim.params",
    "nsrt_sim.trajectory",
    "nsrt_sim.results",
    "nsrt_sim.driver",
    "nsrt_sim.mjcf",
    "validation.suite",
    "validation.cases",
    "validation.compare",
    "validation.checks",
    "nsrt_sim.engines",
    "nsrt_sim.trajectory.named",
    "validation.sweep",
    "nsrt_sim.jobs.elevations",
    "nsrt_sim.jobs.chunks",
    "validation.inspection",
    "nsrt_sim.studies.sizing.study",
    "nsrt_sim.studies.sizing.wind",
    "nsrt_sim.studies.accuracy.study",
    "nsrt_sim.studies.montecarlo.study",
    "nsrt_sim.studies.calibration.simulate",
    "nsrt_sim.studies.wind.study",
    "nsrt_sim.studies.wind.frf",
    "nsrt_sim.studies.wind.mujoco_check",
    "nsrt_sim.studies.stiffness.study",
    "nsrt_sim.studies.stiffness.report",
    "nsrt_sim.studies.stiffness.bandwidth",
    "nsrt_sim.studies.stiffness.animation",
    "nsrt_sim.studies.control.feedforward",
    "nsrt_sim.studies.control.metrics",
    "nsrt_sim.studies.control.motions",
    "nsrt_sim.studies.control.study",
    "nsrt_sim.studies.control.compliant",
    "nsrt_sim.studies.control.sensitivity",
    "nsrt_sim.studies.control.report",
    "nsrt_sim.studies.control.docs",
    "validation.platforms",
    "nsrt_sim.studies.calibration",
    "nsrt_sim.studies.calibration.poses",
    "nsrt_sim.studies.calibration.report",
)
