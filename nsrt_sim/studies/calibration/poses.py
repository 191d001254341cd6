"""Measurement poses for a calibration: candidates over the whole stroke, the selection of
N poses that maximise an observability index, and the predicted standard errors
(docs/calibration.md, "Pose selection").

Indices of the Jacobian J (stacked residual gradients of the selected poses, divided by the
leg-residual noise sigma): ``product``, the geometric mean of the 42 singular values (the
D-optimal criterion: ``det(J^T J)^(1/84)``); ``min``, the smallest singular value; and
``condition``, the smallest over the largest. The selection is greedy (add the candidate
that raises the index most, from a small ridge so that the first poses have a defined
index) followed by exchange passes (swap a selected pose for a candidate while the index
grows).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nsrt_sim.kinematics import fk
from nsrt_sim.kinematics.rotations import rpy_to_matrix
from nsrt_sim.params import PlatformParams
from nsrt_sim.params.workspace import joint_bends
from nsrt_sim.studies.calibration import model

INDICES = ("product", "min", "condition")
#: Candidate poses drawn when none are given.
DEFAULT_CANDIDATES = 600
#: Most poses the command line selects: half the default candidates. A choice of more than
#: half of them is hardly a selection, and beyond it the candidates grow with the count
#: (2 N) and the exchange with their product.
MAX_SELECTED = DEFAULT_CANDIDATES // 2
#: Largest tilt and rotation offset (rad) of the candidates; the stroke and the joint
#: limits reject most beyond ~0.1 rad on NSRT, so this bound only limits wasted draws.
MAX_ANGLE = 0.3
#: Ridge added to J^T J during the greedy start (relative to the trace of one pose's
#: information): small enough not to steer the choice once 7 poses are in.
RIDGE = 1e-9
#: Exchange passes after the greedy selection.
EXCHANGE_PASSES = 2


@dataclass(frozen=True)
class PoseSelection:
    """Selected measurement poses and what they predict.

    Attributes
    ----------
    pose : (N, 6) poses x, y, z (m, in B), roll, pitch, yaw (rad)
    index_name : str, one of :data:`INDICES`
    index : float, the index of the selection (1/m units for product and min, with the
        noise divided out; dimensionless for condition)
    random_index : float, the index of N candidates drawn at random, for comparison
    noise : float, m, the leg-residual noise sigma of the prediction
    standard_error : (42,) m, predicted standard error of each parameter
    vertex_error : (64,) m, predicted RMS vertex error (sqrt of the trace of its 3x3
        covariance) at the workspace corners after calibration (empty without a workspace)
    singular_values : (42,) 1/m, of J / sigma, descending
    """

    pose: np.ndarray
    index_name: str
    index: float
    random_index: float
    noise: float
    standard_error: np.ndarray
    vertex_error: np.ndarray
    singular_values: np.ndarray


def _within_limits(params: PlatformParams, pose: np.ndarray) -> np.ndarray:
    """Boolean (N,): every leg within the stroke and every U-joint bend within the limits."""
    R = rpy_to_matrix(pose[:, 3:])
    b, a = np.asarray(params.base_joints), np.asarray(params.platform_joints)
    ln = fk.leg_lengths(b, a, pose[:, :3], R)
    ok = np.all((ln >= params.leg_length_min) & (ln <= params.leg_length_max), axis=1)
    if params.joint_limits is not None:
        bb, bt = joint_bends(b, a, params.home_position, params.home_rotation, pose[:, :3], R)
        ok &= np.all(bb <= params.joint_limits.base_max, axis=1)
        ok &= np.all(bt <= params.joint_limits.platform_max, axis=1)
    return ok


def candidate_poses(params: PlatformParams, n: int = DEFAULT_CANDIDATES,
                    seed: int = 0) -> np.ndarray:
    """Random poses over the whole stroke within the joint limits.

    Offsets from home uniform within +-``half`` (the largest stroke half-range) in x, y, z
    and +-:data:`MAX_ANGLE` in roll, pitch, yaw, kept when every leg is within its stroke
    and every U-joint bend within ``[joint_limits]``.

    Parameters
    ----------
    params : PlatformParams
    n : int >= 1, number of poses
    seed : int >= 0

    Returns
    -------
    (n, 6) poses x, y, z (m, in B), roll, pitch, yaw (rad)
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    rng = np.random.default_rng(seed)
    half = float(np.max(params.leg_length_max - params.leg_length_min)) / 2.0
    span = np.array([half] * 3 + [MAX_ANGLE] * 3)
    home = np.concatenate([params.home_position, params.home_rpy])
    out: list[np.ndarray] = []
    got = 0
    for _ in range(1000):
        q = home + rng.uniform(-1.0, 1.0, (4 * n, 6)) * span
        q = q[_within_limits(params, q)]
        out.append(q)
        got += q.shape[0]
        if got >= n:
            return np.concatenate(out)[:n]
    raise ValueError(f"found only {got} poses within the stroke and joint limits of "
                     f"{params.name} in 1000 batches")


