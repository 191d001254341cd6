"""The documentation site's sources cover the package, and its generators say what the
data says (docs/conf.py, docs/_ext/).

The fast tests read the sources and call the generators' pure functions without Sphinx;
``test_site_builds`` (slow) builds the whole site with warnings as errors, as CI does.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS / "_ext"))

import doc_sources  # noqa: E402  (docs/_ext on the path first)
import nsrt_generate  # noqa: E402

#: the CLI's parser, from the one list of import paths (docs/_ext/doc_sources.py)
build_parser = nsrt_generate.resolve(doc_sources.CLI_PARSER)

# --------------------------------------------------------------------------- API pages

def _api_listing() -> dict[str, set[str]]:
    """Module -> the names the API pages list under its ``currentmodule`` (autosummary)."""
    listed: dict[str, set[str]] = {}
    for page in sorted((DOCS / "api").glob("*.rst")):
        module, in_summary = None, False
        for line in page.read_text().splitlines():
            m = re.match(r"\.\. currentmodule:: (\S+)", line)
            if m:
                module, in_summary = m.group(1), False
                listed.setdefault(module, set())
                continue
            if line.startswith(".. autosummary::"):
                in_summary = True
                continue
            if in_summary:
                s = line.strip()
                if line and not line.startswith(" "):
                    in_summary = False
                elif s and not s.startswith(":") and module is not None:
                    listed[module].add(s)
    return listed


def _public_callables(module: str) -> dict[str, object]:
    """A module's public functions and classes: its ``__all__``, else those it defines."""
    mod = importlib.import_module(module)
    if hasattr(mod, "__all__"):
        names = list(mod.__all__)
    else:
        names = [n for n, o in vars(mod).items()
                 if not n.startswith("_") and getattr(o, "__module__", None) == module]
    return {n: getattr(mod, n) for n in names
            if inspect.isfunction(getattr(mod, n)) or inspect.isclass(getattr(mod, n))}


def test_every_public_function_of_the_api_modules_is_on_an_api_page():
    listed = _api_listing()
    documented = {id(getattr(importlib.import_module(m), n))
                  for m, names in listed.items() for n in names}
    missing = []
    for module in doc_sources.API_MODULES:
        assert module in listed, f"no API page has '.. currentmodule:: {module}'"
        for name, obj in _public_callables(module).items():
            # a re-export (validation.sweep.MotionError) counts where its object is listed
            if name not in listed[module] and id(obj) not in documented:
                missing.append(f"{module}.{name}")
    assert not missing, f"not on any docs/api page: {missing}"


def test_every_name_on_the_api_pages_exists():
    # a renamed or moved function must not leave a stale entry (autosummary would warn)
    for module, names in _api_listing().items():
        mod = importlib.import_module(module)
        for name in names:
            assert hasattr(mod, name), f"docs/api lists {module}.{name}, which does not exist"


def test_the_brief_entry_points_are_documented():
    listed = _api_listing()
    required = {
        "analytic": {"inverse_dynamics", "forward_kinematics"},
        "nsrt_sim.params": {"load_params", "without_drive"},
        "nsrt_sim.results": {"Result"},
        "nsrt_sim.driver": {"inverse", "simulate"},
        "nsrt_sim.mjcf": {"build", "to_xml", "write_xml"},
        "nsrt_sim.trajectory": {"static", "sinusoid", "default_motion", "min_jerk", "slew",
                                "track", "from_csv", "to_csv"},
    }
    for module, names in required.items():
        assert names <= listed.get(module, set()), (module, names - listed.get(module, set()))
    assert any(m.startswith("validation.") for m in listed)


# --------------------------------------------------------------------------- commands

