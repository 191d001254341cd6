"""Per-sample implementation of the virtual-work model; compiled by numba when installed.

The same physics as :mod:`analytic.dynamics`, written independently one sample at a time
and, within it, as the formulas of one leg (3-vectors as plain tuples); the tests compare
the two. Each sample runs in three steps: the per-sample terms (base motion, gravity), the
legs (:func:`_legs`, lane by lane over a flat work array, six legs padded to eight lanes),
then the platform, the sums of ``Q`` in leg order and the solve. The formulas, their
groupings and the layout of the leg loop: docs/physics-notes.md section 12.7.

Compiled path: with numba installed (``pip install -e ".[fast]"``) the loop is compiled
once (``numba.njit(cache=True)``: the first call in a fresh environment compiles and writes
the machine code to ``__pycache__``, later processes load it) and
:func:`analytic.inverse_dynamics` uses it for forces-only calls (``reactions=False,
extras=False, condition_norm=None``). Setting the environment variable
``NSRT_SIM_NO_NUMBA=1`` (read at each call) switches it off: the same functions then run as
plain Python (their speed: docs/physics-notes.md section 12.6).
"""

from __future__ import annotations

import math
import os
import types

import numpy as np

from nsrt_sim.params import ElevationMount, PlatformParams
from nsrt_sim.trajectory import Motion

from .bodies import VARIANT_SPINS
from .drive import home_cross_axis_angle
from .kinematics import DEFAULT_MIN_SIN, SingularJacobianError, UJointSingularityError

#: Environment variable that switches the compiled path off when set to a non-empty value
#: other than "0".
NO_NUMBA_ENV = "NSRT_SIM_NO_NUMBA"

# Status codes of the loop (``status[0]``; ``status[1]`` the sample, ``status[2]`` the leg).
_OK, _BASE_SINGULAR, _TOP_SINGULAR, _JACOBIAN_SINGULAR = 0, 1, 2, 3


# ------------------------------------------------------------------- 3-vector tuples

def _v(a, i):
    return (a[i, 0], a[i, 1], a[i, 2])


def _m33(a, k):
    """Sample ``k`` of an (N, 3, 3) array as a tuple of its rows (no array view: a view in
    the compiled loop costs a reference count per sample)."""
    return ((a[k, 0, 0], a[k, 0, 1], a[k, 0, 2]), (a[k, 1, 0], a[k, 1, 1], a[k, 1, 2]),
            (a[k, 2, 0], a[k, 2, 1], a[k, 2, 2]))


def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _mul(c, a):
    return (c * a[0], c * a[1], c * a[2])


def _neg(a):
    return (-a[0], -a[1], -a[2])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _matvec(m, a):
    """``m a`` for m a tuple of rows."""
    return (_dot(m[0], a), _dot(m[1], a), _dot(m[2], a))


def _tmatvec(m, a):
    """``m^T a`` for m a tuple of rows."""
    return (m[0][0] * a[0] + m[1][0] * a[1] + m[2][0] * a[2],
            m[0][1] * a[0] + m[1][1] * a[1] + m[2][1] * a[2],
            m[0][2] * a[0] + m[1][2] * a[1] + m[2][2] * a[2])


# ------------------------------------------------------------------- arctangent

# Cephes' arctangent (S. L. Moshier): atan(u) = u + u^3 P(u^2) / Q(u^2) for |u| <= 0.66,
# Q monic. pi/4 in two parts; k pi/4 = k _PIO4 + k _PIO4_LO with k _PIO4 exact for k <= 4.
_ATAN_P = (-8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1,
           -1.228866684490136173410e2, -6.485021904942025371773e1)
_ATAN_Q = (2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
           4.853903996359136964868e2, 1.945506571482613964425e2)
_PIO4, _PIO4_LO = 0.7853981633974483, 3.061616997868383e-17
_TWO_PI = 2.0 * math.pi  # as analytic.drive.TWO_PI


