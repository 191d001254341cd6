"""Forward simulation under feed-forward + PD (nsrt_sim/multibody/forward.py).

Reference values come from the exact closed-chain inverse (driver.inverse, an independent
computation without soft constraints), from Newton's law for the platform at rest, and from
closed-form polynomials for the interpolants. Tolerances: the issue's targets (1e-5 m,
1e-5 rad, 0.1 % of the peak force) unless a comment says otherwise.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from nsrt_sim import driver, trajectory
from nsrt_sim.driver import SimulationError, SimulationOptionError, simulate
from nsrt_sim.multibody.control import hermite, spline, step_grid

#: Tracking and force targets of the forward simulation (docs/architecture.md).
POS_TOL = 1e-5  # m
ORI_TOL = 1e-5  # rad
FORCE_REL_TOL = 1e-3  # of the peak exact actuator force


@pytest.fixture(scope="module")
def nsrt_run(nsrt):
    """The default NSRT sinusoid at 45 deg (the whole 10 s: ~0.5 s of CPU)."""
    motion = trajectory.default_motion(nsrt)
    inv = driver.inverse(nsrt, motion, "upu")
    return motion, inv, simulate(nsrt, motion, "upu", feedforward=inv)


def _check_targets(motion, inv, res):
    peak = np.abs(inv.actuator_force).max()
    assert res.position_error.max() < POS_TOL
    assert res.orientation_error.max() < ORI_TOL
    assert_allclose(res.actuator_force, inv.actuator_force, rtol=0, atol=FORCE_REL_TOL * peak)
    assert res.t.shape == motion.t.shape


def test_default_sinusoid_meets_targets(nsrt_run):
    motion, inv, res = nsrt_run
    assert abs(np.degrees(motion.elevation[0]) - 45.0) < 1e-12
    _check_targets(motion, inv, res)
    # The elevation drive servo tracks E(t) and applies the exact drive torque.
    assert_allclose(res.drive_torque, inv.drive_torque, rtol=0,
                    atol=FORCE_REL_TOL * np.abs(inv.drive_torque).max())
    assert np.abs(res.extras["mount_error"]).max() < ORI_TOL


def test_joint_forces_match_the_exact_inverse(nsrt_run):
    """Top and base joint forces: same convention and sign as driver.inverse."""
    _, inv, res = nsrt_run
    peak = np.abs(inv.top_joint_force).max()
    assert_allclose(res.top_joint_force, inv.top_joint_force, rtol=0, atol=FORCE_REL_TOL * peak)
    assert_allclose(res.base_joint_force, inv.base_joint_force, rtol=0,
                    atol=FORCE_REL_TOL * np.abs(inv.base_joint_force).max())
    # The U-joint moments are tiny (~5e-4 N m, from leg inertia alone); they must agree to
    # the same absolute level as the forces relative to the leg force (0.1 % of 1 N m).
    assert_allclose(res.top_joint_moment, inv.top_joint_moment, rtol=0, atol=1e-3)
    # Spin of the pistons (the passive rotation): same as the exact kinematics.
    assert_allclose(res.passive_rotation_rate, inv.passive_rotation_rate, rtol=0,
                    atol=1e-2 * np.abs(inv.passive_rotation_rate).max())


def test_leg_lengths_track_the_reference(nsrt_run):
    _, inv, res = nsrt_run
    # The legs are what the servo measures: they track far better than the pose, whose
    # error comes from the closures' soft-constraint deflection (closure_residual).
    assert np.abs(res.leg_length_error).max() < 0.1 * POS_TOL
    assert_allclose(res.leg_length, inv.leg_length, rtol=0, atol=0.1 * POS_TOL)
    assert res.closure_residual.max() < POS_TOL


def test_static_platform_newton(nsrt):
    """At rest the top-joint forces on the platform side carry its weight (Newton)."""
    e = np.radians(60.0)
    motion = trajectory.static(nsrt, np.linspace(0.0, 0.2, 21), elevation=e)
    res = simulate(nsrt, motion)
    m_side = nsrt.platform.mass + 6 * nsrt.yoke.mass  # yokes ride with the platform
    weight = m_side * nsrt.gravity_in_base(e)[0]
    total = res.top_joint_force.sum(axis=1)  # (N, 3) force of the legs on the platform side
    # Residual platform acceleration is ~ pose error / (servo time)^2 < 1e-5 m * (2 pi 20)^2
    # ~ 0.2 m/s^2 at most; in practice the platform is still: 1e-4 of its weight. The first
    # 50 ms (25 closure time constants) are left out: the exactly assembled start sags to the
    # closures' static deflection (1.3e-7 m) and the recorded forces, those transmitted at
    # the synchronised state, show that settling (0.77 N at t = 0, 2e-3 N at 50 ms).
    settled = motion.t >= 0.05
    assert_allclose(total[settled] + weight, 0.0, atol=1e-4 * np.linalg.norm(weight))


def test_tsai_fixed_mount(tsai):
    """Tsai's set (fixed mount, 0.1 kg legs, massless yokes) at a 0.5 ms step.

    Its closure deflection is ~10x NSRT's at 1 ms (2e-6 m); the soft-constraint error scales
    with timestep^2 (solref time constant = 2 timestep), so half the step meets the pose
    targets. The 0.1 % force target is NSRT's: with legs this light the forward model's
    force mismatch is ~1e-3 of the 7 N peak (a 6 mN soft-closure effect, independent of the
    step and the gains), so 1 % here checks the fixed-mount path, signs and convention.
    """
    motion = trajectory.default_motion(tsai, duration=1.0)
    inv = driver.inverse(tsai, motion, "upu")
    res = simulate(tsai, motion, "upu", timestep=5e-4, feedforward=inv)
    peak = np.abs(inv.actuator_force).max()
    assert res.position_error.max() < POS_TOL
    assert res.orientation_error.max() < ORI_TOL
    assert_allclose(res.actuator_force, inv.actuator_force, rtol=0, atol=1e-2 * peak)
    assert res.drive_torque is None  # fixed mount: no drives (absent, not zero)


def test_drive_torque_none_for_fixed_mount_finite_for_elevation_mount(nsrt_run, tsai):
    """Absent, not zero: a fixed mount has no drives (None); an elevation mount has both (N, 2)."""
    motion, _, res = nsrt_run
    assert res.drive_torque.shape == (len(motion), 2)
    assert np.all(np.isfinite(res.drive_torque))
    assert res.elevation_torque.shape == (len(motion),)
    assert res.condition is None and res.meta["condition_kind"] is None
    short = trajectory.default_motion(tsai, duration=0.1)
    fixed = simulate(tsai, short, "upu", timestep=5e-4)
    assert fixed.drive_torque is None
    assert fixed.elevation_torque is None and fixed.azimuth_torque is None
    assert "mount_error" not in fixed.extras


def test_ups_variant(nsrt):
    motion = trajectory.default_motion(nsrt, duration=1.0)
    inv = driver.inverse(nsrt, motion, "ups")
    res = simulate(nsrt, motion, "ups", feedforward=inv)
    _check_targets(motion, inv, res)
    assert np.all(res.top_joint_moment == 0.0)  # a ball transmits no moment
    peak = np.abs(inv.top_joint_force).max()
    assert_allclose(res.top_joint_force, inv.top_joint_force, rtol=0, atol=FORCE_REL_TOL * peak)


@pytest.mark.parametrize("kw, setting", [
    # Explicit position feedback: w h = sqrt(1e13 / 370 kg) * 1 ms ~ 160 >> 2 (unstable);
    # the scalar kp is every actuator's, so only all gains 1e6x lower make it stable.
    ({"integrator": "implicitfast", "kp": 1e13, "kv": 0.0},
     r"servo gains are too high.*lower servo_frequency \(or kp, kv\) ~1e\+06x"),
    # Explicit servo damping: the default gains go unstable under "euler"; the drives'
    # gains 100x lower make the step stable.
    ({"integrator": "euler"}, r"mount drives' gains are too high"),
    # "implicitfast" is implicit in the velocity feedback only: the leg servos go unstable.
    ({"integrator": "implicitfast"}, r"leg servos' gains are too high"),
])
def test_instability_raises_naming_the_setting(nsrt, kw, setting):
    """The one-step transition matrix at the start has an eigenvalue beyond 1: the error
    comes before any stepping, at t0, and names the change that makes the step stable."""
    motion = trajectory.default_motion(nsrt, duration=0.5)
    with pytest.raises(SimulationError, match=r"unstable at t = 0 s.*multiplies a mode by .*"
                       + setting) as e:
        simulate(nsrt, motion, **kw)
    assert e.value.time == motion.t[0]


def test_discrete_integrator_is_stable_with_stiff_gains(nsrt):
    """The default integrator treats the servo implicitly (position and velocity): gains
    ~1000x the defaults stay stable and on track (forces are not compared: kv = 1e8 N s/m
    turns the O(h^2) velocity error of the start into newtons)."""
    motion = trajectory.default_motion(nsrt, duration=0.3)
    res = simulate(nsrt, motion, kp=1e10, kv=1e8)
    assert res.position_error.max() < POS_TOL
    assert res.orientation_error.max() < ORI_TOL


def test_low_gains_diverge_and_raise(nsrt):
    """Feed-forward alone drifts (physics-notes 7); a tight limit catches it by its time."""
    motion = trajectory.default_motion(nsrt, duration=1.0)
    with pytest.raises(SimulationError, match="tracking diverged at t ="):
        simulate(nsrt, motion, kp=0.0, kv=0.0, max_position_error=1e-7)


@pytest.mark.parametrize("kw, what", [
    ({"timestep": 0.003}, "does not divide"),
    ({"integrator": "verlet"}, "unknown integrator"),
    ({"servo_frequency": -1.0}, "servo_frequency"),
    ({"closure_timeconst": 1e-4}, "twice the timestep"),
    ({"kp": [1.0, 2.0]}, "kp must be"),
    ({"closure_solimp": (0.9, 0.9)}, "closure_solimp"),
])
def test_bad_options(nsrt, kw, what):
    motion = trajectory.default_motion(nsrt, duration=0.1)
    with pytest.raises(SimulationOptionError, match=what):
        simulate(nsrt, motion, **kw)


def test_unknown_variant(nsrt):
    with pytest.raises(ValueError, match="unknown MuJoCo variant"):
        simulate(nsrt, trajectory.default_motion(nsrt, duration=0.1), "upx")


@pytest.mark.parametrize("params, variant", [("nsrt", "upu"), ("tsai2000", "ups")])
def test_skipped_stages_leave_the_steps_unchanged(params, variant):
    """The forward model skips the stages it has nothing for (contacts, passive forces,
    limits, friction loss, island discovery): 300 steps from a perturbed state are
    bit-identical with and without the skip; a model that has a limit or a colliding geom
    keeps that stage."""
    import mujoco

    from nsrt_sim.multibody import forward_model as fm
    from nsrt_sim.params import load_params

    D = mujoco.mjtDisableBit
    m = fm.build_model(load_params(params), variant)
    skipped = fm.unused_stages(m)
    for bit in (D.mjDSBL_CONTACT, D.mjDSBL_SPRING, D.mjDSBL_DAMPER, D.mjDSBL_LIMIT,
                D.mjDSBL_FRICTIONLOSS, D.mjDSBL_ISLAND):
        assert m.opt.disableflags & skipped & bit
    full = fm.build_model(load_params(params), variant)
    full.opt.disableflags &= ~skipped
    states = []
    for model in (m, full):
        d = mujoco.MjData(model)
        mujoco.mj_forward(model, d)
        d.qvel[:] = np.linspace(-1e-2, 1e-2, model.nv)  # closures and servos both act
        d.ctrl[0::3] = d.actuator_length + 1e-4
        for _ in range(300):
            mujoco.mj_step(model, d)
        states.append(np.concatenate([d.qpos, d.qvel]))
    assert np.all(np.isfinite(states[0]))
    np.testing.assert_array_equal(states[0], states[1])
    limited = fm.build_model(load_params(params), variant)
    limited.jnt_limited[0] = 1
    assert not fm.unused_stages(limited) & D.mjDSBL_LIMIT
    colliding = fm.build_model(load_params(params), variant)
    colliding.geom_contype[0] = colliding.geom_conaffinity[1] = 1
    assert not fm.unused_stages(colliding) & (D.mjDSBL_CONTACT | D.mjDSBL_ISLAND)


def test_rollout_chunks_cover_the_steps_with_short_ends():
    """The rollout's chunks tile the steps in order, none longer than _CHUNK_STEPS, the first
    _EDGE_CHUNK_STEPS long and the last at most twice that: the stepping of the
    first and the recording of the last are the parts that overlap nothing."""
    from nsrt_sim.multibody import rollout as ro

    edge = ro._EDGE_CHUNK_STEPS
    for n in (1, edge, edge + 1, 2 * edge + 1, ro._CHUNK_STEPS + 3 * edge, 10001, 100001):
        c = ro._chunks(n)
        assert c[0][0] == 0 and c[-1][1] == n
        assert all(a[1] == b[0] for a, b in zip(c, c[1:], strict=False))
        assert all(0 < e - s <= ro._CHUNK_STEPS for s, e in c)
        assert c[0][1] == min(edge, n)
        assert c[-1][1] - c[-1][0] <= 2 * edge


@pytest.mark.parametrize("exc", [KeyboardInterrupt(), SimulationError("stop", 0.0)])
def test_interrupt_while_stepping_ahead_leaves_no_thread(nsrt, monkeypatch, exc):
    """An error or Ctrl-C raised while a chunk is recorded (the next one stepping on the
    worker thread) propagates as it is, and the worker thread ends with the call."""
    import threading
    import time

    from nsrt_sim.multibody import record

    calls = []
    real = record.Recorder.record

    def failing(self, *args):
        calls.append(1)
        if len(calls) == 2:  # the second chunk: the third is stepping meanwhile
            raise exc
        return real(self, *args)

    monkeypatch.setattr(record.Recorder, "record", failing)
    motion = trajectory.default_motion(nsrt, duration=3.0, sample_rate=1000.0)
    before = threading.active_count()
    t0 = time.perf_counter()
    with pytest.raises(type(exc)):
        simulate(nsrt, motion, "upu")
    assert len(calls) == 2
    # The pool's exit joins the chunk already stepping (<= 2000 steps, ~0.1 s).
    assert time.perf_counter() - t0 < 30.0
    assert threading.active_count() <= before  # (threads of other tests may end meanwhile)


def test_step_grid():
    t = np.array([0.0, 0.01, 0.03, 0.035])
    assert step_grid(t, 0.005).tolist() == [2, 4, 1]
    with pytest.raises(SimulationOptionError, match=r"\[0.03, 0.035\]"):
        step_grid(t, 0.002)


def test_hermite_is_exact_for_cubics():
    rng = np.random.default_rng(3)
    c = rng.normal(size=(4, 2))  # two cubic polynomials

    def f(x):
        return sum(c[k] * x[:, None] ** k for k in range(4))

    def df(x):
        return sum(k * c[k] * x[:, None] ** (k - 1) for k in range(1, 4))

    t = np.sort(rng.uniform(0, 2, 7))
    tau = np.linspace(t[0] - 0.01, t[-1] + 0.01, 101)  # includes half-step extrapolation
    val, der = hermite(t, f(t), df(t), tau)
    assert_allclose(val, f(tau), rtol=0, atol=1e-12)
    assert_allclose(der, df(tau), rtol=0, atol=1e-11)


def test_spline_is_exact_for_cubics():
    t = np.linspace(0.0, 1.0, 9)
    y = (1 - 2 * t + 3 * t**3)[:, None]
    tau = np.linspace(0.0, 1.0, 57)
    # Not-a-knot splines reproduce cubics exactly.
    assert_allclose(spline(t, y, tau)[:, 0], 1 - 2 * tau + 3 * tau**3, rtol=0, atol=1e-13)


def test_slew_with_acceleration_steps(nsrt):
    """Moving base: a 5 deg trapezoidal slew. Its acceleration steps fall between samples,
    which no interpolant of the samples can resolve: the servo answers a one-interval
    feed-forward blend with a transient (~0.3 % of peak for <0.1 s, 5 servo time constants
    of 1/(2 pi 20 Hz)). Outside those windows the 0.1 % target holds; pose everywhere."""
    motion = trajectory.slew(nsrt, np.radians(47.5), np.radians(52.5))
    inv = driver.inverse(nsrt, motion, "upu")
    res = simulate(nsrt, motion, feedforward=inv)
    assert res.position_error.max() < POS_TOL
    assert res.orientation_error.max() < ORI_TOL
    assert np.abs(res.extras["mount_error"]).max() < ORI_TOL
    jumps = motion.t[1:][np.abs(np.diff(motion.elevation_acc)) > 0]
    assert jumps.size >= 2  # the test must see the steps
    calm = np.all(np.abs(motion.t[:, None] - jumps[None]) > 0.1, axis=1)
    peak = np.abs(inv.actuator_force).max()
    assert_allclose(res.actuator_force[calm], inv.actuator_force[calm], rtol=0,
                    atol=FORCE_REL_TOL * peak)
    assert_allclose(res.drive_torque[calm], inv.drive_torque[calm], rtol=0,
                    atol=FORCE_REL_TOL * np.abs(inv.drive_torque).max())
