"""The result file: one CF-style netCDF dataset per run (schema in docs/results.md).

The loop never sees netCDF: the dataset is the grid's coordinates, the network's table, and
every observer's ``contribution``, with the run's attributes.  Files are written to a temporary
name in the same folder and renamed, so a reader sees either the complete file or none.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import xarray as xr

from framework.simulation import Simulation


def network_table(sim: Simulation) -> xr.Dataset:
    """The particles, links and anchors of a run with bodies (empty without)."""
    net = sim.network
    if net is None:
        return xr.Dataset()
    coords = {"particle": ("particle", np.arange(net.n_particles)),
              "axis": ("axis", list(sim.grid.axis_names)),
              "link": ("link", np.arange(net.n_all_links))}
    data = {
        "particle_body": ("particle", net.body.astype(np.int32),
                          {"long_name": "body index of each particle",
                           "flag_values": np.arange(len(net.body_names)),
                           "flag_meanings": " ".join(net.body_names)}),
        "link_start": ("link", net.link_i, {"long_name": "particle index at the start of "
                                                         "each link"}),
        "link_end": ("link", net.link_j, {"long_name": "particle index at the end of each "
                                                       "link; n_particles + k for anchor k"}),
        "link_initial_rest": ("link", sim.state.links.initial_rest,
                              {"units": "m", "long_name": "initial rest length"}),
        "link_intact_final": ("link", sim.state.links.alive.astype(np.int8),
                              {"long_name": "1 if the link is intact at the end"}),
        "anchor_position": (("anchor", "axis"), net.anchors,
                            {"units": "m", "long_name": "fixed anchor points"}),
        "initial_position": (("particle", "axis"), net.points[: net.n_particles],
                             {"units": "m", "long_name": "particle positions at t = 0"}),
    }
    return xr.Dataset(data, coords=coords)


def to_dataset(sim: Simulation, attrs: dict) -> xr.Dataset:
    """Assemble the result dataset of a finished (or interrupted) run."""
    grid = sim.grid
    coords = {axis: (axis, grid.coordinates(d, 0.5), {"units": "m",
                                                       "long_name": f"{axis} of cell centres"})
              for d, axis in enumerate(grid.axis_names)}
    parts = [xr.Dataset(coords=coords), network_table(sim)]
    parts += [observer.contribution(sim) for observer in sim.observers]
    ds = xr.merge(parts, compat="no_conflicts", join="exact", combine_attrs="override")
    ds.attrs.update({"Conventions": "CF-1.12",
                     "title": f"biofilm-ib run of scene '{sim.spec.scene}'"})
    for observer in sim.observers:
        ds.attrs.update(observer.attributes(sim))
    ds.attrs.update(attrs)
    return ds


def write_atomic(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``ds`` to ``path`` through a temporary file and an atomic rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    try:
        # every array of more than one dimension (the snapshots, the link table) is compressed
        encoding = {name: {"zlib": True, "complevel": 4, "shuffle": True}
                    for name, var in ds.variables.items()
                    if var.ndim >= 2 and var.dtype.kind in "biuf"}
        ds.to_netcdf(tmp, engine="netcdf4", encoding=encoding)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
