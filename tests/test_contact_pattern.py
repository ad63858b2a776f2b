"""The contact's reserved couplings (fea/core/contact_pair.py ``ContactPair.reserve``, fea/core/system.py
``SystemMatrix.reserve``).

Each coupling the tangent has not had before grows the Newton system's pattern, and each growth
costs PARDISO a new symbolic analysis (10-15 s at the paper preset). So a load step reserves, at
its start, the couplings of every slave point within ``pattern_reach_mm`` of the master with every
master facet within that reach, and the system puts them into its pattern once. The truths
checked: a contact that closes and slides by less than the reach during the step has all its
nonzero couplings inside that pattern, while the couplings of the contact at the step's start
alone would miss some (so the check can fail); and a system that took the reservation does not
grow for them; and a later step's reservation grows only where a pair within
``pattern_need_mm`` is missing. Exact: a pattern is a set of (row, column) pairs.
"""

import numpy as np
from skfem import Basis, ElementTriP2, ElementVector

from fea.core.contact_pair import ContactPair
from fea.core.facets import FacetSet
from fea.core.system import SystemMatrix
from fea.verification.shapes import mesh, stacked_blocks


def _pattern(K, nonzero_only=False):
    K = K.tocoo()
    keep = K.data != 0 if nonzero_only else np.ones(K.nnz, bool)
    return set(zip(K.row[keep].tolist(), K.col[keep].tolist()))


def _upper_shifted(basis, m, dx_mm, dy_mm):
    """Displacement moving the upper block rigidly by (dx, dy)."""
    u = np.zeros(basis.N)
    dofs = basis.get_dofs(elements=m.subdomains["upper"])
    u[dofs.nodal["u^1"]] = u[dofs.facet["u^1"]] = dx_mm
    u[dofs.nodal["u^2"]] = u[dofs.facet["u^2"]] = dy_mm
    return u


def test_a_contact_that_closes_and_slides_within_the_reach_stays_in_the_reserved_pattern():
    m = mesh(stacked_blocks(2.0, 1.0, 1.0, 0.13, 0.21), ("lower", "upper"))
    basis = Basis(m, ElementVector(ElementTriP2()))
    n = basis.N
    pair = ContactPair(FacetSet.of(basis, m.boundaries["upper_bottom"]),
                       FacetSet.of(basis, m.boundaries["lower_top"]), eps=1e5)
    pair.pattern_reach_mm = 0.05
    start = _upper_shifted(basis, m, 0.0, -1e-4)  # touching: the step's start
    pair.set_reference(start)
    K0 = pair.assemble(start, n)[1]
    reserved = _pattern(pair.reserved)
    # closed further and slid by 40 um (under the 50 um reach, a fifth of a master facet)
    end = _upper_shifted(basis, m, 0.04, -2e-4)
    _, K, state = pair.assemble(end, n)
    assert state.active.all()
    needed = _pattern(K, nonzero_only=True)
    assert needed <= reserved
    # the couplings of the starting contact alone do not cover the slid one
    assert not needed <= _pattern(K0)
    # the same reservation again is the same pattern object (the system skips it)
    assert pair.reserve(start, n) is pair.reserved

    # the system: the reservation before the first assembly joins its first pattern, and the
    # slid contact then finds its entries in place
    system = SystemMatrix(n, np.zeros(0, dtype=int))
    system.reserve(pair.reserved)
    system.assemble([K0])
    system.assemble([K])
    assert system.growths == 1
    # taken after the first assembly, a reservation is inserted once, as one growth
    late = SystemMatrix(n, np.zeros(0, dtype=int))
    late.assemble([K0])
    late.reserve(pair.reserved)
    late.reserve(pair.reserved)
    late.assemble([K])
    assert late.growths == 2


def test_a_later_reservation_grows_only_for_pairs_within_the_need_distance():
    """A step that starts where every pair within ``pattern_need_mm`` is already reserved keeps
    the reservation (no growth for pairs that merely drifted into the reach); one that slid
    beyond the reach gets the new pairs. Exact: patterns are sets."""
    m = mesh(stacked_blocks(2.0, 1.0, 1.0, 0.13, 0.21), ("lower", "upper"))
    basis = Basis(m, ElementVector(ElementTriP2()))
    n = basis.N
    pair = ContactPair(FacetSet.of(basis, m.boundaries["upper_bottom"]),
                       FacetSet.of(basis, m.boundaries["lower_top"]), eps=1e5)
    pair.pattern_reach_mm, pair.pattern_need_mm = 0.05, 0.01
    first = pair.reserve(_upper_shifted(basis, m, 0.0, -1e-4), n)
    # slid by 30 um: pairs within 10 um of each other now were within 40 um at the start
    assert pair.reserve(_upper_shifted(basis, m, 0.03, -1e-4), n) is first
    # slid by 300 um, beyond the reach: the contact's pairs are new, and reserved
    far = _upper_shifted(basis, m, 0.3, -2e-4)
    grown = pair.reserve(far, n)
    assert grown is not first
    assert _pattern(first) < _pattern(grown)
    _, K, state = pair.assemble(far, n)
    assert state.active.any()
    assert _pattern(K, nonzero_only=True) <= _pattern(grown)
