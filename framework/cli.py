"""The command line: ``biofilm-ib`` (the Hydra app), ``biofilm-ib-plugins`` and
``biofilm-ib-collect``.

Bad input is caught before Hydra creates a run folder: every job of a sweep is composed,
resolved and built (nothing is run) first, and the first problem is one line on stderr naming
the setting (and, in a sweep, the job's overrides), exit status 2, no traceback
(``HYDRA_FULL_ERROR=1`` shows it).  A misspelt key gets the closest valid names.

A run that fails after its folder exists leaves ``error.txt`` there (a sweep's other jobs go
on).  Ctrl-C, and SIGTERM (what a scheduler sends before it kills a job), write a checkpoint and
the partial result, print the command that resumes the run and exit with 130 (143).  In a
sweep, a job whose checkpoint for the same config exists resumes from it and a job whose
complete result exists is skipped, so re-running a sweep into the same ``hydra.sweep.dir``
finishes what is left; a job the submitit launcher's scheduler preempts or times out (SIGUSR2,
or SIGUSR1) checkpoints, is requeued by submitit and resumes.
"""

from __future__ import annotations

import difflib
import logging
import os
import re
import shlex
import signal
import sys
import traceback
import warnings
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from framework import api, checkpoint, sweeps
from framework.config import did_you_mean
from framework.errors import ConfigError, ConfigWarning, SimulationUnstable
from framework.registry import default_registry
from framework.simulation import PREEMPTION_SIGNALS

log = logging.getLogger("biofilm_ib")
ERROR_FILE = "error.txt"
PROGRAM = "biofilm-ib"


# --- one-line errors -------------------------------------------------------------------------
def one_line(exc: BaseException) -> str:
    """A one-line description of a configuration problem, Hydra's own included."""
    options = getattr(exc, "options", None)
    first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    if options:
        wanted = re.search(r"Could not find '[^/']*/([^']+)'", first)
        close = difflib.get_close_matches(wanted.group(1), options, n=2) if wanted else []
        hint = f" (did you mean {' or '.join(close)}?)" if close else ""
        return f"{first}{hint}; available: {', '.join(options)}"
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return "; ".join(lines[:2]) if lines else first


def unknown_key(key: str, overrides: list[str]) -> str | None:
    """For an override of a key the config does not have, one line with the closest valid
    names at that level (the config composed without that override)."""
    rest = [a for a in overrides if sweeps.key_of(a) != key]
    try:
        cfg = api.compose(rest)
    except (HydraException, OmegaConfBaseException, ConfigError):
        return None
    parent, _, last = key.rpartition(".")
    node = OmegaConf.select(cfg, parent) if parent else cfg
    if not isinstance(node, DictConfig):
        return None
    allowed = [str(k) for k in node]
    return f"{key}: unknown setting; {did_you_mean(last, allowed)}allowed here: " \
        f"{', '.join(allowed)}"



def _full_errors() -> bool:
    return os.environ.get("HYDRA_FULL_ERROR") == "1"


def _config_error(message: str) -> None:
    print(f"{PROGRAM}: configuration error: {message}", file=sys.stderr)
    sys.exit(2)


# --- checking every job before anything runs -------------------------------------------------
def _flags(args: list[str]) -> set[str]:
    return {a for a in args if a.startswith("-")}


def _job_overrides(args: list[str]) -> list[list[str]]:
    """The overrides of every job the command line would run: one for a single run, the
    product of the sweep's values for a sweep (``framework.sweeps``).  Of Hydra's own
    overrides only ``hydra.searchpath`` (more config folders) changes what a job composes."""
    overrides = [a for a in args if not a.startswith("-")]
    fixed, swept = sweeps.split(overrides)
    search = [o for o in fixed if sweeps.key_of(o) == "hydra.searchpath"]
    hydra_cfg = api.compose(fixed, return_hydra_config=True).hydra
    multirun = bool(_flags(args) & {"-m", "--multirun"}) or \
        str(hydra_cfg.mode) == str(RunMode.MULTIRUN)
    if not multirun:
        if swept:  # Hydra refuses these without --multirun; let it say so
            api.compose(overrides)
        return [[o for o in fixed if not sweeps.is_hydra(o)] + search]
    params = hydra_cfg.sweeper.params
    params = OmegaConf.to_container(params, resolve=True) if params is not None else {}
    return [job + search for job in sweeps.expand(overrides, params)]


