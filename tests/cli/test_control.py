"""``nsrt-sim control``: one small run in this process, and its bad inputs as one-line
errors."""

import json

import pytest
from cli_checks import one_line_error, run


def test_control_small_run(tmp_path, capsys):
    out = tmp_path / "ctl"
    rc, stdout, err = run(["control", "--motions", "move", "--variants", "none,static,exact",
                           "--sensitivity", "friction_compensation", "--jobs", "1",
                           "--no-progress",
                           "--out", out], capsys)
    assert rc == 0, err
    data = json.loads((out / "control.json").read_text())
    rec = data["motions"]["move"]["variants"]
    assert set(rec) == {"none", "static", "exact"}
    for v in rec.values():
        assert v["rms_vertex_error_um"] <= v["max_vertex_error_um"]
    # more model, less error: exact < static < none (the PD alone sags under the weight)
    rms = {v: rec[v]["rms_vertex_error_um"] for v in rec}
    assert rms["exact"] < rms["static"] < rms["none"]
    head = (out / "control.csv").read_text().splitlines()[0].split(",")
    assert head[:4] == ["motion", "variant", "rms_vertex_error_um", "max_vertex_error_um"]
    assert all(h in ("motion", "variant") or h.rsplit("_", 1)[-1] in ("um", "urad", "nm", "s")
               for h in head)
    assert (out / "plots" / "error_move.png").stat().st_size > 0
    assert data["servo"]["rate"] == 1000.0  # the [servo] table's digital servo ran
    fc = data["sensitivity"]["settings"]["friction_compensation"]["max_vertex_error_um"]
    assert fc[1] < fc[0]  # compensating the plant's friction law removes most of the error
    assert "servo: digital" in stdout and "friction_compensation" in stdout


@pytest.mark.parametrize("argv, words", [
    (["--motions", "walk"], ("motions 'walk'",)),
    (["--variants", "best"], ("unknown feed-forward variant 'best'",)),
    (["--variants", "exact,"], ("--variants", "empty item")),
    (["--budget", "-1"], ("--budget must be a positive number",)),
    (["--bandwidth", "0"], ("--bandwidth must be a positive number",)),
    (["--rate", "nan"], ("--rate must be a positive number",)),
    (["--counts-per-rev", "0"], ("--counts-per-rev must be >= 1",)),
    (["--sensitivity", "gain"], ("unknown sensitivity setting 'gain'",)),
    (["--sensitivity", "rate,rate"], ("sensitivity setting 'rate' given twice",)),
    (["--continuous", "--rate", "500"], ("rate: the digital servo needs",)),
    (["--variants", "deflection-corrected"], ("compliant plant only",)),
    (["--plant", "compliant", "--variants", "uncompensated"], ("rigid plant only",)),
    (["--friction-compensation", "yes"], ("--friction-compensation", "invalid choice")),
    (["--jobs", "0"], ("--jobs",)),
    (["--params", "nosuch.toml"], ("nosuch.toml",)),
    # the sampling theorem: the 1 kHz [servo] loop acts on nothing above 500 Hz
    (["--bandwidth", "500"], ("bandwidth 500 Hz must be below the Nyquist", "(500 Hz)")),
    (["--rate", "30"], ("bandwidth 20 Hz must be below the Nyquist", "(15 Hz)")),
])
def test_control_bad_inputs(argv, words, tmp_path, capsys):
    rc, _, err = run(["control", *argv, "--out", tmp_path / "o", "--no-progress"], capsys)
    one_line_error(rc, err, *words)


def test_control_ctrl_c_keeps_the_runs_done(tmp_path, capsys):
    # the second forward run is interrupted (as Ctrl-C would): the first one is written
    from nsrt_sim import engines

    real = engines.engine_function("mujoco-forward")
    calls = []

    def interrupted(params, motion, variant, **options):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(params, motion, variant, **options)

    engines.register("mujoco-forward", interrupted)
    out = tmp_path / "ctl"
    try:
        rc, _, err = run(["control", "--motions", "move", "--variants", "static,exact",
                          "--sensitivity", "none", "--jobs", "1", "--no-progress",
                          "--out", out], capsys)
    finally:
        engines.register("mujoco-forward", None)
    assert rc == 130 and "interrupted" in err
    data = json.loads((out / "control.json").read_text())
    assert not data["complete"]
    assert list(data["motions"]["move"]["variants"]) == ["static"]
