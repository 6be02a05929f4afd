"""The virtual rheometer in oscillatory shear (``biofilm_ib.frontends.rheology``): the fit is exact
on synthetic series, and a network layer sheared by an oscillating ceiling has the storage and
loss moduli of its law's continuum closed form (``biofilm_ib.numerics.reference``).

In oscillation the sample is ``shear_layer``'s layer on an unperturbed hexagonal lattice
(``perturbation=0``: it deforms affinely, so the continuum form applies; the perturbed lattice
adds the dissipation of its non-affine relaxation: G'' = 0.064 Pa against the water's 0.006 at
1 Hz, measured).  Tolerances: the metrics are sampled
every 24 ms, and the moduli carry the ceiling's O(omega dt) phase error (omega dt <= 0.08
here, a few per cent) and the lattice's seepage (the fluid's mean velocity inside the layer
differs from the particles' by about 2 % of the strain rate at low frequency), so 10 % on G'
(the issue's bound) and on G'' where the fluid's or the link's part is at least 5 % of G'.

In creep the sample is ``shear_layer``'s own (perturbed, calibrated) layer: the unperturbed
lattice's straight rows let it creep back slowly under a constant stress (by 15 % over 4 s
at 1 Pa), the perturbed one holds its strain.  The ceiling is a massless plate with the set
stress on it from the first step; the stress on the sample rises to it over the gap's
start-up time ``(H - b)^2 / nu`` (3.4 ms), and the closed form's step response is compared
after 20 of those (the start-up delays the strain by about one).
Measured: within 3.3 % (10 % allowed: the calibrated modulus itself is 2 % off on this
lattice, backward Euler's O(dt / tau) in the retarded rise, and the momentum correction's
finite difference of the sampled series).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import xarray as xr

import biofilm_ib
from biofilm_ib.frontends.rheology import creep_compliance, oscillatory_moduli
from biofilm_ib.numerics.reference import jeffreys_complex_modulus, jeffreys_compliance
from biofilm_ib.results.rheology import Keys, Moduli, model_compliance, phasor, range_warning
from biofilm_ib.utils.errors import ConfigError
from biofilm_ib.utils.lid import OscillatingLid

MU = 998.3 * 1.004e-6  # Pa s, shear_layer's water
BASE = ["scene=shear_layer", "observers.figure=false", "observers.snapshots=false",
        "observers.progress=false", "+observers=rheometer", "scene.network.perturbation=0",
        "dt=auto"]


def oscillate(omega: float, cycles: int, *overrides: str, U: float = 6e-4) -> xr.Dataset:
    cfg = biofilm_ib.compose([*BASE, f"scene.lid.U={U}", f"scene.lid.omega={omega}",
                              f"duration={cycles * 2 * np.pi / omega}", *overrides])
    return biofilm_ib.run(cfg, progress=False)


def test_phasor_is_exact_on_a_sinusoid_with_offset_and_drift():
    omega = 3.0
    t = np.linspace(0.0, 4 * np.pi / omega, 97)
    x = 0.3 + 0.05 * t + 2.0 * np.sin(omega * t) - 0.7 * np.cos(omega * t)
    # x = Re(X exp(i omega t)) + a + b t with X = -0.7 - 2i
    assert phasor(t, x, omega) == pytest.approx(-0.7 - 2.0j, abs=1e-12)


def test_oscillating_lid_starts_at_rest_and_bounds_its_speed():
    lid = OscillatingLid(amplitude=2e-3, omega=10.0)
    assert lid(0.0) == 0.0 and lid(-1.0) == 0.0
    assert lid(np.pi / 20) == pytest.approx(2e-3)
    assert lid.max_speed == 2e-3 and lid.times == (0.0,)


def test_oscillating_lid_needs_a_speed_amplitude_and_no_schedule():
    with pytest.raises(ConfigError, match="scene.lid.omega"):
        biofilm_ib.run(biofilm_ib.compose(["scene=streamer", "scene.lid.omega=3"]))
    with pytest.raises(ConfigError, match="scene.lid.omega"):
        biofilm_ib.run(biofilm_ib.compose(["scene=shear_layer", "scene.lid.omega=-3"]))


def test_rheometer_needs_a_channel_and_a_sample():
    with pytest.raises(ConfigError, match="observers.rheometer.body='nope'"):
        biofilm_ib.run(biofilm_ib.compose([*BASE, "+observers.rheometer.body=nope"]))


def test_hookean_layer_has_the_calibrated_modulus_and_the_waters_loss():
    """G* = G + i omega mu: at omega = 62.8 rad/s the water's part is 6 % of G = 1 Pa."""
    omega = 20 * np.pi
    moduli = oscillate(omega, 3, "spring.G=1")
    expected = jeffreys_complex_modulus(omega, 1.0, mu=MU)
    assert moduli_of(moduli).storage == pytest.approx(expected.real, rel=0.10)
    assert moduli_of(moduli).loss == pytest.approx(expected.imag, rel=0.10)


