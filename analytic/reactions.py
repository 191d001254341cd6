"""Joint reactions from per-leg Newton-Euler equations, given the actuator forces.

Unknowns per leg (all in base coordinates): ``F_top`` and ``M_top``, the wrench of the piston
on the platform-side body (the yoke) about the top joint centre a_i; ``F_base`` and
``M_base``, the wrench of the base on the cylinder about the base joint centre b_i. With the
inertia wrenches (gravity included) ``F1, n1`` (cylinder) and ``F2, n2`` (piston) of
:mod:`analytic.bodies`, the leg's equations (d'Alembert) are

    leg force:          F_base - F_top + F1 + F2 = 0
    leg moment at b_i:  M_base - M_top - l s x F_top + N_b = 0,
                        N_b = n1 + n2 + e1 s x F1 + (l - e2) s x F2
    piston axial force: tau - s.F_top + s.F2 = 0       (tau pushes the piston along +s)

and, per variant, the moment each joint can carry:

- ``exact`` (U-C-U): base U-joint moment along ``h1 x h2`` ~ ``s - (h1.s) h1``; top U-joint
  moment along ``h4 x g`` ~ ``s - (h4.s) h4``; the spin joint between cylinder and piston
  carries no axial moment: ``s.(n2 - M_top) = 0``. Eight unknowns, eight equations.
- ``exact_ups`` (U-P-S): ball at the top, ``M_top = 0``; cylinder and piston spin together,
  the axial moment balance is over the whole leg (included in the leg moment equation).
- ``complete`` (the NSRT paper's idealisation): the cylinder does not spin (lam_c = 0), so the
  base joint is a ball with the spin locked: ``M_base`` along s; the top is the exact U-joint
  and the piston spins freely in the cylinder (``s.(n2 - M_top) = 0``).
- ``simplified`` (Tsai's 6-UPS with no leg spin): base joint ball with the spin locked
  (``M_base`` along s), ball at the top (``M_top = 0``); cylinder and piston do not rotate
  relative to each other.

With a screw drive train (docs/drivetrain-notes.md) ``tau`` is the nut's axial force F on
the piston, the screw also turns the piston by the torque ``(p / 2 pi) F`` about s (its
reaction is on the screw, i.e. inside the leg), and the rotor groups' inertia moments
``n_R + n_S`` act on the leg (on the cylinder through their bearings):
``N_b`` gains ``n_R + n_S`` and the piston axial balance becomes
``s.(n2 - M_top) + (p / 2 pi) F = 0`` where the piston spins freely in the cylinder.

These idealisations are the ones whose constraint moments do no work in the variant's
virtual displacements, so the reactions also satisfy the platform's Newton-Euler equations
when ``tau`` is the virtual-work solution (tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bodies import VARIANT_SPINS, BodyWrenches
from .kinematics import LegState
from .vec3 import cross, dot


@dataclass
class LegReactions:
    """Joint reactions of one chunk, component-first (3, 6, n), base coordinates."""

    top_force: np.ndarray
    top_moment: np.ndarray
    base_force: np.ndarray
    base_moment: np.ndarray


def leg_reactions(variant: str, st: LegState, bw: BodyWrenches, tau: np.ndarray, e1: float,
                  e2: float, h1: np.ndarray, n_extra: np.ndarray | None = None,
                  screw_torque: np.ndarray | None = None) -> LegReactions:
    """Solve each leg's equations (module docstring) for the joint reactions.

    Parameters
    ----------
    variant : str
    st : LegState (with c1 for the exact base U-joint, h4/c4 for the exact top U-joint)
    bw : BodyWrenches of the same chunk
    tau : (6, n) N, actuator forces
    e1, e2 : m, cylinder and piston CoM offsets
    h1 : (3, 1, 6) base U-joint first axes in B
    n_extra : (3, 6, n) N m or None, inertia moments of the rotor groups (drive train)
    screw_torque : (6, n) N m or None, torque of the screw on the piston about +s
    """
    base_u = variant in ("exact", "exact_ups")
    top_u = variant in ("exact", "complete")
    assert variant in VARIANT_SPINS
    s, length = st.s, st.length
    nb = bw.n1 + bw.n2 + cross(s, e1 * bw.f1 + (length - e2) * bw.f2)
    if n_extra is not None:
        nb += n_extra
    if top_u:
        sin4 = np.sqrt(1.0 - st.c4 * st.c4)
        m4 = (s - st.c4 * st.h4) / sin4
        # Piston axial moment: s.M_top = s.n2 (+ screw torque), and s.m4 = sin4.
        ax = dot(s, bw.n2) if screw_torque is None else dot(s, bw.n2) + screw_torque
        mt = (ax / sin4) * m4
        k = mt - nb
    else:
        mt = np.zeros_like(s)
        k = -nb
    if base_u:
        sin1 = np.sqrt(1.0 - st.c1 * st.c1)
        mb = (s - st.c1 * h1) / sin1
        mub = dot(s, k) / sin1
    else:
        mb = s
        mub = dot(s, k)
    m_base = mub * mb
    # l s x F_top = M_base - K; F_top = (s.F_top) s + (s x F_top) x s.
    sxf = (m_base - k) / length
    f_top = (tau + dot(s, bw.f2)) * s + cross(sxf, s)
    f_base = f_top - bw.f1 - bw.f2
    return LegReactions(top_force=f_top, top_moment=mt, base_force=f_base, base_moment=m_base)
