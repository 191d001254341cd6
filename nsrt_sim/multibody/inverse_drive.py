"""The screw drive train in the exact inverse (:mod:`.inverse`; docs/drivetrain-notes.md
section 7): the rotor and screw hinges from the leg joints in closed form, and the motor
torque from the rotor and screw rows of ``[G  J_eq^T] [tau; lam] = F``.
"""

from __future__ import annotations

import numpy as np

from ..params import DriveParams
from .index import ModelIndex


def drive_states(ix: ModelIndex, dp: DriveParams, l0: np.ndarray,
                 qpos: np.ndarray | None = None, qvel: np.ndarray | None = None,
                 qacc: np.ndarray | None = None) -> None:
    """Rotor and screw hinge coordinates from the leg joints (in place, each array given).

    ``l0`` (6,) m: the slides' ``qpos0``; qpos (n, nq), qvel and qacc (n, nv).

    The nut equality ``l - l_0 = (p / 2 pi)(theta_s - phi)`` and the gear
    ``theta_m = N theta_s`` are linear with constant coefficients, so
    ``theta_s = (2 pi / p)(l - l_0) + phi`` and its rates follow term by term (phi: the
    spin hinge, zero for ``ups``). The hinges are leaves of the tree on the leg axis:
    their angles change neither the closures nor the leg and platform motion subspaces
    (``cdof``); they are set before the position pass all the same, so that its
    ``cinert`` (reused by the force pass) is that of the full ``qpos``.
    """
    k = 2 * np.pi / dp.screw_lead
    for arr, off in ((qpos, l0), (qvel, 0.0), (qacc, 0.0)):
        if arr is None:
            continue
        adr = ix.slide_qpos if arr is qpos else ix.slide_dofs
        th = k * (arr[:, adr] - off)
        if ix.spin >= 0:
            th = th + arr[:, (ix.leg_qpos if arr is qpos else ix.leg_dofs)[:, ix.spin]]
        arr[:, ix.screw_qpos if arr is qpos else ix.screw_dofs] = th
        arr[:, ix.rotor_qpos if arr is qpos else ix.rotor_dofs] = dp.gear_ratio * th


def drive_outputs(ix: ModelIndex, dp: DriveParams | None, F: np.ndarray, force: np.ndarray,
                  qvel: np.ndarray) -> dict[str, np.ndarray | None]:
    """motor_torque (n, 6) N m and motor_speed (n, 6) rad/s (None without a drive).

    F (n, nv): the tree forces; force (n, 6) N: the nut multipliers; qvel (n, nv).

    The rotor and screw rows of ``[G J^T][tau; lam] = F`` with the gear row
    [rotor 1, screw -N] (multiplier g) and the nut row [slide 1, screw -p/2pi,
    spin p/2pi] (multiplier ``force``, the nut's axial force on the piston):
    ``F_R = T + g`` and ``F_S = -N g - (p / 2 pi) force``, so
    ``T = F_R + (F_S + (p / 2 pi) force) / N``.
    """
    if not ix.drive:
        return {"motor_torque": None, "motor_speed": None}
    torque = F[:, ix.rotor_dofs] + (F[:, ix.screw_dofs]
                                    + dp.screw_lead / (2 * np.pi) * force) / dp.gear_ratio
    return {"motor_torque": torque, "motor_speed": qvel[:, ix.rotor_dofs].copy()}
