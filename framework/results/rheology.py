"""A virtual rheometer's analysis: the storage and loss moduli, or the creep compliance, of a
sheared biofilm sample, read from result files.

Oscillatory shear: the ceiling of a ``shear_layer``-like channel moves at ``U0 sin(omega t)``
(``scene.lid.omega``); the rheometer observer records the sample's strain and the fluid
momentum over it beside the ceiling's shear stress (``metrics``).  Over whole cycles after the
start-up transient, each series is fitted by least squares to ``a + b t + c sin(omega t) + d
cos(omega t)`` (the mean and a drift absorb the strain's offset and a slow creep), its phasor
``X = d - i c`` (so that the series is ``Re(X exp(i omega t))``), and the complex modulus is

    G* = (S_ceiling - i omega Q) / Gamma = G' + i G'',

with ``S_ceiling``, ``Q`` and ``Gamma`` the phasors of the ceiling's stress, the sample's
weighted momentum and its strain.  ``G'`` (Pa) is the storage modulus, ``G''`` (Pa) the loss
modulus; the water in the sample is part of what is measured (a continuum Kelvin-Voigt layer
of the configured ``G`` in water has ``G* = G + i omega mu``).

Creep and recovery: the ceiling is a plate driven by a shear stress ``sigma0`` until
``stress_until`` (``scene.lid.stress``, ``scene.lid.stress_until``), and the compliance is
``J(t) = gamma(t) / sigma0`` (``creep_compliance``).  The stress on the sample is the
ceiling's less the gap's momentum rate, as above; it rises to ``sigma0`` over the gap's
start-up time, after which the closed form of the law's step response applies.

The names under which a result holds the series and attributes read here belong to the
observer plugin that writes them: every reader takes them as ``Keys``, which the front end
(``biofilm_ib.frontends.rheology``) asks of the plugin through the registry.  ``gather`` makes
one dataset of a sweep folder of rheometer runs; the law's continuum model beside the
measurement comes from the caller (``Material``), which composes the run's config.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from biofilm_ib.results.collect import COMPLETE, jobs_of, load_job
from biofilm_ib.results.sweeps import values
from biofilm_ib.utils.cf import time_axis
from biofilm_ib.utils.errors import ConfigError

#: the two tests, as the gathered dataset's ``test`` attribute names them
OSCILLATION, CREEP = "oscillation", "creep"

#: a law's continuum complex modulus G*(omega) (Pa) at angular frequencies omega (rad s-1)
Modulus = Callable[[np.ndarray], np.ndarray]
#: a measured curve (``biofilm_ib.frontends.fit.read_data``): the test, and its columns
#: (``time``, ``compliance``; or ``omega``, ``storage``, ``loss``), SI units
Data = tuple[str, dict[str, np.ndarray]]


@dataclass(frozen=True)
class Keys:
    """Where a rheometer's result holds what the analysis reads: the names its observer plugin
    declares (``keys`` of its class), so that none of them is written in the core."""

    observer: str        #: the observer's name, for messages
    strain: str          #: series: the sample's shear strain (1)
    momentum: str        #: series: the fluid's weighted momentum over the sample (Pa s)
    ceiling_stress: str  #: series: the ceiling's shear stress (Pa)
    omega: str           #: attribute of an oscillation: angular frequency (rad s-1)
    stress: str          #: attribute of a creep: the set stress (Pa)
    stress_until: str    #: attribute of a creep: when the stress was removed (s)
    gap_time: str        #: attribute: the gap's viscous time (H - b)^2 / nu (s)
    #: attribute: the sample's lattice spacing over the grid's, d0 / h (1); None: not recorded
    lattice: str | None = None


@dataclass(frozen=True)
class Moduli:
    """What one oscillatory test measured (SI units)."""

    omega: float            #: angular frequency (rad s-1)
    storage: float          #: G' (Pa)
    loss: float             #: G'' (Pa)
    strain_amplitude: float  #: |Gamma| (1)
    stress_amplitude: float  #: |S_sample| (Pa)
    cycles: int             #: whole cycles fitted

    @property
    def phase(self) -> float:
        """The loss angle delta (rad): tan(delta) = G'' / G'."""
        return float(np.arctan2(self.loss, self.storage))


