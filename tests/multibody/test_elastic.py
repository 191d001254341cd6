"""Elastic legs in the MuJoCo engine: the elastic model, and nsrt_sim.driver's
static_deflection, stiffness_matrix and modes (docs/physics-notes.md, "Elastic legs").

Expected values come from the analytic engine (virtual work, an independent derivation of
the same mechanism: ``analytic.elastic``), from closed forms written here (Hooke's law on the
spring slide, the leg length as nut place plus extension, the forward simulation's servo
gains) and from MuJoCo's own equilibrium under small wrenches (central differences).
"""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest
from numpy.testing import assert_allclose

import analytic
from nsrt_sim import driver
from nsrt_sim.kinematics.rotations import matrix_to_rotvec, rotvec_to_matrix
from nsrt_sim.multibody import elastic as me
from nsrt_sim.multibody import mjcf, names
from nsrt_sim.multibody.index import model_index
from nsrt_sim.params import MODELS_DIR, load_params, without_drive, without_stiffness
from nsrt_sim.params.stiffness import leg_stiffness
from validation.elastic_checks import clusters

NSRT = load_params("nsrt")
E45 = math.radians(45.0)


def _corner(params, k: int) -> np.ndarray:
    """Commanded pose (6,) [x, y, z, roll, pitch, yaw] at workspace corner ``k``."""
    return np.concatenate([params.home_position, np.zeros(3)]) + params.workspace.corners()[k]


def _rel(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.abs(a - b).max() / np.abs(b).max())


# --------------------------------------------------------------------------- the model

@pytest.mark.parametrize("fname", sorted(mjcf.COMMITTED_MODELS))
def test_xml_without_the_elastic_option_or_the_table_is_unchanged(fname):
    pname, variant = mjcf.COMMITTED_MODELS[fname]
    p = load_params(pname)
    committed = (MODELS_DIR / fname).read_text()
    assert mjcf.to_xml(p, variant) == committed
    assert mjcf.to_xml(without_stiffness(p), variant) == committed
    if p.stiffness is not None:
        elastic = mjcf.to_xml(p, variant, elastic=True)
        assert elastic != committed and 'name="spring1"' in elastic
    else:
        with pytest.raises(mjcf.ModelError, match=r"elastic model needs the \[stiffness\]"):
            mjcf.build(p, variant, elastic=True)


@pytest.mark.parametrize("variant", mjcf.VARIANTS)
def test_elastic_model_structure_and_spring(variant):
    rigid = mjcf.compile_model(NSRT, variant)
    m = mjcf.compile_model(NSRT, variant, elastic=True)
    ix = model_index(m)
    assert ix.elastic and not model_index(rigid).elastic
    assert (m.nv, m.nq, m.neq) == (rigid.nv + 6, rigid.nq + 6, rigid.neq)
    assert list(ix.leg_dofs[:, names.LEG_SPRING_COLUMN]) == list(ix.spring_dofs)
    l0 = NSRT.home_leg_lengths
    k0 = leg_stiffness(NSRT.stiffness, l0)
    jid = [m.joint(names.spring(i)).id for i in range(6)]
    assert_allclose(m.jnt_stiffness[jid], k0, rtol=1e-15)
    assert np.all(m.qpos_spring[ix.spring_qpos] == 0) and np.all(m.qpos0[ix.spring_qpos] == 0)
    assert_allclose(m.dof_damping[ix.spring_dofs], NSRT.stiffness.damping, rtol=0, atol=0)
    assert np.count_nonzero(m.jnt_stiffness) == 6
    d = mujoco.MjData(m)
    mujoco.mj_fwdPosition(m, d)
    assert np.abs(d.efc_pos[:d.nefc]).max() < 1e-14  # qpos0 is the assembled home pose
    # Hooke on the spring slide, and the piston rides e along the leg from the nut.
    e = np.linspace(-2e-4, 3e-4, 6)
    d.qpos[ix.spring_qpos] = e
    mujoco.mj_forward(m, d)
    assert_allclose(d.qfrc_passive[ix.spring_dofs], -k0 * e, rtol=1e-14)
    for i in range(6):
        nut, pis = m.body(names.ballnut(i)).id, ix.pistons[i]
        axis = d.xmat[nut].reshape(3, 3)[:, 2]
        assert_allclose(d.xpos[pis] - d.xpos[nut], e[i] * axis, atol=1e-16)
    # The nut stand-in: NUT_MASS kg, far below the piston's mass.
    assert_allclose(m.body_mass[[m.body(names.ballnut(i)).id for i in range(6)]],
                    mjcf.NUT_MASS, rtol=0)
    assert mjcf.NUT_MASS < 1e-9 * NSRT.piston.mass


