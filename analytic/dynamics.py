"""Inverse dynamics of the 6-UPU platform by Tsai's principle of virtual work.

:func:`inverse_dynamics` gives the actuator forces, the mount's drive torques and (with
:mod:`analytic.reactions`) the joint reactions along a motion, from the inertia wrenches of
every body (gravity included, absolute accelerations, :mod:`analytic.bodies`) and each
body's velocity Jacobian relative to the base, optionally under an external wrench on the
platform (:mod:`nsrt_sim.loads.wrench`). The equations: docs/physics-notes.md sections 4
(virtual work and the per-leg grouping), 5 (moving base, drive torques) and 9 (external
wrench).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from nsrt_sim.loads.wrench import check_external_wrench
from nsrt_sim.params import ElevationMount, PlatformParams
from nsrt_sim.results import Result
from nsrt_sim.threads import one_blas_thread
from nsrt_sim.trajectory import Motion

from .bodies import (
    VARIANT_SPINS,
    BaseChunk,
    MassModel,
    body_wrenches,
    platform_wrench,
    rigid_moment,
)
from .drive import (
    DriveChunk,
    force_jacobian_transpose,
    home_cross_axis_angle,
    passive_rotation,
    relative_cross_axis_angle,
    relative_spin,
)
from .kinematics import (
    DEFAULT_MIN_SIN,
    LegGeometry,
    SingularJacobianError,
    leg_state,
)
from .linalg6 import condition_number, solve6, solve_with_condition
from .reactions import leg_reactions
from .reference import compiled_enabled, loop_arrays
from .vec3 import cross, dot

#: The model variants (physics-notes section 3).
VARIANTS: tuple[str, ...] = tuple(VARIANT_SPINS)
#: Condition number of J_p above which the solve is refused.
MAX_CONDITION = 1e12


class VariantError(ValueError):
    """An unknown model variant name."""


def check_variant(variant: str) -> str:
    """Return ``variant`` if it is one of :data:`VARIANTS`, else raise :class:`VariantError`."""
    if variant not in VARIANT_SPINS:
        raise VariantError(f"unknown analytic variant {variant!r}; valid variants: "
                           f"{', '.join(VARIANTS)}")
    return variant


#: (6,) ones: ``ONES6 @ x`` sums a (3, 6, n) leg field over the legs (a GEMV per component,
#: instead of ``x.sum(1)``).
ONES6 = np.ones(6)


def _generalised_force(st, bw, variant: str, mm: MassModel, geom: LegGeometry, drive: bool,
                       q_platform: np.ndarray, mo_platform: np.ndarray | None,
                       p_axis: np.ndarray) -> tuple[np.ndarray, np.ndarray | None, LegForce]:
    """Q (6, n) = F^_pl + sum of the legs' J^T wrench terms (module docstring), and, if
    ``drive``, the summed moment (3, n) of every body about the world origin,
    sum_bodies X x F^ + n^.

    With ``u = e1 F1 - e2 F2`` the leg force is ``y = F2 + (P u + n_sum x s)/l``, and
    ``P u = (s x u) x s``, so ``y = F2 + (z x s)/l`` with ``z = s x u + n1 + n2`` and the
    spin terms ``kc h1 x s``, ``t4 h4 x s`` (u1, u4 of the leg state). The moment about the
    world origin of both leg bodies is ``(b - r_EB) x F1 + (R a + p - r_EB) x F2 + z``
    (CoMs at b + e1 s and b + (l - e2) s, l s = R a + p - b).

    ``q_platform`` (6, n) is the platform's ``[F^; c x F^ + n^]``, ``mo_platform`` (3, n) its
    ``X x F^ + n^`` (drive only), ``p_axis`` (3, n) = p - r_EB. Also returns the per-leg
    :class:`LegForce` (for :func:`analytic.reactions.leg_reactions`).
    """
    base_spin, top_spin, with_cyl = VARIANT_SPINS[variant]
    s, inv_l = st.s, st.inv_l
    f1, f2, n1, n2 = bw.f1, bw.f2, bw.n1, bw.n2
    u = np.multiply(f1, mm.e1)
    buf = np.multiply(f2, mm.e2)
    u -= buf
    z = cross(s, u)
    z += n1
    z += n2
    mo = None
    if drive:
        acc = cross(st.r, f2, out=u)
        acc += z
        mo = np.matmul(ONES6, acc)
        mo += cross(p_axis, np.matmul(ONES6, f2))
        # sum_i (b_i - r_EB) x F1_i: constant lever arms, so a leg-weighted sum (matmul)
        cb = geom.b[:, :, 0] - mm.axis_point[:, None]
        for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
            mo[i] += cb[j] @ f1[k]
            mo[i] -= cb[k] @ f1[j]
        mo += mo_platform
    y = cross(z, s, out=buf)
    sn1 = sn2 = None
    if base_spin:
        sn1 = dot(s, n1 + n2) if with_cyl else dot(s, n1)
        kc = sn1 * st.c1
        kc *= st.inv_d1
        y += st.u1 * kc                    # (kc h1) x s
    if top_spin:
        sn2 = dot(s, n2)
        kp = sn2 * st.inv_d4
        t4 = kp * st.c4
        y += st.u4 * t4                    # (t4 h4) x s
    y *= inv_l
    y += f2
    mom = cross(st.r, y, out=z)
    if top_spin:
        mom += s * kp
        mom -= st.h4 * t4
    q = np.empty((6, s.shape[2]))
    np.matmul(ONES6, y, out=q[0:3])
    np.matmul(ONES6, mom, out=q[3:6])
    q += q_platform
    return q, mo, LegForce(y, sn1, sn2)


@dataclass
class LegForce:
    """Per-leg terms of :func:`_generalised_force` that the joint reactions reuse.

    ``y`` (3, 6, n) N, the leg's inertia force at a_i; ``sn1`` (6, n) N m, ``s.n1`` (``s.(n1
    + n2)`` where cylinder and piston spin together), ``sn2`` ``s.n2``; each None where the
    variant's spin terms do not need it.
    """

    y: np.ndarray
    sn1: np.ndarray | None
    sn2: np.ndarray | None


@one_blas_thread()
def inverse_dynamics(params: PlatformParams, motion: Motion, variant: str = "exact", *,
                     reactions: bool = True, extras: bool = True,
                     condition_norm: str | None = "fro", min_sin: float = DEFAULT_MIN_SIN,
                     chunk: int = 2048, external_wrench: np.ndarray | None = None) -> Result:
    """Actuator forces, drive torques and joint reactions along a motion.

    Parameters
    ----------
    params : PlatformParams
    motion : Motion, platform motion relative to the base plus the mount's motion
    variant : "simplified", "complete", "exact" (the real 6-UPU) or "exact_ups"
    reactions : compute the joint reactions (:mod:`analytic.reactions`)
    extras : store per-body inertia wrenches and spins in ``Result.extras``
    condition_norm : "fro" (default: ||J||_F ||J^-1||_F, from the inverse), "2" (singular
        values, slow) or None (``Result.condition`` is None; fastest)
    min_sin : U-joint singularity margin, see :func:`analytic.kinematics.leg_state`
    chunk : samples per block (keeps the working set in cache)
    external_wrench : (N, 6) or None; force (N) then moment (N m) ON the platform about the
        platform frame origin, in base coordinates, at the motion's samples (module
        docstring); recorded in ``Result.external_wrench``

    Returns
    -------
    Result
        At the motion's samples, in the units and frames of
        :data:`nsrt_sim.results.FIELD_UNITS`: ``actuator_force``, ``leg_length``,
        ``leg_rate``, ``drive_torque`` (None for a fixed mount, which has no drives),
        ``passive_rotation_rate`` (lam_p - lam_c of the variant) and ``passive_rotation``
        (:func:`analytic.drive.passive_rotation`; ``meta["passive_rotation"]`` says how it
        is defined for the variant), ``condition`` of J_p in the norm ``condition_norm``
        (``meta["condition_kind"]`` ``"fro_Jp"`` or ``"2_Jp"``; None with
        ``condition_norm=None``), the joint reactions (None with ``reactions=False``);
        with a drive table (``params.drive``, docs/drivetrain-notes.md) ``actuator_force``
        is the nut's axial force, ``motor_torque`` and ``motor_speed`` are given, the joint
        reactions include the screw torque on the piston and the rotor groups' moments on
        the cylinder, and ``condition`` is that of J_F (``"fro_JF"``); without one the legs
        are ideal prismatic force actuators and both motor fields are None.
        ``extras`` (empty with ``extras=False``): inertia wrenches ``m (g - a_c)`` (N) then
        ``-(I wdot + w x I w)`` (N m), gravity included, in base coordinates:
        ``platform_wrench`` (N, 6) of the composite platform (with yokes) about its CoM,
        ``cylinder_wrench``/``piston_wrench`` (N, 6 legs, 6) about each body's CoM,
        ``yoke_wrench`` (N, 6 legs, 6) about the top joint centre (the yoke's CoM);
        ``lam_c``/``lam_p`` (N, 6) rad/s, cylinder and piston spin rates about the leg;
        with a drive table ``rotor_moment``/``screw_moment`` (N, 6 legs, 3) N m,
        ``-(I wdot + w x I w)`` of the rotor and screw groups (axial inertia only).

    Raises
    ------
    VariantError
        Unknown variant.
    UJointSingularityError, SingularJacobianError
        At a singular pose, naming the time.
    ValueError
        ``external_wrench`` not a finite (N, 6) array (one line naming it).

    Notes
    -----
    Forces-only calls (``reactions=False, extras=False, condition_norm=None``) run the
    compiled per-sample loop of :mod:`analytic.reference` when numba is installed (the
    ``[fast]`` extra) and the environment variable ``NSRT_SIM_NO_NUMBA`` is unset or "0";
    every other call runs the vectorised numpy path (``meta["path"]``: "numba" or
    "numpy"). Both agree to rounding. A call with ``external_wrench`` always runs the numpy
    path (the compiled loop has no wrench term): its ``meta["path"]`` is then
    ``"numpy (external_wrench)"``. BLAS is limited to one thread inside this call.
    """
    wext = _check_call(variant, motion, chunk, external_wrench)
    fast = not (reactions or extras) and condition_norm is None
    if fast and wext is None and compiled_enabled():
        return _compiled_result(params, motion, variant, min_sin)
    path = "numpy" if wext is None or not (fast and compiled_enabled()) else \
        "numpy (external_wrench)"
    n, step, inp = len(motion), int(chunk), _inputs(params, motion, wext)
    out = _allocate(params, variant, n, step, inp.elev, reactions, extras)
    geom, mm = LegGeometry.of(params), MassModel.of(params)
    for k0 in range(0, n, step):
        _chunk(params, motion, variant, geom, mm, inp, out, slice(k0, min(n, k0 + step)),
               condition_norm=condition_norm, min_sin=min_sin)
    return _result(params, motion, variant, out, wext, condition_norm, path)


def _check_call(variant: str, motion: Motion, chunk: int,
                external_wrench: np.ndarray | None) -> np.ndarray | None:
    """Check the arguments of :func:`inverse_dynamics`; the external wrench as a checked
    (N, 6) array (N, N m) or None."""
    check_variant(variant)
    if not isinstance(motion, Motion):
        raise TypeError(f"motion must be a nsrt_sim.trajectory.Motion, got {type(motion)}")
    if int(chunk) < 1:
        raise ValueError(f"chunk must be >= 1, got {chunk}")
    return None if external_wrench is None else check_external_wrench(external_wrench,
                                                                        len(motion))


@dataclass(frozen=True)
class _Inputs:
    """The motion in the internal (component, sample) layout, whole (sliced per chunk).

    ``P, V, W, VD, WD`` (3, N) the platform's pose and twist relative to the base (m, m/s,
    rad/s, m/s^2, rad/s^2, B); ``RC`` (3, 3, N) platform2base; ``G`` (3, N) m/s^2 gravity in
    B; ``CE, SE`` (N,) cos and sin of the elevation, ``OM, OMD`` (3, N) rad/s, rad/s^2 the
    mount's angular velocity and acceleration in B (None for a fixed mount, or a still
    one); ``PAX`` (3, N) m, ``p - r_EB``; ``WX`` (6, N) the external wrench or None.
    """

    elev: bool
    moving: bool
    P: np.ndarray
    V: np.ndarray
    W: np.ndarray
    VD: np.ndarray
    WD: np.ndarray
    RC: np.ndarray
    G: np.ndarray
    PAX: np.ndarray
    CE: np.ndarray | None = None
    SE: np.ndarray | None = None
    OM: np.ndarray | None = None
    OMD: np.ndarray | None = None
    WX: np.ndarray | None = None


def _inputs(params: PlatformParams, motion: Motion, wext: np.ndarray | None) -> _Inputs:
    """The arrays :func:`inverse_dynamics` slices per chunk (:class:`_Inputs`)."""
    mm_axis = MassModel.of(params).axis_point
    n_all = len(motion)
    elev = isinstance(params.mount, ElevationMount)
    moving = motion.moving_base
    P, V, W, VD, WD = (np.ascontiguousarray(np.asarray(x).T) for x in (
        motion.position, motion.velocity, motion.angular_velocity, motion.acceleration,
        motion.angular_acceleration))
    CE = SE = OM = OMD = None
    if elev:
        e = motion.elevation
        G = params.mount.gravity_in_base(e).T.copy()
        CE, SE = np.cos(e), np.sin(e)
        if moving:
            from .base_motion import angular_acceleration_in_base, angular_velocity_in_base
            OM = angular_velocity_in_base(e, motion.elevation_rate, motion.azimuth_rate).T.copy()
            OMD = angular_acceleration_in_base(e, motion.elevation_rate, motion.elevation_acc,
                                               motion.azimuth_rate, motion.azimuth_acc).T.copy()
    else:
        G = np.broadcast_to(np.asarray(params.mount.gravity)[:, None], (3, n_all))
    RC = np.ascontiguousarray(np.asarray(motion.rotation).transpose(1, 2, 0))
    WX = None if wext is None else np.ascontiguousarray(wext.T)
    return _Inputs(elev=elev, moving=moving, P=P, V=V, W=W, VD=VD, WD=WD, RC=RC, G=G,
                   PAX=P - mm_axis[:, None], CE=CE, SE=SE, OM=OM, OMD=OMD, WX=WX)


@dataclass(frozen=True)
class _Outputs:
    """The output arrays of :func:`inverse_dynamics`, filled chunk by chunk in the internal
    (component, leg, sample) layout and returned as transposed views with the public
    (N, 6[, 3]) shapes: no strided copy per chunk.

    ``tau, leg_len, leg_rate, prr`` (6, N) N, m, m/s, rad/s; ``cond`` (N,); ``drive`` (N, 2)
    N m or None; ``prr_dot`` (6, N) rad/s^2 (complete variant) and ``angle`` (6, N) rad
    (exact variant, with ``home_cs`` the cos and sin of its home value per chunk) or None;
    ``t_motor, w_motor`` (6, N) N m, rad/s or None; ``rx`` the joint reactions (3, 6, N)
    by ``"tf", "tm", "bf", "bm"`` (empty without reactions); ``ex`` the extras.
    """

    tau: np.ndarray
    cond: np.ndarray
    drive: np.ndarray | None
    leg_len: np.ndarray
    leg_rate: np.ndarray
    prr: np.ndarray
    prr_dot: np.ndarray | None
    angle: np.ndarray | None
    home_cs: tuple[np.ndarray, np.ndarray] | None
    t_motor: np.ndarray | None
    w_motor: np.ndarray | None
    rx: dict[str, np.ndarray]
    ex: dict[str, np.ndarray]
    reactions: bool
    extras: bool


def _allocate(params: PlatformParams, variant: str, n_all: int, chunk: int, elev: bool,
              reactions: bool, extras: bool) -> _Outputs:
    """Empty :class:`_Outputs` for ``n_all`` samples."""
    # phiddot only for the complete variant's integral; phi of exact per chunk.
    prr_dot = np.empty((6, n_all)) if variant == "complete" else None
    angle = np.empty((6, n_all)) if variant == "exact" else None
    home_cs = None
    if angle is not None:
        home = home_cross_axis_angle(params)[:, None]
        home_cs = (np.ascontiguousarray(np.broadcast_to(np.cos(home), (6, min(chunk, n_all)))),
                   np.ascontiguousarray(np.broadcast_to(np.sin(home), (6, min(chunk, n_all)))))
    dp = params.drive
    ex = {}
    if extras:
        ex = {"platform_wrench": np.empty((6, n_all)),
              **({"rotor_moment": np.empty((3, 6, n_all)),
                  "screw_moment": np.empty((3, 6, n_all))} if dp is not None else {}),
              "cylinder_wrench": np.empty((6, 6, n_all)),
              "piston_wrench": np.empty((6, 6, n_all)), "yoke_wrench": np.empty((6, 6, n_all)),
              "lam_c": np.empty((6, n_all)), "lam_p": np.empty((6, n_all))}
    return _Outputs(
        tau=np.empty((6, n_all)), cond=np.empty(n_all),
        drive=np.empty((n_all, 2)) if elev else None,
        leg_len=np.empty((6, n_all)), leg_rate=np.empty((6, n_all)),
        prr=np.empty((6, n_all)), prr_dot=prr_dot, angle=angle, home_cs=home_cs,
        t_motor=None if dp is None else np.empty((6, n_all)),
        w_motor=None if dp is None else np.empty((6, n_all)),
        rx={k: np.empty((3, 6, n_all)) for k in ("tf", "tm", "bf", "bm")} if reactions else {},
        ex=ex, reactions=reactions, extras=extras)


def _chunk(params: PlatformParams, motion: Motion, variant: str, geom: LegGeometry,
           mm: MassModel, inp: _Inputs, out: _Outputs, sl: slice, *,
           condition_norm: str | None, min_sin: float) -> None:
    """Solve the samples ``sl`` and store them in ``out`` (:func:`inverse_dynamics`)."""
    base_spin, top_spin, _ = VARIANT_SPINS[variant]
    dp = params.drive
    p, v, w = inp.P[:, None, sl], inp.V[:, None, sl], inp.W[:, None, sl]
    vd, wd = inp.VD[:, None, sl], inp.WD[:, None, sl]
    rc = np.ascontiguousarray(inp.RC[:, :, sl])
    bc = BaseChunk(om=inp.OM[:, None, sl] if inp.moving else None,
                   omd=inp.OMD[:, None, sl] if inp.moving else None, g=inp.G[:, None, sl])
    st = leg_state(geom, p, rc, v, w, vd, wd, base_spin=base_spin, top_spin=top_spin,
                   min_sin=min_sin, t=motion.t[sl])
    # The platform's terms are per-sample arithmetic (cache-resident per chunk).
    pw = platform_wrench(mm, p, rc, v, w, vd, wd, bc)
    qp = np.concatenate([pw.fp[:, 0], (cross(pw.c, pw.fp) + pw.np_)[:, 0]])
    mop = (cross(pw.xp, pw.fp) + pw.np_)[:, 0] if inp.elev else None
    phid, phidd = relative_spin(st, variant)
    # The rotor groups share the cylinder's rotation Jacobian J_w + s k_c^T apart from
    # their spin, whose term the nut force F collects (analytic.drive): their moment is
    # lumped into the cylinder's (bwq), folded in directly where n1 alone is not needed.
    dc = DriveChunk(dp, st, bc, variant, phid, phidd) if dp is not None else None
    fold = dc is not None and not inp.moving and not out.extras
    bw = body_wrenches(mm, st, variant, p, rc, v, w, vd, wd, bc, geom.b,
                       platform=pw,
                       n1_axial=(dc.axial_sum, dc.gyro_sum) if fold else None)
    bwq = replace(bw, n1=bw.n1 + dc.n_extra) if dc is not None and not fold else None
    if inp.WX is not None:  # an applied wrench about p: Q gains W, M_O its moment
        qp += inp.WX[:, sl]
        if inp.elev:
            mop = mop + cross(inp.PAX[:, sl], inp.WX[0:3, sl]) + inp.WX[3:6, sl]
    q, mo, lf = _generalised_force(st, bwq or bw, variant, mm, geom, inp.elev, qp, mop,
                                   inp.PAX[:, sl])
    jt = force_jacobian_transpose(st, variant, geom.h1, None if dp is None
                                  else dp.screw_lead, np.empty((6, 6, q.shape[1])))
    tau_c, c = _solve(jt, q, condition_norm, motion.t[sl])
    out.tau[:, sl] = tau_c
    out.cond[sl] = c
    out.leg_len[:, sl], out.leg_rate[:, sl] = st.length, st.rate
    out.prr[:, sl] = phid
    if out.prr_dot is not None:
        out.prr_dot[:, sl] = phidd
    if out.angle is not None:
        nc = sl.stop - sl.start
        out.angle[:, sl] = relative_cross_axis_angle(geom.h1, st.h4, st.u4, st.c1, st.c4,
                                                     out.home_cs[0][:, :nc],
                                                     out.home_cs[1][:, :nc])
    if dc is not None:
        out.t_motor[:, sl], out.w_motor[:, sl] = dc.motor_torque(tau_c), dc.speed
    if inp.elev:
        ce, se = inp.CE[sl], inp.SE[sl]
        out.drive[sl, 0] = -mo[0]
        out.drive[sl, 1] = -(ce * mo[1] - se * mo[2])
    if out.reactions:
        sn1 = lf.sn1
        if sn1 is None:  # no base spin term: s.n1 (s.(n1 + n2) where they spin together)
            n1q = (bwq or bw).n1
            sn1 = dot(st.s, n1q) if lf.sn2 is not None else dot(st.s, n1q + bw.n2)
        lr = leg_reactions(variant, st, bw, tau_c, jt[:3], lf.y,
                           geom.h1_tiled(sl.stop - sl.start), sn1, lf.sn2,
                           None if dc is None else dc.screw_torque(tau_c))
        for key, val in (("tf", lr.top_force), ("tm", lr.top_moment),
                         ("bf", lr.base_force), ("bm", lr.base_moment)):
            out.rx[key][..., sl] = val
    if out.extras:
        _store_extras(out.ex, sl, mm, st, bc, bw, pw, p, rc, dc)


def _solve(jt: np.ndarray, q: np.ndarray, condition_norm: str | None, t: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
    """``tau`` (6, n) from ``J^T tau = -q`` and the condition number (n,) of ``J``
    (``q`` is overwritten); :class:`SingularJacobianError` naming the first time ``t`` (s)
    at or above :data:`MAX_CONDITION`."""
    if condition_norm == "fro":
        # One elimination gives tau and the inverse's norm (analytic.linalg6).
        np.negative(q, out=q)
        tau_c, c = solve_with_condition(jt, q)
    else:
        tau_c = solve6(jt, -q[:, None, :])[:, 0]
        c = (condition_number(jt, norm=condition_norm) if condition_norm is not None
             else np.where(np.isfinite(tau_c.sum(0)), 1.0, np.inf))
    bad = ~(c < MAX_CONDITION)
    if np.any(bad):
        kb = int(np.argmax(bad))
        raise SingularJacobianError(
            f"actuator Jacobian J_p is singular at t = {t[kb]:.6g} s "
            f"(condition number {c[kb]:.3g} >= {MAX_CONDITION:g})")
    return tau_c, c


def _store_extras(ex: dict[str, np.ndarray], sl: slice, mm: MassModel, st, bc: BaseChunk,
                  bw, pw, p: np.ndarray, rc: np.ndarray, dc: DriveChunk | None) -> None:
    """The per-body inertia wrenches and spins of the samples ``sl`` into ``ex``."""
    ex["platform_wrench"][0:3, sl], ex["platform_wrench"][3:6, sl] = bw.fp[:, 0], bw.np_[:, 0]
    for key, f, m in (("cylinder_wrench", bw.f1, bw.n1), ("piston_wrench", bw.f2, bw.n2),
                      ("yoke_wrench", *_yoke_wrench(
                          mm, st, bc, p, rigid_moment(rc, mm.yoke_inertia, pw.wp, pw.wdp)))):
        ex[key][0:3, :, sl], ex[key][3:6, :, sl] = f, m
    ex["lam_c"][:, sl], ex["lam_p"][:, sl] = bw.lam_c, bw.lam_p
    if dc is not None:
        ex["rotor_moment"][..., sl], ex["screw_moment"][..., sl] = dc.n_rotor, dc.n_screw


def _result(params: PlatformParams, motion: Motion, variant: str, out: _Outputs,
            wext: np.ndarray | None, condition_norm: str | None, path: str) -> Result:
    """The :class:`Result` of the filled ``out``, with the passive rotation's angle."""
    phi, phi_how = passive_rotation(params, motion, variant, out.prr.T,
                                    None if out.prr_dot is None else out.prr_dot.T,
                                    None if out.angle is None else out.angle.T, from_home=True)
    meta = _meta(params, motion, variant, condition_norm, phi_how, path)
    rx = {k: v.transpose(2, 1, 0) for k, v in out.rx.items()}
    ex = {k: v.T for k, v in out.ex.items()}
    return Result(
        t=np.array(motion.t), actuator_force=out.tau.T, leg_length=out.leg_len.T,
        leg_rate=out.leg_rate.T, drive_torque=out.drive,
        top_joint_force=rx.get("tf"), top_joint_moment=rx.get("tm"),
        base_joint_force=rx.get("bf"), base_joint_moment=rx.get("bm"),
        passive_rotation_rate=out.prr.T, passive_rotation=phi,
        motor_torque=None if out.t_motor is None else out.t_motor.T,
        motor_speed=None if out.w_motor is None else out.w_motor.T,
        condition=out.cond if condition_norm is not None else None,
        external_wrench=wext, extras=ex, meta=meta)


