"""The studies the docs cite still run: benchmarks/study_*.py on the small demonstration gear.

docs/studies/mounting.md, gap_tolerance.md, penalty.md and fine_preset.md quote figures of
study_mounting.py, study_tolerance.py and study_load_path.py on the paper case, too costly to
rerun here. Each test calls the script's ``main(argv)`` in this process on cases/small.toml (60/62
teeth, quick mesh) with one mesh, one mounting step, two penalty pairs or two load paths, and
checks what the study's doc relies on: the figures exist, are finite, and obey the relations the
study draws from them. The scripts share one synthesis and one sector mesh of the traditional
design (benchmarks/convergence_sector.py caches them per process).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT / "benchmarks"))  # after the packages: its script names stay out of their way

import study_load_path  # noqa: E402
import study_mounting  # noqa: E402
import study_tolerance  # noqa: E402

from cases.case import load_case  # noqa: E402

SMALL = str(ROOT / "cases" / "small.toml")
# the sector's middle FS tooth on the small gear: phi1 about -35 deg, the middle of both designs'
# primary interval (23-48 deg), on the side a positive rim rotation loads
CENTRE = "-6"
# the small case's own quick flank size (um): the coarsest sector the quick preset gives
FLANK_UM = "60"
# a band's FE peak against its Hertz figure while the band spans a few elements: within a factor
# two (gap_tolerance.md: the FE peak moves by a factor two over the sizes, the Hertz figure 0.8 %)
FE_OVER_HERTZ = (0.5, 2.0)


def test_mounting_study_places_the_flanks_as_the_synthesis_assumes(tmp_path):
    """study_mounting.py: both formulations mount the FS on the generator; total Lagrangian puts
    the flank nodes within the loaded-contact threshold of the rigid-tooth kinematics and far
    closer than small strain does (mounting.md: 0.32 against 2.97 um on the paper case)."""
    out = tmp_path / "mounting.json"
    assert study_mounting.main(["--case", SMALL, "--design", "traditional", "--steps", "1", "--out", str(out)]) == 0
    r = json.loads(out.read_text())
    inputs = load_case(SMALL).synthesis
    z_f = inputs.gear.z_f
    # teeth within 60 deg of either major axis: two thirds of the ring, give or take the ends
    assert abs(r["teeth"] - 2 * z_f / 3) <= 2
    for name in ("small strain", "total Lagrangian"):
        (step,) = r["mounting"][name]
        assert step["newton"] > 0
        assert 0.0 <= step["penetration_um"] <= 0.01  # solve_contact's default gap tolerance
        d = r["vs_kinematics_um"][name]
        assert np.isfinite([d["max"], d["rms"], d["near_axis_max"]]).all()
        assert 0.0 < d["rms"] <= d["max"]
    tl, ss = r["vs_kinematics_um"]["total Lagrangian"], r["vs_kinematics_um"]["small strain"]
    assert tl["max"] < inputs.analysis.mesh_tolerance_um
    assert tl["max"] < ss["max"] / 4  # a factor 9 on the paper case
    # the same nodes, so the triangle inequality ties the three comparisons together
    assert abs(r["tl_vs_small_strain_um"]["max"] - ss["max"]) <= tl["max"] + 1e-9


def test_tolerance_study_keeps_the_load_and_the_hertz_figure(tmp_path):
    """study_tolerance.py at the gear case's penalty and tolerance and a tighter pair: each state
    meets its gap tolerance, the torque and the band's Hertz figure hardly move between them
    (gap_tolerance.md: 0.8 % for both over a factor 50 in tolerance), the FE peak follows Hertz
    within FE_OVER_HERTZ."""
    out = tmp_path / "tolerance.json"
    argv = ["--case", SMALL, "--centre-tooth", CENTRE, "--sizes", FLANK_UM,
            "--pairs", "1e7", "0.05", "1e8", "0.005", "--out", str(out)]
    assert study_tolerance.main(argv) == 0
    rows = json.loads(out.read_text())["rows"]
    assert [(r["penalty_mpa_per_mm"], r["tolerance_um"]) for r in rows] == [(1e7, 0.05), (1e8, 0.005)]
    for r in rows:
        assert "error" not in r, r.get("error")
        assert r["newton"] > 0
        assert 0.0 <= r["penetration_um"] <= r["tolerance_um"]
        assert r["torque_n_mm_per_mm"] > 0  # the positive rim rotation presses the loaded flanks
        # Gauss-point rows: the row pressures are the Gauss points', and a facet average of them
        # cannot exceed their largest
        assert r["peak_row_mpa"] == r["peak_gauss_mpa"]
        assert 0.0 < r["peak_facet_mpa"] <= r["peak_gauss_mpa"]
        assert r["hertz_half_width_um"] > 0
        assert FE_OVER_HERTZ[0] < r["fe_peak_of_that_band_mpa"] / r["hertz_peak_mpa"] < FE_OVER_HERTZ[1]
    # on 60 um flank elements the tolerance still lets the flanks overlap by a part of the band's
    # elastic approach: a few per cent, not the 0.8 % of the paper case's 3.75 um
    torque = [r["torque_n_mm_per_mm"] for r in rows]
    hertz = [r["hertz_peak_mpa"] for r in rows]
    assert max(torque) / min(torque) - 1 < 0.05
    assert max(hertz) / min(hertz) - 1 < 0.05


def test_load_path_study_levels_from_zero_are_one_step(tmp_path):
    """study_load_path.py, one step and two levels from zero multipliers: the same state (the
    rule of fea/gear/load_path.py, fine_preset.md: 1234.24 MPa either way on the paper sector),
    its band peak within FE_OVER_HERTZ of Hertz."""
    out = tmp_path / "load_path.json"
    argv = ["--case", SMALL, "--centre-tooth", CENTRE, "--size", FLANK_UM, "--paths", "0", "1", "--out", str(out)]
    assert study_load_path.main(argv) == 0
    one, levels = json.loads(out.read_text())["rows"]
    assert (one["levels"], levels["levels"]) == ([1.0], [0.5, 1.0])
    for r in (one, levels):
        assert np.isfinite([r["fe_peak_mpa"], r["hertz_peak_mpa"]]).all()
        assert FE_OVER_HERTZ[0] < r["fe_over_hertz"] < FE_OVER_HERTZ[1]
    assert levels["band"] == one["band"]
    # the penalty problem has one solution and the updates start from it either way: equal to the
    # Newton tolerance, far inside 0.1 %
    assert levels["fe_peak_mpa"] == pytest.approx(one["fe_peak_mpa"], rel=1e-3)
    assert levels["hertz_peak_mpa"] == pytest.approx(one["hertz_peak_mpa"], rel=1e-3)
    # the penalty pass alone overlaps by about p / eps (0.1 um at 1e3 MPa and 1e7 MPa/mm), far
    # beyond the 0.005 um tolerance: the multiplier updates must have run, on every level
    assert one["al_updates"] >= 1 and levels["al_updates"] >= 2
