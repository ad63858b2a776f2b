"""The two designs: constant-clearance dedenda (traditional) and exact envelopes (conjugate)."""

import numpy as np
import pytest

from synthesis.curves import Curve
from synthesis.profiles import polar

UM = 1e-3


def _outside_blend(points, r_p, blend_um, off=0.0):
    R, _ = polar(points + [0.0, off])
    return np.abs(R - r_p) > blend_um * UM + 1e-6


def test_traditional_dedenda_keep_the_clearance(paper_result, gear):
    # backlash adjustment: the FS dedendum is the CS addendum at the major axis offset by c, so
    # every dedendum point lies c from it (outside the pitch blend); the offset is exact up to
    # the spline interpolation (1e-6 um), so 1e-4 um is safe
    design = paper_result.designs["traditional"]
    c = paper_result.inputs.clearance_um
    kin = gear.kinematics
    add = paper_result.addenda
    h = design.fs.blend_um
    ded = design.fs.dedendum.points
    ded = ded[_outside_blend(ded, gear.r_pf, h, gear.r_m)]
    _, d = Curve(kin.to_fs(add.cs, 0.0)).project(ded)
    np.testing.assert_allclose(np.abs(d) / UM, c, atol=1e-4)
    ded = design.cs.dedendum.points
    ded = ded[_outside_blend(ded, gear.r_pc, h)]
    _, d = Curve(kin.to_cs(add.fs, 0.0)).project(ded)
    np.testing.assert_allclose(np.abs(d) / UM, c, atol=1e-4)


@pytest.mark.parametrize("body", ["fs", "cs"])
def test_conjugate_fit_residual_far_below_a_micron(paper_result, body):
    flank = paper_result.conjugate_flanks[body]
    # edge-conjugate points are exact; the smoothing spline only regularises (docs/synthesis.md:
    # "far below 1 um"): measured 2e-5 um, bound 1e-3 um
    assert flank.fit_residual_um < 1e-3
    assert np.abs(flank.envelope.residual).max() < 1e-10


@pytest.mark.parametrize("dedendum_of, addendum_of", [("cs", "fs"), ("fs", "cs")])
def test_conjugate_dedendum_touches_the_swept_mate_addendum(paper_result, gear, dedendum_of, addendum_of):
    # conjugacy: over the action range the mate's swept addendum touches the dedendum (zero
    # clearance, up to the fit residual) and never cuts into it
    design = paper_result.designs["conjugate"]
    kin = gear.kinematics
    to_dedendum_frame = kin.to_cs if dedendum_of == "cs" else kin.to_fs
    a, b = design.info["conjugate_action_phi1_deg"][f"{dedendum_of}_dedendum"]
    ded = getattr(design, dedendum_of).dedendum
    add = getattr(design, addendum_of).addendum.sample(800)
    gaps = [ded.project(to_dedendum_frame(add, ph))[1].min() for ph in np.radians(np.linspace(a + 0.2, b - 0.2, 25))]
    # sampling 800 points leaves < 1e-3 um at a tangential minimum (curvature of the gap ~ 1/mm)
    assert np.abs(np.array(gaps) / UM).max() < 5e-3


def test_designs_share_the_modified_addenda(paper_result):
    # both designs differ only in the concave flanks (the paper's premise)
    t, c = paper_result.designs["traditional"], paper_result.designs["conjugate"]
    for body in ("fs", "cs"):
        at, ac = getattr(t, body).addendum.points, getattr(c, body).addendum.points
        np.testing.assert_allclose(at[-1], ac[-1], atol=1e-12)
        _, d = getattr(t, body).addendum.project(ac[len(ac) // 10:])
        assert np.abs(d).max() < 1e-9
