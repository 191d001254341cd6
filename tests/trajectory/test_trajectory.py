"""Trajectory constructors: analytic derivatives, endpoints, limits, CSV I/O, rejections.

Derivative references are 4th-order central finite differences of the constructors' own
positions, rotations and base angles, evaluated at shifted sample times (w from
vee(Rdot R^T), wdot from vee((Rddot - [w]^2 R) R^T)).
"""

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from nsrt_sim import trajectory as tr
from nsrt_sim.kinematics.rotations import matrix_to_rpy, rotvec_to_matrix, rpy_to_matrix, skew
from nsrt_sim.params import load_params
from nsrt_sim.trajectory import Motion, MotionError

NSRT = load_params("nsrt")
TSAI = load_params("tsai2000")
DEG = np.pi / 180
H = 1e-3  # s, finite-difference step
# FD tolerances. Truncation h^4 f^(5)/30 < 1e-13 for these motions (|f^(5)| < 1e2); rounding
# of O(1) m / rad values: (18/12) eps / h ~ 2e-13 (first), (64/12) eps / h^2 ~ 6e-10 (second).
ATOL_V, ATOL_A = 1e-10, 5e-9


def vee(S):
    return 0.5 * np.stack([S[..., 2, 1] - S[..., 1, 2], S[..., 0, 2] - S[..., 2, 0],
                           S[..., 1, 0] - S[..., 0, 1]], -1)


def fd4(f, t, h, order):
    fm2, fm1, fp1, fp2 = f(t - 2 * h), f(t - h), f(t + h), f(t + 2 * h)
    if order == 1:
        return (fm2 - 8 * fm1 + 8 * fp1 - fp2) / (12 * h)
    return (-fm2 + 16 * fm1 - 30 * f(t) + 16 * fp1 - fp2) / (12 * h**2)


def assert_fd_derivatives(make, t, atol_v=ATOL_V, atol_a=ATOL_A):
    """make(t) -> Motion; analytic derivatives of every field vs finite differences."""
    m = make(t)
    cache = {}

    def field(name):
        def f(s):
            key = float(s[0])
            if key not in cache:
                cache[key] = make(s)
            return getattr(cache[key], name)
        return f

    assert_allclose(m.velocity, fd4(field("position"), t, H, 1), atol=atol_v)
    assert_allclose(m.acceleration, fd4(field("position"), t, H, 2), atol=atol_a)
    R = m.rotation
    Rt = np.swapaxes(R, 1, 2)
    w_fd = vee(fd4(field("rotation"), t, H, 1) @ Rt)
    assert_allclose(m.angular_velocity, w_fd, atol=atol_v)
    W = skew(m.angular_velocity)
    wdot_fd = vee((fd4(field("rotation"), t, H, 2) - W @ W @ R) @ Rt)
    assert_allclose(m.angular_acceleration, wdot_fd, atol=atol_a)
    for ang in ("elevation", "azimuth"):
        assert_allclose(getattr(m, f"{ang}_rate"), fd4(field(ang), t, H, 1), atol=atol_v)
        assert_allclose(getattr(m, f"{ang}_acc"), fd4(field(ang), t, H, 2), atol=atol_a)
    return m


def home6(p):
    return np.concatenate([p.home_position, p.home_rpy])


def leg_lengths_loop(p, m):
    """Leg lengths by the definition l_i = |p + R a_i - b_i|, one sample at a time."""
    out = np.empty((len(m), 6))
    for k in range(len(m)):
        for i in range(6):
            out[k, i] = np.linalg.norm(m.position[k] + m.rotation[k] @ p.platform_joints[i]
                                       - p.base_joints[i])
    return out


# --------------------------------------------------------------------------- derivatives

T_SAMPLES = np.linspace(0.013, 9.37, 37)  # no sample within 2H of a breakpoint


def test_sinusoid_derivatives_with_moving_base():
    amp = NSRT.default_motion.amplitude
    freq = NSRT.default_motion.frequency
    m = assert_fd_derivatives(
        lambda s: tr.sinusoid(NSRT, s, amp, freq, phase=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
                              elevation=(45 * DEG, 10 * DEG, 0.005),
                              azimuth=(0.3, 0.1, 0.02)), T_SAMPLES)  # 0.72 deg/s
    assert m.moving_base
    # E(t) = mean + amp sin(2 pi f t): value check against the closed form.
    assert_allclose(m.elevation, 45 * DEG + 10 * DEG * np.sin(2 * np.pi * 0.005 * m.t),
                    atol=1e-15)


def test_sinusoid_pose_closed_form_and_rpy_convention():
    amp = np.array([0.01, -0.02, 0.03, 0.02, -0.01, 0.015])
    t = np.linspace(0, 3, 31)
    m = tr.sinusoid(NSRT, t, amp, 0.4, phase=0.3, elevation=0.5)
    arg = 2 * np.pi * 0.4 * t + 0.3
    pose = home6(NSRT) + np.outer(np.sin(arg), amp)
    assert_allclose(m.position, pose[:, :3], atol=1e-15)
    from scipy.spatial.transform import Rotation
    assert_allclose(m.rotation, Rotation.from_euler("xyz", pose[:, 3:]).as_matrix(),
                    atol=1e-15)


def test_tsai_default_motion_is_the_published_one():
    # Tsai (2000): p(t) = (-1.5 + 0.2 sin 3t, 0.2 sin 3t, 1 + 0.2 sin 3t), R = I.
    m = tr.default_motion(TSAI)
    t = m.t
    assert t[0] == 0 and t[-1] == pytest.approx(2.0) and len(t) == 401
    s3 = 0.2 * np.sin(3 * t)
    assert_allclose(m.position, np.stack([-1.5 + s3, s3, 1 + s3], -1), atol=1e-14)
    assert_allclose(m.velocity, np.outer(0.6 * np.cos(3 * t), [1, 1, 1]), atol=1e-14)
    assert_allclose(m.acceleration, np.outer(-1.8 * np.sin(3 * t), [1, 1, 1]), atol=1e-14)
    assert_allclose(m.rotation, np.broadcast_to(np.eye(3), (len(t), 3, 3)), atol=0)
    assert not m.moving_base


