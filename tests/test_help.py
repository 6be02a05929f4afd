"""``biofilm-ib --help`` is this project's text (configs/hydra/help/biofilm_ib.yaml), not
Hydra's stock one: what the program does, how to call it, the groups, the settings used most,
the companion commands and where the documentation is."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

PROGRAM = Path(sys.executable).with_name("biofilm-ib")
GROUPS = ("scene", "solver", "kernel", "spring", "breakage", "integrator", "observers",
          "experiment")
COMPANIONS = ("biofilm-ib-plot", "biofilm-ib-export", "biofilm-ib-collect",
              "biofilm-ib-plugins")


def _help(*overrides: str) -> str:
    done = subprocess.run([str(PROGRAM), *overrides, "--help"], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.fixture(scope="module")
def text() -> str:
    return _help()


def test_the_help_is_ours_not_hydras_stock_text(text):
    assert "Powered by Hydra" not in text
    assert "is powered by Hydra" not in text
    assert "--hydra-help" in text  # Hydra's own help is one flag away
    for usage in ("biofilm-ib [OVERRIDES...]", "--multirun", "--cfg job", "--version"):
        assert usage in text, usage


def test_the_help_names_the_companion_commands_and_the_docs(text):
    for command in COMPANIONS:
        assert command in text, command
    assert "docs/guide.md" in text
    assert "docs/config/README.md" in text


def test_the_help_describes_each_group_and_lists_its_options(text):
    for group in GROUPS:
        assert re.search(rf"^ +{group} +\S", text, flags=re.M), f"{group} is not described"
        assert re.search(rf"^{group}: \S", text, flags=re.M), f"{group}'s options are missing"
    assert "weak_colony" in text and "conceptual" in text  # Hydra's list of the options


def test_the_help_shows_the_most_used_settings_with_the_values_the_overrides_give(text):
    for setting in ("duration=", "dt=auto|SECONDS", "seed=", "resume=true"):
        assert setting in text, setting
    assert "(auto)" in text  # the default dt
    other = _help("scene=relaxing_ellipse", "duration=0.7", "dt=2.5e-4")
    assert "(0.7;" in other and "(0.00025)" in other


def test_hydras_own_help_is_still_there():
    done = subprocess.run([str(PROGRAM), "--hydra-help"], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert "== Flags ==" in done.stdout
