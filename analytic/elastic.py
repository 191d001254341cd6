"""Elastic legs at one pose: tangent stiffness, static deflection and modes (pure numpy).

Every leg carries one axial spring between the nut and the piston (k(l) of
:mod:`nsrt_sim.params.stiffness`); the motors are held (``hold="locked"``) or by the
forward simulation's PD (``hold="servo"``, drive train required, gains
:func:`nsrt_sim.params.servo.pd_gains`). The spring's extension, the equilibrium, the
tangent stiffness and its coordinates, and the servo hold: docs/physics-notes.md section
10 ("Elastic legs").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nsrt_sim.kinematics.rotations import matrix_to_rotvec, rotvec_to_matrix, skew
from nsrt_sim.params import DriveParams, PlatformParams
from nsrt_sim.params.servo import DEFAULT_DAMPING_RATIO, DEFAULT_SERVO_FREQUENCY, pd_gains
from nsrt_sim.params.stiffness import leg_stiffness as _lumped_stiffness
from nsrt_sim.results.elastic import (
    HOLDS,
    Modes,
    StaticDeflection,
    check_elevation,
    check_hold,
    check_number,
    check_pose,
    check_servo_option,
    check_stiffness,
    check_wrench,
    servo_frequency_for,
)

from .bodies import MassModel

__all__ = ["HOLDS", "Modes", "StaticDeflection", "leg_stiffness", "modes", "static_deflection",
           "stiffness_matrix"]

#: The hold modes of the motors.
#: Most Newton iterations of the static equilibrium before it is reported as not converged.
MAX_NEWTON = 30
#: Step of the complex-step derivative (any tiny value: the real part is not used).
_CS_STEP = 1e-30


# --------------------------------------------------------------------------- checks

# --------------------------------------------------------------------------- model

@dataclass(frozen=True)
class _Model:
    """Everything the statics need, in plain arrays (legs first)."""

    b: np.ndarray          # (6, 3) m, base joints in B
    a: np.ndarray          # (6, 3) m, platform joints in P
    h1: np.ndarray         # (6, 3) base U-joint first axes in B
    h4: np.ndarray         # (6, 3) top U-joint platform axes in P
    alpha: float           # m/rad, p / 2 pi (0 without a drive train)
    g: np.ndarray          # (3,) m/s^2, gravity in B
    mass: MassModel
    axial_c: float         # kg m^2, cylinder group's axial inertia (rotor, screw held)


def _model(params: PlatformParams, elevation: float | None) -> _Model:
    drive = params.drive
    alpha = 0.0 if drive is None else drive.screw_lead / (2.0 * math.pi)
    mm = MassModel.of(params)
    axial_c = params.cylinder.inertia_axial
    if drive is not None:  # locked motor: rotor and screw spin with the cylinder
        axial_c += drive.rotor_inertia + drive.screw_inertia
    return _Model(np.asarray(params.base_joints), np.asarray(params.platform_joints),
                  np.asarray(params.base_axes), np.asarray(params.platform_axes), alpha,
                  params.gravity_in_base(elevation)[0], mm, axial_c)


@dataclass(frozen=True)
class _Legs:
    """Leg geometry at one configuration (leading batch axes allowed; complex-safe)."""

    r: np.ndarray    # (..., 6, 3) R a_i
    s: np.ndarray    # (..., 6, 3) unit leg vectors
    length: np.ndarray  # (..., 6) leg lengths
    h4: np.ndarray   # (..., 6, 3) R h4_i
    c1: np.ndarray   # (..., 6) h1 . s
    c4: np.ndarray   # (..., 6) h4 . s


def _dot(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.sum(x * y, axis=-1)


def _cross(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Cross product over the last axis (broadcasting), without np.cross's axis moves."""
    x0, x1, x2 = x[..., 0], x[..., 1], x[..., 2]
    y0, y1, y2 = y[..., 0], y[..., 1], y[..., 2]
    return np.stack([x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0], -1)


