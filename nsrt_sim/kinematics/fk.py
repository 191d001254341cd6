"""Forward kinematics of a (possibly perturbed) 6-UPU geometry; pose errors and their
first-order sensitivities (pure numpy, shared post-processing of both engines).

Conventions (docs/physics-notes.md sections 1-2): leg i joins the base joint centre b_i
(in B) to the platform joint centre a_i (in P); at the pose (p, R), R platform2base,
``d_i = p + R a_i - b_i`` and ``l_i = |d_i|``. Every function here takes plain arrays, so
that a perturbed mechanism (joint centres moved, leg lengths offset) is just other arrays.

Pose errors are expressed in one set of coordinates throughout, the *pose error vector*
``e = (dp, dtheta)`` (6,):

- ``dp = p - p_nom`` (m, in B);
- ``dtheta`` (rad) the rotation vector of ``R_nom^T R``, i.e. ``R = R_nom exp([dtheta]x)``:
  the orientation error in the nominal platform frame P.

:func:`sensitivity` gives the Jacobians of ``e`` with respect to the leg lengths, the base
and the platform joint centres at a nominal pose, so that a linear prediction of the pose
error of a slightly perturbed mechanism is ``S_l dl + S_b . db + S_a . da``
(:func:`linear_pose_error`); :func:`point_jacobian` carries ``e`` to the displacement of a
point fixed in P (the subreflector vertex). The sensitivity's derivation:
docs/physics-notes.md section 2, "Pose-error sensitivity".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nsrt_sim.kinematics.rotations import matrix_to_rotvec, rotvec_to_matrix

#: Newton stops when every leg-length residual is below this fraction of the longest leg
#: (dimensionless). Round-off of |d_i| for a 1 m leg is ~2e-16 m; 1e-12 leaves 4 orders of
#: margin and is still 1e-6 of a micrometre.
FK_LENGTH_RTOL = 1e-12
#: Newton iterations before :class:`FKConvergenceError`. From a start within a few cm and
#: a few 10 mrad of the solution Newton converges quadratically in 3-5 iterations.
FK_MAX_ITER = 30
#: Largest accepted 2-norm condition number of J_p at the solution (the loader's limit for
#: the home pose, ``nsrt_sim.params.MAX_HOME_CONDITION``): above it the pose is not
#: determined by the leg lengths to working precision.
FK_MAX_CONDITION = 1e8


class FKError(ArithmeticError):
    """Forward kinematics failed."""


class FKConvergenceError(FKError):
    """Newton did not reach :data:`FK_LENGTH_RTOL` within :data:`FK_MAX_ITER` iterations."""


class FKSingularError(FKError):
    """The platform Jacobian J_p is singular (condition above :data:`FK_MAX_CONDITION`)."""


@dataclass(frozen=True)
class Sensitivity:
    """First-order sensitivity of the pose error vector ``e = (dp [m], dtheta [rad])``.

    Attributes
    ----------
    leg : (..., 6, 6) m/m and rad/m, ``de / dl``: column i is the pose error per metre of
        length error of leg i (true minus commanded: a leg-length error, a homing offset,
        a passive-rotation length error all enter here).
    base : (..., 6, 6, 3) ``de / db``: ``base[..., :, i, k]`` per metre of base joint i
        moved along axis k of B.
    platform : (..., 6, 6, 3) ``de / da``: per metre of platform joint i moved along axis k
        of P.
    """

    leg: np.ndarray
    base: np.ndarray
    platform: np.ndarray


@dataclass(frozen=True)
class PoseError:
    """Error of a reached pose against a nominal one.

    Attributes
    ----------
    position_um : (..., 3) um, ``p - p_nom`` in B
    orientation_urad : (..., 3) urad, rotation vector of ``R_nom^T R`` (nominal P axes)
    point_um : (..., 3) um or None, displacement in B of the given point fixed in P
    """

    position_um: np.ndarray
    orientation_urad: np.ndarray
    point_um: np.ndarray | None


# --------------------------------------------------------------------------- checks

def _check_array(x: object, name: str, tail: tuple[int, ...]) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim < len(tail) or a.shape[a.ndim - len(tail):] != tail:
        raise ValueError(f"{name} must have shape (..., {', '.join(map(str, tail))}), "
                         f"got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def _check_newton(tol: object, max_iter: object) -> None:
    if tol is not None and not (isinstance(tol, (int, float)) and 0 < tol < np.inf):
        raise ValueError(f"tol must be a finite length > 0 m or None, got {tol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) \
            or max_iter < 1:
        raise ValueError(f"max_iter must be an integer >= 1, got {max_iter!r}")


def _check_rotation(R: object, name: str) -> np.ndarray:
    R = _check_array(R, name, (3, 3))
    dev = np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max(initial=0.0)
    if dev > 1e-9 or np.any(np.linalg.det(R) <= 0):
        raise ValueError(f"{name} must be rotation matrices (|R^T R - I| = {dev:.2g})")
    return R


# --------------------------------------------------------------------------- kinematics

def _legs(b, a, p, R):
    """Leg vectors d (..., 6, 3) m, lengths (..., 6) m and r = R a (..., 6, 3) m."""
    r = np.einsum("...jk,...ik->...ij", R, a)
    d = p[..., None, :] + r - b
    return d, np.linalg.norm(d, axis=-1), r


def platform_jacobian(base_joints: np.ndarray, platform_joints: np.ndarray,
                      position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """J_p at a pose: rows ``[s_i, (R a_i) x s_i]`` (physics-notes section 2).

    Parameters
    ----------
    base_joints : (..., 6, 3) m, b_i in B
    platform_joints : (..., 6, 3) m, a_i in P
    position : (..., 3) m, p in B
    rotation : (..., 3, 3) platform2base

    Returns
    -------
    (..., 6, 6) maps the twist (v [m/s], w [rad/s], both in B) to the leg rates (m/s).
    """
    return lengths_and_jacobian(base_joints, platform_joints, position, rotation)[1]


def lengths_and_jacobian(base_joints: np.ndarray, platform_joints: np.ndarray,
                         position: np.ndarray, rotation: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Leg lengths (..., 6) m and J_p (..., 6, 6) at poses (..., 3) m, (..., 3, 3) of the
    given geometry (see :func:`platform_jacobian`)."""
    d, ln, r = _legs(np.asarray(base_joints, float), np.asarray(platform_joints, float),
                     np.asarray(position, float), np.asarray(rotation, float))
    s = d / ln[..., None]
    return ln, np.concatenate([s, np.cross(r, s)], axis=-1)