def _meta(params: PlatformParams, motion: Motion, variant: str, condition_norm: str | None,
          phi_how: str, path: str) -> dict:
    """``Result.meta`` of :func:`inverse_dynamics`."""
    from nsrt_sim import __version__ as nsrt_version

    dp = params.drive
    return {"engine": "analytic", "variant": variant, "params": params.name,
            "params_sha256": params.sha256, "params_source": params.source,
            "condition_norm": condition_norm,
            "condition_kind": None if condition_norm is None
            else f"{condition_norm}_{'Jp' if dp is None else 'JF'}",
            "passive_rotation": f"{variant}: {phi_how}",
            "drive": None if dp is None else {
                "screw_lead_m": dp.screw_lead, "gear_ratio": dp.gear_ratio,
                "rotor_inertia_kg_m2": dp.rotor_inertia,
                "screw_inertia_kg_m2": dp.screw_inertia},
            "path": path, "numpy": np.__version__,
            "nsrt_sim": nsrt_version, "motion": motion.name}


def _compiled_result(params: PlatformParams, motion: Motion, variant: str,
                     min_sin: float) -> Result:
    """Forces-only :func:`inverse_dynamics` by the compiled per-sample loop
    (:mod:`analytic.reference`)."""
    out = loop_arrays(params, motion, variant, min_sin=min_sin, compiled=True)
    # the loop's angle is phi already (home subtracted and wrapped as passive_rotation does)
    phi, phi_how = passive_rotation(params, motion, variant, out["passive_rotation_rate"],
                                    out["passive_rotation_acc"], out["passive_rotation"],
                                    from_home=True)
    elev = isinstance(params.mount, ElevationMount)
    drv = params.drive is not None
    return Result(
        t=np.array(motion.t), actuator_force=out["actuator_force"],
        leg_length=out["leg_length"], leg_rate=out["leg_rate"],
        drive_torque=out["drive_torque"] if elev else None,
        passive_rotation_rate=out["passive_rotation_rate"], passive_rotation=phi,
        motor_torque=out["motor_torque"] if drv else None,
        motor_speed=out["motor_speed"] if drv else None,
        condition=None, extras={},
        meta=_meta(params, motion, variant, None, phi_how, "numba"))


def _yoke_wrench(mm: MassModel, st, bc: BaseChunk, p: np.ndarray,
                 moment: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inertia wrench (3, 6, n) x2 of each yoke (part of the composite platform) about a_i;
    ``moment`` (3, 1, n) is the yokes' common rigid-body moment (:func:`rigid_moment`)."""
    a = st.aa
    if bc.om is not None:
        x = p + st.r - mm.axis_point[:, None, None]
        a = a + cross(bc.omd, x) + cross(bc.om, cross(bc.om, x) + 2.0 * st.va)
    f = mm.yoke_mass * (bc.g - a)
    return f, moment
