"""pluggy hook specifications: one hook per plugin family, each returning named implementations.

A plugin module (built-in or third-party) implements any of these hooks with ``@hookimpl`` and
returns a mapping ``{name: implementation}``.  Collecting the mappings from every plugin lets the
registry list what is available and refuse duplicate names.  Third-party packages are found
through the entry-point group ``biofilm_ib.plugins``.
"""

from __future__ import annotations

from typing import Any

import pluggy

PROJECT = "biofilm_ib"
ENTRY_POINT_GROUP = "biofilm_ib.plugins"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


# --- fluid solver ------------------------------------------------------------------------------
@hookspec
def biofilm_ib_fluid_solvers() -> dict[str, type]:
    """Fluid solver classes, constructed as ``Solver(grid, fluid, dt, **params)``."""


# --- delta kernel ------------------------------------------------------------------------------
@hookspec
def biofilm_ib_kernels() -> dict[str, Any]:
    """Kernel objects with ``support`` (points per direction) and ``phi(r)``."""


# --- spring law --------------------------------------------------------------------------------
@hookspec
def biofilm_ib_spring_laws() -> dict[str, type]:
    """Spring-law classes, constructed as ``Law(dim, d0, **params)``."""


# --- breakage rule -----------------------------------------------------------------------------
@hookspec
def biofilm_ib_breakage_rules() -> dict[str, type]:
    """Breakage-rule classes, constructed as ``Rule(**params)``."""


# --- shape -------------------------------------------------------------------------------------
@hookspec
def biofilm_ib_shapes() -> dict[str, type]:
    """Shape classes, constructed as ``Shape(dim, **params)``."""


# --- configuration -----------------------------------------------------------------------------
@hookspec
def biofilm_ib_config_nodes() -> list[tuple[str, str, Any]]:
    """Hydra config nodes ``(group, name, node)`` a plugin ships without YAML files.

    They are stored in Hydra's ConfigStore before composition, so ``spring=mylaw`` works for a
    third-party law exactly as for a built-in one.
    """