def _atan2(y, x):
    """``atan2(y, x)`` rad in [-pi, pi] from selects and two divisions, so that the leg loop
    stays in SIMD vectors (libm's atan2 is a call). With ``mn, mx`` the smaller and larger
    of ``|x|, |y|``, ``u = mn / mx``, or ``(mn - mx) / (mn + mx)`` above ``mn = 0.66 mx``;
    the angle is ``k pi/4 +- atan(u)`` for a whole k in 0..4 (octant and quadrant, signed
    zeros as libm), rounded once after the arctangent: within 4.5e-16 of libm's atan2
    (95 % of 4e6 random arguments give libm's value)."""
    ay, ax = abs(y), abs(x)
    swap = ay > ax
    neg = math.copysign(1.0, x) < 0.0
    mx = ay if swap else ax
    mn = ax if swap else ay
    big = mn > 0.66 * mx
    num = mn - mx if big else mn
    den = mn + mx if big else mx
    u = num / den if den > 0.0 else 0.0
    z = u * u
    p = (((_ATAN_P[0] * z + _ATAN_P[1]) * z + _ATAN_P[2]) * z + _ATAN_P[3]) * z + _ATAN_P[4]
    q = ((((z + _ATAN_Q[0]) * z + _ATAN_Q[1]) * z + _ATAN_Q[2]) * z + _ATAN_Q[3]) * z + _ATAN_Q[4]
    r = u + u * z * (p / q)
    b = 1.0 if big else 0.0
    flip = swap != neg  # the angle is k pi/4 - atan(u)
    k = (2.0 if swap else (4.0 if neg else 0.0)) + (-b if flip else b)
    return math.copysign(k * _PIO4 + ((-r if flip else r) + k * _PIO4_LO), y)


# ------------------------------------------------------------------- bodies

def _composite(pl_mass, pl_com, pl_inertia, yk_mass, yk_inertia, platform_joints):
    """The platform and its six yokes as one rigid body (physics-notes section 4), once per
    call: mass kg, centre of mass ``c`` (P) m, ``B = I_sum - D`` (rows, P axes) kg m^2 and
    the six terms of ``D`` for :func:`_trace`, where ``I_sum`` is the sum of the bodies' own
    inertias and ``D = sum_j m_j d_j d_j^T`` (``d_j`` from ``c`` to body j's centre). Its
    inertia in B is ``R B R^T + tr(R D R^T) 1``: the parallel-axis terms without assuming
    ``R`` orthonormal, so the sum equals that of the seven bodies for any ``R``."""
    mass = pl_mass + 6.0 * yk_mass
    com = (pl_com[0], pl_com[1], pl_com[2])
    c = _mul(pl_mass, com)
    for j in range(6):
        c = _add(c, _mul(yk_mass, _v(platform_joints, j)))
    c = _mul(1.0 / mass, c) if mass > 0.0 else (0.0, 0.0, 0.0)
    b = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            b[i, j] = pl_inertia[i, j] + 6.0 * yk_inertia[i, j]
    for j in range(7):
        mj, x = (pl_mass, com) if j == 0 else (yk_mass, _v(platform_joints, j - 1))
        d = _sub(x, c)
        for i in range(3):
            for jj in range(3):
                b[i, jj] -= mj * d[i] * d[jj]
    dd = (pl_inertia[0, 0] + 6.0 * yk_inertia[0, 0] - b[0, 0],
          pl_inertia[1, 1] + 6.0 * yk_inertia[1, 1] - b[1, 1],
          pl_inertia[2, 2] + 6.0 * yk_inertia[2, 2] - b[2, 2],
          2.0 * (pl_inertia[0, 1] + 6.0 * yk_inertia[0, 1] - b[0, 1]),
          2.0 * (pl_inertia[0, 2] + 6.0 * yk_inertia[0, 2] - b[0, 2]),
          2.0 * (pl_inertia[1, 2] + 6.0 * yk_inertia[1, 2] - b[1, 2]))
    rows = ((b[0, 0], b[0, 1], b[0, 2]), (b[1, 0], b[1, 1], b[1, 2]), (b[2, 0], b[2, 1], b[2, 2]))
    return mass, c, rows, dd


