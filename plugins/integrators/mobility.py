"""The mobility preconditioner of the implicit coupling: the step's own operator, inverted.

The implicit step solves ``(I + dt M K) dX = b`` (``plugins/integrators/implicit.py``), with
``M = J R S`` the particles' mobility, ``R`` the fluid's response to a projected force density
(``Simulation.fluid_response`` after the solver's projection), ``S = J^T / h^dim`` spreading and
``K`` the links' stiffness.  On a grid periodic along a direction ``R`` is invariant under a
shift by whole cells along it, so every entry of ``R`` is one of the responses to a unit force
density on a single face per component and per index across the walls: ``dim * Nz`` fluid
solves in a channel (128 on the conceptual scene), tabulated once per step size.  From the table
the entries of ``R`` between the faces the particles' stencils touch are gathered, ``M`` is
formed (``J R J^T / h^dim``, sparse times dense), and ``I + dt M K`` is LU-factorised: the exact
operator of the step at those positions (to round-off: the table's shifts are exact only in
exact arithmetic).  Preconditioned by it, GMRES converges in one or two iterations at the step
it was factorised for, and in a few while the particles stay near those positions; the
integrator keeps the factorisation from step to step until they drift (``REUSE_DRIFT``), a link
breaks, or the iterations grow (``REUSE_GROWTH``).

The factorisation is dense, ``(N dim)^3 / 3`` flops for ``N`` particles (40 ms in single
precision for the 930-particle colony), and the block of ``R`` grows with the square of the
faces the stencils reach; ``MOBILITY_LIMIT`` and ``BLOCK_LIMIT`` bound what it takes on (the
3D mushroom's 21 519 unknowns are beyond it).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from biofilm_ib.plugin import Grid, dilate

#: the largest ``N dim`` (unknowns of the implicit step) the dense factorisation takes on:
#: 8 000 unknowns are 0.5 GB and about 3 minutes of LU on this 2-core machine
MOBILITY_LIMIT = 8_000
#: the fluid block is gathered this many nodes beyond the faces the stencils touch
BLOCK_MARGIN = 2
#: the most faces the fluid block takes on (its entries are 8 bytes: 12 000 faces are 1.2 GB)
BLOCK_LIMIT = 12_000
#: entries of the gather's index arrays at a time
GATHER_ENTRIES = 2_000_000


class MobilityPreconditioner:
    """``r -> (I + dt J R S K)^-1 r`` at the positions and stiffness of ``update``."""

    def __init__(self, grid: Grid, response):
        """``response(force_density, dt) -> velocity``: the fluid's velocity (m/s) after one
        step ``dt`` from rest under a force density (N/m^3 per component), projected as the
        implicit step projects it."""
        self.grid = grid
        self.response = response
        self.shapes = [grid.velocity_shape(c) for c in range(grid.dim)]
        self.sizes = [int(np.prod(shape)) for shape in self.shapes]
        self.starts = np.cumsum([0, *self.sizes])
        self._table: tuple[float, np.ndarray] | None = None
        #: per block: its unknowns and the LU factors of its operator
        self._lu: dict[int, tuple[np.ndarray, tuple]] = {}
        #: per block: ``(dt, faces, R between them)``, kept while its stencils stay inside
        self._blocks: dict[int, tuple[float, np.ndarray, np.ndarray]] = {}
        # every unknown's component and its node index along each array axis
        component, index = [], []
        for c, shape in enumerate(self.shapes):
            component.append(np.full(self.sizes[c], c))
            index.append(np.indices(shape).reshape(grid.dim, -1))
        self._component = np.concatenate(component)
        self._index = index
        # the array axes along which ``R`` is shift invariant (periodic) or not (walls)
        self._shifted = [grid.axis(d) for d in range(grid.dim) if grid.periodic[d]]
        self._fixed = [a for a in range(grid.dim) if a not in self._shifted]

    # --- the table of responses -------------------------------------------------------------
    def table(self, dt: float) -> np.ndarray:
        """``T[c, k]``: the response (all unknowns, ravelled and concatenated) to a unit force
        density on component ``c``'s face at index 0 along the periodic axes and ``k`` (the
        ravelled index over the other axes) across the walls; computed once per ``dt``."""
        if self._table is not None and self._table[0] == dt:
            return self._table[1]
        g = self.grid
        fixed_counts = [[shape[a] for a in self._fixed] for shape in self.shapes]
        most = max(int(np.prod(counts)) for counts in fixed_counts)
        table = np.zeros((g.dim, most, int(self.starts[-1])))
        for c in range(g.dim):
            for k in range(int(np.prod(fixed_counts[c]))):
                where = [0] * g.dim
                for a, i in zip(self._fixed, np.unravel_index(k, fixed_counts[c]), strict=True):
                    where[a] = int(i)
                force = [np.zeros(s) for s in self.shapes]
                force[c][tuple(where)] = 1.0
                table[c, k] = np.concatenate([v.ravel() for v in self.response(tuple(force), dt)])
        self._table = (dt, table)
        return table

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

    def neighbourhood(self, unknowns: np.ndarray) -> np.ndarray:
        """``unknowns`` and those within ``BLOCK_MARGIN`` nodes of them, sorted: the fluid
        block is gathered for these, so that it serves while the particles' stencils move
        inside them."""
        out = []
        for c, shape in enumerate(self.shapes):
            mask = np.zeros(self.sizes[c], dtype=bool)
            mine = unknowns[(unknowns >= self.starts[c]) & (unknowns < self.starts[c + 1])]
            mask[mine - self.starts[c]] = True
            grown = dilate(mask.reshape(shape), self.grid, BLOCK_MARGIN)
            out.append(np.flatnonzero(grown.ravel()) + self.starts[c])
        return np.concatenate(out)

    def fits(self, interpolation: sp.csr_matrix) -> str | None:
        """``None`` where a step with this ``J`` fits the dense factorisation, else why not."""
        unknowns = interpolation.shape[0]
        if unknowns > MOBILITY_LIMIT:
            return f"the step has {unknowns} unknowns, more than the {MOBILITY_LIMIT} it takes"
        faces = self.neighbourhood(np.unique(interpolation.indices)).size
        if faces > BLOCK_LIMIT:
            return (f"the particles' stencils reach {faces} velocity faces, more than the "
                    f"{BLOCK_LIMIT} it takes")
        return None

    # --- build and apply -------------------------------------------------------------------
    def update(self, interpolation: sp.csr_matrix, stiffness: sp.csr_matrix, dt: float,
               group: int = 0, dofs: np.ndarray | None = None) -> None:
        """Factorise ``I + dt J R S K`` for ``J`` (``interpolation``) and ``K`` (``stiffness``)
        on the unknowns ``dofs`` (all where ``None``), as block ``group``: the other blocks'
        factorisations stay (the preconditioner is block diagonal over them)."""
        if dofs is None:
            dofs = np.arange(interpolation.shape[0])
        rows = interpolation[dofs].tocsr()
        touched = np.unique(rows.indices[rows.data != 0.0])
        jr = rows[:, touched].tocsr()
        cached = self._blocks.get(group)
        if cached is None or cached[0] != dt or \
                not np.all(np.isin(touched, cached[1], assume_unique=True)):
            near = self.neighbourhood(touched)
            cached = self._blocks[group] = (dt, near, self.fluid_block(near, dt))
        where = np.searchsorted(cached[1], touched)
        fluid = cached[2][np.ix_(where, where)]
        mobility = (jr @ (jr @ fluid).T).T / self.grid.cell_volume  # J R J^T / h^dim
        block = stiffness[dofs][:, dofs].tocsr()
        operator = (block.T @ mobility.T).T  # M K, sparse K on the right
        operator *= dt
        operator[np.diag_indices_from(operator)] += 1.0
        # single precision: the solve reads the whole factor, and a preconditioner exact to
        # 1e-7 relative (times the condition number) serves as well as one exact to 1e-16
        self._lu[group] = (dofs, sla.lu_factor(operator.astype(np.float32), overwrite_a=True,
                                               check_finite=False))

    def __call__(self, residual: np.ndarray) -> np.ndarray:
        out = residual.copy()
        for dofs, lu in self._lu.values():
            out[dofs] = sla.lu_solve(lu, residual[dofs].astype(np.float32), check_finite=False)
        return out
