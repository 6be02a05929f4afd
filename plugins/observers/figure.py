"""``figure``: ``figure.png`` of the final state in the run folder (``framework.figures``).

Flow speed, streamlines, particles, intact links and anchors, after the paper's Figure 2; drawn
once the result is written, for complete and interrupted runs alike.
"""

from __future__ import annotations

from pathlib import Path

from framework.hookspecs import hookimpl
from framework.observers import Observer, RunContext
from framework.simulation import Simulation

FIGURE_NAME = "figure.png"


class Figure(Observer):
    name = "figure"

    def __init__(self, run: RunContext):
        self.outdir = run.outdir

    def after_result(self, sim: Simulation, path: Path | None, complete: bool) -> None:
        if self.outdir is None:
            return
        from framework.figures import flow_figure  # matplotlib only where a figure is drawn

        flow_figure(sim, Path(self.outdir) / FIGURE_NAME, title=f"scene {sim.spec.scene}")


@hookimpl
def biofilm_ib_observers():
    return {"figure": Figure}
