"""The persistent Newton system (fea/core/system.py) against the sliced sum it replaces.

The same entries summed in another order: the filled matrix must equal the sum of its terms on
the free dofs to roundoff (1e-12 relative) and be a positive multiple of the identity on the
fixed ones, and a solve with it must give the solution of the sliced system (to the solver's
roundoff, 1e-9) with zero increments at the fixed dofs.
"""

import numpy as np
import pytest
from scipy.sparse import random as sprandom, identity

from fea.core.linsolve import solve
from fea.core.system import SystemMatrix


def _terms(n, seed):
    rng = np.random.default_rng(seed)
    bulk = sprandom(n, n, density=0.05, random_state=rng, format="csr")
    bulk = bulk + bulk.T + n * identity(n, format="csr")
    contact = sprandom(n, n, density=0.01, random_state=rng, format="coo")
    return bulk.tocsr(), (contact + contact.T).tocsr()


def test_fill_equals_sliced_sum_and_grows_only_for_new_couplings():
    n = 300
    fixed = np.arange(0, n, 7)
    free = np.setdiff1d(np.arange(n), fixed)
    bulk, contact = _terms(n, 0)
    system = SystemMatrix(n, fixed)
    A = system.assemble([bulk, contact])
    ref = (bulk + contact).toarray()
    dense = A.toarray()
    assert np.allclose(dense[np.ix_(free, free)], ref[np.ix_(free, free)], rtol=1e-12, atol=1e-12)
    d = dense[fixed][:, fixed]
    assert np.array_equal(d, d[0, 0] * np.eye(len(fixed))) and d[0, 0] > 0
    assert not dense[fixed][:, free].any() and not dense[free][:, fixed].any()
    assert system.growths == 1
    # same couplings with other values: no growth, the bulk slots are reused
    system.assemble([bulk * 2.0, contact * 3.0])
    assert system.growths == 1
    # a contact coupling never seen before grows the pattern once
    _, other = _terms(n, 1)
    B = system.assemble([bulk, other])
    assert system.growths == 2
    assert np.allclose(B.toarray()[np.ix_(free, free)], (bulk + other).toarray()[np.ix_(free, free)])


def test_solve_matches_sliced_system_and_upper_triangle():
    n = 400
    fixed = np.arange(3, n, 11)
    free = np.setdiff1d(np.arange(n), fixed)
    bulk, contact = _terms(n, 2)
    b = np.random.default_rng(3).normal(size=n)
    system = SystemMatrix(n, fixed)
    A = system.assemble([bulk, contact])
    rhs = np.where(system.fixed, 0.0, b)
    x = solve(A, rhs, symmetric=True, upper=system.upper(A))
    ref = solve((bulk + contact)[free][:, free], b[free], backend="superlu")
    assert np.allclose(x[free], ref, rtol=1e-9, atol=1e-12)
    # zero up to the 1e-300 entries by which the solver embeds a matrix in patterns seen before
    assert np.abs(x[fixed]).max() < 1e-250
    U = system.upper(A).toarray()
    assert np.array_equal(U, np.triu(A.toarray()))


def test_a_grown_system_is_analysed_on_its_own_pattern_with_its_zeros():
    # fea.core.linsolve takes a grown system's matrix as it is (no union with the old pattern, which
    # would drop the explicit zeros the contact puts in for couplings to come), and reuses the
    # analysis while the pattern stays
    from fea.core import linsolve

    if linsolve.backend() != "pardiso" or not linsolve.phased():
        pytest.skip("PARDISO's phase interface is missing: SuperLU analyses every time")
    n = 200
    fixed = np.arange(0, n, 9)
    bulk, contact = _terms(n, 4)
    zeros = contact.copy()
    zeros.data[:] = 0.0  # couplings present as explicit zeros
    system = SystemMatrix(n, fixed)
    linsolve._SOLVERS.pop(11, None)
    b = np.where(system.fixed, 0.0, 1.0)
    x0 = solve(system.assemble([bulk, zeros]), b)
    handle = linsolve._SOLVERS[11]
    assert handle.analyses == 1 and handle.pattern[1].size == system.indices.size
    _, other = _terms(n, 5)
    A = system.assemble([bulk, other])  # grows
    x1 = solve(A, b)
    assert handle.analyses == 2 and np.shares_memory(handle.pattern[1], system.indices)
    one_based = handle._one_based[2]
    solve(system.assemble([bulk * 2.0, other]), b)  # same pattern: the analysis is kept
    assert handle.analyses == 2
    # and so are the one-based index copies (a new matrix has new index views of the same buffers)
    assert handle._one_based[2] is one_based
    free = ~system.fixed
    ref = solve((bulk + other)[free][:, free], b[free], backend="superlu")
    assert np.allclose(x1[free], ref, rtol=1e-9) and np.isfinite(x0).all()


def test_element_matrices_scatter_like_their_sum_before_and_after_an_insertion():
    # the SVK tangent goes into the system as element matrices (one scatter through composed
    # slots): the same matrix as its assembled sum, also once a contact coupling has been
    # inserted before some of its entries (the cached composed slots shift with the pattern)
    from skfem import Basis, ElementTriP2, ElementVector, MeshTri2

    from fea.core.fastasm import SVKAssembler

    b = Basis(MeshTri2.init_circle(2), ElementVector(ElementTriP2()))
    n = b.N
    rng = np.random.default_rng(6)
    svk = SVKAssembler(b, None, 1.2e5, 8.0e4)
    fixed = np.arange(0, n, 13)
    free = np.setdiff1d(np.arange(n), fixed)
    system = SystemMatrix(n, fixed)
    for seed in (7, 8):  # the second contact term has couplings the first had not
        _, em = svk.element_terms(1e-2 * rng.standard_normal(n))
        _, contact = _terms(n, seed)
        A = system.assemble([em, contact]).toarray()
        ref = (em.tocsr() + contact).toarray()
        assert np.allclose(A[np.ix_(free, free)], ref[np.ix_(free, free)], rtol=1e-12, atol=1e-9)
    assert system.growths == 2
