"""Exact closed-chain inverse dynamics of the MuJoCo model along a prescribed motion.

:func:`inverse` never uses soft constraints: it assembles the closed chains, derives joint
velocities and accelerations from the closure Jacobian (MuJoCo's joint motion subspaces
``cdof``), computes the tree forces with constraints disabled (the RNE of ``mj_inverse``),
and solves the square system
``[G  J_eq^T] [tau; lam] = F`` for the actuator forces ``tau`` and the closure multipliers
``lam`` (physics-notes section 7). It never imports ``analytic``.

Method (per sample; MuJoCo calls in two lean passes, linear algebra batched over samples)
---------------------------------------------------------------------------------------
1. Assembly. The mount hinges and the platform joints are set from the motion. The leg
   joints start from a closed-form solution of each leg's joint chain (U-joint angles from
   the leg direction and from h4; an exact start, better than the previous sample), then
   Newton on the equality residuals ``efc_pos`` with the per-leg 6x6 (``ups``: 3x3) blocks
   of ``efc_J``, with the platform and the base fixed, until every residual is below
   :data:`ASSEMBLY_TOL`; no convergence in :data:`ASSEMBLY_MAX_ITER` steps is a
   :class:`DriverError`.
2. Velocities and accelerations in MuJoCo's own spatial (com-based) coordinates: the yoke
   (``upu``) moves rigidly with the platform, so with ``cdof`` the columns of the joint motion
   subspaces, ``sum_leg cdof qdot = sum_platform cdof qdot`` per leg, and, with the exact
   acceleration recursion of MuJoCo (``cacc = sum cdof qacc + cdof_dot qvel``, no finite
   difference; ``cdof_dot`` by the recursion of ``mj_comVel``, batched),
   ``sum_leg cdof qacc = sum_platform (cdof qacc + cdof_dot qvel) - sum_leg cdof_dot qvel``.
   ``ups``: the same for the velocity and the classical acceleration of the coincident
   top joint points.
3. Tree forces with constraints disabled, F = M qacc + c (all dofs): ``mj_rnePostConstraint``
   gives the body interaction wrenches without closure forces (the RNE recursion), and
   F_j = cdof_j . cfrc_int[body of j] batched, its last step (identical to
   ``mjDSBL_CONSTRAINT`` + ``mj_inverse`` here to round-off, tested).
4. Solve per sample, exploiting the block structure: each leg's rows give
   ``lam_i = u_i - tau_i w_i``; the platform rows then give a 6x6 system for ``tau``; the
   mount rows give the drive torques directly (the closures do not touch the mount dofs).
   The generalized actuator map ``G`` is read from ``actuator_moment`` (sparse fields) and
   checked to be the unit selection of the slide and mount dofs.
5. Reactions: the closure wrench on the yoke is an external wrench of the leg's subtree,
   so ``wrench(parent -> body) = cfrc_int (without closures) - closure wrench`` for the
   yoke (top joint: piston on yoke) and the cylinder (base joint: base on cylinder).

Drive train (``params.drive``; docs/drivetrain-notes.md section 7): the rotor and screw
hinges follow from the leg joints in closed form (the gear and nut equalities are linear
with constant coefficients), the leg rows become ``C^T lam + (e_slide + (p / 2 pi) e_spin)
F = F_leg`` with F the nut multiplier (the axial force of the nut on the piston, reported
as ``actuator_force``), solved by the same blocks, and the rotor and screw rows give the
motor torque ``T = F_R + (F_S + (p / 2 pi) F) / N``.

All closure quantities are computed about the top joint centre x_i, so ``lam_i`` is the
wrench (moment about x_i, force) of the platform on the yoke (``ups``: force on the piston).

``condition`` is the largest infinity-norm condition number among the per-leg closure blocks
(motion subspaces about x_i, SI units) and the 6x6 actuator system; above
:data:`MAX_CONDITION` the forces would lose more than 8 of 16 digits and :func:`inverse`
raises :class:`DriverError`.

The residuals of converged samples come from MuJoCo's connect/weld formulas applied to the
body frames (batched; checked against ``mj_makeConstraint`` at construction), so
``mj_makeConstraint`` runs only for Newton steps (none where the closed-form start already
meets :data:`ASSEMBLY_TOL`, the usual case). Per sample, MuJoCo runs kinematics + com
(position stage, the rotor and screw hinges already set) and, on the constraint-free copy,
velocities + ``mj_rnePostConstraint`` (forces) on the position stage's ``cdof`` and
``cinert`` copied back in (bitwise what kinematics + com would give again; nothing else of
the position stage is read there). The per-sample copies move contiguous spans of MjData
(neighbouring fields in one copy, :class:`_Spans`). Everything else is numpy, batched over
chunks of :data:`CHUNK` samples so that the temporaries stay in cache, on component-first
arrays with the legs and samples last, ``(..., 6, n)`` (inner loops over contiguous
samples), with the 3x3-block closed forms for the per-leg inverses.

The batched numpy work runs with one BLAS thread (:func:`.linalg.blas_one_thread`), whatever
the caller's thread settings. Speed: ``python -m benchmarks`` (README, Performance); reuse an
:class:`InverseDriver` for many motions to skip the model compilation.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..params import PlatformParams, RigidBody
from ..results import Result
from ..rotations import matrix_to_quat_wxyz
from ..trajectory import ARRAY_FIELDS, Motion
from . import mjcf
from .errors import DriverError
from .index import ModelIndex, model_index
from .leg_start import leg_joint_start
from .linalg import (
    blas_one_thread,
    norm_inf,
)
from .names import DEFAULT_VARIANT, VARIANTS

__all__ = ["ASSEMBLY_TOL", "ASSEMBLY_MAX_ITER", "MAX_CONDITION", "STROKE_TOL", "CHUNK",
           "DriverError", "InverseDriver", "inverse", "leg_joint_start"]

#: Largest equality residual (m for positions, rad-like for weld rotations) after assembly.
ASSEMBLY_TOL = 1e-12
#: Newton steps allowed in the assembly.
ASSEMBLY_MAX_ITER = 8
#: Largest accepted condition number of the solved systems (see the module docstring).
MAX_CONDITION = 1e8
#: Tolerance (m) on the stroke limits.
STROKE_TOL = 1e-9
#: Samples per chunk of the batched linear algebra in :meth:`InverseDriver.run`.
CHUNK = 512


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped to (-pi, pi]."""
    return np.arctan2(np.sin(a), np.cos(a))


