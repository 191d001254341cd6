"""Every command's user mistakes end in one ``nsrt-sim: error:`` line with exit code 2, and
no command reports a silently wrong result with exit code 0 (README, "Command line").

In-process ``nsrt_sim.cli.main`` (argparse's own errors are a ``SystemExit(2)`` there, so
:func:`run` turns them into the exit code they are).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from cli_checks import one_line_error, run

from nsrt_sim import cli, trajectory
from nsrt_sim.params import DEFAULT_PARAMS, ParameterError, load_params, tolerances
from nsrt_sim.params.tolerances import load_tolerances
from nsrt_sim.results import io as result_io
from nsrt_sim.studies.sizing import ratings as sizing
from nsrt_sim.trajectory import MotionError

ROOT = Path(__file__).resolve().parents[2]
PARAMS_TEXT = DEFAULT_PARAMS.read_text()
SPEC_TEXT = (ROOT / "models" / "nsrt_tolerances.toml").read_text()
TRACK = ["--ra", "24.422083", "--dec", "33.15976", "--start", "2026-10-15T18:08:22"]


def edited(tmp_path, name, text, old, new):
    assert old in text, old
    p = tmp_path / name
    p.write_text(text.replace(old, new, 1))
    return p


# --------------------------------------------------------------------------- 1: tracebacks

def test_montecarlo_draw_without_fk_solution_is_named(tmp_path, capsys):
    # Joint centres displaced by up to 3 m: the legs cannot be closed at the first draw.
    spec = edited(tmp_path, "fk.toml", SPEC_TEXT, "bound = 0.04e-3           # m, per "
                  "component, in B", "bound = 3.0")
    rc, _, err = run(["montecarlo", spec, "--draws", "10", "--no-plots", "--no-progress",
                      "--out", tmp_path / "mc"], capsys)
    one_line_error(rc, err, "fk.toml: draw 0 (seed 0)", "forward-kinematics")


@pytest.mark.parametrize("command", ["montecarlo", "sweep", "size"])
@pytest.mark.parametrize("address, words", [
    ("tls://head:8786", "needs TLS settings"),
    ("wss://head:8786", "needs TLS settings"),
    ("udp://head:8786", "unknown scheme udp://"),
])
def test_scheduler_schemes_we_cannot_serve(command, address, words, tmp_path, capsys):
    spec = ["nsrt_tolerances"] if command == "montecarlo" else []
    rc, _, err = run([command, *spec, "--scheduler", address, "--out", tmp_path / "o"],
                     capsys)
    one_line_error(rc, err, f"--scheduler {address}", words)
    assert not (tmp_path / "o").exists()  # refused before any work


def test_render_size_beyond_the_framebuffer(tmp_path, capsys):
    # 40000 px is beyond every GL implementation's renderbuffer limit (at most 32768).
    rc, _, err = run(["render", "--size", "40000x40000", "--no-progress", "-o",
                      tmp_path / "a.png"], capsys)
    one_line_error(rc, err, "--size 40000x40000", "smaller --size")
    assert not (tmp_path / "a.png").exists()


@pytest.mark.parametrize("start", ["9999-12-31T23:59:30", "0001-01-01T00:00:10"])
def test_sky_track_leaving_the_calendar(start, tmp_path, capsys):
    rc, _, err = run(["simulate", "--motion", "track", *TRACK[:4], "--start", start,
                      "--duration", "60", "--sample-rate", "1", "-o", tmp_path / "t.csv"],
                     capsys)
    one_line_error(rc, err, "leaves the calendar")


@pytest.mark.parametrize("content, words", [
    ("t_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n# café\n".encode("latin-1"),
     "line 2 is not UTF-8 (byte 0xe9)"),
    ("t_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n0,0,0,0,0,0,0\n".encode("utf-16"),
     "UTF-16"),
    (bytes(range(256)), "not a text file"),
])
def test_motion_file_not_utf8(content, words, tmp_path, capsys):
    f = tmp_path / "m.csv"
    f.write_bytes(content)
    rc, _, err = run(["simulate", "--motion-file", f, "-o", tmp_path / "o.csv"], capsys)
    one_line_error(rc, err, str(f), words)


# --------------------------------------------------------------------------- 2: wrong results

def _normal_tail(sigma):
    """P(X <= -1) for X ~ N(0, sigma^2), by the closed form Phi(-1/sigma)."""
    return 0.5 * math.erfc(1.0 / (sigma * math.sqrt(2.0)))


def with_source(tmp_path, name, source, body):
    """The shipped spec with the table ``[sources.SOURCE]`` replaced by ``body``."""
    i = SPEC_TEXT.index(f"[sources.{source}]")
    j = SPEC_TEXT.index("\n[", i)
    p = tmp_path / name
    p.write_text(SPEC_TEXT[:i] + f"[sources.{source}]\n{body}\n" + SPEC_TEXT[j:])
    return p


@pytest.mark.parametrize("source", ["platform_mass", "platform_inertia"])
def test_nonphysical_factor_distribution_is_refused(source, tmp_path):
    normal = 'distribution = "normal"\nsigma = {}'
    uniform = 'distribution = "uniform"\nbound = {}'
    # Phi(-1/0.1667) = 9.94e-10 <= 1e-9 is accepted; Phi(-1/0.1668) = 1.003e-9 is not.
    assert _normal_tail(0.1667) < 1e-9 < _normal_tail(0.1668)
    load_tolerances(with_source(tmp_path, "a.toml", source, normal.format(0.1667)))
    for sigma in (0.1668, 0.5):
        with pytest.raises(ParameterError, match=rf"\[sources\.{source}\.sigma\] .* "
                                                 rf"probability {_normal_tail(sigma):.3g} "):
            load_tolerances(with_source(tmp_path, "b.toml", source, normal.format(sigma)))
    # Uniform on [-b, b]: P(value <= -1) = (b - 1) / (2 b) for b > 1, zero for b <= 1.
    load_tolerances(with_source(tmp_path, "c.toml", source, uniform.format(1.0)))
    with pytest.raises(ParameterError, match=rf"\[sources\.{source}\.bound\] .* "
                                             rf"probability {0.5 / 3.0:.3g} .*bound <= 1"):
        load_tolerances(with_source(tmp_path, "d.toml", source, uniform.format(1.5)))


def test_nonphysical_probability_closed_forms():
    d = tolerances.Distribution
    assert tolerances.nonphysical_probability(d("normal", 0.5)) == _normal_tail(0.5)
    assert tolerances.nonphysical_probability(d("uniform", 1.0)) == 0.0
    assert tolerances.nonphysical_probability(d("uniform", 2.0)) == 0.25
    assert tolerances.nonphysical_probability(d("normal", 0.0)) == 0.0


def test_size_refuses_an_undersampled_move(tmp_path, capsys):
    rc, _, err = run(["size", "--motions", "move", "--sample-rate", "0.01", "--elevations",
                      "45", "--no-plots", "--no-progress", "--out", tmp_path / "s"], capsys)
    one_line_error(rc, err, "--sample-rate 0.01 Hz", "acceleration phase",
                   f"at least {trajectory.MIN_SAMPLES_PER_PHASE}", ">= 50 Hz")
    assert not (tmp_path / "s").exists()
    rc, _, err = run(["sweep", "--motion", "move", "--sample-rate", "1", "--elevations", "45",
                      "--no-plots", "--no-progress", "--out", tmp_path / "w"], capsys)
    one_line_error(rc, err, "--sample-rate 1 Hz", "acceleration phase")


def test_acceleration_phase_is_the_moves_own(nsrt):
    """The phase the check uses is the one the move has: count the samples of its first
    constant-acceleration run of the leg with the largest change (independent of the
    closed form v / a used by the check)."""
    sr = 1000.0
    m = trajectory.round_trip(nsrt, nsrt.workspace.high, sample_rate=sr, elevation=0.5)
    acc = trajectory.leg_accelerations(nsrt, m)
    j = int(np.argmax(np.abs(acc).max(0)))
    a = np.abs(acc[:, j])
    on = a > 0.5 * a.max()
    first = np.argmax(on)
    run_len = int(np.argmin(on[first:]))
    ta = trajectory.acceleration_phase(nsrt, "move")
    assert ta == pytest.approx(nsrt.max_leg_speed / nsrt.max_leg_acceleration, rel=1e-12)
    # The sampled run holds ta * sr samples, +-1 for where the lattice meets its ends.
    assert abs(run_len - ta * sr) <= 1
    # The default rates of the shipped set pass; the check's threshold is exact.
    trajectory.check_sampling(nsrt, "move", trajectory.MOVE_SAMPLE_RATE, "x")
    trajectory.check_sampling(nsrt, "move", trajectory.MIN_SAMPLES_PER_PHASE / ta, "x")
    with pytest.raises(MotionError, match="at least 20"):
        trajectory.check_sampling(nsrt, "move", 0.99 * trajectory.MIN_SAMPLES_PER_PHASE / ta,
                                  "x")


def test_track_ends_exactly_at_the_duration_or_is_refused(nsrt):
    m = trajectory.track(nsrt, math.radians(24.422083), math.radians(33.15976),
                         "2026-10-15T18:08:22", 60.0, 0.1)
    assert m.t[-1] == 60.0 and len(m) == 7
    # 0.3 s x 10 Hz = 3.0000000000000004: round-off, not a fraction of an interval.
    assert trajectory.track(nsrt, 0.42, 0.58, "2026-10-15T18:08:22", 0.3, 10.0).t[-1] == \
        pytest.approx(0.3, abs=1e-15)
    for dur, rate in ((60.0, 0.01), (60.5, 1.0)):
        with pytest.raises(MotionError, match="not a whole number of sample intervals"):
            trajectory.track(nsrt, 0.42, 0.58, "2026-10-15T18:08:22", dur, rate)


def test_size_with_overflowing_figures_names_the_quantity(tmp_path, capsys):
    p = edited(tmp_path, "v.toml", PARAMS_TEXT, "viscous = 1.0e-4 ", "viscous = 1.0e305 ")
    rc, out, err = run(["size", "--params", p, "--motions", "move", "--elevations", "45",
                        "--no-plots", "--no-progress", "--out", tmp_path / "s"], capsys)
    one_line_error(rc, err, "sizing: ", "(N m) is inf on actuator")
    assert "inf" not in out


# --------------------------------------------------------------------------- 3: signed lead

def test_sizing_is_mirror_symmetric_in_the_lead_sign():
    """Flipping the lead flips the motor's rotation and its ideal torque (same force): every
    figure of the sizing is the same (exactly: the same operations on negated operands)."""
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 2.0, 201)
    T, F, w = rng.normal(0, 0.3, (201, 6)), rng.normal(0, 2e3, (201, 6)), \
        rng.normal(0, 100, (201, 6))
    motor = load_params("nsrt").motor
    a = sizing.size_actuators(t, T, F, w, 0.005, 10.0, motor)
    b = sizing.size_actuators(t, -T, F, -w, -0.005, 10.0, motor)
    for k in ("peak_torque", "rms_torque", "max_speed_rpm", "peak_power",
              "backdrive_energy", "holding_torque"):
        np.testing.assert_allclose(getattr(b, k), getattr(a, k), rtol=1e-15, atol=0)
    np.testing.assert_array_equal(b.motor_torque, -a.motor_torque)
    with pytest.raises(sizing.SizingError, match="lead must be a finite nonzero number"):
        sizing.size_actuators(t, T, F, w, 0.0, 10.0, motor)


def test_size_takes_a_signed_screw_lead(tmp_path, capsys):
    p = edited(tmp_path, "neg.toml", PARAMS_TEXT, "screw_lead = 0.005 ", "screw_lead = -0.005")
    rc, out, err = run(["size", "--params", p, "--motions", "move", "--elevations", "45",
                        "--no-plots", "--no-progress", "--out", tmp_path / "s"], capsys)
    assert rc in (0, 1) and "Traceback" not in err, err
    summary = result_io.read_json(tmp_path / "s" / "size.json")
    peak = np.asarray(summary["worst"]["peak_torque"]["value"])
    assert np.all(np.isfinite(peak)) and np.all(peak > 0)


# --------------------------------------------------------------------------- 4: messages

def test_unknown_key_hint_names_the_known_key(tmp_path, capsys):
    p = edited(tmp_path, "s.toml", PARAMS_TEXT, "\nmax_leg_speed", "\nmax_leg_sped")
    with pytest.raises(ParameterError, match=r"\[stroke\.max_leg_sped\] unknown key .*"
                                             r"'max_leg_speed'.*; a misspelling of "
                                             r"'max_leg_speed'\?"):
        load_params(p)
    spec = edited(tmp_path, "t.toml", SPEC_TEXT, "per_leg = true", "per_legs = true")
    with pytest.raises(ParameterError, match=r"\[sources\.leg_length\.per_legs\] unknown key "
                                             r"\(known: \['bound', 'distribution', 'per_leg', "
                                             r"'sigma'\]\); a misspelling of 'per_leg'\?"):
        load_tolerances(spec)
    p = edited(tmp_path, "m.toml", PARAMS_TEXT, "\nrated_torque", "\nrated_torq")
    with pytest.raises(ParameterError, match=r"\[motor\.rated_torque\] is missing \(found "
                                             r"unknown key 'rated_torq': a misspelling"):
        load_params(p)


def test_toml_with_a_byte_order_mark(tmp_path):
    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf" + PARAMS_TEXT.encode())
    a, b = load_params(p), load_params(DEFAULT_PARAMS)
    assert a.name == b.name and np.array_equal(a.base_joints, b.base_joints)
    assert a.drive == b.drive and a.motor == b.motor
    s = tmp_path / "bom_spec.toml"
    s.write_bytes(b"\xef\xbb\xbf" + SPEC_TEXT.encode())
    assert load_tolerances(s).sources == load_tolerances("nsrt_tolerances").sources
    s.write_bytes(SPEC_TEXT.encode().replace(b"ESTIMATE", b"ESTIM\xe9", 1))
    with pytest.raises(ParameterError, match=r"not valid TOML: line \d+ is not UTF-8"):
        load_tolerances(s)


@pytest.mark.parametrize("value", ["0", "-5", "nan"])
def test_render_force_limit_must_be_positive(value, tmp_path, capsys):
    rc, _, err = run(["render", "--force-limit", value, "-o", tmp_path / "a.png"], capsys)
    one_line_error(rc, err, "argument --force-limit")
    assert "colour scale" not in err


def test_size_track_header_describes_the_track(tmp_path, capsys):
    rc, out, err = run(["size", "--motions", "track", *TRACK, "--duration", "60",
                        "--no-plots", "--no-progress", "--out", tmp_path / "s"], capsys)
    assert rc in (0, 1), err
    head = out.splitlines()[0]
    assert "track RA 24.4221 deg, Dec 33.1598 deg from 2026-10-15T18:08:22 for 60 s" in head
    assert "elevations" not in head


# --------------------------------------------------------------------------- 5: --drive

def test_cli_defaults_to_the_files_drive_table(tmp_path, capsys):
    cols = {}
    for name, extra in (("default", []), ("table", ["--drive", "table"]),
                        ("ignored", ["--drive", "ignored"])):
        f = tmp_path / f"{name}.csv"
        rc, out, err = run(["simulate", "--duration", "1", *extra, "-o", f], capsys)
        assert rc == 0, err
        cols[name] = result_io.read_csv_table(f)
    assert cols["default"].keys() == cols["table"].keys()
    for k in cols["default"]:
        np.testing.assert_array_equal(cols["default"][k], cols["table"][k])
    assert "motor_torque_1_N_m" in cols["default"] and "motor_torque_1_N_m" not in \
        cols["ignored"]
    # A set without a [drive] table: prismatic legs, as the file says.
    rc, out, err = run(["simulate", "--params", "tsai2000", "--duration", "1", "-o",
                        tmp_path / "tsai.csv"], capsys)
    assert rc == 0 and "motor_torque_1_N_m" not in result_io.read_csv_table(
        tmp_path / "tsai.csv"), err
    # model: the set as given has no suffix and is the committed model.
    rc, out, err = run(["model", "--out", tmp_path / "m"], capsys)
    assert rc == 0 and "drive table" in out, err
    assert (tmp_path / "m" / "nsrt_upu.xml").read_bytes() == \
        (ROOT / "models" / "nsrt_upu.xml").read_bytes()
    rc, out, err = run(["model", "--drive", "ignored", "--out", tmp_path / "m"], capsys)
    assert rc == 0 and (tmp_path / "m" / "nsrt_upu_prismatic.xml").is_file(), err


# --------------------------------------------------------------------------- 6: every command

#: Per command: the arguments before the bad input (small runs, so that a bad input found
#: late still ends quickly), the option naming the parameter file (montecarlo: the spec),
#: and an out-of-range number.
COMMANDS = {
    "validate": ([], "--params", ["--case", "no-such-case-xyz"], "--out"),
    "sweep": (["--elevations", "45", "--duration", "0.5", "--no-plots", "--no-progress"],
              "--params", ["--rating", "-1"], "--out"),
    "inspect": (["--duration", "0.5", "--no-forward", "--no-plots"], "--params",
                ["--duration", "-1"], "--out"),
    "render": (["--no-progress"], "--params", ["--fps", "0"], "-o"),
    "size": (["--motions", "move", "--elevations", "45", "--no-plots", "--no-progress"],
             "--params", ["--dwell", "-1"], "--out"),
    "accuracy": (["--motions", "move", "--elevations", "45", "--no-plots"], "--params",
                 ["--homing-pose", "0,0,nan,0,0,0"], "--out"),
    "montecarlo": (["--draws", "10", "--no-plots", "--no-progress"], None,
                   ["--draws", "0"], "--out"),
    "simulate": (["--duration", "0.5"], "--params", ["--sample-rate", "0"], "--out"),
    "model": ([], "--params", ["--variant", "upx"], "--out"),
    "wind": (["--cases", "operating", "--no-plots"], "--params",
             ["--mujoco-duration", "-1"], "--out"),
    "stiffness": (["--elevations", "5,45,90", "--hold", "locked", "--no-plots"], "--params",
                  ["--servo-frequency", "-1"], "--out"),
    "calibrate": (["--select-poses", "7"], "--params", ["--noise", "-1"], "--out"),
    "control": (["--motions", "move", "--variants", "exact", "--sensitivity", "none",
                 "--jobs", "1", "--no-plots", "--no-progress"], "--params",
                ["--budget", "-1"], "--out"),
}


def test_every_command_is_covered():
    """A command registered in nsrt_sim.cli.COMMANDS gets its row here."""
    assert set(COMMANDS) == {m.NAME for m in cli.COMMANDS}


def _bad_input(kind, tmp_path):
    """(argument list for the input file, words of the error) of one bad input."""
    if kind == "missing file":
        return tmp_path / "nope.toml", "not found"
    if kind == "malformed file":
        f = tmp_path / "bad.toml"
        f.write_text("[meta\nname = 1\n")
        return f, "not valid TOML"
    if kind == "non-UTF-8 file":
        f = tmp_path / "latin.toml"
        f.write_bytes(PARAMS_TEXT.encode().replace(b"ESTIMATE", b"ESTIM\xc9", 1))
        return f, "is not UTF-8"
    if kind == "folder":
        return tmp_path, ""
    raise AssertionError(kind)


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("kind", ["missing file", "malformed file", "non-UTF-8 file",
                                  "folder"])
def test_every_command_bad_input_file(command, kind, tmp_path, capsys):
    pre, opt, _, _ = COMMANDS[command]
    f, words = _bad_input(kind, tmp_path)
    argv = [command, f] if opt is None else [command, opt, f]
    rc, _, err = run([*argv, *pre], capsys)
    one_line_error(rc, err, words)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_out_of_range_number(command, tmp_path, capsys):
    pre, opt, bad, _ = COMMANDS[command]
    spec = ["nsrt_tolerances"] if opt is None else []
    rc, _, err = run([command, *spec, *pre, *bad, *(["--out", tmp_path / "o"]
                                                    if command != "render" else
                                                    ["-o", tmp_path / "o.png"])], capsys)
    one_line_error(rc, err)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_out_that_is_a_file(command, tmp_path, capsys):
    pre, opt, _, out = COMMANDS[command]
    spec = ["nsrt_tolerances"] if opt is None else []
    f = tmp_path / "a_file"
    f.write_text("keep me\n")
    target = f if out == "--out" else f / "x.png"
    rc, _, err = run([command, *spec, *pre, out, target], capsys)
    one_line_error(rc, err)
    assert f.read_text() == "keep me\n"


@pytest.mark.parametrize("command", ["sweep", "inspect", "render", "simulate"])
def test_every_motion_command_non_utf8_motion_file(command, tmp_path, capsys):
    pre, _, _, _ = COMMANDS[command]
    pre = [a for a in pre if a not in ("--duration", "0.5")]
    f = tmp_path / "m.csv"
    f.write_bytes("t_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n# é\n".encode("latin-1"))
    out = ["-o", tmp_path / "o.png"] if command == "render" else ["--out", tmp_path / "o"]
    rc, _, err = run([command, *pre, "--motion-file", f, *out], capsys)
    one_line_error(rc, err, "is not UTF-8")


def test_other_studies_refuse_an_undersampled_file_rate(tmp_path, capsys):
    # A file's own sample rate is held to the same rule: 5 Hz gives the 1 s acceleration
    # phases of the NSRT slew (rate / acc = 0.5 deg/s / 0.5 deg/s^2) 5 samples.
    p = edited(tmp_path, "low.toml", PARAMS_TEXT, "sample_rate = 100.0", "sample_rate = 5.0")
    rc, _, err = run(["accuracy", "--params", p, "--no-plots", "--out", tmp_path / "a"],
                     capsys)
    one_line_error(rc, err, "[default_motion.sample_rate] 5 Hz", "motion slew 5 samples")
    # The Monte-Carlo load study: 2 Hz on the 0.5 Hz sinusoid is 4 samples per period.
    spec = edited(tmp_path, "low_spec.toml", SPEC_TEXT, "sample_rate = 20.0", "sample_rate = 2.0")
    rc, _, err = run(["montecarlo", spec, "--draws", "5", "--out", tmp_path / "m"], capsys)
    one_line_error(rc, err, "[loads.sample_rate] 2 Hz", "4 samples per 2 s period")


def test_accuracy_with_a_lead_too_large_for_any_pose(tmp_path, capsys):
    # A 5 km lead turns the passive rotation into metres of leg-length error: no pose.
    p = edited(tmp_path, "lead.toml", PARAMS_TEXT, "screw_lead = 0.005 ", "screw_lead = 5000.0 ")
    rc, _, err = run(["accuracy", "--params", p, "--no-plots", "--out", tmp_path / "a"],
                     capsys)
    one_line_error(rc, err, "passive-rotation error of", "reach no pose", "screw_lead 5000")


def test_size_and_sweep_estimate_the_moves_before_building_them(nsrt, tmp_path, capsys):
    """The size estimate of a move is its duration at the leg limits (out and back), the
    duration the built move has (to the sample lattice, 1 / 100 Hz per part)."""
    from nsrt_sim.trajectory.sampling import move_durations

    (d,) = move_durations(nsrt, "move")
    m = trajectory.round_trip(nsrt, nsrt.workspace.high, elevation=0.5)
    assert 0.0 <= m.t[-1] - d <= 2 / trajectory.MOVE_SAMPLE_RATE
    rc, _, err = run(["size", "--motions", "move", "--sample-rate", "1e5", "--elevations",
                      "45", "--no-plots", "--no-progress", "--out", tmp_path / "s"], capsys)
    one_line_error(rc, err, f"motion move of {d:.4g} s at 100000 Hz", "give --force")
    rc, _, err = run(["sweep", "--motion", "corners", "--sample-rate", "1000", "--elevations",
                      "45", "--no-plots", "--no-progress", "--out", tmp_path / "w"], capsys)
    tour = sum(move_durations(nsrt, "corners"))
    one_line_error(rc, err, f"motion corners of {tour:.4g} s at 1000 Hz")