def test_static_is_at_rest_and_derivatives_of_pitching_base():
    pose = home6(NSRT) + [0.01, -0.02, 0.03, 0.01, 0.02, -0.03]
    m = tr.static(NSRT, np.linspace(0, 1, 5), elevation=30 * DEG, pose=pose)
    assert_allclose(m.position, np.broadcast_to(pose[:3], (5, 3)), atol=0)
    assert_allclose(m.rotation[0], rpy_to_matrix(pose[3:]), atol=0)
    for k in ("velocity", "acceleration", "angular_velocity", "angular_acceleration",
              "elevation_rate", "elevation_acc", "azimuth", "azimuth_rate", "azimuth_acc"):
        assert not np.any(getattr(m, k)), k
    assert_allclose(m.elevation, 30 * DEG, atol=0)
    assert_fd_derivatives(
        lambda s: tr.static(NSRT, s, elevation=(60 * DEG, 20 * DEG, 0.003), azimuth=1.0),
        T_SAMPLES)


def test_min_jerk_derivatives():
    start = home6(NSRT) + [0.02, -0.01, -0.03, 0.01, -0.02, 0.03]
    end = home6(NSRT) + [-0.03, 0.02, 0.04, -0.02, 0.015, -0.04]
    t = np.sort(np.concatenate([np.linspace(0.51, 2.49, 23), [0.2, 2.8]]))  # moving, holding
    assert_fd_derivatives(
        lambda s: tr.min_jerk(NSRT, s, start, end, t0=0.5, t1=2.5, elevation=0.4), t)


def test_min_jerk_endpoints_hold_and_single_axis():
    start = home6(NSRT) + [0.02, -0.01, -0.03, 0.01, -0.02, 0.03]
    end = home6(NSRT) + [-0.03, 0.02, 0.04, -0.02, 0.015, -0.04]
    t = np.linspace(0.0, 3.0, 301)
    m = tr.min_jerk(NSRT, t, start, end, t0=0.5, t1=2.5, elevation=0.4)
    before, after = t <= 0.5, t >= 2.5
    assert_allclose(m.position[before], np.broadcast_to(start[:3], (before.sum(), 3)),
                    atol=1e-15)
    assert_allclose(m.position[after], np.broadcast_to(end[:3], (after.sum(), 3)), atol=1e-15)
    assert_allclose(m.rotation[before], np.broadcast_to(rpy_to_matrix(start[3:]),
                                                        (before.sum(), 3, 3)), atol=1e-15)
    assert_allclose(m.rotation[after], np.broadcast_to(rpy_to_matrix(end[3:]),
                                                       (after.sum(), 3, 3)), atol=1e-14)
    for k in ("velocity", "acceleration", "angular_velocity", "angular_acceleration"):
        assert_allclose(getattr(m, k)[before | after], 0, atol=1e-15, err_msg=k)
    # s'(1/2) = 30/16: peak speed 1.875 |dp| / T at mid-move (closed form).
    mid = np.argmin(np.abs(t - 1.5))
    dp = end[:3] - start[:3]
    assert_allclose(m.velocity[mid], 1.875 * dp / 2.0, rtol=1e-12)
    # One fixed rotation axis: w parallel to R0 rotvec(R0^T R1) throughout.
    R0, R1 = rpy_to_matrix(start[3:]), rpy_to_matrix(end[3:])
    w = m.angular_velocity[(~before) & (~after)]
    assert_allclose(np.cross(w, R0 @ np.array(_rotvec(R0.T @ R1))), 0, atol=1e-15)


def _rotvec(R):
    from scipy.spatial.transform import Rotation
    return Rotation.from_matrix(R).as_rotvec()


def test_min_jerk_single_sample_says_what_to_pass():
    start, end = home6(NSRT), home6(NSRT) + [0.01, 0, 0, 0, 0, 0]
    with pytest.raises(MotionError, match=r"single sample \(0.3 s\).*pass t0 and t1"):
        tr.min_jerk(NSRT, np.array([0.3]), start, end, elevation=0.5)
    # With one given, the message says which value came from where.
    with pytest.raises(MotionError, match=r"t0 = 0.5 s \(given\), t1 = 0.3 s \(default "
                                          r"t\[-1\]\)"):
        tr.min_jerk(NSRT, np.array([0.3]), start, end, t0=0.5, elevation=0.5)
    m = tr.min_jerk(NSRT, np.array([0.3]), start, end, t0=0.0, t1=1.0, elevation=0.5)
    assert len(m) == 1


def test_static_names_angles_in_degrees():
    t = np.zeros(1)
    assert tr.static(TSAI, t).name == "static"
    assert tr.static(NSRT, t, elevation=np.radians(45.0)).name == "static E=45 deg"
    m = tr.static(NSRT, t, elevation=(np.radians(45.0), np.radians(1.0), 0.01),
                  azimuth=np.radians(10.0))
    assert m.name == "static E=45 deg + 1 deg sin(2 pi 0.01 Hz t), A=10 deg"


def test_min_jerk_defaults_span_the_samples():
    start, end = home6(NSRT), home6(NSRT) + [0.01, 0, 0, 0, 0, 0.02]
    m = tr.min_jerk(NSRT, np.linspace(1.0, 2.0, 11), start, end, elevation=0.5)
    assert_allclose(m.position[[0, -1], 0], [start[0], end[0]], atol=1e-15)
    assert_allclose(m.rotation[-1], rotvec_to_matrix(np.array([0, 0, 0.02])), atol=1e-15)


# --------------------------------------------------------------------------- slew

def _trapezoid_reference(d, rate, acc):
    """Closed-form duration and peak rate of a rest-to-rest slew of |d| rad."""
    if d >= rate**2 / acc:
        return d / rate + rate / acc, rate
    return 2 * np.sqrt(d / acc), np.sqrt(acc * d)


