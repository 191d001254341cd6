"""Joint reactions from per-leg Newton-Euler equations, given the actuator forces.

Per leg the wrench of the piston on the yoke about the top joint centre (``F_top``,
``M_top``) and of the base on the cylinder about the base joint centre (``F_base``,
``M_base``), in base coordinates, for every variant and with the screw drive train. The
per-leg equations, the moment each variant's joints carry and their closed-form solution:
docs/physics-notes.md section 4 ("Joint reactions").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bodies import VARIANT_SPINS, BodyWrenches
from .kinematics import LegState


@dataclass
class LegReactions:
    """Joint reactions of one chunk, component-first (3, 6, n), base coordinates."""

    top_force: np.ndarray
    top_moment: np.ndarray
    base_force: np.ndarray
    base_moment: np.ndarray


def leg_reactions(variant: str, st: LegState, bw: BodyWrenches, tau: np.ndarray,
                  t: np.ndarray, y: np.ndarray, h1: np.ndarray, sn1: np.ndarray,
                  sn2: np.ndarray | None, screw_torque: np.ndarray | None = None
                  ) -> LegReactions:
    """The joint reactions of each leg (closed form of the module docstring).

    Parameters
    ----------
    variant : str
    st : LegState (c1 for the exact base U-joint, h4/c4 for the exact top U-joint)
    bw : BodyWrenches of the same chunk (its F1, F2)
    tau : (6, n) N, actuator forces (the nut force with a drive train)
    t : (3, 6, n), the force rows of J_F^T (of J_p^T: s)
    y : (3, 6, n) N, the legs' inertia force at a_i (:func:`analytic.dynamics._generalised_force`)
    h1 : (3, 6, n) or (3, 6, 1), base U-joint first axes in B (tiled: numpy's fast loop)
    sn1 : (6, n) N m, ``s.n1`` (rotor groups included); ``s.(n1 + n2)`` where cylinder and
        piston spin together
    sn2 : (6, n) N m, ``s.n2``; None where cylinder and piston spin together
    screw_torque : (6, n) N m or None, torque of the screw on the piston about +s
    """
    base_u = variant in ("exact", "exact_ups")
    top_u = variant in ("exact", "complete")
    assert variant in VARIANT_SPINS
    s = st.s
    f_top = np.multiply(t, tau)
    f_top += y
    if top_u:
        ax = sn2 if screw_torque is None else sn2 + screw_torque   # s.M_top
        mt = st.c4 * st.h4
        np.subtract(s, mt, out=mt)
        mt *= ax * st.inv_d4
        sig = ax - sn1
        sig -= sn2
    else:
        mt = np.zeros_like(s)
        sig = -sn1 if sn2 is None else -(sn1 + sn2)
    if base_u:
        m_base = st.c1 * h1
        np.subtract(s, m_base, out=m_base)
        m_base *= sig * st.inv_d1
    else:
        m_base = s * sig
    f_base = f_top - bw.f1
    f_base -= bw.f2
    return LegReactions(top_force=f_top, top_moment=mt, base_force=f_base, base_moment=m_base)
