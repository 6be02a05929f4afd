"""The particle network: lattice fill of shapes, perturbation, links, anchors, link forces.

A body's shape is filled with a hexagonal lattice of spacing ``d0`` (triangular in 2D, FCC in
3D), each node is shifted by a uniform random perturbation of standard deviation
``perturbation * d0`` per coordinate (Alpkvist & Klapper: 0.8), and every pair of particles of
the same body closer than ``cutoff * d0`` is linked, with rest length equal to the initial
distance (a stress-free start).  A body is the largest connected piece of its network: the few
particles the perturbation cuts off from it (single ones, or a linked pair) are dropped.
Attached bodies also get links to fixed anchor points on the floor, spaced ``d0`` under the
body's footprint, by the same cutoff rule.

Link vectors use the minimum-image convention along periodic directions, so a body may straddle
the periodic seam.  Positions are kept unwrapped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from framework.grid import CHANNEL, Grid
from framework.protocols import Shape


@dataclass(frozen=True)
class NetworkParams:
    """Lattice spacing ``d0`` (m); ``perturbation`` and ``cutoff`` in units of ``d0``."""

    d0: float
    perturbation: float = 0.8
    cutoff: float = 1.7
    lattice: str = "hexagonal"


@dataclass(frozen=True)
class Body:
    name: str
    shape: Shape
    attached: bool


@dataclass
class Network:
    """Particles, fixed anchors and the link table.

    ``points`` stacks the ``n_particles`` movable particles and then the fixed anchors; a link
    ``(link_i[l], link_j[l])`` joins particle ``link_i`` to point ``link_j`` (an anchor when
    ``link_j >= n_particles``).  ``rest`` may evolve (viscoelastic laws); ``initial_rest`` does
    not.  ``alive`` marks intact links.
    """

    points: np.ndarray
    n_particles: int
    body: np.ndarray
    body_names: list[str]
    link_i: np.ndarray
    link_j: np.ndarray
    rest: np.ndarray
    initial_rest: np.ndarray
    alive: np.ndarray
    d0: float
    attached_bodies: list[str] = field(default_factory=list)

    @property
    def positions(self) -> np.ndarray:
        """Movable particle positions (a view), shape (n_particles, dim)."""
        return self.points[: self.n_particles]

    @property
    def anchor_links(self) -> np.ndarray:
        return self.link_j >= self.n_particles

    @property
    def n_links(self) -> int:
        return int(np.count_nonzero(~self.anchor_links))

    @property
    def n_anchor_links(self) -> int:
        return int(np.count_nonzero(self.anchor_links))


def make_shape(spec: dict, dim: int) -> Shape:
    """Build a shape from its config ``{kind: name, ...params}`` through the registry."""
    from framework.registry import get

    spec = dict(spec)
    kind = spec.pop("kind", None)
    if kind is None:
        raise ValueError("a shape needs 'kind' (e.g. rectangle, disk, union)")
    return get("shape", kind)(dim, **spec)


def lattice_nodes(lattice: str, lower: np.ndarray, upper: np.ndarray, d0: float) -> np.ndarray:
    """Nodes of a hexagonal lattice (nearest-neighbour distance ``d0``) covering a box.

    2D: triangular lattice, rows ``sqrt(3)/2 d0`` apart starting half a row above ``z = 0``.
    3D: face-centred cubic, cube edge ``sqrt(2) d0``, the origin shifted by a quarter edge.
    The lattice is fixed in space, so bodies and unions of shapes share it.
    """
    if lattice != "hexagonal":
        raise ValueError(f"network.lattice must be 'hexagonal', got '{lattice}'")
    dim = lower.size
    if dim == 2:
        dz = np.sqrt(3.0) / 2.0 * d0
        rows = np.arange(np.floor(lower[1] / dz) - 1, np.ceil(upper[1] / dz) + 1)
        cols = np.arange(np.floor(lower[0] / d0) - 1, np.ceil(upper[0] / d0) + 1)
        jj, ii = np.meshgrid(rows, cols, indexing="ij")
        x = (ii + 0.5 * (jj % 2)) * d0
        z = (jj + 0.5) * dz
        return np.column_stack([x.ravel(), z.ravel()])
    a = np.sqrt(2.0) * d0
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]]) + 0.25
    ranges = [np.arange(np.floor(lo / a) - 1, np.ceil(hi / a) + 1) for lo, hi in
              zip(lower, upper, strict=True)]
    cells = np.stack(np.meshgrid(*ranges, indexing="ij"), axis=-1).reshape(-1, 1, 3)
    return ((cells + basis[None]) * a).reshape(-1, 3)


def minimum_image(vectors: np.ndarray, grid: Grid) -> np.ndarray:
    """Wrap difference vectors (n, dim) into the nearest periodic image, in place."""
    for d, (periodic, length) in enumerate(zip(grid.periodic, grid.lengths, strict=True)):
        if periodic:
            vectors[:, d] -= length * np.round(vectors[:, d] / length)
    return vectors


def _trees(point_sets: list[np.ndarray], radius: float, grid: Grid) -> list[cKDTree]:
    """k-d trees of point sets in one frame: periodic directions wrapped into [0, L), the
    others shifted by a common origin and padded so that nothing wraps there."""
    box = np.array([length if periodic else 4.0 * (length + radius)
                    for periodic, length in zip(grid.periodic, grid.lengths, strict=True)])
    periodic = np.array(grid.periodic)
    origin = np.min([p.min(axis=0) for p in point_sets], axis=0)
    trees = []
    for points in point_sets:
        wrapped = np.where(periodic, np.mod(points, box), points - origin)
        trees.append(cKDTree(np.minimum(wrapped, np.nextafter(box, 0.0)), boxsize=box))
    return trees


def _pairs_within(points: np.ndarray, radius: float, grid: Grid) -> np.ndarray:
    """All pairs (i < j) closer than ``radius`` (minimum image), as an (n, 2) array."""
    (tree,) = _trees([points], radius, grid)
    return tree.query_pairs(radius, output_type="ndarray")


def _cross_pairs(a: np.ndarray, b: np.ndarray, radius: float, grid: Grid) -> np.ndarray:
    """All pairs (i in a, j in b) closer than ``radius`` (minimum image), as an (n, 2) array."""
    tree_a, tree_b = _trees([a, b], radius, grid)
    found = tree_a.sparse_distance_matrix(tree_b, radius, output_type="ndarray")
    return np.column_stack([found["i"], found["j"]]).astype(np.int64)


def _perturb(nodes: np.ndarray, params: NetworkParams, grid: Grid,
             rng: np.random.Generator) -> np.ndarray:
    half_width = np.sqrt(3.0) * params.perturbation * params.d0  # uniform: std = a / sqrt(3)
    x = nodes + rng.uniform(-half_width, half_width, size=nodes.shape)
    if grid.kind == CHANNEL:  # reflect back into the fluid across floor and ceiling
        z, top = x[:, -1], grid.lengths[-1]
        z = np.abs(z)
        x[:, -1] = np.where(z > top, 2.0 * top - z, z)
    return x


def build_network(bodies: list[Body], params: NetworkParams, grid: Grid,
                  rng: np.random.Generator) -> Network:
    """Materialise bodies into particles, links and anchors (see the module docstring)."""
    d0, cutoff = params.d0, params.cutoff * params.d0
    particles, body_ids, links = [], [], []
    anchor_pts, anchor_links = [], []
    offset = 0
    for b, body in enumerate(bodies):
        lower, upper = body.shape.bounds()
        nodes = lattice_nodes(params.lattice, lower, upper, d0)
        nodes = nodes[body.shape.contains(nodes)]
        if nodes.shape[0] == 0:
            raise ValueError(f"body '{body.name}' yields no particles at d0 = {d0:g} m; make "
                             f"the shape larger than d0 or d0 smaller")
        x = _perturb(nodes, params, grid, rng)
        pairs = _pairs_within(x, cutoff, grid)
        graph = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])),
                              shape=(len(x), len(x)))
        _, labels = connected_components(graph, directed=False)
        keep = labels == np.argmax(np.bincount(labels))
        if not keep.all():  # pieces the perturbation cut off are no part of the body
            new_index = np.cumsum(keep) - 1
            x = x[keep]
            pairs = pairs[keep[pairs[:, 0]] & keep[pairs[:, 1]]]
            pairs = new_index[pairs]
        links.append(pairs + offset)
        if body.attached:
            near_floor = x[:, -1] < cutoff
            if not near_floor.any():
                raise ValueError(f"body '{body.name}' is attached but has no particle within "
                                 f"the cutoff {cutoff:g} m of the floor")
            foot_lo = x[near_floor, :-1].min(axis=0)
            foot_hi = x[near_floor, :-1].max(axis=0)
            axes = [np.arange(np.floor(lo / d0), np.ceil(hi / d0) + 1) * d0 + 0.5 * d0
                    for lo, hi in zip(foot_lo, foot_hi, strict=True)]
            floor_pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, grid.dim - 1)
            for d in range(grid.dim - 1):  # a footprint spanning a period: one anchor per site
                floor_pts[:, d] = np.mod(floor_pts[:, d], grid.lengths[d])
            floor_pts = np.unique(np.round(floor_pts / d0, 9), axis=0) * d0
            anchors = np.column_stack([floor_pts, np.zeros(len(floor_pts))])
            pa = _cross_pairs(x, anchors, cutoff, grid)
            anchor_links.append((pa[:, 0] + offset, pa[:, 1] + sum(len(a) for a in anchor_pts)))
            anchor_pts.append(anchors)
        particles.append(x)
        body_ids.append(np.full(x.shape[0], b))
        offset += x.shape[0]
    n_particles = offset
    points = np.vstack(particles + anchor_pts) if anchor_pts else np.vstack(particles)
    pp = np.vstack(links) if links else np.zeros((0, 2), dtype=np.int64)
    li, lj = [pp[:, 0]], [pp[:, 1]]
    for pi, ai in anchor_links:
        li.append(pi)
        lj.append(ai + n_particles)
    link_i = np.concatenate(li).astype(np.int64)
    link_j = np.concatenate(lj).astype(np.int64)
    vec = minimum_image(points[link_j] - points[link_i], grid)
    rest = np.sqrt(np.sum(vec * vec, axis=1))
    return Network(points=points, n_particles=n_particles, body=np.concatenate(body_ids),
                   body_names=[b.name for b in bodies], link_i=link_i, link_j=link_j,
                   rest=rest, initial_rest=rest.copy(), alive=np.ones(rest.size, dtype=bool),
                   d0=d0, attached_bodies=[b.name for b in bodies if b.attached])


def link_geometry(network: Network, grid: Grid, links: np.ndarray | slice = slice(None)
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-image link vectors from ``i`` to ``j`` and their lengths, for ``links``."""
    pts = network.points
    vec = minimum_image(pts[network.link_j[links]] - pts[network.link_i[links]], grid)
    return vec, np.sqrt(np.sum(vec * vec, axis=1))


def link_forces(network: Network, grid: Grid, links: np.ndarray, vec: np.ndarray,
                length: np.ndarray, tension: np.ndarray) -> np.ndarray:
    """Force on every point (n_points, dim) from link tensions (eq. 7, with its erratum).

    A stretched link (tension > 0) pulls particle ``i`` along ``+e`` towards ``j`` and ``j``
    along ``-e``: internal forces sum to zero.  Links shorter than ``1e-9 d0`` have no defined
    direction and exert no force.
    """
    safe = np.where(length > 1e-9 * network.d0, length, np.inf)
    f = vec * (tension / safe)[:, None]
    n_points, dim = network.points.shape
    out = np.empty((n_points, dim))
    i, j = network.link_i[links], network.link_j[links]
    for d in range(dim):
        out[:, d] = (np.bincount(i, weights=f[:, d], minlength=n_points)
                     - np.bincount(j, weights=f[:, d], minlength=n_points))
    return out
