"""``disk``: a disk in 2D, a ball (sphere) in 3D, ``|x - center| <= radius``."""

from __future__ import annotations

from typing import Annotated

import numpy as np

from biofilm_ib.plugin import BuildContext, Doc, hookimpl


class Disk:
    """A disk (2D) or ball (3D, also registered as ``sphere``): ``|x - center| <= radius`` (m)."""

    def __init__(self, context: BuildContext,
                 center: Annotated[list[float], Doc("m", "centre, one number per axis")],
                 radius: Annotated[float, Doc("m", "radius")]):
        dim = context.dim
        self.center = np.asarray(center, dtype=float)
        self.radius = float(radius)
        if self.center.shape != (dim,):
            raise ValueError(f"disk center needs {dim} coordinates, got {list(center)}")
        if not self.radius > 0:
            raise ValueError(f"disk radius must be positive, got {radius}")

    def contains(self, points: np.ndarray) -> np.ndarray:
        return np.sum((points - self.center) ** 2, axis=1) <= self.radius**2

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.center - self.radius, self.center + self.radius


@hookimpl
def biofilm_ib_shapes():
    return {"disk": Disk, "sphere": Disk}
