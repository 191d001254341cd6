"""Public entry point of the MuJoCo model generator (:mod:`nsrt_sim.multibody.mjcf`).

``build``, ``compile_model``, ``to_xml``, ``write_xml`` and the model constants, re-exported
so that ``nsrt_sim.mjcf`` keeps working; the implementation and the description of the
model tree live in :mod:`nsrt_sim.multibody.mjcf` (docs/architecture.md).
"""

from .multibody.mjcf import (
    CLOSURE_DAMPRATIO,
    CLOSURE_SOLIMP,
    CLOSURE_SOLREF,
    COMMITTED_MODELS,
    MASSLESS_INERTIA,
    MASSLESS_MASS,
    TIMESTEP,
    VARIANTS,
    ModelError,
    build,
    compile_model,
    leg_frames,
    to_xml,
    write_xml,
)

__all__ = ["CLOSURE_DAMPRATIO", "CLOSURE_SOLIMP", "CLOSURE_SOLREF", "COMMITTED_MODELS",
           "MASSLESS_INERTIA", "MASSLESS_MASS", "TIMESTEP", "VARIANTS", "ModelError", "build",
           "compile_model", "leg_frames", "to_xml", "write_xml"]
