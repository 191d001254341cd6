"""Kinematic calibration (``nsrt-sim calibrate``): identify the joint centres and the homing
offsets from measured poses (docs/calibration.md, docs/guide/calibrate.md).

:mod:`.model` the 42-parameter vector and the residuals, :mod:`.measurements` the
measurement files, :mod:`.identify` the weighted least squares, :mod:`.poses` the pose
selection, :mod:`.report` the report and the calibrated parameter file.
"""

from nsrt_sim.studies.calibration.identify import (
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
    write_measurements,
)
from nsrt_sim.studies.calibration.model import (
    N_PARAMETERS,
    apply,
    parameter_names,
    pose_jacobian,
    pose_residuals,
    vector,
)

__all__ = [
    "ENCODERS", "N_PARAMETERS", "Calibration", "CalibrationError", "MeasurementError",
    "Measurements", "apply", "describe_combination", "identify", "parameter_names",
    "pose_jacobian", "pose_residuals", "read_measurements", "vector", "write_measurements",
]
