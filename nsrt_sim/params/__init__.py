"""Platform parameter sets: loading and validating ``models/*.toml`` (pure numpy).

One reader per TOML table (``_read_meta``, ``_read_joints`` ... ``_read_focus_correction``).

The TOML schema is documented inside the shipped files (``models/nsrt.toml``,
``models/tsai2000.toml``). Every error names the file, the key and the problem, and is a
:class:`ParameterError`. Loaded parameters are frozen dataclasses holding read-only arrays.

Besides the per-key checks, :func:`load_params` rejects a geometry that is singular at the
home pose: the condition number of the platform Jacobian J_p there (:func:`home_condition`)
must not exceed :data:`MAX_HOME_CONDITION` (1e8). Accepted on purpose: a fixed mount's
``gravity_vector = [0, 0, 0]`` (zero-g studies) and a negative elevation ``axis_offset``
(an axis in front of the base; see :class:`ElevationMount`).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from nsrt_sim.kinematics.rotations import rpy_to_matrix
from nsrt_sim.outputs import OutputError, check_safe_name
from nsrt_sim.params.drive_specs import MotorSpec, ScrewSpec, motor_from_table, screw_from_table
from nsrt_sim.params.errors import ParameterError
from nsrt_sim.params.keys import LOADER_SCHEMA
from nsrt_sim.params.servo import ServoSpec, servo_from_table
from nsrt_sim.params.stiffness import LegStiffness
from nsrt_sim.params.toml_table import TomlTable, parse_toml
from nsrt_sim.params.wind import (
    ADMITTANCES,
    SPECTRA,
    WindCase,
    WindCoefficients,
    WindSpec,
    flat_disc_coefficients,
    isa_density,
)
from nsrt_sim.params.workspace import (
    JointLimits,
    Workspace,
    joint_bends,
    joint_limits_from_table,
    workspace_from_table,
)


def _models_dir() -> Path:
    """The shipped parameter sets: the repository's top-level ``models/``, which an
    installed package carries as ``nsrt_sim/models`` (pyproject.toml maps it there)."""
    here = Path(__file__).resolve().parent.parent
    packaged = here / "models"
    return packaged if packaged.is_dir() else here.parent / "models"


#: Folder of the shipped parameter sets (and of the committed MJCF models).
MODELS_DIR = _models_dir()
#: The default parameter set.
DEFAULT_PARAMS = MODELS_DIR / "nsrt.toml"

#: Minimum distance (m) between two joint centres of the same circle.
MIN_JOINT_SEPARATION = 1e-3
#: Largest |cos| between a U-joint first axis and its home leg (U-joint singularity margin).
MAX_AXIS_LEG_COS = 0.95
#: Largest accepted 2-norm condition number of the platform Jacobian J_p at the home pose
#: (rows ``[s_i, (R a_i) x s_i]``, s_i the unit leg vectors, all in B; see
#: :func:`home_condition`). The shipped sets have 2.1 (nsrt) and 3.6 (tsai2000); a geometry
#: singular at home (all legs parallel; equal circles with the platform turned 90 deg) has
#: ~1e17-1e18, which is round-off of an exactly singular matrix. Above this the loader
#: raises :class:`ParameterError` instead of letting the engines fail later.
MAX_HOME_CONDITION = 1e8


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class RigidBody:
    """Mass properties of a rigid body.

    Attributes
    ----------
    mass : float, kg
    com : (3,) m, centre of mass in the body's reference frame
    inertia : (3, 3) kg m^2, about the centre of mass, body axes
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class LegBody:
    """An axisymmetric leg body (cylinder or piston).

    Attributes
    ----------
    mass : float, kg
    com_offset : float, m. Cylinder: e1, CoM at ``b_i + e1 s_i``. Piston: e2, CoM at
        ``a_i - e2 s_i`` (measured from the platform joint).
    inertia_normal : float, kg m^2, about the CoM, normal to the leg axis (I_n)
    inertia_axial : float, kg m^2, about the leg axis (I_a)
    """

    mass: float
    com_offset: float
    inertia_normal: float
    inertia_axial: float


@dataclass(frozen=True)
class FixedMount:
    """Base fixed in the world; gravity is a constant vector in base coordinates.

    Attributes
    ----------
    gravity : (3,) m/s^2, in B (TOML ``mount.gravity_vector``). Any finite vector is
        accepted, including ``[0, 0, 0]``: a zero-g study (inertial forces only), which is
        allowed on purpose and not an error.
    """

    gravity: np.ndarray
    type: str = field(default="fixed", init=False)


@dataclass(frozen=True)
class ElevationMount:
    """Base on the primary reflector, turning about the elevation (and azimuth) axis.

    Attributes
    ----------
    axis_offset : float, m. d_el: the elevation axis passes through (0, 0, d_el) in B
        (physics-notes section 1; z_B points from the base toward the primary). d_el > 0:
        the axis lies behind the primary, beyond the platform; d_el = 0: through the base
        joint circle's centre; d_el < 0: the axis lies in front of the base, on the side
        away from the primary (towards the sky along the boresight). Any finite value is
        accepted.
    elevation_min, elevation_max : float, rad
    elevation_rate_max : float, rad/s
    elevation_acc_max : float, rad/s^2
    gravity : float, m/s^2, magnitude (world gravity is (0, 0, -gravity))
    azimuth_rate_max : float, rad/s (TOML ``azimuth_rate_max_deg``; inf when not given)
    azimuth_acc_max : float, rad/s^2 (TOML ``azimuth_acc_max_deg``; inf when not given)
    """

    axis_offset: float
    elevation_min: float
    elevation_max: float
    elevation_rate_max: float
    elevation_acc_max: float
    gravity: float
    azimuth_rate_max: float = math.inf
    azimuth_acc_max: float = math.inf
    type: str = field(default="elevation", init=False)

    def gravity_in_base(self, elevation: np.ndarray) -> np.ndarray:
        """g_B = g (0, -cos E, sin E) at azimuth-independent elevation E (rad): (N,) -> (N, 3)."""
        e = np.asarray(elevation, dtype=float)
        return self.gravity * np.stack([np.zeros_like(e), -np.cos(e), np.sin(e)], -1)


