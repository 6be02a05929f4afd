"""Resolve a composed Hydra config into typed run parameters, checking it on the way.

Parameters reach the numerics as typed objects built here, at the edge; nothing deeper looks
settings up by string.  Each problem raises a ConfigError naming the setting, its value and what
is allowed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from omegaconf import DictConfig, OmegaConf

from framework.errors import ConfigError
from framework.grid import BOX, CHANNEL, Grid
from framework.lid import LidSchedule
from framework.network import Body, NetworkParams, make_shape
from framework.protocols import FluidProperties


@dataclass(frozen=True)
class PluginChoice:
    """A chosen implementation and its keyword parameters."""

    name: str
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class OutputSpec:
    snapshot_interval: float = 0.0  # s of simulated time; 0 = no snapshots
    metrics_interval: float = 0.0  # s; 0 = about 200 samples over the run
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

    @property
    def n_steps(self) -> int:
        return max(1, int(round(self.duration / self.dt)))


def _positive(name: str, value: Any) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}={value!r}: must be a positive number") from None
    if not math.isfinite(x) or x <= 0.0:
        raise ConfigError(f"{name}={value!r}: must be a positive finite number")
    return x


def _finite(name: str, value: Any) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}={value!r}: must be a number") from None
    if not math.isfinite(x):
        raise ConfigError(f"{name}={value!r}: must be finite")
    return x


def _plugin(cfg: DictConfig, group: str) -> PluginChoice:
    node = cfg.get(group)
    if node is None or "name" not in node:
        raise ConfigError(f"{group}: missing; pick one with {group}=NAME")
    params = OmegaConf.to_container(node, resolve=True)
    name = params.pop("name")
    return PluginChoice(name=str(name), params=params)


def _grid(domain: DictConfig) -> Grid:
    kind = domain.get("kind", CHANNEL)
    if kind not in (CHANNEL, BOX):
        raise ConfigError(f"scene.domain.kind={kind!r}: allowed are '{CHANNEL}', '{BOX}'")
    three_d = domain.get("Ly") is not None
    names = ["Lx", "Ly", "H"] if three_d else ["Lx", "H"]
    lengths = tuple(_positive(f"scene.domain.{n}", domain.get(n)) for n in names)
    cell_names = ["Nx", "Ny", "Nz"] if three_d else ["Nx", "Nz"]
    cells = []
    for n in cell_names:
        v = domain.get(n)
        if not isinstance(v, int) or v < 4:
            raise ConfigError(f"scene.domain.{n}={v!r}: must be an integer >= 4")
        cells.append(v)
    spacings = [length / n for length, n in zip(lengths, cells, strict=True)]
    if not all(math.isclose(s, spacings[0], rel_tol=1e-9) for s in spacings):
        ratio = ", ".join(f"{a}/{b}={s:.6g}" for a, b, s in zip(names, cell_names, spacings,
                                                                  strict=True))
        raise ConfigError(f"scene.domain: cells must be square, got {ratio} m")
    return Grid(kind=kind, cells=tuple(cells), h=spacings[0])


def _lid(lid: DictConfig | None) -> LidSchedule:
    if lid is None:
        return LidSchedule.constant(0.0)
    if lid.get("U") is not None:
        if lid.get("times") is not None:
            raise ConfigError("scene.lid: give either U (constant) or times/values, not both")
        return LidSchedule.constant(_finite("scene.lid.U", lid.U))
    times = [_finite("scene.lid.times", t) for t in lid.get("times") or []]
    values = [_finite("scene.lid.values", v) for v in lid.get("values") or []]
    if not times or len(times) != len(values):
        raise ConfigError(f"scene.lid: times {times} and values {values} must be non-empty "
                          f"lists of equal length")
    if any(b <= a for a, b in zip(times, times[1:], strict=False)):
        raise ConfigError(f"scene.lid.times={times}: must be strictly increasing")
    return LidSchedule(times=tuple(times), values=tuple(values))


def resolve(cfg: DictConfig) -> RunSpec:
    """Typed, checked run parameters from a composed config."""
    scene = cfg.get("scene")
    if scene is None:
        raise ConfigError("scene: missing; pick one with scene=NAME")
    grid = _grid(scene.domain)
    fluid_cfg = scene.fluid
    fluid = FluidProperties(rho=_positive("scene.fluid.rho", fluid_cfg.rho),
                            nu=_positive("scene.fluid.nu", fluid_cfg.nu),
                            advection=bool(fluid_cfg.get("advection", True)))
    lid = _lid(scene.get("lid"))
    initial_flow = scene.get("initial_flow", "rest")
    if initial_flow not in ("rest", "couette"):
        raise ConfigError(f"scene.initial_flow={initial_flow!r}: allowed are 'rest', 'couette'")
    bodies = []
    network = None
    for name, body in (scene.get("bodies") or {}).items():
        spec = OmegaConf.to_container(body.shape, resolve=True)
        try:
            shape = make_shape(spec, grid.dim)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"scene.bodies.{name}.shape: {exc}") from None
        bodies.append(Body(name=str(name), shape=shape, attached=bool(body.get("attached"))))
    if bodies:
        net = scene.network
        network = NetworkParams(d0=_positive("scene.network.d0", net.d0),
                                perturbation=_finite("scene.network.perturbation",
                                                     net.get("perturbation", 0.8)),
                                cutoff=_positive("scene.network.cutoff", net.get("cutoff", 1.8)),
                                lattice=str(net.get("lattice", "hexagonal")))
        if network.perturbation < 0:
            raise ConfigError(f"scene.network.perturbation={network.perturbation}: must be >= 0")
    out = cfg.get("output") or {}
    output = OutputSpec(
        snapshot_interval=_finite("output.snapshot_interval", out.get("snapshot_interval", 0)),
        metrics_interval=_finite("output.metrics_interval", out.get("metrics_interval", 0)),
        figure=bool(out.get("figure", True)), progress=bool(out.get("progress", True)))
    if output.snapshot_interval < 0 or output.metrics_interval < 0:
        raise ConfigError("output.snapshot_interval and output.metrics_interval must be >= 0")
    seed = cfg.get("seed", 0)
    if not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"seed={seed!r}: must be a non-negative integer")
    return RunSpec(scene=str(scene.get("name", "scene")), grid=grid, fluid=fluid, lid=lid,
                   initial_flow=initial_flow, duration=_positive("duration", cfg.get("duration")),
                   dt=_positive("dt", cfg.get("dt")), seed=seed, network=network,
                   bodies=tuple(bodies), solver=_plugin(cfg, "solver"),
                   kernel=_plugin(cfg, "kernel"), spring=_plugin(cfg, "spring"),
                   breakage=_plugin(cfg, "breakage"), output=output)
