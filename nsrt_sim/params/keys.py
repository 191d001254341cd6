"""Every key a parameter file may hold, per table (``""``: the top level), and the schemas
of the parameter file's readers (:class:`nsrt_sim.params.toml_table.TomlTable`).

Used for the hint on a missing key: only keys that are *not* valid in their table can be
misspellings of the missing one (a valid key such as ``[platform] com`` read after the
missing ``mass`` is not "unknown"). A table's keys read by the loader (:mod:`nsrt_sim.params`,
the ``[motor]`` and ``[screw]`` readers of :mod:`nsrt_sim.studies.sizing.ratings`) must all be
listed here; the reader checks that (so this list cannot fall behind). The ``[workspace]`` and
``[joint_limits]`` tables are read by :mod:`nsrt_sim.params.workspace` against its own list
(``nsrt_sim.params.workspace.KNOWN_KEYS``), with the same :class:`TomlTable`.
"""

from __future__ import annotations

from nsrt_sim.params.toml_table import LOADER_WORDING, TABLE_WORDING, Schema

KNOWN_KEYS: dict[str, frozenset[str]] = {k: frozenset(v) for k, v in {
    "": ("meta", "geometry", "home", "stroke", "platform", "cylinder", "piston", "yoke",
         "mount", "default_motion", "focus_correction", "drive", "site", "motor", "screw",
         "workspace", "joint_limits", "stiffness", "wind", "servo"),
    "meta": ("name", "description", "estimate"),
    "geometry": ("base_joints", "base_radius", "base_angles_deg", "platform_joints",
                 "platform_radius", "platform_angles_deg", "base_joint_axes",
                 "platform_joint_axes"),
    "home": ("position", "orientation_rpy"),
    "stroke": ("max_leg_acceleration", "max_leg_speed", "half_range", "min_length", "max_length"),
    "platform": ("mass", "com", "inertia"),
    "cylinder": ("mass", "com_from_base_joint", "inertia_normal", "inertia_axial"),
    "piston": ("mass", "com_from_platform_joint", "inertia_normal", "inertia_axial"),
    "yoke": ("mass", "inertia"),
    "mount": ("type", "gravity_vector", "axis_offset", "elevation_min_deg",
              "elevation_max_deg", "elevation_rate_max_deg", "elevation_acc_max_deg",
              "gravity", "azimuth_rate_max_deg", "azimuth_acc_max_deg"),
    "default_motion": ("amplitude", "frequency", "phase", "duration", "sample_rate",
                       "elevation_deg"),
    "focus_correction": ("sin_coeff", "cos_coeff", "poly_coeff", "azimuth_sin_coeff",
                         "azimuth_cos_coeff"),
    "site": ("latitude_deg", "longitude_deg", "height_m", "note"),
    "drive": ("screw_lead", "gear_ratio", "rotor_inertia", "screw_inertia"),
    "motor": ("rated_torque", "peak_torque", "max_speed_rpm", "gear_efficiency",
              "screw_efficiency", "backdrive_efficiency", "coulomb_torque", "viscous"),
    "screw": ("root_diameter", "youngs_modulus", "end_fixity", "unsupported_length_factor",
              "unsupported_length_offset"),
    "servo": ("rate", "counts_per_rev", "bandwidth", "damping_ratio", "kp", "kv", "integral",
              "friction_compensation", "linear_encoder_resolution"),
    "stiffness": ("nut", "support_bearing", "base_joint", "top_joint", "tube", "damping"),
    "wind": ("diameter", "center_of_pressure", "air_density", "structure_drag_area",
             "admittance", "coefficients", "case", "note"),
    "wind.coefficients": ("alpha_deg", "axial", "side", "moment", "note"),
    "wind.case": ("name", "speed", "directions_deg", "elevations_deg",
                  "turbulence_intensity", "spectrum", "length_scale", "gust_factor",
                  "duration", "seed"),
}.items()}

_NAME = "nsrt_sim.params.keys.KNOWN_KEYS"
#: The loader's tables (:mod:`nsrt_sim.params`).
LOADER_SCHEMA = Schema(KNOWN_KEYS, _NAME, LOADER_WORDING)
#: The ``[motor]`` and ``[screw]`` tables (:mod:`nsrt_sim.studies.sizing.ratings`), worded as the
#: optional tables are.
TABLE_SCHEMA = Schema(KNOWN_KEYS, _NAME, TABLE_WORDING)
