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

from dataclasses import dataclass, field

import numpy as np

from nsrt_sim.kinematics import fk
from nsrt_sim.params import PlatformParams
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


#: The one forward-kinematics error type (not converged, or J_p singular), shared with
#: :mod:`nsrt_sim.kinematics.fk`; :func:`forward_kinematics` raises it.
ForwardKinematicsError = fk.FKError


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
    d_aug : (3, 6, 5), per component c ``[a | 1 | -b_c]``: one matmul with
        ``[R_c; p_c; 1]`` gives the leg vectors ``d = R a_i + p - b_i``
    x_dot : (12, 7), ``[[a | -b | 1]; [h4 | 0 | 0]]``: one matmul with
        ``[R^T x; x; x.p]`` gives ``x.d_i`` and ``x.(R h4_i)`` for a per-sample vector x
    """

    b: np.ndarray
    a: np.ndarray
    h1: np.ndarray
    h4: np.ndarray
    a_aug: np.ndarray
    d_aug: np.ndarray
    x_dot: np.ndarray
    _tiles: dict = field(default_factory=dict, compare=False, repr=False)

    def h1_tiled(self, n: int) -> np.ndarray:
        """h1 broadcast to (3, 6, n), contiguous (kept per n): products with a same-shape
        operand take numpy's contiguous inner loop."""
        out = self._tiles.get(n)
        if out is None:
            out = self._tiles[n] = np.ascontiguousarray(np.broadcast_to(self.h1, (3, 6, n)))
        return out

    @staticmethod
    def of(params: PlatformParams) -> LegGeometry:
        """Geometry of a parameter set."""
        a = np.array(params.platform_joints, dtype=float)
        b = np.array(params.base_joints, dtype=float)
        h4 = np.array(params.platform_axes, dtype=float)
        one = np.ones((6, 1))
        d_aug = np.stack([np.concatenate([a, one, -b[:, c:c + 1]], axis=1) for c in range(3)])
        x_dot = np.concatenate([np.concatenate([a, -b, one], axis=1),
                                np.concatenate([h4, np.zeros((6, 4))], axis=1)])
        return LegGeometry(b=b.T[:, :, None], a=a,
                           h1=np.array(params.base_axes).T[:, :, None], h4=h4,
                           a_aug=np.concatenate([a, one], axis=1), d_aug=d_aug, x_dot=x_dot)


