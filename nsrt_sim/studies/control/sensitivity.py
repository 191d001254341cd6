"""Sensitivity of the tracking error to the servo's settings, at the study's worst motion
(docs/control-notes.md, "Sensitivity").

For each setting of :data:`SETTINGS` the ``exact`` variant is run at every value of its
range; the figure is the largest vertex error over the motion (um). :func:`threshold`
finds the lowest value whose error, and that of every larger value tried, is within the
budget: the error falls as a servo setting rises, and requiring every larger value to
pass keeps one noisy point from being taken as the threshold. When the lowest value
passes the answer is "below the range tried"; when the largest fails, "not within the
range tried".

The settings of the digital servo (update rate, encoder resolution, friction
compensation) run when the study runs the ``[servo]`` table's digital servo
(``simulate(..., servo=)``); with the continuous PD they are reported as not run.
Friction compensation has two values, off and on, and no threshold.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from nsrt_sim.jobs import executors

from .feedforward import ControlError
from .study import ControlConfig, run_item

#: setting -> (unit, values tried, what it changes, needs the digital servo, has a
#: threshold): "servo_frequency" and "counts_per_rev" are ControlConfig fields (the
#: bandwidth and the encoder of whichever servo runs), the others ``[servo]`` fields.
SETTINGS: dict[str, tuple[str, tuple[float, ...], str, bool, bool]] = {
    "bandwidth": ("Hz", (5.0, 10.0, 20.0, 40.0, 80.0), "servo_frequency", False, True),
    "rate": ("Hz", (100.0, 200.0, 500.0, 1000.0, 2000.0, 4000.0), "rate", True, True),
    "counts_per_rev": ("counts/rev", tuple(float(2 ** k) for k in range(8, 21, 2)),
                       "counts_per_rev", True, True),
    "friction_compensation": ("off/on", (0.0, 1.0), "friction_compensation", True, False),
}
#: Default budget of the dynamic vertex error, um.
DEFAULT_BUDGET_UM = 10.0
#: The variant the sensitivity runs: the exact analytic feed-forward.
VARIANT = "exact"


@dataclass(frozen=True)
class Threshold:
    """The lowest value of a setting within the budget.

    Attributes
    ----------
    value : the lowest passing value (None when no value passes)
    status : "found", "below the range tried" or "not within the range tried"
    """

    value: float | None
    status: str

    def text(self, unit: str) -> str:
        """``'500 Hz'``, ``'below the range tried (<= 100 Hz)'`` or ``'not within the range
        tried'``."""
        if self.status == "found":
            return f"{self.value:g} {unit}"
        if self.status == "below the range tried":
            return f"below the range tried (<= {self.value:g} {unit})"
        return self.status


def check_budget(budget: object) -> float:
    """``budget`` (um) if a positive finite number, else ControlError."""
    if isinstance(budget, bool) or not isinstance(budget, (int, float)) or \
            not np.isfinite(budget) or budget <= 0:
        raise ControlError(f"budget must be a positive number of um, got {budget!r}")
    return float(budget)


def threshold(values: np.ndarray, errors: np.ndarray, budget: float) -> Threshold:
    """The lowest of ``values`` (ascending) whose error and every larger value's error are
    at most ``budget`` (module docstring).

    Parameters
    ----------
    values : (K,) ascending setting values
    errors : (K,) the figure at each value (um); NaN counts as failing
    budget : um
    """
    v = np.asarray(values, dtype=float)
    e = np.asarray(errors, dtype=float)
    if v.ndim != 1 or v.shape != e.shape or v.size == 0 or np.any(np.diff(v) <= 0):
        raise ControlError("threshold: values must be ascending and match the errors")
    ok = e <= budget  # NaN compares False
    if not ok[-1]:
        return Threshold(None, "not within the range tried")
    k = v.size - 1
    while k > 0 and ok[k - 1]:
        k -= 1
    return Threshold(float(v[k]), "below the range tried" if k == 0 else "found")


def available(setting: str, digital: bool) -> bool:
    """Whether ``setting`` can run: the digital servo's settings need ``digital`` (the run
    uses the ``[servo]`` table's digital servo)."""
    return not SETTINGS[setting][3] or digital


