"""Public entry points of the MuJoCo engine (:mod:`nsrt_sim.multibody`).

- :func:`inverse`: exact closed-chain inverse dynamics (:mod:`nsrt_sim.multibody.inverse`);
  :class:`InverseDriver` reuses the compiled model over many motions;
- :func:`simulate`: forward simulation under feed-forward + PD control
  (:mod:`nsrt_sim.multibody.forward`), or under the digital servo of ``servo=``
  (:mod:`nsrt_sim.multibody.digital`);
- :func:`static_deflection`, :func:`stiffness_matrix`, :func:`modes`: the elastic legs at
  one pose from MuJoCo's elastic model (:mod:`nsrt_sim.multibody.elastic`; the same
  signatures and result types as :mod:`analytic.elastic`);
- :func:`simulate_elastic` and :func:`ring_down`: the elastic model stepped along a motion,
  and its free ring-down with the fitted modes (:mod:`nsrt_sim.multibody.elastic_forward`,
  :mod:`nsrt_sim.multibody.ringdown`);
- their errors: :class:`DriverError`, :class:`SimulationError`, :class:`SimulationOptionError`.

A re-export only: the implementation lives in the subpackage (docs/architecture.md).
"""

from .multibody.elastic import modes, static_deflection, stiffness_matrix
from .multibody.elastic_forward import simulate_elastic
from .multibody.errors import DriverError, SimulationError, SimulationOptionError
from .multibody.forward import simulate
from .multibody.inverse import InverseDriver, inverse
from .multibody.ringdown import ring_down

__all__ = ["DriverError", "InverseDriver", "SimulationError", "SimulationOptionError",
           "inverse", "modes", "ring_down", "simulate", "simulate_elastic",
           "static_deflection", "stiffness_matrix"]
