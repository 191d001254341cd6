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


def _kc(st: LegState, h1: np.ndarray) -> np.ndarray:
    """k_c (6, 6, n) of the exact base U-joint."""
    y = cross(h1, st.s) * (st.c1 * st.inv_d1 * st.inv_l)
    return np.concatenate([y, cross(st.r, y)], axis=0)


def jacobian_difference(st: LegState, variant: str, h1: np.ndarray) -> np.ndarray | None:
    """``k_p - k_c`` (6, 6 legs, n): ``phidot = (k_p - k_c)^T xdot``; None where phi = 0.

    ``lam_c = c1 h1.w_perp / (1 - c1^2)`` and ``w_perp = J_w xdot``, ``J_w^T h =
    [(h x s)/l; r x (h x s)/l]``, so ``k_c = c1/(1 - c1^2) J_w^T h1`` (0 for ``complete``);
    ``lam_p = [c4 h4.(w_perp - w) + w.s]/(1 - c4^2)`` gives
    ``k_p = [c4 J_w^T h4 + (0; s - c4 h4)] / (1 - c4^2)`` (physics-notes section 3).
    """
    base_spin, top_spin, with_cyl = VARIANT_SPINS[variant]
    if with_cyl or not top_spin:
        return None
    s = st.s
    y = cross(st.h4, s) * (st.c4 * st.inv_d4 * st.inv_l)
    ang = (s - st.c4 * st.h4) * st.inv_d4
    ang += cross(st.r, y)
    k = np.concatenate([y, ang], axis=0)
    if base_spin:
        k -= _kc(st, h1)
    return k


def _axial_moment(st: LegState, bc: BaseChunk, lam: np.ndarray, lamd: np.ndarray,
                  inertia: float) -> np.ndarray:
    """-(I wdot + w x I w) (3, 6, n) of a body with I = inertia s s^T spinning at ``lam``
    about s relative to B (normal angular velocity w_perp), absolute w and wdot.

    With ``w = Om + w_perp + lam s`` (absolute) this is ``-J (s.wdot s + (s.w)(w x s))``:
    an axial part and the gyroscopic part ``-J (s.w)(w_perp,abs x s)`` normal to s.
    """
    s = st.s
    if bc.om is None:
        return -inertia * (lamd * s + lam * st.sdot)
    w = st.w_perp + lam * s
    wd = st.wdot_perp + lamd * s + lam * st.sdot
    wd = wd + bc.omd + cross(bc.om, w)
    w = w + bc.om
    return -inertia * (dot(s, wd) * s + dot(s, w) * cross(w, s))


class DriveChunk:
    """Drive-train kinematics and rotor-group moments of one chunk (component-first).

    Attributes
    ----------
    speed : (6, n) rad/s, motor speed thetadot_m relative to the cylinder
    n_rotor, n_screw : (3, 6, n) N m, inertia moments of the rotor and screw groups
    dk : (6, 6, n) or None, k_p - k_c
    """

    def __init__(self, drive: DriveParams, st: LegState, bc: BaseChunk, variant: str,
                 h1: np.ndarray):
        base_spin = VARIANT_SPINS[variant][0]
        p, ratio = drive.screw_lead, drive.gear_ratio
        phid, phidd = relative_spin(st, variant)
        k = TWO_PI / p
        ths_d = k * st.rate + phid
        ths_dd = k * st.acc + phidd
        zero = np.zeros_like(st.length)
        lam_c, lamd_c = (st.lam_c, st.lamdot_c) if base_spin else (zero, zero)
        self.drive = drive
        self.speed = ratio * ths_d
        self.n_rotor = _axial_moment(st, bc, lam_c + ratio * ths_d, lamd_c + ratio * ths_dd,
                                     drive.rotor_inertia)
        self.n_screw = _axial_moment(st, bc, lam_c + ths_d, lamd_c + ths_dd,
                                     drive.screw_inertia)
        self.dk = jacobian_difference(st, variant, h1)
        self.s = st.s

    def force_jacobian_transpose(self, jt: np.ndarray) -> np.ndarray:
        """J_F^T = J_p^T + (p / 2 pi)(k_p - k_c), (6, 6, n), from J_p^T."""
        if self.dk is None:
            return jt
        return jt + (self.drive.screw_lead / TWO_PI) * self.dk

    def motor_torque(self, force: np.ndarray) -> np.ndarray:
        """T (6, n) N m from the nut force F (6, n) N: ``p F/(2 pi N) - s.n_R - s.n_S/N``."""
        ratio = self.drive.gear_ratio
        return (self.drive.screw_lead / (TWO_PI * ratio)) * force \
            - dot(self.s, self.n_rotor) - dot(self.s, self.n_screw) / ratio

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


def passive_rotation(params: PlatformParams, motion: Motion, variant: str,
                     rate: np.ndarray, rate_dot: np.ndarray,
                     angle: np.ndarray | None = None) -> tuple[np.ndarray, str]:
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

    Returns
    -------
    phi : (N, 6) rad
    how : str, for ``Result.meta["passive_rotation"]``
    """
    if variant == "exact":
        if angle is None:
            raise ValueError("passive_rotation: the exact variant needs angle (N, 6) rad")
        d0 = np.asarray(params.home_leg_vectors).T
        s0 = d0 / np.sqrt(dot(d0, d0))
        h40 = (params.platform_axes @ params.home_rotation.T).T
        h1 = LegGeometry.of(params).h1[:, :, 0]
        # Both angles are in [-pi, pi]: one turn added or taken off wraps the difference.
        a = angle - cross_axis_angle(s0, h1, h40, dot(h1, s0), dot(h40, s0))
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
