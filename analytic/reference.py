"""Per-sample implementation of the virtual-work model; compiled by numba when installed.

The same physics as :mod:`analytic.dynamics`, written from physics-notes sections 2-5 one
sample and one leg at a time, with 3-vectors as plain tuples. Each body's velocity
Jacobian with respect to the platform twist ``xdot = [v; w]`` is applied through its
transpose as written in the notes (``J_b^T y = [y; r x y]`` for a force at ``r``):

    J_c1 = (e1/l) P J_b,   J_c2 = ((l-e2)/l) P J_b + s s^T J_b,   P = 1 - s s^T,
    J_w = [s]x J_b / l  (so J_w^T n = J_b^T ((n x s)/l)),
    J_wc = J_w + s k_c^T,   J_wp = J_w + s k_p^T,

and ``J_p^T tau = -Q`` is solved per sample by Gaussian elimination with partial
pivoting. With a drive table (docs/drivetrain-notes.md) the loop adds the rotor and screw
groups as bodies of inertia ``J s s^T`` with the rotation Jacobians ``J_w + s (k_c + N
J_theta)^T`` and ``J_w + s (k_c + J_theta)^T``, solves ``N J_theta^T T = -Q`` for the motor
torques (``J_theta = (2 pi / p) J_p,row + (k_p - k_c)^T``) and takes the nut force from the
axial balances of the rotor and screw, ``F = (2 pi / p)[N (T - J_R lamdot_R) -
J_S lamdot_S]``. This arrangement (explicit rotor bodies, the motor-torque solve, one
sample at a time) is independent of the vectorised one, and the tests compare the two.

Compiled path: with numba installed (``pip install -e ".[fast]"``) the loop is compiled
once (``numba.njit(cache=True)``: the first call in a fresh environment compiles for a few
seconds and writes the machine code to ``__pycache__``; later processes load it) and
:func:`analytic.inverse_dynamics` uses it for forces-only calls (``reactions=False,
extras=False, condition_norm=None``). Setting the environment variable
``NSRT_SIM_NO_NUMBA=1`` (read at each call) switches it off: the same functions then run as
plain Python (a few thousand samples/s).
"""

from __future__ import annotations

import math
import os
import types

import numpy as np

from nsrt_sim.params import ElevationMount, PlatformParams
from nsrt_sim.trajectory import Motion

from .bodies import VARIANT_SPINS
from .kinematics import DEFAULT_MIN_SIN, SingularJacobianError, UJointSingularityError

#: Environment variable that switches the compiled path off when set to a non-empty value
#: other than "0".
NO_NUMBA_ENV = "NSRT_SIM_NO_NUMBA"

# Status codes of the loop (``status[0]``; ``status[1]`` the sample, ``status[2]`` the leg).
_OK, _BASE_SINGULAR, _TOP_SINGULAR, _JACOBIAN_SINGULAR = 0, 1, 2, 3


# ------------------------------------------------------------------- 3-vector tuples

def _v(a, i):
    return (a[i, 0], a[i, 1], a[i, 2])


def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _mul(c, a):
    return (c * a[0], c * a[1], c * a[2])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _matvec(m, a):
    return (m[0, 0] * a[0] + m[0, 1] * a[1] + m[0, 2] * a[2],
            m[1, 0] * a[0] + m[1, 1] * a[1] + m[1, 2] * a[2],
            m[2, 0] * a[0] + m[2, 1] * a[1] + m[2, 2] * a[2])


def _tmatvec(m, a):
    return (m[0, 0] * a[0] + m[1, 0] * a[1] + m[2, 0] * a[2],
            m[0, 1] * a[0] + m[1, 1] * a[1] + m[2, 1] * a[2],
            m[0, 2] * a[0] + m[1, 2] * a[1] + m[2, 2] * a[2])


# ------------------------------------------------------------------- bodies

