"""Lab time: ``dt: auto`` following the particles in Stokes flow, and a flow cell's outlet.

The rule (``biofilm_ib.step.timestep.followed``) is checked on velocities with known answers:
a steady motion, where only the displacement bound and the ceiling hold the step, and an
exponential relaxation ``U0 exp(-t / tau)``, which backward Euler follows to a relative local
error ``FOLLOW_RELATIVE`` when ``dt`` is about ``2 FOLLOW_RELATIVE tau``.  A followed run is
checked against itself resumed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import biofilm_ib
from biofilm_ib.api import make_simulation
from biofilm_ib.step import timestep
from biofilm_ib.utils.state import decode, encode

QUIET = ["observers.figure=false", "observers.progress=false", "observers.snapshots=false"]
STOKES_CELL = ["scene=flow_cell", "integrator=implicit", "scene.fluid.advection=false",
               "spring=jeffreys", "spring.G=9.92", "spring.viscosity=299",
               "spring.relaxation_time=1079", *QUIET]
H = 1e-6  # m, a cell in the unit tests of the rule


def test_a_steady_motion_doubles_the_step_up_to_the_ceiling_and_the_displacement_bound():
    velocity = np.full((5, 2), 1e-6)  # m/s: 0.25 cells of 1 um in 0.25 s along each axis
    dt, first = 1e-3, 1e-3
    steps = []
    for _ in range(12):
        dt = timestep.followed(dt, first, 10.0, H, velocity, velocity)
        steps.append(dt)
    # doubled each step while the fastest particle moves at most FOLLOW_CELLS: 0.256 s would
    # move it 0.256 cells, so the step stops at 0.128 s (first times a power of two)
    assert steps[:3] == [2e-3, 4e-3, 8e-3]
    assert steps[-1] == pytest.approx(0.128)
    assert steps[-1] * 1e-6 / H <= timestep.FOLLOW_CELLS
    # the ceiling holds it too
    assert timestep.followed(0.064, first, 0.1, H, velocity, velocity) == 0.064


def test_a_relaxation_is_followed_at_a_step_of_its_time_scale(monkeypatch):
    # U = U0 exp(-t / tau), without the absolute floor (FOLLOW_ABSOLUTE cells): the local
    # error s^2 |dU/dt| / 2 <= FOLLOW_RELATIVE s |U| holds for s <= 2 FOLLOW_RELATIVE tau, so
    # the step settles in (FOLLOW_RELATIVE tau, 2 FOLLOW_RELATIVE tau]
    monkeypatch.setattr(timestep, "FOLLOW_ABSOLUTE", 0.0)
    tau, first = 2.0, 1e-4
    u0 = np.array([[1.0, 0.0], [0.5, 0.5]])  # m/s, cells of 1 um: far above the floor
    t, dt, before = 0.0, first, u0
    for _ in range(200):
        t += dt
        velocity = u0 * math.exp(-t / tau)
        dt_next = timestep.followed(dt, first, 1e9, 1e3, velocity, before)
        before, dt = velocity, dt_next
    bound = 2.0 * timestep.FOLLOW_RELATIVE * tau
    assert 0.5 * bound < dt <= bound * (1 + 1e-9)


def test_a_changing_step_halves_down_to_the_piece_s_first_and_no_further():
    before = np.zeros((3, 2))
    fast = np.full((3, 2), 1.0)  # the velocity jumps: the local error bound fails at any step
    assert timestep.followed(0.08, 0.01, 1.0, H, fast, before) == 0.01
    # a step too long for a particle (4 cells) is halved to a quarter of a cell, not below first
    assert timestep.shortened(0.08, 0.01, 4.0) == 0.01 * 2 ** 0
    assert timestep.shortened(0.08, 0.001, 4.0) == pytest.approx(0.005)


def test_a_velocity_that_flips_and_grows_halves_the_step_and_one_that_flips_keeps_it():
    """The signature of a mode the integrator leaves explicit (``oscillation.flips``): the
    velocity change reverses the last one and grows.  Such a step is halved though the bounds
    hold (the flipping particles are a few: their root mean square is small), and a step whose
    velocity still flips, decaying, is not doubled."""
    steady = np.full((50, 2), 1e-7)  # m/s: the bounds let the step double
    assert timestep.followed(0.01, 1e-3, 1.0, H, steady, steady) == 0.02
    last = np.zeros((50, 2))
    last[0] = [1e-7, 0.0]  # one particle's velocity changed by +1e-7 m/s over the step before
    flipping = steady.copy()
    flipping[0] -= [2e-7, 0.0]  # ... and now by -2e-7 m/s: reversed, growing
    assert timestep.followed(0.01, 1e-3, 1.0, H, flipping, steady, last=last) == 0.005
    assert timestep.followed(0.01, 0.01, 1.0, H, flipping, steady, last=last) == 0.01
    decaying = steady.copy()
    decaying[0] -= [0.5e-7, 0.0]  # reversed, shrinking: stable at this step, not doubled
    assert timestep.followed(0.01, 1e-3, 1.0, H, decaying, steady, last=last) == 0.01
    # the same change, not reversing the last, doubles it; so does one below round-off
    assert timestep.followed(0.01, 1e-3, 1.0, H, decaying, steady, last=-last) == 0.02
    assert timestep.followed(0.01, 1e-3, 1.0, H, steady + 1e-20 * (flipping - steady), steady,
                             last=1e-20 * last) == 0.02


@pytest.mark.parametrize("overrides, follows", [
    ([], True),
    (["scene.fluid.advection=true"], False),          # the CFL bound holds the step
    (["integrator=euler"], False),                     # the links' bounds hold it
    (["dt=1e-4"], False),                              # given
    (["solver=projection_adi"], False),                # Peaceman-Rachford rings at long steps
])
def test_which_runs_follow_the_particles(overrides, follows):
    sim = make_simulation(biofilm_ib.compose([*STOKES_CELL, "duration=10", *overrides]))
    assert sim.time_step.follows is follows
    assert ("following the particles" in sim.time_step.describe()) is follows
    if follows:
        assert sim.time_step.ceiling == pytest.approx(10.0 / timestep.MIN_STEPS)


def test_an_oscillating_ceiling_does_not_follow_the_particles():
    sim = make_simulation(biofilm_ib.compose([
        "scene=shear_layer", "integrator=implicit", "scene.lid.omega=63", *QUIET]))
    assert not sim.time_step.follows


def test_a_followed_flow_cell_reaches_its_ceiling_in_a_fraction_of_the_schedule_s_steps():
    """The fitted Jeffreys colony at 0.1 Pa in Stokes flow for 4 s: the slip bound's step is
    0.31 ms (12 771 steps); followed, it doubles towards the ceiling (40 ms)
    within the first second, a few hundred steps in all."""
    ds = biofilm_ib.run(biofilm_ib.compose([*STOKES_CELL, "duration=4.0",
                                            "scene.drive.value=0.1"]), progress=False)
    assert ds.attrs["complete"] == 1
    assert "following the particles" in ds.attrs["dt_choice"]
    assert ds.attrs["steps"] < 12771 / 20
    # the metrics sample after the first step past each duration / 200, landing on none (a
    # landing time would halve every followed step near the ceiling duration / 100)
    assert 100 <= ds.sizes["time"] <= 202


def test_a_followed_run_resumed_from_its_state_takes_the_same_steps():
    # a Hookean colony: a resumed Jeffreys run differs by 4e-9 m after a step (left open)
    cfg = biofilm_ib.compose(["scene=flow_cell", "integrator=implicit",
                              "scene.fluid.advection=false", "spring.G=10", "duration=1.0",
                              "scene.drive.value=0.3", *QUIET])
    whole = make_simulation(cfg)
    for _ in range(30):
        whole.advance()
    description, arrays = encode(whole.state)
    for _ in range(20):
        whole.advance()
    resumed = make_simulation(cfg)
    resumed.state = decode(description, arrays)
    for _ in range(20):
        resumed.advance()
    assert resumed.state.t == whole.state.t and resumed.dt == whole.dt
    np.testing.assert_array_equal(resumed.state.positions, whole.state.positions)


def test_a_fragment_gone_through_the_outlet_stays_put_and_pulls_on_nothing():
    sim = make_simulation(biofilm_ib.compose([*STOKES_CELL, "duration=1.0"]))
    assert sim.spec.outlet and sim.gone is None
    net = sim.network
    sim.state.links.alive[net.n_particle_links:] = False  # every anchor link cut: all gone
    assert sim.gone.all()
    before = sim.state.positions.copy()
    sim.advance()
    np.testing.assert_array_equal(sim.state.positions, before)
    assert sim.evaluate_forces(sim.state.positions, 0.0).links.size == 0
    # the link table keeps them intact: the detachment's record is the one without an outlet
    assert sim.state.links.alive[: net.n_particle_links].all()


def test_a_free_floc_is_never_gone_through_the_outlet():
    sim = make_simulation(biofilm_ib.compose(["scene=floc_shear", "scene.outlet=true",
                                              *QUIET]))
    assert sim.spec.outlet and sim.gone is None


def test_a_given_step_in_stokes_flow_under_implicit_is_not_warned_of():
    # no bound is one of stability there (the rheometer's creep at dt = 0.5 s, 20 slip bounds)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        make_simulation(biofilm_ib.compose([*STOKES_CELL, "duration=10", "dt=1.0"]))


def test_a_given_step_too_long_for_the_particles_is_told_that_dt_auto_follows_them():
    from biofilm_ib.utils.errors import SimulationUnstable

    sim = make_simulation(biofilm_ib.compose([
        "scene=flow_cell", "integrator=implicit", "scene.fluid.advection=false", "spring.G=100",
        "duration=5", "dt=1", *QUIET]))
    with pytest.raises(SimulationUnstable, match="dt=auto follows the particles"):
        sim.advance()  # 6 cells in the first step
