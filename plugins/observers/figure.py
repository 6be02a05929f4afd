"""``figure``: ``figure.png`` of the final state in the run folder (``framework.plots``).

Drawn from the result file once it is written (complete and interrupted runs alike), with
``framework.plots.default_figure``: in 2D the flow speed, streamlines, particles, intact links
and anchors of the last snapshot, after the paper's Figure 2; in 3D the particles and links
beside the slices of flow speed and force density (Figure 4).  The same figure is
``biofilm-ib-plot outputs/.../result.nc``.  Without a run folder nothing is drawn.
"""

from __future__ import annotations

import contextlib
import logging
from pathlib import Path

from framework.errors import OutputError
from framework.files import free_space
from framework.hookspecs import hookimpl
from framework.observers import Observer, RunContext
from framework.simulation import Simulation

FIGURE_NAME = "figure.png"
DPI = 150

log = logging.getLogger(__name__)


class Figure(Observer):
    """Draws ``figure.png`` of the final state in the run folder once the result is written."""

    name = "figure"
    display_only = True

    def __init__(self, run: RunContext):
        self.outdir = run.outdir

    def after_result(self, sim: Simulation, path: Path | None, complete: bool) -> None:
        if self.outdir is None or path is None:
            return
        import xarray as xr

        from framework import plots  # matplotlib only where a figure is drawn

        with xr.open_dataset(path) as opened:
            ds = opened.load()
        try:
            fig = plots.default_figure(ds)
        except ValueError as exc:  # e.g. no snapshots and no series to draw
            log.warning("figure: not drawn: %s", exc)
            return
        target = Path(self.outdir) / FIGURE_NAME
        try:
            fig.savefig(target, dpi=DPI)
        except OSError as exc:
            with contextlib.suppress(OSError):  # no half-written picture
                target.unlink(missing_ok=True)
            reason = exc.strerror or type(exc).__name__
            raise OutputError(f"could not write the figure {target}: {reason}"
                              f"{free_space(target.parent)}; the result {path} is written "
                              f"(draw it later with biofilm-ib-plot {path})", path=target,
                              reason=reason) from None


@hookimpl
def biofilm_ib_observers():
    return {"figure": Figure}
