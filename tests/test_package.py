"""The package as a whole: its modules import each other without a cycle, and ``import cranepy``
gives every public name.

The import graph is read from the source with ``ast``: every ``import`` and ``from ... import``
anywhere in a module (at the top, inside functions, under ``if TYPE_CHECKING:``) that names a
module of the package is an edge. ``__init__.py`` and ``__main__.py`` are not sources (they sit
on top and import the rest); the compiled engine ``_engine`` is a node without edges.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE_NAME = "cranepy"
PACKAGE_DIR = Path(__file__).resolve().parents[1] / "python" / PACKAGE_NAME
#: Modules without Python source (compiled; the stub _engine.pyi declares what it holds).
COMPILED = ("_engine",)
#: Module files that are not sources of edges.
NOT_SOURCES = ("__init__", "__main__")

Edge = tuple[str, str]  # (importing module, imported module), names relative to the package


def _module_name(package_dir: Path, path: Path) -> str:
    """``results`` for results.py, ``sub`` for sub/__init__.py, ``sub.x`` for sub/x.py;
    ``__init__`` for the package's own __init__.py."""
    parts = list(path.relative_to(package_dir).with_suffix("").parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts.pop()
    return ".".join(parts)


def _sources(package_dir: Path) -> dict[str, Path]:
    return {_module_name(package_dir, p): p for p in sorted(package_dir.rglob("*.py")) if "__pycache__" not in p.parts}


def _imported(node: ast.Import | ast.ImportFrom, module: str, is_package: bool, package: str,
              known: set[str]) -> list[list[str]]:
    """What ``node`` in ``module`` imports from the package: the package-relative parts of each
    module it names, [] for the package itself (its __init__); nothing for other packages."""
    if isinstance(node, ast.Import):
        out: list[list[str]] = []
        for alias in node.names:
            parts = alias.name.split(".")
            if parts[0] == package:
                # `import cranepy.x.y` imports cranepy.x and cranepy.x.y; `import cranepy`, the package.
                out += [parts[1:i] for i in range(2, len(parts) + 1)] or [[]]
        return out
    if node.level == 0:
        parts = (node.module or "").split(".")
        if parts[0] != package:
            return []
        base = parts[1:]
    else:
        # The package that holds `module` (a sub-package's __init__ is its own), `level - 1` up.
        holder = module.split(".") if is_package else module.split(".")[:-1]
        up = node.level - 1
        if up > len(holder):
            return []  # out of the package
        base = holder[: len(holder) - up] + (node.module.split(".") if node.module else [])
    # `from .x import y`: x, and x.y if that is a module; `from . import y`: y if it is a module,
    # else a name of the package's __init__.
    names = [[*base, alias.name] for alias in node.names]
    if base:
        return [base, *(n for n in names if ".".join(n) in known)]
    return [n if ".".join(n) in known else [] for n in names]


def import_graph(package_dir: Path = PACKAGE_DIR, package: str = PACKAGE_NAME,
                 compiled: tuple[str, ...] = COMPILED) -> tuple[dict[str, set[str]], dict[Edge, list[str]], list[str]]:
    """The intra-package import graph (edges by source module), where each edge is written
    (``file:line``), and the problems found: imports of modules that do not exist, and uses of
    the package itself (its __init__ imports every module: a cycle)."""
    sources = _sources(package_dir)
    known = (set(sources) - {"__init__"}) | set(compiled)
    graph: dict[str, set[str]] = {m: set() for m in known}
    where: dict[Edge, list[str]] = {}
    problems: list[str] = []
    for module, path in sources.items():
        if module in NOT_SOURCES:
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if not isinstance(node, ast.Import | ast.ImportFrom):
                continue
            loc = f"{path.relative_to(package_dir.parent)}:{node.lineno}"
            for parts in _imported(node, module, path.name == "__init__.py", package, known):
                target = ".".join(parts)
                if not parts:
                    problems.append(f"{loc}: uses the package {package} itself, whose __init__ imports every "
                                    "module (a cycle); import from the module that defines the name")
                elif target not in known:
                    problems.append(f"{loc}: imports {package}.{target}, which is not a module of the package")
                elif target != module:
                    graph[module].add(target)
                    where.setdefault((module, target), []).append(loc)
    return graph, where, problems


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as the list of its nodes, the first repeated at the end, or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt):], nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state:
            found = visit(start)
            if found:
                return found
    return None