@pytest.mark.parametrize("e0, e1", [(10, 80), (80, 10), (30, 30.2)])
def test_slew_limits_endpoints_and_focus_curve(e0, e1):
    mt = NSRT.mount
    m = tr.slew(NSRT, e0 * DEG, e1 * DEG)
    T, vpk = _trapezoid_reference(abs(e1 - e0) * DEG, mt.elevation_rate_max,
                                  mt.elevation_acc_max)
    sr = NSRT.default_motion.sample_rate
    # Samples k / sample_rate up to T rounded up to the lattice (141 s is on it; the
    # triangular 0.2 deg slew's 1.2649 s is not: 1.27 s, the dish resting at e1 after T).
    assert_allclose(m.t[[0, -1]], [0.0, np.ceil(T * sr - 1e-9) / sr], rtol=1e-12, atol=0)
    # Every interval one sample period (k / sr rounds t ~ 141 s to ~3e-14 s).
    assert_allclose(np.diff(m.t), 1 / sr, rtol=0, atol=1e-13)
    assert_allclose(m.elevation[[0, -1]], [e0 * DEG, e1 * DEG], atol=1e-15)
    assert_allclose(m.elevation_rate[[0, -1]], 0, atol=1e-15)
    assert np.all(np.abs(m.elevation_rate) <= mt.elevation_rate_max * (1 + 1e-12))
    assert np.all(np.abs(m.elevation_acc) <= mt.elevation_acc_max * (1 + 1e-12))
    # The profile reaches its closed-form peak rate (sampled within one step of acc).
    assert_allclose(np.abs(m.elevation_rate).max(), vpk,
                    atol=mt.elevation_acc_max / NSRT.default_motion.sample_rate)
    # Monotonic, and the focus-correction curve p(E) with the orientation at home.
    assert np.all(np.diff(m.elevation) * np.sign(e1 - e0) >= 0)
    E = m.elevation[:, None]
    assert_allclose(m.position, NSRT.home_position + NSRT.focus_sin * np.sin(E)
                    + NSRT.focus_cos * np.cos(E), atol=1e-15)
    assert_allclose(m.rotation, np.broadcast_to(NSRT.home_rotation, (len(m), 3, 3)), atol=0)
    assert m.moving_base


@pytest.mark.parametrize("e0, e1, t0", [(0.5, 0.505, 0.0), (0.505, 0.5, 1.3)])
def test_short_slew_samples_every_period_and_forward_simulates(e0, e1, t0):
    """A slew whose duration is off the sample lattice: samples t0 + k / sample_rate, the
    dish resting at e1 from T to the next lattice time; simulate's 1 ms step divides all."""
    from nsrt_sim.driver import simulate

    mt = NSRT.mount
    sr = 10.0
    m = tr.slew(NSRT, e0, e1, sample_rate=sr, t0=t0)
    # 0.005 rad < rate^2 / acc: triangular, T = 2 sqrt(d / acc) = 1.5139 s (closed form),
    # not a multiple of 0.1 s: 17 samples to 1.6 s.
    T, _ = _trapezoid_reference(0.005, mt.elevation_rate_max, mt.elevation_acc_max)
    assert 15 < T * sr < 16
    assert_allclose(m.t, t0 + np.arange(17) / sr, rtol=0, atol=1e-15)  # k / sr, one rounding
    rest = m.t - t0 >= T
    assert rest.sum() == 1
    assert_allclose(m.elevation[rest], e1, rtol=0, atol=0)  # exactly at the end, at rest
    for f in ("elevation_rate", "elevation_acc", "velocity", "acceleration"):
        assert not np.any(getattr(m, f)[rest]), f
    assert_allclose(m.elevation[0], e0, rtol=0, atol=0)
    # The forward simulation accepts it (it rejects intervals that are not whole 1 ms
    # steps) and tracks the pose to the 1e-5 m bound of tests/multibody/test_forward.py.
    res = simulate(NSRT, m)
    assert_allclose(res.t, m.t, rtol=0, atol=0)
    assert res.position_error.max() < 1e-5


def test_slew_on_the_lattice_ends_exactly_at_its_duration():
    # 40 -> 45 deg and back at 0.5 deg/s, 0.5 deg/s^2: T = 11 s (closed form), 1101 samples
    # at 100 Hz from t0 = 0.3 s; the last time is t0 + T (not a k / sr rounding of it).
    for e0, e1 in ((40, 45), (45, 40)):
        m = tr.slew(NSRT, e0 * DEG, e1 * DEG, t0=0.3)
        T = tr.trapezoid_profile(np.zeros(1), e0 * DEG, e1 * DEG, 0.5 * DEG, 0.5 * DEG)[3]
        assert_allclose(T, 11.0, rtol=1e-15)  # 5 deg / 0.5 deg/s + 1 s, to round-off
        assert len(m) == 1101
        assert m.t[-1] == 0.3 + T
        assert m.elevation[-1] == e1 * DEG
        assert m.elevation_rate[-1] == 0 and m.elevation_acc[-1] == 0


def test_slew_derivatives_away_from_breakpoints():
    # 10 -> 80 deg at 0.5 deg/s, 0.5 deg/s^2: breakpoints at 1 s, 140 s, 141 s.
    t = np.concatenate([np.linspace(0.05, 0.95, 7), np.linspace(1.05, 139.9, 9),
                        np.linspace(140.05, 140.95, 7), [-1.0, 142.0]])
    t.sort()
    assert_fd_derivatives(lambda s: tr.slew(NSRT, 10 * DEG, 80 * DEG, t=s), t)
    # Triangular profile, custom rate/acc, starting at t0 = 2 s (peak at 2 + 0.4 s).
    t = np.concatenate([np.linspace(2.01, 2.39, 5), np.linspace(2.41, 2.79, 5)])
    assert_fd_derivatives(
        lambda s: tr.slew(NSRT, 40 * DEG, 39.92 * DEG, rate=0.4 * DEG, acc=0.5 * DEG, t=s,
                          t0=2.0), t)


