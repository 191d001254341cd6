"""Motions, parameter variants and a reference wrench shared by the analytic tests."""

from dataclasses import replace

import numpy as np

from analytic.base_motion import base_motion

# The NSRT default sinusoid's axes (models/nsrt.toml [default_motion]): x, y, z (m);
# roll, pitch, yaw (rad); Hz; rad.
AMP = np.array([0.03, 0.03, 0.04, 0.02, 0.02, 0.03])
FREQ = np.array([0.50, 0.40, 0.30, 0.35, 0.45, 0.25])
PHASE = np.array([0.0, 1.0, 2.0, 0.5, 1.5, 2.5])


def tilted(params, tilt=0.8):
    """U-joint first axes tilted toward the home legs (|h.s| ~ 0.6): large spin rates."""
    d0 = params.home_leg_vectors
    s0 = d0 / np.linalg.norm(d0, axis=1, keepdims=True)
    h1 = params.base_axes + tilt * s0
    h4 = params.platform_axes - tilt * (s0 @ params.home_rotation)
    return replace(params, base_axes=h1 / np.linalg.norm(h1, axis=1, keepdims=True),
                   platform_axes=h4 / np.linalg.norm(h4, axis=1, keepdims=True))


def platform_wrench(params, m):
    """(N, 3) force and (N, 3) moment about the platform origin: inertia + gravity of the
    platform body and the six yokes, inertial frame, B coordinates.

    Written straight from physics-notes section 5 (absolute accelerations of each body's
    CoM, Euler's equation with absolute angular velocity), independently of analytic.bodies.
    """
    bm = base_motion(params, m)
    om, omd, g, r_eb = bm.omega, bm.omega_dot, bm.gravity, bm.axis_point
    R, p, v, w = m.rotation, m.position, m.velocity, m.angular_velocity
    vd, wd = m.acceleration, m.angular_acceleration
    wabs, wdabs = om + w, omd + np.cross(om, w) + wd
    F = np.zeros((len(m), 3))
    M = np.zeros((len(m), 3))
    for mass, com, inertia in [(params.platform.mass, params.platform.com,
                                params.platform.inertia)] + [
            (params.yoke.mass, a, params.yoke.inertia) for a in params.platform_joints]:
        c = R @ com
        X = p + c - r_eb
        vrel = v + np.cross(w, c)
        arel = vd + np.cross(wd, c) + np.cross(w, np.cross(w, c))
        aabs = np.cross(omd, X) + np.cross(om, np.cross(om, X)) + 2 * np.cross(om, vrel) + arel
        ib = np.einsum("nij,jk,nlk->nil", R, inertia, R)
        f = mass * (g - aabs)
        F += f
        M += np.cross(c, f) - (np.einsum("nij,nj->ni", ib, wdabs)
                               + np.cross(wabs, np.einsum("nij,nj->ni", ib, wabs)))
    return F, M
