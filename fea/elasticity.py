"""Small-strain elasticity forms on scikit-fem (per unit thickness; N, mm, MPa)."""

from __future__ import annotations

import numpy as np
from skfem import BilinearForm, LinearForm
from skfem.helpers import ddot, dot, eye, sym_grad, trace


def stress(eps, lam, mu):
    """Cauchy stress of the small-strain tensor ``eps`` (plane: 2x2 with the plane lambda)."""
    return 2.0 * mu * eps + lam * eye(trace(eps), eps.shape[0])


@BilinearForm
def stiffness(u, v, w):
    """a(u, v) = sigma(u) : eps(v); ``w.lam``, ``w.mu`` are fields or constants (MPa)."""
    return ddot(stress(sym_grad(u), w.lam, w.mu), sym_grad(v))


@LinearForm
def traction(v, w):
    """Surface load t . v with ``w.t`` the traction vector (MPa) at the facet quadrature points."""
    return dot(w.t, v)


@LinearForm
def pressure(v, w):
    """Normal pressure load -p n . v with ``w.p`` in MPa (positive pushes into the body)."""
    return -w.p * dot(w.n, v)


def stress_at_points(basis, u: np.ndarray, lam: float, mu: float) -> np.ndarray:
    """Stress components (sxx, syy, sxy) (MPa) at the quadrature points, shape (3, nel, nqp)."""
    du = basis.interpolate(u).grad  # (2, 2, nel, nqp)
    eps = 0.5 * (du + np.swapaxes(du, 0, 1))
    tr = eps[0, 0] + eps[1, 1]
    sxx = 2 * mu * eps[0, 0] + lam * tr
    syy = 2 * mu * eps[1, 1] + lam * tr
    sxy = 2 * mu * eps[0, 1]
    return np.array([sxx, syy, sxy])
