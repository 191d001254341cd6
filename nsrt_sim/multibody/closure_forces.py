"""Actuator forces, closure multipliers and joint reactions of the exact inverse.

Steps 4 and 5 of :mod:`.inverse`, batched over a chunk of n samples: the square system
``[G  J_eq^T] [tau; lam] = F`` solved by its blocks (each leg's rows give
``lam_i = u_i - tau_i w_i`` with ``u_i = C_i^-T F_leg i`` and ``w_i`` the column of the
actuator's dof; the platform rows then a 6x6 system for ``tau``), the infinity-norm
condition numbers of the solved blocks, and the reactions
``wrench(parent -> body) = cfrc_int (without closures) - closure wrench`` of the yokes
(top joint) and the cylinders (base joint).

Layout (:mod:`.linalg`, :mod:`.closure_kinematics`): component-first with the legs and the
samples last, ``(..., 6, n)``; wrenches about x_i are [moment; force] (``ups``: force).
"""

from __future__ import annotations

import numpy as np

from .closure_kinematics import ClosureBlocks
from .index import ModelIndex
from .linalg import about_c, cross_c, norm_inf_c, rotate_t_c, sum_products


def solve_forces(ix: ModelIndex, blk: ClosureBlocks, F: np.ndarray, screw_lead: float | None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Actuator forces and closure multipliers from the tree forces.

    Parameters
    ----------
    ix : the model's index; blk : the chunk's closure blocks (:func:`.leg_motion`)
    F : (n, nv) tree forces M qacc + c with constraints disabled (N, N m)
    screw_lead : m per turn of the drive train's screw (None without a drive train)

    Returns
    -------
    tau (n, 6) N: actuator forces (drive train: the nut multiplier, the axial force of the
    nut on the piston); lam (nr, 6, n): closure wrenches about x_i on the yoke (``ups``:
    force on the piston); cond (n,): the largest infinity-norm condition number of the
    closure blocks and the 6x6 actuator system
    """
    r, Pc, C, Cinv = blk
    # Leg rows: C^T lam + e_slide tau = F_leg, so lam_i = u_i - tau_i w_i (about x_i). With
    # the drive train tau acts through the tendon row [slide 1, spin p/2pi] on the leg dofs.
    u = sum_products(Cinv, F[:, ix.leg_dofs].T[:, None], 0)  # (nr, 6, n)
    w = Cinv[ix.slide]  # (nr, 6, n)
    if ix.drive and ix.spin >= 0:
        w = w + (screw_lead / (2 * np.pi)) * Cinv[ix.spin]
    # Platform rows: F_plat = -sum_i P^T lam_i (about c).
    S = sum_products(Pc[:, :, None], about_c(w, r)[:, None], 0)  # (6 dofs, 6 legs, n)
    b = F[:, ix.plat_dofs] + sum_products(Pc, about_c(u, r).sum(1)[:, None], 0).T
    Sinv = np.linalg.inv(S.transpose(2, 0, 1))  # (n, 6, 6)
    tau = (Sinv @ b[..., None])[..., 0]  # (n, 6)
    lam = u - tau.T * w
    cond_leg = (norm_inf_c(C) * norm_inf_c(Cinv)).max(0)
    cond_s = norm_inf_c(S) * norm_inf_c(Sinv.transpose(1, 2, 0))
    return tau, lam, np.maximum(cond_leg, cond_s)


def reactions(ix: ModelIndex, blk: ClosureBlocks, lam: np.ndarray, cfrc: np.ndarray,
              xpos: np.ndarray, xmat: np.ndarray, c: np.ndarray) -> list[np.ndarray]:
    """Joint reactions from the interaction wrenches, each (n, 6, 3) in base coordinates.

    Parameters
    ----------
    lam : (nr, 6, n) closure wrenches (:func:`solve_forces`); cfrc : (n, nbody, 6) MuJoCo's
        ``cfrc_int`` without closure forces ([moment about c; force]); xpos (n, nbody, 3) m,
        xmat (n, nbody, 9) body frames; c : (n, 3) m the root's subtree com

    Returns
    -------
    top_f (N), top_m (N m): piston on yoke about the top joint centre (``ups``: piston on
    platform, zero moment); base_f, base_m: base on cylinder about b_i
    """
    r = blk.r
    Rbase = xmat[:, ix.base].T  # (9, n)
    ext = about_c(lam, r)  # closure wrench on the leg subtree, about c
    if ix.neq_rows == 6:
        top = cfrc[:, ix.yokes].T - ext
        top_f = top[3:]
        top_m = top[:3] - cross_c(r, top_f)
    else:
        top_f = -lam
        top_m = np.zeros_like(lam)
    cyl = cfrc[:, ix.cylinders].T - ext
    base_f = cyl[3:]
    base_m = cyl[:3] + cross_c(c.T[:, None] - xpos[:, ix.cylinders].T, base_f)
    # (3, 6, n) world vectors -> (n, 6, 3) in base coordinates, R^T v (one pass).
    v = np.stack([top_f, top_m, base_f, base_m], 1)  # (3, 4, 6, n)
    return list(np.moveaxis(rotate_t_c(Rbase[:, None, None], v).T, 2, 0))
