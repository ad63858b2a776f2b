"""Boundary facets as curved P2 segments: the geometry the contact pairs work on.

:class:`FacetSet` (a body's boundary facets: dofs, reference nodes, outward sign), the quadratic
shape functions on a facet, the closest-point projection onto facets and the parameter where the
closest master facet changes (:mod:`fea.core.contact_pair` builds its pairs on them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _shape(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quadratic Lagrange shape functions on [0, 1], node order (end 0, end 1, middle)."""
    N = np.stack([(1 - xi) * (1 - 2 * xi), xi * (2 * xi - 1), 4 * xi * (1 - xi)], axis=-1)
    dN = np.stack([4 * xi - 3, 4 * xi - 1, 4 - 8 * xi], axis=-1)
    return N, dN


@dataclass
class FacetSet:
    """Boundary facets of one body as P2 segments: node dofs and reference node positions."""

    facets: np.ndarray    # (F,) mesh facet indices
    dofs: np.ndarray      # (F, 3, 2) global dofs of (end 0, end 1, middle) x (x, y)
    X: np.ndarray         # (F, 3, 2) reference positions
    outward: np.ndarray   # (F,) +1/-1: sign making rot(dx/dxi) the outward normal

    @classmethod
    def of(cls, basis, facets: np.ndarray) -> "FacetSet":
        m = basis.mesh
        facets = np.asarray(facets)
        ends = m.facets[:, facets]  # (2, F) vertex indices
        nd = basis.nodal_dofs  # (2, nverts)
        fd = basis.facet_dofs  # (2, nfacets)
        dofs = np.stack([nd[:, ends[0]].T, nd[:, ends[1]].T, fd[:, facets].T], axis=1)
        X = basis.doflocs[0][dofs[..., 0]], basis.doflocs[1][dofs[..., 0]]
        X = np.stack(X, axis=-1)
        # outward: the element on the facet lies on the inner side
        t = m.f2t[0, facets]
        centroid = m.p[:, m.t[:, t]].mean(axis=1).T  # (F, 2)
        mid = X[:, 2]
        tang = X[:, 1] - X[:, 0]
        rot = np.stack([tang[:, 1], -tang[:, 0]], axis=1)
        outward = np.sign(np.einsum("ij,ij->i", rot, mid - centroid))
        return cls(facets, dofs, X, outward)

    def positions(self, u: np.ndarray) -> np.ndarray:
        """Current node positions (F, 3, 2) for the global displacement vector u."""
        return self.X + u[self.dofs]


def _kink(xs: np.ndarray, a: np.ndarray, b: np.ndarray, xm: np.ndarray, ends: np.ndarray, m1: np.ndarray,
          m2: np.ndarray, iterations: int = 6) -> np.ndarray:
    """Slave parameters in [a, b] (K,) where the closest master facet changes from m1 to m2.

    xs (K, 3, 2) slave facets; xm (M, 3, 2) current master facets, ends (M, 2) their end-node
    ids. Where m1 and m2 share a node y, the point whose offset from y is normal to the master
    at y (the mean of the two facets' tangents there): a quadratic root, by safeguarded Newton.
    Elsewhere (facets not adjacent) the midpoint.
    """
    dN_end = np.array([[-3.0, -1.0, 4.0], [1.0, 3.0, -4.0]])  # dN at eta = 0 and 1
    share = ends[m1][:, :, None] == ends[m2][:, None, :]  # (K, 2, 2)
    adjacent = share.any(axis=(1, 2))
    e1, e2 = np.unravel_index(np.argmax(share.reshape(-1, 4), axis=1), (2, 2))
    y = xm[m1, 0] * (e1 == 0)[:, None] + xm[m1, 1] * (e1 == 1)[:, None]
    t1 = np.einsum("ka,kad->kd", dN_end[e1], xm[m1])
    t2 = np.einsum("ka,kad->kd", dN_end[e2], xm[m2])
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 /= np.linalg.norm(t2, axis=1, keepdims=True)
    t = t1 + np.sign(np.einsum("kd,kd->k", t1, t2))[:, None] * t2

    def h(xi):  # offset from y along t, and its derivative in xi
        N, dN = _shape(xi)
        return (np.einsum("ka,kad,kd->k", N, xs, t) - np.einsum("kd,kd->k", y, t),
                np.einsum("ka,kad,kd->k", dN, xs, t))

    ha, hb = h(a)[0], h(b)[0]
    bracket = adjacent & (ha * hb < 0)
    xi = np.where(bracket, a + (b - a) * ha / np.where(bracket, ha - hb, 1.0), 0.5 * (a + b))
    for _ in range(iterations):
        v, dv = h(xi)
        step = np.where(bracket & (dv != 0), v / np.where(dv != 0, dv, 1.0), 0.0)
        xi = np.clip(xi - step, a, b)
    return xi


def _project(x: np.ndarray, xm: np.ndarray, outward: np.ndarray, iterations: int = 8):
    """Closest point on quadratic segments xm (P, 3, 2) to points x (P, 2), eta clamped to [0, 1].

    Returns eta, the point y and the unit outward normal at y.
    """
    eta = np.full(len(x), 0.5)
    for _ in range(iterations):
        N, dN = _shape(eta)
        y = np.einsum("pa,pak->pk", N, xm)
        dy = np.einsum("pa,pak->pk", dN, xm)
        d2y = 4.0 * (xm[:, 0] + xm[:, 1] - 2.0 * xm[:, 2])
        r = y - x
        gp = np.einsum("pk,pk->p", r, dy)
        hp = np.einsum("pk,pk->p", dy, dy) + np.einsum("pk,pk->p", r, d2y)
        eta = np.clip(eta - gp / np.where(hp > 0, hp, np.einsum("pk,pk->p", dy, dy)), 0.0, 1.0)
    N, dN = _shape(eta)
    y = np.einsum("pa,pak->pk", N, xm)
    dy = np.einsum("pa,pak->pk", dN, xm)
    t = dy / np.linalg.norm(dy, axis=1, keepdims=True)
    n = np.stack([t[:, 1], -t[:, 0]], axis=1) * outward[:, None]
    return eta, y, n
