"""The time loop (Alpkvist & Klapper, "Numerical procedure"; first order in time).

One step carries the state ``(t, u, X, links)`` forward:

1. **interpolate** the velocity to the particles with the weights built at ``X^n`` (eq. 6);
2. **move** the particles, ``X^{n+1} = X^n + dt U(X^n)`` (explicit Euler);
3. **tensions** of the intact links at ``X^{n+1}`` from the spring law (eq. 7);
4. **break** the links the breakage rule condemns (skipped for a rule that never breaks);
5. **spread** the link forces to the grid with weights built once at ``X^{n+1}`` (eq. 4) --
   the same weights serve the next step's interpolation;
6. **fluid step** to ``t + dt`` with the ceiling at ``U(t + dt)`` (eqs. 1-2);
7. **observers**: metrics and snapshots on their schedules; a NaN/CFL check every step.

A scene without bodies runs only step 6; without anchors no anchor link exists; with breakage
``none`` step 4 is never called.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from framework import metrics
from framework.config import RunSpec
from framework.errors import SimulationUnstable
from framework.grid import CHANNEL
from framework.ib import SpreadingOperator
from framework.network import Network, build_network, link_forces, link_geometry
from framework.registry import Registry, default_registry

SERIES = ("intact_links", "broken_links", "fragments", "detached_fraction", "kinetic_energy",
          "elastic_energy", "max_speed", "max_divergence", "floor_shear_stress",
          "ceiling_shear_stress", "anchor_force_x", "lid_velocity")


@dataclass
class Record:
    """What the observers collected: time series and snapshots."""

    time: list[float] = field(default_factory=list)
    series: dict[str, list[float]] = field(default_factory=lambda: {k: [] for k in SERIES})
    snapshot_time: list[float] = field(default_factory=list)
    snapshots: dict[str, list[np.ndarray]] = field(default_factory=dict)


class Simulation:
    """A scene materialised: solver, kernel, laws, network and state."""

    def __init__(self, spec: RunSpec, registry: Registry | None = None):
        self.spec = spec
        reg = registry or default_registry()
        self.grid = grid = spec.grid
        self.solver = reg.get("solver", spec.solver.name)(grid, spec.fluid, spec.dt,
                                                          **spec.solver.params)
        self.t = 0.0
        self.step_count = 0
        self.velocity = grid.zero_velocity()
        if spec.initial_flow == "couette" and grid.kind == CHANNEL:
            z = grid.coordinates(grid.dim - 1, 0.5)
            shape = [1] * grid.dim
            shape[0] = z.size
            self.velocity[0][...] = (spec.lid(0.0) * z / grid.lengths[-1]).reshape(shape)
        self.network: Network | None = None
        self.kernel = self.spring = self.breakage = None
        self.operator: SpreadingOperator | None = None
        self.force = None
        self.anchor_force = np.zeros(grid.dim)
        if spec.bodies:
            self.kernel = reg.get("kernel", spec.kernel.name)
            self.spring = reg.get("spring", spec.spring.name)(grid.dim, spec.network,
                                                              **spec.spring.params)
            rule = reg.get("breakage", spec.breakage.name)(**spec.breakage.params)
            self.breakage = rule if rule.breaks_links else None
            self.rng = np.random.default_rng(spec.seed)
            self.network = build_network(list(spec.bodies), spec.network, grid, self.rng)
            self.initial_positions = self.network.positions.copy()
            self.previous_length = None  # link lengths one step ago, for rate-dependent laws
            self._spread_network_forces()
        self.connectivity = metrics.Connectivity(self.network) if self.network else None

    # --- the step ------------------------------------------------------------------------------
    def _spread_network_forces(self) -> None:
        """Steps 3-5: tensions, breakage and spreading at the current particle positions."""
        net, grid = self.network, self.grid
        alive = np.flatnonzero(net.alive)
        vec, length = link_geometry(net, grid, alive)
        rate = None
        if self.spring.needs_rate:
            rate = (np.zeros_like(length) if self.previous_length is None
                    else (length - self.previous_length[alive]) / self.spec.dt)
        tension = self.spring.tension(length, net.rest[alive], rate)
        if self.breakage is not None:
            broken = self.breakage.broken(length, net.rest[alive], net.initial_rest[alive],
                                          tension)
            if broken.any():
                net.alive[alive[broken]] = False
                keep = ~broken
                alive, vec, length, tension = alive[keep], vec[keep], length[keep], tension[keep]
        if self.spring.needs_rate:
            full = np.zeros(net.rest.size) if self.previous_length is None else \
                self.previous_length
            full[alive] = length
            self.previous_length = full
        forces = link_forces(net, grid, alive, vec, length, tension)
        self.anchor_force = forces[net.n_particles:].sum(axis=0)
        self.operator = SpreadingOperator(grid, self.kernel, net.positions)
        self.force = self.operator.spread(forces[: net.n_particles])
        if self.spring.relaxes:
            net.rest[alive] = self.spring.advance_rest(length, net.rest[alive], self.spec.dt)

    def step(self) -> None:
        spec = self.spec
        dt = spec.dt
        if self.network is not None:
            particle_velocity = self.operator.interpolate(self.velocity, spec.lid(self.t))
            cfl = float(np.max(np.abs(particle_velocity))) * dt / self.grid.h
            if not cfl <= 1.0:  # also catches NaN
                raise SimulationUnstable(
                    f"the run went unstable at t = {self.t:.6g} s (step {self.step_count}): "
                    f"particles would move {cfl:.3g} cells in one step; reduce dt (now {dt:g} s) "
                    f"or soften the springs")
            self.network.positions[...] += dt * particle_velocity
            self._spread_network_forces()
        self.velocity = self.solver.step(self.velocity, self.force, spec.lid(self.t + dt))
        self.step_count += 1
        self.t = self.step_count * dt
        if not np.isfinite(self.velocity[0].sum()):
            raise SimulationUnstable(
                f"the run went unstable at t = {self.t:.6g} s (step {self.step_count}): "
                f"non-finite velocity; reduce dt (now {dt:g} s)")

    # --- observers -----------------------------------------------------------------------------
    def sample(self, record: Record) -> None:
        grid, fluid = self.grid, self.spec.fluid
        lid = self.spec.lid(self.t)
        s = record.series
        record.time.append(self.t)
        if self.network is not None:
            net = self.network
            intact = int(np.count_nonzero(net.alive))
            fragments, detached = self.connectivity()
            alive = np.flatnonzero(net.alive)
            _, length = link_geometry(net, grid, alive)
            elastic = float(self.spring.energy(length, net.rest[alive]).sum())
        else:
            intact, fragments, detached, elastic = 0, 0, 0.0, 0.0
        s["intact_links"].append(intact)
        s["broken_links"].append(0 if self.network is None else self.network.alive.size - intact)
        s["fragments"].append(fragments)
        s["detached_fraction"].append(detached)
        s["kinetic_energy"].append(metrics.kinetic_energy(grid, fluid.rho, self.velocity))
        s["elastic_energy"].append(elastic)
        s["max_speed"].append(metrics.max_speed(grid, self.velocity))
        s["max_divergence"].append(float(np.abs(self.solver.divergence(self.velocity)).max()))
        if grid.kind == CHANNEL:
            floor, ceiling = metrics.wall_shear_stresses(grid, fluid.rho, fluid.nu,
                                                         self.velocity, lid)
        else:
            floor = ceiling = 0.0
        s["floor_shear_stress"].append(floor)
        s["ceiling_shear_stress"].append(ceiling)
        s["anchor_force_x"].append(float(self.anchor_force[0]))
        s["lid_velocity"].append(lid)

    def snapshot(self, record: Record) -> None:
        record.snapshot_time.append(self.t)
        snaps = record.snapshots
        names = tuple(f"velocity_{a}" for a in self.grid.axis_names)
        for name, field_ in zip(names, metrics.centred_velocity(self.grid, self.velocity),
                                strict=True):
            snaps.setdefault(name, []).append(field_.copy())
        if self.network is not None:
            snaps.setdefault("position", []).append(self.network.positions.copy())
            snaps.setdefault("link_intact", []).append(self.network.alive.astype(np.int8))

    def run(self, progress: Callable[[Simulation], None] | None = None,
            checkpoint: Callable[[Simulation, Record], None] | None = None,
            record: Record | None = None) -> Record:
        """Run to ``duration``.

        ``progress`` is called after every step; ``checkpoint`` whenever one is due (every
        ``output.checkpoint_interval`` of simulated time and every
        ``output.checkpoint_wall_interval`` of wall-clock time); ``record`` continues the
        observers of a restored run.
        """
        spec = self.spec
        n_steps = spec.n_steps
        out = spec.output
        metric_every = (max(1, int(round(out.metrics_interval / spec.dt)))
                        if out.metrics_interval > 0 else max(1, n_steps // 200))
        snap_every = (max(1, int(round(out.snapshot_interval / spec.dt)))
                      if out.snapshot_interval > 0 else 0)
        checkpoint_every = (max(1, int(round(out.checkpoint_interval / spec.dt)))
                            if out.checkpoint_interval > 0 else 0)
        if record is None:
            record = Record()
            self.sample(record)
            if snap_every:
                self.snapshot(record)
        self.last_record = record  # what an interrupted run still has
        last_checkpoint = time.monotonic()
        while self.step_count < n_steps:
            self.step()
            n = self.step_count
            if n % metric_every == 0 or n == n_steps:
                self.sample(record)
            if snap_every and (n % snap_every == 0 or n == n_steps):
                self.snapshot(record)
            if checkpoint is not None and n < n_steps:
                wall_due = (out.checkpoint_wall_interval > 0 and time.monotonic()
                            - last_checkpoint >= out.checkpoint_wall_interval)
                if wall_due or (checkpoint_every and n % checkpoint_every == 0):
                    checkpoint(self, record)
                    last_checkpoint = time.monotonic()
            if progress is not None:
                progress(self)
        return record
