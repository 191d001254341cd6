"""Closed-form joint positions of each leg for given platform poses.

The starting point of the exact inverse's assembly (:mod:`.inverse`): the U-joint angles
follow from the leg direction and, for ``upu``, from the top U-joint axis h4, so the Newton
steps on the closure residuals start at the solution up to round-off.
"""

from __future__ import annotations

import numpy as np

from ..params import PlatformParams
from . import mjcf


def _dot0(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot product of component-first (3, ...) arrays (broadcasting)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross0(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of component-first (3, ...) arrays (broadcasting)."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _rotate0(axis: np.ndarray, angle: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rodrigues: rotate vectors v (3, ...) about unit axes (3, ...) by angle (...) rad."""
    c, s = np.cos(angle), np.sin(angle)
    return v * c + _cross0(axis, v) * s + axis * (_dot0(axis, v) * (1 - c))


def _u_angles0(e1: np.ndarray, e2: np.ndarray, v0: np.ndarray,
               v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angles (ta, tb) with Rot(e1, ta) Rot(e2, tb) v0 = v for unit e1, e2 = v0 x e1 / |.|.

    Component-first shapes: e1, e2, v0 (3, ...) broadcast against v (3, ...); returns (...)
    rad.
    """
    e3 = _cross0(e1, e2)
    phi0 = np.arctan2(_dot0(v0, e1), _dot0(v0, e3))
    tb = np.arcsin(np.clip(_dot0(v, e1), -1.0, 1.0)) - phi0
    ta = np.arctan2(-_dot0(v, e2), _dot0(v, e3))
    return ta, tb


def leg_joint_start(params: PlatformParams, variant: str, position: np.ndarray,
                    rotation: np.ndarray,
                    frames: dict[str, np.ndarray] | None = None) -> np.ndarray:
    """Closed-form leg joint positions for platform poses (the assembly's starting point).

    Parameters
    ----------
    position : (N, 3) m, platform origin in B; rotation : (N, 3, 3) platform2base
    frames : ``mjcf.leg_frames(params)`` if already at hand (computed otherwise)

    Returns
    -------
    (N, 6, k) joint positions per leg in the order base_u_a, base_u_b, slide (m), spin,
    top_u_a, top_u_b (rad; ``ups``: the first three).
    """
    # Component-first layout (3, n, 6[, 2]): every vector component is a contiguous array
    # (strided (..., 3) views made this function ~2x slower).
    g = mjcf.leg_frames(params) if frames is None else frames
    Rc0 = g["R_c0"]  # (6, 3, 3) cylinder2base at home

    def loc(v: np.ndarray, R: np.ndarray = Rc0) -> np.ndarray:
        # base -> home cylinder coordinates R^T v, v (3, n, 6[, 1]), R (6[, 1], 3, 3)
        return np.stack([v[0] * R[..., 0, k] + v[1] * R[..., 1, k] + v[2] * R[..., 2, k]
                         for k in range(3)])

    def const(name: str) -> np.ndarray:  # (6, 3) leg constant -> (3, 1, 6) home cylinder
        return loc(g[name].T[:, None, :])

    h1, g2 = const("h1"), const("g2")
    z = np.array([0.0, 0.0, 1.0]).reshape(3, 1, 1)
    d = (np.moveaxis(rotation @ params.platform_joints.T, 1, 0) + position.T[:, :, None]
         - params.base_joints.T[:, None, :])  # (3, n, 6)
    length = np.sqrt(_dot0(d, d))
    ta, tb = _u_angles0(h1, g2, z, loc(d / length))
    cols = [ta, tb, length]
    if variant == "upu":
        h4l, k3l = const("h4"), const("k3")
        R0t = params.home_rotation.T
        # h4 and k3 (carried by the yoke) now, in B, stacked on the last axis: (3, n, 6, 2)
        hk = np.moveaxis(rotation @ (R0t @ np.concatenate([g["h4"], g["k3"]]).T), 1, 0)
        hk = np.swapaxes(hk.reshape(3, -1, 2, 6), 2, 3)
        # R_c^T v with R_c = R_c0 Rot(h1, ta) Rot(g2, tb) (cylinder2base now), both at once
        hk = loc(hk, Rc0[:, None])
        hk = _rotate0(g2[..., None], -tb[..., None],
                      _rotate0(h1[..., None], -ta[..., None], hk))
        phi, t3 = _u_angles0(z, k3l, h4l, hk[..., 0])
        # The yoke's k3 after spin and top_u_a, in yoke-home coordinates: a turn about h4.
        u = _rotate0(k3l, -t3, _rotate0(z, -phi, hk[..., 1]))
        t4 = np.arctan2(_dot0(_cross0(k3l, u), h4l), _dot0(k3l, u))
        cols += [phi, t3, t4]
    return np.stack(cols, -1)
