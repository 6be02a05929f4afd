"""The rheometer at the stiffness of real biofilms (issue 31): Hookean layers from 10 Pa to
10 kPa in 2D (the affine layer at d0 = h, the fine affine one at d0 = h / 2 and the calibrated
fine one, perturbed) and 3D (the fine affine layer at d0 = 0.94 h; the coarse one at d0 =
sqrt(2) h to 1 kPa, where the gap's flow seeps into it), a Maxwell layer at 100 Pa at three
frequencies around its crossover, against the continuum model, and the calibrated fine layer's
loss against its lattice's disorder::

    .venv/bin/python studies/rheology/stiffness.py [--G3d 10 100 1000 10000] [--parts ...]
        [--again]

Every test runs through ``biofilm-ib-rheology oscillation`` at 63 rad/s (the Maxwell sweep at
``omega lambda`` = 0.32, 1 and 3.2), ``integrator=implicit`` at the flow's step, into folders
under ``runs/`` (not committed; a sweep that ran to its end with the same command is read, not
run again, unless ``--again``); writes ``stiffness.csv`` / ``stiffness.md`` and
``disorder.csv`` / ``disorder.md``.  The bounds are the issue's: G' within 5 % of G and G''
within 2 % of ``|G*|`` of the model (the water's ``omega mu`` beside the Hookean layer), the
Maxwell moduli within 10 %.  About an hour on the 2-core machine, most of it the 3D layers (no
preconditioner fits them: the fine layer at 10 kPa takes about 160 Krylov iterations a step).
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from biofilm_ib.frontends.study import command, markdown_table, write_table
from biofilm_ib.numerics.reference import jeffreys_complex_modulus
from biofilm_ib.plugin import OPEN

HERE = Path(__file__).resolve().parent
RUNS = HERE / "runs"
MU = 998.3 * 1.004e-6  # Pa s, the water of the shear layers
OMEGA = 63.0
#: the layers: name -> the overrides that choose it
LAYERS = {"2D affine": ["scene=shear_layer", "scene.network.perturbation=0"],
          "2D fine affine": ["scene=shear_layer_fine", "scene.network.perturbation=0",
                             "scene.network.coefficient=null"],
          "2D fine (calibrated)": ["scene=shear_layer_fine"],
          "3D affine": ["scene=shear_layer3d", "scene.network.perturbation=0"],
          "3D fine affine": ["scene=shear_layer3d_fine", "scene.network.perturbation=0"]}
#: the moduli (Pa) of the coarse 3D layer
COARSE_3D = [10.0, 100.0, 1000.0]
#: the 3D layers' sweeps run two jobs at a time
PARALLEL = ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"]
#: the fine layer's loss against its disorder: the lattice's random perturbation (shares of
#: d0) at DISORDER_G Pa
PERTURBATIONS = [0.0, 0.2, 0.4, 0.8]
DISORDER_G = 10.0
MAXWELL = {"G": 100.0, "relaxation_time": 0.05}
#: run every sweep again (``--again``), not only those that did not run to their end
AGAIN = False


def oscillation(name: str, omegas: list[float], *overrides: str) -> tuple[xr.Dataset, float,
                                                                         str]:
    """One ``biofilm-ib-rheology oscillation`` sweep into ``runs/NAME``: its dataset, wall
    time and command line.  A sweep that ran to its end with the same command line is read,
    not run again (``--again`` runs every one)."""
    folder = RUNS / name
    args = ["oscillation", "--omega", ",".join(f"{w:g}" for w in omegas), *overrides]
    line = "biofilm-ib-rheology " + " ".join(args)
    done = folder / "command.txt"
    if AGAIN or not (done.exists() and (folder / "rheology.nc").exists()
                     and done.read_text().splitlines()[0] == line):
        shutil.rmtree(folder, ignore_errors=True)
        wall = command([*args, "--dir", folder], "biofilm-ib-rheology", capture=True).wall_s
        done.write_text(f"{line}\n{wall}\n")
    wall = float(done.read_text().splitlines()[1])
    with xr.open_dataset(folder / "rheology.nc", **OPEN) as ds:
        return ds.load(), wall, line


def hookean_rows(layer: str, moduli: list[float]) -> list[dict]:
    """A row per modulus of one layer: G' against G and G'' against the water's loss."""
    name = "_".join(layer.replace("(", "").replace(")", "").split())
    parallel = PARALLEL if layer.startswith("3D") else []
    ds, wall, line = oscillation(f"stiffness_{name}", [OMEGA], *LAYERS[layer],
                                 "integrator=implicit",
                                 f"spring.G={','.join(f'{g:g}' for g in moduli)}", *parallel)
    rows = []
    for i, G in enumerate(ds["spring.G"].values if "spring.G" in ds.coords else moduli):
        model = jeffreys_complex_modulus(OMEGA, float(G), mu=MU)
        row = measured(f"Hookean, {layer}", float(G), OMEGA, ds, i, model,
                       wall / len(moduli), line)
        row["within"] = abs(row["G_prime_error"]) <= 0.05 and \
            abs(row["G_second_error_of_G_star"]) <= 0.02
        rows.append(row)
    return rows


def measured(test: str, G: float, omega: float, ds: xr.Dataset, i: int, model: complex,
             wall: float, line: str) -> dict:
    """The row of run ``i`` of a gathered test beside its ``model`` (Pa)."""
    storage, loss = float(ds.storage_modulus.values[i]), float(ds.loss_modulus.values[i])
    return {"test": test, "G_Pa": G, "omega": omega, "G_prime": storage, "G_second": loss,
            "model_G_prime": model.real, "model_G_second": model.imag,
            "G_prime_error": storage / model.real - 1.0,
            "G_second_error_of_G_star": (loss - model.imag) / abs(model),
            "strain": float(ds.strain_amplitude.values[i]), "wall_s": wall, "command": line}


def maxwell_rows() -> list[dict]:
    """The Maxwell layer at 100 Pa, lambda = 50 ms, at omega lambda = 0.32, 1 and 3.2."""
    law = ["spring=jeffreys", f"spring.G={MAXWELL['G']:g}", "spring.viscosity=0",
           f"spring.relaxation_time={MAXWELL['relaxation_time']:g}", "integrator=implicit"]
    omegas = [6.325, 20.0, 63.25]
    ds, wall, line = oscillation("stiffness_maxwell", omegas, *LAYERS["2D affine"], *law)
    rows = []
    for i, omega in enumerate(ds.frequency.values):
        model = jeffreys_complex_modulus(float(omega), MAXWELL["G"], 0.0,
                                         MAXWELL["relaxation_time"], MU)
        row = measured("Maxwell, 2D affine", MAXWELL["G"], float(omega), ds, i, model,
                       wall / len(omegas), line)
        row["within"] = abs(row["G_prime_error"]) <= 0.10 and \
            abs(row["G_second"] / model.imag - 1.0) <= 0.10
        rows.append(row)
    return rows


def disorder_rows() -> list[dict]:
    """The calibrated fine layer at ``DISORDER_G`` with its lattice perturbed by each of
    ``PERTURBATIONS``: where its loss beyond the water's comes from."""
    ds, wall, line = oscillation(
        "stiffness_disorder", [OMEGA], "scene=shear_layer_fine", "integrator=implicit",
        f"spring.G={DISORDER_G:g}",
        f"scene.network.perturbation={','.join(f'{v:g}' for v in PERTURBATIONS)}")
    model = jeffreys_complex_modulus(OMEGA, DISORDER_G, mu=MU)
    rows = []
    for i, perturbation in enumerate(PERTURBATIONS):
        row = measured(f"Hookean, 2D fine, perturbation {perturbation:g}", DISORDER_G, OMEGA,
                       ds, i, model, wall / len(PERTURBATIONS), line)
        row["perturbation"] = perturbation
        rows.append(row)
    return rows