@pytest.mark.parametrize("G", [
    100.0,
    pytest.param(10_000.0, marks=pytest.mark.slow)])  # over 5 s; the study has every G
def test_stiff_hookean_layer_reads_its_modulus_and_no_spurious_loss(G):
    """Issue 31: at realistic stiffness the strain over the interior band read G' = 108.8 Pa and
    G'' = -11.2 Pa at 100 Pa (1339 and -75.9 at 1 kPa): the lattice's rows and the grid's
    cells beat into a staircase the band ended inside.  Over the whole height (the
    oscillation's band) G' is within 5 % of G (measured: +1.7 % at 100 Pa, +2.1 % at 10 kPa:
    the network constant calibrated at d0 = h and the O(omega dt) = 8 % phase error's
    cosine), and G'' within 2 % of |G*| of the model's ``omega mu`` (the instrument's
    resolution: measured -0.24 % and -0.007 %)."""
    omega = 63.0
    m = moduli_of(oscillate(omega, 3, f"spring.G={G}", "integrator=implicit"))
    expected = jeffreys_complex_modulus(omega, G, mu=MU)
    assert m.storage == pytest.approx(expected.real, rel=0.05)
    assert m.loss == pytest.approx(expected.imag, abs=0.02 * abs(expected))


def test_a_test_outside_the_instruments_range_is_named_in_one_line():
    """The range's bounds (``RANGE``) each named, and a modulus negative beyond the resolution;
    a test inside it gives none."""
    keys = Keys(observer="rheometer", strain="s", momentum="m", ceiling_stress="c",
                omega="o", stress="st", stress_until="su", gap_time="g")
    ds = xr.Dataset(attrs={"dt": 1e-3, "g": 3.6e-3})
    inside = Moduli(omega=63.0, storage=100.0, loss=-1.0, strain_amplitude=1e-3,
                    stress_amplitude=0.1, cycles=2)
    assert range_warning(ds, inside, keys) is None
    outside = dataclasses.replace(inside, omega=400.0, loss=-11.2, strain_amplitude=0.3)
    line = range_warning(ds, outside, keys)
    assert "\n" not in line
    for part in ("omega (H - b)^2 / nu = 1.44 > 1", "omega dt = 0.4 > 0.2", "dt=0.00025",
                 "strain amplitude 0.3", "G'' = -11.2 Pa is negative"):
        assert part in line, (part, line)
    stiff = dataclasses.replace(inside, storage=1000.0, loss=34.8)
    assert range_warning(ds, stiff, keys) is None  # 2D: measured to 10 kPa
    three = ds.assign_attrs(dimensions=3)
    assert "|G*| = 1e+03 Pa outside the measured [0.1, 100] Pa in 3D" in \
        range_warning(three, stiff, keys)
    # in 3D, the lattice against the grid: one as fine as the grid is measured to 1 kPa (the
    # coarser one lets the gap's flow into its top planes), and the line names the fine scene
    with_lattice = dataclasses.replace(keys, lattice="lat")
    fine = dataclasses.replace(inside, storage=992.0, loss=5.1)  # shear_layer3d_fine, 1 kPa
    assert range_warning(three.assign_attrs(lat=0.943), fine, with_lattice) is None
    stiffer = dataclasses.replace(inside, storage=1e4, loss=416.0)
    assert "outside the measured [0.1, 1000] Pa in 3D" in \
        range_warning(three.assign_attrs(lat=0.943), stiffer, with_lattice)
    coarse = range_warning(three.assign_attrs(lat=1.414), fine, with_lattice)
    assert "[0.1, 100] Pa in 3D on a lattice coarser than the grid (d0 / h = 1.41" in coarse
    assert "scene=shear_layer3d_fine" in coarse


