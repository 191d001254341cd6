"""The kinematic calibration model: the 42-parameter vector and the loop-closure residuals
(pure numpy; docs/calibration.md).

Parameters ``x`` (42,), all in metres:

- ``x[0:18]``: the base joint centres b_i in B, row-major (b_1x, b_1y, b_1z, b_2x, ...);
- ``x[18:36]``: the platform joint centres a_i in P, row-major;
- ``x[36:42]``: the homing offsets o_i (``[home] leg_length_offset``, true minus indicated
  leg length).

Pose mode (the measured platform pose (p_k, R_k) in base coordinates at pose k, the
indicated leg lengths q_k): the residual of leg i at pose k is

    r_ki = |p_k + R_k a_i - b_i| - (q_ki + o_i + c_ki)

with ``c_ki`` the known length corrections of the pose (the gravity extension of the
elastic legs, the passive-rotation term of a motor-angle length; :func:`corrections`). Its
Jacobian is ``dr/db_i = -s_ki``, ``dr/da_i = R_k^T s_ki``, ``dr/do_i = -1`` (``s_ki`` the
unit leg vector in B): each leg's seven parameters enter only its own residuals.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from nsrt_sim.params import PlatformParams

#: Number of model parameters: base joints (18), platform joints (18), homing offsets (6).
N_PARAMETERS = 42
_AXES = "xyz"


def parameter_names() -> tuple[str, ...]:
    """The 42 parameter names, in the order of the vector (units in the name).

    Returns
    -------
    tuple of str: ``base_joint_I_x_m`` ... ``platform_joint_I_z_m`` ...
    ``leg_length_offset_I_m`` (I = 1..6)
    """
    names = [f"{body}_joint_{i}_{ax}_m" for body in ("base", "platform")
             for i in range(1, 7) for ax in _AXES]
    return tuple(names + [f"leg_length_offset_{i}_m" for i in range(1, 7)])


def vector(params: PlatformParams) -> np.ndarray:
    """The parameter vector of a parameter set.

    Parameters
    ----------
    params : PlatformParams

    Returns
    -------
    (42,) m: base joints in B, platform joints in P, homing offsets
    """
    return np.concatenate([np.asarray(params.base_joints, float).ravel(),
                           np.asarray(params.platform_joints, float).ravel(),
                           np.asarray(params.leg_length_offset, float)])


def split(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``x`` (42,) m -> base joints (6, 3) in B, platform joints (6, 3) in P, offsets (6,)."""
    x = _check_vector(x)
    return x[:18].reshape(6, 3), x[18:36].reshape(6, 3), x[36:]


def _check_vector(x: object) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != (N_PARAMETERS,) or not np.all(np.isfinite(a)):
        raise ValueError(f"x must be {N_PARAMETERS} finite numbers (m), got shape {a.shape}")
    return a


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


def apply(params: PlatformParams, x: np.ndarray) -> PlatformParams:
    """A parameter set with the joint centres and homing offsets of ``x``.

    Parameters
    ----------
    params : PlatformParams, everything else (axes, stroke, masses, ...) is kept
    x : (42,) m, see the module docstring

    Returns
    -------
    PlatformParams
    """
    b, a, o = split(x)
    return replace(params, base_joints=_ro(b), platform_joints=_ro(a),
                   leg_length_offset=_ro(o))


