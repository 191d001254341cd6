"""Feed-forward variants of the control study: motor torques computed from the motion before
the run (docs/control-notes.md, "Feed-forward variants").

Each variant gives (N, 6) motor torques (N m, of the stator on the rotor about +s, as
:data:`nsrt_sim.results.FIELD_UNITS` ``motor_torque``) and, where the mount moves, (N, 2)
mount-drive torques (N m, ``drive_torque``):

- ``none``: zeros (the PD servo alone carries every load);
- ``static``: gravity only, the exact analytic model at each sample's pose and elevation
  with every rate and acceleration zero (what a look-up table over pose and elevation
  gives);
- ``simplified``, ``complete``, ``exact``: the analytic models of the paper's ladder
  (docs/physics-notes.md section 3: no spin, the piston's spin from the top U-joint, both
  spins) with the screw drive train (docs/drivetrain-notes.md);
- ``exact-held-base``: ``exact`` with the base held at each sample's angles (no elevation
  or azimuth rate: the moving base's terms left out);
- ``exact-no-drive``: ``exact`` with the drive train's kinematics (lead, gear ratio) but
  zero rotor and screw inertia (:func:`nsrt_sim.engines.drive_params` mode "pitch": the
  drive train's dynamic terms left out);
- ``mujoco``: the MuJoCo exact closed-chain inverse (the plant's own model: the reference
  the forward run uses by default);
- ``uncompensated``: the ``exact`` torques with the motor-angle setpoints taken from the leg
  length alone, ``N (2 pi / p)(l - l_home)``, without the passive rotation ``phi``
  (``nsrt-sim accuracy``'s uncompensated command).

The analytic variants run through the dispatcher :func:`nsrt_sim.engines.run` (this study
sits above both engines); :func:`command` turns a variant into the inputs of
:func:`nsrt_sim.driver.simulate`: the setpoints and start state from the MuJoCo exact
inverse (``feedforward=``), the torques from the variant (``feedforward_torque=``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from nsrt_sim import engines
from nsrt_sim.params import PlatformParams
from nsrt_sim.results import Result
from nsrt_sim.trajectory import ARRAY_FIELDS, Motion
from nsrt_sim.trajectory.named import hold_base

#: The variants, simplest first (module docstring).
VARIANTS = ("none", "static", "simplified", "complete", "exact-held-base", "exact-no-drive",
            "exact", "uncompensated", "mujoco")
#: The analytic model variant and the motion transform behind each analytic variant.
_ANALYTIC = {"static": "exact", "simplified": "simplified", "complete": "complete",
             "exact-held-base": "exact", "exact-no-drive": "exact", "exact": "exact",
             "uncompensated": "exact"}
#: Forces-only analytic calls: no reactions, extras or condition number.
_FORCES_ONLY = {"reactions": False, "extras": False, "condition_norm": None}


class ControlError(ValueError):
    """A bad input of the control study (one line naming it)."""


@dataclass(frozen=True)
class Feedforward:
    """One variant's feed-forward along a motion.

    Attributes
    ----------
    variant : str, one of :data:`VARIANTS`
    motor_torque : (N, 6) N m, about +s, rotor relative to the cylinder
    drive_torque : (N, 2) N m, elevation and azimuth drives; None for a fixed mount
    compensated : bool, the motor-angle setpoints include the passive rotation (False only
        for ``uncompensated``)
    """

    variant: str
    motor_torque: np.ndarray
    drive_torque: np.ndarray | None
    compensated: bool = True


def check_variants(names: tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """``names`` if each is one of :data:`VARIANTS` (no repeats), else ControlError."""
    bad = [v for v in names if v not in VARIANTS]
    if bad:
        raise ControlError(f"unknown feed-forward variant {bad[0]!r} (known: "
                           f"{', '.join(VARIANTS)})")
    if len(set(names)) != len(names) or not names:
        raise ControlError(f"variants {','.join(names)!r}: give each variant once, at least "
                           "one")
    return tuple(names)


def _check_drive(params: PlatformParams) -> None:
    if params.drive is None:
        raise ControlError(f"parameter set {params.name} has no [drive] table: the control "
                           "study commands motor torques")


def at_rest(motion: Motion) -> Motion:
    """``motion``'s poses and mount angles with every rate and acceleration zero (each
    sample a static equilibrium)."""
    kw = {k: getattr(motion, k) for k in ARRAY_FIELDS}
    z3 = np.zeros_like(motion.velocity)
    z1 = np.zeros(len(motion))
    kw.update(velocity=z3, angular_velocity=z3, acceleration=z3, angular_acceleration=z3,
              elevation_rate=z1, elevation_acc=z1, azimuth_rate=z1, azimuth_acc=z1)
    return Motion(**kw, name=motion.name + " (at rest)")


def feedforward(params: PlatformParams, motion: Motion, variant: str) -> Feedforward:
    """The feed-forward of ``variant`` along ``motion`` (module docstring).

    Parameters
    ----------
    params : PlatformParams with a ``[drive]`` table
    motion : Motion
    variant : one of :data:`VARIANTS`

    Returns
    -------
    Feedforward, (N, 6) motor torques (N m) and (N, 2) drive torques (N m) or None

    Raises
    ------
    ControlError
        Unknown variant, or no ``[drive]`` table.
    """
    check_variants((variant,))
    _check_drive(params)
    n = len(motion)
    if variant == "none":
        drive = None if params.fixed_mount else np.zeros((n, 2))
        return Feedforward(variant, np.zeros((n, 6)), drive)
    if variant == "mujoco":
        r = engines.run("mujoco-inverse", "upu", params, motion, drive="table")
        return Feedforward(variant, r.motor_torque, r.drive_torque)
    m = {"static": at_rest, "exact-held-base": hold_base}.get(variant, lambda x: x)(motion)
    mode = "pitch" if variant == "exact-no-drive" else "table"
    r = engines.run("analytic", _ANALYTIC[variant], params, m, drive=mode, **_FORCES_ONLY)
    return Feedforward(variant, np.array(r.motor_torque), None if r.drive_torque is None
                       else np.array(r.drive_torque), variant != "uncompensated")


def torque_table(params: PlatformParams, ff: Feedforward, inverse: Result) -> np.ndarray:
    """The ``feedforward_torque`` of :func:`nsrt_sim.driver.simulate`: (N, 6) motor torques
    (N m) for a fixed mount, (N, 8) with the elevation and azimuth drive torques (N m)
    otherwise (the exact inverse's ``inverse.drive_torque`` where the variant has none)."""
    if params.fixed_mount:
        return np.array(ff.motor_torque)
    drive = inverse.drive_torque if ff.drive_torque is None else ff.drive_torque
    return np.concatenate([ff.motor_torque, drive], axis=1)


def command(params: PlatformParams, inverse: Result, ff: Feedforward,
            rotor_qpos: np.ndarray) -> tuple[Result, np.ndarray]:
    """The inputs of one run: the setpoint source and the ``feedforward_torque``.

    The setpoints and start state are those of ``inverse`` (the MuJoCo exact inverse of the
    motion); for an uncompensated variant the motor-angle setpoints become
    ``N (2 pi / p)(l - l_home)`` and their rates ``N (2 pi / p) ldot``.

    Parameters
    ----------
    params : PlatformParams with a ``[drive]`` table
    inverse : Result of :func:`nsrt_sim.driver.inverse` (variant upu) on the motion
    ff : Feedforward on the same samples
    rotor_qpos : (6,) int, the rotor hinges' addresses in ``inverse.extras["qpos"]``

    Returns
    -------
    (Result for simulate's ``feedforward=``, (N, 6) or (N, 8) array for its
    ``feedforward_torque=``, :func:`torque_table`)

    Raises
    ------
    ControlError
        ``ff`` of another length than ``inverse``.
    """
    if ff.motor_torque.shape != inverse.leg_length.shape:
        raise ControlError(f"feed-forward {ff.variant}: motor torque of shape "
                           f"{ff.motor_torque.shape}, the motion has {inverse.leg_length.shape}")
    table = torque_table(params, ff, inverse)
    if ff.compensated:
        return inverse, table
    d = params.drive
    k = d.screw_lead / (2.0 * math.pi)
    qpos = np.array(inverse.extras["qpos"])
    qpos[:, rotor_qpos] = d.gear_ratio * (inverse.leg_length - params.home_leg_lengths) / k
    return replace(inverse, motor_speed=d.gear_ratio * inverse.leg_rate / k,
                   extras={**inverse.extras, "qpos": qpos}), table
