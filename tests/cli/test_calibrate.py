"""``nsrt-sim calibrate``: a measurement file in, a calibrated parameter set out; the pose
list of ``--select-poses``; one-line errors."""

import csv
import json

import numpy as np
import pytest
from calibration_cases import perturbed, stroke_poses
from cli_checks import one_line_error, run

from nsrt_sim.params import DEFAULT_PARAMS, load_params
from nsrt_sim.studies.calibration import model, synthetic, write_measurements


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    """Noise-free measurements of a perturbed NSRT at 30 poses, and the true set."""
    nsrt = load_params("nsrt")
    true = perturbed(nsrt, seed=11)
    path = tmp_path_factory.mktemp("cal") / "measured.csv"
    write_measurements(path, synthetic.measure(true, stroke_poses(nsrt, 30)))
    return path, true


def test_calibrate_writes_a_parameter_set_the_tool_reads(measured, tmp_path, capsys):
    path, true = measured
    out, toml = tmp_path / "rep", tmp_path / "cal.toml"
    rc, text, err = run(["calibrate", path, "--params", "nsrt", "-o", toml, "--out", out,
                         "--no-plots"], capsys)
    assert rc == 0, err
    cal = load_params(toml)
    assert np.abs(model.vector(cal) - model.vector(true)).max() < 1e-9
    head = toml.read_text().splitlines()[:3]
    assert head[0].startswith(f"# calibrated from {path} on ") and "frame:" in head[1]
    assert "leg_length_offset_6_m" in text and "residual RMS" in text
    assert "cross-validated (5 folds)" in text and "64 workspace corners" in text
    rows = list(csv.DictReader((out / "calibration_parameters.csv").open()))
    assert len(rows) == 42 and set(rows[0]) == {"name", "nominal_m", "identified_m",
                                                "change_m", "standard_error_m"}
    js = json.loads((out / "calibration.json").read_text())
    assert js["poses"] == 30 and js["unidentifiable"] == []
    for f in ("calibration_residuals.csv", "calibration_corners.csv", "calibration_cv.csv"):
        assert (out / f).stat().st_size > 0


def test_select_poses_writes_a_measurable_list(tmp_path, capsys):
    rc, text, err = run(["calibrate", "--select-poses", "10", "--out", tmp_path], capsys)
    assert rc == 0, err
    rows = list(csv.DictReader((tmp_path / "calibration_poses.csv").open()))
    assert len(rows) == 10 and "x_m" in rows[0] and "leg_length_6_m" in rows[0]
    assert "product index" in text and "random poses" in text


@pytest.mark.parametrize("argv, words", [
    (["calibrate"], ["give MEASUREMENTS.csv"]),
    (["calibrate", "m.csv"], ["give -o CALIBRATED.toml"]),
    (["calibrate", "m.csv", "--select-poses", "10"],
     ["not --select-poses N and MEASUREMENTS.csv"]),
    # an option of another mode would be ignored: each is named
    (["calibrate", "MEAS", "-o", "c.toml", "--resume"],
     ["--resume is not used by a calibration of MEASUREMENTS.csv", "applies to --simulate"]),
    (["calibrate", "MEAS", "-o", "c.toml", "--jobs", "4"], ["--jobs is not used"]),
    (["calibrate", "MEAS", "-o", "c.toml", "--index", "min"],
     ["--index is not used", "applies to --select-poses"]),
    (["calibrate", "--select-poses", "10", "--prior", "nsrt_tolerances"],
     ["--prior is not used by --select-poses"]),
    (["calibrate", "--simulate", "nsrt_tolerances", "--select-poses", "10"],
     ["not --select-poses N and --simulate SPEC"]),
    (["calibrate", "--simulate", "nsrt_tolerances", "--folds", "3"],
     ["--folds is not used by --simulate"]),
    (["calibrate", "--select-poses", "5"], ["at least 7 poses"]),
    # the cap is half of poses.DEFAULT_CANDIDATES (600): a choice among fewer than twice
    # as many poses is no selection (3000 ran for minutes)
    (["calibrate", "--select-poses", "301"], ["--select-poses 301: at most 300 poses"]),
    (["calibrate", "--simulate", "nsrt_tolerances", "--poses", "12", "3000"],
     ["--poses 3000: at most 300 poses"]),
    (["calibrate", "missing.csv", "-o", "c.toml"], ["measurement file not found"]),
    (["calibrate", "MEAS", "-o", "c.toml", "--folds", "1"], ["--folds 1"]),
    (["calibrate", "MEAS", "-o", "c.toml", "--prior", "nsrt_tolerances"],
     ["needs a known measurement noise"]),
])
def test_one_line_errors(measured, tmp_path, capsys, monkeypatch, argv, words):
    monkeypatch.chdir(tmp_path)
    argv = [str(measured[0]) if a == "MEAS" else a for a in argv]
    rc, _, err = run(argv + ["--out", tmp_path / "o"], capsys)
    one_line_error(rc, err, *words)


