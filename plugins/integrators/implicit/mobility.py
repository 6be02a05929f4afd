"""The mobility preconditioner of the implicit coupling: the step's own operator, inverted.

The implicit step solves ``(I + dt M K) dX = b`` (``integrator.py``), with
``M = J R S`` the particles' mobility, ``R`` the fluid's response to a projected force density,
``S = J^T / h^dim`` spreading and ``K`` the links' stiffness.  The entries of ``R`` between the
faces the particles' stencils touch are gathered from the response table (``response.py``),
``M`` is formed (``J R J^T / h^dim``, sparse times dense) and ``I + dt M K`` LU-factorised in
single precision: the exact operator of the step at those positions, to single precision.
Block diagonal over the bodies (a floc is refactorised on its own as it drifts; the bodies'
coupling through the fluid is left to the Krylov solver).  Preconditioned by it, flexible GMRES
converges in two or three iterations at the step it was factorised for and in a few more while
the particles stay near those positions; the integrator keeps the factorisation from step to
step (``preconditioner.Preconditioner.keeps``).

The factorisation is dense, ``(N dim)^3 / 3`` flops for ``N`` particles (17 ms in single
precision for the 702-particle colony), and the block of ``R`` grows with the square of the
faces the stencils reach; ``MOBILITY_LIMIT`` and ``BLOCK_LIMIT`` bound what it takes on (the
3D mushroom's 21 519 unknowns are beyond it).  Splitting one body into spatial blocks to stay
within them does not work: the coupling between the parts is what the preconditioner is for
(the conceptual colony in 4 blocks needs 168 iterations at 100 Pa, unpreconditioned 113, whole 4).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from biofilm_ib.plugin import dilate
from biofilm_ib.plugins.integrators.implicit.preconditioner import Preconditioner
from biofilm_ib.plugins.integrators.implicit.response import Recent, ResponseTable

#: the largest ``N dim`` (unknowns of the implicit step) the dense factorisation takes on:
#: 8 000 unknowns are 0.5 GB and about 3 minutes of LU on this 2-core machine
MOBILITY_LIMIT = 8_000
#: the fluid block is gathered this many nodes beyond the faces the stencils touch
BLOCK_MARGIN = 2
#: the most faces the fluid block takes on (its entries are 8 bytes: 12 000 faces are 1.2 GB)
BLOCK_LIMIT = 12_000
#: bytes of fluid blocks kept, per body and step size, for a step that changes size (the
#: newest is kept whatever its size): the flow cell's colony's are about 60 MB
BLOCK_MEMORY = 1024 * 2**20


class MobilityPreconditioner(Preconditioner):
    """``r -> (I + dt J R S K)^-1 r`` at the positions and stiffness of ``update``, one block
    per body."""

    kind = "mobility"

    def __init__(self, table: ResponseTable):
        """``table``: the fluid's response the step applies (``response.py``)."""
        self.table = table
        self.grid = table.grid
        #: per block: its unknowns and the LU factors of its operator
        self._lu: dict[int, tuple[np.ndarray, tuple]] = {}
        #: per block and step size: ``(faces, R between them)``, kept while its stencils stay
        #: inside
        self._blocks: Recent[tuple[np.ndarray, np.ndarray]] = Recent(BLOCK_MEMORY)

    def blocks(self, body: np.ndarray, dim: int) -> list[np.ndarray]:
        """Every body's unknowns, a block of its own: a floc drifting through the channel is
        refactorised without the colony it passes (their coupling through the fluid is left to
        the Krylov solver)."""
        return [(np.flatnonzero(body == b)[:, None] * dim + np.arange(dim)).ravel()
                for b in np.unique(body)]

    def neighbourhood(self, unknowns: np.ndarray) -> np.ndarray:
        """``unknowns`` and those within ``BLOCK_MARGIN`` nodes of them, sorted: the fluid
        block is gathered for these, so that it serves while the particles' stencils move
        inside them."""
        out, starts = [], self.table.starts
        for c, shape in enumerate(self.table.shapes):
            mask = np.zeros(self.table.sizes[c], dtype=bool)
            mine = unknowns[(unknowns >= starts[c]) & (unknowns < starts[c + 1])]
            mask[mine - starts[c]] = True
            grown = dilate(mask.reshape(shape), self.grid, BLOCK_MARGIN)
            out.append(np.flatnonzero(grown.ravel()) + starts[c])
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
        cached = self._blocks.get((group, dt))
        if cached is None or not np.all(np.isin(touched, cached[0], assume_unique=True)):
            near = self.neighbourhood(touched)
            block = self.table.fluid_block(near, dt)
            cached = self._blocks.put((group, dt), (near, block), block.nbytes)
        where = np.searchsorted(cached[0], touched)
        fluid = cached[1][np.ix_(where, where)]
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