@dataclass(frozen=True)
class Site:
    """Geodetic position of the telescope (TOML ``[site]``, WGS84).

    Attributes
    ----------
    latitude : float, rad, north positive
    longitude : float, rad, east positive
    height : float, m above the WGS84 ellipsoid
    note : str, where the numbers come from (e.g. "approximate")
    """

    latitude: float
    longitude: float
    height: float
    note: str = ""


@dataclass(frozen=True)
class SinusoidSpec:
    """Default multi-axis sinusoid (x, y, z in m; roll, pitch, yaw in rad)."""

    amplitude: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray
    duration: float
    sample_rate: float
    elevation: float | None  # rad, None for a fixed mount


@dataclass(frozen=True)
class DriveParams:
    """Screw drive train of every leg (docs/drivetrain-notes.md section 1), TOML ``[drive]``.

    A motor on the cylinder turns a screw through a gearbox; the screw's nut is fixed to the
    piston. The rotor's and the screw's masses and normal inertias are part of the
    cylinder's (``[cylinder]``); only their axial inertias are given here.

    Attributes
    ----------
    screw_lead : float, m per screw revolution, nonzero, signed: positive when a positive
        rotation of the screw relative to the nut (about +s) extends the leg
    gear_ratio : float, >= 1, motor revolutions per screw revolution (N)
    rotor_inertia : float, kg m^2, >= 0, about the leg axis: motor rotor with gear input (J_R)
    screw_inertia : float, kg m^2, >= 0, about the leg axis: gear output with screw (J_S)
    """

    screw_lead: float
    gear_ratio: float
    rotor_inertia: float
    screw_inertia: float


@dataclass(frozen=True)
class PlatformParams:
    """A validated 6-UPU platform description (SI units).

    Attributes
    ----------
    name, description : str
    source : str, the file it was loaded from
    sha256 : str, hash of the file's bytes
    estimate : bool, True if the numbers are estimates rather than published values
    base_joints : (6, 3) m, b_i in B
    platform_joints : (6, 3) m, a_i in P
    base_axes : (6, 3) unit, h1_i (first axis of the base U-joint) in B
    platform_axes : (6, 3) unit, h4_i (platform-side axis of the top U-joint) in P
    platform : RigidBody, platform with subreflector (com in P, inertia about the CoM);
        excludes the yokes
    cylinder, piston : LegBody
    yoke : RigidBody, one top-joint yoke fixed to the platform, CoM at the joint centre
        (com is zero), inertia about the joint centre in P axes
    home_position : (3,) m; home_rpy : (3,) rad; home_rotation : (3, 3) platform2base
    leg_length_min, leg_length_max : (6,) m, actuator stroke limits
    mount : FixedMount | ElevationMount
    default_motion : SinusoidSpec
    focus_sin, focus_cos : (3,) m, focus-correction coefficients of sin E and cos E
    focus_poly : (K, 3) m, coefficients of E^0 .. E^(K-1) (E in rad) added to the
        focus-correction position (K = 0: none); see :mod:`nsrt_sim.trajectory.focus`
    focus_az_sin, focus_az_cos : (3,) m, coefficients of sin A and cos A (A the mount's
        azimuth angle, physics-notes section 1) added to the focus-correction position
    site : Site or None, the telescope's geodetic position (TOML ``[site]``), needed by
        sky tracks (:func:`nsrt_sim.trajectory.track`)
    drive : DriveParams or None, the legs' screw drive train (TOML ``[drive]``); None: ideal
        prismatic force actuators (see :func:`without_drive`)
    motor : MotorSpec or None, motor limits and drive-train losses (TOML ``[motor]``, see
        :mod:`nsrt_sim.studies.sizing.ratings`), for sizing and the digital servo's plant
        (:mod:`nsrt_sim.multibody.digital`: peak torque, friction, efficiencies)
    screw : ScrewSpec or None, screw buckling data (TOML ``[screw]``), for sizing and for
        the shaft's part of the leg stiffness
    stiffness : LegStiffness or None, the legs' axial stiffness (TOML ``[stiffness]`` with
        the shaft data of ``[screw]``, :mod:`nsrt_sim.params.stiffness`); None: rigid legs (see
        :func:`without_stiffness`)
    max_leg_speed : float or None, m/s, leg-rate limit (``[stroke]``) for move profiles and
        sizing; motion constructors do not reject faster motions, sizing reports them
    max_leg_acceleration : float or None, m/s^2, the same for the leg acceleration
    workspace : Workspace or None, pose ranges about home and the subreflector vertex
        (TOML ``[workspace]``, :mod:`nsrt_sim.params.workspace`)
    joint_limits : JointLimits or None, largest U-joint bends (TOML ``[joint_limits]``),
        checked by the motion constructors like the stroke
    wind : WindSpec or None, the wind model and its load cases (TOML ``[wind]``,
        :mod:`nsrt_sim.loads`; docs/physics-notes.md section 11)
    servo : ServoSpec or None, the digital leg servo (TOML ``[servo]``,
        :mod:`nsrt_sim.params.servo`); None: the forward simulation's continuous PD
    """

    name: str
    description: str
    source: str
    sha256: str
    estimate: bool
    base_joints: np.ndarray
    platform_joints: np.ndarray
    base_axes: np.ndarray
    platform_axes: np.ndarray
    platform: RigidBody
    cylinder: LegBody
    piston: LegBody
    yoke: RigidBody
    home_position: np.ndarray
    home_rpy: np.ndarray
    home_rotation: np.ndarray
    leg_length_min: np.ndarray
    leg_length_max: np.ndarray
    mount: FixedMount | ElevationMount
    default_motion: SinusoidSpec
    focus_sin: np.ndarray
    focus_cos: np.ndarray
    focus_poly: np.ndarray = field(default_factory=lambda: _ro(np.zeros((0, 3))))
    focus_az_sin: np.ndarray = field(default_factory=lambda: _ro(np.zeros(3)))
    focus_az_cos: np.ndarray = field(default_factory=lambda: _ro(np.zeros(3)))
    site: Site | None = None
    drive: DriveParams | None = None
    motor: MotorSpec | None = None
    screw: ScrewSpec | None = None
    max_leg_speed: float | None = None
    max_leg_acceleration: float | None = None
    workspace: Workspace | None = None
    joint_limits: JointLimits | None = None
    stiffness: LegStiffness | None = None
    wind: WindSpec | None = None
    servo: ServoSpec | None = None

    @property
    def fixed_mount(self) -> bool:
        """True for a fixed base (:class:`FixedMount`), False for an :class:`ElevationMount`.

        The one test of the mount type: code outside this module branches on this.
        """
        return isinstance(self.mount, FixedMount)

    @property
    def home_leg_vectors(self) -> np.ndarray:
        """(6, 3) m, d_i = p + R a_i - b_i at home, in B."""
        return (self.home_position + self.platform_joints @ self.home_rotation.T
                - self.base_joints)

    @property
    def home_leg_lengths(self) -> np.ndarray:
        """(6,) m, leg lengths at the home pose."""
        return np.linalg.norm(self.home_leg_vectors, axis=1)

    def gravity_in_base(self, elevation: np.ndarray | float | None = None) -> np.ndarray:
        """Gravity (m/s^2) in base coordinates: (N,) elevations (rad) -> (N, 3).

        For a fixed mount the elevation is ignored and may be None.
        """
        if self.fixed_mount:
            n = 1 if elevation is None else np.size(elevation)
            return np.broadcast_to(self.mount.gravity, (n, 3)).copy()
        if elevation is None:
            raise ValueError("an elevation mount needs an elevation angle")
        return self.mount.gravity_in_base(np.atleast_1d(elevation))

    def to_dict(self) -> dict[str, Any]:
        """Resolved parameters as plain JSON-able data (SI units, radians)."""

        def conv(x: Any) -> Any:
            if isinstance(x, np.ndarray):
                return x.tolist()
            if hasattr(x, "__dataclass_fields__"):
                return {k: conv(getattr(x, k)) for k in x.__dataclass_fields__}
            if isinstance(x, tuple):  # e.g. the wind cases
                return [conv(v) for v in x]
            return x

        return conv(self)


