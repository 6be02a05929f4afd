"""``force``: a link breaks, permanently, once its tension exceeds a limit, ``|T| > F_max``.

The force criterion of Hammond et al. (2014).  Give the limit either as a force, ``F_max``
(N in 3D, N/m of depth in 2D), or as a strain, ``strain``: then ``F_max`` is the tension the
body's spring law gives a link of rest length ``d0`` stretched by that strain (at rest, no
rate), so that a user can think in strain or in force.  For a Hookean law the two agree on a
link of rest length ``d0``; a shorter link reaches the limit at a larger strain, and a
stiffening or viscoelastic law breaks where its tension says, not where its strain does.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np

from biofilm_ib.plugin import Doc, NetworkParams, SpringLaw, hookimpl


class ForceBreakage:
    """A link breaks, permanently, once ``|T| > F_max`` (Hammond et al. 2014).

    ``F_max`` in N (3D) or N/m (2D), or given as the tension of a ``d0`` link at ``strain``.
    """

    breaks_links = True

    def __init__(self, law: SpringLaw, network: NetworkParams,
                 F_max: Annotated[float | None, Doc("N m-1", "tension limit (N in 3D); give it "
                                                             "or strain")] = None,
                 strain: Annotated[float | None, Doc("1", "the limit as the tension of a d0 link "
                                                          "at this strain")] = None):
        if (F_max is None) == (strain is None):
            raise ValueError("breakage=force needs exactly one of F_max (N, or N/m in 2D) and "
                             "strain (dimensionless)")
        if strain is not None:
            if not strain > 0:
                raise ValueError(f"breakage.strain must be positive, got {strain}")
            d0 = np.array([network.d0])
            F_max = float(law.tension(d0 * (1.0 + strain), d0)[0])
        if not F_max > 0:
            raise ValueError(f"breakage.F_max must be positive, got {F_max}")
        #: the tension limit (N in 3D, N/m in 2D)
        self.F_max = float(F_max)

    def broken(self, length: np.ndarray, rest: np.ndarray, initial_rest: np.ndarray,
               tension: np.ndarray) -> np.ndarray:
        return np.abs(tension) > self.F_max


@hookimpl
def biofilm_ib_breakage_rules():
    return {"force": ForceBreakage}
