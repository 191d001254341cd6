"""The control study on the compliant plant: the legs' springs between nut and piston
(``[stiffness]``), stepped by :func:`nsrt_sim.driver.simulate_elastic` under the same
servo and feed-forward (docs/control-notes.md section 6).

No feed-forward removes the sag: the spring compresses under whatever carries the load.
So each run reports two errors of the vertex:

- the **absolute** error against the desired (commanded) pose;
- the **dynamic** error against the quasi-static equilibrium of the compliant mechanism
  under the same commands: the commanded pose of the run displaced by the static
  deflection with the motors at their setpoints (:func:`sag_along`, the locked hold of
  ``analytic.elastic.static_deflection``, through :func:`nsrt_sim.engines.elastic_function`).

The variant ``deflection-corrected`` commands the desired pose minus that static
deflection (what a look-up table does; :func:`corrected_motion`) with the ``exact``
feed-forward of the corrected motion. ``uncompensated`` does not run here (the elastic run
takes no setpoints of its own).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from nsrt_sim import engines, trajectory
from nsrt_sim.kinematics.rotations import matrix_to_rpy, rotvec_to_matrix
from nsrt_sim.params import PlatformParams
from nsrt_sim.trajectory import Motion

from .feedforward import ControlError

#: Poses at which the static deflection is solved along a motion (evenly spread sample
#: indices, first and last included); linear in time between them.
SAG_POSES = 41
#: The compliant plant's own variant.
CORRECTED = "deflection-corrected"
#: Variants the compliant plant cannot run.
RIGID_ONLY = ("uncompensated",)


def check_compliant(params: PlatformParams, variants: tuple[str, ...]) -> None:
    """ControlError when ``params`` has no ``[stiffness]`` table or a variant of
    :data:`RIGID_ONLY` is asked for."""
    if params.stiffness is None:
        raise ControlError(f"the compliant plant needs a [stiffness] table ({params.name} "
                           "has none)")
    bad = [v for v in variants if v in RIGID_ONLY]
    if bad:
        raise ControlError(f"variant {bad[0]} runs on the rigid plant only (the compliant "
                           "run takes no setpoints of its own)")


def sag_along(params: PlatformParams, motion: Motion, poses: int = SAG_POSES) -> np.ndarray:
    """(N, 6) static deflection of the compliant mechanism along ``motion``: platform
    origin displacement (m) and rotation vector of ``R R_cmd^T`` (rad), base coordinates,
    motors locked at their setpoints, at each sample's commanded pose and elevation
    (solved at ``poses`` samples, linear in time between them)."""
    fn = engines.elastic_function("analytic", "static_deflection")
    n = len(motion)
    idx = np.unique(np.linspace(0, n - 1, min(poses, n)).round().astype(int))
    rows = []
    for k in idx:
        pose = np.concatenate([motion.position[k], matrix_to_rpy(motion.rotation[k])])
        el = None if params.fixed_mount else float(motion.elevation[k])
        rows.append(fn(params, el, pose, float(motion.azimuth[k]), hold="locked").platform)
    rows = np.array(rows)
    return np.stack([np.interp(motion.t, motion.t[idx], rows[:, j]) for j in range(6)],
                    axis=1)


def displaced(motion: Motion, offset: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions (N, 3) m and rotations (N, 3, 3) of ``motion``'s commanded poses displaced
    by ``offset`` (N, 6): origin + offset[:3], rotation ``Rot(offset[3:]) R_cmd``."""
    return (motion.position + offset[:, :3],
            rotvec_to_matrix(offset[:, 3:]) @ motion.rotation)


def corrected_motion(params: PlatformParams, motion: Motion, sag: np.ndarray) -> Motion:
    """``motion`` with each commanded pose moved against its static deflection ``sag``
    (N, 6) (module docstring): position ``p - sag[:3]``, rotation ``Rot(-sag[3:]) R``;
    rates and accelerations unchanged (the sag's own rate is left out: it changes with the
    elevation and the pose, far slower than the servo)."""
    p, R = displaced(motion, -sag)
    kw = {f: getattr(motion, f) for f in trajectory.ARRAY_FIELDS}
    kw.update(position=p, rotation=R)
    return trajectory.check_motion(params, Motion(**kw, name=motion.name
                                                  + " (deflection-corrected)"))


def platform_pose(run: Any, commanded: Motion) -> tuple[np.ndarray, np.ndarray]:
    """The run's platform poses (positions (N, 3) m, rotations (N, 3, 3)) from its
    ``platform_offset`` against the ``commanded`` motion it ran."""
    return displaced(commanded, np.asarray(run.platform_offset))
