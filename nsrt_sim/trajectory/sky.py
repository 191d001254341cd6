"""Tracking a sky source from the telescope site: ICRS -> AltAz with astropy, offline.

:func:`altaz_track` gives the elevation E and the astronomical azimuth (from north through
east) of an ICRS source at the site of the parameter set, with analytic first and second
time derivatives; :func:`mount_azimuth` maps it to the mount angle, ``A = -az``;
:func:`offline_iers` keeps astropy off the network, on the IERS table bundled with
``astropy-iers-data`` (times beyond it give one :class:`SkyAccuracyWarning`). The mount
angle, the derivatives and the offline tables: docs/physics-notes.md section 13.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import math
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from nsrt_sim.params import Site

#: Spacing (s) of the astropy evaluations that the derivatives are interpolated from. w(t)
#: changes on a time scale of a day, so the quintic spline's error at 10 s is ~(10/86400)^4
#: relative; the round-off of the nodes (~1e-15) enters w'' as ~1e-15 / 10^2 rad/s^2.
NODE_STEP = 10.0
#: Extra nodes before the first and after the last sample: the spline's end effects stay out
#: of the track.
NODE_PAD = 3
#: Earth rotation angle rate, rad per s of UT1 (IAU 2000: 1.00273781191135448 rev/day).
EARTH_ROTATION_RATE = 2.0 * math.pi * 1.00273781191135448 / 86400.0
#: Largest |UT1 - UTC| (s) by the definition of UTC (leap seconds keep it below 0.9 s).
UT1_UTC_BOUND = 0.9
#: Astropy's own model error of ICRS -> AltAz for a star, arcsec (IAU 2006/2000A, annual and
#: diurnal aberration, polar motion via ERFA: milliarcsecond level).
MODEL_PRECISION_ARCSEC = 0.01
_ARCSEC = math.pi / (180.0 * 3600.0)


class SkyError(ValueError):
    """A bad argument of a sky track (:func:`nsrt_sim.trajectory.track` re-raises it as a
    MotionError)."""


class SkyAccuracyWarning(UserWarning):
    """A track leaves the span of the bundled IERS table: degraded accuracy."""


@dataclass(frozen=True)
class Refraction:
    """Atmosphere for astropy's refraction model (refraction is off unless one is given).

    Attributes
    ----------
    pressure_hpa : float, hPa, at the site (> 0)
    temperature_c : float, deg C
    relative_humidity : float, 0..1
    wavelength_m : float, m; >= 1e-4 m selects astropy's radio formula
    """

    pressure_hpa: float
    temperature_c: float = 10.0
    relative_humidity: float = 0.5
    wavelength_m: float = 0.01


@dataclass(frozen=True)
class SkyTrack:
    """Elevation and astronomical azimuth of a source, with analytic derivatives.

    Attributes
    ----------
    t : (N,) s since ``meta["start_utc"]``
    elevation, elevation_rate, elevation_acc : (N,) rad, rad/s, rad/s^2
    azimuth, azimuth_rate, azimuth_acc : (N,) rad, rad/s, rad/s^2; astronomical azimuth from
        north through east, unwrapped (continuous, may leave 0..2 pi)
    meta : dict, the IERS table, its span, the expected precision, refraction, site
    """

    t: np.ndarray
    elevation: np.ndarray
    elevation_rate: np.ndarray
    elevation_acc: np.ndarray
    azimuth: np.ndarray
    azimuth_rate: np.ndarray
    azimuth_acc: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)


def mount_azimuth(azimuth: np.ndarray) -> np.ndarray:
    """The mount angle A (rad, about world +Z, east-north-up) of an astronomical azimuth.

    ``A = -azimuth``; the same sign maps the rates and accelerations (module docstring).
    """
    return -np.asarray(azimuth, dtype=float)


@contextlib.contextmanager
def offline_iers() -> Iterator[Any]:
    """Astropy with no download ever and the bundled IERS-A table; yields the table.

    Sets, for the duration of the block, ``astropy.utils.data.conf.allow_internet = False``,
    ``astropy.utils.iers.conf.auto_download = False``, ``auto_max_age = None`` and
    ``iers_degraded_accuracy = "warn"``, and the earth-orientation table to the IERS-A file
    of ``astropy-iers-data`` (``iers.IERS_A_FILE``).
    """
    from astropy.utils import data, iers

    with contextlib.ExitStack() as stack:
        stack.enter_context(data.conf.set_temp("allow_internet", False))
        stack.enter_context(iers.conf.set_temp("auto_download", False))
        stack.enter_context(iers.conf.set_temp("auto_max_age", None))
        stack.enter_context(iers.conf.set_temp("iers_degraded_accuracy", "warn"))
        table = _bundled_table()
        stack.enter_context(iers.earth_orientation_table.set(table))
        yield table


_TABLE: list[Any] = []


def _bundled_table() -> Any:
    from astropy.utils import iers

    if not _TABLE:  # read once per process: the file is ~3.5 MB of text
        _TABLE.append(iers.IERS_A.open(iers.IERS_A_FILE))
    return _TABLE[0]


def parse_start(start: object) -> Any:
    """An astropy Time (UTC) from an ISO 8601 string, an aware datetime or a Time.

    A string without a UTC offset is UTC; a datetime must be timezone-aware.

    Raises
    ------
    SkyError naming ``start``.
    """
    from astropy.time import Time

    if isinstance(start, Time):
        return start.utc
    if isinstance(start, str):
        try:
            d = _dt.datetime.fromisoformat(start.strip())
        except ValueError:
            raise SkyError(f"start: not an ISO 8601 time: {start!r} (e.g. "
                              "2026-06-21T18:00:00 for UTC, or with an offset +08:00)") from None
        if d.tzinfo is None:
            d = d.replace(tzinfo=_dt.UTC)
        start = d
    if isinstance(start, _dt.datetime):
        if start.tzinfo is None or start.utcoffset() is None:
            raise SkyError(f"start: the datetime {start.isoformat()} has no time zone; "
                              "give a timezone-aware datetime (e.g. tzinfo=datetime.UTC)")
        d = start.astimezone(_dt.UTC).replace(tzinfo=None)
        return Time(d, scale="utc")
    raise SkyError(f"start must be an ISO 8601 string, a timezone-aware datetime or an "
                      f"astropy Time, got {type(start).__name__}")


def _check_radec(ra: float, dec: float) -> tuple[float, float]:
    try:
        r, d = float(ra), float(dec)
    except (TypeError, ValueError):
        raise SkyError(f"ra and dec must be angles in rad, got {ra!r}, {dec!r}") from None
    if not (math.isfinite(r) and 0.0 <= r < 2.0 * math.pi):
        raise SkyError(f"ra must be within [0, 2 pi) rad, got {ra!r}")
    if not (math.isfinite(d) and -math.pi / 2 <= d <= math.pi / 2):
        raise SkyError(f"dec must be within [-pi/2, pi/2] rad, got {dec!r}")
    return r, d


def _pole_frame(latitude: float) -> np.ndarray:
    """M (3, 3): rows east, (0, sin lat, -cos lat), pole (0, cos lat, sin lat) in ENU."""
    s, c = math.sin(latitude), math.cos(latitude)
    return np.array([[1.0, 0.0, 0.0], [0.0, s, -c], [0.0, c, s]])


def _rz(theta: np.ndarray) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    R = np.zeros((theta.size, 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
    return R


_K = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # d Rz(x)/dx = K Rz(x)


def _atan2_derivs(y, x, y1, x1, y2, x2):
    """theta = atan2(y, x) and its first two derivatives from those of x and y."""
    r2 = x * x + y * y
    num = x * y1 - y * x1
    d1 = num / r2
    d2 = (x * y2 - y * x2) / r2 - 2.0 * num * (x * x1 + y * y1) / r2**2
    return np.arctan2(y, x), d1, d2


def astropy_altaz(site: Site, ra: float, dec: float, times: Any,
                  refraction: Refraction | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Elevation and astronomical azimuth (rad) from astropy at astropy ``times``.

    Call inside :func:`offline_iers`. Refraction off (pressure 0) unless given.
    """
    import astropy.units as u
    from astropy.coordinates import AltAz, EarthLocation, SkyCoord

    loc = EarthLocation.from_geodetic(site.longitude * u.rad, site.latitude * u.rad,
                                      site.height * u.m)
    kw: dict[str, Any] = {"pressure": 0.0 * u.hPa}
    if refraction is not None:
        kw = {"pressure": refraction.pressure_hpa * u.hPa,
              "temperature": refraction.temperature_c * u.deg_C,
              "relative_humidity": refraction.relative_humidity,
              "obswl": refraction.wavelength_m * u.m}
    src = SkyCoord(ra=ra * u.rad, dec=dec * u.rad, frame="icrs")
    aa = src.transform_to(AltAz(obstime=times, location=loc, **kw))
    return np.asarray(aa.alt.rad), np.asarray(aa.az.rad)


