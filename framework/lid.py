"""Ceiling velocity schedules ``U(t)`` (m/s)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LidSchedule:
    """Piecewise-constant ceiling speed: ``values[i]`` for ``times[i] <= t < times[i+1]``.

    A constant lid is the one-piece schedule ``times = (0,)``.  Before ``times[0]`` the lid is
    at rest.
    """

    times: tuple[float, ...]
    values: tuple[float, ...]

    @classmethod
    def constant(cls, U: float) -> LidSchedule:
        return cls(times=(0.0,), values=(float(U),))

    def __call__(self, t: float) -> float:
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        return self.values[i] if i >= 0 else 0.0

    @property
    def max_speed(self) -> float:
        return float(max(abs(v) for v in self.values))