def test_slew_elevation_is_continuous_at_breakpoints():
    mt = NSRT.mount
    ta = mt.elevation_rate_max / mt.elevation_acc_max
    _, _, _, T = tr.trapezoid_profile(np.zeros(1), 10 * DEG, 80 * DEG,
                                      mt.elevation_rate_max, mt.elevation_acc_max)
    for bp in (ta, T - ta, T):
        m = tr.slew(NSRT, 10 * DEG, 80 * DEG, t=np.array([bp - 1e-9, bp + 1e-9]))
        # Jump over 2e-9 s at <= 0.5 deg/s: < 2e-11 rad; the rate is continuous too.
        assert_allclose(m.elevation[0], m.elevation[1], atol=2e-11)
        assert_allclose(m.elevation_rate[0], m.elevation_rate[1], atol=1e-11)


def test_trapezoid_corners_are_where_the_acceleration_jumps():
    # Closed form: 10 -> 80 deg at 0.5 deg/s, 0.5 deg/s^2: ta = 1 s, cruise 139 s, T = 141 s;
    # 40 -> 39.92 deg at 0.4 deg/s, 0.5 deg/s^2 is triangular: ta = sqrt(0.08 / 0.5) = 0.4 s.
    cases = [((10 * DEG, 80 * DEG, 0.5 * DEG, 0.5 * DEG), [0.0, 1.0, 140.0, 141.0]),
             ((40 * DEG, 39.92 * DEG, 0.4 * DEG, 0.5 * DEG), [0.0, 0.4, 0.8])]
    for args, ref in cases:
        c = tr.trapezoid_corners(*args)
        assert_allclose(c, ref, rtol=1e-12, atol=1e-12)
        assert_allclose(c[-1], tr.trapezoid_profile(np.zeros(1), *args)[3], rtol=1e-15)
        # The acceleration is constant between corners and jumps by >= acc at each one.
        eps = 1e-6
        lo = tr.trapezoid_profile(c - eps, *args)[2]
        hi = tr.trapezoid_profile(c + eps, *args)[2]
        assert np.all(np.abs(hi - lo) >= args[3] * (1 - 1e-12))
        mid = tr.trapezoid_profile(0.5 * (c[1:] + c[:-1]), *args)[2]
        assert_allclose(mid, hi[:-1], rtol=0, atol=0)
    assert_allclose(tr.trapezoid_corners(0.3, 0.3, 0.1, 0.1), [0.0], atol=0)


# Full range; downward from t0 = 2 s; triangular (0.08 deg: ta = sqrt(0.08 / 0.5) = 0.4 s).
@pytest.mark.parametrize("e0, e1, t0", [(5, 90, 0.0), (50, 45, 2.0), (30, 30.08, 0.0)])
def test_slew_refined_corners_grid(e0, e1, t0):
    mt = NSRT.mount
    dt, win = 1e-3, 0.05
    step = 1 / NSRT.default_motion.sample_rate
    m = tr.slew(NSRT, e0 * DEG, e1 * DEG, refine_corners=dt, refine_window=win, t0=t0)
    tr.check_motion(NSRT, m)  # within stroke and mount limits (slew checks it too)
    c = t0 + tr.trapezoid_corners(e0 * DEG, e1 * DEG, mt.elevation_rate_max,
                                  mt.elevation_acc_max)
    # Every corner is a sample (to round-off of t0 + corner: 1 ulp of ~171 s ~ 3e-14 s).
    k = np.searchsorted(m.t, c - 1e-9)
    assert_allclose(m.t[k], c, rtol=0, atol=1e-13)
    # Every interval an integer multiple of dt to 1e-9 relative (what simulate requires);
    # dt within the windows, at most the sample interval elsewhere.
    n = np.diff(m.t) / dt
    assert np.abs(n - np.round(n)).max() < 1e-9 * n.max()
    assert np.round(n).min() == 1 and np.round(n).max() == round(step / dt)
    near = np.min(np.abs(m.t[:-1, None] - c[None]), axis=1) < win - 1e-9
    assert_allclose(np.diff(m.t)[near], dt, rtol=1e-9)
    # Same motion as the uniform slew at the common samples away from the corners.
    u = tr.slew(NSRT, e0 * DEG, e1 * DEG, t0=t0)
    idx = np.flatnonzero(np.isclose(m.t[:, None], u.t[None], rtol=0, atol=1e-9).any(1))
    far = np.min(np.abs(m.t[idx, None] - c[None]), axis=1) > 1e-6
    iu = np.searchsorted(u.t, m.t[idx[far]] - 1e-9)
    # Samples differ by round-off in t (~1e-13 s) times rates <= 0.5 deg/s.
    for f in ("elevation", "elevation_rate", "elevation_acc", "position", "velocity",
              "acceleration"):
        assert_allclose(getattr(m, f)[idx[far]], getattr(u, f)[iu], rtol=0, atol=1e-14,
                        err_msg=f)
    assert len(idx) >= len(u) - len(c)  # the uniform samples are kept (up to the corners)