def markdown(frame: pd.DataFrame) -> str:
    shown = frame[["test", "G_Pa", "omega", "G_prime", "G_second", "model_G_second",
                   "G_prime_error", "G_second_error_of_G_star", "within", "wall_s"]].rename(
        columns={"G_Pa": "G (Pa)", "omega": "omega (rad/s)", "G_prime": "G' (Pa)",
                 "G_second": "G'' (Pa)", "model_G_second": "model G'' (Pa)",
                 "G_prime_error": "G' / model - 1", "wall_s": "wall (s)",
                 "G_second_error_of_G_star": "(G'' - model) / |G*|"})
    return markdown_table(shown, align="lrrrrrrrlr", formats={
        "G (Pa)": ".4g", "omega (rad/s)": ".4g", "G' (Pa)": ".4g", "G'' (Pa)": ".4g",
        "model G'' (Pa)": ".4g", "G' / model - 1": "+.2%", "(G'' - model) / |G*|": "+.2%",
        "wall (s)": ".0f"})


def moduli(layer: str, args: argparse.Namespace) -> list[float]:
    """The moduli (Pa) a layer is tested at: ``--G`` in 2D, ``--G3d`` on the fine 3D layer,
    and on the coarse one ``COARSE_3D`` (its seepage; beyond 1 kPa a 10 kPa test takes 20
    minutes to show the same)."""
    if layer == "3D affine":
        return COARSE_3D
    return args.G3d if layer.startswith("3D") else args.G


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--G", type=float, nargs="+", default=[10, 100, 1000, 10000],
                        help="moduli (Pa) of the 2D layers")
    parser.add_argument("--G3d", type=float, nargs="+", default=[10, 100, 1000, 10000],
                        help="moduli (Pa) of the fine 3D layer (unpreconditioned in 3D: the "
                             "10 kPa one takes about 200 Krylov iterations a step)")
    parts = [*LAYERS, "Maxwell", "disorder"]
    parser.add_argument("--parts", nargs="+", choices=parts, default=parts,
                        help="run only these sweeps (the tables are written when all run)")
    parser.add_argument("--again", action="store_true",
                        help="run every sweep again, also those that ran to their end")
    args = parser.parse_args()
    global AGAIN
    AGAIN = args.again
    RUNS.mkdir(exist_ok=True)
    rows, disorder = [], []
    for part in args.parts:
        if part == "Maxwell":
            rows += maxwell_rows()
        elif part == "disorder":
            disorder = disorder_rows()
        else:
            rows += hookean_rows(part, moduli(part, args))
    if set(args.parts) != set(parts):
        return
    frame = pd.DataFrame(rows)
    frame["G_prime_error"] = frame["G_prime_error"].astype(float)
    print(write_table(frame, HERE / "stiffness.md", markdown(frame)), end="")
    print(f"{int(np.sum(frame.within))} of {len(frame)} within the issue's bounds")
    disorder = pd.DataFrame(disorder)
    shown = disorder[["perturbation", "G_prime", "G_second", "model_G_second",
                      "G_second_error_of_G_star", "wall_s"]].rename(columns={
                          "G_prime": "G' (Pa)", "G_second": "G'' (Pa)",
                          "model_G_second": "water's omega mu (Pa)", "wall_s": "wall (s)",
                          "G_second_error_of_G_star": "(G'' - omega mu) / |G*|"})
    print(write_table(disorder, HERE / "disorder.md", markdown_table(
        shown, align="rrrrrr", formats={"perturbation": "g", "G' (Pa)": ".4g",
                                       "G'' (Pa)": ".4g", "water's omega mu (Pa)": ".4g",
                                       "(G'' - omega mu) / |G*|": "+.2%",
                                       "wall (s)": ".0f"})), end="")


if __name__ == "__main__":
    main()
