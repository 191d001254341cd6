"""Every key a parameter file may hold, per table (``""``: the top level).

Used for the hint on a missing key: only keys that are *not* valid in their table can be
misspellings of the missing one (a valid key such as ``[platform] com`` read after the
missing ``mass`` is not "unknown"). A table's keys read by the loader must all be listed
here; the loader checks that (so this list cannot fall behind).
"""

from __future__ import annotations

KNOWN_KEYS: dict[str, frozenset[str]] = {k: frozenset(v) for k, v in {
    "": ("meta", "geometry", "home", "stroke", "platform", "cylinder", "piston", "yoke",
         "mount", "default_motion", "focus_correction", "drive", "site", "motor", "screw",
         "workspace", "joint_limits"),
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
}.items()}
