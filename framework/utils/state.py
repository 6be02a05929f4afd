"""The State: one record of everything that evolves in a run, and its lossless encoding.

``State`` holds the time and step count, the MAC velocity, the particle positions, the link
table (intact flags, rest lengths, the initial rest lengths, and the per-link memory each spring
law declares), the fluid solver's memory (for a solver that keeps any, e.g. the pressure of an
incremental projection) and the random generator.  What does not evolve (the grid, the network's
topology, the anchors) lives elsewhere.

``encode`` turns a State, or any tree of dataclasses, dicts, lists, tuples, arrays, scalars and
random generators, into a JSON-able description plus a flat mapping of arrays; ``decode`` turns
them back into the same tree, bit for bit.  Checkpoints are written this way, so they store a
State (and each observer's state) without naming its fields.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from biofilm_ib.utils import moved


@dataclass
class LinkTable:
    """The evolving link table, one entry per link (anchor links included).

    ``alive``: intact (a broken link never comes back); ``rest``: current rest length (m; it
    evolves for laws whose rest length relaxes); ``initial_rest``: the rest length at t = 0;
    ``memory``: per-link arrays declared by the spring laws (``initial_memory``), by name.
    """

    alive: np.ndarray
    rest: np.ndarray
    initial_rest: np.ndarray
    memory: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass
class Followed:
    """The step ``dt: auto`` takes where it follows the particles (Stokes flow, an integrator
    stable in the links: ``biofilm_ib.step.timestep.followed``): its size (s), and the
    particles' velocity over the last step (m/s, ``n_particles x dim``), from which the next
    step's size is chosen, and its change from the step before (m/s; ``None`` at a piece's first
    step and in checkpoints written before it was kept)."""

    dt: float
    velocity: np.ndarray
    increment: np.ndarray | None = None


@dataclass
class State:
    """Everything that evolves.  ``positions`` and ``links`` are ``None`` without bodies.

    ``solver`` and ``integrator`` hold what the fluid solver and the time integrator carry from
    one step to the next (empty for those that carry nothing).
    ``clock`` is the (time, step) of the last step shortened to land on an output time (or of
    the start): the time is ``clock[0] + (step - clock[1]) dt``, so that full steps give
    times that are exact multiples of ``dt`` from there, whatever observers a run has.
    ``followed`` is the step a run whose ``dt: auto`` follows the particles takes next (None
    before its first step, and where the step is the schedule's).
    """

    t: float
    step: int
    velocity: tuple[np.ndarray, ...]
    positions: np.ndarray | None
    links: LinkTable | None
    solver: dict[str, np.ndarray]
    rng: np.random.Generator
    integrator: dict[str, np.ndarray] = field(default_factory=dict)
    clock: tuple[float, int] = (0.0, 0)
    followed: Followed | None = None

    def put_back(self, saved: State) -> None:
        """Every field as in ``saved`` (a copy of this State taken earlier): a step that did
        not end leaves nothing behind."""
        for f in dataclasses.fields(self):
            setattr(self, f.name, getattr(saved, f.name))


def encode(tree: Any) -> tuple[Any, dict[str, np.ndarray]]:
    """``(description, arrays)``: a JSON-able description of ``tree`` and its arrays by path."""
    arrays: dict[str, np.ndarray] = {}

    def walk(node: Any, path: str) -> Any:
        if isinstance(node, np.ndarray):
            arrays[path] = node
            return {"array": path}
        if isinstance(node, np.random.Generator):
            return {"generator": type(node.bit_generator).__name__,
                    "state": node.bit_generator.state}
        if dataclasses.is_dataclass(node) and not isinstance(node, type):
            return {"dataclass": f"{type(node).__module__}:{type(node).__qualname__}",
                    "fields": {f.name: walk(getattr(node, f.name), f"{path}.{f.name}")
                               for f in dataclasses.fields(node)}}
        if isinstance(node, dict):
            return {"dict": {str(k): walk(v, f"{path}.{k}") for k, v in node.items()}}
        if isinstance(node, list) and all(v is None or type(v) in (bool, int, float, str)
                                          for v in node):
            return {"values": node}  # a plain list of numbers or strings, kept compact
        if isinstance(node, (list, tuple)):
            return {"tuple" if isinstance(node, tuple) else "list":
                    [walk(v, f"{path}[{i}]") for i, v in enumerate(node)]}
        if isinstance(node, np.generic):
            return {"value": node.item()}
        if node is None or isinstance(node, (bool, int, float, str)):
            return {"value": node}
        raise TypeError(f"cannot encode {type(node).__name__} at {path or 'the root'}")

    return walk(tree, ""), arrays


def decode(description: Any, arrays: dict[str, np.ndarray]) -> Any:
    """The tree ``encode`` described, rebuilt from its arrays."""
    if "array" in description:
        return arrays[description["array"]]
    if "generator" in description:
        bit_generator = getattr(np.random, description["generator"])()
        bit_generator.state = description["state"]
        return np.random.Generator(bit_generator)
    if "dataclass" in description:
        import importlib

        module, name = description["dataclass"].split(":")
        cls = getattr(importlib.import_module(moved.now(module)), name)
        if not dataclasses.is_dataclass(cls):  # a checkpoint only ever names dataclasses
            raise TypeError(f"{description['dataclass']} is not a dataclass")
        return cls(**{k: decode(v, arrays) for k, v in description["fields"].items()})
    if "dict" in description:
        return {k: decode(v, arrays) for k, v in description["dict"].items()}
    if "tuple" in description:
        return tuple(decode(v, arrays) for v in description["tuple"])
    if "list" in description:
        return [decode(v, arrays) for v in description["list"]]
    if "values" in description:
        return list(description["values"])
    return description["value"]
