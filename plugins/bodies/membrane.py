"""``membrane``: a closed elastic curve in 2D, the classical IB test body (Peskin 2002, sec. 2).

Points are placed along an ellipse (a circle when both semi-axes are equal), ``center`` and
``semi_axes = [a_x, a_z]`` in m, equally spaced in arc length at about ``spacing`` grid cells
apart (the classical choice is half a cell), and each is linked to its two neighbours.  The
links' rest length is ``rest_length`` (m): 0 gives the zero-rest-length membrane of the IB
literature, whose tension pulls it toward a circle of the same area; ``None`` the initial point
spacing (a stress-free start).

The links' law is the scene's spring law with the body's point spacing ``ds`` as its ``d0``:
with ``spring=hookean spring.k=K`` (and ``spring.G=null``) in 2D the link stiffness is
``kappa = K / ds``, i.e. a membrane of stiffness ``K`` per unit length (force per unit length
``K d^2X/ds^2``), as in IBAMR's ``examples/IB/explicit/ex0``.  Never attached to the floor.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np

from biofilm_ib.plugin import (
    BodyPiece,
    BuildContext,
    ConfigError,
    Doc,
    NetworkParams,
    distances,
    hookimpl,
)

#: samples of the curve per point, for placing the points equally in arc length
OVERSAMPLING = 64


class Membrane:
    """Ordered points on a closed curve: ``closed_curve`` tells observers so."""

    closed_curve = True
    attached = False

    def __init__(self, context: BuildContext,
                 center: Annotated[list[float], Doc("m", "centre (x, z)")],
                 semi_axes: Annotated[list[float], Doc("m", "semi-axes along x and z")],
                 spacing: Annotated[float, Doc("1", "point spacing in grid cells")] = 0.5,
                 rest_length: Annotated[float | None, Doc("m", "links' rest length (null: the "
                                                              "initial spacing)")] = 0.0):
        where = context.where
        if context.dim != 2:
            raise ConfigError(f"{where}: a membrane is a curve in 2D; this scene is 3D")
        self.name = context.name
        self.center = np.asarray(center, dtype=float)
        self.semi_axes = np.asarray(semi_axes, dtype=float)
        if self.center.shape != (2,) or self.semi_axes.shape != (2,):
            raise ConfigError(f"{where}: center and semi_axes need 2 numbers each (x, z), got "
                              f"{list(center)} and {list(semi_axes)}")
        if not np.all(self.semi_axes > 0):
            raise ConfigError(f"{where}.semi_axes={list(semi_axes)}: must be positive")
        if not spacing > 0:
            raise ConfigError(f"{where}.spacing={spacing}: must be positive (grid cells)")
        if rest_length is not None and rest_length < 0:
            raise ConfigError(f"{where}.rest_length={rest_length}: must be >= 0 (m) or null")
        grid = context.grid
        for d, (axis, length) in enumerate(zip(grid.axis_names, grid.lengths, strict=True)):
            lo, hi = self.center[d] - self.semi_axes[d], self.center[d] + self.semi_axes[d]
            if grid.periodic[d]:
                if hi - lo >= length:
                    raise ConfigError(f"{where}: spans {hi - lo:.6g} m along {axis}, the whole "
                                      f"periodic length {length:.6g} m")
            elif lo < 0 or hi > length - 0.5 * context.kernel_support * grid.h:
                raise ConfigError(f"{where}: reaches {axis} = {lo:.6g} .. {hi:.6g} m; it must "
                                  f"stay inside the channel, the kernel's half-width clear of "
                                  f"the ceiling")
        self.rest_length = rest_length
        self.points = self._curve(spacing * grid.h)
        n = self.points.shape[0]
        if n < 3:
            raise ConfigError(f"{where}: {n} points; make spacing smaller or the curve larger")
        ring = np.column_stack([np.arange(n), np.roll(np.arange(n), -1)])
        self.links = ring
        self.spacing = float(distances(self.points[ring[:, 0]], self.points[ring[:, 1]],
                                       grid).mean())
        self.network = NetworkParams(d0=self.spacing, perturbation=0.0, cutoff=1.0,
                                     lattice="curve")
        self.grid = grid

    def _curve(self, ds: float) -> np.ndarray:
        """Points equally spaced in arc length, about ``ds`` apart."""
        a, b = self.semi_axes
        theta = np.linspace(0.0, 2.0 * np.pi, OVERSAMPLING * 4096 + 1)
        xy = np.column_stack([a * np.cos(theta), b * np.sin(theta)])
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
        n = max(3, int(np.ceil(arc[-1] / ds)))
        at = np.interp(np.arange(n) * arc[-1] / n, arc, theta)
        return self.center + np.column_stack([a * np.cos(at), b * np.sin(at)])

    def materialise(self, rng: np.random.Generator) -> BodyPiece:
        grid, pts, links = self.grid, self.points, self.links
        initial = distances(pts[links[:, 0]], pts[links[:, 1]], grid)
        rest = initial if self.rest_length is None else np.full(initial.size, self.rest_length)
        return BodyPiece(points=pts.copy(), links=links, rest=rest,
                         anchors=np.zeros((0, 2)), anchor_links=np.zeros((0, 2), dtype=np.int64),
                         anchor_rest=np.zeros(0))


@hookimpl
def biofilm_ib_bodies():
    return {"membrane": Membrane}
