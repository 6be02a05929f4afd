"""``strain``: a link breaks, permanently, once ``length > factor * rest`` (paper: factor 2).

``use_initial_rest`` decides whether the threshold uses the rest length at t = 0 or the current
one; the two differ only for laws whose rest length relaxes (Jeffreys).  A link whose reference
rest length is 0 (a zero-rest-length membrane) has no strain and never breaks by this rule.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np

from biofilm_ib.plugin import Doc, NetworkParams, SpringLaw, hookimpl


class StrainBreakage:
    """A link breaks, permanently, once ``l > factor * r`` (the paper: ``factor = 2``).

    ``r`` is the rest length at t = 0 (``use_initial_rest``) or the current one.
    """

    breaks_links = True

    def __init__(self, law: SpringLaw, network: NetworkParams,
                 factor: Annotated[float, Doc("1", "a link breaks once longer than factor x "
                                                   "its rest length")] = 2.0,
                 use_initial_rest: Annotated[bool, Doc("", "threshold on the rest length at "
                                                           "t = 0 (else the current one)")] = True):
        if not factor > 1.0:
            raise ValueError(f"breakage.factor must exceed 1, got {factor}")
        self.factor = float(factor)
        self.use_initial_rest = bool(use_initial_rest)

    def broken(self, length: np.ndarray, rest: np.ndarray, initial_rest: np.ndarray,
               tension: np.ndarray) -> np.ndarray:
        reference = initial_rest if self.use_initial_rest else rest
        return (length > self.factor * reference) & (reference > 0.0)


@hookimpl
def biofilm_ib_breakage_rules():
    return {"strain": StrainBreakage}
