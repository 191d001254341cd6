"""Target mode of the calibration: laser-tracker targets on the platform, in the tracker's
frame, and three or more base targets with known base coordinates as the datum
(docs/calibration.md, "Target mode"; pure numpy).

Parameters: the 42 of :mod:`nsrt_sim.studies.calibration.model` and the registration
``g = (rho, t)`` (6,): a point measured at ``y`` in the tracker frame T is at
``exp([rho]x) y + t`` in B (rho a rotation vector, rad; t in m). Residuals, all in m in B:

- base target j: ``exp([rho]x) m_j + t - beta_j`` (beta_j its known base coordinates);
- platform target K at pose k: ``exp([rho]x) y_kK + t - (p_k + R_k c_K)``, where
  ``(p_k, R_k)`` is the forward kinematics of the indicated lengths plus the offsets (plus
  the known corrections) with the joints of x, and c_K the target's platform coordinates.

The pose is not measured directly: it follows from the legs, so the platform frame P is
the one the target coordinates c_K define, and B the one the base targets define. The
Jacobian with respect to x is the forward kinematics' sensitivity
(:func:`nsrt_sim.kinematics.fk.sensitivity`) carried to each target by
:func:`nsrt_sim.kinematics.fk.point_jacobian`; with respect to rho it is
``-[exp([rho]x) y]x J_l(rho)`` (J_l the left Jacobian of SO(3)), with respect to t the
identity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nsrt_sim.kinematics import fk
from nsrt_sim.kinematics.rotations import matrix_to_rotvec, rotvec_to_matrix, skew
from nsrt_sim.studies.calibration import model

#: Fewest targets on the platform per pose and fewest base targets.
MIN_TARGETS = 3
#: Registration parameter names (tracker to base).
REGISTRATION_NAMES = ("registration_rx_rad", "registration_ry_rad", "registration_rz_rad",
                      "registration_tx_m", "registration_ty_m", "registration_tz_m")


@dataclass(frozen=True)
class TargetSetup:
    """The targets' coordinates (the small TOML beside a target-mode measurement file).

    Attributes
    ----------
    platform : (T, 3) m, platform target K's coordinates c_K in P (T >= 3)
    base : (B, 3) m, base targets' known coordinates beta_j in B (B >= 3)
    base_measured : (B, 3) m, the base targets as measured, tracker frame
    sigma_base : float or None, m, noise of each measured base-target coordinate
    source : str, the file
    """

    platform: np.ndarray
    base: np.ndarray
    base_measured: np.ndarray
    sigma_base: float | None = None
    source: str = ""


def fit_rigid(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares rotation and translation with ``dst ~ R src + t`` (Kabsch).

    Parameters
    ----------
    src, dst : (..., N, 3) m, N >= 3 points not on one line

    Returns
    -------
    R : (..., 3, 3); t : (..., 3) m
    """
    cs, cd = src.mean(axis=-2), dst.mean(axis=-2)
    H = np.swapaxes(src - cs[..., None, :], -1, -2) @ (dst - cd[..., None, :])
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.swapaxes(Vt, -1, -2) @ np.swapaxes(U, -1, -2)))
    D = np.broadcast_to(np.eye(3), H.shape).copy()
    D[..., 2, 2] = d
    R = np.swapaxes(Vt, -1, -2) @ D @ np.swapaxes(U, -1, -2)
    return R, cd - np.einsum("...ij,...j->...i", R, cs)


def left_jacobian(rho: np.ndarray) -> np.ndarray:
    """(3, 3) left Jacobian of SO(3) at the rotation vector ``rho`` (rad):
    ``exp([rho + d]x) = exp([J_l d]x) exp([rho]x)`` to first order."""
    th = float(np.linalg.norm(rho))
    K = skew(rho)
    if th < 1e-8:
        return np.eye(3) + 0.5 * K + K @ K / 6.0
    return (np.eye(3) + (1 - np.cos(th)) / th ** 2 * K
            + (th - np.sin(th)) / th ** 3 * K @ K)


