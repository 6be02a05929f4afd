"""Checkpoints: everything a run needs to continue exactly where it was.

One ``checkpoint.npz`` per run folder holds the fluid velocity, the force field spread at the
current positions (the next fluid step uses it), the particles, the link table (rest lengths
and intact flags), the spring law's memory of the previous link lengths, the RNG state, the
time and step count, and the observers' record so far, with the config it belongs to.  It is
written to a temporary name and renamed, so a kill at any moment leaves the previous complete
checkpoint or none.  The spreading weights are not stored: they are a function of the
positions and are rebuilt identically.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from framework.errors import ConfigError
from framework.ib import SpreadingOperator
from framework.simulation import Record, Simulation

CHECKPOINT_NAME = "checkpoint.npz"


def save(sim: Simulation, record: Record, path: str | os.PathLike, config: str,
         wall_seconds: float, resumes: int) -> Path:
    """Write a checkpoint of ``sim`` and ``record`` atomically."""
    arrays: dict[str, np.ndarray] = {}
    for c, u in enumerate(sim.velocity):
        arrays[f"velocity_{c}"] = u
    if sim.force is not None:
        for c, f in enumerate(sim.force):
            arrays[f"force_{c}"] = f
    net = sim.network
    if net is not None:
        arrays.update(points=net.points, rest=net.rest, alive=net.alive,
                      anchor_force=sim.anchor_force)
        if sim.previous_length is not None:
            arrays["previous_length"] = sim.previous_length
    for name, frames in record.snapshots.items():
        arrays[f"snapshot_{name}"] = np.stack(frames)
    meta = {
        "config": config, "t": sim.t, "step_count": sim.step_count,
        "wall_seconds": wall_seconds, "resumes": resumes,
        "rng": sim.rng.bit_generator.state if net is not None else None,
        "time": record.time, "series": record.series, "snapshot_time": record.snapshot_time,
        "snapshot_names": list(record.snapshots),
    }
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.npz")
    try:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def restore(sim: Simulation, path: str | os.PathLike, config: str) -> tuple[Record, dict]:
    """Put a freshly built ``sim`` into the checkpointed state; return the record and meta."""
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(arrays.pop("meta").tobytes().decode())
    if meta["config"] != config:
        raise ConfigError(f"resume=true: the checkpoint {path} belongs to a different config; "
                          f"resume with the overrides of the original run")
    sim.t = float(meta["t"])
    sim.step_count = int(meta["step_count"])
    sim.velocity = tuple(arrays[f"velocity_{c}"] for c in range(sim.grid.dim))
    if "force_0" in arrays:
        sim.force = tuple(arrays[f"force_{c}"] for c in range(sim.grid.dim))
    net = sim.network
    if net is not None:
        net.points[...] = arrays["points"]
        net.rest[...] = arrays["rest"]
        net.alive[...] = arrays["alive"]
        sim.anchor_force = arrays["anchor_force"]
        sim.previous_length = arrays.get("previous_length")
        sim.rng.bit_generator.state = meta["rng"]
        sim.operator = SpreadingOperator(sim.grid, sim.kernel, net.positions)
    record = Record(time=meta["time"], series=meta["series"],
                    snapshot_time=meta["snapshot_time"],
                    snapshots={name: list(arrays[f"snapshot_{name}"])
                               for name in meta["snapshot_names"]})
    return record, meta