def test_the_figure_draws_a_negative_modulus_as_its_magnitude_with_its_own_marker():
    from biofilm_ib.results.plots.rheology import figure

    ds = xr.Dataset({"storage_modulus": ("run", [100.0, 101.0]),
                     "fluid_loss_modulus": ("run", [0.02, 0.063]),
                     "loss_modulus": ("run", [0.5, -2.0])},
                    coords={"frequency": ("run", [20.0, 63.0])},
                    attrs={"test": "oscillation"})
    labels = [line.get_label() for line in figure(ds).axes[0].get_lines()]
    negative = [label for label in labels if label.startswith("-G''")]
    assert len(negative) == 1 and "its magnitude" in negative[0]
    line = next(ln for ln in figure(ds).axes[0].get_lines() if ln.get_label() == negative[0])
    assert list(line.get_ydata()) == [2.0] and line.get_marker() == "v"


@pytest.mark.slow  # over 15 s: the default run stays under 10 minutes
def test_maxwell_layer_crosses_over_at_omega_lambda_one():
    """A Maxwell link (viscosity 0, lambda = 50 ms) at omega = 1 / lambda: G' = G / 2 and
    G'' = G / 2 + omega mu; on either side the loss or the storage dominates."""
    law = ["spring=jeffreys", "spring.G=1", "spring.viscosity=0", "spring.relaxation_time=0.05"]
    for omega, cycles in ((20.0, 3), (4.0, 3), (100.0, 3)):
        m = moduli_of(oscillate(omega, cycles, *law))
        expected = jeffreys_complex_modulus(omega, 1.0, 0.0, 0.05, MU)
        assert m.storage == pytest.approx(expected.real, rel=0.10), omega
        assert m.loss == pytest.approx(expected.imag, rel=0.10), omega


def creep(stress: float, duration: float, *overrides: str, until: float | None = None):
    extra = [] if until is None else [f"scene.lid.stress_until={until}"]
    cfg = biofilm_ib.compose(["scene=shear_layer", "observers.figure=false",
                              "observers.snapshots=false", "observers.progress=false",
                              "+observers=rheometer", "dt=auto", "scene.lid.U=null",
                              f"scene.lid.stress={stress}", f"duration={duration}", *extra,
                              *overrides])
    return creep_compliance(biofilm_ib.run(cfg, progress=False))


def test_stress_controlled_ceiling_takes_no_speed():
    with pytest.raises(ConfigError, match="scene.lid.stress"):
        biofilm_ib.run(biofilm_ib.compose(["scene=shear_layer", "scene.lid.stress=0.01"]))
    with pytest.raises(ConfigError, match="scene.lid.stress_until"):
        biofilm_ib.run(biofilm_ib.compose(["scene=shear_layer", "scene.lid.U=null",
                                           "scene.lid.stress_until=1"]))
    with pytest.raises(ConfigError, match="integrator=euler or implicit"):
        biofilm_ib.run(biofilm_ib.compose(["scene=shear_layer", "scene.lid.U=null",
                                           "scene.lid.stress=0.01", "integrator=midpoint"]))


def test_the_plate_carries_the_set_stress_from_the_first_step():
    """The massless plate's velocity is solved so that the fluid's stress on it is the set
    one at every step (to round-off), with euler and with implicit."""
    for integrator in ("euler", "implicit"):
        cfg = biofilm_ib.compose(["scene=shear_layer", "observers.figure=false",
                                  "observers.snapshots=false", "observers.progress=false",
                                  "scene.lid.U=null", "scene.lid.stress=0.02",
                                  "scene.lid.stress_until=0.01", "duration=0.02", "dt=5e-4",
                                  f"integrator={integrator}"])
        ds = biofilm_ib.run(cfg, progress=False)
        t, stress = ds.time.values, ds.ceiling_shear_stress.values
        # a backward-Euler step takes the schedule at its end, as for a velocity-driven lid:
        # the step that ends at stress_until is unloaded
        assert stress[(t > 0) & (t < 0.01 - 1e-9)] == pytest.approx(0.02, rel=1e-9)
        assert stress[t > 0.01 - 1e-9] == pytest.approx(0.0, abs=1e-12)


def _after_rise(c, start: float | None = None) -> np.ndarray:
    return c.time > (start or 0.0) + 20 * c.gap_time


