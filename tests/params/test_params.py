"""Parameter loader: the shipped sets, derived geometry, and one bad-input test per rule.

Reference values come from the TOML text itself (parsed independently with tomllib), the
published Tsai (2000) numbers, and the frame definitions of docs/physics-notes.md.
"""

import hashlib
import json
import re
import tomllib

import numpy as np
import pytest
from numpy.testing import assert_allclose

from nsrt_sim.params import (
    DEFAULT_PARAMS,
    MAX_HOME_CONDITION,
    MODELS_DIR,
    ElevationMount,
    FixedMount,
    ParameterError,
    home_condition,
    load_params,
)

NSRT_TOML = MODELS_DIR / "nsrt.toml"
TSAI_TOML = MODELS_DIR / "tsai2000.toml"


# --------------------------------------------------------------------------- shipped sets

def test_both_shipped_sets_load():
    for path, mount in ((NSRT_TOML, ElevationMount), (TSAI_TOML, FixedMount)):
        p = load_params(path)
        assert isinstance(p.mount, mount)
        assert p.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
        json.dumps(p.to_dict())  # plain data, JSON-able
        assert not p.base_joints.flags.writeable
    assert load_params("nsrt").sha256 == load_params(NSRT_TOML).sha256
    assert load_params().source == str(DEFAULT_PARAMS)


def test_nsrt_joints_are_the_toml_circles():
    doc = tomllib.loads(NSRT_TOML.read_text())["geometry"]
    p = load_params(NSRT_TOML)
    for pts, r, ang in ((p.base_joints, doc["base_radius"], doc["base_angles_deg"]),
                        (p.platform_joints, doc["platform_radius"],
                         doc["platform_angles_deg"])):
        assert_allclose(np.hypot(pts[:, 0], pts[:, 1]), r, rtol=1e-15)
        assert_allclose(pts[:, 2], 0.0, atol=0)
        # Angle about z from x, compared on the unit circle (no +-180 deg wrap issue).
        a = np.deg2rad(ang)
        assert_allclose(pts[:, :2] / r, np.stack([np.cos(a), np.sin(a)], -1), atol=1e-15)


def test_tsai_set_is_the_published_one():
    # Tsai (2000), as given in models/tsai2000.toml.
    p = load_params(TSAI_TOML)
    assert_allclose(p.base_joints, [[-2.12, 1.374, 0], [-2.38, 1.224, 0], [-2.38, -1.224, 0],
                                    [-2.12, -1.374, 0], [0, -0.15, 0], [0, 0.15, 0]], atol=0)
    assert_allclose(p.platform_joints, [[0.17, 0.595, -0.4], [-0.6, 0.15, -0.4],
                                        [-0.6, -0.15, -0.4], [0.17, -0.595, -0.4],
                                        [0.43, -0.445, -0.4], [0.43, 0.445, -0.4]], atol=0)
    assert p.platform.mass == 1.5 and p.cylinder.mass == 0.1 and p.piston.mass == 0.1
    assert_allclose(p.platform.inertia, 0.08 * np.eye(3), atol=0)
    assert p.cylinder.inertia_normal == p.cylinder.inertia_axial == 1 / 160
    assert p.cylinder.com_offset == p.piston.com_offset == 0.5
    assert p.yoke.mass == 0
    assert_allclose(p.gravity_in_base(), [[0, 0, -9.80665]], atol=0)
    assert_allclose(p.home_position, [-1.5, 0, 1], atol=0)
    assert_allclose(p.home_rotation, np.eye(3), atol=0)


@pytest.mark.parametrize("path", [NSRT_TOML, TSAI_TOML])
def test_auto_axes_unit_horizontal_perpendicular_to_home_legs(path):
    p = load_params(path)
    legs_b = p.home_leg_vectors  # in B
    legs_p = legs_b @ p.home_rotation  # the same legs in P
    for ax, legs in ((p.base_axes, legs_b), (p.platform_axes, legs_p)):
        assert_allclose(np.linalg.norm(ax, axis=1), 1.0, atol=1e-15)
        assert_allclose(ax[:, 2], 0.0, atol=1e-15)  # horizontal: normal to z
        assert_allclose(np.sum(ax * legs, axis=1), 0.0, atol=1e-15)


@pytest.mark.parametrize("path", [NSRT_TOML, TSAI_TOML])
def test_stroke_is_home_plus_minus_half_range(path):
    p = load_params(path)
    hr = tomllib.loads(path.read_text())["stroke"]["half_range"]
    l0 = np.linalg.norm(p.home_position + p.platform_joints @ p.home_rotation.T
                        - p.base_joints, axis=1)
    assert_allclose(p.home_leg_lengths, l0, atol=1e-15)
    assert_allclose(p.leg_length_min, l0 - hr, atol=1e-15)
    assert_allclose(p.leg_length_max, l0 + hr, atol=1e-15)


