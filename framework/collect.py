"""Gathering a sweep: every job's result in one dataset, and a tidy table of it for pandas.

``collect(sweep_dir)`` reads a Hydra sweep folder (``multirun/DATE/TIME`` or a
``hydra.sweep.dir``): the jobs the sweep should have (from its ``multirun.yaml``), each job's
overrides (``N/.hydra/overrides.yaml``) and its ``result.nc``.  Along a dimension ``run`` (the
job numbers) it gives

- the swept settings as coordinates, with their real types (``spring.G`` as numbers);
- ``status``: ``complete``, ``incomplete`` (interrupted: a partial result or only a
  checkpoint), ``failed`` (with its error line in ``error``, from ``error.txt``) or
  ``missing`` (nothing was written);
- every time series of the results, on one shared ``time`` axis (the union of the runs' sample
  times; a run without a sample at a time has NaN there: runs of one sweep share their axis
  unless their durations or sampling differ);
- every scalar variable (``first_detachment_time``) and the runs' numeric attributes
  (``wall_clock_seconds``, ``steps``, ``n_particles``, ...);
- the detachment events of all runs, one ``event`` dimension with ``event_run`` naming the run.

The network, snapshots and other per-particle variables stay in the jobs' own files
(``job_dir`` says where).  Files are read one by one and closed (no dask).

``to_frame(ds, at="final" | "all")`` is the tidy ``pandas.DataFrame``: one row per run (or per
run and time) with the swept settings, the status and the detachment summary.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr
from omegaconf import OmegaConf

from framework import sweeps
from framework.errors import ConfigError

RESULT_NAME = "result.nc"
ERROR_NAME = "error.txt"
COMPLETE, INCOMPLETE, FAILED, MISSING = "complete", "incomplete", "failed", "missing"
#: numeric result attributes kept per run
RUN_ATTRIBUTES = ("wall_clock_seconds", "steps", "dt", "seed", "n_particles",
                  "n_particle_links", "n_anchor_links", "initially_attached_particles",
                  "spring_shear_modulus", "resumed")


def _jobs(sweep_dir: Path) -> tuple[dict[int, list[str]], list[str]]:
    """Job number -> overrides, for every job the sweep should have; and the swept keys."""
    found = {}
    for child in sweep_dir.iterdir():
        overrides = child / ".hydra" / "overrides.yaml"
        if child.is_dir() and child.name.isdigit() and overrides.exists():
            found[int(child.name)] = [str(o) for o in OmegaConf.load(overrides)]
    multirun = sweep_dir / "multirun.yaml"
    if multirun.exists():
        hydra_cfg = OmegaConf.load(multirun).hydra
        task = [str(o) for o in hydra_cfg.overrides.task]
        params = hydra_cfg.sweeper.params
        params = OmegaConf.to_container(params, resolve=False) if params is not None else {}
        expected = sweeps.expand(task, params)
        keys = sweeps.swept_keys(task, params)
        jobs = {n: found.get(n, overrides) for n, overrides in enumerate(expected)}
        jobs.update(found)
        return dict(sorted(jobs.items())), keys
    if not found:
        raise ConfigError(f"{sweep_dir}: not a sweep folder (no multirun.yaml and no job "
                          f"folders N/.hydra/overrides.yaml)")
    values = [sweeps.values(o) for o in found.values()]
    keys = sorted({k for v in values for k in v if len({repr(w.get(k)) for w in values}) > 1})
    return dict(sorted(found.items())), keys


def _error_line(path: Path) -> str:
    lines = [line.strip() for line in path.read_text().splitlines() if line.strip()]
    return lines[-1] if lines else "failed"


def _load(job_dir: Path) -> tuple[str, str, xr.Dataset | None]:
    """(status, error line, the result or None) of one job."""
    result = job_dir / RESULT_NAME
    if (job_dir / ERROR_NAME).exists():
        return FAILED, _error_line(job_dir / ERROR_NAME), None
    if result.exists():
        with xr.open_dataset(result) as ds:
            ds = ds.load()
        return (COMPLETE if int(ds.attrs.get("complete", 0)) else INCOMPLETE), "", ds
    if any(job_dir.glob("checkpoint*.npz")):
        return INCOMPLETE, "", None
    return MISSING, "", None


def _kept(ds: xr.Dataset) -> xr.Dataset:
    """The time series and scalars of one result, and its numeric attributes as scalars."""
    keep = [name for name, var in ds.data_vars.items()
            if var.dims in ((), ("time",)) and var.dtype.kind in "biuf"]
    out = ds[keep].drop_vars([c for c in ds[keep].coords if c != "time"])
    for key in RUN_ATTRIBUTES:
        value = ds.attrs.get(key)
        if isinstance(value, (int, float, np.integer, np.floating)):
            out[key] = ((), float(value))
    return out


def _events(ds: xr.Dataset, run: int) -> xr.Dataset | None:
    names = [name for name, var in ds.data_vars.items() if var.dims[:1] == ("event",)]
    if not names or ds.sizes.get("event", 0) == 0:
        return None
    events = ds[names].drop_vars([c for c in ds[names].coords if c not in ("axis",)])
    events = events.assign(event_run=("event", np.full(ds.sizes["event"], run)))
    return events


def _stacked(parts: list[xr.Dataset]) -> xr.Dataset:
    """The runs' time series and scalars along ``run``, on the union of their sample times;
    NaN where a run has no value (a failed or missing run has none at all)."""
    times = [p.time.values for p in parts if "time" in p.coords]
    union = np.unique(np.concatenate(times)) if times else np.zeros(0)
    shared = times and all(t.shape == times[0].shape and np.array_equal(t, times[0])
                           for t in times)
    if shared:
        union = times[0]
    names: dict[str, tuple] = {}
    for p in parts:
        for name, var in p.data_vars.items():
            names.setdefault(name, (var.dims, var.attrs))
    data = {}
    for name, (dims, attrs) in names.items():
        rows = []
        for p in parts:
            if name not in p:
                rows.append(np.full(union.size, np.nan) if dims else np.nan)
            elif dims:
                rows.append(p[name].astype(float).reindex(time=union).values)
            else:
                rows.append(float(p[name].values))
        data[name] = (("run", *dims), np.array(rows), attrs)
    coords = {"time": ("time", union, {"units": "s", "long_name": "time"})} if times else {}
    return xr.Dataset(data, coords=coords)


def _typed(values: list[Any]) -> np.ndarray:
    """A coordinate of the swept values: numbers as floats (or ints), else strings."""
    if all(isinstance(v, bool) for v in values):
        return np.array(values, dtype=bool)
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=int if all(isinstance(v, int) for v in values)
                        else float)
    return np.array([str(v) for v in values], dtype=object)


def collect(path: str | os.PathLike) -> xr.Dataset:
    """Every job of the sweep folder ``path`` along ``run`` (see the module docstring)."""
    sweep_dir = Path(path)
    if not sweep_dir.is_dir():
        raise ConfigError(f"{sweep_dir}: no such sweep folder")
    jobs, keys = _jobs(sweep_dir)
    runs, statuses, errors, parts, events = [], [], [], [], []
    for number, _overrides in jobs.items():
        status, error, ds = _load(sweep_dir / str(number))
        runs.append(number)
        statuses.append(status)
        errors.append(error)
        parts.append(_kept(ds) if ds is not None else xr.Dataset())
        if ds is not None and (found := _events(ds, number)) is not None:
            events.append(found)
    data = _stacked(parts)
    coords: dict[str, Any] = {"run": ("run", np.array(runs))}
    settings = [sweeps.values(o) for o in jobs.values()]
    for key in keys:
        coords[key] = ("run", _typed([s.get(key) for s in settings]),
                       {"long_name": f"swept setting {key}"})
    coords["status"] = ("run", np.array(statuses, dtype=object),
                        {"long_name": "complete, incomplete, failed or missing"})
    coords["error"] = ("run", np.array(errors, dtype=object),
                       {"long_name": "the error line of a failed run"})
    coords["job_dir"] = ("run", np.array([str(sweep_dir / str(r)) for r in runs],
                                         dtype=object), {"long_name": "the job's run folder"})
    data = data.drop_vars([k for k in keys if k in data.data_vars])  # the setting itself wins
    data = data.assign_coords(coords)
    if events:
        data = xr.merge([data, xr.concat(events, dim="event", data_vars="all",
                                         coords="minimal", compat="override", join="outer")],
                        compat="no_conflicts", join="outer", combine_attrs="override")
    data.attrs = {"title": f"biofilm-ib sweep {sweep_dir}", "Conventions": "CF-1.12",
                  "sweep_dir": str(sweep_dir), "swept": " ".join(keys),
                  "runs": len(runs), **{s: statuses.count(s)
                                        for s in (COMPLETE, INCOMPLETE, FAILED, MISSING)}}
    return data


def _summary(ds: xr.Dataset) -> pd.DataFrame:
    """Per run: the detachment summary and the final state."""
    out = pd.DataFrame(index=pd.Index(ds.run.values, name="run"))

    def last(name: str) -> np.ndarray:
        if name not in ds:
            return np.full(ds.sizes["run"], np.nan)
        values = ds[name].values
        valid = ~np.isnan(values)
        index = np.where(valid.any(axis=1), valid.shape[1] - 1 - np.argmax(valid[:, ::-1],
                                                                            axis=1), 0)
        picked = values[np.arange(values.shape[0]), index]
        return np.where(valid.any(axis=1), picked, np.nan)

    out["first_detachment_time"] = ds["first_detachment_time"].values \
        if "first_detachment_time" in ds else np.nan
    out["detached_fraction"] = last("detached_fraction")
    bodies = sorted(name.removeprefix("detachment_time_") for name in ds.data_vars
                    if name.startswith("detachment_time_") and ds[name].dims == ("run",))
    for body in bodies:  # scenes with two or more attached bodies
        out[f"detachment_time_{body}"] = ds[f"detachment_time_{body}"].values
        out[f"detached_fraction_{body}"] = last(f"detached_fraction_{body}")
    out["broken_links"] = last("broken_links")
    eroded = np.zeros(ds.sizes["run"])
    sloughed = np.zeros(ds.sizes["run"])
    if "event_run" in ds:
        position = {r: i for i, r in enumerate(ds.run.values)}
        floor = ds.event_origin.values == "floor"
        for run, kind, mass in zip(ds.event_run.values[floor], ds.event_kind.values[floor],
                                   ds.event_mass_fraction.values[floor], strict=True):
            (eroded if kind == "erosion" else sloughed)[position[run]] += mass
    out["eroded_fraction"] = eroded
    out["sloughed_fraction"] = sloughed
    anchor = [name for name in ds.data_vars if name.startswith("anchor_force_")]
    if anchor:
        magnitude = np.sqrt(sum(ds[name].values ** 2 for name in anchor))
        out["peak_anchor_force"] = np.nanmax(np.where(np.isnan(magnitude), -np.inf,
                                                      magnitude), axis=1)
        out.loc[np.isinf(out["peak_anchor_force"]), "peak_anchor_force"] = np.nan
    if "wall_clock_seconds" in ds:
        out["wall_clock_seconds"] = ds["wall_clock_seconds"].values
    missing = ds.status.values != COMPLETE
    out.loc[missing & ~np.isfinite(out["detached_fraction"]), ["eroded_fraction",
                                                              "sloughed_fraction"]] = np.nan
    return out


def to_frame(ds: xr.Dataset, at: str = "final") -> pd.DataFrame:
    """A tidy table of a collected sweep: one row per run (``at="final"``: the swept settings,
    ``status``, ``error`` and the detachment summary — ``first_detachment_time`` (s),
    ``detached_fraction`` at the end, per attached body (when there are two or more)
    ``detachment_time_NAME`` (s) and ``detached_fraction_NAME``, ``eroded_fraction`` and
    ``sloughed_fraction`` (mass fractions of the attached biomass lost to the floor as erosion
    and as sloughing),
    ``peak_anchor_force`` (N/m in 2D, N in 3D), ``broken_links``, ``wall_clock_seconds``),
    or one row per run and sample time (``at="all"``: the settings and every time series)."""
    settings = [c for c in ds.coords if c not in ("run", "time", "axis")
                and ds[c].dims == ("run",) and c not in ("job_dir",)]
    columns = pd.DataFrame({c: ds[c].values for c in settings},
                           index=pd.Index(ds.run.values, name="run"))
    if at == "final":
        return columns.join(_summary(ds)).reset_index()
    if at == "all":
        series = [name for name, var in ds.data_vars.items() if var.dims == ("run", "time")]
        frame = ds[series].drop_vars([c for c in ds[series].coords
                                      if c not in ("run", "time")]).to_dataframe()
        return frame.reset_index().merge(columns.reset_index(), on="run")
    raise ValueError(f'to_frame: at={at!r}; allowed are "final" and "all"')
