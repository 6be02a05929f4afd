"""The signature of a step too long for its links: the particles' velocity flips every step.

A mode that a time integrator treats explicitly and that is stiffer than ``2 / dt`` grows by a
factor below -1 per step: the particles' velocity increments ``dU^n = U^n - U^{n-1}`` reverse
direction every step (their cosine below ``-REVERSAL``) while growing (``|dU^n| > GROWTH
|dU^{n-1}|``), once above round-off (``NOISE`` cells per step).  The guard (``guard.py``) stops a
run after ``STIFF_STEPS`` such steps in a row; a step that follows the particles
(``timestep.followed``) is halved at the first (``implicit`` leaves one such mode explicit: a
chain of particles hanging from a colony by a stiff dashpot, turned by the flow, whose
linearisation at the start of the step misses the lengthening its turn gives).
"""

from __future__ import annotations

import math

import numpy as np

#: the cosine between successive velocity increments below which they count as reversed
REVERSAL = 0.5
#: the growth of the increment per step that counts as growing
GROWTH = 1.05
#: increments below this many cells per step are round-off, not an instability
NOISE = 1e-6


def size(increment: np.ndarray) -> float:
    """The Euclidean norm of a velocity increment (m/s) over all particles."""
    return math.sqrt(float(np.vdot(increment, increment)))


def reversed_by(increment: np.ndarray, last: np.ndarray | None, dt: float, h: float) -> bool:
    """Whether ``increment`` (m/s, the velocity change over a step of ``dt`` s) reverses the
    ``last`` one (cosine below ``-REVERSAL``) and is above round-off on cells of ``h`` (m)."""
    if last is None or last.shape != increment.shape:
        return False
    loud = max(float(increment.max(initial=0.0)), -float(increment.min(initial=0.0))) * dt \
        > NOISE * h
    cosine = float(np.vdot(increment, last)) / max(size(increment) * size(last), 1e-300)
    return loud and cosine < -REVERSAL


def grows(increment: np.ndarray, last: np.ndarray) -> bool:
    """Whether ``|increment| > GROWTH |last|``."""
    return size(increment) > GROWTH * size(last)


def flips(increment: np.ndarray, last: np.ndarray | None, dt: float, h: float) -> bool:
    """Whether ``increment`` reverses the ``last`` one and grows (``reversed_by`` and
    ``grows``): one step of an unstable mode."""
    return reversed_by(increment, last, dt, h) and grows(increment, last)