def _absolute(x, r_eb, v_rel, a_rel, om, omd):
    """Absolute acceleration of a point at ``x`` (B) moving at ``v_rel``, ``a_rel`` relative
    to the base, which turns at ``om``, ``omd`` about ``r_eb``; and ``X = x - r_eb``."""
    X = _sub(x, r_eb)
    a = _add(_add(_cross(omd, X), _cross(om, _cross(om, X))),
             _add(_mul(2.0, _cross(om, v_rel)), a_rel))
    return a, X


def _spin(w_rel, wd_rel, om, omd):
    """Absolute angular velocity and acceleration from those relative to the base."""
    return _add(om, w_rel), _add(_add(omd, _cross(om, w_rel)), wd_rel)


def _axisym_moment(i_n, i_a, s, w, wd):
    """``-(I wd + w x I w)`` with ``I = i_n (1 - s s^T) + i_a s s^T``."""
    ws, wds = _dot(s, w), _dot(s, wd)
    iw = _add(_mul(i_n, _sub(w, _mul(ws, s))), _mul(i_a * ws, s))
    iwd = _add(_mul(i_n, _sub(wd, _mul(wds, s))), _mul(i_a * wds, s))
    return _mul(-1.0, _add(iwd, _cross(w, iw)))


def _rigid_moment(R, inertia, w, wd):
    """``-(I wd + w x I w)`` with ``I = R inertia R^T`` (inertia in platform axes)."""
    iw = _matvec(R, _matvec(inertia, _tmatvec(R, w)))
    iwd = _matvec(R, _matvec(inertia, _tmatvec(R, wd)))
    return _mul(-1.0, _add(iwd, _cross(w, iw)))


# ------------------------------------------------------------------- linear algebra

def _solve_in_place(a, x):
    """Solve ``a y = x`` (6x6, partial pivoting), y into x; a is overwritten. False if a
    pivot is zero or the result is not finite."""
    m = a.shape[0]
    for k in range(m):
        p = k
        for i in range(k + 1, m):
            if abs(a[i, k]) > abs(a[p, k]):
                p = i
        if a[p, k] == 0.0:
            return False
        if p != k:
            for j in range(m):
                a[k, j], a[p, j] = a[p, j], a[k, j]
            x[k], x[p] = x[p], x[k]
        for i in range(k + 1, m):
            f = a[i, k] / a[k, k]
            for j in range(k + 1, m):
                a[i, j] -= f * a[k, j]
            x[i] -= f * x[k]
    for k in range(m - 1, -1, -1):
        acc = x[k]
        for j in range(k + 1, m):
            acc -= a[k, j] * x[j]
        x[k] = acc / a[k, k]
    for k in range(m):
        if not math.isfinite(x[k]):
            return False
    return True


# ------------------------------------------------------------------- the loop

