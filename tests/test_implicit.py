"""The implicit integrator (plugins/integrators/implicit/) against what its stability proof
needs and against answers built without it.

- The fluid's response to a projected force from rest, ``R = P A^-1 P``, is symmetric positive
  semidefinite, walls included, for every solver that can serve it (Newren et al. 2007 need it;
  spreading and interpolation are adjoint, tests/test_spreading.py).  Without the projection of
  the force it is not, in a channel: the solvers' ``P A^-1`` does not commute at the walls.
- One step from rest equals the dense direct solve of ``(I + dt M K) dX = dt M F``, with ``M``
  assembled column by column from fluid responses and ``K`` the finite-difference Jacobian of the
  link forces: the linearisation, the matrix-free operator, GMRES and the final fluid step agree
  with an answer built from the public phases alone.
- A stiff membrane at 1.5 times euler's stable step: euler blows up, implicit relaxes with
  the fluid's kinetic plus the links' elastic energy never increasing (the box has no lid).
- ``dt: auto`` drops the stiffness bound and says so; a Krylov solve that does not converge
  stops the run with one line.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse

import biofilm_ib
from biofilm_ib.machinery.registry import available, get
from biofilm_ib.plugin import FluidProperties
from biofilm_ib.step.ib import SpreadingOperator
from biofilm_ib.utils.errors import SimulationUnstable
from biofilm_ib.utils.grid import Grid

GRIDS = {"2D channel": Grid.channel((1e-4, 5e-5), (32, 16)),
         "2D box": Grid.box((1e-4, 1e-4), (16, 16)),
         "3D channel": Grid.channel((1e-4, 5e-5, 5e-5), (16, 8, 8))}
#: a small stiff membrane in a box (the relaxing ellipse at 32 x 32, ten times stiffer)
MEMBRANE = ["scene=relaxing_ellipse", "scene.domain.Nx=32", "scene.domain.Nz=32", "spring.k=10"]


def _mobility(grid: Grid, solver, positions: np.ndarray, dt: float, project: bool) -> np.ndarray:
    weights = SpreadingOperator(grid, get("kernel", "peskin4")(), positions)
    n = positions.size

    def column(e: np.ndarray) -> np.ndarray:
        force = weights.spread(e.reshape(positions.shape))
        if project:
            force = solver.project(force)
        response = solver.step(grid.zero_velocity(), force, 0.0, dt)
        return weights.interpolate(response, 0.0).ravel()

    return np.column_stack([column(e) for e in np.eye(n)])


@pytest.mark.parametrize("grid_name", GRIDS)
@pytest.mark.parametrize("solver_name", available()["solver"])
def test_the_fluid_response_to_a_projected_force_is_symmetric_semidefinite(grid_name,
                                                                           solver_name):
    grid = GRIDS[grid_name]
    solver = get("solver", solver_name)(grid, FluidProperties(advection=False))
    rng = np.random.default_rng(3)
    positions = rng.uniform(0.0, 1.0, (12, grid.dim)) * np.array(grid.lengths)
    positions[:4, -1] = rng.uniform(0.0, 2.0 * grid.h, 4)  # stencils folded at the floor
    mobility = _mobility(grid, solver, positions, 1e-3, project=True)
    scale = np.abs(mobility).max()
    # round-off of transforms and line solves: ~1e-15 relative; 1e-12 leaves room, and the
    # unprojected channel operator misses it by ten orders (below)
    assert np.abs(mobility - mobility.T).max() <= 1e-12 * scale
    assert np.linalg.eigvalsh(0.5 * (mobility + mobility.T))[0] >= -1e-12 * scale
    if grid.kind == "channel":
        plain = _mobility(grid, solver, positions, 1e-3, project=False)
        assert np.abs(plain - plain.T).max() > 1e-3 * np.abs(plain).max()


def _forces(sim, positions: np.ndarray, dt: float) -> np.ndarray:
    n = sim.network.n_particles
    return np.array(sim.evaluate_forces(positions, dt).point_forces(sim.network)[:n])


def test_one_step_from_rest_is_the_direct_solve_of_the_linearised_system():
    sim = biofilm_ib.make_simulation(biofilm_ib.compose(
        MEMBRANE + ["integrator=implicit", "integrator.tolerance=1e-12", "dt=0.01",
                    "duration=0.02"]))
    x0 = sim.state.positions.copy()
    n, dim = x0.shape
    dt = 0.01
    weights = sim.weights(x0)
    project = sim.solver.project

    def mobility(force: np.ndarray) -> np.ndarray:  # dt J R P S, one fluid response
        response = sim.fluid_response(project(weights.spread(force.reshape(n, dim))), dt)
        return dt * weights.interpolate(response, 0.0).ravel()

    dense = np.column_stack([mobility(e) for e in np.eye(n * dim)])
    force = _forces(sim, x0, dt).ravel()
    eps = 1e-7 * sim.network.d0  # central differences: error ~ eps^2 of a smooth force
    jacobian = np.column_stack([
        (_forces(sim, (x0.ravel() + eps * e).reshape(n, dim), dt).ravel()
         - _forces(sim, (x0.ravel() - eps * e).reshape(n, dim), dt).ravel()) / (2 * eps)
        for e in np.eye(n * dim)])
    expected = np.linalg.solve(np.eye(n * dim) - dense @ jacobian, dense @ force)
    sim.advance()
    moved = (sim.state.positions - x0).ravel()
    # the zero-rest-length membrane is under tension everywhere: its K is the exact Jacobian;
    # what is left is GMRES's 1e-12 and the difference quotients' ~1e-9
    np.testing.assert_allclose(moved, expected, rtol=0, atol=1e-7 * np.abs(expected).max())


def _energy(sim) -> float:
    """The fluid's kinetic energy plus the links' elastic energy (J per metre of depth)."""
    grid, rho = sim.grid, sim.spec.fluid.rho
    kinetic = 0.5 * rho * grid.cell_volume * sum(float(np.sum(u * u))
                                                 for u in sim.state.velocity)
    evaluation = sim.evaluate_forces(sim.state.positions, 0.0)
    elastic = float(np.sum(sim.mechanics.energy(evaluation.links, evaluation.length,
                                                sim.state.links)))
    return kinetic + elastic


def test_a_stiff_membrane_relaxes_beyond_eulers_stable_step_with_energy_never_rising():
    bound = biofilm_ib.make_simulation(biofilm_ib.compose(MEMBRANE + ["duration=0.5"]))
    dt = 3 * bound.time_step.at(0.0)  # 1.5 x euler's stable step (dt: auto takes half)
    euler = biofilm_ib.make_simulation(biofilm_ib.compose(
        MEMBRANE + [f"dt={dt}", "duration=0.5"]))
    with pytest.raises(SimulationUnstable):
        for _ in range(50):
            euler.advance()
    sim = biofilm_ib.make_simulation(biofilm_ib.compose(
        MEMBRANE + ["integrator=implicit", f"dt={dt}", "duration=0.5"]))
    energy = [_energy(sim)]
    for _ in range(40):
        sim.advance()
        energy.append(_energy(sim))
    energy = np.array(energy)
    # backward Euler dissipates: no rise beyond round-off of the energy sums
    assert np.all(np.diff(energy) <= 1e-10 * energy[0]), np.diff(energy).max() / energy[0]
    assert energy[-1] < 0.9 * energy[0]


def test_dt_auto_takes_the_flows_step_and_says_why():
    sim = biofilm_ib.make_simulation(biofilm_ib.compose(
        ["scene=conceptual", "spring.G=1000", "integrator=implicit"]))
    line = sim.time_step.describe()
    assert "no stiffness bound: the integrator is unconditionally stable in the links" in line
    assert sim.time_step.bounds == ("advection",)
    euler = biofilm_ib.make_simulation(biofilm_ib.compose(["scene=conceptual", "spring.G=1000"]))
    assert euler.time_step.bounds == ("stiffness",)
    assert sim.time_step.at(0.0) > 100 * euler.time_step.at(0.0)


def test_a_krylov_solve_that_does_not_converge_stops_the_run_in_one_line():
    sim = biofilm_ib.make_simulation(biofilm_ib.compose(
        MEMBRANE + ["integrator=implicit", "integrator.max_iterations=2",
                    "integrator.preconditioner=none", "integrator.tolerance=1e-12", "dt=0.05",
                    "duration=0.5"]))
    with pytest.raises(SimulationUnstable) as caught:
        sim.advance()
    message = str(caught.value)
    assert "\n" not in message
    for part in ("did not converge", "2 Krylov iterations", "relative residual",
                 "integrator.max_iterations=4", "dt=0.025"):
        assert part in message
    assert "integrator.preconditioner=mobility" in message  # it ran without one


# --- dashpots --------------------------------------------------------------------------------
DASHPOT = ["scene=conceptual", "spring=jeffreys", "spring.viscosity=0.002",
           "~observers.figure", "~observers.snapshots"]


def test_dt_auto_bounds_explicit_dashpots_where_they_go_unstable():
    """A jeffreys network of twice the water's viscosity: measured on this scene, euler is
    stable at 2e-5 s and unstable at 3e-5 s; the dashpot bound 2 m / (c - gamma) (the links'
    mass and drag constants of the stiffness bound, no refit) is 2.25e-5 s.  Held here: stable
    at 0.8 x the bound, unstable at 1.5 x, and dt: auto takes half of it."""
    from biofilm_ib.step import timestep

    sim = biofilm_ib.make_simulation(biofilm_ib.compose(DASHPOT))
    bound = timestep.links_bounds(sim)["dashpot"]
    assert sim.time_step.bounds == ("dashpot",)
    assert sim.time_step.at(0.0) == pytest.approx(0.5 * bound)
    assert 1.5e-5 < bound < 3e-5
    stable = biofilm_ib.make_simulation(biofilm_ib.compose(
        DASHPOT + [f"dt={0.8 * bound}", f"duration={250 * 0.8 * bound}"]))
    stable.run()
    unstable = biofilm_ib.make_simulation(biofilm_ib.compose(
        DASHPOT + [f"dt={1.5 * bound}", f"duration={250 * 1.5 * bound}"]))
    with pytest.raises(SimulationUnstable) as caught:
        unstable.run()
    assert caught.value.cause == "dashpot"
    assert "the links' dashpots" in str(caught.value)
    assert caught.value.suggested_dt == pytest.approx(0.5 * bound)


def test_implicit_takes_a_network_viscosity_a_thousand_times_the_waters_at_the_flows_step():
    sim = biofilm_ib.make_simulation(biofilm_ib.compose(
        ["scene=conceptual", "spring=jeffreys", "spring.viscosity=1.0", "integrator=implicit",
         "integrator.max_iterations=1000", "~observers.figure", "~observers.snapshots"]))
    assert sim.time_step.bounds == ("advection",)
    for _ in range(4):
        sim.advance()
    assert np.all(np.isfinite(sim.state.positions))
    assert float(np.abs(sim.last_step.particle_velocity).max()) < 2 * sim.spec.lid.max_speed


def test_a_rigidly_rotating_body_keeps_its_distances_through_a_step():
    """A straight step ``X + dt U`` of a rotating body stretches it by ``(omega dt)^2 / 2``; the
    implicit integrator takes each body's rigid rotation along its arc (``rotated``), so a rigid
    rotation plus a translation keeps every distance to round-off, in 2D and 3D."""
    from biofilm_ib.plugins.integrators.implicit import rotated

    rng = np.random.default_rng(5)
    for dim in (2, 3):
        x = rng.uniform(0.0, 1.0, (40, dim))
        body = np.repeat([0, 1], 20)
        omega = np.array([2.0]) if dim == 2 else np.array([0.5, -1.0, 2.0])
        centre = x[:20].mean(axis=0)
        r = x - centre
        spin = (np.stack([-r[:, 1], r[:, 0]], axis=1) * omega[0] if dim == 2
                else np.cross(omega, r))
        velocity = spin + np.array([0.3] * dim)
        velocity[20:] = 0.1  # the second body only translates
        dt = 0.05
        moved = rotated(x, x + dt * velocity, body, velocity, dt)
        before = np.linalg.norm(x[:20, None] - x[None, :20], axis=-1)
        after = np.linalg.norm(moved[:20, None] - moved[None, :20], axis=-1)
        np.testing.assert_allclose(after, before, rtol=0, atol=1e-12)
        straight = x + dt * velocity
        stretched = np.linalg.norm(straight[:20, None] - straight[None, :20], axis=-1)
        assert np.abs(stretched - before).max() > 1e-3  # what the correction removes
        np.testing.assert_allclose(moved[20:], x[20:] + dt * 0.1, rtol=0, atol=1e-15)


# --- the Eulerian preconditioner --------------------------------------------------------------
@pytest.mark.parametrize("grid_name", list(GRIDS))
def test_the_sparse_mac_operators_are_the_operators(grid_name):
    """The preconditioner's matrices against the operators the solvers invert, exactly."""
    from biofilm_ib.numerics.operators import (
        divergence,
        laplacian,
        sparse_divergence,
        sparse_laplacian,
    )

    grid = GRIDS[grid_name]
    rng = np.random.default_rng(3)
    velocity = [rng.standard_normal(grid.velocity_shape(c)) for c in range(grid.dim)]
    if grid.kind == "channel":
        velocity[-1][0] = velocity[-1][-1] = 0.0  # w on the walls
    for c in range(grid.dim):
        expected = laplacian(grid, velocity[c], c)
        got = sparse_laplacian(grid, c) @ velocity[c].ravel()
        np.testing.assert_allclose(got, expected.ravel(), rtol=0,
                                   atol=1e-13 * np.abs(expected).max())
    flat = np.concatenate([u.ravel() for u in velocity])
    expected = divergence(grid, tuple(velocity))
    np.testing.assert_allclose(sparse_divergence(grid) @ flat, expected.ravel(), rtol=0,
                               atol=1e-13 * np.abs(expected).max())