def without_drive(params: PlatformParams) -> PlatformParams:
    """The same set with the drive table ignored: ideal prismatic force actuators.

    Parameters
    ----------
    params : PlatformParams

    Returns
    -------
    PlatformParams, equal to ``params`` except ``drive`` is None (same name, source, hash)
    """
    return replace(params, drive=None)


def without_stiffness(params: PlatformParams) -> PlatformParams:
    """The same set with the stiffness table ignored: rigid legs.

    Parameters
    ----------
    params : PlatformParams

    Returns
    -------
    PlatformParams, equal to ``params`` except ``stiffness`` is None (same name, source, hash)
    """
    return replace(params, stiffness=None)


# --------------------------------------------------------------------------- loading

def _check_inertia(r: TomlTable, key: str, inertia: np.ndarray, allow_zero: bool = False) -> None:
    if not np.allclose(inertia, inertia.T, rtol=1e-9, atol=1e-12 * max(1.0, abs(inertia).max())):
        raise r.err(key, "inertia tensor must be symmetric")
    if allow_zero and not np.any(inertia):
        return
    ev = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    if ev[0] <= 0:
        raise r.err(key, f"inertia tensor must be positive definite (eigenvalues {ev})")
    tol = 1e-9 * ev.sum()
    if ev[2] > ev[0] + ev[1] + tol:
        raise r.err(key, f"principal moments {ev} violate the triangle inequality "
                         "(I3 <= I1 + I2)")


def _leg_body(r: TomlTable, offset_key: str, max_leg: float) -> LegBody:
    body = LegBody(
        mass=r.number("mass", above=0.0),
        com_offset=r.number(offset_key, at_least=0.0),
        inertia_normal=r.number("inertia_normal", above=0.0),
        inertia_axial=r.number("inertia_axial", above=0.0),
    )
    if body.com_offset > max_leg:
        raise r.err(offset_key, f"{body.com_offset:.6g} m puts the centre of mass beyond the "
                    f"longest leg ({max_leg:.6g} m): it is measured from the leg's own joint")
    # Axisymmetric principal moments (I_n, I_n, I_a): triangle inequality I_a <= 2 I_n.
    if body.inertia_axial > 2.0 * body.inertia_normal * (1 + 1e-12):
        raise r.err("inertia_axial", f"{body.inertia_axial} > 2 * inertia_normal "
                    f"({body.inertia_normal}) violates the triangle inequality")
    r.check_unknown()
    return body