def _loop(P, R, V, W, VD, WD, E, ED, EDD, AD, ADD, elev, g_fixed, g_mag, r_eb,
          base_joints, platform_joints, base_axes, platform_axes,
          pl_mass, pl_com, pl_inertia, yk_mass, yk_inertia,
          cy_mass, e1, cy_in, cy_ia, pi_mass, e2, pi_in, pi_ia,
          has_drive, lead, ratio, j_rotor, j_screw,
          base_spin, top_spin, with_cyl, min_sin2,
          tau, drive, motor_t, motor_w, length, rate, prr, prr_dot, angle, status):
    """Every sample of a motion; outputs (N, ...) filled in place (see
    :func:`loop_arrays`); ``status`` (3,) int: code, sample, leg of the first failure."""
    zero = (0.0, 0.0, 0.0)
    ce = se = 0.0
    kk = 2.0 * math.pi / lead if has_drive else 0.0
    a = np.empty((6, 6))  # (N J_theta)^T or J_p^T, column i of leg i
    x = np.empty(6)
    axial = np.empty((6, 2))  # s.n of the rotor and screw groups
    for k in range(P.shape[0]):
        p, v, w, vd, wd = _v(P, k), _v(V, k), _v(W, k), _v(VD, k), _v(WD, k)
        Rk = R[k]
        if elev:
            ce, se = math.cos(E[k]), math.sin(E[k])
            om = (ED[k], AD[k] * ce, -AD[k] * se)
            omd = (EDD[k], ADD[k] * ce - AD[k] * ED[k] * se,
                   -ADD[k] * se - AD[k] * ED[k] * ce)
            g = (0.0, -g_mag * ce, g_mag * se)
        else:
            om = omd = zero
            g = (g_fixed[0], g_fixed[1], g_fixed[2])
        qf = qm = mo = zero  # Q = [qf; qm]; moment of all bodies about the world origin
        # Platform and yokes: rigid with the platform, J = J_b at the body's point c.
        for j in range(7):
            if j == 0:
                mass, c = pl_mass, _matvec(Rk, (pl_com[0], pl_com[1], pl_com[2]))
            else:
                mass, c = yk_mass, _matvec(Rk, _v(platform_joints, j - 1))
            acc, X = _absolute(_add(p, c), r_eb, _add(v, _cross(w, c)),
                               _add(_add(vd, _cross(wd, c)), _cross(w, _cross(w, c))), om, omd)
            f = _mul(mass, _sub(g, acc))
            wa, wda = _spin(w, wd, om, omd)
            n = _rigid_moment(Rk, pl_inertia if j == 0 else yk_inertia, wa, wda)
            qf = _add(qf, f)
            qm = _add(qm, _add(_cross(c, f), n))
            mo = _add(mo, _add(_cross(X, f), n))
        xdot_f, xdot_m = v, w
        for i in range(6):
            b, r = _v(base_joints, i), _matvec(Rk, _v(platform_joints, i))
            d = _sub(_add(p, r), b)
            ln = math.sqrt(_dot(d, d))
            s = _mul(1.0 / ln, d)
            va = _add(v, _cross(w, r))
            aa = _add(_add(vd, _cross(wd, r)), _cross(w, _cross(w, r)))
            ld = _dot(s, va)
            wp = _mul(1.0 / ln, _cross(s, va))
            ldd = _dot(s, aa) + ln * _dot(wp, wp)
            wdp = _mul(1.0 / ln, _sub(_cross(s, aa), _mul(2.0 * ld, wp)))
            sd = _cross(wp, s)
            sdd = _add(_cross(wdp, s), _cross(wp, sd))
            rs = _cross(r, s)
            # spin Jacobian rows k = [k_f; k_m] (lam = k.xdot) and spin rates
            kc_f = kc_m = zero
            lc = lcd = 0.0
            h1 = _v(base_axes, i)
            c1 = _dot(h1, s)
            if base_spin:
                d1 = 1.0 - c1 * c1
                if d1 < min_sin2:
                    status[0], status[1], status[2] = _BASE_SINGULAR, k, i
                    return
                lc = c1 * _dot(h1, wp) / d1
                c1d = _dot(h1, sd)
                lcd = (c1d * _dot(h1, wp) + c1 * _dot(h1, wdp) + 2.0 * c1 * c1d * lc) / d1
                # k_c = c1/(1 - c1^2) J_w^T h1 = J_b^T (c1/(1 - c1^2) (h1 x s)/l)
                kc_f = _mul(c1 / (d1 * ln), _cross(h1, s))
                kc_m = _cross(r, kc_f)
            h4 = _matvec(Rk, _v(platform_axes, i))
            c4 = _dot(h4, s)
            if with_cyl:
                kp_f, kp_m, lp, lpd = kc_f, kc_m, lc, lcd
            elif top_spin:
                d4 = 1.0 - c4 * c4
                if d4 < min_sin2:
                    status[0], status[1], status[2] = _TOP_SINGULAR, k, i
                    return
                h4d = _cross(w, h4)
                u = _sub(wp, w)
                lp = (c4 * _dot(h4, u) + _dot(w, s)) / d4
                c4d = _dot(h4d, s) + _dot(h4, sd)
                num_d = (c4d * _dot(h4, u) + c4 * (_dot(h4d, u) + _dot(h4, _sub(wdp, wd)))
                         + _dot(wd, s) + _dot(w, sd))
                lpd = (num_d + 2.0 * c4 * c4d * lp) / d4
                # k_p = [c4 (J_w^T h4 - [0; h4]) + [0; s]] / (1 - c4^2)
                kp_f = _mul(c4 / (d4 * ln), _cross(h4, s))
                kp_m = _add(_cross(r, kp_f), _mul(1.0 / d4, _sub(s, _mul(c4, h4))))
            else:
                kp_f = kp_m = zero
                lp = lpd = 0.0
            # cylinder (CoM b + e1 s) and piston (CoM b + (l - e2) s)
            le = ln - e2
            acc1, X1 = _absolute(_add(b, _mul(e1, s)), r_eb, _mul(e1, sd), _mul(e1, sdd),
                                 om, omd)
            f1 = _mul(cy_mass, _sub(g, acc1))
            w1, wd1 = _spin(_add(wp, _mul(lc, s)), _add(_add(wdp, _mul(lcd, s)), _mul(lc, sd)),
                            om, omd)
            n1 = _axisym_moment(cy_in, cy_ia, s, w1, wd1)
            acc2, X2 = _absolute(_add(b, _mul(le, s)), r_eb,
                                 _add(_mul(le, sd), _mul(ld, s)),
                                 _add(_add(_mul(le, sdd), _mul(2.0 * ld, sd)), _mul(ldd, s)),
                                 om, omd)
            f2 = _mul(pi_mass, _sub(g, acc2))
            w2, wd2 = _spin(_add(wp, _mul(lp, s)), _add(_add(wdp, _mul(lpd, s)), _mul(lp, sd)),
                            om, omd)
            n2 = _axisym_moment(pi_in, pi_ia, s, w2, wd2)
            # J_c1^T f1 + J_c2^T f2 + J_w^T (n1 + n2) = J_b^T y, plus k_c (s.n1) + k_p (s.n2)
            y = _add(_add(_mul(e1 / ln, _sub(f1, _mul(_dot(s, f1), s))),
                          _mul(le / ln, _sub(f2, _mul(_dot(s, f2), s)))),
                     _add(_mul(_dot(s, f2), s), _mul(1.0 / ln, _cross(_add(n1, n2), s))))
            sn1, sn2 = _dot(s, n1), _dot(s, n2)
            qf = _add(qf, _add(y, _add(_mul(sn1, kc_f), _mul(sn2, kp_f))))
            qm = _add(qm, _add(_cross(r, y), _add(_mul(sn1, kc_m), _mul(sn2, kp_m))))
            mo = _add(mo, _add(_add(_cross(X1, f1), n1), _add(_cross(X2, f2), n2)))
            length[k, i], rate[k, i] = ln, ld
            prr[k, i], prr_dot[k, i] = lp - lc, lpd - lcd
            # passive rotation before the home offset (analytic.drive.cross_axis_angle)
            angle[k, i] = math.atan2(_dot(s, _cross(h1, h4)), _dot(h1, h4) - c1 * c4)
            if has_drive:
                # J_theta = (2 pi / p) J_p,row + (k_p - k_c)^T
                jt_f = _add(_mul(kk, s), _sub(kp_f, kc_f))
                jt_m = _add(_mul(kk, rs), _sub(kp_m, kc_m))
                ths_d = _dot(jt_f, xdot_f) + _dot(jt_m, xdot_m)
                ths_dd = kk * ldd + (lpd - lcd)
                motor_w[k, i] = ratio * ths_d
                for col in range(2):
                    # rotor group (col 0) turns at N thetadot_s, screw group (col 1) at it
                    gear = ratio if col == 0 else 1.0
                    inertia = j_rotor if col == 0 else j_screw
                    lam_g = lc + gear * ths_d
                    wg, wdg = _spin(_add(wp, _mul(lam_g, s)),
                                    _add(_add(wdp, _mul(lcd + gear * ths_dd, s)),
                                         _mul(lam_g, sd)), om, omd)
                    n_g = _axisym_moment(0.0, inertia, s, wg, wdg)
                    sng = _dot(s, n_g)
                    # (J_w + s (k_c + gear J_theta)^T)^T n_g
                    yg = _mul(1.0 / ln, _cross(n_g, s))
                    qf = _add(qf, _add(yg, _mul(sng, _add(kc_f, _mul(gear, jt_f)))))
                    qm = _add(qm, _add(_cross(r, yg), _mul(sng, _add(kc_m, _mul(gear, jt_m)))))
                    mo = _add(mo, n_g)
                    axial[i, col] = sng
                row_f, row_m = _mul(ratio, jt_f), _mul(ratio, jt_m)
            else:
                row_f, row_m = s, rs
            for j in range(3):
                a[j, i], a[3 + j, i] = row_f[j], row_m[j]
        for j in range(3):
            x[j], x[3 + j] = -qf[j], -qm[j]
        if not _solve_in_place(a, x):
            status[0], status[1], status[2] = _JACOBIAN_SINGULAR, k, -1
            return
        for i in range(6):
            if has_drive:
                motor_t[k, i] = x[i]
                # F = (2 pi / p)[N (T + s.n_R) + s.n_S], s.n = -J lamdot (absolute)
                tau[k, i] = kk * (ratio * (x[i] + axial[i, 0]) + axial[i, 1])
            else:
                tau[k, i] = x[i]
        if elev:
            drive[k, 0] = -mo[0]
            drive[k, 1] = -(ce * mo[1] - se * mo[2])


