"""Small-strain elasticity forms on scikit-fem (per unit thickness; N, mm, MPa)."""

from __future__ import annotations

import numpy as np
from skfem import BilinearForm, Functional, LinearForm, asm
from skfem.helpers import ddot, dot, eye, grad, sym_grad, trace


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


# -- total Lagrangian, St Venant-Kirchhoff ---------------------------------------------------
def svk_strain_stress(F, lam, mu):
    """Green-Lagrange strain E and second Piola-Kirchhoff stress S of the deformation gradient F."""
    C = np.einsum("ki...,kj...->ij...", F, F)
    E = 0.5 * (C - eye(np.ones(F.shape[2:]), 2))
    S = 2.0 * mu * E + lam * eye(trace(E), 2)
    return E, S


def _F(w):
    G = w["u"].grad
    return eye(np.ones(G.shape[2:]), 2) + G


@LinearForm
def svk_internal(v, w):
    """Internal virtual work P : grad v with P = F S (total Lagrangian, reference configuration)."""
    F = _F(w)
    _, S = svk_strain_stress(F, w.lam, w.mu)
    P = np.einsum("ik...,kj...->ij...", F, S)
    return ddot(P, grad(v))


@BilinearForm
def svk_tangent(du, v, w):
    """Consistent tangent of :func:`svk_internal`: grad(du) S + F dS, dS = C : dE."""
    F = _F(w)
    _, S = svk_strain_stress(F, w.lam, w.mu)
    G = grad(du)
    FtG = np.einsum("ki...,kj...->ij...", F, G)
    dE = 0.5 * (FtG + np.swapaxes(FtG, 0, 1))
    dS = 2.0 * w.mu * dE + w.lam * eye(trace(dE), 2)
    return ddot(np.einsum("ik...,kj...->ij...", G, S) + np.einsum("ik...,kj...->ij...", F, dS), grad(v))


@Functional
def svk_energy(w):
    """Stored energy density lambda/2 tr(E)^2 + mu E : E of St Venant-Kirchhoff."""
    E, _ = svk_strain_stress(_F(w), w.lam, w.mu)
    return 0.5 * w.lam * trace(E) ** 2 + w.mu * ddot(E, E)


class LinearBulk:
    """Small-strain bodies: constant stiffness K (internal force K u)."""

    def __init__(self, K):
        self.K = K

    def internal(self, u: np.ndarray):
        return self.K @ u, self.K

    def internal_terms(self, u: np.ndarray):
        """(internal force, [tangent terms]): the tangent as a list of matrices to be summed."""
        return self.K @ u, [self.K]

    def state(self, u: np.ndarray):
        """(internal force, [tangent terms], stored energy) at u."""
        f = self.K @ u
        return f, [self.K], 0.5 * float(u @ f)

    def energy(self, u: np.ndarray) -> float:
        return 0.5 * float(u @ (self.K @ u))


class SumBulk:
    """Bodies side by side (disjoint dofs): internal forces, tangents and energies add."""

    def __init__(self, bulks: list):
        self.bulks = bulks

    def internal(self, u: np.ndarray):
        f, terms = self.internal_terms(u)
        return f, _sum(terms)

    def internal_terms(self, u: np.ndarray):
        return self.state(u)[:2]

    def state(self, u: np.ndarray):
        f, terms, energy = 0.0, [], 0.0
        for b in self.bulks:
            fb, tb, eb = b.state(u)
            f, terms, energy = f + fb, terms + tb, energy + eb
        return f, terms, energy

    def energy(self, u: np.ndarray) -> float:
        return float(sum(b.energy(u) for b in self.bulks))


class SVKBulk:
    """Total Lagrangian St Venant-Kirchhoff bodies: internal force and tangent reassembled at u.

    ``parts`` is a list of (vector P2 basis, lam, mu), one per body (bases restricted to its
    elements). Assembly is the vectorised :class:`fea.core.fastasm.SVKAssembler` (5x faster than the
    forms above, identical to roundoff).
    """

    def __init__(self, parts: list):
        from .fastasm import SVKAssembler

        self.parts = parts
        self.assemblers = [SVKAssembler(b, None, lam, mu) for b, lam, mu in parts]

    def internal(self, u: np.ndarray):
        f, terms = self.internal_terms(u)
        return f, _sum(terms)

    def internal_terms(self, u: np.ndarray):
        """(internal force, [tangent terms]): one :class:`~fea.core.fastasm.ElementMatrices` per body,
        valid until the next call."""
        return self.state(u)[:2]

    def state(self, u: np.ndarray):
        """:meth:`internal_terms` and the stored energy, from the same pass over the elements."""
        f, terms, energy = 0.0, [], 0.0
        for a in self.assemblers:
            fb, Kb, eb = a.element_state(u)
            f, terms, energy = f + fb, terms + [Kb], energy + eb
        return f, terms, energy

    def energy(self, u: np.ndarray) -> float:
        return float(sum(a.energy(u) for a in self.assemblers))


def _sum(terms: list):
    """The sparse sum of tangent terms (matrices or element matrices)."""
    terms = [t.tocsr() for t in terms]
    return sum(terms[1:], terms[0])
