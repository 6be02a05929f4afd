"""``snapshots``: the flow and the particles every ``interval`` seconds of simulated time.

At t = 0, at every multiple of ``interval`` (landed on exactly) and at the end: the velocity
averaged to cell centres, the particle positions (unwrapped) and which links are intact.
``interval = 0`` (the default) takes none.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
import xarray as xr

from framework import metrics
from framework.doc import Doc
from framework.hookspecs import hookimpl
from framework.observers import EveryTime, Observer, RunContext
from framework.simulation import Simulation


class Snapshots(Observer):
    name = "snapshots"

    def __init__(self, run: RunContext,
                 interval: Annotated[float, Doc("s", "simulated time between snapshots (0: "
                                                     "none)")] = 0.0):
        if interval < 0:
            raise ValueError(f"interval={interval}: must be >= 0 (0: none)")
        self.schedule = EveryTime(interval) if interval > 0 else None
        self.time: list[float] = []
        self.frames: dict[str, list[np.ndarray]] = {}

    def start(self, sim: Simulation, resumed: bool) -> None:
        if self.schedule is not None and not resumed:
            self.observe(sim)

    def observe(self, sim: Simulation) -> None:
        state = sim.state
        self.time.append(state.t)
        names = tuple(f"velocity_{a}" for a in sim.grid.axis_names)
        for name, field in zip(names, metrics.centred_velocity(sim.grid, state.velocity),
                               strict=True):
            self.frames.setdefault(name, []).append(field.copy())
        if sim.network is not None:
            self.frames.setdefault("position", []).append(state.positions.copy())
            self.frames.setdefault("link_intact", []).append(state.links.alive.astype(np.int8))

    def contribution(self, sim: Simulation) -> xr.Dataset:
        if not self.time:
            return xr.Dataset()
        grid = sim.grid
        centre_dims = tuple(reversed(grid.axis_names))  # ("z", "x") or ("z", "y", "x")
        data = {}
        for axis in grid.axis_names:
            name = f"velocity_{axis}"
            data[name] = (("snapshot_time",) + centre_dims, np.stack(self.frames[name]),
                          {"units": "m s-1", "long_name": f"{axis} velocity at cell centres"})
        if "position" in self.frames:
            data["position"] = (("snapshot_time", "particle", "axis"),
                                np.stack(self.frames["position"]),
                                {"units": "m", "long_name": "particle positions (unwrapped "
                                                            "along periodic directions)"})
            data["link_intact"] = (("snapshot_time", "link"), np.stack(self.frames["link_intact"]),
                                   {"long_name": "1 if the link is intact"})
        coords = {"snapshot_time": ("snapshot_time", np.asarray(self.time),
                                    {"units": "s", "long_name": "time of snapshot"})}
        return xr.Dataset(data, coords=coords)

    def state(self) -> dict:
        return {"time": list(self.time),
                "frames": {k: np.stack(v) for k, v in self.frames.items()}}

    def restore(self, state: dict) -> None:
        self.time = list(state["time"])
        self.frames = {k: list(v) for k, v in state["frames"].items()}


@hookimpl
def biofilm_ib_observers():
    return {"snapshots": Snapshots}
