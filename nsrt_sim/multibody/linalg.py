"""Batched small linear algebra of the exact inverse (numpy, unrolled for speed).

Vectors are (..., 3) arrays and matrices (..., 3, 3) or (..., 6, 6), batched over the
leading axes; the unrolled forms are measured faster than numpy's generic reductions and
batched LAPACK calls on these short trailing axes (see each function).
"""

from __future__ import annotations

import numpy as np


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


def _inv3_lists(a: list) -> list:
    """Inverse (adjugate / det) of a 3x3 matrix held as nested lists of arrays (batched)."""
    c = [[a[1][1] * a[2][2] - a[1][2] * a[2][1], a[0][2] * a[2][1] - a[0][1] * a[2][2],
          a[0][1] * a[1][2] - a[0][2] * a[1][1]],
         [a[1][2] * a[2][0] - a[1][0] * a[2][2], a[0][0] * a[2][2] - a[0][2] * a[2][0],
          a[0][2] * a[1][0] - a[0][0] * a[1][2]],
         [a[1][0] * a[2][1] - a[1][1] * a[2][0], a[0][1] * a[2][0] - a[0][0] * a[2][1],
          a[0][0] * a[1][1] - a[0][1] * a[1][0]]]
    rdet = 1.0 / (a[0][0] * c[0][0] + a[0][1] * c[1][0] + a[0][2] * c[2][0])
    return [[cij * rdet for cij in row] for row in c]


def inv_leg(C: np.ndarray) -> np.ndarray:
    """Inverse of the (..., 6, 6) U-C-U leg blocks by 3x3 blocks (exact block formula).

    Rows are (angular; linear about x_i), columns (base_u_a, base_u_b, slide | spin, top_u_a,
    top_u_b): C = [[P, Q], [R, S]] with Q (angular part of the hinges through x_i) and the
    Schur complement T = R - S Q^-1 P invertible away from singularities (S ~ 0 here).
    The 3x3 algebra runs on contiguous per-entry arrays (``A[r, c]``, shape (...)): about
    half the time of batched (..., 3, 3) matmuls.
    """
    A = np.moveaxis(C, (-2, -1), (0, 1)).copy()  # (6, 6, ...)

    def blk(r: int, c: int) -> list:
        return [[A[r + i, c + j] for j in range(3)] for i in range(3)]

    P, Q, R, S = blk(0, 0), blk(0, 3), blk(3, 0), blk(3, 3)
    Qi = _inv3_lists(Q)
    SQi = _mm3(S, Qi)
    SQiP = _mm3(SQi, P)
    Ti = _inv3_lists([[R[i][j] - SQiP[i][j] for j in range(3)] for i in range(3)])
    QiP = _mm3(Qi, P)
    TiSQi = _mm3(Ti, SQi)
    QiPTi = _mm3(QiP, Ti)
    X = _mm3(QiPTi, SQi)
    out = np.empty(C.shape)
    for i in range(3):
        for j in range(3):
            out[..., i, j] = -TiSQi[i][j]
            out[..., i, 3 + j] = Ti[i][j]
            out[..., 3 + i, j] = Qi[i][j] + X[i][j]
            out[..., 3 + i, 3 + j] = -QiPTi[i][j]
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
