"""pluggy hook specifications: one hook per plugin family, each returning named implementations.

A plugin module (built-in or third-party) implements any of these hooks with ``@hookimpl`` and
returns a mapping ``{name: implementation}``.  Collecting the mappings from every plugin lets the
registry list what is available and refuse duplicate names.  Third-party packages are found
through the entry-point group ``biofilm_ib.plugins``.

The family hooks are generated from the table in ``framework.families`` (one hook per family,
named there), so that a family is declared once:

=================================  ==================================================
hook                               returns ``{name: class}`` of
=================================  ==================================================
``biofilm_ib_fluid_solvers``       fluid solvers
``biofilm_ib_kernels``             delta kernels
``biofilm_ib_spring_laws``         spring laws
``biofilm_ib_breakage_rules``      breakage rules
``biofilm_ib_integrators``         time integrators
``biofilm_ib_observers``           observers
``biofilm_ib_bodies``              body kinds
``biofilm_ib_shapes``              shapes
``biofilm_ib_config_nodes``        extra Hydra config nodes ``[(group, name, node)]``
=================================  ==================================================
"""

from __future__ import annotations

from typing import Any

import pluggy

from framework.families import FAMILIES

PROJECT = "biofilm_ib"
ENTRY_POINT_GROUP = "biofilm_ib.plugins"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


def _family_spec(hook: str, summary: str):
    def spec() -> dict[str, Any]:
        """Named implementations of one family."""

    spec.__name__ = spec.__qualname__ = hook
    spec.__doc__ = f"{summary[0].upper()}{summary[1:]}, as ``{{name: implementation}}``."
    return hookspec(spec)


for _family in FAMILIES.values():
    globals()[_family.hook] = _family_spec(_family.hook, _family.summary)


@hookspec
def biofilm_ib_config_nodes() -> list[tuple[str, str, Any]]:
    """Extra Hydra config nodes ``(group, name, node)`` a plugin ships without YAML files.

    Every implementation of a ``choice`` or ``many`` family already gets a node with its
    constructor's defaults; this hook adds variants (say an experiment).  They are stored in
    Hydra's ConfigStore before composition.
    """
