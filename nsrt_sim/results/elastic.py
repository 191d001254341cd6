"""Results of the elastic hexapod's statics and modes, shared by both engines (pure numpy).

:func:`analytic.elastic.static_deflection` and :func:`nsrt_sim.driver.static_deflection`
return :class:`StaticDeflection`; the two ``modes`` return :class:`Modes`
(docs/physics-notes.md, "Elastic legs"). The coordinates are the platform twist at its
origin: position change (m) and small rotation vector (rad), base coordinates. The
functions' arguments are checked here too, by one set of checks (:func:`check_pose`, ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nsrt_sim.kinematics.rotations import rpy_to_matrix
from nsrt_sim.params import PlatformParams
from nsrt_sim.params.servo import servo_bandwidth

__all__ = ["HOLDS", "Modes", "StaticDeflection", "check_elevation", "check_hold",
           "check_number", "check_pose", "check_servo_option", "check_stiffness",
           "check_wrench", "servo_frequency_for"]


@dataclass(frozen=True)
class StaticDeflection:
    """Static equilibrium of the elastic hexapod at one commanded pose.

    Attributes
    ----------
    platform : (6,) platform displacement from the commanded pose: origin position change
        (m) and rotation vector (rad) of ``R R_cmd^T``, base coordinates
    vertex : (3,) m, displacement of the ``[workspace] vertex`` point (origin of P when
        there is no workspace table), base coordinates
    leg_deflection : (6,) m, spring extensions e_i (positive: longer)
    leg_force : (6,) N, spring forces along the legs, ``-k e`` (positive pushes the
        platform away, the sign of ``actuator_force``)
    first_order : (6,) platform displacement of the linear estimate ``K_e^{-1} Q(x_cmd)``,
        ``K_e = J_F^T diag(k) J_F`` at the commanded pose (no load-dependent terms)
    stiffness : (6, 6) tangent stiffness at the equilibrium (as :func:`stiffness_matrix`)
    leg_stiffness : (6,) N/m, the springs' k_i at the commanded leg lengths
    motor_angle : (6,) rad, motor angles from their references (0 for the locked hold)
    servo_frequency : Hz, the servo bandwidth used (servo hold), None for the locked hold
    """

    platform: np.ndarray
    vertex: np.ndarray
    leg_deflection: np.ndarray
    leg_force: np.ndarray
    first_order: np.ndarray
    stiffness: np.ndarray
    leg_stiffness: np.ndarray
    motor_angle: np.ndarray
    servo_frequency: float | None = None


@dataclass(frozen=True)
class Modes:
    """Small vibrations of the elastic hexapod about its static equilibrium.

    Attributes
    ----------
    frequency : (n,) Hz, ascending, ``|lambda| / 2 pi``
    damping : (n,) damping ratios ``-Re lambda / |lambda|`` (0 without damping)
    shape : (n, m) mode shapes, one per row, mass-normalised (``phi^H M phi = 1``): the
        platform twist at its origin (m, rad; base coordinates), then (servo hold) the motor
        angles (rad); real without damping, complex with it. m = 6 (locked) or 12 (servo);
        n = m, except that an overdamped mode gives two real eigenvalues (damping 1 each)
    mass : (m, m) mass matrix (kg, kg m, kg m^2) in the same coordinates
    stiffness : (m, m) tangent stiffness (locked: as :func:`stiffness_matrix`)
    damping_matrix : (m, m) viscous damping: the springs' ``[stiffness] damping`` along
        the legs, and the servo's kv at the motors
    servo_frequency : Hz, the servo bandwidth used (servo hold), None for the locked hold
    """

    frequency: np.ndarray
    damping: np.ndarray
    shape: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    damping_matrix: np.ndarray
    servo_frequency: float | None = None


# --------------------------------------------------------------------------- the arguments
# The elastic functions of both engines take the same arguments: one set of checks.

#: How the motors hold the legs: "locked" (each motor angle held exactly) or "servo" (the
#: forward simulation's PD at the motor, docs/physics-notes.md section 10).
HOLDS = ("locked", "servo")


def check_stiffness(params: PlatformParams) -> None:
    """ValueError unless ``params`` has a ``[stiffness]`` table."""
    if params.stiffness is None:
        raise ValueError("params has no [stiffness] table: the legs are rigid (add the "
                         "table to the parameter file)")


def check_hold(params: PlatformParams, hold: object) -> str:
    """``hold`` if it is one of :data:`HOLDS` (``"servo"`` needs a drive train)."""
    if hold not in HOLDS:
        raise ValueError(f"hold must be one of {list(HOLDS)}, got {hold!r}")
    if hold == "servo" and params.drive is None:
        raise ValueError("hold=\"servo\" needs a drive train (the [drive] table): the "
                         "servo holds the motor angle")
    return str(hold)


def check_number(x: object, name: str, unit: str) -> float:
    """``x`` as a finite float, else a ValueError naming ``name`` and its ``unit``."""
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number ({unit}), got {x!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def check_servo_option(x: object, name: str, zero_ok: bool = False) -> float:
    """A servo option (``servo_frequency`` Hz, ``damping_ratio``): finite and > 0 (>= 0
    with ``zero_ok``)."""
    v = check_number(x, name, "Hz" if name == "servo_frequency" else "dimensionless")
    if not (v >= 0 if zero_ok else v > 0):
        raise ValueError(f"{name} must be finite and {'>=' if zero_ok else '>'} 0, got {v}")
    return v


def check_elevation(params: PlatformParams, elevation: object) -> float | None:
    """The elevation (rad) within the mount's limits; None for a fixed mount given None."""
    if params.fixed_mount:
        return None if elevation is None else check_number(elevation, "elevation", "rad")
    e = check_number(elevation, "elevation", "rad")
    m = params.mount
    if not m.elevation_min - 1e-12 <= e <= m.elevation_max + 1e-12:
        raise ValueError(f"elevation {math.degrees(e):.6g} deg is outside the mount's "
                         f"limits [{math.degrees(m.elevation_min):.6g}, "
                         f"{math.degrees(m.elevation_max):.6g}] deg")
    return e


