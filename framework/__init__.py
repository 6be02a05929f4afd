"""biofilm-ib: an immersed-boundary particle model of biofilm in sheared channel flow.

The core knows no concrete solver, kernel or law: those are plugins found through
``framework.registry``.  The Python API is ``compose(overrides)``, ``check(cfg)`` (everything a
run would refuse, without running), ``run(cfg, outdir)``, ``make_simulation(cfg)``, and for
sweeps ``collect(sweep_dir)`` and ``to_frame(ds)``.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("biofilm-ib")
except PackageNotFoundError:  # running from a checkout that is not installed
    __version__ = "0.0.0+unknown"

from framework.api import check, compose, make_simulation, run  # noqa: E402
from framework.collect import collect, to_frame  # noqa: E402

__all__ = ["__version__", "check", "collect", "compose", "make_simulation", "run", "to_frame"]
