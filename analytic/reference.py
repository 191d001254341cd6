"""Straightforward per-sample reference of the virtual-work model (slow, for tests and speed).

The same physics as :mod:`analytic.dynamics`, written literally from physics-notes sections 2-5
with explicit 3x3 inertia tensors and the explicit 6x6 body Jacobians
``J_c1 = (e1/l)(1 - s s^T) J_b``, ``J_c2 = ((l-e2)/l)(1 - s s^T) J_b + s s^T J_b``,
``J_wc = (1/l)[s]x J_b + s k_c^T`` ..., one sample and one leg at a time with small numpy
arrays. It is the "straightforward Python loop" that ``python -m benchmarks`` compares
against, and an independent arrangement of the equations that the tests compare with.

With a drive table (docs/drivetrain-notes.md) the loop adds the rotor and screw groups as
bodies of inertia ``J s s^T`` with the rotation Jacobians ``J_w + s (k_c + N J_theta)^T``
and ``J_w + s (k_c + J_theta)^T``, solves ``N J_theta^T T = -Q`` for the motor torques
(``J_theta = (2 pi / p) J_p,row + (k_p - k_c)^T``) and takes the nut force from the axial
balances of the rotor and screw, ``F = (2 pi / p)[N (T - J_R lamdot_R) - J_S lamdot_S]``.
"""

from __future__ import annotations

import numpy as np

from nsrt_sim.params import ElevationMount, PlatformParams
from nsrt_sim.trajectory import Motion

