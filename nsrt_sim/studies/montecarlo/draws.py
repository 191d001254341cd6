"""Kinematic Monte-Carlo of the subreflector pose error (the core; no scheduler here).

Per draw the tolerance spec's sources (:mod:`nsrt_sim.params.tolerances`) perturb the mechanism;
the nominal leg commands (the inverse kinematics of the nominal geometry at each
evaluation pose) then drive the perturbed mechanism, whose pose follows from exact forward
kinematics (:func:`nsrt_sim.kinematics.fk.forward_kinematics`) started at the nominal pose. The
true leg length is the command plus the leg-length error (the repeatable part, and the
per-pose part drawn at each pose) plus the homing offset (plus the passive-rotation length
error when compensation is off), plus the parameter set's own ``[home] leg_length_offset``
(true minus indicated length, docs/calibration.md), which the nominal commands do not
know. Beside it the first-order
prediction from :func:`nsrt_sim.kinematics.fk.sensitivity`.

Determinism: draw ``i``'s values of source ``k`` (index in
:data:`nsrt_sim.params.tolerances.SOURCES`) come from
``numpy.random.SeedSequence(root_seed, spawn_key=(i, k))``, the stream that
``SeedSequence(root_seed).spawn(...)[i].spawn(...)[k]`` yields. A draw's values depend on
``(root_seed, i, k)`` alone, and the forward kinematics solves each pose independently,
so the per-draw table is bit-identical for any split of the draws into chunks, and a
source added to a spec does not change the others' values. A per-pose source
(:data:`nsrt_sim.params.tolerances.PER_POSE_SOURCES`) is drawn again at every pose: its
values at draw ``i`` and pose ``j`` come from ``SeedSequence(root_seed, spawn_key=(i, k,
stream, j))`` (:func:`sample_per_pose`; ``stream`` 0 for the evaluation poses, other
streams for other pose sets such as a calibration's measurement poses), so they depend on
``(root_seed, i, k, stream, j)`` alone, not on the chunking nor on the other poses.

Elastic legs (the stiffness sources, with a ``[stiffness]`` table): at each evaluation
pose the nominal gravity sag (:func:`analytic.elastic.static_deflection`, motors locked,
at the lowest of the spec's elevations) gives each leg's spring force F and extension
``e = -F / k``. A look-up table fitted to the nominal model absorbs that sag; a draw's
part factors ``f`` change each leg's compliance ``1/k' = 1/k + sum_p (1/f_p - 1)/k_p``
(the ``[stiffness]`` parts of the source), and at the forces of the statics (independent
of k to the load terms, ~1e-5) the extension by ``de = -F (1/k' - 1/k)``. The platform
moves by ``J_p^-1 de`` (``J_p`` the leg-length Jacobian, rows ``[s_i, (R a_i) x s_i]``;
it omits the passive-rotation part of the spring's gradient, 8e-4 of it on NSRT,
docs/physics-notes.md section 10), which is added to the kinematic pose error (a first-order
sum: their cross term is of order deflection times pose error). Its linear prediction
takes ``1/f - 1 ~ -value``.

Budget (:func:`budget`): per evaluation pose, each budget source's variance of the
vertex displacement and of the orientation error (linear, exact for the linear model:
``trace(P S Sigma S^T P^T)``), its share, the RSS of all, beside the Monte-Carlo RMS and
the percentiles of the exact errors against the requirement. The budget sources are the
kinematic ones and the stiffness sources (:data:`nsrt_sim.params.tolerances.BUDGET_SOURCES`);
the stiffness sources' covariance is that of their linear sag change. Beside the RSS the
RSS after a kinematic calibration: of the budget sources that do not repeat from pose to
pose (the per-pose leg-length error, the stiffness sources' sag change), which the
identified joints and homing offsets cannot absorb.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from nsrt_sim import trajectory
from nsrt_sim.kinematics import fk
from nsrt_sim.kinematics.rotations import rpy_to_matrix
from nsrt_sim.params import PlatformParams
from nsrt_sim.params.tolerances import (
    BUDGET_SOURCES,
    LEG_AXIS,
    PER_POSE_SOURCES,
    REPEATABLE_SOURCES,
    SOURCE_SHAPES,
    SOURCES,
    STIFFNESS_SOURCES,
    ToleranceSpec,
)

#: Percentiles (percent) reported for the exact error magnitudes.
PERCENTILES = (50.0, 95.0, 99.0)


@dataclass(frozen=True)
class EvaluationPoses:
    """Nominal evaluation poses and their commands.

    Attributes
    ----------
    labels : tuple of str
    position : (m, 3) m in B; rotation : (m, 3, 3) platform2base
    lengths : (m, 6) m, nominal leg commands (inverse kinematics of the nominal geometry)
    sensitivity : fk.Sensitivity with leading shape (m,)
    vertex_jacobian : (m, 3, 6), fk.point_jacobian at the spec's vertex
    sag : SagModel or None (a spec without stiffness sources)
    """

    labels: tuple[str, ...]
    position: np.ndarray
    rotation: np.ndarray
    lengths: np.ndarray
    sensitivity: fk.Sensitivity
    vertex_jacobian: np.ndarray
    sag: SagModel | None = None


@dataclass(frozen=True)
class SagModel:
    """The nominal gravity sag at the evaluation poses (module docstring: elastic legs).

    Attributes
    ----------
    elevation_deg : deg, or None for a fixed mount
    leg_force : (m, 6) N, the springs' forces F of the nominal sag
    twist_per_extension : (m, 6, 6) pose error (m, rad: position in B, rotation vector in
        the nominal P axes, as :func:`run_draws`) per unit leg extension (m), ``J_p^-1``
    part_compliance : dict stiffness source -> m/N, the nominal ``sum 1/k_p`` of its parts
    """

    elevation_deg: float | None
    leg_force: np.ndarray
    twist_per_extension: np.ndarray
    part_compliance: dict[str, float]


def sag_model(spec: ToleranceSpec, params: PlatformParams, position: np.ndarray,
              rotation: np.ndarray) -> SagModel:
    """The nominal sag at poses ((m, 3) m, (m, 3, 3)) for the spec's stiffness sources.

    Raises
    ------
    ValueError
        If the parameter set has no ``[stiffness]`` table (naming the source).
    """
    from analytic import elastic
    from nsrt_sim.kinematics.rotations import matrix_to_rpy

    src = [k for k in STIFFNESS_SOURCES if k in spec.sources]
    if params.stiffness is None:
        raise ValueError(f"{spec.source}: [sources.{src[0]}] needs the [stiffness] table, "
                         f"which parameter set {params.name} lacks")
    el = None if params.fixed_mount else float(np.min(spec.elevations_deg))
    rad = None if el is None else float(np.radians(el))
    st = params.stiffness
    force, tpe = [], []
    for p, R in zip(position, rotation, strict=True):
        d = elastic.static_deflection(params, rad, np.concatenate([p, matrix_to_rpy(R)]))
        force.append(d.leg_force)
        r = params.platform_joints @ R.T
        u = p + r - params.base_joints
        u = u / np.linalg.norm(u, axis=1, keepdims=True)
        jinv = np.linalg.inv(np.concatenate([u, np.cross(r, u)], axis=1))  # twist, B
        jinv[3:] = R.T @ jinv[3:]  # rotation vector in the nominal P axes
        tpe.append(jinv)
    comp = {k: sum(1.0 / getattr(st, part) for part in STIFFNESS_SOURCES[k])
            for k in STIFFNESS_SOURCES}
    return SagModel(el, np.array(force), np.array(tpe), comp)


def sag_errors(sag: SagModel, values: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Exact-compliance and linear pose errors (n, m, 6) (m, rad) of the sag's departure
    from the nominal, from the drawn stiffness values (n, 6) (module docstring)."""
    dc_exact, dc_lin = 0.0, 0.0
    for k, c in sag.part_compliance.items():
        if k in values:
            v = values[k][:, None, :]
            dc_exact = dc_exact + c * (1.0 / (1.0 + v) - 1.0)
            dc_lin = dc_lin - c * v
    out = []
    for dc in (dc_exact, dc_lin):
        de = -sag.leg_force[None] * dc  # (n, m, 6) m
        out.append(np.einsum("mjk,nmk->nmj", sag.twist_per_extension, de))
    return out[0], out[1]


