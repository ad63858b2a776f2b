"""The Hertz estimate of a contact band (postprocess/hertz.py) against closed forms.

- A P2 facet's curvature with its nodes on a circle, to O((h / R)^2), with the sign of the
  body's side (convex +, concave -); a straight facet's is zero.
- The line-contact formulas against docs/fea.md's Hertz numbers, which swg verify's
  cylinder on a block meets within 1 % (p0 = sqrt(P E* / (pi R)), b = sqrt(4 P R / (pi E*))),
  and the pair of them: the force they imply, pi b p0 / 2, is the force put in.
- The FE state of the Hertz verification problem (fea.verification.hertz): the band's force and the
  cylinder's and block's curvatures from their facets at the peak give the closed-form p0 within
  1 % (the facet curvature of a R = 10 mm arc, and the FE band force, which is the applied load
  within the solver tolerance).
- The refusals: a band whose relative curvature changes by more than a quarter across it (a
  point on an arc of half the curvature, as the check at s_peak -+ b passes it), or whose
  half-width exceeds R* / 20, gets no figure (exact: nan or the closed form to roundoff).
- postprocess.results' choice of those points on a gear flank: an FE band narrower than its
  Hertz width, on a flank whose curvature halves between the band's end and s_peak + b, gets no
  figure; with one curvature along the flank it gets the closed form (the mutation that drops
  the -+ b points fails it, checked).
"""

from types import SimpleNamespace

import numpy as np
import pytest

from fea.core.facets import _shape
from fea.core.material import Material
from postprocess.hertz import facet_curvature, line_contact


@pytest.mark.parametrize("convex", [True, False])
def test_the_curvature_of_a_facet_on_a_circle_is_one_over_its_radius(convex):
    # a P2 facet of 4 um (the paper preset's) with its three nodes on a circle of R 0.42 mm:
    # the quadratic through them has curvature 1/R to O((h / R)^2) ~ 1e-4; on the traditional
    # design's 5.8 um pitch blend (h / R = 0.7) 12.5 % low at a facet end and 3 % high at its
    # middle (measured), so the band estimate carries up to 6 % there (p0 ~ sqrt(kappa))
    for R, h, tol in ((0.42, 0.004, 1e-4), (0.006, 0.004, 0.13)):
        c = np.array([3.0, -1.0])
        a = h / R
        X = c + R * np.array([[np.cos(-a / 2), np.sin(-a / 2)], [np.cos(a / 2), np.sin(a / 2)], [1.0, 0.0]])
        for xi in (0.0, 0.3, 0.5):
            mid = X[0] * (1 - xi) * (1 - 2 * xi) + X[1] * xi * (2 * xi - 1) + X[2] * 4 * xi * (1 - xi)
            out = (mid - c) / np.linalg.norm(mid - c) * (1 if convex else -1)
            k = facet_curvature(X, xi, out)
            assert k == pytest.approx((1 if convex else -1) / R, rel=tol), (R, xi)
    line = np.array([[0.0, 0.0], [0.004, 0.0], [0.002, 0.0]])
    assert facet_curvature(line, 0.3, np.array([0.0, 1.0])) == 0.0  # a straight facet


def test_line_contact_is_hertz():
    E, nu, P, R = 206_000.0, 0.3, 9.214, 0.2128  # the sector band of the module docstring
    Es = Material(E, nu).contact_modulus(Material(E, nu), "strain")
    p0, b = line_contact(P, 1 / R, Es)
    assert p0 == pytest.approx(1248.9, rel=1e-3) and b == pytest.approx(4.70e-3, rel=2e-3)
    assert np.pi * b * p0 / 2 == pytest.approx(P, rel=1e-12)
    assert np.isnan(line_contact(P, -0.1, Es)[0])  # conformal: no Hertz contact


