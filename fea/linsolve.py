"""Sparse direct solves: MKL PARDISO (pypardiso) when it is installed, SuperLU otherwise.

DESIGN-NOTES section 9 measured PARDISO 4-10x faster than SuperLU on 2D P2 elasticity on this
machine (0.99 M dofs: 7.3 s against 54 s) with a third of the memory; it installs from PyPI as
a wheel (with MKL). SuperLU stays the fallback so swg runs wherever scipy does.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.linalg import spsolve

try:  # pragma: no cover - depends on the installation
    import pypardiso

    BACKEND = "pardiso"
except ImportError:  # pragma: no cover
    pypardiso = None
    BACKEND = "superlu"


def solve(A, b: np.ndarray, backend: str | None = None) -> np.ndarray:
    """Solve A x = b for a sparse symmetric positive definite (or general) A."""
    backend = backend or BACKEND
    if backend == "pardiso" and pypardiso is not None:
        return pypardiso.spsolve(csr_matrix(A), np.asarray(b, dtype=float))
    return spsolve(A.tocsc(), b)
