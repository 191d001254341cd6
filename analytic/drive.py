"""Screw drive train of the legs and the passive rotation angle (pure numpy).

docs/drivetrain-notes.md. Per leg, a rotor group R (motor rotor + gear input) spins about
the leg axis s relative to the cylinder by the motor angle theta_m, a screw group S (gear
output + screw) by ``theta_s = theta_m / N``; the nut is fixed to the piston, which turns
relative to the cylinder by the passive rotation phi. The screw relation (lead p, signed)

    l - l_0 = (p / 2 pi)(theta_s - phi)

gives ``thetadot_s = (2 pi / p) ldot + phidot = J_theta xdot`` with
``J_theta = (2 pi / p) J_p + (k_p - k_c)^T`` (k: spin Jacobian rows, ``lam = k^T xdot``).

Virtual work with the motor torques T (rotor relative to cylinder) is
``N J_theta^T T = -Q``, Q including R and S (axial inertias J_R, J_S; their masses and
normal inertias are the cylinder's). With ``G = N T + N s.n_R + s.n_S`` and
``F = (2 pi / p) G`` (the axial force of the nut on the piston; s.n = -J lamdot, the
absolute axial angular accelerations) this is

    J_F^T F = -Q',   J_F = J_p + (p / 2 pi)(k_p - k_c)^T,

where Q' is Q with the rotor groups' moments lumped into the cylinder's (both have the
rotation Jacobian ``J_w + s k_c^T`` apart from the spin term that G collects). Then
``T = p F / (2 pi N) - s.n_R - s.n_S / N``.
"""

from __future__ import annotations

import numpy as np

from nsrt_sim.params import DriveParams, PlatformParams
from nsrt_sim.trajectory import Motion

from .bodies import VARIANT_SPINS, BaseChunk
from .kinematics import LegGeometry, LegState
from .vec3 import cross, dot

TWO_PI = 2.0 * np.pi


def relative_spin(st: LegState, variant: str) -> tuple[np.ndarray, np.ndarray]:
    """phidot (6, n) rad/s and phiddot (6, n) rad/s^2 of the piston relative to the cylinder.

    ``lam_p - lam_c`` of the variant: ``exact`` both from the U-joints, ``complete`` the
    piston's (cylinder spin 0 by assumption), 0 for ``simplified`` and ``exact_ups``.
    """
    base_spin, top_spin, with_cyl = VARIANT_SPINS[variant]
    if with_cyl or not top_spin:
        z = np.zeros_like(st.length)
        return z, z.copy()
    if base_spin:
        return st.lam_p - st.lam_c, st.lamdot_p - st.lamdot_c
    return st.lam_p.copy(), st.lamdot_p.copy()


def force_jacobian_transpose(st: LegState, variant: str, h1: np.ndarray, lead: float | None,
                             out: np.ndarray) -> np.ndarray:
    """J_F^T = J_p^T + (p / 2 pi)(k_p - k_c) (6, 6 legs, n) into ``out``; J_p^T = [s; r x s]
    where the variant has no passive rotation or ``lead`` is None (no drive train).

    ``lam_c = c1 h1.w_perp / (1 - c1^2)`` and ``w_perp = J_w xdot``, ``J_w^T h =
    [(h x s)/l; r x (h x s)/l]``, so ``k_c = c1/(1 - c1^2) J_w^T h1`` (0 for ``complete``);
    ``lam_p = [c4 h4.(w_perp - w) + w.s]/(1 - c4^2)`` gives
    ``k_p = [c4 J_w^T h4 + (0; s - c4 h4)] / (1 - c4^2)`` (physics-notes section 3). With
    ``y = (p / 2 pi)(c4/(1 - c4^2) h4 x s - c1/(1 - c1^2) h1 x s)/l`` and ``t = s + y``:
    ``J_F^T = [t; r x t + (p / 2 pi)(s - c4 h4)/(1 - c4^2)]`` (``h x s`` from the leg state).
    """
    base_spin, top_spin, with_cyl = VARIANT_SPINS[variant]
    s = st.s
    t, mom = out[:3], out[3:]
    if lead is None or with_cyl or not top_spin:
        t[...] = s
        cross(st.r, s, out=mom)
        return out
    alpha = lead / TWO_PI
    coef = st.c4 * st.inv_d4
    coef *= st.inv_l
    coef *= alpha
    np.multiply(st.u4, coef, out=t)
    if base_spin:
        coef = st.c1 * st.inv_d1
        coef *= st.inv_l
        coef *= alpha
        t -= st.u1 * coef
    t += s
    cross(st.r, t, out=mom)
    extra = st.c4 * st.h4
    np.subtract(s, extra, out=extra)
    extra *= alpha * st.inv_d4
    mom += extra
    return out


