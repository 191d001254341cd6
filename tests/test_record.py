"""The batched recorder of the forward simulation against the per-sample reference.

:class:`nsrt_sim.multibody.record.Recorder` (two lean MuJoCo passes per sample, exact
``Jdot qvel`` from ``cdof_dot``, rigid closures solved by blocks) must record what the
first, per-sample implementation (tests/reference_recorder.py: ``mj_forward``, ``Jdot qvel``
by finite differences, dense solve) records at the same states.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from reference_recorder import ReferenceRecorder, _closure_jdot_qvel

import nsrt_sim.multibody.forward as forward
from nsrt_sim import trajectory
from nsrt_sim.driver import simulate
from nsrt_sim.multibody.record import Recorder

#: Reference relative error of its Jdot qvel: second central difference with a 1e-4 step,
#: truncation ~1e-8 relative (tests/reference_recorder.py); closure forces and joint
#: reactions inherit at most that fraction of the peak force.
FD_REL = 1e-8
#: Lever (m) turning a force error into a moment error: the legs and platform are ~1-2 m.
LEVER = 2.0


def _recorded_inputs(monkeypatch, params, motion, variant):
    """Run simulate, capturing the recorder's model, index and per-chunk inputs."""
    cap = {"calls": []}

    class Capturing(Recorder):
        def __init__(self, m, ix, n):
            super().__init__(m, ix, n)
            cap["init"] = (m, ix, n)

        def record(self, j0, state, qvel, ctrl):
            cap["calls"].append((j0, state.copy(), qvel.copy(), ctrl.copy()))
            super().record(j0, state, qvel, ctrl)

    monkeypatch.setattr(forward, "Recorder", Capturing)
    res = simulate(params, motion, variant)
    return res, cap


@pytest.mark.parametrize("case,variant", [("nsrt", "upu"), ("nsrt", "ups"), ("tsai", "upu")])
def test_batched_recorder_matches_the_per_sample_reference(monkeypatch, request, case, variant):
    params = request.getfixturevalue(case)
    motion = trajectory.default_motion(params, duration=0.2)
    res, cap = _recorded_inputs(monkeypatch, params, motion, variant)
    m, ix, n = cap["init"]
    ref = ReferenceRecorder(m, ix, _closure_rows(m, ix), n)
    for j0, state, qvel, ctrl in cap["calls"]:
        for k in range(state.shape[0]):
            ref.record(j0 + k, state[k], qvel[k], ctrl[k])
    new = {"actuator": np.concatenate(
        [res.actuator_force] + ([] if res.drive_torque is None else [res.drive_torque]), 1),
        "leg_length": res.leg_length, "leg_rate": res.leg_rate,
        "top_f": res.top_joint_force, "top_m": res.top_joint_moment,
        "base_f": res.base_joint_force, "base_m": res.base_joint_moment,
        "residual": res.closure_residual, "spin": res.passive_rotation_rate,
        "position": res.extras["platform_position"],
        "rotation": res.extras["platform_rotation"]}
    o = ref.out
    # Same MuJoCo state evaluation: identical up to the order of floating-point sums.
    for k in ("actuator", "leg_length", "leg_rate", "residual", "spin", "position", "rotation"):
        want = o[k][:, :new[k].shape[1]] if k == "actuator" else o[k]
        np.testing.assert_allclose(new[k], want, rtol=0, atol=1e-13 * np.abs(want).max() + 1e-300,
                                   err_msg=k)
    fpeak = max(np.abs(o["top_f"]).max(), np.abs(o["base_f"]).max())
    for k in ("top_f", "base_f"):
        np.testing.assert_allclose(new[k], o[k], rtol=0, atol=FD_REL * fpeak, err_msg=k)
    for k in ("top_m", "base_m"):
        np.testing.assert_allclose(new[k], o[k], rtol=0, atol=FD_REL * fpeak * LEVER, err_msg=k)


def _closure_rows(m, ix):
    d = mujoco.MjData(m)
    mujoco.mj_fwdPosition(m, d)
    return ix.closure_rows(m, d)


@pytest.mark.parametrize("variant", ["upu", "ups"])
def test_jdot_qvel_and_rigid_solution(monkeypatch, nsrt, variant):
    """Exact Jdot qvel against the reference's finite differences; the block solve satisfies
    M qacc = qfrc_smooth + J^T f and J qacc = -Jdot qvel."""
    motion = trajectory.default_motion(nsrt, duration=0.05)
    _, cap = _recorded_inputs(monkeypatch, nsrt, motion, variant)
    m, ix, n = cap["init"]
    rec = Recorder(m, ix, n)
    rm, d, probe = rec.m, mujoco.MjData(rec.m), mujoco.MjData(rec.m)
    _, state, qvel, ctrl = cap["calls"][0]
    K, nv, nb = state.shape[0], rm.nv, rm.nbody
    nc = 6 * ix.neq_rows
    J, M, fs, jfd = np.zeros((K, nc, nv)), np.zeros((K, nv, nv)), np.zeros((K, nv)), []
    cdd, cvel = np.zeros((K, nv, 6)), np.zeros((K, nb, 6))
    xpos, xmat, xquat, com = (np.zeros((K, nb, 3)), np.zeros((K, nb, 9)), np.zeros((K, nb, 4)),
                              np.zeros((K, 3)))
    for k in range(K):
        d.qpos[:], d.qvel[:], d.ctrl[:] = state[k, 1:1 + rm.nq], qvel[k], ctrl[k]
        mujoco.mj_forward(rm, d)
        J[k] = d.efc_J[:nc * nv].reshape(nc, nv)
        mujoco.mj_fullM(rm, d, M[k])
        fs[k], cdd[k], cvel[k] = d.qfrc_smooth, d.cdof_dot, d.cvel
        xpos[k], xmat[k], xquat[k], com[k] = d.xpos, d.xmat, d.xquat, d.subtree_com[ix.root]
        jfd.append(_closure_jdot_qvel(rm, d, probe, np.arange(nc)))
    jdot = rec._jdot_qvel(qvel, cdd, cvel, xpos, xmat, xquat, com)
    jfd = np.array(jfd)
    # The reference's error: truncation ~1e-8 relative, and round-off of the residuals
    # (differences of world positions, a few ulp of the largest body position each) divided
    # by the squared step s = 1e-4 / max|qvel|, which dominates here (~4e-7 of the peak).
    s = 1e-4 / np.abs(qvel).max(axis=1, keepdims=True)
    ulp = np.finfo(float).eps * np.abs(xpos).max()
    bound = 1e-8 * np.abs(jfd).max() + 4 * ulp / s**2
    assert np.all(np.abs(jdot - jfd) <= bound)
    qacc, f = rec._rigid(J, M, fs, jdot)
    lhs = np.einsum("kij,kj->ki", M, qacc)
    rhs = fs + np.einsum("kci,kc->ki", J, f)
    scale = np.abs(np.einsum("kij,kj->ki", np.abs(M), np.abs(qacc))).max() + np.abs(fs).max()
    # Block solve in double precision: residuals at round-off of the largest term (the
    # closure blocks' condition numbers are ~1e2-1e3 on NSRT).
    np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-11 * scale)
    cres = np.einsum("kci,ki->kc", J, qacc) + jdot
    np.testing.assert_allclose(cres, 0, atol=1e-11 * (np.abs(jdot).max()
                                                      + np.abs(J).max() * np.abs(qacc).max()))
