"""The control study's gains, its "no measurable gain" rule, reproducibility, and the
sensitivity's threshold search on synthetic functions."""

import math

import numpy as np
import pytest

from nsrt_sim.params import load_params
from nsrt_sim.studies.control import sensitivity as sens
from nsrt_sim.studies.control import study
from nsrt_sim.studies.control.feedforward import ControlError

PARAMS = load_params("nsrt")
FILE = "nsrt"


def test_one_count_through_gear_and_screw():
    # 5 mm lead, 10:1: one of 2^20 counts per motor turn is 5e-3 / (10 2^20) m of leg
    assert study.count_um(PARAMS, 2 ** 20) == pytest.approx(1e6 * 0.005 / (10 * 2 ** 20),
                                                            rel=1e-15)
    cfg = study.ControlConfig(FILE)
    assert study.counts_per_rev(PARAMS, cfg) == PARAMS.servo.counts_per_rev
    assert study.counts_per_rev(PARAMS, study.ControlConfig(FILE, counts_per_rev=256)) == 256


def test_verdict_rule():
    assert study.verdict(2.0, 1.0) == "gain"
    assert study.verdict(-2.0, 1.0) == "loss"
    assert study.verdict(1.0, 1.0) == "no measurable gain"  # at the threshold: not above
    assert study.verdict(-0.5, 1.0) == "no measurable gain"


def _metrics(rms, mx):
    return {"rms_vertex_error_um": rms, "max_vertex_error_um": mx}


def test_gains_take_the_larger_of_count_and_floor():
    cfg = study.ControlConfig(FILE, motions=("move",), counts_per_rev=2 ** 8,
                              variants=("simplified", "complete", "exact"))
    run = study.ControlRun(cfg)
    run.metrics = {("move", "simplified"): _metrics(5.0, 9.0),
                   ("move", "complete"): _metrics(4.99, 6.0),
                   ("move", "exact"): _metrics(4.0, 5.999)}
    count = study.count_um(PARAMS, 2 ** 8)  # 1.95 um
    run.floors = {"move": _metrics(0.1, 2.5)}
    g = {(r["term"], r["figure"]): r for r in study.gains(run, PARAMS)}
    assert len(g) == 4  # two terms with both variants, two figures each
    pr = g[("passive rotation", "rms_vertex_error_um")]
    assert pr["gain"] == pytest.approx(0.01) and pr["verdict"] == "no measurable gain"
    # 3 um of gain on the max, above the 2.5 um floor and the 1.95 um count
    assert g[("passive rotation", "max_vertex_error_um")]["verdict"] == "gain"
    cs = g[("cylinder spin", "rms_vertex_error_um")]
    assert cs["gain"] == pytest.approx(0.99) and cs["count_um"] == pytest.approx(count)
    assert cs["verdict"] == "no measurable gain"  # 0.99 um below one count (1.95 um)
    # 0.001 um on the max: below the floor
    assert g[("cylinder spin", "max_vertex_error_um")]["verdict"] == "no measurable gain"


def test_a_run_repeats_bit_for_bit():
    cfg = study.ControlConfig(FILE, motions=("move",), variants=("static",))
    a = study.run_item(cfg, ("move", "static"))
    b = study.run_item(cfg, ("move", "static"))
    for x, y in zip(a["series"], b["series"], strict=True):
        assert np.array_equal(x, y)
    drop = {"wall_time_s"}
    assert ({k: v for k, v in a["metrics"].items() if k not in drop}
            == {k: v for k, v in b["metrics"].items() if k not in drop})


def test_servo_spec_of_a_run():
    cfg = study.ControlConfig(FILE, servo_frequency=40.0, counts_per_rev=4096,
                              servo=(("rate", 2000.0),))
    spec = study.servo_spec(PARAMS, cfg)
    assert (spec.rate, spec.bandwidth, spec.counts_per_rev) == (2000.0, 40.0, 4096)
    assert spec.damping_ratio == PARAMS.servo.damping_ratio  # the table's, not overridden
    assert study.servo_spec(PARAMS, study.ControlConfig(FILE, digital=False)) is None
    with pytest.raises(ControlError, match="rate: the digital servo needs a \\[servo\\]"):
        study.servo_spec(PARAMS, study.ControlConfig(FILE, digital=False,
                                                     servo=(("rate", 500.0),)))
    with pytest.raises(ControlError, match="servo rate must be a number > 0"):
        study.ControlConfig(FILE, servo=(("rate", -5.0),)).check()