def test_slew_refined_corner_samples_take_the_mean_acceleration():
    mt = NSRT.mount
    acc = mt.elevation_acc_max
    m = tr.slew(NSRT, 40 * DEG, 45 * DEG, refine_corners=1e-3)
    c = tr.trapezoid_corners(40 * DEG, 45 * DEG, mt.elevation_rate_max, acc)  # 0, 1, 10, 11
    k = np.searchsorted(m.t, c - 1e-9)
    # First sample: the value after the start (the motion starts there); interior corners
    # and the end: the mean of the one-sided values (+acc|0, 0|-acc, -acc|0).
    assert_allclose(m.elevation_acc[k], [acc, acc / 2, -acc / 2, -acc / 2], rtol=1e-15)
    # The platform acceleration p'(E) Eddot + p''(E) Edot^2 at a corner is the mean of its
    # one-sided limits; E, Edot and v are continuous, so those equal the uniform slew's
    # (right-continuous) values at tc. Right limit: the profile at tc; left limit: linear
    # extrapolation from tc - eps, tc - 2 eps (error eps^2 |a''| < 1e-12 x 1e-4 m/s^4).
    eps = 1e-6
    for j, tc in zip(k[1:], c[1:], strict=True):
        s = tr.slew(NSRT, 40 * DEG, 45 * DEG, t=np.array([tc - 2 * eps, tc - eps, tc]))
        left = 2 * s.acceleration[1] - s.acceleration[0]
        # atol: round-off of a ~ 1e-4 m/s^2 (~1e-20) and of tc (~2e-15 s x 1e-4 m/s^3).
        assert_allclose(m.acceleration[j], 0.5 * (left + s.acceleration[2]), rtol=0,
                        atol=1e-16)
        assert_allclose(m.velocity[j], s.velocity[2], rtol=0, atol=1e-16)
        assert_allclose(m.position[j], s.position[2], rtol=0, atol=1e-15)
    # The default (uniform) slew keeps the right-continuous value at a corner sample.
    u = tr.slew(NSRT, 40 * DEG, 45 * DEG)
    assert_allclose(u.elevation_acc[np.argmin(np.abs(u.t - 1.0))], 0.0, atol=0)


def test_slew_refined_corners_rejections():
    with pytest.raises(MotionError, match="either t or refine_corners"):
        tr.slew(NSRT, 40 * DEG, 45 * DEG, t=np.linspace(0, 11, 12), refine_corners=1e-3)
    # 0.5 deg/s at 0.3 deg/s^2: ta = 5/3 s, not a multiple of 1 ms.
    with pytest.raises(MotionError, match="s\\) is not an integer multiple of the fine step"):
        tr.slew(NSRT, 40 * DEG, 45 * DEG, acc=0.3 * DEG, refine_corners=1e-3)
    with pytest.raises(MotionError, match="sample interval .* not an integer multiple"):
        tr.slew(NSRT, 40 * DEG, 45 * DEG, sample_rate=30.0, refine_corners=1e-3)
    with pytest.raises(MotionError, match="fine step"):
        tr.slew(NSRT, 40 * DEG, 45 * DEG, refine_corners=-1e-3)


# --------------------------------------------------------------------------- CSV

def _csv_tolerance(amp, freq, h, order):
    """Quintic spline error scale |f^(6)| h^(6-order) for f = A sin(2 pi f t)."""
    return np.max(np.abs(amp) * (2 * np.pi * freq) ** 6) * h ** (6 - order)


def test_csv_round_trip_reproduces_sinusoid_derivatives(tmp_path):
    m = tr.default_motion(NSRT)
    path = tr.to_csv(m, tmp_path / "m.csv")
    assert path.read_text().splitlines()[0] == ",".join(tr.CSV_POSE_COLUMNS
                                                        + tr.CSV_BASE_COLUMNS)
    r = tr.from_csv(NSRT, path)
    assert_allclose(r.t, m.t, atol=0)
    # Interpolation reproduces the samples up to rounding of the spline evaluation.
    assert_allclose(r.position, m.position, atol=1e-14)
    assert_allclose(r.rotation, m.rotation, atol=1e-14)
    spec = NSRT.default_motion
    h = 1 / spec.sample_rate
    tol_v = _csv_tolerance(spec.amplitude, spec.frequency, h, 1)  # 4e-9
    tol_a = _csv_tolerance(spec.amplitude, spec.frequency, h, 2)  # 4e-7
    for k, tol in (("velocity", tol_v), ("angular_velocity", tol_v),
                   ("acceleration", tol_a), ("angular_acceleration", tol_a)):
        assert_allclose(getattr(r, k), getattr(m, k), atol=tol, err_msg=k)
    assert_allclose(r.elevation, m.elevation, atol=1e-15)
    assert_allclose(r.elevation_rate, 0, atol=1e-12)


def test_csv_resampled_derivatives_are_the_spline_derivatives(tmp_path):
    m = tr.sinusoid(TSAI, np.linspace(0, 2, 81), [0.1, 0.05, 0.1, 0.1, 0.05, 0.1], 0.7)
    path = tr.to_csv(m, tmp_path / "m.csv")
    t = np.linspace(0.1, 1.9, 17)
    assert_fd_derivatives(lambda s: tr.from_csv(TSAI, path, t=s), t,
                          atol_v=ATOL_V, atol_a=1e-8)  # spline: 2x larger |f^(5)|


def test_csv_angles_are_unwrapped(tmp_path):
    m = tr.default_motion(NSRT, duration=2.0)
    tr.to_csv(m, tmp_path / "a.csv")
    lines = (tmp_path / "a.csv").read_text().splitlines()
    head, rows = lines[0].split(","), [r.split(",") for r in lines[1:]]
    iy = head.index("yaw_rad")
    for r in rows[50:120]:  # the same rotation, written 2 pi higher
        r[iy] = repr(float(r[iy]) + 2 * np.pi)
    (tmp_path / "b.csv").write_text("\n".join([lines[0]] + [",".join(r) for r in rows]))
    a, b = tr.from_csv(NSRT, tmp_path / "a.csv"), tr.from_csv(NSRT, tmp_path / "b.csv")
    # 2 pi added to ~6 rad loses ~1e-15 rad per sample; the spline amplifies it by ~1/h^2.
    assert_allclose(b.rotation, a.rotation, atol=1e-14)
    assert_allclose(b.angular_acceleration, a.angular_acceleration, atol=1e-9)


