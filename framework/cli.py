"""The command line: ``biofilm-ib`` (the Hydra app) and ``biofilm-ib-plugins``.

Bad input is caught before Hydra creates a run folder: one line on stderr naming the setting,
exit status 2, no traceback (``HYDRA_FULL_ERROR=1`` shows it).  In a sweep, a failing job writes
``error.txt`` into its folder and the others go on; re-running a sweep into the same
``hydra.sweep.dir`` skips every job whose complete result for the same config exists.
"""

from __future__ import annotations

import logging
import os
import re
import sys
import traceback
import warnings
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from hydra.types import RunMode
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from framework import api
from framework.config import resolve
from framework.errors import ConfigError, ConfigWarning, SimulationUnstable
from framework.registry import default_registry

log = logging.getLogger("biofilm_ib")
ERROR_FILE = "error.txt"


def one_line(exc: BaseException) -> str:
    """A one-line description of a configuration problem, Hydra's own included."""
    options = getattr(exc, "options", None)
    first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    if options:
        return f"{first}; available: {', '.join(options)}"
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return "; ".join(lines[:2]) if lines else first


def _full_errors() -> bool:
    return os.environ.get("HYDRA_FULL_ERROR") == "1"


def _task(cfg: DictConfig) -> None:
    hc = HydraConfig.get()
    outdir = Path(hc.runtime.output_dir)
    sweeping = hc.mode == RunMode.MULTIRUN
    if sweeping and api.complete_result_exists(cfg, outdir):
        log.info("skipping %s: its complete result for this config exists", outdir)
        return
    try:
        api.run(cfg, outdir)
    except (ConfigError, SimulationUnstable) as exc:
        if sweeping:
            (outdir / ERROR_FILE).write_text(f"{type(exc).__name__}: {exc}\n")
            raise
        if _full_errors():
            raise
        kind = "configuration error" if isinstance(exc, ConfigError) else "unstable run"
        print(f"biofilm-ib: {kind}: {exc}", file=sys.stderr)
        sys.exit(2 if isinstance(exc, ConfigError) else 3)
    except Exception:
        if sweeping:
            (outdir / ERROR_FILE).write_text(traceback.format_exc())
        raise
    log.info("result written to %s", outdir / api.RESULT_NAME)


_hydra_main = hydra.main(config_path=api.CONFIG_DIR, config_name="config",
                         version_base="1.3")(_task)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Configuration warnings as one plain line; others as Python prints them."""
    if issubclass(category, ConfigWarning):
        print(f"biofilm-ib: warning: {message}", file=file or sys.stderr)
    else:
        _python_show_warning(message, category, filename, lineno, file, line)


_python_show_warning = warnings.showwarning


def _precheck(args: list[str]) -> None:
    """Compose and resolve a single run's overrides before Hydra makes any folder.

    Its warnings are shown once, here; the run itself then stays quiet about them.
    """
    if any(a.startswith("-") for a in args):  # --multirun, --cfg, --help, ...: Hydra's business
        return
    overrides = [a for a in args if not a.lstrip("+~").startswith(("hydra.", "hydra/"))]
    try:
        with warnings.catch_warnings(record=True) as shown:
            warnings.simplefilter("always", ConfigWarning)
            resolve(api.compose(overrides), default_registry())
    except (ConfigError, HydraException, OmegaConfBaseException) as exc:
        if _full_errors():
            raise
        print(f"biofilm-ib: configuration error: {one_line(exc)}", file=sys.stderr)
        sys.exit(2)
    for w in shown:
        _show_warning(w.message, w.category, w.filename, w.lineno)
        warnings.filterwarnings("ignore", message=re.escape(str(w.message)),
                                category=w.category)


def main() -> None:
    """Entry point of ``biofilm-ib``: run the default scene, or what the overrides compose."""
    try:
        api.register_plugin_configs(default_registry())
    except ConfigError as exc:
        print(f"biofilm-ib: plugin error: {exc}", file=sys.stderr)
        sys.exit(2)
    warnings.showwarning = _show_warning
    _precheck(sys.argv[1:])
    _hydra_main()


def list_plugins() -> None:
    """Entry point of ``biofilm-ib-plugins``: every family, its implementations and origin."""
    registry = default_registry()
    for family, names in registry.available().items():
        print(f"{family}:")
        for name in names:
            print(f"  {name:<16} ({registry.origin(family, name)})")
    dists = registry.distributions()
    print(f"third-party distributions: {', '.join(dists) if dists else 'none'}")