def leg_lengths(base_joints: np.ndarray, platform_joints: np.ndarray, position: np.ndarray,
                rotation: np.ndarray) -> np.ndarray:
    """Leg lengths (..., 6) m at poses (..., 3) m, (..., 3, 3) of the given geometry."""
    return _legs(np.asarray(base_joints, float), np.asarray(platform_joints, float),
                 np.asarray(position, float), np.asarray(rotation, float))[1]


def forward_kinematics(base_joints: np.ndarray, platform_joints: np.ndarray,
                       lengths: np.ndarray, position0: np.ndarray, rotation0: np.ndarray,
                       *, tol: float | None = None, max_iter: int = FK_MAX_ITER
                       ) -> tuple[np.ndarray, np.ndarray]:
    """The pose at which the legs have the given lengths (Newton from a starting pose).

    Newton on ``l_i(p, R) - lengths_i = 0`` with the rows of J_p: the step
    ``(dp, dtheta_B) = -J_p^{-1} residual`` updates ``p += dp``, ``R = exp(dtheta_B) R``.
    The 6-UPU has up to 40 assembly modes; Newton returns the one connected to the start,
    so start at the nominal pose (a perturbation moves the pose by micrometres).
    All inputs broadcast against each other over their leading dimensions, so one call
    solves many draws and many poses.

    Parameters
    ----------
    base_joints : (..., 6, 3) m, b_i in B
    platform_joints : (..., 6, 3) m, a_i in P
    lengths : (..., 6) m, leg lengths (> 0)
    position0 : (..., 3) m, starting position in B
    rotation0 : (..., 3, 3), starting rotation (platform2base)
    tol : float or None, m, largest leg-length residual accepted; None:
        :data:`FK_LENGTH_RTOL` times the longest leg (at least 1 m)
    max_iter : int, Newton iterations before :class:`FKConvergenceError`

    Returns
    -------
    position : (B..., 3) m, rotation : (B..., 3, 3), B... the broadcast leading shape.

    Raises
    ------
    ValueError
        Naming the argument with a bad shape or a non-finite or non-positive entry, or a
        bad ``tol`` or ``max_iter``.
    FKSingularError
        J_p singular at an iterate or at the solution (:data:`FK_MAX_CONDITION`).
    FKConvergenceError
        Not converged to ``tol`` in ``max_iter`` iterations.
    """
    _check_newton(tol, max_iter)
    batch, (b, a, ltar, p, R) = _flat_batch(base_joints, platform_joints, lengths,
                                            position0, rotation0)
    if tol is None:
        tol = FK_LENGTH_RTOL * max(float(ltar.max(initial=0.0)), 1.0)
    # Each solution is iterated until its own residual is below tol and then frozen, so
    # that it does not depend on the other members of the batch (bit-identical results
    # for any chunking of a Monte-Carlo run).
    active = np.arange(p.shape[0])
    for it in range(max_iter + 1):
        d, ln, r = _legs(b[active], a[active], p[active], R[active])
        res = ln - ltar[active]
        open_ = np.abs(res).max(axis=-1) > tol
        active, d, ln, r, res = active[open_], d[open_], ln[open_], r[open_], res[open_]
        if active.size == 0:
            break
        if it == max_iter:
            _raise_if_singular(b[active], a[active], p[active], R[active])
            raise FKConvergenceError(f"forward kinematics did not converge in {max_iter} "
                                     f"Newton iterations for {active.size} of {p.shape[0]} "
                                     f"poses (largest leg-length residual "
                                     f"{float(np.abs(res).max()):.3g} m, tolerance "
                                     f"{tol:.3g} m)")
        step = _newton_step(d, ln, r, res)
        p[active] = p[active] + step[..., :3]
        R[active] = rotvec_to_matrix(step[..., 3:]) @ R[active]
    _raise_if_singular(b, a, p, R)
    return p.reshape(batch + (3,)), R.reshape(batch + (3, 3))