def _drive(r: TomlTable | None) -> DriveParams | None:
    """The optional ``[drive]`` table (:class:`DriveParams`); None when absent."""
    if r is None:
        return None
    lead = r.number("screw_lead")
    if lead == 0.0:
        raise r.err("screw_lead", "must be nonzero (m per screw revolution, signed)")
    ratio = r.number("gear_ratio")
    if ratio < 1.0:
        raise r.err("gear_ratio", f"must be >= 1 (motor turns per screw turn), got {ratio}")
    drive = DriveParams(screw_lead=lead, gear_ratio=ratio,
                        rotor_inertia=r.number("rotor_inertia", at_least=0.0),
                        screw_inertia=r.number("screw_inertia", at_least=0.0))
    r.check_unknown()
    return drive


def _circle(r: TomlTable, radius_key: str, angles_key: str) -> np.ndarray:
    radius = r.number(radius_key, above=0.0)
    ang = np.deg2rad(r.array(angles_key, (6,)))
    return np.stack([radius * np.cos(ang), radius * np.sin(ang), np.zeros(6)], -1)


def _auto_axes(legs: np.ndarray) -> np.ndarray:
    """Axes normal to z and to each leg direction (rows of ``legs``)."""
    ax = np.cross(np.array([0.0, 0.0, 1.0]), legs)
    n = np.linalg.norm(ax, axis=1, keepdims=True)
    if np.any(n < 1e-9):
        raise ValueError("a home leg is parallel to z: give the U-joint axes explicitly")
    return ax / n


def _axes(r: TomlTable, key: str, home_legs_local: np.ndarray) -> np.ndarray:
    v = r.raw(key, "auto")
    if isinstance(v, str):
        if v != "auto":
            raise r.err(key, f"must be \"auto\" or a 6x3 list of unit vectors, got {v!r}")
        try:
            return _auto_axes(home_legs_local)
        except ValueError as e:
            raise r.err(key, str(e)) from None
    ax = r.array(key, (6, 3))
    n = np.linalg.norm(ax, axis=1)
    if np.any(np.abs(n - 1.0) > 1e-6):
        raise r.err(key, f"axes must be unit vectors (norms {np.round(n, 9).tolist()})")
    ax = ax / n[:, None]
    s = home_legs_local / np.linalg.norm(home_legs_local, axis=1, keepdims=True)
    c = np.abs(np.sum(ax * s, axis=1))
    if np.any(c > MAX_AXIS_LEG_COS):
        i = int(np.argmax(c))
        ang = math.degrees(math.acos(min(float(c[i]), 1.0)))  # |cos| may round above 1
        raise r.err(key, f"axis of leg {i + 1} is within {ang:.1f} deg "
                         "of the home leg direction (U-joint singularity)")
    return ax


def _check_separation(r: TomlTable, key: str, pts: np.ndarray) -> None:
    d = np.linalg.norm(pts[:, None] - pts[None], axis=-1) + np.eye(6) * 1e9
    i, j = np.unravel_index(np.argmin(d), d.shape)
    if d[i, j] < MIN_JOINT_SEPARATION:
        raise r.err(key, f"joints {i + 1} and {j + 1} coincide (distance {d[i, j]:.3g} m)")


def home_condition(base_joints: np.ndarray, platform_joints: np.ndarray,
                   position: np.ndarray, rotation: np.ndarray) -> float:
    """2-norm condition number of the platform Jacobian J_p at one pose (plain numpy).

    Parameters
    ----------
    base_joints : (6, 3) m, b_i in B
    platform_joints : (6, 3) m, a_i in P
    position : (3,) m, platform origin in B
    rotation : (3, 3) platform2base

    Returns
    -------
    float
        ``sigma_max / sigma_min`` of the (6, 6) matrix with rows ``[s_i, (R a_i) x s_i]``
        (s_i the unit leg vectors in B), which maps the platform twist (v, w) to the leg
        rates; ``inf`` if it is exactly singular.
    """
    Ra = platform_joints @ rotation.T
    d = position + Ra - base_joints
    s = d / np.linalg.norm(d, axis=1, keepdims=True)
    sv = np.linalg.svd(np.hstack([s, np.cross(Ra, s)]), compute_uv=False)
    return float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf


def shipped_path(path: str | Path) -> Path:
    """``path``, or the shipped file ``models/NAME.toml`` when ``path`` is a bare name
    (no suffix) that names no file here (``"nsrt"``, ``"nsrt_tolerances"``)."""
    p = Path(path)
    if not p.exists() and not p.suffix and (MODELS_DIR / f"{p.name}.toml").exists():
        return MODELS_DIR / f"{p.name}.toml"
    return p


def load_params(path: str | Path = DEFAULT_PARAMS) -> PlatformParams:
    """Load and validate a platform parameter file.

    Parameters
    ----------
    path : str or Path
        A TOML file, or the bare name of a shipped set (``"nsrt"``, ``"tsai2000"``).

    Returns
    -------
    PlatformParams

    Raises
    ------
    ParameterError
        Naming the file, the key and the problem.
    """
    p = shipped_path(path)
    if p.is_dir():
        raise ParameterError(f"{path}: is a folder, not a parameter file (give a .toml file "
                             "or a shipped set name)")
    if not p.is_file():
        raise ParameterError(f"{path}: parameter file not found")
    data = p.read_bytes()
    doc = parse_toml(data, str(p))
    return _from_document(doc, str(p), hashlib.sha256(data).hexdigest())


