"""Synthetic measurements of a known platform: what a laser tracker would record at given
poses (for tests, pose-selection studies and simulated calibrations; docs/calibration.md).
"""

from __future__ import annotations

import numpy as np

from nsrt_sim.kinematics.rotations import rpy_to_matrix
from nsrt_sim.params import PlatformParams
from nsrt_sim.studies.calibration import model
from nsrt_sim.studies.calibration.measurements import Measurements


def measure(true_params: PlatformParams, pose: np.ndarray, *,
            sigma_pose: np.ndarray | None = None, sigma_leg: float | None = None,
            rng: np.random.Generator | None = None, encoder: str = "controller",
            extension: np.ndarray | None = None) -> Measurements:
    """Measurements of ``true_params`` at ``pose``, with optional Gaussian noise.

    The indicated lengths are the true ones minus the true offsets (``true = indicated +
    offset``), minus the passive-rotation term for ``encoder="motor"`` and minus the given
    leg extensions (the gravity sag of elastic legs); the noise-free pose is ``pose``.

    Parameters
    ----------
    true_params : PlatformParams, the platform as built (joints, ``leg_length_offset``)
    pose : (K, 6) true poses x, y, z (m, in B), roll, pitch, yaw (rad)
    sigma_pose : (6,) m and rad or None, noise added to the measured pose (and recorded in
        the ``sigma_`` columns)
    sigma_leg : m or None, noise added to the indicated lengths (recorded likewise)
    rng : numpy Generator, required with any noise
    encoder : "controller" or "motor" (:func:`model.motor_length_correction`)
    extension : (K, 6) m or None, spring extensions of the legs at the poses

    Returns
    -------
    Measurements
    """
    pose = np.asarray(pose, float)
    x = model.vector(true_params)
    p, R = pose[:, :3], rpy_to_matrix(pose[:, 3:])
    c = np.zeros((pose.shape[0], 6)) if extension is None else np.asarray(extension, float)
    if encoder == "motor":
        c = c + model.motor_length_correction(true_params, x, p, R)
    zero = np.zeros((pose.shape[0], 6))
    indicated = model.pose_residuals(x, p, R, zero, c) + 0.0  # |d| - o - c
    measured, sp, sl = pose.copy(), None, None
    if (sigma_pose is not None or sigma_leg is not None) and rng is None:
        raise ValueError("noise needs a random generator rng")
    if sigma_pose is not None:
        sp = np.broadcast_to(np.asarray(sigma_pose, float), pose.shape).copy()
        measured = measured + sp * rng.standard_normal(pose.shape)
    if sigma_leg is not None:
        sl = np.full(indicated.shape, float(sigma_leg))
        indicated = indicated + sl * rng.standard_normal(indicated.shape)
    return Measurements(indicated=indicated, pose=measured, sigma_indicated=sl,
                        sigma_pose=sp)


def measure_targets(true_params: PlatformParams, pose: np.ndarray, platform_targets: np.ndarray,
                    base_targets: np.ndarray, registration: np.ndarray, *,
                    sigma_target: float | None = None, sigma_leg: float | None = None,
                    rng: np.random.Generator | None = None) -> Measurements:
    """Target-mode measurements of ``true_params`` at ``pose`` (module :func:`measure` for the
    lengths): the targets (T, 3) m in P and the base targets (B, 3) m in B seen by a tracker
    whose frame is registered by ``registration`` (6,) (rho rad, t m: ``y_B = exp(rho) y_T +
    t``), with optional Gaussian noise of ``sigma_target`` m per coordinate (recorded in the
    sigma columns and ``[base] sigma``)."""
    from nsrt_sim.kinematics.rotations import rotvec_to_matrix
    from nsrt_sim.studies.calibration.targets import TargetSetup

    m = measure(true_params, pose, sigma_leg=sigma_leg, rng=rng)
    pose = np.asarray(pose, float)
    Rg, t = rotvec_to_matrix(np.asarray(registration[:3], float)), np.asarray(registration[3:])
    R = rpy_to_matrix(pose[:, 3:])
    world = pose[:, None, :3] + np.einsum("kij,tj->kti", R, platform_targets)
    y = (world - t) @ Rg  # R_g^T (y_B - t)
    yb = (np.asarray(base_targets, float) - t) @ Rg
    st = None
    if sigma_target is not None:
        if rng is None:
            raise ValueError("noise needs a random generator rng")
        y = y + sigma_target * rng.standard_normal(y.shape)
        yb = yb + sigma_target * rng.standard_normal(yb.shape)
        st = np.full(y.shape, float(sigma_target))
    setup = TargetSetup(np.asarray(platform_targets, float), np.asarray(base_targets, float),
                        yb, None if sigma_target is None else float(sigma_target))
    return Measurements(indicated=m.indicated, pose=None, sigma_indicated=m.sigma_indicated,
                        targets=y, sigma_targets=st, setup=setup)
