"""The contracts each plugin family fulfils.  The core relies on these and nothing else.

Units: SI throughout.  In 2D every extensive quantity is per metre of (suppressed) depth ``y``:
a link tension is in N/m, an energy in J/m.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from framework.grid import Grid


@runtime_checkable
class Kernel(Protocol):
    """A 1D regularised delta function, ``delta_h(x) = phi(x / h) / h`` per direction."""

    name: str
    support: int  # grid points per direction covered by the kernel

    def phi(self, r: np.ndarray) -> np.ndarray:
        """Kernel values at distances ``r`` (in cells), vectorised over any array shape."""
        ...

    # Optional fast path, used by the spreading operator when present:
    #   weights(xi) -> (first, w): for positions xi (in cells) the index of the first stencil
    #   node, floor(xi - support/2) + 1, and the `support` weights phi(xi - first - j) in the
    #   last axis.  tests/test_kernels.py holds it equal to phi.


@dataclass(frozen=True)
class FluidProperties:
    """Fluid and channel-drive parameters.

    rho : density (kg/m^3); nu : kinematic viscosity (m^2/s);
    advection : whether the explicit advection term is included (off where Re << 1).
    """

    rho: float
    nu: float
    advection: bool = True


class FluidSolver(Protocol):
    """Advances the MAC velocity by one step of size ``dt`` (fixed at construction).

    A solver class is constructed as ``Solver(grid, fluid, dt, **params)`` and may factorise
    whatever it needs once there.
    """

    def step(self, velocity: tuple[np.ndarray, ...], force: tuple[np.ndarray, ...] | None,
             lid_velocity: float) -> tuple[np.ndarray, ...]:
        """Velocity at ``t + dt`` (m/s) from the velocity at ``t``, the force density (N/m^3,
        ``None`` for none) and the ceiling velocity at ``t + dt`` (ignored in a box)."""
        ...

    def divergence(self, velocity: tuple[np.ndarray, ...]) -> np.ndarray:
        """Discrete divergence at cell centres (1/s)."""
        ...


class SpringLaw(Protocol):
    """Link tension as a function of link length.

    Constructed as ``Law(dim, d0, **params)``.  ``tension`` is positive when the link pulls its
    ends together, in N (3D) or N/m (2D).  ``needs_rate`` tells the loop whether to pass the
    link stretching rate ``dl/dt``; ``relaxes`` whether ``advance_rest`` changes rest lengths.
    """

    needs_rate: bool
    relaxes: bool

    def tension(self, length: np.ndarray, rest: np.ndarray,
                rate: np.ndarray | None = None) -> np.ndarray: ...

    def energy(self, length: np.ndarray, rest: np.ndarray) -> np.ndarray:
        """Stored elastic energy per link (J, or J/m in 2D)."""
        ...

    def advance_rest(self, length: np.ndarray, rest: np.ndarray, dt: float) -> np.ndarray: ...


class BreakageRule(Protocol):
    """Decides which intact links break.  Constructed as ``Rule(**params)``.

    ``breaks_links`` is False for a rule that never breaks anything; the loop then skips it.
    """

    breaks_links: bool

    def broken(self, length: np.ndarray, rest: np.ndarray, initial_rest: np.ndarray,
               tension: np.ndarray) -> np.ndarray:
        """Boolean mask of the links (among those passed) that break now."""
        ...


class Shape(Protocol):
    """A region of space that a body fills.  Constructed as ``ShapeClass(dim, **params)``."""

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Boolean mask, points of shape (n, dim) ordered like particle coordinates."""
        ...

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners of a box enclosing the shape (m)."""
        ...


__all__ = ["BreakageRule", "FluidProperties", "FluidSolver", "Grid", "Kernel", "Shape",
           "SpringLaw"]