@pytest.mark.parametrize("grid_name", list(GRIDS))
def test_the_interpolation_matrix_is_interpolation_and_its_transpose_spreading(grid_name):
    grid = GRIDS[grid_name]
    rng = np.random.default_rng(4)
    positions = rng.uniform(0.0, 1.0, (30, grid.dim)) * np.array(grid.lengths)
    positions[:2, -1] = [0.2 * grid.h, grid.lengths[-1] - 0.3 * grid.h]  # stencils past walls
    weights = SpreadingOperator(grid, get("kernel", "peskin4")(), positions)
    matrix = weights.interpolation_matrix()
    velocity = [rng.standard_normal(grid.velocity_shape(c)) for c in range(grid.dim)]
    if grid.kind == "channel":
        velocity[-1][0] = velocity[-1][-1] = 0.0
    flat = np.concatenate([u.ravel() for u in velocity])
    np.testing.assert_allclose(matrix @ flat, weights.interpolate(tuple(velocity)).ravel(),
                               rtol=0, atol=1e-14)
    force = rng.standard_normal((30, grid.dim))
    spread = np.concatenate([f.ravel() for f in weights.spread(force)])
    np.testing.assert_allclose(matrix.T @ force.ravel() / grid.cell_volume, spread, rtol=0,
                               atol=1e-14 * np.abs(spread).max())
    np.testing.assert_allclose(weights.spreading_matrix() @ force.ravel() / grid.cell_volume,
                               spread, rtol=0, atol=1e-14 * np.abs(spread).max())