def _describe(cycle: list[str], where: dict[Edge, list[str]], package: str) -> str:
    steps = "\n".join(f"  {a} → {b}  ({', '.join(where[(a, b)])})" for a, b in zip(cycle, cycle[1:]))
    return f"import cycle in {package}: {' → '.join(cycle)}\n{steps}"


def test_find_cycle_finds_cycles_and_only_cycles():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None  # a diamond is no cycle
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"x": {"y"}, "y": {"y"}}) == ["y", "y"]


def test_import_graph_sees_imports_in_functions_and_under_type_checking(tmp_path):
    pkg = tmp_path / "fake"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("from .a import f\nfrom . import b\n")
    (pkg / "__main__.py").write_text("from .a import f\nf()\n")
    (pkg / "a.py").write_text("def f():\n    from . import b\n    return b\n")
    (pkg / "b.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from fake.c import X\n")
    (pkg / "c.py").write_text("import os\nfrom ._engine import run\nimport fake.a\n")
    graph, where, problems = import_graph(pkg, "fake", ("_engine",))
    assert not problems
    assert graph == {"a": {"b"}, "b": {"c"}, "c": {"_engine", "a"}, "_engine": set(), "__main__": set()}
    cycle = find_cycle(graph)
    assert cycle == ["a", "b", "c", "a"]
    message = _describe(cycle, where, "fake")
    assert "a → b → c → a" in message and "fake/a.py:2" in message and "fake/b.py:3" in message

    (pkg / "d.py").write_text("from . import f\nfrom .nothing import g\nimport fake\n")
    _, _, problems = import_graph(pkg, "fake", ("_engine",))
    assert [p.split(":")[:2] for p in problems] == [["fake/d.py", "1"], ["fake/d.py", "2"], ["fake/d.py", "3"]]


def test_import_graph_of_cranepy():
    graph, _, problems = import_graph()
    assert not problems, "\n".join(problems)
    # At module level, from the engine, inside a function, under `if TYPE_CHECKING:`.
    for a, b in [("results", "scenario"), ("results", "_engine"), ("sweep", "_engine"), ("results", "tomlio"),
                 ("plot", "view3d"), ("view3d", "results"), ("tomlio", "scenario")]:
        assert b in graph[a], f"{a} → {b} missing from {sorted(graph[a])}"
    assert graph["_engine"] == set()
    assert "__init__" not in graph


def test_no_import_cycle():
    graph, where, problems = import_graph()
    assert not problems, "\n".join(problems)
    cycle = find_cycle(graph)
    if cycle:
        pytest.fail(_describe(cycle, where, PACKAGE_NAME))


def test_import_cranepy_exposes_all():
    import cranepy

    assert len(set(cranepy.__all__)) == len(cranepy.__all__), "duplicates in cranepy.__all__"
    missing = [name for name in cranepy.__all__ if not hasattr(cranepy, name)]
    assert not missing, f"cranepy.__all__ names {missing}, which `import cranepy` does not give"
    namespace: dict[str, object] = {}
    exec(f"from {PACKAGE_NAME} import *", namespace)
    assert set(cranepy.__all__) <= set(namespace)


def test_import_cranepy_gives_the_methods_defined_above_their_classes():
    # plot.py and tomlio.py sit above results.py and scenario.py (no cycle) and give Result and
    # Scenario these methods when the package is imported.
    import cranepy

    assert callable(cranepy.Result.plot)
    assert callable(cranepy.Scenario.to_toml)
    assert isinstance(cranepy.Scenario.__dict__["from_toml"], classmethod)