# --------------------------------------------------------------------------- statics

# Measured agreement with the analytic engine: platform 1e-11 of its peak, leg forces 1e-10,
# K 2e-10 (the central differences: ~1e-10 from the closure solve's round-off over the
# step). Tolerances leave a margin of 10-100.
TOL_STATIC = 1e-9
TOL_K = 1e-8


@pytest.mark.parametrize("hold", me.HOLDS)
@pytest.mark.parametrize("elevation_deg, corner", [(5.0, None), (45.0, 0), (90.0, 63)])
def test_static_deflection_matches_the_analytic_engine(hold, elevation_deg, corner):
    E = math.radians(elevation_deg)
    pose = None if corner is None else _corner(NSRT, corner)
    w = np.r_[400.0, -300.0, 600.0, 80.0, -50.0, 40.0] if elevation_deg == 45.0 else None
    a = analytic.static_deflection(NSRT, E, pose=pose, external_wrench=w, hold=hold)
    b = driver.static_deflection(NSRT, E, pose=pose, external_wrench=w, hold=hold)
    assert type(a) is type(b)
    for field in ("platform", "vertex", "leg_deflection", "leg_force", "first_order"):
        assert _rel(getattr(b, field), getattr(a, field)) < TOL_STATIC, field
    assert_allclose(b.leg_stiffness, a.leg_stiffness, rtol=1e-14)
    assert _rel(b.stiffness, a.stiffness) < TOL_K
    if hold == "servo":
        # The motor angles are the load terms' share (~1e-5) of the leg deflection, a small
        # difference of large forces: compared as nut travel against the leg deflection.
        dp = NSRT.drive
        turn = dp.screw_lead / (2 * math.pi * dp.gear_ratio)  # leg m per motor rad
        assert_allclose(turn * b.motor_angle, turn * a.motor_angle,
                        atol=TOL_STATIC * np.abs(a.leg_deflection).max(), rtol=0)
    else:
        assert np.all(b.motor_angle == 0)
    assert_allclose(b.leg_force, -b.leg_stiffness * b.leg_deflection, rtol=1e-15)


def test_prismatic_legs_without_drive_train_match_the_analytic_engine():
    # Without the drive train the leg slide is held (locked) and the spring is between it
    # and the piston; J_F = J_p. Measured 2e-11 (deflection) and 8e-11 (frequencies).
    p = without_drive(NSRT)
    E = math.radians(5.0)
    a, b = analytic.static_deflection(p, E), driver.static_deflection(p, E)
    assert _rel(b.platform, a.platform) < TOL_STATIC
    ma, mb = analytic.modes(p, E), driver.modes(p, E)
    assert_allclose(mb.frequency, ma.frequency, rtol=1e-8)