def _flat_batch(base_joints: np.ndarray, platform_joints: np.ndarray, lengths: np.ndarray,
                position0: np.ndarray, rotation0: np.ndarray
                ) -> tuple[tuple[int, ...], tuple[np.ndarray, ...]]:
    """The checked inputs of :func:`forward_kinematics` broadcast to their common leading
    shape B... and flattened to n = prod(B...) problems: (B..., (b (n, 6, 3), a (n, 6, 3),
    lengths (n, 6), p (n, 3), R (n, 3, 3))), p and R writable copies."""
    b = _check_array(base_joints, "base_joints", (6, 3))
    a = _check_array(platform_joints, "platform_joints", (6, 3))
    ltar = _check_array(lengths, "lengths", (6,))
    if np.any(ltar <= 0):
        raise ValueError("lengths must be > 0")
    p = _check_array(position0, "position0", (3,))
    R = _check_rotation(rotation0, "rotation0")
    batch = np.broadcast_shapes(b.shape[:-2], a.shape[:-2], ltar.shape[:-1], p.shape[:-1],
                                R.shape[:-2])
    n = int(np.prod(batch))
    return batch, (np.broadcast_to(b, batch + (6, 3)).reshape(n, 6, 3),
                   np.broadcast_to(a, batch + (6, 3)).reshape(n, 6, 3),
                   np.broadcast_to(ltar, batch + (6,)).reshape(n, 6),
                   np.broadcast_to(p, batch + (3,)).reshape(n, 3).copy(),
                   np.broadcast_to(R, batch + (3, 3)).reshape(n, 3, 3).copy())


def _newton_step(d: np.ndarray, ln: np.ndarray, r: np.ndarray, res: np.ndarray) -> np.ndarray:
    """The Newton step ``-J_p^{-1} residual`` (k, 6) (m, rad) from the legs' vectors ``d``
    (k, 6, 3) m, lengths ``ln`` (k, 6) m, platform joints ``r`` (k, 6, 3) m in B and the
    length residuals ``res`` (k, 6) m; :class:`FKSingularError` if J_p is exactly
    singular."""
    s = d / ln[..., None]
    J = np.concatenate([s, np.cross(r, s)], axis=-1)
    try:
        return -np.linalg.solve(J, res[..., None])[..., 0]
    except np.linalg.LinAlgError:
        raise FKSingularError("forward kinematics: J_p is exactly singular at an "
                              "iterate") from None


def _raise_if_singular(b, a, p, R) -> None:
    cond = np.linalg.cond(platform_jacobian(b, a, p, R))
    worst = float(np.max(cond, initial=0.0))
    if not worst <= FK_MAX_CONDITION:  # also catches nan
        raise FKSingularError(f"forward kinematics: J_p condition number {worst:.3g} above "
                              f"{FK_MAX_CONDITION:.0e} (singular configuration)")


# --------------------------------------------------------------------------- errors