def test_the_eulerian_preconditioner_is_the_exact_inverse_of_its_model():
    """With the region the whole grid, ``r -> r - J E^-1 V r`` inverts
    ``I + dt J (H + gamma D^T D)^-1 S K`` (Woodbury): checked against the model assembled
    densely on the free velocity unknowns, to the round-off of E's condition (~1e9 here)."""
    from biofilm_ib.numerics.operators import sparse_divergence, sparse_laplacian
    from biofilm_ib.plugins.integrators.implicit.eulerian import EulerianPreconditioner

    sim = biofilm_ib.make_simulation(biofilm_ib.compose(
        ["scene=conceptual", "scene.domain.Nx=32", "scene.domain.Nz=16", "spring.G=1000",
         "integrator=implicit", "~observers.figure", "~observers.snapshots"]))
    grid, dt = sim.grid, 2e-3
    rho, mu = sim.spec.fluid.rho, sim.spec.fluid.rho * sim.spec.fluid.nu
    positions = sim.state.positions
    evaluation = sim.evaluate_forces(positions, dt)
    stiffness = sim.integrator.stiffness_matrix(sim, evaluation, dt)
    interpolation = sim.weights(positions).interpolation_matrix()
    preconditioner = EulerianPreconditioner(grid, rho, mu, margin=max(grid.cells))
    preconditioner.update(interpolation, stiffness, dt)
    free = preconditioner.region(interpolation)
    assert free.size == sum(int(np.prod(grid.velocity_shape(c))) for c in range(grid.dim)) \
        - 2 * grid.cells[0]  # every unknown but the wall rows of w
    laplacian = scipy.sparse.block_diag([sparse_laplacian(grid, c) for c in range(grid.dim)]
                                        ).toarray()[np.ix_(free, free)]
    divergence = sparse_divergence(grid).toarray()[:, free]
    h_penalised = (rho / dt) * np.eye(free.size) - mu * laplacian \
        + preconditioner.gamma * divergence.T @ divergence
    j = interpolation[:, free].toarray()
    model = np.eye(j.shape[0]) + dt * j @ np.linalg.solve(h_penalised, j.T) \
        / grid.cell_volume @ stiffness.toarray()
    rng = np.random.default_rng(6)
    v = rng.standard_normal(j.shape[0])
    np.testing.assert_allclose(preconditioner(model @ v), v, rtol=0, atol=1e-6 * np.abs(v).max())