# over 5 s; covered in the default run by the Kelvin-Voigt creep and the plate's stress (the study's
# Maxwell creep row)
@pytest.mark.slow
def test_maxwell_creep_and_recovery_follow_the_closed_form():
    """G = 1 Pa, lambda = 0.5 s, sigma0 = 10 mPa for 1 s: J = 1/G + t/(G lambda) (with the
    water's dashpot) while loaded, and after the stress is removed the elastic 1/G comes back,
    a third of the strain, leaving the flow t1/(G lambda)."""
    G, lam, t1 = 1.0, 0.5, 1.0
    c = creep(0.01, 1.5, "spring=jeffreys", f"spring.G={G}", "spring.viscosity=0",
              f"spring.relaxation_time={lam}", until=t1)

    def J(t):
        return jeffreys_compliance(t, G, 0.0, lam, MU)

    step = J(c.time) - np.where(c.time > t1, J(np.maximum(c.time - t1, 0.0)), 0.0)
    loaded = _after_rise(c) & (c.time <= t1)
    assert c.compliance[loaded] == pytest.approx(step[loaded], rel=0.10)
    unloaded = _after_rise(c, t1)
    assert c.compliance[unloaded] == pytest.approx(step[unloaded], rel=0.10)
    assert c.recovered == pytest.approx(1.0 / (1.0 + t1 / lam), rel=0.10)
    # the set stress on the sample once the gap's flow has started (1e-4: its momentum rate)
    assert c.stress[100] == pytest.approx(0.01, rel=1e-4)
    assert c.stress[-1] == pytest.approx(0.0, abs=1e-6)


def test_the_fine_layer_holds_a_steady_hookean_creep_over_1e5_relaxation_times():
    """shear_layer_fine (d0 = h/2, its constant measured at that resolution): a Hookean layer
    at G = 100 Pa under 0.02 Pa holds J = 1/G over 6e5 mu / G (6 s), where the d0 = h
    network's strain wanders by tens of per cent (studies/calibration/README.md, "Long
    loads").  J within 5 % of 1/G: the constant's scatter over seeds is 2 % and this seed
    measured 1.072 and 1.094 against the scene's 1.08; steady within 1 % from 2 to 6 s (the
    fine layer drifted by 0.1 % over 30 s when measured).  The step of 0.5 s is twenty times
    the slip bound: the implicit coupling in Stokes flow bounds no step."""
    c = creep(0.02, 6.0, "scene=shear_layer_fine", "spring.G=100", "integrator=implicit",
              "dt=0.5")
    late = c.time >= 2.0
    assert c.compliance[late] == pytest.approx(1.0 / 100.0, rel=0.05)
    assert c.compliance[late].max() / c.compliance[late].min() - 1.0 < 0.01


@pytest.mark.slow  # over 15 s: the default run stays under 10 minutes
def test_kelvin_voigt_creep_is_retarded_by_its_dashpot():
    """G = 1 Pa, viscosity 50 mPa s, no relaxation: J = (1 - exp(-t G / eta)) / G with
    eta = 50 mPa s + the water's; ``implicit`` takes the stiff dashpot at the flow's step."""
    G, eta = 1.0, 0.05
    c = creep(0.01, 0.6, "spring=jeffreys", f"spring.G={G}", f"spring.viscosity={eta}",
              "spring.relaxation_time=1e12", "integrator=implicit", "dt=1e-3")

    def J(t):
        return jeffreys_compliance(t, G, eta, np.inf, MU)

    late = _after_rise(c)
    assert c.compliance[late] == pytest.approx(J(c.time[late]), rel=0.10)


def moduli_of(ds: xr.Dataset):
    assert ds.attrs["rheometer_omega"] > 0
    return oscillatory_moduli(ds)


@pytest.mark.slow  # about 10 minutes on 2 cores (70 Krylov iterations a step, 21 600 particles)
def test_a_stiff_3d_layer_as_fine_as_the_grid_reads_no_spurious_loss():
    """Issue 31: at 1 kPa the 3D FCC layer at d0 = sqrt(2) h read G'' = 34.8 Pa, 3.5 % of
    |G*| (the gap's flow seeping into its top planes; the same at half the step and at a
    looser tolerance).  The layer at d0 = 0.94 h (``shear_layer3d_fine``) holds the flow out:
    G' within 5 % of G and G'' within 2 % of |G*| of the model, the bounds of the 2D layer's
    test above (measured: -0.8 % and +0.5 %)."""
    omega, G = 63.0, 1000.0
    cfg = biofilm_ib.compose([*BASE, "scene=shear_layer3d_fine", "scene.network.perturbation=0",
                              "integrator=implicit", f"spring.G={G}",
                              f"scene.lid.omega={omega}", "duration=${lid_periods:3}"])
    m = oscillatory_moduli(biofilm_ib.run(cfg, progress=False))
    expected = jeffreys_complex_modulus(omega, G, mu=MU)
    assert m.storage == pytest.approx(expected.real, rel=0.05)
    assert m.loss == pytest.approx(expected.imag, abs=0.02 * abs(expected))