def test_csv_smoothing_reduces_noise(tmp_path):
    m = tr.default_motion(NSRT)
    rng = np.random.default_rng(11)
    noise = 1e-6  # m and rad, white
    data = np.column_stack([m.t, m.position + rng.normal(0, noise, (len(m), 3)),
                            matrix_to_rpy(m.rotation) + rng.normal(0, noise, (len(m), 3)),
                            m.elevation])
    path = tmp_path / "noisy.csv"
    np.savetxt(path, data, delimiter=",", fmt="%.17g", comments="",
               header="t_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad,elevation_rad")
    from nsrt_sim.trajectory.smoothing import NoiseWarning

    with pytest.warns(NoiseWarning, match="noise-dominated"):
        raw = tr.from_csv(NSRT, path)
    smooth = tr.from_csv(NSRT, path, smoothing=(noise, noise))
    assert set(smooth.meta["smoothing"]["residual_rms"]) == set(tr.CSV_POSE_COLUMNS[1:]) | {
        "elevation_rad"}
    # The smoothing spline meets its residual RMS; FITPACK's knot search may stop ~1 % off
    # (seen: 0.76 % on pitch), hence 2 %.
    res_p = np.sqrt(np.mean((smooth.position - data[:, 1:4]) ** 2, axis=0))
    res_a = np.sqrt(np.mean((matrix_to_rpy(smooth.rotation) - data[:, 4:7]) ** 2, axis=0))
    assert_allclose(np.r_[res_p, res_a], noise, rtol=0.02)
    err_raw = np.abs(raw.acceleration - m.acceleration).max()
    err_smooth = np.abs(smooth.acceleration - m.acceleration).max()
    # Interpolating noise sigma amplifies it by ~1/h^2 = 1e4 (~1e-2 m/s^2); a spline that
    # averages over many samples must be at least 10x better.
    assert err_smooth < err_raw / 10


def test_csv_fixed_mount_round_trip_and_comments(tmp_path):
    m = tr.default_motion(TSAI)
    path = tr.to_csv(m, tmp_path / "t.csv")
    path.write_text("# Tsai motion\n\n" + path.read_text())
    r = tr.from_csv(TSAI, path, name="tsai csv")
    assert r.name == "tsai csv" and not r.moving_base
    # Tsai: f^(6) = 0.2 * 3^6; h = 5 ms: acceleration error scale 0.2*729*6e-10 ~ 1e-7.
    assert_allclose(r.acceleration, m.acceleration, atol=1e-7)


def test_csv_constant_base_columns_are_at_rest(tmp_path):
    m = tr.default_motion(NSRT)  # dish at a constant elevation, azimuth 0
    r = tr.from_csv(NSRT, tr.to_csv(m, tmp_path / "d.csv"))
    assert not r.moving_base
    assert_allclose(r.elevation, m.elevation, rtol=0, atol=0)  # 17 digits round-trip
    # A constant nonzero azimuth column too.
    path = tmp_path / "a.csv"
    tr.to_csv(tr.static(NSRT, np.linspace(0, 1, 11), elevation=0.7, azimuth=1.2), path)
    r = tr.from_csv(NSRT, path)
    assert not r.moving_base
    assert_allclose(r.azimuth, 1.2, rtol=0, atol=0)


def test_csv_fixed_mount_nonzero_elevation_names_the_file_once(tmp_path):
    path = tr.to_csv(tr.default_motion(TSAI), tmp_path / "tsai_e.csv")
    lines = path.read_text().splitlines()
    lines[3] = ",".join(lines[3].split(",")[:-2] + ["0.25", "0"])  # file line 4, row 3
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(MotionError) as e:
        tr.from_csv(TSAI, path)
    msg = str(e.value)
    assert msg.count("tsai_e.csv") == 1, msg
    assert msg == (f"{path}: line 4: the file's elevation_rad column is nonzero (0.25 rad) "
                   "but parameter set tsai2000 has a fixed mount")
    # A stroke error is prefixed by the path once too, with the motion name if given.
    bad = tmp_path / "far.csv"
    bad.write_text("\n".join([GOOD_HEADER] + _rows(z=2.0)) + "\n")
    for name, label in ((None, str(bad)), ("far", f"{bad} (far)")):
        with pytest.raises(MotionError) as e:
            tr.from_csv(TSAI, bad, name=name)
        assert str(e.value).startswith(f"{label}: leg ") and str(e.value).count("far.csv") == 1


# --------------------------------------------------------------------------- CSV errors

GOOD_HEADER = "t_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad"


def _rows(n=8, z=1.0):
    return [f"{0.1 * k:.3f},-1.5,0,{z},0,0,0" for k in range(n)]


@pytest.mark.parametrize("lines, pattern", [
    (["t_s,x_m,y_m,roll_rad,pitch_rad,yaw_rad"] + ["0,0,0,0,0,0"] * 8,
     r"missing column\(s\) \['z_m'\]"),
    ([GOOD_HEADER + ",speed"] + [r + ",1" for r in _rows()], r"unknown column\(s\) \['speed'\]"),
    ([GOOD_HEADER + ",x_m"] + [r + ",1" for r in _rows()], r"duplicate column\(s\) \['x_m'\]"),
    ([GOOD_HEADER] + _rows()[:3] + ["0.150,-1.5,0,1,0,0,0"] + _rows()[4:],
     r"line 5, column t_s: time 0.15 s does not increase"),
    ([GOOD_HEADER] + _rows()[:2] + ["0.200,-1.5,nan,1,0,0,0"] + _rows()[3:],
     r"line 4, column y_m: nan is not a finite number"),
    ([GOOD_HEADER] + _rows()[:2] + ["0.200,-1.5,abc,1,0,0,0"] + _rows()[3:],
     r"line 4, column y_m: not a number: 'abc'"),
    ([GOOD_HEADER] + _rows()[:2] + ["0.200,-1.5,0,1,0,0"] + _rows()[3:],
     r"line 4 has 6 fields, the header has 7"),
    ([GOOD_HEADER] + _rows(5), r"5 data rows, need at least 6"),
    (["# only a comment"], r"empty motion CSV"),
    ([GOOD_HEADER] + _rows(z=2.0), r"leg \d leaves the stroke at t = 0 s"),
])
def test_csv_errors_name_file_line_and_column(tmp_path, lines, pattern):
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(MotionError, match=re.escape(str(path)) + ".*" + pattern):
        tr.from_csv(TSAI, path)


