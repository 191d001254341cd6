"""The command modules of ``nsrt_sim.cli`` follow one protocol and are all registered
(the package docstring, "How to add a command"); the package stays readable: ``--out``
declared once, no long function.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
from pathlib import Path

import pytest

from nsrt_sim import cli

PACKAGE = Path(cli.__file__).parent
#: The helper modules of the package (no command of their own).
HELPERS = {"common", "motion", "errors", "calibrate_simulate"}
#: The longest function the package allows, in lines (docstring included).
MAX_FUNCTION_LINES = 80


def _modules():
    return [importlib.import_module(f"nsrt_sim.cli.{m.name}")
            for m in pkgutil.iter_modules([str(PACKAGE)])]


def test_every_command_module_is_registered_and_helpers_are_not_commands():
    modules = _modules()
    commands = {m.__name__ for m in modules if hasattr(m, "NAME")}
    assert commands == {m.__name__ for m in cli.COMMANDS}
    helpers = {m.__name__.rsplit(".", 1)[1] for m in modules if not hasattr(m, "NAME")}
    assert helpers == HELPERS
    names = [m.NAME for m in cli.COMMANDS]
    assert len(set(names)) == len(names), names


@pytest.mark.parametrize("module", cli.COMMANDS, ids=lambda m: m.NAME)
def test_command_module_protocol(module):
    assert module.__name__ == f"nsrt_sim.cli.{module.NAME}"  # the file is named after it
    assert module.__doc__  # what the command is for
    assert isinstance(module.HELP, str) and module.HELP.strip() == module.HELP
    assert module.HELP and "\n" not in module.HELP
    lines = module.EPILOG.splitlines()
    assert lines[0] == "examples:", lines[0]
    examples = [x.split() for x in lines if x.startswith("  nsrt-sim")]
    assert examples and all(x[1] == module.NAME for x in examples), examples
    for fn in (module.add_arguments, module.run):
        assert len(inspect.signature(fn).parameters) == 1, fn


def test_parser_is_assembled_from_the_registry_in_order():
    ap = cli.build_parser()
    (sub,) = [a for a in ap._actions if a.dest == "command"]
    assert list(sub.choices) == [m.NAME for m in cli.COMMANDS]
    for m in cli.COMMANDS:
        p = sub.choices[m.NAME]
        assert (p.description, p.epilog) == (m.HELP, m.EPILOG)
    assert [a.help for a in sub._choices_actions] == [m.HELP for m in cli.COMMANDS]


def test_main_runs_the_registered_commands_run(monkeypatch, capsys):
    """``main`` parses with the command's own options and returns what its ``run`` returns."""
    seen = []

    def fake_run(args):
        seen.append(args)
        return 7  # no real exit code: proves it is passed through

    monkeypatch.setitem(cli._COMMANDS, "model", fake_run)
    assert cli.main(["model", "--variant", "ups", "--for", "forward"]) == 7
    ((args,),) = [seen]
    assert (args.command, args.variant, args.kind) == ("model", "ups", "forward")


def _sources():
    return sorted(PACKAGE.glob("*.py"))


def test_out_is_declared_once_through_add_out():
    """``add_argument("--out", ...)`` appears once in the package: in ``common.add_out``."""
    hits = [(p.name, n.lineno) for p in _sources() for n in ast.walk(ast.parse(p.read_text()))
            if isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute)
            and n.func.attr == "add_argument" and n.args
            and isinstance(n.args[0], ast.Constant) and n.args[0].value == "--out"]
    assert [name for name, _ in hits] == ["common.py"], hits


@pytest.mark.parametrize("path", _sources(), ids=lambda p: p.name)
def test_no_long_function(path):
    tree = ast.parse(path.read_text())
    long = [(n.name, n.end_lineno - n.lineno + 1) for n in ast.walk(tree)
            if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)
            and n.end_lineno - n.lineno + 1 > MAX_FUNCTION_LINES]
    assert not long, long
