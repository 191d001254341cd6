"""Positioning error caused by the pistons' passive rotation through the screw
(``nsrt-sim accuracy``).

Feedback architecture: the usual one, **motor encoders only, no linear encoders on the
legs**. The controller turns a commanded leg length into a motor angle. The screw relation
(docs/drivetrain-notes.md section 1) is ``l - l_0 = (p / 2 pi)(theta_s - phi)``: the nut
turns with the piston, so at a fixed screw angle a piston rotation phi relative to the
cylinder changes the length.

- Uncompensated command (from the leg length alone), encoders zeroed at the homing pose H:
  ``theta_s - theta_s,H = (2 pi / p)(l_cmd - l_H)``. The true length is then
  ``l = l_cmd - (p / 2 pi)(phi - phi_H)``: the length error per leg (true minus commanded)
  is ``dl = -(p / 2 pi)(phi - phi_0)``, ``phi_0 = phi(H)`` (default H = home).
- Compensated command: ``theta_m = N [(2 pi / p)(l_cmd - l_0) + phi]`` with phi from the
  closed form at the commanded pose: no length error (to the difference between phi at
  the commanded and at the reached pose, which is what this module computes).

The commanded (indicated) lengths are the geometry's inverse-kinematics lengths; the true
lengths are the indicated ones plus the parameter set's homing offsets ``[home]
leg_length_offset`` (docs/calibration.md), which the controller does not know: a nonzero
offset moves the reached pose as the forward kinematics of ``l_cmd + offset + dl`` says.

phi depends on the pose only (the U-joint cross axes, drivetrain-notes section 2), and the
model's legs are rigid, so the error is a function of the commanded pose alone: the same at
every elevation and for any speed along the same path (the study shows it: the elevation
spread it prints is exactly 0). The platform pose error follows from the exact forward
kinematics (:mod:`nsrt_sim.kinematics.fk`) with the true lengths; since phi is evaluated at the
reached pose, the reached pose is a fixed point, iterated :data:`FIXED_POINT_ITERATIONS` times (each
iteration shrinks the update by ~ (p / 2 pi) |d phi / d l| ~ 1e-3).

Beside it, with a ``[stiffness]`` table, the gravity sag of the elastic legs
(:func:`gravity_sag`, docs/physics-notes.md section 10): at each elevation of the sag
grid the commanded pose is the ``[focus_correction]`` table's (home plus the table's
position at that elevation, azimuth 0, orientation at home) and
:func:`analytic.elastic.static_deflection` (motors locked) gives the vertex displacement
and the platform tilt. A look-up table of the ``[focus_correction]`` form can hold
``a sin E + b cos E`` per axis of the vertex position: the least-squares fit of that form
over the grid is what a table would add, and the residual is what it leaves. The tilt is
reported whole: a position table cannot hold it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nsrt_sim import outputs, trajectory
from nsrt_sim.kinematics import fk
from nsrt_sim.kinematics.rotations import rpy_to_matrix
from nsrt_sim.params import PlatformParams
from nsrt_sim.results import io as result_io
from nsrt_sim.trajectory import Motion

#: Fixed-point iterations for the reached pose: on the NSRT corner moves the second
#: update is ~1e-10 m (1e-5 of the error), the third ~1e-13 m.
FIXED_POINT_ITERATIONS = 2
#: The leg-length error budget of the NSRT tolerance study (m), printed beside the errors.
LEG_BUDGET = 0.08e-3
#: Points per axis of the workspace plot's axis sweeps.
AXIS_POINTS = 41
#: Motions of ``nsrt-sim accuracy`` and its default set.
ACCURACY_MOTIONS = ("corners", "slew", "default", "move")
DEFAULT_MOTIONS = ("corners", "slew")

#: Elevations of the gravity-sag fit when the study has fewer than MIN_SAG_ELEVATIONS
#: distinct ones (evenly over the mount's range, ends included).
SAG_POINTS = 18
#: Fewest distinct elevations for the sag fit: two coefficients per axis, so two points
#: fit exactly and leave no residual to report.
MIN_SAG_ELEVATIONS = 3

ARCHITECTURE = ("feedback: motor encoders only, no linear encoders on the legs; the leg "
                "length is inferred from the motor angle through gear and screw")


class AccuracyError(ValueError):
    """Bad accuracy-study settings or a parameter set without a drive train."""


@dataclass(frozen=True)
class PassiveRotationError:
    """Uncompensated passive-rotation errors along one motion (N samples).

    Attributes
    ----------
    t : (N,) s
    phi : (N, 6) rad, passive rotation at the reached poses (zero at home)
    phi_0 : (6,) rad, at the homing pose
    length_error : (N, 6) m, true minus commanded, ``-(p / 2 pi)(phi - phi_0)``
    position_um : (N, 3) um; orientation_urad : (N, 3) urad (rotation vector of
        ``R_cmd^T R``, nominal P axes); vertex_um : (N, 3) um, the vertex displacement in B
    motor_angle_uncompensated, motor_angle_compensated : (N, 6) rad, the motor angle
        commands ``N (2 pi / p)(l - l_H)`` and ``N [(2 pi / p)(l - l_home) + phi]`` (the
        second zero at home)
    fixed_point_update : m, the last iteration's largest change of the length error
    """

    t: np.ndarray
    phi: np.ndarray
    phi_0: np.ndarray
    length_error: np.ndarray
    position_um: np.ndarray
    orientation_urad: np.ndarray
    vertex_um: np.ndarray
    motor_angle_uncompensated: np.ndarray
    motor_angle_compensated: np.ndarray
    fixed_point_update: float


def _poses(params: PlatformParams, position: np.ndarray, rotation: np.ndarray,
           elevation: float | None = None) -> Motion:
    """Poses (N, 3) m, (N, 3, 3) at rest, one per second, base at rest at ``elevation``
    (rad; default the lowest; ignored for a fixed mount)."""
    n = position.shape[0]
    z3, z = np.zeros((n, 3)), np.zeros(n)
    if params.fixed_mount:
        e = z
    else:
        e = np.full(n, params.mount.elevation_min if elevation is None else elevation)
    return Motion(t=np.arange(n, dtype=float), position=position, rotation=rotation,
                  velocity=z3, angular_velocity=z3, acceleration=z3, angular_acceleration=z3,
                  elevation=e, elevation_rate=z, elevation_acc=z, azimuth=z, azimuth_rate=z,
                  azimuth_acc=z, name="poses")


def _phi(params: PlatformParams, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Passive rotation (N, 6) rad at poses, from the analytic engine's closed form."""
    import analytic

    res = analytic.inverse_dynamics(params, _poses(params, position, rotation), "exact",
                                    reactions=False, extras=False, condition_norm=None)
    return res.passive_rotation


