"""nsrt-sim: inverse dynamics of the NSRT 6-UPU subreflector hexapod.

Shared, pure-numpy modules: :mod:`nsrt_sim.params`, :mod:`nsrt_sim.rotations`,
:mod:`nsrt_sim.trajectory`, :mod:`nsrt_sim.results`. The MuJoCo side lives in
:mod:`nsrt_sim.mjcf` and :mod:`nsrt_sim.driver`; the analytic model in the separate
package :mod:`analytic`. Neither side imports the other.
"""

__version__ = "0.1.0"
