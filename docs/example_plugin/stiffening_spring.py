"""An example third-party spring law: links that stiffen as they stretch.

    T = kappa (l - r) (1 + beta ((l - r) / r)^2),   E = kappa s^2 / 2 + kappa beta s^4 / (4 r^2)

with ``s = l - r``: Hookean at small strain, stiffer beyond ``|s/r| ~ 1/sqrt(beta)``.  ``kappa``
is the link stiffness (Pa in 2D, N/m in 3D), ``beta`` dimensionless.  Install the package beside
biofilm-ib (``pip install -e docs/example_plugin``) and run ``biofilm-ib spring=stiffening``.
"""

from __future__ import annotations

import numpy as np

from biofilm_ib.plugin import NetworkParams, hookimpl


class Stiffening:
    """No per-link memory (no ``initial_memory``): the loop calls ``tension(length, rest)``."""

    def __init__(self, dim: int, network: NetworkParams, kappa: float = 1.0,
                 beta: float = 10.0):
        if not kappa > 0 or beta < 0:
            raise ValueError(f"stiffening needs kappa > 0 and beta >= 0, got {kappa}, {beta}")
        self.kappa = float(kappa)
        self.beta = float(beta)
        self.tiny = 1e-9 * network.d0  # rest lengths this short have no defined strain

    def tension(self, length: np.ndarray, rest: np.ndarray) -> np.ndarray:
        s = length - rest
        strain = s / np.maximum(rest, self.tiny)
        return self.kappa * s * (1.0 + self.beta * strain * strain)

    def energy(self, length: np.ndarray, rest: np.ndarray) -> np.ndarray:
        s = length - rest
        r = np.maximum(rest, self.tiny)
        return 0.5 * self.kappa * s * s + 0.25 * self.kappa * self.beta * s**4 / (r * r)


@hookimpl
def biofilm_ib_spring_laws():
    return {"stiffening": Stiffening}

# No config file is needed: biofilm-ib makes the node of `spring=stiffening` from the
# constructor's signature (kappa: 1.0, beta: 10.0).
