"""The committed calibration figures of docs/guide/calibrate.md are those the code computes
now (rerun ``python -m nsrt_sim.studies.calibration.figures`` when this fails)."""

import json

import numpy as np

from nsrt_sim.studies.calibration import figures


def test_committed_figures_are_current():
    committed = json.loads(figures.DEFAULT_OUT.read_text())
    fresh = json.loads(json.dumps(figures.figures(), default=float))
    assert committed.keys() == fresh.keys()
    for case in ("selected", "selected_prior", "corners", "corners_prior"):
        for k, v in committed[case].items():
            # seeded: the same numbers up to BLAS round-off (1e-9 relative of a µm figure)
            assert np.isclose(fresh[case][k], v, rtol=1e-6), (case, k, fresh[case][k], v)
    # what calibration buys on this example: the true vertex error falls
    for case in ("selected", "selected_prior"):
        assert committed[case]["vertex_after_max_um"] < committed[case]["vertex_before_max_um"]
