"""What the implicit integrator carries from step to step: one typed record in the State.

The record (``Memory``) lives in ``state.integrator["implicit"]``, so that a checkpoint encodes
it like any dataclass (by ``module:qualname``) and a resumed run warm-starts, keeps or rebuilds
its preconditioner and reports its Krylov statistics exactly as an uninterrupted one does.  It
holds the run's totals (``Totals``), the particles' velocity of the last two steps (the Krylov
solve's first guess) and what the preconditioner in use was factorised from
(``Factorisation``).  The records are frozen: a step makes new ones, never edits the ones the
State holds.

Checkpoints written before the record (commit 955e315 and earlier) hold the same memory as
eleven untyped keys of ``state.integrator`` (``totals`` as five numbers in the order of
``TOTALS``, ``rate``, ``rate_before``, ``factorised`` as ``(dt, reference, excess)``, the six
``factorised_*`` arrays, and ``displacement`` before the rates were kept); ``recall`` reads
them through ``Memory.from_legacy``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, MutableMapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: the key of the record in ``state.integrator``
KEY = "implicit"
#: the preconditioners by the index the legacy key ``factorised_kind`` stored
LEGACY_KINDS = ("auto", "mobility", "eulerian", "none")
#: the legacy ``totals`` array, in its order (the fields of ``Totals``)
TOTALS = ("steps", "krylov_iterations", "fluid_solves", "preconditioned_steps",
          "largest_krylov_iterations")


@dataclass(frozen=True)
class Totals:
    """The run's counts over its steps (the result's ``integrator_*`` attributes); a step
    retried in halves (``retry.py``) counts each half as a step (and once in
    ``Memory.retried_steps``)."""

    steps: int = 0
    krylov_iterations: int = 0
    fluid_solves: int = 0
    #: steps whose Krylov solve had a preconditioner
    preconditioned_steps: int = 0
    largest_krylov_iterations: int = 0

    def after(self, iterations: int, fluid_solves: int, preconditioned: bool) -> Totals:
        """The totals once a step with these counts is added."""
        return Totals(self.steps + 1, self.krylov_iterations + iterations,
                      self.fluid_solves + fluid_solves,
                      self.preconditioned_steps + int(preconditioned),
                      max(self.largest_krylov_iterations, iterations))


@dataclass(frozen=True)
class Factorisation:
    """What the preconditioner in use was factorised from: enough to tell whether it still
    serves (``preconditioner.Preconditioner.keeps``) and to factorise it again, identically,
    after a resume."""

    #: ``mobility`` or ``eulerian``
    kind: str
    #: the step (s) it was factorised for
    dt: float
    #: the Krylov iterations of the step it was factorised for ...
    reference: int
    #: ... and the iterations the steps since took beyond that, added up
    excess: int
    #: the particles' positions (m, ``n x dim``) each block was factorised at
    positions: np.ndarray
    #: the stiffness matrix ``K`` it was factorised with (CSR: values, columns, row pointers;
    #: each block's rows as of its factorisation)
    data: np.ndarray
    indices: np.ndarray
    indptr: np.ndarray
    #: per block, how many times it has been factorised (the in-memory preconditioner is the
    #: State's while its own counts are these)
    count: np.ndarray
    #: the iterations the last step took beyond ``reference`` (0 in checkpoints written before
    #: it was kept)
    last_excess: int = 0

    def after_step(self, dt: float, iterations: int, fresh: bool) -> Factorisation:
        """The record once a step of ``iterations`` Krylov iterations used it; ``fresh``: it
        was factorised for that step (it becomes the reference)."""
        if fresh:
            return dataclasses.replace(self, dt=dt, reference=iterations, excess=0,
                                       last_excess=0)
        excess = max(iterations - self.reference, 0)
        return dataclasses.replace(self, dt=dt, excess=self.excess + excess,
                                   last_excess=excess)


@dataclass(frozen=True)
class Memory:
    """The implicit integrator's memory between steps."""

    totals: Totals = field(default_factory=Totals)
    #: the particles' velocity ``dX / dt`` of the last step (m/s, ``n dim`` flat) ...
    rate: np.ndarray | None = None
    #: ... and of the step before it
    rate_before: np.ndarray | None = None
    factorisation: Factorisation | None = None
    #: the last displacement (m), from a checkpoint written before the rates were kept
    displacement: np.ndarray | None = None
    #: the run's steps whose solve did not converge, taken in halves instead (``retry.py``)
    retried_steps: int = 0

    def retried(self) -> Memory:
        """The memory once a step has been taken in halves."""
        return dataclasses.replace(self, retried_steps=self.retried_steps + 1)

    def after_step(self, displacement: np.ndarray, dt: float, iterations: int,
                   fluid_solves: int, preconditioned: bool,
                   factorisation: Factorisation | None) -> Memory:
        """The memory once a step has moved the particles by ``displacement`` in ``dt``."""
        before = self.rate_before
        if self.rate is not None and self.rate.shape == displacement.shape:
            before = self.rate
        return Memory(totals=self.totals.after(iterations, fluid_solves, preconditioned),
                      rate=displacement / dt, rate_before=before, factorisation=factorisation,
                      displacement=self.displacement, retried_steps=self.retried_steps)

    @classmethod
    def from_legacy(cls, store: Mapping[str, Any]) -> Memory:
        """The record of the untyped keys of a checkpoint written before it (any of them may
        be missing: none of them is a record of a fresh run)."""
        totals = store.get("totals")
        factorisation = None
        if "factorised" in store and "factorised_positions" in store:
            made_dt, reference, excess = (float(v) for v in store["factorised"])
            factorisation = Factorisation(
                kind=LEGACY_KINDS[int(store["factorised_kind"])], dt=made_dt,
                reference=int(reference), excess=int(excess),
                positions=np.array(store["factorised_positions"]),
                data=np.array(store["factorised_data"]),
                indices=np.array(store["factorised_indices"]),
                indptr=np.array(store["factorised_indptr"]),
                count=np.asarray(store["factorised_count"]).astype(np.int64))
        return cls(totals=Totals() if totals is None else Totals(*(int(v) for v in totals)),
                   rate=store.get("rate"), rate_before=store.get("rate_before"),
                   factorisation=factorisation, displacement=store.get("displacement"))


def recall(store: Mapping[str, Any]) -> Memory:
    """The memory in ``state.integrator``: the record, or the one its legacy keys give."""
    record = store.get(KEY)
    return record if isinstance(record, Memory) else Memory.from_legacy(store)


def remember(store: MutableMapping[str, Any], memory: Memory) -> None:
    """Make ``memory`` the one thing in ``state.integrator`` (legacy keys dropped)."""
    store.clear()
    store[KEY] = memory
