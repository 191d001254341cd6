"""The control study's generated figures page (nsrt_sim.studies.control.docs)."""

import json
from pathlib import Path

from nsrt_sim.studies.control import docs

ROOT = Path(__file__).resolve().parents[3]


def _gain(motion, term, verdict, gain=1.0):
    return {"motion": motion, "term": term, "figure": "max_vertex_error_um", "gain": gain,
            "count_um": 0.001, "floor": 0.1, "verdict": verdict}


def test_answer_follows_the_verdicts():
    data = {"gains": [_gain("move", "passive rotation", "no measurable gain", 1e-4),
                      _gain("fast", "passive rotation", "no measurable gain", -2e-4),
                      _gain("move", "passive-rotation command", "gain", 24.0),
                      _gain("fast", "passive-rotation command", "no measurable gain")],
            "sensitivity": None}
    lines = docs.answer_lines(data)
    assert "feed-forward torque: **no measurable gain** on any motion run" in lines[0]
    assert "command: **measurable** on move" in lines[1]
    assert lines[2].endswith("not run")  # no moving-base variants ran
    claims = docs.claim_lines(data)
    assert "+24 µm of max vertex error (move" in claims[1]


def test_the_committed_figures_render():
    path = ROOT / docs.FIGURES
    data = json.loads(path.read_text())
    md = docs.figures_md(docs.FIGURES, data)
    for motion in data["motions"]:
        assert f"{motion}: RMS / max" in md
    assert "What this says about the paper's claim" in md


def test_the_committed_figures_are_of_the_current_parameter_set():
    # rerun `python -m nsrt_sim.studies.control.docs` (and with --plant-compliant) when
    # models/nsrt.toml changes
    from nsrt_sim.params import load_params

    sha = load_params("nsrt").sha256
    for name in (docs.FIGURES, docs.COMPLIANT_FIGURES):
        assert json.loads((ROOT / name).read_text())["params"]["sha256"] == sha, name
