"""The Python API: compose a config from overrides, run it, get an xarray.Dataset back."""

from __future__ import annotations

import logging
import os
import time
from pathlib import Path

import xarray as xr
from hydra import compose as hydra_compose
from hydra import initialize_config_dir
from hydra.core.config_store import ConfigStore
from omegaconf import DictConfig, OmegaConf

from framework.config import RunSpec, resolve
from framework.output import to_dataset, write_atomic
from framework.registry import default_registry
from framework.simulation import Simulation

log = logging.getLogger("biofilm_ib")

CONFIG_DIR = str(Path(__file__).resolve().parent.parent / "configs")
RESULT_NAME = "result.nc"
FIGURE_NAME = "figure.png"


def register_plugin_configs() -> None:
    """Store the config nodes that plugins ship in code (third-party plugins without YAML)."""
    store = ConfigStore.instance()
    for group, name, node in default_registry().config_nodes():
        store.store(group=group, name=name, node=node)


def compose(overrides: list[str] | None = None, config_name: str = "config") -> DictConfig:
    """The project's config composed with Hydra, as ``biofilm-ib OVERRIDES...`` would see it."""
    register_plugin_configs()
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        return hydra_compose(config_name=config_name, overrides=list(overrides or []))


def _version() -> str:
    from framework import __version__

    return __version__


def describe(sim: Simulation) -> str:
    """A one-paragraph summary of what a run holds, printed at start."""
    g = sim.grid
    cells = " x ".join(str(n) for n in g.cells)
    text = (f"scene '{sim.spec.scene}': {g.kind} {cells} cells, h = {g.h * 1e6:.4g} um, "
            f"dt = {sim.spec.dt:g} s, {sim.spec.n_steps} steps, solver {sim.spec.solver.name}")
    net = sim.network
    if net is not None:
        text += (f"; {net.n_particles} particles, {net.n_links} links, "
                 f"{net.n_anchor_links} anchor links; kernel {sim.spec.kernel.name}, spring "
                 f"{sim.spec.spring.name}, breakage {sim.spec.breakage.name}")
        modulus = getattr(sim.spring, "shear_modulus", None)
        if modulus is not None:
            text += f"; network shear modulus {modulus:.4g} Pa"
    return text


def complete_result_exists(cfg: DictConfig, outdir: str | os.PathLike) -> bool:
    """Whether ``outdir`` holds a complete result of exactly this config."""
    path = Path(outdir) / RESULT_NAME
    if not path.exists():
        return False
    try:
        with xr.open_dataset(path) as ds:
            return (int(ds.attrs.get("complete", 0)) == 1
                    and ds.attrs.get("config") == OmegaConf.to_yaml(cfg, resolve=True))
    except (OSError, ValueError):
        return False


def run(cfg: DictConfig, outdir: str | os.PathLike | None = None,
        progress: bool | None = None) -> xr.Dataset:
    """Run a composed config; returns the result dataset, and writes ``result.nc`` (and the
    figure, if ``output.figure``) into ``outdir`` when given.

    A run interrupted by Ctrl-C still returns (and writes) what it has, with the attribute
    ``complete = 0``.
    """
    spec: RunSpec = resolve(cfg)
    start = time.perf_counter()
    sim = Simulation(spec)
    log.info(describe(sim))
    show = spec.output.progress if progress is None else progress
    complete = 1
    try:
        if show:
            from framework.progress import progress_bar

            with progress_bar(sim) as callback:
                record_holder = sim.run(callback)
        else:
            record_holder = sim.run()
    except KeyboardInterrupt:
        log.warning("interrupted at t = %.6g s; writing what the run has", sim.t)
        record_holder = sim.last_record
        complete = 0
    wall = time.perf_counter() - start
    attrs = {
        "source": f"biofilm-ib {_version()}",
        "history": f"{time.strftime('%Y-%m-%dT%H:%M:%S')} biofilm-ib run",
        "package_version": _version(),
        "config": OmegaConf.to_yaml(cfg, resolve=True),
        "seed": spec.seed,
        "wall_clock_seconds": wall,
        "steps": sim.step_count,
        "dt": spec.dt,
        "complete": complete,
        "dimensions": spec.grid.dim,
        "plugins": ", ".join(f"{fam}={choice.name}" for fam, choice in (
            ("solver", spec.solver), ("kernel", spec.kernel), ("spring", spec.spring),
            ("breakage", spec.breakage))),
        "third_party_plugins": ", ".join(default_registry().distributions()) or "none",
    }
    if sim.network is not None:
        attrs.update({"n_particles": sim.network.n_particles, "n_links": sim.network.n_links,
                      "n_anchor_links": sim.network.n_anchor_links, "d0": spec.network.d0})
        for key in ("kappa", "coefficient", "shear_modulus"):
            if hasattr(sim.spring, key):
                attrs[f"spring_{key}"] = float(getattr(sim.spring, key))
    ds = to_dataset(sim, record_holder, attrs)
    if outdir is not None:
        outdir = Path(outdir)
        write_atomic(ds, outdir / RESULT_NAME)
        if spec.output.figure:
            from framework.figures import flow_figure

            flow_figure(sim.grid, sim.velocity, sim.network, sim.t, outdir / FIGURE_NAME,
                        title=f"scene {spec.scene}")
    return ds
