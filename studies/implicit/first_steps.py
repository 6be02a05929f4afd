"""The cost of ``integrator=implicit`` against ``euler`` on the conceptual colony, per stiffness.

For each G, the first steps of both integrators at ``dt: auto`` (implicit: the flow's step;
euler: its stiffness bound), timed in this process: the step, the mean GMRES iterations of the
implicit solve and the wall time per simulated second.  A first measurement of issue 16, not its
full study (that needs a preconditioner, see README.md here)::

    .venv/bin/python studies/implicit/first_steps.py [--G 1 10 100 1000] [--steps 10]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import biofilm_ib


def measure(G: float, integrator: str, steps: int) -> dict[str, float]:
    """dt, mean iterations and wall time per simulated second over ``steps`` steps."""
    overrides = ["scene=conceptual", f"spring.G={G}", f"integrator={integrator}",
                 "integrator.max_iterations=1000" if integrator == "implicit" else "dt=auto"]
    sim = biofilm_ib.make_simulation(biofilm_ib.compose(overrides))
    start = time.perf_counter()
    for _ in range(steps):
        sim.advance()
    wall = time.perf_counter() - start
    iterations = getattr(sim.integrator, "iterations", None) or [0]
    return {"dt": sim.time_step.at(0.0), "iterations": float(np.mean(iterations)),
            "per_second": wall / sim.state.t}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--G", type=float, nargs="+", default=[1.0, 10.0, 100.0, 1000.0])
    parser.add_argument("--steps", type=int, default=10, help="implicit steps (euler: 30x)")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    print("| G (Pa) | implicit dt (s) | mean iterations | implicit s/s | euler dt (s) | "
          "euler s/s |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: |")
    for G in args.G:
        a = measure(G, "implicit", args.steps)
        b = measure(G, "euler", 30 * args.steps)
        print(f"| {G:g} | {a['dt']:.3g} | {a['iterations']:.0f} | {a['per_second']:.3g} | "
              f"{b['dt']:.3g} | {b['per_second']:.3g} |")


if __name__ == "__main__":
    main()
