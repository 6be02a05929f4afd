"""The CF rules a result file and a collected sweep keep (checked on the written bytes with
netCDF4, as a CF checker reads them): a coordinate variable has no ``_FillValue`` (CF 2.5.1),
every variable has a ``long_name`` or ``standard_name`` (3.3), and ``flag_values`` have the
type of their variable (3.5).  The IOOS compliance checker's cf:1.11 suite finds nothing else
in either but the time axes' units (see docs/results.md)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import netCDF4
import numpy as np
import pytest

import biofilm_ib
from biofilm_ib.output import write_atomic

CLI = str(Path(sys.executable).with_name("biofilm-ib"))


def _cf_problems(path: Path) -> list[str]:
    problems = []
    with netCDF4.Dataset(path) as nc:
        for name, var in nc.variables.items():
            attrs = var.ncattrs()
            if var.dimensions == (name,) and "_FillValue" in attrs:
                problems.append(f"{name}: a coordinate variable with a _FillValue")
            if "long_name" not in attrs and "standard_name" not in attrs:
                problems.append(f"{name}: neither long_name nor standard_name")
            if "flag_values" in attrs and np.asarray(var.flag_values).dtype != var.dtype:
                problems.append(f"{name}: flag_values {np.asarray(var.flag_values).dtype}, "
                                f"the variable {var.dtype}")
    return problems


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cf")
    cfg = biofilm_ib.compose(["scene=conceptual", "duration=0.004", "observers.figure=false"])
    biofilm_ib.run(cfg, outdir=folder / "run", progress=False)
    done = subprocess.run([CLI, "--multirun", "scene=floc_shear", "duration=0.002", "seed=0,1",
                           "observers.progress=false", "observers.figure=false",
                           "hydra.sweep.dir=sweep"], cwd=folder, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    write_atomic(biofilm_ib.collect(folder / "sweep"), folder / "sweep.nc")
    return folder


def test_a_result_keeps_the_cf_rules(written):
    assert _cf_problems(written / "run" / "result.nc") == []


def test_a_collected_sweep_keeps_the_cf_rules(written):
    assert _cf_problems(written / "sweep.nc") == []
