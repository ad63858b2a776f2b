"""The paper's reference figures: the case's [paper] table, and the computed-vs-paper comparison."""

import copy
import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from cases.case import CaseError, load_case, parse_case
from postprocess.compare import (DESIGN_FIGURES, FIGURES, OVERALL_FIGURES, compare, find, interval_deviation,
                                 stress_reduction_percent)
from postprocess.comparison_table import comparison_rows

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "cases" / "paper.toml"


@pytest.fixture()
def data():
    return tomllib.loads(PAPER.read_text())


def test_paper_table_holds_the_papers_figures():
    p = load_case(PAPER).paper
    assert p["stress_reduction_percent"] == 24.36
    assert p["teeth_in_mesh_increase_percent"] == 15.8
    assert p["traditional"]["peak_contact_pressure_mpa"] == 141.82
    assert p["conjugate"]["peak_contact_pressure_mpa"] == 107.27
    for d in ("traditional", "conjugate"):
        assert p[d]["primary_intervals_deg"] == [[9.561, 49.589]]
    assert p["traditional"]["secondary_intervals_deg"] == []
    assert p["conjugate"]["secondary_intervals_deg"] == [[1.146, 8.365]]
    assert (p["traditional"]["teeth_in_mesh_sector"], p["conjugate"]["teeth_in_mesh_sector"]) == (19, 22)
    assert (p["traditional"]["teeth_in_mesh_full"], p["conjugate"]["teeth_in_mesh_full"]) == (76, 88)
    # the paper's own figures agree with each other: 24.36 % from its two peaks, 15.8 % from 22 / 19
    assert stress_reduction_percent(141.82, 107.27) == pytest.approx(24.36, abs=0.005)
    assert 100 * (22 / 19 - 1) == pytest.approx(15.8, abs=0.05)


def test_every_key_is_a_compared_figure():
    p = load_case(PAPER).paper
    assert {k for k in p if k not in ("traditional", "conjugate")} <= set(OVERALL_FIGURES)
    for d in ("traditional", "conjugate"):
        assert set(p[d]) <= set(DESIGN_FIGURES)


def test_paper_table_is_optional(data):
    del data["paper"]
    assert parse_case(data).paper == {}


@pytest.mark.parametrize("stage", ["synth", "mesh", "solve"])
def test_paper_table_does_not_enter_the_content_key(data, stage):
    with_paper = parse_case(copy.deepcopy(data))
    edited = copy.deepcopy(data)
    edited["paper"]["traditional"]["peak_contact_pressure_mpa"] = 1.0
    without = copy.deepcopy(data)
    del without["paper"]
    for preset in ("quick", "paper"):
        key = with_paper.key(stage, preset)
        assert key == parse_case(edited).key(stage, preset) == parse_case(without).key(stage, preset)


BAD = [
    ("a string", ("conjugate", "peak_contact_pressure_mpa"), "107 MPa", "paper.conjugate.peak_contact_pressure_mpa"),
    ("a boolean", (None, "stress_reduction_percent"), True, "paper.stress_reduction_percent"),
    ("not finite", ("traditional", "active_angle_deg"), math.nan, "paper.traditional.active_angle_deg"),
    ("flat pair", ("traditional", "primary_intervals_deg"), [9.561, 49.589], "paper.traditional.primary_intervals_deg"),
    ("short pair", ("conjugate", "secondary_intervals_deg"), [[1.146]], "paper.conjugate.secondary_intervals_deg"),
    ("text in pair", ("conjugate", "secondary_intervals_deg"), [[1.146, "8.365"]],
     "paper.conjugate.secondary_intervals_deg"),
    ("reversed", ("conjugate", "secondary_intervals_deg"), [[8.365, 1.146]], "paper.conjugate.secondary_intervals_deg"),
    ("unknown figure", ("conjugate", "peak_contact_pressure_MPa"), 107.27, "paper.conjugate.peak_contact_pressure_MPa"),
    ("design figure at the top", (None, "peak_contact_pressure_mpa"), 1.0, "paper.peak_contact_pressure_mpa"),
    ("unknown design", ("involute", "active_angle_deg"), 1.0, "paper.involute"),
]


