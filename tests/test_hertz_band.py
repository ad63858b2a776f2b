"""The Hertz estimate of a contact band (postprocess/hertz.py) against closed forms.

- A circle's curvature from nodes on it, to the fit's O((window / R)^4), with the sign of the
  body's side (convex +, concave -); a straight line's is zero.
- The line-contact formulas against DESIGN-NOTES section 7's Hertz numbers, which swg verify's
  cylinder on a block meets within 1 % (p0 = sqrt(P E* / (pi R)), b = sqrt(4 P R / (pi E*))),
  and the pair of them: the force they imply, pi b p0 / 2, is the force put in.
- The FE state of the Hertz verification problem (fea.verify): the band's force and the
  cylinder's and block's curvatures measured from their meshes give the closed-form p0 within
  1 % (the curvature fit over a 30 um window of a R = 10 mm arc, and the FE band force, which is
  the applied load within the solver tolerance).
"""

import numpy as np
import pytest

from fea.material import Material
from postprocess.hertz import curvature, line_contact


@pytest.mark.parametrize("convex", [True, False])
def test_the_curvature_of_nodes_on_a_circle_is_one_over_its_radius(convex):
    R, c = 0.42, np.array([3.0, -1.0])
    t = np.linspace(-0.2, 0.2, 41)
    nodes = c + R * np.c_[np.cos(t), np.sin(t)]
    x0 = c + R * np.array([1.0, 0.0])
    outward = np.array([1.0, 0.0]) if convex else np.array([-1.0, 0.0])
    k = curvature(nodes, x0, outward, 0.03)
    # the quartic fit of an arc over a 30 um window of R 0.42 mm: error (w / R)^4 ~ 3e-5
    assert k == pytest.approx((1 if convex else -1) / R, rel=1e-4)
    line = curvature(np.c_[t, 0 * t], np.zeros(2), np.array([0.0, 1.0]), 0.03)
    assert abs(line) < 1e-9  # a straight line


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
    x, n, p, w = st["points"], st["normal"], st["pressure"], st["weight"]
    f, q = np.unravel_index(np.argmax(p), p.shape)
    k_cyl = curvature(pair.slave.X.reshape(-1, 2), pair.N[q] @ pair.slave.X[f], -n[f, q], 0.03)
    k_blk = curvature(pair.master_set.X.reshape(-1, 2), x[f, q], n[f, q], 0.03)
    assert k_cyl == pytest.approx(1 / R, rel=1e-3) and abs(k_blk) < 1e-3 / R
    band = 2.0 * float((p * w).sum())  # the half model's band, both halves
    assert band == pytest.approx(P, rel=1e-3)
    p0, b = line_contact(band, k_cyl + k_blk, Es)
    p0_h, b_h = line_contact(P, 1 / R, Es)  # the closed form of swg verify hertz
    assert p0 == pytest.approx(p0_h, rel=1e-2) and b == pytest.approx(b_h, rel=2e-2)
