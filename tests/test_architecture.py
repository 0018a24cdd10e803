"""The rules of ARCHITECTURE.md, checked on the source (AST) and in fresh interpreters.

The layer table is read from ARCHITECTURE.md itself, so the document and the
check cannot drift apart.
"""

from __future__ import annotations

import ast
import functools
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "hlddc_opt"

#: third-party modules allowed in one place only
CONFINED = {
    # the programs are given to Clarabel directly; cvxpy checks them in the tests
    "cvxpy": set(),
    "clarabel": {"hlddc_opt.refine.conic"},
    "casadi": {
        "hlddc_opt.refine.ipopt",
        "hlddc_opt.refine.nonlinear",
        "hlddc_opt.refine.mimo_nonlinear",
    },
    "matplotlib": {
        "hlddc_opt.report.figures",  # the package of the figures, one module per family
        "hlddc_opt.report.figures._base",
        "hlddc_opt.report.figures.step",
        "hlddc_opt.report.figures.frequency",
        "hlddc_opt.report.figures.fits",
        "hlddc_opt.report.figures.sweep",
        "hlddc_opt.report.figures.margins",
    },
}
HEAVY = ("control", "cvxpy", "clarabel", "casadi", "matplotlib")


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _layers() -> dict[str, int]:
    """``module pattern -> layer`` from the table of ARCHITECTURE.md."""
    text = (ROOT / "ARCHITECTURE.md").read_text(encoding="utf-8")
    out = {}
    for m in re.finditer(r"^\| (\d+) \| (.+?) \|$", text, re.M):
        for name in re.findall(r"`([^`]+)`", m.group(2)):
            out[name] = int(m.group(1))
    return out


LAYERS = _layers()


def _layer(module: str) -> int | None:
    rel = module.removeprefix("hlddc_opt.")
    if rel in LAYERS:
        return LAYERS[rel]
    top = rel.split(".")[0]
    return LAYERS.get(f"{top}/*")


@functools.cache  # three tests read every file's imports: parsed once
def _imports(module: str, path: Path) -> tuple[tuple[str, int], ...]:
    """(imported module, line) for every import in the file, function-level included."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            # `from . import convex` imports a submodule, not the package itself
            subs = [f"{target}.{a.name}" for a in node.names]
            if all(sub in MODULES for sub in subs):
                out += [(sub, node.lineno) for sub in subs]
            else:
                out.append((target, node.lineno))
                out += [(sub, node.lineno) for sub in subs if sub in MODULES]
    return tuple(out)


def _internal_graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for mod, path in MODULES.items():
        if mod == "hlddc_opt":
            continue
        for target, _ in _imports(mod, path):
            if target in MODULES and target != mod and target != "hlddc_opt":
                graph[mod].add(target)
    return graph


def test_every_module_has_a_layer():
    missing = [m for m in MODULES if m != "hlddc_opt" and _layer(m) is None]
    assert not missing, f"modules missing from the layer table of ARCHITECTURE.md: {missing}"


def test_imports_go_down_the_layers():
    bad = []
    for mod, path in MODULES.items():
        if mod == "hlddc_opt":  # the lazy facade re-exports every layer
            continue
        for target, line in _imports(mod, path):
            if target == "hlddc_opt":
                bad.append(f"{mod}:{line} imports the package facade")
            elif target in MODULES and (_layer(target) or 0) > (_layer(mod) or 0):
                bad.append(f"{mod}:{line} (layer {_layer(mod)}) imports {target} "
                           f"(layer {_layer(target)})")  # fmt: skip
    assert not bad, "\n".join(bad)


def test_no_import_cycle():
    graph = _internal_graph()
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(n: str) -> None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph[n]):
            # a package's __init__ importing its own submodules is not a cycle
            if m.startswith(n + "."):
                continue
            if state.get(m) == 1:
                cycles.append(" -> ".join([*stack[stack.index(m) :], m]))
            elif m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n)
    assert not cycles, "\n".join(cycles)


def test_solvers_and_plotting_stay_in_their_modules():
    bad = []
    for mod, path in MODULES.items():
        for target, line in _imports(mod, path):
            top = target.split(".")[0]
            if top in CONFINED and mod not in CONFINED[top]:
                bad.append(f"{mod}:{line} imports {top}")
    assert not bad, "\n".join(bad)


def _loaded_after(code: str) -> list[str]:
    probe = f"{code}\nimport sys\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, cwd=ROOT
    )
    return out.stdout.split()


def test_import_is_lazy():
    assert _loaded_after("import hlddc_opt") == []


def test_command_line_help_loads_no_heavy_module():
    assert _loaded_after("import hlddc_opt.cli as c\nc.build_parser()") == []


@pytest.mark.slow
def test_design_does_not_load_the_solvers():
    assert set(_loaded_after("import hlddc_opt as ho\nho.design")) == {"control", "matplotlib"}


def test_public_names_resolve_and_no_module_shadows_them():
    import hlddc_opt as ho

    for name in ho.__all__:
        assert getattr(ho, name) is not None, name
    submodules = {m.split(".")[1] for m in MODULES if m.count(".") >= 1}
    functions = {n for n in ho.__all__ if not isinstance(getattr(ho, n), type(ho))}
    assert not (functions & submodules), functions & submodules


@pytest.mark.slow
@pytest.mark.parametrize("name", ["design", "loewner", "evaluate"])
def test_public_function_survives_importing_every_module(name):
    # importing a submodule binds it on the package; no submodule may carry the
    # name of a public function (the reason for synthesis.py and interpolation.py)
    code = (
        "import importlib, pkgutil, hlddc_opt as ho\n"
        "for m in pkgutil.walk_packages(ho.__path__, 'hlddc_opt.'):\n"
        "    importlib.import_module(m.name)\n"
        f"assert callable(ho.{name}) and not isinstance(ho.{name}, type(ho)), ho.{name}\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
