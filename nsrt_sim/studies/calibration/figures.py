"""The calibration figures of docs/guide/calibrate.md, on NSRT:
``python -m nsrt_sim.studies.calibration.figures [OUT.json]`` (default
``docs/data/calibration_nsrt.json``).

One seeded example: a true platform drawn from the shipped tolerance spec's joint and
homing distributions, measured in pose mode with a tracker noise of
:data:`TRACKER_POSITION` m and :data:`TRACKER_ANGLE` rad per coordinate at

- ``selected``: :data:`POSES` poses chosen over the whole stroke (product index);
- ``corners``: the 64 workspace corners (the small box: ill-conditioned);
- ``selected_prior``, ``corners_prior``: the same with the tolerance spec as the prior
  (maximum a posteriori), fresh noise.

For each: the identifiable combinations, the residual RMS, the vertex error over the 64
workspace corners before calibration (nominal commands on the true platform) and after
(calibrated commands on the true platform), the predicted standard error after, and the
5-fold cross-validated vertex error at the measured poses.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

from nsrt_sim.params import load_params
from nsrt_sim.params.tolerances import load_tolerances
from nsrt_sim.results import io as result_io
from nsrt_sim.studies.calibration import model, poses, synthetic
from nsrt_sim.studies.calibration.identification import identify
from nsrt_sim.studies.calibration.report import cross_validate, vertex_error

#: Seed of the example's true platform and noise.
SEED = 2024
#: Measured poses of the selected set.
POSES = 50
#: Tracker noise per position coordinate (m) and per angle (rad).
TRACKER_POSITION = 10e-6
TRACKER_ANGLE = 10e-6
#: Where the figures go.
DEFAULT_OUT = Path(__file__).resolve().parents[3] / "docs" / "data" / "calibration_nsrt.json"


def true_platform(params, spec, rng: np.random.Generator):
    """``params`` with joint and homing errors drawn from the spec's distributions."""
    dx = np.concatenate([spec.sources["base_joint"].sample(rng, (18,)),
                         spec.sources["platform_joint"].sample(rng, (18,)),
                         spec.sources["homing"].sample(rng, (6,))])
    return model.apply(params, model.vector(params) + dx)


def _case(params, true, q: np.ndarray, rng: np.random.Generator,
          prior=None) -> dict[str, Any]:
    m = synthetic.measure(true, q, sigma_pose=[TRACKER_POSITION] * 3 + [TRACKER_ANGLE] * 3,
                          rng=rng)
    cal = identify(params, m, prior=prior)
    corners = poses.workspace_corners(params)
    before = np.linalg.norm(vertex_error(params, true, corners), axis=1)
    after = np.linalg.norm(vertex_error(cal.params, true, corners), axis=1)
    pred = poses.vertex_rms(poses.vertex_jacobian(cal.params, corners), cal.covariance)
    cv = cross_validate(params, m, folds=5, prior=prior)
    return {"poses": int(q.shape[0]), "unidentifiable": len(cal.unidentifiable),
            "residual_rms_um": 1e6 * cal.residual_rms,
            "vertex_before_max_um": 1e6 * float(before.max()),
            "vertex_after_max_um": 1e6 * float(after.max()),
            "vertex_after_predicted_max_um": 1e6 * float(pred.max()),
            "cv_before_rms_um": 1e6 * float(np.sqrt(np.mean(cv["before_m"] ** 2))),
            "cv_after_rms_um": 1e6 * float(np.sqrt(np.mean(cv["after_m"] ** 2)))}


def figures() -> dict[str, Any]:
    """The figures (module docstring)."""
    params = load_params("nsrt")
    spec = load_tolerances("nsrt_tolerances")
    rng = np.random.default_rng(SEED)
    true = true_platform(params, spec, rng)
    sel = poses.select_poses(params, POSES, seed=SEED, noise=TRACKER_POSITION)
    return {"params": params.name, "seed": SEED,
            "tracker_position_um": 1e6 * TRACKER_POSITION,
            "tracker_angle_urad": 1e6 * TRACKER_ANGLE,
            "selection": {"index": sel.index, "random_index": sel.random_index},
            "selected": _case(params, true, sel.pose, rng),
            "selected_prior": _case(params, true, sel.pose, rng, spec),
            "corners": _case(params, true, poses.workspace_corners(params), rng),
            "corners_prior": _case(params, true, poses.workspace_corners(params), rng, spec)}


def main(argv: list[str] | None = None) -> int:
    """Write the figures' JSON (``argv[0]``, default :data:`DEFAULT_OUT`)."""
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else DEFAULT_OUT
    result_io.write_json(out, figures())
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
