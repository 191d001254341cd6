"""validation.sweep: elevation parsing, the static sin/cos fit, per-elevation files, resume.

The static fit is checked against a physical law: at rest the actuator forces are linear
in gravity, and gravity in B is g (0, -cos E, sin E) (physics-notes sections 1, 5), so
f(E) = a sin E + b cos E exactly, with a = f(90 deg) and b = the force under g along -y_B.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose

import analytic
from nsrt_sim import trajectory
from nsrt_sim.params import load_params
from validation import sweep


@pytest.fixture(scope="module")
def nsrt():
    return load_params("nsrt")


def test_parse_elevations(nsrt):
    assert_allclose(sweep.parse_elevations(None, nsrt), np.arange(5.0, 90.1, 5.0))
    assert_allclose(sweep.parse_elevations("10,20,30", nsrt), [10, 20, 30])
    assert_allclose(sweep.parse_elevations("5:90:5", nsrt), np.arange(5.0, 90.1, 5.0))
    assert_allclose(sweep.parse_elevations("30:40:20", nsrt), [30])  # stop not on the grid
    for bad, msg in (("0:90:5", "outside the mount limits"), ("95", "outside the mount"),
                     ("a,b", "give a list"), ("5:90", "give a list"), ("5:90:0", "give a list"),
                     ("", "no elevations")):
        with pytest.raises(sweep.SweepError, match=msg):
            sweep.parse_elevations(bad, nsrt)
    with pytest.raises(sweep.SweepError, match="fixed mount"):
        sweep.parse_elevations(None, load_params("tsai2000"))


def test_static_fit_closed_form():
    e = np.arange(5.0, 90.1, 5.0)
    a, b, c = np.arange(1.0, 7.0) * 100, -np.arange(1.0, 7.0) * 30, np.full(6, 5.0)
    f = np.outer(np.sin(np.radians(e)), a) + np.outer(np.cos(np.radians(e)), b) + c
    fit = sweep.static_fit(e, f)
    assert_allclose(fit["sin_cos_const"]["a_N"], a, rtol=1e-12)
    assert_allclose(fit["sin_cos_const"]["c_N"], c, rtol=1e-10)
    assert fit["sin_cos_const"]["residual_relative"] < 1e-13
    # Without the constant the 5 N offset must show up as a residual.
    assert fit["sin_cos"]["residual_relative"] > 1e-3
    assert sweep.static_fit([10.0], f[:1])["sin_cos"] is None  # under-determined


def test_sweep_static_fit_analytic(tmp_path, nsrt):
    cfg = sweep.SweepConfig(nsrt.source, nsrt.sha256, "static", 1.0, 5.0, "analytic")
    out = sweep.run_sweep(cfg, sweep.parse_elevations("5:90:5", nsrt), tmp_path,
                          progress=False, plot=False, rating=1e4)
    eng = out.summary["engines"]["analytic"]
    fit = eng["static_fit"]["sin_cos"]
    # Round-off of the virtual-work solve at ~1e3 N forces is ~1e-13 N; 1e-9 leaves margin.
    assert fit["residual_relative"] < 1e-9
    # a = force at E = 90 deg (gravity along +z_B), from a separate direct analytic call.
    f90 = analytic.inverse_dynamics(nsrt, trajectory.static(nsrt, np.zeros(1),
                                                            elevation=np.pi / 2)).actuator_force
    scale = eng["static_fit"]["force_scale_N"]
    assert_allclose(fit["a_N"], f90[0], rtol=0, atol=1e-9 * scale)
    # b: f(E) - a sin E = b cos E at E = 30 deg.
    f30 = analytic.inverse_dynamics(nsrt, trajectory.static(nsrt, np.zeros(1),
                                                            elevation=np.pi / 6)).actuator_force
    assert_allclose(fit["b_N"], (f30[0] - f90[0] * 0.5) / np.cos(np.pi / 6), rtol=0,
                    atol=1e-9 * scale)
    # A static motion: max == min == rms (up to sign) at every elevation.
    assert_allclose(eng["max_N"], eng["min_N"], rtol=0, atol=1e-9 * scale)
    assert_allclose(eng["margin_N"], 1e4 - np.abs(eng["max_N"]).max(), rtol=1e-12)
    assert (tmp_path / "sweep.csv").read_text().count("\n") == 1 + 18 * 6
    assert len(list((tmp_path / "elevations").glob("E*.json"))) == 18


def test_resume_rejects_other_settings(tmp_path, nsrt):
    cfg = sweep.SweepConfig(nsrt.source, nsrt.sha256, "static", 1.0, 5.0, "analytic")
    sweep.run_sweep(cfg, [10.0], tmp_path, progress=False, plot=False)
    other = sweep.SweepConfig(nsrt.source, nsrt.sha256, "default", 1.0, 5.0, "analytic")
    with pytest.raises(sweep.SweepError, match="other settings"):
        sweep.run_sweep(other, [10.0], tmp_path, resume=True, progress=False, plot=False)
    again = sweep.run_sweep(cfg, [10.0, 20.0], tmp_path, resume=True, progress=False,
                            plot=False)
    assert again.skipped == [10.0] and again.computed == [20.0]