def test_nsrt_mount_in_si_units_and_gravity_in_base():
    doc = tomllib.loads(NSRT_TOML.read_text())["mount"]
    m = load_params(NSRT_TOML).mount
    assert_allclose([m.elevation_min, m.elevation_max, m.elevation_rate_max,
                     m.elevation_acc_max],
                    np.deg2rad([doc["elevation_min_deg"], doc["elevation_max_deg"],
                                doc["elevation_rate_max_deg"], doc["elevation_acc_max_deg"]]),
                    rtol=1e-15)
    # g_B = components of world gravity (0, 0, -g) on the base axes at azimuth 0
    # (physics-notes section 1: x_B = (1,0,0), y_B = (0,-sin E, cos E), z_B = -(0,cos E,sin E)).
    E = np.linspace(0.1, 1.5, 7)
    g = np.array([0.0, 0.0, -m.gravity])
    axes = np.stack([np.broadcast_to([1.0, 0, 0], (7, 3)),
                     np.stack([0 * E, -np.sin(E), np.cos(E)], -1),
                     -np.stack([0 * E, np.cos(E), np.sin(E)], -1)], 1)  # (N, 3 axes, 3)
    assert_allclose(np.cross(axes[:, 2], axes[:, 0]), axes[:, 1], atol=1e-15)  # right-handed
    assert_allclose(load_params(NSRT_TOML).gravity_in_base(E), axes @ g, atol=1e-14)


def test_nsrt_site_azimuth_limits_and_focus_table():
    doc = tomllib.loads(NSRT_TOML.read_text())
    p = load_params(NSRT_TOML)
    assert_allclose([p.site.latitude, p.site.longitude],
                    np.deg2rad([doc["site"]["latitude_deg"], doc["site"]["longitude_deg"]]),
                    rtol=1e-15)
    assert p.site.height == doc["site"]["height_m"] and "approximate" in p.site.note
    assert_allclose([p.mount.azimuth_rate_max, p.mount.azimuth_acc_max],
                    np.deg2rad([doc["mount"]["azimuth_rate_max_deg"],
                                doc["mount"]["azimuth_acc_max_deg"]]), rtol=1e-15)
    assert p.focus_poly.shape == (0, 3) and not np.any(p.focus_az_sin)
    tsai = load_params("tsai2000")
    assert tsai.site is None


# --------------------------------------------------------------------------- bad input

def _write(tmp_path, src, old, new, count=1):
    text = src.read_text()
    assert text.count(old) >= 1, f"test setup: {old!r} not in {src.name}"
    path = tmp_path / f"bad_{src.stem}.toml"
    path.write_text(text.replace(old, new, count))
    return path


AXES_2 = "[" + ", ".join(["[0.0, 2.0, 0.0]"] * 6) + "]"
# The NSRT home legs in P (R = I at home): an axis along its leg is a U-joint singularity.
_LEGS = load_params(NSRT_TOML).home_leg_vectors
_LEGS = _LEGS / np.linalg.norm(_LEGS, axis=1, keepdims=True)
AXES_LEG = "[" + ", ".join(f"[{x!r}, {y!r}, {z!r}]" for x, y, z in _LEGS.tolist()) + "]"

