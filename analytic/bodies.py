"""Mass model and inertia wrenches of every moving body (pure numpy, component-first).

Inertia wrench of a body (physics-notes section 4), including gravity:
``F^ = m (g - a_c)`` and ``n^ = -(I wdot + w x I w)`` about the centre of mass, with the
*absolute* (inertial-frame) CoM acceleration, angular velocity and angular acceleration
expressed in base coordinates (section 5):

    a_abs = Omdot x X + Om x (Om x X) + 2 Om x v_rel + a_rel,   X = x - r_EB
    w_abs = Om + w_rel,  wdot_abs = Omdot + Om x w_rel + wdot_rel

where X is the point relative to the world origin (the elevation axis point r_EB, fixed in
the world) and the ``_rel`` quantities are relative to B.

Leg spins per variant (physics-notes section 3 table): cylinder ``w = w_perp + lam_c s``,
piston ``w = w_perp + lam_p s``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nsrt_sim.params import ElevationMount, PlatformParams

from .kinematics import LegState, rotate_points
from .vec3 import cross, dot

#: variant -> (cylinder spin from the base U-joint, piston spin from the top U-joint,
#: piston spins with the cylinder)
VARIANT_SPINS: dict[str, tuple[bool, bool, bool]] = {
    "simplified": (False, False, True),
    "complete": (False, True, False),
    "exact": (True, True, False),
    "exact_ups": (True, False, True),
}


@dataclass(frozen=True)
class MassModel:
    """Mass properties in the form the model uses.

    Attributes
    ----------
    platform_mass : kg, platform + subreflector + the six yokes (composite)
    platform_com : (3,) m, composite CoM in P
    platform_inertia : (3, 3) kg m^2, composite inertia about its CoM, P axes
    m1, e1, in1, ia1 : cylinder mass, CoM offset from b_i, normal and axial inertia
    m2, e2, in2, ia2 : piston mass, CoM offset from a_i, normal and axial inertia
    yoke_mass : kg; yoke_inertia : (3, 3) kg m^2 about the joint centre, P axes
    axis_point : (3,) m, r_EB in B (zero for a fixed mount)
    """

    platform_mass: float
    platform_com: np.ndarray
    platform_inertia: np.ndarray
    m1: float
    e1: float
    in1: float
    ia1: float
    m2: float
    e2: float
    in2: float
    ia2: float
    yoke_mass: float
    yoke_inertia: np.ndarray
    axis_point: np.ndarray

    @staticmethod
    def of(params: PlatformParams) -> MassModel:
        """Composite platform (platform + yokes rigid with it) and leg bodies of ``params``."""
        pl, yk = params.platform, params.yoke
        a = np.asarray(params.platform_joints)
        m = pl.mass + 6 * yk.mass
        com = (pl.mass * pl.com + yk.mass * a.sum(0)) / m

        def shift(mass: float, d: np.ndarray) -> np.ndarray:
            # Parallel-axis term of a point mass at offset d.
            return mass * (np.dot(d, d) * np.eye(3) - np.outer(d, d))

        inertia = pl.inertia + shift(pl.mass, pl.com - com)
        for ai in a:
            # yoke inertia is given about the joint centre: move it to the yoke CoM (= a_i,
            # zero shift) and then to the composite CoM.
            inertia = inertia + yk.inertia + shift(yk.mass, ai - com)
        ax = (np.array([0.0, 0.0, params.mount.axis_offset])
              if isinstance(params.mount, ElevationMount) else np.zeros(3))
        c, p = params.cylinder, params.piston
        return MassModel(m, com, inertia, c.mass, c.com_offset, c.inertia_normal,
                         c.inertia_axial, p.mass, p.com_offset, p.inertia_normal,
                         p.inertia_axial, yk.mass, np.asarray(yk.inertia), ax)


@dataclass
class BaseChunk:
    """Mount motion of n samples, component-first: (3, 1, n) arrays; ``om`` None if at rest."""

    om: np.ndarray | None
    omd: np.ndarray | None
    g: np.ndarray


@dataclass
class BodyWrenches:
    """Inertia wrenches (gravity included) of one chunk, component-first, in B.

    Leg bodies: (3, 6, n) forces and moments about their CoMs; platform: (3, 1, n), about
    the composite CoM. ``lam_c``/``lam_p`` (6, n) are the spins used (rad/s).
    """

    f1: np.ndarray
    n1: np.ndarray
    f2: np.ndarray
    n2: np.ndarray
    fp: np.ndarray
    np_: np.ndarray
    c: np.ndarray          # R c_P, composite CoM relative to the platform origin, (3, 1, n)
    x1: np.ndarray | None  # cylinder CoMs relative to the world origin, (3, 6, n); moving base
    x2: np.ndarray | None  # piston CoMs relative to the world origin; moving base only
    xp: np.ndarray         # composite CoM relative to the world origin, (3, 1, n)
    lam_c: np.ndarray
    lam_p: np.ndarray
    wp: np.ndarray         # platform absolute angular velocity, (3, 1, n)
    wdp: np.ndarray        # platform absolute angular acceleration


def _to_absolute(bc: BaseChunk, x: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    if bc.om is None:
        return a
    return a + cross(bc.omd, x) + cross(bc.om, cross(bc.om, x) + 2.0 * v)


def _leg_moment(s: np.ndarray, w: np.ndarray, wd: np.ndarray, i_n: float,
                i_a: float) -> np.ndarray:
    """-(I wdot + w x I w) for I = I_n (1 - s s^T) + I_a s s^T."""
    di = i_a - i_n
    return -(i_n * wd + di * (dot(s, wd) * s + dot(s, w) * cross(w, s)))


def _axisym_moment_fixed(st: LegState, lam: np.ndarray, lamd: np.ndarray, i_n: float,
                         i_a: float, axial: tuple[np.ndarray, np.ndarray] | None = None
                         ) -> np.ndarray:
    """-(I_n wdot_perp + I_a (lamdot s + lam sdot)): a leg body's moment on a fixed base;
    ``axial`` (A, B) adds ``-(A s + B sdot)``, the moment of axial bodies riding on it."""
    out = st.wdot_perp * (-i_n)
    ca, cb = i_a * lamd, i_a * lam
    if axial is not None:
        ca += axial[0]
        cb += axial[1]
    tmp = np.multiply(st.s, ca)
    out -= tmp
    out -= np.multiply(st.sdot, cb, out=tmp)
    return out


def mat_vec(rc: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``R x`` for rc (3, 3, n) component-first and x (3, k, n) -> (3, k, n)."""
    return np.einsum("ijn,jkn->ikn", rc, x)


