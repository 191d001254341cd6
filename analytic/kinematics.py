"""Inverse and forward kinematics of the 6-UPU legs, relative to the base (pure numpy).

Equations: physics-notes sections 2 and 3. Everything here is relative to the base frame B
(the mount's motion enters only the dynamics). Poses are ``position`` (N, 3) m of the
platform origin in B and ``rotation`` (N, 3, 3) platform2base; the platform twist is
``[v; w]`` (velocity of the platform origin and angular velocity, both in B).

U-joint angles
--------------
Base joint of leg i: the cross turns by ``theta1`` about h1 (fixed in B), the cylinder by
``theta2`` about the cross axis ``h2 = cos(theta1) u0 + sin(theta1) n0`` (fixed in the
cylinder, perpendicular to h1 and s), where ``n0`` is the unit projection of the home leg
direction on the plane normal to h1 and ``u0 = n0 x h1``. Then ``theta1 = atan2(-p.u0, p.n0)``
with ``p = s - (h1.s) h1``, and ``theta2 = atan2(h1.s, |p|) - atan2(h1.s0, |p0|)``: both are
zero at home, and the cylinder's angular velocity is ``theta1' h1 + theta2' h2``.
Top joint: the same construction in platform coordinates with h4 (fixed in P), the leg
direction ``R^T s`` and the second axis g fixed in the piston; the piston's angular velocity
relative to the platform is ``theta4' h4 + theta5' g``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nsrt_sim.params import PlatformParams
from nsrt_sim.rotations import rotvec_to_matrix
from nsrt_sim.trajectory import Motion

# The batched 6x6 solver lives in analytic.linalg6; re-exported here, where it was.
from .linalg6 import PIVOT_THRESHOLD as PIVOT_THRESHOLD
from .linalg6 import condition_number
from .linalg6 import solve6 as solve6
from .vec3 import cross, dot, legs_last

#: Smallest allowed sine of the angle between a U-joint first axis and its leg.
DEFAULT_MIN_SIN = 1e-3


class KinematicsError(ValueError):
    """A pose the kinematics cannot handle (base class)."""


class UJointSingularityError(KinematicsError):
    """A leg is (nearly) parallel to a U-joint axis: |h.s| -> 1, the spin rate is undefined."""


class ForwardKinematicsError(KinematicsError):
    """Newton's method on the leg lengths did not converge."""


class SingularJacobianError(KinematicsError):
    """The actuator Jacobian J_p is singular or too ill-conditioned to solve."""


@dataclass(frozen=True)
class LegGeometry:
    """Constant per-leg geometry in component-first layout (see :mod:`analytic.vec3`).

    Attributes
    ----------
    b : (3, 6, 1) m, base joint centres in B
    a : (6, 3) m, platform joint centres in P
    h1 : (3, 6, 1) unit, base U-joint first axes in B
    h4 : (6, 3) unit, top U-joint first axes in P
    a_aug : (6, 4), ``[a | 1]``: one matmul with ``[R | p]`` gives ``R a_i + p``
    """

    b: np.ndarray
    a: np.ndarray
    h1: np.ndarray
    h4: np.ndarray
    a_aug: np.ndarray

    @staticmethod
    def of(params: PlatformParams) -> LegGeometry:
        """Geometry of a parameter set."""
        a = np.array(params.platform_joints, dtype=float)
        return LegGeometry(b=np.array(params.base_joints).T[:, :, None], a=a,
                           h1=np.array(params.base_axes).T[:, :, None],
                           h4=np.array(params.platform_axes),
                           a_aug=np.concatenate([a, np.ones((6, 1))], axis=1))