def check_jobs(args: list[str]) -> None:
    """Compose, resolve and build every job (nothing runs); the first problem exits with one
    line.  Configuration warnings are shown once, here; the runs stay quiet about them."""
    if _flags(args) - {"-m", "--multirun"}:  # --cfg, --help, --info ...: Hydra's business
        return
    shown: dict[str, warnings.WarningMessage] = {}
    try:
        jobs = _job_overrides(args)
    except (HydraException, OmegaConfBaseException, ConfigError) as exc:
        if _full_errors():
            raise
        _config_error(_explain(exc, [a for a in args if not a.startswith("-")]))
    for overrides in jobs:
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", ConfigWarning)
                api.check(api.compose(overrides))
            for w in caught:
                shown.setdefault(str(w.message), w)
        except (ConfigError, HydraException, OmegaConfBaseException) as exc:
            if _full_errors():
                raise
            where = f" in the job {' '.join(overrides)}" if len(jobs) > 1 else ""
            print(f"{PROGRAM}: configuration error{where}: {_explain(exc, overrides)}",
                  file=sys.stderr)
            sys.exit(2)
    for w in shown.values():
        _show_warning(w.message, w.category, w.filename, w.lineno)
        warnings.filterwarnings("ignore", message=re.escape(str(w.message)), category=w.category)


def _explain(exc: BaseException, overrides: list[str]) -> str:
    missing = re.search(r"Could not override '([^']+)'", str(exc))
    if missing:
        return unknown_key(missing.group(1), overrides) or one_line(exc)
    return one_line(exc)


# --- the task ----------------------------------------------------------------------------------
def _resume_command(outdir: Path) -> str:
    args = [a for a in sys.argv[1:] if sweeps.key_of(a) not in ("resume", "hydra.run.dir")]
    return shlex.join([PROGRAM, *args, "resume=true", f"hydra.run.dir={outdir}"])


def _summary(ds, outdir: Path) -> str:
    a = ds.attrs
    broken = int(ds.broken_links.values[-1]) if "broken_links" in ds else 0
    detached = float(ds.detached_fraction.values[-1]) if "detached_fraction" in ds else 0.0
    figure = outdir / "figure.png"
    where = f"result {outdir / api.RESULT_NAME}" + (f", figure {figure}" if figure.exists()
                                                    else "")
    return (f"done: {a['steps']} steps to t = {float(ds.time.values[-1]):.6g} s in "
            f"{a['wall_clock_seconds']:.3g} s, {broken} links broken, detached fraction "
            f"{detached:.3g}; {where}")


