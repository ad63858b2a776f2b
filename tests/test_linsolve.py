"""The PARDISO wrapper that keeps its symbolic analysis (fea/core/linsolve.py) against SuperLU.

Every solve must match scipy's SuperLU to roundoff (1e-10 relative: both are direct solvers
on well-conditioned matrices, so they agree to ~1e-14 times the condition number) whether the
analysis was fresh or reused, and the analysis must be redone only when a coupling appears
that the analysed pattern lacks.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from fea.core import linsolve


def _matrix(n: int, extra: list[tuple[int, int]], seed: int, symmetric: bool) -> sp.csr_matrix:
    """A diagonally dominant band matrix (1D Laplacian-like) plus couplings at ``extra``."""
    rng = np.random.default_rng(seed)
    off = -1.0 - rng.random(n - 1)
    A = sp.diags([off, 4.0 + rng.random(n), off if symmetric else -1.0 - rng.random(n - 1)], [-1, 0, 1]).tolil()
    for i, j in extra:
        A[i, j] += 0.5
        A[j, i] += 0.5 if symmetric else 0.3
    return A.tocsr()


def test_analysis_is_reused_until_a_new_coupling_appears(pardiso_symmetric):
    symmetric = pardiso_symmetric
    mtype = -2 if symmetric else 11
    n = 400
    b = np.random.default_rng(9).standard_normal((n, 2))
    steps = [([], 1), ([], 1),                 # same pattern, new values: no new analysis
             ([(3, 200)], 2),                  # a new coupling: the union pattern grows
             ([], 2),                          # a subset of the union: reused
             ([(3, 200), (10, 390)], 3)]       # another new one
    for k, (extra, analyses) in enumerate(steps):
        A = _matrix(n, extra, seed=k, symmetric=symmetric)
        x = linsolve.solve(A, b, symmetric=symmetric)
        ref = spsolve(A.tocsc(), b)
        assert np.linalg.norm(x - ref) <= 1e-10 * np.linalg.norm(ref)
        assert linsolve._SOLVERS[mtype].analyses == analyses, k
