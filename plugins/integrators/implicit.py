"""``implicit``: lagged-operator backward Euler for the links (Newren, Fogelson, Guy & Kirby,
J. Comput. Phys. 222, 2007): stable for any link stiffness at the step the flow allows.

Spreading ``S`` and interpolation ``J = S^T`` are built once, at ``X^n``; the link forces are
linearised there, ``F(X^n + dX) ~ F^n - K dX``, with ``K`` positive semidefinite: per link the
axial stiffness ``max(dT/dl, 0) n n^T`` (taken at ``elapsed = dt``, so a dashpot's rate term and
a relaxing rest length are in it) and the transverse ``(T / l)(I - n n^T)`` for a stretched link
only (never the negative stiffness of a compressed one).  Every force this integrator hands the
fluid is projected first (``P``, the solver's ``project``), so that the fluid's response to a
force from rest, ``R = P A^-1 P`` (``Simulation.fluid_response``: no advection, walls at rest),
is symmetric positive semidefinite, as the stability proof needs; in a channel the solvers'
``P A^-1`` alone is not (projection and viscous solve do not commute at the walls), and the
gradient part of a force only ever feeds the pressure.  The fluid step is linear in the force,
``u^{n+1} = u_F - R S K dX`` with ``u_F`` the first-order step driven by ``P S F^n``; with
``dX = dt J u^{n+1}``::

    (I + dt J R S K) dX = dt J u_F,

an operator similar to ``I + dt M^1/2 K M^1/2`` (``M = J R S``): real eigenvalues >= 1.  It is
solved for ``dX`` by GMRES (``scipy.sparse.linalg``), matrix-free (one spread, one fluid
response, one interpolation per iteration), warm-started from the previous step's ``dX``.
Then ``u^{n+1} = fluid_step(u^n, P S (F^n - K dX))``, the particles move with ``J u^{n+1}``
(each body's rigid rotation along its arc, ``rotated``: a straight step would stretch a
rotating stiff body every step and brake it) and the step commits at the new positions
(breakage, law memory) like every integrator.

Unpreconditioned, the iteration count grows like ``sqrt(G dt / mu)``: the links act inside the
biofilm like an elastic viscosity ``G dt`` (a few tens of iterations at the paper's 1 Pa at the
advective step, hundreds at 1 kPa).  ``preconditioner=eulerian`` (``eulerian.py``) factorises
that viscosity's Eulerian operator on the biofilm's neighbourhood once per step and applies it
on the right, so the residual GMRES tests is the true one and the solution is the same to the
tolerance: about 20 iterations from 10 Pa to 10 kPa on the conceptual colony (studies/implicit).
``auto`` uses it in 2D where the links' elastic viscosity is large enough to pay for the
factorisation.  Fluid solves per step: four (the driven step, the warm start's residual,
GMRES's closing check of the true residual, the final step) plus one per Krylov iteration.
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from biofilm_ib.plugin import (
    ConfigError,
    Doc,
    Simulation,
    SimulationUnstable,
    StepReport,
    hookimpl,
    member,
)
from biofilm_ib.plugins.integrators.eulerian import EulerianPreconditioner

NO_LINKS = np.zeros(0, dtype=np.int64)
PRECONDITIONERS = ("auto", "eulerian", "none")
#: the run totals kept in ``state.integrator["totals"]``, in this order
TOTALS = ("steps", "krylov_iterations", "fluid_solves", "preconditioned_steps",
          "largest_krylov_iterations")
#: ``preconditioner=auto`` factorises when ``dt max(diag K) / (mu h^(dim-2))`` reaches this: on
#: the conceptual colony at the flow's step, between 1 Pa (32: 15 iterations unpreconditioned,
#: cheaper than a factorisation) and 10 Pa (322: 44 iterations, dearer), studies/implicit
AUTO_RATIO = 100.0


class Implicit:
    """Lagged-operator backward Euler in the links (order 1), stable at any stiffness.

    ``(I + dt J R S K) dX = dt J u_F`` by GMRES, matrix-free; see the module docstring.
    """

    order = 1
    #: unconditionally stable in the links: dt: auto takes the step from the flow alone
    stiff_step_factor = math.inf

    def __init__(self,
                 tolerance: Annotated[float, Doc("1", "relative residual of the Krylov solve "
                                                      "of the particle displacement")] = 1e-8,
                 max_iterations: Annotated[int, Doc("", "Krylov iterations (fluid solves) a "
                                                        "step may take")] = 400,
                 rotations: Annotated[bool, Doc("", "move each body's rigid rotation along its "
                                                    "arc, not its tangent")] = True,
                 preconditioner: Annotated[str, Doc("", "the Krylov solve's preconditioner: "
                                                        "eulerian (the links as an elastic "
                                                        "viscosity, factorised per step; 2D only), "
                                                        "none, or auto (eulerian for stiff "
                                                        "links in 2D)")] = "auto"):
        if not 0.0 < tolerance < 1.0:
            raise ConfigError(f"integrator.tolerance={tolerance}: allowed is 0 < tolerance < 1")
        if max_iterations < 1:
            raise ConfigError(f"integrator.max_iterations={max_iterations}: must be >= 1")
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        self.rotations = rotations
        if preconditioner not in PRECONDITIONERS:
            raise ConfigError(f"integrator.preconditioner={preconditioner!r}: allowed are "
                              f"{', '.join(PRECONDITIONERS)}")
        self.preconditioner = preconditioner
        self._eulerian: EulerianPreconditioner | None = None
        #: Krylov iterations of every step this process took
        self.iterations: list[int] = []

    # --- the step ----------------------------------------------------------------------------
    def step(self, sim: Simulation, dt: float) -> StepReport:
        state = sim.state
        if sim.network is None:
            state.velocity = sim.fluid_step(state.velocity, None, dt)
            return StepReport(dt=dt, particle_velocity=None, broken=NO_LINKS)
        project = member(sim.solver, "solver", "project")
        if project is None:
            raise ConfigError(f"integrator=implicit: the solver {type(sim.solver).__name__} "
                              f"has no project(field) (protocols.OPTIONAL), which the "
                              f"implicit coupling needs; allowed solvers are those with one, "
                              f"fft and projection_adi among the built-ins")
        positions = state.positions
        n, dim = positions.shape
        weights = sim.weights(positions)

        def force_density(force: np.ndarray) -> tuple[np.ndarray, ...]:
            return project(weights.spread(force))

        evaluation = sim.evaluate_forces(positions, dt)
        force = evaluation.point_forces(sim.network)[:n]  # read only: shared
        stiffness = self.stiffness_matrix(sim, evaluation, dt)
        lid = sim.lid(state.t + dt)
        driven = sim.fluid_step(state.velocity, force_density(force), dt)
        rhs = dt * weights.interpolate(driven, lid).ravel()

        solves = [1]  # the driven step

        def apply(v: np.ndarray) -> np.ndarray:
            solves[0] += 1
            response = sim.fluid_response(force_density((stiffness @ v).reshape(n, dim)), dt)
            return v + dt * weights.interpolate(response, 0.0).ravel()

        precondition = self.preconditioner_for(sim, weights, stiffness, dt)
        guess = state.integrator.get("displacement")
        if guess is None or guess.shape != rhs.shape:
            guess = np.zeros_like(rhs)
        displacement, iterations, residual, converged = self.solve(apply, precondition, rhs,
                                                                   guess)
        if not converged:
            others = (" or integrator.preconditioner=eulerian"
                      if precondition is None and sim.grid.dim == 2 else "")
            raise SimulationUnstable(
                f"the implicit step at t = {state.t:.6g} s (dt = {dt:.3g} s) did not converge: "
                f"{iterations} Krylov iterations, relative residual {residual:.2g} > tolerance "
                f"{self.tolerance:g}; try integrator.max_iterations={2 * self.max_iterations}"
                f"{others} or a smaller dt")
        self.iterations.append(iterations)
        # run totals in the State, so that a resumed run reports what an uninterrupted one does
        steps, total, fluid_solves, preconditioned, largest = state.integrator.get(
            "totals", np.zeros(len(TOTALS)))
        state.integrator["totals"] = np.array([
            steps + 1, total + iterations, fluid_solves + solves[0] + 1,  # and the final step
            preconditioned + (precondition is not None), max(largest, iterations)])
        state.integrator["displacement"] = displacement
        linear_force = force - (stiffness @ displacement).reshape(n, dim)
        state.velocity = sim.fluid_step(state.velocity, force_density(linear_force), dt)
        velocity = weights.interpolate(state.velocity, lid)
        moved = sim.move(positions, velocity, dt)
        if self.rotations:
            moved = rotated(positions, moved, sim.network.body, velocity, dt)
        broken = sim.commit(moved, dt)
        return StepReport(dt=dt, particle_velocity=velocity, broken=broken)

    def statistics(self, sim: Simulation) -> dict[str, float]:
        """Over the run's steps (recorded in the result's attributes): the mean and largest
        Krylov iteration count, the mean fluid solves per step and the share of steps whose
        solve was preconditioned."""
        totals = sim.state.integrator.get("totals")
        if totals is None or totals[0] == 0:
            return {}
        steps, iterations, solves, preconditioned, largest = (float(v) for v in totals)
        return {"krylov_iterations_mean": iterations / steps,
                "krylov_iterations_max": int(largest),
                "fluid_solves_per_step": solves / steps,
                "preconditioned_fraction": preconditioned / steps}

    def preconditioner_for(self, sim: Simulation, weights, stiffness: sp.csr_matrix,
                           dt: float):
        """The right preconditioner of this step (a callable), or ``None``."""
        if stiffness.nnz == 0 or self.preconditioner == "none":
            return None
        if self.preconditioner == "eulerian" and sim.grid.dim != 2:
            raise ConfigError("integrator.preconditioner=eulerian: 2D only (in 3D its "
                              "factorisation takes minutes per step); allowed in 3D are auto "
                              "and none")
        fluid = sim.spec.fluid
        mu = fluid.rho * fluid.nu
        if self.preconditioner == "auto":
            # the links' elastic viscosity over the water's: the unpreconditioned iterations
            # grow like its square root; below AUTO_RATIO they cost less than a factorisation
            ratio = dt * float(stiffness.diagonal().max()) / (mu * sim.grid.h**(sim.grid.dim - 2))
            if sim.grid.dim != 2 or ratio < AUTO_RATIO:
                return None
        if self._eulerian is None or self._eulerian.grid is not sim.grid:
            self._eulerian = EulerianPreconditioner(sim.grid, fluid.rho, mu)
        self._eulerian.update(weights.interpolation_matrix(), stiffness, dt)
        return self._eulerian

    def solve(self, apply, precondition, rhs: np.ndarray, guess: np.ndarray
              ) -> tuple[np.ndarray, int, float, bool]:
        """``apply(x) = rhs`` by right-preconditioned GMRES from ``guess``: the displacement,
        the iterations, the relative residual ``|rhs - apply(x)| / |rhs|`` (at most the
        tolerance where GMRES converged; measured where it did not) and whether it converged.
        Right preconditioning leaves the residual GMRES tests the true one."""
        scale = float(np.linalg.norm(rhs))
        if scale == 0.0:
            return np.zeros_like(rhs), 0, 0.0, True
        start = rhs - apply(guess) if np.any(guess) else rhs
        if float(np.linalg.norm(start)) <= self.tolerance * scale:
            return guess, 0, float(np.linalg.norm(start)) / scale, True
        size = rhs.size
        precondition = _identity if precondition is None else precondition

        operator = spla.LinearOperator((size, size), dtype=float,
                                       matvec=lambda y: apply(precondition(y)))
        count = [0]

        def counted(_residual: float) -> None:
            count[0] += 1

        rtol = self.tolerance * scale / float(np.linalg.norm(start))
        correction, info = spla.gmres(operator, start, rtol=rtol, atol=0.0,
                                       restart=self.max_iterations, maxiter=1,
                                       callback=counted, callback_type="pr_norm")
        displacement = guess + precondition(correction)
        if info == 0 and np.all(np.isfinite(displacement)):
            # right preconditioning: GMRES's residual is the true one (to round-off)
            return displacement, count[0], self.tolerance, True
        residual = float(np.linalg.norm(rhs - apply(displacement))) / scale
        return displacement, count[0], residual, bool(residual <= self.tolerance)

    # --- the linearised link forces ----------------------------------------------------------
    @staticmethod
    def stiffness_matrix(sim: Simulation, evaluation, elapsed: float) -> sp.csr_matrix:
        """``K = -dF/dX`` of the movable particles (``n dim`` square, N/m per entry in 3D),
        positive semidefinite: per link ``max(dT/dl, 0) n n^T + max(T / l, 0)(I - n n^T)``."""
        net = sim.network
        n, dim = net.n_particles, sim.grid.dim
        axial, geometric = sim.link_stiffness(evaluation, elapsed)
        axial, geometric = np.maximum(axial, 0.0), np.maximum(geometric, 0.0)
        unit = evaluation.vec / np.maximum(evaluation.length, 1e-300)[:, None]
        outer = unit[:, :, None] * unit[:, None, :]
        block = (axial - geometric)[:, None, None] * outer \
            + geometric[:, None, None] * np.eye(dim)
        i = net.link_i[evaluation.links]
        j = net.link_j[evaluation.links]
        rows, cols, values = [], [], []
        a, b = np.meshgrid(np.arange(dim), np.arange(dim), indexing="ij")

        def add(p: np.ndarray, q: np.ndarray, sign: float, mask: np.ndarray) -> None:
            rows.append((p[mask, None, None] * dim + a).ravel())
            cols.append((q[mask, None, None] * dim + b).ravel())
            values.append((sign * block[mask]).ravel())

        free_j = j < n
        every = np.ones(i.size, dtype=bool)
        add(i, i, 1.0, every)
        add(j, j, 1.0, free_j)
        add(i, j, -1.0, free_j)
        add(j, i, -1.0, free_j)
        return sp.csr_matrix((np.concatenate(values), (np.concatenate(rows),
                                                       np.concatenate(cols))),
                             shape=(n * dim, n * dim))

def _identity(v: np.ndarray) -> np.ndarray:
    return v


def rotated(positions: np.ndarray, moved: np.ndarray, body: np.ndarray, velocity: np.ndarray,
            dt: float) -> np.ndarray:
    """``moved`` with each body's rigid rotation taken along its arc.

    A straight step ``X + dt U`` of a rotating body stretches it radially by ``(omega dt)^2 / 2``
    every step; a stiff body then pays that strain in dissipation, ``G dt / mu`` times
    ``(omega dt)^2`` of its viscous work, and spins too slowly.  Per body, the least-squares
    rigid rotation rate of ``U`` about the centroid is taken by the exact rotation instead; the
    translation and the deformation stay as they were.  Distances within a rigidly rotating
    body are then kept exactly.
    """
    out = moved.copy()
    dim = positions.shape[1]
    for b in np.unique(body):
        members = body == b
        if members.sum() < 3:
            continue
        x = positions[members]
        r = x - x.mean(axis=0)
        u = velocity[members] - velocity[members].mean(axis=0)
        if dim == 2:
            omega = float(np.sum(r[:, 0] * u[:, 1] - r[:, 1] * u[:, 0]) / np.sum(r * r))
            angle = omega * dt
            rotation = np.array([[np.cos(angle), -np.sin(angle)],
                                 [np.sin(angle), np.cos(angle)]])
            linear = omega * np.stack([-r[:, 1], r[:, 0]], axis=1)
        else:
            inertia = np.sum(r * r) * np.eye(3) - r.T @ r
            omega = np.linalg.solve(inertia, np.cross(r, u).sum(axis=0))
            angle = float(np.linalg.norm(omega)) * dt
            axis = omega / max(float(np.linalg.norm(omega)), 1e-300)
            cross = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]],
                              [-axis[1], axis[0], 0]])
            rotation = np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross
            linear = np.cross(omega, r)
        # the straight step's rotation part, dt omega x r, replaced by the arc R r - r
        out[members] += (r @ rotation.T - r) - dt * linear
    return out


@hookimpl
def biofilm_ib_integrators():
    return {"implicit": Implicit}