def test_csv_missing_file_and_conflicting_elevation(tmp_path):
    with pytest.raises(MotionError, match=r"nope.csv: motion CSV file not found"):
        tr.from_csv(NSRT, tmp_path / "nope.csv")
    path = tr.to_csv(tr.default_motion(NSRT, duration=1.0), tmp_path / "e.csv")
    with pytest.raises(MotionError, match="elevation_rad column; give no elevation"):
        tr.from_csv(NSRT, path, elevation=0.5)
    with pytest.raises(MotionError, match=r"requested times .* leave the file's span"):
        tr.from_csv(NSRT, path, t=np.array([0.5, 1.5]))
    with pytest.raises(MotionError, match="smoothing must be"):
        tr.from_csv(NSRT, path, smoothing=1e-3)
    # Without an elevation column an elevation mount needs the argument.
    no_base = tr.to_csv(tr.default_motion(NSRT, duration=1.0), tmp_path / "n.csv", base=False)
    with pytest.raises(MotionError, match="give an elevation"):
        tr.from_csv(NSRT, no_base)
    assert_allclose(tr.from_csv(NSRT, no_base, elevation=0.3).elevation, 0.3, atol=0)


# --------------------------------------------------------------------------- rejections

def _first_violation(lengths, lo, hi):
    bad = (lengths < lo) | (lengths > hi)
    k, i = np.argwhere(bad)[0]
    return k, i


@pytest.mark.parametrize("amp", [[0.0, 0.3, 0, 0, 0, 0], [0, 0, 0, 0.3, 0, 0],
                                 [0, 0, -0.2, 0, 0, 0]])
def test_stroke_rejection_names_time_and_leg(amp):
    t = np.linspace(0, 2, 201)
    unchecked = tr.from_rpy(NSRT, t, home6(NSRT) + np.outer(np.sin(np.pi * t), amp),
                            np.zeros((201, 6)), np.zeros((201, 6)),
                            tr.elevation_profile(NSRT, t, 0.5), "u", check=False)
    k, i = _first_violation(leg_lengths_loop(NSRT, unchecked), NSRT.leg_length_min,
                            NSRT.leg_length_max)
    with pytest.raises(MotionError, match=rf"sinusoid: leg {i + 1} leaves the stroke at "
                                          rf"t = {t[k]:.6g} s"):
        tr.sinusoid(NSRT, t, amp, 0.5, elevation=0.5)


def test_leg_lengths_match_definition():
    m = tr.default_motion(NSRT, duration=1.0)
    assert_allclose(tr.leg_lengths(NSRT, m.position, m.rotation), leg_lengths_loop(NSRT, m),
                    atol=1e-15)


def test_elevation_limit_rejections_name_time():
    t = np.arange(0.0, 200.0, 1.0)
    with pytest.raises(MotionError, match=r"elevation below the minimum at t = 0 s"):
        tr.static(NSRT, t, elevation=0.0)
    # E = 80 + 20 sin(2 pi t / 1000) deg passes 90 deg after 1000/12 = 83.3 s.
    with pytest.raises(MotionError, match=r"elevation above the maximum at t = 84 s"):
        tr.sinusoid(NSRT, t, 0, 0, elevation=(80 * DEG, 20 * DEG, 1e-3))


def test_rate_and_acceleration_rejections_name_time():
    mt = NSRT.mount
    t = np.arange(0.0, 5.0, 0.01) + 0.005
    # Edot = acc t exceeds rate_max (= acc_max here) after 1 s: first sample 1.005 s.
    with pytest.raises(MotionError, match=r"elevation rate above the limit at t = 1.005 s "
                                          r"\(0.5025 deg/s, limit 0.5 deg/s\)"):
        tr.slew(NSRT, 10 * DEG, 80 * DEG, rate=2 * mt.elevation_rate_max, t=t)
    with pytest.raises(MotionError, match=r"elevation acceleration above the limit at "
                                          r"t = 0.005 s \(1 deg/s\^2, limit 0.5 deg/s\^2\)"):
        tr.slew(NSRT, 10 * DEG, 80 * DEG, acc=2 * mt.elevation_acc_max, t=t)
    # Edot = 1 deg * 2 pi 0.5 Hz cos(...) = pi deg/s > 0.5 deg/s from the first sample.
    with pytest.raises(MotionError, match=r"elevation rate above the limit at t = 0.005 s"):
        tr.sinusoid(NSRT, t, 0, 0, elevation=(45 * DEG, 1 * DEG, 0.5))


def test_fixed_mount_rejects_base_motion():
    t = np.linspace(0, 1, 11)
    with pytest.raises(MotionError, match="fixed mount: give no elevation"):
        tr.static(TSAI, t, elevation=0.3)
    with pytest.raises(MotionError, match="fixed mount: give no azimuth"):
        tr.sinusoid(TSAI, t, 0, 0, azimuth=(0, 0.1, 1))
    with pytest.raises(MotionError, match="slew: parameter set tsai2000 has a fixed mount"):
        tr.slew(TSAI, 0.1, 0.2)
    m = tr.static(TSAI, t)
    rate = np.zeros(11)
    rate[4] = 1e-3
    bad = Motion(**{k: getattr(m, k) for k in tr.ARRAY_FIELDS if k != "azimuth_rate"},
                 azimuth_rate=rate, name="hand-made")
    with pytest.raises(MotionError, match=r"hand-made: a fixed mount \(tsai2000\) cannot have "
                                          r"elevation or azimuth motion \(nonzero at t = 0.4 s\)"):
        tr.check_motion(TSAI, bad)


def test_elevation_mount_needs_elevation_and_valid_specs():
    t = np.linspace(0, 1, 11)
    with pytest.raises(MotionError, match="has an elevation mount: give an elevation"):
        tr.static(NSRT, t)
    with pytest.raises(MotionError, match=r"elevation must be an angle \(rad\) or"):
        tr.static(NSRT, t, elevation=(0.5, 0.1))
    with pytest.raises(MotionError, match=r"azimuth must be an angle"):
        tr.static(NSRT, t, elevation=0.5, azimuth="north")


