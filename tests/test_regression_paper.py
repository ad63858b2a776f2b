"""Regression cases for the paper's comparison (cases/paper.toml), both designs.

`-m regression` (CI, 2-4 min): `swg run` at the quick preset. `-m paper` (opt-in, about
17 min and 7.0 GB: 17:18 on 2026-12-21): the paper preset, checked against the figures recorded in
docs/results_paper_preset.json (benchmarks/record_results.py; the designs recorded there).

What the bands rest on (docs/fea.md, the sector convergence study, Gauss-point peaks):

* At the quick preset's 30 um flank elements the peak pressure is off by up to +99 %
  (traditional: 1992 against 999 MPa converged) and +32 % (conjugate: 1326 against 1006), so
  the computed reduction carries a mesh error of about 34 percentage points (33 % at 30 um
  against -0.7 % converged on the same sector). The quick preset can only say that the
  reduction lies within 24.36 +- 34 % of the paper's figure, and that is what it asserts.
* At the paper preset (4 um) the peaks are converged within 0.3 %, and a remesh moves them by
  0.2 %; the recorded figures are checked to 1 %. Converged, that is, at the contact's gap
  tolerance of 0.05 um: tightening it to 0.005 um raises the sector's peaks by some 20 %, and
  at 0.05 um the full model's answer depended on the solver's path until each torque level
  started its multipliers from zero (2026-12-17; docs/fea.md, "The gap tolerance decides the
  peaks" and the gear model's load path). The 1 % check guards the code's reproducibility, not the
  physics.

Where swg and the paper disagree (the paper preset's reduction is 4 % overall, 66 % away from
the singular tip-edge contacts and 3 % on the smooth bands by Hertz, against the paper's
24.36 %; the FE teeth in contact do not grow) the tests assert swg's own figures and docs/results.md says why; they do not pretend.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import run_cli

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "cases" / "paper.toml"
PAPER_REDUCTION = 24.36  # %, paper.txt contact-stress table
QUICK_BAND = 34.0  # percentage points: the quick preset's mesh error of the reduction (above)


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


@pytest.mark.regression
def test_conjugate_design_lowers_the_peak_contact_pressure(quick):
    t, c = _fea(quick, "traditional"), _fea(quick, "conjugate")
    assert c["peak_contact_pressure_mpa"] < t["peak_contact_pressure_mpa"]
    assert c["peak_flank_pressure_mpa"] < t["peak_flank_pressure_mpa"]  # away from edge contacts too
    assert abs(quick["stress_reduction_percent"] - PAPER_REDUCTION) <= QUICK_BAND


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
    # rounding of the margin, docs/synthesis.md), the end is a prediction (paper 49.589)
    (a, b), = t["intervals_by_pairing_deg"]["primary"]
    assert a == pytest.approx(9.547, abs=1e-3) and abs(b - 49.589) < 0.3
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

RECORDED = json.loads((ROOT / "docs" / "results_paper_preset.json").read_text()) \
    if (ROOT / "docs" / "results_paper_preset.json").is_file() else None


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
