"""The case schema (cases/schema.py): one place per table, defaults from the dataclasses, the
generated key table current, ranges that hold the shipped cases."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from cases import resources, schema
from cases.case import load_case

ROOT = Path(__file__).resolve().parents[1]


def test_docs_key_table_is_current():
    assert (ROOT / "docs" / "case-keys.md").read_text() == schema.markdown()


@pytest.mark.parametrize("table", schema.TABLES, ids=[t.name for t in schema.TABLES])
def test_every_key_fills_a_field_of_its_dataclass(table):
    for key in table.keys:
        owner = key.owner or table.owner
        if owner is not None:
            assert key.field in {f.name for f in dataclasses.fields(owner)}, key
        d = table.default(key)
        if d is not schema.REQUIRED and d is not None and key.kind in (int, float) and not key.choices:
            assert key.lo is None or (d > key.lo if key.lo_open else d >= key.lo), key
            assert key.hi is None or d <= key.hi, key


def test_a_left_out_mesh_key_takes_the_dataclass_default(tmp_path):
    text = (ROOT / "cases" / "small.toml").read_text().replace("rim_layers = 2              ", "", 1)
    p = tmp_path / "c.toml"
    p.write_text(text)
    from meshing.model import MeshSettings

    assert load_case(p).mesh["quick"].rim_layers == MeshSettings.__dataclass_fields__["rim_layers"].default


def test_element_estimate_brackets_the_recorded_meshes():
    """Against the recorded meshes of cases/paper.toml (README, docs/meshing.md): quick 79-107 k
    elements, paper 269-274 k, fine about 575 k; the fine preset stays allowed."""
    case = load_case(ROOT / "cases" / "paper.toml")
    gear = case.synthesis.gear
    for preset, recorded in (("quick", 107e3), ("paper", 270e3), ("fine", 575e3)):
        n = resources.check_mesh(case.mesh[preset], gear, f"mesh.{preset}")
        assert recorded / 1.5 < n < recorded * 1.5, (preset, n)