def pose_information(params: PlatformParams, pose: np.ndarray) -> np.ndarray:
    """Per-pose residual Jacobians (N, 6, 42) m/m at the nominal parameters."""
    pose = np.asarray(pose, float)
    return model.pose_jacobian(model.vector(params), pose[:, :3], rpy_to_matrix(pose[:, 3:]))


def index_value(sv: np.ndarray, index: str) -> float:
    """The observability index of singular values ``sv`` (descending)."""
    if index == "product":
        return float(np.exp(np.mean(np.log(np.clip(sv, 1e-300, None)))))
    if index == "min":
        return float(sv[-1])
    return float(sv[-1] / sv[0])


def _leg_blocks() -> np.ndarray:
    """(6, 7) parameter indices of each leg: its base joint, platform joint and offset."""
    return np.array([[3 * i, 3 * i + 1, 3 * i + 2, 18 + 3 * i, 19 + 3 * i, 20 + 3 * i, 36 + i]
                     for i in range(6)])


def _block_info(J: np.ndarray) -> np.ndarray:
    """(N, 6, 7, 7): each pose's information per leg (each leg's residual depends on its
    own seven parameters only, so J^T J is block diagonal)."""
    blk = _leg_blocks()
    g = np.stack([J[:, i, blk[i]] for i in range(6)], 1)  # (N, 6, 7)
    return g[..., :, None] * g[..., None, :]


def _indices_with(M: np.ndarray, G: np.ndarray, index: str) -> np.ndarray:
    """Index of ``M + G[c]`` for every candidate c: M (6, 7, 7), G (C, 6, 7, 7)."""
    ev = np.linalg.eigvalsh(M[None] + G).reshape(G.shape[0], -1)
    sv = np.sqrt(np.clip(-np.sort(-ev, axis=1), 0.0, None))
    if index == "product":
        return np.exp(np.mean(np.log(np.clip(sv, 1e-300, None)), axis=1))
    if index == "min":
        return sv[:, -1]
    return sv[:, -1] / sv[:, 0]


def _greedy(G: np.ndarray, n: int, index: str) -> list[int]:
    ridge = RIDGE * float(np.trace(G.mean(axis=0).sum(axis=0)))
    M = np.broadcast_to(ridge * np.eye(7), (6, 7, 7)).copy()
    chosen: list[int] = []
    free = np.ones(G.shape[0], bool)
    for _ in range(n):
        val = np.where(free, _indices_with(M, G, index), -np.inf)
        c = int(np.argmax(val))
        chosen.append(c)
        free[c] = False
        M += G[c]
    return chosen


def _exchange(G: np.ndarray, chosen: list[int], index: str) -> list[int]:
    chosen = list(chosen)
    for _ in range(EXCHANGE_PASSES):
        improved = False
        for j in range(len(chosen)):
            M = G[chosen].sum(axis=0) - G[chosen[j]]
            current = _indices_with(M, G[[chosen[j]]], index)[0]
            free = np.ones(G.shape[0], bool)
            free[chosen] = False
            val = np.where(free, _indices_with(M, G, index), -np.inf)
            c = int(np.argmax(val))
            if val[c] > current * (1 + 1e-12):
                chosen[j] = c
                improved = True
        if not improved:
            break
    return chosen


