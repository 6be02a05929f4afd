"""The guard: stops a run at the onset of an instability and names its likely cause.

After every step the guard looks for what precedes a blow-up, cheapest first:

- **non-finite values** in the flow;
- **CFL**: the flow crossing more than one cell in a step (``max |u| dt / h > 1``; not
  without advection, where nothing carries the flow across cells and the viscous step is
  implicit: a Stokes run's step is bounded by what its particles do); the particles' own check
  is in ``Simulation.move``;
- **particles leaving the domain** through a channel's floor or ceiling (by more than a cell:
  the kernel's wall reflection takes a particle a little outside);
- **links too stiff for this dt**: the explicit coupling's unstable mode makes the particles'
  velocity increments reverse direction every step while growing (``oscillation.flips``);
  ``STIFF_STEPS`` such steps in a row stop the run with the step ``biofilm_ib.step.timestep``
  would take for the current links.

It also warns, once, when links are stretched to over twice their rest length and wider than
the kernel's support: the kernels of their ends no longer overlap and fluid **leaks** through
the network there (no blow-up follows, but the body no longer holds the fluid).  A stop raises
``SimulationUnstable`` with the cause and a suggested ``dt`` (its attribute ``suggested_dt``);
the ``checkpoint`` observer then keeps the last good state, from which ``resume=true dt=...``
continues.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from typing import TYPE_CHECKING

import numpy as np

from biofilm_ib.step import oscillation, timestep
from biofilm_ib.utils.errors import SimulationUnstable
from biofilm_ib.utils.grid import CHANNEL

if TYPE_CHECKING:
    from biofilm_ib.machinery.phases import Inspected, StepReport

log = logging.getLogger("biofilm_ib")

#: reversed, growing steps in a row that stop the run (a start-up transient of stable modes
#: can reverse and grow for a few steps: studies/stability saw up to 7)
STIFF_STEPS = 10
#: a link longer than this many rest lengths and than the kernel's support leaks
STRETCH = 2.0
#: a flow this many times faster than the fastest imposed speed (ceiling and drive) is
#: driven by the links
RUNAWAY = 10.0


class Guard:
    """Per-step checks of one simulation (cheap: maxima and dot products of arrays it has)."""

    def __init__(self, sim: Inspected):
        self.sim = sim
        self.previous_velocity: np.ndarray | None = None
        self.previous_increment: np.ndarray | None = None
        #: reversed, growing steps in a row
        self.reversals = 0
        self.leak_warned = False
        #: without advection the flow's speed bounds no step (the viscous step is implicit,
        #: nothing advects the flow: a stress-controlled plate's fast gap flow, or a Stokes run
        #: at a step longer than the lid's cell crossing), so the flow's CFL is not checked;
        #: the particles' own check (``Simulation.move``) holds
        self.stokes = not sim.fluid.advection

    # --- the checks ------------------------------------------------------------------------
    def check(self, report: StepReport) -> None:
        """After a step: stop the run (``SimulationUnstable``) if it is blowing up."""
        sim = self.sim
        speed = max(max(float(c.max()), -float(c.min())) for c in sim.state.velocity)
        if not math.isfinite(speed):
            self.fail("non-finite velocity")
        cfl = speed * report.dt / sim.grid.h
        if cfl > 1.0 and not self.stokes:
            self.fail(f"the flow crosses {cfl:.3g} cells in one step (CFL above 1)",
                      cause="cfl", speed=speed)
        if report.particle_velocity is None:
            return
        if sim.grid.kind == CHANNEL:
            z = sim.state.positions[:, -1]
            height, h = sim.grid.lengths[-1], sim.grid.h
            outside = int(np.count_nonzero((z < -h) | (z > height + h)))
            if outside:
                self.fail(f"{outside} particles left the domain through the "
                          f"{'floor' if z.min() < -h else 'ceiling'}", cause="domain")
        self._stiff_mode(report)

    def _stiff_mode(self, report: StepReport) -> None:
        """Count the steps in a row whose velocity increment reverses the last one and grows;
        stop at ``STIFF_STEPS``."""
        velocity = report.particle_velocity
        if self.previous_velocity is not None and velocity.shape == self.previous_velocity.shape:
            increment = velocity - self.previous_velocity
            last = self.previous_increment
            if last is not None and last.shape == increment.shape:
                if oscillation.flips(increment, last, report.dt, self.sim.grid.h):
                    self.reversals += 1
                else:
                    self.reversals = 0
                if self.reversals >= STIFF_STEPS:
                    self.fail(f"the particles' velocity reverses and grows every step "
                              f"({self.reversals} steps in a row)", cause="stiff")
            self.previous_increment = increment
        self.previous_velocity = velocity

    def stretched(self, length: np.ndarray, rest: np.ndarray, links: np.ndarray) -> None:
        """Warn once when links (``length`` of the links ``links``, ``rest`` of every link) are
        stretched past twice their rest length and past the kernel's support (fluid leaks)."""
        support = None if self.sim.kernel is None else self.sim.kernel.support
        if self.leak_warned or support is None or length.size == 0:
            return
        reach = support * self.sim.grid.h
        if float(length.max()) <= reach:  # the usual case, decided by one maximum
            return
        gaps = length[(length > reach) & (length > STRETCH * rest[links])]
        widest = float(gaps.max()) / self.sim.grid.h if gaps.size else 0.0
        if widest > support:
            self.leak_warned = True
            log.warning("at t = %.6g s links are stretched to %.3g cells, wider than the "
                        "kernel's support (%g cells): fluid leaks through the network there",
                        self.sim.state.t, widest, support)

    # --- the stop --------------------------------------------------------------------------
    def suggested_dt(self, cause: str, speed: float | None = None) -> float:
        """The step to retry with: what ``dt: auto`` would take now for the links (``stiff``)
        or the flow speed (``cfl``), and at most half the current step."""
        sim = self.sim
        dt = sim.dt
        fluid, grid = sim.fluid, sim.grid
        bound = math.inf
        if cause == "stiff":
            bound = timestep.links_bound(sim)
        elif cause == "dashpot":
            bound = timestep.links_bounds(sim)["dashpot"]
        elif cause == "cfl" and speed:
            bound = timestep.advective_bound(speed, grid.h, fluid.nu, fluid.advection)
        return min(timestep.SAFETY * bound, 0.5 * dt)

    def _links_to_blame(self, speed: float | None) -> str | None:
        """Whether links, not the imposed flow, drive a blow-up (the stiffness check saw it
        coming, the step exceeds a links' bound, or the flow runs at over ``RUNAWAY`` times the
        fastest imposed speed, the ceiling's and the drive's centreline: nothing imposed moves
        that fast), and which part of them:
        ``dashpot`` when the step exceeds the dashpots' bound and that is the smaller,
        ``stiff`` otherwise; None when the links are not to blame."""
        sim = self.sim
        if sim.network is None:
            return None
        bounds = timestep.links_bounds(sim)
        imposed = sim.spec.lid.max_speed + (sim.spec.drive.max_speed if sim.spec.drive else 0.0)
        runaway = speed is not None and imposed > 0 and speed > RUNAWAY * imposed
        if not (self.reversals > 0 or sim.dt > min(bounds.values()) or runaway):
            return None
        dashpot = sim.dt > bounds["dashpot"] and bounds["dashpot"] < bounds["stiffness"]
        return "dashpot" if dashpot else "stiff"

    def fail(self, what: str, cause: str | None = None, speed: float | None = None) -> None:
        """Stop the run: ``SimulationUnstable`` naming what happened, its likely cause and the
        step to retry with."""
        sim = self.sim
        if cause in (None, "cfl", "stiff"):
            cause = self._links_to_blame(speed) or cause or "cfl"
        why = {"stiff": "links too stiff for this dt",
               "dashpot": "the links' dashpots (the network's viscosity, coupled explicitly) "
                          "too strong for this dt; integrator=implicit takes them at any dt",
               "cfl": "the flow or the particles move too far in one step (CFL)",
               "domain": "particles pushed through a wall in one step"}[cause]
        suggested = self.suggested_dt(cause, speed)
        if cause == "cfl" and not sim.time_step.auto and timestep.follows(
                dataclasses.replace(sim.spec, dt=None), sim):
            why += "; here dt=auto follows the particles, a step as long as they allow"
        if self.leak_warned:
            why += "; links were stretched beyond the kernel's support (leaking) before"
        error = SimulationUnstable(
            f"the run went unstable at t = {sim.state.t:.6g} s (step {sim.state.step}): {what}; "
            f"likely cause: {why}; reduce dt: suggested dt = {suggested:.3g} s (now "
            f"{sim.dt:.3g} s)")
        error.suggested_dt = suggested
        error.cause = cause
        raise error
