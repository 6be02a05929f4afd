"""Resolve a composed Hydra config into typed run parameters, checking it on the way.

Parameters reach the numerics as typed objects built here, at the edge; nothing deeper looks
settings up by string.  Every problem raises a one-line ConfigError naming the setting, its value
and what is allowed, before any work is done; settings that nothing will read give a
ConfigWarning.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from framework.errors import ConfigError, ConfigWarning
from framework.grid import BOX, CHANNEL, Grid
from framework.lid import LidSchedule
from framework.network import Body, NetworkParams, lattice_nodes
from framework.protocols import FluidProperties
from framework.registry import Registry, default_registry
from framework.schema import RunSchema, plugin_schema

#: Network spacing limits, in kernel supports (4 h for peskin4, 3 h for peskin3).  Beyond one
#: support the kernels of neighbouring lattice sites no longer overlap: the fluid between them
#: feels no force and streams through the network (error).  Beyond half a support the gaps of
#: the perturbed network exceed the kernel's reach in places (warning).  docs/validation.md.
LEAK_SUPPORTS_ERROR = 1.0
LEAK_SUPPORTS_WARNING = 0.5


@dataclass(frozen=True)
class PluginChoice:
    """A chosen implementation and its typed keyword parameters."""

    name: str
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class OutputSpec:
    snapshot_interval: float = 0.0  # s of simulated time; 0 = no snapshots
    metrics_interval: float = 0.0  # s; 0 = about 200 samples over the run
    checkpoint_interval: float = 0.0  # s of simulated time; 0 = none on that schedule
    checkpoint_wall_interval: float = 600.0  # s of wall-clock time; 0 = none
    figure: bool = True
    progress: bool = True


@dataclass(frozen=True)
class RunSpec:
    scene: str
    grid: Grid
    fluid: FluidProperties
    lid: LidSchedule
    initial_flow: str
    duration: float
    dt: float
    seed: int
    network: NetworkParams | None
    bodies: tuple[Body, ...]
    solver: PluginChoice
    kernel: PluginChoice
    spring: PluginChoice
    breakage: PluginChoice
    output: OutputSpec
    resume: bool = False

    @property
    def n_steps(self) -> int:
        return max(1, int(round(self.duration / self.dt)))


# --- helpers ---------------------------------------------------------------------------------
def _non_finite(node: Any, prefix: str = "") -> list[str]:
    """Dotted keys of every NaN or infinite number in a config container."""
    bad = []
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(
        node, list) else ()
    for key, value in items:
        name = f"{prefix}.{key}" if prefix and isinstance(key, str) else (
            f"{prefix}[{key}]" if prefix else str(key))
        if isinstance(value, float) and not math.isfinite(value):
            bad.append(f"{name}={value}")
        elif isinstance(value, str) and value.strip().lower() in ("nan", "inf", "-inf",
                                                                   "+inf", ".nan", ".inf"):
            bad.append(f"{name}={value}")
        elif isinstance(value, (dict, list)):
            bad.extend(_non_finite(value, name))
    return bad


def _typed(schema: Any, node: Any, where: str) -> DictConfig:
    """Merge ``node`` onto a structured ``schema``; one-line errors naming the key."""
    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), node)
        OmegaConf.to_container(merged, resolve=True, throw_on_missing=True)
        return merged
    except OmegaConfBaseException as exc:
        key = ".".join(k for k in (where, str(exc.full_key or "")) if k)
        msg = str(exc.msg).splitlines()[0] if getattr(exc, "msg", None) else str(exc)
        if "not in" in msg:
            allowed = ", ".join(_allowed(schema, str(exc.full_key or "")))
            raise ConfigError(f"{key}: unknown setting; allowed here: {allowed}") from None
        if "Missing mandatory value" in msg:
            raise ConfigError(f"{key}: missing; this setting is required") from None
        raise ConfigError(f"{key}: {msg}") from None


def _allowed(schema: Any, full_key: str) -> list[str]:
    """Field names of the (nested) dataclass holding the last part of ``full_key``."""
    import dataclasses
    import typing

    node = schema
    for part in full_key.split(".")[:-1]:
        hints = typing.get_type_hints(node) if dataclasses.is_dataclass(node) else {}
        if part in hints:
            node = hints[part]
        elif typing.get_origin(node) is dict:  # a mapping of named entries, e.g. bodies
            node = typing.get_args(node)[1]
        args = [a for a in typing.get_args(node) if dataclasses.is_dataclass(a)]
        node = args[0] if args and not dataclasses.is_dataclass(node) else node
    return [f.name for f in dataclasses.fields(node)] if dataclasses.is_dataclass(node) else []


def _positive(name: str, value: float) -> float:
    if not value > 0.0:
        raise ConfigError(f"{name}={value}: must be positive")
    return float(value)


def _plugin(registry: Registry, family: str, node: Any, where: str,
            name_key: str = "name") -> PluginChoice:
    if node is None or not node.get(name_key):
        raise ConfigError(f"{where}.{name_key}: missing; known {family} names: "
                          f"{', '.join(registry.available()[family])}")
    name = str(node[name_key])
    implementation = registry.get(family, name)
    typed = _typed(plugin_schema(family, name, implementation, name_key), node, where)
    params = OmegaConf.to_container(typed, resolve=True)
    params.pop(name_key)
    return PluginChoice(name=name, params=params)


def _grid(domain: DictConfig) -> Grid:
    kind = domain.kind
    if kind not in (CHANNEL, BOX):
        raise ConfigError(f"scene.domain.kind={kind!r}: allowed are '{CHANNEL}', '{BOX}'")
    three_d = domain.Ly is not None or domain.Ny is not None
    names = ["Lx", "Ly", "H"] if three_d else ["Lx", "H"]
    cell_names = ["Nx", "Ny", "Nz"] if three_d else ["Nx", "Nz"]
    lengths = []
    for n in names:
        if domain[n] is None:
            raise ConfigError(f"scene.domain.{n}: missing; a 3D domain needs Ly and Ny")
        lengths.append(_positive(f"scene.domain.{n}", domain[n]))
    cells = []
    for n in cell_names:
        v = domain[n]
        if v is None or v < 4:
            raise ConfigError(f"scene.domain.{n}={v}: must be an integer >= 4")
        cells.append(int(v))
    spacings = [length / n for length, n in zip(lengths, cells, strict=True)]
    if not all(math.isclose(s, spacings[0], rel_tol=1e-9) for s in spacings):
        ratio = ", ".join(f"{a}/{b}={s:.6g} m" for a, b, s in zip(names, cell_names, spacings,
                                                                    strict=True))
        raise ConfigError(f"scene.domain: cells must be square, got {ratio}")
    return Grid(kind=kind, cells=tuple(cells), h=spacings[0])


def _lid(lid: DictConfig) -> LidSchedule:
    times, values = lid["times"], lid["values"]  # DictConfig.values is also a method
    if lid.U is not None:
        if times is not None or values is not None:
            raise ConfigError("scene.lid: give either U (constant) or times/values, not both")
        return LidSchedule.constant(float(lid.U))
    if times is None and values is None:
        return LidSchedule.constant(0.0)
    times = [float(t) for t in times or []]
    values = [float(v) for v in values or []]
    if not times or len(times) != len(values):
        raise ConfigError(f"scene.lid: times={times} and values={values} must be non-empty "
                          f"lists of equal length")
    if any(b <= a for a, b in zip(times, times[1:], strict=False)):
        raise ConfigError(f"scene.lid.times={times}: must be strictly increasing")
    return LidSchedule(times=tuple(times), values=tuple(values))


def _check_body(name: str, body: Body, grid: Grid, network: NetworkParams,
                kernel_support: int) -> None:
    """Inside the domain, clear of the ceiling, and filled by at least one lattice node."""
    lower, upper = (np.asarray(b, dtype=float) for b in body.shape.bounds())
    where = f"scene.bodies.{name}.shape"
    for d, (axis, length) in enumerate(zip(grid.axis_names, grid.lengths, strict=True)):
        if grid.periodic[d]:
            if upper[d] - lower[d] > length * (1 + 1e-9):
                raise ConfigError(f"{where}: extends {upper[d] - lower[d]:.6g} m along {axis}, "
                                  f"more than the periodic length {length:.6g} m")
        else:
            clearance = 0.5 * kernel_support * grid.h
            if lower[d] < -1e-12 * length:
                raise ConfigError(f"{where}: reaches {axis}={lower[d]:.6g} m, below the floor "
                                  f"(allowed: {axis} >= 0)")
            if upper[d] > length - clearance:
                raise ConfigError(f"{where}: reaches {axis}={upper[d]:.6g} m; bodies must stay "
                                  f"below {axis}={length - clearance:.6g} m, the kernel's "
                                  f"half-width clear of the ceiling at {length:.6g} m")
    nodes = lattice_nodes(network.lattice, lower, upper, network.d0)
    if not np.any(body.shape.contains(nodes)):
        raise ConfigError(f"{where}: holds no lattice node at scene.network.d0={network.d0:g} m;"
                          f" make the shape larger or d0 smaller")


# --- the entry point -------------------------------------------------------------------------
def resolve(cfg: DictConfig, registry: Registry | None = None) -> RunSpec:
    """Typed, checked run parameters from a composed config."""
    registry = registry or default_registry()
    raw = OmegaConf.to_container(cfg, resolve=True)
    bad = _non_finite(raw)
    if bad:
        raise ConfigError(f"{bad[0]}: must be a finite number (no NaN or infinity)")
    run = _typed(RunSchema, raw, "")
    scene = run.scene
    duration = _positive("duration", run.duration)
    dt = _positive("dt", run.dt)
    if dt > duration:
        raise ConfigError(f"dt={dt}: must not exceed duration={duration}")
    if run.seed < 0:
        raise ConfigError(f"seed={run.seed}: must be a non-negative integer")
    grid = _grid(scene.domain)
    fluid = FluidProperties(rho=_positive("scene.fluid.rho", scene.fluid.rho),
                            nu=_positive("scene.fluid.nu", scene.fluid.nu),
                            advection=bool(scene.fluid.advection))
    lid = _lid(scene.lid)
    if scene.initial_flow not in ("rest", "couette"):
        raise ConfigError(f"scene.initial_flow={scene.initial_flow!r}: allowed are 'rest', "
                          f"'couette'")
    solver = _plugin(registry, "solver", run.solver, "solver")
    kernel = _plugin(registry, "kernel", run.kernel, "kernel")
    spring = _plugin(registry, "spring", run.spring, "spring")
    breakage = _plugin(registry, "breakage", run.breakage, "breakage")
    network = None
    bodies = []
    if scene.bodies:
        net = scene.network
        if net is None:
            raise ConfigError("scene.network: missing; a scene with bodies needs d0, "
                              "perturbation and cutoff")
        network = NetworkParams(d0=_positive("scene.network.d0", net.d0),
                                perturbation=float(net.perturbation),
                                cutoff=_positive("scene.network.cutoff", net.cutoff),
                                lattice=str(net.lattice))
        if network.perturbation < 0:
            raise ConfigError(f"scene.network.perturbation={network.perturbation}: must be "
                              f">= 0")
        if network.lattice != "hexagonal":
            raise ConfigError(f"scene.network.lattice={network.lattice!r}: allowed is "
                              f"'hexagonal'")
        support = registry.get("kernel", kernel.name).support
        ratio = network.d0 / grid.h
        if ratio > LEAK_SUPPORTS_ERROR * support:
            raise ConfigError(f"scene.network.d0={network.d0:g}: is {ratio:.3g} grid cells; "
                              f"fluid leaks through networks sparser than the kernel support "
                              f"of {kernel.name}, {LEAK_SUPPORTS_ERROR * support:g} h = "
                              f"{LEAK_SUPPORTS_ERROR * support * grid.h:.4g} m")
        if ratio > LEAK_SUPPORTS_WARNING * support:
            warnings.warn(f"scene.network.d0={network.d0:g} is {ratio:.3g} grid cells: above "
                          f"{LEAK_SUPPORTS_WARNING * support:g} h the perturbed network lets "
                          f"some fluid through", ConfigWarning, stacklevel=2)
        for name, body_cfg in scene.bodies.items():
            shape_choice = _plugin(registry, "shape", body_cfg.shape,
                                   f"scene.bodies.{name}.shape", name_key="kind")
            try:
                shape = registry.get("shape", shape_choice.name)(grid.dim, **shape_choice.params)
            except (TypeError, ValueError) as exc:
                raise ConfigError(f"scene.bodies.{name}.shape: {exc}") from None
            body = Body(name=str(name), shape=shape, attached=bool(body_cfg.attached))
            _check_body(str(name), body, grid, network, support)
            bodies.append(body)
    else:
        # settings that differ from the implementation's defaults but that nothing will read
        unused = ["scene.network"] if scene.network is not None else []
        for group, choice in (("spring", spring), ("kernel", kernel), ("breakage", breakage)):
            defaults = OmegaConf.structured(plugin_schema(
                group, choice.name, registry.get(group, choice.name)))
            unused += [f"{group}.{k}={v}" for k, v in choice.params.items()
                       if k not in defaults or defaults[k] != v]
        for key in unused:
            warnings.warn(f"{key} is unused: scene '{scene.name}' has no bodies",
                          ConfigWarning, stacklevel=2)
    if grid.kind == BOX and lid.max_speed > 0:
        warnings.warn("scene.lid is unused: a periodic box has no ceiling", ConfigWarning,
                      stacklevel=2)
    out = run.output
    for key in ("snapshot_interval", "metrics_interval", "checkpoint_interval",
                "checkpoint_wall_interval"):
        if out[key] < 0:
            raise ConfigError(f"output.{key}={out[key]}: must be >= 0 (0 switches it off)")
    output = OutputSpec(**OmegaConf.to_container(out, resolve=True))
    return RunSpec(scene=str(scene.name), grid=grid, fluid=fluid, lid=lid,
                   initial_flow=str(scene.initial_flow), duration=duration, dt=dt,
                   seed=int(run.seed), network=network, bodies=tuple(bodies), solver=solver,
                   kernel=kernel, spring=spring, breakage=breakage, output=output,
                   resume=bool(run.resume))