def _colony_operator(cells: tuple[int, int], G: float, dt: float):
    """The conceptual colony on a coarse grid: the simulation, the implicit step's ``J`` and
    ``K`` at its start, and the step's operator ``v -> v + dt J R S K v`` from fluid solves."""
    sim = biofilm_ib.make_simulation(biofilm_ib.compose(
        ["scene=conceptual", f"scene.domain.Nx={cells[0]}", f"scene.domain.Nz={cells[1]}",
         f"spring.G={G}", "integrator=implicit", "~observers.figure", "~observers.snapshots"]))
    positions = sim.state.positions
    weights = sim.weights(positions)
    stiffness = sim.integrator.stiffness_matrix(sim, sim.evaluate_forces(positions, dt), dt)

    def operator(v: np.ndarray) -> np.ndarray:
        force = sim.solver.project(weights.spread((stiffness @ v).reshape(positions.shape)))
        return v + dt * weights.interpolate(sim.fluid_response(force, dt), 0.0).ravel()

    return sim, weights.interpolation_matrix(), stiffness, operator


@pytest.mark.parametrize("grid_name", GRIDS)
@pytest.mark.parametrize("solver_name", available()["solver"])
def test_the_response_tables_shifted_responses_are_the_fluid_solvers_responses(grid_name,
                                                                               solver_name):
    """Every entry of ``R`` the response table gathers (responses to a unit force on one face
    per component and wall-normal index, shifted along the periodic axes) is the response a
    fluid solve gives to a unit force on that face: sources across the channel, next to the
    walls and across the seams, to round-off (transforms and line solves: ~1e-15)."""
    from biofilm_ib.plugins.integrators.implicit.response import ResponseTable

    grid, dt = GRIDS[grid_name], 1e-3
    solver = get("solver", solver_name)(grid, FluidProperties(advection=False))

    def response(force, step):
        return solver.step(grid.zero_velocity(), solver.project(force), 0.0, step)

    table = ResponseTable(grid, response)
    sizes = [int(np.prod(grid.velocity_shape(c))) for c in range(grid.dim)]
    rng = np.random.default_rng(8)
    unknowns = np.sort(rng.choice(sum(sizes), 60, replace=False))
    block = table.fluid_block(unknowns, dt)
    for column in (0, 17, 59):
        force = np.zeros(sum(sizes))
        force[unknowns[column]] = 1.0
        parts = np.split(force, np.cumsum(sizes)[:-1])
        field = response(tuple(p.reshape(grid.velocity_shape(c)) for c, p in enumerate(parts)),
                         dt)
        direct = np.concatenate([f.ravel() for f in field])[unknowns]
        np.testing.assert_allclose(block[:, column], direct, rtol=0,
                                   atol=1e-12 * np.abs(direct).max())


