"""The global P2 field at any point of a body: the interpolation that drives a submodel's cut.

scikit-fem has no element finder for curved triangles: :func:`probe_matrix` finds each point's
element by inverting the isoparametric map of the nearest candidates (:func:`_inverse`).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.spatial import cKDTree
from skfem import Basis

def _inverse(mapping, x: np.ndarray, cells: np.ndarray, iterations: int = 25) -> tuple[np.ndarray, np.ndarray]:
    """Reference coordinates (2, P, 1) of points x (2, P) in elements ``cells`` (Newton on the
    isoparametric map, unclipped) and how far each lies outside its element (0 inside, in
    reference units; infinite where the map was not inverted)."""
    X = np.full((2, x.shape[1], 1), 1.0 / 3.0)
    live = np.arange(x.shape[1])  # points still moving: a point clipped outside its element never stops
    for _ in range(iterations):
        c, Xl = cells[live], X[:, live]
        dX = np.einsum("ijkl,jkl->ikl", mapping.invDF(Xl, c), x[:, live, None] - mapping.F(Xl, c))
        X[:, live] = np.clip(Xl + dX, -1.0, 2.0)
        live = live[np.max(np.abs(dX[:, :, 0]), axis=0) >= 1e-13]
        if not len(live):
            break
    res = np.hypot(*(mapping.F(X, cells) - x[:, :, None])[:, :, 0])
    a, b = X[0, :, 0], X[1, :, 0]
    out = np.maximum.reduce([-a, -b, a + b - 1.0, np.zeros_like(a)])
    return X, np.where(res < 1e-10, out, np.inf)


def probe_matrix(basis: Basis, x: np.ndarray, elements: np.ndarray, candidates: int = 12,
                 outside: float = 0.25) -> coo_matrix:
    """Matrix that interpolates a field of the vector P2 ``basis`` (built on every element) at
    points ``x`` (2, P) mm inside the given ``elements`` (one body): ``(M @ u).reshape(2, P)``.

    scikit-fem has no element finder for curved triangles: each point is tried in the elements
    whose vertex centroids are nearest (a graded mesh needs a dozen), by inverting the curved
    map, and goes to the element it lies deepest in. A point on the exact boundary may lie just
    outside the P2 boundary (a curved edge's interpolation error: about 1 % of its element on a
    4.5 um tip round cut in three, 8 % on one meshed as a single edge): up to ``outside`` (in reference coordinates) beyond an
    element, its field is extrapolated. Raises ValueError for a point farther out.
    """
    m = basis.mesh
    tree = cKDTree(m.p[:, m.t[:, elements]].mean(axis=1).T)
    k = min(candidates, len(elements))
    near = tree.query(x.T, k=k)[1].reshape(x.shape[1], k)
    P = x.shape[1]
    cells, ref, worst = np.full(P, -1), np.zeros((2, P, 1)), np.full(P, np.inf)
    for j in range(k):
        todo = np.flatnonzero(worst > 0)  # a point inside an element is placed for good
        if not len(todo):
            break
        c = elements[near[todo, j]]
        X, out = _inverse(basis.mapping, x[:, todo], c)
        better = out < worst[todo]
        at = todo[better]
        cells[at], ref[:, at], worst[at] = c[better], X[:, better], out[better]
    if np.any(worst > outside):
        i = int(np.argmax(worst))
        raise ValueError(f"{int((worst > outside).sum())} points lie outside the global body, e.g. "
                         f"({x[0, i]:.5f}, {x[1, i]:.5f}) mm, {worst[i]:.3g} of an element out")
    phis = np.array([basis.elem.gbasis(basis.mapping, ref, i, tind=cells)[0] for i in range(basis.Nbfun)]).ravel()
    rows = np.tile(np.arange(2 * P), basis.Nbfun)
    cols = basis.element_dofs[:, np.tile(cells, 2)].ravel()
    return coo_matrix((phis, (rows, cols)), shape=(2 * P, basis.N))
