"""What every preconditioner of the implicit step is: the protocol and the rule that keeps one.

The implicit step solves ``(I + dt J R S K) dX = b`` by flexible GMRES (``krylov.py``),
preconditioned on the right by an approximate inverse of that operator.  A preconditioner
(``Preconditioner``) is built block by block (``update``: factorise one block of unknowns for
the step's ``J``, ``K`` and ``dt``), applied to a residual (calling it), and kept from step to
step while it serves (``keeps``: keep or rebuild, per block).  Two implement it: ``mobility``
(``mobility.py``, the step's operator itself, one block per body) and ``eulerian``
(``eulerian.py``, the links as an Eulerian viscosity, one block); ``choice.py`` picks one for a
step and rebuilds it after a resume.

A factorisation is the consistent inverse of the operator at the positions and stiffness it
was built from; it is kept while that is close to the step's (``REUSE_DRIFT``), the links are
those it was built with, and the iterations it costs beyond those of the step it was built for
stay within ``REUSE_EXCESS`` in all and ``REUSE_STEP_EXCESS`` at the last step.  The rule reads
the ``Factorisation`` record of the State alone, so that a resumed run keeps and rebuilds exactly
when an uninterrupted one does.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
import scipy.sparse as sp

from biofilm_ib.plugin import Grid
from biofilm_ib.plugins.integrators.implicit.memory import Factorisation

#: a factorised preconditioner is kept from step to step, as the consistent inverse of the
#: operator at the positions and stiffness it was built from, while no particle has moved more
#: than this many grid spacings from there ...
REUSE_DRIFT = 0.2
#: ... no link has broken, and the Krylov iterations the steps since took beyond those of the
#: step it was built for add up to at most this many (a factorisation costs the mobility
#: preconditioner of the conceptual colony as much as about 100 iterations) ...
REUSE_EXCESS = 100
#: ... and at the last step to at most this many: a factorisation that already cost a quarter
#: of a new one in one step costs more than a new one at the next (in Stokes flow, a stiff
#: dashpot's kept factorisation took 2, 59, 140 iterations on three steps, a new one 2 to 4)
REUSE_STEP_EXCESS = REUSE_EXCESS // 4


def serves(made: Factorisation | None, kind: str, positions: np.ndarray,
           stiffness: sp.csr_matrix, dt: float) -> bool:
    """Whether the factorisation ``made`` records may still serve a step with these positions
    (m), stiffness and ``dt`` (s) as a preconditioner of ``kind``: the same kind, step and
    links, and its excess iterations within ``REUSE_EXCESS`` (``REUSE_STEP_EXCESS`` at the
    last step)."""
    return bool(made is not None and made.kind == kind and made.dt == dt
                and made.excess <= REUSE_EXCESS and made.last_excess <= REUSE_STEP_EXCESS
                and made.positions.shape == positions.shape
                and np.array_equal(made.indptr, stiffness.indptr)
                and np.array_equal(made.indices, stiffness.indices))


@runtime_checkable
class Preconditioner(Protocol):
    """An approximate inverse of the implicit step's operator ``I + dt J R S K``, block
    diagonal over blocks of unknowns (``particle * dim + component``).

    Build: ``update``; apply: call it on a residual; keep or rebuild: ``keeps``.  Implementations
    subclass this protocol for the shared ``keeps``.
    """

    #: its name, as ``integrator.preconditioner`` takes it
    kind: str
    #: the grid it was made for
    grid: Grid

    def blocks(self, body: np.ndarray, dim: int) -> list[np.ndarray]:
        """The unknowns of each block it factorises on its own, for particles of these bodies
        (``body``, one entry per movable particle) in ``dim`` dimensions."""
        ...

    def update(self, interpolation: sp.csr_matrix, stiffness: sp.csr_matrix, dt: float,
               group: int = 0, dofs: np.ndarray | None = None) -> None:
        """Build: factorise block ``group`` (unknowns ``dofs``; all where ``None``) for the
        interpolation ``J`` (``interpolation``), the stiffness ``K`` (N/m) and the step ``dt``
        (s); the other blocks stay as they are."""
        ...

    def __call__(self, residual: np.ndarray) -> np.ndarray:
        """Apply: the approximate ``(I + dt J R S K)^-1 residual``."""
        ...

    def keeps(self, made: Factorisation | None, positions: np.ndarray,
              stiffness: sp.csr_matrix, dt: float, blocks: list[np.ndarray]) -> np.ndarray | None:
        """Keep or rebuild: ``None`` where the factorisation ``made`` records does not serve this
        step (``serves``: every block is rebuilt), else per block whether it is kept (it is
        rebuilt on its own once one of its particles is ``REUSE_DRIFT h`` from where it was
        factorised: a floc drifting through the channel, not the colony it passes)."""
        if not serves(made, self.kind, positions, stiffness, dt):
            return None
        dim = positions.shape[1]
        moved = np.abs(positions - made.positions).max(axis=1)
        drift = np.array([moved[dofs[::dim] // dim].max() for dofs in blocks])
        return ~(drift > REUSE_DRIFT * self.grid.h)