def _from_document(doc: dict[str, Any], path: str, sha: str) -> PlatformParams:
    """Read the tables in a fixed order (the first bad key is the one reported)."""
    top = TomlTable(path, doc, "", LOADER_SCHEMA)
    name, description, estimate = _read_meta(top.sub("meta"))
    geo = top.sub("geometry")
    b, a = _read_joints(geo)
    home = top.sub("home")
    p0, rpy0, R0 = _read_home(home, geo, b, a)
    legs = p0 + a @ R0.T - b  # home leg vectors in B
    h1, h4 = _read_axes(geo, legs, R0)
    lmin, lmax, vmax, amax = _read_stroke(top.sub("stroke"), home,
                                          np.linalg.norm(legs, axis=1))
    platform = _read_platform(top.sub("platform"))
    cyl = _leg_body(top.sub("cylinder"), "com_from_base_joint", float(lmax.max()))
    pis = _leg_body(top.sub("piston"), "com_from_platform_joint", float(lmax.max()))
    yoke = _read_yoke(top.sub("yoke"))
    mount = _read_mount(top.sub("mount"))
    default_motion = _read_default_motion(top.sub("default_motion"), mount)
    fs, fcos, fpoly, faz_s, faz_c = _read_focus_correction(
        top.sub("focus_correction", required=False))
    site = _read_site(top.sub("site", required=False))
    if site is not None and isinstance(mount, FixedMount):
        raise top.err("site", "a fixed mount does not track the sky: give no [site]")
    drive = _drive(top.sub("drive", required=False))
    motor = motor_from_table(top.raw("motor"), path) if top.has("motor") else None
    screw = screw_from_table(top.raw("screw"), path) if top.has("screw") else None
    if screw is not None:
        _check_screw_length(path, screw, lmin)
    stiffness = _read_stiffness(top.sub("stiffness", required=False), screw)
    limits = (joint_limits_from_table(top.raw("joint_limits"), path)
              if top.has("joint_limits") else None)
    workspace = (workspace_from_table(top.raw("workspace"), path)
                 if top.has("workspace") else None)
    if workspace is not None:
        _check_workspace(path, workspace, b, a, p0, rpy0, R0, lmin, lmax, limits)
    wind = _read_wind(top.sub("wind", required=False), mount, site)
    servo = servo_from_table(top.raw("servo"), path) if top.has("servo") else None
    top.check_unknown()
    return PlatformParams(
        name=name, description=description, source=path, sha256=sha, estimate=estimate,
        base_joints=_ro(b), platform_joints=_ro(a), base_axes=_ro(h1), platform_axes=_ro(h4),
        platform=RigidBody(platform.mass, _ro(platform.com), _ro(platform.inertia)),
        cylinder=cyl, piston=pis,
        yoke=RigidBody(yoke.mass, _ro(yoke.com), _ro(yoke.inertia)),
        home_position=_ro(p0), home_rpy=_ro(rpy0), home_rotation=_ro(R0),
        leg_length_min=_ro(lmin), leg_length_max=_ro(lmax), mount=mount,
        default_motion=default_motion, focus_sin=_ro(fs), focus_cos=_ro(fcos),
        focus_poly=_ro(fpoly), focus_az_sin=_ro(faz_s), focus_az_cos=_ro(faz_c), site=site,
        drive=drive, motor=motor, screw=screw, max_leg_speed=vmax, max_leg_acceleration=amax,
        workspace=workspace, joint_limits=limits, stiffness=stiffness, wind=wind,
        servo=servo,
    )


def _read_stiffness(r: TomlTable | None, screw: ScrewSpec | None) -> LegStiffness | None:
    """[stiffness] (optional): the legs' axial stiffnesses in series (N/m, each > 0;
    ``tube`` omitted: rigid) and the axial ``damping`` (N s/m, >= 0, default 0); the shaft
    (E, d_root, L(l)) comes from ``[screw]``, which must be given (its unsupported length is
    checked > 0 over the stroke by :func:`_check_screw_length`). None when absent."""
    if r is None:
        return None
    parts = {k: r.number(k, above=0.0)
             for k in ("nut", "support_bearing", "base_joint", "top_joint")}
    tube = r.number("tube", above=0.0) if r.has("tube") else math.inf
    damping = r.number("damping", 0.0, at_least=0.0)
    r.check_unknown()
    if screw is None:
        raise ParameterError(f"{r.path}: [stiffness] needs the [screw] table (root_diameter, "
                             "youngs_modulus, unsupported length) for the screw shaft's "
                             "stiffness")
    return LegStiffness(**parts, youngs_modulus=screw.youngs_modulus,
                        root_diameter=screw.root_diameter, length_factor=screw.length_factor,
                        length_offset=screw.length_offset, tube=tube, damping=damping)


def _check_screw_length(path: str, screw: ScrewSpec, lmin: np.ndarray) -> None:
    """The unsupported screw length must be > 0 over the stroke (it grows with l)."""
    L = screw.unsupported_length(lmin)
    if screw.length_factor < 0 or np.any(L <= 0):
        raise ParameterError(
            f"{path}: [screw.unsupported_length_offset] the unsupported length "
            f"{screw.length_factor:g} * l + {screw.length_offset:g} m must be > 0 and grow "
            f"with the leg length over the stroke (it is {L.min():.6g} m at the shortest "
            f"leg, {lmin.min():.6g} m)")


