"""The time step chosen for the user (``dt: auto``) and the bounds it comes from.

Explicit immersed-boundary coupling is stable only for steps below a bound set by the stiffest
links, the fluid's viscosity and density and the grid; explicit advection adds the CFL bound.
``dt: auto`` takes the smallest of

- the **stiffness bound** of the links (``stiffness_bound``): a particle of effective mass
  ``m = C_MASS rho h**dim`` on a spring of stiffness ``s`` (the largest *stiffness load*, the
  sum of ``dT/dl`` over a particle's links, ``stiffness_load``) with a fluid drag
  ``gamma = C_DRAG mu h`` in 3D, ``C_DRAG mu / ln(H / h)`` in 2D (the drag of a Stokes point
  force, ``H`` the domain's height) taken implicitly and the spring explicitly is stable for
  ``dt < (gamma + sqrt(gamma**2 + 4 m s)) / s``: ``2 gamma / s`` when viscosity dominates
  (``dt ~ mu / kappa`` in 2D, ``mu h / kappa`` in 3D) and ``2 sqrt(m / s)`` when inertia does
  (``kappa dt**2 / (rho h**2)`` bounded).  ``C_DRAG`` and ``C_MASS`` (``CONSTANTS``, per
  dimension) are fitted to the largest stable steps measured over stiffness, grid, viscosity
  and density in ``studies/stability``;
- the **dashpot bound** of laws with a rate term (``jeffreys`` with a ``viscosity``), coupled
  explicitly: the dashpot of the largest *damping load* ``c`` (``damping_load``) on the same
  particle, ``m (v' - v) = -dt (gamma v' + c v)``, is stable for ``dt <= 2 m / (c - gamma)``
  and at any step while ``c <= gamma`` (measured on the conceptual scene at 2 and 10 mPa s:
  stable at 2e-5 and 3e-6 s, unstable at 3e-5 and 5e-6 s, against bounds of 2.25e-5 and
  3.6e-6 s; tests/test_implicit.py);
- the **advective bound** per piece of the lid schedule: the lid crosses at most one cell per
  step (``U dt / h <= 1``) and, with explicit centred advection over implicit viscosity, the
  von Neumann bound ``dt <= 2 nu / U**2``; ``U`` is the fastest ceiling speed up to the next
  piece (after a slow-down the flow keeps its speed for a while; the step that lands on a
  switch already sees the next speed); under a stress-controlled ceiling without advection
  ``U`` is not the plate's speed (the parallel flow it drives over the gap bounds no step) but
  the speed ``stress h / mu`` at which the gap's shear drags the fluid past the sample's
  surface, so that it slips by at most a cell per step; a channel's drive (``scene.drive``)
  adds its empty channel's steady centreline speed, ``G H**2 / (8 mu)`` or ``1.5 q / H``, the
  fastest up to the next piece as for the ceiling (its switches start pieces too);
- the **resolution bound** ``duration / MIN_STEPS``;

the first three times ``SAFETY``.  An integrator unconditionally stable in the links
(``stiff_step_factor = math.inf``: ``implicit``) has neither links' bound.  It is recomputed for
every piece of the lid's and the drive's schedules (the flow's speed changes there).
``dt=VALUE`` overrides it.

**Lab time: the step that follows the particles.**  In Stokes flow (no advection: no CFL bound)
with an integrator stable in the links and a viscous step that damps every mode (backward
Euler: the solver's ``viscous_drag`` 1; Peaceman-Rachford rings at ``nu dt / h^2 >> 1``), only
accuracy bounds the step: how far the particles move in it, and how fast their velocity changes
(the biofilm's viscoelastic times).  There ``dt: auto`` *follows* the particles (``follows``):
each piece of the schedule starts at the step above (its slip bound: the flow passing the
biofilm's surface by at most a cell a step), and after every step ``followed`` doubles the step
while, at twice the step, the fastest particle would move at most ``FOLLOW_CELLS`` cells and
backward Euler's local error in the displacement, ``dt**2 |dU/dt| / 2`` read off the change of
the particles' velocity from the step before, would stay within ``FOLLOW_RELATIVE`` of the
step's displacement plus ``FOLLOW_ABSOLUTE`` cells (a relaxation of time ``tau`` is followed at
``dt ~ 2 FOLLOW_RELATIVE tau``; the error and the displacement it is measured against are root
mean squares over the particles: in a perturbed lattice a few particles hang by one link, free
to turn, and flap in the flow far faster than the biofilm moves), and halves it (down to the
piece's first step) where this step broke them; never beyond ``duration / MIN_STEPS``.  Where
the particles' velocity flips from one step to the next and grows (``oscillation.flips``: a
mode the integrator leaves explicit, unstable at this step) the step is halved, and it is not
doubled while the velocity still flips (measured: at 10 Pa in the flow cell, a chain of two
particles hanging from the fitted Jeffreys colony by its 299 Pa s dashpot grew 8 % a step at
0.2 ms and stopped the run; at 0.1 ms it is stable).  A step
that lands on a switch of the schedule starts again from the piece's first step; one that would
move a particle more than a cell (a fragment set free and carried off by the flow) is taken
again, halved until its particles would move ``FOLLOW_CELLS`` (``shortened``), the State as it
found it (``Simulation.advance``).  A flow cell's fragments leave through its outlet
(``scene.outlet``) and set no step.  The sizes are the first step times powers of two, so that the
solver's factorisations per step size are few (the solvers keep several); the step to take next
is part of the State (``State.followed``), so a resumed run takes the same steps.
"""

