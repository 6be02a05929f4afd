"""A virtual rheometer: the storage and loss moduli of a sheared biofilm sample.

Oscillatory shear: the ceiling of a ``shear_layer``-like channel moves at ``U0 sin(omega t)``
(``scene.lid.omega``); the ``rheometer`` observer records the sample's strain and the
fluid momentum over it (``biofilm_ib.plugins.observers.rheometer``) beside the ceiling's
shear stress (``metrics``).  Over whole cycles after the start-up transient, each series is
fitted by least squares to ``a + b t + c sin(omega t) + d cos(omega t)`` (the mean and a drift
absorb the strain's offset and a slow creep), its phasor ``X = d - i c`` (so that the series is
``Re(X exp(i omega t))``), and the complex modulus is

    G* = (S_ceiling - i omega Q) / Gamma = G' + i G'',

with ``S_ceiling``, ``Q`` and ``Gamma`` the phasors of the ceiling's stress, the sample's
weighted momentum and its strain.  ``G'`` (Pa) is the storage modulus, ``G''`` (Pa) the loss
modulus; the water in the sample is part of what is measured (a continuum Kelvin-Voigt layer
of the configured ``G`` in water has ``G* = G + i omega mu``).

Creep and recovery: the ceiling is a plate driven by a shear stress ``sigma0`` until
``stress_until`` (``scene.lid.stress``, ``scene.lid.stress_until``), and the compliance is
``J(t) = gamma(t) / sigma0`` (``creep_compliance``).  The stress on the sample is the
ceiling's less the gap's momentum rate, as above; it rises to ``sigma0`` over the plate's rise
time (``rheometer_rise_time``), and ``superposed`` gives what a law's compliance predicts for
that measured stress history (Boltzmann superposition), beside the step response of the
closed form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr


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


def oscillatory_moduli(ds: xr.Dataset, omega: float | None = None,
                       skip_cycles: int = 1) -> Moduli:
    """``G'`` and ``G''`` from a result of an oscillatory run with the ``rheometer`` observer:
    the whole cycles after the first ``skip_cycles`` (the start-up transient) are fitted."""
    for name in ("sample_strain", "sample_momentum", "ceiling_shear_stress"):
        if name not in ds:
            raise ValueError(f"oscillatory_moduli: the result has no '{name}' (run with the "
                             f"metrics and rheometer observers)")
    if omega is None:
        omega = ds.attrs.get("rheometer_omega")
        if omega is None:
            raise ValueError("oscillatory_moduli: give omega (the result does not record "
                             "rheometer_omega)")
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
    strain = phasor(tw, ds["sample_strain"].values[window], omega)
    ceiling = phasor(tw, ds["ceiling_shear_stress"].values[window], omega)
    momentum = phasor(tw, ds["sample_momentum"].values[window], omega)
    stress = ceiling - 1j * omega * momentum
    modulus = stress / strain
    return Moduli(omega=omega, storage=float(modulus.real), loss=float(modulus.imag),
                  strain_amplitude=float(abs(strain)), stress_amplitude=float(abs(stress)),
                  cycles=cycles)


@dataclass(frozen=True)
class Creep:
    """What one creep (and recovery) test measured (SI units)."""

    time: np.ndarray         #: (s)
    compliance: np.ndarray   #: J(t) = gamma(t) / sigma0 (1/Pa)
    stress: np.ndarray       #: the stress on the sample, ceiling's less the gap's inertia (Pa)
    sigma0: float            #: the set stress (Pa)
    until: float | None      #: when it was removed (s), or None
    rise_time: float         #: the plate's rise time (s)

    @property
    def recovered(self) -> float | None:
        """The share of the strain at ``until`` recovered by the end of the run (1)."""
        if self.until is None or self.time[-1] <= self.until:
            return None
        peak = float(np.interp(self.until, self.time, self.compliance))
        return (peak - float(self.compliance[-1])) / peak


def creep_compliance(ds: xr.Dataset) -> Creep:
    """``J(t)`` from a result of a creep run with the ``rheometer`` observer."""
    for name in ("sample_strain", "sample_momentum", "ceiling_shear_stress"):
        if name not in ds:
            raise ValueError(f"creep_compliance: the result has no '{name}' (run with the "
                             f"metrics and rheometer observers)")
    if "rheometer_stress" not in ds.attrs:
        raise ValueError("creep_compliance: the result is not of a stress-controlled ceiling "
                         "(scene.lid.stress)")
    t = ds["time"].values
    sigma0 = float(ds.attrs["rheometer_stress"])
    momentum = ds["sample_momentum"].values
    stress = ds["ceiling_shear_stress"].values - np.gradient(momentum, t)
    until = ds.attrs.get("rheometer_stress_until")
    return Creep(time=t, compliance=ds["sample_strain"].values / sigma0, stress=stress,
                 sigma0=sigma0, until=None if until is None else float(until),
                 rise_time=float(ds.attrs["rheometer_rise_time"]))


def superposed(t: np.ndarray, stress: np.ndarray, compliance) -> np.ndarray:
    """The strain ``gamma(t_k) = sum_j J(t_k - t_j) (stress_j - stress_{j-1})`` that a linear
    material of creep compliance ``compliance(t)`` (1/Pa, a function of an array of times)
    has under the sampled stress history (Pa; zero before ``t[0]``)."""
    steps = np.diff(np.concatenate([[0.0], stress]))
    lag = t[:, None] - t[None, :]
    response = np.where(lag >= 0.0, compliance(np.maximum(lag, 0.0)), 0.0)
    return response @ steps
