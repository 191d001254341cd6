"""Motor and screw sizing: drive-train losses, torque and speed figures, margins and
buckling (pure numpy, shared post-processing of an ideal, lossless result of either engine).

:func:`size_actuators` takes the ideal motor torque, the actuator force and the motor speed
of a result with the ``[motor]`` and ``[screw]`` specs and gives the motor torque with the
losses, its peak and RMS over a duty cycle, the holding torque, the speed, power and
back-driven energy, the margins (``limit / value``, >= 1 passes) and the screw's buckling
margin. The loss model, holding at standstill and Euler buckling: docs/drivetrain-notes.md
section 6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nsrt_sim.params.drive_specs import _RPM, MotorSpec, ScrewSpec, SizingError

#: Envelope regions of an operating point (|w|, |T_m|) (:func:`envelope_region`).
CONTINUOUS, INTERMITTENT, OUTSIDE = 0, 1, 2









@dataclass(frozen=True)
class DutyCycle:
    """The duty cycle the RMS torque is taken over: the motion, then a dwell at rest.

    Attributes
    ----------
    dwell_time : s (>= 0), standstill after the motion, holding the load of its last sample
    brake : bool, a brake holds the load during the dwell (0 N m at the motor)
    """

    dwell_time: float = 0.0
    brake: bool = False


@dataclass(frozen=True)
class Sizing:
    """Sizing figures per actuator (every array (6,) unless stated).

    Attributes
    ----------
    motor_torque : (N, 6) N m, with losses and friction
    peak_torque : N m, max |T_m| over the motion; peak_index : sample of it
    rms_torque : N m, over the duty cycle (motion plus dwell)
    holding_torque : N m, |T_m| during the dwell
    max_speed_rpm : rpm, max |w|; max_speed_index : sample of it
    peak_power : W, max of the motor's output power T_m w (0 if it never drives)
    backdrive_energy : J, energy returned to the motor, integral of max(-T_m w, 0) dt
    rated_margin, peak_margin, speed_margin : rated / RMS, peak limit / peak, max speed /
        max |w| (inf where the value is 0)
    region : (N, 6) int8, :data:`CONTINUOUS`, :data:`INTERMITTENT` or :data:`OUTSIDE`
    buckling_margin : F_cr / F at the worst compressive sample (inf without compression),
        or None without screw data and leg lengths; buckling_index : that sample (-1 if none)
    """

    motor_torque: np.ndarray
    peak_torque: np.ndarray
    peak_index: np.ndarray
    rms_torque: np.ndarray
    holding_torque: np.ndarray
    max_speed_rpm: np.ndarray
    max_speed_index: np.ndarray
    peak_power: np.ndarray
    backdrive_energy: np.ndarray
    rated_margin: np.ndarray
    peak_margin: np.ndarray
    speed_margin: np.ndarray
    region: np.ndarray
    buckling_margin: np.ndarray | None
    buckling_index: np.ndarray | None

    def failures(self) -> list[str]:
        """Names of the limits that fail for some actuator (margin < 1)."""
        out = [n for n in ("rated_margin", "peak_margin", "speed_margin")
               if np.any(getattr(self, n) < 1.0)]
        if self.buckling_margin is not None and np.any(self.buckling_margin < 1.0):
            out.append("buckling_margin")
        return out


# --------------------------------------------------------------------------- checks

def _check_positive(x: float, name: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or x <= 0:
        raise SizingError(f"{name} must be a finite number > 0, got {x!r}")
    return float(x)


def _check_nonzero(x: float, name: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or x == 0:
        raise SizingError(f"{name} must be a finite nonzero number, got {x!r}")
    return float(x)


def _check_figure(name: str, value: np.ndarray, t: np.ndarray | None = None) -> None:
    """SizingError naming the quantity ``name`` (with its unit), the actuator and, for a
    time series (N, 6), the time, if ``value`` is not finite."""
    a = np.asarray(value, dtype=float)
    bad = ~np.isfinite(a)
    if not bad.any():
        return
    idx = np.unravel_index(int(np.argmax(bad)), a.shape)
    when = f" at t = {float(t[idx[0]]):.6g} s" if t is not None and a.ndim == 2 else ""
    raise SizingError(f"sizing: {name} is {a[idx]} on actuator {int(idx[-1]) + 1}{when}: the "
                      "inputs are beyond what the model can compute (check the [drive], "
                      "[motor] and [screw] values and the masses for absurd magnitudes)")


def _check_samples(x: object, name: str, n: int | None) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim != 2 or a.shape[1] != 6 or (n is not None and a.shape[0] != n):
        want = f"({n}, 6)" if n is not None else "(N, 6)"
        raise SizingError(f"{name} must have shape {want}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise SizingError(f"{name} must be finite")
    return a


def _check_times(t: object) -> np.ndarray:
    a = np.asarray(t, dtype=float)
    if a.ndim != 1 or a.size < 2:
        raise SizingError(f"t must be a 1-D array of >= 2 times, got shape {a.shape}")
    if not np.all(np.isfinite(a)) or np.any(np.diff(a) <= 0):
        raise SizingError("t must be finite and strictly increasing")
    return a


def _trapezoid(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Trapezoidal integral along axis 0 (numpy 1.26 lacks np.trapezoid)."""
    dt = np.diff(t).reshape((-1,) + (1,) * (v.ndim - 1))
    return 0.5 * np.sum((v[1:] + v[:-1]) * dt, axis=0)


