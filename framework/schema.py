"""Typed structured configs (Hydra/OmegaConf dataclasses) for everything the core reads.

A composed config is merged onto ``RunSchema`` before anything runs: an unknown key or a value
of the wrong type fails there, naming the key.  Plugin groups (solver, kernel, spring,
breakage, and each body's shape) are typed by the implementation's own constructor signature
(``plugin_schema``), so a plugin declares its parameters exactly once, in code.
"""

from __future__ import annotations

import dataclasses
import inspect
import types
import typing
from dataclasses import dataclass, field
from typing import Any, Optional  # noqa: UP035 - OmegaConf needs typing generics

from omegaconf import MISSING


@dataclass
class OutputSchema:
    snapshot_interval: float = 0.0  # s of simulated time between snapshots; 0: none
    metrics_interval: float = 0.0  # s between time-series samples; 0: about 200 per run
    checkpoint_interval: float = 0.0  # s of simulated time between checkpoints; 0: none
    checkpoint_wall_interval: float = 600.0  # s of wall-clock time between checkpoints
    figure: bool = True
    progress: bool = True


@dataclass
class DomainSchema:
    kind: str = "channel"  # channel | box
    Lx: float = MISSING  # m
    Ly: float | None = None  # m; given for 3D
    H: float = MISSING  # m
    Nx: int = MISSING
    Ny: int | None = None
    Nz: int = MISSING


@dataclass
class FluidSchema:
    rho: float = 998.3  # kg/m^3
    nu: float = 1.004e-6  # m^2/s
    advection: bool = True


@dataclass
class LidSchema:
    U: float | None = None  # m/s, constant
    times: list[float] | None = None  # s, piecewise constant schedule
    values: list[float] | None = None  # m/s


@dataclass
class NetworkSchema:
    d0: float = MISSING  # m, lattice spacing
    perturbation: float = 0.8  # std of the uniform perturbation, in d0
    cutoff: float = 1.8  # link pairs closer than cutoff * d0
    lattice: str = "hexagonal"


@dataclass
class BodySchema:
    attached: bool = False
    shape: dict[str, Any] = field(default_factory=dict)


@dataclass
class SceneSchema:
    name: str = "scene"
    domain: DomainSchema = field(default_factory=DomainSchema)
    fluid: FluidSchema = field(default_factory=FluidSchema)
    lid: LidSchema = field(default_factory=LidSchema)
    initial_flow: str = "rest"  # rest | couette
    network: NetworkSchema | None = None
    bodies: dict[str, BodySchema] = field(default_factory=dict)


@dataclass
class RunSchema:
    duration: float = MISSING  # s
    dt: float = MISSING  # s
    seed: int = 0
    resume: bool = False
    output: OutputSchema = field(default_factory=OutputSchema)
    solver: dict[str, Any] = field(default_factory=dict)
    kernel: dict[str, Any] = field(default_factory=dict)
    spring: dict[str, Any] = field(default_factory=dict)
    breakage: dict[str, Any] = field(default_factory=dict)
    scene: SceneSchema = field(default_factory=SceneSchema)


#: leading constructor arguments the framework supplies, per family (not user parameters)
CONTEXT_ARGUMENTS = {"solver": 3, "spring": 2, "breakage": 0, "shape": 1}


def _omegaconf_type(annotation: Any) -> Any:
    """An OmegaConf-friendly version of a constructor annotation."""
    if annotation is inspect.Parameter.empty:
        return Any
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin in (typing.Union, types.UnionType):
        rest = [a for a in args if a is not type(None)]
        inner = _omegaconf_type(rest[0]) if len(rest) == 1 else Any
        return Optional[inner] if type(None) in args else inner  # noqa: UP045 (inner may be Any)
    if origin is list or annotation is list:
        return list[_omegaconf_type(args[0]) if args else Any]
    if origin is dict or annotation is dict:
        return dict[str, Any]
    if annotation in (int, float, bool, str):
        return annotation
    return Any


def plugin_schema(family: str, name: str, implementation: Any, name_key: str = "name") -> type:
    """A dataclass typing the parameters of one implementation, from its constructor.

    ``name_key`` is the key that chose the implementation (``kind`` for shapes).
    """
    fields: list[tuple] = [(name_key, str, field(default=name))]
    if family in CONTEXT_ARGUMENTS:
        signature = inspect.signature(implementation, eval_str=True)
        params = list(signature.parameters.values())[CONTEXT_ARGUMENTS[family]:]
        for p in params:
            if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
                continue
            default = MISSING if p.default is inspect.Parameter.empty else p.default
            typ = _omegaconf_type(p.annotation)
            if isinstance(default, (list, dict)):
                fields.append((p.name, typ, field(default_factory=lambda d=default: d)))
            else:
                fields.append((p.name, typ, field(default=default)))
    return dataclasses.make_dataclass(f"{family}_{name}_params", fields)
