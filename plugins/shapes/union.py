"""``union``: one body made of several shapes, ``parts: {name: {kind: ..., ...}, ...}``."""

from __future__ import annotations

from typing import Annotated

import numpy as np

from biofilm_ib.plugin import BuildContext, Doc, hookimpl


class Union:
    """One body made of several shapes (``parts``): a point is inside when any part holds it."""

    def __init__(self, context: BuildContext,
                 parts: Annotated[dict, Doc("", "the shapes by name: {NAME: {kind: SHAPE, "
                                                "...}}")]):
        if not parts:
            raise ValueError("union needs at least one part")
        self.parts = [context.make("shape", dict(spec), f"{context.where}.parts.{name}")
                      for name, spec in parts.items()]

    def contains(self, points: np.ndarray) -> np.ndarray:
        mask = np.zeros(points.shape[0], dtype=bool)
        for part in self.parts:
            mask |= part.contains(points)
        return mask

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lows, highs = zip(*(p.bounds() for p in self.parts), strict=True)
        return np.min(lows, axis=0), np.max(highs, axis=0)


@hookimpl
def biofilm_ib_shapes():
    return {"union": Union}