def altaz_track(site: Site, ra: float, dec: float, start: object, t: np.ndarray, *,
                refraction: Refraction | None = None) -> SkyTrack:
    """Elevation and astronomical azimuth of an ICRS source, with derivatives (offline).

    Parameters
    ----------
    site : Site, geodetic position of the telescope
    ra, dec : float, rad, ICRS right ascension [0, 2 pi) and declination [-pi/2, pi/2]
    start : ISO 8601 string (UTC unless it has an offset), timezone-aware datetime, or
        astropy Time
    t : (N,) s after ``start``, strictly increasing
    refraction : Refraction or None (default: no refraction)

    Returns
    -------
    SkyTrack
        Azimuth from north through east, unwrapped; ``meta`` with ``iers_table`` (file),
        ``iers_data_version``, ``iers_span_utc``, ``iers_predicted_from_utc``,
        ``ut1_utc_kind`` ("measured", "predicted" or "beyond the table"),
        ``expected_precision_arcsec`` (Earth orientation + astropy's model; the site's
        coordinates count on top), ``degraded`` (bool), ``refraction``, ``site``,
        ``start_utc``, ``ra_deg``, ``dec_deg``.

    Raises
    ------
    SkyError
        For a bad ``ra``, ``dec``, ``start`` or ``t``.

    Warns
    -----
    SkyAccuracyWarning
        Once, if some time lies outside the bundled IERS table.
    """
    ra, dec = _check_radec(ra, dec)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise SkyError("t must be a non-empty, finite, strictly increasing 1-D array (s)")
    n_nodes = max(int(math.ceil((t[-1] - t[0]) / NODE_STEP)) + 1 + 2 * NODE_PAD, 6)
    nodes = t[0] - NODE_PAD * NODE_STEP + NODE_STEP * np.arange(n_nodes)
    alt, az, info, start_iso = _altaz_nodes(site, ra, dec, start, nodes, float(t[-1]),
                                            refraction)
    (el, eld, eldd), (azim, azd, azdd) = _angles_and_rates(site, nodes, alt, az, t)
    meta = {**info, "start_utc": start_iso, "ra_deg": math.degrees(ra),
            "dec_deg": math.degrees(dec),
            "site": {"latitude_deg": math.degrees(site.latitude),
                     "longitude_deg": math.degrees(site.longitude), "height_m": site.height,
                     "note": site.note},
            "method": f"astropy ICRS->AltAz every {NODE_STEP:g} s; derivatives analytic "
                      "(Earth rotation) with a quintic spline of the slow remainder",
            "azimuth": "astronomical, from north through east; mount angle A = -azimuth"}
    return SkyTrack(t=t, elevation=el, elevation_rate=eld, elevation_acc=eldd,
                    azimuth=np.unwrap(np.mod(azim, 2.0 * np.pi)), azimuth_rate=azd,
                    azimuth_acc=azdd, meta=meta)