def _check_workspace(path: str, ws: Workspace, b: np.ndarray, a: np.ndarray,
                     p0: np.ndarray, rpy0: np.ndarray, R0: np.ndarray, lmin: np.ndarray,
                     lmax: np.ndarray, limits: JointLimits | None) -> None:
    """Every workspace corner within the stroke (and the U-joint limits, if given)."""
    corners = ws.corners()
    pos = p0 + corners[:, :3]
    R = np.stack([rpy_to_matrix(rpy0 + c[3:]) for c in corners])
    d = pos[:, None, :] + np.einsum("nij,kj->nki", R, a) - b
    ln = np.linalg.norm(d, axis=-1)
    bad = (ln < lmin - 1e-9) | (ln > lmax + 1e-9)
    if np.any(bad):
        k, i = np.argwhere(bad)[0]
        raise ParameterError(f"{path}: [workspace] corner {Workspace.corner_label(corners[k])}"
                             f" leaves the stroke: leg {i + 1} length {ln[k, i]:.6g} m not "
                             f"in [{lmin[i]:.6g}, {lmax[i]:.6g}] m")
    if limits is None:
        return
    for bend, lim, key in zip(joint_bends(b, a, p0, R0, pos, R),
                              (limits.base_max, limits.platform_max),
                              ("base_max_deg", "platform_max_deg"), strict=True):
        if np.any(bend > lim + 1e-12):
            k, i = np.unravel_index(int(np.argmax(bend)), bend.shape)
            raise ParameterError(f"{path}: [workspace] corner "
                                 f"{Workspace.corner_label(corners[k])} bends U-joint "
                                 f"{i + 1} by {math.degrees(bend[k, i]):.4g} deg, beyond "
                                 f"joint_limits.{key} = {math.degrees(lim):.4g} deg")


def _read_meta(meta: TomlTable) -> tuple[str, str, bool]:
    """[meta]: name, description, estimate."""
    name = meta.string("name")
    try:  # the name becomes part of output file names
        check_safe_name(name, "name")
    except OutputError as e:
        raise meta.err("name", str(e)) from None
    description = meta.string("description", "")
    estimate = meta.boolean("estimate", False)
    meta.check_unknown()
    return name, description, estimate


def _read_joints(geo: TomlTable) -> tuple[np.ndarray, np.ndarray]:
    """[geometry] joint centres: (6, 3) m b_i in B and a_i in P (lists or circles)."""
    if geo.has("base_joints"):
        b = geo.array("base_joints", (6, 3))
    else:
        b = _circle(geo, "base_radius", "base_angles_deg")
    if geo.has("platform_joints"):
        a = geo.array("platform_joints", (6, 3))
    else:
        a = _circle(geo, "platform_radius", "platform_angles_deg")
    _check_separation(geo, "base_joints" if geo.has("base_joints") else "base_angles_deg", b)
    _check_separation(geo, "platform_joints" if geo.has("platform_joints")
                      else "platform_angles_deg", a)
    return b, a