def test_the_response_table_of_each_step_size_is_computed_once_while_steps_alternate():
    """A step that follows the particles goes up and down a ladder of sizes: the table of each
    size (``dim * Nz`` fluid solves) is kept (``TABLE_MEMORY``), the same array as the first
    time, and the oldest dropped beyond the limit (the newest always kept)."""
    from biofilm_ib.plugins.integrators.implicit.response import Recent, ResponseTable

    grid = GRIDS["2D channel"]
    solver = get("solver", "fft")(grid, FluidProperties(advection=False))
    calls = []

    def response(force, step):
        calls.append(step)
        return solver.step(grid.zero_velocity(), solver.project(force), 0.0, step)

    table = ResponseTable(grid, response)
    first = table.table(1e-3)
    per_table = len(calls)
    assert per_table == sum(grid.velocity_shape(c)[0] for c in range(grid.dim))
    for dt in (2e-3, 1e-3, 2e-3, 1e-3):
        table.table(dt)
    assert len(calls) == 2 * per_table
    np.testing.assert_array_equal(table.table(1e-3), first)

    recent: Recent[str] = Recent(limit=10)
    recent.put("a", "A", 4)
    recent.put("b", "B", 4)
    assert recent.get("a") == "A"  # now the newest: "b" goes first
    recent.put("c", "C", 4)
    assert (recent.get("a"), recent.get("b"), recent.get("c")) == ("A", None, "C")
    recent.put("d", "D", 50)  # larger than the limit: kept alone
    assert (recent.get("a"), recent.get("c"), recent.get("d")) == (None, None, "D")


def test_the_mobility_preconditioner_inverts_the_steps_own_operator():
    """At the positions and stiffness it is factorised for, the mobility preconditioner is the
    inverse of the implicit step's operator applied by fluid solves (a stiff 1 kPa colony at
    the flow's step, condition ~1e3): to single precision times the condition, 1e-3."""
    from biofilm_ib.plugins.integrators.implicit.mobility import MobilityPreconditioner
    from biofilm_ib.plugins.integrators.implicit.response import ResponseTable

    dt = 2e-3
    sim, interpolation, stiffness, operator = _colony_operator((32, 16), 1000.0, dt)
    preconditioner = MobilityPreconditioner(ResponseTable(
        sim.grid, lambda force, step: sim.fluid_response(sim.solver.project(force), step)))
    preconditioner.update(interpolation, stiffness, dt)
    rng = np.random.default_rng(9)
    v = rng.standard_normal(stiffness.shape[0])
    product = operator(v)
    assert np.abs(product - v).max() > 10 * np.abs(v).max()  # the links matter here
    np.testing.assert_allclose(preconditioner(product), v, rtol=0,
                               atol=1e-3 * np.abs(v).max())


def test_flexible_gmres_solves_to_its_tolerance_with_an_inexact_preconditioner():
    """A nonsymmetric system against numpy's direct solve: FGMRES with a single-precision,
    perturbed inverse as preconditioner reaches the tolerance the true residual shows (GMRES
    without one needs all ``n`` iterations of a random matrix), and the
    side product it carries is the linear map applied to the solution."""
    from biofilm_ib.plugins.integrators.implicit.krylov import fgmres

    rng = np.random.default_rng(10)
    n = 80
    matrix = np.eye(n) + 5.0 * rng.standard_normal((n, n)) / np.sqrt(n)
    side = rng.standard_normal((30, n))
    inexact = (np.linalg.inv(matrix) * (1 + 1e-3 * rng.standard_normal((n, n)))).astype(
        np.float32)
    b = rng.standard_normal(n)
    x0 = rng.standard_normal(n)
    for precondition in (None, lambda r: (inexact @ r.astype(np.float32)).astype(float)):
        solution = fgmres(lambda v: (matrix @ v, side @ v), precondition, b, x0, 1e-10, n)
        assert solution.converged
        exact = np.linalg.solve(matrix, b)
        assert np.linalg.norm(b - matrix @ solution.x) <= 1.01e-10 * np.linalg.norm(b)
        np.testing.assert_allclose(solution.x, exact, rtol=0, atol=1e-7 * np.abs(exact).max())
        np.testing.assert_allclose(solution.response, side @ solution.x, rtol=0,
                                   atol=1e-10 * np.abs(side @ solution.x).max())
        if precondition is None:
            assert solution.iterations == n  # a random matrix: all of them
        else:
            assert solution.iterations <= 10  # a 0.1 % perturbed inverse: a handful
    stalled = fgmres(lambda v: (matrix @ v, side @ v), None, b, x0, 1e-10, 3)
    assert not stalled.converged and stalled.iterations == 3 and stalled.residual > 1e-10