def _altaz_nodes(site: Site, ra: float, dec: float, start: object, nodes: np.ndarray,
                 t_end: float, refraction: Refraction | None
                 ) -> tuple[np.ndarray, np.ndarray, dict[str, Any], str]:
    """Astropy's altitude and azimuth (rad) at the node times ``nodes`` (s after
    ``start``), offline, the precision information (:func:`_precision`) and the start in
    UTC (ISO). Times beyond the bundled IERS table give one :class:`SkyAccuracyWarning`
    at the caller of :func:`altaz_track` that folds astropy's and ERFA's own warnings;
    otherwise those are passed on."""
    import astropy.units as u

    with offline_iers() as table, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t0 = parse_start(start)  # ERFA warns here already for a year beyond its leap seconds
        start_iso = t0.isot
        times = t0 + nodes * u.s
        _check_calendar(times, start_iso, t_end)
        alt, az = astropy_altaz(site, ra, dec, times, refraction)
        mjd = np.asarray(times.utc.mjd)
    info = _precision(table, mjd, refraction)
    if info["degraded"]:
        warnings.warn(
            f"sky track from {start_iso} UTC: times beyond the bundled IERS table "
            f"({info['iers_span_utc'][0]} .. {info['iers_span_utc'][1]} UTC, astropy-iers-data "
            f"{info['iers_data_version']}): degraded accuracy, about "
            f"{info['expected_precision_arcsec']:.3g} arcsec ({len(caught)} astropy/ERFA "
            "warnings folded into this one)", SkyAccuracyWarning, stacklevel=3)
    else:
        for w in caught:  # nothing expected: pass anything astropy said on
            warnings.warn(w.message, w.category, stacklevel=3)
    return alt, az, info, start_iso