def _trace(R, dd):
    """``tr(R D R^T) = sum_ab D_ab (R^T R)_ab``, D given as (D00, D11, D22, 2 D01, 2 D02,
    2 D12)."""
    c0 = (R[0][0], R[1][0], R[2][0])
    c1 = (R[0][1], R[1][1], R[2][1])
    c2 = (R[0][2], R[1][2], R[2][2])
    return (dd[0] * _dot(c0, c0) + dd[1] * _dot(c1, c1) + dd[2] * _dot(c2, c2)
            + dd[3] * _dot(c0, c1) + dd[4] * _dot(c0, c2) + dd[5] * _dot(c1, c2))


def _base_matrix(om, omd):
    """Rows of ``A`` with ``A x = omd x x + om x (om x x)`` (physics-notes section 5): the
    base's rotation terms of a point's absolute acceleration, linear in the point."""
    o0, o1, o2 = om
    return ((-(o1 * o1 + o2 * o2), o0 * o1 - omd[2], o0 * o2 + omd[1]),
            (o1 * o0 + omd[2], -(o0 * o0 + o2 * o2), o1 * o2 - omd[0]),
            (o2 * o0 - omd[1], o2 * o1 + omd[0], -(o0 * o0 + o1 * o1)))


def _spin(w_rel, wd_rel, om, omd):
    """Absolute angular velocity and acceleration from those relative to the base."""
    return _add(om, w_rel), _add(_add(omd, _cross(om, w_rel)), wd_rel)


def _rigid_moment(R, inertia, trace, w, wd):
    """``-(I wd + w x I w)`` with ``I x = R inertia R^T x + trace x``."""
    iw = _add(_matvec(R, _matvec(inertia, _tmatvec(R, w))), _mul(trace, w))
    iwd = _add(_matvec(R, _matvec(inertia, _tmatvec(R, wd))), _mul(trace, wd))
    return _neg(_add(iwd, _cross(w, iw)))


# ------------------------------------------------------------------- linear algebra

def _solve_in_place(a, x):
    """Solve ``a y = x`` (6x6, partial pivoting), y into x; a is overwritten (its diagonal
    by the pivots' reciprocals). False if a pivot is zero or the result is not finite.

    The size is fixed so that the compiled loops unroll; the pivot row swap is done
    unconditionally (a no-op when the pivot is on the diagonal) and only on the columns
    still in use; one division per pivot."""
    for k in range(6):
        p, piv = k, a[k, k]
        for i in range(k + 1, 6):
            if abs(a[i, k]) > abs(piv):
                p, piv = i, a[i, k]
        if piv == 0.0:
            return False
        for j in range(k + 1, 6):
            a[k, j], a[p, j] = a[p, j], a[k, j]
        a[p, k] = a[k, k]
        x[k], x[p] = x[p], x[k]
        inv = 1.0 / piv
        a[k, k] = inv
        for i in range(k + 1, 6):
            f = a[i, k] * inv
            for j in range(k + 1, 6):
                a[i, j] -= f * a[k, j]
            x[i] -= f * x[k]
    for k in range(5, -1, -1):
        acc = x[k]
        for j in range(k + 1, 6):
            acc -= a[k, j] * x[j]
        x[k] = acc * a[k, k]
    for k in range(6):
        if not math.isfinite(x[k]):
            return False
    return True


# ------------------------------------------------------------------- the legs

#: Lanes of the leg loop: the six legs and two copies of leg 1 (computed and discarded), so
#: that the compiled leg loop runs in whole SIMD vectors of 4 doubles with no remainder.
_LANES = 8
# Rows of the work array (``_ROWS`` x ``_LANES``, flat): the legs' parameters (base joint
# and axis in B, platform joint and axis in P), then one sample's leg results.
_B, _H1, _A, _H4 = 0, 3, 6, 9
_COL, _QF, _QM, _MO = 12, 18, 21, 24  # column of J_p^T or (N J_theta)^T; Q and moment parts
_LEN, _RATE, _PRR, _PRRD, _MW, _AXR, _AXS, _D1, _D4, _ANG = range(27, 37)
_HOME = 37  # phi_home (a parameter row, analytic.drive.home_cross_axis_angle)
_ROWS = 38


def _col(wk, at):
    """The 3-vector of rows ``r, r + 1, r + 2`` of a lane, ``at = r * _LANES + lane`` (an
    offset, not the row: a literal row argument would compile once per row)."""
    return (wk[at], wk[at + _LANES], wk[at + 2 * _LANES])