def vertex_jacobian(params: PlatformParams, corners: np.ndarray | None = None) -> np.ndarray:
    """(M, 3, 42): vertex displacement (m, B) per parameter error (true minus modelled, m)
    at the workspace corners, the controller commanding from the modelled parameters.

    Parameters
    ----------
    params : PlatformParams, with a ``[workspace]`` table (or ``corners``)
    corners : (M, 6) absolute poses, default the 64 workspace corners
    """
    if corners is None:
        if params.workspace is None:
            return np.zeros((0, 3, model.N_PARAMETERS))
        corners = workspace_corners(params)
    vertex = (np.zeros(3) if params.workspace is None
              else np.asarray(params.workspace.vertex, float))
    R = rpy_to_matrix(corners[:, 3:])
    s = fk.sensitivity(params.base_joints, params.platform_joints, corners[:, :3], R)
    E = np.concatenate([s.base.reshape(-1, 6, 18), s.platform.reshape(-1, 6, 18), s.leg],
                       axis=-1)  # (M, 6, 42)
    return fk.point_jacobian(R, vertex) @ E


def workspace_corners(params: PlatformParams) -> np.ndarray:
    """(64, 6) absolute corner poses of the ``[workspace]`` box (home plus the offsets)."""
    home = np.concatenate([params.home_position, params.home_rpy])
    return home + params.workspace.corners()


def vertex_rms(A: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """(M,) m: sqrt(trace(A_m cov A_m^T)) of the vertex Jacobians A (M, 3, 42)."""
    return np.sqrt(np.einsum("mij,jk,mik->m", A, cov, A))


def select_poses(params: PlatformParams, n: int, *, index: str = "product",
                 candidates: np.ndarray | None = None, seed: int = 0,
                 noise: float = 10e-6) -> PoseSelection:
    """Choose ``n`` measurement poses maximising an observability index (module docstring).

    Parameters
    ----------
    params : PlatformParams, the nominal set
    n : int >= 7 (each leg's seven parameters)
    index : one of :data:`INDICES`
    candidates : (C, 6) poses (x, y, z m, roll, pitch, yaw rad), C >= n; default
        :data:`DEFAULT_CANDIDATES` from :func:`candidate_poses` with ``seed``
    seed : int, of the candidates and of the random comparison
    noise : m, leg-residual noise sigma of the predicted standard errors

    Returns
    -------
    PoseSelection
    """
    if index not in INDICES:
        raise ValueError(f"index must be one of {', '.join(INDICES)}, got {index!r}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 7:
        raise ValueError(f"n must be an integer >= 7 (each leg has 7 parameters), got {n!r}")
    if not (isinstance(noise, (int, float)) and 0 < noise < np.inf):
        raise ValueError(f"noise must be a length > 0 m, got {noise!r}")
    cand = (candidate_poses(params, max(DEFAULT_CANDIDATES, 2 * n), seed)
            if candidates is None else np.asarray(candidates, float))
    if cand.ndim != 2 or cand.shape[1] != 6 or cand.shape[0] < n:
        raise ValueError(f"candidates must be (C, 6) with C >= {n}, got {cand.shape}")
    G = _block_info(pose_information(params, cand) / noise)
    chosen = _exchange(G, _greedy(G, n, index), index)
    rng = np.random.default_rng(seed)
    rand = rng.choice(cand.shape[0], n, replace=False)
    J = pose_information(params, cand[chosen]).reshape(-1, model.N_PARAMETERS) / noise
    sv = np.linalg.svd(J, compute_uv=False)
    cov = np.linalg.pinv(J.T @ J)
    return PoseSelection(
        pose=cand[chosen], index_name=index, index=index_value(sv, index),
        random_index=index_value(np.linalg.svd(
            pose_information(params, cand[rand]).reshape(-1, model.N_PARAMETERS) / noise,
            compute_uv=False), index),
        noise=float(noise), standard_error=np.sqrt(np.diag(cov)),
        vertex_error=vertex_rms(vertex_jacobian(params), cov), singular_values=sv)

