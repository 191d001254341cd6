"""The calibrated parameter file: the original document with the identified joints and
homing offsets, written as TOML that :func:`nsrt_sim.params.load_params` reads.

A small TOML writer for the documents the loader reads (tables, arrays of tables, strings,
numbers, booleans, nested lists). Floats are written with ``repr`` (shortest round trip), so
the file reproduces the identified values exactly.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from nsrt_sim import outputs
from nsrt_sim.params import PlatformParams
from nsrt_sim.params.toml_table import parse_toml


def _key(k: str) -> str:
    return k if k and all(c.isalnum() or c in "_-" for c in k) else json.dumps(k)


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def _is_table_array(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def _table(lines: list[str], name: str, table: dict[str, Any]) -> None:
    for k, v in table.items():
        if not isinstance(v, dict) and not _is_table_array(v):
            lines.append(f"{_key(k)} = {_value(v)}")
    for k, v in table.items():
        full = f"{name}.{_key(k)}" if name else _key(k)
        if isinstance(v, dict):
            lines += ["", f"[{full}]"]
            _table(lines, full, v)
        elif _is_table_array(v):
            for item in v:
                lines += ["", f"[[{full}]]"]
                _table(lines, full, item)


def dumps(doc: dict[str, Any], header: str = "") -> str:
    """A TOML document's text, ``header`` lines first as ``#`` comments."""
    lines = [f"# {h}" if h else "#" for h in header.splitlines()]
    _table(lines, "", doc)
    return "\n".join(lines).lstrip("\n") + "\n"


def calibrated_document(params: PlatformParams, calibrated: PlatformParams) -> dict[str, Any]:
    """The document of ``params.source`` with the joints, the U-joint axes (explicit, as
    ``params`` resolved them, so the calibration does not turn "auto" axes) and
    ``[home] leg_length_offset`` of ``calibrated``."""
    doc = parse_toml(Path(params.source).read_bytes(), params.source)
    geo = doc.setdefault("geometry", {})
    for k in ("base_radius", "base_angles_deg", "platform_radius", "platform_angles_deg"):
        geo.pop(k, None)
    geo["base_joints"] = np.asarray(calibrated.base_joints).tolist()
    geo["platform_joints"] = np.asarray(calibrated.platform_joints).tolist()
    geo["base_joint_axes"] = np.asarray(params.base_axes).tolist()
    geo["platform_joint_axes"] = np.asarray(params.platform_axes).tolist()
    doc.setdefault("home", {})["leg_length_offset"] = np.asarray(
        calibrated.leg_length_offset).tolist()
    meta = doc.setdefault("meta", {})
    meta["name"] = f"{params.name}-calibrated"
    meta["description"] = (f"{params.description} (calibrated)" if params.description
                           else "calibrated")
    return doc


def write_calibrated(path: str | Path, params: PlatformParams, calibrated: PlatformParams,
                     note: str) -> Path:
    """Write the calibrated parameter file (atomically).

    Parameters
    ----------
    path : the TOML file to write
    params : the nominal set (its file supplies every other table)
    calibrated : the identified set (:attr:`Calibration.params`)
    note : comment lines at the top (where the values came from, the frame)

    Returns
    -------
    Path
    """
    return outputs.write_text(path, dumps(calibrated_document(params, calibrated), note))