@pytest.mark.parametrize("hold", me.HOLDS)
def test_stiffness_is_the_equilibriums_answer_to_small_wrenches(hold):
    # MuJoCo's own check: columns of K^-1 against central differences of MuJoCo's
    # nonlinear equilibrium under +-200 N and +-200 N m (the rotation difference taken as
    # the rotation vector of R+ R-^T, the left-multiplied increment K is defined along;
    # measured 1e-9 of the compliance, the equilibria's round-off over the load step).
    K = driver.stiffness_matrix(NSRT, None, E45, hold=hold)
    assert_allclose(K, K.T, atol=1e-8 * np.abs(K).max())  # conservative loads
    C = np.linalg.inv(K)
    for j in range(6):
        dw = np.zeros(6)
        dw[j] = 200.0
        xp = driver.static_deflection(NSRT, E45, external_wrench=dw, hold=hold).platform
        xm = driver.static_deflection(NSRT, E45, external_wrench=-dw, hold=hold).platform
        rot = matrix_to_rotvec(rotvec_to_matrix(xp[3:]) @ rotvec_to_matrix(xm[3:]).T)
        col = np.concatenate([xp[:3] - xm[:3], rot]) / 400.0
        assert_allclose(col, C[:, j], rtol=0, atol=1e-8 * np.abs(C).max())


def test_stiffness_is_the_projected_force_derivative_plus_the_closures_curvature():
    # K from the derivative of the projected force Q = T^T f equals, term by term,
    # T^T (-df/dq) T (central differences of qfrc with constraints off along the null
    # space, step 1e-6) minus the closures' curvature sum_j lambda_j T^T (dG_j/dq T) T,
    # with lambda (and the held motors' and mount's reactions) from the balance
    # f + G^T lambda + B tau = 0 at the equilibrium. Measured: 6e-11 of K; without the
    # curvature term 9e-6 (the leg forces' share), so the term is resolved.
    E = E45
    pose = _corner(NSRT, 21)
    su = me._setup(NSRT, pose, E, 0.0, "locked", 20.0, 1.0)
    pt, K, _ = me._solve(su, np.zeros(6))
    sy = su.sy
    m, d, ix, T = sy.m, sy.d, sy.ix, pt.T

    def state(q):
        d.qpos[:] = q
        mujoco.mj_fwdPosition(m, d)
        f = me._forces(sy, np.zeros(6))
        return f.copy(), me._eq_rows(sy)[1]

    f0, G0 = state(pt.qpos)
    held = np.concatenate([sy.motors, ix.mount_dofs])
    B = np.zeros((m.nv, held.size))
    B[held, np.arange(held.size)] = 1.0
    A = np.hstack([G0.T, B])
    sol = np.linalg.lstsq(A, -f0, rcond=None)[0]
    assert np.abs(A @ sol + f0).max() < 1e-9 * np.abs(f0).max()  # an equilibrium
    lam = sol[:G0.shape[0]]
    h = 1e-6
    naive, curvature = np.zeros((6, 6)), np.zeros((6, 6))
    for a in range(6):
        qp, qm = pt.qpos.copy(), pt.qpos.copy()
        mujoco.mj_integratePos(m, qp, T[:, a], h)
        mujoco.mj_integratePos(m, qm, T[:, a], -h)
        (fp, Gp), (fm, Gm) = state(qp), state(qm)
        naive[:, a] = -T.T @ (fp - fm) / (2 * h)
        curvature[:, a] = (lam @ ((Gp - Gm) / (2 * h))) @ T
    scale = np.abs(K).max()
    assert np.abs(naive - curvature - K).max() < 1e-9 * scale
    assert np.abs(naive - K).max() > 1e-6 * scale


def test_infinitely_stiff_legs_scale_the_deflection():
    # k x 1e3 (every part and the shaft): the deflection scales by 1e-3, to the load
    # terms' share (~1e-5) of it.
    sp = NSRT.stiffness
    stiff = replace(NSRT, stiffness=replace(sp, nut=sp.nut * 1e3,
                                            support_bearing=sp.support_bearing * 1e3,
                                            base_joint=sp.base_joint * 1e3,
                                            top_joint=sp.top_joint * 1e3,
                                            youngs_modulus=sp.youngs_modulus * 1e3))
    E = math.radians(5.0)
    a = driver.static_deflection(NSRT, E)
    b = driver.static_deflection(stiff, E)
    assert_allclose(b.leg_stiffness, 1e3 * a.leg_stiffness, rtol=1e-12)
    assert_allclose(b.platform, 1e-3 * a.platform, atol=1e-4 * 1e-3 * np.abs(a.platform).max())