def _actuator_map(m: mujoco.MjModel, d: mujoco.MjData, ix: ModelIndex) -> None:
    """Check that G (from the sparse actuator_moment) selects the slide and mount dofs."""
    mujoco.mj_fwdPosition(m, d)
    legs = ix.rotor_dofs if ix.drive else ix.leg_dofs[:, ix.slide]
    want = list(legs) + list(ix.mount_dofs)
    for a in range(m.nu):
        adr, nnz = d.moment_rowadr[a], d.moment_rownnz[a]
        cols = d.moment_colind[adr:adr + nnz]
        vals = d.actuator_moment[adr:adr + nnz]
        if list(cols) != [want[a]] or not np.allclose(vals, 1.0, rtol=0, atol=1e-15):
            raise RuntimeError(f"actuator {a} does not map to dof {want[a]} with gear 1")


class _Chunk:
    """The samples ``sl`` of a motion's arrays (a light :meth:`Motion.select`, unchecked)."""

    def __init__(self, motion: Motion, sl: slice):
        for k in ARRAY_FIELDS:
            setattr(self, k, getattr(motion, k)[sl])

    def __len__(self) -> int:
        return len(self.t)


def _leg_vectors(params: PlatformParams, position: np.ndarray,
                 rotation: np.ndarray) -> np.ndarray:
    """Leg vectors d = R p + x - b (3, 6, n) m for poses (n, 3), (n, 3, 3): one product."""
    n = position.shape[0]
    B = np.zeros((3, 6, 3, 3))
    for i in range(3):
        B[i, :, i, :] = params.platform_joints
    rp = (B.reshape(18, 9) @ rotation.reshape(n, 9).T).reshape(3, 6, n)
    return rp + (position.T[:, None, :] - params.base_joints.T[:, :, None])


class _Spans:
    """MjData fields copied per sample as few contiguous spans of MjData's memory.

    MuJoCo allocates the arrays of one stage next to each other, each padded to 64 bytes
    (xpos, xquat, xmat; subtree_com, cdof, cinert): a group of fields that are neighbours
    is copied by one row copy instead of one per field (each copy from Python costs a few
    hundred ns, as much as a short MuJoCo call). A group whose fields are not neighbours
    (another MuJoCo layout) is copied field by field: the same code with more spans.

    ``spans[i]`` are live 1-D views of MjData; ``layout[name] = (i, offset, shape)`` the
    place of a field in the rows of the per-sample buffers ``(n, widths[i])``.
    """

    MAX_GAP = 8  # float64 words of padding between neighbours (64-byte alignment)

    def __init__(self, d: mujoco.MjData, groups: list[list[str]]):
        self.spans: list[np.ndarray] = []
        self.layout: dict[str, tuple[int, int, tuple[int, ...]]] = {}
        for group in groups:
            arrs = [getattr(d, f) for f in group]
            adr = [a.ctypes.data for a in arrs]
            ok = all(a.dtype == np.float64 and a.flags.c_contiguous for a in arrs) and all(
                0 <= adr[i + 1] - (adr[i] + 8 * arrs[i].size) < 8 * self.MAX_GAP
                for i in range(len(arrs) - 1))
            parts = [list(zip(group, arrs, strict=True))] if ok else [
                [(f, a)] for f, a in zip(group, arrs, strict=True)]
            for part in parts:
                first, last = part[0][1], part[-1][1]
                width = (last.ctypes.data + 8 * last.size - first.ctypes.data) // 8
                # one view over the neighbours (and their padding), through the first field
                self.spans.append(np.lib.stride_tricks.as_strided(
                    first.reshape(-1), shape=(width,), strides=(8,)))
                for f, a in part:
                    off = (a.ctypes.data - first.ctypes.data) // 8
                    self.layout[f] = (len(self.spans) - 1, off, a.shape)
        self.widths = [s.size for s in self.spans]

    def buffers(self, n: int) -> list[np.ndarray]:
        """Empty per-sample buffers (n, width) for the spans."""
        return [np.empty((n, w)) for w in self.widths]

    def field(self, bufs: list[np.ndarray], name: str) -> np.ndarray:
        """The (n, *shape) view of field ``name`` in per-sample buffers."""
        i, off, shape = self.layout[name]
        size = int(np.prod(shape))
        return bufs[i][:, off:off + size].reshape((-1,) + shape)