def _axial_moments(st: LegState, bc: BaseChunk, lams: tuple[np.ndarray, ...],
                   lamds: tuple[np.ndarray, ...], inertias: tuple[float, ...]
                   ) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """Axial scalars and the summed inertia moment of bodies with I = J s s^T spinning at
    ``lam`` about s relative to B (normal angular velocity w_perp), absolute w and wdot.

    With ``w = Om + w_perp + lam s`` (absolute) the moment ``-(I wdot + w x I w)`` is
    ``-J (s.wdot s + (s.w)(w x s))``, and with s.s = 1, s.sdot = s.wdot_perp = 0:
    ``s.wdot = lamd + sigma``, ``sigma = s.(Omd + Om x w_perp)``; ``s.w = lam + s.Om``;
    ``w x s = (Om + w_perp) x s`` (= sdot on a fixed base, where sigma = s.Om = 0).

    Returns
    -------
    axial : list of (6, n), ``J (lamd + sigma)`` per body (the moment's axial part, negated)
    gyro : list of (6, n), ``J (lam + s.Om)`` per body
    wxs : (3, 6, n), ``(Om + w_perp) x s``
    """
    s = st.s
    if bc.om is None:
        axial = [j * ld for j, ld in zip(inertias, lamds, strict=True)]
        gyro = [j * lam for j, lam in zip(inertias, lams, strict=True)]
        return axial, gyro, st.sdot
    sigma = dot(s, bc.omd + cross(bc.om, st.w_perp))
    sw = dot(s, bc.om)
    axial = [j * (ld + sigma) for j, ld in zip(inertias, lamds, strict=True)]
    gyro = [j * (lam + sw) for j, lam in zip(inertias, lams, strict=True)]
    return axial, gyro, cross(st.w_perp + bc.om, s)


def _moment(s: np.ndarray, wxs: np.ndarray, axial: np.ndarray, gyro: np.ndarray) -> np.ndarray:
    """``-(axial s + gyro wxs)`` (3, 6, n)."""
    out = s * axial
    out += wxs * gyro
    return np.negative(out, out=out)


class DriveChunk:
    """Drive-train kinematics and rotor-group moments of one chunk (component-first).

    Attributes
    ----------
    speed : (6, n) rad/s, motor speed thetadot_m relative to the cylinder
    n_extra : (3, 6, n) N m, summed inertia moments of the rotor and screw groups
    n_rotor, n_screw : (3, 6, n) N m, each group's moment (computed on first use)
    """

    def __init__(self, drive: DriveParams, st: LegState, bc: BaseChunk, variant: str,
                 phid: np.ndarray, phidd: np.ndarray):
        base_spin = VARIANT_SPINS[variant][0]
        p, ratio = drive.screw_lead, drive.gear_ratio
        k = TWO_PI / p
        ths_d = k * st.rate
        ths_d += phid
        ths_dd = k * st.acc
        ths_dd += phidd
        self.drive = drive
        self.speed = ratio * ths_d
        if base_spin:
            lams = (st.lam_c + self.speed, st.lam_c + ths_d)
            lamds = (st.lamdot_c + ratio * ths_dd, st.lamdot_c + ths_dd)
        else:
            lams, lamds = (self.speed, ths_d), (ratio * ths_dd, ths_dd)
        self._axial, self._gyro, self._wxs = _axial_moments(
            st, bc, lams, lamds, (drive.rotor_inertia, drive.screw_inertia))
        #: summed axial scalars ``J (lamd + sigma)``, ``J (lam + s.Om)`` of both groups:
        #: ``n_extra = -(axial_sum s + gyro_sum wxs)``
        self.axial_sum = self._axial[0] + self._axial[1]
        self.gyro_sum = self._gyro[0] + self._gyro[1]
        self.s = st.s
        self._n_extra = None

    @property
    def n_extra(self) -> np.ndarray:
        if self._n_extra is None:
            self._n_extra = _moment(self.s, self._wxs, self.axial_sum, self.gyro_sum)
        return self._n_extra

    @property
    def n_rotor(self) -> np.ndarray:
        return _moment(self.s, self._wxs, self._axial[0], self._gyro[0])

    @property
    def n_screw(self) -> np.ndarray:
        return _moment(self.s, self._wxs, self._axial[1], self._gyro[1])

    def motor_torque(self, force: np.ndarray) -> np.ndarray:
        """T (6, n) N m from the nut force F (6, n) N: ``p F/(2 pi N) - s.n_R - s.n_S/N``
        (``s.n = -J s.wdot``, see :func:`_axial_moments`)."""
        ratio = self.drive.gear_ratio
        out = (self.drive.screw_lead / (TWO_PI * ratio)) * force
        out += self._axial[0]
        out += self._axial[1] / ratio
        return out

    def screw_torque(self, force: np.ndarray) -> np.ndarray:
        """(p / 2 pi) F (6, n) N m: torque of the screw on the nut (piston) about +s."""
        return (self.drive.screw_lead / TWO_PI) * force


def cross_axis_angle(s: np.ndarray, h1: np.ndarray, h4: np.ndarray, c1: np.ndarray,
                     c4: np.ndarray) -> np.ndarray:
    """``atan2(s.(u_c x u_p), u_c.u_p)`` rad of the U-joint cross axes (before the home
    offset), component-first (see :mod:`analytic.vec3`): s, h1, h4 (3, ...) unit,
    ``c1 = h1.s``, ``c4 = h4.s`` (...) -> (...).

    With the unnormalised axes ``u_c = s x h1``, ``u_p = s x h4`` (atan2 is unchanged by
    their common positive factor ``|s x h1||s x h4|``, nonzero inside the U-joint margin) and
    ``|s| = 1``: ``(s x h1) x (s x h4) = (s.(h1 x h4)) s`` and, by Lagrange's identity,
    ``(s x h1).(s x h4) = h1.h4 - c1 c4``.
    """
    return np.arctan2(dot(s, cross(h1, h4)), dot(h1, h4) - c1 * c4)