def pose_error(position: np.ndarray, rotation: np.ndarray, position_nom: np.ndarray,
               rotation_nom: np.ndarray, point: np.ndarray | None = None) -> PoseError:
    """Error of reached poses against nominal ones (broadcast over leading dimensions).

    Parameters
    ----------
    position, position_nom : (..., 3) m, in B
    rotation, rotation_nom : (..., 3, 3) platform2base
    point : (3,) m in P or None, e.g. the subreflector vertex

    Returns
    -------
    PoseError
        Position error (um, B), orientation error (urad, rotation vector of
        ``R_nom^T R``, nominal P axes), and the point's displacement (um, B) if given.
    """
    p = _check_array(position, "position", (3,))
    p0 = _check_array(position_nom, "position_nom", (3,))
    R = _check_array(rotation, "rotation", (3, 3))
    R0 = _check_array(rotation_nom, "rotation_nom", (3, 3))
    dth = matrix_to_rotvec(np.swapaxes(R0, -1, -2) @ R)
    pt = None
    if point is not None:
        c = _check_array(point, "point", (3,))
        if c.shape != (3,):
            raise ValueError(f"point must have shape (3,), got {c.shape}")
        # (p + R c) - (p0 + R0 c), with the rotation difference formed first for precision.
        pt = 1e6 * ((p - p0) + np.einsum("...jk,k->...j", R - R0, c))
    return PoseError(1e6 * (p - p0), 1e6 * dth, pt)


def sensitivity(base_joints: np.ndarray, platform_joints: np.ndarray, position: np.ndarray,
                rotation: np.ndarray) -> Sensitivity:
    """Jacobians of the pose error vector ``e = (dp, dtheta)`` at a nominal pose.

    Derivation: docs/physics-notes.md section 2. Broadcasts over leading dimensions.

    Parameters
    ----------
    base_joints : (..., 6, 3) m; platform_joints : (..., 6, 3) m
    position : (..., 3) m; rotation : (..., 3, 3), the nominal pose

    Returns
    -------
    Sensitivity

    Raises
    ------
    FKSingularError
        J_p condition above :data:`FK_MAX_CONDITION` at the pose.
    """
    b = _check_array(base_joints, "base_joints", (6, 3))
    a = _check_array(platform_joints, "platform_joints", (6, 3))
    p = _check_array(position, "position", (3,))
    R = _check_rotation(rotation, "rotation")
    _raise_if_singular(b, a, p, R)
    d, ln, r = _legs(b, a, p, R)
    s = d / ln[..., None]
    J = np.concatenate([s, np.cross(r, s)], axis=-1)
    Jinv = np.linalg.inv(J)  # (..., 6, 6): columns = pose change (dp, dtheta_B) per leg
    # dtheta_B -> dtheta in nominal P axes: R^T.
    Rt = np.swapaxes(R, -1, -2)
    rot_part = np.einsum("...jk,...ki->...ji", Rt, Jinv[..., 3:, :])
    leg = np.concatenate([Jinv[..., :3, :], rot_part], axis=-2)
    base = leg[..., :, :, None] * s[..., None, :, :]  # + s_i . db_i
    s_P = np.einsum("...kj,...ik->...ij", R, s)  # R^T s_i, the leg axis in P
    plat = -leg[..., :, :, None] * s_P[..., None, :, :]  # - s_i . R da_i
    return Sensitivity(leg, base, plat)


def linear_pose_error(sens: Sensitivity, d_leg: np.ndarray | None = None,
                      d_base: np.ndarray | None = None,
                      d_platform: np.ndarray | None = None) -> np.ndarray:
    """First-order pose error vector ``e`` (..., 6) (m, rad) of a perturbed mechanism.

    Parameters
    ----------
    sens : Sensitivity at the nominal pose (leading shape S...)
    d_leg : (..., 6) m, leg-length errors (true minus commanded), or None
    d_base : (..., 6, 3) m, base joint-centre errors in B, or None
    d_platform : (..., 6, 3) m, platform joint-centre errors in P, or None

    Returns
    -------
    (..., 6): dp (m, B) and dtheta (rad, nominal P axes), broadcast over S... and the
    perturbations' leading dimensions.
    """
    e = np.zeros(sens.leg.shape[:-2] + (6,))
    if d_leg is not None:
        e = e + np.einsum("...ji,...i->...j", sens.leg, _check_array(d_leg, "d_leg", (6,)))
    if d_base is not None:
        e = e + np.einsum("...jik,...ik->...j", sens.base,
                          _check_array(d_base, "d_base", (6, 3)))
    if d_platform is not None:
        e = e + np.einsum("...jik,...ik->...j", sens.platform,
                          _check_array(d_platform, "d_platform", (6, 3)))
    return e


def point_jacobian(rotation: np.ndarray, point: np.ndarray) -> np.ndarray:
    """(..., 3, 6): displacement (m, B) of a point fixed in P per pose error vector ``e``.

    ``d(p + R c) = dp + R (dtheta x c) = dp - R [c]x dtheta``.

    Parameters
    ----------
    rotation : (..., 3, 3) nominal platform2base; point : (3,) m in P
    """
    R = _check_array(rotation, "rotation", (3, 3))
    c = _check_array(point, "point", (3,))
    cx = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
    eye = np.broadcast_to(np.eye(3), R.shape)
    return np.concatenate([eye, -R @ cx], axis=-1)
