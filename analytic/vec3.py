"""Component-first 3-vector arithmetic for the vectorised model (pure numpy).

Inside ``analytic`` a vector field over samples and legs is an array of shape (3, ...)
whose first axis holds x, y, z: each component is then a contiguous block, and cross and
dot products are a handful of elementwise operations with no (..., 3) strided gathers.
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


def to_last(a: np.ndarray) -> np.ndarray:
    """(3, ...) component-first -> (..., 3) contiguous."""
    return np.ascontiguousarray(np.moveaxis(a, 0, -1))


def to_first(a: np.ndarray) -> np.ndarray:
    """(..., 3) -> (3, ...) component-first, contiguous."""
    return np.ascontiguousarray(np.moveaxis(np.asarray(a, dtype=float), -1, 0))
