"""Comparing two Results field by field (by name; a missing field is "n/a", not
zero: one result type for both engines, docs/architecture.md).

All errors are max |test - reference| over samples (and legs/components), in the field's
unit, and relative to the reference field's peak |value| (max over everything).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nsrt_sim.results import FIELD_UNITS, Result

#: Sub-fields that can be compared: name -> (Result field, column index or None).
SUBFIELDS = {"elevation_torque": ("drive_torque", 0), "azimuth_torque": ("drive_torque", 1)}


#: Floor (rad) of the passive rotation's relative-error denominator: the angle is ~0 on
#: motions near home (static elevation grid), so its error is judged against 1 rad there.
PASSIVE_ROTATION_SCALE = 1.0


class CompareError(ValueError):
    """Two results cannot be compared (different samples, unknown field)."""


@dataclass(frozen=True)
class FieldDiff:
    """Difference of one field between a test and a reference result.

    Attributes
    ----------
    field : str
    unit : str
    available : bool; False if either result lacks the field (then ``reason`` says which)
    max_abs : float, field unit; max |test - ref|
    peak : float, field unit; max |ref|
    relative : float; max_abs / peak (inf if peak == 0 and max_abs > 0, 0 if both are 0)
    worst : tuple of int; index (sample, leg[, component]) of the largest difference
    worst_time : float, s
    per_leg_max_abs : (6,) or None, per leg/actuator max |difference| (fields with a leg axis)
    per_leg_peak : (6,) or None
    reason : str
    """

    field: str
    unit: str
    available: bool
    max_abs: float = float("nan")
    peak: float = float("nan")
    relative: float = float("nan")
    worst: tuple[int, ...] = ()
    worst_time: float = float("nan")
    per_leg_max_abs: np.ndarray | None = None
    per_leg_peak: np.ndarray | None = None
    reason: str = ""


def get_field(result: Result, name: str) -> np.ndarray | None:
    """A Result field or sub-field (``elevation_torque``, ``azimuth_torque``) or None."""
    if name in SUBFIELDS:
        base, col = SUBFIELDS[name]
        v = getattr(result, base)
        return None if v is None else np.asarray(v)[:, col]
    if name not in FIELD_UNITS or name == "t":
        raise CompareError(f"unknown result field {name!r}")
    v = getattr(result, name)
    return None if v is None else np.asarray(v, dtype=float)


def field_unit(name: str) -> str:
    """Unit of a field or sub-field."""
    return FIELD_UNITS[SUBFIELDS[name][0] if name in SUBFIELDS else name][0]


def same_samples(a: Result, b: Result) -> bool:
    """True if both results have the same sample times (to 1e-9 s)."""
    return a.t.shape == b.t.shape and bool(np.allclose(a.t, b.t, rtol=0, atol=1e-9))


def moment_scale(reference: Result, name: str) -> float | None:
    """Scale (N m) for a joint-moment field: peak |joint force| x mean leg length.

    A joint moment can be zero by physics (a U-joint at rest) while the engines return
    round-off, so "relative to its own peak" would divide by ~0; a moment error is judged
    against the forces the same joints carry times the leg's lever arm instead.
    """
    if not name.endswith("_joint_moment"):
        return None
    force = getattr(reference, name.replace("_moment", "_force"))
    if force is None:
        return None
    return float(np.max(np.abs(force)) * np.mean(reference.leg_length))


def reference_scale(reference: Result, name: str) -> float | None:
    """Floor (field unit) of the relative error's denominator, for fields that can be ~0.

    Joint moments: :func:`moment_scale`. Drive torques: the peak of either drive torque (the
    azimuth torque is zero by physics at rest, gravity being parallel to the azimuth axis).
    Passive rotation: :data:`PASSIVE_ROTATION_SCALE`.
    """
    if name.endswith("_joint_moment"):
        return moment_scale(reference, name)
    if name == "passive_rotation":
        # zero by physics at home and at rest on the static grid: judged against 1 rad
        return PASSIVE_ROTATION_SCALE
    if name in SUBFIELDS and SUBFIELDS[name][0] == "drive_torque":
        if reference.drive_torque is None:  # fixed mount: no drives, nothing to scale
            return None
        return float(np.max(np.abs(reference.drive_torque)))
    return None


def compare_field(reference: Result, test: Result, name: str, *,
                  ref_label: str = "reference", test_label: str = "test",
                  scale: float | None = None) -> FieldDiff:
    """Compare field ``name`` of ``test`` against ``reference`` sample by sample.

    ``relative`` is max |diff| / max(peak |reference|, ``scale``); ``scale`` (field unit)
    is a floor for fields whose peak may be zero by physics (see :func:`moment_scale`).

    Raises
    ------
    CompareError
        If the results have different sample times.
    """
    unit = field_unit(name)
    r, x = get_field(reference, name), get_field(test, name)
    missing = [lab for lab, v in ((ref_label, r), (test_label, x)) if v is None]
    drive = name == "drive_torque" or SUBFIELDS.get(name, ("",))[0] == "drive_torque"
    if len(missing) == 2 and drive:  # engines return no drive torque only for a fixed mount
        return FieldDiff(name, unit, False, reason="fixed mount: no drive")
    if missing:
        return FieldDiff(name, unit, False,
                         reason=f"{' and '.join(missing)} "
                         f"{'do' if len(missing) > 1 else 'does'} not produce {name}")
    if not same_samples(reference, test):
        raise CompareError(f"{name}: {ref_label} and {test_label} have different sample "
                           f"times ({reference.t.shape[0]} vs {test.t.shape[0]} samples)")
    d = np.abs(x - r)
    k = np.unravel_index(int(np.argmax(d)), d.shape)
    max_abs, peak = float(d[k]), float(np.max(np.abs(r)))
    denom = max(peak, scale or 0.0)
    if denom > 0:
        rel = max_abs / denom
    else:
        rel = 0.0 if max_abs == 0 else float("inf")
    per_leg = per_peak = None
    if d.ndim >= 2 and d.shape[1] == 6:
        per_leg = d.reshape(d.shape[0], 6, -1).max(axis=(0, 2))
        per_peak = np.abs(r).reshape(r.shape[0], 6, -1).max(axis=(0, 2))
    return FieldDiff(name, unit, True, max_abs, peak, rel, tuple(int(i) for i in k),
                     float(reference.t[k[0]]), per_leg, per_peak)


def max_of(result: Result, name: str, label: str = "result") -> tuple[float | None, str]:
    """max |field| over everything, or (None, reason) if the field is absent."""
    v = get_field(result, name)
    if v is None:
        return None, f"{label} does not produce {name}"
    return float(np.max(np.abs(v))), ""