def _angles_and_rates(site: Site, nodes: np.ndarray, alt: np.ndarray, az: np.ndarray,
                      t: np.ndarray) -> tuple[tuple, tuple]:
    """Elevation and astronomical azimuth at the times ``t`` (s) with their first two
    derivatives, (angle rad, rate rad/s, acceleration rad/s^2) each: the source's direction
    at the nodes in the frame turning with the Earth, a quintic spline of that slow
    remainder, the Earth's rotation applied analytically (docs/physics-notes.md section 1)."""
    from scipy.interpolate import make_interp_spline

    ca = np.cos(alt)
    u_enu = np.stack([ca * np.sin(az), ca * np.cos(az), np.sin(alt)], -1)
    M = _pole_frame(site.latitude)
    w_nodes = np.einsum("nij,nj->ni", _rz(EARTH_ROTATION_RATE * nodes), u_enu @ M.T)
    sp = make_interp_spline(nodes, w_nodes, k=5)
    w0, w1, w2 = sp(t), sp(t, 1), sp(t, 2)
    om = EARTH_ROTATION_RATE
    R = _rz(-om * t)
    Kw1, Kw0 = w1 @ _K.T, w0 @ _K.T
    ue0 = np.einsum("nij,nj->ni", R, w0)
    ue1 = np.einsum("nij,nj->ni", R, w1 - om * Kw0)
    ue2 = np.einsum("nij,nj->ni", R, w2 - 2.0 * om * Kw1 + om**2 * (Kw0 @ _K.T))
    x0, x1, x2 = ue0 @ M, ue1 @ M, ue2 @ M  # back to east, north, up
    e, n_, z = (x0[:, i] for i in range(3))
    e1, n1, z1 = (x1[:, i] for i in range(3))
    e2, n2, z2 = (x2[:, i] for i in range(3))
    azimuth = _atan2_derivs(e, n_, e1, n1, e2, n2)
    rho = np.hypot(e, n_)
    rho1 = (e * e1 + n_ * n1) / rho
    rho2 = (e * e2 + n_ * n2 + e1**2 + n1**2) / rho - rho1**2 / rho
    return _atan2_derivs(z, rho, z1, rho1, z2, rho2), azimuth


