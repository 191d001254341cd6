"""Analytic inverse dynamics of the 6-UPU platform (virtual work). numpy/scipy only.

Public API: :func:`inverse_dynamics`, :func:`inverse_kinematics`, :func:`forward_kinematics`,
:data:`VARIANTS` and the error classes. This package never imports mujoco or nsrt_sim's
MuJoCo modules (the independence rule of docs/architecture.md).
"""

from .base_motion import BaseMotion, base_motion
from .dynamics import VARIANTS, VariantError, check_variant, inverse_dynamics
from .kinematics import (
    ForwardKinematicsError,
    KinematicsError,
    LegKinematics,
    SingularJacobianError,
    UJointSingularityError,
    forward_kinematics,
    inverse_kinematics,
    ujoint_angles,
)

__all__ = [
    "VARIANTS",
    "BaseMotion",
    "ForwardKinematicsError",
    "KinematicsError",
    "LegKinematics",
    "SingularJacobianError",
    "UJointSingularityError",
    "VariantError",
    "base_motion",
    "check_variant",
    "forward_kinematics",
    "inverse_dynamics",
    "inverse_kinematics",
    "ujoint_angles",
]
