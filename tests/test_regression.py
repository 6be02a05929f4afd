"""``integrator=euler`` reproduces what the code computed before the core was reshaped.

The reference (``tests/regression/``) was computed at commit 62092f5 by the old time loop.  The
reshaped loop does the same arithmetic in the same order, so the results agree to round-off;
1e-12 relative (in the 2-norm over all particles or grid nodes) leaves room for a different
but equivalent summation order in a library, nothing more: a changed step (say, a force taken
before instead of after breakage) moves the particles by 1e-6 relative or more.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import biofilm_ib

REFERENCE = Path(__file__).resolve().parent / "regression" / "euler_reference.npz"
CASES = {
    # the steps the scenes had then (now dt: auto)
    "conceptual_fft": ["scene=conceptual", "solver=fft", "duration=0.1", "dt=2.5e-4"],
    "conceptual_adi": ["scene=conceptual", "solver=projection_adi", "duration=0.1", "dt=2.5e-4"],
    "conceptual_breaking": ["scene=conceptual", "solver=fft", "duration=0.1", "dt=2.5e-4",
                            "breakage.factor=1.02"],
    "floc3d_fft": ["scene=floc3d", "solver=fft", "duration=0.03", "dt=1e-3"],
}
TOLERANCE = 1e-12


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


@pytest.mark.parametrize("case", list(CASES))
def test_euler_reproduces_the_results_before_the_reshaping(case):
    with np.load(REFERENCE) as ref:
        reference = {k.split(".", 1)[1]: ref[k] for k in ref.files if k.startswith(case + ".")}
    sim = biofilm_ib.make_simulation(biofilm_ib.compose(CASES[case] + ["integrator=euler"]))
    sim.run()
    state = sim.state
    np.testing.assert_array_equal(state.links.alive, reference["alive"])
    assert _relative(state.positions, reference["positions"]) < TOLERANCE
    velocity = sim.weights(state.positions).interpolate(state.velocity, sim.lid(state.t))
    assert _relative(velocity, reference["particle_velocity"]) < TOLERANCE
    for c, u in enumerate(state.velocity):
        sampled = u[::2, ::2, ::2] if u.ndim == 3 else u
        assert _relative(sampled, reference[f"velocity_{c}"]) < TOLERANCE, c