#: The calendar astropy converts through Python's datetime: years 1 .. 9999 (UTC).
CALENDAR_UTC = ("0001-01-01T00:00:00", "9999-12-31T23:59:59")


def _check_calendar(times: Any, start_iso: str, end_s: float) -> None:
    """SkyError if the track's interpolation nodes ``times`` (astropy Time) leave the
    calendar :data:`CALENDAR_UTC` (nodes reach ``NODE_PAD * NODE_STEP`` s beyond the track)."""
    from astropy.time import Time

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # ERFA's "dubious year" for the bounds themselves
        lo, hi = (Time(c, scale="utc") for c in CALENDAR_UTC)
    if times[0] < lo or times[-1] > hi:
        raise SkyError(f"the track from {start_iso} UTC lasting {end_s:g} s leaves the "
                       f"calendar {CALENDAR_UTC[0]} .. {CALENDAR_UTC[1]} UTC (with "
                       f"{NODE_PAD * NODE_STEP:g} s of interpolation margin at each end)")


def _column(table: Any, name: str) -> np.ndarray:
    """A table column as plain floats (s or arcsec), missing entries as 0."""
    c = table[name]
    v = np.ma.filled(np.ma.asarray(getattr(c, "value", c), dtype=float), 0.0)
    return np.nan_to_num(np.asarray(v, dtype=float))


def _precision(table: Any, mjd: np.ndarray, refraction: Refraction | None) -> dict[str, Any]:
    """The IERS table's coverage of ``mjd`` (UTC) and the expected pointing precision."""
    from pathlib import Path

    from astropy.time import Time

    try:
        from importlib.metadata import version
        data_version = version("astropy-iers-data")
    except Exception:  # noqa: BLE001 - only a label for the meta
        data_version = "unknown"
    tmjd = np.asarray(table["MJD"].value, dtype=float)
    lo, hi = float(tmjd[0]), float(tmjd[-1])
    pred = float(table.meta["predictive_mjd"])
    degraded = bool(mjd.min() < lo or mjd.max() > hi)
    if degraded:
        kind = "beyond the table"
        # UT1-UTC held at the table's end value: off by up to twice its bound (27 arcsec),
        # and leap seconds announced after the table shift UTC by 1 s (15 arcsec) each.
        prec = math.degrees(EARTH_ROTATION_RATE * 2 * UT1_UTC_BOUND) * 3600.0
    else:
        kind = "predicted" if mjd.max() >= pred else "measured"
        e_ut1 = np.interp(mjd, tmjd, _column(table, "e_UT1_UTC_A"))
        e_pm = np.interp(mjd, tmjd, _column(table, "e_PM_x_A"))
        era = EARTH_ROTATION_RATE * float(e_ut1.max()) / _ARCSEC
        prec = math.hypot(era, math.sqrt(2.0) * float(e_pm.max()), MODEL_PRECISION_ARCSEC)
    iso = [Time(x, format="mjd", scale="utc").isot[:10] for x in (lo, hi, pred)]
    ref = (None if refraction is None
           else {"pressure_hpa": refraction.pressure_hpa,
                 "temperature_c": refraction.temperature_c,
                 "relative_humidity": refraction.relative_humidity,
                 "wavelength_m": refraction.wavelength_m})
    return {"iers_table": Path(str(table.meta.get("data_path", "?"))).name,
            "iers_data_version": data_version, "iers_span_utc": iso[:2],
            "iers_predicted_from_utc": iso[2], "ut1_utc_kind": kind,
            "expected_precision_arcsec": prec, "degraded": degraded,
            "refraction": ref, "network": "never (astropy downloads disabled)"}
