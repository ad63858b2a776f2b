"""Rack-approximation addenda, the planar modification and the assembly of one tooth side."""

import numpy as np
import pytest

from synthesis.curves import Chain
from synthesis.addenda import Modification, modify_addenda, penetration, rack_addenda
from synthesis.profiles import from_polar, min_radius, polar, signed_curvature

UM = 1e-3  # mm


def _rack(gear, theta):
    """Unwrapped rack curves of docs/synthesis.md (K the pitch point, lambda = 1/2)."""
    m, k = gear.m, gear.w0
    L = np.stack([0.5 * m * (theta - k * np.sin(theta)), -k * m * (1 - np.cos(theta))], axis=-1)
    F = np.stack([0.25 * m * (np.pi - theta + k * np.sin(theta)), 0.5 * k * m * (1 - np.cos(theta))], axis=-1)
    C = np.stack([0.25 * m * (np.pi + theta - k * np.sin(theta)), -0.5 * k * m * (1 - np.cos(theta))], axis=-1)
    return L, F, C


def test_rack_addenda_are_conjugate_under_the_rack_motion(gear):
    # similarity method: the FS point F(theta), carried by the rack motion L(theta), lands on the
    # CS point C(theta) with parallel tangents; exact algebra, so roundoff (1e-15 mm) is the bound
    th = np.linspace(0.01, gear.theta_max, 200)
    L, F, C = _rack(gear, th)
    np.testing.assert_allclose(F + L, C, atol=1e-15)
    dF = np.gradient(F, th, axis=0)
    dC = np.gradient(C, th, axis=0)
    cross = dF[:, 0] * dC[:, 1] - dF[:, 1] * dC[:, 0]
    # both are images of the same curve: tangents are parallel (finite differences: 1e-6 relative)
    assert np.max(np.abs(cross) / (np.linalg.norm(dF, axis=1) * np.linalg.norm(dC, axis=1))) < 1e-3


def test_wrapped_addenda_reach_the_addendum_circles(gear):
    # theta_max = arccos(1 - 2 ha / w0): y = ha m exactly; wrapping keeps the radius (roundoff)
    fs, cs = rack_addenda(gear, np.array([0.0, gear.theta_max]))
    R_fs, _ = polar(fs + [0.0, gear.r_m])
    R_cs, _ = polar(cs)
    assert R_fs[0] == pytest.approx(gear.r_pf, abs=1e-12) and R_fs[1] == pytest.approx(gear.r_af, abs=1e-12)
    assert R_cs[0] == pytest.approx(gear.r_pc, abs=1e-12) and R_cs[1] == pytest.approx(gear.r_ac, abs=1e-12)
    # theta_max = 101.5 deg for ha = 0.6 (docs/synthesis.md)
    assert np.degrees(gear.theta_max) == pytest.approx(101.54, abs=0.01)


def test_unmodified_addenda_interfere_by_microns(gear):
    # docs/synthesis.md: 6-8 um of interference over phi1 of about 0-49.5 deg
    th = np.linspace(np.radians(0.2), gear.theta_max, 400)
    fs, cs = rack_addenda(gear, th)
    phi1 = np.radians(np.arange(0.0, 52.0, 0.25))
    pf, pc = penetration(gear, fs, cs, phi1)
    assert 6.0 < np.max(pf) / UM < 8.0
    # the two addenda are congruent (lambda = 1/2): same worst penetration from either side
    assert np.max(pf) == pytest.approx(np.max(pc), abs=1e-3 * UM)


def test_modification_removes_the_interference(paper_result, gear):
    add = paper_result.addenda
    margin = paper_result.inputs.modification.margin_um
    assert 6.0 < add.interference_before_um < 8.0
    # after: the deepest point keeps exactly the margin (penetration = -margin), checked on a
    # finer phi1 grid than the modification used (0.05 vs 0.25 deg): parabolic refinement of the
    # maximum leaves 1e-5 um (measured), so 1e-3 um is a safe bound
    phi1 = np.radians(np.arange(0.0, 56.0, 0.05))
    pf, pc = penetration(gear, add.fs, add.cs, phi1)
    assert max(np.max(pf), np.max(pc)) / UM == pytest.approx(-margin, abs=1e-3)
    # the relief is a few um, never negative
    assert add.relief_fs_um.min() >= 0 and add.relief_fs_um.max() < 5.0


def test_modified_addenda_are_truncated_on_the_addendum_circles(paper_result, gear):
    add = paper_result.addenda
    R_tip_fs = np.hypot(add.fs[-1, 0], add.fs[-1, 1] + gear.r_m)
    R_tip_cs = np.hypot(*add.cs[-1])
    # bisection on the spline to 60 halvings: far below 1e-9 mm
    assert R_tip_fs == pytest.approx(gear.r_af, abs=1e-9)
    assert R_tip_cs == pytest.approx(gear.r_ac, abs=1e-9)


