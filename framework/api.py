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

from framework import checkpoint
from framework.config import RunSpec, resolve
from framework.errors import ConfigError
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


def config_yaml(cfg: DictConfig) -> str:
    """The resolved config as stored in results and checkpoints.

    ``resume`` is left out: it says how a run was carried out, not what was computed.
    """
    container = OmegaConf.to_container(cfg, resolve=True)
    container.pop("resume", None)
    return OmegaConf.to_yaml(OmegaConf.create(container))


def complete_result_exists(cfg: DictConfig, outdir: str | os.PathLike) -> bool:
    """Whether ``outdir`` holds a complete result of exactly this config."""
    path = Path(outdir) / RESULT_NAME
    if not path.exists():
        return False
    try:
        with xr.open_dataset(path) as ds:
            return (int(ds.attrs.get("complete", 0)) == 1
                    and ds.attrs.get("config") == config_yaml(cfg))
    except (OSError, ValueError):
        return False


def run(cfg: DictConfig, outdir: str | os.PathLike | None = None,
        progress: bool | None = None) -> xr.Dataset:
    """Run a composed config; returns the result dataset, and writes ``result.nc`` (and the
    figure, if ``output.figure``) into ``outdir`` when given.

    With ``outdir``, checkpoints are written there on the schedule of
    ``output.checkpoint_interval`` / ``output.checkpoint_wall_interval``, and ``resume=true``
    continues from the checkpoint found there.  A run interrupted by Ctrl-C still returns (and
    writes) what it has, with the attribute ``complete = 0``, and leaves a checkpoint.
    """
    spec: RunSpec = resolve(cfg)
    yaml_text = config_yaml(cfg)
    start = time.perf_counter()
    sim = Simulation(spec)
    log.info(describe(sim))
    ckpt_path = None
    if outdir is not None:
        Path(outdir).mkdir(parents=True, exist_ok=True)
        ckpt_path = Path(outdir) / checkpoint.CHECKPOINT_NAME
    record, earlier_wall, resumes = None, 0.0, 0
    if spec.resume:
        if ckpt_path is None:
            raise ConfigError("resume=true: needs the run folder (outdir) of the run to resume")
        if ckpt_path.exists():
            record, meta = checkpoint.restore(sim, ckpt_path, yaml_text)
            earlier_wall, resumes = float(meta["wall_seconds"]), int(meta["resumes"]) + 1
            log.info("resuming from %s at t = %.6g s (step %d)", ckpt_path, sim.t,
                     sim.step_count)
        elif complete_result_exists(cfg, outdir):
            log.info("resume=true: %s already holds the complete result", outdir)
            with xr.open_dataset(Path(outdir) / RESULT_NAME) as ds:
                return ds.load()
        else:
            log.info("resume=true: no checkpoint in %s; starting from t = 0", outdir)

    def save_checkpoint(s: Simulation, rec) -> None:
        checkpoint.save(s, rec, ckpt_path, yaml_text,
                        earlier_wall + time.perf_counter() - start, resumes)

    hook = save_checkpoint if ckpt_path is not None else None
    show = spec.output.progress if progress is None else progress
    complete = 1
    try:
        if show:
            from framework.progress import progress_bar

            with progress_bar(sim) as callback:
                record = sim.run(callback, hook, record)
        else:
            record = sim.run(None, hook, record)
    except KeyboardInterrupt:
        log.warning("interrupted at t = %.6g s; writing what the run has", sim.t)
        record = sim.last_record
        complete = 0
        if hook is not None:
            hook(sim, record)
    wall = earlier_wall + time.perf_counter() - start
    attrs = {
        "source": f"biofilm-ib {_version()}",
        "history": f"{time.strftime('%Y-%m-%dT%H:%M:%S')} biofilm-ib run",
        "package_version": _version(),
        "config": yaml_text,
        "seed": spec.seed,
        "wall_clock_seconds": wall,
        "steps": sim.step_count,
        "dt": spec.dt,
        "complete": complete,
        "resumed": resumes,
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
    ds = to_dataset(sim, record, attrs)
    if outdir is not None:
        outdir = Path(outdir)
        write_atomic(ds, outdir / RESULT_NAME)
        if complete and ckpt_path.exists():
            ckpt_path.unlink()  # the result is complete: nothing is left to resume
        if spec.output.figure:
            from framework.figures import flow_figure

            flow_figure(sim.grid, sim.velocity, sim.network, sim.t, outdir / FIGURE_NAME,
                        title=f"scene {spec.scene}")
    return ds
