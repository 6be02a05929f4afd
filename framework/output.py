"""The result file: one CF-style netCDF dataset per run (schema in docs/results.md).

The loop never sees netCDF: it hands a ``Record`` here.  Files are written to a temporary name
in the same folder and renamed, so a reader sees either the complete file or none.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import xarray as xr

from framework.simulation import Record, Simulation

#: name -> (units, long_name) for the time series
SERIES_ATTRS = {
    "intact_links": ("1", "number of intact links, anchor links included"),
    "broken_links": ("1", "number of links broken so far, anchor links included"),
    "fragments": ("1", "connected components of the intact particle-particle link graph"),
    "detached_fraction": ("1", "fraction of particles with no path of intact links to an "
                               "anchor on the floor"),
    "kinetic_energy": ("J m-1", "fluid kinetic energy (per unit depth in 2D; J in 3D)"),
    "elastic_energy": ("J m-1", "elastic energy stored in intact links (per unit depth in 2D; "
                                "J in 3D)"),
    "max_speed": ("m s-1", "maximum flow speed at cell centres"),
    "max_divergence": ("s-1", "maximum absolute discrete divergence of the velocity"),
    "floor_shear_stress": ("Pa", "mean viscous shear stress of the fluid on the floor"),
    "ceiling_shear_stress": ("Pa", "mean viscous shear stress the moving ceiling exerts"),
    "anchor_force_x": ("N m-1", "streamwise force the anchor links exert on the floor (per unit "
                                "depth in 2D; N in 3D)"),
    "lid_velocity": ("m s-1", "ceiling velocity U(t)"),
}


def _per_depth_units(units: str, dim: int) -> str:
    if dim == 3:
        return {"J m-1": "J", "N m-1": "N"}.get(units, units)
    return units


def to_dataset(sim: Simulation, record: Record, attrs: dict) -> xr.Dataset:
    """Assemble the result dataset of a finished (or interrupted) run."""
    grid = sim.grid
    dim = grid.dim
    coords = {"time": ("time", np.asarray(record.time), {"units": "s", "long_name": "time"})}
    data_vars = {}
    for name, values in record.series.items():
        units, long_name = SERIES_ATTRS[name]
        dtype = np.int64 if name in ("intact_links", "broken_links", "fragments") else float
        data_vars[name] = ("time", np.asarray(values, dtype=dtype),
                           {"units": _per_depth_units(units, dim), "long_name": long_name})
    centre_dims = tuple(reversed(grid.axis_names))  # ("z", "x") or ("z", "y", "x")
    for d, axis in enumerate(grid.axis_names):
        coords[axis] = (axis, grid.coordinates(d, 0.5),
                        {"units": "m", "long_name": f"{axis} of cell centres"})
    if record.snapshot_time:
        coords["snapshot_time"] = ("snapshot_time", np.asarray(record.snapshot_time),
                                   {"units": "s", "long_name": "time of snapshot"})
        for axis in grid.axis_names:
            name = f"velocity_{axis}"
            data_vars[name] = (("snapshot_time",) + centre_dims,
                               np.stack(record.snapshots[name]),
                               {"units": "m s-1",
                                "long_name": f"{axis} velocity at cell centres"})
    net = sim.network
    if net is not None:
        coords["particle"] = ("particle", np.arange(net.n_particles))
        coords["axis"] = ("axis", list(grid.axis_names))
        coords["link"] = ("link", np.arange(net.link_i.size))
        data_vars["particle_body"] = ("particle", net.body.astype(np.int32),
                                      {"long_name": "body index of each particle",
                                       "flag_values": np.arange(len(net.body_names)),
                                       "flag_meanings": " ".join(net.body_names)})
        data_vars["link_start"] = ("link", net.link_i.astype(np.int64),
                                   {"long_name": "particle index at the start of each link"})
        data_vars["link_end"] = ("link", net.link_j.astype(np.int64),
                                 {"long_name": "particle index at the end of each link; "
                                               "n_particles + k for anchor k"})
        data_vars["link_initial_rest"] = ("link", net.initial_rest,
                                          {"units": "m", "long_name": "initial rest length"})
        data_vars["link_intact_final"] = ("link", net.alive.astype(np.int8),
                                          {"long_name": "1 if the link is intact at the end"})
        data_vars["anchor_position"] = (("anchor", "axis"), net.points[net.n_particles:],
                                        {"units": "m", "long_name": "fixed anchor points"})
        data_vars["initial_position"] = (("particle", "axis"), sim.initial_positions,
                                         {"units": "m", "long_name": "particle positions at "
                                                                     "t = 0"})
        if record.snapshot_time:
            data_vars["position"] = (("snapshot_time", "particle", "axis"),
                                     np.stack(record.snapshots["position"]),
                                     {"units": "m", "long_name": "particle positions "
                                      "(unwrapped along periodic directions)"})
            data_vars["link_intact"] = (("snapshot_time", "link"),
                                        np.stack(record.snapshots["link_intact"]),
                                        {"long_name": "1 if the link is intact"})
    ds = xr.Dataset(data_vars=data_vars, coords=coords)
    ds.attrs.update({"Conventions": "CF-1.12",
                     "title": f"biofilm-ib run of scene '{sim.spec.scene}'"})
    ds.attrs.update(attrs)
    return ds


def write_atomic(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``ds`` to ``path`` through a temporary file and an atomic rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    try:
        ds.to_netcdf(tmp, engine="netcdf4")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