def test_the_band_estimate_of_the_hertz_verification_problem_is_its_closed_form():
    # swg verify hertz's model (fea.verification.hertz.hertz): R 10 mm steel on steel, quarter model
    from fea.verification.hertz import _cylinder_on_block

    R, steel, b_est, delta = 10.0, Material(210_000.0, 0.3), 0.16, 6e-3
    load = _cylinder_on_block(R, 40 * b_est, 40 * b_est, steel, steel, 1e7, 0.006, 1.6 * b_est, 1.0, delta)
    P, st = load(delta)
    pair = load.pair
    Es = steel.contact_modulus(steel, "strain")
    n, p, w = st.normal, st.pressure, st.weight
    f, q = np.unravel_index(np.argmax(p), p.shape)
    k_cyl = facet_curvature(pair.slave.X[f], float(st.xi[f, q]), -n[f, q])
    _, nm, m, eta = pair.closest(None, st.points[f, q][None])
    k_blk = facet_curvature(pair.master_set.X[m[0]], float(eta[0]), nm[0])
    assert k_cyl == pytest.approx(1 / R, rel=1e-3) and abs(k_blk) < 1e-9
    band = 2.0 * float((p * w).sum())  # the half model's band, both halves
    assert band == pytest.approx(P, rel=1e-3)
    p0, b = line_contact(band, k_cyl + k_blk, Es)
    p0_h, b_h = line_contact(P, 1 / R, Es)  # the closed form of swg verify hertz
    assert p0 == pytest.approx(p0_h, rel=1e-2) and b == pytest.approx(b_h, rel=2e-2)
    # postprocess.results also checks the curvature at the Gauss points nearest the peak -+ b
    # (an unresolved FE band can be narrower than Hertz's 2b): on a band where Hertz holds the
    # extra points change nothing
    from postprocess.hertz import band_peaks

    x = st.points[..., 0]  # the quarter model's band runs along x from the symmetry axis
    inside = p > 0
    ends = [np.unravel_index(np.argmax(np.where(inside, v, -np.inf)), p.shape) for v in (x, -x)]
    edges = [np.unravel_index(np.argmin(np.abs(x - t)), x.shape) for t in (x[f, q] + b, x[f, q] - b)]
    at_ends = band_peaks(pair, st, np.array([[(f, q), *ends]]), np.array([band]), Es)
    wide = band_peaks(pair, st, np.array([[(f, q), *ends, *edges]]), np.array([band]), Es)
    assert np.isfinite(wide[0][0]) and wide[0][0] == at_ends[0][0] == pytest.approx(p0, rel=1e-12)


def _arc(R: float, t0: float, t1: float) -> np.ndarray:
    """P2 facet nodes (end 0, end 1, middle) on a circle of radius R touching y = 0 at x = 0 from
    above (convex towards -y), between the angles t0 and t1 (rad)."""
    t = np.array([t0, t1, 0.5 * (t0 + t1)])
    return np.stack([R * np.sin(t), R * (1 - np.cos(t))], axis=1)


def _above_a_flat_master(slave: np.ndarray):
    """A stand-in for fea.core.contact_pair.ContactPair with these slave facets above a flat master at
    y = -1e-3 (curvature 0): what band_peaks reads of a pair."""
    master = np.array([[[-1.0, -1e-3], [1.0, -1e-3], [0.0, -1e-3]]])

    def closest(u, x):
        x = np.asarray(x)
        return x[:, 1] + 1e-3, np.tile([0.0, 1.0], (len(x), 1)), np.zeros(len(x), int), (x[:, 0] + 1.0) / 2.0

    return SimpleNamespace(slave=SimpleNamespace(X=slave), master_set=SimpleNamespace(X=master), closest=closest)