def _read_home(home: TomlTable, geo: TomlTable, b: np.ndarray,
               a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """[home]: position (3,) m, orientation (3,) rad and (3, 3) platform2base; the home
    legs must have a length and J_p must be well conditioned there (:func:`home_condition`)."""
    p0 = home.array("position", (3,))
    rpy0 = home.array("orientation_rpy", (3,))
    R0 = rpy_to_matrix(rpy0)
    home.check_unknown()
    l0 = np.linalg.norm(p0 + a @ R0.T - b, axis=1)
    if np.any(l0 < 1e-6):
        raise home.err("position", f"home leg {int(np.argmin(l0)) + 1} has zero length")
    cond = home_condition(b, a, p0, R0)
    if not cond <= MAX_HOME_CONDITION:
        keys = [k for k in ("base_joints", "base_radius", "base_angles_deg", "platform_joints",
                            "platform_radius", "platform_angles_deg") if geo.has(k)]
        raise ParameterError(
            f"{home.path}: [geometry] the geometry is singular at the home pose: condition "
            f"number of the platform Jacobian J_p (rows [s_i, (R a_i) x s_i]) is {cond:.3g}, "
            f"above the limit {MAX_HOME_CONDITION:.0e}; check "
            + ", ".join(f"geometry.{k}" for k in keys)
            + " and home.position, home.orientation_rpy (e.g. all legs parallel, or equal "
            "joint circles with the platform turned 90 deg)")
    return p0, rpy0, R0


def _read_axes(geo: TomlTable, legs: np.ndarray, R0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """[geometry] U-joint axes: h1 (6, 3) in B and h4 (6, 3) in P, unit."""
    h1 = _axes(geo, "base_joint_axes", legs)
    h4 = _axes(geo, "platform_joint_axes", legs @ R0)  # home legs in platform coordinates
    geo.check_unknown()
    return h1, h4


def _read_stroke(st: TomlTable, home: TomlTable, l0: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, float | None, float | None]:
    """[stroke]: (6,) m leg length limits, which must contain the home lengths ``l0``, and
    the optional leg-speed (m/s) and leg-acceleration (m/s^2) limits (None if absent)."""
    if not (st.has("half_range") or st.has("min_length") or st.has("max_length")):
        raise st.err("half_range", "is missing: give half_range, or min_length and max_length"
                     + st.hint("half_range"))
    if st.has("half_range"):
        hr = st.number("half_range", above=0.0)
        lmin, lmax = l0 - hr, l0 + hr
    else:
        lmin = st.array("min_length", (6,))
        lmax = st.array("max_length", (6,))
    vmax = st.number("max_leg_speed", above=0.0) if st.has("max_leg_speed") else None
    amax = (st.number("max_leg_acceleration", above=0.0)
            if st.has("max_leg_acceleration") else None)
    st.check_unknown()
    if np.any(lmin <= 0):
        raise st.err("half_range" if st.has("half_range") else "min_length",
                     "leg length limits must be > 0")
    if np.any(lmin >= lmax):
        i = int(np.argmax(lmin >= lmax))
        raise st.err("max_length", f"leg {i + 1}: max_length {lmax[i]:.6g} m must exceed "
                     f"min_length {lmin[i]:.6g} m")
    bad = np.flatnonzero((l0 < lmin) | (l0 > lmax))
    if bad.size:
        i = bad[0]
        raise home.err("position", f"home pose is outside the stroke: leg {i + 1} length "
                       f"{l0[i]:.6g} m not in [{lmin[i]:.6g}, {lmax[i]:.6g}] m")
    return lmin, lmax, vmax, amax


def _read_platform(pl: TomlTable) -> RigidBody:
    """[platform]: mass kg, com (3,) m in P, inertia (3, 3) kg m^2 about the CoM."""
    platform = RigidBody(pl.number("mass", above=0.0), pl.array("com", (3,)),
                         pl.array("inertia", (3, 3)))
    _check_inertia(pl, "inertia", platform.inertia)
    pl.check_unknown()
    return platform


def _read_yoke(yk: TomlTable) -> RigidBody:
    """[yoke]: mass kg (may be 0 with zero inertia), inertia (3, 3) kg m^2 in P axes."""
    yoke = RigidBody(yk.number("mass", at_least=0.0), np.zeros(3), yk.array("inertia", (3, 3)))
    _check_inertia(yk, "inertia", yoke.inertia, allow_zero=True)
    if (yoke.mass == 0) != (not np.any(yoke.inertia)):
        raise yk.err("mass", "a massless yoke must have zero inertia and vice versa")
    yk.check_unknown()
    return yoke


def _read_mount(mt: TomlTable) -> FixedMount | ElevationMount:
    """[mount]: type "fixed" (gravity vector in B) or "elevation" (axis, limits, gravity)."""
    mtype = mt.string("type")
    if mtype == "fixed":
        mount: FixedMount | ElevationMount = FixedMount(_ro(mt.array("gravity_vector", (3,))))
    elif mtype == "elevation":
        emin = math.radians(mt.number("elevation_min_deg"))
        emax = math.radians(mt.number("elevation_max_deg"))
        if not (-math.pi / 2 <= emin < emax <= math.pi / 2 + 1e-12):
            raise mt.err("elevation_max_deg", "need -90 <= elevation_min_deg < "
                         "elevation_max_deg <= 90")
        mount = ElevationMount(
            axis_offset=mt.number("axis_offset"),
            elevation_min=emin,
            elevation_max=emax,
            elevation_rate_max=math.radians(mt.number("elevation_rate_max_deg", above=0.0)),
            elevation_acc_max=math.radians(mt.number("elevation_acc_max_deg", above=0.0)),
            gravity=mt.number("gravity", above=0.0),
            azimuth_rate_max=(math.radians(mt.number("azimuth_rate_max_deg", above=0.0))
                              if mt.has("azimuth_rate_max_deg") else math.inf),
            azimuth_acc_max=(math.radians(mt.number("azimuth_acc_max_deg", above=0.0))
                             if mt.has("azimuth_acc_max_deg") else math.inf),
        )
    else:
        raise mt.err("type", f"must be \"fixed\" or \"elevation\", got {mtype!r}")
    mt.check_unknown()
    return mount


def _read_default_motion(dm: TomlTable, mount: FixedMount | ElevationMount) -> SinusoidSpec:
    """[default_motion]: per-axis sinusoid (amplitude, frequency Hz, phase rad), duration s,
    sample rate Hz and, for an elevation mount only, the elevation (deg in the file)."""
    amp = dm.array("amplitude", (6,))
    freq = dm.array("frequency", (6,))
    if np.any(freq < 0):
        raise dm.err("frequency", "frequencies must be >= 0")
    phase = dm.array("phase", (6,), default=[0.0] * 6)
    dur = dm.number("duration", above=0.0)
    rate = dm.number("sample_rate", above=0.0)
    if isinstance(mount, ElevationMount):
        el = math.radians(dm.number("elevation_deg"))
        if not (mount.elevation_min - 1e-12 <= el <= mount.elevation_max + 1e-12):
            raise dm.err("elevation_deg", "outside the mount's elevation limits")
    else:
        el = None
        if dm.has("elevation_deg"):
            raise dm.err("elevation_deg", "a fixed mount has no elevation")
    dm.check_unknown()
    return SinusoidSpec(_ro(amp), _ro(freq), _ro(phase), dur, rate, el)


def _read_focus_correction(fc: TomlTable | None) -> tuple[np.ndarray, ...]:
    """[focus_correction] (optional): the look-up table's coefficients, zero when absent.

    Returns sin E, cos E coefficients (3,) m, the polynomial rows (K, 3) m (K = 0 when
    ``poly_coeff`` is absent) and the sin A, cos A coefficients (3,) m (see
    :mod:`nsrt_sim.trajectory.focus`).
    """
    if fc is None:
        return np.zeros(3), np.zeros(3), np.zeros((0, 3)), np.zeros(3), np.zeros(3)
    fs, fcos = fc.array("sin_coeff", (3,)), fc.array("cos_coeff", (3,))
    fpoly = np.zeros((0, 3))
    if fc.has("poly_coeff"):
        raw = fc.raw("poly_coeff")
        if not isinstance(raw, list) or not raw:
            raise fc.err("poly_coeff", "must be a non-empty list of [x, y, z] rows (m), "
                         f"one per power of E, got {raw!r}")
        fpoly = fc.array("poly_coeff", (len(raw), 3))
    faz_s = fc.array("azimuth_sin_coeff", (3,), default=[0.0] * 3)
    faz_c = fc.array("azimuth_cos_coeff", (3,), default=[0.0] * 3)
    fc.check_unknown()
    return fs, fcos, fpoly, faz_s, faz_c


def _read_site(r: TomlTable | None) -> Site | None:
    """[site] (optional): geodetic latitude, longitude (deg) and height (m); None when absent."""
    if r is None:
        return None
    lat = r.number("latitude_deg")
    if not -90.0 <= lat <= 90.0:
        raise r.err("latitude_deg", f"must be within -90..90 deg, got {lat}")
    lon = r.number("longitude_deg")
    if not -180.0 <= lon <= 360.0:
        raise r.err("longitude_deg", f"must be within -180..360 deg, got {lon}")
    height = r.number("height_m")
    if not -1000.0 <= height <= 10000.0:
        raise r.err("height_m", f"must be within -1000..10000 m, got {height}")
    note = r.string("note", "")
    r.check_unknown()
    return Site(math.radians(lat), math.radians(lon), height, note)


def _read_wind(r: TomlTable | None, mount: FixedMount | ElevationMount,
               site: Site | None) -> WindSpec | None:
    """[wind] (optional): the disc, the air, the coefficients and the cases
    (:class:`nsrt_sim.loads.WindSpec`); None when absent.

    ``air_density`` defaults to the ISA atmosphere at the ``[site]`` height (sea level
    without a site), the coefficients to the flat-disc estimate at 5 deg steps.
    """
    if r is None:
        return None
    diameter = r.number("diameter", above=0.0)
    cp = r.array("center_of_pressure", (3,))
    if r.has("air_density"):
        rho, rho_source = r.number("air_density", above=0.0), "given"
    else:
        h = site.height if site is not None else 0.0
        rho, rho_source = isa_density(h), f"ISA at {h:g} m"
    drag = r.number("structure_drag_area", at_least=0.0)
    admittance = r.string("admittance", "vickery", choices=ADMITTANCES)
    note = r.string("note", "")
    coefficients = _read_wind_coefficients(r.sub("coefficients", required=False))
    names: set[str] = set()
    cases = tuple(_read_wind_case(c, mount, names) for c in r.tables("case"))
    r.check_unknown()
    return WindSpec(diameter=diameter, center_of_pressure=_ro(cp), air_density=rho,
                    air_density_source=rho_source, coefficients=coefficients,
                    structure_drag_area=drag, admittance=admittance, cases=cases,
                    note=note)


def _read_wind_coefficients(r: TomlTable | None) -> WindCoefficients:
    """[wind.coefficients] (optional): axial, side, moment over alpha_deg 0..180."""
    if r is None:
        alpha = np.radians(np.arange(0.0, 180.0 + 1e-9, 5.0))
        c = flat_disc_coefficients(alpha)
        return WindCoefficients(_ro(alpha), _ro(c[:, 0]), _ro(c[:, 1]), _ro(c[:, 2]),
                                "flat-disc ESTIMATE (nsrt_sim.loads.flat_disc_coefficients)")
    alpha = r.array("alpha_deg", (None,))
    if alpha.size < 2 or alpha[0] != 0.0 or alpha[-1] != 180.0 or np.any(np.diff(alpha) <= 0):
        raise r.err("alpha_deg", "must increase strictly from 0 to 180 deg, got "
                    f"{alpha.tolist()}")
    k = alpha.size
    axial, side, moment = (r.array(key, (k,)) for key in ("axial", "side", "moment"))
    for key, c in (("side", side), ("moment", moment)):
        if c[0] != 0.0 or c[-1] != 0.0:
            raise r.err(key, "must be 0 at alpha_deg = 0 and 180 (an axisymmetric disc "
                        f"has no preferred side with the wind on its axis), got {c[0]:g} "
                        f"and {c[-1]:g}")
    note = r.string("note", "")
    r.check_unknown()
    return WindCoefficients(_ro(np.radians(alpha)), _ro(axial), _ro(side), _ro(moment), note)


def _read_wind_case(r: TomlTable, mount: FixedMount | ElevationMount,
                    names: set[str]) -> WindCase:
    """One [[wind.case]]: name, speed, directions, elevations, turbulence, duration, seed."""
    name = r.string("name")
    if not name or name in names:
        raise r.err("name", f"must be a non-empty name not used by another case, got {name!r}")
    names.add(name)
    speed = r.number("speed", above=0.0)
    directions = _wind_angles(r, "directions_deg")
    elevations = _wind_angles(r, "elevations_deg")
    lo, hi = ((-90.0, 90.0) if isinstance(mount, FixedMount)
              else (math.degrees(mount.elevation_min), math.degrees(mount.elevation_max)))
    bad = (elevations < lo - 1e-9) | (elevations > hi + 1e-9)
    if np.any(bad):
        raise r.err("elevations_deg", f"{elevations[bad][0]:g} deg is outside "
                    f"{lo:g}..{hi:g} deg (" + ("a fixed mount's wind elevation"
                    if isinstance(mount, FixedMount) else "the mount's elevation limits")
                    + ")")
    intensity = r.number("turbulence_intensity", at_least=0.0, at_most=1.0)
    spectrum = r.string("spectrum", choices=SPECTRA)
    if spectrum == "none" and intensity != 0.0:
        raise r.err("turbulence_intensity", f"must be 0 with spectrum = \"none\", got "
                    f"{intensity:g}")
    # "none" draws no gusts: its length scale, unused, may be left out
    length = (r.number("length_scale", above=0.0)
              if spectrum != "none" or r.has("length_scale") else 1.0)
    gust_factor = r.number("gust_factor", at_least=1.0)
    duration = r.number("duration", above=0.0)
    seed = r.raw("seed")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise r.err("seed", f"must be an integer >= 0, got {seed!r}")
    r.check_unknown()
    return WindCase(name=name, speed=speed, directions=_ro(np.radians(directions)),
                    elevations=_ro(np.radians(elevations)), turbulence_intensity=intensity,
                    spectrum=spectrum, length_scale=length, gust_factor=gust_factor,
                    duration=duration, seed=seed)


def _wind_angles(r: TomlTable, key: str) -> np.ndarray:
    """A non-empty list of angles (deg) of a wind case."""
    a = r.array(key, (None,))
    if a.size == 0:
        raise r.err(key, "must list at least one angle (deg)")
    return a