def evaluation_poses(spec: ToleranceSpec, params: PlatformParams) -> EvaluationPoses:
    """The spec's evaluation poses for a parameter set (offsets from home: x, y, z m;
    roll, pitch, yaw rad, ``R = Rz Ry Rx``, as in :mod:`nsrt_sim.trajectory`).

    Raises
    ------
    ValueError
        If a pose takes a leg outside the stroke (naming the pose and the leg).
    """
    home6 = np.concatenate([params.home_position, params.home_rpy])
    if spec.poses == "home":
        labels, pose6 = ("home",), home6[None]
    elif spec.poses == "corners":
        ws = spec.workspace
        corners = np.array(list(itertools.product((0, 1), repeat=6)))
        pose6 = home6 + ws[np.arange(6), corners]
        labels = tuple("corner " + " ".join(f"{ax}{'+' if c else '-'}" for ax, c in
                                            zip(("x", "y", "z", "roll", "pitch", "yaw"), row,
                                                strict=True)) for row in corners)
    elif spec.poses == "offsets":
        pose6 = home6 + spec.offsets
        labels = tuple(f"offset {i}" for i in range(len(pose6)))
    else:  # motion
        m = trajectory.default_motion(params)
        idx = np.arange(0, m.t.size, spec.motion_stride)
        return _poses(spec, params, tuple(f"{m.name} t={m.t[i]:.6g} s" for i in idx),
                      m.position[idx], m.rotation[idx])
    return _poses(spec, params, labels, pose6[:, :3], rpy_to_matrix(pose6[:, 3:]))