def test_the_preconditioned_step_is_the_same_step_in_a_fraction_of_the_iterations():
    """A stiff colony (1 kPa, the flow's step): mobility, eulerian and none solve the same
    linear system to the same tolerance, so the positions agree to it; the unpreconditioned
    count grows like ``sqrt(G dt / mu)`` (~270 here), the eulerian one stays near 20 and the
    mobility one, each body's own operator inverted, at a handful."""
    runs = {}
    for choice in ("none", "eulerian", "mobility"):
        sim = biofilm_ib.make_simulation(biofilm_ib.compose(
            ["scene=conceptual", "spring.G=1000", "integrator=implicit",
             f"integrator.preconditioner={choice}", "integrator.max_iterations=1000",
             "~observers.figure", "~observers.snapshots"]))
        start = sim.state.positions.copy()
        sim.advance()
        runs[choice] = (sim.state.positions - start, sim.integrator.iterations)
    moved, plain = runs["none"]
    np.testing.assert_allclose(runs["eulerian"][0], moved, rtol=0,
                               atol=1e-6 * np.abs(moved).max())
    assert min(plain) > 150
    assert max(runs["eulerian"][1]) < 40
    np.testing.assert_allclose(runs["mobility"][0], moved, rtol=0,
                               atol=1e-6 * np.abs(moved).max())
    # block diagonal over the colony and the floc (their coupling through the fluid left to
    # the Krylov solver), each block the step's own operator: a handful
    assert max(runs["mobility"][1]) <= 8


def test_the_result_records_the_krylov_iterations_and_fluid_solves():
    ds = biofilm_ib.run(biofilm_ib.compose(
        MEMBRANE + ["integrator=implicit", "dt=0.005", "duration=0.015"]), progress=False)
    steps = ds.attrs["steps"]
    assert steps == 3
    mean = ds.attrs["integrator_krylov_iterations_mean"]
    assert 1 <= mean <= ds.attrs["integrator_krylov_iterations_max"]
    # the driven step, the warm start's residual (from the second step on) and one per
    # iteration; the step's velocity comes from the iterations' responses, not a solve
    assert ds.attrs["integrator_fluid_solves_per_step"] == pytest.approx(
        mean + 1 + (steps - 1) / steps)
    euler = biofilm_ib.run(biofilm_ib.compose(MEMBRANE + ["dt=0.001", "duration=0.002"]),
                           progress=False)
    assert not any(key.startswith("integrator_") for key in euler.attrs)


def test_the_first_guess_extrapolates_the_particles_velocity_linearly():
    """Zero at the first step, the last velocity times this step's ``dt`` at the second, the
    linear extrapolation of the last two after that (exact for a velocity linear in time,
    whatever the step sizes were); a checkpoint of before the rates gives its displacement."""
    from biofilm_ib.plugins.integrators.implicit import Implicit

    shape = (6,)
    assert not np.any(Implicit.first_guess({}, shape, 1e-3))
    rate = np.arange(6.0)
    np.testing.assert_array_equal(Implicit.first_guess({"rate": rate}, shape, 2e-3), 2e-3 * rate)
    slope = np.linspace(-1.0, 1.0, 6)
    store = {"rate_before": rate, "rate": rate + slope}  # the velocity at steps n - 1 and n
    np.testing.assert_allclose(Implicit.first_guess(store, shape, 5e-4),
                               5e-4 * (rate + 2 * slope), rtol=1e-15)
    old = {"displacement": rate}
    np.testing.assert_array_equal(Implicit.first_guess(old, shape, 1e-3), rate)
    assert not np.any(Implicit.first_guess({"rate": np.ones(3)}, shape, 1e-3))