def _check_pose(x: Any, name: str) -> np.ndarray:
    try:
        q = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        q = np.zeros(0)
    if q.shape != (6,) or not np.all(np.isfinite(q)):
        raise AccuracyError(f"{name} must be 6 finite numbers x, y, z (m), roll, pitch, yaw "
                            f"(rad), got {x!r}")
    return q


def passive_rotation_error(params: PlatformParams, motion: Motion,
                           homing_pose: Sequence[float] | None = None,
                           point: Sequence[float] | None = None) -> PassiveRotationError:
    """Length and pose errors of the uncompensated controller along ``motion``.

    Parameters
    ----------
    params : PlatformParams, with a ``[drive]`` table (the screw lead)
    motion : Motion, the commanded platform motion
    homing_pose : (6,) absolute pose x, y, z (m), roll, pitch, yaw (rad) where the motor
        encoders are zeroed; default home
    point : (3,) m in P, where the displacement is taken; default the workspace vertex
        (the origin of P without a ``[workspace]`` table)

    Returns
    -------
    PassiveRotationError

    Raises
    ------
    AccuracyError
        No drive train, a bad homing pose or point.
    """
    if params.drive is None:
        raise AccuracyError(f"parameter set {params.name} has no [drive] table: the "
                            "passive-rotation length error needs the screw lead")
    d = params.drive
    k = d.screw_lead / (2.0 * math.pi)
    home = trajectory.home_pose(params)
    H = home if homing_pose is None else _check_pose(homing_pose, "homing pose")
    if point is None:
        c = params.workspace.vertex if params.workspace is not None else np.zeros(3)
    else:
        c = np.asarray(point, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise AccuracyError(f"point must be 3 finite numbers (m, in P), got {point!r}")
    b, a = params.base_joints, params.platform_joints
    RH = rpy_to_matrix(H[3:])
    lH = fk.leg_lengths(b, a, H[:3], RH)
    if np.any(lH < params.leg_length_min - 1e-9) or np.any(lH > params.leg_length_max + 1e-9):
        raise AccuracyError(f"homing pose {H.tolist()} is outside the stroke")
    phi_0 = _phi(params, H[None, :3], RH[None])[0]
    p_cmd, R_cmd = motion.position, motion.rotation
    l_cmd = fk.leg_lengths(b, a, p_cmd, R_cmd)
    p, R = p_cmd, R_cmd
    dl = np.zeros_like(l_cmd)
    update = math.inf
    for _ in range(FIXED_POINT_ITERATIONS):
        phi = _phi(params, p, R)
        dl_new = -k * (phi - phi_0)
        update = float(np.abs(dl_new - dl).max())
        dl = dl_new
        try:
            p, R = fk.forward_kinematics(b, a, l_cmd + params.leg_length_offset + dl, p, R)
        except (fk.FKError, ValueError) as e:  # ValueError: a leg length <= 0
            raise AccuracyError(f"passive-rotation error of {motion.name}: the legs with "
                                f"their passive-rotation length error (up to "
                                f"{float(np.abs(dl).max()):.3g} m) reach no pose ({e}); is "
                                f"[drive] screw_lead {d.screw_lead:g} m of "
                                f"{params.source} right?") from None
    phi = _phi(params, p, R)
    err = fk.pose_error(p, R, p_cmd, R_cmd, point=c)
    l_home = params.home_leg_lengths
    phi_cmd = _phi(params, p_cmd, R_cmd)
    return PassiveRotationError(
        t=motion.t, phi=phi, phi_0=phi_0, length_error=dl, position_um=err.position_um,
        orientation_urad=err.orientation_urad, vertex_um=err.point_um,
        motor_angle_uncompensated=d.gear_ratio * (l_cmd - lH) / k,
        motor_angle_compensated=d.gear_ratio * ((l_cmd - l_home) / k + phi_cmd),
        fixed_point_update=update)


# --------------------------------------------------------------------------- gravity sag

@dataclass(frozen=True)
class GravitySag:
    """Gravity sag of the elastic legs along the focus-correction table (N elevations).

    Attributes
    ----------
    elevation_deg : (N,) deg
    pose : (N, 6) commanded poses x, y, z (m), roll, pitch, yaw (rad): home plus the
        ``[focus_correction]`` position at each elevation
    vertex_um : (N, 3) um, vertex displacement under gravity, base coordinates
    tilt_urad : (N, 3) urad, platform rotation vector of ``R R_cmd^T``, base coordinates
    sin_coeff_um, cos_coeff_um : (3,) um, least-squares ``a``, ``b`` of
        ``vertex_um ~ a sin E + b cos E`` per axis (the ``[focus_correction]`` form)
    fit_um : (N, 3) um, the fitted table's values; residual_um : (N, 3) um,
        ``vertex_um - fit_um``, what the table leaves
    max_sag_um, max_residual_um : um, largest |vertex_um| and |residual_um| (norms)
    max_tilt_urad : urad, largest |tilt_urad|
    """

    elevation_deg: np.ndarray
    pose: np.ndarray
    vertex_um: np.ndarray
    tilt_urad: np.ndarray
    sin_coeff_um: np.ndarray
    cos_coeff_um: np.ndarray
    fit_um: np.ndarray
    residual_um: np.ndarray
    max_sag_um: float
    max_residual_um: float
    max_tilt_urad: float


def sag_elevations(params: PlatformParams, elevations_deg: Sequence[float] | None = None
                   ) -> np.ndarray:
    """The sag grid (deg): ``elevations_deg`` if it holds :data:`MIN_SAG_ELEVATIONS` or
    more distinct values, else :data:`SAG_POINTS` evenly over the mount's range.

    Raises
    ------
    AccuracyError
        A fixed mount (no elevation axis to fit along).
    """
    if params.fixed_mount:
        raise AccuracyError(f"parameter set {params.name} has a fixed mount: the gravity "
                            "sag has no elevation to fit along")
    if elevations_deg is not None:
        e = np.unique(np.asarray(elevations_deg, dtype=float))
        if e.size >= MIN_SAG_ELEVATIONS:
            return e
    m = params.mount
    return np.degrees(np.linspace(m.elevation_min, m.elevation_max, SAG_POINTS))


def focus_poses(params: PlatformParams, elevations_deg: np.ndarray) -> np.ndarray:
    """(N, 6) commanded poses on the ``[focus_correction]`` table at elevations (deg),
    azimuth 0: position (m) from :func:`nsrt_sim.trajectory.focus.focus_position`,
    orientation (rad) at home."""
    from nsrt_sim.trajectory.focus import focus_position

    e = np.radians(np.asarray(elevations_deg, dtype=float))
    z = np.zeros_like(e)
    p = focus_position(params, (e, z, z))[0]
    return np.concatenate([p, np.tile(params.home_rpy, (e.size, 1))], axis=1)


def fit_table(elevations_deg: np.ndarray, values: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares ``values ~ a sin E + b cos E`` per column.

    Parameters
    ----------
    elevations_deg : (N,) deg; values : (N, 3), any unit

    Returns
    -------
    a, b : (3,) in the unit of ``values``; fit : (N, 3)
    """
    e = np.radians(np.asarray(elevations_deg, dtype=float))
    A = np.stack([np.sin(e), np.cos(e)], axis=1)
    coef = np.linalg.lstsq(A, values, rcond=None)[0]
    return coef[0], coef[1], A @ coef


def sag_from_deflections(elevations_deg: np.ndarray, poses: np.ndarray,
                         deflections: Sequence[Any]) -> GravitySag:
    """:class:`GravitySag` from one :class:`nsrt_sim.results.elastic.StaticDeflection`
    per elevation (either engine's)."""
    v = 1e6 * np.array([d.vertex for d in deflections])
    tilt = 1e6 * np.array([d.platform[3:] for d in deflections])
    a, b, fit = fit_table(elevations_deg, v)
    res = v - fit
    return GravitySag(
        elevation_deg=np.asarray(elevations_deg, dtype=float), pose=poses, vertex_um=v,
        tilt_urad=tilt, sin_coeff_um=a, cos_coeff_um=b, fit_um=fit, residual_um=res,
        max_sag_um=float(_norm(v).max()), max_residual_um=float(_norm(res).max()),
        max_tilt_urad=float(_norm(tilt).max()))


def gravity_sag(params: PlatformParams, elevations_deg: Sequence[float] | None = None
                ) -> GravitySag:
    """The gravity sag along the focus-correction table and what a table fit leaves
    (module docstring), from the analytic engine, motors locked.

    Parameters
    ----------
    params : PlatformParams with a ``[stiffness]`` table and an elevation axis
    elevations_deg : deg, the study's elevations (see :func:`sag_elevations`)

    Returns
    -------
    GravitySag

    Raises
    ------
    AccuracyError
        No ``[stiffness]`` table, a fixed mount, or a table pose outside the stroke.
    """
    from analytic import elastic

    if params.stiffness is None:
        raise AccuracyError(f"parameter set {params.name} has no [stiffness] table: the "
                            "gravity sag needs the legs' stiffness")
    els = sag_elevations(params, elevations_deg)
    poses = focus_poses(params, els)
    try:
        defl = [elastic.static_deflection(params, math.radians(e), q)
                for e, q in zip(els, poses, strict=True)]
    except ValueError as e:
        raise AccuracyError(f"gravity sag: {e}") from None
    return sag_from_deflections(els, poses, defl)


def sag_summary(sag: GravitySag) -> dict[str, Any]:
    """The JSON entry of :func:`study` for a :class:`GravitySag` (units in the keys)."""
    return {"elevations_deg": sag.elevation_deg, "max_sag_um": sag.max_sag_um,
            "max_residual_um": sag.max_residual_um,
            "max_abs_residual_axis_um": np.abs(sag.residual_um).max(0),
            "max_tilt_urad": sag.max_tilt_urad, "sin_coeff_um": sag.sin_coeff_um,
            "cos_coeff_um": sag.cos_coeff_um, "vertex_um": sag.vertex_um,
            "residual_um": sag.residual_um, "tilt_urad": sag.tilt_urad,
            "hold": "locked", "engine": "analytic"}


# --------------------------------------------------------------------------- study

def _norm(x: np.ndarray) -> np.ndarray:
    return np.linalg.norm(x, axis=-1)


def _motions(params: PlatformParams, name: str, elevation: float | None
             ) -> tuple[Motion, list[tuple[str, int]]]:
    """The motion and its parts as (label, first sample) (the corner moves back to back)."""
    from nsrt_sim.trajectory import named as motions

    if name == "corners":
        parts = trajectory.corner_moves(params, elevation=elevation)
        starts, k = [], 0
        for label, m in parts:
            starts.append((label, k))
            k += len(m) - 1  # concatenate drops each later part's first sample
        return trajectory.concatenate(params, [m for _, m in parts], "corner moves"), starts
    m = motions.make_motion(params, name, None if name == "slew" else elevation)
    return m, [(m.name, 0)]


def _label(parts: list[tuple[str, int]], k: int) -> str:
    return [lab for lab, start in parts if start <= k][-1]


def study(params: PlatformParams, motion_names: Sequence[str] = DEFAULT_MOTIONS,
          elevations_deg: Sequence[float] | None = None,
          homing_pose: Sequence[float] | None = None) -> dict[str, Any]:
    """Maxima of the uncompensated errors per motion, over the corners and elevations.

    The motions run at the first elevation (the slew over its own range); the error does
    not depend on the elevation (module docstring), which the study checks at the
    workspace corner poses at every elevation (``elevation_spread_um``).

    Returns
    -------
    dict: per motion the per-leg max |length error| (um) and the max position (um),
    orientation (urad) and vertex (um) errors with where they occur; the overall worst;
    the elevation spread (um); the homing pose; the architecture note; ``gravity_sag``:
    :func:`sag_summary` of :func:`gravity_sag` at the study's elevations (None without a
    ``[stiffness]`` table or with a fixed mount).
    """
    if params.drive is None:
        raise AccuracyError(f"parameter set {params.name} has no [drive] table: the "
                            "passive-rotation length error needs the screw lead")
    bad = [m for m in motion_names if m not in ACCURACY_MOTIONS]
    if bad or not motion_names:
        raise AccuracyError(f"--motions: unknown motion {bad[0] if bad else ''!r} (known: "
                            f"{', '.join(ACCURACY_MOTIONS)})")
    if params.fixed_mount:
        els: list[float | None] = [None]
    elif elevations_deg is None:
        els = [math.degrees(params.mount.elevation_min), math.degrees(params.mount.elevation_max)]
    else:
        els = [float(e) for e in elevations_deg]
    rad0 = None if els[0] is None else math.radians(els[0])
    out: dict[str, Any] = {"architecture": ARCHITECTURE, "leg_budget_um": LEG_BUDGET * 1e6,
                           "homing_pose": (trajectory.home_pose(params) if homing_pose is None
                                           else _check_pose(homing_pose, "homing pose")),
                           "elevations_deg": els, "motions": {}}
    for name in motion_names:
        m, parts = _motions(params, name, rad0)
        r = passive_rotation_error(params, m, homing_pose)
        at = "" if name == "slew" or els[0] is None else f", E = {els[0]:g} deg"
        best: dict[str, Any] = {"length_um": np.abs(r.length_error).max(0) * 1e6,
                                "fixed_point_update_m": r.fixed_point_update}
        for key in ("position_um", "orientation_urad", "vertex_um"):
            arr = _norm(getattr(r, key))
            j = int(np.argmax(arr))
            t0 = m.t[[start for lab, start in parts if start <= j][-1]]
            best[key] = {"value": float(arr[j]), "motion": _label(parts, j) + at,
                         "time_s": float(m.t[j] - t0), "vector": getattr(r, key)[j]}
        out["motions"][name] = best
    spread = 0.0
    if params.workspace is not None and len(els) > 1:
        home = trajectory.home_pose(params)
        q = home + params.workspace.corners()
        R = np.stack([rpy_to_matrix(x[3:]) for x in q])
        ref = None
        for e in els:
            mm = _poses(params, q[:, :3], R, math.radians(e))
            v = passive_rotation_error(params, mm, homing_pose).vertex_um
            ref = v if ref is None else ref
            spread = max(spread, float(np.abs(v - ref).max()))
    out["elevation_spread_um"] = spread
    worst = max(out["motions"].items(), key=lambda kv: kv[1]["vertex_um"]["value"])
    out["worst"] = {"motion": worst[0], **worst[1]["vertex_um"]}
    out["max_length_error_um"] = max(float(np.max(v["length_um"]))
                                     for v in out["motions"].values())
    out["gravity_sag"] = None
    if params.stiffness is not None and not params.fixed_mount:
        out["gravity_sag"] = sag_summary(gravity_sag(params, elevations_deg))
    return out


def workspace_map(params: PlatformParams, homing_pose: Sequence[float] | None = None
                  ) -> dict[str, np.ndarray]:
    """The vertex error over the workspace: along each axis (others at home) and at the
    corners.

    Returns
    -------
    dict: ``axis_offsets`` (6, AXIS_POINTS) m or rad, ``axis_vertex_um`` (6, AXIS_POINTS)
    |vertex error| um, ``corners`` (K, 6) offsets, ``corner_vertex_um`` (K,) um,
    ``corner_length_um`` (K, 6) um
    """
    ws = params.workspace
    if ws is None:
        raise AccuracyError(f"parameter set {params.name} has no [workspace] table")
    home = trajectory.home_pose(params)
    offs = np.linspace(ws.low, ws.high, AXIS_POINTS).T  # (6, P)
    poses = []
    for i in range(6):
        q = np.tile(home, (AXIS_POINTS, 1))
        q[:, i] += offs[i]
        poses.append(q)
    corners = ws.corners()
    poses.append(home + corners)
    q = np.concatenate(poses)
    R = np.stack([rpy_to_matrix(x[3:]) for x in q])
    r = passive_rotation_error(params, _poses(params, q[:, :3], R), homing_pose)
    v = _norm(r.vertex_um)
    k = 6 * AXIS_POINTS
    return {"axis_offsets": offs, "axis_vertex_um": v[:k].reshape(6, AXIS_POINTS),
            "corners": corners, "corner_vertex_um": v[k:],
            "corner_length_um": r.length_error[k:] * 1e6}


def format_report(res: dict[str, Any]) -> str:
    """The printed table of :func:`study`."""
    L = [res["architecture"] + ".",
         "uncompensated controller (motor angle from the leg length alone), encoders zeroed "
         "at the homing pose " + ", ".join(f"{x:.4g}" for x in res["homing_pose"])
         + " (m, rad); compensated command N [(2 pi/p)(l - l_0) + phi]: no such error",
         f"{'motion':<10}{'max |leg length error| per leg (um)':<44}{'position':>10}"
         f"{'orient.':>10}{'vertex':>10}  worst vertex error at",
         f"{'':<10}{'':<44}{'(um)':>10}{'(urad)':>10}{'(um)':>10}"]
    for name, m in res["motions"].items():
        legs = " ".join(f"{x:6.2f}" for x in m["length_um"])
        L.append(f"{name:<10}{legs:<44}{m['position_um']['value']:>10.3f}"
                 f"{m['orientation_urad']['value']:>10.3f}{m['vertex_um']['value']:>10.3f}"
                 f"  {m['vertex_um']['motion']}, t = {m['vertex_um']['time_s']:.4g} s")
    b = res["leg_budget_um"]
    mx = res["max_length_error_um"]
    L.append(f"leg-length error budget {b:g} um: the passive rotation alone takes up to "
             f"{mx:.2f} um ({100 * mx / b:.0f} % of it) without compensation")
    w = res["worst"]
    L.append(f"largest uncompensated vertex error {w['value']:.2f} um ({w['motion']}, "
             f"t = {w['time_s']:.4g} s)")
    if len(res["elevations_deg"]) > 1:
        L.append("elevation dependence: at the workspace corners, E = "
                 + ", ".join(f"{e:g}" for e in res["elevations_deg"])
                 + f" deg: largest difference {res['elevation_spread_um']:.3g} um (phi is a "
                 "function of the pose alone)")
    g = res.get("gravity_sag")
    if g is not None:
        e = g["elevations_deg"]
        L.append(f"gravity sag of the elastic legs (analytic, motors locked) along the "
                 f"[focus_correction] table, {len(e)} elevations {e[0]:g}..{e[-1]:g} deg: "
                 f"vertex up to {g['max_sag_um']:.2f} um; a table a sin E + b cos E fitted "
                 f"to it leaves up to {g['max_residual_um']:.3g} um at the vertex; the tilt, "
                 f"which a position table cannot hold, up to {g['max_tilt_urad']:.3g} urad")
        L.append("  fitted table (um, x y z): a = "
                 + " ".join(f"{x:.3f}" for x in g["sin_coeff_um"]) + ", b = "
                 + " ".join(f"{x:.3f}" for x in g["cos_coeff_um"]))
    return "\n".join(L)


def sag_csv(g: dict[str, Any]) -> str:
    """accuracy_sag.csv of a :func:`sag_summary`: one row per elevation."""
    num = result_io.csv_number
    head = ["elevation_deg"] + [f"{q}_{ax}_{u}" for q, u in
                                (("sag", "um"), ("residual", "um"), ("tilt", "urad"))
                                for ax in "xyz"]
    lines = [",".join(head)]
    for j, e in enumerate(g["elevations_deg"]):
        row = [e, *g["vertex_um"][j], *g["residual_um"][j], *g["tilt_urad"][j]]
        lines.append(",".join(num(x) for x in row))
    return "\n".join(lines) + "\n"


def write_outputs(out: str | Path, res: dict[str, Any], wmap: dict[str, np.ndarray] | None,
                  title: str, plot: bool = True) -> list[str]:
    """accuracy.json, accuracy.csv (per motion and leg), accuracy_sag.csv (per elevation
    of the gravity sag, with a ``[stiffness]`` table) and the workspace plot."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    num = result_io.csv_number
    lines = ["motion,leg,max_abs_length_error_um,leg_budget_um,max_position_error_um,"
             "max_orientation_error_urad,max_vertex_error_um"]
    for name, m in res["motions"].items():
        for i in range(6):
            lines.append(f"{name},{i + 1},{num(m['length_um'][i])},{num(res['leg_budget_um'])},"
                         f"{num(m['position_um']['value'])},"
                         f"{num(m['orientation_urad']['value'])},"
                         f"{num(m['vertex_um']['value'])}")
    outputs.write_text(out / "accuracy.csv", "\n".join(lines) + "\n")  # atomic
    files = ["accuracy.csv"]
    g = res.get("gravity_sag")
    if g is not None:
        outputs.write_text(out / "accuracy_sag.csv", sag_csv(g))
        files.append("accuracy_sag.csv")
    if wmap is not None:
        res = {**res, "workspace_map": wmap}
        if plot:
            from nsrt_sim.studies.sizing import plots as sizing_plots

            p = sizing_plots.workspace_error(out / "plots" / "workspace_error.png", wmap,
                                             title)
            files.append(str(p.relative_to(out)))
    result_io.write_json(out / "accuracy.json", res)
    return files + ["accuracy.json"]