from __future__ import annotations

import bisect
import dataclasses
import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from biofilm_ib.machinery.protocols import member
from biofilm_ib.numerics.network import link_geometry
from biofilm_ib.step import oscillation
from biofilm_ib.utils.errors import ConfigWarning
from biofilm_ib.utils.lid import OscillatingLid, StressLid
from biofilm_ib.utils.state import Followed, State

if TYPE_CHECKING:
    from biofilm_ib.machinery.phases import Inspected, StepReport
    from biofilm_ib.machinery.spec import RunSpec

#: fraction of the smallest bound that ``dt: auto`` takes
SAFETY = 0.5
#: fitted constants ``(C_DRAG, C_MASS)`` of the stiffness bound per dimension
#: (studies/stability/fit.json: 2D with the logarithmic drag over 42 cases, rms log error 0.11,
#: at worst 1.23 times too large; 3D over 4 cases on one grid, rms 0.015)
CONSTANTS = {2: (42.6, 16.7), 3: (44.0, 38.0)}
#: the short elapsed times (s) at which damping_load reads a law's rate term
DAMPING_PROBE = 1e-6
#: a run takes at least this many steps
MIN_STEPS = 100
#: a time within this fraction of a step of a piece's start belongs to that piece
TIME_TOLERANCE = 1e-9
#: a followed step (``followed``) moves the fastest particle at most this many cells ...
FOLLOW_CELLS = 0.25
#: ... and keeps backward Euler's local error in the displacement within this fraction of the
#: step's displacement ...
FOLLOW_RELATIVE = 0.025
#: ... plus this many cells
FOLLOW_ABSOLUTE = 1e-3


class TooLong(Exception):  # noqa: N818 (an outcome the loop handles, not an error)
    """A followed step would move a particle more than a cell: the loop takes it again
    shorter (``Simulation.advance``), the State as the step found it."""

    def __init__(self, cells: float):
        super().__init__(f"particles would move {cells:.3g} cells in one step")
        self.cells = cells


@dataclass(frozen=True)
class TimeStep:
    """The step size over a run: ``values[i]`` from ``starts[i]`` on, with the bound that set
    it (``reasons[i]``, for the log; ``bounds[i]``, its name) and whether ``dt: auto`` chose
    it."""

    starts: tuple[float, ...]
    values: tuple[float, ...]
    reasons: tuple[str, ...]
    auto: bool
    #: the bound that set each piece: ``stiffness``, ``dashpot``, ``advection``, ``resolution``
    #: or ``given``
    bounds: tuple[str, ...]
    #: where the step follows the particles (``follows``), the largest it may grow to (s);
    #: None where it is the schedule's.  ``values`` are then each piece's first step
    ceiling: float | None = None

    def at(self, t: float) -> float:
        """The step size (s) for a step starting at ``t`` (asked several times a step)."""
        if len(self.values) == 1:
            return self.values[0]
        i = bisect.bisect_right(self.starts, t + TIME_TOLERANCE * self.values[0]) - 1
        return self.values[max(i, 0)]

    @property
    def smallest(self) -> float:
        return min(self.values)

    def describe(self) -> str:
        """One line per piece: the step and the bound that chose it."""
        if not self.auto:
            return f"dt = {self.values[0]:g} s (given)"
        parts = [f"from t = {t0:g} s: dt = {dt:.4g} s ({why})" if len(self.values) > 1 else
                 f"dt = {dt:.4g} s ({why})"
                 for t0, dt, why in zip(self.starts, self.values, self.reasons, strict=True)]
        line = "dt: auto, " + "; ".join(parts)
        if self.ceiling is not None:
            line += (f"; then following the particles (at most {FOLLOW_CELLS:g} cell a step, "
                     f"doubled at most each step) up to {self.ceiling:.3g} s")
        return line

    @property
    def follows(self) -> bool:
        """Whether the step follows the particles (``followed``)."""
        return self.ceiling is not None


