"""The packages' import graph has no cycle, counting the imports inside functions too (a function-level
import hides a cycle from Python but not from a reader): a static check of every module's import
statements (ast), strongly connected components by Tarjan's algorithm; and every module imports on its
own in a fresh interpreter (tools/import_each.py, slow)."""

from __future__ import annotations

import ast
import importlib.util
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("elisa_twin", "actuators", "viz")


def _modules() -> dict[str, Path]:
    mods = {}
    for pkg in PACKAGES:
        for f in (ROOT / pkg).rglob("*.py"):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            mods[".".join(parts)] = f
    return mods


def _targets(mod: str, path: Path, node, mods) -> list[str]:
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        if node.level:
            base = mod.split(".") if path.name == "__init__.py" else mod.split(".")[:-1]
            base = base[:len(base) - (node.level - 1)]
            pkg = ".".join(base + ([node.module] if node.module else []))
        else:
            pkg = node.module or ""
        names = [f"{pkg}.{a.name}" if f"{pkg}.{a.name}" in mods else pkg for a in node.names]
    out = []
    for t in names:
        while t and t not in mods:
            t = t.rpartition(".")[0]
        if t and t != mod and not mod.startswith(t + "."):    # a submodule's own package __init__: not an edge
            out.append(t)
    return out


def import_graph() -> dict[str, set[str]]:
    mods = _modules()
    graph = {m: set() for m in mods}
    for m, f in mods.items():
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                graph[m].update(_targets(m, f, node, mods))
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles():
    graph = import_graph()
    assert len(graph) > 50 and "elisa_twin.sim.loop" in graph["elisa_twin.io.run"]
    assert cycles(graph) == []


def test_the_cycle_check_sees_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_leaf_libraries_do_not_know_the_rig():
    """`actuators` and `viz` are leaf libraries: neither imports elisa_twin."""
    graph = import_graph()
    for m, deps in graph.items():
        if m.startswith(("actuators", "viz")):
            assert not any(d.startswith("elisa_twin") for d in deps), (m, deps)


@pytest.mark.slow
def test_every_module_imports_on_its_own():
    """Each module imported first, in a fresh interpreter (tools/import_each.py, ~50 s on 2 cores): none
    needs another imported before it."""
    spec = importlib.util.spec_from_file_location("import_each", ROOT / "tools" / "import_each.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    names = tool.modules()
    assert len(names) > 100 and "elisa_twin.sim.loop" in names
    with ThreadPoolExecutor(max_workers=2) as pool:
        failed = {n: e for n, e in zip(names, pool.map(tool.import_alone, names)) if e is not None}
    assert failed == {}


def test_the_import_check_sees_a_module_that_fails_alone():
    spec = importlib.util.spec_from_file_location("import_each", ROOT / "tools" / "import_each.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    assert tool.import_alone("elisa_twin.no_such_module").startswith("ModuleNotFoundError")
