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
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` for (3, ...) arrays (broadcasting) -> (3, ...)."""
    shape = np.broadcast_shapes(a.shape, b.shape)
    out = np.empty(shape)
    np.subtract(a[1] * b[2], a[2] * b[1], out=out[0])
    np.subtract(a[2] * b[0], a[0] * b[2], out=out[1])
    np.subtract(a[0] * b[1], a[1] * b[0], out=out[2])
    return out


def legs_last(a: np.ndarray) -> np.ndarray:
    """(c, 6, n) component, leg, sample -> (n, 6, c) contiguous (the public layout)."""
    return np.ascontiguousarray(a.transpose(2, 1, 0))
