"""Exceptions of the MuJoCo engine (all ValueErrors: their causes are the caller's inputs)."""

from __future__ import annotations


class ModelError(ValueError):
    """Bad arguments to the model generator (e.g. an unknown variant)."""


class DriverError(ValueError):
    """The exact inverse cannot produce forces for a sample (the message names its time)."""


class SimulationError(ValueError):
    """The forward simulation failed (MuJoCo warning, NaN, diverging tracking error).

    A ValueError because its causes are the options (gains, timestep, stiffness) or the
    motion; ``time`` (s) is when it was detected.
    """

    def __init__(self, message: str, time: float):
        super().__init__(message)
        self.time = time


class SimulationOptionError(ValueError):
    """An option of :func:`nsrt_sim.multibody.forward.simulate` is invalid."""
