"""Submodels: the global field's interpolation at patch points, and the patch cut."""

import numpy as np
import pytest
from skfem import Basis, ElementTriP2, ElementVector

from fea.shapes import annulus, mesh
from fea.submodel import probe_matrix


@pytest.fixture(scope="module")
def ring():
    m = mesh(annulus(1.0, 2.0, 0.3), ("ring",)).mesh
    return m, Basis(m, ElementVector(ElementTriP2()), intorder=1)


def test_probe_reproduces_a_linear_field_on_curved_elements(ring):
    # an isoparametric P2 space holds every linear field exactly, curved edges included: the
    # interpolation at any point, the exact circle's points too, is the field to roundoff
    m, basis = ring
    X = basis.doflocs
    u = np.empty(basis.N)
    u[0::2] = 0.3 + 2.0 * X[0, 0::2] - 0.5 * X[1, 0::2]
    u[1::2] = -1.0 + 0.7 * X[0, 1::2] + 1.5 * X[1, 1::2]
    rng = np.random.default_rng(1)
    r, t = np.sqrt(rng.uniform(1.0, 4.0, 400)), rng.uniform(0, 2 * np.pi, 400)
    r[:20] = 2.0  # on the outer circle, just outside the P2 chords
    x = np.vstack([r * np.cos(t), r * np.sin(t)])
    v = (probe_matrix(basis, x, np.arange(m.t.shape[1])) @ u).reshape(2, -1)
    np.testing.assert_allclose(v[0], 0.3 + 2.0 * x[0] - 0.5 * x[1], atol=1e-11)
    np.testing.assert_allclose(v[1], -1.0 + 0.7 * x[0] + 1.5 * x[1], atol=1e-11)


def test_probe_refuses_a_point_outside_the_body(ring):
    m, basis = ring
    with pytest.raises(ValueError, match="outside the global body"):
        probe_matrix(basis, np.array([[0.5], [0.0]]), np.arange(m.t.shape[1]))