class InverseDriver:
    """Reusable exact inverse solver for one parameter set and variant.

    Builds two compiled copies of the model: one with constraints (assembly, Jacobians) and
    one with ``mjDSBL_CONSTRAINT`` (tree forces). Call :meth:`run` for each motion.
    """

    def __init__(self, params: PlatformParams, variant: str = DEFAULT_VARIANT):
        if variant not in VARIANTS:
            raise DriverError(f"unknown MuJoCo variant {variant!r} (known: {VARIANTS})")
        self.params, self.variant = params, variant
        self.fixed = params.fixed_mount
        self.model = mjcf.compile_model(params, variant)
        self.data = mujoco.MjData(self.model)
        self.model_free = mjcf.compile_model(params, variant)
        self.model_free.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        self.data_free = mujoco.MjData(self.model_free)
        self.ix = model_index(self.model)
        self.frames = mjcf.leg_frames(params)
        # What the position pass keeps per sample, and what the force pass copies back.
        self._pos_spans = _Spans(self.data, [["xpos", "xquat", "xmat"],
                                             ["subtree_com", "cdof", "cinert"]])
        self._free_spans = _Spans(self.data_free, [["cdof", "cinert"]])
        m = self.model
        if (np.any(m.dof_armature) or np.any(m.dof_damping) or np.any(m.jnt_stiffness)
                or np.any(m.dof_frictionloss) or np.any(m.body_gravcomp)):
            raise RuntimeError("the exact inverse assumes no armature, damping, stiffness, "
                               "friction loss or gravity compensation in the model")
        if not np.array_equal(np.repeat(np.arange(m.nbody), m.body_dofnum), m.dof_bodyid):
            raise RuntimeError("expected the dofs in body order")
        _actuator_map(self.model, self.data, self.ix)
        mujoco.mj_fwdPosition(self.model, self.data)
        # closures first, then (drive train) the gear and nut rows
        if self.data.nefc != 6 * self.ix.neq_rows + (12 if self.ix.drive else 0) or np.any(
                self.data.efc_type != mujoco.mjtConstraint.mjCNSTR_EQUALITY):
            raise RuntimeError("expected only the closure (and drive-train) equality rows")
        if self.ix.drive:
            gear, nut = self.ix.drive_rows(self.model, self.data)
            if gear.min() < 6 * self.ix.neq_rows or nut.min() < 6 * self.ix.neq_rows:
                raise RuntimeError("expected the drive-train rows after the closure rows")
        self._check_closure_residual()

    def set_platform(self, body: RigidBody) -> None:
        """Give the platform other mass properties without recompiling the model.

        Writes the platform body's mass (kg), CoM (m, in P) and principal inertia (kg m^2,
        about the CoM; axes from the eigenvectors of ``body.inertia``) into both compiled
        models and refreshes their derived constants (``mj_setConst``); the next
        :meth:`run` then equals a driver built from params with this platform (tested).
        Used by Monte-Carlo studies of mass-property uncertainty.
        """
        inertia = np.asarray(body.inertia, dtype=float)
        if not (body.mass > 0 and np.all(np.isfinite(inertia))
                and np.all(np.isfinite(body.com))):
            raise DriverError("platform mass must be > 0 kg and CoM and inertia finite")
        w, v = np.linalg.eigh(0.5 * (inertia + inertia.T))
        if w[0] <= 0:
            raise DriverError(f"platform inertia must be positive definite (eigenvalues {w})")
        if np.linalg.det(v) < 0:  # a proper rotation for the quaternion
            v[:, 0] = -v[:, 0]
        quat = matrix_to_quat_wxyz(v[None])[0]
        b = self.ix.platform
        for m, d in ((self.model, self.data), (self.model_free, self.data_free)):
            m.body_mass[b] = body.mass
            m.body_ipos[b] = body.com
            m.body_iquat[b] = quat
            m.body_inertia[b] = w
            mujoco.mj_setConst(m, d)

    def _check_closure_residual(self) -> None:
        """:meth:`_closure_residual` equals MuJoCo's efc_pos (at a deformed configuration)."""
        m, d = self.model, self.data
        d.qpos[:] = m.qpos0
        d.qpos[self.ix.leg_qpos] += 0.01 * np.arange(1, self.ix.leg_qpos.size + 1).reshape(
            self.ix.leg_qpos.shape)  # leg joints off the closure: residuals ~0.1
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_makeConstraint(m, d)
        want = d.efc_pos[:6 * self.ix.neq_rows].copy()  # closure rows (drive rows follow)
        got = self._closure_residual(d.xpos[None].copy(), d.xmat[None].copy(),
                                     d.xquat[None].copy())[0]
        if got.shape != want.shape or np.abs(got - want).max() > 1e-12 * np.abs(want).max():
            raise RuntimeError("closure residual formula disagrees with mj_makeConstraint")
        d.qpos[:] = m.qpos0
        mujoco.mj_fwdPosition(m, d)  # efc arrays sized as the passes expect

    # ------------------------------------------------------------------ passes

    def _qpos_independent(self, motion: Motion) -> np.ndarray:
        ix, n = self.ix, len(motion)
        q = np.zeros((n, ix.nq))
        q[:] = self.model.qpos0
        if not self.fixed:
            q[:, ix.mount_qpos[0]] = motion.elevation
            q[:, ix.mount_qpos[1]] = motion.azimuth
        q[:, ix.plat_qpos[:3]] = motion.position
        rel = np.swapaxes(self.params.home_rotation, 0, 1)[None] @ motion.rotation
        q[:, ix.plat_qpos[3:]] = matrix_to_quat_wxyz(rel)
        return q

    def _position_pass(self, qpos: np.ndarray, rows: np.ndarray, out: dict[str, np.ndarray],
                       jac: np.ndarray | None) -> None:
        """Position stage at qpos[rows]; store residuals, cdof and the frames needed.

        With ``jac`` (Newton steps): kinematics, com and ``mj_makeConstraint`` (efc_pos and
        efc_J). Without: kinematics and com only, the residuals from
        :meth:`_closure_residual`, batched (``mj_makeConstraint`` was the costliest call).
        """
        m, d, ix = self.model, self.data, self.ix
        ne = 6 * ix.neq_rows
        # The subset of mj_fwdPosition that efc_pos, efc_J, cdof and cinert need (no mass
        # matrix, no collision: the mechanism has no contacts).
        kin, cpos, mkc = mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_makeConstraint
        # Views into MjData, bound once (attribute access costs more than the copy);
        # ``a[...] = b`` on row views is the cheapest copy from Python.
        q_v = d.qpos
        if jac is not None:
            # Only the residuals and the Jacobian: the pass without jac that follows every
            # Newton update stores everything else.
            pos_v, jac_v = d.efc_pos[:ne], d.efc_J[:ne * ix.nv].reshape(ne, ix.nv)
            res = out["res"]
            for k in rows:
                q_v[...] = qpos[k]
                kin(m, d)
                cpos(m, d)
                mkc(m, d)
                res[k] = pos_v
                jac[k] = jac_v
            return
        every = len(rows) == qpos.shape[0]  # all rows (the first pass): write in place
        sp = self._pos_spans
        bufs = out["bufs"] if every else sp.buffers(len(rows))
        src = qpos if every else qpos[rows]
        if len(sp.spans) == 2:  # MuJoCo's layout: two row copies per sample
            s0, s1 = sp.spans
            for qk, b0, b1 in zip(src, *bufs, strict=True):
                q_v[...] = qk
                kin(m, d)
                cpos(m, d)
                b0[...] = s0
                b1[...] = s1
        else:
            for qk, *bk in zip(src, *bufs, strict=True):
                q_v[...] = qk
                kin(m, d)
                cpos(m, d)
                for b, s in zip(bk, sp.spans, strict=True):
                    b[...] = s
        if not every:
            for whole, part in zip(out["bufs"], bufs, strict=True):
                whole[rows] = part
        weld = ix.neq_rows == 6  # the weld rotation residual needs the quaternions
        out["res"][rows] = self._closure_residual(
            sp.field(bufs, "xpos"), sp.field(bufs, "xmat"),
            sp.field(bufs, "xquat") if weld else None)

    def _closure_residual(self, xpos: np.ndarray, xmat: np.ndarray,
                          xquat: np.ndarray | None) -> np.ndarray:
        """MuJoCo's equality residuals efc_pos (n, 6 * rows per closure) from body frames.

        Shapes: xpos (n, nbody, 3), xmat (n, nbody, 9), xquat (n, nbody, 4) (only for
        welds; None for connects). As
        ``mj_makeConstraint``: connect p = x1 + R1 a1 - (x2 + R2 a2) (anchors eq_data[0:3]
        on body 1, [3:6] on body 2); weld p = x1 + R1 eq_data[3:6] - (x2 + R2 eq_data[0:3])
        and rotation error ``torquescale * Im(conj(q2) q1 q_rel)``. Checked against
        ``mj_makeConstraint`` at construction.
        """
        m = self.model
        # the six closures are the first equalities (drive-train rows follow)
        b1, b2, D = m.eq_obj1id[:6], m.eq_obj2id[:6], m.eq_data[:6]
        weld = self.ix.neq_rows == 6
        a1, a2 = (D[:, 3:6], D[:, 0:3]) if weld else (D[:, 0:3], D[:, 3:6])
        n = xpos.shape[0]
        # Component-first copies of the twelve bodies' frames: (comps, 6 closures, n).
        x1, x2 = xpos[:, b1].T, xpos[:, b2].T
        R1, R2 = xmat[:, b1].T, xmat[:, b2].T  # R[3 i + j] = R_ij
        a1, a2 = a1.T[:, :, None], a2.T[:, :, None]  # (3, 6, 1)
        p = np.stack([x1[i] + (R1[3 * i] * a1[0] + R1[3 * i + 1] * a1[1] + R1[3 * i + 2] * a1[2])
                      - (x2[i] + (R2[3 * i] * a2[0] + R2[3 * i + 1] * a2[1]
                                  + R2[3 * i + 2] * a2[2])) for i in range(3)])
        if not weld:
            return p.T.reshape(n, 18)
        q1, q2 = xquat[:, b1].T, xquat[:, b2].T
        qr = D[:, 6:10].T[:, :, None]
        q = _quat_mul0(q2 * np.array([1.0, -1.0, -1.0, -1.0])[:, None, None],
                       _quat_mul0(q1, qr))
        return np.concatenate([p, q[1:] * D[:, 10][:, None]]).T.reshape(n, 36)

    def _assemble(self, motion: Motion, qpos: np.ndarray | None = None
                  ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Assembled qpos (n, nq) and position-stage data; ``qpos``: the independent
        coordinates (:meth:`_qpos_independent`) if already at hand (updated in place).

        The data: ``res`` (n, 6 * rows per closure) closure residuals, the per-sample
        buffers ``bufs`` of :class:`_Spans` and views into them: xpos (n, nbody, 3), xquat
        (n, nbody, 4), xmat (n, nbody, 9), subtree_com (n, nbody, 3), com (n, 3) (the
        root's subtree com c, MuJoCo's reference point of cdof), cdof (n, nv, 6), cinert
        (n, nbody, 10).
        """
        ix, n = self.ix, len(motion)
        if qpos is None:
            qpos = self._qpos_independent(motion)
        start = leg_joint_start(self.params, self.variant, motion.position, motion.rotation,
                                self.frames)
        if not np.all(np.isfinite(start)):
            k = int(np.argmax(~np.all(np.isfinite(start), axis=(1, 2))))
            raise DriverError(f"assembly failed at t = {motion.t[k]:.6g} s (leg direction at "
                              "a U-joint singularity)")
        qpos[:, ix.leg_qpos] = start
        if ix.drive:
            self._drive_states(qpos)
        sp = self._pos_spans
        bufs = sp.buffers(n)
        out = {"res": np.zeros((n, 6 * ix.neq_rows)), "bufs": bufs,
               **{f: sp.field(bufs, f) for f in sp.layout}}
        out["com"] = out["subtree_com"][:, ix.root]
        rows = np.arange(n)
        self._position_pass(qpos, rows, out, None)
        for _ in range(ASSEMBLY_MAX_ITER):
            bad = np.flatnonzero(np.abs(out["res"]).max(axis=1) > ASSEMBLY_TOL)
            if bad.size == 0:
                break
            jac = np.zeros((n, 6 * ix.neq_rows, ix.nv))
            self._position_pass(qpos, bad, out, jac)
            r = out["res"][bad].reshape(-1, 6, ix.neq_rows)
            # Per-leg Newton block: rows of closure i, columns of leg i's dofs.
            J = jac[bad].reshape(-1, 6, ix.neq_rows, ix.nv)
            blk = np.take_along_axis(J, ix.leg_dofs[None, :, None, :], axis=3)
            try:
                dq = -np.linalg.solve(blk, r[..., None])[..., 0]
            except np.linalg.LinAlgError:
                raise DriverError(f"assembly failed at t = {motion.t[bad[0]]:.6g} s: singular "
                                  "closure Jacobian") from None
            qpos[bad[:, None, None], ix.leg_qpos[None]] += dq
            if ix.drive:
                self._drive_states(qpos)
            self._position_pass(qpos, bad, out, None)
        else:
            resid = np.abs(out["res"]).max(axis=1)
            k = int(np.argmax(resid > ASSEMBLY_TOL))
            raise DriverError(f"assembly did not converge at t = {motion.t[k]:.6g} s "
                              f"(closure residual {resid[k]:.3g} after {ASSEMBLY_MAX_ITER} "
                              "Newton steps)")
        return qpos, out

    def _inverse_pass(self, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray,
                      pos: dict[str, np.ndarray] | None = None
                      ) -> tuple[np.ndarray, np.ndarray]:
        """Tree forces F = M qacc + c (constraints disabled) and interaction wrenches.

        Per sample: velocities and ``mj_rnePostConstraint`` (cacc and the body interaction
        wrenches cfrc_int with the RNE recursion of ``mj_rne``, gravity included; no
        closure forces, constraints being disabled). Then, batched, the last step of the
        RNE: F_j = cdof_j . cfrc_int[body of dof j] (the same sums, so ``mj_rne`` is not
        called). Identical to ``mjDSBL_CONSTRAINT`` + ``mj_inverse`` for this model, which
        has no passive forces and no armature (checked at construction, and compared with
        :meth:`tree_forces_mj_inverse` in the tests), at less than half the cost.

        ``pos``: the position-stage data of these ``qpos`` (:meth:`_assemble`). Its cdof and
        cinert are copied in instead of running kinematics and com again: ``mj_comVel``
        and ``mj_rnePostConstraint`` read no other position-stage field here (no contacts,
        no applied forces, constraints disabled), and the values are bitwise those of
        kinematics and com at the same qpos. Without ``pos``, kinematics and com run here.
        """
        m, d = self.model_free, self.data_free
        n = qpos.shape[0]
        cfrc = np.empty((n, m.nbody, 6))
        cv, post = mujoco.mj_comVel, mujoco.mj_rnePostConstraint
        v_v, a_v, c_v = d.qvel, d.qacc, d.cfrc_int
        if pos is None:
            kin, cpos, q_v, cdof_v = mujoco.mj_kinematics, mujoco.mj_comPos, d.qpos, d.cdof
            cdof = np.empty((n, m.nv, 6))
            for qp, qv, qa, cf, cd in zip(qpos, qvel, qacc, cfrc, cdof, strict=True):
                q_v[...] = qp
                v_v[...] = qv
                a_v[...] = qa
                kin(m, d)
                cpos(m, d)
                cv(m, d)
                post(m, d)
                cf[...] = c_v
                cd[...] = cdof_v
        else:
            cdof = pos["cdof"]
            src = self._free_sources(pos)
            if len(src) == 1:  # MuJoCo's layout: cdof and cinert in one row copy
                (s0,), (b0,) = self._free_spans.spans, src
                for qv, qa, bk, cf in zip(qvel, qacc, b0, cfrc, strict=True):
                    v_v[...] = qv
                    a_v[...] = qa
                    s0[...] = bk
                    cv(m, d)
                    post(m, d)
                    cf[...] = c_v
            else:
                for qv, qa, cf, *bk in zip(qvel, qacc, cfrc, *src, strict=True):
                    v_v[...] = qv
                    a_v[...] = qa
                    for sk, b in zip(self._free_spans.spans, bk, strict=True):
                        sk[...] = b
                    cv(m, d)
                    post(m, d)
                    cf[...] = c_v
        # cfrc_int of each dof's body (dofs are in body order: a repeat, not a gather),
        # the 6-term dots summed by one matrix-vector product.
        F = ((cdof * np.repeat(cfrc, m.body_dofnum, axis=1)) @ np.ones(6))
        return F, cfrc

    def _free_sources(self, pos: dict[str, np.ndarray]) -> list[np.ndarray]:
        """Per-sample rows (n, width) for the force pass's spans, from the position data.

        Views of the position pass's buffers where the fields lie there as in the force
        pass's span (MuJoCo's layout: the same model sizes); copies otherwise.
        """
        ps, fs = self._pos_spans, self._free_spans
        out = []
        for i, w in enumerate(fs.widths):
            names = [f for f, (j, _, _) in fs.layout.items() if j == i]
            first = names[0]
            pi, poff, _ = ps.layout[first]
            same = all(ps.layout[f][0] == pi
                       and ps.layout[f][1] - poff == fs.layout[f][1] - fs.layout[first][1]
                       for f in names) and fs.layout[first][1] == 0
            buf = pos["bufs"][pi]
            if same and poff + w <= buf.shape[1]:
                out.append(buf[:, poff:poff + w])
                continue
            rows = np.zeros((buf.shape[0], w))
            for f in names:
                fs.field([rows] * len(fs.widths), f)[...] = pos[f]
            out.append(rows)
        return out

    def _drive_states(self, qpos: np.ndarray | None = None, qvel: np.ndarray | None = None,
                      qacc: np.ndarray | None = None) -> None:
        """Rotor and screw hinge coordinates from the leg joints (in place, each array given).

        The nut equality ``l - l_0 = (p / 2 pi)(theta_s - phi)`` and the gear
        ``theta_m = N theta_s`` are linear with constant coefficients, so
        ``theta_s = (2 pi / p)(l - l_0) + phi`` and its rates follow term by term (phi: the
        spin hinge, zero for ``ups``). The hinges are leaves of the tree on the leg axis:
        their angles change neither the closures nor the leg and platform motion subspaces
        (``cdof``); they are set before the position pass all the same, so that its
        ``cinert`` (reused by :meth:`_inverse_pass`) is that of the full ``qpos``.
        """
        ix, dp = self.ix, self.params.drive
        k = 2 * np.pi / dp.screw_lead
        l0 = self.model.qpos0[ix.slide_qpos]
        for arr, off in ((qpos, l0), (qvel, 0.0), (qacc, 0.0)):
            if arr is None:
                continue
            adr = ix.slide_qpos if arr is qpos else ix.slide_dofs
            th = k * (arr[:, adr] - off)
            if ix.spin >= 0:
                th = th + arr[:, (ix.leg_qpos if arr is qpos else ix.leg_dofs)[:, ix.spin]]
            arr[:, ix.screw_qpos if arr is qpos else ix.screw_dofs] = th
            arr[:, ix.rotor_qpos if arr is qpos else ix.rotor_dofs] = dp.gear_ratio * th

    def _drive_outputs(self, F: np.ndarray, force: np.ndarray,
                       qvel: np.ndarray) -> dict[str, np.ndarray | None]:
        """motor_torque (n, 6) N m and motor_speed (n, 6) rad/s (None without a drive).

        The rotor and screw rows of ``[G J^T][tau; lam] = F`` with the gear row
        [rotor 1, screw -N] (multiplier g) and the nut row [slide 1, screw -p/2pi,
        spin p/2pi] (multiplier ``force``, the nut's axial force on the piston):
        ``F_R = T + g`` and ``F_S = -N g - (p / 2 pi) force``, so
        ``T = F_R + (F_S + (p / 2 pi) force) / N``.
        """
        ix = self.ix
        if not ix.drive:
            return {"motor_torque": None, "motor_speed": None}
        dp = self.params.drive
        torque = F[:, ix.rotor_dofs] + (F[:, ix.screw_dofs]
                                        + dp.screw_lead / (2 * np.pi) * force) / dp.gear_ratio
        return {"motor_torque": torque, "motor_speed": qvel[:, ix.rotor_dofs].copy()}

    def tree_forces_mj_inverse(self, qpos: np.ndarray, qvel: np.ndarray,
                               qacc: np.ndarray) -> np.ndarray:
        """Reference F: ``mjDSBL_CONSTRAINT`` + ``mj_inverse`` -> qfrc_inverse (N, nv)."""
        m, d = self.model_free, self.data_free
        F = np.zeros((qpos.shape[0], m.nv))
        for k in range(qpos.shape[0]):
            d.qpos[:], d.qvel[:], d.qacc[:] = qpos[k], qvel[k], qacc[k]
            mujoco.mj_inverse(m, d)
            F[k] = d.qfrc_inverse
        return F

    # ------------------------------------------------------------------ main

    def run(self, motion: Motion) -> Result:
        """Exact inverse dynamics along ``motion`` (see :func:`inverse`)."""
        p, t = self.params, motion.t
        n = len(motion)
        if self.fixed and (motion.moving_base or np.any(motion.elevation)
                           or np.any(motion.azimuth)):
            raise DriverError(f"{p.name} has a fixed mount: the motion must not move the base")
        # Stroke check before any MuJoCo work (names the first violating sample).
        with blas_one_thread():
            d = _leg_vectors(p, motion.position, motion.rotation)
        length = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).T
        bad = (length < p.leg_length_min - STROKE_TOL) | (length > p.leg_length_max + STROKE_TOL)
        if np.any(bad):
            k, i = np.argwhere(bad)[0]
            raise DriverError(f"pose outside the stroke at t = {t[k]:.6g} s: leg {i + 1} length "
                              f"{length[k, i]:.6g} m not in [{p.leg_length_min[i]:.6g}, "
                              f"{p.leg_length_max[i]:.6g}] m")

        # The batched numpy work runs in chunks of CHUNK samples: its temporaries then stay
        # in cache and below malloc's mmap threshold (whole-motion temporaries cost a
        # page-fault storm per operation, ~30 % of the run time). qpos, qvel and qacc are
        # filled in place by the chunks; the other outputs are copied into place.
        qpos = self._qpos_independent(motion)  # once: scipy's quaternion call has overhead
        qvel, qacc = np.zeros((n, self.ix.nv)), np.zeros((n, self.ix.nv))
        whole = {"qpos": qpos, "qvel": qvel, "qacc": qacc}
        out: dict[str, np.ndarray | None] = {}
        with blas_one_thread():  # speed independent of the caller's thread settings
            for k in range(0, max(n, 1), CHUNK):
                sl = slice(k, k + CHUNK)
                part = self._run_chunk(_Chunk(motion, sl), qpos[sl], qvel[sl], qacc[sl])
                for key, v in part.items():
                    if key in whole:
                        continue
                    if key not in out:
                        out[key] = None if v is None else np.empty((n,) + v.shape[1:])
                    if v is not None:
                        out[key][sl] = v
        out.update(whole)
        # Condition check after all chunks: assembly errors anywhere come first, as before.
        cond = out.pop("condition")
        if np.any(~np.isfinite(cond) | (cond > MAX_CONDITION)):
            k = int(np.argmax(~np.isfinite(cond) | (cond > MAX_CONDITION)))
            raise DriverError(f"near-singular pose at t = {t[k]:.6g} s (condition number "
                              f"{cond[k]:.3g} > {MAX_CONDITION:.0e})")
        extras = {k: out.pop(k) for k in ("closure_multiplier", "closure_rotation_residual",
                                          "qpos", "qvel", "qacc") if k in out}
        return Result(
            t=np.array(t), condition=cond, **out, extras=extras,
            meta={"engine": "mujoco", "variant": self.variant, "mujoco": mujoco.__version__,
                  "params": p.name, "params_sha256": p.sha256, "motion": motion.name,
                  "condition_kind": "inf_max_closure_blocks",
                  "passive_rotation": (
                      "spin hinge angle relative to home (the U-joints' closed form), wrapped "
                      "to (-pi, pi]" if self.ix.spin >= 0 else
                      "0 by assumption (no spin of the piston relative to the cylinder)"),
                  "drive": None if p.drive is None else {
                      "screw_lead_m": p.drive.screw_lead, "gear_ratio": p.drive.gear_ratio,
                      "rotor_inertia_kg_m2": p.drive.rotor_inertia,
                      "screw_inertia_kg_m2": p.drive.screw_inertia}},
        )

    def _run_chunk(self, motion: _Chunk, qpos: np.ndarray, qvel: np.ndarray,
                   qacc: np.ndarray) -> dict[str, np.ndarray]:
        """Result arrays (and unchecked ``condition``) of :meth:`run` for a few samples.

        ``qpos`` (n, nq): the independent coordinates, assembled in place; ``qvel``,
        ``qacc`` (n, nv) zeros, filled in place.

        Layout: every per-leg quantity is component-first with the legs and the samples
        last, ``(..., 6, n)`` (a vector (3 | 6, 6, n), a leg matrix (rows, cols, 6, n)), so
        that each numpy operation runs its inner loop over contiguous samples; per-sample
        quantities are (..., n) and broadcast over the legs for free.
        """
        ix, n, nr, k = self.ix, len(motion), self.ix.neq_rows, self.ix.k
        qpos, pos = self._assemble(motion, qpos)
        cdof, xpos, c = pos["cdof"], pos["xpos"], pos["com"]
        cT = np.ascontiguousarray(cdof.transpose(2, 1, 0))  # (6, nv, n): row gathers
        Lc = cT[:, ix.leg_dofs.T]  # (6 comps, k dofs, 6 legs, n) about c
        Pc = cT[:, ix.plat_dofs]  # (6 comps, 6 dofs, n) about c
        r = (xpos[:, ix.pistons] - c[:, None, :]).T  # (3, 6, n) lever c -> top joint x_i

        # Leg motion subspaces about x_i: [w; v_c + w x r_i].
        L = Lc.copy()
        L[3:] += _cross0(Lc[:3], r[:, None])
        rows = slice(0, 6) if nr == 6 else slice(3, 6)  # ups: point velocity rows only
        C = L[rows]  # (nr rows, k cols, 6, n)
        # 3x3 closed-form blocks: far cheaper than a batched LAPACK inverse of 6x6 blocks.
        Cinv = _inv_leg0(C) if nr == 6 else _inv30(C)  # (k, nr, 6, n)

        # Independent velocities and accelerations.
        if not self.fixed:
            qvel[:, ix.mount_dofs] = np.stack([motion.elevation_rate, motion.azimuth_rate], -1)
            qacc[:, ix.mount_dofs] = np.stack([motion.elevation_acc, motion.azimuth_acc], -1)
        # Ball qvel/qacc are in the platform body frame P: R^T w (R = platform2base).
        Rt = np.swapaxes(motion.rotation, 1, 2)
        qvel[:, ix.plat_dofs[:3]] = motion.velocity
        qvel[:, ix.plat_dofs[3:]] = (Rt @ motion.angular_velocity[..., None])[..., 0]
        qacc[:, ix.plat_dofs[:3]] = motion.acceleration
        qacc[:, ix.plat_dofs[3:]] = (Rt @ motion.angular_acceleration[..., None])[..., 0]
        qv_plat, qa_plat = qvel[:, ix.plat_dofs].T, qacc[:, ix.plat_dofs].T  # (6, n)

        # Velocity closure: the yoke (ups: the top joint point) moves with the platform.
        vplat = _sum_products(Pc, qv_plat[None], 1)  # (6, n) platform twist part, about c
        vp = _shift0(np.broadcast_to(vplat[:, None], (6, 6, n)), r)[rows]
        qd_leg = _sum_products(Cinv, vp[None], 1)  # (k, 6, n)
        qvel[:, ix.leg_dofs] = qd_leg.T

        # Velocity-product terms sum_j cdof_dot_j qvel_j, with MuJoCo's own recursion
        # (mj_comVel): cdof_dot_j = V_before_j x cdof_j (spatial motion cross product),
        # V_before_j the body velocity before dof j; a ball's three dofs all use the
        # velocity before the ball. Computed here about c, batched.
        vbase = np.zeros((6, n))
        if not self.fixed:
            vbase = _sum_products(cT[:, ix.mount_dofs], qvel[:, ix.mount_dofs].T[None], 1)
        u_leg = Lc * qd_leg  # (6, k, 6, n)
        vb_leg = np.empty_like(u_leg)  # running sums over the chain
        vb_leg[:, 0] = vbase[:, None]
        for j in range(1, k):
            np.add(vb_leg[:, j - 1], u_leg[:, j - 1], out=vb_leg[:, j])
        vp_leg = _cross_motion_sum0(vb_leg, u_leg)  # (6, 6, n)
        u_pl = Pc * qv_plat  # (6, 6 dofs, n)
        vb_pl = vbase[:, None] + np.cumsum(u_pl, axis=1) - u_pl
        vb_pl[:, 4:] = vb_pl[:, 3:4]  # ball dofs: velocity before the ball
        vp_pl = _cross_motion_sum0(vb_pl, u_pl)  # (6, n)
        # Platform spatial acceleration (without the common mount part) minus the leg
        # chain's velocity-product terms, about c, then about x_i.
        aplat = _sum_products(Pc, qa_plat[None], 1) + vp_pl
        rhs = _shift0(aplat[:, None] - vp_leg, r)[rows]
        if nr == 3:
            # Classical acceleration of coincident points: subtract (w_leg - w_plat) x v_x.
            wl = _sum_products(L[:3], qd_leg[None], 1)  # (3, 6, n)
            vb = vbase + vplat  # platform twist about c, mount included
            v_x = vb[3:, None] + _cross0(vb[:3, None], r)
            rhs = rhs - _cross0(wl - vplat[:3, None], v_x)
        qacc[:, ix.leg_dofs] = _sum_products(Cinv, rhs[None], 1).T
        if ix.drive:
            self._drive_states(None, qvel, qacc)

        F, cfrc = self._inverse_pass(qpos, qvel, qacc, pos)

        # Solve [G J^T][tau; lam] = F by blocks. Leg rows: C^T lam + e_slide tau = F_leg,
        # so lam_i = u_i - tau_i w_i (about x_i). With the drive train tau is the nut
        # multiplier (axial force of the nut on the piston) and acts through the tendon row
        # [slide 1, spin p/2pi] on the leg dofs (see _drive_outputs).
        u = _sum_products(Cinv, F[:, ix.leg_dofs].T[:, None], 0)  # (nr, 6, n)
        w = Cinv[ix.slide]  # (nr, 6, n)
        if ix.drive and ix.spin >= 0:
            w = w + (self.params.drive.screw_lead / (2 * np.pi)) * Cinv[ix.spin]

        def about_c(wr: np.ndarray) -> np.ndarray:
            """Wrenches about x_i ([m; f], ups: f) -> about c ([m + r x f; f]), (6, 6, n)."""
            if nr == 3:
                return np.concatenate([_cross0(r, wr), wr])
            return np.concatenate([wr[:3] + _cross0(r, wr[3:]), wr[3:]])

        # Platform rows: F_plat = -sum_i P^T lam_i (about c).
        # (n, 6 dofs, 6 legs)
        S = _sum_products(Pc[:, :, None], about_c(w)[:, None], 0).transpose(2, 0, 1)
        b = F[:, ix.plat_dofs] + _sum_products(Pc, about_c(u).sum(1)[:, None], 0).T
        Sinv = np.linalg.inv(S)
        tau = (Sinv @ b[..., None])[..., 0]  # (n, 6)
        lam = u - tau.T * w  # (nr, 6, n) closure wrench about x_i on the yoke (ups: piston)

        # infinity-norm condition numbers
        cond_leg = (_norm_inf0(C) * _norm_inf0(Cinv)).max(0)
        cond_s = norm_inf(S) * norm_inf(Sinv)
        cond = np.maximum(cond_leg, cond_s)

        # Reactions from the interaction wrenches (about c: [moment; force]).
        Rbase = pos["xmat"][:, ix.base].reshape(n, 3, 3).T  # (3, 3, n): Rbase[j, i] = R_ij

        def to_base(*vs: np.ndarray) -> list[np.ndarray]:
            """(3, 6, n) world vectors -> (n, 6, 3) in base coordinates, R^T v (one pass)."""
            v = np.stack(vs, 1)  # (3, m, 6, n)
            return list(np.moveaxis(_sum_products(Rbase[:, :, None, None], v[None], 1).T,
                                    2, 0))

        ext = about_c(lam)  # closure wrench on the leg subtree, about c
        if nr == 6:
            top = cfrc[:, ix.yokes].T - ext
            top_f = top[3:]
            top_m = top[:3] - _cross0(r, top_f)
        else:
            top_f = -lam
            top_m = np.zeros_like(lam)
        cyl = cfrc[:, ix.cylinders].T - ext
        base_f = cyl[3:]
        base_m = cyl[:3] + _cross0(c.T[:, None] - xpos[:, ix.cylinders].T, base_f)
        drive = None if self.fixed else F[:, ix.mount_dofs]  # a fixed mount has no drives
        resid_pos = np.abs(pos["res"].reshape(n, 6, nr)[..., :3]).max(axis=(1, 2))
        extras = {"closure_multiplier": lam.T}
        if nr == 6:
            extras["closure_rotation_residual"] = np.abs(
                pos["res"].reshape(n, 6, nr)[..., 3:]).max(axis=(1, 2))
        spin = (qvel[:, ix.leg_dofs[:, ix.spin]] if ix.spin >= 0 else np.zeros((n, 6)))
        phi = (wrap_angle(qpos[:, ix.leg_qpos[:, ix.spin]]) if ix.spin >= 0
               else np.zeros((n, 6)))
        top_f, top_m, base_f, base_m = to_base(top_f, top_m, base_f, base_m)
        return dict(
            actuator_force=tau, passive_rotation=phi,
            **self._drive_outputs(F, tau, qvel), leg_length=qpos[:, ix.leg_qpos[:, ix.slide]],
            leg_rate=qvel[:, ix.leg_dofs[:, ix.slide]], drive_torque=drive,
            top_joint_force=top_f, top_joint_moment=top_m,
            base_joint_force=base_f, base_joint_moment=base_m,
            passive_rotation_rate=spin, closure_residual=resid_pos, condition=cond,
            **extras, qpos=qpos, qvel=qvel, qacc=qacc)


# ---------------------------------------------------------------- component-first algebra
# Arrays indexed component-first, the batch (legs, samples) on the trailing axes.

def _cross0(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of (3, ...) arrays (broadcasting)."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _quat_mul0(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products of (4, ...) quaternions (w, x, y, z), as mju_mulQuat."""
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return np.stack([a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3, a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
                     a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1, a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0])


def _shift0(mv: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Motion vectors [w; v_c] (6, 6, n) about c -> [w; v_c + w x r_i] about x_i."""
    return np.concatenate([mv[:3], mv[3:] + _cross0(mv[:3], r)])


def _sum_products(a: np.ndarray, b: np.ndarray, axis: int) -> np.ndarray:
    """sum over ``axis`` of a * b (broadcasting, a and b of one ndim): small matrix
    products, entries first.

    Unrolled adds over the short axis (numpy's reduction over a non-trailing short axis
    and ``einsum`` are slower on these shapes).
    """
    pre = (slice(None),) * axis
    na, nb = a.shape[axis], b.shape[axis]
    s = a[pre + (0,)] * b[pre + (0,)]
    for i in range(1, max(na, nb)):
        s += a[pre + (i if na > 1 else 0,)] * b[pre + (i if nb > 1 else 0,)]
    return s


def _cross_motion_sum0(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sum over axis 1 of the spatial motion cross products a_j x b_j: (6, k, ...) -> (6, ...).

    [w; v] x [w'; v'] = [w x w'; w x v' + v x w'].
    """
    w0, w1, w2, v0, v1, v2 = a
    x0, x1, x2, y0, y1, y2 = b
    return np.stack([(w1 * x2 - w2 * x1).sum(0), (w2 * x0 - w0 * x2).sum(0),
                     (w0 * x1 - w1 * x0).sum(0),
                     (w1 * y2 - w2 * y1 + v1 * x2 - v2 * x1).sum(0),
                     (w2 * y0 - w0 * y2 + v2 * x0 - v0 * x2).sum(0),
                     (w0 * y1 - w1 * y0 + v0 * x1 - v1 * x0).sum(0)])


def _norm_inf0(A: np.ndarray) -> np.ndarray:
    """Infinity norms (max row sum of |A_ij|) of (r, c, ...) matrices, as (...)."""
    return np.abs(A).sum(1).max(0)


def _mm30(a: list, b: list) -> list:
    """Product of 3x3 matrices held as nested lists of equal-shape arrays (batched)."""
    return [[a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] for j in range(3)]
            for i in range(3)]


def _inv3_lists0(a: list) -> list:
    """Inverse (adjugate / det) of a 3x3 matrix held as nested lists of arrays (batched)."""
    c = [[a[1][1] * a[2][2] - a[1][2] * a[2][1], a[0][2] * a[2][1] - a[0][1] * a[2][2],
          a[0][1] * a[1][2] - a[0][2] * a[1][1]],
         [a[1][2] * a[2][0] - a[1][0] * a[2][2], a[0][0] * a[2][2] - a[0][2] * a[2][0],
          a[0][2] * a[1][0] - a[0][0] * a[1][2]],
         [a[1][0] * a[2][1] - a[1][1] * a[2][0], a[0][1] * a[2][0] - a[0][0] * a[2][1],
          a[0][0] * a[1][1] - a[0][1] * a[1][0]]]
    rdet = 1.0 / (a[0][0] * c[0][0] + a[0][1] * c[1][0] + a[0][2] * c[2][0])
    return [[cij * rdet for cij in row] for row in c]


def _inv30(A: np.ndarray) -> np.ndarray:
    """Inverse of (3, 3, ...) matrices (entries first), adjugate / det."""
    return np.array(_inv3_lists0([[A[i, j] for j in range(3)] for i in range(3)]))


def _inv_leg0(A: np.ndarray) -> np.ndarray:
    """Inverse of the (6, 6, ...) U-C-U leg blocks (entries first) by 3x3 blocks.

    The exact block formula of :func:`.linalg.inv_leg` on entries-first arrays (no
    transposes): rows (angular; linear about x_i), columns (base_u_a, base_u_b, slide |
    spin, top_u_a, top_u_b), C = [[P, Q], [R, S]], Q the angular part of the hinges
    through x_i and the Schur complement T = R - S Q^-1 P invertible away from
    singularities (S ~ 0 here).
    """
    def blk(r: int, c: int) -> list:
        return [[A[r + i, c + j] for j in range(3)] for i in range(3)]

    P, Q, R, S = blk(0, 0), blk(0, 3), blk(3, 0), blk(3, 3)
    Qi = _inv3_lists0(Q)
    SQi = _mm30(S, Qi)
    SQiP = _mm30(SQi, P)
    Ti = _inv3_lists0([[R[i][j] - SQiP[i][j] for j in range(3)] for i in range(3)])
    QiP = _mm30(Qi, P)
    TiSQi = _mm30(Ti, SQi)
    QiPTi = _mm30(QiP, Ti)
    X = _mm30(QiPTi, SQi)
    out = np.empty(A.shape)
    for i in range(3):
        for j in range(3):
            out[i, j] = -TiSQi[i][j]
            out[i, 3 + j] = Ti[i][j]
            out[3 + i, j] = Qi[i][j] + X[i][j]
            out[3 + i, 3 + j] = -QiPTi[i][j]
    return out


def inverse(params: PlatformParams, motion: Motion, variant: str = DEFAULT_VARIANT) -> Result:
    """Exact closed-chain inverse dynamics of the MuJoCo model along ``motion``.

    Parameters
    ----------
    params : PlatformParams
    motion : Motion (platform pose relative to the base, base elevation/azimuth)
    variant : "upu" (U-C-U legs, yoke + weld) or "ups" (U-P-S legs, ball closure)

    Returns
    -------
    Result with t (N,) s; actuator_force (N, 6) N (positive pushes the platform away from the
    base); drive_torque (N, 2) N m (elevation about +x_B, azimuth about world +Z; None for a
    fixed mount, which has no drives); top_joint_force (N, 6, 3) N and top_joint_moment
    (N, 6, 3) N m (piston on yoke about the top joint centre; ``ups``: piston on platform,
    zero moment through the ball); base_joint_force (N, 6, 3) N and base_joint_moment
    (N, 6, 3) N m (base on cylinder about b_i), all in base coordinates; leg_length (N, 6) m
    between the joint centres and leg_rate (N, 6) m/s (positive extending);
    passive_rotation_rate (N, 6) rad/s (spin hinge rate; zero for ``ups``, which has none);
    passive_rotation (N, 6) rad (spin hinge angle relative to home, wrapped to (-pi, pi];
    zero for ``ups``), with or without a drive train. With a drive train
    (``params.drive``, docs/drivetrain-notes.md): actuator_force is the axial force of the
    nut on the piston (N), motor_torque (N, 6) N m (lossless, stator on rotor about +s) and
    motor_speed (N, 6) rad/s (rotor relative to the cylinder); without one both are None.
    closure_residual (N,) m; condition (N,) dimensionless: the largest infinity-norm
    condition number among the per-leg closure blocks and the 6x6 actuator system (module
    docstring), ``meta["condition_kind"] == "inf_max_closure_blocks"``. ``extras`` holds the
    closure multipliers (N, 6, 6|3) and the joint states qpos, qvel, qacc.

    Raises
    ------
    DriverError
        Naming the sample time: pose outside the stroke, assembly not converging,
        near-singular system (condition above :data:`MAX_CONDITION`).
    """
    return InverseDriver(params, variant).run(motion)