def link_stiffness(sim: Inspected) -> np.ndarray:
    """Stiffness of every intact link at the current positions (N/m in 3D, N/m per metre of
    depth in 2D): the larger of ``|dT/dl|`` and, for a link in tension, the geometric stiffness
    ``T / l`` that resists turning it (a compressed link's is negative: it does not stiffen the
    network); ``LinkMechanics.stiffness`` at the committed memory (``elapsed = 0``)."""
    links, length, tension = _committed_links(sim)
    axial, geometric = sim.mechanics.stiffness(links, length, tension, sim.state.links, 0.0)
    return np.maximum(np.abs(axial), np.maximum(geometric, 0.0))


def _committed_links(sim: Inspected) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The intact links of the current state, their lengths and their tensions at the
    committed memory (``elapsed = 0``)."""
    table = sim.state.links
    links = np.flatnonzero(table.alive)
    _, length = link_geometry(sim.points(sim.state.positions), sim.network, sim.grid, links)
    return links, length, sim.mechanics.tensions(links, length, table, 0.0)


def stiffness_load(sim: Inspected) -> float:
    """The largest sum of link stiffnesses on one particle (Gershgorin's bound on the
    network's stiffness matrix, within a factor two); 0 without links."""
    net = sim.network
    if net is None or not sim.state.links.alive.any():
        return 0.0
    return _largest_load(net, np.flatnonzero(sim.state.links.alive), link_stiffness(sim))


def _largest_load(net, links: np.ndarray, per_link: np.ndarray) -> float:
    """The largest sum of ``per_link`` over the links of one movable particle."""
    n = net.n_particles
    load = np.zeros(n)
    for ends in (net.link_i[links], net.link_j[links]):
        moving = ends < n
        load += np.bincount(ends[moving], weights=per_link[moving], minlength=n)
    return float(load.max())


def stiffness_bound(load: float, mu: float, rho: float, h: float, dim: int, height: float,
                    drag: float = 1.0) -> float:
    """The largest stable step (s) of explicit links of stiffness load ``load`` coupled to a
    fluid of viscosity ``mu`` (Pa s) and density ``rho`` (kg/m^3) on cells of size ``h`` (m) in
    a domain ``height`` (m) high, whose step damps the links' stiff modes ``drag`` times as much
    as backward Euler does.  In 2D the drag is that of a Stokes point force, ``4 pi mu /
    ln(L / h)`` up to the constant (Stokes' paradox); in 3D ``~ mu h``."""
    if load <= 0:
        return math.inf
    gamma = fluid_drag(mu, h, dim, height, drag)
    mass = CONSTANTS[dim][1] * rho * h ** dim
    return (gamma + math.sqrt(gamma * gamma + 4.0 * mass * load)) / load


def damping_load(sim: Inspected) -> float:
    """The largest sum over one particle's links of their dashpot coefficient ``dT/d(dl/dt)``
    (N s/m in 3D, Pa s in 2D), 0 for laws without a rate term.  Read off any law with memory by
    the difference of its stiffness at two short elapsed times: a rate term ``c (l - l_0) / e``
    adds ``c / e`` to ``dT/dl``, the elastic part hardly changes between them."""
    net = sim.network
    if net is None or not sim.mechanics.stateful or not sim.state.links.alive.any():
        return 0.0
    table = sim.state.links
    links, length, tension = _committed_links(sim)
    short, longer = DAMPING_PROBE, 2.0 * DAMPING_PROBE
    fast, _ = sim.mechanics.stiffness(links, length, tension, table, short)
    slow, _ = sim.mechanics.stiffness(links, length, tension, table, longer)
    damping = np.maximum((fast - slow) * short * longer / (longer - short), 0.0)
    return _largest_load(net, links, damping)


def fluid_drag(mu: float, h: float, dim: int, height: float, drag: float = 1.0) -> float:
    """The drag ``gamma`` of one particle on the grid (N s/m in 3D, Pa s in 2D) in the links'
    bounds: ``C_DRAG mu h`` in 3D, ``C_DRAG mu / ln(H / h)`` in 2D (Stokes' paradox)."""
    return drag * CONSTANTS[dim][0] * mu * (h if dim == 3 else 1.0 / math.log(height / h))


def dashpot_bound(load: float, mu: float, rho: float, h: float, dim: int, height: float,
                  drag: float = 1.0) -> float:
    """The largest stable step (s) of explicit dashpots of damping load ``load`` on particles
    of the links' effective mass ``C_MASS rho h**dim`` and fluid drag ``gamma`` (implicit):
    ``m (v' - v) = -dt (gamma v' + c v)`` is stable for ``dt (c - gamma) <= 2 m``, so no bound
    while the fluid's drag exceeds the dashpots', ``2 m / (c - gamma)`` beyond."""
    gamma = fluid_drag(mu, h, dim, height, drag)
    if load <= gamma:
        return math.inf
    return 2.0 * CONSTANTS[dim][1] * rho * h ** dim / (load - gamma)


def unconditionally_stable(sim: Inspected) -> bool:
    """Whether ``sim``'s integrator is stable in the links at any step
    (``stiff_step_factor = math.inf``)."""
    return math.isinf(float(member(sim.integrator, "integrator", "stiff_step_factor")))


def links_bounds(sim: Inspected) -> dict[str, float]:
    """The links' bounds (s) on the step of ``sim``'s integrator: ``stiffness`` (the springs)
    and ``dashpot`` (rate terms of the laws, explicit in euler and midpoint), each inf where it
    does not apply; both inf for an integrator unconditionally stable in the links."""
    if sim.network is None or unconditionally_stable(sim):  # no links, or no bound from them
        return {"stiffness": math.inf, "dashpot": math.inf}
    factor = float(member(sim.integrator, "integrator", "stiff_step_factor"))
    fluid, grid = sim.fluid, sim.grid
    drag = float(member(sim.solver, "solver", "viscous_drag"))
    args = (fluid.rho * fluid.nu, fluid.rho, grid.h, grid.dim, grid.lengths[-1], drag)
    return {"stiffness": factor * stiffness_bound(stiffness_load(sim), *args),
            "dashpot": factor * dashpot_bound(damping_load(sim), *args)}


def links_bound(sim: Inspected) -> float:
    """The links' bound (s) of ``sim`` at their current state, the smaller of ``links_bounds``:
    it uses the solver's ``viscous_drag`` (1 for a backward-Euler viscous step, 0 for one that
    does not damp grid-scale modes; 0 if it does not say) and the integrator's
    ``stiff_step_factor`` (its largest stable step relative to ``euler``'s; 1 if it does not
    say), both measured in studies/stability."""
    return min(links_bounds(sim).values())


def advective_bound(speed: float, h: float, nu: float, advection: bool) -> float:
    """The largest stable step (s) for a flow of speed ``speed`` (m/s): one cell per step, and
    ``2 nu / U**2`` for explicit centred advection."""
    if speed <= 0:
        return math.inf
    bound = h / speed
    if advection:
        bound = min(bound, 2.0 * nu / speed**2)
    return bound


def _bounds(spec: RunSpec, sim: Inspected) -> tuple[list[float], list[dict[str, float]]]:
    """The start of every piece of the lid's (and the drive's) schedule and the bounds (s) on
    that piece, before ``SAFETY``: ``stiffness``, ``advection`` and ``resolution``."""
    grid, fluid, drive = spec.grid, spec.fluid, spec.drive
    shared = {**links_bounds(sim), "resolution": spec.duration / MIN_STEPS}
    starts = [0.0, *(t for t in spec.lid.times if 0.0 < t < spec.duration)]
    if drive is not None:
        starts = sorted({*starts, *(t for t in drive.times if 0.0 < t < spec.duration)})
    pieces = []
    for i in range(len(starts)):
        # the flow keeps the fastest ceiling speed so far for a while after a slow-down, and
        # the step that ends on a switch already sees the next speed
        if isinstance(spec.lid, StressLid) and not fluid.advection:
            # the plate's parallel gap flow bounds no step (biofilm_ib.step.guard); its shear
            # drags the fluid past the sample's surface at about stress h / mu
            speed = spec.lid.stress.max_speed * grid.h / spec.lid.mu
        elif isinstance(spec.lid, OscillatingLid | StressLid):
            speed = spec.lid.max_speed
        else:
            speed = max(abs(spec.lid(t)) for t in starts[: i + 2])
        if drive is not None:  # the empty channel's centreline speed, over the lid's
            speed += max(drive.centreline_speed(t) for t in starts[: i + 2])
        pieces.append({**shared, "advection": advective_bound(speed, grid.h, fluid.nu,
                                                              fluid.advection)})
    return starts, pieces


def _auto(starts: list[float], pieces: list[dict[str, float]]) -> TimeStep:
    """The smallest bound times ``SAFETY`` (the resolution bound as it is) on every piece."""
    values, reasons, bounds = [], [], []
    for piece in pieces:
        steps = {k: v if k == "resolution" else SAFETY * v for k, v in piece.items()}
        name = min(steps, key=steps.get)
        others = ", ".join(f"{k} {v:.3g} s" for k, v in piece.items()
                           if k != name and math.isfinite(v))
        values.append(steps[name])
        bounds.append(name)
        chosen = (f"the resolution bound duration / {MIN_STEPS}" if name == "resolution" else
                  f"{SAFETY:g} x the {name} bound {piece[name]:.3g} s")
        reasons.append(chosen + (f"; bounds: {others}" if others else ""))
    keep = [i for i in range(len(starts)) if i == 0 or values[i] != values[i - 1]]
    return TimeStep(tuple(float(starts[i]) for i in keep), tuple(values[i] for i in keep),
                    tuple(reasons[i] for i in keep), auto=True,
                    bounds=tuple(bounds[i] for i in keep))


def _check_given(dt: float, starts: list[float], pieces: list[dict[str, float]]) -> None:
    """A ConfigWarning when a given step exceeds a stability bound computed before the run
    (the links' or the flow's), by how much, and what ``dt: auto`` would take."""
    auto = _auto(starts, pieces)
    for name, why in (("stiffness", "the links' stiffness bound"),
                      ("dashpot", "the links' dashpot bound"),
                      ("advection", "the flow's advective bound")):
        bound = min(piece[name] for piece in pieces)
        if dt > bound:
            warnings.warn(f"dt={dt:g} s is {dt / bound:.3g} x {why} {bound:.3g} s: the run "
                          f"will likely go unstable; dt: auto would take {auto.smallest:.3g} s "
                          f"(drop dt= or give dt=auto)", ConfigWarning, stacklevel=2)
            return


def follows(spec: RunSpec, sim: Inspected) -> bool:
    """Whether ``dt: auto`` follows the particles (lab time): a run with links, in Stokes flow,
    with an integrator stable in the links and a viscous step that damps every mode
    (``viscous_drag`` 1), not an oscillating ceiling (its period sets the step)."""
    return (spec.dt is None and sim.network is not None
            and not isinstance(spec.lid, OscillatingLid) and _unbounded(spec, sim))


def _unbounded(spec: RunSpec, sim: Inspected) -> bool:
    """Whether no bound of this module is one of stability: Stokes flow, a viscous step that
    damps every mode, and no links or an integrator stable in them."""
    return (not spec.fluid.advection
            and float(member(sim.solver, "solver", "viscous_drag")) >= 1.0
            and (sim.network is None or unconditionally_stable(sim)))


def followed(dt: float, first: float, ceiling: float, h: float, velocity: np.ndarray,
             before: np.ndarray, taken: float | None = None,
             last: np.ndarray | None = None) -> float:
    """The size (s) of the step after one of ``dt`` (s; ``taken`` where it was shortened to land
    on a time) that moved the particles with ``velocity`` (m/s, ``n x dim``; ``before`` the
    step's before it, ``last`` the change of velocity over the step before that where known):
    halved once where the velocity flips and grows (``oscillation.flips``), else halved while a
    step of ``dt`` exceeds the bounds of the module docstring (never below ``first``, the
    piece's first step), else doubled where twice it keeps them, does not exceed ``ceiling``
    and the velocity does not flip; on cells of ``h`` (m).  At a step ``s`` the displacement is
    ``s |U|`` and the velocity's change ``s |dU| / taken``, so the local error is
    ``s**2 |dU| / (2 taken)``."""
    return _followed(dt, first, ceiling, h, velocity, velocity - before, taken, last)


def _followed(dt: float, first: float, ceiling: float, h: float, velocity: np.ndarray,
              increment: np.ndarray, taken: float | None, last: np.ndarray | None) -> float:
    """``followed`` with the velocity's change over the step, ``increment``, already taken."""
    reversing = oscillation.reversed_by(increment, last, taken or dt, h)
    if reversing and oscillation.grows(increment, last):  # flips: a mode unstable at this dt
        return max(0.5 * dt, first)
    fastest = float(np.max(np.abs(velocity), initial=0.0))
    speed, rate = _rms(velocity), _rms(increment) / (taken or dt)

    def keeps(s: float) -> bool:
        error = 0.5 * s * s * rate
        return (s * fastest <= FOLLOW_CELLS * h
                and error <= FOLLOW_RELATIVE * s * speed + FOLLOW_ABSOLUTE * h)

    while dt > first and not keeps(dt):
        dt = max(0.5 * dt, first)
    if 2.0 * dt <= ceiling * (1.0 + TIME_TOLERANCE) and keeps(2.0 * dt) and not reversing:
        dt *= 2.0
    return dt


def shortened(dt: float, first: float, cells: float) -> float:
    """The followed step (s) to take instead of one of ``dt`` (s) that would move a particle
    ``cells`` cells: halved until it moves at most ``FOLLOW_CELLS``, not below ``first``."""
    while dt > first and cells > FOLLOW_CELLS:
        dt, cells = max(0.5 * dt, first), 0.5 * cells
    return dt


def after_step(time_step: TimeStep, switches: list[float], state: State, report: StepReport,
               start: float, dt: float, h: float) -> Followed | None:
    """The followed step after one of ``dt`` (s) from ``start`` to ``state.t`` (``followed``),
    on cells of ``h`` (m): the piece's first step at the first step and after a switch of the
    schedule (``switches``, s); as it was in a run without bodies."""
    velocity = report.particle_velocity
    if velocity is None:
        return state.followed
    t = state.t
    first = time_step.at(t)
    tol = TIME_TOLERANCE * dt
    crossed = any(start + tol < s <= t + tol for s in switches)
    velocity = np.array(velocity, dtype=float)
    size, increment = first, None
    if state.followed is not None and not crossed:
        increment = velocity - state.followed.velocity
        size = _followed(dt, first, time_step.ceiling, h, velocity, increment, report.dt,
                         state.followed.increment)
    return Followed(size, velocity, increment)


def _rms(velocity: np.ndarray) -> float:
    """The root mean square over the particles of their speed (m/s)."""
    return float(np.sqrt(np.mean(np.sum(velocity * velocity, axis=-1)))) if velocity.size else 0.0


def choose(spec: RunSpec, sim: Inspected) -> TimeStep:
    """The step sizes of a run: ``spec.dt`` when given (with a warning when it exceeds a
    computed stability bound), else the smallest bound times ``SAFETY`` on every piece of the
    lid's (and the drive's) schedule."""
    starts, pieces = _bounds(spec, sim)
    if spec.dt is not None:
        if not _unbounded(spec, sim):  # else any step is stable
            _check_given(float(spec.dt), starts, pieces)
        return TimeStep((0.0,), (float(spec.dt),), ("given",), auto=False, bounds=("given",))
    chosen = _auto(starts, pieces)
    if sim.network is not None and unconditionally_stable(sim):
        chosen = dataclasses.replace(chosen, reasons=tuple(
            f"{why}; no stiffness bound: the integrator is unconditionally stable in the links"
            for why in chosen.reasons))
    if follows(spec, sim):
        chosen = dataclasses.replace(chosen, ceiling=spec.duration / MIN_STEPS)
    return chosen
