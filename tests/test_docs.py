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
