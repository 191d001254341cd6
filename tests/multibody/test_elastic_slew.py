"""The compliant plant along elevation slews: the mount drives' gains follow the motion
(docs/physics-notes.md, "Elastic legs", MuJoCo side, "Mount drives along a slew").

With the first sample's gains the azimuth drive's damping kv stays sized for the azimuth
inertia at the first elevation while that inertia falls with elevation; on the elastic
model, whose leg springs decouple the platform from the mount at high frequency, the
drive's overdamped local mode then leaves RK4's real stability interval and the run
diverges without oscillating (the full 5 -> 90 deg slew at 62 s). A slew on a mount ten
times faster reaches the same elevations in seconds.
"""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np
from numpy.testing import assert_allclose

import analytic
from nsrt_sim.multibody import elastic_forward as ef
from nsrt_sim.multibody import forward_model
from nsrt_sim.multibody.inverse import inverse
from nsrt_sim.params import load_params
from nsrt_sim.params.servo import DEFAULT_DAMPING_RATIO, DEFAULT_SERVO_FREQUENCY
from nsrt_sim.trajectory import slew

NSRT = load_params("nsrt")
#: The NSRT mount ten times faster (5 deg/s, 10 deg/s^2).
FAST = replace(NSRT, mount=replace(NSRT.mount, elevation_rate_max=math.radians(5.0),
                                   elevation_acc_max=math.radians(10.0)))
H = ef.ELASTIC_TIMESTEP


def rk4_real_limit() -> float:
    """z > 0 where RK4's amplification 1 - z + z^2/2 - z^3/6 + z^4/24 of y' = -y/tau,
    z = h / tau, returns to 1: the real root of z^3 - 4 z^2 + 12 z - 24 (2.785)."""
    r = np.roots([1.0, -4.0, 12.0, -24.0])
    return float(r[np.abs(r.imag) < 1e-12].real[0])


def local_mount_inertia(m: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """(2,) kg m^2: the elevation and azimuth drives' inertia in the elastic model with
    every other joint free (springs, rotors): ``1 / (G A G^T)_ii``, A the closed chain's
    inverse mass matrix."""
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    G = np.zeros((m.nactuator, m.nv))
    mujoco.mju_sparse2dense(G, d.actuator_moment, d.moment_rownnz, d.moment_rowadr,
                            d.moment_colind)
    J = forward_model.equality_jacobian(m, d)
    Mi = np.linalg.inv(M)
    MJ = Mi @ J.T
    A = Mi - MJ @ np.linalg.solve(J @ MJ, MJ.T)
    return 1.0 / np.diag(G @ A @ G.T)[6:8]


def test_rk4_real_limit_is_the_textbook_value():
    # Hairer and Wanner: RK4's stability region meets the negative real axis at -2.785.
    z = rk4_real_limit()
    assert abs(z - 2.7853) < 1e-4
    assert abs(1 - z + z**2 / 2 - z**3 / 6 + z**4 / 24 - 1.0) < 1e-12


def test_mount_gains_follow_the_rigid_effective_inertia_and_keep_rk4_stable():
    mo = slew(NSRT, math.radians(5.0), math.radians(90.0), sample_rate=0.05)
    inv = inverse(NSRT, mo, "upu")
    rig, gains, _ = ef._rigid_gains(NSRT, inv, H, ef.ELASTIC_INTEGRATOR,
                                    DEFAULT_SERVO_FREQUENCY, DEFAULT_DAMPING_RATIO)
    kp, kv, inertia = ef.mount_gains(rig, inv.extras["qpos"],
                                     servo_frequency=DEFAULT_SERVO_FREQUENCY,
                                     damping_ratio=DEFAULT_DAMPING_RATIO)
    d = mujoco.MjData(rig)
    for j in (0, len(mo) // 2, len(mo) - 1):  # the forward simulation's gain formula
        d.qpos[:] = inv.extras["qpos"][j]
        g = forward_model.servo_gains(rig, d, servo_frequency=DEFAULT_SERVO_FREQUENCY,
                                      damping_ratio=DEFAULT_DAMPING_RATIO)
        assert_allclose(kp[j], g.kp[6:8], rtol=1e-12)
        assert_allclose(kv[j], g.kv[6:8], rtol=1e-12)
    assert_allclose(kv[0], gains.kv[6:8], rtol=1e-12)
    # the azimuth inertia falls with elevation (NSRT: 6.8e4 -> 541 kg m^2): the fault
    assert inertia[-1, 1] < 0.02 * inertia[0, 1]
    m = ef._elastic_model(NSRT, H, ef.ELASTIC_INTEGRATOR)
    qa, _ = ef._qpos_map(rig, m)
    q = np.zeros(m.nq)
    z_sched, z_first = [], []
    for j in range(len(mo)):
        q[qa] = inv.extras["qpos"][j]
        j_loc = local_mount_inertia(m, q)
        z_sched.append(H * kv[j] / j_loc)
        z_first.append(H * kv[0] / j_loc)
    lim = rk4_real_limit()
    # measured: h kv / J_local <= 2.20 with the scheduled gains at every elevation; the
    # first sample's gains pass the limit above ~30 deg (215 at 90 deg)
    assert np.max(z_sched) < 0.8 * lim
    assert np.max(np.array(z_first)[:, 1]) > 10 * lim


def test_fast_slew_on_the_compliant_plant_stays_on_the_static_deflection():
    # 40 -> 70 deg at 5 deg/s: with the first sample's mount gains the run diverged at
    # 2.7 s (h kv / J_local past 2.785 at ~47 deg). The compliant run minus the rigid run
    # is the static deflection at each elevation to a share proportional to the slew rate
    # (the mount drives' local mode, h kv / J_local = 2.2 at 1 ms, which RK4 integrates
    # stably but not accurately; 5.5e-3 of the sag on the validation case's 0.2 deg/s):
    # measured 0.126 of the sag at 1 ms (4.4e-3 at 0.5 ms) on the constant-rate part.
    mo = slew(FAST, math.radians(40.0), math.radians(70.0), sample_rate=100.0)
    a = ef.simulate_elastic(FAST, mo)
    b = ef.simulate_elastic(FAST, mo, rigid=True)
    idx = np.arange(0, len(mo), 50)
    sd = np.array([analytic.static_deflection(FAST, mo.elevation[j],
                                              pose=np.r_[mo.position[j], 0, 0, 0],
                                              hold="servo").platform for j in idx])
    err = np.abs(a.platform_offset[idx] - b.platform_offset[idx] - sd)[:, :3].max(axis=1)
    sag = np.abs(sd[:, :3]).max()
    at_rate = np.abs(mo.elevation_rate - math.radians(5.0)) < 1e-12
    cruise = at_rate[idx] & at_rate[np.maximum(idx - 50, 0)]  # at the rate for 0.5 s
    assert cruise.sum() >= 8
    assert err[0] < 1e-8 * sag  # the start is the compliant equilibrium
    assert err[cruise].max() < 0.15 * sag
    assert err.max() < 0.3 * sag  # measured 0.27 (the 10 deg/s^2 start and stop)
    assert np.all(np.isfinite(a.spring_extension))