def _put(wk, at, a):
    wk[at] = a[0]
    wk[at + _LANES] = a[1]
    wk[at + 2 * _LANES] = a[2]


def _work(base_joints, base_axes, platform_joints, platform_axes, home):
    """The work array with the legs' parameter rows filled (lanes past the sixth: leg 1)."""
    wk = np.zeros(_ROWS * _LANES)
    for i in range(_LANES):
        leg = i if i < 6 else 0
        _put(wk, _B * _LANES + i, _v(base_joints, leg))
        _put(wk, _H1 * _LANES + i, _v(base_axes, leg))
        _put(wk, _A * _LANES + i, _v(platform_joints, leg))
        _put(wk, _H4 * _LANES + i, _v(platform_axes, leg))
        wk[_HOME * _LANES + i] = home[leg]
    return wk


def _legs(wk, p, v, w, vd, wd, Rk, om, omd, g, am, r_eb,
          cy_mass, e1, cy_in, cy_ia, pi_mass, e2, pi_in, pi_ia,
          has_drive, kk, ratio, j_rotor, j_screw, base_spin, top_spin, with_cyl, min_sin2):
    """One sample's legs, lane by lane: reads the parameter rows of ``wk``, writes its
    result rows. Nothing in the body depends on the lane but the data (no early exit, no
    call, no sum across lanes), so the compiled loop runs in SIMD vectors; a U-joint
    singularity is recorded (rows ``_D1``, ``_D4``) and reported by the caller."""
    zero = (0.0, 0.0, 0.0)
    cy_d, pi_d = cy_ia - cy_in, pi_ia - pi_in  # I = i_n 1 + (i_a - i_n) s s^T
    for i in range(_LANES):
        b, r = _col(wk, _B * _LANES + i), _matvec(Rk, _col(wk, _A * _LANES + i))
        d = _sub(_add(p, r), b)
        ln = math.sqrt(_dot(d, d))
        il = 1.0 / ln
        s = _mul(il, d)
        wr = _cross(w, r)
        va = _add(v, wr)
        aa = _add(_add(vd, _cross(wd, r)), _cross(w, wr))
        ld = _dot(s, va)
        wp = _mul(il, _cross(s, va))
        ldd = _dot(s, aa) + ln * _dot(wp, wp)
        wdp = _mul(il, _sub(_cross(s, aa), _mul(2.0 * ld, wp)))
        sd = _cross(wp, s)
        sdd = _add(_cross(wdp, s), _cross(wp, sd))
        # spin Jacobian rows k = [k_f; k_m] (lam = k.xdot): k_c = [k_c,f; r x k_c,f],
        # k_p = [k_p,f; r x k_p,f + k_x]; and the spin rates. Inside the singularity margin
        # the reciprocals are 0 (the caller raises before any result is used).
        kc_f = kp_f = kx = zero
        lc = lcd = lp = lpd = 0.0
        h1 = _col(wk, _H1 * _LANES + i)
        c1 = _dot(h1, s)
        d1 = 1.0 - c1 * c1
        if base_spin:
            id1 = 1.0 / d1 if d1 >= min_sin2 else 0.0
            h1wp = _dot(h1, wp)
            lc = c1 * h1wp * id1
            c1d = _dot(h1, sd)
            lcd = (c1d * h1wp + c1 * _dot(h1, wdp) + 2.0 * c1 * c1d * lc) * id1
            # k_c = c1/(1 - c1^2) J_w^T h1 = J_b^T (c1/(1 - c1^2) (h1 x s)/l)
            kc_f = _mul(c1 * id1 * il, _cross(h1, s))
        h4 = _matvec(Rk, _col(wk, _H4 * _LANES + i))
        c4 = _dot(h4, s)
        d4 = 1.0 - c4 * c4
        if with_cyl:
            kp_f, lp, lpd = kc_f, lc, lcd
        elif top_spin:
            id4 = 1.0 / d4 if d4 >= min_sin2 else 0.0
            h4d = _cross(w, h4)
            u = _sub(wp, w)
            h4u = _dot(h4, u)
            lp = (c4 * h4u + _dot(w, s)) * id4
            c4d = _dot(h4d, s) + _dot(h4, sd)
            num_d = (c4d * h4u + c4 * (_dot(h4d, u) + _dot(h4, _sub(wdp, wd)))
                     + _dot(wd, s) + _dot(w, sd))
            lpd = (num_d + 2.0 * c4 * c4d * lp) * id4
            # k_p = [c4 (J_w^T h4 - [0; h4]) + [0; s]] / (1 - c4^2)
            kp_f = _mul(c4 * id4 * il, _cross(h4, s))
            kx = _mul(id4, _sub(s, _mul(c4, h4)))
        lr = lrd = ls = lsd = ths_d = 0.0
        if has_drive:
            # J_theta = (2 pi / p) J_p,row + (k_p - k_c)^T = [jt_f; r x jt_f + k_x]
            jt_f = _add(_mul(kk, s), _sub(kp_f, kc_f))
            jt_m = _add(_cross(r, jt_f), kx)
            ths_d = _dot(jt_f, v) + _dot(jt_m, w)
            ths_dd = kk * ldd + (lpd - lcd)
            # rotor group turns at N thetadot_s, screw group at it (relative to C)
            lr, lrd = lc + ratio * ths_d, lcd + ratio * ths_dd
            ls, lsd = lc + ths_d, lcd + ths_dd
            col_f, col_m = _mul(ratio, jt_f), _mul(ratio, jt_m)
        else:
            col_f, col_m = s, _cross(r, s)
        # Cylinder (CoM b + e1 s) and piston (CoM b + (l - e2) s): with
        # e = om x s + sd and z = A s + 2 om x sd + sdd, a_1 = A (b - r_eb) + e1 z and
        # a_2 = A (b - r_eb) + (l - e2) z + 2 ldot e + lddot s.
        le = ln - e2
        bx = _sub(b, r_eb)
        gb = _sub(g, _matvec(am, bx))
        e = _add(_cross(om, s), sd)
        z = _add(_add(_matvec(am, s), _mul(2.0, _cross(om, sd))), sdd)
        f1 = _mul(cy_mass, _sub(gb, _mul(e1, z)))
        f2 = _mul(pi_mass, _sub(gb, _add(_add(_mul(le, z), _mul(2.0 * ld, e)), _mul(ldd, s))))
        # Every body of the leg (cylinder, piston, rotor, screw) is axisymmetric about s
        # and turns at w_b = om + wp + lam_b s (absolute): w_b x s = t, s.w_b = s.om +
        # lam_b, wdot_b = wn + lam_b e + lamdot_b s, s.wdot_b = sigma + lamdot_b, and
        # -n_b = i_n wdot_b + (i_a - i_n)((s.wdot_b) s + (s.w_b) t), s.n_b = -i_a s.wdot_b.
        t = _cross(_add(om, wp), s)
        so = _dot(s, om)
        sigma = _dot(s, omd) + _dot(om, sd)
        wn = _add(_add(omd, _cross(om, wp)), wdp)
        s1, s2 = sigma + lcd, sigma + lpd
        c_s = cy_in * lcd + pi_in * lpd + cy_d * s1 + pi_d * s2
        c_t = cy_d * (so + lc) + pi_d * (so + lp)
        sn1, sn2 = -cy_ia * s1, -pi_ia * s2
        snr = sns = gam = 0.0
        if has_drive:
            sr, ss = sigma + lrd, sigma + lsd
            c_s += j_rotor * sr + j_screw * ss
            c_t += j_rotor * (so + lr) + j_screw * (so + ls)
            snr, sns = -j_rotor * sr, -j_screw * ss
            gam = ratio * snr + sns  # coefficient of J_theta (rotor: N J_theta)
        nsum = _neg(_add(_add(_mul(cy_in + pi_in, wn), _mul(cy_in * lc + pi_in * lp, e)),
                         _add(_mul(c_s, s), _mul(c_t, t))))
        # J_c1^T f1 + J_c2^T f2 + sum_b J_w^T n_b = J_b^T y, plus the spin rows k_c, k_p
        # and J_theta times s.n_b (the rotor's and screw's rotation Jacobians)
        fm = _add(_mul(e1, f1), _mul(le, f2))
        y = _add(_mul(il, _add(_sub(fm, _mul(_dot(s, fm), s)), _cross(nsum, s))),
                 _mul(_dot(s, f2), s))
        ycol = _add(_add(y, _mul(kk * gam, s)),
                    _add(_mul(sn1 + snr + sns - gam, kc_f), _mul(sn2 + gam, kp_f)))
        _put(wk, _COL * _LANES + i, col_f)
        _put(wk, (_COL + 3) * _LANES + i, col_m)
        _put(wk, _QF * _LANES + i, ycol)
        _put(wk, _QM * _LANES + i, _add(_cross(r, ycol), _mul(sn2 + gam, kx)))
        _put(wk, _MO * _LANES + i, _add(_add(_cross(bx, _add(f1, f2)), _cross(s, fm)), nsum))
        wk[_LEN * _LANES + i], wk[_RATE * _LANES + i] = ln, ld
        wk[_PRR * _LANES + i], wk[_PRRD * _LANES + i] = lp - lc, lpd - lcd
        wk[_MW * _LANES + i] = ratio * ths_d
        wk[_AXR * _LANES + i], wk[_AXS * _LANES + i] = snr, sns
        wk[_D1 * _LANES + i], wk[_D4 * _LANES + i] = d1, d4
        # passive rotation phi: the cross-axis angle (analytic.drive.cross_axis_angle) less
        # phi_home, both in [-pi, pi], wrapped to (-pi, pi] as analytic.drive.passive_rotation
        ang = _atan2(_dot(s, _cross(h1, h4)), _dot(h1, h4) - c1 * c4) - wk[_HOME * _LANES + i]
        ang = ang - _TWO_PI if ang > math.pi else ang
        wk[_ANG * _LANES + i] = ang + _TWO_PI if ang <= -math.pi else ang


