"""The relaxing ellipse: area lost by t = 3 and oscillation period, against grid and integrator.

A zero-rest-length membrane released as an ellipse (semi-axes 0.35 and 0.178571) in the unit
periodic box relaxes, oscillating, toward the circle of the same area, radius 0.25 (scene
``relaxing_ellipse``, IBAMR's ``examples/IB/explicit/ex0`` geometry).  An incompressible flow
keeps the enclosed area exactly; what the discrete membrane loses is fluid leaking through it,
the best-known defect of the IB method.  For each grid N x N (dt = 0.016 / N, IBAMR's time step)
and integrator this prints the area at t = 0 and t = 3, the relative loss, the oscillation
period (twice the mean spacing of the zero crossings of ``a_x - a_z``), the final mean radius
and the wall time::

    .venv/bin/python studies/ellipse/relaxing_ellipse.py [--n 32 64 128] [--integrators ...]

The table it printed is in ``studies/ellipse/README.md``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import framework
from framework.reference import equal_area_radius

SEMI_AXES = (0.35, 0.25**2 / 0.35)  # scene relaxing_ellipse (configs/scene/relaxing_ellipse.yaml)
RADIUS = equal_area_radius(*SEMI_AXES)  # the circle of the ellipse's area, 0.25


def period(t: np.ndarray, signal: np.ndarray) -> float:
    """Twice the mean spacing of the zero crossings of ``signal`` (linear interpolation)."""
    s = signal - 0.0
    i = np.flatnonzero(np.sign(s[:-1]) * np.sign(s[1:]) < 0)
    crossings = t[i] - s[i] * (t[i + 1] - t[i]) / (s[i + 1] - s[i])
    if crossings.size < 2:
        return float("nan")
    return 2.0 * float(np.mean(np.diff(crossings)))


def measure(n: int, integrator: str, duration: float = 3.0, solver: str = "fft") -> dict:
    cfg = framework.compose(["scene=relaxing_ellipse", f"scene.domain.Nx={n}",
                             f"scene.domain.Nz={n}", f"dt={0.016 / n}", f"duration={duration}",
                             f"integrator={integrator}", f"solver={solver}",
                             "observers.figure=false", "observers.progress=false"])
    start = time.perf_counter()
    ds = framework.run(cfg)
    wall = time.perf_counter() - start
    area = ds.ellipse_area.values
    t = ds.time.values
    positions = None
    return {"n": n, "integrator": integrator, "points": int(ds.attrs["n_particles"]),
            "area0": float(area[0]), "area": float(area[-1]),
            "loss": 1.0 - float(area[-1] / area[0]),
            "period": period(t, ds.ellipse_semi_axis_x.values - ds.ellipse_semi_axis_z.values),
            "radius": float(np.sqrt(area[-1] / np.pi)), "wall": wall, "positions": positions}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[32, 64, 128])
    parser.add_argument("--integrators", nargs="+", default=["euler", "midpoint"])
    parser.add_argument("--duration", type=float, default=3.0)
    args = parser.parse_args()
    print("| N | integrator | points | dt | area(0) | area(3) | area lost (%) | period | "
          "radius(3) | wall (s) |")
    print("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n in args.n:
        for integrator in args.integrators:
            r = measure(n, integrator, args.duration)
            print(f"| {n} | {integrator} | {r['points']} | {0.016 / n:.3g} | {r['area0']:.6f} | "
                  f"{r['area']:.6f} | {100 * r['loss']:.3f} | {r['period']:.4f} | "
                  f"{r['radius']:.5f} | {r['wall']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
