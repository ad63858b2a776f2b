"""The contact's constraint rows (fea/core/contact_base.py): mortar-weighted gaps at the slave nodes.

The rows' discrete potential ``sum_A W_A <lambda_A - eps g_A>^2 / (2 eps)`` must be what the
assembled force and tangent derive from, or Newton's line search judges a different function
than the one it solves. Checked here, by central differences:

- the contact force is minus the gradient of the contact energy, on two blocks with non-matching
  meshes pressed and slid (a deformable master: the gap's first derivative at the closest point is
  the force's B, exactly, whatever the projection does);
- the tangent is the derivative of the force, friction included, against a rigid flat master
  (there the frozen normal and projection are exact, so the only error is the difference's);
- the row weights W_A integrate the facet length (the quadratic shape functions sum to one), and
  a uniform row pressure is a uniform pressure field at the points.

Tolerances: central differences of step h on smooth functions err by O(h^2); with h = 1e-7 mm
against states of 1e-4 mm the relative error is about 1e-6, so 1e-5 leaves a margin while a
missing term (the derivative of a weight, a sign) shows at order one.
"""

import numpy as np
import pytest
from skfem import Basis, ElementTriP2, ElementVector

from fea.core.contact_pair import ContactPair
from fea.core.contact_rigid import RigidContact
from fea.core.facets import FacetSet
from fea.verification.shapes import mesh, stacked_blocks

EPS = 1e5


@pytest.fixture(scope="module")
def blocks():
    m = mesh(stacked_blocks(2.0, 1.0, 1.0, 0.13, 0.21), ("lower", "upper"))
    return m, Basis(m, ElementVector(ElementTriP2()))


def _pressed(basis, m, rng, dy=-2e-4):
    """The upper block pressed into the lower one by |dy| mm, slid 20 nm, and roughened."""
    u = 1e-6 * rng.standard_normal(basis.N)
    d = basis.get_dofs(elements=m.subdomains["upper"])
    u[d.nodal["u^1"]] += 2e-5
    u[d.facet["u^1"]] += 2e-5
    u[d.nodal["u^2"]] += dy
    u[d.facet["u^2"]] += dy
    return u


@pytest.mark.parametrize("weighting", ["node", "point"])
def test_the_contact_force_is_minus_the_gradient_of_the_contact_energy(blocks, weighting):
    m, basis = blocks
    rng = np.random.default_rng(3)
    pair = ContactPair(FacetSet.of(basis, m.boundaries["upper_bottom"]),
                       FacetSet.of(basis, m.boundaries["lower_top"]), EPS, weighting=weighting)
    u = _pressed(basis, m, rng)
    f, _, st = pair.assemble(u, basis.N)
    F = len(pair.slave.facets)
    assert st.row_active.all() and pair.n_rows == (2 * F + 1 if weighting == "node" else 6 * F)  # P2 nodes
    v = rng.standard_normal(basis.N)
    h = 1e-7
    dE = (pair.energy(u + h * v) - pair.energy(u - h * v)) / (2 * h)
    assert -f @ v == pytest.approx(dE, rel=1e-5)


def _flat(y0):
    """A rigid plane y = y0 below the slave: signed distance and normal."""
    def distance(x):
        return x[:, 1] - y0, np.broadcast_to([0.0, 1.0], x.shape).copy()
    return distance


@pytest.mark.parametrize("weighting", ["node", "point"])
@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_the_tangent_is_the_derivative_of_the_contact_force(blocks, mu, weighting):
    m, basis = blocks
    rng = np.random.default_rng(5)
    slave = FacetSet.of(basis, m.boundaries["upper_bottom"])
    pair = RigidContact(slave, _flat(1.0), EPS, weighting=weighting)
    pair.mu = mu
    pair.set_reference(np.zeros(basis.N))
    _assert_tangent_is_the_derivative(pair, basis, _pressed(basis, m, rng), rng, h=1e-7)


def _assert_tangent_is_the_derivative(pair, basis, u, rng, h):
    """K v against minus the central difference of the force along a random v, every row
    pressed."""
    f, K, st = pair.assemble(u, basis.N)
    assert st.row_active.all()
    v = rng.standard_normal(basis.N)
    df = (pair.assemble(u + h * v, basis.N)[0] - pair.assemble(u - h * v, basis.N)[0]) / (2 * h)
    np.testing.assert_allclose(K @ v, -df, rtol=1e-5, atol=1e-5 * np.abs(df).max())


