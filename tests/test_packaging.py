"""The package as a regular install sees it: every source folder listed, the configs shipped.

A wheel carries only the folders ``pyproject.toml`` lists (``.ci/run`` builds one, installs it
into a fresh environment and runs a scene from another folder); this test keeps the list whole,
so a new plugin family folder or config group cannot be left out of it.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import framework.api

ROOT = Path(__file__).resolve().parent.parent


def _folders(top: str, suffix: str) -> set[str]:
    base = ROOT / top
    return {str(p.parent.relative_to(ROOT)).replace("/", ".") for p in base.rglob(f"*{suffix}")
            if "__pycache__" not in p.parts}


def test_every_source_and_config_folder_is_a_listed_package():
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(setuptools["packages"])
    assert setuptools["package-dir"] == {"framework.configs": "configs"}
    code = _folders("framework", ".py") | _folders("plugins", ".py")
    configs = {"framework." + name for name in _folders("configs", ".yaml")
               | _folders("configs", ".png")}
    assert code | configs <= listed, sorted((code | configs) - listed)
    assert {"*.yaml", "*.png"} <= set(setuptools["package-data"]["*"])


def test_the_configs_are_found_through_the_package():
    assert Path(framework.api.CONFIG_DIR, "config.yaml").is_file()
    assert Path(framework.api.CONFIG_DIR).resolve() == (ROOT / "configs").resolve()