def phasor(t: np.ndarray, x: np.ndarray, omega: float) -> complex:
    """The complex amplitude ``X`` of ``x(t) ~ a + b t + Re(X exp(i omega t))`` by least
    squares over the given samples."""
    design = np.column_stack([np.ones_like(t), t - t.mean(), np.sin(omega * t),
                              np.cos(omega * t)])
    coef, *_ = np.linalg.lstsq(design, x, rcond=None)
    return complex(coef[3], -coef[2])


def _require_series(ds: xr.Dataset, keys: Keys, what: str) -> None:
    """A ValueError naming ``what`` unless ``ds`` holds the rheometer's series."""
    for name in (keys.strain, keys.momentum, keys.ceiling_stress):
        if name not in ds:
            raise ValueError(f"{what}: the result has no '{name}' (run with the metrics and "
                             f"{keys.observer} observers)")


def oscillatory_moduli(ds: xr.Dataset, omega: float | None = None, skip_cycles: int = 1, *,
                       keys: Keys) -> Moduli:
    """``G'`` and ``G''`` from a result of an oscillatory run with the rheometer observer:
    the whole cycles after the first ``skip_cycles`` (the start-up transient) are fitted;
    ``omega`` (rad s-1) defaults to the one the result records."""
    _require_series(ds, keys, "oscillatory_moduli")
    if omega is None:
        omega = ds.attrs.get(keys.omega)
        if omega is None:
            raise ValueError(f"oscillatory_moduli: give omega (the result does not record "
                             f"{keys.omega})")
    omega = float(omega)
    t = ds["time"].values
    period = 2.0 * np.pi / omega
    cycles = int(np.floor(t[-1] / period + 1e-9)) - skip_cycles
    if cycles < 1:
        raise ValueError(f"oscillatory_moduli: the run lasts {t[-1]:.4g} s, "
                         f"{t[-1] / period:.2f} periods; it needs skip_cycles + 1 = "
                         f"{skip_cycles + 1} whole ones")
    start, end = skip_cycles * period, (skip_cycles + cycles) * period
    window = (t >= start - 1e-12 * period) & (t <= end + 1e-9 * period)
    tw = t[window]
    strain = phasor(tw, ds[keys.strain].values[window], omega)
    ceiling = phasor(tw, ds[keys.ceiling_stress].values[window], omega)
    momentum = phasor(tw, ds[keys.momentum].values[window], omega)
    stress = ceiling - 1j * omega * momentum
    modulus = stress / strain
    return Moduli(omega=omega, storage=float(modulus.real), loss=float(modulus.imag),
                  strain_amplitude=float(abs(strain)), stress_amplitude=float(abs(stress)),
                  cycles=cycles)


@dataclass(frozen=True)
class InstrumentRange:
    """Where the oscillatory rheometer is verified (``studies/rheology/README.md``, "The
    instrument's range"): a Hookean layer's G' within 5 % of G and G'' within 2 % of |G*|,
    a Maxwell layer's moduli within 10 %.  Outside it a test is not known to be wrong, only
    not verified; ``range_warning`` says which bound it passes."""

    #: ``omega (H - b)^2 / nu`` at most: the stress reaches the sample through the gap's
    #: shear wave, whose inertia the momentum correction removes only while it is small
    gap_number: float = 1.0
    #: ``omega dt`` at most: the steps' first-order phase error in the dissipative part
    omega_dt: float = 0.2
    #: the strain amplitude (1): above, the links are no longer linear; below, not measured
    strain: tuple[float, float] = (1e-9, 0.1)
    #: ``|G*|`` (Pa) measured in 2D, in 3D on a lattice as fine as the grid (at 10 kPa a loss
    #: of 4.2 % of ``|G*|`` on shear_layer3d_fine, not understood) ...
    modulus: tuple[float, float] = (0.1, 1e4)
    modulus_3d: tuple[float, float] = (0.1, 1e3)
    #: ... and in 3D on a coarser one (``d0 / h`` above ``fine_3d``: the gap's flow seeps
    #: into its top planes, a loss of 3.5 % of ``|G*|`` at 1 kPa on shear_layer3d)
    modulus_coarse_3d: tuple[float, float] = (0.1, 100.0)
    fine_3d: float = 1.0
    #: what G' and G'' are resolved to, as a share of ``|G*|``: a smaller part (the water's
    #: ``omega mu`` beside a stiff sample) reads as scatter about zero, of either sign
    resolution: float = 0.02


