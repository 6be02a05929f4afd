"""``rheometer``: what a shear rheometer reads from a layer sheared between the floor and a
fluid gap under the moving ceiling (``biofilm_ib.frontends.rheology``).

The sample is a body attached to the floor of a channel, periodic along x (``shear_layer``);
its *strain* is the least-squares slope of its particles' x displacement against their
initial height over a ``band`` of its height, and the *stress* on it is read through the fluid.

The band (issue 31; measured in ``studies/rheology/README.md``, "The strain") is the whole
height, bounds included, in oscillation, and the interior ``(0.15, 0.85)`` in creep:

- *Oscillation*: the rows of the lattice (2.17 um apart on the d0 = h hexagonal lattice) and
  the grid's cells (2.5 um) beat, and the particles, which move with the fluid interpolated at
  them, pair up row by row: the displacement climbs the height as a staircase, not a line, and
  a stiff sample follows it quasi-statically.  An interior band ends inside it and reads the
  slope of a few steps: the band (0.15, 0.85) read the affine layer's G' 9 % high and G'' at
  -10 % of |G*| at 100 Pa (63 rad/s), 34 % high at 1 kPa.  Over the whole height the steps
  average out: G' within 2 % of G from 10 Pa to 10 kPa.
- *Creep*: under a sustained stress the fluid seeps through the loaded top rows of the
  perturbed network and keeps them creeping (``studies/calibration/README.md``, "Long
  loads"); the interior band, free of them and of the anchored base, reads the bulk (the
  Maxwell layer's recovery within 10 % of the closed form; over the whole height 12 % off).

``observers.rheometer.band=[low,high]`` sets it for either test.

The plane-averaged x momentum balance,
``rho du/dt = d sigma / dz`` (periodic in x: no mean pressure gradient; the network's forces
are internal), integrated from height z to the ceiling and averaged over the sample's height
``[0, b]``, gives the mean shear stress in the sample

    sigma_sample = ceiling_shear_stress - dQ/dt,   Q = int_0^H rho u(z) min(z, b) / b dz,

the ceiling's viscous stress less the rate of the momentum between the sample and the ceiling
(weighted over the sample's height).  ``sample_momentum`` is ``Q`` (Pa s); the analysis
(``biofilm_ib.results.rheology``) takes ``dQ/dt`` in Fourier space in oscillation and by finite
differences in creep.  At low ``omega H^2 / nu`` the
correction is small; it is what keeps the gap's inertia out of the moduli.

Series on the ``metrics`` time axis: ``sample_strain`` (1) and ``sample_momentum`` (Pa s);
attributes ``rheometer_body``, ``rheometer_height`` (m), ``rheometer_particles``,
``rheometer_band`` (1: the strain's shares of the height), ``rheometer_lattice`` (1: the
network's spacing over the grid's, ``d0 / h``) and ``rheometer_gap_time`` (s):
``(H - b)^2 / nu``, the gap's viscous time, over which its flow starts up in creep (the stress
on the plate is the set one from the first step, on the sample it rises over that time) and against
which the period is bounded in oscillation; with an oscillating ceiling ``rheometer_omega`` (rad
s-1) and ``rheometer_lid_amplitude`` (m s-1); with a stress-controlled one (creep)
``rheometer_stress`` (Pa) and ``rheometer_stress_until`` (s). A scene without a body is refused.
The class declares these names (``keys``) and the overrides that switch it on (``switch_on``);
``biofilm-ib-rheology`` asks them of it through the registry.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np

from biofilm_ib.plugin import (
    CHANNEL,
    ConfigError,
    Doc,
    Observed,
    Observer,
    OscillatingLid,
    RunContext,
    StressLid,
    hookimpl,
)

#: the strain's band in oscillation and otherwise (creep), as shares of the sample's height
OSCILLATION_BAND = (0.0, 1.0)
CREEP_BAND = (0.15, 0.85)


class Rheometer(Observer):
    """The sample's shear strain (the slope of its particles' x displacement against their
    initial height, over the whole layer in oscillation, its interior in creep) and the weighted
    fluid momentum that corrects the ceiling's stress for the gap's inertia."""

    name = "rheometer"
    #: the overrides that switch it on (``biofilm-ib-rheology`` adds them to every test's)
    switch_on = (f"+observers={name}",)
    #: where a result holds what the analysis reads (``biofilm_ib.results.rheology.Keys``):
    #: its own series and attributes, and the metrics observer's ceiling stress beside them
    keys = {"strain": "sample_strain", "momentum": "sample_momentum",
            "ceiling_stress": "ceiling_shear_stress", "omega": "rheometer_omega",
            "stress": "rheometer_stress", "stress_until": "rheometer_stress_until",
            "gap_time": "rheometer_gap_time", "lattice": "rheometer_lattice"}

    def __init__(self, run: RunContext,
                 body: Annotated[str | None, Doc("", "the sample (default: the first body "
                                                     "attached to the floor)")] = None,
                 band: Annotated[tuple[float, float] | None,
                                 Doc("", "the part of the sample, as shares of its height "
                                         "(bounds included), over which its strain is "
                                         "fitted; default: all of it in oscillation (an "
                                         "interior band ends inside the rows' staircase), "
                                         "the interior [0.15, 0.85] otherwise (the loaded "
                                         "top rows creep)")] = None):
        sim = run.sim
        if band is None:
            band = OSCILLATION_BAND if isinstance(sim.spec.lid, OscillatingLid) else CREEP_BAND
        band = tuple(float(v) for v in band)
        if len(band) != 2 or not 0.0 <= band[0] < band[1] <= 1.0:
            raise ValueError(f"band={list(band)}: must be two shares 0 <= low < high <= 1 of "
                             f"the sample's height")
        #: the shares of the sample's height its strain is fitted over
        self.band = band
        net = sim.network
        self.series_attrs = {}
        if net is None:
            raise ConfigError("observers.rheometer: the scene has no body; the rheometer "
                              "measures a sample attached to the floor (shear_layer has one)")
        if sim.grid.kind != CHANNEL:
            raise ConfigError("observers.rheometer: needs a channel (a floor and a moving "
                              "ceiling), not a periodic box")
        if body is None:
            if not net.attached_bodies:
                raise ConfigError("observers.rheometer: the scene has no body attached to the "
                                  "floor (the sample must be held by it)")
            body = net.attached_bodies[0]
        index = net.body_index(body, "observers.rheometer.body")
        self.body = net.body_names[index]
        members = np.flatnonzero(net.body == index)
        initial = net.positions
        z = initial[members, -1]
        #: the sample's height b (m): its highest particle's initial height above the floor
        self.height = float(z.max())
        inside = (z >= band[0] * self.height) & (z <= band[1] * self.height)
        if np.count_nonzero(inside) < 2:
            raise ConfigError(f"observers.rheometer.band={list(band)}: fewer than two "
                              f"particles of '{self.body}' inside it")
        self.members = members[inside]
        zi = z[inside] - z[inside].mean()
        #: the least-squares slope of x displacement against initial height is weights @ x
        self.slope_weights = zi / float(zi @ zi)
        self.initial_slope = float(self.slope_weights @ initial[self.members, 0])
        grid = sim.grid
        z = (np.arange(grid.cells[-1]) + 0.5) * grid.h
        rho = sim.fluid.rho
        #: Q = sum_k rho u_k min(z_k, b) / b h over the cell-centred rows of u
        self.weights = rho * np.minimum(z, self.height) / self.height * grid.h
        self.series_attrs = {
            self.keys["strain"]: ("1", f"shear strain of '{self.body}': the slope of its "
                                       f"particles' x displacement against their initial "
                                       f"height"),
            self.keys["momentum"]: ("Pa s", "fluid x momentum per floor area, weighted by "
                                            "min(z, b) / b (its rate corrects the ceiling's "
                                            "stress for the gap's inertia)")}

    def series(self, sim: Observed) -> dict[str, float]:
        x = sim.state.positions[self.members, 0]
        strain = float(self.slope_weights @ x) - self.initial_slope
        u = sim.state.velocity[0]
        profile = u.mean(axis=tuple(range(1, u.ndim)))  # axis 0 is z: over x (and y)
        return {self.keys["strain"]: strain,
                self.keys["momentum"]: float(profile @ self.weights)}

    def attributes(self, sim: Observed) -> dict:
        out = {"rheometer_body": self.body, "rheometer_height": self.height,
               "rheometer_particles": int(self.members.size),
               "rheometer_band": list(self.band)}
        # the gap's flow starts up over its momentum diffusion time; in oscillation its ratio
        # to the period bounds the instrument's frequencies (biofilm_ib.results.rheology.RANGE)
        gap = sim.grid.lengths[-1] - self.height
        out[self.keys["gap_time"]] = gap * gap / sim.fluid.nu
        # a 3D lattice coarser than the grid lets the gap's flow into its top planes
        out[self.keys["lattice"]] = sim.network.d0 / sim.grid.h
        if isinstance(sim.spec.lid, OscillatingLid):
            out[self.keys["omega"]] = sim.spec.lid.omega
            out["rheometer_lid_amplitude"] = sim.spec.lid.amplitude
        if isinstance(sim.spec.lid, StressLid):
            lid = sim.spec.lid
            out[self.keys["stress"]] = lid.stress.values[0]
            if len(lid.stress.times) > 1:
                out[self.keys["stress_until"]] = lid.stress.times[1]
        return out


@hookimpl
def biofilm_ib_observers():
    return {"rheometer": Rheometer}