def _poses(spec, params, labels, position, rotation) -> EvaluationPoses:
    position = np.asarray(position, dtype=float)
    rotation = np.asarray(rotation, dtype=float)
    b, a = params.base_joints, params.platform_joints
    lengths = fk.leg_lengths(b, a, position, rotation)
    out = (lengths < params.leg_length_min) | (lengths > params.leg_length_max)
    if np.any(out):
        k, i = np.argwhere(out)[0]
        raise ValueError(f"evaluation pose {labels[k]!r}: leg {i + 1} length "
                         f"{lengths[k, i]:.6g} m outside the stroke "
                         f"[{params.leg_length_min[i]:.6g}, {params.leg_length_max[i]:.6g}] m "
                         f"(check {spec.source} [evaluation])")
    sag = (sag_model(spec, params, position, rotation)
           if any(k in spec.sources for k in STIFFNESS_SOURCES) else None)
    return EvaluationPoses(tuple(labels), position, rotation, lengths,
                           fk.sensitivity(b, a, position, rotation),
                           fk.point_jacobian(rotation, spec.vertex), sag)


def _source_values(spec: ToleranceSpec, name: str, rng: np.random.Generator) -> np.ndarray:
    shape = SOURCE_SHAPES[name]
    dist = spec.sources[name]
    if dist.per_leg or name not in LEG_AXIS:
        return dist.sample(rng, shape)
    # Shared: one value (per component, per joint kind) broadcast over the six legs.
    leg_axis = LEG_AXIS[name]
    shared = dist.sample(rng, shape[:leg_axis] + (1,) + shape[leg_axis + 1:])
    return np.broadcast_to(shared, shape).copy()


def sample_draws(spec: ToleranceSpec, root_seed: int, draws: np.ndarray
                 ) -> dict[str, np.ndarray]:
    """Every source's values for the given draw indices (module docstring: determinism).

    Parameters
    ----------
    spec : ToleranceSpec
    root_seed : int (>= 0)
    draws : (n,) int, draw indices (>= 0)

    Returns
    -------
    dict source -> (n, *SOURCE_SHAPES[source]) in the source's unit (SOURCE_UNITS); only
    the sources present in the spec and drawn once per draw (the per-pose sources are
    :func:`sample_per_pose`'s).
    """
    draws = _check_draws(draws)
    _check_seed(root_seed)
    names = [k for k in spec.sources if k not in PER_POSE_SOURCES]
    out = {k: np.empty((draws.size,) + SOURCE_SHAPES[k]) for k in names}
    for j, i in enumerate(draws):
        for k, name in enumerate(SOURCES):
            if name in out:
                seq = np.random.SeedSequence(int(root_seed), spawn_key=(int(i), k))
                out[name][j] = _source_values(spec, name, np.random.default_rng(seq))
    return out