RANGE = InstrumentRange()


def range_warning(ds: xr.Dataset, m: Moduli, keys: Keys,
                  limits: InstrumentRange = RANGE) -> str | None:
    """One line naming each way the oscillatory test ``m`` of the result ``ds`` lies outside
    the instrument's range, and a modulus negative beyond its resolution (a log axis cannot
    show it: the figure draws its magnitude with its own marker); None if there is none."""
    found = []
    gap_time, dt = ds.attrs.get(keys.gap_time), ds.attrs.get("dt")
    if gap_time is not None and m.omega * float(gap_time) > limits.gap_number:
        found.append(f"omega (H - b)^2 / nu = {m.omega * float(gap_time):.3g} > "
                     f"{limits.gap_number:g}, the period is short against the gap's viscous "
                     f"time (a lower omega or a thinner gap)")
    if dt is not None and m.omega * float(dt) > limits.omega_dt:
        found.append(f"omega dt = {m.omega * float(dt):.3g} > {limits.omega_dt:g} (a smaller "
                     f"dt: dt={limits.omega_dt / m.omega / 2:.3g})")
    low, high = limits.strain
    if not low <= m.strain_amplitude <= high:
        found.append(f"strain amplitude {m.strain_amplitude:.3g} outside [{low:g}, {high:g}] "
                     f"(scale scene.lid.U)")
    three = int(ds.attrs.get("dimensions", 2)) == 3
    lattice = ds.attrs.get(keys.lattice) if keys.lattice else None
    coarse = three and (lattice is None or float(lattice) > limits.fine_3d * (1 + 1e-9))
    low, high = limits.modulus_coarse_3d if coarse else \
        limits.modulus_3d if three else limits.modulus
    if not low <= abs(complex(m.storage, m.loss)) <= high:
        where = " in 3D" if three else ""
        if coarse and lattice is not None:
            where = (f" in 3D on a lattice coarser than the grid (d0 / h = {float(lattice):.3g}; "
                     f"scene=shear_layer3d_fine is measured to {limits.modulus_3d[1]:g} Pa)")
        found.append(f"|G*| = {abs(complex(m.storage, m.loss)):.3g} Pa outside the measured "
                     f"[{low:g}, {high:g}] Pa{where}")
    for name, value in (("G'", m.storage), ("G''", m.loss)):
        if value < -limits.resolution * abs(complex(m.storage, m.loss)):
            found.append(f"{name} = {value:.4g} Pa is negative beyond the resolution, "
                         f"{limits.resolution:.0%} of |G*| (drawn as its magnitude, a triangle)")
    if not found:
        return None
    return f"omega = {m.omega:g} rad/s outside the instrument's range: " + "; ".join(found)


@dataclass(frozen=True)
class Creep:
    """What one creep (and recovery) test measured (SI units)."""

    time: np.ndarray         #: (s)
    compliance: np.ndarray   #: J(t) = gamma(t) / sigma0 (1/Pa)
    stress: np.ndarray       #: the stress on the sample, ceiling's less the gap's inertia (Pa)
    sigma0: float            #: the set stress (Pa)
    until: float | None      #: when it was removed (s), or None
    gap_time: float          #: the gap's start-up time (H - b)^2 / nu (s)

    @property
    def recovered(self) -> float | None:
        """The share of the strain at ``until`` recovered by the end of the run (1)."""
        if self.until is None or self.time[-1] <= self.until:
            return None
        peak = float(np.interp(self.until, self.time, self.compliance))
        return (peak - float(self.compliance[-1])) / peak


