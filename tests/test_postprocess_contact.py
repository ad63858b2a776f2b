"""Flank coordinates and contact bands on synthetic data with known answers."""

import numpy as np
import pytest

from postprocess.contact import bands, flank_coordinates, summary, tip_corners


def _arc_chain(n=10, R=2.0, shuffle=True):
    """Quarter circle of radius R split into n P2 facets, some reversed, in random order."""
    t = np.linspace(0.0, np.pi / 2, n + 1)
    pts = lambda a: np.stack([R * np.cos(a), 1.0 + R * np.sin(a)], axis=-1)  # noqa: E731
    X = np.stack([pts(t[:-1]), pts(t[1:]), pts(0.5 * (t[:-1] + t[1:]))], axis=1)
    ends = np.stack([np.arange(n), np.arange(1, n + 1)], axis=1)
    rev = np.arange(n) % 3 == 1
    X[rev] = X[rev][:, [1, 0, 2]]
    ends[rev] = ends[rev][:, ::-1]
    order = np.random.default_rng(1).permutation(n) if shuffle else np.arange(n)
    return X[order], ends[order], rev[order], order


def test_flank_coordinate_is_arc_length_from_the_end_nearest_the_centre():
    X, ends, rev, order = _arc_chain()
    xi = np.array([0.0, 0.5, 1.0])
    s, total = flank_coordinates(X, ends, np.zeros(len(X), int), xi)
    R, n = 2.0, 10
    # the chain starts at angle 0 (point (2, 1), radius sqrt 5) vs (0, 3): radius 3 -> starts at (2, 1)
    start = order * (np.pi / 2 / n) * R
    # a P2 chord of a circle arc is within (h^4) of the arc: 1e-5 relative here
    expect = start[:, None] + np.where(rev[:, None], (1 - xi)[None], xi[None]) * (np.pi / 2 / n) * R
    assert np.allclose(s, expect, rtol=1e-4, atol=1e-5)
    assert total[0] == pytest.approx(np.pi, rel=1e-5)


def test_two_bands_on_one_flank_and_edge_flag():
    F, Q = 20, 6
    s = np.linspace(0, 1, F * Q).reshape(F, Q)
    p = np.zeros((F, Q))
    p[2:5] = 100.0     # band 1 (s 0.1-0.25)
    p[10:12] = 50.0    # band 2
    p[19, 3:] = 80.0   # reaches the flank end: edge contact
    w = np.full((F, Q), 1.0 / (F * Q))
    tooth = np.zeros(F, int)
    side = np.zeros(F, int)
    bl = bands(s, p, w, tooth, side, 100.0, thickness=2.0, lengths={0: 1.0})
    assert len(bl) == 3
    assert [b.edge for b in bl] == [False, False, True]
    assert bl[0].s_start_mm == pytest.approx(s[2, 0]) and bl[0].s_end_mm == pytest.approx(s[4, -1])
    assert bl[0].force_n == pytest.approx(100.0 * 18 / 120 * 2.0)
    out = summary(bl).to_json()
    assert out["teeth_in_contact"] == 1 and out["two_band_teeth"] == 1
    assert out["edge_contact_teeth"] == [0]
    assert out["peak_flank_pressure_mpa"] == pytest.approx(100.0)
    # located on the first band (the edge band is left out), at its middle
    assert out["peak_flank_at"]["tooth"] == 0 and out["peak_flank_at"]["s_mm"] == pytest.approx(
        0.5 * (s[2, 0] + s[4, -1]), abs=1e-5)


def test_weightless_points_neither_split_nor_make_a_band():
    # segment rules pad each facet with weightless copies of its end point (fea.core.contact_pair): inside
    # a band they must not split it, alone they must not form one (their force would be 0 / 0)
    F, Q = 10, 8
    s = np.linspace(0, 1, F * Q).reshape(F, Q)
    w = np.full((F, Q), 1.0 / (F * Q))
    w[:, 6:] = 0.0
    p = np.zeros((F, Q))
    p[2:5, :6] = 100.0          # one band over three facets, its pads p = 0 between them
    p[8, 6:] = 100.0            # pads only: no band
    bl = bands(s, p, w, np.zeros(F, int), np.zeros(F, int), 100.0, thickness=1.0, lengths={0: 1.0})
    assert len(bl) == 1 and bl[0].force_n == pytest.approx(100.0 * 18 / 80)


