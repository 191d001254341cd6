"""Stepping the forward model in C (``mujoco.batch`` rollout) and recording each sample.

The rollout runs one step past the last sample. The recorded state of sample j is the
integrator's position at ``t_j`` with its velocity synchronised to ``t_j``, re-evaluated in
continuous time with the setpoints at ``t_j`` (:class:`.record.Recorder`, batched over the
samples of each rollout chunk); the closure forces are those of rigid closures at that
state. The next chunk steps on a worker thread while the chunk before is recorded
(:func:`rollout`). MuJoCo warnings, non-finite states and tracking errors above the limits
raise :class:`SimulationError`.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from nsrt_sim.kinematics.rotations import orientation_error

from ..trajectory import Motion
from .errors import SimulationError, SimulationOptionError
from .record import Recorder

#: Steps per rollout call: bounds the memory of the recorded states.
_CHUNK_STEPS = 2000
#: Steps of the first and the last chunk: the recording waits for the first chunk's
#: stepping and the return for the last chunk's recording (neither overlaps).
_EDGE_CHUNK_STEPS = 250
_FULLPHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS
_CTRL_XFRC = int(mujoco.mjtState.mjSTATE_CTRL) | int(mujoco.mjtState.mjSTATE_XFRC_APPLIED)


def check_closure_rows_only(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    """Raise unless every active constraint is a closure row (the recorder assumes it)."""
    mujoco.mj_fwdPosition(m, d)
    if not np.all(d.efc_type[:d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY):
        raise SimulationOptionError("simulate: the model has active constraints other than "
                                    "the closures (contacts or limits)")


def synchronised_velocity(v_k: np.ndarray, v_next: np.ndarray, v_at: float) -> np.ndarray:
    """Velocity at the sample time from two consecutive velocity states, (..., nv).

    A state velocity belongs to ``t + v_at h`` (``_TIMING``: -1/2 for the leapfrog-type
    integrators, 0 for RK4), the next one to a step later; linear interpolation to ``t``
    (for leapfrog the mean of the two half-step velocities) is second-order accurate.
    """
    return v_k - v_at * (v_next - v_k)


def rollout(m: mujoco.MjModel, d: mujoco.MjData, rec: Recorder, motion: Motion,
            ctrl: np.ndarray, ctrl_sample: np.ndarray, first: np.ndarray, h: np.ndarray,
            v_at: float, max_position_error: float,
            max_orientation_error: float, xfrc: np.ndarray | None = None,
            xfrc_sample: np.ndarray | None = None) -> tuple[float, float, float]:
    """Step ``m`` from the state of ``d`` under the ``ctrl`` rows and record every sample.

    The steps run in chunks (:func:`_chunks`) on a worker thread (``Batch.rollout``
    runs in C without the GIL) while this thread checks and records the chunk before:
    the recording overlaps the stepping. The chunks are checked and recorded in order, so
    an error names the same first time as a sequential run, and the values are those of
    the sequential run (the same calls on the same data).

    Parameters
    ----------
    m, d : the forward model and its initial state (ctrl of sample 0 already applied and
        ``mj_forward`` run)
    rec : Recorder filled in place, one row per sample of ``motion``
    ctrl : (S + 1, nu) ctrl rows per step; ctrl_sample : (N, nu) rows at the sample times
    first, h : step index of each sample and step lengths (s), from
        :func:`.control.step_times`
    v_at : the integrator's velocity time within a step (:data:`.control.TIMING`)
    max_position_error : m; max_orientation_error : rad; limits taken as instability
    xfrc, xfrc_sample : (S + 1, 6) and (N, 6) or None, the platform's ``xfrc_applied``
        (external wrench, :mod:`.external`) per step, set with each ctrl row, and at the
        sample times for the recorder

    Returns
    -------
    (setup, rollout, record) wall times, s: batch creation, the C stepping (summed over the
    chunks, on the worker thread) and the checks and recording of the chunks (on this
    thread, overlapping the stepping).
    """
    clock = time.perf_counter
    t0 = clock()
    state = np.zeros(mujoco.mj_stateSize(m, _FULLPHYSICS))
    mujoco.mj_getState(m, d, state, _FULLPHYSICS)
    # Used by the worker thread only (a Batch must not be used from two threads at once);
    # the recorder has its own Batch and MjData, used by this thread only.
    b = mjbatch.Batch(m, nsim=1, nthread=1)
    t_setup = clock() - t0
    mujoco.mj_getState(m, d, b.state[0], mujoco.mjtState.mjSTATE_INTEGRATION)
    nwarn = b.warning[0, :, 1].copy()
    step = _stepper(m, b, rec, ctrl, xfrc, clock)
    chunks = _chunks(int(first[-1]) + 1)
    step_end = motion.t[0] + np.cumsum(h)  # time after each step
    t_roll = t_rec = 0.0
    j_done = 0
    prev = state[None]  # the state after step c0 (here: the initial state)
    # On an error or Ctrl-C here the pool's exit waits for the chunk already stepping
    # (at most _CHUNK_STEPS steps, ~0.1 s) and no thread outlives the call.
    with ThreadPoolExecutor(max_workers=1) as pool:
        pending = pool.submit(step, *chunks[0])
        for i, (c0, c1) in enumerate(chunks):
            st, now, dt = pending.result()
            t_roll += dt
            if i + 1 < len(chunks):  # the next chunk steps while this one is recorded
                pending = pool.submit(step, *chunks[i + 1])
            tr = clock()
            _check_rollout(m, nwarn, now, st, step_end[c0:c1])
            st = np.concatenate([prev, st])  # states after steps c0 .. c1
            j_end = _record_chunk(m, rec, st, c0, c1, first, j_done, v_at, ctrl_sample,
                                  xfrc_sample)
            check_tracking(rec, motion, j_done, j_end, max_position_error,
                            max_orientation_error)
            j_done = j_end
            prev = st[-1:]
            t_rec += clock() - tr
    return t_setup, t_roll, t_rec


def _stepper(m: mujoco.MjModel, b: mjbatch.Batch, rec: Recorder, ctrl: np.ndarray,
             xfrc: np.ndarray | None, clock):
    """The chunk stepper of :func:`rollout`: ``step(c0, c1)`` gives the states after steps
    c0 + 1 .. c1, the warning counters after them and its wall time (s)."""
    def step(c0: int, c1: int) -> tuple[np.ndarray, np.ndarray, float]:
        ts = clock()
        if xfrc is None:
            st = b.rollout(c1 - c0, ctrl[None, c0:c1], record=[_FULLPHYSICS])[_FULLPHYSICS][0]
        else:  # ctrl then every body's xfrc_applied (the state vector's order), per step
            x = np.zeros((c1 - c0, m.nbody, 6))
            x[:, rec.ix.platform] = xfrc[c0:c1]
            u = np.concatenate([ctrl[c0:c1], x.reshape(c1 - c0, -1)], axis=1)
            st = b.rollout(c1 - c0, u[None], control_spec=_CTRL_XFRC,
                           record=[_FULLPHYSICS])[_FULLPHYSICS][0]
        return st, b.warning[0, :, 1].copy(), clock() - ts

    return step


def _record_chunk(m: mujoco.MjModel, rec: Recorder, st: np.ndarray, c0: int, c1: int,
                  first: np.ndarray, j_done: int, v_at: float, ctrl_sample: np.ndarray,
                  xfrc_sample: np.ndarray | None) -> int:
    """Record the samples whose states are in ``st`` (the states after steps c0 .. c1);
    returns the index after the last sample recorded."""
    # sample j is the state after step first[j]; its velocity needs the next state.
    j_end = int(np.searchsorted(first, c1 - 1, side="right"))
    if j_end > j_done:
        vel = slice(1 + m.nq, 1 + m.nq + m.nv)
        k = first[j_done:j_end] - c0
        qv = synchronised_velocity(st[k, vel], st[k + 1, vel], v_at)
        if xfrc_sample is None:
            rec.record(j_done, st[k], qv, ctrl_sample[j_done:j_end])
        else:
            rec.record(j_done, st[k], qv, ctrl_sample[j_done:j_end],
                       xfrc_sample[j_done:j_end])
    return j_end


def _chunks(n: int) -> list[tuple[int, int]]:
    """(start, end) step ranges covering ``n`` steps: the first :data:`_EDGE_CHUNK_STEPS`
    long, the last at most twice that, :data:`_CHUNK_STEPS` at most between them."""
    edge = _EDGE_CHUNK_STEPS
    edges = [0, min(edge, n)]
    while edges[-1] < n:
        rest = n - edges[-1]
        step = rest if rest <= 2 * edge else min(_CHUNK_STEPS, rest - edge)
        edges.append(edges[-1] + step)
    return list(zip(edges[:-1], edges[1:], strict=True))


def _check_rollout(m: mujoco.MjModel, nwarn: np.ndarray, now: np.ndarray, st: np.ndarray,
                   times: np.ndarray) -> None:
    """Raise SimulationError if MuJoCo warned (warning counters ``now`` above ``nwarn`` at
    the start) or the recorded states (K, ns) at ``times`` (K,) are not finite."""
    # A simulation whose warning counters rise stops: its time stops advancing.
    stalled = np.flatnonzero(np.abs(st[:, 0] - times) > 0.5 * m.opt.timestep)
    if np.any(now > nwarn) or stalled.size:
        names = [mujoco.mjtWarning(int(i)).name for i in np.flatnonzero(now > nwarn)]
        k = stalled[0] if stalled.size else st.shape[0] - 1
        raise SimulationError(
            f"simulate: MuJoCo warning {', '.join(names) or '(none)'} at t = {times[k]:.6g} s: "
            "the simulation is unstable (lower the gains or the timestep, or soften the "
            "closures)", float(times[k]))
    bad = ~np.all(np.isfinite(st), axis=1)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise SimulationError(f"simulate: non-finite state at t = {times[k]:.6g} s",
                              float(times[k]))


def check_tracking(rec: Recorder, motion: Motion, j0: int, j1: int,
                   max_pos: float, max_ori: float) -> None:
    """Raise SimulationError at the first sample in [j0, j1) whose pose error is too large."""
    if j1 <= j0:
        return
    o = rec.out
    pe = np.linalg.norm(o["position"][j0:j1] - motion.position[j0:j1], axis=1)
    oe = orientation_error(o["rotation"][j0:j1], motion.rotation[j0:j1])
    bad = ~(pe <= max_pos) | ~(oe <= max_ori)
    if np.any(bad):
        k = int(np.argmax(bad))
        tk = float(motion.t[j0 + k])
        raise SimulationError(
            f"simulate: tracking diverged at t = {tk:.6g} s (platform position error "
            f"{pe[k]:.3g} m, limit {max_pos:.3g} m; orientation error {oe[k]:.3g} rad, limit "
            f"{max_ori:.3g} rad): the simulation is unstable or the gains are too low", tk)
