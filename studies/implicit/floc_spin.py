"""The rigid limit: a stiff floc in shear (``floc_shear``, shear rate 10 1/s) should spin as a
rigid disk does, at -gammadot / 2 = -5 rad/s less the walls' ~5 %; the spin rate measured here
is the least-squares rotation of the particles about their centroid over the second half of the
run.  ``implicit`` at the flow's step, a quarter and a sixteenth of it, against ``euler`` at
``dt: auto``::

    .venv/bin/python studies/implicit/floc_spin.py [--G 100 1000 10000] [--duration 0.0234]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import biofilm_ib


def spin_rate(overrides: list[str], duration: float) -> tuple[float, int, float]:
    """(spin rate in rad/s, steps, wall seconds) of the floc over ``duration``."""
    sim = biofilm_ib.make_simulation(biofilm_ib.compose(
        ["scene=floc_shear", f"duration={duration}", *overrides]))
    x0 = sim.state.positions.copy()
    r0 = x0 - x0.mean(axis=0)
    times, angles = [], []
    start = time.perf_counter()
    while not sim.finished:
        sim.advance()
        r = sim.state.positions - sim.state.positions.mean(axis=0)
        angles.append(np.arctan2(np.sum(r0[:, 0] * r[:, 1] - r0[:, 1] * r[:, 0]),
                                 np.sum(r0 * r)))
        times.append(sim.state.t)
    half = len(times) // 2
    return float(np.polyfit(times[half:], angles[half:], 1)[0]), sim.n_steps, \
        time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--G", type=float, nargs="+", default=[100.0, 1000.0, 10000.0])
    parser.add_argument("--duration", type=float, default=0.0234375)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    print("| G (Pa) | integrator | dt | steps | spin (rad/s) | wall (s) |")
    print("| ---: | --- | --- | ---: | ---: | ---: |")
    flow = 1.5625e-3  # dt: auto of implicit on floc_shear over a long run (advective bound / 2)
    for G in args.G:
        cases = [("implicit", ["integrator=implicit", "integrator.max_iterations=2000",
                               f"dt={flow / k}"], f"{flow / k:.3g}") for k in (1, 4, 16)]
        if G <= 1000:
            cases.append(("euler", [], "auto"))
        for name, overrides, label in cases:
            rate, steps, wall = spin_rate([f"spring.G={G}", *overrides], args.duration)
            print(f"| {G:g} | {name} | {label} | {steps} | {rate:.3f} | {wall:.1f} |",
                  flush=True)


if __name__ == "__main__":
    main()
