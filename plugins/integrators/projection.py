"""The solver's projection, for the integrators that project the spread force."""

from __future__ import annotations

from collections.abc import Callable

from biofilm_ib.plugin import ConfigError, Simulation, member


def solver_projection(sim: Simulation, setting: str) -> Callable:
    """The solver's ``project(field)`` (``protocols.OPTIONAL``); a solver without one stops
    the run with one line naming ``setting``, the configuration that needs it."""
    project = member(sim.solver, "solver", "project")
    if project is None:
        raise ConfigError(f"{setting}: the solver {type(sim.solver).__name__} has no "
                          f"project(field) (protocols.OPTIONAL), which it needs; allowed "
                          f"solvers are those with one, fft and projection_adi among the "
                          f"built-ins")
    return project
