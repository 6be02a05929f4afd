"""Finite-difference operators on the MAC grid, shared by every fluid solver.

All operators are second order.  Periodic directions use ``np.roll``; in a channel the wall
normal ``z`` uses the stored wall rows of ``w`` (held at 0) and needs no ghost values, because
every flux through a wall carries a factor ``w = 0``.
"""

from __future__ import annotations

import numpy as np

from framework.grid import CHANNEL, Grid


def _walled(grid: Grid, direction: int) -> bool:
    return not grid.periodic[direction]


def divergence(grid: Grid, velocity: tuple[np.ndarray, ...]) -> np.ndarray:
    """Cell-centred divergence ``sum_d (u_d[i+1] - u_d[i]) / h`` (1/s)."""
    out = np.zeros(grid.centre_shape)
    for d, u in enumerate(velocity):
        ax = grid.axis(d)
        if _walled(grid, d):
            out += np.diff(u, axis=ax)
        else:
            out += np.roll(u, -1, axis=ax) - u
    return out / grid.h


def gradient_component(grid: Grid, phi: np.ndarray, d: int) -> np.ndarray:
    """Component ``d`` of the gradient of a cell-centred field, on the d-faces.

    In a channel the wall rows of the normal component are returned as zeros (the projection
    enforces w = 0 there through the homogeneous Neumann condition on ``phi``).
    """
    ax = grid.axis(d)
    if _walled(grid, d):
        g = np.zeros(grid.velocity_shape(d))
        g[1:-1] = np.diff(phi, axis=ax) / grid.h
        return g
    return (phi - np.roll(phi, 1, axis=ax)) / grid.h


def advection(grid: Grid, velocity: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    """Conservative advection ``div(u u_c)`` for every component, on that component's faces.

    Fluxes are products of two-point averages (Harlow & Welch 1965); the result is second order
    and conserves momentum in periodic directions.
    """
    h = grid.h
    dim = grid.dim
    wall = dim - 1 if grid.kind == CHANNEL else None
    out = []
    for c in range(dim):
        uc = velocity[c]
        ac = grid.axis(c)
        acc = np.zeros_like(uc)
        for d in range(dim):
            ud = velocity[d]
            ad = grid.axis(d)
            if d == c:
                if c == wall:  # w: centres k = 0..Nz-1, interior faces 1..Nz-1
                    centre = 0.5 * (uc[:-1] + uc[1:])
                    flux = centre * centre
                    acc[1:-1] += np.diff(flux, axis=0) / h
                else:
                    centre = 0.5 * (uc + np.roll(uc, -1, axis=ac))
                    flux = centre * centre
                    acc += (flux - np.roll(flux, 1, axis=ac)) / h
            elif d == wall:  # tangential uc, flux through z-edges k = 0..Nz (zero at walls)
                uc_edge = 0.5 * (uc[:-1] + uc[1:])  # rows 1..Nz-1
                w_edge = 0.5 * (ud[1:-1] + np.roll(ud[1:-1], 1, axis=ac))
                flux = np.zeros((uc.shape[0] + 1,) + uc.shape[1:])
                flux[1:-1] = uc_edge * w_edge
                acc += np.diff(flux, axis=0) / h
            elif c == wall:  # w, tangential flux through edges at offset 0 in d
                w_edge = 0.5 * (uc[1:-1] + np.roll(uc[1:-1], 1, axis=ad))
                ud_edge = 0.5 * (ud[:-1] + ud[1:])
                flux = w_edge * ud_edge
                acc[1:-1] += (np.roll(flux, -1, axis=ad) - flux) / h
            else:  # both directions periodic
                uc_edge = 0.5 * (uc + np.roll(uc, 1, axis=ad))
                ud_edge = 0.5 * (ud + np.roll(ud, 1, axis=ac))
                flux = uc_edge * ud_edge
                acc += (np.roll(flux, -1, axis=ad) - flux) / h
        out.append(acc)
    return tuple(out)


def explicit_increment(grid: Grid, velocity: tuple[np.ndarray, ...],
                       force: tuple[np.ndarray, ...] | None, rho: float, dt: float,
                       with_advection: bool) -> list[np.ndarray]:
    """The explicit part of a step, ``dt (f / rho - div(u u))`` per component (m/s)."""
    out = [np.zeros(u.shape) for u in velocity]
    if force is not None:
        for s, f in zip(out, force, strict=True):
            s += (dt / rho) * f
    if with_advection:
        for s, a in zip(out, advection(grid, velocity), strict=True):
            s -= dt * a
    return out
