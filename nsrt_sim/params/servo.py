"""The leg servo's PD gains: one definition for both engines (pure numpy).

The forward simulation (:mod:`nsrt_sim.multibody.forward_model`) holds each motor with a PD
on its angle (plus feed-forward); the analytic engine's servo hold of the elastic legs
(docs/physics-notes.md, "Elastic legs") uses the same gains. Both take them from
:func:`pd_gains`: ``kp = m_eff w^2``, ``kv = 2 zeta m_eff w``, ``w = 2 pi f``, with
``m_eff`` the RIGID mechanism's effective inertia at each motor (the diagonal of the
closed chain's inertia in the actuator coordinates, ``(G A G^T)^-1``).

:class:`ServoSpec` describes the digital servo of the parameter file's ``[servo]`` table
(:func:`servo_from_table`), which :mod:`nsrt_sim.multibody.digital` runs on the MuJoCo
plant.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from nsrt_sim.params.keys import TABLE_SCHEMA
from nsrt_sim.params.toml_table import TomlTable

#: Servo bandwidth (Hz) used to derive the PD gains from the effective inertias.
DEFAULT_SERVO_FREQUENCY = 20.0
#: Servo damping ratio.
DEFAULT_DAMPING_RATIO = 1.0


#: The servo bandwidth's bound: a third of the lowest locked mode of the elastic legs (a
#: servo faster than that excites the structure).
MODE_FRACTION = 1.0 / 3.0


class ServoBandwidthWarning(UserWarning):
    """An explicit servo bandwidth above a third of the lowest locked mode."""


def servo_bandwidth(requested: float | None, lowest_locked_mode: float) -> float:
    """The servo bandwidth (Hz) of the elastic legs' servo hold.

    Parameters
    ----------
    requested : Hz, or None for the default: the smaller of :data:`DEFAULT_SERVO_FREQUENCY`
        and a third of ``lowest_locked_mode``
    lowest_locked_mode : Hz, the lowest mode with every motor locked

    Returns
    -------
    float, Hz; an explicit ``requested`` above a third of the lowest locked mode is used,
    with a :class:`ServoBandwidthWarning`.
    """
    bound = MODE_FRACTION * float(lowest_locked_mode)
    if requested is None:
        return min(DEFAULT_SERVO_FREQUENCY, bound)
    if requested > bound:
        warnings.warn(f"servo bandwidth {requested:g} Hz exceeds a third of the lowest "
                      f"locked mode ({bound:.4g} Hz)", ServoBandwidthWarning, stacklevel=3)
    return float(requested)


def pd_gains(m_eff: np.ndarray, servo_frequency: float,
             damping_ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """PD gains from effective inertias.

    Parameters
    ----------
    m_eff : (na,) effective inertia at each actuator (kg m^2 at a motor, kg at a slide)
    servo_frequency : Hz, f
    damping_ratio : zeta (dimensionless)

    Returns
    -------
    kp : (na,) ``m_eff w^2`` (N m/rad at a motor, N/m at a slide), ``w = 2 pi f``
    kv : (na,) ``2 zeta m_eff w`` (N m s/rad, N s/m)
    """
    m = np.asarray(m_eff, dtype=float)
    w = 2 * np.pi * servo_frequency
    return m * w**2, 2 * damping_ratio * m * w


@dataclass(frozen=True)
class ServoSpec:
    """The digital leg servo (TOML table ``[servo]``; docs/physics-notes.md section 13).

    Attributes
    ----------
    rate : Hz, controller update rate (the motor torque is held between updates)
    counts_per_rev : encoder counts per motor revolution, or None (or inf): infinite
        resolution
    bandwidth : Hz, the PD bandwidth (gains :func:`pd_gains` from the effective inertia at
        each motor); None when ``kp`` and ``kv`` are given (not given either:
        :data:`DEFAULT_SERVO_FREQUENCY`)
    damping_ratio : the PD damping ratio (with ``bandwidth``)
    kp, kv : explicit gains (N m/rad and N m s/rad at a motor; N/m and N s/m at a leg
        without a drive train), or None (from ``bandwidth``)
    integral : Hz, the PID's integral corner frequency ``f_i`` (``ki = kp 2 pi f_i``); 0: PD
    friction_compensation : add the plant's friction law to the command
    linear_encoder_resolution : m, a linear encoder on each leg giving the position feedback
        instead of the motor encoder (the velocity then from the motor's angle: the dual
        loop), or None
    """

    rate: float
    counts_per_rev: float | None = None
    bandwidth: float | None = None
    damping_ratio: float = DEFAULT_DAMPING_RATIO
    kp: float | None = None
    kv: float | None = None
    integral: float = 0.0
    friction_compensation: bool = False
    linear_encoder_resolution: float | None = None

    def __post_init__(self) -> None:
        _check_servo(self)
        if self.kp is None and self.bandwidth is None:
            object.__setattr__(self, "bandwidth", DEFAULT_SERVO_FREQUENCY)

    @property
    def period(self) -> float:
        """s, the update period 1 / rate."""
        return 1.0 / self.rate


def _check_servo(s: ServoSpec) -> None:
    """Raise ValueError naming the first bad field of ``s``."""
    def positive(name: str, v: object, none_ok: bool = False) -> None:
        if v is None and none_ok:
            return
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            raise ValueError(f"servo {name} must be a number > 0, got {v!r}")
        if not math.isfinite(v) and name != "counts_per_rev":
            raise ValueError(f"servo {name} must be finite, got {v!r}")

    positive("rate", s.rate)
    positive("counts_per_rev", s.counts_per_rev, True)
    positive("bandwidth", s.bandwidth, True)
    positive("damping_ratio", s.damping_ratio)
    positive("kp", s.kp, True)
    positive("kv", s.kv, True)
    positive("linear_encoder_resolution", s.linear_encoder_resolution, True)
    if not (isinstance(s.integral, (int, float)) and math.isfinite(s.integral)
            and s.integral >= 0):
        raise ValueError(f"servo integral must be a number >= 0 (Hz), got {s.integral!r}")
    if (s.kp is None) != (s.kv is None):
        raise ValueError("servo kp and kv go together (or give bandwidth)")
    if s.kp is not None and s.bandwidth is not None:
        raise ValueError("servo takes either bandwidth or kp and kv, not both")
    if s.counts_per_rev is not None and s.linear_encoder_resolution is not None:
        raise ValueError("servo counts_per_rev and linear_encoder_resolution exclude each "
                         "other (the feedback is one encoder)")
    if not isinstance(s.friction_compensation, bool):
        raise ValueError("servo friction_compensation must be True or False, got "
                         f"{s.friction_compensation!r}")


def servo_from_table(table: dict[str, Any], path: str) -> ServoSpec:
    """Parse a ``[servo]`` TOML table.

    Keys: ``rate`` (Hz, > 0); optional ``counts_per_rev`` (> 0; absent: infinite
    resolution), ``bandwidth`` (Hz, > 0, default :data:`DEFAULT_SERVO_FREQUENCY`) and
    ``damping_ratio`` (> 0, default 1) or ``kp`` and ``kv`` (> 0, motor coordinates),
    ``integral`` (Hz, >= 0, default 0: PD), ``friction_compensation`` (default false),
    ``linear_encoder_resolution`` (m, > 0; instead of ``counts_per_rev``).

    Parameters
    ----------
    table : the parsed table; path : the file name, for the error messages

    Raises
    ------
    ParameterError
        Naming the file and the key.
    """
    r = TomlTable(path, table, "servo", TABLE_SCHEMA)
    r.check_listed()
    gains = r.has("kp") or r.has("kv")
    if gains and r.has("bandwidth"):
        raise r.err("bandwidth", "and kp, kv exclude each other: give one")
    for key, other in (("kp", "kv"), ("kv", "kp")):
        if r.has(key) and not r.has(other):
            raise r.err(other, "is missing (kp and kv go together)")
    if r.has("counts_per_rev") and r.has("linear_encoder_resolution"):
        raise r.err("linear_encoder_resolution", "and counts_per_rev exclude each other "
                    "(the position feedback is one encoder)")
    opt = {k: r.number(k, above=0.0) for k in ("counts_per_rev", "kp", "kv",
                                                 "linear_encoder_resolution") if r.has(k)}
    spec = ServoSpec(
        rate=r.number("rate", above=0.0),
        bandwidth=None if gains else r.number("bandwidth", DEFAULT_SERVO_FREQUENCY,
                                               above=0.0),
        damping_ratio=r.number("damping_ratio", DEFAULT_DAMPING_RATIO, above=0.0),
        integral=r.number("integral", 0.0, at_least=0.0),
        friction_compensation=r.boolean("friction_compensation", False), **opt)
    r.check_unknown()
    return spec
