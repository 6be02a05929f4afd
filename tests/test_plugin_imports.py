"""Plugins import the plugin surface only: ``biofilm_ib.plugin`` and the leaf utilities it
names (``LEAF_UTILITIES``); never another core module.  Checked on the built-in plugins, the
example package (docs/example_plugin) and the third-party test packages, from their source."""

from __future__ import annotations

import ast

import pytest
from import_graph import ROOT, imported

import biofilm_ib.plugin as surface

SOURCES = sorted([*(ROOT / "plugins").rglob("*.py"), *(ROOT / "docs" / "example_plugin").rglob(
    "*.py"), *(ROOT / "tests" / "third_party").rglob("*.py")])


def test_the_surface_exports_what_it_lists():
    for name in surface.__all__:
        assert hasattr(surface, name), name
    assert len(surface.__all__) == len(set(surface.__all__))


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_a_plugin_imports_only_the_plugin_surface(path):
    allowed = {"biofilm_ib.plugin", *surface.LEAF_UTILITIES}
    others = [f"line {line}: {module}" for module, line in imported(path)
              if module not in allowed and not module.startswith("biofilm_ib.plugins")]
    assert not others, others
    names = [alias.name for node in ast.walk(ast.parse(path.read_text()))
             if isinstance(node, ast.ImportFrom) and node.module == "biofilm_ib.plugin"
             for alias in node.names]
    assert set(names) <= set(surface.__all__), set(names) - set(surface.__all__)


def test_the_check_would_see_a_reach_into_the_core(tmp_path):
    """The rule above can fail: a module that imports the API is caught."""
    bad = tmp_path / "bad.py"
    bad.write_text("from biofilm_ib.api import CONFIG_DIR\nimport biofilm_ib.config\n")
    assert [m for m, _ in imported(bad)] == ["biofilm_ib.api", "biofilm_ib.config"]
