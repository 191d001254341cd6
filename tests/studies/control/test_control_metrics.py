"""The control study's run figures against hand-made results with closed-form answers."""

import math

import numpy as np
import pytest

from nsrt_sim import trajectory
from nsrt_sim.params import load_params
from nsrt_sim.results import Result
from nsrt_sim.studies.control.metrics import run_metrics, time_weights

PARAMS = load_params("nsrt")
VERTEX = np.array([0.0, 0.0, 0.25])


def _result(motion, position, rotation, leg_error, torque):
    n = len(motion)
    z = np.zeros((n, 6))
    return Result(t=motion.t, actuator_force=z, leg_length=z, leg_rate=z, drive_torque=None,
                  motor_torque=torque, leg_length_error=leg_error,
                  extras={"platform_position": position, "platform_rotation": rotation})


def _motion(n=101, duration=2.0):
    t = np.linspace(0.0, duration, n)
    return trajectory.static(PARAMS, t, elevation=math.radians(45.0))


def test_time_weights_are_the_trapezoid_rule():
    # uneven grid: weights are half the neighbouring intervals; they sum to the span
    t = np.array([0.0, 0.1, 0.4, 1.0])
    assert np.allclose(time_weights(t), [0.05, 0.2, 0.45, 0.3], rtol=0, atol=1e-15)
    assert time_weights(np.array([3.0])).tolist() == [1.0]


def test_constant_offset_and_sinusoidal_leg_error():
    m = _motion(n=201)  # 10 ms apart: the sine's peaks at 0.25 s, 1.25 s are samples
    off = np.array([3e-6, -4e-6, 0.0])  # 5 um
    a = 2e-6
    # a sine of two whole periods over the span: the trapezoid rule integrates sin^2 over
    # whole periods exactly (discrete orthogonality), RMS a / sqrt(2)
    leg = np.outer(a * np.sin(2 * np.pi * m.t), np.arange(1, 7))
    tq = np.full((len(m), 6), 0.5)
    res = _result(m, m.position + off, m.rotation, leg, tq)
    f = run_metrics(res, m, VERTEX, peak_torque=3.8)
    # 5 um exactly, to the round-off of subtracting positions of ~1 m (1e-16 m -> 1e-10 um)
    assert f.rms_vertex_error_um == pytest.approx(5.0, abs=1e-9)
    assert f.max_vertex_error_um == pytest.approx(5.0, abs=1e-9)
    assert f.max_orientation_error_urad == 0.0
    assert np.allclose(f.rms_leg_error_um, a * 1e6 / math.sqrt(2) * np.arange(1, 7),
                       rtol=1e-12)
    assert f.max_leg_error_um == pytest.approx(6 * a * 1e6, rel=1e-12)
    assert f.peak_motor_torque_nm == 0.5 and f.rms_motor_torque_nm == pytest.approx(0.5)
    assert f.saturation_time_s == 0.0


def test_tilt_moves_the_vertex_by_the_chord():
    m = _motion(n=11)
    th = 20e-6  # rad about x_B
    c, s = math.cos(th), math.sin(th)
    rx = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    rot = m.rotation @ rx  # tilt about the platform's x axis
    res = _result(m, m.position, rot, np.zeros((len(m), 6)), np.zeros((len(m), 6)))
    f = run_metrics(res, m, VERTEX, peak_torque=3.8)
    # the vertex at 0.25 m on the axis moves along the chord 2 r sin(th / 2)
    assert f.max_vertex_error_um == pytest.approx(1e6 * 2 * 0.25 * math.sin(th / 2),
                                                  rel=1e-9)
    assert f.rms_orientation_error_urad == pytest.approx(20.0, rel=1e-9)


def test_saturation_time_is_the_weight_of_the_saturated_samples():
    m = _motion(n=101, duration=1.0)  # 10 ms apart
    tq = np.zeros((len(m), 6))
    tq[20:31, 3] = -3.8  # samples 20..30 at the peak (negative counts: |T|)
    res = _result(m, m.position, m.rotation, np.zeros((len(m), 6)), tq)
    f = run_metrics(res, m, VERTEX, peak_torque=3.8)
    # 11 interior samples of 10 ms each
    assert f.saturation_time_s == pytest.approx(0.11, abs=1e-12)
    assert f.peak_motor_torque_nm == 3.8