def test_bad_shapes_and_arguments():
    t = np.linspace(0, 1, 11)
    with pytest.raises(MotionError, match=r"amplitude must be a scalar or a finite 6-vector.*"
                                          r"shape \(5,\)"):
        tr.sinusoid(NSRT, t, np.zeros(5), 0.1, elevation=0.5)
    with pytest.raises(MotionError, match="frequency must be >= 0"):
        tr.sinusoid(NSRT, t, 0.01, -1.0, elevation=0.5)
    with pytest.raises(MotionError, match="pose must be"):
        tr.static(NSRT, t, elevation=0.5, pose=[0, 0, 1])
    with pytest.raises(MotionError, match="strictly increasing"):
        tr.static(NSRT, t[::-1], elevation=0.5)
    with pytest.raises(MotionError, match="non-empty 1-D"):
        tr.static(NSRT, np.zeros((2, 2)), elevation=0.5)
    with pytest.raises(MotionError, match="t1 > t0"):
        tr.min_jerk(NSRT, t, home6(NSRT), home6(NSRT), t0=1.0, t1=1.0, elevation=0.5)
    with pytest.raises(MotionError, match="rate .* and acc .* must be > 0"):
        tr.slew(NSRT, 0.2, 0.3, rate=0.0)
    m = tr.static(NSRT, t, elevation=0.5)
    kw = {k: getattr(m, k) for k in tr.ARRAY_FIELDS}
    with pytest.raises(MotionError, match=r"Motion.position must have shape \(11, 3\)"):
        Motion(**{**kw, "position": np.zeros((11, 2))})
    with pytest.raises(MotionError, match="Motion.velocity contains non-finite"):
        Motion(**{**kw, "velocity": np.full((11, 3), np.nan)})
    R = m.rotation.copy()
    R[3] *= 1.01
    with pytest.raises(MotionError, match=r"rotation at t = 0.3 s is not a rotation matrix"):
        tr.check_motion(NSRT, Motion(**{**kw, "rotation": R}, name="m"))


def test_to_csv_rejects_rpy_singularity(tmp_path):
    m = tr.static(TSAI, [0.0])
    R = rpy_to_matrix(np.array([0.0, np.pi / 2, 0.0]))[None]
    kw = {k: getattr(m, k) for k in tr.ARRAY_FIELDS}
    with pytest.raises(MotionError, match=r"pitch at t = 0 s is at \+-90 deg"):
        tr.to_csv(Motion(**{**kw, "rotation": R}, name="m"), tmp_path / "x.csv")


def test_motion_select_keeps_fields():
    m = tr.default_motion(NSRT, duration=1.0)
    s = m.select(slice(10, 20))
    assert len(s) == 10 and s.name == m.name
    assert_allclose(s.acceleration, m.acceleration[10:20], atol=0)


# --------------------------------------------------------------------------- properties

def test_min_jerk_accepts_p_R_pairs():
    start = home6(NSRT) + [0.02, -0.01, -0.03, 0.01, -0.02, 0.03]
    end = home6(NSRT) + [-0.03, 0.02, 0.04, -0.02, 0.015, -0.04]
    t = np.linspace(0, 2, 21)
    a = tr.min_jerk(NSRT, t, start, end, elevation=0.4)
    b = tr.min_jerk(NSRT, t, (start[:3], rpy_to_matrix(start[3:])),
                    (end[:3], rpy_to_matrix(end[3:])), elevation=0.4)
    for k in tr.ARRAY_FIELDS:
        assert_allclose(getattr(b, k), getattr(a, k), atol=1e-15, err_msg=k)
    with pytest.raises(MotionError, match=r"end as \(p, R\) needs"):
        tr.min_jerk(NSRT, t, start, (end[:3], np.eye(2)), elevation=0.4)
    with pytest.raises(MotionError, match="start: R is not a rotation matrix"):
        tr.min_jerk(NSRT, t, (start[:3], 2 * np.eye(3)), end, elevation=0.4)


@settings(max_examples=60, deadline=None)
@given(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5), st.floats(0.01, 1.0),
       st.floats(0.01, 1.0))
def test_trapezoid_profile_properties(x0, x1, rate, acc):
    _, _, _, T = tr.trapezoid_profile(np.zeros(1), x0, x1, rate, acc)
    d = abs(x1 - x0)
    ref_T, vpk = _trapezoid_reference(d, rate, acc)
    assert T == pytest.approx(ref_T, rel=1e-12, abs=1e-15)
    t = np.linspace(-0.1 * T - 1e-3, 1.1 * T + 1e-3, 2001)
    x, xd, xdd, _ = tr.trapezoid_profile(t, x0, x1, rate, acc)
    assert np.all(np.abs(xd) <= vpk * (1 + 1e-12))
    assert np.all(np.abs(xdd) <= acc)
    assert_allclose(x[t <= 0], x0, atol=0)
    assert_allclose(x[t >= T], x1, atol=0)
    # x is the integral of xd: trapezoid rule, exact up to O(dt^2 acc) at the 3 kinks.
    dt = t[1] - t[0]
    integral = x0 + np.concatenate([[0], np.cumsum(0.5 * (xd[1:] + xd[:-1]) * dt)])
    assert_allclose(x, integral, atol=3 * acc * dt**2 + 1e-12)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_min_jerk_random_endpoints(seed):
    rng = np.random.default_rng(seed)
    start = home6(TSAI) + rng.uniform(-0.05, 0.05, 6)
    end = home6(TSAI) + rng.uniform(-0.05, 0.05, 6)
    t = np.linspace(0.0, 1.0, 11)
    m = tr.min_jerk(TSAI, t, start, end)
    assert_allclose(m.position[[0, -1]], [start[:3], end[:3]], atol=1e-15)
    assert_allclose(m.rotation[-1], rpy_to_matrix(end[3:]), atol=1e-14)
    assert_allclose(np.r_[m.velocity[[0, -1]], m.acceleration[[0, -1]]], 0, atol=1e-15)