def test_every_subcommand_has_a_user_guide_page_and_the_cli_page_is_generated():
    commands = list(nsrt_generate._subparsers(build_parser()))
    assert "validate" in commands and len(commands) >= 5
    guide = "\n".join(p.read_text() for p in (DOCS / "guide").glob("*.md"))
    toc = (DOCS / "guide" / "index.md").read_text()
    for name in commands:  # a guide page titled with the command
        assert re.search(rf"^# .*`nsrt-sim {name}`", guide, re.M), name
    for page in (DOCS / "guide").glob("*.md"):
        if page.name != "index.md":
            assert re.search(rf"^{page.stem}$", toc, re.M), f"{page.name} not in the guide toctree"
    cli = nsrt_generate.cli_rst()
    assert ".. argparse::" in cli and ":func: cli_parser" in cli
    for name in commands:
        sub = nsrt_generate._subparsers(build_parser())[name]
        if sub.epilog:  # every command's examples are on the CLI page, line by line
            block = cli.split(f"\n   {name} : @after\n      .. code-block:: text\n\n", 1)[1]
            for line in sub.epilog.splitlines():
                assert line.strip() == "" or block.startswith("         " + line), line
                block = block.split("\n", 1)[1] if line.strip() else block.lstrip("\n")


def test_cli_parser_for_the_docs_keeps_every_option_and_escapes_bars():
    docs_parser, real = nsrt_generate.cli_parser(), build_parser()
    d_subs, r_subs = nsrt_generate._subparsers(docs_parser), nsrt_generate._subparsers(real)
    assert d_subs.keys() == r_subs.keys()
    for name, sub in r_subs.items():
        d_actions = {a.dest: a for a in d_subs[name]._actions}
        assert d_subs[name].epilog is None
        for a in sub._actions:
            assert a.dest in d_actions, (name, a.dest)
            if a.help:
                # unescaping gives the parser's own text back
                assert d_actions[a.dest].help.replace("\\|", "|") == a.help
                assert "|" not in d_actions[a.dest].help.replace("\\|", "")


# --------------------------------------------------------------------------- generators

def test_escape_bars_outside_literals_only():
    assert nsrt_generate.escape_bars("max |diff| of ``|x|``") == "max \\|diff\\| of ``|x|``"
    # idempotent: an escaped bar is not escaped twice
    once = nsrt_generate.escape_bars("|a|")
    assert nsrt_generate.escape_bars(once) == once == "\\|a\\|"


