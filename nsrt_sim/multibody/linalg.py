"""Batched small linear algebra of the MuJoCo engine (exact inverse, recorder; numpy,
unrolled for speed).

Vectors are (..., 3) arrays and matrices (..., 3, 3) or (..., 6, 6), batched over the
leading axes; the unrolled forms are measured faster than numpy's generic reductions and
batched LAPACK calls on these short trailing axes (see each function).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
from threadpoolctl import ThreadpoolController

_CONTROLLER: ThreadpoolController | None = None


@contextmanager
def blas_one_thread() -> Iterator[None]:
    """Run the enclosed batched linear algebra with one BLAS thread.

    The engine's numpy work is many small products and solves: BLAS threads only contend
    with each other and with the MuJoCo loop on a small machine, so the library's speed
    would depend on the caller's thread settings. Entering costs ~0.1 ms (use it around
    whole chunks); the controller is created once, at first use.
    """
    global _CONTROLLER
    if _CONTROLLER is None:
        _CONTROLLER = ThreadpoolController()
    with _CONTROLLER.limit(limits=1, user_api="blas"):
        yield


def norm_inf(A: np.ndarray) -> np.ndarray:
    """Infinity norms (max row sum of |A_ij|) of (..., r, c) matrices, as (...).

    Unrolled over the few columns and rows: numpy reductions over short trailing axes are
    ~4x slower here.
    """
    a = np.abs(A)
    s = a[..., 0] + a[..., 1]
    for j in range(2, a.shape[-1]):
        s += a[..., j]
    m = s[..., 0].copy()
    for i in range(1, s.shape[-1]):
        np.maximum(m, s[..., i], out=m)
    return m


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot product over the last axis of (..., 3) arrays (broadcasting), unrolled."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of (..., 3) arrays (broadcasting), cheaper than np.cross here."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], -1)


def inv3(M: np.ndarray) -> np.ndarray:
    """Inverse of (..., 3, 3) matrices: rows (m1 x m2, m2 x m0, m0 x m1) / det (columns m_j)."""
    m0, m1, m2 = M[..., :, 0], M[..., :, 1], M[..., :, 2]
    adj = np.stack([cross(m1, m2), cross(m2, m0), cross(m0, m1)], -2)
    det = np.sum(m0 * adj[..., 0, :], -1)
    return adj / det[..., None, None]


def _mm3(a: list, b: list) -> list:
    """Product of 3x3 matrices held as nested lists of equal-shape arrays (batched)."""
    return [[a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] for j in range(3)]
            for i in range(3)]


def inv3_lists(a: list) -> list:
    """Inverse (adjugate / det) of a 3x3 matrix held as nested lists of equal-shape arrays
    (batched per entry): ``a[r][c]`` in, the inverse's entries as nested lists out."""
    c = [[a[1][1] * a[2][2] - a[1][2] * a[2][1], a[0][2] * a[2][1] - a[0][1] * a[2][2],
          a[0][1] * a[1][2] - a[0][2] * a[1][1]],
         [a[1][2] * a[2][0] - a[1][0] * a[2][2], a[0][0] * a[2][2] - a[0][2] * a[2][0],
          a[0][2] * a[1][0] - a[0][0] * a[1][2]],
         [a[1][0] * a[2][1] - a[1][1] * a[2][0], a[0][1] * a[2][0] - a[0][0] * a[2][1],
          a[0][0] * a[1][1] - a[0][1] * a[1][0]]]
    rdet = 1.0 / (a[0][0] * c[0][0] + a[0][1] * c[1][0] + a[0][2] * c[2][0])
    return [[cij * rdet for cij in row] for row in c]


def inv_leg_blocks(A: np.ndarray | list) -> tuple[list, list, list, list]:
    """The inverse of leg blocks given per entry, ``A[r][c]`` equal-shape arrays (views
    allowed), as its four 3x3 blocks (top-left, top-right, bottom-left, bottom-right) of
    nested lists of arrays: the block formula of :func:`inv_leg`."""

    def blk(r: int, c: int) -> list:
        return [[A[r + i][c + j] for j in range(3)] for i in range(3)]

    P, Q, R, S = blk(0, 0), blk(0, 3), blk(3, 0), blk(3, 3)
    Qi = inv3_lists(Q)
    SQi = _mm3(S, Qi)
    SQiP = _mm3(SQi, P)
    Ti = inv3_lists([[R[i][j] - SQiP[i][j] for j in range(3)] for i in range(3)])
    QiP = _mm3(Qi, P)
    TiSQi = _mm3(Ti, SQi)
    QiPTi = _mm3(QiP, Ti)
    X = _mm3(QiPTi, SQi)
    return ([[-TiSQi[i][j] for j in range(3)] for i in range(3)], Ti,
            [[Qi[i][j] + X[i][j] for j in range(3)] for i in range(3)],
            [[-QiPTi[i][j] for j in range(3)] for i in range(3)])