def test_the_row_weights_integrate_the_facets_and_a_uniform_row_pressure_is_uniform(blocks):
    m, basis = blocks
    pair = ContactPair(FacetSet.of(basis, m.boundaries["upper_bottom"]),
                       FacetSet.of(basis, m.boundaries["lower_top"]), EPS, weighting="node")
    u = _pressed(basis, m, np.random.default_rng(0), dy=-1e-4)
    pair.lam[:] = 50.0
    st = pair.assemble(u, basis.N)[2]
    assert st.row_weight.sum() == pytest.approx(2.0, rel=1e-12)  # the interface is 2 mm long
    # every row pressed by 50 MPa + eps x 0.1 um: the same pressure field at every point
    p = st.pressure[st.active]
    np.testing.assert_allclose(p, st.row_pressure.mean(), rtol=1e-2)


@pytest.mark.parametrize("eps", [1e7, 1e9])
def test_mortar_rows_keep_the_patch_uniform_at_a_stiff_penalty(eps):
    # swg verify patch (fea.verification.block_contact.patch): uniform pressure across non-matching meshes. The
    # Gauss-point rows over-constrain it as the penalty stiffens (worst facet +1.5 % at 1e7,
    # -2.1 % at 1e9, measured). The node rows, integrated segment by segment between the master's
    # kinks, pass it as a mortar should: a uniform pressure is in their space and the rule is
    # exact on each segment (measured 0.018 % / 0.017 %, the multiplier loop's gap tolerance;
    # 0.6 % with one rule over the whole slave facet). 0.1 % is five times that.
    from fea.verification.block_contact import patch

    for check in patch(eps=eps, weighting="node"):
        assert abs(check.error_percent) < 0.1, check


def test_node_rows_split_the_slave_facets_where_the_master_facet_changes(blocks):
    m, basis = blocks
    pair = ContactPair(FacetSet.of(basis, m.boundaries["upper_bottom"]),
                       FacetSet.of(basis, m.boundaries["lower_top"]), EPS, weighting="node")
    u = _pressed(basis, m, np.random.default_rng(0), dy=-1e-4)
    st = pair.assemble(u, basis.N)[2]
    xi, w = st.xi, st.weight
    assert xi.shape[1] > 6  # 0.21 mm slave facets on 0.13 mm master facets: split
    # each slave facet's rule still integrates its length (the segments tile it) ...
    length = np.linalg.norm(pair.slave.X[:, 1] - pair.slave.X[:, 0], axis=1)  # straight facets
    np.testing.assert_allclose(w.sum(axis=1), length, rtol=1e-12)
    # ... and the points of one segment (six in a row, weighted) all lie on one master facet
    facet = pair.closest(u, st.points)[2].reshape(len(xi), -1, 6)
    seg = w.reshape(len(xi), -1, 6) > 0
    assert all(len(set(facet[f, k][seg[f, k]])) == 1 for f in range(len(xi)) for k in range(seg.shape[1]) if seg[f, k].any())


@pytest.mark.parametrize("weighting", ["node", "point"])
def test_the_tangent_is_the_derivative_of_the_force_on_a_deformable_master(blocks, weighting):
    """Between two deformable blocks, pressed, slid and roughened: the normal turns and the
    closest points slide with the dofs, so the tangent must carry the gap's second derivative
    (``ContactPair._geometric``); without it 86 of the 1920 entries miss the tolerance, some
    by more than their own size. Frictionless, so the only error is the difference's
    (h = 1e-8 mm against 1e-4 mm states; the tolerances as above)."""
    m, basis = blocks
    rng = np.random.default_rng(7)
    pair = ContactPair(FacetSet.of(basis, m.boundaries["upper_bottom"]),
                       FacetSet.of(basis, m.boundaries["lower_top"]), EPS, weighting=weighting)
    pair.geometric_tangent = True
    _assert_tangent_is_the_derivative(pair, basis, _pressed(basis, m, rng), rng, h=1e-8)
