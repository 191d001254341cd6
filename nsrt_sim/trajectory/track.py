"""Sky tracks: the dish follows an ICRS source from the site, the platform the look-up table.

:func:`track` turns :func:`nsrt_sim.trajectory.sky.altaz_track` (astropy ICRS -> AltAz, offline)
into a checked :class:`~.motion.Motion`: mount angles E = elevation, A = -(astronomical azimuth)
(docs/physics-notes.md section 1), platform on the focus-correction look-up table
(:mod:`nsrt_sim.trajectory.focus`). A track outside the mount limits raises
:class:`~.motion.MotionError` naming the time (s and UTC), the quantity, its value and the limit.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from nsrt_sim.trajectory import sky
from nsrt_sim.trajectory.sky import parse_start

from ..params import ElevationMount, PlatformParams
from .constructors import on_table
from .motion import Motion, MotionError, check_motion


def track(params: PlatformParams, ra: float, dec: float, start: object, duration: float,
          sample_rate: float | None = None, *, refraction: object = None,
          platform: Motion | None = None, name: str | None = None) -> Motion:
    """Track an ICRS source from the parameter set's site; platform on the look-up table.

    The dish follows the source (:func:`nsrt_sim.trajectory.sky.altaz_track`: astropy ICRS -> AltAz,
    offline, refraction off unless given) with the mount angles

        E = elevation,   A = -(astronomical azimuth, from north through east), unwrapped,

    since A turns the mount about world +Z and the world frame is east-north-up
    (docs/physics-notes.md section 1); their rates and accelerations are analytic. The
    platform sits on the focus-correction look-up table p(E, A) (:mod:`nsrt_sim.trajectory.focus`,
    chain-rule derivatives), orientation at home, or, with ``platform``, that motion's
    offset from home added on top.

    Parameters
    ----------
    params : PlatformParams, an elevation mount with a ``[site]``
    ra, dec : float, rad, ICRS right ascension and declination
    start : ISO 8601 string (UTC unless it carries an offset), timezone-aware datetime or
        astropy Time: the time of the first sample
    duration : float, s, > 0
    sample_rate : float, Hz; default the default motion's. Samples ``k / sample_rate``,
        k = 0 .. duration sample_rate, which must be a whole number >= 1 (within 1e-9 of
        it): the track ends exactly at ``duration`` (a duration between two samples is
        refused, never run past)
    refraction : nsrt_sim.trajectory.sky.Refraction or None (no refraction)
    platform : Motion or None; a platform motion at the same sample times whose
        ``position - home``, velocity and acceleration add to the look-up table's and whose
        rotation and angular rates are used (its base angles are ignored)
    name : str, default ``track RA .. deg, Dec .. deg from START``

    Returns
    -------
    Motion
        ``meta`` holds the sky track's provenance (IERS table, span, expected precision in
        arcsec, degraded flag, site, refraction, start in UTC).

    Raises
    ------
    MotionError
        For a fixed mount or no ``[site]``, bad arguments, or a track outside the mount
        limits: the message names the time (s and UTC), the quantity, its value and the
        limit; for the azimuth near the zenith it names the keyhole and the source's least
        zenith distance. Nothing is clipped.
    """
    sr = _check_track(params, duration, sample_rate)
    t = np.arange(_intervals(duration, sr) + 1) / sr
    try:
        st = sky.altaz_track(params.site, ra, dec, start, t, refraction=refraction)
    except sky.SkyError as e:
        raise MotionError(f"track: {e}") from None
    label = name or (f"track RA {np.degrees(float(ra)):.6g} deg, Dec "
                     f"{np.degrees(float(dec)):.6g} deg from {st.meta['start_utc']} UTC")
    azimuth = tuple(sky.mount_azimuth(x) for x in (st.azimuth, st.azimuth_rate,
                                                    st.azimuth_acc))
    _check_track_limits(params.mount, st, label)
    mo = on_table(params, t, (st.elevation, st.elevation_rate, st.elevation_acc), azimuth,
                  label, {"sky_track": st.meta})
    if platform is not None:
        mo = _with_platform(params, mo, platform, sr)
    return check_motion(params, mo)


def _check_track(params: PlatformParams, duration: float, sample_rate: float | None) -> float:
    """The track's sample rate (Hz, the default motion's by default); :class:`MotionError`
    for a fixed mount, no ``[site]``, or a duration or sample rate that is not > 0."""
    if params.fixed_mount:
        raise MotionError(f"track: parameter set {params.name} has a fixed mount")
    if params.site is None:
        raise MotionError(f"track: parameter set {params.name} ({params.source}) has no "
                          "[site] table (latitude_deg, longitude_deg, height_m)")
    sr = params.default_motion.sample_rate if sample_rate is None else sample_rate
    if not (isinstance(duration, int | float) and np.isfinite(duration) and duration > 0):
        raise MotionError(f"track: duration must be > 0 s, got {duration!r}")
    if not (isinstance(sr, int | float) and np.isfinite(sr) and sr > 0):
        raise MotionError(f"track: sample_rate must be > 0 Hz, got {sr!r}")
    return sr


def _with_platform(params: PlatformParams, mo: Motion, platform: Motion, sr: float) -> Motion:
    """The track ``mo`` with the platform motion ``platform`` on top: its offset from home,
    velocity and acceleration added to the table's, its rotation and angular rates used
    (``sr`` the sample rate, Hz, named in the error)."""
    if not isinstance(platform, Motion):
        raise MotionError(f"track: platform must be a Motion, got {type(platform).__name__}")
    t, n = mo.t, len(mo)
    if len(platform) != n or np.abs(platform.t - t).max() > 1e-9:
        raise MotionError(f"track: platform motion {platform.name!r} must have the "
                          f"track's {n} sample times (0 .. {t[-1]:.6g} s every "
                          f"{1 / sr:.6g} s)")
    return dataclasses.replace(
        mo, position=mo.position + platform.position - params.home_position,
        velocity=mo.velocity + platform.velocity,
        acceleration=mo.acceleration + platform.acceleration, rotation=platform.rotation,
        angular_velocity=platform.angular_velocity,
        angular_acceleration=platform.angular_acceleration)


#: Relative slack of "duration is a whole number of sample intervals" (round-off of the
#: product of two decimal inputs, e.g. 0.3 s x 10 Hz = 3.0000000000000004).
GRID_TOL = 1e-9


def _intervals(duration: float, sample_rate: float) -> int:
    """The number of sample intervals of a track that ends exactly at ``duration`` (s);
    MotionError if ``duration * sample_rate`` is not a whole number >= 1."""
    x = duration * sample_rate
    k = int(round(x))
    if k < 1 or abs(x - k) > GRID_TOL * max(1.0, x):
        raise MotionError(f"track: duration {duration:g} s is not a whole number of sample "
                          f"intervals (1 / {sample_rate:g} Hz = {1 / sample_rate:g} s), so the "
                          f"samples would not end at it; give a duration that is a multiple "
                          f"of {1 / sample_rate:g} s or another sample rate")
    return k


def _check_track_limits(m: ElevationMount, st: object, label: str) -> None:
    """MotionError naming time (s, UTC), quantity, value and limit of a track's first
    excursion beyond the mount limits; a keyhole hint for the azimuth."""
    from astropy.time import TimeDelta

    t = st.t
    tol = 1e-9
    checks = [
        ("elevation", st.elevation < m.elevation_min - tol, st.elevation, m.elevation_min,
         "deg", "minimum"),
        ("elevation", st.elevation > m.elevation_max + tol, st.elevation, m.elevation_max,
         "deg", "maximum"),
        ("elevation rate", np.abs(st.elevation_rate) > m.elevation_rate_max * (1 + tol),
         st.elevation_rate, m.elevation_rate_max, "deg/s", "limit"),
        ("elevation acceleration", np.abs(st.elevation_acc) > m.elevation_acc_max * (1 + tol),
         st.elevation_acc, m.elevation_acc_max, "deg/s^2", "limit"),
        ("azimuth rate", np.abs(st.azimuth_rate) > m.azimuth_rate_max * (1 + tol),
         -st.azimuth_rate, m.azimuth_rate_max, "deg/s", "limit"),
        ("azimuth acceleration", np.abs(st.azimuth_acc) > m.azimuth_acc_max * (1 + tol),
         -st.azimuth_acc, m.azimuth_acc_max, "deg/s^2", "limit"),
    ]
    for what, bad, val, lim, unit, kind in checks:
        if not np.any(bad):
            continue
        k = int(np.argmax(bad))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # ERFA's dubious-year notes: the track warned
            when = (parse_start(st.meta["start_utc"])
                    + TimeDelta(float(t[k]), format="sec")).isot
        msg = (f"{label}: {what} {np.degrees(val[k]):.6g} {unit} at t = {t[k]:.6g} s "
               f"({when} UTC) exceeds the mount's {kind} {np.degrees(lim):.6g} {unit}")
        if what.startswith("azimuth"):
            j = int(np.argmax(st.elevation))
            msg += (f" (keyhole: the source passes {90 - np.degrees(st.elevation[j]):.3g} deg "
                    f"from the zenith at t = {t[j]:.6g} s; near the zenith the azimuth rate "
                    "grows as ~ Earth rate cos(dec) / zenith distance)")
        elif what == "elevation" and kind == "minimum":
            msg += " (the source is too low)"
        raise MotionError(msg)
