"""Band refinement (meshing.mesh ``band_size_um``, synthesis.analysis.band_spots).

A loaded flank band of this gear is about 10 um wide, and its FE peak needs about five P2
elements across it (docs/fea.md, "What the peak needs"). The planar analysis says where the bands
will lie: each engaging tooth's flank stretch whose rigid clearance is within ``band_within_um``
of its smallest, and the CS feet of that stretch. Checked here:

- each CS foot lies in the CS tooth space its FS tooth meets: with z_c - z_f = 2 the FS falls one
  CS space behind per half turn, so the foot's angle is the FS tooth's within half an FS pitch
  (the flank sits a quarter pitch off the tooth's centre line, the mounting moves it by about
  0.15 pitch: 0.4 of a pitch at most, against a whole pitch for the wrong space);
- the band-refined mesh (of the small demonstration gear: seconds, not minutes) has elements
  of the band size (within gmsh's rounding of the element count per curve, 10 %) on the flank
  facets at the spots, and keeps the flank size away from them.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial import cKDTree

from cases.case import load_case
from meshing.mesh import band_points
from meshing.pipeline import mesh_design
from synthesis.analysis import band_spots

from conftest import ROOT


@pytest.fixture(scope="module")
def small_traditional():
    """The small demonstration gear's traditional design: its band mesh takes seconds, the
    paper gear's minutes, and band refinement does not depend on the tooth count."""
    from synthesis.pipeline import synthesize

    case = load_case(ROOT / "cases" / "small.toml")
    return case, synthesize(replace(case.synthesis, designs=("traditional",)))


def _angle(p: np.ndarray) -> np.ndarray:
    """Clockwise angle from +Y (rad), the geometry's convention (meshing.geometry.rotation)."""
    return np.arctan2(p[..., 0], p[..., 1])


def test_each_cs_foot_lies_in_the_space_its_fs_tooth_meets(paper_result):
    d = paper_result.designs["traditional"]
    g = d.gear
    pitch = 2 * np.pi / g.z_f
    spots = band_spots(d, 10.0, 2.0)
    assert len(spots) > 80
    for (i, side), (fs, cs, j) in spots.items():
        c, s = np.cos(2 * np.pi * j / g.z_c), np.sin(2 * np.pi * j / g.z_c)
        foot = (cs - [0.0, d.cs.frame_offset]) @ np.array([[c, s], [-s, c]]).T
        off = (_angle(foot).mean() - 2 * np.pi * i / g.z_f + np.pi) % (2 * np.pi) - np.pi
        assert abs(off) < 0.5 * pitch, (i, side, j, off / pitch)


def test_the_band_refined_mesh_has_the_band_size_at_the_spots(small_traditional):
    import gmsh

    case, result = small_traditional
    quick = case.mesh_preset("quick")
    settings = replace(quick, band_size_um=10.0, band_within_um=2.0, band_reach_um=8.0)
    d = result.designs["traditional"]
    spots = cKDTree(band_points(d, settings))

    def facets(s):
        gmsh.initialize(["-noenv"], readConfigFiles=False)
        gmsh.option.setNumber("General.Terminal", 0)
        try:
            md = mesh_design(gmsh, d, result.analyses["traditional"], s, "quick").data
        finally:
            gmsh.finalize()
        names = list(md.group_names)
        flank = np.isin(md.line_group, [names.index(n) for n in names if n.endswith(("_right", "_left"))])
        ends = md.points[md.lines[flank][:, :2], :2]  # (L, 2 ends, 2)
        length = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1) * 1e3
        return length, spots.query(ends.mean(axis=1))[0] * 1e3

    length, dist = facets(settings)
    at = dist < 2.0
    assert at.sum() > 100, at.sum()
    assert length[at].max() <= 1.1 * settings.band_size_um
    # the refinement stays local: engaging flank facets 200-400 um away are as long as in the
    # mesh without band refinement (the pitch blends and tip rounds refine them in both; the
    # median moves by a few facets' worth, well under 5 %)
    base, base_dist = facets(quick)
    ring = (dist > 200.0) & (dist < 400.0)
    assert np.median(length[ring]) >= 0.95 * np.median(base[(base_dist > 200.0) & (base_dist < 400.0)])