def test_toml_comments_of_tables_and_keys(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text(
        "# file header, not a table's\n\n"
        "[alpha]\n# Alpha table,\n# two lines.\n"
        "a = 1.0          # m, first\n"
        's = "has # hash" # the string keeps its hash\n'
        "\n# above b\nb = [\n  [1, 2],\n  [3, 4],\n]   # kg, multi-line\n"
        "[beta]\nc = 2\n# stray\n")
    c = nsrt_generate.toml_comments(path)
    assert c.tables == {"alpha": "Alpha table, two lines."}
    assert c.keys == {("alpha", "a"): "m, first", ("alpha", "s"): "the string keeps its hash",
                      ("alpha", "b"): "kg, multi-line"}
    assert c.order == ("alpha", "beta")


def test_parameter_reference_lists_every_known_key():
    text = nsrt_generate.parameters_rst()
    for _title, spec, _files in doc_sources.KEY_LISTS:
        for table, keys in nsrt_generate.resolve(spec).items():
            if table:
                assert f"[{table}]" in text, table
            for key in keys:
                assert f"``{key}``" in text or f"``[{key}]``" in text, (table, key)
    for table in doc_sources.OWN_KEY_TABLES:
        assert f"[{table}]" in text
    # one section per table, each key once in its table (two documented files set the same)
    titles = "|".join(re.escape(t) for t, _s, _f in doc_sources.KEY_LISTS)
    lists = re.split(rf"^(?:{titles})\n-+$", text, flags=re.M)[1:]
    assert len(lists) == len(doc_sources.KEY_LISTS)
    for one in lists:
        heads = re.findall(r"^\[(\S+)\]\n~+$", one, re.M)
        assert len(heads) == len(set(heads)) and "meta" in heads, heads
    for section in re.split(r"^\[\S+\]\n~+$", text, flags=re.M):
        rows = re.findall(r"^   \* - ``(\w+)``$", section, re.M)
        assert len(rows) == len(set(rows)), rows
    # descriptions: trailing comments of models/nsrt.toml, then of models/tsai2000.toml
    # (rst-escaped), and a reader's docstring for a table it checks itself
    assert "m, d\\_el: the elevation axis passes through (0, 0, d\\_el) in B (ESTIMATE)" in text
    assert "   * - ``gravity_vector``\n     - m/s^2, in base coordinates" in text
    assert "Read by ``nsrt_sim.params.workspace.joint_limits_from_table``" in text


def test_benchmark_table_comes_from_the_json():
    data = {"date": "2026-01-02", "repeat": 3, "machine": {"cpu_count": 2},
            "load_average_start": [0.5], "load_average_end": [0.7],
            "figures": {"f1": {"description": "one thing", "unit": "samples/s",
                               "median": 1234.5678, "runs": [1000.0, 1234.5678, 1500.0],
                               "target": 2000.0, "higher_is_better": True, "met": False}}}
    text = nsrt_generate.benchmark_rst("b.json", data)
    assert "``f1``" in text and "one thing" in text
    assert "     - samples/s\n     - 1235\n" in text   # the median, 4 significant digits
    assert "1000 – 1500" in text                         # smallest and largest run
    assert "≥ 2000 (not met)" in text
    data["figures"]["f1"].update(median=123456.7, target=None, met=None)
    text = nsrt_generate.benchmark_rst("b.json", data)
    assert "     - 123\u2009457\n" in text and "     - —\n" in text
    # the committed results: every figure of both files appears
    page = nsrt_generate.benchmarks_rst()
    import json
    for name in doc_sources.BENCHMARK_FILES:
        for key in json.loads((ROOT / name).read_text())["figures"]:
            assert f"``{key}``" in page, key


def test_validation_catalog_page_lists_every_case_with_its_tolerances():
    cases = nsrt_generate.resolve(doc_sources.VALIDATION_CATALOG)(
        nsrt_generate.resolve(doc_sources.VALIDATION_PARAMS))
    text = nsrt_generate.catalog_rst(cases)
    for c in cases:
        assert f"``{c.name}``" in text
        for _field, tol in c.fields:
            assert f"{tol:g} of peak" in text


def test_tolerance_table_shares_a_comment_over_two_constants():
    text = nsrt_generate.tolerances_rst("m", {"TOL_A": 1e-8, "TOL_B": 1e-5, "TOL_C": 2e-5},
                                        {"TOL_A": "round-off |only|", "TOL_B": "two\n lines"})
    assert "``m.TOL_A``\n     - 1e-08\n     - round-off \\|only\\|" in text
    assert "``m.TOL_B``\n     - 1e-05\n     - two lines" in text
    assert "``m.TOL_C``\n     - 2e-05\n     - as ``TOL_B``" in text


@pytest.mark.skipif(importlib.util.find_spec("sphinx") is None, reason="needs the docs extra")
def test_tolerance_page_has_every_tolerance_constant_with_a_text():
    page = nsrt_generate.validation_tolerances_rst()
    names = [n for n in vars(nsrt_generate.resolve(doc_sources.VALIDATION_TOLERANCES))
             if n.startswith("TOL_")]
    assert "TOL_INVERSE" in names  # the module's constants were found
    for name in names:
        assert f"{name}``\n" in page, name
    assert "     - —" not in page
    assert "round-off" in page  # TOL_INVERSE's comment


def test_result_field_table_has_every_field_with_its_unit():
    from nsrt_sim.results import FIELD_UNITS

    text = nsrt_generate.fields_rst(FIELD_UNITS)
    for name, (unit, _text) in FIELD_UNITS.items():
        assert f"   * - ``{name}``\n     - {unit}\n" in text, name
    assert len(re.findall(r"^   \* - ", text, re.M)) == len(FIELD_UNITS) + 1  # + header


def test_changelog_page(tmp_path, monkeypatch):
    monkeypatch.setattr(nsrt_generate, "REPO", tmp_path)
    assert "no `CHANGELOG.md`" in nsrt_generate.changelog_md()
    (tmp_path / "CHANGELOG.md").write_text("## 0.1.0\n\n- first\n")
    assert nsrt_generate.changelog_md() == "# Changelog\n\n## 0.1.0\n\n- first\n"


def test_gallery_examples_have_a_title_and_a_plot():
    examples = sorted((DOCS / "examples").glob("plot_*.py"))
    assert examples, "the gallery has examples"
    for ex in examples:
        src = ex.read_text()
        doc = src.split('"""')[1].strip().splitlines()
        assert len(doc) >= 3 and set(doc[1]) == {"="} and len(doc[1]) == len(doc[0]), ex.name
        assert "plt.show()" in src, ex.name


# --------------------------------------------------------------------------- guide figures

import guide_runs  # noqa: E402  (docs/_ext on the path first)

#: Guide pages other helpers write (their figures are checked when they land).
_OTHER_PAGES = ("calibrate", "control")
_INCLUDE = re.compile(r"```\{include\} \.\./_generated/guide/([\w-]+)\.md\n```")
#: A figure: a number with a decimal point or an exponent and 3 or more significant digits.
_FIGURE = re.compile(r"(?<![\w.])(\d+\.\d+(?:e[-+]?\d+)?|\d+e[-+]?\d+)(?![\w.])")


#: Figures a page may type although a run prints them: definitions, each with its source.
_DEFINITIONS = {"1.96": "the two-sided normal quantile at 95 % (wind.md's bound)"}


def _guide_pages() -> dict[str, str]:
    return {p.name: p.read_text(encoding="utf-8") for p in sorted((DOCS / "guide").glob("*.md"))
            if not p.stem.startswith(_OTHER_PAGES)}


def _record() -> dict:
    import json

    return json.loads((ROOT / guide_runs.RECORD).read_text(encoding="utf-8"))


def _significant(token: str) -> int:
    return len(token.split("e")[0].replace(".", "").lstrip("0"))


def _figures(text: str) -> set[str]:
    return {m for m in _FIGURE.findall(text) if _significant(m) >= 3}


def test_guide_console_blocks_hold_commands_only():
    # A console block a page types may show commands (and their continuation lines), never
    # what they print: that is a generated include of a recorded run.
    for name, text in _guide_pages().items():
        for block in re.findall(r"```[a-z]*\n(.*?)```", text, re.S):
            lines = block.splitlines()
            if not any(line.startswith("$ nsrt-sim") for line in lines):
                continue
            for prev, line in zip([""] + lines[:-1], lines, strict=True):
                assert line.startswith("$ ") or prev.rstrip().endswith("\\"), (name, line)


def test_guide_includes_are_the_recorded_runs_and_every_run_is_shown():
    included = {n for text in _guide_pages().values() for n in _INCLUDE.findall(text)}
    runs = {r.name for r in guide_runs.RUNS}
    assert included <= runs | set(guide_runs.CHECK_TABLES), included - runs
    assert included >= runs | set(guide_runs.CHECK_TABLES), (
        (runs | set(guide_runs.CHECK_TABLES)) - included)


def test_the_record_has_every_run_with_its_command_and_the_commands_parse():
    record = _record()["runs"]
    parser = build_parser()
    for run in guide_runs.RUNS:
        assert run.name in record, f"record it: python docs/_ext/guide_runs.py --write {run.name}"
        entry = record[run.name]
        assert entry["argv"] == list(run.argv), run.name  # the record follows RUNS
        parser.parse_args(entry["argv"])  # a command and options that exist
        assert entry["output"].strip(), run.name
    assert record["validate"]["checks"], "the validate run records its checks"


def test_recording_a_run_again_gives_its_record():
    # the keyhole error is deterministic (no timing in it): recording it again in an empty
    # folder through the console script reproduces the committed output and exit code
    run = guide_runs.run_named("track_keyhole")
    entry = _record()["runs"][run.name]
    again = guide_runs.record(run)
    assert (again["exit_code"], again["output"]) == (entry["exit_code"], entry["output"])


def test_no_guide_page_types_a_recorded_figure():
    # Every figure of 3 or more significant digits that a recorded run printed or measured is
    # shown only through its include: a page that types one has pasted a measurement. The
    # runs' own arguments (inputs such as a declination) are no measurement.
    record = _record()["runs"]
    recorded, inputs = set(), set()
    for entry in record.values():
        recorded |= _figures(entry["output"])
        recorded |= {f for row in entry.get("checks", []) for f in _figures(row["value"])}
        inputs |= _figures(" ".join(entry["argv"]))
    recorded -= inputs | set(_DEFINITIONS)
    for name, text in _guide_pages().items():
        prose = _INCLUDE.sub("", text)
        typed = _figures(prose) & recorded
        assert not typed, (name, sorted(typed))


def test_figure_pattern_counts_significant_digits():
    assert _figures("26.41 um, 1.1e-8, 2e-12, 0.05 m, 5.5e-3, 1e-6, 3.8 N m, 0.000932") == {
        "26.41", "0.000932"}
    assert _figures("a 5.50e-3 b 123.0") == {"5.50e-3", "123.0"}


def test_shown_lines_elide_gaps_and_progress_bars():
    out = "a 1\nsize:  45%|████▌ | 9/20 [00:06<00:04]\nb\nc\n\nd 2\ne"
    assert guide_runs.shown_lines(out, ()) == ["a 1", "b", "c", "d 2", "e"]
    assert guide_runs.shown_lines(out, (r"\d$",)) == ["a 1", "...", "d 2", "..."]


def test_terminal_text_keeps_what_a_terminal_shows():
    assert guide_runs.terminal_text("x\r50%\r100% \ny  \n\n") == "100%\ny"


def test_worst_checks_and_their_table():
    rows = [
        {"case": "nsrt/a/1", "check": "f", "metric": "max|d|", "value": "2e-15",
         "tolerance": "2e-12", "unit": "1", "status": "pass"},
        {"case": "nsrt/a/2", "check": "f", "metric": "max|d|", "value": "-3e-15",
         "tolerance": "2e-12", "unit": "1", "status": "pass"},
        {"case": "nsrt/a/3", "check": "f", "metric": "max|d|", "value": "9",
         "tolerance": "", "unit": "N", "status": "info"},
        {"case": "tsai/a/1", "check": "f", "metric": "max|d|", "value": "1",
         "tolerance": "2e-12", "unit": "1", "status": "fail"},
    ]
    assert guide_runs.worst_checks(rows, r"^nsrt/") == [
        ("f", "max|d|", 3e-15, "nsrt/a/2", "2e-12", "1")]
    assert guide_runs.worst_checks(rows, r"^nsrt/", "info") == [
        ("f", "max|d|", 9.0, "nsrt/a/3", "", "N")]
    table = guide_runs.checks_md(rows, [("g", r"^nsrt/", ""), ("e", r"^nsrt/", "info")])
    assert "| g | `f` | max&#124;d&#124; | 3e-15 | `nsrt/a/2` | 2e-12 |" in table
    assert "| e | `f` | max&#124;d&#124; | 9 N | `nsrt/a/3` | — |" in table


def test_guide_pages_give_every_run_and_table_a_page():
    record = {"runs": {"inspect": {"argv": ["inspect"], "exit_code": 0, "output": "x 1",
                                   "date": "d", "commit": "c", "cpu_count": 2,
                                   "platform": "p", "python": "3"}}}
    pages = nsrt_generate.guide_pages(record)
    assert set(pages) == {f"{r.name}.md" for r in guide_runs.RUNS} | {
        f"{n}.md" for n in guide_runs.CHECK_TABLES}
    assert "```console\n$ nsrt-sim inspect\nx 1\n```" in pages["inspect.md"]
    assert "--write sweep" in pages["sweep.md"]


# --------------------------------------------------------------------------- the build

@pytest.mark.slow
def test_site_builds_without_a_warning(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("sphinx_gallery")
    out = tmp_path / "html"
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html",
         "-d", str(tmp_path / "doctrees"), str(DOCS), str(out)],
        capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "WARNING" not in proc.stderr, proc.stderr[-3000:]
    for page in ("index", "reference/cli", "reference/parameters", "benchmarks", "validation",
                 "api/engines", "auto_examples/index"):
        assert (out / f"{page}.html").exists(), page