@pytest.mark.parametrize("label,where,value,field", BAD, ids=[b[0] for b in BAD])
def test_bad_paper_value_names_its_field(data, label, where, value, field):
    table, key = where
    target = data["paper"] if table is None else data["paper"].setdefault(table, {})
    target[key] = value
    with pytest.raises(CaseError) as e:
        parse_case(data)
    assert e.value.field == field
    assert str(e.value).startswith(field + ": ")


def test_bad_paper_value_is_one_line_from_the_command(tmp_path):
    case = tmp_path / "case.toml"
    case.write_text(PAPER.read_text().replace("peak_contact_pressure_mpa = 107.27", 'peak_contact_pressure_mpa = "x"'))
    r = subprocess.run([sys.executable, "-m", "cases.cli", "synth", str(case), "--quiet"], check=False,
                       capture_output=True, text=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip().startswith("swg: error: paper.conjugate.peak_contact_pressure_mpa: must be a number")


# --- compare() --------------------------------------------------------------------------------

def _designs(trad_peak=141.82, conj_peak=107.27):
    planar = {
        "traditional": {"intervals_by_pairing_deg": {"primary": [[9.5, 49.8]]}, "secondary_intervals_deg": [],
                        "active_angle_deg": 40.3, "teeth_in_mesh_sector": 20, "teeth_in_mesh_full": 80,
                        "double_point_phi1_deg": [], "reentry_count": 0},
        "conjugate": {"intervals_by_pairing_deg": {"primary": [[11.0, 49.8]]},
                      "secondary_intervals_deg": [[0.0, 9.6], [9.9, 10.3]], "active_angle_deg": 49.8,
                      "teeth_in_mesh_sector": 23, "teeth_in_mesh_full": 90,
                      "double_point_phi1_deg": [[0.0, 16.3]], "reentry_count": 1},
    }
    fea = {"traditional": {"peak_contact_pressure_mpa": trad_peak, "peak_flank_pressure_mpa": 100.0,
                           "teeth_in_contact": 42, "two_band_teeth": 0},
           "conjugate": {"peak_contact_pressure_mpa": conj_peak, "peak_flank_pressure_mpa": 60.0,
                         "teeth_in_contact": 40, "two_band_teeth": 6}}
    return {n: {"planar": planar[n], "fea": fea[n]} for n in planar}


def test_stress_reduction_hand_example():
    assert stress_reduction_percent(141.82, 107.27) == pytest.approx(24.3618, abs=1e-4)
    assert stress_reduction_percent(100.0, 120.0) == pytest.approx(-20.0)
    with pytest.raises(ValueError):
        stress_reduction_percent(0.0, 1.0)


def test_compare_reproduces_the_papers_reduction_from_its_own_peaks():
    c = compare(_designs(), load_case(PAPER).paper, z_f=160)
    e = find(c, "stress_reduction_percent")
    assert e["computed"] == pytest.approx(24.3618, abs=1e-4) and e["paper"] == 24.36
    assert e["deviation"] == pytest.approx(0.0018, abs=1e-4)
    assert e["deviation_percent"] is None  # a percentage deviates in percentage points only
    for d in ("traditional", "conjugate"):
        p = find(c, "peak_contact_pressure_mpa", d)
        assert p["deviation"] == 0.0 and p["deviation_percent"] == 0.0 and p["unit"] == "MPa"


def test_compare_deviations_by_hand():
    c = compare(_designs(trad_peak=283.64, conj_peak=107.27), load_case(PAPER).paper, z_f=160)
    p = find(c, "peak_contact_pressure_mpa", "traditional")
    assert p["deviation"] == pytest.approx(141.82) and p["deviation_percent"] == pytest.approx(100.0)
    a = find(c, "active_angle_deg", "conjugate")
    assert a["deviation"] == pytest.approx(2.2) and a["deviation_percent"] == pytest.approx(100 * 2.2 / 47.6)
    t = find(c, "teeth_in_mesh_sector", "traditional")
    assert t["computed"] == 20 and t["deviation"] == 1 and t["deviation_percent"] == pytest.approx(100 / 19)
    assert find(c, "teeth_engaged_percent", "conjugate")["computed"] == pytest.approx(56.25)
    inc = find(c, "teeth_in_mesh_increase_percent")
    assert inc["computed"] == pytest.approx(15.0) and inc["deviation"] == pytest.approx(-0.8)
    # intervals: end by end, in deg
    pr = find(c, "primary_intervals_deg", "conjugate")
    assert pr["deviation"] == [[pytest.approx(1.439), pytest.approx(0.211)]] and pr["unit"] == "deg"
    sec = find(c, "secondary_intervals_deg", "conjugate")
    assert sec["deviation"] == [[pytest.approx(-1.146), pytest.approx(1.235)]]
    assert "9.900–10.300" in sec["note"]  # the extra computed interval is named, not hidden
    assert find(c, "secondary_intervals_deg", "traditional")["deviation"] == []  # none and none
    # figures the paper gives no number for: listed, paper None, no deviation
    f = find(c, "peak_flank_pressure_mpa", "conjugate")
    assert f["computed"] == 60.0 and f["paper"] is None and f["deviation"] is None and f["swg_only"]
    assert find(c, "two_band_teeth", "conjugate")["paper_statement"] == "several"
    assert find(c, "flank_stress_reduction_percent")["computed"] == pytest.approx(40.0)


def test_compare_without_fea_or_z_f_leaves_those_figures_open():
    designs = {n: {"planar": d["planar"]} for n, d in _designs().items()}
    c = compare(designs, load_case(PAPER).paper)
    assert find(c, "peak_contact_pressure_mpa", "traditional")["computed"] is None
    assert find(c, "stress_reduction_percent")["computed"] is None
    assert find(c, "teeth_engaged_percent", "traditional")["computed"] is None
    assert find(c, "active_angle_deg", "traditional")["computed"] == 40.3


def test_interval_deviation_matches_by_overlap():
    dev, note = interval_deviation([[20.0, 30.0], [1.0, 8.0]], [[1.146, 8.365]])
    assert dev == [[pytest.approx(-0.146), pytest.approx(-0.365)]] and "20.000–30.000" in note
    dev, note = interval_deviation([], [[1.0, 2.0]])
    assert dev == [] and "swg computes none" in note
    dev, note = interval_deviation([[1.0, 2.0]], [])
    assert dev == [] and "paper gives none" in note


def test_comparison_rows_follow_the_figures_and_end_with_the_stress_reduction():
    c = compare(_designs(), load_case(PAPER).paper, z_f=160)
    rows = comparison_rows(c)
    assert len(rows) == len(FIGURES) and all(r.figure.startswith(f.label) for r, f in zip(rows, FIGURES))
    assert rows[-3].figure.startswith("peak contact stress reduction") and rows[-2].swg_only and rows[-1].swg_only
    first = rows[0].cells["traditional"]
    assert (first.computed, first.paper, first.deviation) == ("9.500–49.800", "9.561–49.589", "-0.061 / +0.211")
    peak = next(r for r in rows if r.figure == "peak contact pressure (MPa)")
    assert peak.cells["conjugate"].paper == "107.27" and peak.cells["conjugate"].deviation == "+0.00 (+0.0 %)"
    red = rows[-3]
    assert red.cells["traditional"].computed == "baseline"
    assert (red.cells["conjugate"].computed, red.cells["conjugate"].paper) == ("24.36", "24.36")
