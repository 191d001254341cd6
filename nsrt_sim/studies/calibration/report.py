"""The calibration report: parameters with their standard errors, residuals, the vertex
error over the workspace corners before and after, and its k-fold cross-validation
(docs/calibration.md, "Report"); CSV and JSON files with units, and the printed table.

Vertex error *before* at a corner: the controller commands the corner with the nominal
set (indicated lengths = inverse kinematics of the nominal joints minus its offsets) and the
platform, as identified, reaches the forward kinematics of those lengths plus the
identified offsets; the vertex moves by the difference. *After*: the predicted RMS vertex
error of the calibrated set, ``sqrt(trace(A C A^T))`` with A the vertex Jacobian of the
parameters (:func:`nsrt_sim.studies.calibration.poses.vertex_jacobian`) and C the
identified covariance.

Cross-validation: the poses are split into k folds; each fold is predicted by the set
calibrated on the others (and by the nominal set): the forward kinematics of its indicated
lengths plus offsets (plus the known corrections) against the measured pose, as the vertex
displacement. Measured noise is part of both figures.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from nsrt_sim import outputs
from nsrt_sim.kinematics import fk
from nsrt_sim.kinematics.rotations import rpy_to_matrix
from nsrt_sim.params import PlatformParams
from nsrt_sim.results import io as result_io
from nsrt_sim.studies.calibration import poses, targets
from nsrt_sim.studies.calibration.identification import Calibration, corrections, identify
from nsrt_sim.studies.calibration.measurements import Measurements

#: Default number of cross-validation folds.
DEFAULT_FOLDS = 5


def _vertex(params: PlatformParams) -> np.ndarray:
    return (np.zeros(3) if params.workspace is None
            else np.asarray(params.workspace.vertex, float))


def vertex_error(commanded: PlatformParams, actual: PlatformParams,
                 corners: np.ndarray) -> np.ndarray:
    """(M, 3) m: vertex displacement at ``corners`` (M, 6) absolute poses when the set
    ``commanded`` commands them (indicated lengths = its inverse kinematics minus its
    offsets) and the platform ``actual`` (its joints and offsets) moves: the forward
    kinematics of the indicated lengths plus ``actual``'s offsets, vertex of ``commanded``'s
    ``[workspace]``."""
    R = rpy_to_matrix(corners[:, 3:])
    ind = fk.leg_lengths(commanded.base_joints, commanded.platform_joints, corners[:, :3],
                         R) - commanded.leg_length_offset
    p, Rr = fk.forward_kinematics(actual.base_joints, actual.platform_joints,
                                  ind + actual.leg_length_offset, corners[:, :3], R)
    c = _vertex(commanded)
    return p + Rr @ c - (corners[:, :3] + R @ c)


def vertex_before(nominal: PlatformParams, calibrated: PlatformParams,
                  corners: np.ndarray) -> np.ndarray:
    """(M, 3) m: vertex displacement at ``corners`` (M, 6) of the platform as identified,
    commanded with the nominal set (module docstring): :func:`vertex_error`."""
    return vertex_error(nominal, calibrated, corners)


def predict_poses(params: PlatformParams, m: Measurements, encoder: str,
                  registration: np.ndarray | None = None) -> np.ndarray:
    """(K, 3) m: vertex of the forward kinematics of the measured indicated lengths (with
    ``params``' offsets and the known corrections) minus the measured vertex (target mode:
    of the targets' rigid fit with ``registration``, default the base targets' fit)."""
    if m.target_mode:
        reg = (targets.initial_registration(m.setup) if registration is None
               else registration)
        pm, Rm = targets.measured_poses(m.targets, m.setup, reg)
    else:
        pm, Rm = m.pose[:, :3], rpy_to_matrix(m.pose[:, 3:])
    lengths = m.indicated + params.leg_length_offset + corrections(params, m, encoder)
    p, R = fk.forward_kinematics(params.base_joints, params.platform_joints, lengths, pm, Rm)
    c = _vertex(params)
    return p + R @ c - (pm + Rm @ c)


def cross_validate(params: PlatformParams, m: Measurements, *, folds: int = DEFAULT_FOLDS,
                   **options: Any) -> dict[str, np.ndarray]:
    """k-fold cross-validation of the vertex error at the measured poses.

    Parameters
    ----------
    params : the nominal set; m : Measurements
    folds : int, 2 <= folds <= K (fold j holds poses j, j + folds, ...)
    options : passed to :func:`identify` (``encoder``, ``prior``, ``noise``, ...)

    Returns
    -------
    dict: ``before_m`` (K,) and ``after_m`` (K,) vertex error magnitudes, m
    """
    k = m.n_poses
    if isinstance(folds, bool) or not isinstance(folds, int) or not 2 <= folds <= k:
        raise ValueError(f"folds must be an integer in 2..{k}, got {folds!r}")
    encoder = options.get("encoder", "controller")
    before = np.linalg.norm(predict_poses(params, m, encoder), axis=1)
    after = np.zeros(k)
    for j in range(folds):
        test = np.arange(j, k, folds)
        train = np.setdiff1d(np.arange(k), test)
        cal = identify(params, m.subset(train), **options)
        after[test] = np.linalg.norm(predict_poses(cal.params, m.subset(test), encoder,
                                                   cal.registration), axis=1)
    return {"before_m": before, "after_m": after}


def report(params: PlatformParams, m: Measurements, cal: Calibration, *,
           folds: int | None = DEFAULT_FOLDS, **options: Any) -> dict[str, Any]:
    """The report's numbers (JSON-able after :func:`nsrt_sim.results.io.to_jsonable`).

    Parameters
    ----------
    params : the nominal set; m : the measurements; cal : their calibration
    folds : cross-validation folds, None to skip (also skipped with fewer than 2 folds'
        worth of poses: K < 2 * 7)
    options : the :func:`identify` options of ``cal`` (for the cross-validation)
    """
    out: dict[str, Any] = {
        "parameters": {"name": list(cal.names), "nominal_m": cal.x0, "identified_m": cal.x,
                       "change_m": cal.x - cal.x0, "standard_error_m": cal.standard_error},
        "residual_rms_m": cal.residual_rms, "outliers": cal.outliers.tolist(),
        "outlier_sigma": cal.outlier_sigma, "singular_values": cal.singular_values,
        "unidentifiable": list(cal.unidentifiable), "noise_known": cal.noise_known,
        "prior": cal.prior, "encoder": cal.encoder, "poses": m.n_poses,
        "source": m.source, "solver_evaluations": cal.nfev,
        "mode": "targets" if m.target_mode else "poses",
        "gravity": ("no elevation_rad column: the poses taken as unloaded"
                    if m.elevation is None else
                    "elevation_rad given but no [stiffness] table: rigid legs, no deflection"
                    if params.stiffness is None else
                    "the gravity deflection of the elastic legs at each pose's elevation "
                    "(analytic static deflection, motors locked)"),
    }
    if cal.registration is not None:
        out["registration"] = {"name": list(targets.REGISTRATION_NAMES),
                               "value": cal.registration,
                               "standard_error": cal.registration_standard_error}
    if params.workspace is not None:
        corners = poses.workspace_corners(params)
        before = np.linalg.norm(vertex_before(params, cal.params, corners), axis=1)
        after = poses.vertex_rms(poses.vertex_jacobian(cal.params, corners), cal.covariance)
        out["corners"] = {"label": [params.workspace.corner_label(c)
                                    for c in params.workspace.corners()],
                          "before_m": before, "after_m": after}
    if folds is not None and m.n_poses >= 2 * 7 and folds <= m.n_poses:
        out["cross_validation"] = {"folds": folds,
                                   **cross_validate(params, m, folds=folds, **options)}
    return out


def _summary(a: np.ndarray) -> dict[str, float]:
    return {"rms_um": float(1e6 * np.sqrt(np.mean(a ** 2))), "max_um": float(1e6 * a.max()),
            "p95_um": float(1e6 * np.percentile(a, 95))}


def format_report(rep: dict[str, Any]) -> str:
    """The printed table: every parameter's change and standard error (um), then the
    residuals, the unidentifiable combinations, the outliers and the vertex errors."""
    par = rep["parameters"]
    lines = [f"{'parameter':<26} {'identified':>14} {'change_um':>11} {'std_err_um':>11}"]
    for j, name in enumerate(par["name"]):
        lines.append(f"{name:<26} {par['identified_m'][j]:>14.9f} "
                     f"{1e6 * par['change_m'][j]:>11.2f} "
                     f"{1e6 * par['standard_error_m'][j]:>11.2f}")
    if "registration" in rep:
        r = rep["registration"]
        for j, name in enumerate(r["name"]):
            # the last column in um, or urad for the rotation
            lines.append(f"{name:<26} {r['value'][j]:>14.9f} {'':>11} "
                         f"{1e6 * r['standard_error'][j]:>11.2f}")
    lines.append(f"poses {rep['poses']} ({rep['mode']}), residual RMS "
                 f"{1e6 * rep['residual_rms_m']:.3f} um, "
                 f"encoder {rep['encoder']}, noise "
                 + ("from the file" if rep["noise_known"] else "from the residuals")
                 + (", with the tolerance prior" if rep["prior"] else ""))
    lines.append(f"gravity: {rep['gravity']}")
    for text in rep["unidentifiable"]:
        lines.append("unidentifiable, " + ("left to the prior" if rep["prior"]
                                           else "held at the nominal value") + f": {text}")
    if rep["outliers"]:
        lines.append(f"outliers beyond {rep['outlier_sigma']:g} sigma: poses "
                     + ", ".join(str(i + 1) for i in rep["outliers"]))
    if "corners" in rep:
        b, a = _summary(rep["corners"]["before_m"]), _summary(rep["corners"]["after_m"])
        lines.append(f"vertex error over the {len(rep['corners']['label'])} workspace "
                     f"corners: before max {b['max_um']:.1f} um, after (predicted standard "
                     f"error) max {a['max_um']:.2f} um")
    if "cross_validation" in rep:
        cv = rep["cross_validation"]
        b, a = _summary(cv["before_m"]), _summary(cv["after_m"])
        lines.append(f"cross-validated ({cv['folds']} folds) vertex error at the measured "
                     f"poses: before RMS {b['rms_um']:.1f} um, after RMS {a['rms_um']:.2f} um")
    return "\n".join(lines)


def write_report(out: str | Path, rep: dict[str, Any], cal: Calibration,
                 plot: bool = True) -> list[str]:
    """calibration_parameters.csv, calibration_residuals.csv, calibration_corners.csv,
    calibration_cv.csv (when computed), calibration.json and the plots; the file names."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    par = rep["parameters"]
    outputs.write_csv_table(
        out / "calibration_parameters.csv",
        ["name", "nominal_m", "identified_m", "change_m", "standard_error_m"],
        [[n, par["nominal_m"][j], par["identified_m"][j], par["change_m"][j],
          par["standard_error_m"][j]] for j, n in enumerate(par["name"])])
    k, r = cal.residuals.shape
    outl = np.zeros(k, bool)
    outl[cal.outliers] = True
    if rep["mode"] == "targets":  # target K's x, y, z, m in B
        labels = [f"target_{t}_{ax}" for t in range(1, r // 3 + 1) for ax in "xyz"]
    else:
        labels = [f"leg_{i}" for i in range(1, 7)]
    outputs.write_csv_table(
        out / "calibration_residuals.csv",
        ["pose"] + [f"residual_{lab}_m" for lab in labels]
        + [f"normalized_{lab}" for lab in labels] + ["outlier"],
        [[j + 1, *cal.residuals[j], *cal.normalized_residuals[j], bool(outl[j])]
         for j in range(k)])
    files = ["calibration_parameters.csv", "calibration_residuals.csv"]
    if "corners" in rep:
        c = rep["corners"]
        outputs.write_csv_table(out / "calibration_corners.csv",
                                ["corner", "vertex_before_m", "vertex_after_std_m"],
                                [[lab, c["before_m"][j], c["after_m"][j]]
                                 for j, lab in enumerate(c["label"])])
        files.append("calibration_corners.csv")
    if "cross_validation" in rep:
        cv = rep["cross_validation"]
        outputs.write_csv_table(out / "calibration_cv.csv",
                                ["pose", "vertex_before_m", "vertex_after_m"],
                                [[j + 1, cv["before_m"][j], cv["after_m"][j]]
                                 for j in range(len(cv["before_m"]))])
        files.append("calibration_cv.csv")
    result_io.write_json(out / "calibration.json", rep)
    files.append("calibration.json")
    if plot:
        from nsrt_sim.studies.calibration import plots

        files += [str(p.relative_to(out)) for p in plots.all_plots(out / "plots", rep, cal)]
    return files