def test_servo_gains_are_the_forward_simulations():
    # The forward simulation's gains come from MuJoCo's closed-chain (G A G^T)^-1 of the
    # rigid model at the home pose; the elastic statics' from the rigid mass matrix in the
    # motor angles with the springs held: the same quantity (the nut stand-ins add
    # NUT_MASS (p / 2 pi N)^2 ~ 6e-19 kg m^2, ~1e-14 of it).
    import nsrt_sim.multibody.forward_model as fm

    model = fm.build_model(NSRT, "upu")
    gains = fm.servo_gains(model, mujoco.MjData(model), servo_frequency=20.0,
                           damping_ratio=1.0)
    su = me._setup(NSRT, None, E45, 0.0, "servo", 20.0, 1.0)
    assert_allclose(su.m_eff, gains.effective_inertia[:6], rtol=1e-10)
    assert_allclose(su.kp, gains.kp[:6], rtol=1e-10)
    assert_allclose(su.kv, gains.kv[:6], rtol=1e-10)


@pytest.mark.parametrize("name", ["static_deflection", "stiffness_matrix", "modes"])
def test_same_signatures_and_result_types_as_the_analytic_engine(name):
    import inspect


    a, b = getattr(analytic, name), getattr(driver, name)
    sa, sb = inspect.signature(a), inspect.signature(b)
    assert [(p.name, p.kind, p.default) for p in sa.parameters.values()] == \
        [(p.name, p.kind, p.default) for p in sb.parameters.values()]
    assert sa.return_annotation == sb.return_annotation


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match=r"no \[stiffness\] table"):
        driver.static_deflection(without_stiffness(NSRT), E45)
    with pytest.raises(ValueError, match="hold must be one of"):
        driver.modes(NSRT, E45, hold="clamped")
    with pytest.raises(ValueError, match="needs a drive train"):
        driver.stiffness_matrix(without_drive(NSRT), None, E45, hold="servo")
    with pytest.raises(ValueError, match=r"pose must have shape \(6,\)"):
        driver.static_deflection(NSRT, E45, pose=np.zeros(3))
    with pytest.raises(ValueError, match="outside the mount's limits"):
        driver.static_deflection(NSRT, math.radians(120.0))
    with pytest.raises(ValueError, match="external_wrench must have shape"):
        driver.static_deflection(NSRT, E45, external_wrench=[1.0])
    with pytest.raises(ValueError, match="servo_frequency must be finite and >"):
        driver.modes(NSRT, E45, hold="servo", servo_frequency=0.0)
    with pytest.raises(ValueError, match="leaves the stroke"):
        driver.static_deflection(NSRT, E45, pose=np.r_[NSRT.home_position + [0, 0, 0.5],
                                                       0, 0, 0])


# --------------------------------------------------------------------------- modes

