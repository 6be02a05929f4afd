"""``rectangle``: an axis-aligned box, ``lower <= x <= upper`` per coordinate (2D or 3D)."""

from __future__ import annotations

from typing import Annotated

import numpy as np

from biofilm_ib.plugin import BuildContext, Doc, hookimpl


class Rectangle:
    """An axis-aligned box, ``lower <= x <= upper`` per coordinate (m; 2D or 3D)."""

    def __init__(self, context: BuildContext,
                 lower: Annotated[list[float], Doc("m", "lower corner, one number per axis")],
                 upper: Annotated[list[float], Doc("m", "upper corner")]):
        dim = context.dim
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        if self.lower.shape != (dim,) or self.upper.shape != (dim,):
            raise ValueError(f"rectangle lower/upper need {dim} coordinates each, got "
                             f"{list(lower)} and {list(upper)}")
        if np.any(self.upper <= self.lower):
            raise ValueError(f"rectangle upper {list(upper)} must exceed lower {list(lower)}")

    def contains(self, points: np.ndarray) -> np.ndarray:
        return np.all((points >= self.lower) & (points <= self.upper), axis=1)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.lower, self.upper


@hookimpl
def biofilm_ib_shapes():
    return {"rectangle": Rectangle}
