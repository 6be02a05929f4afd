"""``hookean``: linear springs, eq. (7) of Alpkvist & Klapper with ``T = k (d - r)``.

A link of length ``l`` and rest length ``r`` pulls its ends together with tension
``kappa (l - r)`` (N in 3D; N/m of depth in 2D).  The paper's raw coefficient ``k`` (kg/s^2)
and ``kappa`` are related through the paper's nodal weights: ``kappa = k / d0`` in 2D and
``kappa = k`` in 3D.  Users usually give the network's shear modulus ``G`` (Pa) instead; then
``kappa = G d0**(dim-2) / C`` with ``C`` the dimensionless modulus of the network, measured for
the scene's lattice, cutoff and perturbation by ``framework.calibration``.
"""

from __future__ import annotations

import numpy as np

from framework.calibration import modulus_coefficient
from framework.hookspecs import hookimpl
from framework.network import NetworkParams


class Hookean:
    needs_rate = False
    relaxes = False

    def __init__(self, dim: int, network: NetworkParams, G: float | None = 1.0,
                 k_over_d0: float | None = None, k: float | None = None):
        d0 = network.d0
        #: dimensionless network modulus C = G / (kappa d0**(2-dim)), measured
        self.coefficient = modulus_coefficient(dim, network)
        if k_over_d0 is not None:
            k = float(k_over_d0) * d0
        if k is not None:
            self.kappa = float(k) / d0 if dim == 2 else float(k)
        elif G is not None:
            self.kappa = float(G) * d0 ** (dim - 2) / self.coefficient
        else:
            raise ValueError("hookean needs G (Pa), k_over_d0 (Pa) or k (kg/s^2)")
        if not self.kappa > 0:
            raise ValueError(f"hookean stiffness must be positive, got kappa = {self.kappa}")
        #: the network's shear modulus (Pa) implied by the calibration
        self.shear_modulus = self.coefficient * self.kappa / d0 ** (dim - 2)

    def tension(self, length: np.ndarray, rest: np.ndarray,
                rate: np.ndarray | None = None) -> np.ndarray:
        return self.kappa * (length - rest)

    def energy(self, length: np.ndarray, rest: np.ndarray) -> np.ndarray:
        return 0.5 * self.kappa * (length - rest) ** 2

    def advance_rest(self, length: np.ndarray, rest: np.ndarray, dt: float) -> np.ndarray:
        return rest


@hookimpl
def biofilm_ib_spring_laws():
    return {"hookean": Hookean}
