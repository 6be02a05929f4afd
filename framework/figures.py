"""Figures of a run's state, after Figure 2 of Alpkvist & Klapper: flow speed, streamlines,
particles and intact links.  Plotting lives here, never in a solver."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from framework.metrics import centred_velocity  # noqa: E402
from framework.network import minimum_image  # noqa: E402

UM = 1e6  # plot lengths in micrometres


def flow_figure(sim, path: str | Path, title: str = "") -> Path:
    """Speed (colour), instantaneous streamlines and the network, in the x-z plane.

    In 3D the flow is shown in the plane of cell centres through the middle of the channel in
    y (the colour is the full speed there, the streamlines those of the in-plane velocity) and
    the particles and links are projected onto it.  ``sim`` is a
    ``framework.simulation.Simulation``; its current state is drawn.
    """
    grid, state, network = sim.grid, sim.state, sim.network
    centred = centred_velocity(grid, state.velocity)
    u, w = centred[0], centred[-1]
    where = ""
    if grid.dim == 3:
        mid = u.shape[1] // 2
        v = centred[1][:, mid, :]
        u, w = u[:, mid, :], w[:, mid, :]
        speed = np.sqrt(u * u + v * v + w * w)
        where = f"  (plane y = {grid.coordinates(1, 0.5)[mid] * UM:.4g} µm, particles projected)"
    else:
        speed = np.hypot(u, w)
    x = grid.coordinates(0, 0.5) * UM
    z = grid.coordinates(grid.dim - 1, 0.5) * UM
    lx, lz = grid.lengths[0] * UM, grid.lengths[-1] * UM
    fig, ax = plt.subplots(figsize=(10, 8.2 * lz / lx + 1.0), dpi=120, layout="constrained")
    mesh = ax.pcolormesh(x, z, speed, shading="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="flow speed (m/s)", fraction=0.03, pad=0.02)
    if np.any(speed > 0):
        ax.streamplot(x, z, u, w, color="white", linewidth=0.5, density=1.2, arrowsize=0.6)
    if network is not None:
        pts = sim.points(state.positions)
        alive = np.flatnonzero(state.links.alive)
        start = pts[network.link_i[alive]]
        vec = minimum_image(pts[network.link_j[alive]] - start, grid)
        start = start.copy()
        start[:, 0] = np.mod(start[:, 0], grid.lengths[0])
        segs = np.stack([start, start + vec], axis=1)[:, :, [0, -1]] * UM
        # a projected 3D network has ~10 links per particle in front of each other: fainter
        alpha = 0.7 if grid.dim == 2 else 0.25
        ax.add_collection(LineCollection(segs, colors="0.75", linewidths=0.25, alpha=alpha))
        p = state.positions
        ax.scatter(np.mod(p[:, 0], grid.lengths[0]) * UM, p[:, -1] * UM, s=3.0, c="tab:red",
                   linewidths=0)
        anchors = network.anchors
        if anchors.size:
            ax.scatter(anchors[:, 0] * UM, anchors[:, -1] * UM, s=6, marker="^", c="black")
    ax.set_xlim(0, lx)
    ax.set_ylim(0, lz)
    ax.set_aspect("equal")
    ax.set_xlabel("x (µm)")
    ax.set_ylabel("z (µm)")
    ax.set_title(f"{title}  t = {state.t:.4g} s{where}".strip())
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path