BAD = [
    # (id, source file, old text, new text, key named, problem)
    ("missing key", NSRT_TOML, "mass = 550.0", "", "platform.mass", "is missing"),
    ("missing table", NSRT_TOML, "[yoke]", "[yolk]", "yoke", "is missing"),
    ("unknown key", NSRT_TOML, "mass = 550.0", "mass = 550.0\ncolour = 1", "platform.colour",
     "unknown key"),
    ("unknown top key", TSAI_TOML, "[meta]", "version = 2\n[meta]", "version", "unknown key"),
    ("wrong shape", NSRT_TOML, "com = [0.0, 0.0, 0.25]", "com = [0.0, 0.25]", "platform.com",
     "must have shape (3,), got shape (2,)"),
    ("wrong shape 6x3", TSAI_TOML, "[0.0, 0.15, 0.0],\n]", "]", "geometry.base_joints",
     "must have shape (6, 3)"),
    ("joints and circle", NSRT_TOML, "base_radius = 1.10",
     "base_radius = 1.10\nbase_joints = " + AXES_2, "geometry.base_joints",
     "give either base_joints (6x3 list, m) or base_radius and base_angles_deg, not both"),
    ("offset shape", NSRT_TOML, "orientation_rpy = [0.0, 0.0, 0.0]",
     "orientation_rpy = [0.0, 0.0, 0.0]\nleg_length_offset = [0.0, 0.0]",
     "home.leg_length_offset", "must have shape (6,)"),
    ("non-numeric", NSRT_TOML, "mass = 550.0", 'mass = "heavy"', "platform.mass",
     "must be a number"),
    ("non-numeric array", NSRT_TOML, "com = [0.0, 0.0, 0.25]", 'com = [0.0, "a", 0.25]',
     "platform.com", "must be a numeric array"),
    ("non-finite", NSRT_TOML, "mass = 550.0", "mass = nan", "platform.mass",
     "must be finite"),
    ("non-positive mass", NSRT_TOML, "mass = 16.0", "mass = 0.0", "cylinder.mass",
     "must be > 0"),
    ("negative yoke mass", NSRT_TOML, "mass = 1.0 ", "mass = -1.0 ", "yoke.mass",
     "must be >= 0"),
    ("massless yoke with inertia", NSRT_TOML, "mass = 1.0 ", "mass = 0.0 ", "yoke.mass",
     "massless yoke must have zero inertia"),
    ("non-symmetric inertia", NSRT_TOML, "[[230.0, 0.0, 0.0], [0.0, 230.0",
     "[[230.0, 5.0, 0.0], [0.0, 230.0", "platform.inertia", "must be symmetric"),
    ("non-positive-definite inertia", NSRT_TOML, "[0.0, 230.0, 0.0]", "[0.0, -230.0, 0.0]",
     "platform.inertia", "must be positive definite"),
    ("triangle inequality", NSRT_TOML, "[[230.0, 0.0, 0.0], [0.0, 230.0, 0.0], "
     "[0.0, 0.0, 420.0]]", "[[100.0, 0.0, 0.0], [0.0, 100.0, 0.0], [0.0, 0.0, 420.0]]",
     "platform.inertia", "violate the triangle inequality"),
    ("leg-body triangle inequality", NSRT_TOML, "inertia_axial = 0.004",
     "inertia_axial = 0.7", "piston.inertia_axial", "violates the triangle inequality"),
    ("non-positive leg inertia", NSRT_TOML, "inertia_normal = 0.55", "inertia_normal = 0.0",
     "cylinder.inertia_normal", "must be > 0"),
    ("coincident joints (circle)", NSRT_TOML, "[-10.0, 10.0, 110.0", "[-10.0, -10.0, 110.0",
     "geometry.base_angles_deg", "joints 1 and 2 coincide"),
    ("coincident joints (list)", TSAI_TOML, "[0.0, -0.15, 0.0], [0.0, 0.15, 0.0]",
     "[0.0, 0.15, 0.0], [0.0, 0.15, 0.0]", "geometry.base_joints", "joints 5 and 6 coincide"),
    ("home pose outside stroke", NSRT_TOML, "half_range = 0.10",
     "min_length = [1.3, 1.3, 1.3, 1.3, 1.3, 1.3]\nmax_length = [1.5, 1.5, 1.5, 1.5, 1.5, 1.5]",
     "home.position", "home pose is outside the stroke: leg 1"),
    ("inverted stroke", NSRT_TOML, "half_range = 0.10",
     "min_length = [1.1, 1.1, 1.1, 1.1, 1.3, 1.1]\nmax_length = [1.3, 1.3, 1.3, 1.3, 1.2, 1.3]",
     "stroke.max_length", "leg 5: max_length 1.2 m must exceed min_length 1.3 m"),
    ("non-positive stroke", NSRT_TOML, "half_range = 0.10", "half_range = 2.0",
     "stroke.half_range", "leg length limits must be > 0"),
    ("bad mount type", NSRT_TOML, 'type = "elevation"', 'type = "alt-az"', "mount.type",
     'must be "fixed" or "elevation"'),
    ("elevation limits", NSRT_TOML, "elevation_min_deg = 5.0", "elevation_min_deg = 95.0",
     "mount.elevation_max_deg", "need -90 <= elevation_min_deg < elevation_max_deg <= 90"),
    ("elevation rate", NSRT_TOML, "elevation_rate_max_deg = 0.5",
     "elevation_rate_max_deg = 0.0", "mount.elevation_rate_max_deg", "must be > 0"),
    ("default elevation outside limits", NSRT_TOML, "elevation_deg = 45.0",
     "elevation_deg = 2.0", "default_motion.elevation_deg", "outside the mount's elevation"),
    ("elevation on a fixed mount", TSAI_TOML, "sample_rate = 200.0",
     "sample_rate = 200.0\nelevation_deg = 45.0", "default_motion.elevation_deg",
     "a fixed mount has no elevation"),
    ("negative frequency", TSAI_TOML, "frequency = [0.477464829275686,",
     "frequency = [-1.0,", "default_motion.frequency", "frequencies must be >= 0"),
    ("non-unit axes", NSRT_TOML, 'base_joint_axes = "auto"', f"base_joint_axes = {AXES_2}",
     "geometry.base_joint_axes", "axes must be unit vectors"),
    ("axis along the leg", NSRT_TOML, 'platform_joint_axes = "auto"',
     f"platform_joint_axes = {AXES_LEG}", "geometry.platform_joint_axes",
     "U-joint singularity"),
    ("bad axes keyword", NSRT_TOML, 'base_joint_axes = "auto"', 'base_joint_axes = "automatic"',
     "geometry.base_joint_axes", 'must be "auto" or a 6x3 list'),
    ("not a table", NSRT_TOML, "[meta]\n", "meta = 5\n[meta_old]\n", "meta",
     "must be a table"),
    ("bad boolean", NSRT_TOML, "estimate = true", "estimate = 1", "meta.estimate",
     "must be true or false"),
    # A typo of a required key names the typo, not only the key it made missing.
    ("misspelt key", NSRT_TOML, "com = [0.0, 0.0, 0.25]", "comm = [0.0, 0.0, 0.25]",
     "platform.com", "found unknown key 'comm': a misspelling of 'com'?"),
    ("misspelt stroke", NSRT_TOML, "half_range = 0.10", "half_rang = 0.10",
     "stroke.half_range", "found unknown key 'half_rang'"),
    ("CoM beyond the leg", NSRT_TOML, "com_from_base_joint = 0.32",
     "com_from_base_joint = 3.2", "cylinder.com_from_base_joint",
     "beyond the longest leg"),
    ("site latitude", NSRT_TOML, "latitude_deg = 43.47", "latitude_deg = 143.47",
     "site.latitude_deg", "must be within -90..90 deg"),
    ("site missing height", NSRT_TOML, "height_m = 2080.0", "", "site.height_m",
     "is missing"),
    ("azimuth rate", NSRT_TOML, "azimuth_rate_max_deg = 1.0", "azimuth_rate_max_deg = 0",
     "mount.azimuth_rate_max_deg", "must be > 0"),
    ("focus polynomial", NSRT_TOML, "sin_coeff = [0.0, 0.0, 0.010]",
     "sin_coeff = [0.0, 0.0, 0.010]\npoly_coeff = [[0.0, 0.0]]", "focus_correction.poly_coeff",
     "must have shape (1, 3)"),
]


