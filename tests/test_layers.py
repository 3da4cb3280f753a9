"""The import graph is the pipeline: vehicles -> symbolic -> codegen -> generated -> bindings ->
application. Nothing imports from a layer above its own, no module imports itself in a circle,
the product never imports a study, and every import inside a function says why it is there."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from slipguard.vehicles.config import REPO_ROOT

# folder -> the package it is installed as (pyproject.toml's package-dir)
PACKAGES = {"vehicles": "slipguard.vehicles", "symbolic": "slipguard.symbolic",
            "codegen": "slipguard.codegen", "bindings": "slipguard.bindings",
            "slipguard": "slipguard", "studies": "studies"}
# the pipeline, lowest first; a module belongs to the first layer whose prefix it has
LAYERS = (("vehicles", ("slipguard.vehicles",)),
          ("symbolic", ("slipguard.symbolic",)),
          ("codegen", ("slipguard.codegen",)),
          ("generated", ("slipguard.generated", "slipguard._generated")),
          ("bindings", ("slipguard.bindings",)),
          ("application", ("slipguard",)),
          ("studies", ("studies",)))


def layer_of(module: str) -> int:
    for i, (_, prefixes) in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return i
    raise KeyError(module)


def _modules() -> dict[str, Path]:
    out = {}
    for folder, package in PACKAGES.items():
        for path in sorted((REPO_ROOT / folder).rglob("*.py")):
            parts = path.relative_to(REPO_ROOT / folder).with_suffix("").parts
            name = ".".join((package, *parts))
            out[name[: -len(".__init__")] if name.endswith(".__init__") else name] = path
    return out


def _imports(module: str, path: Path):  # noqa: C901
    """(imported module, line, inside a function?) for every slipguard/studies import."""
    tree = ast.parse(path.read_text())
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    inside = {id(n) for fn in ast.walk(tree) if isinstance(fn, (ast.FunctionDef,
                                                                 ast.AsyncFunctionDef))
              for n in ast.walk(fn) if isinstance(n, (ast.Import, ast.ImportFrom))}
    # imports under `if TYPE_CHECKING:` only annotate: never run, so they tie no circle
    inside |= {id(n) for block in ast.walk(tree) if isinstance(block, ast.If)
               and isinstance(block.test, ast.Name) and block.test.id == "TYPE_CHECKING"
               for n in ast.walk(block) if isinstance(n, (ast.Import, ast.ImportFrom))}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                stem = ".".join(base + ([node.module] if node.module else []))
            else:
                stem = node.module
            # `from pkg import module` imports the module when it is one
            targets = [f"{stem}.{a.name}" if f"{stem}.{a.name}" in set(MODULES) | EXTENSIONS
                       else stem for a in node.names]
        else:
            continue
        for target in targets:
            if target.split(".")[0] in ("slipguard", "studies"):
                yield target, node.lineno, id(node) in inside


MODULES = _modules()
EXTENSIONS = {"slipguard._generated"}  # built at install time: a module, but no .py file


@pytest.fixture(scope="module")
def graph():
    return {m: list(_imports(m, p)) for m, p in MODULES.items()}


def test_no_import_runs_up_the_pipeline(graph):
    up = [f"{MODULES[m].relative_to(REPO_ROOT)}:{line}: {LAYERS[layer_of(m)][0]} imports "
          f"{t} ({LAYERS[layer_of(t)][0]})"
          for m, imports in graph.items() for t, line, _ in imports
          if layer_of(t) > layer_of(m)]
    assert not up, "imports that run up the pipeline:\n" + "\n".join(up)


def test_the_product_never_imports_a_study(graph):
    bad = [f"{m} imports {t}" for m, imports in graph.items() if not m.startswith("studies")
           for t, _, _ in imports if t.startswith("studies")]
    assert not bad, bad


def test_no_circles(graph):
    """Module-level imports only (a function-level import runs later, when both exist)."""
    edges = {m: sorted({t for t, _, lazy in imports if not lazy and t in MODULES and t != m})
             for m, imports in graph.items()}
    state: dict[str, int] = {}
    circles = []

    def visit(m, path):
        state[m] = 1
        for t in edges[m]:
            if state.get(t) == 1:
                circles.append(" -> ".join(path[path.index(t):] + [t]))
            elif t not in state:
                visit(t, path + [t])
        state[m] = 2

    for m in edges:
        if m not in state:
            visit(m, [m])
    # a package's __init__ importing its own submodules is not a circle of the house
    circles = [c for c in circles if not all(p.startswith(c.split(" -> ")[0]) for p in
                                                c.split(" -> "))]
    assert not circles, circles


def test_every_import_inside_a_function_says_why():
    silent = []
    for module, path in MODULES.items():
        if module.startswith("studies"):
            continue
        lines = path.read_text().splitlines()
        tree = ast.parse("\n".join(lines))
        for fn in ast.walk(tree):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    above = lines[node.lineno - 2].strip() if node.lineno > 1 else ""
                    own = lines[node.lineno - 1]
                    if not (above.startswith("#") or "#" in own or
                            lines[node.lineno - 3].strip().startswith("#")):
                        silent.append(f"{path.relative_to(REPO_ROOT)}:{node.lineno}: "
                                      f"{own.strip()}")
    assert not silent, "function-level imports without a reason:\n" + "\n".join(silent)


def test_the_checker_sees_an_upward_import(tmp_path):
    """The layering rule itself can fail: a symbolic module importing the application."""
    assert layer_of("slipguard.symbolic.model") < layer_of("slipguard.sim.runs")
    assert layer_of("slipguard.bindings.filter") > layer_of("slipguard.codegen.status")
    assert layer_of("studies.gain_search") > layer_of("slipguard.cli")
    fake = tmp_path / "spec.py"
    fake.write_text("from ..sim import runs\nfrom ..vehicles import config\n")
    found = list(_imports("slipguard.symbolic.spec", fake))
    assert [t for t, _, _ in found] == ["slipguard.sim.runs", "slipguard.vehicles.config"]
    assert layer_of(found[0][0]) > layer_of("slipguard.symbolic.spec")