def rotate_points(rc: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """``R @ x_j`` for rotations rc (3, 3, n) (component-first) and points (m, 3) -> (3, m, n)."""
    # One BLAS call per component row block: (m, 3) @ (3, n).
    return np.matmul(pts, rc)


@dataclass
class LegState:
    """Leg kinematics of one chunk of n samples, component-first (internal to ``analytic``).

    Vectors are (3, 6, n) (component, leg, sample), scalars (6, n). Spin fields are None
    when not requested.
    """

    r: np.ndarray          # R a_i, m
    s: np.ndarray          # unit leg vectors
    length: np.ndarray     # m
    rate: np.ndarray       # m/s
    acc: np.ndarray        # m/s^2
    w_perp: np.ndarray     # rad/s
    wdot_perp: np.ndarray  # rad/s^2
    sdot: np.ndarray       # w_perp x s, 1/s
    sddot: np.ndarray      # wdot_perp x s + w_perp x sdot, 1/s^2
    va: np.ndarray         # velocity of a_i relative to B, m/s
    aa: np.ndarray         # acceleration of a_i relative to B, m/s^2
    inv_l: np.ndarray | None = None  # 1 / length, 1/m
    c1: np.ndarray | None = None     # h1 . s
    inv_d1: np.ndarray | None = None  # 1 / (1 - c1^2)
    lam_c: np.ndarray | None = None  # exact base U-joint spin rate, rad/s
    lamdot_c: np.ndarray | None = None
    h4: np.ndarray | None = None     # R h4_i, (3, 6, n)
    c4: np.ndarray | None = None     # h4 . s
    inv_d4: np.ndarray | None = None  # 1 / (1 - c4^2)
    lam_p: np.ndarray | None = None  # exact top U-joint spin rate, rad/s
    lamdot_p: np.ndarray | None = None


def _check_singular(c: np.ndarray, d: np.ndarray, min_sin: float, which: str,
                    t: np.ndarray | None) -> None:
    """Raise if ``d = 1 - c^2`` falls below ``min_sin^2`` anywhere."""
    if np.any(d < min_sin * min_sin):
        i, k = np.unravel_index(np.argmin(d), d.shape)
        when = f" at t = {t[k]:.6g} s" if t is not None else f" at sample {k}"
        raise UJointSingularityError(
            f"{which} U-joint of leg {i + 1} is singular{when}: the leg is within "
            f"{np.degrees(np.arccos(min(1.0, abs(c[i, k])))):.3g} deg of the joint axis "
            f"(|h.s| = {abs(c[i, k]):.9f}, limit sin = {min_sin:g})")


def _cross_cols(w: np.ndarray, m: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``[w]x M`` column by column: w (3, n), m (3, 3, n) (row, column, sample) -> out."""
    np.multiply(w[1], m[2], out=out[0])
    out[0] -= w[2] * m[1]
    np.multiply(w[2], m[0], out=out[1])
    out[1] -= w[0] * m[2]
    np.multiply(w[0], m[1], out=out[2])
    out[2] -= w[1] * m[0]
    return out


def leg_state(geom: LegGeometry, p: np.ndarray, rc: np.ndarray, v: np.ndarray, w: np.ndarray,
              vd: np.ndarray, wd: np.ndarray, *, base_spin: bool, top_spin: bool,
              min_sin: float = DEFAULT_MIN_SIN, t: np.ndarray | None = None) -> LegState:
    """Leg kinematics for n samples (physics-notes sections 2, 3).

    Parameters
    ----------
    geom : LegGeometry
    p, v, vd : (3, 1, n) m, m/s, m/s^2, platform origin position/velocity/acceleration in B
    rc : (3, 3, n) platform2base rotations, component-first (``R.transpose(1, 2, 0)``)
    w, wd : (3, 1, n) rad/s, rad/s^2, platform angular velocity/acceleration in B
    base_spin, top_spin : compute the exact base/top U-joint spin rates and derivatives
    min_sin : smallest allowed sin(angle(h, s)) before :class:`UJointSingularityError`
    t : (n,) s, only used to name the time in errors

    Returns
    -------
    LegState

    Notes
    -----
    ``R a_i + p``, the velocity ``v + w x R a_i`` and the acceleration
    ``vd + (wd x + w x w x) R a_i`` of the platform joints are affine in a_i with per-sample
    matrices ``[R | p]``, ``[[w]x R | v]``, ``[([wd]x + [w]x [w]x) R | vd]``: one batched
    matmul with ``[a_i | 1]`` gives all three. The leg direction's derivatives then follow
    from ``d = l s``: ``sdot = (va - ldot s)/l``, ``sddot = (aa - lddot s - 2 ldot sdot)/l``,
    ``w_perp = s x sdot``, ``wdot_perp = s x sddot`` (equal to the physics-notes forms).
    """
    n = rc.shape[2]
    w0, wd0 = w[:, 0], wd[:, 0]
    mats = np.empty((3, 3, 4, n))  # (matrix, row, column, sample)
    mats[0, :, :3] = rc
    mats[0, :, 3] = p[:, 0]
    wr = _cross_cols(w0, rc, mats[1, :, :3])
    mats[1, :, 3] = v[:, 0]
    ar = _cross_cols(wd0, rc, mats[2, :, :3])
    ar += _cross_cols(w0, wr, np.empty((3, 3, n)))
    mats[2, :, 3] = vd[:, 0]
    pts = np.matmul(geom.a_aug, mats)      # (3, 3, 6, n): R a + p, va, aa
    rp, va, aa = pts[0], pts[1], pts[2]
    d = rp - geom.b
    r = rp - p
    length = np.sqrt(dot(d, d))
    inv_l = 1.0 / length
    s = d
    s *= inv_l
    rate = dot(s, va)
    sdot = va - rate * s
    sdot *= inv_l
    w_perp = cross(s, sdot)
    acc = dot(s, aa)
    acc += length * dot(sdot, sdot)
    sddot = aa - acc * s
    sddot -= (2.0 * rate) * sdot
    sddot *= inv_l
    wdot_perp = cross(s, sddot)
    st = LegState(r=r, s=s, length=length, rate=rate, acc=acc, w_perp=w_perp,
                  wdot_perp=wdot_perp, sdot=sdot, sddot=sddot, va=va, aa=aa, inv_l=inv_l)
    if base_spin:
        h1 = geom.h1
        c1 = dot(h1, s)
        d1 = 1.0 - c1 * c1
        _check_singular(c1, d1, min_sin, "base", t)
        inv_d1 = np.divide(1.0, d1, out=d1)
        q1 = dot(h1, w_perp)
        lam = c1 * q1
        lam *= inv_d1
        c1d = dot(h1, sdot)
        # d/dt [c q / (1 - c^2)] = (c' q + c q' + 2 c c' lam) / (1 - c^2)
        num = dot(h1, wdot_perp)
        num += 2.0 * c1d * lam
        num *= c1
        num += c1d * q1
        num *= inv_d1
        st.lamdot_c = num
        st.c1, st.inv_d1, st.lam_c = c1, inv_d1, lam
    if top_spin:
        # h4 = R h4_P and its rate w x h4 = ([w]x R) h4_P: one matmul.
        h4s = np.matmul(geom.h4, mats[:2, :, :3])
        h4, h4d = h4s[0], h4s[1]
        c4 = dot(h4, s)
        d4 = 1.0 - c4 * c4
        _check_singular(c4, d4, min_sin, "top", t)
        inv_d4 = np.divide(1.0, d4, out=d4)
        # h4.w and h4.wd are h4_P . (R^T w), h4_P . (R^T wd); and (w x h4) . w = 0.
        rtw = np.matmul(geom.h4, _rt_vecs(rc, w0, wd0))  # (6, 2n)
        h4w, h4wd = rtw[:, :n], rtw[:, n:]
        h4u = dot(h4, w_perp)
        h4u -= h4w
        ws = dot(w, s)
        lam = c4 * h4u
        lam += ws
        lam *= inv_d4
        c4d = dot(h4d, s)
        c4d += dot(h4, sdot)
        num = dot(h4d, w_perp)
        num += dot(h4, wdot_perp)
        num -= h4wd
        num *= c4
        num += c4d * h4u
        num += dot(wd, s)
        num += dot(w, sdot)
        num += 2.0 * c4 * c4d * lam
        num *= inv_d4
        st.lamdot_p = num
        st.h4, st.c4, st.inv_d4, st.lam_p = h4, c4, inv_d4, lam
    return st


def _rt_vecs(rc: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``[R^T x, R^T y]`` (3, 2n) for rc (3, 3, n) and x, y (3, n)."""
    n = rc.shape[2]
    out = np.empty((3, 2 * n))
    for k in range(3):
        out[k, :n] = rc[0, k] * x[0] + rc[1, k] * x[1] + rc[2, k] * x[2]
        out[k, n:] = rc[0, k] * y[0] + rc[1, k] * y[1] + rc[2, k] * y[2]
    return out


def jacobian_transpose(st: LegState) -> np.ndarray:
    """J_p^T (6, 6, n) (row, column, sample): column i is ``[s_i; r_i x s_i]``,
    ``ldot = J_p [v; w]``."""
    return np.concatenate([st.s, cross(st.r, st.s)], axis=0)


# --------------------------------------------------------------------------- public API

@dataclass(frozen=True)
class LegKinematics:
    """Inverse kinematics of N samples (relative to the base), (..., 3) layout.

    Attributes
    ----------
    leg_vector : (N, 6, 3) m, d_i = p + R a_i - b_i in B
    unit : (N, 6, 3), s_i
    length, rate, acc : (N, 6) m, m/s, m/s^2
    w_perp, wdot_perp : (N, 6, 3) rad/s, rad/s^2, leg angular velocity normal to the leg in B
    jacobian : (N, 6, 6) J_p, ``ldot = J_p [v; w]``
    condition : (N,) condition number of J_p (``condition_norm``)
    lam_c, lam_p : (N, 6) rad/s, exact base/top U-joint spin rates about s
    lamdot_c, lamdot_p : (N, 6) rad/s^2
    base_angles, top_angles : (N, 6, 2) rad, (theta1, theta2) and (theta4, theta5), see the
        module docstring
    """

    leg_vector: np.ndarray
    unit: np.ndarray
    length: np.ndarray
    rate: np.ndarray
    acc: np.ndarray
    w_perp: np.ndarray
    wdot_perp: np.ndarray
    jacobian: np.ndarray
    condition: np.ndarray
    lam_c: np.ndarray
    lam_p: np.ndarray
    lamdot_c: np.ndarray
    lamdot_p: np.ndarray
    base_angles: np.ndarray
    top_angles: np.ndarray

    @property
    def passive_rotation_rate(self) -> np.ndarray:
        """(N, 6) rad/s, piston spin relative to the cylinder, lam_p - lam_c (exact 6-UPU)."""
        return self.lam_p - self.lam_c


def _motion_arrays(motion: Motion) -> tuple[np.ndarray, ...]:
    """Position, velocity, angular velocity, accelerations as (3, 1, N)."""
    return tuple(np.ascontiguousarray(np.asarray(x).T)[:, None, :] for x in (
        motion.position, motion.velocity, motion.angular_velocity, motion.acceleration,
        motion.angular_acceleration))


def _angles(h: np.ndarray, s: np.ndarray, s0: np.ndarray) -> np.ndarray:
    """U-joint angles (..., 6, 2) for axes h (6, 3), leg directions s (..., 6, 3), home s0."""
    c0 = np.sum(h * s0, -1)
    p0 = s0 - c0[:, None] * h
    p0n = np.linalg.norm(p0, axis=-1)
    n0 = p0 / p0n[:, None]
    u0 = np.cross(n0, h)
    c = np.sum(h * s, -1)
    p = s - c[..., None] * h
    th1 = np.arctan2(-np.sum(p * u0, -1), np.sum(p * n0, -1))
    th2 = np.arctan2(c, np.linalg.norm(p, axis=-1)) - np.arctan2(c0, p0n)
    return np.stack([th1, th2], -1)


def ujoint_angles(params: PlatformParams, position: np.ndarray,
                  rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """U-joint angles for poses (N, 3) m, (N, 3, 3) platform2base.

    Returns
    -------
    base_angles, top_angles : (N, 6, 2) rad, (theta1, theta2) and (theta4, theta5); see the
        module docstring for the definitions. Zero at home.
    """
    d = (position[:, None, :] + np.einsum("nij,kj->nki", rotation, params.platform_joints)
         - params.base_joints)
    s = d / np.linalg.norm(d, axis=-1, keepdims=True)
    d0 = params.home_leg_vectors
    s0 = d0 / np.linalg.norm(d0, axis=-1, keepdims=True)
    base = _angles(np.asarray(params.base_axes), s, s0)
    s_p = np.einsum("nji,nkj->nki", rotation, s)  # R^T s: leg directions in P
    top = _angles(np.asarray(params.platform_axes), s_p, s0 @ params.home_rotation)
    return base, top


def inverse_kinematics(params: PlatformParams, motion: Motion, *,
                       min_sin: float = DEFAULT_MIN_SIN,
                       condition_norm: str = "fro") -> LegKinematics:
    """Leg kinematics of a motion relative to the base (physics-notes sections 2, 3).

    Parameters
    ----------
    params : PlatformParams
    motion : Motion
    min_sin : smallest allowed sine between a U-joint first axis and its leg
    condition_norm : "fro" (cheap) or "2" (singular values), see :func:`condition_number`

    Returns
    -------
    LegKinematics

    Raises
    ------
    UJointSingularityError
        If a leg comes within ``asin(min_sin)`` of a U-joint first axis.
    """
    geom = LegGeometry.of(params)
    p, v, w, vd, wd = _motion_arrays(motion)
    rc = np.ascontiguousarray(np.asarray(motion.rotation).transpose(1, 2, 0))
    st = leg_state(geom, p, rc, v, w, vd, wd, base_spin=True, top_spin=True, min_sin=min_sin,
                   t=motion.t)
    jt = jacobian_transpose(st)
    base, top = ujoint_angles(params, motion.position, motion.rotation)
    d = st.s * st.length
    return LegKinematics(
        leg_vector=legs_last(d), unit=legs_last(st.s), length=st.length.T, rate=st.rate.T,
        acc=st.acc.T, w_perp=legs_last(st.w_perp), wdot_perp=legs_last(st.wdot_perp),
        jacobian=legs_last(jt), condition=condition_number(jt, norm=condition_norm),
        lam_c=st.lam_c.T, lam_p=st.lam_p.T, lamdot_c=st.lamdot_c.T, lamdot_p=st.lamdot_p.T,
        base_angles=base, top_angles=top)


def leg_lengths_and_jacobian(params: PlatformParams, position: np.ndarray,
                             rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Leg lengths (N, 6) m and J_p (N, 6, 6) for poses (N, 3), (N, 3, 3)."""
    r = np.einsum("nij,kj->nki", rotation, params.platform_joints)
    d = position[:, None, :] + r - params.base_joints
    length = np.linalg.norm(d, axis=-1)
    s = d / length[..., None]
    return length, np.concatenate([s, np.cross(r, s)], axis=-1)


def forward_kinematics(params: PlatformParams, leg_length: np.ndarray,
                       guess: tuple[np.ndarray, np.ndarray] | None = None, *,
                       tol: float = 1e-12, max_iter: int = 50) -> tuple[np.ndarray, np.ndarray]:
    """Pose from leg lengths by Newton's method (vectorised over samples).

    Parameters
    ----------
    params : PlatformParams
    leg_length : (N, 6) or (6,) m
    guess : (position (N, 3) m, rotation (N, 3, 3)) start; default the home pose. The
        platform has several assembly modes: the one nearest the guess is found.
    tol : float, m, largest leg-length residual accepted
    max_iter : int

    Returns
    -------
    position : (N, 3) m, rotation : (N, 3, 3) platform2base

    Raises
    ------
    ForwardKinematicsError
        Naming the first sample that did not converge (or hit a singular Jacobian).
    """
    target = np.atleast_2d(np.asarray(leg_length, dtype=float))
    if target.shape[-1] != 6 or target.ndim != 2 or not np.all(np.isfinite(target)):
        raise ForwardKinematicsError(f"leg_length must be finite with shape (N, 6), got "
                                     f"{np.shape(leg_length)}")
    n = target.shape[0]
    if guess is None:
        pos = np.tile(params.home_position, (n, 1))
        rot = np.tile(params.home_rotation, (n, 1, 1))
    else:
        pos = np.array(np.broadcast_to(guess[0], (n, 3)), dtype=float)
        rot = np.array(np.broadcast_to(guess[1], (n, 3, 3)), dtype=float)
    res = np.full((n, 6), np.inf)
    for _ in range(max_iter):
        length, jac = leg_lengths_and_jacobian(params, pos, rot)
        res = length - target
        err = np.max(np.abs(res), axis=1)
        todo = err > tol
        if not np.any(todo):
            return pos, rot
        with np.errstate(all="ignore"):
            step = -np.linalg.solve(jac[todo], res[todo][..., None])[..., 0]
        if not np.all(np.isfinite(step)):
            k = int(np.flatnonzero(todo)[np.flatnonzero(~np.all(np.isfinite(step), 1))[0]])
            raise ForwardKinematicsError(f"forward kinematics: singular Jacobian at sample {k}")
        pos[todo] += step[:, :3]
        # The twist's angular part is in B: left-multiply the increment.
        rot[todo] = rotvec_to_matrix(step[:, 3:]) @ rot[todo]
    k = int(np.argmax(np.max(np.abs(res), axis=1)))
    raise ForwardKinematicsError(
        f"forward kinematics did not converge in {max_iter} iterations: sample {k} has a "
        f"leg-length residual of {np.max(np.abs(res[k])):.3g} m (tol {tol:g} m); "
        "give a better guess or check that the lengths are reachable")
