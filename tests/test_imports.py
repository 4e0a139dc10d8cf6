"""The packages' import graph: no two files import each other (directly or round a loop), imports flow
``policies -> planners -> mjhot`` and never back, and a function imports a project module only where that
module needs an optional heavy dependency (torch, OMPL, stable-baselines3, Ray, ...) or a command defers a
subcommand's imports (``mjhot/cli.py``), so ``import mjhot`` and ``mjhot --help`` stay light.

Imports under ``if TYPE_CHECKING:`` are annotations only and do not count.
"""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("mjhot", "planners", "policies")
LAYER = {"mjhot": 0, "planners": 1, "policies": 2}  # a package imports only from its layer or below
# Optional heavy dependencies: a project module that imports one of these at module level may be imported
# inside a function, so that what does not need it never pays for it.
HEAVY = ("torch", "ompl", "stable_baselines3", "sb3_contrib", "torch_geometric", "ray", "tensorboard", "skimage")
# Modules whose imports are deferred on purpose: the command line parses before it imports a subcommand.
DEFERRING = ("mjhot.cli",)


def _name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@cache
def modules() -> dict[str, Path]:
    return {_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


def _resolve(name: str) -> str | None:
    while name and name not in modules():
        name = name.rpartition(".")[0]
    return name or None


@cache
def imports(module: str) -> tuple[tuple[str, bool], ...]:
    """``(imported name, inside a function)`` for every import of ``module`` outside TYPE_CHECKING blocks."""
    path = modules()[module]
    tree = ast.parse(path.read_text())
    out: list[tuple[str, bool]] = []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                for other in child.orelse:
                    visit(other, in_function)
                continue
            if isinstance(child, ast.Import):
                out.extend((a.name, in_function) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
                    for _ in range(child.level - 1):
                        package = package.rpartition(".")[0]
                    base = f"{package}.{base}" if base else package
                out.append((base, in_function))
                out.extend((f"{base}.{a.name}", in_function) for a in child.names)
            visit(child, in_function or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda))

    visit(tree, False)
    return tuple(out)


@cache
def edges(module: str) -> dict[str, bool]:
    """Project modules ``module`` imports -> whether only inside functions."""
    found: dict[str, bool] = {}
    for name, in_function in imports(module):
        target = _resolve(name) if name.split(".")[0] in PACKAGES else None
        if target and target != module:
            found[target] = found.get(target, True) and in_function
    return found


@cache
def heavy(module: str, seen: frozenset = frozenset()) -> bool:
    """Whether importing ``module`` imports a `HEAVY` dependency (at module level, through any module)."""
    if any(name.split(".")[0] in HEAVY for name, in_function in imports(module) if not in_function):
        return True
    seen = seen | {module}
    return any(heavy(t) for t, in_function in edges(module).items() if not in_function and t not in seen)


def cycles() -> list[list[str]]:
    """The strongly connected groups of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    groups: list[list[str]] = []

    def strong(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in edges(v):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    for v in modules():
        if v not in index:
            strong(v)
    return groups


def test_no_two_files_import_each_other():
    found = cycles()
    described = [
        " <-> ".join(g) + ": " + "; ".join(f"{a} -> {b}" for a in g for b in edges(a) if b in g) for g in found
    ]
    assert not found, "import circles:\n" + "\n".join(described)


def test_imports_flow_policies_planners_mjhot_never_back():
    wrong = [f"{m} imports {t}" for m in modules() for t in edges(m) if LAYER[t.split(".")[0]] > LAYER[m.split(".")[0]]]
    assert not wrong, "\n".join(wrong)


def test_functions_import_project_modules_only_for_heavy_dependencies():
    wrong = [
        f"{m} imports {t} inside a function"
        for m in modules()
        if m not in DEFERRING
        for t, in_function in edges(m).items()
        if in_function and not heavy(t)
    ]
    assert not wrong, f"{len(wrong)} deferred imports of light modules (import them at the top):\n" + "\n".join(wrong)


def test_the_checks_can_fail(tmp_path, monkeypatch):
    """A planted circle and a planted deferred import are found."""
    pkg = tmp_path / "mjhot"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from mjhot import b\n")
    (pkg / "b.py").write_text("def f():\n    from mjhot import a\n")
    for p in ("planners", "policies"):
        (tmp_path / p).mkdir()
    monkeypatch.setattr(__import__(__name__, fromlist=["ROOT"]), "ROOT", tmp_path)
    for f in (modules, imports, edges, heavy):
        f.cache_clear()
    try:
        assert cycles() == [["mjhot.a", "mjhot.b"]]
        assert edges("mjhot.b") == {"mjhot.a": True} and not heavy("mjhot.a")
    finally:
        for f in (modules, imports, edges, heavy):
            f.cache_clear()
