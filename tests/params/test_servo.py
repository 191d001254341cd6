"""The ``[servo]`` table (nsrt_sim/params/servo.py): parsed values against the TOML text
(read independently with tomllib), its absence, and one bad-input test per rule."""

import tomllib

import pytest

from nsrt_sim.params import MODELS_DIR, ParameterError, load_params
from nsrt_sim.params.servo import ServoSpec

NSRT_TOML = MODELS_DIR / "nsrt.toml"
TSAI_TOML = MODELS_DIR / "tsai2000.toml"


def test_the_shipped_table_is_read_as_written():
    raw = tomllib.loads(NSRT_TOML.read_text())["servo"]
    s = load_params("nsrt").servo
    assert s.rate == raw["rate"] and s.counts_per_rev == raw["counts_per_rev"]
    assert s.bandwidth == raw["bandwidth"] and s.damping_ratio == raw["damping_ratio"]
    assert s.integral == raw["integral"]
    assert s.friction_compensation is raw["friction_compensation"]
    assert s.kp is None and s.kv is None and s.linear_encoder_resolution is None
    assert s.period == 1.0 / raw["rate"]


def test_no_table_is_none():
    assert "servo" not in tomllib.loads(TSAI_TOML.read_text())
    assert load_params(TSAI_TOML).servo is None


def _servo_file(tmp_path, body):
    text = NSRT_TOML.read_text()
    start = text.index("[servo]\n")
    end = text.index("[stiffness]\n")
    path = tmp_path / "servo.toml"
    path.write_text(text[:start] + "[servo]\n" + body + "\n" + text[end:])
    return path


def test_explicit_gains_and_linear_encoder(tmp_path):
    s = load_params(_servo_file(tmp_path, "rate = 2000.0\nkp = 30.0\nkv = 0.5\n"
                                "linear_encoder_resolution = 1e-7\nintegral = 2.0\n"
                                "friction_compensation = true")).servo
    assert (s.rate, s.kp, s.kv, s.bandwidth) == (2000.0, 30.0, 0.5, None)
    assert s.linear_encoder_resolution == 1e-7 and s.counts_per_rev is None
    assert s.integral == 2.0 and s.friction_compensation is True


@pytest.mark.parametrize("body, key, problem", [
    ("counts_per_rev = 4096", "servo.rate", "is missing"),
    ("rate = 0.0", "servo.rate", "> 0"),
    ("rate = 1000.0\ncounts_per_rev = -1", "servo.counts_per_rev", "> 0"),
    ("rate = 1000.0\nbandwith = 20.0", "servo", "bandwith"),
    ("rate = 1000.0\nkp = 1.0", "servo.kv", "kp and kv go together"),
    ("rate = 1000.0\nkp = 1.0\nkv = 1.0\nbandwidth = 5.0", "servo.bandwidth",
     "exclude each other"),
    ("rate = 1000.0\ncounts_per_rev = 4096\nlinear_encoder_resolution = 1e-6",
     "servo.linear_encoder_resolution", "exclude each other"),
    ("rate = 1000.0\nintegral = -1.0", "servo.integral", ">= 0"),
    ("rate = 1000.0\nfriction_compensation = 1", "servo.friction_compensation",
     "true or false"),
])
def test_bad_keys_name_file_key_and_problem(tmp_path, body, key, problem):
    path = _servo_file(tmp_path, body)
    with pytest.raises(ParameterError) as exc:
        load_params(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}: ") and "\n" not in msg, msg
    assert f"[{key}" in msg and problem in msg, msg


def test_counts_per_rev_without_a_drive_table_loads(tmp_path):
    """The file may hold both (a set without [drive] keeps its [servo], as
    nsrt_sim.params.without_drive does); simulate refuses the motor encoder then
    (tests/multibody/test_digital.py::test_counts_per_rev_needs_a_drive_train)."""
    text = TSAI_TOML.read_text() + "\n[servo]\nrate = 1000.0\ncounts_per_rev = 4096\n"
    path = tmp_path / "tsai_servo.toml"
    path.write_text(text)
    assert load_params(path).servo.counts_per_rev == 4096


def test_spec_defaults():
    assert ServoSpec(rate=1e3).bandwidth == 20.0
    s = ServoSpec(rate=1e3, kp=0.5, kv=0.01)
    assert s.bandwidth is None and (s.kp, s.kv) == (0.5, 0.01)


@pytest.mark.parametrize("kw, what", [
    ({"rate": -1.0}, "servo rate must be a number > 0"),
    ({"rate": 1e3, "kp": 1.0}, "kp and kv go together"),
    ({"rate": 1e3, "kp": 1.0, "kv": 1.0, "bandwidth": 5.0}, "either bandwidth or kp and kv"),
    ({"rate": 1e3, "integral": float("nan")}, "servo integral"),
    ({"rate": 1e3, "friction_compensation": 1}, "friction_compensation must be True"),
])
def test_bad_spec_fields(kw, what):
    """Each bad field raises naming it (the defaults: bandwidth 20 Hz unless kp, kv)."""
    with pytest.raises(ValueError, match=what):
        ServoSpec(**kw)
