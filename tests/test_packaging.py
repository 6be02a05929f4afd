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


def test_importing_a_leaf_module_does_not_import_hydra_xarray_or_pandas():
    """The package's __init__ is lazy: the API's names are imported on first use, so a plugin
    or a script that needs the grid does not pay for the whole stack."""
    import subprocess
    import sys

    code = ("import sys, framework.grid, framework.protocols; "
            "print(sorted(m for m in ('hydra', 'xarray', 'pandas', 'omegaconf') "
            "if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
    api = subprocess.run([sys.executable, "-c", "import framework; print(callable("
                          "framework.compose), framework.__version__ != '')"],
                         capture_output=True, text=True, timeout=60)
    assert api.stdout.split() == ["True", "True"], api.stderr
    # the submodule framework.collect, once imported, does not hide the function collect
    clash = subprocess.run([sys.executable, "-c", "import framework.collect, framework; "
                            "from framework.collect import to_frame; "
                            "print(callable(framework.collect), framework.to_frame is to_frame)"],
                           capture_output=True, text=True, timeout=60)
    assert clash.stdout.split() == ["True", "True"], clash.stderr
