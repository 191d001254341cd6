"""The layers of docs/architecture.md, read from the source with ``ast``.

shared inputs and post-processing -> engines (analytic, nsrt_sim.multibody) -> validation ->
command line. Every import counts, including those inside functions (lazy imports are still
dependencies), so a new upward import or a new cycle fails here even where it would not
fail at import time.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("nsrt_sim", "analytic", "validation")
#: The MuJoCo engine: the subpackage and its thin public modules.
MUJOCO_PUBLIC = {"nsrt_sim.driver", "nsrt_sim.mjcf"}
CLI = {"nsrt_sim.cli", "nsrt_sim.__main__"}  # python -m nsrt_sim is the command line too


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _sources() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """Modules (of ``known``, plus top-level third-party names) that ``name`` imports."""
    is_pkg = path.name == "__init__.py"
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                base = base[:len(base) - node.level + (1 if is_pkg else 0)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            # `from pkg import sub` depends on the submodule when there is one, else on pkg.
            targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in known else mod
                       for a in node.names]
        else:
            continue
        for t in targets:
            # the deepest known module named by the import (a.b.c -> a.b if a.b.c is a name)
            parts = t.split(".")
            while len(parts) > 1 and ".".join(parts) not in known:
                parts.pop()
            out.add(".".join(parts))
    out.discard(name)
    return out


def _unresolved_relative_imports() -> list[str]:
    """Relative imports naming no module of the packages (e.g. ``.x`` meant as ``..x``)."""
    src = _sources()
    known = set(src)
    bad = []
    for name, path in src.items():
        base = name.split(".")[:len(name.split(".")) - (path.name != "__init__.py")]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom) and node.level:
                parts = base[:len(base) - node.level + 1]
                mod = ".".join(parts + ([node.module] if node.module else []))
                if mod not in known:
                    bad.append(f"{name}: from {'.' * node.level}{node.module or ''} ({mod})")
    return bad


def _graph() -> dict[str, set[str]]:
    src = _sources()
    known = set(src)
    return {name: _imports(name, path, known) for name, path in src.items()}


def _layer(mod: str) -> str:
    if mod in CLI:
        return "cli"
    if mod == "validation" or mod.startswith("validation."):
        return "validation"
    if mod == "analytic" or mod.startswith("analytic."):
        return "analytic"
    if mod in MUJOCO_PUBLIC or mod.startswith("nsrt_sim.multibody"):
        return "multibody"
    if mod == "nsrt_sim" or mod.startswith("nsrt_sim."):
        return "shared"
    return "external"


#: What each layer may import (besides itself and third-party packages).
ALLOWED = {
    "shared": {"shared"},
    "analytic": {"shared", "analytic"},
    "multibody": {"shared", "multibody"},
    "validation": {"shared", "analytic", "multibody", "validation"},
    "cli": {"shared", "analytic", "multibody", "validation", "cli"},
}


def test_graph_sees_the_packages():
    # The checks below would pass vacuously on an empty or unlinked graph.
    g = _graph()
    assert {"nsrt_sim.params", "nsrt_sim.multibody.forward", "analytic.dynamics",
            "validation.suite", "nsrt_sim.cli"} <= set(g)
    assert "nsrt_sim.multibody.inverse" in g["nsrt_sim.multibody.forward"]
    assert "validation.suite" in g["nsrt_sim.cli"]  # an import inside a function


def test_relative_imports_resolve():
    bad = _unresolved_relative_imports()
    assert not bad, bad


def test_no_upward_or_cross_engine_imports():
    bad = []
    for mod, deps in _graph().items():
        for dep in deps:
            if _layer(dep) != "external" and _layer(dep) not in ALLOWED[_layer(mod)]:
                bad.append(f"{mod} ({_layer(mod)}) imports {dep} ({_layer(dep)})")
    assert not bad, "\n".join(sorted(bad))


def test_shared_modules_never_import_mujoco():
    bad = [f"{m} imports {d}" for m, deps in _graph().items() if _layer(m) == "shared"
           for d in deps if d.split(".")[0] == "mujoco"]
    bad += [f"{m} imports {d}" for m, deps in _graph().items() if _layer(m) == "analytic"
            for d in deps if d.split(".")[0] == "mujoco"]
    assert not bad, bad


def test_no_import_cycles():
    g = {m: {d for d in deps if d in _sources()} for m, deps in _graph().items()}
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for d in sorted(g[m]):
            if state.get(d) == 1:
                cycles.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in sorted(g):
        if m not in state:
            visit(m)
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)
