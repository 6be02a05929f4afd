"""A tqdm progress bar showing simulated time, step rate and broken links."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from tqdm import tqdm
from tqdm.contrib.logging import logging_redirect_tqdm


@contextlib.contextmanager
def progress_bar(sim) -> Iterator:
    """Yield a per-step callback; the bar switches itself off without a terminal."""
    total = sim.spec.n_steps
    every = max(1, total // 500)
    with logging_redirect_tqdm(), tqdm(total=total, unit="step", disable=None,
                                       dynamic_ncols=True) as bar:

        def callback(s) -> None:
            if s.step_count % every == 0 or s.step_count == total:
                bar.n = s.step_count
                broken = 0 if s.network is None else int(s.network.alive.size
                                                         - s.network.alive.sum())
                bar.set_postfix_str(f"t={s.t:.4g} s, broken={broken}", refresh=False)
                bar.refresh()

        yield callback
