"""Cauchy stress and von Mises stress at the nodes of the P2 mesh.

The stress is evaluated at the six nodes of every element (a quadrature rule whose points are
the element's nodes), then averaged over the elements that share a node for plotting. Total
Lagrangian: sigma = F S F^T / det F with the St Venant-Kirchhoff S; small strain: Hooke's law.
The out-of-plane stress is zero in plane stress and lambda tr(E) / det F in plane strain.
"""

from __future__ import annotations

import numpy as np
from skfem import Basis, ElementTriP2

from ..core.elasticity import svk_strain_stress


def element_node_stress(basis_vector, u: np.ndarray, lam: float, mu: float, plane: str,
                        formulation: str) -> np.ndarray:
    """Stress (sxx, syy, szz, sxy) (MPa) at the 6 nodes of each element: shape (4, nel, 6).

    ``basis_vector`` is a vector P2 basis, possibly restricted to one body's elements.
    """
    X = ElementTriP2().doflocs.T  # (2, 6) reference coordinates of the nodes
    b = Basis(basis_vector.mesh, basis_vector.elem, elements=basis_vector.tind, quadrature=(X, np.ones(6) / 12))
    G = b.interpolate(u).grad  # (2, 2, nel, 6)
    if formulation == "small_strain":
        eps = 0.5 * (G + np.swapaxes(G, 0, 1))
        tr = eps[0, 0] + eps[1, 1]
        s = np.stack([2 * mu * eps[0, 0] + lam * tr, 2 * mu * eps[1, 1] + lam * tr,
                      (lam * tr) if plane == "strain" else np.zeros_like(tr), 2 * mu * eps[0, 1]])
        return s
    F = G.copy()
    F[0, 0] += 1.0
    F[1, 1] += 1.0
    E, S = svk_strain_stress(F, lam, mu)
    trE = E[0, 0] + E[1, 1]
    J = F[0, 0] * F[1, 1] - F[0, 1] * F[1, 0]
    sig = np.einsum("ikeq,kleq,jleq->ijeq", F, S, F) / J
    szz = lam * trE / J if plane == "strain" else np.zeros_like(J)
    return np.stack([sig[0, 0], sig[1, 1], szz, sig[0, 1]])


def max_principal(s: np.ndarray) -> np.ndarray:
    """Largest principal stress (MPa) of stacked components (sxx, syy, szz, sxy) along axis 0:
    the larger in-plane one, or szz (plane strain) where that is larger."""
    sxx, syy, szz, sxy = s
    s1 = 0.5 * (sxx + syy) + np.sqrt(0.25 * (sxx - syy) ** 2 + sxy ** 2)
    return np.maximum(s1, szz)


def von_mises(s: np.ndarray) -> np.ndarray:
    """Von Mises stress (MPa) of stacked components (sxx, syy, szz, sxy) along axis 0."""
    sxx, syy, szz, sxy = s
    return np.sqrt(0.5 * ((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2) + 3.0 * sxy ** 2)


def nodal_average(basis_vector, values: np.ndarray, nnodes: int) -> np.ndarray:
    """Average element-node values (nel, 6) onto the P2 nodes (vertices, then edge midpoints)."""
    m = basis_vector.mesh
    t = basis_vector.tind
    nodes = np.vstack([m.t[:, t], m.nvertices + m.t2f[:, t]])  # (6, nel): P2 node order
    acc = np.zeros(nnodes)
    cnt = np.zeros(nnodes)
    np.add.at(acc, nodes.T.ravel(), values.ravel())
    np.add.at(cnt, nodes.T.ravel(), 1.0)
    return np.divide(acc, cnt, out=np.full(nnodes, np.nan), where=cnt > 0)
