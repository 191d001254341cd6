"""Kinematic calibration (``nsrt-sim calibrate``): identify the joint centres and the homing
offsets from measured poses or laser-tracker targets (docs/calibration.md,
docs/guide/calibrate.md).

:mod:`.model` the 42-parameter vector and the residuals, :mod:`.targets` the target mode
and its registration, :mod:`.measurements` the measurement files, :mod:`.identification` the
weighted least squares, :mod:`.poses` the pose selection, :mod:`.synthetic` measurements of
a known platform, :mod:`.report` and :mod:`.plots` the report, :mod:`.toml_out` the
calibrated parameter file, :mod:`.figures` the guide's figures.
"""

from nsrt_sim.studies.calibration.identification import (
    ENCODERS,
    Calibration,
    CalibrationError,
    describe_combination,
    identify,
)
from nsrt_sim.studies.calibration.measurements import (
    MeasurementError,
    Measurements,
    read_measurements,
    read_target_setup,
    write_measurements,
    write_target_setup,
)
from nsrt_sim.studies.calibration.model import (
    N_PARAMETERS,
    apply,
    parameter_names,
    pose_jacobian,
    pose_residuals,
    vector,
)
from nsrt_sim.studies.calibration.poses import PoseSelection, candidate_poses, select_poses
from nsrt_sim.studies.calibration.synthetic import measure, measure_targets
from nsrt_sim.studies.calibration.targets import TargetSetup
from nsrt_sim.studies.calibration.toml_out import write_calibrated

__all__ = [
    "ENCODERS", "N_PARAMETERS", "Calibration", "CalibrationError", "MeasurementError",
    "Measurements", "PoseSelection", "TargetSetup", "apply", "candidate_poses",
    "describe_combination", "identify", "measure", "measure_targets", "parameter_names",
    "pose_jacobian", "pose_residuals", "read_measurements", "read_target_setup",
    "select_poses", "vector", "write_calibrated", "write_measurements", "write_target_setup",
]