@pytest.mark.parametrize("design", ["traditional", "conjugate"])
@pytest.mark.parametrize("body", ["fs", "cs"])
def test_side_pieces_join_and_keep_orientation(paper_result, design, body):
    side = getattr(paper_result.designs[design], body)
    pieces = side.pieces
    for a, b in zip(pieces[:-1], pieces[1:]):
        # consecutive pieces share their end points (spline interpolation through the samples)
        assert np.linalg.norm(a.points[-1] - b.points[0]) < 1e-9
    # tangent continuity root land -> fillet -> dedendum -> blend -> addendum -> tip round ->
    # tip land (the case rounds the tip edge)
    assert pieces[-2].name == "tip_round"
    for a, b in zip(pieces[:-1], pieces[1:]):
        ta, tb = a.tangent(np.array([1.0]))[0], b.tangent(np.array([0.0]))[0]
        assert np.degrees(np.arccos(np.clip(ta @ tb, -1, 1))) < 0.5
    # material on the left: a point inside the tooth (FS) / the tooth next to the space (CS)
    gear = paper_result.inputs.gear
    if body == "fs":
        inside = np.array([0.0, gear.r_pf - gear.r_m])
        outside = from_polar(gear.r_pf, np.pi / gear.z_f) - [0.0, gear.r_m]
    else:
        inside = from_polar(gear.r_pc, np.pi / gear.z_c)
        outside = np.array([0.0, gear.r_pc])
    d_in = Chain(pieces).signed_distance(inside[None])[0][0]
    d_out = Chain(pieces).signed_distance(outside[None])[0][0]
    assert d_in < 0 < d_out


@pytest.mark.parametrize("design", ["traditional", "conjugate"])
@pytest.mark.parametrize("body", ["fs", "cs"])
def test_the_pitch_blend_is_curvature_continuous(paper_result, design, body):
    # the quintic blend takes the neighbours' end curvatures: at the traditional step its
    # curvature is about 175 /mm (5.7 um radius) inside, and it must not jump at the joints;
    # the bound is the interpolating splines' end-derivative error (0.01 /mm measured, against
    # jumps of 170 /mm that a C1 cubic blend makes there)
    side = getattr(paper_result.designs[design], body)
    k_ded, k_add = signed_curvature(side.dedendum, 1.0), signed_curvature(side.addendum, 0.0)
    assert signed_curvature(side.blend, 0.0) == pytest.approx(k_ded, abs=0.05)
    assert signed_curvature(side.blend, 1.0) == pytest.approx(k_add, abs=0.05)
    assert min_radius(side.blend) >= paper_result.inputs.blend_min_radius_um * UM


@pytest.mark.parametrize("body", ["fs", "cs"])
def test_fillet_is_tangent_to_the_root_circle(paper_result, body):
    gear = paper_result.inputs.gear
    side = getattr(paper_result.designs["traditional"], body)
    r_root = gear.r_ff if body == "fs" else gear.r_fc
    off = -side.frame_offset
    R = np.hypot(side.fillet.points[:, 0], side.fillet.points[:, 1] + off)
    # the arc touches the root circle at its first point and stays on the tooth-space side
    assert R[0] == pytest.approx(r_root, abs=1e-9)
    assert (R >= r_root - 1e-9).all() if body == "fs" else (R <= r_root + 1e-9).all()
    assert 0.0 < side.fillet_radius < 0.5 * gear.m


def test_mirrored_side_is_the_mirror_image(paper_result):
    side = paper_result.designs["conjugate"].fs
    left = side.mirrored()
    np.testing.assert_allclose(left.addendum.points[::-1] * [-1, 1], side.addendum.points, atol=1e-15)


def test_pitch_relief_adds_relief_at_the_pitch_point(gear):
    base = modify_addenda(gear, Modification(margin_um=0.0, pitch_relief_um=0.0), n=300)
    relieved = modify_addenda(gear, Modification(margin_um=0.0, pitch_relief_um=4.0,
                                                 pitch_relief_theta_deg=20.0), n=300)
    extra = relieved.relief_fs_um - base.relief_fs_um
    # half of 4 um at the pitch end (theta = 0.2 deg: (1 - 0.2/20)^2 = 0.98), zero beyond 20 deg
    assert extra[0] == pytest.approx(2.0 * (1 - 0.2 / 20) ** 2, abs=1e-9)
    assert np.all(np.abs(extra[np.degrees(base.theta) > 20.0]) < 1e-12)
