"""``silhouette``: a 3D body carved from two binary images, a front view and a side view.

The front image is the body seen along y (its columns are x, its rows z, the top row highest),
the side image the body seen along x (columns y, rows z).  Both are scaled to the box
``lower``..``upper`` (m): the front image's width spans x, the side image's width spans y, and
both heights span z.  A point is inside when both views say so (silhouette carving, as the
paper built its "mushroom").  Dark pixels are the body: a pixel whose grey level is below one
half (black on white, as drawn on paper).

Images are PNG files.  A relative path is looked up in the working folder first, then in the
configs shipped with biofilm-ib (``configs/shapes/``, where the mushroom's images are, made by
``studies/paper/make_mushroom_images.py``).  A missing, non-binary or empty image, two views that
share no height, and a box that does not fit are refused with one line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np

from biofilm_ib.plugin import BuildContext, ConfigError, Doc, hookimpl

#: grey levels a binary image may hold besides pure black and white (anti-aliasing is refused)
BINARY_TOLERANCE = 0.02


def find_image(name: str) -> Path:
    """An image path: as given (relative to the working folder), else in the shipped configs."""
    path = Path(name)
    if path.is_file():
        return path
    from biofilm_ib.plugin import CONFIG_DIR

    shipped = Path(CONFIG_DIR) / name
    if not path.is_absolute() and shipped.is_file():
        return shipped
    raise FileNotFoundError(f"image {name!r} not found (looked in {Path.cwd()} and "
                            f"{CONFIG_DIR})")


def read_binary(name: str, where: str) -> np.ndarray:
    """The image as a boolean mask, True for the body (dark pixels); row 0 is the top."""
    import matplotlib.image

    try:
        path = find_image(name)
        pixels = np.asarray(matplotlib.image.imread(path), dtype=float)
    except (FileNotFoundError, OSError, ValueError, SyntaxError) as exc:
        raise ConfigError(f"{where}={name!r}: cannot read the image ({exc})") from None
    if pixels.ndim == 3:  # RGB(A): the grey level of the colour channels
        pixels = pixels[..., :3].mean(axis=-1) if pixels.shape[-1] >= 3 else pixels[..., 0]
    grey = np.clip(pixels, 0.0, 1.0)
    between = (grey > BINARY_TOLERANCE) & (grey < 1.0 - BINARY_TOLERANCE)
    if between.any():
        raise ConfigError(f"{where}={name!r}: not a binary image ({np.count_nonzero(between)} "
                          f"of {grey.size} pixels are grey); use black for the body and white "
                          f"around it")
    mask = grey < 0.5
    if not mask.any():
        raise ConfigError(f"{where}={name!r}: the image is empty (no black pixel: black is "
                          f"the body)")
    return mask


class Silhouette:
    """A 3D body carved from two binary PNG views (front along y, side along x) scaled to the
    box ``lower``..``upper`` (m): a point is inside when both views are dark there.
    """

    def __init__(self, context: BuildContext,
                 front: Annotated[str, Doc("", "PNG of the body seen along y: columns x, rows "
                                               "z (black is the body)")],
                 side: Annotated[str, Doc("", "PNG of the body seen along x: columns y, rows "
                                              "z")],
                 lower: Annotated[list[float], Doc("m", "lower corner (x, y, z) of the box the "
                                                        "images span")],
                 upper: Annotated[list[float], Doc("m", "upper corner (x, y, z)")]):
        where = context.where
        if context.dim != 3:
            raise ConfigError(f"{where}: a silhouette is carved in 3D; this scene is 2D")
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        if self.lower.shape != (3,) or self.upper.shape != (3,) or np.any(
                self.upper <= self.lower):
            raise ConfigError(f"{where}: lower={list(lower)} and upper={list(upper)} must be "
                              f"(x, y, z) corners with upper > lower")
        self.front = read_binary(front, f"{where}.front")
        self.side = read_binary(side, f"{where}.side")
        self._tight = self._bounds()
        if self._tight is None:
            raise ConfigError(f"{where}: the front and side views share no height: the carving "
                              f"is empty")

    def _index(self, values: np.ndarray, lo: float, hi: float, n: int,
               flip: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Pixel index of coordinates along one image axis, and whether they fall inside."""
        u = (values - lo) / (hi - lo)
        inside = (u >= 0.0) & (u <= 1.0)
        i = np.clip((u * n).astype(np.int64), 0, n - 1)
        return (n - 1 - i if flip else i), inside

    def contains(self, points: np.ndarray) -> np.ndarray:
        x, y, z = points[:, 0], points[:, 1], points[:, 2]
        (lo_x, lo_y, lo_z), (hi_x, hi_y, hi_z) = self.lower, self.upper
        fx, in_x = self._index(x, lo_x, hi_x, self.front.shape[1])
        fz, in_z = self._index(z, lo_z, hi_z, self.front.shape[0], flip=True)
        sy, in_y = self._index(y, lo_y, hi_y, self.side.shape[1])
        sz, _ = self._index(z, lo_z, hi_z, self.side.shape[0], flip=True)
        return in_x & in_y & in_z & self.front[fz, fx] & self.side[sz, sy]

    def _bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The box of the carved body (where both views have black at the same height)."""
        (lo_x, lo_y, lo_z), (hi_x, hi_y, hi_z) = self.lower, self.upper
        nz = 512
        z = lo_z + (np.arange(nz) + 0.5) / nz * (hi_z - lo_z)
        fz, _ = self._index(z, lo_z, hi_z, self.front.shape[0], flip=True)
        sz, _ = self._index(z, lo_z, hi_z, self.side.shape[0], flip=True)
        rows = self.front[fz].any(axis=1) & self.side[sz].any(axis=1)
        if not rows.any():
            return None
        cols_x = self.front[fz[rows]].any(axis=0)
        cols_y = self.side[sz[rows]].any(axis=0)

        def span(cols: np.ndarray, lo: float, hi: float) -> tuple[float, float]:
            idx = np.flatnonzero(cols)
            width = (hi - lo) / cols.size
            return lo + idx[0] * width, lo + (idx[-1] + 1) * width

        (x0, x1), (y0, y1) = span(cols_x, lo_x, hi_x), span(cols_y, lo_y, hi_y)
        dz = (hi_z - lo_z) / nz
        z_rows = z[rows]
        return (np.array([x0, y0, z_rows.min() - dz / 2]),
                np.array([x1, y1, z_rows.max() + dz / 2]))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self._tight


@hookimpl
def biofilm_ib_shapes():
    return {"silhouette": Silhouette}