def _legs(m: _Model, p: np.ndarray, R: np.ndarray) -> _Legs:
    """p (..., 3), R (..., 3, 3) -> :class:`_Legs` (no norms: complex steps pass)."""
    r = np.einsum("...jk,ik->...ij", R, m.a)
    d = p[..., None, :] + r - m.b
    ln = np.sqrt(_dot(d, d))
    s = d / ln[..., None]
    h4 = np.einsum("...jk,ik->...ij", R, m.h4)
    return _Legs(r, s, ln, h4, _dot(m.h1, s), _dot(h4, s))


def _rows(t: np.ndarray, r: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
    """Gradient rows [t, r x t (+ extra)] (..., 6, 6) of a function whose change is
    ``t . dd`` for the joint point moving by dd = dp + dtheta x r."""
    mom = _cross(r, t)
    if extra is not None:
        mom = mom + extra
    return np.concatenate([t, mom], axis=-1)


def _phi(m: _Model, lg: _Legs) -> np.ndarray:
    """Cross-axis angle (6,) rad of the U-joints (docs/drivetrain-notes.md section 2)."""
    y = _dot(lg.s, _cross(m.h1, lg.h4))
    x = _dot(m.h1, lg.h4) - lg.c1 * lg.c4
    return np.arctan2(y, x)


def _phi_gradient(m: _Model, lg: _Legs) -> np.ndarray:
    """(..., 6, 6) rows ``k_p - k_c`` of the passive rotation (docs/drivetrain-notes.md
    section 3; :func:`analytic.drive.force_jacobian_transpose` without the lead)."""
    d1 = 1.0 - lg.c1 * lg.c1
    d4 = 1.0 - lg.c4 * lg.c4
    u1 = _cross(m.h1, lg.s)
    u4 = _cross(lg.h4, lg.s)
    y = ((lg.c4 / d4)[..., None] * u4 - (lg.c1 / d1)[..., None] * u1) / lg.length[..., None]
    return _rows(y, lg.r, (lg.s - lg.c4[..., None] * lg.h4) / d4[..., None])


def _spring_gradient(m: _Model, lg: _Legs) -> np.ndarray:
    """J_F (..., 6, 6): rows grad q_i = [s, r x s] + alpha (k_p - k_c)^T."""
    jf = _rows(lg.s, lg.r)
    if m.alpha:
        jf = jf + m.alpha * _phi_gradient(m, lg)
    return jf


def _q(m: _Model, lg: _Legs) -> np.ndarray:
    """Spring coordinate q_i = l_i + alpha phi_i (6,) m."""
    return lg.length + m.alpha * _phi(m, lg) if m.alpha else lg.length.copy()


def _b_matrix(r: np.ndarray) -> np.ndarray:
    """(6, 3, 6) B_i = [I, -[r_i]x]: dd_i = B_i dx."""
    return np.concatenate([np.broadcast_to(np.eye(3), r.shape[:-1] + (3, 3)), -skew(r)], -1)


def _rot_block(x: np.ndarray) -> np.ndarray:
    """(..., 3, 3) -> (..., 6, 6) with x in the rotation-rotation block."""
    out = np.zeros(x.shape[:-2] + (6, 6))
    out[..., 3:, 3:] = x
    return out


def _turning(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """d(r x v)/d dtheta at fixed v for r turning with the platform: ``r v^T - (r.v) I``."""
    return (r[..., :, None] * v[..., None, :]
            - _dot(r, v)[..., None, None] * np.eye(3))


def _length_curvature(lg: _Legs, B: np.ndarray) -> np.ndarray:
    """D(l_i) (6, 6, 6) = d(grad l_i)/dx = rot[r s^T - (r.s) I] + B^T (P / l) B."""
    P = (np.eye(3) - lg.s[:, :, None] * lg.s[:, None, :]) / lg.length[:, None, None]
    return _rot_block(_turning(lg.r, lg.s)) + np.einsum("iaj,iab,ibk->ijk", B, P, B)


def _phi_curvature(m: _Model, p: np.ndarray, R: np.ndarray) -> np.ndarray:
    """D(phi_i) (6, 6, 6): complex-step derivative of :func:`_phi_gradient` along the six
    twist directions (p + i h e_j; R -> (I + i h [e_j]x) R), exact to round-off."""
    h = _CS_STEP
    pc = np.broadcast_to(p.astype(complex), (6, 3)).copy()
    pc[np.arange(3), np.arange(3)] += 1j * h
    Rc = np.broadcast_to(R.astype(complex), (6, 3, 3)).copy()
    Rc[3:] += 1j * h * (skew(np.eye(3)) @ R)
    g = _phi_gradient(m, _legs(m, pc, Rc))        # (6 dirs, 6 legs, 6)
    return np.moveaxis(g.imag / h, 0, -1)         # (legs, rows, dirs)


def _gravity(m: _Model, lg: _Legs, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Generalised gravity force Q_g (6,) and D_g = -dQ_g/dx (6, 6) of every body.

    Platform with yokes (mass M at r_c = R c_P) and the piston's point part (mass m2 at the
    top joint r_i): ``Q = m [g; r x g]``, ``-dQ/dx = -m rot[r g^T - (g.r) I]``. Leg-direction
    parts (cylinder ``+m1 e1 s``, piston ``-m2 e2 s``): ``Q = c B^T (P g / l)`` with
    ``d(P g / l)/dd = -[(s.g) P + s gp^T + gp s^T] / l^2`` (gp = P g).
    """
    mm, g = m.mass, m.g
    rc = R @ mm.platform_com
    Q = mm.platform_mass * np.concatenate([g, _cross(rc, g)])
    D = -mm.platform_mass * _rot_block(_turning(rc, g))
    # Piston point part at the top joints.
    Q = Q + mm.m2 * np.concatenate([6 * g, _cross(lg.r, g).sum(0)])
    D = D - mm.m2 * _rot_block(_turning(lg.r, g).sum(0))
    # Leg-direction parts.
    coef = mm.m1 * mm.e1 - mm.m2 * mm.e2
    if coef:
        s, ln = lg.s, lg.length
        gs = s @ g
        gp = g - s * gs[:, None]
        v = gp / ln[:, None]
        Q = Q + coef * _rows(v, lg.r).sum(0)
        B = _b_matrix(lg.r)
        P = np.eye(3) - s[:, :, None] * s[:, None, :]
        dv = -(gs[:, None, None] * P + s[:, :, None] * gp[:, None, :]
               + gp[:, :, None] * s[:, None, :]) / (ln**2)[:, None, None]
        dQ = _rot_block(_turning(lg.r, v)) + np.einsum("iaj,iab,ibk->ijk", B, dv, B)
        D = D - coef * dQ.sum(0)
    return Q, D


# --------------------------------------------------------------------------- state

@dataclass(frozen=True)
class _State:
    p: np.ndarray
    R: np.ndarray
    legs: _Legs
    jf: np.ndarray       # (6, 6)
    e: np.ndarray        # (6,) m
    force: np.ndarray    # (6,) N
    residual: np.ndarray  # (6,) Q


def _state(m: _Model, k: np.ndarray, q_cmd: np.ndarray, w: np.ndarray, p: np.ndarray,
           R: np.ndarray) -> _State:
    lg = _legs(m, p, R)
    jf = _spring_gradient(m, lg)
    e = _q(m, lg) - q_cmd
    f = -k * e
    qg, _ = _gravity(m, lg, R)
    return _State(p, R, lg, jf, e, f, jf.T @ f + qg + w)


def _tangent(m: _Model, k: np.ndarray, st: _State) -> np.ndarray:
    """K = J_F^T diag(k) J_F - sum F_i D(q_i) + D_g at the state (6, 6)."""
    lg = st.legs
    Dq = _length_curvature(lg, _b_matrix(lg.r))
    if m.alpha:
        Dq = Dq + m.alpha * _phi_curvature(m, st.p, st.R)
    _, Dg = _gravity(m, lg, st.R)
    return (st.jf.T * k) @ st.jf - np.einsum("i,ijk->jk", st.force, Dq) + Dg


@dataclass(frozen=True)
class _Servo:
    """The servo hold's data at the commanded pose (docs/physics-notes.md, "Elastic legs")."""

    ratio: float             # N, motor turns per screw turn
    kp: np.ndarray           # (6,) N m/rad at the motor
    kv: np.ndarray           # (6,) N m s/rad at the motor
    m_eff: np.ndarray        # (6,) kg m^2, rigid effective inertia at each motor
    f_ff: np.ndarray         # (6,) N, leg forces of the feed-forward (rigid, gravity)
    compliance: np.ndarray   # (6,) m/N, (alpha / N)^2 / kp, the servo along the leg


@dataclass(frozen=True)
class _Setup:
    m: _Model
    k: np.ndarray        # (6,) N/m, the springs
    k_leg: np.ndarray    # (6,) N/m, what the platform meets (spring, servo in series)
    q_ref: np.ndarray    # (6,) m, leg coordinate where the leg force is zero
    p0: np.ndarray
    R0: np.ndarray
    servo: _Servo | None
    damping: float       # N s/m


def _motion_mass(m: _Model, lg: _Legs, R: np.ndarray, drive: DriveParams) -> np.ndarray:
    """Mass matrix (12, 12) in ``[platform twist, motor angle rates]`` (servo hold).

    The rotor (J_R) spins at ``lam_c + thetadot_m``, the screw (J_S) at ``lam_c +
    thetadot_m / N`` (docs/drivetrain-notes.md section 1); their ``lam_c`` parts are the
    locked mass matrix's.
    """
    M, kc = _mass_matrix(m, lg, R)
    jr, js, n = drive.rotor_inertia, drive.screw_inertia, drive.gear_ratio
    out = np.zeros((12, 12))
    out[:6, :6] = M
    out[:6, 6:] = (jr + js / n) * kc.T
    out[6:, :6] = out[:6, 6:].T
    out[6:, 6:] = np.eye(6) * (jr + js / n**2)
    return out


def _rigid_motor_inertia(m: _Model, lg: _Legs, R: np.ndarray, jf: np.ndarray,
                         drive: DriveParams) -> np.ndarray:
    """Effective inertia (6,) kg m^2 at each motor of the RIGID mechanism: the diagonal of
    its mass matrix in the motor angles, ``T^-T [I; T]^T M12 [I; T] T^-1`` with
    ``thetadot_m = T xdot``, ``T = (N / alpha) J_F`` (what the forward simulation's
    ``(G A G^T)^-1`` is for a fixed base)."""
    T = (drive.gear_ratio / m.alpha) * jf
    A = np.vstack([np.eye(6), T])
    Ti = np.linalg.inv(T)
    return np.diag(Ti.T @ (A.T @ _motion_mass(m, lg, R, drive) @ A) @ Ti).copy()


def _setup(params: PlatformParams, pose: object, elevation: object, azimuth: object,
           hold: object, servo_frequency: object = DEFAULT_SERVO_FREQUENCY,
           damping_ratio: object = DEFAULT_DAMPING_RATIO) -> _Setup:
    check_stiffness(params)
    hold = check_hold(params, hold)
    f = check_servo_option(servo_frequency, "servo_frequency")
    zeta = check_servo_option(damping_ratio, "damping_ratio", zero_ok=True)
    e = check_elevation(params, elevation)
    check_number(azimuth, "azimuth", "rad")  # gravity in B does not depend on the azimuth
    p0, R0 = check_pose(params, pose)
    m = _model(params, e)
    lg = _legs(m, p0, R0)
    lmin, lmax = np.asarray(params.leg_length_min), np.asarray(params.leg_length_max)
    bad = np.flatnonzero((lg.length < lmin - 1e-9) | (lg.length > lmax + 1e-9))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"pose leaves the stroke: leg {i + 1} length {lg.length[i]:.6g} m "
                         f"not in [{lmin[i]:.6g}, {lmax[i]:.6g}] m")
    k = _lumped_stiffness(params.stiffness, lg.length)
    q_cmd = _q(m, lg)
    damping = params.stiffness.damping
    if hold == "locked":
        return _Setup(m, k, k, q_cmd, p0, R0, None, damping)
    drive = params.drive
    jf = _spring_gradient(m, lg)
    f_ff = np.linalg.solve(jf.T, -_gravity(m, lg, R0)[0])
    m_eff = _rigid_motor_inertia(m, lg, R0, jf, drive)
    kp, kv = pd_gains(m_eff, f, zeta)
    c_s = (m.alpha / drive.gear_ratio) ** 2 / kp
    servo = _Servo(drive.gear_ratio, kp, kv, m_eff, f_ff, c_s)
    # Spring and servo in series: F = -k_leg (q - q_cmd - c_s F_ff).
    return _Setup(m, k, k / (1.0 + k * c_s), q_cmd + c_s * f_ff, p0, R0, servo, damping)


def _solve(m: _Model, k: np.ndarray, q_ref: np.ndarray, w: np.ndarray, p0: np.ndarray,
           R0: np.ndarray) -> tuple[_State, np.ndarray, _State]:
    """Q(x) = 0 from the commanded pose: chord iterations with the tangent there (it
    differs from the final one by the load terms, ~1e-5 relative, the contraction rate),
    then the tangent at the equilibrium. Returns the equilibrium, K there and the state at
    the commanded pose."""
    st0 = st = _state(m, k, q_ref, w, p0, R0)
    lu = np.linalg.inv(_tangent(m, k, st0))
    scale = 1.0 + float(np.abs(st0.residual).max())
    for _ in range(MAX_NEWTON):
        dx = lu @ st.residual
        st = _state(m, k, q_ref, w, st.p + dx[:3], rotvec_to_matrix(dx[3:]) @ st.R)
        if np.abs(dx).max() <= 1e-15 * (1.0 + np.abs(st.p).max()) or \
                np.abs(st.residual).max() <= 1e-13 * scale:
            return st, _tangent(m, k, st), st0
    raise RuntimeError(f"static equilibrium: no convergence in {MAX_NEWTON} iterations "
                       f"(residual {np.abs(st.residual).max():.3g})")


# --------------------------------------------------------------------------- public

def leg_stiffness(params: PlatformParams, leg_lengths: np.ndarray) -> np.ndarray:
    """Lumped axial stiffness k(l) of each leg (N/m),
    :func:`nsrt_sim.params.stiffness.leg_stiffness`.

    Parameters
    ----------
    params : PlatformParams, with a ``[stiffness]`` table
    leg_lengths : (...) m

    Returns
    -------
    (...) N/m
    """
    check_stiffness(params)
    return _lumped_stiffness(params.stiffness, leg_lengths)




def stiffness_matrix(params: PlatformParams, pose: np.ndarray | None,
                     elevation: float | None, azimuth: float = 0.0,
                     hold: str = "locked", *,
                     servo_frequency: float | None = None,
                     damping_ratio: float = DEFAULT_DAMPING_RATIO) -> np.ndarray:
    """Tangent stiffness (6, 6) of the static equilibrium under gravity about the platform
    origin.

    Parameters
    ----------
    params : PlatformParams, with a ``[stiffness]`` table
    pose : (6,) commanded pose [x, y, z (m), roll, pitch, yaw (rad)], None: home
    elevation : rad (a fixed mount ignores it: None or a number)
    azimuth : rad (gravity in B does not depend on it)
    hold : "locked" (every motor angle held) or "servo" (drive train required: each
        motor held by the forward simulation's PD, gains :func:`nsrt_sim.params.servo.pd_gains`
        from the rigid effective inertia at the motor at the commanded pose, with the
        feed-forward of the rigid static forces, i.e. of gravity)
    servo_frequency : Hz, servo bandwidth of the gains (servo hold only); None: the
        smaller of 20 Hz and a third of the lowest locked mode (an explicit one above
        that third warns: :func:`nsrt_sim.params.servo.servo_bandwidth`)
    damping_ratio : servo damping ratio of the gains (servo hold only)

    Returns
    -------
    (6, 6) ``K = -dQ/dx`` at the deflected equilibrium: rows N and N m, columns per m of
    the platform origin's displacement and per rad of the rotation vector (base
    coordinates, left-multiplied). Elastic term ``J_F^T diag(k) J_F`` (servo: k the spring
    and the servo ``kp (2 pi N / p)^2`` in series), leg-force term ``-sum F_i D(q_i)`` and
    gravity term; symmetric up to round-off (all loads conservative).
    """
    f, su = _held(params, pose, elevation, azimuth, hold, servo_frequency, damping_ratio)
    return _solve(su.m, su.k_leg, su.q_ref, np.zeros(6), su.p0, su.R0)[1]


def _held(params: PlatformParams, pose: np.ndarray | None, elevation: float | None,
          azimuth: float, hold: str, servo_frequency: float | None, damping_ratio: float
          ) -> tuple[float | None, _Setup]:
    """The servo bandwidth the hold uses (Hz, None for the locked hold;
    :func:`nsrt_sim.results.elastic.servo_frequency_for`) and the model set up for it."""
    f = servo_frequency_for(params, hold, servo_frequency,
                            lambda: modes(params, elevation, pose, azimuth).frequency[0])
    return f, _setup(params, pose, elevation, azimuth, hold,
                     DEFAULT_SERVO_FREQUENCY if f is None else f, damping_ratio)


def static_deflection(params: PlatformParams, elevation: float | None,
                      pose: np.ndarray | None = None, azimuth: float = 0.0,
                      external_wrench: np.ndarray | None = None,
                      hold: str = "locked", *,
                      servo_frequency: float | None = None,
                      damping_ratio: float = DEFAULT_DAMPING_RATIO) -> StaticDeflection:
    """Nonlinear static equilibrium under the gravity of every body and an optional wrench.

    Parameters
    ----------
    params : PlatformParams, with a ``[stiffness]`` table
    elevation : rad (a fixed mount ignores it: None or a number)
    pose : (6,) commanded pose [x, y, z (m), roll, pitch, yaw (rad)], None: home
    azimuth : rad (gravity in B does not depend on it)
    external_wrench : (6,) [force (N), moment (N m)] on the platform at its origin, base
        coordinates, constant; None: none
    hold : "locked" (every motor angle held) or "servo" (drive train required: each
        motor held by the forward simulation's PD, gains :func:`nsrt_sim.params.servo.pd_gains`
        from the rigid effective inertia at the motor at the commanded pose, with the
        feed-forward of the rigid static forces, i.e. of gravity)
    servo_frequency : Hz, servo bandwidth of the gains (servo hold only); None: the
        smaller of 20 Hz and a third of the lowest locked mode (an explicit one above
        that third warns: :func:`nsrt_sim.params.servo.servo_bandwidth`)
    damping_ratio : servo damping ratio of the gains (servo hold only)

    Returns
    -------
    StaticDeflection
    """
    f, su = _held(params, pose, elevation, azimuth, hold, servo_frequency, damping_ratio)
    w = check_wrench(external_wrench)
    st, K, st0 = _solve(su.m, su.k_leg, su.q_ref, w, su.p0, su.R0)
    p0, R0 = su.p0, su.R0
    first = np.linalg.solve((st0.jf.T * su.k_leg) @ st0.jf, st0.residual)
    vtx = (np.zeros(3) if params.workspace is None
           else np.asarray(params.workspace.vertex, dtype=float))
    plat = np.concatenate([st.p - p0, matrix_to_rotvec(st.R @ R0.T)])
    sv = su.servo
    motor = (np.zeros(6) if sv is None
             else (su.m.alpha / sv.ratio) * (sv.f_ff - st.force) / sv.kp)
    return StaticDeflection(
        platform=_ro(plat), vertex=_ro(st.p + st.R @ vtx - p0 - R0 @ vtx),
        leg_deflection=_ro(-st.force / su.k), leg_force=_ro(st.force), first_order=_ro(first),
        stiffness=_ro(K), leg_stiffness=_ro(su.k), motor_angle=_ro(motor),
        servo_frequency=f)


def _spins(m: _Model, lg: _Legs) -> tuple[np.ndarray, ...]:
    """Per leg: B (6, 3, 6), J_s, J_w (6, 3, 6), spin rows k_c, k_p (6, 6)."""
    s, ln = lg.s, lg.length
    B = _b_matrix(lg.r)
    P = np.eye(3) - s[:, :, None] * s[:, None, :]
    Js = P @ B / ln[:, None, None]
    Jw = skew(s) @ Js
    kc = (lg.c1 / (1.0 - lg.c1**2))[:, None] * np.einsum("iaj,ia->ij", Jw, m.h1)
    kp = np.einsum("iaj,ia->ij", Jw, lg.h4) * lg.c4[:, None]
    kp[:, 3:] += s - lg.c4[:, None] * lg.h4
    kp /= (1.0 - lg.c4**2)[:, None]
    return B, Js, Jw, kc, kp


def _mass_matrix(m: _Model, lg: _Legs, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mass matrix (6, 6) of every body in the platform twist coordinates at rest (locked
    motors), and the cylinder spin rows k_c (6, 6).

    Platform with yokes: ``M J_c^T J_c + rot[R I_c R^T]``, ``J_c = [I, -[R c_P]x]``. Per leg
    (``exact`` kinematics): ``sdot = J_s xdot``, ``J_s = (P / l) B``; ``w_perp = [s]x J_s
    xdot``; spins ``lam_c = k_c . xdot``, ``lam_p = k_p . xdot`` (physics-notes section 3);
    cylinder ``m1 e1^2 J_s^T J_s + In1 J_w^T J_w + Ia1 k_c k_c^T`` (Ia1 with the held rotor
    and screw), piston ``m2 (B - e2 J_s)^T (B - e2 J_s) + In2 J_w^T J_w + Ia2 k_p k_p^T``.
    """
    mm = m.mass
    rc = R @ mm.platform_com
    Jc = _b_matrix(rc)
    M = mm.platform_mass * Jc.T @ Jc + _rot_block(R @ mm.platform_inertia @ R.T)
    B, Js, Jw, kc, kp = _spins(m, lg)
    Jp = B - mm.e2 * Js
    M = M + (mm.m1 * mm.e1**2 * np.einsum("iaj,iak->jk", Js, Js)
             + (mm.in1 + mm.in2) * np.einsum("iaj,iak->jk", Jw, Jw)
             + m.axial_c * kc.T @ kc
             + mm.m2 * np.einsum("iaj,iak->jk", Jp, Jp)
             + mm.ia2 * kp.T @ kp)
    return M, kc


def modes(params: PlatformParams, elevation: float | None, pose: np.ndarray | None = None,
          azimuth: float = 0.0, hold: str = "locked", *,
          servo_frequency: float | None = None,
          damping_ratio: float = DEFAULT_DAMPING_RATIO) -> Modes:
    """Modes of the elastic hexapod about its static equilibrium under gravity.

    ``K phi = omega^2 M phi`` without damping; otherwise the eigenvalues of
    ``M ddz + C dz + K z = 0``. Locked: z the platform twist (6). Servo: z = [platform
    twist, motor angles] (12); the spring extension is ``e = J_F dx - (alpha / N) dtheta_m``,
    the PD adds kp and kv at the motors.

    Parameters
    ----------
    params : PlatformParams, with a ``[stiffness]`` table
    elevation : rad (a fixed mount ignores it: None or a number)
    pose : (6,) commanded pose [x, y, z (m), roll, pitch, yaw (rad)], None: home
    azimuth : rad (gravity in B does not depend on it)
    hold : "locked" (every motor angle held) or "servo" (drive train required: each
        motor held by the forward simulation's PD, gains :func:`nsrt_sim.params.servo.pd_gains`
        from the rigid effective inertia at the motor at the commanded pose, with the
        feed-forward of the rigid static forces, i.e. of gravity)
    servo_frequency : Hz, servo bandwidth of the gains (servo hold only); None: the
        smaller of 20 Hz and a third of the lowest locked mode (an explicit one above
        that third warns: :func:`nsrt_sim.params.servo.servo_bandwidth`)
    damping_ratio : servo damping ratio of the gains (servo hold only)

    Returns
    -------
    Modes
    """
    f, su = _held(params, pose, elevation, azimuth, hold, servo_frequency, damping_ratio)
    m = su.m
    st, K, _ = _solve(m, su.k_leg, su.q_ref, np.zeros(6), su.p0, su.R0)
    if su.servo is None:
        M = _mass_matrix(m, st.legs, st.R)[0]
        E = st.jf
    else:
        sv = su.servo
        g = m.alpha / sv.ratio
        E = np.hstack([st.jf, -g * np.eye(6)])           # de / dz
        Kx = K + (st.jf.T * (su.k - su.k_leg)) @ st.jf   # the spring alone on the twist
        K = np.zeros((12, 12))
        K[:6, :6] = Kx
        K[:6, 6:] = -g * st.jf.T * su.k
        K[6:, :6] = K[:6, 6:].T
        K[6:, 6:] = np.diag(su.k * g**2 + sv.kp)
        M = _motion_mass(m, st.legs, st.R, params.drive)
    C = su.damping * E.T @ E
    if su.servo is not None:
        C[6:, 6:] += np.diag(su.servo.kv)
    n = K.shape[0]
    if not np.any(C):
        lam, vec = _generalized_eigh(0.5 * (K + K.T), M)
        if lam[0] <= 0:
            raise ValueError(f"the equilibrium is unstable (eigenvalue {lam[0]:.3g} of "
                             "K phi = omega^2 M phi)")
        freq = np.sqrt(lam) / (2.0 * math.pi)
        return Modes(_ro(freq), _ro(np.zeros(n)), _ro(vec.T), _ro(M), _ro(K), _ro(C), f)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    ev, evec = np.linalg.eig(A)
    keep = ev.imag >= 0  # one of each conjugate pair (overdamped pairs are both real)
    ev, evec = ev[keep], evec[:n, keep]
    order = np.argsort(np.abs(ev))
    ev, evec = ev[order], evec[:, order]
    norm = np.sqrt(np.einsum("ji,jk,ki->i", evec.conj(), M, evec).real)
    out = np.array((evec / norm).T)
    out.flags.writeable = False
    return Modes(_ro(np.abs(ev) / (2.0 * math.pi)), _ro(-ev.real / np.abs(ev)), out,
                 _ro(M), _ro(K), _ro(C), f)


def _generalized_eigh(K: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``K v = lam M v`` (symmetric K, M positive definite): ascending lam, ``V^T M V = I``."""
    L = np.linalg.cholesky(M)
    Li = np.linalg.inv(L)
    lam, y = np.linalg.eigh(Li @ K @ Li.T)
    return lam, Li.T @ y


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a