def principal_angles(a: np.ndarray, b: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Principal angles (rad) between the column spaces of a and b in the M inner product."""
    L = np.linalg.cholesky(M)
    qa = np.linalg.qr(L.T @ a)[0]
    qb = np.linalg.qr(L.T @ b)[0]
    s = np.linalg.svd(qa.conj().T @ qb, compute_uv=False)
    return np.arccos(np.clip(s, -1.0, 1.0))


def spectrum(md) -> np.ndarray:
    """The 2m state-space eigenvalues (rad/s) of a Modes: a complex mode gives lambda and
    its conjugate, an overdamped one (damping 1) its real eigenvalue."""
    w = 2 * math.pi * md.frequency
    z = md.damping
    out = []
    for wi, zi in zip(w, z, strict=True):
        if zi >= 1.0:
            out.append(complex(-wi, 0.0))
        else:
            lam = wi * complex(-zi, math.sqrt(1.0 - zi * zi))
            out += [lam, lam.conjugate()]
    return np.array(out)


def assert_same_spectrum(a, b, rtol: float) -> None:
    """Each eigenvalue of a has one of b within rtol |lambda| and the other way round (a
    double root may be kept once or twice: a conjugate pair with an imaginary part of
    round-off size has damping 1 to round-off)."""
    la, lb = spectrum(a), spectrum(b)
    for x, y in ((la, lb), (lb, la)):
        gap = np.abs(x[:, None] - y[None, :]).min(axis=1)
        assert np.all(gap <= rtol * np.abs(x)), (x, gap / np.abs(x))


# Measured: locked frequencies 3e-10 relative (K's central differences), M 2e-12. Servo:
# its critically damped pairs (zeta = 1) are double roots, which turn a 1e-14 perturbation
# of the matrices into ~1e-7 of lambda and may split them into two real eigenvalues in one
# engine and a complex pair in the other: compared as the state-space spectrum (1e-5 of
# |lambda|), the six structural modes one by one. Shapes: principal angles ~1e-8 rad.
@pytest.mark.parametrize("hold", me.HOLDS)
@pytest.mark.parametrize("elevation_deg, corner", [(45.0, None), (90.0, None), (20.0, 21)])
def test_modes_match_the_analytic_engine(hold, elevation_deg, corner):
    E = math.radians(elevation_deg)
    pose = None if corner is None else _corner(NSRT, corner)
    a = analytic.modes(NSRT, E, pose=pose, hold=hold)
    b = driver.modes(NSRT, E, pose=pose, hold=hold)
    assert type(a) is type(b)
    assert _rel(b.mass, a.mass) < 1e-10
    assert _rel(b.stiffness, a.stiffness) < TOL_K
    if hold == "locked":
        assert_allclose(b.frequency, a.frequency, rtol=1e-8)
        assert np.all(b.damping == 0) and np.all(a.damping == 0)
        assert_allclose(b.shape @ b.mass @ b.shape.T, np.eye(6), atol=1e-12)
        for group in clusters(a.frequency, 1e-3):
            ang = principal_angles(a.shape[group].T, b.shape[group].T, a.mass)
            assert ang.max() < 1e-6, (group, ang)
    else:
        assert_same_spectrum(a, b, 1e-5)
        # structural modes (the six above the servo's): frequency, damping, shape
        assert_allclose(b.frequency[-6:], a.frequency[-6:], rtol=1e-8)
        assert_allclose(b.damping[-6:], a.damping[-6:], rtol=1e-6)
        for group in clusters(a.frequency[-6:], 1e-3):
            ia, ib = a.frequency.size - 6 + group, b.frequency.size - 6 + group
            ang = principal_angles(a.shape[ia].T, b.shape[ib].T, a.mass)
            assert ang.max() < 1e-6, (ia, ang)


# --------------------------------------------------------------------------- validation

def _scaled_k(params, factor: float):
    """params with every leg's k(l) multiplied by ``factor`` (every compliance divided)."""
    sp = params.stiffness
    return replace(params, stiffness=replace(
        sp, nut=sp.nut * factor, support_bearing=sp.support_bearing * factor,
        base_joint=sp.base_joint * factor, top_joint=sp.top_joint * factor,
        youngs_modulus=sp.youngs_modulus * factor))


def test_elastic_catalog_covers_the_grid_and_the_quick_cases_pass():
    from validation.cases import ELASTIC_ELEVATIONS, elastic_cases
    from validation.elastic_checks import elastic_checks

    cases = elastic_cases(NSRT.source)
    # static and modes x holds x (home + four corners), a ring-down per hold, the slew
    assert len(cases) == 2 * 2 * 5 + 2 + 1
    assert {c.kind for c in cases} == {"static", "modes", "ringdown", "slew"}
    assert ELASTIC_ELEVATIONS == tuple(float(e) for e in range(5, 91, 5))
    assert len({c.name for c in cases}) == len(cases)
    assert elastic_cases(MODELS_DIR / "tsai2000.toml") == []  # no [stiffness] table
    quick = elastic_cases(NSRT.source, quick=True)
    assert {c.corner for c in quick} == {None} and "slew" not in {c.kind for c in quick}
    for case in quick:
        checks = elastic_checks(case, NSRT)
        assert checks and all(c.status == "pass" for c in checks), checks


def test_every_elastic_case_at_one_pose_passes():
    # The whole grid (E = 5..90 deg at home and four corners, both holds; modes; the
    # ring-downs), each check against its tolerance of validation.cases.
    from validation.cases import elastic_cases
    from validation.elastic_checks import elastic_checks

    for case in elastic_cases(NSRT.source):
        if case.kind == "slew":
            continue  # test_slow_slew_compliant_minus_rigid_is_the_static_deflection
        checks = elastic_checks(case, NSRT)
        assert checks and all(c.status == "pass" for c in checks), (case.name, checks)


@pytest.mark.parametrize("kind", ["static", "modes"])
@pytest.mark.parametrize("hold", me.HOLDS)
def test_a_seeded_stiffness_error_fails_the_elastic_cases(kind, hold):
    # One engine's k off by 1e-3: the deflection moves by ~1e-3 of itself (>> 1e-7), the
    # frequencies by ~5e-4 (>> 1e-4).
    from nsrt_sim import engines
    from validation.cases import elastic_cases
    from validation.elastic_checks import elastic_checks

    case = next(c for c in elastic_cases(NSRT.source, quick=True)
                if c.kind == kind and c.hold == hold)
    what = "static_deflection" if kind == "static" else "modes"
    real = engines.elastic_function("mujoco", what)
    engines.register_elastic("mujoco", what,
                             lambda params, *a, **k: real(_scaled_k(params, 1 + 1e-3), *a, **k))
    try:
        checks = elastic_checks(case, NSRT)
    finally:
        engines.register_elastic("mujoco", what, None)
    failed = {c.check for c in checks if c.status == "fail"}
    assert failed >= ({"platform_translation", "platform_rotation"} if kind == "static"
                      else {"frequency"}), checks


# --------------------------------------------------------------------------- ring-down

def _matched(fit, md):
    """For each mode of md: (relative frequency error, damping error) of the nearest fitted
    eigenvalue."""
    out = []
    for f, z in zip(md.frequency, md.damping, strict=True):
        j = int(np.argmin(np.abs(fit.frequency - f)))
        out.append((fit.frequency[j] / f - 1.0, fit.damping[j] - z))
    return np.array(out)


def test_matrix_pencil_recovers_known_exponentials():
    # Two damped oscillations and a decay written by hand, sampled at 1 ms.
    t = np.arange(400) * 1e-3
    lam = [complex(-3.0, 2 * math.pi * 60.0), complex(-1.0, 2 * math.pi * 97.0)]
    y = np.stack([np.exp(lam[0].real * t) * np.cos(lam[0].imag * t)
                  + 0.5 * np.exp(lam[1].real * t) * np.sin(lam[1].imag * t),
                  np.exp(-40.0 * t)], -1)
    from nsrt_sim.multibody.ringdown import matrix_pencil

    fit = matrix_pencil(y, 1e-3, 5)
    for x in lam + [complex(-40.0, 0.0)]:
        assert np.min(np.abs(fit - x)) < 1e-8 * abs(x)
    with pytest.raises(ValueError, match="order must be in"):
        matrix_pencil(y, 1e-3, 400)


# The compliant model's defaults (RK4, 1 ms) were chosen by this test. Measured at 45 deg,
# home: frequencies within 0.17 %, damping ratios within 0.0037 of the analytic modes
# (locked, undamped springs); "discrete" at 1 ms adds damping ratios 0.19-0.34, and
# "implicitfast" shifts the frequencies by ~2 %.
@pytest.mark.parametrize("elevation_deg, corner", [(45.0, None), (5.0, 42)])
def test_ring_down_at_the_defaults_matches_the_analytic_modes(elevation_deg, corner):
    from nsrt_sim.multibody import ringdown as rd

    E = math.radians(elevation_deg)
    pose = None if corner is None else _corner(NSRT, corner)
    fit = rd.ring_down(NSRT, E, pose=pose)
    assert (fit.timestep, fit.integrator) == (rd.ELASTIC_TIMESTEP, rd.ELASTIC_INTEGRATOR)
    err = _matched(fit, analytic.modes(NSRT, E, pose=pose))
    assert np.abs(err[:, 0]).max() < 0.02 and np.abs(err[:, 1]).max() < 0.01, err


def test_servo_ring_down_at_the_defaults_matches_the_structural_modes():
    # The forward simulation's hold: PD on each motor. The six structural modes (damped
    # through the motors' kv, ratios 0.003-0.022): measured within 0.18 % in frequency and
    # 0.0039 in damping ratio at RK4, 1 ms.
    from nsrt_sim.multibody import ringdown as rd

    fit = rd.ring_down(NSRT, E45, hold="servo", duration=0.4, order=24)
    md = analytic.modes(NSRT, E45, hold="servo")
    top = replace(md, frequency=md.frequency[-6:], damping=md.damping[-6:])
    err = _matched(fit, top)
    assert np.abs(err[:, 0]).max() < 0.02 and np.abs(err[:, 1]).max() < 0.01, err


def test_ring_down_rejects_the_discrete_integrator_at_1_ms():
    # The test that decides: "discrete" is implicit in the spring's stiffness and damps
    # the modes far beyond 0.01.
    from nsrt_sim.multibody import ringdown as rd

    fit = rd.ring_down(NSRT, E45, integrator="discrete", timestep=1e-3)
    err = _matched(fit, analytic.modes(NSRT, E45))
    assert np.abs(err[:, 1]).max() > 0.1
    with pytest.raises(ValueError, match="integrator must be one of"):
        rd.ring_down(NSRT, E45, integrator="verlet")


# --------------------------------------------------------------------------- forward run

def test_slow_slew_compliant_minus_rigid_is_the_static_deflection():
    # The validation case: measured 5.5e-3 of the static deflection's peak at the
    # compliant defaults (the soft closures' share the two models do not share).
    from validation.cases import TOL_ELASTIC_SLEW, elastic_cases
    from validation.elastic_checks import elastic_checks

    case = next(c for c in elastic_cases(NSRT.source) if c.kind == "slew")
    checks = elastic_checks(case, NSRT)
    assert {c.check for c in checks} == {"platform_translation", "platform_rotation"}
    for c in checks:
        assert c.status == "pass" and c.value < TOL_ELASTIC_SLEW, c
        assert c.value > 1e-5  # a real difference is measured, not a copy


def test_elastic_run_updates_the_stiffness_and_starts_in_equilibrium():
    from nsrt_sim.multibody.elastic_forward import simulate_elastic
    from nsrt_sim.trajectory import slew

    mo = slew(NSRT, math.radians(30.0), math.radians(31.0), rate=math.radians(0.2),
              acc=math.radians(0.05), sample_rate=10.0)
    run = simulate_elastic(NSRT, mo)
    sd = analytic.static_deflection(NSRT, mo.elevation[0],
                                    pose=np.r_[mo.position[0], 0, 0, 0], hold="servo")
    # the start is the compliant static equilibrium (MuJoCo's, 1e-8 of the analytic)
    assert_allclose(run.platform_offset[0], sd.platform, atol=1e-8 * np.abs(sd.platform).max())
    assert_allclose(run.spring_extension[0], sd.leg_deflection,
                    atol=1e-8 * np.abs(sd.leg_deflection).max())
    # k follows the nut's place on the leg: k(l) of the slide qpos, changing along the slew
    k_end = leg_stiffness(NSRT.stiffness, NSRT.home_leg_lengths)
    assert np.all(run.leg_stiffness > 0)
    assert_allclose(run.leg_force[0], sd.leg_force, atol=1e-8 * np.abs(sd.leg_force).max())
    # k at the nut's place: the statics take the commanded leg length, the run the slide,
    # which the servo's motor offset (~1e-5 rad, 8e-5 m/rad along the leg) moves
    # by ~1e-9 m: k (dk/dl = -k^2 / (E pi d^2 / 4), 1.2 / m relative) by ~2e-9
    assert_allclose(run.leg_stiffness[0], sd.leg_stiffness, rtol=1e-8)
    assert np.abs(run.leg_stiffness[-1] - run.leg_stiffness[1]).max() > 1e-4 * k_end.max()
    with pytest.raises(ValueError, match="timestep must be a finite number"):
        simulate_elastic(NSRT, mo, timestep=-1.0)
    with pytest.raises(ValueError, match=r"no \[stiffness\] table"):
        simulate_elastic(without_stiffness(NSRT), mo)


def mo_lengths(motion) -> np.ndarray:
    """(N, 6) m, the commanded leg lengths of a motion (joint centre to joint centre)."""
    a = motion.position[:, None, :] + np.einsum("nij,kj->nki", motion.rotation,
                                                NSRT.platform_joints)
    return np.linalg.norm(a - NSRT.base_joints, axis=-1)


def test_elastic_run_at_rest_tracks_the_compliant_equilibrium():
    # Held at rest, the compliant run stays at its static equilibrium: the compliant run
    # minus the rigid run (which share the soft closures' deflection, ~1 % of the sag at
    # 1 ms) equals the static deflection to the transient of the closures settling, which
    # the structural modes' damping (kv) takes down: measured 3.9e-4 of the sag at 0.1 s,
    # 1.3e-5 at 0.5 s.
    from nsrt_sim.multibody.elastic_forward import simulate_elastic
    from nsrt_sim.trajectory import static

    mo = static(NSRT, np.arange(101) * 0.01, elevation=E45)
    a = simulate_elastic(NSRT, mo)
    b = simulate_elastic(NSRT, mo, rigid=True)
    sd = analytic.static_deflection(NSRT, E45, hold="servo").platform
    err = np.abs(a.platform_offset - b.platform_offset - sd)[:, :3].max(axis=1)
    sag = np.abs(sd[:3]).max()
    assert err[0] < 1e-9 * sag  # the start is the equilibrium
    assert err.max() < 3e-3 * sag and err[50:].max() < 1e-4 * sag
    assert np.all(b.spring_extension == 0) and b.rigid and not a.rigid
    assert b.leg_force is None and b.result.actuator_force is None
    # The Result: the nut's force is the spring's and holds the static leg forces (to the
    # geometry change of the soft closures' ~1e-6 m, ~1e-6 relative); the motor torque is
    # the feed-forward of the rigid gravity torques plus the PD on the static offset, the
    # rotor's balance T = (p / 2 pi N) F to round-off in steady state.
    sd_full = analytic.static_deflection(NSRT, E45, hold="servo")
    r = a.result
    F = np.abs(sd_full.leg_force).max()
    assert_allclose(r.actuator_force[-1], sd_full.leg_force, atol=1e-4 * F)
    dp = NSRT.drive
    turn = dp.screw_lead / (2 * math.pi * dp.gear_ratio)
    assert_allclose(r.motor_torque[-1], turn * r.actuator_force[-1],
                    atol=1e-4 * turn * F)
    # leg length = nut place (commanded, moved by the motor offset through the lead, and by
    # -(p / 2 pi) times the passive rotation's change, ~1e-12 m) + the spring's extension
    assert_allclose(r.leg_length[0], mo_lengths(mo)[0] + sd_full.leg_deflection
                    + turn * sd_full.motor_angle, atol=1e-11)
    assert r.meta["mode"] == "forward-elastic" and r.position_error.shape == (101,)