def test_euler_with_the_projected_force_changes_nothing_in_a_box_and_the_floor_in_a_channel():
    """``integrator.project_force=true`` gives the fluid ``P f`` instead of ``f``.  In a
    periodic box the projection commutes with the solver's viscous solve and removes only the
    gradient part of the force, which the solver's own projection removes anyway: the same run
    to round-off (an identity).  In a channel they do not commute at the walls, and the option
    changes the flow next to the anchored colony (what it is for, studies/implicit)."""
    box = MEMBRANE + ["duration=0.01", "dt=1e-4"]
    runs = [biofilm_ib.make_simulation(biofilm_ib.compose(box + [f"integrator.project_force={p}"]))
            for p in ("false", "true")]
    for sim in runs:
        for _ in range(20):
            sim.advance()
    plain, projected = (sim.state for sim in runs)
    scale = np.abs(plain.positions - runs[0].network.points[:len(plain.positions)]).max()
    np.testing.assert_allclose(projected.positions, plain.positions, rtol=0, atol=1e-10 * scale)
    for a, b in zip(projected.velocity, plain.velocity, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-10 * np.abs(plain.velocity[0]).max())
    channel = ["scene=conceptual", "~scene.bodies.floc", "scene.domain.Nx=64",
               "scene.domain.Nz=32", "duration=0.004", "dt=4e-4"]
    runs = [biofilm_ib.make_simulation(biofilm_ib.compose(
        channel + [f"integrator.project_force={p}"])) for p in ("false", "true")]
    for sim in runs:
        for _ in range(10):
            sim.advance()
    floor = [float(np.abs(sim.state.velocity[0][0]).max()) for sim in runs]
    assert abs(floor[1] - floor[0]) > 1e-3 * floor[0], floor


# --- the package: one plugin, a typed memory, one preconditioner protocol ----------------------
def test_the_package_registers_the_integrator_from_its_own_module_and_no_helper():
    """The registry takes as plugins the modules that define a hook implementation: the
    package's ``__init__`` registers ``implicit``; the solver, the preconditioners and the
    memory are parts of it and register nothing."""
    import importlib
    import pkgutil

    import biofilm_ib.plugins.integrators.implicit as package
    from biofilm_ib.machinery import registry

    manager = registry.make_manager(entry_points=False)
    names = {name for name, _ in manager.list_name_plugin()}
    assert package.__name__ in names
    parts = [f"{package.__name__}.{m.name}" for m in pkgutil.iter_modules(package.__path__)]
    assert {"krylov", "mobility", "eulerian", "response", "memory", "choice",
            "preconditioner"} <= {part.rsplit(".", 1)[1] for part in parts}
    for part in parts:
        importlib.import_module(part)
        assert part not in names, part
    assert registry.default_registry().origin("integrator", "implicit") == package.__name__


def test_the_memory_is_a_record_a_checkpoint_encodes_and_the_legacy_keys_convert():
    """The step's memory is one frozen record in ``state.integrator``, encoded by its module
    and name and decoded equal; the untyped keys a checkpoint of commit 955e315 holds (the
    implicit run of tests/legacy, interrupted at step 15) convert into it number for number."""
    import dataclasses
    import json
    from pathlib import Path

    from biofilm_ib.plugins.integrators.implicit.memory import KEY, Memory, recall
    from biofilm_ib.utils.state import decode, encode

    sim = biofilm_ib.make_simulation(biofilm_ib.compose(
        MEMBRANE + ["integrator=implicit", "dt=0.005", "duration=0.015"]))
    for _ in range(2):
        sim.advance()
    memory = sim.state.integrator[KEY]
    assert list(sim.state.integrator) == [KEY] and isinstance(memory, Memory)
    with pytest.raises(dataclasses.FrozenInstanceError):
        memory.rate = None
    description, arrays = encode(sim.state)
    assert "biofilm_ib.plugins.integrators.implicit.memory:Memory" in json.dumps(description)
    restored = decode(json.loads(json.dumps(description)), arrays).integrator[KEY]
    assert restored.totals == memory.totals and restored.totals.steps == 2
    np.testing.assert_array_equal(restored.rate, memory.rate)
    np.testing.assert_array_equal(restored.rate_before, memory.rate_before)

    path = Path(__file__).parent / "legacy" / "implicit_955e315.npz"
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    description = json.loads(arrays.pop("__description__").tobytes().decode())
    store = decode(description["dict"]["state"]["fields"]["integrator"], arrays)
    assert "totals" in store and KEY not in store
    legacy = recall(store)
    assert dataclasses.astuple(legacy.totals) == tuple(int(v) for v in store["totals"])
    made = legacy.factorisation
    assert made.kind == "mobility"  # index 1 of ("auto", "mobility", "eulerian", "none")
    assert (made.dt, made.reference, made.excess) == tuple(store["factorised"])
    np.testing.assert_array_equal(made.count, store["factorised_count"])
    for name in ("positions", "data", "indices", "indptr"):
        np.testing.assert_array_equal(getattr(made, name), store[f"factorised_{name}"])
    np.testing.assert_array_equal(legacy.rate, store["rate"])
    np.testing.assert_array_equal(legacy.rate_before, store["rate_before"])