def check_pose(params: PlatformParams, pose: object) -> tuple[np.ndarray, np.ndarray]:
    """(6,) [x, y, z (m), roll, pitch, yaw (rad)] or None (home) -> position (3,) m,
    rotation (3, 3)."""
    if pose is None:
        return np.array(params.home_position, dtype=float), np.array(params.home_rotation)
    x = _finite6(pose, "pose", "[x, y, z, roll, pitch, yaw]")
    return x[:3].copy(), rpy_to_matrix(x[3:])


def check_wrench(w: object) -> np.ndarray:
    """The (6,) static wrench on the platform [force (N), moment (N m)] (None: zero)."""
    if w is None:
        return np.zeros(6)
    return _finite6(w, "external_wrench", "[force (N), moment (N m)]")


def _finite6(x: object, name: str, layout: str) -> np.ndarray:
    """``x`` as a finite (6,) array; a ValueError naming ``name`` and its ``layout``."""
    x = np.asarray(x, dtype=float)
    if x.shape != (6,):
        raise ValueError(f"{name} must have shape (6,) {layout}, got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be finite")
    return x


def servo_frequency_for(params: PlatformParams, hold: object, requested: object,
                        lowest_locked_mode) -> float | None:
    """The servo bandwidth (Hz) a call of an elastic function uses, after the table and
    ``hold`` are checked: None for the locked hold; for the servo hold ``requested``
    (checked) or, when it is None, the default of
    :func:`nsrt_sim.params.servo.servo_bandwidth`. ``lowest_locked_mode()`` (Hz, from the
    calling engine's own modes) is called for the servo hold only."""
    check_stiffness(params)
    if check_hold(params, hold) != "servo":
        return None
    f = None if requested is None else check_servo_option(requested, "servo_frequency")
    return servo_bandwidth(f, float(lowest_locked_mode()))