def test_richardson_recovers_a_second_order_sequence():
    from postprocess.convergence import richardson

    h = [4.0, 2.0, 1.0]
    vals = [100.0 + 3.0 * x ** 2 for x in h]
    out = richardson(h, vals)
    assert out["extrapolated"] == pytest.approx(100.0, rel=1e-12)
    assert out["order"] == pytest.approx(2.0, rel=1e-12)
    assert richardson(h, [1.0, 2.0, 1.5])["extrapolated"] is None


def test_a_point_dipping_under_the_threshold_does_not_split_a_band():
    # contact points 1 um apart (s in mm); one cold point inside a band leaves one band, a
    # 20 um stretch without contact makes two (the double-point bands lie 16-60 um apart)
    s = (np.arange(60) * 1e-3)[None, :]
    w = np.full_like(s, 1e-3)
    for cold, expect in ((slice(10, 11), 1), (slice(10, 30), 2)):
        p = np.zeros_like(s)
        p[0, 5:40] = 100.0
        p[0, cold] = 0.5  # below 2 % of the peak
        bl = bands(s, p, w, np.zeros(1, int), np.zeros(1, int), 100.0, thickness=1.0, lengths={0: 1.0})
        assert len(bl) == expect
    assert summary(bl).to_json()["two_band_teeth"] == 1


def _p2(a: np.ndarray, b: np.ndarray, mid: np.ndarray) -> np.ndarray:
    return np.array([a, b, mid])


@pytest.mark.parametrize("turn_deg, corner", [(58.0, True), (0.0, False)])
def test_a_tip_end_is_an_edge_only_at_a_corner(turn_deg, corner):
    # a working flank (side 0) of two straight P2 facets running outwards to node 2, where the
    # tip land (side 2) leaves it turned by turn_deg: 58 deg is the paper gear's sharp FS tip
    # edge, 0 deg a tip round's tangent join
    up = np.array([0.0, 1.0])
    t = np.radians(turn_deg)
    land = np.array([np.sin(t), np.cos(t)])
    P = [np.array([0.0, 10.0]), np.array([0.0, 10.1]), np.array([0.0, 10.2])]
    X = np.array([_p2(P[0], P[1], 0.5 * (P[0] + P[1])), _p2(P[1], P[2], 0.5 * (P[1] + P[2])),
                  _p2(P[2], P[2] + 0.1 * land, P[2] + 0.05 * land)])
    ends = np.array([[0, 1], [1, 2], [2, 3]])
    tooth, side = np.zeros(3, int), np.array([0, 0, 2])
    corners = tip_corners(X, ends, tooth, side)
    assert corners == {0: corner}
    assert up @ land == pytest.approx(np.cos(t))
    # a band reaching the flank's tip end
    s = np.linspace(0.0, 0.2, 12).reshape(2, 6)
    p = np.zeros((2, 6))
    p[1, 3:] = 100.0
    w = np.full((2, 6), 0.2 / 12)
    bl = bands(s, p, w, tooth[:2], side[:2], 100.0, thickness=1.0, lengths={0: 0.2}, corners=corners)
    assert [b.edge for b in bl] == [corner]


def test_torsional_stiffness_is_the_secant_of_the_upper_half_in_nm_per_arcmin():
    """A sweep whose rotation is an offset (the backlash closure) plus T / K: the secant between
    the last two levels up to the rated torque returns K exactly, in N m per arcmin (1 arcmin =
    pi / 10800 rad), and a level above the rated torque is not used."""
    from postprocess.results import torsional_stiffness
    from postprocess.summary import LevelSummary

    k_nm_per_rad, offset_urad = 4.0e4, 50.0
    levels = [5.5, 11.0, 22.0, 44.0]
    rot = {t: offset_urad + 1e6 * t / k_nm_per_rad for t in levels[:3]}
    rot[44.0] = rot[22.0] + 1e6 * 22.0 / (3 * k_nm_per_rad)  # stiffer above the rated torque
    curve, k = torsional_stiffness([LevelSummary.from_json({"torque_nm": t, "rotation_urad": rot[t]}) for t in levels],
                                   22.0)
    assert k == pytest.approx(k_nm_per_rad * np.pi / 10800, rel=1e-4)
    assert [p[0] for p in curve] == levels
    assert torsional_stiffness([LevelSummary.from_json({"torque_nm": 22.0, "rotation_urad": 9.0})], 22.0)[1] is None