# --------------------------------------------------------------------------- model

def load_torque(force: np.ndarray, lead: float, gear_ratio: float) -> np.ndarray:
    """``T_L = p F / (2 pi N)`` (N m, at the motor) from the actuator force F (N)."""
    return lead * np.asarray(force, dtype=float) / (2.0 * math.pi * gear_ratio)


def motor_torque(torque: np.ndarray, force: np.ndarray, speed: np.ndarray, lead: float,
                 gear_ratio: float, motor: MotorSpec) -> np.ndarray:
    """Motor torque with drive-train losses and friction (module docstring).

    Parameters
    ----------
    torque : (...,) N m, ideal (lossless) motor torque T
    force : (...,) N, actuator force F (positive pushes the platform away)
    speed : (...,) rad/s, motor speed
    lead : m per screw turn; gear_ratio : motor turns per screw turn
    motor : MotorSpec

    Returns
    -------
    (...,) N m, T_m
    """
    T, w = np.asarray(torque, dtype=float), np.asarray(speed, dtype=float)
    TL = load_torque(force, lead, gear_ratio)
    motoring = TL * w >= 0.0
    eta_fwd = motor.gear_efficiency * motor.screw_efficiency
    load = np.where(motoring, TL / eta_fwd, TL * motor.backdrive_efficiency)
    return (T - TL) + load + motor.coulomb_torque * np.sign(w) + motor.viscous * w


def holding_torque(force: np.ndarray, lead: float, gear_ratio: float, motor: MotorSpec,
                   brake: bool = False) -> np.ndarray:
    """Motor torque (N m) holding a static load F (N): 0 if self-locking or braked, else
    ``T_L eta_b`` (module docstring)."""
    TL = load_torque(force, lead, gear_ratio)
    if brake or motor.self_locking:
        return np.zeros_like(TL)
    return TL * motor.backdrive_efficiency


def envelope_region(motor_torque: np.ndarray, speed: np.ndarray, motor: MotorSpec
                    ) -> np.ndarray:
    """Operating points against the torque-speed envelope (int8, same shape).

    :data:`CONTINUOUS`: ``|w| <= max speed`` and ``|T_m| <= rated``; :data:`INTERMITTENT`:
    ``|w| <= max speed`` and ``rated < |T_m| <= peak``; :data:`OUTSIDE` otherwise.
    ``motor_torque`` in N m, ``speed`` in rad/s.
    """
    T, w = np.abs(motor_torque), np.abs(speed)
    region = np.full(T.shape, OUTSIDE, dtype=np.int8)
    fast_ok = w <= motor.max_speed
    region[fast_ok & (T <= motor.peak_torque)] = INTERMITTENT
    region[fast_ok & (T <= motor.rated_torque)] = CONTINUOUS
    return region


def rms(t: np.ndarray, values: np.ndarray, dwell_time: float = 0.0,
        dwell_value: np.ndarray | float = 0.0) -> np.ndarray:
    """Time-weighted RMS over ``t`` (trapezoidal rule) and a dwell at a constant value.

    ``sqrt((int v^2 dt + v_dwell^2 t_dwell) / (t[-1] - t[0] + t_dwell))``.

    Parameters
    ----------
    t : (N,) s, strictly increasing; values : (N, ...) any unit
    dwell_time : s (>= 0); dwell_value : (...) same unit as values

    Returns
    -------
    (...) RMS, unit of values
    """
    t = _check_times(t)
    v = np.asarray(values, dtype=float)
    if v.shape[:1] != t.shape:
        raise SizingError(f"values must have {t.size} samples along axis 0, got {v.shape}")
    if not (math.isfinite(dwell_time) and dwell_time >= 0):
        raise SizingError(f"dwell_time must be finite and >= 0, got {dwell_time!r}")
    sq = _trapezoid(v**2, t) + np.asarray(dwell_value, float) ** 2 * dwell_time
    return np.sqrt(sq / (t[-1] - t[0] + dwell_time))