# ------------------------------------------------------------------- the loop

def _platform(p, v, w, vd, wd, Rk, om, omd, g, am, r_eb, mass, com, inertia, dd):
    """The platform with its yokes (rigid with it; J = J_b at its centre of mass c): its
    rows of Q = [qf; qm] and its moment about the world origin ``mo``, the start of the
    sums over the legs."""
    c = _matvec(Rk, com)
    wc = _cross(w, c)
    X = _sub(_add(p, c), r_eb)
    acc = _add(_add(_matvec(am, X), _mul(2.0, _cross(om, _add(v, wc)))),
               _add(_add(vd, _cross(wd, c)), _cross(w, wc)))
    f = _mul(mass, _sub(g, acc))
    wa, wda = _spin(w, wd, om, omd)
    n = _rigid_moment(Rk, inertia, _trace(Rk, dd), wa, wda)
    return f, _add(_cross(c, f), n), _add(_cross(X, f), n)



def _loop(P, R, V, W, VD, WD, E, ED, EDD, AD, ADD, elev, g_fixed, g_mag, r_eb,
          base_joints, platform_joints, base_axes, platform_axes, home,
          pl_mass, pl_com, pl_inertia, yk_mass, yk_inertia,
          cy_mass, e1, cy_in, cy_ia, pi_mass, e2, pi_in, pi_ia,
          has_drive, lead, ratio, j_rotor, j_screw,
          base_spin, top_spin, with_cyl, min_sin2,
          tau, drive, motor_t, motor_w, length, rate, prr, prr_dot, angle, status):
    """Every sample of a motion; outputs (N, ...) filled in place (see
    :func:`loop_arrays`); ``status`` (3,) int: code, sample, leg of the first failure."""
    zero = (0.0, 0.0, 0.0)
    ce = se = 0.0
    e_last = math.nan  # elevation of ce, se (kept while the elevation does not change)
    kk = 2.0 * math.pi / lead if has_drive else 0.0
    mass, com, inertia, dd = _composite(pl_mass, pl_com, pl_inertia, yk_mass, yk_inertia,
                                        platform_joints)
    wk = _work(base_joints, base_axes, platform_joints, platform_axes, home)
    a = np.empty((6, 6))  # (N J_theta)^T or J_p^T, column i of leg i
    x = np.empty(6)
    for k in range(P.shape[0]):
        p, v, w, vd, wd = _v(P, k), _v(V, k), _v(W, k), _v(VD, k), _v(WD, k)
        Rk = _m33(R, k)
        if elev:
            if E[k] != e_last:
                e_last = E[k]
                ce, se = math.cos(e_last), math.sin(e_last)
            om = (ED[k], AD[k] * ce, -AD[k] * se)
            omd = (EDD[k], ADD[k] * ce - AD[k] * ED[k] * se,
                   -ADD[k] * se - AD[k] * ED[k] * ce)
            g = (0.0, -g_mag * ce, g_mag * se)
        else:
            om = omd = zero
            g = (g_fixed[0], g_fixed[1], g_fixed[2])
        # a_abs = A (x - r_eb) + 2 om x v_rel + a_rel (physics-notes section 5)
        am = _base_matrix(om, omd)
        _legs(wk, p, v, w, vd, wd, Rk, om, omd, g, am, r_eb,
              cy_mass, e1, cy_in, cy_ia, pi_mass, e2, pi_in, pi_ia,
              has_drive, kk, ratio, j_rotor, j_screw, base_spin, top_spin, with_cyl, min_sin2)
        for i in range(6):
            if base_spin and wk[_D1 * _LANES + i] < min_sin2:
                status[0], status[1], status[2] = _BASE_SINGULAR, k, i
                return
            if top_spin and not with_cyl and wk[_D4 * _LANES + i] < min_sin2:
                status[0], status[1], status[2] = _TOP_SINGULAR, k, i
                return
        qf, qm, mo = _platform(p, v, w, vd, wd, Rk, om, omd, g, am, r_eb, mass, com,
                               inertia, dd)
        for i in range(6):
            qf = _add(qf, _col(wk, _QF * _LANES + i))
            qm = _add(qm, _col(wk, _QM * _LANES + i))
            mo = _add(mo, _col(wk, _MO * _LANES + i))
            for j in range(6):
                a[j, i] = wk[(_COL + j) * _LANES + i]
            length[k, i], rate[k, i] = wk[_LEN * _LANES + i], wk[_RATE * _LANES + i]
            prr[k, i], prr_dot[k, i] = wk[_PRR * _LANES + i], wk[_PRRD * _LANES + i]
            angle[k, i] = wk[_ANG * _LANES + i]
            motor_w[k, i] = wk[_MW * _LANES + i]
        for j in range(3):
            x[j], x[3 + j] = -qf[j], -qm[j]
        if not _solve_in_place(a, x):
            status[0], status[1], status[2] = _JACOBIAN_SINGULAR, k, -1
            return
        for i in range(6):
            if has_drive:
                motor_t[k, i] = x[i]
                # F = (2 pi / p)[N (T + s.n_R) + s.n_S], s.n = -J lamdot (absolute)
                tau[k, i] = kk * (ratio * (x[i] + wk[_AXR * _LANES + i])
                                  + wk[_AXS * _LANES + i])
            else:
                tau[k, i] = x[i]
        if elev:
            drive[k, 0] = -mo[0]
            drive[k, 1] = -(ce * mo[1] - se * mo[2])


_PLAIN = (_v, _m33, _add, _sub, _mul, _neg, _dot, _cross, _matvec, _tmatvec, _composite,
          _trace, _atan2, _base_matrix, _spin, _rigid_moment, _solve_in_place, _col, _put, _work,
          _legs, _platform, _loop)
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
    ``passive_rotation_acc`` rad/s^2 (lam_p - lam_c of the variant), ``passive_rotation``
    rad (the ``exact`` closed form of :func:`analytic.drive.passive_rotation`: the cross-axis
    angle less its home value, wrapped to (-pi, pi]), ``motor_torque`` N m and ``motor_speed``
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

    # every sample of these is written by the loop (or the call raises)
    out = {k: np.empty((n, 6)) for k in (
        "actuator_force", "leg_length", "leg_rate", "passive_rotation_rate",
        "passive_rotation_acc", "passive_rotation", "motor_speed")}
    out["motor_torque"] = (np.empty if dp is not None else np.zeros)((n, 6))
    out["drive_torque"] = (np.empty if elev else np.zeros)((n, 2))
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
         arr(home_cross_axis_angle(params), (6,)),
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
         out["passive_rotation_acc"], out["passive_rotation"], status)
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
