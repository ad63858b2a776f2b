"""The Hertz estimate of a contact band (postprocess/hertz.py) against closed forms.

- A P2 facet's curvature with its nodes on a circle, to O((h / R)^2), with the sign of the
  body's side (convex +, concave -); a straight facet's is zero.
- The line-contact formulas against DESIGN-NOTES section 7's Hertz numbers, which swg verify's
  cylinder on a block meets within 1 % (p0 = sqrt(P E* / (pi R)), b = sqrt(4 P R / (pi E*))),
  and the pair of them: the force they imply, pi b p0 / 2, is the force put in.
- The FE state of the Hertz verification problem (fea.verify): the band's force and the
  cylinder's and block's curvatures from their facets at the peak give the closed-form p0 within
  1 % (the facet curvature of a R = 10 mm arc, and the FE band force, which is the applied load
  within the solver tolerance).
"""

import numpy as np
import pytest

from fea.material import Material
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
    # swg verify hertz's model (fea.verify.hertz): R 10 mm steel on steel, quarter model
    from fea.verify import _cylinder_on_block

    R, steel, b_est, delta = 10.0, Material(210_000.0, 0.3), 0.16, 6e-3
    load = _cylinder_on_block(R, 40 * b_est, 40 * b_est, steel, steel, 1e7, 0.006, 1.6 * b_est, 1.0, delta)
    P, st = load(delta)
    pair = load.pair
    Es = steel.contact_modulus(steel, "strain")
    n, p, w = st["normal"], st["pressure"], st["weight"]
    f, q = np.unravel_index(np.argmax(p), p.shape)
    k_cyl = facet_curvature(pair.slave.X[f], float(st["xi"][f, q]), -n[f, q])
    _, nm, m, eta = pair.closest(None, st["points"][f, q][None])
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

    x = st["points"][..., 0]  # the quarter model's band runs along x from the symmetry axis
    inside = p > 0
    ends = [np.unravel_index(np.argmax(np.where(inside, v, -np.inf)), p.shape) for v in (x, -x)]
    edges = [np.unravel_index(np.argmin(np.abs(x - t)), x.shape) for t in (x[f, q] + b, x[f, q] - b)]
    at_ends = band_peaks(pair, st, np.array([[(f, q), *ends]]), np.array([band]), Es)
    wide = band_peaks(pair, st, np.array([[(f, q), *ends, *edges]]), np.array([band]), Es)
    assert np.isfinite(wide[0][0]) and wide[0][0] == at_ends[0][0] == pytest.approx(p0, rel=1e-12)
