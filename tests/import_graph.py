"""The runtime import graph of the core's modules, read from their source (no import needed).

An edge ``a -> b`` is a ``biofilm_ib.b`` import anywhere in ``framework/a.py`` (a function's
import counts: it runs), except under ``if TYPE_CHECKING:`` (annotations only).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CORE = ROOT / "framework"


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                skip.update(id(n) for n in ast.walk(child))
    return skip


def imported(path: Path) -> list[tuple[str, int]]:
    """``(module, line)`` for every runtime ``biofilm_ib...`` import in ``path``, the full
    dotted names (``biofilm_ib.grid``; ``biofilm_ib`` for a name of the package itself)."""
    tree = ast.parse(path.read_text())
    skip = _type_checking_nodes(tree)
    found = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module \
                and node.module.split(".")[0] == "biofilm_ib":
            if node.module == "biofilm_ib":  # from biofilm_ib import grid (a module) or names
                for alias in node.names:
                    sub = f"biofilm_ib.{alias.name}"
                    found.append((sub if _is_module(sub) else "biofilm_ib", node.lineno))
            else:
                found.append((node.module, node.lineno))
        elif isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names
                      if a.name.split(".")[0] == "biofilm_ib"]
    return found


def _is_module(dotted: str) -> bool:
    parts = dotted.split(".")[1:]
    if parts and parts[0] == "plugins":
        return True
    return (CORE.joinpath(*parts).with_suffix(".py")).is_file()


def core_name(dotted: str) -> str | None:
    """The core module a dotted name is in (``__init__`` for the package), or None outside it
    (the built-in plugins, the configs)."""
    parts = dotted.split(".")[1:]
    if not parts:
        return "__init__"
    if parts[0] in ("plugins", "configs"):
        return None
    return parts[0]


def core_graph() -> dict[str, dict[str, int]]:
    """Module -> {imported core module: first line}, over every module of ``framework/``."""
    graph: dict[str, dict[str, int]] = {}
    for path in sorted(CORE.glob("*.py")):
        edges: dict[str, int] = {}
        for dotted, line in imported(path):
            target = core_name(dotted)
            if target is not None and target != path.stem:
                edges.setdefault(target, line)
        graph[path.stem] = edges
    return graph
