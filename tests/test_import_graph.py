"""No import cycle anywhere in nao_bt/: the module import graph (built with ast) has no strongly connected component."""

from __future__ import annotations

from pathlib import Path

from test_import_rule import imported_modules

ROOT = Path(__file__).resolve().parents[1] / "nao_bt"


def module_name(path: Path, root: Path = ROOT) -> str:
    """Dotted module name of a source file under ``root`` (a package's __init__.py is the package)."""
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def import_graph(sources: dict[str, tuple[str, bool]]) -> dict[str, set[str]]:
    """Which package modules each module imports, module-level and function-level imports alike.

    An imported name resolves to the longest dotted prefix that is a module of the graph, so
    ``from nao_bt.bt.blackboard import Query`` is an edge to nao_bt.bt.blackboard and
    ``from nao_bt.bt import registry`` one to nao_bt.bt.registry (and one to nao_bt.bt).

    Args:
        sources: module name -> (source text, True if the module is a package's __init__.py).

    Returns:
        module name -> the modules of ``sources`` it imports.
    """
    graph: dict[str, set[str]] = {m: set() for m in sources}
    for mod, (text, is_package) in sources.items():
        package = mod if is_package else mod.rpartition(".")[0]
        for _, name in imported_modules(text, package):
            parts = name.split(".")
            while parts and ".".join(parts) not in sources:
                parts.pop()
            if parts:
                graph[mod].add(".".join(parts))
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module, and modules importing themselves (Tarjan).

    Args:
        graph: module -> modules it imports.

    Returns:
        Each cycle's modules, sorted; the cycles sorted by their first module.
    """
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def _package_sources() -> dict[str, tuple[str, bool]]:
    return {module_name(p): (p.read_text(encoding="utf-8"), p.name == "__init__.py")
            for p in sorted(ROOT.rglob("*.py"))}


def _path_through(graph: dict[str, set[str]], cycle: list[str]) -> str:
    """One closed import path through a cycle's first module, e.g. 'a -> b -> a'."""
    members = set(cycle)
    start = cycle[0]
    prev: dict[str, str] = {}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v] & members):
                if w == start:
                    path = [start]
                    while v != start:
                        path.append(v)
                        v = prev[v]
                    return " -> ".join([start, *reversed(path[1:]), start])
                if w not in prev:
                    prev[w] = v
                    nxt.append(w)
        frontier = nxt
    return " -> ".join(cycle)


def test_nao_bt_has_no_import_cycle() -> None:
    """No set of nao_bt modules imports one another in a circle (module-level or inside functions)."""
    graph = import_graph(_package_sources())
    found = cycles(graph)
    report = "\n".join(f"  cycle of {len(c)} modules: {', '.join(c)}\n    e.g. {_path_through(graph, c)}"
                       for c in found)
    assert not found, f"{len(found)} import cycle(s) in nao_bt/:\n{report}"


def test_graph_sees_every_module() -> None:
    """The graph holds the package's modules, including the command lines and the experiment harness."""
    graph = import_graph(_package_sources())
    assert {"nao_bt", "nao_bt.cli.run", "nao_bt.experiment.session", "nao_bt.run"} <= set(graph)
    assert "nao_bt.cli.run" in graph["nao_bt.run"]


def test_cycle_finder_reports_a_lazy_import_cycle() -> None:
    """A cycle closed by an import inside a function is found; an acyclic chain is not."""
    sources = {
        "p": ("", True),
        "p.a": ("from p.b import f\n", False),
        "p.b": ("def f():\n    from . import c\n", False),
        "p.c": ("import p.a\n", False),
        "p.d": ("from p.a import x\n", False),
    }
    assert cycles(import_graph(sources)) == [["p.a", "p.b", "p.c"]]


def test_cycle_finder_reports_a_self_import() -> None:
    """A module importing itself is reported as a cycle of one."""
    assert cycles(import_graph({"p": ("", True), "p.a": ("from p import a\n", False)})) == [["p.a"]]
