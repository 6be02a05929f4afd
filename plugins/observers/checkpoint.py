"""``checkpoint``: write ``checkpoint.npz`` into the run folder on a schedule.

Every ``interval`` seconds of simulated time (0: not on this schedule) and every
``wall_interval`` seconds of wall-clock time (0: not on that one), and when the run is
interrupted (Ctrl-C, SIGTERM); the one it replaces is kept as ``checkpoint.previous.npz``; both
are removed once the complete result is written.  ``resume=true`` continues
from it (``framework.checkpoint``).  A run kept in memory (no run folder) writes none.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from framework import checkpoint
from framework.doc import Doc
from framework.hookspecs import hookimpl
from framework.observers import INTERRUPTED, AnyOf, EveryTime, EveryWall, Observer, RunContext
from framework.simulation import Simulation


class Checkpoint(Observer):
    name = "checkpoint"
    order = 20  # after every other observer has recorded the step

    def __init__(self, run: RunContext,
                 interval: Annotated[float, Doc("s", "simulated time between checkpoints (0: "
                                                     "none on this schedule)")] = 0.0,
                 wall_interval: Annotated[float, Doc("s", "wall-clock time between "
                                                          "checkpoints (0: none)")] = 600.0):
        if interval < 0 or wall_interval < 0:
            raise ValueError(f"interval={interval} and wall_interval={wall_interval} must be "
                             f">= 0 (0 switches that schedule off)")
        self.run = run
        self.path = None if run.outdir is None else Path(run.outdir) / checkpoint.CHECKPOINT_NAME
        schedules = []
        if interval > 0:
            schedules.append(EveryTime(interval, at_end=False))
        if wall_interval > 0:
            schedules.append(EveryWall(wall_interval))
        self.schedule = AnyOf(*schedules) if self.path is not None and schedules else None

    def observe(self, sim: Simulation) -> None:
        if not sim.finished:  # the result itself follows at once
            checkpoint.save(self.path, sim, self.run)

    def finish(self, sim: Simulation, outcome: str) -> None:
        if outcome == INTERRUPTED and self.path is not None:
            checkpoint.save(self.path, sim, self.run)

    def after_result(self, sim: Simulation, path: Path | None, complete: bool) -> None:
        if complete and self.path is not None:
            checkpoint.discard(self.path.parent)  # the result is complete: nothing to resume


@hookimpl
def biofilm_ib_observers():
    return {"checkpoint": Checkpoint}
