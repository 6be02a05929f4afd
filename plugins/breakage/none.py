"""``none``: links never break; the time loop then does no breakage work at all."""

from __future__ import annotations

import numpy as np

from biofilm_ib.plugin import NetworkParams, SpringLaw, hookimpl


class NoBreakage:
    """Links never break (``breaks_links = False``: the time loop skips breakage work)."""

    breaks_links = False

    def __init__(self, law: SpringLaw, network: NetworkParams):
        pass

    def broken(self, length: np.ndarray, rest: np.ndarray, initial_rest: np.ndarray,
               tension: np.ndarray) -> np.ndarray:
        return np.zeros(length.shape, dtype=bool)


@hookimpl
def biofilm_ib_breakage_rules():
    return {"none": NoBreakage}
