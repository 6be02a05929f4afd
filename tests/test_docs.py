"""The documentation that is made from the code stays true: the config reference pages, the
settings' documentation, and the user guide, whose code blocks run here as a user would run
them."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from framework import configdoc
from framework.doc import doc_of
from framework.families import FAMILIES
from framework.schema import (
    DomainSchema,
    FluidSchema,
    LidSchema,
    NetworkSchema,
    RunSchema,
    SceneSchema,
    settings_parameters,
)

ROOT = Path(__file__).resolve().parent.parent
REGISTRY = configdoc.builtin_registry()


def test_the_config_reference_pages_are_what_the_code_makes():
    """docs/config/ is generated (python -m framework.configdoc docs/config); regenerate it
    when a setting changes."""
    for name, text in configdoc.pages(REGISTRY).items():
        committed = ROOT / "docs" / "config" / name
        assert committed.exists(), name
        assert committed.read_text() == text, f"docs/config/{name} is out of date"


@pytest.mark.parametrize("family", list(FAMILIES))
def test_every_builtin_setting_declares_its_meaning(family):
    for name in REGISTRY.available()[family]:
        for p in settings_parameters(family, REGISTRY.get(family, name)):
            doc = doc_of(p.annotation)
            assert doc is not None and doc.text, f"{family}={name}: {p.name} has no Doc"


@pytest.mark.parametrize("schema", [RunSchema, SceneSchema, DomainSchema, FluidSchema,
                                    LidSchema, NetworkSchema])
def test_every_core_setting_declares_its_meaning(schema):
    groups = {"solver", "kernel", "spring", "breakage", "integrator", "observers", "scene"}
    for f in dataclasses.fields(schema):
        if f.name not in groups:
            assert "doc" in f.metadata and f.metadata["doc"].text, f"{schema.__name__}.{f.name}"


def guide_blocks(path: Path) -> list[tuple[str, str, str | None]]:
    """(kind, code, expected output) for every block of the guide that runs: ``bash`` and
    ``python`` blocks (``no-test`` ones are left out), each with the ``text`` block that
    follows it, if any."""
    import re

    blocks = re.findall(r"```([a-z]+)([^\n]*)\n(.*?)```", path.read_text(), flags=re.S)
    out = []
    for i, (kind, flags, code) in enumerate(blocks):
        if kind not in ("bash", "python") or "no-test" in flags:
            continue
        follow = blocks[i + 1] if i + 1 < len(blocks) else None
        expected = follow[2] if follow and follow[0] == "text" else None
        out.append((kind, code, expected))
    return out


def run_guide(folder: Path, check: bool = True) -> list[str]:
    """Run the guide's blocks in order in ``folder`` (with ``.venv`` there pointing at this
    environment); the outputs of the python blocks."""
    import contextlib
    import io
    import os
    import subprocess
    import sys

    (folder / ".venv").symlink_to(Path(sys.executable).parent.parent)
    namespace: dict = {}
    outputs = []
    here = os.getcwd()
    os.chdir(folder)
    try:
        for kind, code, expected in guide_blocks(ROOT / "docs" / "guide.md"):
            if kind == "bash":
                done = subprocess.run(["bash", "-euo", "pipefail", "-c", code], cwd=folder,
                                      capture_output=True, text=True, timeout=600)
                assert done.returncode == 0, f"{code}\n{done.stdout}\n{done.stderr}"
                continue
            printed = io.StringIO()
            with contextlib.redirect_stdout(printed):
                exec(compile(code, "guide.md", "exec"), namespace)  # noqa: S102
            outputs.append(printed.getvalue())
            if check and expected is not None:
                assert printed.getvalue().rstrip() == expected.rstrip(), \
                    f"{code}\nprinted:\n{printed.getvalue()}\nthe guide shows:\n{expected}"
    finally:
        os.chdir(here)
    return outputs


def test_the_guide_runs_as_written(tmp_path):
    """Every command and code block of docs/guide.md, in order, in a fresh folder; each python
    block prints what the guide shows under it."""
    run_guide(tmp_path)
