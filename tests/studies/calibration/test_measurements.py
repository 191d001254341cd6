"""Measurement files: the round trip and a one-line error for every bad file."""

import numpy as np
import pytest
from calibration_cases import perturbed, stroke_poses

from nsrt_sim.studies.calibration import (
    MeasurementError,
    read_measurements,
    synthetic,
    write_measurements,
)
from nsrt_sim.studies.calibration.measurements import LEG_COLUMNS, POSE_COLUMNS

HEADER = ",".join(LEG_COLUMNS + POSE_COLUMNS)


def _rows(nsrt, n=8):
    m = synthetic.measure(perturbed(nsrt), stroke_poses(nsrt, n))
    return [",".join(repr(float(v)) for v in row) for row in np.hstack([m.indicated, m.pose])]


def test_round_trip_with_noise_and_elevation(nsrt, tmp_path):
    rng = np.random.default_rng(0)
    m = synthetic.measure(perturbed(nsrt), stroke_poses(nsrt, 9), sigma_pose=[1e-5] * 6,
                          sigma_leg=2e-6, rng=rng)
    m = type(m)(m.indicated, m.pose, m.sigma_indicated, m.sigma_pose, np.linspace(0, 1, 9))
    back = read_measurements(write_measurements(tmp_path / "m.csv", m))
    for f in ("indicated", "pose", "sigma_indicated", "sigma_pose", "elevation"):
        assert np.array_equal(getattr(back, f), getattr(m, f)), f
    assert back.source == str(tmp_path / "m.csv")


@pytest.mark.parametrize("edit, match", [
    (lambda h, r: (h, [r[0].replace(r[0].split(",")[3], "nan", 1)] + r[1:]),
     "not a finite number"),
    (lambda h, r: (h.replace(",yaw_rad", ""), [x.rsplit(",", 1)[0] for x in r]),
     "missing column.*yaw_rad"),
    (lambda h, r: (h, r + [r[2]]), "repeats line 4 .duplicate row"),
    (lambda h, r: (h, r[:6]), "6 poses are too few for the 42 parameters"),
    (lambda h, r: (h + ",colour", [x + ",1" for x in r]), "unknown column 'colour'"),
    (lambda h, r: (h + ",target_1_x_m", [x + ",1" for x in r]), "target columns"),
    (lambda h, r: (h, [r[0].replace(",", ",x", 1)] + r[1:]), "not a number"),
    (lambda h, r: (h, [r[0] + ",1"] + r[1:]), "has 13 fields"),
    (lambda h, r: (h + ",sigma_x_m", [x + ",-1" for x in r]), "must be >= 0"),
    (lambda h, r: (r[0], r[1:]), r"line 1 is numbers, not a header: .* leg_length_1_m"),
])
def test_bad_files_are_one_line_errors(nsrt, tmp_path, edit, match):
    h, r = edit(HEADER, _rows(nsrt))
    f = tmp_path / "bad.csv"
    f.write_text("\n".join([h] + r) + "\n")
    with pytest.raises(MeasurementError, match=match) as e:
        read_measurements(f)
    assert "\n" not in str(e.value) and str(f) in str(e.value)


def test_non_utf8_empty_and_missing_files(tmp_path):
    f = tmp_path / "latin.csv"
    f.write_bytes(HEADER.encode() + b"\n# caf\xe9\n")
    with pytest.raises(MeasurementError, match="line 2 is not UTF-8"):
        read_measurements(f)
    (tmp_path / "empty.csv").write_text("# nothing\n")
    with pytest.raises(MeasurementError, match="empty measurement file"):
        read_measurements(tmp_path / "empty.csv")
    with pytest.raises(MeasurementError, match="not found"):
        read_measurements(tmp_path / "none.csv")
    (tmp_path / "utf16.csv").write_bytes(HEADER.encode("utf-16"))
    with pytest.raises(MeasurementError, match="is UTF-16 .*save it as CSV UTF-8"):
        read_measurements(tmp_path / "utf16.csv")
    (tmp_path / "binary.csv").write_bytes(HEADER.encode() + b"\n\x00\n")
    with pytest.raises(MeasurementError, match="NUL bytes.*a measurement file is UTF-8"):
        read_measurements(tmp_path / "binary.csv")
