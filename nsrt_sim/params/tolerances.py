"""Tolerance specs for Monte-Carlo error and uncertainty studies: reading and validating
a tolerance TOML file (pure numpy; the schema is below and in ``models/nsrt_tolerances.toml``).

Schema (SI units; every key is checked, unknown keys are errors naming them):

``[meta]``
    ``name`` (str), ``description`` (str, optional), ``params`` (str: a shipped parameter
    set's name such as ``"nsrt"``, or a path relative to the tolerance file), ``estimate``
    (bool, optional).
``[sources.<source>]`` one table per error source, all optional:
    ``distribution`` = ``"normal"`` with ``sigma``, or ``"uniform"`` with ``bound`` (values
    uniform in [-bound, +bound]), both >= 0, in the source's unit; ``per_leg`` (bool,
    default true; only for the per-leg sources): true draws each leg (joint) independently,
    false draws one value shared by all six. Vector sources draw each component
    independently with the same distribution. The sources (:data:`SOURCES`):

    - ``leg_length`` (m, per leg): the repeatable length error of each leg, true minus
      commanded, drawn once per leg and draw and the same at every pose (an offset of the
      leg's length, such as an assembly error; a calibration identifies it with the homing
      offset);
    - ``leg_length_per_pose`` (m, per leg): the part of the length error that changes from
      pose to pose (encoder, backlash, thermal), drawn again at every pose of a draw
      (:func:`nsrt_sim.studies.montecarlo.draws.sample_per_pose`); a calibration cannot
      remove it. A spec without it (every spec written before it existed) has no per-pose
      error: its ``leg_length`` is all repeatable, drawn and applied exactly as before;
    - ``homing`` (m, per leg): homing offset of each leg's length reference;
    - ``base_joint`` (m, per joint, 3-D in B): base joint-centre position error;
    - ``platform_joint`` (m, per joint, 3-D in P): platform joint-centre position error;
    - ``ujoint_axis`` (rad, per joint, rotation vector): misalignment of the U-joint axes,
      base and platform joints. It does not move the joint centres, so it does not change
      the pose of a mechanism whose U-joint axes intersect (6-UPU) and has no share in the
      kinematic budget;
    - ``platform_mass`` (relative, shared): mass factor 1 + value;
    - ``platform_com`` (m, 3-D in P, shared): CoM offset;
    - ``platform_inertia`` (relative, shared): inertia factor 1 + value.

    - ``stiffness_nut``, ``stiffness_support_bearing``, ``stiffness_joints`` (both U-joints
      of a leg, base and top, by one factor), ``stiffness_tube`` (relative, per leg):
      factor ``1 + value`` on that part's axial stiffness in the parameter set's
      ``[stiffness]`` table (required then; a rigid tube, ``tube`` omitted, stays rigid).
      They change the gravity sag of the elastic legs: their share of the vertex error is
      the sag's departure from the nominal sag, which a look-up table fitted to the
      nominal model leaves (:mod:`nsrt_sim.studies.montecarlo.draws`);
    - ``wind_speed`` (relative, shared): factor ``1 + value`` on the design peak speed of
      the ``[loads] wind_case``; ``wind_coefficients`` (relative, shared): factor on every
      aerodynamic coefficient of ``[wind]`` (the disc's and the structure's drag area).
      They act on the loads only and need ``[loads] wind_case``.

    ``platform_mass``, ``platform_com`` and ``platform_inertia`` act on loads (``[loads]``),
    not on the kinematic pose error. A factor source (mass, inertia, stiffness, wind) whose
    distribution gives a factor ``1 + value <= 0`` with a probability above 1e-9 (normal
    sigma above 0.1667, uniform bound above 1) is refused, naming the source.
    ``ujoint_axis`` is drawn (its stream is reserved) but neither study applies it yet.
``[evaluation]``
    ``poses``: ``"home"``, ``"corners"`` (the 64 corners of ``workspace``), ``"offsets"``
    (the rows of ``offsets``) or ``"motion"`` (the parameter set's default motion, every
    ``motion_stride``-th sample); ``workspace``: a table with ``x, y, z`` (m) and ``roll,
    pitch, yaw`` (rad), each ``[min, max]`` offsets from home (required for corners);
    ``offsets``: (k, 6) offsets x, y, z (m), roll, pitch, yaw (rad) from home (required
    for offsets); ``motion_stride`` (int >= 1, default 1); ``elevations_deg`` (list of deg
    in [-90, 90], default [90]: the kinematic pose error does not depend on elevation, the
    load studies do; the stiffness sources' sag is taken at the lowest of them, where
    gravity lies most across the legs); ``vertex`` (3,) m in P, the point whose error is
    budgeted (default
    the origin of P); ``passive_rotation_compensation`` (bool, default true; false adds
    the passive-rotation length error of a screw drive, which the caller must supply).
``[loads]`` (optional; without it no load study runs)
    The load study: per draw the platform's mass properties are perturbed (mass factor
    ``1 + platform_mass``, CoM ``com + platform_com`` in P, inertia about the CoM times
    ``1 + platform_inertia``) and the inverse dynamics runs along ``motion`` at each of
    ``elevations_deg``. ``motion``: ``"default"`` (the parameter set's default sinusoid) or
    ``"static"`` (at rest at home); ``duration`` (s, > 0) and ``sample_rate`` (Hz, > 0)
    default to the parameter set's default motion. ``wind_case`` (str, optional): the name
    of a ``[[wind.case]]`` of the parameter set; its design peak steady wind
    (``gust_factor U``) from ``wind_direction_deg`` (deg, default 0: from the pointing
    azimuth) acts on the platform along the motion (``external_wrench``), scaled per draw
    by the wind sources. ``ujoint_axis`` is not applied to loads
    (the engines take the U-joint axes from the compiled geometry).
``[requirement]``
    ``vertex_position_um`` (um, > 0) and ``orientation_urad`` (urad, > 0): limits on the
    vertex displacement and the orientation error magnitude at the ``percentile``
    (in (0, 100], default 95).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nsrt_sim.params import ParameterError, shipped_path
from nsrt_sim.params.toml_table import TABLE_WORDING, Schema, TomlTable, parse_toml

#: Error sources in draw order (the order keys the per-source random streams).
#: New sources go at the end: a source's index keys its stream, so appending one leaves
#: every other source's draws unchanged.
SOURCES = ("leg_length", "homing", "base_joint", "platform_joint", "ujoint_axis",
           "platform_mass", "platform_com", "platform_inertia", "stiffness_nut",
           "stiffness_support_bearing", "stiffness_joints", "stiffness_tube", "wind_speed",
           "wind_coefficients", "leg_length_per_pose")
#: Sources that change the pose reached by the nominal leg commands.
KINEMATIC_SOURCES = ("leg_length", "homing", "base_joint", "platform_joint",
                     "leg_length_per_pose")
#: Sources drawn again at every pose of a draw (the others once per draw).
PER_POSE_SOURCES = ("leg_length_per_pose",)
#: Kinematic sources that repeat from pose to pose: the ones a kinematic calibration
#: (joint centres and homing offsets, 42 parameters) can identify and remove.
REPEATABLE_SOURCES = ("leg_length", "homing", "base_joint", "platform_joint")
#: Sources that change the gravity sag of the elastic legs, and the ``[stiffness]`` parts
#: each one scales.
STIFFNESS_SOURCES = {"stiffness_nut": ("nut",),
                     "stiffness_support_bearing": ("support_bearing",),
                     "stiffness_joints": ("base_joint", "top_joint"),
                     "stiffness_tube": ("tube",)}
#: Sources with a share of the vertex error budget.
BUDGET_SOURCES = KINEMATIC_SOURCES + tuple(STIFFNESS_SOURCES)
#: Sources that scale the ``[loads] wind_case`` wrench.
WIND_SOURCES = ("wind_speed", "wind_coefficients")
#: Per-draw shape of each source's values ((2, 6, 3) for ujoint_axis: base, platform).
SOURCE_SHAPES = {"leg_length": (6,), "homing": (6,), "base_joint": (6, 3),
                 "platform_joint": (6, 3), "ujoint_axis": (2, 6, 3), "platform_mass": (),
                 "platform_com": (3,), "platform_inertia": (),
                 **{k: (6,) for k in STIFFNESS_SOURCES}, "wind_speed": (),
                 "wind_coefficients": (), "leg_length_per_pose": (6,)}
#: Unit of each source's values.
SOURCE_UNITS = {"leg_length": "m", "homing": "m", "base_joint": "m", "platform_joint": "m",
                "ujoint_axis": "rad", "platform_mass": "1", "platform_com": "m",
                "platform_inertia": "1", **{k: "1" for k in STIFFNESS_SOURCES},
                "wind_speed": "1", "wind_coefficients": "1", "leg_length_per_pose": "m"}
#: Axis of the six legs/joints in the per-draw shape of each per-leg source.
LEG_AXIS = {"leg_length": 0, "homing": 0, "base_joint": 0, "platform_joint": 0,
            "ujoint_axis": 1, **{k: 0 for k in STIFFNESS_SOURCES}, "leg_length_per_pose": 0}
#: Sources drawn as a relative factor ``1 + value`` of a quantity that must stay > 0.
FACTOR_SOURCES = {"platform_mass": "mass", "platform_inertia": "inertia",
                  **{k: "stiffness" for k in STIFFNESS_SOURCES}, "wind_speed": "wind speed",
                  "wind_coefficients": "wind coefficient"}
#: Largest accepted probability of a factor <= 0 per draw (a spec above it is refused when
#: read; 1e-9 keeps a million-draw study free of such draws with probability 0.999).
MAX_NONPHYSICAL_PROBABILITY = 1e-9
POSE_KINDS = ("home", "corners", "offsets", "motion")
#: Motions of the load study (the names of nsrt_sim.trajectory.named that hold an elevation).
LOAD_MOTIONS = ("default", "static")
_AXES = ("x", "y", "z", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class Distribution:
    """One source's distribution.

    Attributes
    ----------
    kind : ``"normal"`` or ``"uniform"``
    scale : sigma (normal) or bound (uniform), in the source's unit
    per_leg : bool, independent per leg/joint (True) or one value shared by all (False)
    """

    kind: str
    scale: float
    per_leg: bool = True

    @property
    def std(self) -> float:
        """Standard deviation of each drawn component (unit of the source)."""
        return self.scale if self.kind == "normal" else self.scale / math.sqrt(3.0)

    def sample(self, rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
        """Draw independent values of ``shape`` (unit of the source)."""
        if self.kind == "normal":
            return self.scale * rng.standard_normal(shape)
        return rng.uniform(-self.scale, self.scale, shape)


@dataclass(frozen=True)
class ToleranceSpec:
    """A validated tolerance spec (see the module docstring for every field's meaning).

    Attributes
    ----------
    name, description : str; source : str, the file; estimate : bool
    params : str, parameter set name or path (resolved against the file's folder)
    sources : dict source -> Distribution (only those given)
    poses : one of :data:`POSE_KINDS`
    workspace : (6, 2) m and rad, [min, max] offsets from home, or None
    offsets : (k, 6) m and rad, or None
    motion_stride : int
    elevations_deg : (E,) deg
    vertex : (3,) m in P
    passive_rotation_compensation : bool
    requirement_position_um : um; requirement_orientation_urad : urad
    requirement_percentile : percent
    loads : LoadStudy or None, the ``[loads]`` table
    """

    name: str
    description: str
    source: str
    estimate: bool
    params: str
    sources: dict[str, Distribution]
    poses: str
    workspace: np.ndarray | None
    offsets: np.ndarray | None
    motion_stride: int
    elevations_deg: np.ndarray
    vertex: np.ndarray
    passive_rotation_compensation: bool
    requirement_position_um: float
    requirement_orientation_urad: float
    requirement_percentile: float
    loads: LoadStudy | None = None


@dataclass(frozen=True)
class LoadStudy:
    """The ``[loads]`` table: the motion run at each elevation of the load study.

    Attributes
    ----------
    motion : ``"default"`` or ``"static"`` (:data:`LOAD_MOTIONS`)
    duration : s or None (the parameter set's default-motion duration)
    sample_rate : Hz or None (the parameter set's default-motion sample rate)
    wind_case : str or None, a ``[[wind.case]]`` name of the parameter set
    wind_direction : rad, where that wind comes from (relative azimuth)
    """

    motion: str
    duration: float | None
    sample_rate: float | None
    wind_case: str | None = None
    wind_direction: float = 0.0


#: Every key a tolerance spec may hold, per table (``""``: the top level); the reader checks
#: that every key it reads is listed (:mod:`nsrt_sim.params.toml_table`).
KNOWN_KEYS: dict[str, frozenset[str]] = {k: frozenset(v) for k, v in {
    "": ("meta", "sources", "evaluation", "loads", "requirement"),
    "meta": ("name", "description", "estimate", "params"),
    "sources": SOURCES,
    **{f"sources.{s}": ("distribution", "sigma", "bound", "per_leg") for s in SOURCES},
    "evaluation": ("poses", "workspace", "offsets", "motion_stride", "elevations_deg",
                   "vertex", "passive_rotation_compensation"),
    "evaluation.workspace": _AXES,
    "loads": ("motion", "duration", "sample_rate", "wind_case", "wind_direction_deg"),
    "requirement": ("vertex_position_um", "orientation_urad", "percentile"),
}.items()}
_SCHEMA = Schema(KNOWN_KEYS, "nsrt_sim.params.tolerances.KNOWN_KEYS", TABLE_WORDING)


def _distribution(r: TomlTable, source: str) -> Distribution:
    kind = r.string("distribution", choices=("normal", "uniform"))
    key, other = ("sigma", "bound") if kind == "normal" else ("bound", "sigma")
    if r.has(other):
        raise r.err(other, f"belongs to the other distribution: a {kind} source takes "
                           f"{key!r}")
    scale = r.number(key, at_least=0.0)
    if source in LEG_AXIS:
        per_leg = r.boolean("per_leg", True)
    else:
        if r.has("per_leg"):
            raise r.err("per_leg", f"{source} is one value for the platform, not per leg")
        per_leg = False
    r.check_unknown()
    dist = Distribution(kind, scale, per_leg)
    if source in FACTOR_SOURCES:
        _check_factor(r, key, source, dist)
    return dist


def nonphysical_probability(dist: Distribution) -> float:
    """Probability that a factor ``1 + value`` of ``dist`` is <= 0 (value <= -1).

    Normal: ``Phi(-1 / sigma) = erfc(1 / (sigma sqrt 2)) / 2``; uniform on [-b, b]:
    ``(b - 1) / (2 b)`` for b > 1, else 0.
    """
    if dist.scale == 0.0:
        return 0.0
    if dist.kind == "normal":
        return 0.5 * math.erfc(1.0 / (dist.scale * math.sqrt(2.0)))
    return max(0.0, (dist.scale - 1.0) / (2.0 * dist.scale))


def _check_factor(r: TomlTable, key: str, source: str, dist: Distribution) -> None:
    """Refuse a factor source whose distribution gives a factor <= 0 with a probability
    above :data:`MAX_NONPHYSICAL_PROBABILITY` (never truncated silently)."""
    prob = nonphysical_probability(dist)
    if prob > MAX_NONPHYSICAL_PROBABILITY:
        limit = ("sigma <= 0.1667" if dist.kind == "normal" else "bound <= 1")
        raise r.err(key, f"{dist.scale:g} gives a non-physical {FACTOR_SOURCES[source]} "
                         f"factor 1 + value <= 0 with probability {prob:.3g} (above "
                         f"{MAX_NONPHYSICAL_PROBABILITY:g}); need {limit}")


def _evaluation(r: TomlTable) -> dict[str, Any]:
    out: dict[str, Any] = {}
    out["poses"] = r.string("poses", "home", POSE_KINDS)
    out["workspace"] = out["offsets"] = None
    ws = r.sub("workspace", required=out["poses"] == "corners")
    if ws is not None:
        rows = []
        for ax in _AXES:
            lo, hi = ws.array(ax, (2,))
            if lo > hi:
                raise ws.err(ax, f"min {lo:g} > max {hi:g}")
            rows.append((lo, hi))
        ws.check_unknown()
        out["workspace"] = np.array(rows)
    if out["poses"] == "offsets" or r.has("offsets"):
        out["offsets"] = r.array("offsets", (None, 6))
        if out["offsets"].shape[0] == 0:
            raise r.err("offsets", "needs at least one row")
    out["motion_stride"] = int(r.number("motion_stride", 1, at_least=1))
    if out["motion_stride"] != r.table.get("motion_stride", 1):
        raise r.err("motion_stride", "must be an integer")
    el = r.array("elevations_deg", (None,), [90.0])
    if el.size == 0 or np.any(np.abs(el) > 90.0):
        raise r.err("elevations_deg", "needs one or more angles in [-90, 90] deg")
    out["elevations_deg"] = el
    out["vertex"] = r.array("vertex", (3,), [0.0, 0.0, 0.0])
    out["passive_rotation_compensation"] = r.boolean("passive_rotation_compensation", True)
    r.check_unknown()
    return out


def load_tolerances(path: str | Path) -> ToleranceSpec:
    """Read and validate a tolerance spec TOML file (schema in the module docstring).

    Parameters
    ----------
    path : str or Path, the file, or the bare name of a shipped spec (``"nsrt_tolerances"``)

    Returns
    -------
    ToleranceSpec

    Raises
    ------
    ParameterError
        Naming the file, the key and the problem.
    """
    p = shipped_path(path)
    if not p.is_file():
        raise ParameterError(f"{path}: tolerance spec not found")
    doc = parse_toml(p.read_bytes(), str(p))
    return spec_from_dict(doc, str(p))


def spec_from_dict(doc: dict[str, Any], path: str) -> ToleranceSpec:
    """Validate a parsed tolerance document; ``path`` names it in errors and anchors a
    relative ``meta.params`` path. See :func:`load_tolerances`."""
    top = TomlTable(path, doc, "", _SCHEMA)
    meta = top.sub("meta")
    name = meta.string("name")
    description = meta.string("description", "")
    estimate = meta.boolean("estimate", False)
    params = meta.string("params")
    rel = Path(path).parent / params
    if Path(params).suffix and rel.is_file():
        params = str(rel)
    meta.check_unknown()

    sources: dict[str, Distribution] = {}
    src = top.sub("sources", required=False)
    if src is not None:
        for key in src.table:
            if key not in SOURCES:
                raise src.err(key, f"unknown error source (known: {list(SOURCES)})")
            sources[key] = _distribution(src.sub(key), key)
        src.check_unknown()
    ev = _evaluation(top.sub("evaluation"))
    ld = top.sub("loads", required=False)
    loads = None
    if ld is not None:
        loads = LoadStudy(
            motion=ld.string("motion", "default", LOAD_MOTIONS),
            duration=None if not ld.has("duration")
            else ld.number("duration", above=0.0),
            sample_rate=None if not ld.has("sample_rate")
            else ld.number("sample_rate", above=0.0),
            wind_case=ld.string("wind_case") if ld.has("wind_case") else None,
            wind_direction=math.radians(ld.number("wind_direction_deg", 0.0)))
        if ld.has("wind_direction_deg") and loads.wind_case is None:
            raise ld.err("wind_direction_deg", "needs wind_case")
        ld.check_unknown()
    wind = [k for k in WIND_SOURCES if k in sources]
    if wind and (loads is None or loads.wind_case is None):
        raise src.sub(wind[0]).err("distribution", "a wind source scales the [loads] "
                                   "wind_case wrench: give [loads] wind_case")
    req = top.sub("requirement")
    spec = ToleranceSpec(
        name=name, description=description, source=path, estimate=estimate, params=params,
        sources={k: sources[k] for k in SOURCES if k in sources}, **ev,
        requirement_position_um=req.number("vertex_position_um", above=0.0),
        requirement_orientation_urad=req.number("orientation_urad", above=0.0),
        requirement_percentile=req.number("percentile", 95.0, above=0.0, at_most=100.0),
        loads=loads,
    )
    req.check_unknown()
    top.check_unknown()
    return spec