def creep_compliance(ds: xr.Dataset, *, keys: Keys) -> Creep:
    """``J(t)`` from a result of a creep run with the rheometer observer."""
    _require_series(ds, keys, "creep_compliance")
    if keys.stress not in ds.attrs:
        raise ValueError("creep_compliance: the result is not of a stress-controlled ceiling "
                         "(scene.lid.stress)")
    t = ds["time"].values
    sigma0 = float(ds.attrs[keys.stress])
    momentum = ds[keys.momentum].values
    # backward differences: the gap's momentum changes within a sample at a jump of the
    # stress, and its rate, spread over that one sample, then has the right integral
    rate = np.zeros_like(momentum)
    rate[1:] = np.diff(momentum) / np.diff(t)
    stress = ds[keys.ceiling_stress].values - rate
    until = ds.attrs.get(keys.stress_until)
    return Creep(time=t, compliance=ds[keys.strain].values / sigma0, stress=stress,
                 sigma0=sigma0, until=None if until is None else float(until),
                 gap_time=float(ds.attrs[keys.gap_time]))


# --- the continuum model of a law ------------------------------------------------------------
#: Gaver-Stehfest terms: 14 keeps double precision's round-off below 1e-4 on smooth creep curves
STEHFEST_TERMS = 14


def _stehfest_weights(n: int) -> np.ndarray:
    half = n // 2
    weights = np.zeros(n)
    for k in range(1, n + 1):
        total = 0.0
        for j in range((k + 1) // 2, min(k, half) + 1):
            total += (j**half * math.factorial(2 * j)
                      / (math.factorial(half - j) * math.factorial(j) * math.factorial(j - 1)
                         * math.factorial(k - j) * math.factorial(2 * j - k)))
        weights[k - 1] = (-1) ** (k + half) * total
    return weights


def model_compliance(modulus: Modulus, t: np.ndarray, mu: float = 0.0) -> np.ndarray:
    """Creep compliance ``J(t)`` (1/Pa) of the continuum material whose complex modulus
    (without the fluid) is ``modulus(omega)`` (Pa), in a fluid of viscosity ``mu`` (Pa s).

    With ``i omega = s``, ``s G~(s) = modulus(-i s) + s mu`` is the Laplace transform of the
    stress per unit strain rate history, and the compliance's transform is
    ``J~(s) = 1 / (s * s G~(s))``, inverted here by the Gaver-Stehfest formula (Stehfest 1970,
    Comm. ACM 13, 47).  ``modulus`` must accept complex frequencies: written with
    ``1j * omega``, its analytic continuation is the model's own."""
    t = np.asarray(t, dtype=float)
    out = np.zeros_like(t)
    positive = t > 0
    tp = t[positive]
    ln2 = math.log(2.0)
    for k, weight in enumerate(_stehfest_weights(STEHFEST_TERMS), start=1):
        s = k * ln2 / tp
        stiffness = np.asarray(modulus(-1j * s), dtype=complex).real + s * mu  # s G~(s)
        out[positive] += weight / (s * stiffness)
    out[positive] *= ln2 / tp
    return out


# --- a sweep folder of rheometer runs as one dataset -----------------------------------------
@dataclass(frozen=True)
class Material:
    """What the gathered dataset shows of a run's sample beside the measurement: its law's
    name, the fluid's viscosity ``mu`` (Pa s) and the law's continuum model (None: it has
    none)."""

    law: str
    mu: float
    modulus: Modulus | None


@dataclass(frozen=True)
class _Job:
    """One job of the sweep: its number, status, overrides, and for a complete run its
    result and material."""

    run: int
    status: str
    overrides: list[str]
    result: xr.Dataset | None = None
    material: Material | None = None


#: CF attributes of every variable ``gather`` writes
VARIABLES = {
    "frequency": {"units": "rad s-1",
                  "long_name": "angular frequency of the oscillating ceiling"},
    "storage_modulus": {"units": "Pa",
                        "long_name": "storage modulus G' of the sample, water included"},
    "loss_modulus": {"units": "Pa", "long_name": "loss modulus G'' of the sample, water included"},
    "strain_amplitude": {"units": "1", "long_name": "amplitude of the sample's shear strain"},
    "stress_amplitude": {"units": "Pa", "long_name": "amplitude of the shear stress on the sample"},
    "model_storage_modulus": {"units": "Pa",
                              "long_name": "G' of the law's continuum model (NaN: none)"},
    "model_loss_modulus": {"units": "Pa",
                           "long_name": "G'' of the law's continuum model plus the water's"},
    "fluid_loss_modulus": {"units": "Pa", "long_name": "the water's own loss modulus, omega mu"},
    "compliance": {"units": "Pa-1",
                   "long_name": "creep compliance J = gamma / sigma0 of the sample"},
    "stress": {"units": "Pa", "long_name": "shear stress on the sample (the ceiling's less the "
                                           "gap's inertia)"},
    "model_compliance": {"units": "Pa-1", "long_name": "J of the law's continuum model in water "
                                                       "under the set stress (NaN: no model)"},
    "recovered_fraction": {"units": "1", "long_name": "share of the strain at stress_until "
                                                      "recovered by the end"},
}


def _variable(dims: str | tuple[str, ...], data: np.ndarray, name: str) -> tuple:
    """``(dims, data, attrs)`` of the gathered variable ``name``, its CF attributes attached."""
    return dims, data, dict(VARIABLES[name])


def gather(sweep_dir: str | os.PathLike, keys: Keys,
           material: Callable[[list[str]], Material]) -> xr.Dataset:
    """One Dataset of a rheometer sweep folder: the moduli over ``frequency`` (oscillation) or
    the compliance over ``time`` (creep), with the law's continuum model beside them (of
    ``material(overrides)``, for each complete run), the swept settings as coordinates and
    every run's ``status``; failed runs are NaN."""
    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise ConfigError(f"{sweep_dir}: no such sweep folder")
    numbers, swept = jobs_of(sweep_dir)
    jobs, failures = [], []
    for number, overrides in numbers.items():
        found, ds = load_job(sweep_dir / str(number))
        if found.status != COMPLETE or ds is None:
            failures.append(f"run {number} ({' '.join(overrides)}): {found.status}"
                            + (f": {found.error}" if found.error else ""))
            jobs.append(_Job(number, found.status, overrides))
        else:
            jobs.append(_Job(number, found.status, overrides, ds, material(overrides)))
    kinds = {OSCILLATION if keys.omega in job.result.attrs else CREEP
             for job in jobs if job.result is not None}
    if not kinds:
        raise ConfigError(f"{sweep_dir}: no complete rheometer run; " + " | ".join(failures))
    if len(kinds) > 1:
        raise ConfigError(f"{sweep_dir}: mixes oscillation and creep runs")
    kind = kinds.pop()
    build = _oscillation_dataset if kind == OSCILLATION else _creep_dataset
    out = build(jobs, keys)
    for key in swept:
        if key in ("scene.lid.omega",):
            continue
        out = out.assign_coords({key: ("run", [values(job.overrides).get(key) for job in jobs],
                                       {"long_name": f"swept setting {key}"})})
    out["status"] = ("run", [job.status for job in jobs],
                     {"long_name": "complete, incomplete, failed or missing"})
    out.attrs.update(title=f"biofilm-ib-rheology {kind} {sweep_dir}", biofilm_ib_file="rheology",
                     test=kind, Conventions="CF-1.12", failures="\n".join(failures))
    if kind == OSCILLATION and list(swept) in ([], ["scene.lid.omega"]):
        out = out.swap_dims(run="frequency")
    return out


def _run_axis(jobs: list[_Job]) -> tuple:
    """The ``run`` coordinate: the job numbers, with their CF attributes."""
    return "run", np.array([job.run for job in jobs]), {"long_name": "job number in the sweep "
                                                                     "folder"}


def _laws(jobs: list[_Job]) -> str:
    """The laws of the complete runs, sorted, comma-separated."""
    return ", ".join(sorted({job.material.law for job in jobs if job.material is not None}))


def _oscillation_dataset(jobs: list[_Job], keys: Keys) -> xr.Dataset:
    names = ("frequency", "storage_modulus", "loss_modulus", "strain_amplitude",
             "stress_amplitude", "model_storage_modulus", "model_loss_modulus",
             "fluid_loss_modulus")
    data = {k: np.full(len(jobs), np.nan) for k in names}
    warnings = []
    for i, job in enumerate(jobs):
        if job.result is None:
            data["frequency"][i] = values_omega(job.overrides)
            continue
        m = oscillatory_moduli(job.result, keys=keys)
        if (line := range_warning(job.result, m, keys)) is not None:
            warnings.append(f"run {job.run} ({' '.join(job.overrides)}): {line}")
        mu = job.material.mu
        data["frequency"][i] = m.omega
        data["storage_modulus"][i], data["loss_modulus"][i] = m.storage, m.loss
        data["strain_amplitude"][i], data["stress_amplitude"][i] = (m.strain_amplitude,
                                                                   m.stress_amplitude)
        data["fluid_loss_modulus"][i] = m.omega * mu
        if job.material.modulus is not None:
            model = complex(np.asarray(job.material.modulus(np.array([m.omega])))[0])
            data["model_storage_modulus"][i] = model.real
            data["model_loss_modulus"][i] = model.imag + m.omega * mu
    out = xr.Dataset({k: _variable("run", v, k) for k, v in data.items() if k != "frequency"},
                     coords={"run": _run_axis(jobs),
                             "frequency": _variable("run", data["frequency"], "frequency")})
    out.attrs.update(law=_laws(jobs), range_warnings="\n".join(warnings))
    modelled = [job for job in jobs if job.material is not None
                and job.material.modulus is not None]
    measured = data["frequency"][np.isfinite(data["frequency"])]
    if modelled and measured.size:
        out = _with_model_curve(out, modelled[0], measured)
    return out


def _with_model_curve(out: xr.Dataset, job: _Job, measured: np.ndarray) -> xr.Dataset:
    """``out`` with the continuum model of ``job``'s law as a curve over three times the
    measured frequencies' span either side, for the figure."""
    w = np.geomspace(measured.min() / 3, measured.max() * 3, 61)
    model = np.asarray(job.material.modulus(w), dtype=complex)
    curve = {"units": "rad s-1", "long_name": "angular frequency of the model's curve"}
    out = out.assign_coords(model_frequency=("model_frequency", w, curve))
    out["model_storage_curve"] = ("model_frequency", model.real, {
        "units": "Pa", "long_name": f"G' of the continuum model of run {job.run}'s law"})
    out["model_loss_curve"] = ("model_frequency", model.imag + w * job.material.mu, {
        "units": "Pa", "long_name": "G'' of that model plus the water's"})
    return out


def values_omega(overrides: list[str]) -> float:
    """The frequency a job's overrides set (rad/s), NaN if none."""
    return float(values(overrides).get("scene.lid.omega", np.nan))


def _creep_dataset(jobs: list[_Job], keys: Keys) -> xr.Dataset:
    t = next(job.result for job in jobs if job.result is not None)["time"].values
    names = ("compliance", "stress", "model_compliance")
    data = {k: np.full((len(jobs), t.size), np.nan) for k in names}
    recovered = np.full(len(jobs), np.nan)
    sigma0 = until = gap = np.nan
    for i, job in enumerate(jobs):
        if job.result is None:
            continue
        c = creep_compliance(job.result, keys=keys)
        sigma0, gap = c.sigma0, c.gap_time
        until = np.nan if c.until is None else c.until
        data["compliance"][i] = np.interp(t, c.time, c.compliance, right=np.nan)
        data["stress"][i] = np.interp(t, c.time, c.stress, right=np.nan)
        recovered[i] = np.nan if c.recovered is None else c.recovered
        if job.material.modulus is not None:
            def J(times, model=job.material.modulus, mu=job.material.mu):
                return model_compliance(model, times, mu)
            step = J(t)
            if c.until is not None:
                step = step - np.where(t > c.until, J(np.maximum(t - c.until, 0.0)), 0.0)
            data["model_compliance"][i] = step
    out = xr.Dataset({k: _variable(("run", "time"), v, k) for k, v in data.items()},
                     coords={"run": _run_axis(jobs),
                             "time": ("time", t, time_axis("time since the stress was set"))})
    out["recovered_fraction"] = _variable("run", recovered, "recovered_fraction")
    out.attrs.update(stress=sigma0, stress_until=until, gap_time=gap, law=_laws(jobs))
    return out