def test_config_errors():
    with pytest.raises(ControlError, match="motions 'walk'"):
        study.ControlConfig(FILE, motions=("walk",)).check()
    with pytest.raises(ControlError, match="unknown feed-forward variant 'best'"):
        study.ControlConfig(FILE, variants=("best",)).check()
    with pytest.raises(ControlError, match="servo_frequency must be a positive number"):
        study.ControlConfig(FILE, servo_frequency=-1.0).check()
    with pytest.raises(ControlError, match="counts_per_rev must be an integer >= 1"):
        study.ControlConfig(FILE, counts_per_rev=0).check()
    with pytest.raises(ControlError, match="--jobs must be an integer >= 1"):
        study.study(study.ControlConfig(FILE), jobs=0, progress=False)


# --------------------------------------------------------------------------- sensitivity

VALUES = np.array([2.0 ** k for k in range(8, 21, 2)])


@pytest.mark.parametrize("c, expect", [
    # error C / value, budget 10: the lowest grid value >= C / 10
    (1e4, (1024.0, "found")),
    (2560.0, (256.0, "below the range tried")),   # C / 10 = 256, the lowest value passes
    (1e8, (None, "not within the range tried")),  # even 2^20 gives 95 > 10
])
def test_threshold_on_a_monotone_function(c, expect):
    th = sens.threshold(VALUES, c / VALUES, 10.0)
    assert (th.value, th.status) == expect


def test_threshold_needs_every_larger_value_to_pass():
    err = np.array([20.0, 5.0, 12.0, 4.0, 3.0, 2.0, 1.0])  # one blip at 4096
    th = sens.threshold(VALUES, err, 10.0)
    assert th.value == 2.0 ** 14 and th.status == "found"
    err[-1] = np.nan  # a run not reached counts as failing
    assert sens.threshold(VALUES, err, 10.0).status == "not within the range tried"
    assert sens.threshold(VALUES, np.ones(7), 10.0).text("counts/rev") == \
        "below the range tried (<= 256 counts/rev)"


def test_continuous_runs_skip_the_digital_settings():
    todo = sens.items(("bandwidth", "rate", "counts_per_rev"), digital=False)
    assert {s for s, _ in todo} == {"bandwidth"}
    out = sens.summarize("move", ("bandwidth", "rate"), 10.0, {}, digital=False)
    assert out["unavailable"] == ["rate"]
    # nothing ran: every error NaN, so no value is within the budget
    assert out["settings"]["bandwidth"]["status"] == "not within the range tried"


def test_sensitivity_errors():
    with pytest.raises(ControlError, match="budget must be a positive number"):
        sens.check_budget(-1.0)
    with pytest.raises(ControlError, match="budget must be a positive number"):
        sens.check_budget(math.inf)
    with pytest.raises(ControlError, match="unknown sensitivity setting 'gain'"):
        sens.items(("gain",), True)
    with pytest.raises(ControlError, match="must be ascending"):
        sens.threshold(VALUES[::-1], VALUES, 1.0)


def test_an_unstable_plant_is_recorded_not_raised():
    from nsrt_sim import engines
    from nsrt_sim.multibody.errors import SimulationError

    def unstable(params, motion, variant, **options):
        raise SimulationError("tracking error above the limit at t = 1 s", 1.0)

    engines.register("mujoco-forward", unstable)
    try:
        cfg = study.ControlConfig(FILE, motions=("move",), variants=("exact",))
        out = study.run_item(cfg, ("move", "exact"))
        run = study.study(cfg, progress=False)
    finally:
        engines.register("mujoco-forward", None)
    assert out["failed"].startswith("SimulationError: tracking error above the limit")
    assert set(run.failed) == {("move", "exact"), ("move", study.FLOOR)}
    assert run.metrics == {} and run.complete
