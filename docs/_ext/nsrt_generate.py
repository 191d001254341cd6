"""Sphinx extension: pages generated at build time from the project's own data.

On ``builder-inited`` it writes, under ``docs/_generated/``:

- ``parameters.rst``: every key of every table of the parameter file and the tolerance
  specification, from the key lists named in :data:`doc_sources.KEY_LISTS`, described by
  the comments of the documented TOML files (a key's trailing comment, a table's comment
  block under its header);
- ``benchmarks.rst``: one table per benchmark file of :data:`doc_sources.BENCHMARK_FILES`
  (machine, date, every figure's median, range of the runs, target);
- ``changelog.md``: a copy of ``CHANGELOG.md`` when it exists;
- ``validation.rst``, ``tolerances.rst``: the validation case catalog with every case's
  tolerances, and the tolerance constants with what each rests on;
- ``result_fields.rst``: every field of the result type with its unit;
- ``cli.rst``: the sphinx-argparse directive of :data:`doc_sources.CLI_PARSER`;
- ``stiffness.md``: the stiffness study's NSRT figures from the committed JSON
  :data:`doc_sources.STIFFNESS_FIGURES` (docs/guide/stiffness.md includes it);
- ``guide/NAME.md``: the guide pages' console outputs and tables of measured checks, from
  the committed record of :mod:`guide_runs` (:func:`guide_pages`).
- ``calibration.md``: the calibration figures from the committed JSON
  :data:`doc_sources.CALIBRATION_FIGURES` (docs/guide/calibrate.md includes it).
- ``control.md``: the control study's NSRT figures from the committed JSON
  :data:`doc_sources.CONTROL_FIGURES` (docs/guide/control.md includes it;
  :func:`nsrt_sim.studies.control.docs.figures_md`), ``control_compliant.md`` the same
  on the compliant plant (:data:`doc_sources.CONTROL_COMPLIANT_FIGURES`).

It also escapes the ``|`` of the package's docstrings (``|x|`` for absolute values, which
reStructuredText reads as substitutions) before numpydoc reads them, and hands sphinx-argparse
a copy of the CLI parser with the same escaping and without the epilogs (:func:`cli_parser`).

The functions that build the text are pure (:func:`toml_comments`, :func:`key_tables`,
:func:`catalog_rst`, :func:`tolerances_rst`, :func:`fields_rst`, :func:`benchmark_rst`,
:func:`escape_bars`) so ``tests/test_docs.py`` calls them without Sphinx on inputs whose
output it knows. A file is rewritten only when its text changes.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import doc_sources
import guide_runs

REPO = Path(__file__).resolve().parents[2]
OUT = Path(__file__).resolve().parents[1] / "_generated"


def resolve(spec: str) -> Any:
    """The object named by ``"module:attribute"`` (or a module for a bare ``"module"``)."""
    module, _, attr = spec.partition(":")
    obj = importlib.import_module(module)
    return getattr(obj, attr) if attr else obj


# --------------------------------------------------------------------------- TOML comments

@dataclass(frozen=True)
class TomlComments:
    """Comments of one TOML file: ``tables[name]`` the comment block under ``[name]``,
    ``keys[(table, key)]`` the comment of ``key = value`` in ``[table]`` (in file order),
    ``order`` the table headers in file order."""

    tables: dict[str, str]
    keys: dict[tuple[str, str], str]
    order: tuple[str, ...] = ()


def _value_comment(lines: list[str], key: str) -> tuple[str, int] | None:
    """The trailing comment of the ``key = value`` that starts ``lines[0]`` (the value may
    run over several lines) and the number of lines the value takes, or None when the
    lines never form one valid TOML value.

    A ``#`` inside a string value is not a comment: a split is accepted only where the text
    before it parses as TOML and holds ``key``.
    """
    for n in range(1, len(lines) + 1):
        head, last = "\n".join(lines[:n - 1]), lines[n - 1]
        positions = [i for i, c in enumerate(last) if c == "#"] + [len(last)]
        for pos in positions:
            try:
                doc = tomllib.loads(f"{head}\n{last[:pos]}" if head else last[:pos])
            except tomllib.TOMLDecodeError:
                continue
            if key in doc:
                return last[pos + 1:].strip(), n
    return None


def toml_comments(path: Path) -> TomlComments:
    """Read the table and key comments of the TOML file ``path`` (:class:`TomlComments`).

    A table's description is the block of ``#`` lines right under its ``[table]`` header;
    a key's is the comment after its value, else the ``#`` lines right above it.
    """
    lines = path.read_text(encoding="utf-8").splitlines()
    tables: dict[str, str] = {}
    keys: dict[tuple[str, str], str] = {}
    table, under_header, block = "", False, []
    order: list[str] = []
    i = 0
    while i < len(lines):
        s = lines[i].strip()
        i += 1
        if s.startswith("#"):
            block.append(s.lstrip("#").strip())
            continue
        if under_header and block:
            tables[table] = " ".join(block)
            block, under_header = [], False
        if not s:
            block = []
            continue
        if s.startswith("[") and not s.startswith("[["):
            table, under_header, block = s.split("]", 1)[0].strip("[ "), True, []
            order.append(table)
            continue
        under_header = False
        if "=" in s:
            key = s.split("=", 1)[0].strip().strip('"')
            found = _value_comment(lines[i - 1:i + 39], key)
            if found is not None:
                comment, n = found
                i += n - 1
                text = comment or " ".join(block)
                if text:
                    keys.setdefault((table, key), text)
        block = []
    return TomlComments(tables, keys, tuple(order))


# --------------------------------------------------------------------------- key tables

def _rst_escape(text: str) -> str:
    for c in ("\\", "*", "`", "|", "_"):
        text = text.replace(c, "\\" + c)
    return text


def _ordered(names: object, preferred: list[str]) -> list[str]:
    """``names`` in the order of ``preferred`` (a documented file's order), then sorted."""
    names = set(names)
    first = [n for n in dict.fromkeys(preferred) if n in names]
    return first + sorted(names - set(first))


def key_tables(title: str, spec: str, known: dict[str, frozenset[str]],
               comments: list[TomlComments], sources: list[str],
               own: dict[str, str] | None = None) -> str:
    """The reStructuredText of one key list: a section per table, a row per key, tables and
    keys in the order of the first documented file (the rest sorted after them).

    Parameters
    ----------
    title : str
        The section title.
    spec : str
        ``module:attribute`` of ``known`` (named on the page).
    known : dict of str to frozenset of str
        Table name (``""`` the top level, ``"a.b"`` a sub-table) to its keys.
    comments : list of TomlComments
        The documented files' comments, the first file's description winning.
    sources : list of str
        The documented files, relative to the repository (named on the page).
    own : dict of str to str, optional
        Tables whose keys another module checks (name to ``module:function``): their keys
        are taken from the documented files and the reader's docstring is quoted.
    """
    out = [title, "-" * len(title), ""]
    out += [f"The keys are the reader's list ``{spec.replace(':', '.')}``; the descriptions "
            "are the comments of " + ", ".join(f"``{s}``" for s in sources) + " (—: no "
            "comment there).", ""]
    own = own or {}
    file_tables = [t for c in comments for t in c.order]
    top = sorted(known.get("", ()))
    if top:
        loose = [k for k in top if k not in known and k not in own]  # top-level keys
        if loose:
            out += ["Top level", "~" * 9, ""] + _key_rows("", loose, comments)
        else:
            out += ["Tables: " + ", ".join(f"``[{k}]``" for k in _ordered(top, file_tables))
                    + ".", ""]
    for name in _ordered((set(known) | set(own)) - {""}, file_tables):
        head = f"[{name}]"
        out += [head, "~" * len(head), ""]
        desc = next((c.tables[name] for c in comments if name in c.tables), "")
        if desc:
            out += [_rst_escape(desc), ""]
        if name in own:
            doc = inspect.getdoc(resolve(own[name])) or ""
            summary = doc.split("\n\n", 1)[0].replace("\n", " ")
            out += [f"Read by ``{own[name].replace(':', '.')}``: " + summary, ""]
            keys = {k for c in comments for (t, k) in c.keys if t == name}
        else:
            keys = known[name]
        out += _key_rows(name, keys, comments)
    return "\n".join(out) + "\n"


def _key_rows(table: str, keys: object, comments: list[TomlComments]) -> list[str]:
    keys = _ordered(keys, [k for c in comments for (t, k) in c.keys if t == table])
    rows = [".. list-table::", "   :header-rows: 1", "   :widths: 25 75", "",
            "   * - key", "     - description (units)"]
    for k in keys:
        desc = next((c.keys[(table, k)] for c in comments if (table, k) in c.keys), "—")
        rows += [f"   * - ``{k}``", f"     - {_rst_escape(desc)}"]
    return rows + [""]


def parameters_rst() -> str:
    """The parameter-file reference page (every :data:`doc_sources.KEY_LISTS` entry)."""
    parts = [".. This file is generated by docs/_ext/nsrt_generate.py; do not edit.", ""]
    for i, (title, spec, files) in enumerate(doc_sources.KEY_LISTS):
        files = [files] if isinstance(files, str) else list(files)
        comments = [toml_comments(REPO / f) for f in files]
        own = doc_sources.OWN_KEY_TABLES if i == 0 else None
        parts.append(key_tables(title, spec, resolve(spec), comments, files, own))
    return "\n".join(parts)


# --------------------------------------------------------------------------- results

def fields_rst(fields: dict[str, tuple[str, str]]) -> str:
    """The result fields as a table: field, unit, description.

    Parameters
    ----------
    fields : dict of str to (str, str)
        Field name to (unit, description), as ``nsrt_sim.results.FIELD_UNITS``.
    """
    out = [".. This file is generated by docs/_ext/nsrt_generate.py; do not edit.", "",
           ".. list-table::", "   :header-rows: 1", "   :widths: 25 10 65", "",
           "   * - field", "     - unit", "     - description"]
    for name, (unit, text) in fields.items():
        out += [f"   * - ``{name}``", f"     - {_rst_escape(unit)}", f"     - {_rst_escape(text)}"]
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- validation

def catalog_rst(cases: list[Any]) -> str:
    """The validation catalog as tables: the compared cases, then the measured effects.

    Parameters
    ----------
    cases : list of validation.cases.Case
        The catalog (``name``, ``kind``, ``reference``/``test`` runs with a ``label``,
        ``fields`` as (field, relative tolerance), ``bounds`` as (field, tolerance, unit),
        ``quick``, ``reason``).
    """
    out = [".. This file is generated by docs/_ext/nsrt_generate.py; do not edit.", "",
           ".. list-table::", "   :header-rows: 1", "   :widths: 28 22 36 14", "",
           "   * - case", "     - reference vs test", "     - fields: tolerance",
           "     - ``--quick``"]
    reasons: dict[str, int] = {}
    for c in cases:
        if c.kind == "effect":
            continue
        tols: dict[str, list[str]] = {}
        for f, tol in c.fields:
            tols.setdefault(f"{tol:g} of peak", []).append(f"``{f}``")
        for f, tol, unit in c.bounds:
            tols.setdefault(f"{tol:g} {unit}", []).append(f"``{f}``")
        text = "; ".join(", ".join(fs) + ": " + t for t, fs in tols.items())
        n = reasons.setdefault(c.reason, len(reasons) + 1)
        out += [f"   * - ``{c.name}``",
                f"     - {_rst_escape(c.reference.label)} vs {_rst_escape(c.test.label)}",
                f"     - {text} (reason {n})", f"     - {'yes' if c.quick else ''}"]
    out += ["", "Reasons given for the tolerances:", ""]
    out += [f"{n}. {_rst_escape(r)}" for r, n in reasons.items()]
    effects = [c for c in cases if c.kind == "effect"]
    if effects:
        out += ["", "Measured modelling effects (status ``info``, never pass or fail):", ""]
        out += [f"- ``{c.name}``: {_rst_escape(c.test.label)} minus "
                f"{_rst_escape(c.reference.label)}" for c in effects]
    return "\n".join(out) + "\n"


def tolerances_rst(module: str, values: dict[str, float], docs: dict[str, str]) -> str:
    """The tolerance constants as a table: name, value, what the value rests on.

    Parameters
    ----------
    module : str
        The module that defines them (named on the page).
    values : dict of str to float
        Constant name to value, in definition order.
    docs : dict of str to str
        Constant name to its ``#:`` comment; a constant without one shares the comment of
        the constant before it (one comment above two assignments).
    """
    out = [".. list-table::", "   :header-rows: 1", "   :widths: 25 10 65", "",
           "   * - constant", "     - value", "     - what it rests on"]
    prev = None
    for name, value in values.items():
        if docs.get(name):
            text = _rst_escape(" ".join(docs[name].split()))
        else:
            text = f"as ``{prev}``" if prev else "—"
        out += [f"   * - ``{module}.{name}``", f"     - {value:g}", f"     - {text}"]
        prev = name
    return "\n".join(out) + "\n"


def validation_tolerances_rst() -> str:
    """The ``TOL_*`` constants of :data:`doc_sources.VALIDATION_TOLERANCES` with their
    ``#:`` comments (:func:`tolerances_rst`)."""
    from sphinx.pycode import ModuleAnalyzer  # only at build time

    module = doc_sources.VALIDATION_TOLERANCES
    values = {n: v for n, v in vars(resolve(module)).items() if n.startswith("TOL_")}
    attr_docs = ModuleAnalyzer.for_module(module).find_attr_docs()
    docs = {name: " ".join(lines) for (scope, name), lines in attr_docs.items() if not scope}
    return tolerances_rst(module, values, docs)


def validation_rst() -> str:
    """The catalog of :data:`doc_sources.VALIDATION_PARAMS` (:func:`catalog_rst`)."""
    cases = resolve(doc_sources.VALIDATION_CATALOG)(resolve(doc_sources.VALIDATION_PARAMS))
    return catalog_rst(cases)


# --------------------------------------------------------------------------- benchmarks

def _num(x: float | None) -> str:
    """4 significant digits; from 10 000 on a whole number with thin-space thousands."""
    if x is None:
        return "—"
    if abs(x) >= 1e4:
        return f"{x:,.0f}".replace(",", "\u2009")
    return f"{x:.4g}"


def benchmark_rst(name: str, data: dict[str, Any]) -> str:
    """One benchmark file (``python -m benchmarks`` output) as a section with a table.

    Parameters
    ----------
    name : str
        The file, relative to the repository (the section title).
    data : dict
        The parsed JSON: ``date``, ``machine``, ``repeat``, ``load_average_start``,
        ``load_average_end`` and ``figures`` (name to ``description``, ``unit``,
        ``median``, ``runs``, ``cpu_median``, ``target``, ``higher_is_better``, ``met``).
    """
    m = data.get("machine", {})
    out = [f"``{name}``", "-" * (len(name) + 4), ""]
    out += [f"Taken {data.get('date', '?')} on {m.get('cpu_count', '?')} cores "
            f"({m.get('platform', '?')}); Python {m.get('python', '?')}, numpy "
            f"{m.get('numpy', '?')}, scipy {m.get('scipy', '?')}, MuJoCo "
            f"{m.get('mujoco', '?')}; each figure the median of {data.get('repeat', '?')} "
            f"runs; load average {data.get('load_average_start', ['?'])[0]} at the start, "
            f"{data.get('load_average_end', ['?'])[0]} at the end.", ""]
    out += [".. list-table::", "   :header-rows: 1", "   :widths: 20 38 10 10 12 10", "",
            "   * - figure", "     - what is measured", "     - unit", "     - median",
            "     - runs (min – max)", "     - target"]
    for key, f in data.get("figures", {}).items():
        runs = f.get("runs") or []
        rng = f"{_num(min(runs))} – {_num(max(runs))}" if runs else "—"
        if f.get("target") is None:
            target = "—"
        else:
            met = {True: "met", False: "not met", None: ""}[f.get("met")]
            target = (("≥ " if f.get("higher_is_better") else "≤ ") + _num(f["target"])
                      + (f" ({met})" if met else ""))
        out += [f"   * - ``{key}``", f"     - {_rst_escape(f.get('description', ''))}",
                f"     - {f.get('unit', '')}", f"     - {_num(f.get('median'))}",
                f"     - {rng}", f"     - {target}"]
    return "\n".join(out) + "\n"


def benchmarks_rst() -> str:
    """The benchmarks page body (every file of :data:`doc_sources.BENCHMARK_FILES`)."""
    parts = [".. This file is generated by docs/_ext/nsrt_generate.py; do not edit.", ""]
    for name in doc_sources.BENCHMARK_FILES:
        path = REPO / name
        if path.exists():
            parts.append(benchmark_rst(name, json.loads(path.read_text(encoding="utf-8"))))
        else:
            parts += [f"``{name}`` does not exist: run ``python -m benchmarks``.", ""]
    return "\n".join(parts)


def _vec_md(v: Any, fmt: str = "{:.3g}") -> str:
    return "(" + ", ".join(fmt.format(float(x)) for x in v) + ")"


def stiffness_md(name: str, data: dict[str, Any]) -> str:
    """The stiffness study's figures (``figures.json`` of ``nsrt-sim stiffness``) as
    Markdown tables: per hold the sag and tilt on the focus-correction path at the printed
    elevations, then the look-up-table fit, modes and compliance.

    Parameters
    ----------
    name : str
        The JSON file, relative to the repository (quoted under the tables).
    data : dict
        The parsed JSON (:func:`nsrt_sim.studies.stiffness.report.figures`).
    """
    p = data["params"]
    out = ["<!-- This file is generated by docs/_ext/nsrt_generate.py; do not edit. -->", "",
           f"Figures of `{p['file']}` ({p['name']}"
           + (", ESTIMATE values" if p.get("estimate") else "")
           + f"), {data['engine']} engine, servo {data['servo']['frequency_hz']:g} Hz "
           f"(damping ratio {data['servo']['damping_ratio']:g}); from `{name}`.", ""]
    for hold, h in data["holds"].items():
        out += [f"**{hold} hold**, vertex sag relative to the rigid pose on the "
                "focus-correction path:", "",
                "| E (deg) | sag x, y, z (µm) | tilt x, y, z (µrad) | leg deflections (µm) |",
                "|---|---|---|---|"]
        for e, sag in h["sag_um"].items():
            out.append(f"| {e} | {_vec_md(sag, '{:.2f}')} | "
                       f"{_vec_md(h['tilt_urad'][e], '{:.2f}')} | "
                       f"{_vec_md(h['leg_deflection_um'][e], '{:.1f}')} |")
        c = h.get("corners") or {}
        rows = [
            ("`[focus_correction]` correction `sin_coeff`",
             _vec_md(h["correction_sin_coeff_m"], "{:.4g}") + " m"),
            ("`[focus_correction]` correction `cos_coeff`",
             _vec_md(h["correction_cos_coeff_m"], "{:.4g}") + " m"),
            ("fit residual rms / max (x, y, z)", f"{_vec_md(h['residual_rms_um'])} / "
             f"{_vec_md(h['residual_max_um'])} µm"),
            ("tilt the table cannot hold", f"{h['tilt_max_urad']:.3g} µrad at E = "
             f"{h['tilt_max_elevation_deg']:g} deg"),
            ("lowest structural mode (home)", f"{h['lowest_frequency_hz']:.4g} Hz, damping "
             f"ratio {h['lowest_frequency_damping']:.3g}, E = "
             f"{h['lowest_frequency_elevation_deg']:g} deg"),
            ("softest direction at the vertex (home)", f"{h['softest_um_per_kn']:.4g} µm/kN "
             f"along {_vec_md(h['softest_direction'], '{:.3f}')} (next "
             f"{h['middle_um_per_kn']:.4g} µm/kN)"),
            ("stiffest direction at the vertex (home)", f"{h['stiffest_um_per_kn']:.4g} "
             f"µm/kN along {_vec_md(h['stiffest_direction'], '{:.3f}')}"),
            ("largest rotational compliance (home)",
             f"{h['rotational_softest_urad_per_knm']:.4g} µrad/(kN m)")]
        if hold != "locked":
            rows.insert(5, ("lowest mode of all (the servo's own)",
                            f"{h['lowest_any_frequency_hz']:.4g} Hz, damping ratio "
                            f"{h['lowest_any_damping']:.3g}"))
        if c:
            rows += [("softest over the workspace corners", f"{c['softest_um_per_kn']:.4g} "
                      f"µm/kN at {c['softest_corner']}"),
                     ("stiffest over the workspace corners", f"{c['stiffest_um_per_kn']:.4g} "
                      f"µm/kN at {c['stiffest_corner']}"),
                     ("lowest mode over the workspace corners",
                      f"{c['lowest_frequency_hz']:.4g} Hz at {c['lowest_frequency_corner']}")]
        out += ["", "| figure | value |", "|---|---|"]
        out += [f"| {k} | {v} |" for k, v in rows]
        out.append("")
    chk = data.get("mujoco_check")
    if chk:
        parts = [f"{hold}: " + ", ".join(f"{k} {v:.2g}" for k, v in h.items())
                 for hold, h in chk["hold"].items()]
        out += ["MuJoCo check (largest relative differences): " + "; ".join(parts)
                + f"; tolerance {chk['tolerance']:g}: "
                + ("passed." if chk["passed"] else "FAILED."), ""]
    return "\n".join(out)


def stiffness_page() -> str:
    """The generated part of docs/guide/stiffness.md (:data:`doc_sources.STIFFNESS_FIGURES`)."""
    path = REPO / doc_sources.STIFFNESS_FIGURES
    if not path.exists():
        return (f"`{doc_sources.STIFFNESS_FIGURES}` does not exist: run `nsrt-sim stiffness "
                "--mujoco` and copy its `figures.json` there.\n")
    return stiffness_md(doc_sources.STIFFNESS_FIGURES,
                        json.loads(path.read_text(encoding="utf-8")))


def guide_pages(record: dict[str, Any]) -> dict[str, str]:
    """The guide pages' generated includes, file name to Markdown: one per run of
    :data:`guide_runs.RUNS` (:func:`guide_runs.console_md`) and one per table of
    :data:`guide_runs.CHECK_TABLES` (:func:`guide_runs.checks_md`, from the ``validate``
    run); a run missing from ``record`` gives a page that says how to record it.

    Parameters
    ----------
    record : dict
        The parsed ``docs/data/guide_runs.json`` (``runs``: name to the run's record).
    """
    runs = record.get("runs", {})
    pages = {}
    for run in guide_runs.RUNS:
        entry = runs.get(run.name)
        pages[f"{run.name}.md"] = (guide_runs.console_md(run, entry) if entry else
                                   f"`{run.name}` is not recorded: run `python "
                                   f"docs/_ext/guide_runs.py --write {run.name}`.\n")
    validate = runs.get("validate", {})
    for name, selectors in guide_runs.CHECK_TABLES.items():
        pages[f"{name}.md"] = guide_runs.checks_md(validate.get("checks", []),
                                                   list(selectors), validate or None)
    return pages
#: Rows of the calibration table: (JSON key, heading, format).
CALIBRATION_ROWS = (
    ("poses", "measured poses", "{:d}"),
    ("unidentifiable", "unidentifiable combinations", "{:d}"),
    ("residual_rms_um", "residual RMS (µm)", "{:.1f}"),
    ("vertex_before_max_um", "vertex error before, max over the corners (µm)", "{:.1f}"),
    ("vertex_after_max_um", "vertex error after, max over the corners (µm)", "{:.1f}"),
    ("vertex_after_predicted_max_um", "predicted standard error after, max (µm)", "{:.1f}"),
    ("cv_before_rms_um", "cross-validated vertex error before, RMS (µm)", "{:.1f}"),
    ("cv_after_rms_um", "cross-validated vertex error after, RMS (µm)", "{:.1f}"),
)
#: Columns of the calibration table: (JSON key, heading).
CALIBRATION_CASES = (("selected", "selected poses"), ("selected_prior", "selected, prior"),
                     ("corners", "64 corners"), ("corners_prior", "64 corners, prior"))


def calibration_md(source: str, data: dict[str, Any]) -> str:
    """The calibration figures (``python -m nsrt_sim.studies.calibration.figures``) as a
    Markdown table, one column per case."""
    out = [f"<!-- generated from {source} by docs/_ext/nsrt_generate.py -->", "",
           f"NSRT, seed {data['seed']}, tracker noise {data['tracker_position_um']:g} µm and "
           f"{data['tracker_angle_urad']:g} µrad per coordinate; the selection's product "
           f"index {data['selection']['index']:.4g} against {data['selection']['random_index']:.4g}"
           " for as many random candidates.", "",
           "| | " + " | ".join(h for _k, h in CALIBRATION_CASES) + " |",
           "|---|" + "---|" * len(CALIBRATION_CASES)]
    for key, head, fmt in CALIBRATION_ROWS:
        out.append(f"| {head} | " + " | ".join(fmt.format(data[c][key])
                                               for c, _h in CALIBRATION_CASES) + " |")
    return "\n".join(out) + "\n"


def calibration_page() -> str:
    """The generated part of docs/guide/calibrate.md (:data:`doc_sources.CALIBRATION_FIGURES`)."""
    path = REPO / doc_sources.CALIBRATION_FIGURES
    if not path.exists():
        return (f"`{doc_sources.CALIBRATION_FIGURES}` does not exist: run `python -m "
                "nsrt_sim.studies.calibration.figures`.\n")
    return calibration_md(doc_sources.CALIBRATION_FIGURES,
                          json.loads(path.read_text(encoding="utf-8")))
def control_page(name: str = doc_sources.CONTROL_FIGURES, option: str = "") -> str:
    """A generated part of docs/guide/control.md: the figures of the committed JSON
    ``name`` (:data:`doc_sources.CONTROL_FIGURES`, or the compliant plant's with
    ``option`` ``--plant-compliant``)."""
    from nsrt_sim.studies.control.docs import figures_md

    path = REPO / name
    if not path.exists():
        return (f"`{name}` does not exist: run `python -m nsrt_sim.studies.control.docs"
                f"{' ' + option if option else ''}`.\n")
    return figures_md(name, json.loads(path.read_text(encoding="utf-8")))


def changelog_md() -> str:
    """The change-log page's Markdown: a copy of ``CHANGELOG.md`` (under a ``# Changelog``
    title when it has no title of its own), or a sentence that there is none."""
    path = REPO / doc_sources.CHANGELOG
    if not path.exists():
        return ("# Changelog\n\nThe repository has no `" + doc_sources.CHANGELOG + "` yet: "
                "the git history is the record of changes.\n")
    text = path.read_text(encoding="utf-8")
    return text if text.lstrip().startswith("# ") else "# Changelog\n\n" + text


def _subparsers(parser: Any) -> dict[str, Any]:
    """The sub-commands of an ``argparse`` parser, name to parser (``{}`` without any)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def cli_parser() -> argparse.ArgumentParser:
    """The parser of :data:`doc_sources.CLI_PARSER` as sphinx-argparse should read it.

    sphinx-argparse reads help texts and epilogs as reStructuredText; the parser's are plain
    text. Bars in help texts are escaped (:func:`escape_bars`) and the epilogs (examples,
    exit codes) removed: :func:`cli_rst` adds them back as literal blocks.
    """
    parser = resolve(doc_sources.CLI_PARSER)()
    todo = [parser]
    while todo:
        p = todo.pop()
        p.epilog = None
        for action in p._actions:
            if action.help and action.help is not argparse.SUPPRESS:
                action.help = escape_bars(action.help)
        todo += list(_subparsers(p).values())
    return parser


def cli_rst() -> str:
    """The ``.. argparse::`` directive over :func:`cli_parser`, with each command's epilog
    (its examples and exit codes) as a literal block after the command's description
    (sphinx-argparse's ``NAME : @after`` nested content)."""
    lines = [".. This file is generated by docs/_ext/nsrt_generate.py; do not edit.", "",
             ".. argparse::", "   :module: nsrt_generate", "   :func: cli_parser",
             "   :prog: nsrt-sim", "   :nodefault:", ""]
    for name, sub in _subparsers(resolve(doc_sources.CLI_PARSER)()).items():
        if not sub.epilog:
            continue
        lines += [f"   {name} : @after", "      .. code-block:: text", ""]
        lines += ["         " + line if line.strip() else "" for line in sub.epilog.splitlines()]
        lines.append("")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- docstrings

def escape_bars(line: str) -> str:
    """``line`` with every ``|`` outside inline literals escaped.

    The package's docstrings write absolute values and norms as ``|x|``, which
    reStructuredText would read as substitution references; they use no substitutions, line
    blocks or grid tables, so every bar outside a ``double-backquoted`` literal is text.
    """
    parts = line.split("``")
    for i in range(0, len(parts), 2):  # outside the literals
        parts[i] = parts[i].replace("\\|", "|").replace("|", "\\|")
    return "``".join(parts)


def escape_docstring(app: Any, what: str, name: str, obj: Any, options: Any,
                     lines: list[str]) -> None:
    """The ``autodoc-process-docstring`` hook: :func:`escape_bars` on every line."""
    lines[:] = [escape_bars(line) for line in lines]


# --------------------------------------------------------------------------- Sphinx hook

def _write(path: Path, text: str) -> None:
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def generate(app: Any = None) -> None:
    """Write every generated page into ``docs/_generated/`` (the ``builder-inited`` hook)."""
    OUT.mkdir(exist_ok=True)
    _write(OUT / "parameters.rst", parameters_rst())
    _write(OUT / "benchmarks.rst", benchmarks_rst())
    _write(OUT / "changelog.md", changelog_md())
    _write(OUT / "stiffness.md", stiffness_page())
    _write(OUT / "calibration.md", calibration_page())
    _write(OUT / "control.md", control_page())
    _write(OUT / "control_compliant.md", control_page(doc_sources.CONTROL_COMPLIANT_FIGURES,
                                                      "--plant-compliant"))
    _write(OUT / "cli.rst", cli_rst())
    _write(OUT / "validation.rst", validation_rst())
    _write(OUT / "tolerances.rst", validation_tolerances_rst())
    _write(OUT / "result_fields.rst", fields_rst(resolve(doc_sources.RESULT_FIELDS)))
    record_path = REPO / guide_runs.RECORD
    record = (json.loads(record_path.read_text(encoding="utf-8")) if record_path.exists()
              else {})
    (OUT / "guide").mkdir(exist_ok=True)
    for name, text in guide_pages(record).items():
        _write(OUT / "guide" / name, text)


def setup(app: Any) -> dict[str, Any]:
    app.connect("builder-inited", generate)
    # before numpydoc (priority 500) turns the sections into reST
    app.connect("autodoc-process-docstring", escape_docstring, priority=400)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
