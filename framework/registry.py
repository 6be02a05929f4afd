"""The plugin registry: built-in plugins and third-party ones, found and listed the same way.

Built-ins are the modules of the ``plugins`` package, discovered by walking it (no list of names
is kept anywhere); third-party modules arrive through the entry-point group
``biofilm_ib.plugins``.  Both register with the same pluggy hooks, one per family of
``biofilm_ib.families``.

Library code takes a ``Registry`` argument; only the entry points (the command line and
``biofilm_ib.compose`` / ``biofilm_ib.run`` when given none) use ``default_registry()``.
"""

from __future__ import annotations

import functools
import importlib
import pkgutil
from typing import Any

import pluggy

from biofilm_ib import hookspecs
from biofilm_ib.errors import ConfigError
from biofilm_ib.families import FAMILIES


def _builtin_modules() -> list[Any]:
    import biofilm_ib.plugins as plugins

    names = sorted(m.name for m in pkgutil.walk_packages(plugins.__path__, "biofilm_ib.plugins.")
                   if not m.ispkg)
    return [importlib.import_module(name) for name in names]


class Registry:
    """Implementations per family, collected from every registered plugin."""

    def __init__(self, manager: pluggy.PluginManager):
        self.manager = manager
        self._families: dict[str, dict[str, Any]] = {}
        self._origin: dict[tuple[str, str], str] = {}
        dists = {id(plugin): f"{dist.project_name}=={dist.version}"
                 for plugin, dist in manager.list_plugin_distinfo()}
        for name, fam in FAMILIES.items():
            table: dict[str, Any] = {}
            hook = getattr(manager.hook, fam.hook)
            for impl in hook.get_hookimpls():
                for key, obj in (impl.function() or {}).items():
                    if key in table:
                        raise ConfigError(
                            f"{name} plugin name '{key}' is registered twice, by "
                            f"{self._origin[(name, key)]} and {impl.plugin_name}")
                    table[key] = obj
                    origin = getattr(impl.plugin, "__name__", impl.plugin_name)
                    if id(impl.plugin) in dists:
                        origin += f", {dists[id(impl.plugin)]}"
                    self._origin[(name, key)] = origin
            self._families[name] = table

    def available(self) -> dict[str, list[str]]:
        """Family -> sorted implementation names."""
        return {family: sorted(table) for family, table in self._families.items()}

    def get(self, family: str, name: str) -> Any:
        """The implementation registered as ``name``; a ConfigError lists the known ones."""
        if family not in self._families:
            raise ConfigError(f"unknown plugin family '{family}'; known families: "
                              f"{', '.join(self._families)}")
        table = self._families[family]
        if name not in table:
            raise ConfigError(f"unknown {family} '{name}'; known {family} names: "
                              f"{', '.join(sorted(table)) or '(none)'}")
        return table[name]

    def origin(self, family: str, name: str) -> str:
        """Which plugin module provided an implementation (and its distribution, for one
        installed through the entry-point group)."""
        return self._origin[(family, name)]

    def config_nodes(self) -> list[tuple[str, str, Any]]:
        """Extra config nodes the plugins ship (``biofilm_ib_config_nodes``)."""
        nodes: list[tuple[str, str, Any]] = []
        for result in self.manager.hook.biofilm_ib_config_nodes():
            nodes.extend(result or [])
        return nodes

    def distributions(self) -> list[str]:
        """``name==version`` of the third-party distributions that provided plugins."""
        return sorted({f"{dist.project_name}=={dist.version}"
                       for _, dist in self.manager.list_plugin_distinfo()})


def make_manager(extra_plugins: tuple[Any, ...] = (), entry_points: bool = True
                 ) -> pluggy.PluginManager:
    """A plugin manager with the built-ins, the entry-point plugins and ``extra_plugins``."""
    manager = pluggy.PluginManager(hookspecs.PROJECT)
    manager.add_hookspecs(hookspecs)
    for module in _builtin_modules():
        manager.register(module, name=module.__name__)
    if entry_points:
        manager.load_setuptools_entrypoints(hookspecs.ENTRY_POINT_GROUP)
    for plugin in extra_plugins:
        manager.register(plugin)
    manager.check_pending()
    return manager


@functools.cache
def default_registry() -> Registry:
    """The built-ins and every installed third-party plugin (built once per process)."""
    return Registry(make_manager())


def available() -> dict[str, list[str]]:
    """Family -> sorted implementation names, e.g. ``{"kernel": ["peskin3", "peskin4"], ...}``."""
    return default_registry().available()


def get(family: str, name: str) -> Any:
    """The implementation registered as ``name`` in ``family``; a ConfigError lists the known."""
    return default_registry().get(family, name)