def test_both_preconditioners_keep_or_rebuild_by_the_one_rule_of_their_protocol():
    """``mobility`` and ``eulerian`` are ``Preconditioner``s: built block by block, applied,
    and kept while the record of their factorisation serves the step (same kind, step and
    links, ``REUSE_EXCESS`` in all, ``REUSE_STEP_EXCESS`` at the last step); a block is
    rebuilt on its own once a particle of it is ``REUSE_DRIFT h`` from where it was
    factorised."""
    import dataclasses

    from biofilm_ib.plugins.integrators.implicit.eulerian import EulerianPreconditioner
    from biofilm_ib.plugins.integrators.implicit.memory import Factorisation
    from biofilm_ib.plugins.integrators.implicit.mobility import MobilityPreconditioner
    from biofilm_ib.plugins.integrators.implicit.preconditioner import (
        REUSE_DRIFT,
        REUSE_EXCESS,
        REUSE_STEP_EXCESS,
        Preconditioner,
    )
    from biofilm_ib.plugins.integrators.implicit.response import ResponseTable

    grid = GRIDS["2D box"]
    mobility = MobilityPreconditioner(ResponseTable(grid, lambda force, dt: force))
    eulerian = EulerianPreconditioner(grid, 1000.0, 1e-3)
    for preconditioner in (mobility, eulerian):
        assert isinstance(preconditioner, Preconditioner)
    rng = np.random.default_rng(11)
    positions = rng.uniform(0.0, 1e-4, (6, 2))
    body = np.array([0, 0, 0, 1, 1, 1])
    stiffness = scipy.sparse.random(12, 12, density=0.3, random_state=3, format="csr")
    made = Factorisation(kind="mobility", dt=1e-3, reference=3, excess=0,
                         positions=positions.copy(), data=stiffness.data.copy(),
                         indices=stiffness.indices.copy(), indptr=stiffness.indptr.copy(),
                         count=np.ones(2, dtype=np.int64))
    blocks = mobility.blocks(body, 2)
    assert [list(b) for b in blocks] == [list(range(6)), list(range(6, 12))]
    assert [list(b) for b in eulerian.blocks(body, 2)] == [list(range(12))]
    assert list(mobility.keeps(made, positions, stiffness, 1e-3, blocks)) == [True, True]
    drifted = positions.copy()
    drifted[4, 0] += 1.5 * REUSE_DRIFT * grid.h
    assert list(mobility.keeps(made, drifted, stiffness, 1e-3, blocks)) == [True, False]
    assert mobility.keeps(made, positions, stiffness, 2e-3, blocks) is None
    assert mobility.keeps(dataclasses.replace(made, excess=REUSE_EXCESS + 1), positions,
                          stiffness, 1e-3, blocks) is None
    # one step that cost more than REUSE_STEP_EXCESS beyond the reference: rebuilt at the next,
    # though the excess added up is within REUSE_EXCESS (a stiff dashpot in Stokes flow)
    once = made.after_step(1e-3, made.reference + REUSE_STEP_EXCESS, fresh=False)
    assert (once.excess, once.last_excess) == (REUSE_STEP_EXCESS, REUSE_STEP_EXCESS)
    assert list(mobility.keeps(once, positions, stiffness, 1e-3, blocks)) == [True, True]
    jump = made.after_step(1e-3, made.reference + REUSE_STEP_EXCESS + 1, fresh=False)
    assert jump.excess < REUSE_EXCESS
    assert mobility.keeps(jump, positions, stiffness, 1e-3, blocks) is None
    assert jump.after_step(1e-3, 2, fresh=True).last_excess == 0
    other = scipy.sparse.random(12, 12, density=0.3, random_state=4, format="csr")
    assert mobility.keeps(made, positions, other, 1e-3, blocks) is None
    assert eulerian.keeps(made, positions, stiffness, 1e-3, [np.arange(12)]) is None
    assert mobility.keeps(None, positions, stiffness, 1e-3, blocks) is None


def test_the_advice_of_a_solve_that_does_not_converge_works_when_followed(tmp_path):
    """The run stops at its first step, keeps its last good state (the start), and names
    overrides a resume accepts (the integrator's solve_settings: a larger iteration limit and a
    preconditioner): followed, the run goes on from the kept state to its end."""
    import re

    base = MEMBRANE + ["integrator=implicit", "integrator.preconditioner=none", "dt=0.05",
                       "duration=0.5", "observers.figure=false", "observers.progress=false",
                       "observers.checkpoint.keep_every=1"]
    first = biofilm_ib.compose(base + ["integrator.max_iterations=3",
                                       "integrator.tolerance=1e-10"])
    with pytest.raises(SimulationUnstable) as caught:
        biofilm_ib.run(first, outdir=tmp_path, progress=False)
    advice = re.search(r"plus resume=true (.*) hydra\.run\.dir=", str(caught.value))
    assert advice, str(caught.value)
    followed = advice.group(1).split()
    assert followed[0].startswith("integrator.max_iterations=")
    resumed = biofilm_ib.compose(base + ["integrator.tolerance=1e-10", "resume=true",
                                         *followed])
    ds = biofilm_ib.run(resumed, outdir=tmp_path, progress=False)
    assert ds.attrs["complete"] == 1 and float(ds.attrs["end_time"]) == pytest.approx(0.5)
