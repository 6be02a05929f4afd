"""Issue 17's numbers: the virtual rheometer on the built-in laws, and a fit to a creep data
set, in one command (about 15 minutes on the 2-core machine)::

    .venv/bin/python studies/rheology/study.py [--skip-fit]

Each test runs through ``biofilm-ib-rheology`` (a Hydra multirun, gathered and drawn), in
folders under ``runs/`` next to this file (not committed); the table of what they measured is
written to ``study.csv`` and ``study.md``, the figures to ``sweep.png`` (the five-frequency
Maxwell sweep) and ``fit.png`` (the fit and its simulated creep).
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from biofilm_ib.frontends.study import command, markdown_table, write_table
from biofilm_ib.numerics.reference import jeffreys_complex_modulus, jeffreys_compliance
from biofilm_ib.plugin import OPEN

HERE = Path(__file__).resolve().parent
RUNS = HERE / "runs"
RHEOLOGY = "biofilm-ib-rheology"
MU = 998.3 * 1.004e-6  # Pa s, shear_layer's water
AFFINE = ["scene.network.perturbation=0"]  # the unperturbed lattice deforms affinely


def rheology(name: str, *args: str) -> tuple[xr.Dataset, float]:
    """Run one ``biofilm-ib-rheology`` command into ``runs/NAME``; its dataset and wall time."""
    folder = RUNS / name
    shutil.rmtree(folder, ignore_errors=True)
    wall = command([*args, "--dir", folder], RHEOLOGY, capture=True).wall_s
    with xr.open_dataset(folder / "rheology.nc", **OPEN) as ds:
        return ds.load(), wall


#: the fit's simulated creep: 20 minutes on the layer twice as fine as the grid (the d0 = h
#: network's strain wanders under a load this long: studies/calibration/README.md), at a
#: stress of 1 mPa (a peak strain of 2e-4) whose slip bound is a step of 0.5 s
FIT = ["spring=jeffreys", "integrator=implicit", "scene=shear_layer_fine", "--stress", "1e-3"]


def row(check: str, measured: float, expected: float, wall: float, command: str) -> dict:
    return {"check": check, "measured": measured, "expected": expected,
            "deviation": measured / expected - 1.0, "wall_s": wall, "command": command}


def markdown(frame: pd.DataFrame) -> str:
    """The table of study.md: a row per check."""
    shown = frame[["check", "measured", "expected", "deviation", "wall_s"]].rename(
        columns={"wall_s": "wall (s)"})
    return markdown_table(shown, align="lrrrr", formats={
        "measured": ".4g", "expected": ".4g", "deviation": "+.1%", "wall (s)": ".0f"})



def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-fit", action="store_true", help="leave out the 20-minute "
                        "creep of the fitted law (20 to 30 minutes of wall time)")
    args = parser.parse_args()
    RUNS.mkdir(exist_ok=True)
    rows = []

    # 1. a five-frequency Maxwell sweep in 2D: G' and G'' against the closed form
    maxwell = ["spring=jeffreys", "spring.G=1", "spring.viscosity=0",
               "spring.relaxation_time=0.05", *AFFINE]
    omegas = "2,6.325,20,63.25,200"
    ds, wall = rheology("maxwell_sweep", "oscillation", "--omega", omegas, *maxwell)
    shutil.copy(RUNS / "maxwell_sweep" / "rheology.png", HERE / "sweep.png")
    w = ds.frequency.values
    model = jeffreys_complex_modulus(w, 1.0, 0.0, 0.05, MU)
    line = f"biofilm-ib-rheology oscillation --omega {omegas} {' '.join(maxwell)}"
    for i, omega in enumerate(w):
        rows.append(row(f"Maxwell G' at omega = {omega:g}", ds.storage_modulus.values[i],
                        model.real[i], wall, line))
        rows.append(row(f"Maxwell G'' at omega = {omega:g}", ds.loss_modulus.values[i],
                        model.imag[i], wall, line))
    # the crossover: where G' = G'' on the log-log interpolation of the sweep
    gap = np.log(ds.storage_modulus.values) - np.log(ds.loss_modulus.values)
    k = int(np.flatnonzero(np.diff(np.sign(gap)))[0])
    crossing = np.exp(np.interp(0.0, gap[k:k + 2], np.log(w[k:k + 2])))
    exact = np.exp(np.interp(0.0, (np.log(model.real) - np.log(model.imag))[k:k + 2],
                             np.log(w[k:k + 2])))
    rows.append(row("Maxwell crossover omega (the model's, interpolated alike)", crossing,
                    exact, wall, line))
    rows.append(row("Maxwell crossover omega lambda", crossing * 0.05, 1.0, wall, line))

    # 2. Hookean G' in 2D and 3D, and the linear regime (four times the amplitude)
    hookean = ["spring.G=1", *AFFINE]
    for scene in ("shear_layer", "shear_layer3d"):
        ds, wall = rheology(f"hookean_{scene}", "oscillation", "--omega", "62.83",
                            f"scene={scene}", "scene.lid.U=6e-4,2.4e-3", *hookean)
        line = (f"biofilm-ib-rheology oscillation --omega 62.83 scene={scene} "
                   f"scene.lid.U=6e-4,2.4e-3 {' '.join(hookean)}")
        rows.append(row(f"Hookean G' ({scene})", ds.storage_modulus.values[0], 1.0, wall,
                        line))
        rows.append(row(f"Hookean G'' ({scene}): the water's omega mu",
                        ds.loss_modulus.values[0], 62.83 * MU, wall, line))
        rows.append(row(f"Hookean G' at 4x the strain amplitude ({scene}; strains "
                        f"{ds.strain_amplitude.values[0]:.3g}, "
                        f"{ds.strain_amplitude.values[1]:.3g})",
                        ds.storage_modulus.values[1], ds.storage_modulus.values[0], wall,
                        line))

    # 3. Kelvin-Voigt in oscillation (implicit: the stiff dashpot at the flow's step)
    kv = ["spring=jeffreys", "spring.G=1", "spring.viscosity=0.01",
          "spring.relaxation_time=1e12", "integrator=implicit", *AFFINE]
    ds, wall = rheology("kelvin_voigt", "oscillation", "--omega", "20", *kv)
    line = f"biofilm-ib-rheology oscillation --omega 20 {' '.join(kv)}"
    rows.append(row("Kelvin-Voigt G'", ds.storage_modulus.values[0], 1.0, wall, line))
    rows.append(row("Kelvin-Voigt G'' = omega (eta + mu)", ds.loss_modulus.values[0],
                    20 * (0.01 + MU), wall, line))

    # 4. creep and recovery against the closed forms (the calibrated, perturbed layer)
    for name, law, until, duration, extra in (
            ("maxwell_creep", ["spring=jeffreys", "spring.G=1", "spring.viscosity=0",
                               "spring.relaxation_time=0.5"], 1.0, 1.5, []),
            ("kelvin_voigt_creep", ["spring=jeffreys", "spring.G=1", "spring.viscosity=0.05",
                                    "spring.relaxation_time=1e12", "integrator=implicit",
                                    "dt=1e-3"], None, 0.6, [])):
        options = ["creep", "--stress", "0.01", "--duration", str(duration)]
        if until is not None:
            options += ["--until", str(until)]
        ds, wall = rheology(name, *options, *law, *extra)
        t = ds.time.values
        lam = float(law[3].split("=")[1])
        eta = float(law[2].split("=")[1])

        def J(x, eta=eta, lam=lam):
            return jeffreys_compliance(x, 1.0, eta, lam if lam < 1e11 else np.inf, MU)

        step = J(t) if until is None else J(t) - np.where(t > until,
                                                           J(np.maximum(t - until, 0)), 0)
        start = 20 * float(ds.attrs["gap_time"])  # after the gap's start-up, and its restart
        late = (t > start) & ((t <= until) | (t > until + start) if until else True)
        deviation = np.abs(ds.compliance.values[0][late] / step[late] - 1.0).max()
        line = f"biofilm-ib-rheology {' '.join(options)} {' '.join(law)}"
        rows.append({"check": f"{name}: largest deviation of J from the closed form after "
                              f"the gap's start-up", "measured": deviation, "expected": 0.0,
                     "deviation": deviation, "wall_s": wall, "command": line})
        if until is not None:
            rows.append(row(f"{name}: recovered share of the strain",
                            ds.recovered_fraction.values[0], 1.0 / (1.0 + until / lam), wall,
                            line))

    # 5. a long Hookean creep (3e6 mu / G) on the layer twice as fine as the grid: it holds
    # J = 1/G, where the d0 = h layer's strain wanders (studies/calibration/README.md)
    options = ["creep", "--stress", "0.02", "--duration", "30", "spring.G=100",
               "integrator=implicit", "scene=shear_layer_fine", "dt=0.5"]
    ds, wall = rheology("long_hookean_creep", *options)
    t, J = ds.time.values, ds.compliance.values[0]
    line = f"biofilm-ib-rheology {' '.join(options)}"
    rows.append(row("long Hookean creep (shear_layer_fine, G = 100 Pa, 30 s): J G at the end",
                    J[-1] * 100.0, 1.0, wall, line))
    late = t >= 2.0
    rows.append({"check": "long Hookean creep: the strain's drift from 2 s to 30 s",
                 "measured": J[late].max() / J[late].min() - 1.0, "expected": 0.0,
                 "deviation": J[late].max() / J[late].min() - 1.0, "wall_s": wall,
                 "command": line})

    # 6. the fit to the made creep data set, and the fitted law's simulated 20-minute creep
    if not args.skip_fit:
        folder = RUNS / "fit"
        shutil.rmtree(folder, ignore_errors=True)
        done = command(["fit", HERE / "creep_data.csv", *FIT, "--dir", folder], RHEOLOGY,
                       capture=True)
        wall = done.wall_s
        print(done.stdout)
        shutil.copy(folder / "rheology.png", HERE / "fit.png")
        table = pd.read_csv(folder / "fit.csv")
        table.to_csv(HERE / "fit_table.csv", index=False)
        fitted = dict(item.split("=") for item in
                      done.stdout.splitlines()[0].split(": ", 1)[1].split(" (")[0].split())
        line = f"biofilm-ib-rheology fit studies/rheology/creep_data.csv {' '.join(FIT)}"
        for name, made in (("G", 10.0), ("viscosity", 300.0), ("relaxation_time", 1080.0)):
            rows.append(row(f"fit: {name} (the data set was made with {made:g})",
                            float(fitted[name]), made, wall, line))
        for limit in (60.0, 1200.0):
            part = table[table.time_s <= limit]
            worst = float(np.abs(part.simulated_vs_data).max())
            rows.append({"check": f"fit: the fitted law's simulated creep against the data, "
                                  f"largest deviation up to {limit:g} s", "measured": worst,
                         "expected": 0.0, "deviation": worst, "wall_s": wall,
                         "command": line})

    frame = pd.DataFrame(rows)
    print(write_table(frame, HERE / "study.md", markdown(frame)), end="")


if __name__ == "__main__":
    main()
