"""Newton directions from an older LU: flexible GMRES (fea/core/krylov.py) and its use by
fea.core.linsolve.solve(rtol=...).

GMRES preconditioned with the exact inverse of A0 solves A = A0 + (rank k) in at most k + 1
iterations: P A = I + (rank k) has a minimal polynomial of degree k + 1 (Saad, Iterative Methods
for Sparse Linear Systems, 2003, prop. 6.12 with the Krylov space of P A). The gear's Newton
matrices differ from the last factorised one by the contact rows that switched, a low-rank
change of this kind. The tolerances are roundoff of these well-conditioned matrices (1e-10) or
the rtol asked for.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from fea.core import linsolve
from fea.core.krylov import fgmres


def _stiffness(n: int, seed: int) -> sp.csr_matrix:
    """A diagonally dominant unsymmetric band matrix (a 1D stiffness with a friction-like skew)."""
    rng = np.random.default_rng(seed)
    return sp.diags([-1.0 - rng.random(n - 1), 4.0 + rng.random(n), -1.2 - rng.random(n - 1)], [-1, 0, 1]).tocsr()


def _rank_k(n: int, k: int, seed: int, stiffness: float = 50.0) -> sp.csr_matrix:
    """k penalty-like rows: a coupling of a dof pair each (``stiffness`` to 2 ``stiffness``,
    against a diagonal of 4-5), as a switched contact row adds."""
    rng = np.random.default_rng(seed)
    i = rng.choice(n, size=(k, 2), replace=False)
    rows, cols, vals = [], [], []
    for a, b in i:
        s = stiffness * (1 + rng.random())
        rows += [a, a, b, b]
        cols += [a, b, a, b]
        vals += [s, -s, -s, s]
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, n))


@pytest.mark.parametrize("k", [1, 3, 6])
def test_gmres_with_the_inverse_of_the_unchanged_matrix_needs_rank_plus_one_iterations(k):
    n = 300
    A0 = _stiffness(n, 1)
    A = (A0 + _rank_k(n, k, 2)).tocsr()
    lu = splu(A0.tocsc())
    b = np.random.default_rng(3).standard_normal(n)
    res = fgmres(A.__matmul__, lu.solve, b, rtol=1e-10, maxiter=20)
    assert res.x is not None and res.iterations <= k + 1
    assert np.linalg.norm(A @ res.x - b) <= 1e-10 * np.linalg.norm(b)
    # its estimate is the true residual (right preconditioning)
    assert abs(np.linalg.norm(A @ res.x - b) / np.linalg.norm(b) - res.residual) <= 1e-12


def test_gmres_gives_up_when_it_loses_the_pace_or_runs_out_of_iterations():
    n = 300
    A = (_stiffness(n, 1) + _rank_k(n, 30, 2)).tocsr()
    b = np.random.default_rng(3).standard_normal(n)
    slow = fgmres(A.__matmul__, lambda v: v, b, rtol=1e-8, maxiter=50, pace=0.3)
    assert slow.x is None and slow.iterations < 50 and slow.residual > 0.3 ** slow.iterations
    short = fgmres(A.__matmul__, lambda v: v, b, rtol=1e-8, maxiter=3)
    assert short.x is None and short.iterations == 3 and short.residual > 1e-8


def test_a_solve_with_rtol_uses_the_held_lu_until_it_is_too_far_off(pardiso_symmetric):
    symmetric = pardiso_symmetric
    n = 400
    A0 = _stiffness(n, 4)
    A0 = ((A0 + A0.T) / 2).tocsr() if symmetric else A0
    change = _rank_k(n, 2, 5, stiffness=1.0)  # a row as stiff as its neighbours: within the pace
    pattern = (A0 + change + sp.eye(n)).tocsr()  # one pattern for all, as fea.core.system hands them over
    pattern.sort_indices()
    coo = pattern.tocoo()
    b = np.random.default_rng(6).standard_normal(n)

    def on_pattern(M):  # M's values on the pattern, explicit zeros kept
        P = pattern.copy()
        P.data = np.asarray(M.tocsr()[coo.row, coo.col]).ravel()
        return P

    info: dict = {}
    linsolve.solve(on_pattern(A0), b, symmetric=symmetric, rtol=1e-8, info=info)
    assert info["factorised"]  # nothing held yet
    near = on_pattern(A0 + change)
    x = linsolve.solve(near, b, symmetric=symmetric, rtol=1e-8, info=info)
    assert not info["factorised"] and 1 <= info["krylov"] <= 3  # rank 2: at most three
    assert np.linalg.norm(near @ x - b) <= 1e-8 * np.linalg.norm(b)
    far = on_pattern(A0 * 3.0 + sp.diags(np.linspace(0.0, 40.0, n)))
    x = linsolve.solve(far, b, symmetric=symmetric, rtol=1e-8, info=info)
    assert info["factorised"] and info["krylov"] >= 1  # tried, then factorised
    assert np.linalg.norm(far @ x - b) <= 1e-10 * np.linalg.norm(b)
    x = linsolve.solve(on_pattern(A0), b, symmetric=symmetric, info=info)  # no rtol: always an LU
    assert info["factorised"] and info["krylov"] == 0


def test_newton_directions_from_the_held_lu_end_in_the_same_state():
    # The cylinder pushed onto the block in three levels, each with its multiplier updates
    # (fea.verification.hertz.hertz's quarter model, coarse): with Krylov directions on the held LU and with
    # an LU in every step. Both stop on the true residual with a settled active set, and the
    # multiplier updates are taken from states solved to the loose tolerance (a relative residual
    # of 1e-5, fea.core.solver), so the two paths end in the same state to that: the displacement to
    # 1e-5 of its largest value, the peak pressure to 1e-5 (measured 3e-8 and 5e-8).
    from fea.core.material import Material
    from fea.core.solver import solve_contact
    from fea.verification.hertz import cylinder_on_block_system

    steel = Material(210_000.0, 0.3)
    model = cylinder_on_block_system(10.0, 6.4, 6.4, steel, steel, 0.03, 0.256, 1.0)
    n = model.K.shape[0]
    runs = {}
    for krylov in (False, True):
        linsolve._SOLVERS.clear()
        pair = model.pair(1e7, 0.256)
        u, used = np.zeros(n), 0
        for d in (1.5e-3, 3e-3, 6e-3):
            u[model.top] = -d
            u, rep = solve_contact(model.K, np.zeros(n), model.fixed, u, [pair], penetration_tol_mm=1e-5,
                                   krylov=krylov)
            used += rep.krylov_steps
        runs[krylov] = u, float(rep.states[0].pressure.max()), used
    (u0, p0, none), (u1, p1, used) = runs[False], runs[True]
    assert none == 0 and used >= 3
    assert np.abs(u1 - u0).max() <= 1e-5 * np.abs(u0).max()
    assert p1 == pytest.approx(p0, rel=1e-5)


def test_the_forcing_term_asks_for_a_third_of_what_the_step_should_leave():
    # eta r <= 0.3 max(tol, q r): the direction's error stays below a third of the residual the
    # step is expected to leave (q the last contraction), or of the target once that is near
    from fea.core.newton_step import KRYLOV_ETA, _forcing

    assert KRYLOV_ETA == 1e-2
    assert _forcing(1e-3, None, 1e-7) == KRYLOV_ETA           # a loop's first step: the cap
    assert _forcing(1e-3, 2e-3, 1e-7) == KRYLOV_ETA           # q = 0.5: 0.15, capped
    assert _forcing(1e-4, 1e-2, 1e-7) == pytest.approx(3e-3)  # q = 1e-2 over tol / r = 1e-3
    assert _forcing(1e-5, 1e-2, 1e-7) == pytest.approx(3e-3)  # tol / r = 1e-2 over q = 1e-3
    assert _forcing(0.0, 1e-3, 1e-7) == KRYLOV_ETA             # a zero residual divides nothing
