"""The fluid's response to a force, tabulated: ``R = P A^-1 P`` of one step from rest.

On a grid periodic along a direction, ``R`` (``Simulation.fluid_response`` after the solver's
projection) is invariant under a shift by whole cells along it, so it is known from its
responses to a unit force density on one face per component and per index across the walls:
``dim * Nz`` fluid solves in a channel (129 on the conceptual scene), once per step size
(``table``; kept for the last few step sizes, ``Recent``: a step that follows the particles
goes up and down a ladder of a few sizes, and recomputing the table at each change took a third
of a flow cell's run).  ``fluid_block`` gathers from it the entries of ``R`` between any set of
faces: the mobility preconditioner's ``J R J^T``.  (Applying all of ``R`` from the table, as a
convolution along the periodic axes with one dense matrix per wavenumber, was tried: exact to
1e-14, but as slow as the fluid solve in 2D and slower in 3D, memory-bound on the matrices.)
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

import numpy as np

from biofilm_ib.plugin import Grid

#: entries of the gather's index arrays at a time
GATHER_ENTRIES = 2_000_000
#: bytes of response tables kept (the newest is kept whatever its size): eight sizes of step
#: of the 2D flow cell (17 MB each), three of the 3D mushroom (160 MB each)
TABLE_MEMORY = 512 * 2**20

Velocity = tuple[np.ndarray, ...]
Kept = TypeVar("Kept")


class Recent(Generic[Kept]):
    """The arrays last made, by key, up to ``limit`` bytes in all (the newest is kept whatever
    its size): what a change of step size would otherwise make again.  Recomputing gives the
    same arrays, so keeping them changes no result."""

    def __init__(self, limit: int):
        self.limit = limit
        self._kept: OrderedDict[Hashable, tuple[Kept, int]] = OrderedDict()

    def get(self, key: Hashable) -> Kept | None:
        """The value kept for ``key`` (now the newest), or ``None``."""
        if key not in self._kept:
            return None
        self._kept.move_to_end(key)
        return self._kept[key][0]

    def put(self, key: Hashable, value: Kept, size: int) -> Kept:
        """Keep ``value`` (``size`` bytes) for ``key``, dropping the oldest beyond the limit."""
        self._kept[key] = (value, size)
        self._kept.move_to_end(key)
        while len(self._kept) > 1 and sum(s for _, s in self._kept.values()) > self.limit:
            self._kept.popitem(last=False)
        return value


class ResponseTable:
    """``R`` of one step ``dt`` from rest, from ``dim * Nz`` fluid solves per ``dt``."""

    def __init__(self, grid: Grid, response: Callable[[Velocity, float], Velocity]):
        """``response(force_density, dt) -> velocity``: the fluid's velocity (m/s) after one
        step ``dt`` from rest under a force density (N/m^3 per component), projected as the
        implicit step projects it."""
        self.grid = grid
        self.response = response
        self.shapes = [grid.velocity_shape(c) for c in range(grid.dim)]
        self.sizes = [int(np.prod(shape)) for shape in self.shapes]
        self.starts = np.cumsum([0, *self.sizes])
        self._tables: Recent[np.ndarray] = Recent(TABLE_MEMORY)
        # every unknown's component and its node index along each array axis
        component, index = [], []
        for c, shape in enumerate(self.shapes):
            component.append(np.full(self.sizes[c], c))
            index.append(np.indices(shape).reshape(grid.dim, -1))
        self._component = np.concatenate(component)
        self._index = index
        # the array axes along which ``R`` is shift invariant (periodic) or not (walls): the
        # walls' axis is the first, z
        self._shifted = sorted(grid.axis(d) for d in range(grid.dim) if grid.periodic[d])
        self._fixed = [a for a in range(grid.dim) if a not in self._shifted]
        self._fixed_counts = [int(np.prod([shape[a] for a in self._fixed]))
                              for shape in self.shapes]

    def table(self, dt: float) -> np.ndarray:
        """``T[c, k]``: the response (all unknowns, ravelled and concatenated) to a unit force
        density on component ``c``'s face at index 0 along the periodic axes and ``k`` (the
        ravelled index over the other axes) across the walls; computed once per ``dt`` (kept
        for the last few)."""
        kept = self._tables.get(dt)
        if kept is not None:
            return kept
        g = self.grid
        table = np.zeros((g.dim, max(self._fixed_counts), int(self.starts[-1])))
        for c in range(g.dim):
            counts = [self.shapes[c][a] for a in self._fixed]
            for k in range(self._fixed_counts[c]):
                where = [0] * g.dim
                for a, i in zip(self._fixed, np.unravel_index(k, counts), strict=True):
                    where[a] = int(i)
                force = [np.zeros(s) for s in self.shapes]
                force[c][tuple(where)] = 1.0
                table[c, k] = np.concatenate([v.ravel() for v in self.response(tuple(force), dt)])
        return self._tables.put(dt, table, table.nbytes)

    def fluid_block(self, unknowns: np.ndarray, dt: float) -> np.ndarray:
        """``R`` between ``unknowns`` (global indices), gathered from the table: the response
        at ``u`` to a unit force density at ``v`` is the table's for ``v``'s component and
        wall-normal index, read at ``u`` shifted back by ``v``'s periodic indices."""
        table = self.table(dt)
        g = self.grid
        component = self._component[unknowns]
        local = unknowns - self.starts[component]
        index = np.empty((g.dim, unknowns.size), dtype=np.int64)
        for c in range(g.dim):
            mine = component == c
            index[:, mine] = self._index[c][:, local[mine]]
        # the source's column in the table: its component and its index across the walls
        source_key = np.zeros(unknowns.size, dtype=np.int64)
        for c in range(g.dim):
            mine = component == c
            counts = [self.shapes[c][a] for a in self._fixed]
            if counts:
                source_key[mine] = np.ravel_multi_index(
                    tuple(index[a, mine] for a in self._fixed), counts)
        # the receiver's position relative to the source, along the periodic axes, a few
        # hundred receivers at a time (the index arrays are as large as their rows of R)
        block = np.empty((unknowns.size, unknowns.size))
        chunk = max(1, GATHER_ENTRIES // unknowns.size)
        for c in range(g.dim):  # receivers of one component at a time share one shape
            shape = self.shapes[c]
            receivers = np.flatnonzero(component == c)
            for first in range(0, receivers.size, chunk):
                rows = receivers[first:first + chunk]
                relative = []
                for a in range(g.dim):
                    if a in self._shifted:
                        relative.append(np.mod(index[a, rows][:, None] - index[a][None, :],
                                               shape[a]))
                    else:
                        relative.append(np.broadcast_to(index[a, rows][:, None],
                                                        (rows.size, unknowns.size)))
                flat = np.ravel_multi_index(tuple(relative), shape) + self.starts[c]
                block[rows] = table[component[None, :], source_key[None, :], flat]
        return block
