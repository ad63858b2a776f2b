"""The rigid wave generator's contour and the kinematic mounting field."""

import numpy as np
import pytest

from fea.gear.mounting import kinematic_displacement
from fea.gear.wave_generator import WaveGenerator
from synthesis.kinematics import Kinematics, ellipse_perimeter

R_M, W, S = 21.024, 0.268, 0.43


@pytest.fixture(scope="module")
def wg():
    return WaveGenerator.inextensible(R_M, W, S / 2)


def test_generator_is_inextensible(wg):
    # the neutral ellipse keeps the neutral circle's perimeter (exact elliptic integral)
    assert ellipse_perimeter(wg.a, wg.b) == pytest.approx(2 * np.pi * R_M, rel=1e-13)
    assert wg.a == pytest.approx(R_M + W)


def test_distance_to_the_offset_contour(wg):
    t = np.linspace(0, 2 * np.pi, 73)
    E = wg.ellipse(t)
    n = np.stack([wg.a * np.sin(t), wg.b * np.cos(t)], axis=1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    for delta in (-0.01, 0.0, 0.003):
        # a point delta outside the contour (the ellipse offset inward by s/2) along its normal
        d, nn = wg.distance(E + (delta - S / 2) * n)
        # Newton on the foot parameter converges to roundoff (1e-12 mm on a 21 mm ellipse)
        np.testing.assert_allclose(d, delta, atol=1e-12)
        np.testing.assert_allclose(nn, n, atol=1e-9)


def test_kinematic_field_puts_the_neutral_circle_on_the_ellipse(wg):
    kin = Kinematics(R_M, R_M + W, 160, 162)
    phi = np.linspace(-np.pi, np.pi, 721)
    p = R_M * np.stack([np.sin(phi), np.cos(phi)], axis=1)
    x = p + kinematic_displacement(p, kin)
    # on the ellipse X^2/b^2 + Y^2/a^2 = 1 (roundoff of the inverse arc-length map)
    np.testing.assert_allclose(x[:, 0] ** 2 / kin.b ** 2 + x[:, 1] ** 2 / kin.a ** 2, 1.0, atol=1e-12)
    # inextensible: chord lengths between neighbours equal those of the neutral circle to the
    # chord-vs-arc difference O(h^3 kappa^2), about 1e-9 mm here
    seg = np.linalg.norm(np.diff(x, axis=0), axis=1)
    arc = R_M * np.diff(phi)
    assert np.max(np.abs(seg - arc)) < 2e-5 * arc.max()
    # a point s/2 inside the neutral layer lands on the generator's contour
    q = (R_M - S / 2) * np.stack([np.sin(phi), np.cos(phi)], axis=1)
    d, _ = wg.distance(q + kinematic_displacement(q, kin))
    np.testing.assert_allclose(d, 0.0, atol=1e-9)
