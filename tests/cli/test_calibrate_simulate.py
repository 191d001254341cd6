"""``nsrt-sim calibrate --simulate``: the study end to end from the command line, its
defaults against the study's, one-line errors."""

import json

import pytest
from cli_checks import one_line_error, run

from nsrt_sim.cli import calibrate_simulate as cli_sim
from nsrt_sim.studies.calibration import simulate as cs

SPEC = """
[meta]
name = "small"
params = "nsrt"

[sources.leg_length]
distribution = "uniform"
bound = 78.1e-6
[sources.homing]
distribution = "normal"
sigma = 20e-6
[sources.leg_length_per_pose]
distribution = "normal"
sigma = 10e-6

[evaluation]
poses = "offsets"
offsets = [[0, 0, 0, 0, 0, 0], [0.02, -0.01, 0.03, 0.01, -0.015, 0.02]]
vertex = [0.0, 0.0, 0.25]

[requirement]
vertex_position_um = 200.0
orientation_urad = 200.0
"""


def test_parser_defaults_are_the_studys():
    d = cli_sim.DEFAULTS
    assert d["draws"] == cs.DEFAULT_DRAWS and tuple(d["poses"]) == cs.DEFAULT_POSES
    assert tuple(d["noise_um"]) == cs.DEFAULT_NOISE_UM
    assert d["rotation_noise"] == cs.DEFAULT_ROTATION_NOISE_URAD_PER_UM
    assert d["elevation"] == cs.DEFAULT_ELEVATION_DEG and d["chunk_size"] == cs.DEFAULT_CHUNK


def test_simulate_writes_the_study(tmp_path, capsys):
    spec = tmp_path / "small.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    argv = ["calibrate", "--simulate", spec, "--draws", "3", "--poses", "12",
            "--noise-um", "0", "10", "--elevation", "none", "--chunk-size", "2", "--out",
            out, "--no-progress"]
    rc, text, err = run(argv, capsys)
    assert rc == 0, err
    assert "before p95" in text and "3 draws computed in 2 chunks" in text
    doc = json.loads((out / "calibration_study.json").read_text())
    assert [(r["poses"], r["noise_um"]) for r in doc["grid"]] == [(12, 0.0), (12, 10.0)]
    assert doc["elevation_deg"] is None and doc["draws"] == 3
    assert (out / "calibration_study.png").is_file()
    # --resume with the same settings computes nothing; the summary is the same bytes.
    first = (out / "calibration_study.json").read_bytes()
    rc, text, err = run(argv + ["--resume"], capsys)
    assert rc == 0 and "0 draws computed" in text
    assert (out / "calibration_study.json").read_bytes() == first


@pytest.mark.parametrize("extra, words", [
    (["--poses", "5"], ["--poses", ">= 7"]),
    (["--noise-um", "-3"], ["--noise-um"]),
    (["--elevation", "high"], ["--elevation high"]),
    (["--elevation", "120"], ["--elevation must be in [-90, 90] deg"]),
    (["--draws", "0"], ["--draws must be an integer >= 1"]),
    (["--jobs", "0"], ["--jobs"]),
    (["measured.csv"], ["not --simulate SPEC and MEASUREMENTS.csv"]),
])
def test_one_line_errors(tmp_path, capsys, extra, words):
    rc, _, err = run(["calibrate", "--simulate", "nsrt_tolerances", "--out",
                      tmp_path / "o", "--no-progress", *extra], capsys)
    one_line_error(rc, err, *words)


def test_missing_spec_is_one_line(tmp_path, capsys):
    rc, _, err = run(["calibrate", "--simulate", tmp_path / "none.toml", "--out",
                      tmp_path / "o"], capsys)
    one_line_error(rc, err, "none.toml")


def test_a_study_larger_than_the_memory_is_one_line(tmp_path, capsys, monkeypatch):
    """--draws 1e11 ended killed by the system: the table read back for the summaries
    (draws x grid points x evaluation poses rows) is checked against the free memory
    first; here 1 kB free, less than one draw's 64 corner rows of 8-byte values."""

    monkeypatch.setattr(cs.outputs, "available_memory_bytes", lambda: 1e3)
    rc, _, err = run(["calibrate", "--simulate", "nsrt_tolerances", "--draws", "1",
                      "--poses", "12", "--no-progress", "--out", tmp_path / "o"], capsys)
    one_line_error(rc, err, "--draws 1: the study's table alone needs", "lower --draws")
    assert not (tmp_path / "o" / "draws").exists()