def mat_t_vec(rc: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``R^T x`` for rc (3, 3, n) component-first and x (3, k, n) -> (3, k, n)."""
    return np.einsum("jin,jkn->ikn", rc, x)


def rigid_moment(rc: np.ndarray, inertia_p: np.ndarray, w: np.ndarray,
                 wd: np.ndarray) -> np.ndarray:
    """-(I wdot + w x I w) with ``I = R I_P R^T``; rc (3, 3, n), w, wd (3, 1, n)."""
    n = rc.shape[2]
    ww = np.empty((3, 2, n))
    ww[:, 0], ww[:, 1] = w[:, 0], wd[:, 0]
    # I [w, wd] = R (I_P (R^T [w, wd])): per-sample arrays, a few calls for both.
    ip = np.matmul(inertia_p, mat_t_vec(rc, ww).reshape(3, 2 * n)).reshape(3, 2, n)
    iw = mat_vec(rc, ip)
    out = cross(w, iw[:, :1])
    out += iw[:, 1:]
    return np.negative(out, out=out)


def body_wrenches(mm: MassModel, st: LegState, variant: str, p: np.ndarray, rc: np.ndarray,
                  v: np.ndarray, w: np.ndarray, vd: np.ndarray, wd: np.ndarray,
                  bc: BaseChunk, b: np.ndarray,
                  platform: PlatformWrench | None = None,
                  n1_axial: tuple[np.ndarray, np.ndarray] | None = None) -> BodyWrenches:
    """Inertia wrenches of all bodies for one chunk (see the module docstring).

    Parameters
    ----------
    mm : MassModel
    st : LegState with the spins the variant needs
    variant : one of :data:`VARIANT_SPINS`
    p, v, vd, w, wd : (3, 1, n) platform pose/twist/acceleration relative to B
    rc : (3, 3, n) platform2base, component-first
    bc : BaseChunk
    b : (3, 6, 1) base joint centres
    platform : the platform's wrench of these samples if already computed
        (:func:`platform_wrench`)
    n1_axial : (A, B) (6, n) or None, fixed base only: axial bodies riding on the cylinder
        (the drive's rotor groups, :class:`analytic.drive.DriveChunk`) whose moment
        ``-(A s + B sdot)`` is added to ``n1``
    """
    base_spin, top_spin, with_cyl = VARIANT_SPINS[variant]
    s, sd, sdd = st.s, st.sdot, st.sddot
    zero = np.zeros_like(st.length)
    lam_c, lamd_c = (st.lam_c, st.lamdot_c) if base_spin else (zero, zero)
    if with_cyl:
        lam_p, lamd_p = lam_c, lamd_c
    else:
        lam_p, lamd_p = (st.lam_p, st.lamdot_p) if top_spin else (zero, zero)
    ax = mm.axis_point[:, None, None]
    g = bc.g
    # Cylinder CoM b + e1 s; piston CoM a_i - e2 s, so its relative acceleration is
    # aa - e2 sddot (= (l - e2) sddot + 2 ldot sdot + lddot s).
    if bc.om is None:
        x1 = x2 = None
        # Fixed base: F1 = m1 (g - e1 sddot), F2 = m2 (g - aa + e2 sddot), and with
        # s.wdot_perp = s.sdot = 0 the leg moments reduce to
        # -(I_n wdot_perp + I_a (lamdot s + lam sdot))  (physics-notes section 3).
        f1 = sdd * (-mm.m1 * mm.e1)
        f1 += mm.m1 * g
        f2 = sdd * (mm.m2 * mm.e2)
        f2 -= mm.m2 * st.aa
        f2 += mm.m2 * g
        n1 = _axisym_moment_fixed(st, lam_c, lamd_c, mm.in1, mm.ia1, n1_axial)
        n2 = _axisym_moment_fixed(st, lam_p, lamd_p, mm.in2, mm.ia2)
    else:
        x1 = b - ax + mm.e1 * s
        a1 = _to_absolute(bc, x1, mm.e1 * sd, mm.e1 * sdd)
        f1 = mm.m1 * (g - a1)
        x2 = b - ax + (st.length - mm.e2) * s
        a2 = _to_absolute(bc, x2, st.va - mm.e2 * sd, st.aa - mm.e2 * sdd)
        f2 = mm.m2 * (g - a2)
        # Leg angular velocities and accelerations.
        wc = st.w_perp + lam_c * s
        wdc = st.wdot_perp + lamd_c * s + lam_c * sd
        wpi = st.w_perp + lam_p * s
        wdpi = st.wdot_perp + lamd_p * s + lam_p * sd
        wdc = wdc + bc.omd + cross(bc.om, wc)
        wdpi = wdpi + bc.omd + cross(bc.om, wpi)
        wc = wc + bc.om
        wpi = wpi + bc.om
        n1 = _leg_moment(s, wc, wdc, mm.in1, mm.ia1)
        n2 = _leg_moment(s, wpi, wdpi, mm.in2, mm.ia2)
    pw = platform if platform is not None else platform_wrench(mm, p, rc, v, w, vd, wd, bc)
    return BodyWrenches(f1=f1, n1=n1, f2=f2, n2=n2, fp=pw.fp, np_=pw.np_, c=pw.c, x1=x1,
                        x2=x2, xp=pw.xp, lam_c=lam_c, lam_p=lam_p, wp=pw.wp, wdp=pw.wdp)


@dataclass
class PlatformWrench:
    """Inertia wrench (gravity included) of the composite platform, per sample (3, 1, n):
    force ``fp`` and moment ``np_`` about its CoM; ``c`` = R c_P, ``xp`` the CoM relative to
    the world origin, ``wp``/``wdp`` the absolute angular velocity/acceleration."""

    fp: np.ndarray
    np_: np.ndarray
    c: np.ndarray
    xp: np.ndarray
    wp: np.ndarray
    wdp: np.ndarray


def platform_wrench(mm: MassModel, p: np.ndarray, rc: np.ndarray, v: np.ndarray,
                    w: np.ndarray, vd: np.ndarray, wd: np.ndarray,
                    bc: BaseChunk) -> PlatformWrench:
    """:class:`PlatformWrench` of n samples (arguments as in :func:`body_wrenches`).

    Per-sample arithmetic only; the caller reuses it for the platform's terms of Q and of
    the drive moment.
    """
    ax = mm.axis_point[:, None, None]
    c = rotate_points(rc, mm.platform_com[None, :])
    xp = p + c - ax
    wc_ = cross(w, c)
    vp = v + wc_
    ap = _to_absolute(bc, xp, vp, vd + cross(wd, c) + cross(w, wc_))
    fp = mm.platform_mass * (bc.g - ap)
    if bc.om is not None:
        wdp = wd + bc.omd + cross(bc.om, w)
        wp = w + bc.om
    else:
        wdp, wp = wd, w
    npl = rigid_moment(rc, mm.platform_inertia, wp, wdp)
    return PlatformWrench(fp=fp, np_=npl, c=c, xp=xp, wp=wp, wdp=wdp)
