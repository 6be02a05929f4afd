"""The core is layered as docs/architecture.md's table says, with no import cycle.

The table ("Layers of the core") lists the layers from the top; a module imports only from its
own layer and the ones below, and any layer may use the result readers, which themselves import
only the utilities (the bottom layer).  The graph is read from the source (tests/import_graph.py)
and includes imports inside functions: those run too.
"""

from __future__ import annotations

import re

from import_graph import ROOT, core_graph

READERS = "result readers (leaves)"


def _layers() -> list[tuple[str, list[str]]]:
    text = (ROOT / "docs" / "architecture.md").read_text()
    section = text.split("## Layers of the core", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| ")][1:]
    return [(cells[0], re.findall(r"`([\w_]+)`", cells[1]))
            for cells in ([c.strip() for c in row.strip("|").split("|")] for row in rows)]


def test_every_core_module_is_in_exactly_one_layer():
    listed = [m for _, modules in _layers() for m in modules]
    assert len(listed) == len(set(listed)), sorted(m for m in listed if listed.count(m) > 1)
    assert set(listed) == set(core_graph()), (set(core_graph()) ^ set(listed))


def test_no_module_imports_from_a_layer_above_its_own():
    layers = _layers()
    names = [name for name, _ in layers]
    assert names[-1] == READERS and names[-2] == "utilities", names
    rank = {m: i for i, (_, modules) in enumerate(layers[:-1]) for m in modules}
    readers, utilities = set(layers[-1][1]), set(layers[-2][1])
    upward = []
    for module, edges in core_graph().items():
        for target, line in edges.items():
            if module in readers:
                ok = target in readers | utilities
            else:
                ok = target in readers or rank[target] >= rank[module]
            if not ok:
                upward.append(f"framework/{module}.py:{line} imports {target}")
    assert not upward, "\n".join(upward)


def test_the_core_has_no_import_cycle():
    graph = core_graph()
    state: dict[str, int] = {}  # 1 on the current path, 2 done
    cycles: list[list[str]] = []

    def visit(module: str, path: list[str]) -> None:
        state[module] = 1
        for target in graph[module]:
            if state.get(target) == 1:
                cycles.append(path[path.index(target):] + [target])
            elif target not in state:
                visit(target, path + [target])
        state[module] = 2

    for module in graph:
        if module not in state:
            visit(module, [module])
    assert not cycles, [" -> ".join(c) for c in cycles]