def test_a_band_whose_curvature_changes_across_it_gets_no_hertz_figure():
    """band_peaks refuses (nan) a band whose relative curvature at any of its points differs by
    more than a quarter from the peak's, and a band wider than R* / 20; otherwise it is the
    closed form. A slave of two arcs (R 1 mm under the peak, R 2 mm beside it, curvature half)
    above a flat master: the peak and its ends on the first arc give line_contact exactly; a
    point on the second arc (postprocess.results' Gauss point at s_peak + b) refuses it."""
    from postprocess.hertz import band_peaks

    slave = np.array([_arc(1.0, -0.01, 0.01), _arc(2.0, 0.005, 0.01)])
    xi = np.array([[0.5, 0.3], [0.5, 0.3]])
    points = np.einsum("fqa,fak->fqk", _shape(xi)[0], slave)
    pair = _above_a_flat_master(slave)
    state = SimpleNamespace(normal=np.tile([0.0, 1.0], (2, 2, 1)), points=points, xi=xi)  # what band_peaks reads
    Es = Material(206_000.0, 0.3).contact_modulus(Material(206_000.0, 0.3), "strain")
    peak, ends, beside = (0, 0), [(0, 1), (0, 1)], (1, 0)
    p0, b = band_peaks(pair, state, np.array([[peak, *ends]]), np.array([1.0]), Es)
    exact = line_contact(1.0, facet_curvature(slave[0], 0.5, np.array([0.0, -1.0])), Es)
    assert p0[0] == pytest.approx(exact[0], rel=1e-12) and b[0] == pytest.approx(exact[1], rel=1e-12)
    assert facet_curvature(slave[0], 0.5, np.array([0.0, -1.0])) == pytest.approx(1.0, rel=1e-4)
    p0, b = band_peaks(pair, state, np.array([[peak, *ends, beside]]), np.array([1.0]), Es)
    assert np.isnan(p0[0]) and np.isnan(b[0])
    # a band so loaded that b > R* / 20 (b = sqrt(4 P R / (pi E*)): P = 2000 N/mm gives 0.15 mm)
    assert np.isnan(band_peaks(pair, state, np.array([[peak, *ends]]), np.array([2000.0]), Es)[0][0])


@pytest.mark.parametrize("beside", [1.0, 2.0])
def test_the_gear_band_estimate_checks_the_curvature_at_the_hertz_edges(beside):
    """postprocess.results._hertz: an FE band narrower than its Hertz width 2b (6 um against
    20 um) on a flank whose radius doubles 6 um beyond the band's end, before s_peak + b: the
    curvature at the Gauss point nearest s_peak + b refuses the figure (nan), where the band's own
    points would pass it. With one radius along the flank the figure is the closed form of the
    band's force and the peak facet's curvature, to roundoff."""
    from postprocess.contact import Band
    from postprocess.results import _hertz

    h, F = 1e-3, 60  # one flank of 60 facets of 1 um (mm), two Gauss points each
    xi = np.tile([0.25, 0.75], (F, 1))
    s = (np.arange(F)[:, None] + xi) * h
    R = np.where(np.arange(F) >= 36, beside, 1.0)  # the flank's radius (mm) from s = 36 um on
    slave = np.array([_arc(r, -h / (2 * r), h / (2 * r)) for r in R])
    p = np.where((s > 0.027) & (s < 0.033), 1000.0 - 1e5 * np.abs(s - 0.030), 0.0)  # peak at s 29.75 um
    state = SimpleNamespace(pressure=p, xi=xi, normal=np.tile([0.0, 1.0], (F, 2, 1)),
                            points=np.einsum("fqa,fak->fqk", _shape(xi)[0], slave))
    steel = Material(206_000.0, 0.3)
    model = SimpleNamespace(settings=SimpleNamespace(flexspline=steel, circular_spline=steel, plane="strain"),
                            slave_tooth=np.zeros(F, int), slave_side=np.zeros(F, int),
                            flank_contact=_above_a_flat_master(slave))
    Es = steel.contact_modulus(steel, "strain")
    P = (0.010**2) * np.pi * Es / 4.0  # N/mm: b = 10 um on R 1 mm (b / R = 0.01)
    band = Band(0, "right", 0.027, 0.033, 1000.0, 500.0, P)
    _hertz(model, state, s, [band], 1.0, {0: F * h})
    if beside == 1.0:
        f, q = np.unravel_index(np.argmax(p), p.shape)
        exact = line_contact(P, facet_curvature(slave[f], float(xi[f, q]), np.array([0.0, -1.0])), Es)
        assert band.hertz_p0_mpa == pytest.approx(exact[0], rel=1e-12)
        assert band.hertz_half_width_um == pytest.approx(1e3 * exact[1], rel=1e-12)
        assert band.hertz_half_width_um == pytest.approx(10.0, rel=1e-3)
    else:
        assert np.isnan(band.hertz_p0_mpa) and np.isnan(band.hertz_half_width_um)
