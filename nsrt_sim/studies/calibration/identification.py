"""Identification of the joint centres and homing offsets from measured poses
(weighted nonlinear least squares; docs/calibration.md).

The residuals are those of :mod:`nsrt_sim.studies.calibration.model`, whitened per pose by
the measurement noise: at pose k the six residuals are correlated through the pose noise,
``Sigma_k = J_k C_k J_k^T + diag(sigma_q^2)`` (J_k the platform Jacobian, columns dp and
the small rotation in B; C_k the pose noise, roll-pitch-yaw carried to the rotation by
:func:`nsrt_sim.studies.calibration.model.rpy_jacobian`), and ``L_k^-1 r_k`` with
``Sigma_k = L_k L_k^T`` is what is minimised (the effective-variance approximation of
errors in the poses). Without noise columns the residuals are weighted equally (m) and the
covariance is scaled by the residual variance.

Identifiability: the singular values of the whitened Jacobian at the start. A combination
of parameters (a right singular vector) is *unidentifiable* when its singular value is below
:data:`RCOND` of the largest, or, with a known noise, when its predicted standard error
exceeds ``max_standard_error``. Without a prior those combinations are held at the starting
values (the solve runs on the identifiable subspace); with a prior (maximum a posteriori,
the tolerance spec's joint sigmas, and its repeatable leg-length and homing sigmas
together for the offsets) the prior determines them. Either way they
are listed in :attr:`Calibration.unidentifiable`, never silently absorbed.

Frames: in pose mode the identified base joints are in the frame the poses are given in,
the platform joints in the platform frame the poses define; in target mode
(:mod:`nsrt_sim.studies.calibration.targets`) in the base targets' datum and the platform
targets' frame, with the tracker registration identified beside them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from nsrt_sim.kinematics import fk
from nsrt_sim.kinematics.rotations import matrix_to_rpy, rpy_to_matrix
from nsrt_sim.params import PlatformParams, home_condition
from nsrt_sim.params.tolerances import ToleranceSpec
from nsrt_sim.studies.calibration import model, targets
from nsrt_sim.studies.calibration.measurements import Measurements

#: A parameter combination whose singular value is below this fraction of the largest is
#: unidentifiable: at 1e-9 it is round-off of an exactly singular Jacobian (the 42 columns
#: are all in metres, of order 1, so the scale is shared).
RCOND = 1e-9
#: Default largest standard error (m) of an identified combination when the noise is
#: known: a combination the data determine no better than 1 mm, the accuracy a drawing or
#: a survey of the joints already gives, is not identified by them.
MAX_STANDARD_ERROR = 1e-3
#: least_squares tolerances: the steps stop changing x at ~1e-15 relative (5e-15 m on
#: joints ~1 m from the origin), which the 1e-9 m recovery test needs with margin.
LSQ_TOL = 1e-15
#: Residual evaluations before the solve is refused as not converged (noise-free NSRT
#: data with millimetre joint errors converge in 10-30).
MAX_NFEV = 200
#: Terms written per combination (the largest coefficients).
MAX_TERMS = 6
#: Encoders: the controller's length (compensated for the passive rotation) or the length
#: from the motor angle alone (:func:`nsrt_sim.studies.calibration.model.motor_length_correction`).
ENCODERS = ("controller", "motor")
#: Largest condition of J_p at a measured pose (the loader's home limit).
MAX_POSE_CONDITION = 1e8
#: m: the largest gap allowed between a pose's indicated leg length and the nominal set's
#: length at its measured pose before the identification starts. The least squares starts
#: from the nominal set and takes the joints to be within centimetres of it; a gap of a
#: decimetre is not a joint error but a unit (mm for m, deg for rad), a file of another
#: platform or a column in the wrong place.
MAX_START_GAP = 0.1


class CalibrationError(ValueError):
    """Measurements that cannot calibrate the given parameter set (one line)."""


@dataclass(frozen=True)
class Calibration:
    """An identified parameter vector with its uncertainty.

    Attributes
    ----------
    names : (42,) str, :func:`nsrt_sim.studies.calibration.model.parameter_names`
    x0 : (42,) m, the starting (nominal) values
    x : (42,) m, the identified values
    standard_error : (42,) m, square roots of the covariance's diagonal
    covariance : (42, 42) m^2
    residuals : (K, r) m, residuals at the solution: pose mode the six loop-closure
        residuals (r = 6), target mode the platform targets' (r = 3T, x y z per target)
    normalized_residuals : (K, r), whitened residuals divided by the noise scale (1 with a
        known noise, the RMS of the whitened residuals without)
    residual_rms : float, m, RMS of ``residuals``
    outliers : (n,) int, poses (row indices) with a normalized residual beyond
        ``outlier_sigma``
    outlier_sigma : float, the multiple of sigma used
    singular_values : (42,) (48 in target mode, the registration's rotation columns per
        rad, i.e. as a length of 1 m) of the whitened Jacobian at the start (unit of
        1/noise, or 1 for unit weights), descending
    unidentifiable : tuple of str, the combinations held at the start (no prior) or left to
        the prior, each as ``coefficient*name + ...`` (a unit vector)
    noise_known : bool, the covariance uses the given noise (True) or the residual
        variance (False)
    prior : bool, maximum a posteriori with the tolerance spec
    encoder : str, one of :data:`ENCODERS`
    params : PlatformParams, the calibrated set (:func:`model.apply` of ``x``)
    nfev : int, residual evaluations of the solver
    registration : (6,) or None, target mode: tracker-to-base rotation vector (rad) and
        translation (m) (:mod:`nsrt_sim.studies.calibration.targets`)
    registration_standard_error : (6,) rad and m, or None
    """

    names: tuple[str, ...]
    x0: np.ndarray
    x: np.ndarray
    standard_error: np.ndarray
    covariance: np.ndarray
    residuals: np.ndarray
    normalized_residuals: np.ndarray
    residual_rms: float
    outliers: np.ndarray
    outlier_sigma: float
    singular_values: np.ndarray
    unidentifiable: tuple[str, ...]
    noise_known: bool
    prior: bool
    encoder: str
    params: PlatformParams
    nfev: int
    registration: np.ndarray | None = None
    registration_standard_error: np.ndarray | None = None


def describe_combination(v: np.ndarray, names: tuple[str, ...] | None = None,
                         threshold: float = 0.05) -> str:
    """A unit parameter combination as text: ``0.707*base_joint_1_z_m - 0.707*...``.

    Parameters
    ----------
    v : (42,) coefficients
    names : parameter names (default :func:`model.parameter_names`)
    threshold : smallest |coefficient| written (the largest is always written)
    """
    names = model.parameter_names() if names is None else names
    v = np.asarray(v, float)
    v = v * np.sign(v[np.argmax(np.abs(v))])  # largest coefficient positive
    order = [j for j in np.argsort(-np.abs(v)) if abs(v[j]) >= threshold] or [
        int(np.argmax(np.abs(v)))]
    text = ""
    for j in order[:MAX_TERMS]:
        sign = "-" if v[j] < 0 else ("+" if text else "")
        text += f" {sign} " if text else sign
        text += f"{abs(v[j]):.3f}*{names[j]}"
    return text.strip() + (" + ..." if len(order) > MAX_TERMS else "")


def readable_basis(V: np.ndarray) -> np.ndarray:
    """Another orthonormal basis (42, d) of the span of ``V`` (42, d, orthonormal columns)
    whose vectors each concentrate on one leg's seven parameters where the span allows.

    Combinations of different legs with nearly equal singular values come out of the SVD
    mixed; this picks, one vector at a time, the unit vector of the remaining span with the
    largest share on one leg (the top singular vector of that leg's rows), then removes it
    from the span, so that each named combination reads as one leg's where it is one.
    """
    V = np.asarray(V, float)
    blocks = [np.r_[3 * i:3 * i + 3, 18 + 3 * i:21 + 3 * i, 36 + i] for i in range(6)]
    out = []
    while V.shape[1]:
        best = None
        for rows in blocks:
            _, s, wt = np.linalg.svd(V[rows], full_matrices=True)
            if best is None or s[0] > best[0]:
                best = (s[0], wt)
        wt = best[1]
        out.append(V @ wt[0])
        V = V @ wt[1:].T
    return np.stack(out, -1) if out else V


def gravity_extensions(params: PlatformParams, pose: np.ndarray,
                       elevation: np.ndarray) -> np.ndarray:
    """Spring extensions (K, 6) m of the elastic legs under gravity at the measured poses.

    The analytic static deflection (motors locked, through :func:`nsrt_sim.engines.
    elastic_function`) at each pose (x, y, z m, roll, pitch, yaw rad) and elevation (rad),
    with the nominal parameters: the true leg length is the indicated one plus the offset
    plus this extension.
    """
    from nsrt_sim import engines

    fn = engines.elastic_function("analytic", "static_deflection")
    return np.stack([np.asarray(fn(params, None if params.fixed_mount else float(e),
                                   pose=q).leg_deflection, float)
                     for q, e in zip(pose, elevation, strict=True)])


def check_poses(params: PlatformParams, m: Measurements) -> None:
    """CalibrationError for a measured pose at which the nominal platform is singular."""
    b, a = np.asarray(params.base_joints), np.asarray(params.platform_joints)
    p, R = measured_poses(m)
    for k in range(m.n_poses):
        cond = home_condition(b, a, p[k], R[k])
        if not cond <= MAX_POSE_CONDITION:
            raise CalibrationError(f"{m.source or 'measurements'}: pose {k + 1} is singular "
                                   f"(condition of J_p {cond:.3g} above "
                                   f"{MAX_POSE_CONDITION:.0e}): the leg lengths do not "
                                   "determine it")
    gap = np.abs(m.indicated + np.asarray(params.leg_length_offset)
                 - fk.leg_lengths(b, a, p, R))
    if not np.all(gap <= MAX_START_GAP):
        k, leg = np.unravel_index(int(np.argmax(np.where(np.isfinite(gap), gap, np.inf))),
                                  gap.shape)
        raise CalibrationError(f"{m.source or 'measurements'}: pose {k + 1}: indicated "
                               f"leg_length_{leg + 1}_m is {gap[k, leg]:.3g} m from the "
                               f"nominal set's length at the measured pose (more than "
                               f"{MAX_START_GAP:g} m): are the lengths in m and the angles "
                               "in rad, and the file of this parameter set?")


def corrections(params: PlatformParams, m: Measurements, encoder: str = "controller"
                ) -> np.ndarray:
    """The known length terms (K, 6) m added to the indicated lengths with ``params``'
    joints: the gravity extension (with ``[stiffness]`` and an elevation column,
    :func:`gravity_extensions`) and, for ``encoder="motor"``, the passive-rotation term
    (:func:`nsrt_sim.studies.calibration.model.motor_length_correction`)."""
    p, R = measured_poses(m)
    c = np.zeros((m.n_poses, 6))
    if m.elevation is not None and params.stiffness is not None:
        c = gravity_extensions(params, np.hstack([p, matrix_to_rpy(R)]), m.elevation)
    if encoder == "motor":
        c = c + model.motor_length_correction(params, model.vector(params), p, R)
    return c


def _whitening(x0: np.ndarray, m: Measurements, p: np.ndarray, R: np.ndarray,
               noise: float | None) -> tuple[np.ndarray, bool]:
    """(K, 6, 6) matrices L_k^-1 and whether the noise is known (module docstring)."""
    k = m.n_poses
    if m.sigma_pose is None and m.sigma_indicated is None:
        if noise is None:
            return np.broadcast_to(np.eye(6), (k, 6, 6)).copy(), False
        return np.broadcast_to(np.eye(6) / noise, (k, 6, 6)).copy(), True
    J = model.leg_pose_jacobian(x0, p, R)  # (K, 6, 6): dp, dtheta_B
    cov = np.zeros((k, 6, 6))
    if m.sigma_pose is not None:
        C = np.zeros((k, 6, 6))
        C[:, :3, :3] = np.einsum("kj,jl->kjl", m.sigma_pose[:, :3] ** 2, np.eye(3))
        E = model.rpy_jacobian(m.pose[:, 3:])
        C[:, 3:, 3:] = np.einsum("kij,kj,klj->kil", E, m.sigma_pose[:, 3:] ** 2, E)
        cov += J @ C @ np.swapaxes(J, 1, 2)
    if m.sigma_indicated is not None:
        cov += np.einsum("ki,ij->kij", m.sigma_indicated ** 2, np.eye(6))
    try:
        L = np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:
        raise CalibrationError(f"{m.source or 'measurements'}: the noise columns leave a "
                               "pose's leg residuals without variance (give sigma for the "
                               "pose or the leg lengths)") from None
    return np.linalg.inv(L), True


def _prior_sigma(spec: ToleranceSpec) -> np.ndarray:
    """(42,) m prior standard deviations from the spec (inf where it has no source): the
    joint sigmas, and for the offsets the repeatable leg-length and homing sigmas together
    (the identified offset holds both)."""
    sig = np.full(model.N_PARAMETERS, np.inf)
    for source, sl in (("base_joint", slice(0, 18)), ("platform_joint", slice(18, 36))):
        if source in spec.sources:
            sig[sl] = spec.sources[source].std
    sd = [spec.sources[k].std for k in ("leg_length", "homing") if k in spec.sources]
    if sd:
        sig[36:42] = float(np.sqrt(sum(s * s for s in sd)))
    if not np.any(np.isfinite(sig)):
        raise CalibrationError(f"{spec.source}: the tolerance spec has none of base_joint, "
                               "platform_joint, homing, leg_length: no prior for the "
                               "calibration")
    return sig


@dataclass(frozen=True)
class _Problem:
    """The whitened pose-mode problem over x (42,)."""

    n = model.N_PARAMETERS
    params: PlatformParams
    p: np.ndarray
    R: np.ndarray
    indicated: np.ndarray
    W: np.ndarray  # (K, 6, 6)
    fixed_correction: np.ndarray  # (K, 6) m
    motor: bool

    def residuals(self, x: np.ndarray) -> np.ndarray:
        c = self.fixed_correction
        if self.motor:
            c = c + model.motor_length_correction(self.params, x, self.p, self.R)
        return model.pose_residuals(x, self.p, self.R, self.indicated, c)

    def whitened(self, x: np.ndarray) -> np.ndarray:
        return np.einsum("kij,kj->ki", self.W, self.residuals(x)).ravel()

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        J = model.pose_jacobian(x, self.p, self.R)
        return np.einsum("kij,kjn->kin", self.W, J).reshape(-1, model.N_PARAMETERS)

    def whitened_per_pose(self, x: np.ndarray) -> np.ndarray:
        return self.whitened(x).reshape(self.p.shape[0], 6)


def measured_poses(m: Measurements) -> tuple[np.ndarray, np.ndarray]:
    """The measured poses (K, 3) m in B, (K, 3, 3): the pose columns, or in target mode the
    rigid fits of the targets registered by the base targets' fit."""
    if m.target_mode:
        return targets.measured_poses(m.targets, m.setup, targets.initial_registration(m.setup))
    return m.pose[:, :3], rpy_to_matrix(m.pose[:, 3:])


def _problem(params: PlatformParams, m: Measurements, encoder: str,
             noise: float | None) -> tuple[_Problem | targets.TargetProblem, np.ndarray, bool]:
    """The whitened problem, its starting vector (42 or 48) and whether the noise is known."""
    if encoder not in ENCODERS:
        raise ValueError(f"encoder must be one of {ENCODERS}, got {encoder!r}")
    if noise is not None and not (isinstance(noise, (int, float)) and 0 < noise < np.inf):
        raise ValueError(f"noise must be a length > 0 m or None, got {noise!r}")
    if encoder == "motor" and params.drive is None:
        raise CalibrationError(f"--encoder motor: parameter set {params.name} has no "
                               "[drive] table (the screw lead)")
    check_poses(params, m)
    x0 = model.vector(params)
    p, R = measured_poses(m)
    corr = np.zeros((m.n_poses, 6))
    if m.elevation is not None and params.stiffness is not None:
        corr = gravity_extensions(params, np.hstack([p, matrix_to_rpy(R)]), m.elevation)
    if m.target_mode:
        if encoder == "motor":  # fixed at the nominal joints and the targets' poses
            corr = corr + model.motor_length_correction(params, x0, p, R)
        try:
            return targets.target_problem(x0, m.indicated + corr, m.targets, m.setup,
                                          m.sigma_targets, m.sigma_indicated, noise)
        except np.linalg.LinAlgError:
            raise CalibrationError(f"{m.source or 'measurements'}: the noise columns leave "
                                   "a pose's target residuals without variance") from None
        except ValueError as e:
            raise CalibrationError(str(e)) from None
    W, known = _whitening(x0, m, p, R, noise)
    return _Problem(params, p, R, m.indicated, W, corr, encoder == "motor"), x0, known


def _unidentifiable(V: np.ndarray, sv: np.ndarray, known: bool,
                    max_se: float) -> np.ndarray:
    """Boolean (42,): the singular directions not identified (module docstring)."""
    bad = sv < RCOND * sv[0]
    if known:
        with np.errstate(divide="ignore"):
            bad |= 1.0 / sv > max_se
    return bad


def _solve(prob: _Problem | targets.TargetProblem, x0: np.ndarray, basis: np.ndarray,
           prior_sigma: np.ndarray | None) -> tuple[np.ndarray, int]:
    """Least squares over ``x = x0 + basis z`` (basis (n, d)), plus the prior's residuals
    ``(x - x0) / sigma`` when given (0 where sigma is inf)."""
    def fun(z: np.ndarray) -> np.ndarray:
        x = x0 + basis @ z
        r = prob.whitened(x)
        return r if prior_sigma is None else np.concatenate([r, (x - x0) / prior_sigma])

    def jac(z: np.ndarray) -> np.ndarray:
        J = prob.jacobian(x0 + basis @ z) @ basis
        return J if prior_sigma is None else np.vstack([J, basis / prior_sigma[:, None]])

    sol = least_squares(fun, np.zeros(basis.shape[1]), jac=jac, method="lm",
                        xtol=LSQ_TOL, ftol=LSQ_TOL, gtol=LSQ_TOL, max_nfev=MAX_NFEV)
    if sol.status == 0:
        raise CalibrationError(f"the least squares did not converge in {MAX_NFEV} "
                               "evaluations: are the measurements of this parameter set "
                               "(the joints within centimetres of the nominal ones)?")
    return x0 + basis @ sol.x, int(sol.nfev)


def identify(params: PlatformParams, measurements: Measurements, *,
             prior: ToleranceSpec | None = None, outlier_sigma: float = 3.0,
             encoder: str = "controller", noise: float | None = None,
             max_standard_error: float = MAX_STANDARD_ERROR) -> Calibration:
    """Identify the 42 parameters from measured poses (module docstring).

    Parameters
    ----------
    params : PlatformParams, the nominal set (the starting values; its axes, stroke and
        the rest are kept in the calibrated set)
    measurements : Measurements, pose or target mode
    prior : ToleranceSpec or None, maximum a posteriori with its ``base_joint``,
        ``platform_joint`` and ``homing`` standard deviations about the nominal values
        (needs a known noise)
    outlier_sigma : poses with a normalized residual beyond this multiple of sigma are
        flagged in :attr:`Calibration.outliers` (not removed)
    encoder : "controller" (indicated lengths compensated for the passive rotation) or
        "motor" (lengths from the motor angle alone; needs ``[drive]``)
    noise : m or None, the standard deviation of every leg residual (pose mode) or target
        coordinate (target mode) when the file has no noise columns (None: equal weights,
        covariance from the residual variance)
    max_standard_error : m, a combination with a larger predicted standard error (known
        noise only) is unidentifiable

    Returns
    -------
    Calibration

    Raises
    ------
    CalibrationError
        A singular measured pose, noise columns without variance, a prior without a
        known noise, no identifiable combination.
    """
    if not (isinstance(outlier_sigma, (int, float)) and outlier_sigma > 0):
        raise ValueError(f"outlier_sigma must be > 0, got {outlier_sigma!r}")
    prob, z0, known = _problem(params, measurements, encoder, noise)
    n = z0.size
    _, sv, Vt = np.linalg.svd(prob.jacobian(z0), full_matrices=False)
    bad = _unidentifiable(Vt.T, sv, known, max_standard_error)
    names = model.parameter_names() + (targets.REGISTRATION_NAMES if n > 42 else ())
    combos = tuple(describe_combination(v, names) for v in readable_basis(Vt[bad].T).T)
    if prior is not None:
        if not known:
            raise CalibrationError("a prior needs a known measurement noise: give sigma_ "
                                   "columns in the measurement file or a noise")
        ps = np.concatenate([_prior_sigma(prior), np.full(n - 42, np.inf)])
        z, nfev = _solve(prob, z0, np.eye(n), ps)
        J = prob.jacobian(z)
        cov = np.linalg.inv(J.T @ J + np.diag(1.0 / ps ** 2))
    else:
        if np.all(bad):
            raise CalibrationError("the measurements identify no parameter combination")
        basis = Vt[~bad].T
        z, nfev = _solve(prob, z0, basis, None)
        Jb = prob.jacobian(z) @ basis
        cov = basis @ np.linalg.inv(Jb.T @ Jb) @ basis.T
    white = prob.whitened(z)
    dof = white.size - (n if prior is not None else int(np.sum(~bad)))
    scale = 1.0 if known else float(np.sqrt(np.sum(white ** 2) / max(dof, 1)))
    if not known:
        cov = cov * scale ** 2
    res = prob.residuals(z)
    per_pose = prob.whitened_per_pose(z)
    normalized = per_pose / scale if scale > 0 else per_pose
    outliers = np.flatnonzero(np.any(np.abs(normalized) > outlier_sigma, axis=1))
    se = np.sqrt(np.clip(np.diag(cov), 0, None))
    x = z[:42]
    return Calibration(
        names=names[:42], x0=z0[:42], x=x, standard_error=se[:42], covariance=cov[:42, :42],
        residuals=res, normalized_residuals=normalized,
        residual_rms=float(np.sqrt(np.mean(res ** 2))), outliers=outliers,
        outlier_sigma=float(outlier_sigma), singular_values=sv, unidentifiable=combos,
        noise_known=known, prior=prior is not None, encoder=encoder,
        params=model.apply(params, x), nfev=nfev,
        registration=z[42:] if n > 42 else None,
        registration_standard_error=se[42:] if n > 42 else None)