from .bodies import VARIANT_SPINS


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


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
    base_spin, top_spin, with_cyl = VARIANT_SPINS[variant]
    cy, pi, pl, yk = params.cylinder, params.piston, params.platform, params.yoke
    elev = isinstance(params.mount, ElevationMount)
    r_eb = np.array([0.0, 0.0, params.mount.axis_offset]) if elev else np.zeros(3)
    eye = np.eye(3)
    n_s = len(motion)
    tau = np.empty((n_s, 6))
    drive = np.zeros((n_s, 2))
    dp = params.drive
    motor_t, motor_w = np.empty((n_s, 6)), np.empty((n_s, 6))
    for k in range(n_s):
        p, R = motion.position[k], motion.rotation[k]
        v, w = motion.velocity[k], motion.angular_velocity[k]
        vd, wd = motion.acceleration[k], motion.angular_acceleration[k]
        if elev:
            e, ed, edd = motion.elevation[k], motion.elevation_rate[k], motion.elevation_acc[k]
            ad, add = motion.azimuth_rate[k], motion.azimuth_acc[k]
            om = np.array([ed, ad * np.cos(e), -ad * np.sin(e)])
            omd = np.array([edd, add * np.cos(e) - ad * ed * np.sin(e),
                            -add * np.sin(e) - ad * ed * np.cos(e)])
            g = params.mount.gravity * np.array([0.0, -np.cos(e), np.sin(e)])
            z_az = np.array([0.0, np.cos(e), -np.sin(e)])
        else:
            om = omd = np.zeros(3)
            g = np.asarray(params.mount.gravity)
            z_az = np.zeros(3)

        def absolute(x, v_rel, a_rel, om=om, omd=omd):
            X = x - r_eb
            return (np.cross(omd, X) + np.cross(om, np.cross(om, X))
                    + 2 * np.cross(om, v_rel) + a_rel), X

        def body(mass, inertia, x, v_rel, a_rel, w_rel, wd_rel, om=om, omd=omd, g=g):
            a_abs, X = absolute(x, v_rel, a_rel)
            w_abs = om + w_rel
            wd_abs = omd + np.cross(om, w_rel) + wd_rel
            f = mass * (g - a_abs)
            n = -(inertia @ wd_abs + np.cross(w_abs, inertia @ w_abs))
            return f, n, X

        q = np.zeros(6)
        mo = np.zeros(3)
        jp = np.zeros((6, 6))
        jth = np.zeros((6, 6))  # rows N J_theta (drive train)
        xdot = np.concatenate([v, w])
        screw_axial = np.zeros((6, 2))  # s.n_R, s.n_S
        # Platform and yokes, each a body rigid with the platform (J = J_b at its point).
        rigid = [(pl.mass, pl.com, pl.inertia)] + [
            (yk.mass, a, yk.inertia) for a in params.platform_joints]
        for mass, com, inertia in rigid:
            c = R @ com
            f, n, X = body(mass, R @ inertia @ R.T, p + c, v + np.cross(w, c),
                           vd + np.cross(wd, c) + np.cross(w, np.cross(w, c)), w, wd)
            jb = np.hstack([eye, -_skew(c)])
            q += jb.T @ f + np.concatenate([np.zeros(3), n])
            mo += np.cross(X, f) + n
        for i in range(6):
            b, r = params.base_joints[i], R @ params.platform_joints[i]
            d = p + r - b
            ln = np.linalg.norm(d)
            s = d / ln
            va = v + np.cross(w, r)
            aa = vd + np.cross(wd, r) + np.cross(w, np.cross(w, r))
            ld = s @ va
            wp = np.cross(s, va) / ln
            ldd = s @ aa + ln * (wp @ wp)
            wdp = (np.cross(s, aa) - 2 * ld * wp) / ln
            sd = np.cross(wp, s)
            sdd = np.cross(wdp, s) + np.cross(wp, sd)
            jb = np.hstack([eye, -_skew(r)])
            jp[i] = np.concatenate([s, np.cross(r, s)])
            jw = _skew(s) @ jb / ln
            kc = np.zeros(6)
            lc = lcd = 0.0
            if base_spin:
                h1 = params.base_axes[i]
                c1 = h1 @ s
                lc = c1 * (h1 @ wp) / (1 - c1**2)
                c1d = h1 @ sd
                lcd = (c1d * (h1 @ wp) + c1 * (h1 @ wdp) + 2 * c1 * c1d * lc) / (1 - c1**2)
                kc = c1 / (1 - c1**2) * (jw.T @ h1)
            if with_cyl:
                kp, lp, lpd = kc, lc, lcd
            elif top_spin:
                h4 = R @ params.platform_axes[i]
                h4d = np.cross(w, h4)
                c4 = h4 @ s
                lp = (c4 * (h4 @ (wp - w)) + w @ s) / (1 - c4**2)
                c4d = h4d @ s + h4 @ sd
                num_d = (c4d * (h4 @ (wp - w)) + c4 * (h4d @ (wp - w) + h4 @ (wdp - wd))
                         + wd @ s + w @ sd)
                lpd = (num_d + 2 * c4 * c4d * lp) / (1 - c4**2)
                sel_w = np.hstack([np.zeros((3, 3)), eye])
                kp = (c4 * (jw.T @ h4 - sel_w.T @ h4) + sel_w.T @ s) / (1 - c4**2)
            else:
                kp, lp, lpd = np.zeros(6), 0.0, 0.0
            proj = eye - np.outer(s, s)
            j1 = cy.com_offset / ln * proj @ jb
            j2 = (ln - pi.com_offset) / ln * proj @ jb + np.outer(s, s) @ jb
            i1 = cy.inertia_normal * proj + cy.inertia_axial * np.outer(s, s)
            i2 = pi.inertia_normal * proj + pi.inertia_axial * np.outer(s, s)
            le = ln - pi.com_offset
            f1, n1, x1 = body(cy.mass, i1, b + cy.com_offset * s, cy.com_offset * sd,
                              cy.com_offset * sdd, wp + lc * s, wdp + lcd * s + lc * sd)
            f2, n2, x2 = body(pi.mass, i2, b + le * s, le * sd + ld * s,
                              le * sdd + 2 * ld * sd + ldd * s, wp + lp * s,
                              wdp + lpd * s + lp * sd)
            jwc = jw + np.outer(s, kc)
            jwp = jw + np.outer(s, kp)
            q += j1.T @ f1 + jwc.T @ n1 + j2.T @ f2 + jwp.T @ n2
            mo += np.cross(x1, f1) + n1 + np.cross(x2, f2) + n2
            if dp is not None:
                ratio, kk = dp.gear_ratio, 2 * np.pi / dp.screw_lead
                j_th = kk * jp[i] + (kp - kc)
                ths_d = j_th @ xdot
                ths_dd = kk * ldd + (lpd - lcd)
                jth[i] = ratio * j_th
                motor_w[k, i] = ratio * ths_d
                for col, (inertia, rate, acc, jrow) in enumerate((
                        (dp.rotor_inertia, ratio * ths_d, ratio * ths_dd, ratio * j_th),
                        (dp.screw_inertia, ths_d, ths_dd, j_th))):
                    lam_g = lc + rate
                    _, n_g, _ = body(0.0, inertia * np.outer(s, s), b, np.zeros(3),
                                     np.zeros(3), wp + lam_g * s,
                                     wdp + (lcd + acc) * s + lam_g * sd)
                    q += (jw + np.outer(s, kc + jrow)).T @ n_g
                    mo += n_g
                    screw_axial[i, col] = s @ n_g
        if dp is None:
            tau[k] = np.linalg.solve(jp.T, -q)
        else:
            motor_t[k] = np.linalg.solve(jth.T, -q)
            # F = (2 pi / p)[N (T + s.n_R) + s.n_S], s.n = -J lamdot (absolute)
            tau[k] = 2 * np.pi / dp.screw_lead * (
                dp.gear_ratio * (motor_t[k] + screw_axial[:, 0]) + screw_axial[:, 1])
        if elev:
            drive[k] = [-mo[0], -(z_az @ mo)]
    out = {"actuator_force": tau, "drive_torque": drive}
    if dp is not None:
        out.update(motor_torque=motor_t, motor_speed=motor_w)
    return out
