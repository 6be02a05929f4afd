"""``fft``: implicit viscosity and exact projection by fast transforms.

Backward-Euler viscosity and Chorin's (non-incremental) projection, both solved exactly:

    (I - nu dt L) u* = u^n + dt (f / rho - div(u u)) + nu dt b(U^{n+1}),
    L_p phi = D u*,   u^{n+1} = u* - G phi,

where ``b`` carries the moving ceiling through the ghost value ``u_ghost = 2 U - u``.  In the
periodic directions the MAC operators are diagonal in the discrete Fourier basis.  Along a wall
normal ``z`` they are diagonalised exactly by sine/cosine transforms: ``u`` (and ``v``), with the
odd reflection about the wall half a cell away, by DST-II; ``w`` on the interior z-faces, with
Dirichlet walls on the faces, by DST-I; and the pressure correction, with homogeneous Neumann
walls, by DCT-II.  Every mode has eigenvalue ``-(4/h^2) sum_d sin^2(theta_d / 2)``.  So each solve
is one forward transform, a division by a table computed once for (grid, dt), and one inverse
transform (``framework.spectral``, shared with ``projection_adi``); ``D u^{n+1}`` is zero to
round-off.
"""

from __future__ import annotations

import numpy as np

from framework.errors import ConfigError
from framework.grid import Grid
from framework.hookspecs import hookimpl
from framework.operators import divergence, explicit_increment
from framework.protocols import FluidProperties
from framework.spectral import NORMAL, TANGENTIAL, Projection, Spectral


class FFTSolver:
    """Transform-diagonalised fluid solver for channels and periodic boxes (2D and 3D)."""

    def __init__(self, grid: Grid, fluid: FluidProperties, dt: float,
                 workers: int = 1):
        self.grid = grid
        self.fluid = fluid
        self.dt = float(dt)
        if workers < 1:
            raise ConfigError(f"solver.workers={workers}: must be >= 1")
        self.spectral = Spectral(grid, workers)
        self.projection = Projection(self.spectral)
        nu_dt = fluid.nu * self.dt
        kinds = (TANGENTIAL, NORMAL) if self.spectral.channel else (TANGENTIAL,)
        #: backward-Euler viscous solve per kind of velocity component, 1 / (1 - nu dt lambda)
        self._viscous = {k: 1.0 / (1.0 - nu_dt * self.spectral.eigenvalues(k)) for k in kinds}

    # --- the step ------------------------------------------------------------------------------
    def divergence(self, velocity: tuple[np.ndarray, ...]) -> np.ndarray:
        return divergence(self.grid, velocity)

    def step(self, velocity: tuple[np.ndarray, ...], force: tuple[np.ndarray, ...] | None,
             lid_velocity: float) -> tuple[np.ndarray, ...]:
        g, dt = self.grid, self.dt
        rhs = explicit_increment(g, velocity, force, self.fluid.rho, dt, self.fluid.advection,
                                 add_velocity=True)
        channel = self.spectral.channel
        star = []
        for c, r in enumerate(rhs):
            if channel and c == g.dim - 1:
                w = np.zeros_like(r)
                w[1:-1] = self.spectral.solve(r[1:-1], NORMAL, self._viscous[NORMAL])
                star.append(w)
            else:
                if channel and c == 0 and lid_velocity != 0.0:
                    r[-1] += self.fluid.nu * dt * 2.0 * lid_velocity / g.h**2
                star.append(self.spectral.solve(r, TANGENTIAL, self._viscous[TANGENTIAL]))
        self.projection.project_inplace(star)
        return tuple(star)


@hookimpl
def biofilm_ib_fluid_solvers() -> dict[str, type]:
    return {"fft": FFTSolver}