def rotate_points(rc: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """``R @ x_j`` for rotations rc (3, 3, n) (component-first) and points (m, 3) -> (3, m, n)."""
    # One BLAS call per component row block: (m, 3) @ (3, n).
    return np.matmul(pts, rc)


@dataclass
class LegState:
    """Leg kinematics of one chunk of n samples, component-first (internal to ``analytic``).

    Vectors are (3, 6, n) (component, leg, sample), scalars (6, n). Spin fields are None
    when not requested. ``w_perp`` is computed on first use (on a fixed base only the spin
    rates need it, and they take it from ``u1``, ``u4``).
    """

    r: np.ndarray          # R a_i, m
    s: np.ndarray          # unit leg vectors
    length: np.ndarray     # m
    rate: np.ndarray       # m/s
    acc: np.ndarray        # m/s^2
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
    u1: np.ndarray | None = None     # h1 x s, (3, 6, n)
    h4: np.ndarray | None = None     # R h4_i, (3, 6, n)
    c4: np.ndarray | None = None     # h4 . s
    inv_d4: np.ndarray | None = None  # 1 / (1 - c4^2)
    lam_p: np.ndarray | None = None  # exact top U-joint spin rate, rad/s
    lamdot_p: np.ndarray | None = None
    u4: np.ndarray | None = None     # h4 x s, (3, 6, n)
    _w_perp: np.ndarray | None = None

    @property
    def w_perp(self) -> np.ndarray:
        """(3, 6, n) rad/s, the leg's angular velocity normal to it, ``s x sdot``."""
        if self._w_perp is None:
            self._w_perp = cross(self.s, self.sdot)
        return self._w_perp


def _check_singular(c: np.ndarray, d: np.ndarray, min_sin: float, which: str,
                    t: np.ndarray | None) -> None:
    """Raise if ``d = 1 - c^2`` falls below ``min_sin^2`` anywhere."""
    if d.min() < min_sin * min_sin:
        i, k = np.unravel_index(np.argmin(d), d.shape)
        when = f" at t = {t[k]:.6g} s" if t is not None else f" at sample {k}"
        raise UJointSingularityError(
            f"{which} U-joint of leg {i + 1} is singular{when}: the leg is within "
            f"{np.degrees(np.arccos(min(1.0, abs(c[i, k])))):.3g} deg of the joint axis "
            f"(|h.s| = {abs(c[i, k]):.9f}, limit sin = {min_sin:g})")


def _cross_cols(w: np.ndarray, m: np.ndarray, out: np.ndarray, tmp: np.ndarray) -> np.ndarray:
    """``[w]x M`` column by column: w (3, n), m (3, 3, n) (row, column, sample) -> out;
    ``tmp`` (3, n) scratch."""
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        np.multiply(w[j], m[k], out=out[i])
        np.multiply(w[k], m[j], out=tmp)
        out[i] -= tmp
    return out


@dataclass
class SamplePrep:
    """Per-sample matrices of :func:`leg_state` (component-first, n samples).

    Attributes
    ----------
    m0 : (3, 5, n), ``[R_c; p_c; 1]`` per row c of R
    mats : (2, 3, 4, n), ``[[w]x R | v]`` and ``[([wd]x + [w]x [w]x) R | vd]``
    xs : (2, 7, n), ``[R^T x; x; x.p]`` for x = w, wd
    """

    m0: np.ndarray
    mats: np.ndarray
    xs: np.ndarray


def sample_prep(p: np.ndarray, rc: np.ndarray, v: np.ndarray, w: np.ndarray,
                vd: np.ndarray, wd: np.ndarray) -> SamplePrep:
    """:class:`SamplePrep` of n samples (arguments as in :func:`leg_state`).

    Per-sample arithmetic only (a few dozen short operations per chunk).
    """
    n = rc.shape[2]
    w0, wd0 = w[:, 0], wd[:, 0]
    m0 = np.empty((3, 5, n))
    m0[:, :3] = rc
    m0[:, 3] = p[:, 0]
    m0[:, 4] = 1.0
    mats = np.empty((2, 3, 4, n))
    tmp = np.empty((3, n))
    wr = _cross_cols(w0, rc, mats[0, :, :3], tmp)
    mats[0, :, 3] = v[:, 0]
    ar = _cross_cols(wd0, rc, mats[1, :, :3], tmp)
    ar += _cross_cols(w0, wr, np.empty((3, 3, n)), tmp)
    mats[1, :, 3] = vd[:, 0]
    ww = np.empty((3, 2, n))
    ww[:, 0], ww[:, 1] = w0, wd0
    xs = np.empty((2, 7, n))
    xs[:, 0:3] = np.einsum("jin,jkn->kin", rc, ww)
    xs[:, 3:6] = ww.transpose(1, 0, 2)
    xs[:, 6] = np.einsum("ikn,in->kn", ww, p[:, 0])
    return SamplePrep(m0, mats, xs)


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
    ``R a_i``, ``d_i = R a_i + p - b_i``, the velocity ``v + w x R a_i`` and the
    acceleration ``vd + (wd x + w x w x) R a_i`` of the platform joints are affine in a_i
    with per-sample matrices ``[R | p]``, ``[[w]x R | v]``, ``[([wd]x + [w]x [w]x) R | vd]``:
    batched matmuls with ``[a_i | 1]`` (:class:`LegGeometry`) give them. The leg direction's
    derivatives then follow from ``d = l s``: ``sdot = (va - ldot s)/l``,
    ``sddot = (aa - lddot s - 2 ldot sdot)/l``, ``w_perp = s x sdot``,
    ``wdot_perp = s x sddot`` (equal to the physics-notes forms).

    Spin rates: with ``u = h x s``, ``h.w_perp = u.sdot`` and ``h.wdot_perp = u.sddot``;
    dots of s with a per-sample vector x come from ``x.d_i = (R^T x).a_i + x.p - x.b_i``
    (one small matmul), ``w.sdot = (w.v - ldot w.s)/l`` (``w.(w x R a) = 0``), and
    ``(w x h4).w_perp = (w.s)(h4.sdot) - (w.sdot) c4`` (Binet-Cauchy).
    """
    prep = sample_prep(p, rc, v, w, vd, wd)
    m0, mats = prep.m0, prep.mats
    vaa = np.matmul(geom.a_aug, mats)      # (2, 3, 6, n): va, aa
    va, aa = vaa[0], vaa[1]
    r = np.matmul(geom.a, rc)              # R a_i
    s = np.matmul(geom.d_aug, m0)          # d_i, made unit below
    length = dot(s, s)
    np.sqrt(length, out=length)
    inv_l = np.divide(1.0, length)
    s *= inv_l
    rate = dot(s, va)
    sdot = np.multiply(s, rate)
    np.subtract(va, sdot, out=sdot)
    sdot *= inv_l
    acc = dot(sdot, sdot)
    acc *= length
    acc += dot(s, aa)
    sddot = np.multiply(s, acc)
    np.subtract(aa, sddot, out=sddot)
    tmp6 = np.multiply(sdot, 2.0 * rate)
    sddot -= tmp6
    sddot *= inv_l
    wdot_perp = cross(s, sddot)
    st = LegState(r=r, s=s, length=length, rate=rate, acc=acc, wdot_perp=wdot_perp,
                  sdot=sdot, sddot=sddot, va=va, aa=aa, inv_l=inv_l)
    if base_spin:
        _base_spin(geom, st, min_sin, t)
    if top_spin:
        _top_spin(geom, st, rc, prep, w, v, min_sin, t)
    return st


def _base_spin(geom: LegGeometry, st: LegState, min_sin: float, t: np.ndarray | None
               ) -> None:
    """The base U-joint spin rate ``lam_c`` (6, n) rad/s and its derivative into ``st``
    (:func:`leg_state`'s notes)."""
    s, sdot, sddot = st.s, st.sdot, st.sddot
    h1 = geom.h1
    c1 = dot(h1, s)
    d1 = c1 * c1
    np.subtract(1.0, d1, out=d1)
    _check_singular(c1, d1, min_sin, "base", t)
    inv_d1 = np.divide(1.0, d1, out=d1)
    u1 = cross(geom.h1_tiled(s.shape[2]), s)
    q1 = dot(u1, sdot)                 # h1 . w_perp
    lam = c1 * q1
    lam *= inv_d1
    c1d = dot(h1, sdot)
    # d/dt [c q / (1 - c^2)] = (c' q + c q' + 2 c c' lam) / (1 - c^2)
    num = dot(u1, sddot)               # h1 . wdot_perp
    t2 = np.multiply(c1d, 2.0)
    t2 *= lam
    num += t2
    num *= c1
    q1 *= c1d
    num += q1
    num *= inv_d1
    st.lamdot_c = num
    st.c1, st.inv_d1, st.lam_c, st.u1 = c1, inv_d1, lam, u1


def _top_spin(geom: LegGeometry, st: LegState, rc: np.ndarray, prep: SamplePrep,
              w: np.ndarray, v: np.ndarray, min_sin: float, t: np.ndarray | None) -> None:
    """The top U-joint spin rate ``lam_p`` (6, n) rad/s and its derivative into ``st``
    (:func:`leg_state`'s notes); ``w`` (3, 1, n) rad/s, ``v`` (3, 1, n) m/s the platform's
    angular velocity and velocity."""
    s, sdot, sddot, rate, inv_l = st.s, st.sdot, st.sddot, st.rate, st.inv_l
    w0 = w[:, 0]
    h4 = np.matmul(geom.h4, rc)        # R h4_i
    c4 = dot(h4, s)
    d4 = c4 * c4
    np.subtract(1.0, d4, out=d4)
    _check_singular(c4, d4, min_sin, "top", t)
    inv_d4 = np.divide(1.0, d4, out=d4)
    # w.d, wd.d, h4.w, h4.wd from [R^T x; x; x.p] (see the notes).
    xd = np.matmul(geom.x_dot, prep.xs)    # (2, 12, n)
    ws, wds = xd[0, :6], xd[1, :6]
    ws *= inv_l                        # w.s
    wds *= inv_l                       # wd.s
    h4w, h4wd = xd[0, 6:], xd[1, 6:]
    u4 = cross(h4, s)
    h4sd = dot(h4, sdot)
    wsd = np.multiply(ws, rate)        # w.sdot = (w.v - ldot w.s)/l
    np.subtract(np.einsum("in,in->n", w0, v[:, 0]), wsd, out=wsd)
    wsd *= inv_l
    h4u = dot(u4, sdot)                # h4 . w_perp
    h4u -= h4w
    lam = c4 * h4u
    lam += ws
    lam *= inv_d4
    c4d = dot(w, u4)                   # (w x h4) . s
    c4d += h4sd
    num = dot(u4, sddot)               # h4 . wdot_perp
    num -= h4wd
    num += ws * h4sd                   # (w x h4) . w_perp
    num -= wsd * c4
    num *= c4
    num += c4d * h4u
    num += wds
    num += wsd
    t2 = np.multiply(c4, 2.0)
    t2 *= c4d
    t2 *= lam
    num += t2
    num *= inv_d4
    st.lamdot_p = num
    st.h4, st.c4, st.inv_d4, st.lam_p, st.u4 = h4, c4, inv_d4, lam, u4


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
    """Leg lengths (N, 6) m and J_p (N, 6, 6) for poses (N, 3), (N, 3, 3): the shared
    :func:`nsrt_sim.kinematics.fk.lengths_and_jacobian` on the geometry of ``params``."""
    return fk.lengths_and_jacobian(params.base_joints, params.platform_joints, position,
                                   rotation)


def forward_kinematics(params: PlatformParams, leg_length: np.ndarray,
                       guess: tuple[np.ndarray, np.ndarray] | None = None, *,
                       tol: float | None = None, max_iter: int = fk.FK_MAX_ITER
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Pose from leg lengths: the shared solver :func:`nsrt_sim.kinematics.fk.forward_kinematics`
    on the geometry of ``params``.

    An adapter: it takes a :class:`PlatformParams` instead of joint arrays, starts at the
    home pose by default and always returns a sample axis.

    Parameters
    ----------
    params : PlatformParams
    leg_length : (N, 6) or (6,) m, true leg lengths (the geometry's; an indicated length
        plus ``params.leg_length_offset`` is one, docs/calibration.md)
    guess : (position (N, 3) m, rotation (N, 3, 3)) start; default the home pose. The
        platform has several assembly modes: the one connected to the guess is found.
    tol : float or None, m, largest leg-length residual accepted (None: the shared
        solver's :data:`~nsrt_sim.kinematics.fk.FK_LENGTH_RTOL` times the longest leg)
    max_iter : int, Newton iterations

    Returns
    -------
    position : (N, 3) m, rotation : (N, 3, 3) platform2base

    Raises
    ------
    ValueError
        Naming the argument with a bad shape or a non-finite or non-positive entry.
    ForwardKinematicsError
        (:class:`nsrt_sim.kinematics.fk.FKError`) not converged, or J_p singular.
    """
    target = np.asarray(leg_length, dtype=float)
    if target.ndim not in (1, 2) or target.shape[-1] != 6:
        raise ValueError(f"leg_length must have shape (N, 6) or (6,), got {target.shape}")
    target = np.atleast_2d(target)
    n = target.shape[0]
    if guess is None:
        guess = (params.home_position, params.home_rotation)
    pos = np.broadcast_to(np.asarray(guess[0], dtype=float), (n, 3))
    rot = np.broadcast_to(np.asarray(guess[1], dtype=float), (n, 3, 3))
    return fk.forward_kinematics(params.base_joints, params.platform_joints, target, pos, rot,
                                 tol=tol, max_iter=max_iter)