def check_settings(settings: tuple[str, ...]) -> tuple[str, ...]:
    """``settings`` if each is one of :data:`SETTINGS`, given once, else ControlError."""
    bad = [s for s in settings if s not in SETTINGS]
    if bad:
        raise ControlError(f"unknown sensitivity setting {bad[0]!r} (known: "
                           f"{', '.join(SETTINGS)})")
    twice = [s for i, s in enumerate(settings) if s in settings[:i]]
    if twice:
        raise ControlError(f"sensitivity setting {twice[0]!r} given twice: give each once")
    return tuple(settings)


def items(settings: tuple[str, ...], digital: bool) -> list[tuple[str, float]]:
    """(setting, value) work items of the available ``settings``."""
    check_settings(settings)
    return [(s, v) for s in settings if available(s, digital) for v in SETTINGS[s][1]]


def sensitivity_item(config: ControlConfig, motion: str, item: tuple[str, float]
                     ) -> dict[str, Any]:
    """One run of the sensitivity: the ``exact`` variant on ``motion`` with ``item``'s
    setting changed; its figures (:func:`nsrt_sim.studies.control.study.run_item`).
    Module-level (pickled to the workers)."""
    setting, value = item
    fieldname = SETTINGS[setting][2]
    if fieldname == "servo_frequency":
        cfg = replace(config, servo_frequency=value)
    elif fieldname == "counts_per_rev":  # the servo's encoder and the one-count threshold
        cfg = replace(config, counts_per_rev=int(value))
    else:
        v: Any = bool(value) if fieldname == "friction_compensation" else value
        over = tuple(o for o in config.servo if o[0] != fieldname)
        cfg = replace(config, servo=(*over, (fieldname, v)))
    return run_item(cfg, (motion, VARIANT))["metrics"]


def sensitivity(config: ControlConfig, motion: str, settings: tuple[str, ...],
                budget: float, digital: bool, jobs: int = 1, scheduler: str | None = None,
                progress: bool = True) -> dict[str, Any]:
    """The error against each setting at ``motion`` and each setting's threshold.

    Parameters
    ----------
    config : ControlConfig of the study; motion : a motion of it
    settings : names of :data:`SETTINGS`; budget : um
    digital : the runs use the digital servo (else its settings are not run)
    jobs, scheduler, progress : as :func:`nsrt_sim.studies.control.study.study`

    Returns
    -------
    dict: ``motion``, ``budget_um``, ``settings`` {setting: {unit, values, rms_vertex_error_um
    (list, NaN where a value was not reached), max_vertex_error_um, threshold (text),
    threshold_value, status}}, ``unavailable`` [settings that need the digital servo].
    On Ctrl-C the KeyboardInterrupt carries the values done as ``.partial``.
    """
    from tqdm import tqdm

    budget = check_budget(budget)
    todo = items(settings, digital)
    done: dict[tuple[str, float], dict[str, Any]] = {}
    bar = tqdm(total=len(todo), unit="run", disable=not progress, desc="sensitivity")

    def on_result(item: tuple[str, float], met: dict[str, Any]) -> None:
        done[item] = met
        bar.update(1)

    try:
        executors.run_items(sensitivity_item, todo, jobs, on_result, config, motion,
                            scheduler=scheduler)
    except KeyboardInterrupt as e:
        e.partial = summarize(motion, settings, budget, done, digital)
        raise
    finally:
        bar.close()
    return summarize(motion, settings, budget, done, digital)


def summarize(motion: str, settings: tuple[str, ...], budget: float,
              done: dict[tuple[str, float], dict[str, Any]], digital: bool) -> dict[str, Any]:
    """The JSON-ready summary of the runs ``done`` ((setting, value) -> figures);
    ``digital`` as :func:`sensitivity`."""
    out: dict[str, Any] = {"motion": motion, "budget_um": budget, "settings": {},
                           "unavailable": [s for s in settings if not available(s, digital)]}
    for s in settings:
        if not available(s, digital):
            continue
        unit, values, _, _, has_threshold = SETTINGS[s]
        rms = [done.get((s, v), {}).get("rms_vertex_error_um", float("nan")) for v in values]
        mx = [done.get((s, v), {}).get("max_vertex_error_um", float("nan")) for v in values]
        th = (threshold(np.array(values), np.array(mx), budget) if has_threshold
              else Threshold(None, "no threshold (two settings compared)"))
        out["settings"][s] = {"unit": unit, "values": list(values),
                              "rms_vertex_error_um": rms, "max_vertex_error_um": mx,
                              "threshold": th.text(unit), "threshold_value": th.value,
                              "status": th.status}
    return out
