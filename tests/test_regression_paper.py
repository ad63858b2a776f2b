"""Regression cases for the paper's comparison (cases/paper.toml), both designs.

`-m regression` (CI): `swg run` at the quick preset, against the quick preset's own
record (docs/results_quick_preset.json) and against the paper preset's converged reduction
(docs/results_paper_preset.json); both records are written by benchmarks/record_results.py from
a `swg run`. `-m paper` (opt-in, 7.0 GB): the paper preset against its record.

What the bands rest on. The headline peaks are the submodels' (fea.gear.submodel): converged figures
with a stated error (about 1.25 % per peak, 0.6-0.7 points on the reduction; docs/studies/submodels.md,
docs/studies/submodel_drive.md).
(a) The quick run against its own record: the mesh is deterministic on one machine (one gmsh
thread); a fresh clone on another machine moved a global peak by 1e-4 relative. Each peak is
checked to 0.5 % (fifty times that spread) and the reduction to 0.5 points: a change of the
model, the mesh or an input that moves the comparison by more fails. (b) The quick run's
reduction against the paper preset's, within the quick run's own stated error: the converged
reduction may not move by more than its error. The paper's 24.36 % is checked as a difference.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cases.case import load_case
from conftest import run_cli

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "cases" / "paper.toml"
PAPER_REDUCTION = 24.36  # %, paper.txt contact-stress table
PEAK_REL = 5e-3  # the record's band per peak (above)
REDUCTION_POINTS = 0.5  # the record's band of the reduction, percentage points (above)
QUICK_RECORD = json.loads((ROOT / "docs" / "results_quick_preset.json").read_text())


def _run(tmp_path_factory, preset: str) -> dict:
    out = tmp_path_factory.mktemp(f"paper_{preset}")
    jobs = "2" if preset == "quick" else "1"  # memory: about 3 GB per design at quick, 6.2 GB at paper
    code, text, err = run_cli(["run", str(PAPER), "--preset", preset, "--out", str(out), "--json", "--quiet",
                               "--jobs", jobs])
    assert code == 0, err[-3000:]
    assert (out / "report.html").is_file()
    return json.loads(text)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    return _run(tmp_path_factory, "quick")


def _fea(run: dict, name: str) -> dict:
    return run["designs"][name]["fea"]


def _reduction(t: float, c: float) -> float:
    return 100.0 * (1.0 - c / t)


@pytest.mark.regression
def test_conjugate_design_lowers_the_peak_contact_pressure(quick):
    t, c = _fea(quick, "traditional"), _fea(quick, "conjugate")
    assert c["peak_contact_pressure_mpa"] < t["peak_contact_pressure_mpa"]
    assert c["peak_flank_pressure_mpa"] < t["peak_flank_pressure_mpa"]


@pytest.mark.regression
def test_the_quick_preset_reproduces_its_record(quick):
    rec = QUICK_RECORD["designs"]
    for name in ("traditional", "conjugate"):
        f = _fea(quick, name)
        for key in ("peak_contact_pressure_mpa", "global_peak_contact_pressure_mpa", "hertz_peak_mpa"):
            assert f[key] == pytest.approx(rec[name][key], rel=PEAK_REL), (name, key)
        assert abs(f["teeth_in_contact"] - rec[name]["teeth_in_contact"]) <= 1, name
    recorded = _reduction(rec["traditional"]["peak_contact_pressure_mpa"], rec["conjugate"]["peak_contact_pressure_mpa"])
    assert quick["stress_reduction_percent"] == pytest.approx(recorded, abs=REDUCTION_POINTS)


RECORDED = json.loads((ROOT / "docs" / "results_paper_preset.json").read_text()) \
    if (ROOT / "docs" / "results_paper_preset.json").is_file() else None


@pytest.mark.regression
def test_headline_peaks_are_resolved_with_an_error(quick):
    """Both headline peaks come from submodels, above their unresolved global figure, with an
    error below 2 % (the studies' worst case: 1.2 % drive, 0.4 % mesh and cut)."""
    for name in ("traditional", "conjugate"):
        f = _fea(quick, name)
        assert f["peak_contact_source"] == "submodel" and f["submodels"], name
        assert f["peak_contact_pressure_mpa"] > f["global_peak_contact_pressure_mpa"], name
        assert 0.0 < f["peak_contact_pressure_error_percent"] < 2.0, name
    assert 0.0 < quick["stress_reduction_error_percent"] < 3.0


@pytest.mark.regression
def test_quick_reduction_within_its_error_of_the_paper_preset(quick):
    """(b) above: the quick run's converged reduction against the paper preset's recorded one."""
    assert RECORDED is not None, "docs/results_paper_preset.json is missing"
    rec = RECORDED["designs"]
    paper = _reduction(rec["traditional"]["peak_contact_pressure_mpa"], rec["conjugate"]["peak_contact_pressure_mpa"])
    assert "peak_contact_pressure_error_percent" in rec["traditional"], "the paper-preset record has no submodels"
    assert quick["stress_reduction_percent"] == pytest.approx(paper, abs=quick["stress_reduction_error_percent"])


@pytest.mark.regression
def test_the_difference_from_the_paper_reduction(quick):
    """swg's reduction against the paper's 24.36 %: the disagreement is itself a figure, held to
    the record's band."""
    rec = QUICK_RECORD["designs"]
    recorded = _reduction(rec["traditional"]["peak_contact_pressure_mpa"], rec["conjugate"]["peak_contact_pressure_mpa"])
    assert load_case(PAPER).paper["stress_reduction_percent"] == PAPER_REDUCTION  # the case states it
    assert quick["stress_reduction_percent"] - PAPER_REDUCTION == pytest.approx(recorded - PAPER_REDUCTION,
                                                                                abs=REDUCTION_POINTS)


@pytest.mark.regression
def test_no_edge_contact_at_any_torque_level(quick):
    """With the case's tip rounds no band of either design ends on a corner of the FS tooth."""
    for name in ("traditional", "conjugate"):
        assert _fea(quick, name)["edge_contact_teeth"] == []
        for level in quick["designs"][name]["sweep"]:
            assert level["edge_contact_teeth"] == [], (name, level["torque_nm"])


@pytest.mark.regression
def test_lower_peak_at_every_torque_of_the_sweep(quick):
    """The conjugate design's advantage away from the edges holds from 25 % to 200 % torque."""
    t, c = (quick["designs"][n]["sweep"] for n in ("traditional", "conjugate"))
    assert [s["torque_nm"] for s in t] == [s["torque_nm"] for s in c] and len(t) >= 3
    for a, b in zip(t, c):
        assert b["peak_flank_pressure_mpa"] < a["peak_flank_pressure_mpa"], (a["torque_nm"], a, b)


@pytest.mark.regression
def test_two_band_teeth_only_in_the_conjugate_design(quick):
    """The FE counterpart of the conjugate design's double-point meshing: flanks touching in
    two separate bands. The traditional design, with no double-point meshing, has none."""
    assert _fea(quick, "conjugate")["two_band_teeth"] > 0
    assert _fea(quick, "traditional")["two_band_teeth"] == 0
    assert quick["designs"]["conjugate"]["planar"]["double_point_phi1_deg"]
    assert not quick["designs"]["traditional"]["planar"]["double_point_phi1_deg"]


@pytest.mark.regression
def test_planar_figures_hold(quick):
    """The rigid-tooth figures of the paper's tables (docs/synthesis.md): the same primary
    interval for both designs, the conjugate design's extra interval and more teeth in mesh."""
    t, c = (quick["designs"][n]["planar"] for n in ("traditional", "conjugate"))
    # the margin is calibrated on this start (9.561 in the paper; 9.547 at the case's 0.1 um
    # rounding of the margin), the tip rounds on this end (49.589; docs/synthesis.md)
    (a, b), = t["intervals_by_pairing_deg"]["primary"]
    assert a == pytest.approx(9.547, abs=1e-3) and b == pytest.approx(49.589, abs=0.005)
    assert c["teeth_in_mesh_full"] > t["teeth_in_mesh_full"]
    assert c["secondary_intervals_deg"] and not t["secondary_intervals_deg"]


@pytest.mark.regression
def test_equilibrium_of_both_designs(quick):
    for name in ("traditional", "conjugate"):
        f = _fea(quick, name)
        assert f["reaction_torque_nm"] + f["wave_generator_torque_nm"] == pytest.approx(f["applied_torque_nm"],
                                                                                          rel=1e-4)
        assert f["max_penetration_um"] <= 0.05


# --- the paper preset: figures recorded in docs/results.md -----------------------------------

@pytest.mark.paper
def test_paper_preset_reproduces_the_recorded_figures(tmp_path_factory):
    assert RECORDED is not None, "docs/results_paper_preset.json is missing"
    run = _run(tmp_path_factory, "paper")
    for name, rec in RECORDED["designs"].items():
        f = _fea(run, name)
        for key in ("peak_contact_pressure_mpa", "peak_flank_pressure_mpa"):
            assert f[key] == pytest.approx(rec[key], rel=0.01), (name, key)
        assert abs(f["teeth_in_contact"] - rec["teeth_in_contact"]) <= 1
        assert f["two_band_teeth"] == rec["two_band_teeth"]