def inv_leg(C: np.ndarray) -> np.ndarray:
    """Inverse of the (..., 6, 6) U-C-U leg blocks by 3x3 blocks (exact block formula).

    Rows are (angular; linear about x_i), columns (base_u_a, base_u_b, slide | spin, top_u_a,
    top_u_b): C = [[P, Q], [R, S]] with Q (angular part of the hinges through x_i) and the
    Schur complement T = R - S Q^-1 P invertible away from singularities (S ~ 0 here).
    The 3x3 algebra runs on contiguous per-entry arrays (``A[r, c]``, shape (...)): about
    half the time of batched (..., 3, 3) matmuls.
    """
    A = np.moveaxis(C, (-2, -1), (0, 1)).copy()  # (6, 6, ...)
    out = np.empty(C.shape)
    for bi, b in enumerate(inv_leg_blocks(A)):
        r0, c0 = 3 * (bi // 2), 3 * (bi % 2)
        for i in range(3):
            for j in range(3):
                out[..., r0 + i, c0 + j] = b[i][j]
    return out


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products of (..., 4) quaternions (w, x, y, z), broadcasting (as mju_mulQuat)."""
    a0, a1, a2, a3 = (a[..., j] for j in range(4))
    b0, b1, b2, b3 = (b[..., j] for j in range(4))
    return np.stack([a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3, a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
                     a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1, a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0],
                    -1)


def cross_motion_sum(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sum over axis -2 of the spatial motion cross products a_j x b_j: (..., k, 6) -> (..., 6).

    [w; v] x [w'; v'] = [w x w'; w x v' + v x w']. Components are moved to contiguous
    (k, ...) arrays first (strided views of (..., 6) are ~2x slower to combine).
    """
    w0, w1, w2, v0, v1, v2 = np.moveaxis(a, (-1, -2), (0, 1)).copy()
    x0, x1, x2, y0, y1, y2 = np.moveaxis(b, (-1, -2), (0, 1)).copy()
    return np.stack([(w1 * x2 - w2 * x1).sum(0), (w2 * x0 - w0 * x2).sum(0),
                     (w0 * x1 - w1 * x0).sum(0),
                     (w1 * y2 - w2 * y1 + v1 * x2 - v2 * x1).sum(0),
                     (w2 * y0 - w0 * y2 + v2 * x0 - v0 * x2).sum(0),
                     (w0 * y1 - w1 * y0 + v0 * x1 - v1 * x0).sum(0)], -1)


def matvec(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Batched matrix-vector products (..., r, c) @ (..., c) -> (..., r), broadcasting."""
    return (A @ x[..., None])[..., 0]


def rmul(X: np.ndarray, A: np.ndarray) -> np.ndarray:
    """``X @ A`` for (..., n) X and one constant (n, m) A, as a single matrix product.

    Reshaped to (prod(...), n) @ (n, m): one BLAS call instead of numpy's loop of small
    products over the leading axes.
    """
    return (X.reshape(-1, X.shape[-1]) @ A).reshape(X.shape[:-1] + (A.shape[1],))


def cross_c(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of vectors with their components first: (3, ...) x (3, ...), broadcasting
    over the trailing axes (contiguous component arrays: no strided access)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def mul_inert_c(i: np.ndarray, v: np.ndarray) -> np.ndarray:
    """MuJoCo's ``mju_mulInertVec`` with the components first: (10, ...) com-based inertias
    times (6, ...) motion vectors [ang; lin] -> (6, ...) force vectors [torque; force].

    Inertia layout of ``cinert``: (I_xx, I_yy, I_zz, I_xy, I_xz, I_yz, m c_x, m c_y, m c_z,
    m) about the subtree com (c: the body's com offset from it).
    """
    return np.array([i[0] * v[0] + i[3] * v[1] + i[4] * v[2] - i[8] * v[4] + i[7] * v[5],
                     i[3] * v[0] + i[1] * v[1] + i[5] * v[2] + i[8] * v[3] - i[6] * v[5],
                     i[4] * v[0] + i[5] * v[1] + i[2] * v[2] - i[7] * v[3] + i[6] * v[4],
                     i[8] * v[1] - i[7] * v[2] + i[9] * v[3],
                     i[6] * v[2] - i[8] * v[0] + i[9] * v[4],
                     i[7] * v[0] - i[6] * v[1] + i[9] * v[5]])


def quat_mul_c(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products of quaternions (w, x, y, z) with the components first: (4, ...) x
    (4, ...), broadcasting over the trailing axes (as mju_mulQuat)."""
    return np.array([a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                     a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                     a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                     a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]])


def cross_force_c(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """MuJoCo's ``mju_crossForce`` with the components first: motion (6, ...) x* force
    (6, ...) -> [w x t + u x f; w x f] for v = [w; u], f = [t; f]."""
    w, u, t, fl = v[:3], v[3:], f[:3], f[3:]
    return np.concatenate([cross_c(w, t) + cross_c(u, fl), cross_c(w, fl)])


def closure_residual(xpos: np.ndarray, xmat: np.ndarray, xquat: np.ndarray, b1: np.ndarray,
                     b2: np.ndarray, eq_data: np.ndarray, weld: bool
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """MuJoCo's position residuals of connect or weld equalities from body frames.

    As ``mj_makeConstraint`` (the same operations in the same order: bit-identical to
    ``efc_pos`` here): connect anchors ``eq_data[0:3]`` on body 1 and ``[3:6]`` on body 2,
    weld anchors ``eq_data[3:6]`` on body 1 and ``[0:3]`` on body 2;
    ``p = x1 + R1 a1 - (x2 + R2 a2)``.

    Parameters
    ----------
    xpos (n, nbody, 3), xmat (n, nbody, 9), xquat (n, nbody, 4) : body frames
    b1, b2 : (e,) body ids of the equalities; eq_data : (e, 11) their data
    weld : True for welds, False for connects

    Returns
    -------
    residual p1 - p2 (n, e, 3) m, and the world anchor points p1, p2 (n, e, 3) m
    """
    n = xpos.shape[0]
    a1, a2 = (eq_data[:, 3:6], eq_data[:, 0:3]) if weld else (eq_data[:, 0:3], eq_data[:, 3:6])
    R1 = xmat[:, b1].reshape(n, -1, 3, 3)
    R2 = xmat[:, b2].reshape(n, -1, 3, 3)
    p1 = xpos[:, b1] + dot(R1, a1[:, None, :])
    p2 = xpos[:, b2] + dot(R2, a2[:, None, :])
    return p1 - p2, p1, p2