def initial_registration(setup: TargetSetup) -> np.ndarray:
    """(6,) rho (rad), t (m): the rigid fit of the measured base targets to their known
    coordinates, the starting registration."""
    R, t = fit_rigid(setup.base_measured, setup.base)
    return np.concatenate([matrix_to_rotvec(R), t])


def measured_poses(targets: np.ndarray, setup: TargetSetup,
                   registration: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Platform poses from the measured targets: (K, 3) m, (K, 3, 3), the rigid fit of the
    targets' platform coordinates to their registered positions (B)."""
    y = registered(targets, registration)
    R, t = fit_rigid(np.broadcast_to(setup.platform, y.shape), y)
    return t, R


def registered(points: np.ndarray, registration: np.ndarray) -> np.ndarray:
    """Tracker-frame points (..., 3) m in B: ``exp([rho]x) y + t``."""
    return points @ rotvec_to_matrix(registration[:3]).T + registration[3:]


def platform_poses(x: np.ndarray, lengths: np.ndarray, start: tuple[np.ndarray, np.ndarray]
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Forward kinematics (K, 3) m, (K, 3, 3) of true leg lengths (K, 6) m with the joints
    of ``x``, Newton started at ``start``."""
    b, a, _ = model.split(x)
    return fk.forward_kinematics(b, a, lengths, start[0], start[1])


def target_residuals(x: np.ndarray, registration: np.ndarray, lengths: np.ndarray,
                     targets: np.ndarray, setup: TargetSetup,
                     start: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Residuals (module docstring): base targets (B, 3) m and platform targets (K, T, 3) m.

    ``lengths`` are the indicated lengths plus the known corrections (K, 6) m; the offsets
    of ``x`` are added here.
    """
    p, R = platform_poses(x, lengths + model.split(x)[2], start)
    pred = p[:, None, :] + np.einsum("kij,tj->kti", R, setup.platform)
    base = registered(setup.base_measured, registration) - setup.base
    return base, registered(targets, registration) - pred


def target_jacobian(x: np.ndarray, registration: np.ndarray, lengths: np.ndarray,
                    targets: np.ndarray, setup: TargetSetup,
                    start: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians of :func:`target_residuals` with respect to ``(x, registration)`` (48,):
    base (B, 3, 48) and platform targets (K, T, 3, 48)."""
    b, a, o = model.split(x)
    p, R = platform_poses(x, lengths + o, start)
    s = fk.sensitivity(b, a, p, R)  # e = (dp in B, dtheta in P axes)
    E = np.concatenate([s.base.reshape(-1, 6, 18), s.platform.reshape(-1, 6, 18), s.leg],
                       axis=-1)  # (K, 6, 42)
    Jx = np.stack([fk.point_jacobian(R, c) @ E for c in setup.platform], 1)  # (K, T, 3, 42)
    Jl = left_jacobian(registration[:3])

    def reg(points: np.ndarray) -> np.ndarray:
        y = points @ rotvec_to_matrix(registration[:3]).T  # (..., 3)
        rot = -np.einsum("...ij,jk->...ik", skew(y), Jl)
        return np.concatenate([rot, np.broadcast_to(np.eye(3), rot.shape)], axis=-1)

    Jb = np.concatenate([np.zeros(setup.base.shape + (42,)), reg(setup.base_measured)], -1)
    Jt = np.concatenate([-Jx, reg(targets)], axis=-1)
    return Jb, Jt


@dataclass(frozen=True)
class TargetProblem:
    """The whitened target-mode least-squares problem over ``z = (x, registration)`` (48,).

    Attributes
    ----------
    lengths : (K, 6) m, indicated lengths plus the known corrections
    targets : (K, T, 3) m, tracker frame; setup : TargetSetup
    start : FK starting poses (K, 3) m, (K, 3, 3) (the targets' rigid fits)
    W : (K, 3T, 3T) whitening of each pose's target residuals
    w_base : float, 1 / sigma of the base-target residuals (1 for unit weights)
    """

    lengths: np.ndarray
    targets: np.ndarray
    setup: TargetSetup
    start: tuple[np.ndarray, np.ndarray]
    W: np.ndarray
    w_base: float

    n = 48

    def residuals(self, z: np.ndarray) -> np.ndarray:
        """(K, 3T) m, the platform targets' residuals (the base targets' are not per pose)."""
        _, rt = target_residuals(z[:42], z[42:], self.lengths, self.targets, self.setup,
                                 self.start)
        return rt.reshape(rt.shape[0], -1)

    def whitened(self, z: np.ndarray) -> np.ndarray:
        rb, rt = target_residuals(z[:42], z[42:], self.lengths, self.targets, self.setup,
                                  self.start)
        w = np.einsum("kij,kj->ki", self.W, rt.reshape(rt.shape[0], -1))
        return np.concatenate([self.w_base * rb.ravel(), w.ravel()])

    def whitened_per_pose(self, z: np.ndarray) -> np.ndarray:
        """(K, 3T), the whitened platform-target residuals."""
        return self.whitened(z)[self.setup.base.size:].reshape(self.lengths.shape[0], -1)

    def jacobian(self, z: np.ndarray) -> np.ndarray:
        Jb, Jt = target_jacobian(z[:42], z[42:], self.lengths, self.targets, self.setup,
                                 self.start)
        k = Jt.shape[0]
        Jw = np.einsum("kij,kjn->kin", self.W, Jt.reshape(k, -1, self.n))
        return np.vstack([self.w_base * Jb.reshape(-1, self.n), Jw.reshape(-1, self.n)])


def target_problem(x0: np.ndarray, lengths: np.ndarray, targets: np.ndarray,
                   setup: TargetSetup, sigma_targets: np.ndarray | None,
                   sigma_leg: np.ndarray | None, noise: float | None
                   ) -> tuple[TargetProblem, np.ndarray, bool]:
    """The problem, its start ``(x0, initial registration)`` (48,) and whether the noise is
    known. Per pose the target residuals' covariance is ``diag(sigma_t^2) + G diag(sigma_l^2)
    G^T`` (G the targets' sensitivity to the leg lengths at the start); the base targets'
    noise is ``[base] sigma`` (or ``noise``)."""
    g0 = initial_registration(setup)
    start = measured_poses(targets, setup, g0)
    k, t = targets.shape[:2]
    known = sigma_targets is not None or sigma_leg is not None or noise is not None
    if not known:
        return (TargetProblem(lengths, targets, setup, start,
                              np.broadcast_to(np.eye(3 * t), (k, 3 * t, 3 * t)).copy(), 1.0),
                np.concatenate([x0, g0]), False)
    sb = setup.sigma_base if setup.sigma_base is not None else noise
    if sb is None:
        raise ValueError(f"{setup.source}: with noise columns the base targets need their "
                         "noise too: give [base] sigma (m)")
    cov = np.zeros((k, 3 * t, 3 * t))
    st = sigma_targets if sigma_targets is not None else (
        None if sigma_leg is not None else np.full((k, t, 3), noise))
    if st is not None:
        cov += np.einsum("ki,ij->kij", st.reshape(k, -1) ** 2, np.eye(3 * t))
    if sigma_leg is not None:
        b, a, o = model.split(x0)
        p, R = platform_poses(x0, lengths + o, start)
        s = fk.sensitivity(b, a, p, R)
        G = np.stack([fk.point_jacobian(R, c) @ s.leg for c in setup.platform], 1)
        G = G.reshape(k, 3 * t, 6)
        cov += np.einsum("kin,kn,kjn->kij", G, sigma_leg ** 2, G)
    W = np.linalg.inv(np.linalg.cholesky(cov))
    return (TargetProblem(lengths, targets, setup, start, W, 1.0 / sb),
            np.concatenate([x0, g0]), True)