def leg_vectors(x: np.ndarray, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Leg vectors ``d_ki = p_k + R_k a_i - b_i`` (K, 6, 3) m in B at K poses.

    Parameters
    ----------
    x : (42,) m
    position : (K, 3) m in B; rotation : (K, 3, 3) platform2base
    """
    b, a, _ = split(x)
    return position[:, None, :] + np.einsum("kjl,il->kij", rotation, a) - b[None]


def pose_residuals(x: np.ndarray, position: np.ndarray, rotation: np.ndarray,
                   indicated: np.ndarray, correction: np.ndarray | None = None
                   ) -> np.ndarray:
    """Loop-closure residuals of the pose mode, (K, 6) m.

    Parameters
    ----------
    x : (42,) m
    position : (K, 3) m, measured platform origin in B
    rotation : (K, 3, 3), measured platform2base rotation
    indicated : (K, 6) m, indicated leg lengths
    correction : (K, 6) m or None, known length terms added to the indicated lengths
        (:func:`corrections`)

    Returns
    -------
    (K, 6) m, ``|p + R a_i - b_i| - (q_i + o_i + c_i)``
    """
    o = split(x)[2]
    c = 0.0 if correction is None else correction
    return np.linalg.norm(leg_vectors(x, position, rotation), axis=-1) - (indicated + o + c)


def pose_jacobian(x: np.ndarray, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Jacobian of :func:`pose_residuals` with respect to ``x``, (K, 6, 42) m/m.

    Parameters
    ----------
    x : (42,) m
    position : (K, 3) m in B; rotation : (K, 3, 3) platform2base

    Returns
    -------
    (K, 6, 42): ``J[k, i]`` is the gradient of r_ki (the corrections are taken as known,
    independent of x)
    """
    d = leg_vectors(x, position, rotation)
    s = d / np.linalg.norm(d, axis=-1, keepdims=True)
    k = position.shape[0]
    J = np.zeros((k, 6, N_PARAMETERS))
    sa = np.einsum("kij,kli->klj", rotation, s)  # R_k^T s_ki, (K, 6, 3)
    for i in range(6):
        J[:, i, 3 * i:3 * i + 3] = -s[:, i]
        J[:, i, 18 + 3 * i:18 + 3 * i + 3] = sa[:, i]
        J[:, i, 36 + i] = -1.0
    return J


def leg_pose_jacobian(x: np.ndarray, position: np.ndarray, rotation: np.ndarray
                      ) -> np.ndarray:
    """Jacobian of the leg lengths with respect to the measured pose, (K, 6, 6).

    Columns: dp (m, in B) and the small rotation dtheta (rad, in B: ``R -> exp([dtheta]x) R``):
    row i is ``[s_i, (R a_i) x s_i]`` (the platform Jacobian J_p), which carries the pose
    measurement noise into the residuals.
    """
    _, a, _ = split(x)
    d = leg_vectors(x, position, rotation)
    s = d / np.linalg.norm(d, axis=-1, keepdims=True)
    Ra = np.einsum("kjl,il->kij", rotation, a)
    return np.concatenate([s, np.cross(Ra, s)], axis=-1)


def rpy_jacobian(rpy: np.ndarray) -> np.ndarray:
    """(K, 3, 3): the small rotation in B (rad) per change of roll, pitch, yaw (rad),
    columns ``Rz Ry e_x``, ``Rz e_y``, ``e_z`` (``R = Rz Ry Rx``)."""
    b, c = rpy[..., 1], rpy[..., 2]
    cb, sb, cc, sc = np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    zero, one = np.zeros_like(b), np.ones_like(b)
    u1 = np.stack([cc * cb, sc * cb, -sb], -1)
    u2 = np.stack([-sc, cc, zero], -1)
    u3 = np.stack([zero, zero, one], -1)
    return np.stack([u1, u2, u3], -1)


def cross_axis_angle(params: PlatformParams, x: np.ndarray, position: np.ndarray,
                     rotation: np.ndarray) -> np.ndarray:
    """Angle (K, 6) rad between the U-joint cross axes about each leg (docs/drivetrain-notes.md
    section 2): ``atan2(s.(u_c x u_p), u_c.u_p)``, ``u_c = unit(s x h1)``, ``u_p = unit(s x R
    h4)``, with the joint centres of ``x`` and the axes of ``params``."""
    d = leg_vectors(x, position, rotation)
    s = d / np.linalg.norm(d, axis=-1, keepdims=True)
    uc = np.cross(s, np.asarray(params.base_axes)[None])
    up = np.cross(s, np.einsum("kjl,il->kij", rotation, np.asarray(params.platform_axes)))
    uc /= np.linalg.norm(uc, axis=-1, keepdims=True)
    up /= np.linalg.norm(up, axis=-1, keepdims=True)
    return np.arctan2(np.sum(s * np.cross(uc, up), axis=-1), np.sum(uc * up, axis=-1))


def motor_length_correction(params: PlatformParams, x: np.ndarray, position: np.ndarray,
                            rotation: np.ndarray) -> np.ndarray:
    """Passive-rotation length term (K, 6) m of a leg length read from the motor angle alone.

    ``-(p / 2 pi)(phi - phi_0)``: phi the passive rotation of the piston at the pose, phi_0
    at the home pose (where the encoders are zeroed), p the screw lead (``[drive]``). The
    true length is the motor-angle length plus this term plus the offset.
    """
    if params.drive is None:
        raise ValueError(f"parameter set {params.name} has no [drive] table: a motor-angle "
                         "leg length needs the screw lead")
    k = params.drive.screw_lead / (2.0 * np.pi)
    phi = cross_axis_angle(params, x, position, rotation)
    phi0 = cross_axis_angle(params, x, np.asarray(params.home_position)[None],
                            np.asarray(params.home_rotation)[None])
    dphi = np.angle(np.exp(1j * (phi - phi0)))  # wrapped to (-pi, pi]
    return -k * dphi