def test_bad_measurement_file_is_one_line(tmp_path, capsys):
    f = tmp_path / "nan.csv"
    f.write_text("leg_length_1_m\nnan\n")
    rc, _, err = run(["calibrate", f, "-o", tmp_path / "c.toml", "--out", tmp_path / "o"],
                     capsys)
    one_line_error(rc, err, "nan is not a finite number")


def test_target_mode_reads_the_toml_beside_the_file(tmp_path, capsys):
    from nsrt_sim.studies.calibration.measurements import write_target_setup

    nsrt = load_params("nsrt")
    true = perturbed(nsrt, seed=12)
    plat = [[0.5, 0.0, 0.3], [-0.3, 0.4, 0.3], [-0.2, -0.5, 0.25]]
    base = [[1.5, 0.0, 0.0], [-0.7, 1.2, 0.0], [-0.7, -1.2, 0.1]]
    m = synthetic.measure_targets(true, stroke_poses(nsrt, 20), np.array(plat),
                                  np.array(base), np.r_[0.0, 0.0, 1.0, 2.0, 0.0, 1.0])
    write_measurements(tmp_path / "t.csv", m)
    write_target_setup(tmp_path / "t.toml", m.setup)
    rc, text, err = run(["calibrate", tmp_path / "t.csv", "-o", tmp_path / "c.toml", "--out",
                         tmp_path / "o", "--no-plots", "--folds", "0"], capsys)
    assert rc == 0, err
    assert np.abs(model.vector(load_params(tmp_path / "c.toml"))
                  - model.vector(true)).max() < 1e-9
    assert "registration_tz_m" in text and "(targets)" in text
    assert "base targets' known coordinates" in (tmp_path / "c.toml").read_text()


def test_a_calibration_keeps_the_pose_list_of_the_same_folder(measured, tmp_path, capsys):
    """--select-poses and the calibration own separate manifests: calibrating in the folder
    that holds the pose list does not remove it as a stale file."""
    rc, _, err = run(["calibrate", "--select-poses", "8", "--out", tmp_path], capsys)
    assert rc == 0, err
    rc, _, err = run(["calibrate", measured[0], "-o", tmp_path / "c.toml", "--out", tmp_path,
                      "--no-plots", "--folds", "0"], capsys)
    assert rc == 0, err
    assert (tmp_path / "calibration_poses.csv").is_file()


def test_the_calibrated_file_never_overwrites_an_input(measured, tmp_path, capsys):
    params = tmp_path / "nominal.toml"
    params.write_text(DEFAULT_PARAMS.read_text())
    before = params.read_text()
    rc, _, err = run(["calibrate", measured[0], "--params", params, "-o", params, "--out",
                      tmp_path / "o"], capsys)
    one_line_error(rc, err, "is the input file of --params")
    assert params.read_text() == before


def test_the_guides_synthetic_measurement_file_calibrates(tmp_path, capsys, monkeypatch):
    """docs/guide/calibrate.md: the snippet that makes a synthetic measurement file from the
    pose list runs as printed, and the file calibrates (one-line errors otherwise)."""
    from pathlib import Path

    text = (Path(__file__).parents[2] / "docs/guide/calibrate.md").read_text()
    snippet = text.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(tmp_path)
    rc, _, err = run(["calibrate", "--select-poses", "12", "--out", "out/cal"], capsys)
    assert rc == 0, err
    exec(compile(snippet, "calibrate.md", "exec"), {})
    rc, _, err = run(["calibrate", "measured.csv", "-o", "cal.toml", "--out", "out/cal",
                      "--no-plots", "--folds", "0"], capsys)
    assert rc == 0, err
    assert len(list(csv.DictReader(open("measured.csv")))) == 12


@pytest.mark.parametrize("column, scale", [
    ("roll_rad", 180 / np.pi),   # angles in degrees
    ("leg_length_1_m", 1e3),     # lengths in mm
])
def test_a_unit_mistake_is_one_line(measured, tmp_path, capsys, column, scale):
    # a degree for a radian moves the pose, a mm for a m the length, by far more than the
    # centimetres of joint error the identification starts from (its 0.1 m gap)
    rows = list(csv.DictReader(measured[0].open()))
    for r in rows:
        r[column] = repr(float(r[column]) * scale)
    f = tmp_path / "units.csv"
    with f.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    rc, _, err = run(["calibrate", f, "-o", tmp_path / "c.toml", "--out", tmp_path / "o"],
                     capsys)
    one_line_error(rc, err, "units.csv: pose ", "are the lengths in m and the angles in rad")
    assert not (tmp_path / "c.toml").exists()


def test_a_folder_for_the_measurement_file_is_one_line(tmp_path, capsys):
    rc, _, err = run(["calibrate", tmp_path, "-o", tmp_path / "c.toml", "--out",
                      tmp_path / "o"], capsys)
    one_line_error(rc, err, "is a folder, not a measurement file")
