"""The motions of the control study (docs/guide/control.md, "Motions").

- ``track``: two minutes of a sky track (:data:`TRACK`: 3C 48 from the ``[site]``, 10 Hz),
  the platform on the focus look-up table;
- ``slew``: the full elevation slew with focus correction
  (:func:`nsrt_sim.trajectory.named.make_motion`);
- ``move``: home -> the worst workspace corner -> home at the leg limits, at the middle of
  the elevation range; the worst corner is the one whose round trip asks the largest
  motor torque of the exact analytic model (:func:`worst_corner`);
- ``fast``: the ``[default_motion]`` sinusoid with its amplitudes scaled so that its peak
  motor speed is :data:`FAST_FRACTION` of the ``[motor]`` limit and its peak exact motor
  torque at most that fraction of the peak torque (:func:`fast_motion`).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from nsrt_sim import engines, trajectory
from nsrt_sim.params import PlatformParams, load_params
from nsrt_sim.trajectory import Motion
from nsrt_sim.trajectory.named import make_motion

from .feedforward import ControlError

#: The study's motions, in the order of its table.
MOTIONS = ("track", "slew", "move", "fast")
#: The sky track: (source, RA deg, Dec deg, start UTC, duration s, sample rate Hz): 3C 48,
#: the validation suite's tracking source, for two minutes.
TRACK = ("3C48", 24.422083, 33.159760, "2026-10-15T18:08:22", 120.0, 10.0)
#: Fraction of the ``[motor]`` speed and peak-torque limits the ``fast`` motion reaches.
FAST_FRACTION = 0.9
#: Fixed-point steps of the fast motion's scale on its peak motor speed.
FAST_ITERATIONS = 4
_FORCES = {"reactions": False, "extras": False, "condition_norm": None}


def _exact(params: PlatformParams, motion: Motion):
    return engines.run("analytic", "exact", params, motion, drive="table", **_FORCES)


def mid_elevation(params: PlatformParams) -> float | None:
    """rad, the middle of the mount's elevation range (None for a fixed mount)."""
    if params.fixed_mount:
        return None
    return 0.5 * (params.mount.elevation_min + params.mount.elevation_max)


def worst_corner(params: PlatformParams) -> tuple[str, Motion]:
    """(corner label, round trip) of the workspace corner with the largest peak |motor
    torque| of the exact analytic model, at :func:`mid_elevation`."""
    moves = trajectory.corner_moves(params, elevation=mid_elevation(params),
                                    sample_rate=trajectory.MOVE_SAMPLE_RATE)
    peaks = [float(np.abs(_exact(params, m).motor_torque).max()) for _, m in moves]
    return moves[int(np.argmax(peaks))]


def fast_motion(params: PlatformParams) -> Motion:
    """The default sinusoid scaled within the drive limits (module docstring).

    Its amplitudes are scaled by ``k`` (at most 1) whose peak motor speed is
    ``FAST_FRACTION speed_max``: ``k = FAST_FRACTION speed_max / speed_peak(1)``, then
    :data:`FAST_ITERATIONS` fixed-point steps ``k <- k FAST_FRACTION speed_max /
    speed_peak(k)`` (the leg rate is nearly, not exactly, linear in the amplitude); the
    motor torque is ``gravity + k * (inertial terms linear in k) + k^2 (velocity
    terms)``, so when it still exceeds ``FAST_FRACTION`` of the peak torque ``k`` is halved
    until it does not.
    """
    spec, mot = params.default_motion, params.motor
    t = np.linspace(0.0, spec.duration, int(round(spec.duration * spec.sample_rate)) + 1)
    el = spec.elevation if not params.fixed_mount else None

    def motion(k: float) -> Motion:
        m = trajectory.sinusoid(params, t, k * np.asarray(spec.amplitude), spec.frequency,
                                spec.phase, elevation=el)
        return Motion(**{f: getattr(m, f) for f in trajectory.ARRAY_FIELDS},
                      name=f"fast: default sinusoid x {k:.3g}")

    speed_max = mot.max_speed_rpm * 2 * math.pi / 60.0

    def peak_speed(k: float) -> float:
        return float(np.abs(_exact(params, motion(k)).motor_speed).max())

    k = min(FAST_FRACTION * speed_max / peak_speed(1.0), 1.0)
    for _ in range(FAST_ITERATIONS):  # the leg rate is not linear in the amplitude
        if k < 1.0:
            k = min(k * FAST_FRACTION * speed_max / peak_speed(k), 1.0)
    for _ in range(30):
        m = motion(k)
        if float(np.abs(_exact(params, m).motor_torque).max()) <= FAST_FRACTION * \
                mot.peak_torque:
            return m
        k *= 0.5
    raise ControlError(f"motion fast: the gravity load of {params.name} alone exceeds "
                       f"{FAST_FRACTION:g} of the motor's peak torque")


def study_motion(params: PlatformParams, name: str) -> Motion:
    """The study's motion ``name`` (:data:`MOTIONS`, module docstring).

    Raises
    ------
    ControlError
        Unknown name, or a motion the parameter set cannot run (no ``[site]``, fixed mount,
        no ``[workspace]``, no ``[motor]``).
    """
    if name not in MOTIONS:
        raise ControlError(f"unknown motion {name!r} (known: {', '.join(MOTIONS)})")
    if name == "track":
        _, ra, dec, start, dur, rate = TRACK
        return trajectory.track(params, math.radians(ra), math.radians(dec), start, dur, rate,
                                name="track 3C48, 2 min")
    if name == "slew":
        return make_motion(params, "slew")
    if name == "move":
        if params.workspace is None:
            raise ControlError(f"motion move: parameter set {params.name} has no [workspace]")
        label, m = worst_corner(params)
        return Motion(**{f: getattr(m, f) for f in trajectory.ARRAY_FIELDS},
                      name=f"move to the worst corner {label}")
    if params.motor is None:
        raise ControlError(f"motion fast: parameter set {params.name} has no [motor] table")
    return fast_motion(params)


@functools.lru_cache(maxsize=8)
def cached_motion(params_file: str, sha256: str, name: str) -> Motion:
    """:func:`study_motion` of the parameter file, once per process (the workers build each
    motion once; ``sha256`` keys the file's content)."""
    return study_motion(load_params(params_file), name)
