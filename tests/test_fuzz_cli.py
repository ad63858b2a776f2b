"""Property-based: any case file edit, any `swg synth` command line ends in exit 0 with sane
figures, or exit 2/3 with exactly one `swg: error:` line last on stderr, no traceback, and no
file of an existing output folder changed.

The edits set one to three keys of the case schema (cases.schema) to values drawn around and far
outside their ranges, of the wrong type, or misspell a key; or damage the file's bytes. A few
dozen examples run in `make test`; ``pytest -m fuzz`` runs several hundred.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from bad_inputs import ROOT, set_key
from cases import schema
from conftest import run_cli

SMALL = (ROOT / "cases" / "small.toml").read_text()
FAST = settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
LONG = settings(max_examples=400, deadline=None, suppress_health_check=list(HealthCheck))
TABLES = {"gear": schema.GEAR, "profile": schema.PROFILE, "analysis": schema.ANALYSIS, "mesh": schema.MESH,
          "mesh.quick": schema.MESH_PRESET, "mesh.paper": schema.MESH_PRESET, "fea": schema.FEA,
          "fea.paper": schema.FEA, "fea.flexspline": schema.MATERIAL}


def toml_value(v) -> str:
    """``v`` written as a TOML value."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"k{i} = {toml_value(x)}" for i, x in enumerate(v.values())) + "}"


def values_for(key: schema.Key):
    """Values around a key's range and far outside it, and of other types."""
    junk = st.one_of(st.text(max_size=8), st.booleans(), st.lists(st.integers(-3, 3), max_size=3),
                     st.dictionaries(st.just("a"), st.integers(), max_size=1))
    extreme = st.sampled_from([0, -1, 0.0, -0.0, 1e-300, -1e300, 1e300, math.nan, math.inf, -math.inf, 10 ** 30,
                               10 ** 400, 2 ** 63])
    if key.choices:
        return st.one_of(st.sampled_from(key.choices), junk, extreme)
    if key.kind is bool:
        return st.one_of(st.booleans(), junk, extreme)
    if key.kind is list:
        return st.one_of(st.lists(st.floats(-1, 12, allow_nan=False), min_size=0, max_size=4), junk, extreme)
    lo = key.lo if key.lo is not None else -1e6
    hi = key.hi if key.hi is not None else max(10.0 * abs(lo), 100.0)
    near = st.floats(lo - 0.5 * (hi - lo), hi + 0.5 * (hi - lo), allow_nan=False)
    if key.kind is int:
        near = st.integers(int(max(lo - 10, -2 ** 62)), int(min(hi + 10, 2 ** 62)))
    return st.one_of(near, near, extreme, junk)


@st.composite
def edits(draw):
    """(label, content) of a damaged case file."""
    text = SMALL
    labels = []
    for _ in range(draw(st.integers(1, 3))):
        table = draw(st.sampled_from(sorted(TABLES)))
        key = draw(st.sampled_from(TABLES[table].keys))
        if draw(st.integers(0, 9)) == 0:  # a typo of a real key
            name = key.name[:-1] if len(key.name) > 3 else key.name + "x"
            text = set_key(text, table, name, "1.0")
            labels.append(f"{table}.{name} (typo)")
            continue
        v = draw(values_for(key))
        text = set_key(text, table, key.name, toml_value(v))
        labels.append(f"{table}.{key.name} = {toml_value(v)[:40]}")
    data = text.encode()
    if draw(st.integers(0, 7)) == 0:  # damaged bytes
        at = draw(st.integers(0, len(data) - 1))
        data = data[:at] + draw(st.binary(min_size=1, max_size=4)) + data[at + 1:]
        labels.append(f"bytes at {at}")
    return "; ".join(labels), data


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def check(argv: list[str], out: Path, gear_teeth: int = 60) -> None:
    before = _snapshot(out)
    code, stdout, err = run_cli(argv)
    assert "Traceback" not in err, err
    if code == 0:
        summary = json.loads(stdout)
        for d in summary["designs"].values():
            assert math.isfinite(d["active_angle_deg"]) and 0 <= d["active_angle_deg"] <= 360
            assert math.isfinite(d["min_clearance_um"])
            assert 0 <= d["teeth_in_mesh_full"] <= 1000
        assert isinstance(summary["warnings"], list)
        return
    lines = err.strip().splitlines()
    assert code in (2, 3), err
    assert lines and lines[-1].startswith("swg: error: "), err
    assert sum(line.startswith("swg: error:") for line in lines) == 1, err
    assert _snapshot(out) == before and not list(out.glob(".*tmp*"))


def _case_run(tmp_path_factory, label_data) -> None:
    label, data = label_data
    d = tmp_path_factory.mktemp("fuzz")
    case = d / "case.toml"
    case.write_bytes(data)
    out = d / "out"
    out.mkdir()
    (out / "keep.txt").write_text("earlier result\n")
    # the failing examples must not write: send --out only to an existing folder and compare
    check(["synth", str(case), "--quiet", "--json", "--design", "traditional", "--out", str(out)], out)


@FAST
@given(edits())
def test_fuzz_case_files(tmp_path_factory, label_data):
    _case_run(tmp_path_factory, label_data)


OPTIONS = st.sampled_from(["--json", "--quiet", "--design", "--out", "--preset", "--jobs", "--bogus", "-x", "", "--",
                           "--design=traditional", "--design=helical", "--debug=1"])


@FAST
@given(st.lists(st.one_of(OPTIONS, st.text(max_size=6)), max_size=5))
def test_fuzz_synth_command_lines(tmp_path_factory, extra):
    d = tmp_path_factory.mktemp("argv")
    out = d / "out"
    out.mkdir()
    (out / "keep.txt").write_text("earlier result\n")
    cwd = os.getcwd()
    os.chdir(d)  # relative --out values land in this example's folder
    try:
        # a file that does not parse: the command line is checked, not the synthesis
        case = d / "case.toml"
        case.write_text("[gear\n")
        before = _snapshot(d)
        code, _, err = run_cli(["synth", str(case), *extra])
        assert "Traceback" not in err and code in (0, 2), err
        assert err.strip().splitlines()[-1].startswith("swg: error: ") or code == 0, err
        assert _snapshot(d) == before
    finally:
        os.chdir(cwd)


@pytest.mark.fuzz
@LONG
@given(edits())
def test_fuzz_case_files_long(tmp_path_factory, label_data):
    _case_run(tmp_path_factory, label_data)
