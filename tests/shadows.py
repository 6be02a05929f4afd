"""Packages called ``plugins`` and ``framework`` of a research folder's own, for tests that run
biofilm-ib from such a folder: importing either raises, so a run that still reached for the
generic top-level names (as the project did before the ``biofilm_ib`` namespace) fails."""

from __future__ import annotations

from pathlib import Path

NAMES = ("plugins", "framework")


def shadowing_packages(folder: Path) -> Path:
    """Lay ``plugins/`` and ``framework/`` packages in ``folder``; return ``folder``."""
    for name in NAMES:
        (folder / name).mkdir(parents=True, exist_ok=True)
        (folder / name / "__init__.py").write_text(
            f"raise ImportError('the folder’s own {name} package was imported')\n")
    return folder