def size_actuators(t: np.ndarray, torque: np.ndarray, force: np.ndarray, speed: np.ndarray,
                   lead: float, gear_ratio: float, motor: MotorSpec,
                   duty: DutyCycle = DutyCycle(), leg_length: np.ndarray | None = None,
                   screw: ScrewSpec | None = None) -> Sizing:
    """Sizing figures of the six actuators over one motion (module docstring).

    Parameters
    ----------
    t : (N,) s, strictly increasing sample times
    torque : (N, 6) N m, ideal motor torque (Result.motor_torque)
    force : (N, 6) N, actuator force (Result.actuator_force), positive pushes
    speed : (N, 6) rad/s, motor speed (Result.motor_speed)
    lead : m per screw turn, signed (nonzero; ``[drive] screw_lead``: the load torque
        ``T_L`` and the motor speed change sign together, the figures do not)
    gear_ratio : motor turns per screw turn (> 0)
    motor : MotorSpec
    duty : DutyCycle, the dwell after the motion for the RMS torque
    leg_length : (N, 6) m, leg lengths, needed with ``screw`` for the buckling margin
    screw : ScrewSpec or None

    Returns
    -------
    Sizing

    Raises
    ------
    SizingError
        Naming the bad argument (shapes, non-finite values, lead, gear_ratio, a screw
        without leg lengths), or the quantity that came out not finite.
    """
    t, T, F, w, lead, gear_ratio = _check_sizing(t, torque, force, speed, lead, gear_ratio,
                                                 motor, screw, leg_length)
    Tm = motor_torque(T, F, w, lead, gear_ratio, motor)
    absT, absw = np.abs(Tm), np.abs(w)
    peak = absT.max(axis=0)
    hold = np.abs(holding_torque(F[-1], lead, gear_ratio, motor, duty.brake))
    rms_T = rms(t, Tm, duty.dwell_time, hold)
    wmax = absw.max(axis=0)
    power = Tm * w
    returned = _trapezoid(np.maximum(-power, 0.0), t)
    for name, val, times in (("motor torque T_m (N m)", Tm, t),
                             ("RMS motor torque (N m)", rms_T, None),
                             ("holding torque (N m)", hold, None),
                             ("mechanical power (W)", power, t),
                             ("back-driven energy (J)", returned, None)):
        _check_figure(name, val, times)
    buck, buck_i = (None, None) if screw is None else _buckling(t, F, leg_length, screw)
    return Sizing(
        motor_torque=Tm, peak_torque=peak, peak_index=np.argmax(absT, axis=0),
        rms_torque=rms_T, holding_torque=hold, max_speed_rpm=wmax * _RPM,
        max_speed_index=np.argmax(absw, axis=0),
        peak_power=np.maximum(power.max(axis=0), 0.0), backdrive_energy=returned,
        rated_margin=_margin(motor.rated_torque, rms_T),
        peak_margin=_margin(motor.peak_torque, peak),
        speed_margin=_margin(motor.max_speed, wmax),
        region=envelope_region(Tm, w, motor), buckling_margin=buck, buckling_index=buck_i,
    )


def _check_sizing(t: np.ndarray, torque: np.ndarray, force: np.ndarray, speed: np.ndarray,
                  lead: float, gear_ratio: float, motor: MotorSpec, screw: ScrewSpec | None,
                  leg_length: np.ndarray | None) -> tuple:
    """The checked arguments of :func:`size_actuators`: (t, torque, force, speed, lead,
    gear_ratio); :class:`SizingError` naming a bad one."""
    t = _check_times(t)
    n = t.size
    T = _check_samples(torque, "torque", n)
    F = _check_samples(force, "force", n)
    w = _check_samples(speed, "speed", n)
    lead = _check_nonzero(lead, "lead")
    gear_ratio = _check_positive(gear_ratio, "gear_ratio")
    if not isinstance(motor, MotorSpec):
        raise SizingError(f"motor must be a MotorSpec, got {type(motor).__name__}")
    if (screw is None) != (leg_length is None):
        raise SizingError("screw and leg_length go together: give both for the buckling "
                          "margin, or neither")
    return t, T, F, w, lead, gear_ratio


def _margin(limit: float, value: np.ndarray) -> np.ndarray:
    """``limit / value`` per actuator, inf where ``value`` is 0 (nothing used)."""
    with np.errstate(divide="ignore"):
        return np.where(value > 0, limit / np.where(value > 0, value, 1.0), np.inf)


def _buckling(t: np.ndarray, F: np.ndarray, leg_length: np.ndarray, screw: ScrewSpec
              ) -> tuple[np.ndarray, np.ndarray]:
    """The buckling margin ``F_cr / F`` per actuator (inf if never in compression) and the
    sample of its worst load ratio (-1 if never in compression), from the forces ``F``
    (N, 6) N at the leg lengths ``leg_length`` (N, 6) m."""
    ll = _check_samples(leg_length, "leg_length", t.size)
    Fcr = screw.critical_load(ll)
    # Only compression (F > 0) can buckle the screw.
    load_ratio = np.where(F > 0, F / Fcr, 0.0)
    _check_figure("buckling load ratio F/F_cr (-)", load_ratio, t)
    worst = load_ratio.max(axis=0)
    return _margin(1.0, worst), np.where(worst > 0, np.argmax(load_ratio, axis=0), -1)


# --------------------------------------------------------------------------- TOML tables