def test_neither_joints_nor_circle(tmp_path):
    text = NSRT_TOML.read_text()
    text = "\n".join(line for line in text.splitlines()
                     if not line.startswith(("platform_radius", "platform_angles_deg")))
    path = tmp_path / "p.toml"
    path.write_text(text)
    with pytest.raises(ParameterError, match=r"\[geometry.platform_joints\] is missing: "
                       r"give platform_joints \(6x3 list, m\) or platform_radius and "
                       "platform_angles_deg"):
        load_params(path)


def test_leg_length_offset_is_read(tmp_path):
    path = _write(tmp_path, NSRT_TOML, "orientation_rpy = [0.0, 0.0, 0.0]",
                  "orientation_rpy = [0.0, 0.0, 0.0]\n"
                  "leg_length_offset = [1e-5, 0.0, -2e-5, 0.0, 0.0, 3e-5]")
    p = load_params(path)
    assert p.leg_length_offset.tolist() == [1e-5, 0.0, -2e-5, 0.0, 0.0, 3e-5]
    assert not p.leg_length_offset.flags.writeable
    assert load_params(NSRT_TOML).leg_length_offset.tolist() == [0.0] * 6


@pytest.mark.parametrize("src, old, new, key, problem", [b[1:] for b in BAD],
                         ids=[b[0] for b in BAD])
def test_bad_input_names_file_key_and_problem(tmp_path, src, old, new, key, problem):
    path = _write(tmp_path, src, old, new)
    with pytest.raises(ParameterError) as exc:
        load_params(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}: "), msg
    assert f"[{key}]" in msg, msg
    assert problem in msg, msg


