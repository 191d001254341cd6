"""The ``nsrt-sim`` command line: parse arguments, call the studies and the cross-validation,
print.

Angles are in degrees on the command line and radians inside. User mistakes (bad arguments,
bad parameter files, motions outside the stroke or the mount limits, unknown variants) end
with a one-line ``nsrt-sim: error: ...`` and exit code 2, never a traceback
(:mod:`nsrt_sim.cli.errors`).

One module per command, registered in :data:`COMMANDS` in the order of ``nsrt-sim --help``.
The shared options (``--params``, ``--drive``, ``--out``, ``--jobs`` / ``--scheduler``,
``--force``, ``--no-plots``, ``--no-progress``), the output-folder helpers and the exit codes
are in :mod:`nsrt_sim.cli.common`; the motion options and the motion builder in
:mod:`nsrt_sim.cli.motion`; the ``--simulate`` options and run of ``calibrate`` in
:mod:`nsrt_sim.cli.calibrate_simulate`.

How to add a command
--------------------
Write ``nsrt_sim/cli/NAME.py`` with

- ``NAME``: the command's name (``nsrt-sim NAME``);
- ``HELP``: one line, shown in ``nsrt-sim --help`` and atop ``nsrt-sim NAME --help``;
- ``EPILOG``: its examples (``examples:`` then indented command lines; the exit codes if
  they mean more than 0 for success), printed as written;
- ``add_arguments(parser)``: its options, the shared ones through the helpers of
  :mod:`nsrt_sim.cli.common` and :mod:`nsrt_sim.cli.motion` (``--out`` through
  :func:`~nsrt_sim.cli.common.add_out`: an ``--out`` or ``-o`` that is a file is then
  refused before the command runs);
- ``run(args) -> int``: parse the options and call the library; the exit code
  (``common.EXIT_OK``, ``common.EXIT_FAIL``). A user mistake is raised as
  :class:`~nsrt_sim.cli.common.CLIError` (or the library's own error) and becomes the one
  error line; heavy imports go inside ``run`` so that ``--help`` stays light;

then add the module to :data:`COMMANDS`. ``tests/cli/test_protocol.py`` checks every module
of the package that defines ``NAME`` follows this protocol and is registered.
"""

from __future__ import annotations

import argparse
import sys

from . import (
    accuracy,
    calibrate,
    control,
    inspect,
    model,
    montecarlo,
    render,
    simulate,
    size,
    stiffness,
    sweep,
    validate,
    wind,
)
from .common import EXIT_FAIL, EXIT_OK, EXIT_USAGE, Parser, version_text
from .errors import run_command

__all__ = ["COMMANDS", "EXIT_FAIL", "EXIT_OK", "EXIT_USAGE", "build_parser", "console", "main"]

#: The command modules, in the order of ``nsrt-sim --help``.
COMMANDS = (validate, sweep, montecarlo, inspect, simulate, render, size, accuracy, calibrate,
            stiffness, wind, control, model)

#: Command name -> its ``run`` (looked up when the command runs).
_COMMANDS = {command.NAME: command.run for command in COMMANDS}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``nsrt-sim``: one subcommand per module of :data:`COMMANDS`."""
    ap = Parser(
        prog="nsrt-sim",
        description="The NSRT 6-UPU subreflector hexapod: inverse dynamics by two "
                    "independent engines (analytic virtual work, MuJoCo) and their "
                    "cross-validation; sizing, accuracy, Monte-Carlo tolerances, "
                    "calibration, elastic legs, wind and control.",
        epilog="run 'nsrt-sim COMMAND --help' for the options and examples of a command",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=version_text())
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND",
                            parser_class=Parser)
    for command in COMMANDS:
        p = sub.add_parser(command.NAME, help=command.HELP, description=command.HELP,
                           epilog=command.EPILOG,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        command.add_arguments(p)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Run ``nsrt-sim ARGV`` in this process; returns the exit code (the caller's signal
    handlers are as they were)."""
    args = build_parser().parse_args(argv)
    return run_command(_COMMANDS[args.command], args)


def console() -> int:
    """The ``nsrt-sim`` console script and ``python -m nsrt_sim``: :func:`main`, then
    SIGINT and SIGTERM ignored until the process exits (a second Ctrl-C while it ends
    prints no traceback)."""
    from nsrt_sim.jobs.interrupts import ignore_signals

    try:
        return main()
    finally:
        ignore_signals()


if __name__ == "__main__":
    sys.exit(console())
