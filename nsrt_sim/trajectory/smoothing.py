"""Derivatives of measured time series: exact interpolation, or a smoothing fit (pure numpy).

Measured poses and mount logs carry noise, and an interpolating spline turns it into
acceleration: white noise of RMS sigma sampled every dt gives second derivatives of order
sigma / dt^2 (1 um at 100 Hz: 1e-2 m/s^2, against the default motion's ~0.1 m/s^2). So a
file's columns are fitted by one of:

- ``interpolate`` (default, for clean files): the quintic interpolating spline with
  not-a-knot ends (``scipy.interpolate.make_interp_spline``, k = 5);
- ``noise`` level sigma: the smoothing quintic spline whose residual RMS is sigma
  (``scipy.interpolate.make_splrep`` with ``s = N sigma^2``; FITPACK meets it to ~1 %);
- ``cutoff`` frequency f_c (Hz): the cubic smoothing spline
  ``min sum (y_i - f(t_i))^2 + lam int f''(t)^2 dt`` (``make_smoothing_spline``) with
  ``lam = 1 / (dt (2 pi f_c)^4)``, dt the mean sample interval. For uniform samples and
  frequencies well below the Nyquist frequency it acts as the zero-phase low-pass
  ``H(f) = 1 / (1 + (f / f_c)^4)``: the continuous form of the objective,
  ``(1/dt) int (y - f)^2 + lam int f''^2``, is minimised in Fourier space by
  ``F = Y / (1 + lam dt (2 pi f)^4)``, so ``H(f_c) = 1/2``.

:func:`noise_share` estimates, for an unsmoothed column, how much of its sampled second
differences is noise; :func:`from_csv <nsrt_sim.trajectory.from_csv>` warns with
:class:`NoiseWarning` above :data:`NOISE_WARN_SHARE`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

#: Warn when the noise is this share (RMS) of a column's sampled second differences or more.
#: A clean sinusoid of angular frequency w has ``sqrt(6/70) (w dt)^2``, below 5 % while it
#: has more than 15 samples per period (coarser clean files may warn).
NOISE_WARN_SHARE = 0.05
#: Noise below this multiple of the values' double round-off (eps max|y|) is not noise: a
#: file written with 17 significant digits has that much, and a ramp has no curvature to
#: compare it with.
NOISE_FLOOR_EPS = 1e3
#: Fewest samples a quintic spline accepts.
MIN_SAMPLES = 6


class NoiseWarning(UserWarning):
    """The derivatives of an unsmoothed measured column look noise-dominated."""


@dataclass(frozen=True)
class ColumnFit:
    """A fitted column at the requested times.

    Attributes
    ----------
    value, rate, acc : (M,) the fit and its first two time derivatives (column unit, /s,
        /s^2)
    residual_rms : float, RMS of (sample - fit) at the file's samples (column unit); 0 for
        interpolation
    method : str, "interpolate", "noise" or "cutoff"
    """

    value: np.ndarray
    rate: np.ndarray
    acc: np.ndarray
    residual_rms: float
    method: str


def cutoff_lambda(t: np.ndarray, cutoff_hz: float) -> float:
    """Smoothing-spline weight ``lam = 1 / (dt (2 pi f_c)^4)`` for a cut-off f_c (Hz).

    ``dt`` is the mean sample interval of ``t`` (s); unit s^3 for a dimensionless column.
    """
    dt = (t[-1] - t[0]) / (t.size - 1)
    return 1.0 / (dt * (2.0 * math.pi * cutoff_hz) ** 4)


def fit_column(t: np.ndarray, y: np.ndarray, ts: np.ndarray, *, noise_rms: float | None = None,
               cutoff_hz: float | None = None) -> ColumnFit:
    """Fit one column y(t) and evaluate it and its derivatives at ``ts``.

    Parameters
    ----------
    t : (N,) s, strictly increasing, N >= 6
    y : (N,) samples
    ts : (M,) s, within [t[0], t[-1]]
    noise_rms : float or None, the residual RMS of a smoothing quintic spline (column unit)
    cutoff_hz : float or None, the cut-off of the cubic smoothing spline (Hz, > 0)

    At most one of ``noise_rms`` and ``cutoff_hz``; neither (or ``noise_rms = 0``):
    interpolation.
    """
    from scipy.interpolate import make_interp_spline, make_smoothing_spline, make_splrep

    if noise_rms is not None and cutoff_hz is not None:
        raise ValueError("give a noise level or a cut-off frequency, not both")
    if cutoff_hz is not None:
        sp = make_smoothing_spline(t, y, lam=cutoff_lambda(t, cutoff_hz))
        method = "cutoff"
    elif noise_rms:
        # FITPACK's knot search sometimes stops ~1 % off the requested residual and warns
        # ("theoretically impossible result"); the fit is still a valid smoothing spline.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            sp = make_splrep(t, y, k=5, s=t.size * noise_rms**2)
        method = "noise"
    else:
        sp = make_interp_spline(t, y, k=5)
        method = "interpolate"
    res = 0.0 if method == "interpolate" else float(np.sqrt(np.mean((y - sp(t)) ** 2)))
    return ColumnFit(sp(ts), sp(ts, 1), sp(ts, 2), res, method)


def noise_share(y: np.ndarray) -> tuple[float, float]:
    """Estimated noise RMS of a sampled column and its share of the second differences.

    White noise of RMS sigma gives fourth differences of RMS ``sqrt(70) sigma`` (the sum of
    the squared binomial weights 1, 4, 6, 4, 1) and second differences of RMS
    ``sqrt(6) sigma``; a smooth signal's fourth differences are ``dt^2`` smaller than its
    second. So ``sigma ~ rms(d4) / sqrt(70)`` (an upper bound when the signal is not
    smooth) and the share is ``sqrt(6) sigma / rms(d2)``, in 0..1.

    Returns
    -------
    (sigma, share) : (column unit, 1); (0, 0) for fewer than 5 samples, a flat column, or
    noise below :data:`NOISE_FLOOR_EPS` times the round-off of the values.
    """
    y = np.asarray(y, dtype=float)
    if y.size < 5:
        return 0.0, 0.0
    d2 = np.diff(y, 2)
    d4 = np.diff(y, 4)
    sigma = float(np.sqrt(np.mean(d4**2)) / math.sqrt(70.0))
    floor = NOISE_FLOOR_EPS * np.finfo(float).eps * float(np.abs(y).max())
    r2 = float(np.sqrt(np.mean(d2**2)))
    if sigma <= floor or r2 == 0.0:
        return 0.0, 0.0
    return sigma, min(math.sqrt(6.0) * sigma / r2, 1.0)