def _task(cfg: DictConfig) -> None:
    hc = HydraConfig.get()
    outdir = Path(hc.runtime.output_dir)
    sweeping = hc.mode == RunMode.MULTIRUN
    if sweeping:
        if api.complete_result_exists(cfg, outdir):
            log.info("skipping %s: its complete result for this config exists", outdir)
            return
        ckpt = outdir / checkpoint.CHECKPOINT_NAME
        if checkpoint.belongs_to(ckpt, api.config_yaml(cfg)):
            cfg.resume = True  # a requeued or re-run job goes on from where it was
    # the handlers the run displaces while it runs: submitit's requeue, in a submitit job
    requeue = {name: signal.getsignal(getattr(signal, name)) for name in PREEMPTION_SIGNALS
               if hasattr(signal, name)}
    try:
        ds = api.run(cfg, outdir, progress=False if sweeping else None)
    except (ConfigError, SimulationUnstable) as exc:
        (outdir / ERROR_FILE).write_text(f"{type(exc).__name__}: {exc}\n")
        if sweeping or _full_errors():
            raise
        kind = "configuration error" if isinstance(exc, ConfigError) else "unstable run"
        print(f"{PROGRAM}: {kind}: {exc}", file=sys.stderr)
        sys.exit(2 if isinstance(exc, ConfigError) else 3)
    except Exception:
        (outdir / ERROR_FILE).write_text(traceback.format_exc())
        raise
    if ds.attrs["complete"]:
        log.info(_summary(ds, outdir))  # Hydra's logger: the console and the run's log file
        return
    signum = signal.Signals[ds.attrs["interrupted_by"]]
    how = "the sweep again into the same hydra.sweep.dir" if sweeping else \
        _resume_command(outdir)
    print(f"{PROGRAM}: interrupted ({signum.name}) at t = {float(ds.time.values[-1]):.6g} s, "
          f"step {ds.attrs['steps']}; the checkpoint and the partial result are in {outdir}; "
          f"continue with: {how}", file=sys.stderr)
    if callable(requeue.get(signum.name)):  # submitit's: requeue the job, then exit
        requeue[signum.name](signum, None)
    sys.exit(128 + signum)


_hydra_main = hydra.main(config_path=api.CONFIG_DIR, config_name="config",
                         version_base="1.3")(_task)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Configuration warnings as one plain line; others as Python prints them."""
    if issubclass(category, ConfigWarning):
        print(f"{PROGRAM}: warning: {message}", file=file or sys.stderr)
    else:
        _python_show_warning(message, category, filename, lineno, file, line)


_python_show_warning = warnings.showwarning


def version_line() -> str:
    from framework import __version__

    return f"{PROGRAM} {__version__} (hydra-core {hydra.__version__})"


def main() -> None:
    """Entry point of ``biofilm-ib``: run the default scene, or what the overrides compose."""
    if "--version" in sys.argv[1:]:
        print(version_line())
        return
    try:
        api.register_plugin_configs(default_registry())
    except ConfigError as exc:
        print(f"{PROGRAM}: plugin error: {exc}", file=sys.stderr)
        sys.exit(2)
    warnings.showwarning = _show_warning
    check_jobs(sys.argv[1:])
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


def collect_main(argv: list[str] | None = None) -> None:
    """Entry point of ``biofilm-ib-collect``: gather a sweep folder into one netCDF file."""
    import argparse

    from framework.collect import collect, to_frame
    from framework.output import write_atomic

    parser = argparse.ArgumentParser(
        prog="biofilm-ib-collect",
        description="Gather every job of a sweep folder (multirun/DATE/TIME or a "
                    "hydra.sweep.dir) into one dataset along a 'run' dimension.")
    parser.add_argument("sweep_dir", help="the sweep folder")
    parser.add_argument("-o", "--output", default="sweep.nc", help="netCDF file to write "
                        "(default sweep.nc)")
    parser.add_argument("--csv", help="also write the one-row-per-run table (framework."
                        "to_frame) to this CSV file")
    args = parser.parse_args(argv)
    try:
        ds = collect(args.sweep_dir)
    except ConfigError as exc:
        print(f"biofilm-ib-collect: {exc}", file=sys.stderr)
        sys.exit(2)
    write_atomic(ds, args.output)
    if args.csv:
        to_frame(ds).to_csv(args.csv, index=False)
    counts = ", ".join(f"{ds.attrs[s]} {s}" for s in ("complete", "incomplete", "failed",
                                                       "missing") if ds.attrs[s])
    print(f"biofilm-ib-collect: {ds.attrs['runs']} runs ({counts}), swept "
          f"{ds.attrs['swept'] or 'nothing'} -> {args.output}")
