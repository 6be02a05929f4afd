"""Checkpoints: everything a run needs to continue exactly where it was.

One ``checkpoint.npz`` per run folder holds the ``State`` (``framework.state``: time, step,
velocity, positions, link table with the laws' memory, the solver's memory, the random
generator), the state of every observer, the config it belongs to and the run's bookkeeping
(wall seconds so far, how many times it was resumed).  Both are stored through
``framework.state.encode`` without naming a field: a new law's memory or a new observer's record
is carried without a change here.  The file is written to a temporary name, flushed and renamed,
so a kill at any moment leaves the previous complete checkpoint or none.  Nothing derived is
stored: the spreading weights and force evaluations are functions of the positions and are
rebuilt identically.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from framework.errors import ConfigError
from framework.state import decode, encode

if TYPE_CHECKING:
    from framework.observers import RunContext
    from framework.simulation import Simulation

CHECKPOINT_NAME = "checkpoint.npz"
DESCRIPTION = "__description__"


def save(path: str | os.PathLike, sim: Simulation, run: RunContext) -> Path:
    """Write a checkpoint of ``sim`` and its observers atomically."""
    tree = {"state": sim.state,
            "observers": {observer.name: observer.state() for observer in sim.observers},
            "config": run.config_text, "wall_seconds": run.wall_seconds(),
            "resumes": run.resumes}
    description, arrays = encode(tree)
    arrays[DESCRIPTION] = np.frombuffer(json.dumps(description).encode(), dtype=np.uint8)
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


def restore(path: str | os.PathLike, sim: Simulation, config_text: str) -> dict:
    """Put a freshly built ``sim`` and its observers into the checkpointed state; returns the
    bookkeeping (``wall_seconds``, ``resumes``)."""
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    description = json.loads(arrays.pop(DESCRIPTION).tobytes().decode())
    tree = decode(description, arrays)
    if tree["config"] != config_text:
        raise ConfigError(f"resume=true: the checkpoint {path} belongs to a different config; "
                          f"resume with the overrides of the original run")
    sim.state = tree["state"]
    for observer in sim.observers:
        if observer.name in tree["observers"]:
            observer.restore(tree["observers"][observer.name])
    return {"wall_seconds": float(tree["wall_seconds"]), "resumes": int(tree["resumes"])}
