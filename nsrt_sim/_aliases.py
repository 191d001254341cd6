"""Import aliases of modules that moved: ``import nsrt_sim.fk`` still works, with a warning.

:data:`MOVED` maps each old module name to its new one (docs/architecture.md shows the
tree). :func:`install` puts a finder on ``sys.meta_path`` that resolves an old name to the
new module itself (the same module object, so state and ``isinstance`` checks are shared)
and warns once per name with a ``DeprecationWarning`` naming the new path. Remove an entry
a release after it moved.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

#: old module name -> new module name
MOVED: dict[str, str] = {
    "analytic.threads": "nsrt_sim.threads",
    "nsrt_sim.compliance": "nsrt_sim.params.stiffness",
    "nsrt_sim.elastic_results": "nsrt_sim.results.elastic",
    "nsrt_sim.fk": "nsrt_sim.kinematics.fk",
    "nsrt_sim.focus": "nsrt_sim.trajectory.focus",
    "nsrt_sim.interrupts": "nsrt_sim.jobs.interrupts",
    "nsrt_sim.limits": "nsrt_sim.jobs.limits",
    "nsrt_sim.param_errors": "nsrt_sim.params.errors",
    "nsrt_sim.param_keys": "nsrt_sim.params.keys",
    "nsrt_sim.plots": "nsrt_sim.results.plots",
    "nsrt_sim.result_checks": "nsrt_sim.results.checks",
    "nsrt_sim.result_io": "nsrt_sim.results.io",
    "nsrt_sim.rotations": "nsrt_sim.kinematics.rotations",
    "nsrt_sim.servo": "nsrt_sim.params.servo",
    "nsrt_sim.sizing": "nsrt_sim.studies.sizing.ratings",
    "nsrt_sim.sizing_plots": "nsrt_sim.studies.sizing.plots",
    "nsrt_sim.sky": "nsrt_sim.trajectory.sky",
    "nsrt_sim.smoothing": "nsrt_sim.trajectory.smoothing",
    "nsrt_sim.studies.montecarlo.store": "nsrt_sim.jobs.store",
    "nsrt_sim.tolerances": "nsrt_sim.params.tolerances",
    "nsrt_sim.toml_table": "nsrt_sim.params.toml_table",
    "nsrt_sim.workspace": "nsrt_sim.params.workspace",
    "nsrt_sim.wrench": "nsrt_sim.loads.wrench",
    "validation.accuracy": "nsrt_sim.studies.accuracy.study",
    "validation.accuracy_check": "nsrt_sim.studies.accuracy.mujoco_check",
    "validation.engines": "nsrt_sim.engines",
    "validation.executors": "nsrt_sim.jobs.executors",
    "validation.montecarlo": "nsrt_sim.studies.montecarlo.draws",
    "validation.montecarlo_loads": "nsrt_sim.studies.montecarlo.loads",
    "validation.montecarlo_plots": "nsrt_sim.studies.montecarlo.plots",
    "validation.montecarlo_report": "nsrt_sim.studies.montecarlo.report",
    "validation.montecarlo_store": "nsrt_sim.jobs.store",
    "validation.montecarlo_study": "nsrt_sim.studies.montecarlo.study",
    "validation.motions": "nsrt_sim.trajectory.named",
    "validation.size": "nsrt_sim.studies.sizing.study",
}


class _Loader(importlib.abc.Loader):
    def __init__(self, new: str):
        self.new = new

    def create_module(self, spec):
        module = importlib.import_module(self.new)
        self.spec = module.__spec__
        return module

    def exec_module(self, module) -> None:
        # already executed under its new name; keep its own spec (the import system set
        # the alias's spec on it)
        module.__spec__ = self.spec


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname, path=None, target=None):
        new = MOVED.get(fullname)
        if new is None:
            return None
        warnings.warn(f"{fullname} moved to {new}; import it from there "
                      "(docs/architecture.md)", DeprecationWarning, stacklevel=2)
        return importlib.util.spec_from_loader(fullname, _Loader(new))


def install() -> None:
    """Put the alias finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.append(_Finder())