def test_bad_toml_syntax(tmp_path):
    path = _write(tmp_path, NSRT_TOML, "mass = 550.0", "mass = = 550.0")
    with pytest.raises(ParameterError, match=re.escape(f"{path}: not valid TOML") + ".*line"):
        load_params(path)


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.toml"
    with pytest.raises(ParameterError, match=re.escape(f"{path}: parameter file not found")):
        load_params(path)
    with pytest.raises(ParameterError, match="no_such_set: parameter file not found"):
        load_params("no_such_set")


def test_parameter_error_is_a_value_error():
    assert issubclass(ParameterError, ValueError)


# --------------------------------------------------------------------------- home singularity

_NSRT_GEO = ("platform_radius = 0.75", "platform_angles_deg = [-50.0, 50.0, 70.0, 170.0, "
             "190.0, 290.0]")
SINGULAR = [
    # Equal circles, platform turned 90 deg about z relative to the base (NSRT base angles
    # -10, 10, 110, ... + 90): a known architectural singularity of the 6-6 hexapod.
    ("turned 90 deg", "platform_radius = 1.10",
     "platform_angles_deg = [80.0, 100.0, 200.0, 220.0, 320.0, 340.0]", None),
    # Platform circle = base circle, home shifted sideways: all six legs parallel, so the
    # force columns s_i of J_p are equal (rank 1).
    ("legs parallel", "platform_radius = 1.10",
     "platform_angles_deg = [-10.0, 10.0, 110.0, 130.0, 230.0, 250.0]",
     ("position = [0.0, 0.0, 1.00]", "position = [0.2, 0.0, 1.00]")),
]


@pytest.mark.parametrize("radius, angles, home", [c[1:] for c in SINGULAR],
                         ids=[c[0] for c in SINGULAR])
def test_geometry_singular_at_home_is_rejected(tmp_path, radius, angles, home):
    text = NSRT_TOML.read_text()
    for old, new in ((_NSRT_GEO[0], radius), (_NSRT_GEO[1], angles)) + ((home,) if home
                                                                           else ()):
        assert text.count(old) == 1, f"test setup: {old!r}"
        text = text.replace(old, new)
    path = tmp_path / "singular.toml"
    path.write_text(text)
    with pytest.raises(ParameterError) as exc:
        load_params(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}: [geometry] the geometry is singular at the home pose"), msg
    for key in ("geometry.platform_radius", "geometry.platform_angles_deg",
                "geometry.base_radius", "geometry.base_angles_deg", "home.position"):
        assert key in msg, (key, msg)
    assert "above the limit 1e+08" in msg, msg


def test_home_condition_of_the_shipped_sets_and_its_definition():
    rng = np.random.default_rng(7)
    for path in (NSRT_TOML, TSAI_TOML):
        p = load_params(path)
        c = home_condition(p.base_joints, p.platform_joints, p.home_position, p.home_rotation)
        # Independent: J_p maps (v, w) to the leg rates ldot_i = s_i . (v + w x R a_i)
        # (physics-notes section 2); build it column by column from unit twists.
        Ra = p.platform_joints @ p.home_rotation.T
        s = p.home_leg_vectors / p.home_leg_lengths[:, None]
        J = np.empty((6, 6))
        for j, tw in enumerate(np.eye(6)):
            J[:, j] = np.sum(s * (tw[:3] + np.cross(tw[3:], Ra)), axis=1)
        assert_allclose(c, np.linalg.cond(J), rtol=1e-12)  # same SVD, round-off only
        assert 1 <= c < 10  # well-conditioned: far below the limit
        # A condition number does not depend on the order of the legs.
        k = rng.permutation(6)
        assert_allclose(home_condition(p.base_joints[k], p.platform_joints[k],
                                       p.home_position, p.home_rotation), c, rtol=1e-12)
    assert MAX_HOME_CONDITION == 1e8


def test_fixed_mount_accepts_zero_gravity_and_negative_axis_offset(tmp_path):
    # Documented as allowed (FixedMount / ElevationMount docstrings).
    text = TSAI_TOML.read_text()
    old = re.search(r"gravity_vector = \[[^\]]*\]", text).group(0)
    path = tmp_path / "zero_g.toml"
    path.write_text(text.replace(old, "gravity_vector = [0.0, 0.0, 0.0]"))
    assert_allclose(load_params(path).gravity_in_base(), [[0.0, 0.0, 0.0]], atol=0)
    path = _write(tmp_path, NSRT_TOML, "axis_offset = 11.0", "axis_offset = -2.0")
    assert load_params(path).mount.axis_offset == -2.0
