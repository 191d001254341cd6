"""Functions do one thing: none in nsrt_sim (its commands included), analytic or validation
runs over MAX_LINES lines from ``def`` to its last line, its docstring counted, except the
compiled kernel that must be one function, and a public entry point whose numpydoc lists
many options: its code, the docstring left out, keeps the limit."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: Longest function, in lines from ``def`` to its last line, docstring included.
MAX_LINES = 80
#: The per-leg loop of the compiled per-sample model: one numba kernel whose lanes run in
#: SIMD vectors, no call and no sum across lanes inside (docs/physics-notes.md section
#: 12.7).
KERNELS = {"analytic/reference.py::_legs"}
#: Public entry points whose docstring (every option, with units) alone nears the limit:
#: their code without the docstring keeps MAX_LINES.
LONG_DOCSTRING = {"nsrt_sim/multibody/forward.py::simulate"}


def _lengths():
    for pkg in ("nsrt_sim", "analytic", "validation"):
        for f in sorted((ROOT / pkg).rglob("*.py")):
            rel = f.relative_to(ROOT).as_posix()
            for node in ast.walk(ast.parse(f.read_text(), rel)):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    n = node.end_lineno - node.lineno + 1
                    key = f"{rel}::{node.name}"
                    if key in LONG_DOCSTRING and ast.get_docstring(node):
                        doc = node.body[0]
                        n -= doc.end_lineno - doc.lineno + 1
                    yield key, n


def test_no_function_is_over_the_limit():
    lengths = list(_lengths())  # (name, lines); methods and nested functions too
    longest: dict[str, int] = {}
    for k, n in lengths:  # two methods of one file may share a name
        longest[k] = max(n, longest.get(k, 0))
    assert "analytic/dynamics.py::inverse_dynamics" in longest  # the walk found the packages
    allowed = set(KERNELS)
    long = [(k, n) for k, n in lengths if n > MAX_LINES and k not in allowed]
    assert not long, f"split these functions (lines with the docstring): {long}"
    # every allowance is still needed: drop one from its set once the function is short
    stale = [k for k in allowed if longest.get(k, 0) <= MAX_LINES]
    stale += [k for k in LONG_DOCSTRING if k not in longest]
    assert not stale, f"no longer over the limit, drop from the allowances: {stale}"