_PLAIN = (_v, _add, _sub, _mul, _dot, _cross, _matvec, _tmatvec, _absolute, _spin,
          _axisym_moment, _rigid_moment, _solve_in_place, _loop)
_COMPILED_LOOP = None


def numba_available() -> bool:
    """True if numba is importable (the ``[fast]`` extra)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def compiled_enabled() -> bool:
    """True if the compiled loop is used: numba installed and ``NSRT_SIM_NO_NUMBA`` unset
    (or "0")."""
    return os.environ.get(NO_NUMBA_ENV, "0") in ("", "0") and numba_available()


def _compiled_loop():
    """The loop compiled by numba (once per process; machine code cached on disk)."""
    global _COMPILED_LOOP
    if _COMPILED_LOOP is None:
        import numba

        # The same functions, compiled: each is rebuilt over a namespace in which the
        # helpers it calls are their compiled versions.
        space = dict(globals())
        for f in _PLAIN:
            g = types.FunctionType(f.__code__, space, f.__name__, f.__defaults__)
            g.__qualname__, g.__module__ = f.__qualname__, f.__module__
            # error_model="numpy": a division by zero gives inf/nan (detected), no raise
            space[f.__name__] = numba.njit(cache=True, error_model="numpy")(g)
        _COMPILED_LOOP = space["_loop"]
    return _COMPILED_LOOP


def loop_arrays(params: PlatformParams, motion: Motion, variant: str = "exact", *,
                min_sin: float = DEFAULT_MIN_SIN,
                compiled: bool | None = None) -> dict[str, np.ndarray]:
    """Run the per-sample loop over a motion.

    Parameters
    ----------
    params, motion, variant : as :func:`analytic.inverse_dynamics`
    min_sin : U-joint singularity margin (sin of the angle between the leg and the axis)
    compiled : use the numba-compiled loop; None (default): :func:`compiled_enabled`

    Returns
    -------
    dict of (N, 6) arrays: ``actuator_force`` N (the nut force with a drive table),
    ``leg_length`` m, ``leg_rate`` m/s, ``passive_rotation_rate`` rad/s and its rate
    ``passive_rotation_acc`` rad/s^2 (lam_p - lam_c of the variant), ``cross_axis_angle`` rad
    (:func:`analytic.drive.cross_axis_angle`), ``motor_torque`` N m and ``motor_speed``
    rad/s (zero without a drive table); ``drive_torque`` (N, 2) N m (zero for a fixed mount).

    Raises
    ------
    UJointSingularityError, SingularJacobianError
        At the first singular sample, naming its time.
    """
    base_spin, top_spin, with_cyl = VARIANT_SPINS[variant]
    cy, pi, pl, yk, dp = params.cylinder, params.piston, params.platform, params.yoke, params.drive
    elev = isinstance(params.mount, ElevationMount)
    n = len(motion)
    f64 = np.float64

    def arr(x, shape):
        return np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=f64), shape))

    out = {k: np.zeros((n, 6)) for k in (
        "actuator_force", "leg_length", "leg_rate", "passive_rotation_rate",
        "passive_rotation_acc", "cross_axis_angle", "motor_torque", "motor_speed")}
    out["drive_torque"] = np.zeros((n, 2))
    status = np.zeros(3, dtype=np.int64)
    use = compiled_enabled() if compiled is None else bool(compiled)
    loop = _compiled_loop() if use else _loop
    loop(arr(motion.position, (n, 3)), arr(motion.rotation, (n, 3, 3)),
         arr(motion.velocity, (n, 3)), arr(motion.angular_velocity, (n, 3)),
         arr(motion.acceleration, (n, 3)), arr(motion.angular_acceleration, (n, 3)),
         *(arr(getattr(motion, k), (n,)) for k in (
             "elevation", "elevation_rate", "elevation_acc", "azimuth_rate", "azimuth_acc")),
         elev, arr(0.0 if elev else params.mount.gravity, (3,)),
         float(params.mount.gravity) if elev else 0.0,
         (0.0, 0.0, float(params.mount.axis_offset) if elev else 0.0),
         arr(params.base_joints, (6, 3)), arr(params.platform_joints, (6, 3)),
         arr(params.base_axes, (6, 3)), arr(params.platform_axes, (6, 3)),
         float(pl.mass), arr(pl.com, (3,)), arr(pl.inertia, (3, 3)),
         float(yk.mass), arr(yk.inertia, (3, 3)),
         float(cy.mass), float(cy.com_offset), float(cy.inertia_normal),
         float(cy.inertia_axial),
         float(pi.mass), float(pi.com_offset), float(pi.inertia_normal),
         float(pi.inertia_axial),
         dp is not None, float(dp.screw_lead) if dp else 1.0,
         float(dp.gear_ratio) if dp else 1.0, float(dp.rotor_inertia) if dp else 0.0,
         float(dp.screw_inertia) if dp else 0.0,
         base_spin, top_spin, with_cyl, float(min_sin) ** 2,
         out["actuator_force"], out["drive_torque"], out["motor_torque"], out["motor_speed"],
         out["leg_length"], out["leg_rate"], out["passive_rotation_rate"],
         out["passive_rotation_acc"], out["cross_axis_angle"], status)
    code, k, i = (int(x) for x in status)
    if code in (_BASE_SINGULAR, _TOP_SINGULAR):
        which = "base" if code == _BASE_SINGULAR else "top"
        raise UJointSingularityError(
            f"{which} U-joint of leg {i + 1} is singular at t = {motion.t[k]:.6g} s: the leg "
            f"is within {np.degrees(np.arcsin(min_sin)):.3g} deg of the joint axis (limit "
            f"sin = {min_sin:g})")
    if code == _JACOBIAN_SINGULAR:
        raise SingularJacobianError(
            f"actuator Jacobian is singular at t = {motion.t[k]:.6g} s (zero pivot or "
            f"non-finite forces)")
    return out


def inverse_dynamics_loop(params: PlatformParams, motion: Motion,
                          variant: str = "exact") -> tuple[np.ndarray, np.ndarray]:
    """Actuator forces (N, 6) N and drive torques (N, 2) N m, one sample at a time."""
    out = inverse_dynamics_loop_full(params, motion, variant)
    return out["actuator_force"], out["drive_torque"]


def inverse_dynamics_loop_full(params: PlatformParams, motion: Motion,
                               variant: str = "exact") -> dict[str, np.ndarray]:
    """Per-sample reference with the drive train.

    Returns
    -------
    dict with ``actuator_force`` (N, 6) N (the nut force with a drive table),
    ``drive_torque`` (N, 2) N m, and with a drive table ``motor_torque`` (N, 6) N m and
    ``motor_speed`` (N, 6) rad/s.
    """
    out = loop_arrays(params, motion, variant)
    keep = ("actuator_force", "drive_torque") + (
        ("motor_torque", "motor_speed") if params.drive is not None else ())
    return {k: out[k] for k in keep}