def sample_per_pose(spec: ToleranceSpec, root_seed: int, draws: np.ndarray, poses: int,
                    stream: int = 0) -> dict[str, np.ndarray]:
    """The per-pose sources' values at ``poses`` poses of each draw (module docstring:
    determinism).

    Parameters
    ----------
    spec : ToleranceSpec
    root_seed : int (>= 0)
    draws : (n,) int, draw indices (>= 0)
    poses : int >= 0, the number m of poses (indices 0 .. m-1 of the pose set)
    stream : int >= 0, the pose set (0: the evaluation poses)

    Returns
    -------
    dict source -> (n, m, *SOURCE_SHAPES[source]) in the source's unit; only the sources
    of :data:`nsrt_sim.params.tolerances.PER_POSE_SOURCES` present in the spec.
    """
    draws = _check_draws(draws)
    _check_seed(root_seed)
    for name, v in (("poses", poses), ("stream", stream)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise ValueError(f"{name} must be an integer >= 0, got {v!r}")
    out = {}
    for k, name in enumerate(SOURCES):
        if name in PER_POSE_SOURCES and name in spec.sources:
            vals = np.empty((draws.size, int(poses)) + SOURCE_SHAPES[name])
            for a, i in enumerate(draws):
                for j in range(int(poses)):
                    seq = np.random.SeedSequence(int(root_seed),
                                                 spawn_key=(int(i), k, int(stream), j))
                    vals[a, j] = _source_values(spec, name, np.random.default_rng(seq))
            out[name] = vals
    return out


def _check_seed(root_seed: object) -> None:
    if isinstance(root_seed, bool) or not isinstance(root_seed, (int, np.integer)) \
            or root_seed < 0:
        raise ValueError(f"root_seed must be an integer >= 0, got {root_seed!r}")


def _check_draws(draws: object) -> np.ndarray:
    d = np.asarray(draws)
    if d.ndim != 1 or not np.issubdtype(d.dtype, np.integer) or np.any(d < 0):
        raise ValueError("draws must be a 1-D array of integer draw indices >= 0")
    return d.astype(np.int64)


def _leg_errors(spec, values, n, m, leg_bias):
    dl = np.zeros((n, 1, 6))
    for name in ("leg_length", "homing"):
        if name in values:
            dl = dl + values[name][:, None, :]
    for name in PER_POSE_SOURCES:  # (n, m, 6)
        if name in values:
            dl = dl + values[name]
    if not spec.passive_rotation_compensation:
        if leg_bias is None:
            raise ValueError("passive_rotation_compensation is off in the spec: give "
                             "leg_bias, the passive-rotation length error (m, poses x 6)")
        dl = dl + leg_bias[None]
    elif leg_bias is not None:
        raise ValueError("leg_bias given but passive_rotation_compensation is on")
    return np.broadcast_to(dl, (n, m, 6))


def run_draws(spec: ToleranceSpec, params: PlatformParams, root_seed: int,
              draws: np.ndarray, poses: EvaluationPoses | None = None,
              leg_bias: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The per-draw table of kinematic pose errors, one row per (draw, pose).

    Parameters
    ----------
    spec, params : the tolerance spec and its parameter set
    root_seed : int; draws : (n,) int draw indices
    poses : EvaluationPoses, default ``evaluation_poses(spec, params)``
    leg_bias : (m, 6) m or None, a length error common to all draws at each pose: the
        passive-rotation length error ``-(p / 2 pi)(phi - phi_0)`` of an uncompensated
        screw drive. Required exactly when the spec's compensation is off.

    Returns
    -------
    dict of columns, rows ordered by draw (as given) then pose: ``draw`` (int64), ``pose``
    (int64); exact errors ``dx_um, dy_um, dz_um`` (platform origin, B),
    ``rx_urad, ry_urad, rz_urad`` (rotation vector of R_nom^T R, P), ``vx_um, vy_um,
    vz_um`` (vertex, B), ``vertex_um`` and ``orientation_urad`` (magnitudes); the linear
    predictions of the same quantities prefixed ``lin_``.
    """
    draws = _check_draws(draws)
    poses = evaluation_poses(spec, params) if poses is None else poses
    n, m = draws.size, len(poses.labels)
    if leg_bias is not None:
        leg_bias = np.asarray(leg_bias, dtype=float)
        if leg_bias.shape != (m, 6) or not np.all(np.isfinite(leg_bias)):
            raise ValueError(f"leg_bias must be finite with shape ({m}, 6), got "
                             f"{leg_bias.shape}")
    v = sample_draws(spec, root_seed, draws)
    v.update(sample_per_pose(spec, root_seed, draws, m))
    dl = _leg_errors(spec, v, n, m, leg_bias) + params.leg_length_offset
    db = v.get("base_joint", np.zeros((n, 6, 3)))[:, None]
    da = v.get("platform_joint", np.zeros((n, 6, 3)))[:, None]
    b = params.base_joints + db
    a = params.platform_joints + da
    p, R = fk.forward_kinematics(b, a, poses.lengths + dl, poses.position, poses.rotation)
    err = fk.pose_error(p, R, poses.position, poses.rotation, point=spec.vertex)
    lin = fk.linear_pose_error(poses.sensitivity, dl, db, da)  # (n, m, 6) m, rad
    ex_p, ex_r, ex_v = err.position_um, err.orientation_urad, err.point_um
    if poses.sag is not None:
        sag_x, sag_lin = sag_errors(poses.sag, v)
        lin = lin + sag_lin
        sag_v = np.einsum("mjk,nmk->nmj", poses.vertex_jacobian, sag_x)
        ex_p, ex_r, ex_v = (ex_p + 1e6 * sag_x[..., :3], ex_r + 1e6 * sag_x[..., 3:],
                            ex_v + 1e6 * sag_v)
    lin_v = np.einsum("mjk,nmk->nmj", poses.vertex_jacobian, lin)
    cols: dict[str, np.ndarray] = {
        "draw": np.repeat(draws, m), "pose": np.tile(np.arange(m, dtype=np.int64), n)}
    for prefix, pos, rot, vert in (("", ex_p, ex_r, ex_v),
                                   ("lin_", 1e6 * lin[..., :3], 1e6 * lin[..., 3:],
                                    1e6 * lin_v)):
        for j, ax in enumerate("xyz"):
            cols[f"{prefix}d{ax}_um"] = pos[..., j].ravel()
            cols[f"{prefix}r{ax}_urad"] = rot[..., j].ravel()
            cols[f"{prefix}v{ax}_um"] = vert[..., j].ravel()
        cols[f"{prefix}vertex_um"] = np.linalg.norm(vert, axis=-1).ravel()
        cols[f"{prefix}orientation_urad"] = np.linalg.norm(rot, axis=-1).ravel()
    return cols


@dataclass(frozen=True)
class PoseBudget:
    """The error budget at one evaluation pose.

    Attributes
    ----------
    label : str
    vertex_variance_um2 : dict budget source -> um^2, linear ``E|dv|^2`` from it alone
    orientation_variance_urad2 : dict source -> urad^2
    vertex_share, orientation_share : dict source -> fraction of the total variance
    vertex_rss_um, orientation_rss_urad : linear RSS of all sources (um, urad)
    vertex_rms_um, orientation_rms_urad : Monte-Carlo RMS of the exact magnitudes
    vertex_percentiles_um, orientation_percentiles_urad : dict percent -> value, at
        :data:`PERCENTILES` and the requirement's percentile
    vertex_pass, orientation_pass : bool, the requirement's percentile within its limit
    draws : int
    vertex_rss_after_calibration_um, orientation_rss_after_calibration_urad : linear RSS
        of the sources a kinematic calibration leaves (um, urad): every budget source but
        the repeatable ones (:data:`nsrt_sim.params.tolerances.REPEATABLE_SOURCES`), i.e.
        the limit of a calibration from noise-free measurements at enough poses
        (``nsrt-sim calibrate --simulate`` gives the figure for a finite tracker noise)
    """

    label: str
    vertex_variance_um2: dict[str, float]
    orientation_variance_urad2: dict[str, float]
    vertex_share: dict[str, float]
    orientation_share: dict[str, float]
    vertex_rss_um: float
    orientation_rss_urad: float
    vertex_rms_um: float
    orientation_rms_urad: float
    vertex_percentiles_um: dict[float, float]
    orientation_percentiles_urad: dict[float, float]
    vertex_pass: bool
    orientation_pass: bool
    draws: int
    vertex_rss_after_calibration_um: float = float("nan")
    orientation_rss_after_calibration_urad: float = float("nan")


def linear_covariance(spec: ToleranceSpec, poses: EvaluationPoses, source: str) -> np.ndarray:
    """(m, 6, 6) covariance of the pose error vector e (m, rad) from one budget source
    alone (:data:`nsrt_sim.params.tolerances.BUDGET_SOURCES`), exact for the linear model:
    ``S Sigma S^T``; shared sources sum the columns of the six legs first."""
    dist = spec.sources[source]
    if source in STIFFNESS_SOURCES:
        sag = poses.sag
        # Linear sag change per unit value: de_i = F_i c_p value_i.
        S = sag.twist_per_extension * (sag.leg_force * sag.part_compliance[source])[:, None, :]
        if not dist.per_leg:
            S = S.sum(axis=2, keepdims=True)
        return dist.std**2 * S @ np.swapaxes(S, -1, -2)
    S = {"leg_length": poses.sensitivity.leg, "homing": poses.sensitivity.leg,
         "leg_length_per_pose": poses.sensitivity.leg,
         "base_joint": poses.sensitivity.base,
         "platform_joint": poses.sensitivity.platform}[source]
    if not dist.per_leg:
        S = S.sum(axis=2, keepdims=True)
    S = S.reshape(S.shape[0], 6, -1)
    return dist.std**2 * S @ np.swapaxes(S, -1, -2)


def budget(spec: ToleranceSpec, poses: EvaluationPoses, table: dict[str, np.ndarray]
           ) -> list[PoseBudget]:
    """Per-pose budget from the linear covariances and a per-draw table (:func:`run_draws`).

    The variance shares and the RSS are the linear model's (independent sources add); the
    RMS and percentiles are the Monte-Carlo's over the exact errors.
    """
    pcts = sorted(set(PERCENTILES) | {spec.requirement_percentile})
    out = []
    kin = [k for k in BUDGET_SOURCES if k in spec.sources]
    cov = {k: linear_covariance(spec, poses, k) for k in kin}
    for j, label in enumerate(poses.labels):
        rows = table["pose"] == j
        P = poses.vertex_jacobian[j]
        vv = {k: 1e12 * float(np.trace(P @ cov[k][j] @ P.T)) for k in kin}
        ov = {k: 1e12 * float(np.trace(cov[k][j][3:, 3:])) for k in kin}
        vt, ot = sum(vv.values()), sum(ov.values())
        va = sum(x for k, x in vv.items() if k not in REPEATABLE_SOURCES)
        oa = sum(x for k, x in ov.items() if k not in REPEATABLE_SOURCES)
        vmag, omag = table["vertex_um"][rows], table["orientation_urad"][rows]
        vp = {q: float(np.percentile(vmag, q)) for q in pcts}
        op = {q: float(np.percentile(omag, q)) for q in pcts}
        out.append(PoseBudget(
            label=label, vertex_variance_um2=vv, orientation_variance_urad2=ov,
            vertex_share={k: (x / vt if vt > 0 else 0.0) for k, x in vv.items()},
            orientation_share={k: (x / ot if ot > 0 else 0.0) for k, x in ov.items()},
            vertex_rss_um=float(np.sqrt(vt)), orientation_rss_urad=float(np.sqrt(ot)),
            vertex_rms_um=float(np.sqrt(np.mean(vmag**2))),
            orientation_rms_urad=float(np.sqrt(np.mean(omag**2))),
            vertex_percentiles_um=vp, orientation_percentiles_urad=op,
            vertex_pass=vp[spec.requirement_percentile] <= spec.requirement_position_um,
            orientation_pass=op[spec.requirement_percentile]
            <= spec.requirement_orientation_urad,
            draws=int(rows.sum()), vertex_rss_after_calibration_um=float(np.sqrt(va)),
            orientation_rss_after_calibration_urad=float(np.sqrt(oa))))
    return out
