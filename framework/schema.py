"""Typed structured configs (OmegaConf dataclasses) for everything the core reads.

A composed config is merged onto ``RunSchema`` before anything runs: an unknown key or a value
of the wrong type fails there, naming the key.  Plugin settings are typed by the
implementation's own constructor signature (``plugin_schema``): a plugin declares its settings
exactly once, in code, and the Hydra config node of every ``choice`` or ``many`` plugin is
generated from the same signature (``plugin_defaults``).

Defaults are declared once: the fluid and network defaults are those of ``FluidProperties`` and
``NetworkParams``; the top-level ``seed`` and ``resume`` in ``configs/config.yaml``; ``duration``
and ``dt`` in each scene.
"""

from __future__ import annotations

import dataclasses
import inspect
import types
import typing
from dataclasses import dataclass, field
from typing import Any, Optional  # noqa: UP035 - OmegaConf needs typing generics

from omegaconf import MISSING, OmegaConf

from framework.families import FAMILIES
from framework.network import NetworkParams
from framework.protocols import FluidProperties


def _schema_of(cls: type) -> type:
    """A mutable dataclass with the fields, types and defaults of the frozen ``cls``, for
    typing config nodes (OmegaConf makes frozen dataclasses read-only)."""
    hints = typing.get_type_hints(cls)
    fields = [(f.name, hints[f.name], field(default=MISSING if f.default is dataclasses.MISSING
                                             else f.default)) for f in dataclasses.fields(cls)]
    return dataclasses.make_dataclass(f"{cls.__name__}Schema", fields)


FluidSchema = _schema_of(FluidProperties)
NetworkSchema = _schema_of(NetworkParams)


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
class LidSchema:
    U: float | None = None  # m/s, constant
    times: list[float] | None = None  # s, piecewise constant schedule
    values: list[float] | None = None  # m/s


@dataclass
class SceneSchema:
    name: str = "scene"
    domain: DomainSchema = field(default_factory=DomainSchema)
    fluid: FluidSchema = field(default_factory=FluidSchema)
    lid: LidSchema = field(default_factory=LidSchema)
    initial_flow: str = "rest"  # rest | couette
    network: NetworkSchema | None = None  # defaults for every lattice body
    bodies: dict[str, Any] = field(default_factory=dict)  # typed per kind: plugin_schema


@dataclass
class RunSchema:
    duration: float = MISSING  # s
    dt: float = MISSING  # s
    seed: int = MISSING
    resume: bool = MISSING
    solver: dict[str, Any] = field(default_factory=dict)
    kernel: dict[str, Any] = field(default_factory=dict)
    spring: dict[str, Any] = field(default_factory=dict)
    breakage: dict[str, Any] = field(default_factory=dict)
    integrator: dict[str, Any] = field(default_factory=dict)
    observers: dict[str, Any] = field(default_factory=dict)
    scene: SceneSchema = field(default_factory=SceneSchema)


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


def settings_parameters(family: str, implementation: Any) -> list[inspect.Parameter]:
    """The constructor parameters a user sets: those after the family's context arguments."""
    signature = inspect.signature(implementation, eval_str=True)
    params = list(signature.parameters.values())[len(FAMILIES[family].context):]
    return [p for p in params if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


def plugin_schema(family: str, name: str, implementation: Any) -> type:
    """A dataclass typing the settings of one implementation, from its constructor."""
    key = FAMILIES[family].name_key
    fields: list[tuple] = [(key, str, field(default=name))]
    for p in settings_parameters(family, implementation):
        default = MISSING if p.default is inspect.Parameter.empty else p.default
        typ = _omegaconf_type(p.annotation)
        if isinstance(default, (list, dict)):
            fields.append((p.name, typ, field(default_factory=lambda d=default: d)))
        else:
            fields.append((p.name, typ, field(default=default)))
    return dataclasses.make_dataclass(f"{family}_{name}_settings", fields)


def plugin_defaults(family: str, name: str, implementation: Any) -> dict[str, Any]:
    """The settings of one implementation with their defaults, as a plain mapping (``???`` for
    a required one): the Hydra config node of ``family=name``."""
    return OmegaConf.to_container(OmegaConf.structured(plugin_schema(family, name,
                                                                     implementation)))
