"""Nodal stresses of fea.gear.stress against closed forms of homogeneous deformations.

A linear displacement field is reproduced exactly by P2 elements, so the stress at every node
must equal the closed form to roundoff (tolerance 1e-9 relative).
"""

import numpy as np
import pytest
from skfem import Basis, ElementTriP2, ElementVector, MeshTri2

from fea.core.material import Material
from fea.gear.stress import element_node_stress, nodal_average, von_mises

STEEL = Material(206_000.0, 0.3)


def _field(G: np.ndarray):
    m = MeshTri2.init_circle(2)
    b = Basis(m, ElementVector(ElementTriP2()))
    X = b.doflocs
    u = np.where(np.arange(b.N) % 2 == 0, G[0, 0] * X[0] + G[0, 1] * X[1], G[1, 0] * X[0] + G[1, 1] * X[1])
    return b, u


@pytest.mark.parametrize("plane", ["stress", "strain"])
def test_small_strain_homogeneous(plane):
    G = np.array([[1e-3, 4e-4], [-2e-4, -5e-4]])
    b, u = _field(G)
    lam, mu = STEEL.lame(plane)
    s = element_node_stress(b, u, lam, mu, plane, "small_strain")
    eps = 0.5 * (G + G.T)
    sig = 2 * mu * eps + lam * np.trace(eps) * np.eye(2)
    szz = lam * np.trace(eps) if plane == "strain" else 0.0
    for k, ref in enumerate([sig[0, 0], sig[1, 1], szz, sig[0, 1]]):
        assert np.allclose(s[k], ref, rtol=1e-9, atol=1e-9 * abs(sig).max())


def test_total_lagrangian_homogeneous_rotation_and_stretch():
    """A 30 deg rotation of a stretch: Cauchy stress is the rotated SVK stress / J."""
    a = np.radians(30.0)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    U = np.array([[1.002, 0.0005], [0.0005, 0.999]])
    F = R @ U
    b, u = _field(F - np.eye(2))
    lam, mu = STEEL.lame("strain")
    s = element_node_stress(b, u, lam, mu, "strain", "total_lagrangian")
    E = 0.5 * (F.T @ F - np.eye(2))
    S = 2 * mu * E + lam * np.trace(E) * np.eye(2)
    J = np.linalg.det(F)
    sig = F @ S @ F.T / J
    for k, ref in enumerate([sig[0, 0], sig[1, 1], lam * np.trace(E) / J, sig[0, 1]]):
        assert np.allclose(s[k], ref, rtol=1e-9, atol=1e-9 * abs(sig).max())


def test_von_mises_closed_forms():
    assert von_mises(np.array([100.0, 0.0, 0.0, 0.0])) == pytest.approx(100.0)   # uniaxial
    assert von_mises(np.array([0.0, 0.0, 0.0, 50.0])) == pytest.approx(50.0 * np.sqrt(3.0))  # shear
    assert von_mises(np.array([70.0, 70.0, 70.0, 0.0])) == pytest.approx(0.0, abs=1e-12)  # hydrostatic


def test_nodal_average_of_a_constant_is_the_constant():
    b, _ = _field(np.zeros((2, 2)))
    v = nodal_average(b, np.full((b.mesh.t.shape[1], 6), 3.5), b.N // 2)
    assert np.allclose(v, 3.5)


def test_max_principal_is_the_largest_eigenvalue():
    """(sxx, syy, szz, sxy) is a 3 x 3 tensor with szz a principal value: the largest
    eigenvalue of that tensor, to roundoff."""
    from fea.gear.stress import max_principal

    rng = np.random.default_rng(7)
    s = rng.normal(0.0, 100.0, (4, 50))
    ref = [np.linalg.eigvalsh(np.array([[a, d, 0], [d, b, 0], [0, 0, c]])).max() for a, b, c, d in s.T]
    assert np.allclose(max_principal(s), ref, rtol=1e-12, atol=1e-10)
