"""Linear constraints solved with a Lagrange multiplier: the driven mean rotation of a rim.

The flexspline's rotation is free until its teeth touch, so the torque step drives the mean
rotation of its inner rim and reads the torque as the constraint's reaction. The constraint is
one linear equation c . u = theta; with the multiplier it costs two solves with the same matrix
per Newton step (block elimination), so any sparse solver can be used.
"""

from __future__ import annotations

import numpy as np
from skfem import FacetBasis, Functional, LinearForm, asm


@LinearForm
def _mean_rotation(v, w):
    x, y = w.x[0], w.x[1]
    return (x * v[1] - y * v[0]) / (x * x + y * y)


@Functional
def _length(w):
    return 1.0 + 0.0 * w.x[0]


def mean_rotation(basis_vector, facets: np.ndarray) -> np.ndarray:
    """Vector c with c . u = mean rotation (rad) about the origin of the facets' points.

    theta = (1/L) integral (x u_y - y u_x) / r^2 ds over the facets (length L). Its multiplier is
    the torque about the origin (N mm per unit thickness) that the constraint transmits.
    """
    fb = FacetBasis(basis_vector.mesh, basis_vector.elem, facets=facets)
    return asm(_mean_rotation, fb) / _length.assemble(fb)


def solve_bordered(solve, A, r: np.ndarray, c: np.ndarray, g: float) -> tuple[np.ndarray, float]:
    """Newton step with one linear constraint: solve A du + c l = r, c . du = g.

    ``g`` is what the constraint still lacks (theta - c . u). Returns ``(du, T)`` with
    ``T = -l`` the generalised force the constraint exerts on the structure (the torque, for
    :func:`mean_rotation`). ``solve(A, b)`` is a sparse direct solve (the same matrix twice).
    """
    x = solve(A, np.column_stack([r, c]))  # one factorisation, two right-hand sides
    x1, x2 = x[:, 0], x[:, 1]
    lam = (c @ x1 - g) / (c @ x2)
    return x1 - lam * x2, -float(lam)
