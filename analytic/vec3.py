"""Component-first 3-vector arithmetic for the vectorised model (pure numpy).

Inside ``analytic`` a vector field over legs and samples is an array of shape (3, 6, n)
(component, leg, sample; per-sample vectors (3, 1, n), per-leg constants (3, 6, 1)): each
component is a contiguous block with the samples innermost, so cross and dot products are
a handful of long elementwise loops with no strided gathers.
"""

from __future__ import annotations

import numpy as np


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a . b`` for (3, ...) arrays (broadcasting) -> (...)."""
    # One einsum call: about half the time of three products and two sums (no temporaries),
    # and much faster when one operand is a broadcast per-leg constant.
    return np.einsum("i...,i...->...", a, b)


#: (out, a, b) component triples of the cross product
_CROSS = ((0, 1, 2), (1, 2, 0), (2, 0, 1))


def cross(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``a x b`` for (3, ...) arrays (broadcasting) -> (3, ...), into ``out`` if given (not
    overlapping a or b)."""
    if out is None:
        out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    tmp = np.empty(out.shape[1:])
    for i, j, k in _CROSS:
        np.multiply(a[j], b[k], out=out[i])
        np.multiply(a[k], b[j], out=tmp)
        out[i] -= tmp
    return out


def legs_last(a: np.ndarray) -> np.ndarray:
    """(c, 6, n) component, leg, sample -> (n, 6, c) contiguous (the public layout)."""
    return np.ascontiguousarray(a.transpose(2, 1, 0))
