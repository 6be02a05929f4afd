"""The two binary images the ``mushroom`` scene carves its colony from (silhouette carving).

Writes ``configs/shapes/mushroom_front.png`` (the colony seen along y: x across, z up) and
``configs/shapes/mushroom_side.png`` (seen along x: y across, z up), one pixel per micrometre,
black for the body.  The scene (``configs/scene/mushroom.yaml``) scales them to the box
x = 120..320 um, y = 60..240 um, z = 0..240 um.

The mushroom: a stem 60 um wide and 120 um tall, a cap of half-ellipses 200 um (x) by 170 um (y)
wide rising to 230 um, and a small cavity near the bottom of the stem, a hole of radius 14 um
in the front view, so a tunnel along y through the stem: where the paper's mushroom had few
springs and broke.

    .venv/bin/python studies/paper/make_mushroom_images.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

OUT = Path(__file__).resolve().parents[2] / "configs" / "shapes"
HEIGHT = 240  # um = pixels, z = 0 .. 240
STEM_HALF_WIDTH, STEM_TOP = 30, 120
CAP_BASE, CAP_HEIGHT = 100, 130
CAVITY_CENTRE, CAVITY_RADIUS = 25, 14


def view(width: int, cap_half_width: float, cavity: bool) -> np.ndarray:
    """True where the body is, rows from the top (z = HEIGHT) down to z = 0."""
    across = np.arange(width) + 0.5 - width / 2  # centred
    z = HEIGHT - (np.arange(HEIGHT) + 0.5)  # row 0 is the top
    a, h = np.meshgrid(across, z)
    stem = (np.abs(a) <= STEM_HALF_WIDTH) & (h <= STEM_TOP)
    cap = ((a / cap_half_width) ** 2 + ((h - CAP_BASE) / CAP_HEIGHT) ** 2 <= 1) & (h >= CAP_BASE)
    body = stem | cap
    if cavity:
        body &= a**2 + (h - CAVITY_CENTRE) ** 2 > CAVITY_RADIUS**2
    return body


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for name, width, cap, cavity in (("front", 200, 100.0, True), ("side", 180, 85.0, False)):
        path = OUT / f"mushroom_{name}.png"
        plt.imsave(path, np.where(view(width, cap, cavity), 0.0, 1.0), cmap="gray", vmin=0,
                   vmax=1)
        print(path)


if __name__ == "__main__":
    main()