@pytest.mark.slow  # over 15 s: the default run stays under 10 minutes
def test_hookean_3d_layer_has_the_calibrated_modulus():
    """shear_layer3d (FCC, unperturbed): G' = G within 10 %, G'' the water's within 10 %."""
    omega = 20 * np.pi
    cfg = biofilm_ib.compose([*BASE, "scene=shear_layer3d", "spring.G=1", "scene.lid.U=6e-4",
                              f"scene.lid.omega={omega}", "duration=${lid_periods:3}"])
    m = oscillatory_moduli(biofilm_ib.run(cfg, progress=False))
    assert m.storage == pytest.approx(1.0, rel=0.10)
    assert m.loss == pytest.approx(omega * MU, rel=0.10)


def test_stehfest_inversion_gives_the_closed_form_creep():
    """The compliance a law's complex modulus implies (numerical Laplace inversion) against
    the Jeffreys closed forms: Stehfest with 14 terms is good to 1e-4 on these smooth curves
    (measured 5e-5 at worst)."""
    t = np.array([1e-3, 0.01, 0.1, 0.5, 1.0, 3.0, 100.0])
    for lam, eta in ((0.5, 0.0), (np.inf, 0.05), (0.5, 0.05), (1080.0, 0.0)):
        def modulus(w, lam=lam, eta=eta):
            return jeffreys_complex_modulus(w, 1.0, eta, lam)
        assert model_compliance(modulus, t, 1e-3) == pytest.approx(
            jeffreys_compliance(t, 1.0, eta, lam, 1e-3), rel=1e-3)


def test_the_built_in_laws_models_are_their_closed_forms():
    from biofilm_ib.machinery.registry import get
    from biofilm_ib.numerics.network import NetworkParams

    network = NetworkParams(d0=2.5e-6, perturbation=0.8, cutoff=1.8, lattice="hexagonal")
    w = np.array([0.1, 1.0, 10.0])
    jeffreys = get("spring", "jeffreys")(2, network, G=2.0, relaxation_time=0.3, viscosity=0.1)
    assert jeffreys.complex_modulus(w) == pytest.approx(
        jeffreys_complex_modulus(w, 2.0, 0.1, 0.3))
    hookean = get("spring", "hookean")(2, network, G=2.0)
    assert hookean.complex_modulus(w) == pytest.approx(np.full(3, 2.0 + 0j), rel=1e-9)


