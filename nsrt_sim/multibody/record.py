"""Recording the forward simulation's samples, batched: :class:`Recorder`.

The recorded state of sample j is the integrator's position ``q_j`` at ``t_j`` with the
velocity synchronised to ``t_j``, evaluated in continuous time on a copy of the model with
"implicitfast" (under "discrete" MuJoCo's constraint forces are those of the implicit step,
solved in the metric ``M + hD + h^2 K``, which with stiff servos on light pistons differs
from the physical forces by ~10 %). The closure forces are those of rigid closures at that
state under its actuator forces, not MuJoCo's soft ``efc_force``: that one lacks the
``Jdot qvel`` term and gets it, during stepping, from its Baumgarte spring
``-b J qvel - k r``, whose value at one state is not the constraint acceleration the steps
realised (measured on the Tsai set: 0.6 % of peak off at every sample, for any timestep).

Method (per chunk of samples; MuJoCo in two lean passes per sample, the rest batched)
--------------------------------------------------------------------------------------
1. MuJoCo per sample: ``mj_fwdPosition``, ``mj_fwdVelocity``, ``mj_fwdActuation``,
   ``mj_fwdAcceleration`` (no constraint solve): closure rows ``J`` and residuals, the mass
   matrix ``M``, ``qfrc_smooth`` (actuators, gravity, bias), ``cvel``, ``cdof_dot``.
2. ``Jdot qvel`` of the closure rows, exactly: the bodies' spatial accelerations at
   ``qacc = 0`` are ``sum cdof_dot qvel`` over their ancestor dofs (MuJoCo's recursion of
   ``mj_rnePostConstraint``), from which the classical accelerations of the anchor points
   and, for a weld, the second derivative of its rotation residual
   ``ts Im(q2* q1 q_rel)``: ``ts Im(q2* [-|w|^2/4, (alpha + w1 x w2)/2] q1 q_rel)`` with
   ``w = w1 - w2``, ``alpha = alpha1 - alpha2`` (world angular velocities and
   accelerations of the two bodies).
3. Rigid closures, ``M qacc = qfrc_smooth + J^T f``, ``J qacc = -Jdot qvel``: each closure's
   block ``B_i`` (its rows, leg i's dofs) is square, so ``qacc_leg = T qacc_ind + g`` with
   the independent dofs (mount, platform); projecting on ``T`` gives the small system
   ``T^T M T qacc_ind = T^T (qfrc_smooth - M g)``, and each leg's rows give
   ``f_i = B_i^-T (M qacc - qfrc_smooth)_leg i``. The same equations as
   ``(J M^-1 J^T) f = -Jdot qvel - J qacc_smooth`` (the direct form, kept in the tests as
   the reference), solved by blocks.
4. MuJoCo per sample: kinematics, com, velocities and ``mj_rnePostConstraint`` with those
   ``qacc`` and ``f``: the body interaction wrenches ``cfrc_int`` (closure forces included).
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from .index import ModelIndex
from .linalg import blas_one_thread, cross, inv3, inv_leg, quat_mul

#: Samples per batched block: keeps the (K, 6, 6, 8) temporaries in cache.
CHUNK = 256
_PERM_WELD = np.array([3, 4, 5, 0, 1, 2])  # weld rows (pos; rot) -> (rot; pos) for inv_leg


class Recorder:
    """Per-sample outputs of the forward simulation, filled chunk by chunk.

    Parameters
    ----------
    m : the forward model (copied; the copy evaluates with "implicitfast" and a dense
        constraint Jacobian)
    ix : its :class:`~.index.ModelIndex`
    n : number of samples

    Attributes
    ----------
    out : dict of (n, ...) arrays: actuator (N or N m), leg_length (m), leg_rate (m/s),
        position (m) and rotation of the platform in the base frame, top_f, top_m, base_f,
        base_m (N, N m, base axes), residual (m), spin (rad/s), mount (rad)
    """

    def __init__(self, m: mujoco.MjModel, ix: ModelIndex, n: int):
        m = copy.deepcopy(m)
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        m.opt.jacobian = mujoco.mjtJacobian.mjJAC_DENSE  # efc_J as an (nefc, nv) block
        self.m, self.d, self.ix = m, mujoco.MjData(m), ix
        self._layout()
        z3 = np.zeros((n, 6, 3))
        self.out = {
            "actuator": np.zeros((n, m.nactuator)), "leg_length": np.zeros((n, 6)),
            "leg_rate": np.zeros((n, 6)), "position": np.zeros((n, 3)),
            "rotation": np.zeros((n, 3, 3)), "top_f": z3.copy(), "top_m": z3.copy(),
            "base_f": z3.copy(), "base_m": z3.copy(), "residual": np.zeros(n),
            "spin": np.zeros((n, 6)), "mount": np.zeros((n, 2)), "phi": np.zeros((n, 6)),
        }

    def _layout(self) -> None:
        """Row and dof layout; checks the structure that the block solve relies on."""
        m, d, ix = self.m, self.d, self.ix
        mujoco.mj_fwdPosition(m, d)
        nr = ix.neq_rows
        eq_ids = [m.equality(f"closure{i + 1}").id for i in range(6)]
        want = np.repeat(eq_ids, nr)
        if (d.nefc != 6 * nr or np.any(d.efc_type[:d.nefc] != mujoco.mjtConstraint.mjCNSTR_EQUALITY)
                or np.any(d.efc_id[:d.nefc] != want)):
            raise RuntimeError("recorder: expected only the six closures' rows, in order")
        self.ind = np.concatenate([ix.mount_dofs, ix.plat_dofs]).astype(int)
        # Ancestor dofs of each body (the body's own included): cacc0 = A @ (cdof_dot qvel).
        anc = np.zeros((m.nbody, m.nv))
        for b in range(1, m.nbody):
            a = b
            while a > 0:
                adr, num = m.body_dofadr[a], m.body_dofnum[a]
                anc[b, adr:adr + num] = 1.0
                a = m.body_parentid[a]
        self.anc = anc
        # Block structure: leg i's dofs see only the mount dofs and themselves (M_{Li,Lj} = 0,
        # M_{Li,platform} = 0), and closure i's rows only leg i's and the independent dofs.
        legs = ix.leg_dofs
        for i in range(6):
            others = np.setdiff1d(np.arange(m.nv), np.concatenate([legs[i], ix.mount_dofs]))
            if np.any(anc[m.dof_bodyid[legs[i]]][:, others]):
                raise RuntimeError("recorder: a leg's dofs are not a chain under the mount")
        self.b1, self.b2 = m.eq_obj1id[eq_ids], m.eq_obj2id[eq_ids]
        D = m.eq_data[eq_ids]
        self.eq_data = D
        if ix.weld:
            self.a1, self.a2 = D[:, 3:6], D[:, 0:3]
        else:
            self.a1, self.a2 = D[:, 0:3], D[:, 3:6]

    # ------------------------------------------------------------------ passes

    def record(self, j0: int, state: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray) -> None:
        """Fill samples ``j0 .. j0 + K - 1`` from (K, FULLPHYSICS) states, their synchronised
        velocities (K, nv) and controls (K, nu)."""
        for k in range(0, state.shape[0], CHUNK):
            self._record(j0 + k, state[k:k + CHUNK], qvel[k:k + CHUNK], ctrl[k:k + CHUNK])

    def _record(self, j0: int, state: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray) -> None:
        m, d, ix = self.m, self.d, self.ix
        K, nv, nq, nb = state.shape[0], m.nv, m.nq, m.nbody
        nc = d.nefc
        qpos = state[:, 1:1 + nq]
        J = np.empty((K, nc, nv))
        res = np.empty((K, nc))
        M = np.empty((K, nv, nv))
        fs = np.empty((K, nv))
        cdd = np.empty((K, nv, 6))
        cvel = np.empty((K, nb, 6))
        xpos = np.empty((K, nb, 3))
        xmat = np.empty((K, nb, 9))
        xquat = np.empty((K, nb, 4))
        com = np.empty((K, 3))
        act = np.empty((K, m.nactuator))
        # Views bound once (attribute access costs more than the copies).
        q_v, v_v, c_v = d.qpos, d.qvel, d.ctrl
        J_v, r_v = d.efc_J[:nc * nv].reshape(nc, nv), d.efc_pos[:nc]
        fs_v, cdd_v, cvel_v, xpos_v, xmat_v, xq_v = (d.qfrc_smooth, d.cdof_dot, d.cvel, d.xpos,
                                                    d.xmat, d.xquat)
        com_v, act_v = d.subtree_com[ix.root], d.actuator_force
        fpos, fvel, fact, facc, fullM = (mujoco.mj_fwdPosition, mujoco.mj_fwdVelocity,
                                         mujoco.mj_fwdActuation, mujoco.mj_fwdAcceleration,
                                         mujoco.mj_fullM)
        for k in range(K):
            q_v[:] = qpos[k]
            v_v[:] = qvel[k]
            c_v[:] = ctrl[k]
            fpos(m, d)
            fvel(m, d)
            fact(m, d)
            facc(m, d)
            J[k] = J_v
            res[k] = r_v
            fullM(m, d, M[k])
            fs[k] = fs_v
            cdd[k] = cdd_v
            cvel[k] = cvel_v
            xpos[k] = xpos_v
            xmat[k] = xmat_v
            xquat[k] = xq_v
            com[k] = com_v
            act[k] = act_v
        with blas_one_thread():
            jdot = self._jdot_qvel(qvel, cdd, cvel, xpos, xmat, xquat, com)
            qacc, f = self._rigid(J, M, fs, jdot)
        # Second pass: body interaction wrenches with the rigid closure forces.
        cfrc = np.empty((K, nb, 6))
        a_v, f_v, cf_v = d.qacc, d.efc_force[:nc], d.cfrc_int
        kin, cpos, cv, post = (mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_comVel,
                               mujoco.mj_rnePostConstraint)
        for k in range(K):
            q_v[:] = qpos[k]
            v_v[:] = qvel[k]
            a_v[:] = qacc[k]
            f_v[:] = f[k]
            kin(m, d)
            cpos(m, d)
            cv(m, d)
            post(m, d)
            cfrc[k] = cf_v
        self._outputs(slice(j0, j0 + K), qpos, qvel, act, res, f, cfrc, xpos, xmat, com)

    # ------------------------------------------------------------------ batched parts

    def _jdot_qvel(self, qvel: np.ndarray, cdd: np.ndarray, cvel: np.ndarray,
                   xpos: np.ndarray, xmat: np.ndarray, xquat: np.ndarray,
                   com: np.ndarray) -> np.ndarray:
        """``Jdot qvel`` (K, nc) of the closure rows (module docstring, step 2)."""
        K, nv = qvel.shape
        # cacc0 = A (cdof_dot qvel): one matrix product over all samples.
        x = (cdd * qvel[..., None]).transpose(1, 0, 2).reshape(nv, K * 6)
        cacc = (self.anc @ x).reshape(-1, K, 6).transpose(1, 0, 2)  # (K, nb, 6)

        def point_acc(b: np.ndarray, a: np.ndarray) -> np.ndarray:
            """Classical acceleration (K, 6, 3) at qacc = 0 of anchors a (6, 3) on bodies b."""
            R = xmat[:, b].reshape(K, 6, 3, 3)
            p = xpos[:, b] + (R @ a[..., None])[..., 0]
            r = p - com[:, None]
            w, v = cvel[:, b, :3], cvel[:, b, 3:]
            al, acc = cacc[:, b, :3], cacc[:, b, 3:]
            return acc + cross(al, r) + cross(w, v + cross(w, r))

        kpos = point_acc(self.b1, self.a1) - point_acc(self.b2, self.a2)
        if not self.ix.weld:
            return kpos.reshape(K, -1)
        w1, w2 = cvel[:, self.b1, :3], cvel[:, self.b2, :3]
        w = w1 - w2
        alpha = cacc[:, self.b1, :3] - cacc[:, self.b2, :3]
        Q = np.concatenate([-0.25 * np.sum(w * w, -1, keepdims=True),
                            0.5 * (alpha + cross(w1, w2))], -1)
        D = self.eq_data
        q2c = xquat[:, self.b2] * np.array([1.0, -1.0, -1.0, -1.0])
        krot = quat_mul(q2c, quat_mul(Q, quat_mul(xquat[:, self.b1], D[:, 6:10])))[..., 1:]
        krot = krot * D[:, 10:11]
        return np.concatenate([kpos, krot], -1).reshape(K, -1)

    def _rigid(self, J: np.ndarray, M: np.ndarray, fs: np.ndarray,
               jdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rigid-closure accelerations (K, nv) and multipliers (K, nc) (module docstring,
        step 3)."""
        ix, ind = self.ix, self.ind
        K, nv = fs.shape
        nr, L = ix.neq_rows, ix.leg_dofs  # L (6, k)
        Jr = J.reshape(K, 6, nr, nv)
        B = np.take_along_axis(Jr, L[None, :, None, :], axis=3)  # (K, 6, nr, k)
        JI = Jr[..., ind]  # (K, 6, nr, nI)
        if ix.weld:
            Binv = inv_leg(B[:, :, _PERM_WELD])[..., _PERM_WELD]  # B^-1 = (P B)^-1 P
        else:
            Binv = inv3(B)
        T = -Binv @ JI  # (K, 6, k, nI)
        g = -(Binv @ jdot.reshape(K, 6, nr, 1))  # (K, 6, k, 1)
        Mll = M[:, L[:, :, None], L[:, None, :]]  # (K, 6, k, k)
        Mil = M[:, ind[None, :, None], L[:, None, :]]  # (K, 6, nI, k)
        Mii = M[:, ind[:, None], ind[None, :]]  # (K, nI, nI)
        Tt = np.swapaxes(T, -1, -2)
        W = Mil @ T  # (K, 6, nI, nI)
        Mr = Mii + (W + np.swapaxes(W, -1, -2) + Tt @ (Mll @ T)).sum(1)
        Mg_l = Mll @ g  # (K, 6, k, 1): (M g) on the legs
        Mg_i = (Mil @ g).sum(1)[..., 0]  # (K, nI)
        fs_l = fs[:, L][..., None]  # (K, 6, k, 1)
        rhs = fs[:, ind] - Mg_i + (Tt @ (fs_l - Mg_l)).sum(1)[..., 0]
        qi = np.linalg.solve(Mr, rhs[..., None])  # (K, nI, 1)
        ql = T @ qi[:, None] + g  # (K, 6, k, 1)
        qacc = np.zeros((K, nv))
        qacc[:, ind] = qi[..., 0]
        qacc[:, L] = ql[..., 0]
        # Leg rows: B^T f = (M qacc - fs)_leg.
        resid = np.swapaxes(Mil, -1, -2) @ qi[:, None] + Mll @ ql - fs_l
        f = (np.swapaxes(Binv, -1, -2) @ resid)[..., 0]  # (K, 6, nr)
        return qacc, f.reshape(K, -1)

    def _outputs(self, js: slice, qpos: np.ndarray, qvel: np.ndarray, act: np.ndarray,
                 res: np.ndarray, f: np.ndarray, cfrc: np.ndarray, xpos: np.ndarray,
                 xmat: np.ndarray, com: np.ndarray) -> None:
        ix, o = self.ix, self.out
        K, nr = qpos.shape[0], ix.neq_rows
        Rb = xmat[:, ix.base].reshape(K, 3, 3)
        xb = xpos[:, ix.base]

        def to_base(v: np.ndarray) -> np.ndarray:  # (K, ..., 3) world -> base axes, v^T R
            return (v.reshape(K, -1, 3) @ Rb).reshape(v.shape)

        o["actuator"][js] = act
        o["leg_length"][js] = qpos[:, ix.slide_qpos]
        o["leg_rate"][js] = qvel[:, ix.slide_dofs]
        o["position"][js] = to_base(xpos[:, ix.platform] - xb)
        o["rotation"][js] = np.swapaxes(Rb, 1, 2) @ xmat[:, ix.platform].reshape(K, 3, 3)
        if ix.spin_dofs is not None:
            o["spin"][js] = qvel[:, ix.spin_dofs]
            a = qpos[:, ix.leg_qpos[:, ix.spin]]  # spin hinge angle, zero at home
            o["phi"][js] = np.arctan2(np.sin(a), np.cos(a))
        if ix.mount_qpos.size:
            o["mount"][js] = qpos[:, ix.mount_qpos]
        # cfrc_int: [moment about the subtree com c of the tree root; force], world axes,
        # of the parent on the body, closure forces included (mj_rnePostConstraint).
        c = com[:, None]
        cyl = cfrc[:, ix.cylinders]
        o["base_f"][js] = to_base(cyl[..., 3:])
        o["base_m"][js] = to_base(cyl[..., :3] + cross(c - xpos[:, ix.cylinders], cyl[..., 3:]))
        fr = f.reshape(K, 6, nr)
        if ix.weld:
            yk = cfrc[:, ix.yokes]  # piston on yoke through the top U-joint
            o["top_f"][js] = to_base(yk[..., 3:])
            o["top_m"][js] = to_base(yk[..., :3] + cross(c - xpos[:, ix.yokes], yk[..., 3:]))
        else:
            # connect rows: world force on body1 (the piston) from the platform.
            o["top_f"][js] = to_base(-fr[..., :3])
        o["residual"][js] = np.abs(res.reshape(K, 6, nr)[..., :3]).max(axis=(1, 2))
