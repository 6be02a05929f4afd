"""The command line: ``biofilm-ib`` (the Hydra app) and ``biofilm-ib-plugins``."""

from __future__ import annotations

import logging
import os
import sys

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from framework import api
from framework.errors import ConfigError, SimulationUnstable

log = logging.getLogger("biofilm_ib")


def _task(cfg: DictConfig) -> None:
    hc = HydraConfig.get()
    outdir = hc.runtime.output_dir
    try:
        api.run(cfg, outdir)
    except (ConfigError, SimulationUnstable) as exc:
        if os.environ.get("HYDRA_FULL_ERROR") == "1" or hc.mode == RunMode.MULTIRUN:
            raise
        kind = "configuration error" if isinstance(exc, ConfigError) else "unstable run"
        print(f"biofilm-ib: {kind}: {exc}", file=sys.stderr)
        sys.exit(2 if isinstance(exc, ConfigError) else 3)
    log.info("result written to %s", os.path.join(outdir, api.RESULT_NAME))


_hydra_main = hydra.main(config_path=api.CONFIG_DIR, config_name="config",
                         version_base="1.3")(_task)


def main() -> None:
    """Entry point of ``biofilm-ib``: run the default scene, or what the overrides compose."""
    try:
        api.register_plugin_configs()
    except ConfigError as exc:
        print(f"biofilm-ib: plugin error: {exc}", file=sys.stderr)
        sys.exit(2)
    _hydra_main()


def list_plugins() -> None:
    """Entry point of ``biofilm-ib-plugins``: every family, its implementations and origin."""
    from framework.registry import default_registry

    registry = default_registry()
    for family, names in registry.available().items():
        print(f"{family}:")
        for name in names:
            print(f"  {name:<16} ({registry.origin(family, name)})")
    dists = registry.distributions()
    print(f"third-party distributions: {', '.join(dists) if dists else 'none'}")