@pytest.mark.slow  # over 15 s: the default run stays under 10 minutes
def test_rheology_command_sweeps_gathers_and_draws(tmp_path):
    """The frequency sweep as a multirun: one dataset over frequency with CF units and the
    model beside it, the figure, the table; a run that fails (too stiff for its fixed dt) is
    one line and NaN, and a setting refused before any run is biofilm-ib's one line."""
    import subprocess
    import sys
    from pathlib import Path

    bin_dir = Path(sys.executable).parent
    done = subprocess.run(
        [bin_dir / "biofilm-ib-rheology", "oscillation", "--omega", "62.83,200", "--dir",
         "sweep", "spring.G=1", "scene.network.perturbation=0", "scene.lid.U=6e-4"],
        cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "wrote sweep/rheology.nc" in done.stdout
    assert (tmp_path / "sweep" / "rheology.png").stat().st_size > 10_000
    from biofilm_ib.utils.cf import OPEN

    with xr.open_dataset(tmp_path / "sweep" / "rheology.nc", **OPEN) as ds:
        assert list(ds.frequency.values) == pytest.approx([62.83, 200.0])
        assert ds.storage_modulus.attrs["units"] == "Pa"
        assert ds.storage_modulus.values == pytest.approx([1.0, 1.0], rel=0.10)
        assert ds.model_storage_modulus.values == pytest.approx([1.0, 1.0], rel=0.02)
        assert ds.model_loss_modulus.values == pytest.approx(ds.frequency.values * MU,
                                                             rel=1e-6)
    failed = subprocess.run(
        [bin_dir / "biofilm-ib-rheology", "oscillation", "--omega", "100", "--dir", "bad",
         "spring.G=1,100000", "dt=1e-3", "scene.network.perturbation=0", "--cycles", "2"],
        cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert failed.returncode == 3  # biofilm-ib's status of an unstable run
    lines = [ln for ln in failed.stderr.splitlines() if ln.startswith("biofilm-ib-rheology")]
    assert len(lines) == 1 and "spring.G=100000" in lines[0] and "unstable" in lines[0]
    with xr.open_dataset(tmp_path / "bad" / "rheology.nc", **OPEN) as ds:
        assert list(ds.status.values) == ["complete", "failed"]
        assert np.isnan(ds.storage_modulus.values[1]) and ds.storage_modulus.values[0] > 0
    refused = subprocess.run([bin_dir / "biofilm-ib-rheology", "oscillation", "--dir", "no",
                              "spring.G=-1"], cwd=tmp_path, capture_output=True, text=True,
                             timeout=300)
    assert refused.returncode == 2 and "spring" in refused.stderr.strip().splitlines()[-1]
    assert not (tmp_path / "no" / "rheology.nc").exists()
    wrong = subprocess.run([bin_dir / "biofilm-ib-rheology", "oscillation", "--omega", "-4"],
                           cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert wrong.returncode == 2 and "--omega" in wrong.stderr


def test_fit_recovers_the_laws_settings_from_its_own_curves(tmp_path):
    """Least squares on the continuum model: creep data and oscillation data made from the
    Jeffreys closed form (no noise) give back its settings (to 1 %: the optimiser's
    tolerance and Stehfest's 1e-4)."""
    from biofilm_ib.frontends.fit import fit, read_data, sample_of

    G, eta, lam = 10.0, 300.0, 1080.0
    t = np.geomspace(1.0, 1200.0, 15)
    creep_csv = tmp_path / "creep.csv"
    creep_csv.write_text("# made\ntime_s,compliance_per_Pa\n" + "".join(
        f"{a:g},{b:.9g}\n" for a, b in zip(t, jeffreys_compliance(t, G, eta, lam, MU),
                                            strict=True)))
    w = np.geomspace(1e-4, 1.0, 9)
    g = jeffreys_complex_modulus(w, G, eta, lam, MU)
    osc_csv = tmp_path / "osc.csv"
    osc_csv.write_text("omega_rad_per_s,storage_Pa,loss_Pa\n" + "".join(
        f"{a:g},{b.real:.9g},{b.imag:.9g}\n" for a, b in zip(w, g, strict=True)))
    sample = sample_of(["scene=shear_layer", "spring=jeffreys"])
    for path in (creep_csv, osc_csv):
        found = fit(sample, read_data(path), ["G", "viscosity", "relaxation_time"])
        assert found.settings["G"] == pytest.approx(G, rel=0.01), path.name
        assert found.settings["viscosity"] == pytest.approx(eta, rel=0.01), path.name
        assert found.settings["relaxation_time"] == pytest.approx(lam, rel=0.01), path.name
        assert found.rms_relative < 1e-3
    with pytest.raises(ConfigError, match="columns"):
        bad = tmp_path / "bad.csv"
        bad.write_text("a,b\n1,2\n")
        read_data(bad)
    with pytest.raises(ConfigError, match="--params k"):
        fit(sample, read_data(creep_csv), ["k"])


@pytest.mark.slow  # over 15 s: the default run stays under 10 minutes
def test_fit_command_confirms_a_short_creep(tmp_path):
    """``fit`` on a Maxwell creep over 1.5 s (G = 1 Pa, lambda = 0.5 s): the fitted law's
    simulated creep is within 10 % of the data once the gap has started (measured: 3 %)."""
    import subprocess
    import sys
    from pathlib import Path

    t = np.linspace(0.1, 1.5, 15)
    data = tmp_path / "maxwell.csv"
    data.write_text("time_s,compliance_per_Pa\n" + "".join(
        f"{a:g},{b:.9g}\n" for a, b in zip(t, jeffreys_compliance(t, 1.0, 0.0, 0.5, MU),
                                            strict=True)))
    done = subprocess.run(
        [Path(sys.executable).parent / "biofilm-ib-rheology", "fit", str(data),
         "spring=jeffreys", "spring.G=2", "spring.relaxation_time=1", "--params",
         "G,relaxation_time", "--dir", "fitted"],
        cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "fitted jeffreys: G=1" in done.stdout
    import pandas as pd

    table = pd.read_csv(tmp_path / "fitted" / "fit.csv")
    assert np.abs(table.simulated_vs_data).max() < 0.10