def home_cross_axis_angle(params: PlatformParams) -> np.ndarray:
    """phi_home (6,) rad: :func:`cross_axis_angle` at the home pose."""
    d0 = np.asarray(params.home_leg_vectors).T
    s0 = d0 / np.sqrt(dot(d0, d0))
    h40 = (params.platform_axes @ params.home_rotation.T).T
    h1 = LegGeometry.of(params).h1[:, :, 0]
    return cross_axis_angle(s0, h1, h40, dot(h1, s0), dot(h40, s0))


def relative_cross_axis_angle(h1: np.ndarray, h4: np.ndarray, u4: np.ndarray, c1: np.ndarray,
                              c4: np.ndarray, home_cos: np.ndarray,
                              home_sin: np.ndarray) -> np.ndarray:
    """phi (6, n) rad in (-pi, pi]: :func:`cross_axis_angle` less phi_home, wrapped.

    ``u4 = h4 x s`` (so ``s.(h1 x h4) = h1.u4``); h1 (3, 6, 1), h4, u4 (3, 6, n);
    ``home_cos``, ``home_sin``: cos and sin of phi_home (:func:`home_cross_axis_angle`),
    (6, n) (tiled: a same-shape operand takes numpy's fast loop) or (6, 1). The vector
    (u_c.u_p, s.(u_c x u_p)) is turned by -phi_home, so its angle is already wrapped; it is
    taken by arctan of the ratio (half the time of arctan2) where the turned cosine is
    positive (|phi| < pi/2, every real pose), by arctan2 elsewhere.
    """
    y = dot(h1, u4)
    x = dot(h1, h4)
    x -= c1 * c4
    xr = x * home_cos
    xr += y * home_sin
    y *= home_cos
    y -= x * home_sin
    with np.errstate(divide="ignore", invalid="ignore"):
        phi = np.arctan(y / xr)
    bad = ~(xr > 0.0)
    if np.any(bad):
        phi[bad] = np.arctan2(y[bad], xr[bad])
    return phi


def passive_rotation(params: PlatformParams, motion: Motion, variant: str,
                     rate: np.ndarray, rate_dot: np.ndarray,
                     angle: np.ndarray | None = None, from_home: bool = False
                     ) -> tuple[np.ndarray, str]:
    """Passive rotation phi (N, 6) rad of each piston relative to its cylinder, and how.

    ``exact``: the closed form of docs/drivetrain-notes.md section 2, zero at home: with the
    base cross axis ``u_c = unit(s x h1)`` (fixed in the cylinder) and the top cross axis
    ``u_p = unit(s x h4)`` (fixed in the piston), ``phi = atan2(s.(u_c x u_p), u_c.u_p) -
    phi_home``, wrapped to (-pi, pi] (:func:`cross_axis_angle`). ``complete`` (cylinder
    spin 0 by assumption, so no cylinder angle exists): the piston spin ``rate`` integrated
    from the motion's first sample (phi = 0 there) by the two-point Hermite rule with
    ``rate_dot`` (error O(h^5) per step). ``simplified``, ``exact_ups``: 0 by assumption.

    Parameters
    ----------
    params, motion, variant
    rate, rate_dot : (N, 6) rad/s, rad/s^2, phidot and phiddot of the variant
    angle : (N, 6) rad, ``exact`` only (required there): :func:`cross_axis_angle` along the
        motion, from the caller's leg states
    from_home : ``angle`` is already phi (:func:`relative_cross_axis_angle`): returned as is

    Returns
    -------
    phi : (N, 6) rad
    how : str, for ``Result.meta["passive_rotation"]``
    """
    if variant == "exact":
        if angle is None:
            raise ValueError("passive_rotation: the exact variant needs angle (N, 6) rad")
        if from_home:
            return angle, "closed form from the U-joint cross axes, zero at home"
        # Both angles are in [-pi, pi]: one turn added or taken off wraps the difference.
        a = angle - home_cross_axis_angle(params)
        a[a > np.pi] -= TWO_PI
        a[a <= -np.pi] += TWO_PI
        return a, "closed form from the U-joint cross axes, zero at home"
    if variant == "complete":
        t = np.asarray(motion.t)
        h = np.diff(t)[:, None]
        inc = 0.5 * h * (rate[1:] + rate[:-1]) + h * h / 12.0 * (rate_dot[:-1] - rate_dot[1:])
        phi = np.zeros_like(rate)
        np.cumsum(inc, axis=0, out=phi[1:])
        return phi, ("piston spin integrated from the motion's start (zero at t[0]); the "
                     "cylinder spin is 0 by assumption")
    return np.zeros_like(rate), "0 by assumption (no spin of the piston relative to the cylinder)"
