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
transform; ``D u^{n+1}`` is zero to round-off.
"""

from __future__ import annotations

import numpy as np
import scipy.fft as sfft

from framework.errors import ConfigError
from framework.grid import CHANNEL, Grid
from framework.hookspecs import hookimpl
from framework.operators import divergence, explicit_increment
from framework.protocols import FluidProperties

#: z-transform per field in a channel: (scipy type, DST or DCT, number of transformed rows)
_TANGENTIAL, _NORMAL, _PRESSURE = "tangential", "normal", "pressure"


class FFTSolver:
    """Transform-diagonalised fluid solver for channels and periodic boxes (2D and 3D)."""

    def __init__(self, grid: Grid, fluid: FluidProperties, dt: float,
                 workers: int = 1):
        self.grid = grid
        self.fluid = fluid
        self.dt = float(dt)
        if workers < 1:
            raise ConfigError(f"solver.workers={workers}: must be >= 1")
        self.workers = int(workers)
        self.channel = grid.kind == CHANNEL
        self.periodic_axes = tuple(range(1, grid.dim)) if self.channel else tuple(
            range(grid.dim))
        nu_dt = fluid.nu * self.dt
        self._viscous = {}
        for kind in (_TANGENTIAL, _NORMAL) if self.channel else (_TANGENTIAL,):
            self._viscous[kind] = 1.0 / (1.0 - nu_dt * self._eigenvalues(kind))
        lam_p = self._eigenvalues(_PRESSURE)
        lam_p.flat[0] = 1.0  # the constant mode: phi is defined up to a constant
        self._inv_lap_p = 1.0 / lam_p
        self._inv_lap_p.flat[0] = 0.0

    # --- spectra -------------------------------------------------------------------------------
    def _eigenvalues(self, kind: str) -> np.ndarray:
        """Eigenvalues of the discrete Laplacian, shaped like the transformed array."""
        g = self.grid
        factors = []
        for d in range(g.dim):
            ax = g.axis(d)
            n = g.cells[d]
            if self.channel and ax == 0:
                m = {_TANGENTIAL: np.arange(1, n + 1), _NORMAL: np.arange(1, n),
                     _PRESSURE: np.arange(n)}[kind]
                theta_half = np.pi * m / (2 * n)
            elif ax == g.dim - 1:  # the x axis is transformed last, by a real FFT
                theta_half = np.pi * np.arange(n // 2 + 1) / n
            else:
                theta_half = np.pi * np.fft.fftfreq(n) * 1.0  # fftfreq gives j/n
            lam = -4.0 / g.h**2 * np.sin(theta_half) ** 2
            shape = [1] * g.dim
            shape[ax] = lam.size
            factors.append(lam.reshape(shape))
        return sum(factors[1:], factors[0])

    # --- transforms ----------------------------------------------------------------------------
    def _forward(self, a: np.ndarray, kind: str) -> np.ndarray:
        if self.channel:
            if kind == _PRESSURE:
                a = sfft.dct(a, type=2, axis=0, workers=self.workers)
            else:
                a = sfft.dst(a, type=2 if kind == _TANGENTIAL else 1, axis=0,
                             workers=self.workers)
        return sfft.rfftn(a, axes=self.periodic_axes, workers=self.workers)

    def _inverse(self, a: np.ndarray, kind: str, shape: tuple[int, ...]) -> np.ndarray:
        s = [shape[ax] for ax in self.periodic_axes]
        a = sfft.irfftn(a, s=s, axes=self.periodic_axes, workers=self.workers)
        if self.channel:
            if kind == _PRESSURE:
                a = sfft.idct(a, type=2, axis=0, workers=self.workers)
            else:
                a = sfft.idst(a, type=2 if kind == _TANGENTIAL else 1, axis=0,
                              workers=self.workers)
        return a

    def _solve(self, rhs: np.ndarray, kind: str, table: np.ndarray) -> np.ndarray:
        return self._inverse(self._forward(rhs, kind) * table, kind, rhs.shape)

    # --- the step ------------------------------------------------------------------------------
    def divergence(self, velocity: tuple[np.ndarray, ...]) -> np.ndarray:
        return divergence(self.grid, velocity)

    def step(self, velocity: tuple[np.ndarray, ...], force: tuple[np.ndarray, ...] | None,
             lid_velocity: float) -> tuple[np.ndarray, ...]:
        g, dt = self.grid, self.dt
        rhs = explicit_increment(g, velocity, force, self.fluid.rho, dt, self.fluid.advection,
                                 add_velocity=True)
        star = []
        for c, r in enumerate(rhs):
            if self.channel and c == g.dim - 1:
                w = np.zeros_like(r)
                w[1:-1] = self._solve(r[1:-1], _NORMAL, self._viscous[_NORMAL])
                star.append(w)
            else:
                if self.channel and c == 0 and lid_velocity != 0.0:
                    r[-1] += self.fluid.nu * dt * 2.0 * lid_velocity / g.h**2
                star.append(self._solve(r, _TANGENTIAL, self._viscous[_TANGENTIAL]))
        phi = self._solve(divergence(g, star), _PRESSURE, self._inv_lap_p)
        phi /= g.h
        for c in range(g.dim):  # u -= G phi, in place
            ax = g.axis(c)
            if self.channel and c == g.dim - 1:
                star[c][1:-1] -= np.diff(phi, axis=ax)
            else:
                star[c] -= phi
                star[c] += np.roll(phi, 1, axis=ax)
        return tuple(star)


@hookimpl
def biofilm_ib_fluid_solvers() -> dict[str, type]:
    return {"fft": FFTSolver}
