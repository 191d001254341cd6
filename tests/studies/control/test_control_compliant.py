"""The control study on the compliant plant: the sag no feed-forward removes, the
deflection-corrected setpoints and the dynamic error (nsrt_sim.studies.control.compliant)."""

import numpy as np
import pytest

from nsrt_sim import engines, trajectory
from nsrt_sim.params import load_params
from nsrt_sim.studies.control import compliant as cmp
from nsrt_sim.studies.control import study
from nsrt_sim.studies.control.feedforward import ControlError
from nsrt_sim.studies.control.motions import mid_elevation, study_motion

PARAMS = load_params("nsrt")


@pytest.fixture(scope="module")
def rest():
    t = np.linspace(0.0, 1.0, 101)
    return trajectory.static(PARAMS, t, elevation=mid_elevation(PARAMS))


def test_sag_along_is_the_static_deflection_at_the_solved_poses():
    m = study_motion(PARAMS, "move")
    sag = cmp.sag_along(PARAMS, m, poses=5)
    fn = engines.elastic_function("analytic", "static_deflection")
    k = (len(m) - 1) // 2  # one of the five solved samples (0, n/4, n/2, 3n/4, n - 1)
    from nsrt_sim.kinematics.rotations import matrix_to_rpy

    pose = np.concatenate([m.position[k], matrix_to_rpy(m.rotation[k])])
    d = fn(PARAMS, float(m.elevation[k]), pose, 0.0, hold="locked")
    assert np.array_equal(sag[k], d.platform)


def test_corrected_motion_undoes_the_sag(rest):
    sag = cmp.sag_along(PARAMS, rest)
    c = cmp.corrected_motion(PARAMS, rest, sag)
    p, R = cmp.displaced(c, sag)  # the corrected pose displaced by the sag is the desired
    assert np.abs(p - rest.position).max() < 1e-15
    assert np.abs(R - rest.rotation).max() < 1e-15


def test_compliant_run_at_rest(rest):
    # the continuous PD (no friction) with the exact feed-forward at rest: the absolute
    # error is the springs' sag; the dynamic error, against the quasi-static equilibrium,
    # is the plant's closure floor (0.56 um measured, the rigid plant's 0.53 um order)
    cfg = study.ControlConfig("nsrt", plant="compliant", digital=False)
    inv, rotors = study._inverse_and_rotors(PARAMS, rest)
    v = PARAMS.workspace.vertex
    _, ex = study._variant_run(PARAMS, rest, inv, rotors, cfg, v, "exact")
    _, co = study._variant_run(PARAMS, rest, inv, rotors, cfg, v, cmp.CORRECTED)
    fn = engines.elastic_function("analytic", "static_deflection")
    sag_um = 1e6 * np.linalg.norm(fn(PARAMS, mid_elevation(PARAMS), None, hold="locked")
                                  .vertex)
    e, c = ex["metrics"], co["metrics"]
    assert sag_um > 20.0
    floor = e["max_dynamic_vertex_error_um"]
    assert floor < 0.02 * sag_um
    assert abs(e["max_vertex_error_um"] - sag_um) <= 1.01 * floor
    # the corrected setpoints take the sag out: what is left is the same floor
    assert c["max_vertex_error_um"] <= 1.01 * floor


def test_compliant_errors():
    with pytest.raises(ControlError, match="runs on the rigid plant only"):
        study.ControlConfig("nsrt", plant="compliant", variants=("uncompensated",)).check()
    with pytest.raises(ControlError, match="runs on the compliant plant only"):
        study.ControlConfig("nsrt", variants=("deflection-corrected",)).check()
    with pytest.raises(ControlError, match="unknown plant 'soft'"):
        study.ControlConfig("nsrt", plant="soft").check()
    with pytest.raises(ControlError, match="needs a \\[stiffness\\] table"):
        cmp.check_compliant(load_params("tsai2000"), ())


def test_default_variants_per_plant():
    rigid, soft = study.default_variants("rigid"), study.default_variants("compliant")
    assert "uncompensated" in rigid and cmp.CORRECTED not in rigid
    assert "uncompensated" not in soft and soft[-1] == cmp.CORRECTED
    assert set(soft) - {cmp.CORRECTED} == set(rigid) - {"uncompensated"}
