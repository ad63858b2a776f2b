"""Global-local analysis: a fine patch of both bodies around a loaded band, driven at its cut.

The global model sets the load sharing and the deformation; the submodel resolves one contact.
Its cut boundaries (meshing.submodel) take the global displacement, interpolated with the
global P2 shape functions (:func:`probe_matrix`), and the submodel solves the same
formulation (total Lagrangian or small strain per body, penalty contact with augmented
Lagrangian updates) with the gap enforced to ``penetration_tol_um``. Its start is the global
field interpolated at every patch dof. Frictionless: with friction the contact state depends on
the load path, which a patch driven in one step does not follow.

Per band it reports the peak pressure, the band width, the band force and the force's
difference from what the global model put through the same band (the check of the cut: a
patch too small for the band's field shifts load between the bodies' cuts).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.spatial import cKDTree
from skfem import Basis, ElementTriP2, ElementVector

from .contact import ContactPair, FacetSet
from .elasticity import LinearBulk, SumBulk, SVKBulk
from .fastasm import small_strain_stiffness
from .solver import solve_contact

MIN_FRACTION = 0.02  # a contact point carries more than this fraction of the patch's peak


def _inverse(mapping, x: np.ndarray, cells: np.ndarray, iterations: int = 25) -> tuple[np.ndarray, np.ndarray]:
    """Reference coordinates (2, P, 1) of points x (2, P) in elements ``cells`` (Newton on the
    isoparametric map, unclipped) and how far each lies outside its element (0 inside, in
    reference units; infinite where the map was not inverted)."""
    X = np.full((2, x.shape[1], 1), 1.0 / 3.0)
    for _ in range(iterations):
        dX = np.einsum("ijkl,jkl->ikl", mapping.invDF(X, cells), x[:, :, None] - mapping.F(X, cells))
        X = np.clip(X + dX, -1.0, 2.0)
        if np.max(np.abs(dX), initial=0.0) < 1e-13:
            break
    res = np.hypot(*(mapping.F(X, cells) - x[:, :, None])[:, :, 0])
    a, b = X[0, :, 0], X[1, :, 0]
    out = np.maximum.reduce([-a, -b, a + b - 1.0, np.zeros_like(a)])
    return X, np.where(res < 1e-10, out, np.inf)


def probe_matrix(basis: Basis, x: np.ndarray, elements: np.ndarray, candidates: int = 12,
                 outside: float = 1e-3) -> coo_matrix:
    """Matrix that interpolates a field of the vector P2 ``basis`` (built on every element) at
    points ``x`` (2, P) mm inside the given ``elements`` (one body): ``(M @ u).reshape(2, P)``.

    scikit-fem has no element finder for curved triangles: each point is tried in the elements
    whose vertex centroids are nearest (a graded mesh needs a dozen), by inverting the curved
    map, and goes to the element it lies deepest in. A point on the exact boundary may lie just
    outside the P2 boundary (the chord error of a curved edge, nanometres): up to ``outside`` (in
    reference coordinates) beyond an element, its field is extrapolated. Raises ValueError
    for a point farther out.
    """
    m = basis.mesh
    tree = cKDTree(m.p[:, m.t[:, elements]].mean(axis=1).T)
    k = min(candidates, len(elements))
    near = tree.query(x.T, k=k)[1].reshape(x.shape[1], k)
    P = x.shape[1]
    cells, ref, worst = np.full(P, -1), np.zeros((2, P, 1)), np.full(P, np.inf)
    for j in range(k):
        c = elements[near[:, j]]
        X, out = _inverse(basis.mapping, x, c)
        better = out < worst
        cells[better], ref[:, better], worst[better] = c[better], X[:, better], out[better]
        if not np.any(worst > 0):
            break
    if np.any(worst > outside):
        i = int(np.argmax(worst))
        raise ValueError(f"{int((worst > outside).sum())} points lie outside the global body, e.g. "
                         f"({x[0, i]:.5f}, {x[1, i]:.5f}) mm")
    phis = np.array([basis.elem.gbasis(basis.mapping, ref, i, tind=cells)[0] for i in range(basis.Nbfun)]).ravel()
    rows = np.tile(np.arange(2 * P), basis.Nbfun)
    cols = basis.element_dofs[:, np.tile(cells, 2)].ravel()
    return coo_matrix((phis, (rows, cols)), shape=(2 * P, basis.N))


@dataclass
class PatchBody:
    """One body of a submodel: its group in the patch mesh, its material (Lame constants, MPa),
    its formulation and the global field that drives it: ``drive(X (2, P)) -> u (2, P)`` mm."""

    name: str
    lam: float
    mu: float
    formulation: str  # "total_lagrangian" or "small_strain"
    drive: object


@dataclass
class SubmodelResult:
    """The solved patch: figures per unit thickness (N/mm) unless said."""

    peak_mpa: float
    force_n_per_mm: float
    width_um: float
    max_penetration_um: float
    dofs: int
    elements: int
    seconds: float
    newton_iterations: int
    u: np.ndarray
    state: dict
    basis: Basis


def solve_patch(patch, bodies: list[PatchBody], slave: str, master: str, eps: float, search_mm: float,
                penetration_tol_um: float = 0.005, tol: float = 1e-9, progress=None,
                fixed_extra: np.ndarray | None = None) -> SubmodelResult:
    """Drive the cut of every body with its global field and solve the patch's contact.

    Parameters
    ----------
    patch : meshing.io.GearMesh
        From :func:`meshing.submodel.patch_mesh`: groups ``B``, ``B_cut``, ``B_surface``.
    bodies : list of PatchBody
    slave, master : str
        Body names of the contact pair (the slave's surface against the master's).
    eps : float
        Penalty (MPa/mm); the augmented-Lagrangian updates remove its penetration to
        ``penetration_tol_um``.
    search_mm : float
        Contact search distance (mm).
    fixed_extra : array, optional
        Further dofs held at their driven values (a symmetry axis of a verification patch).
    """
    t0 = time.perf_counter()
    m = patch.mesh
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e, intorder=1)
    u = np.zeros(basis.N)
    held = []
    bulks = []
    for b in bodies:
        els = m.subdomains[b.name]
        dofs = np.unique(basis.element_dofs[:, els])
        xd = dofs[dofs % 2 == 0]  # vector dofs interleave: x at 2k, y at 2k + 1
        u[xd], u[xd + 1] = b.drive(basis.doflocs[:, xd])
        held.append(basis.get_dofs(m.boundaries[f"{b.name}_cut"]).all())
        part = (Basis(m, e, elements=els), b.lam, b.mu)
        bulks.append(SVKBulk([part]) if b.formulation == "total_lagrangian" else
                     LinearBulk(small_strain_stiffness(part[0], b.lam, b.mu)))
    fixed = np.unique(np.concatenate(held + ([fixed_extra] if fixed_extra is not None else [])))
    pair = ContactPair(FacetSet.of(basis, m.boundaries[f"{slave}_surface"]),
                       FacetSet.of(basis, m.boundaries[f"{master}_surface"]), eps, search_mm=search_mm)
    bulk = bulks[0] if len(bulks) == 1 else SumBulk(bulks)
    u, rep = solve_contact(bulk, np.zeros(basis.N), fixed, u, [pair], tol=tol,
                           penetration_tol_mm=penetration_tol_um * 1e-3, progress=progress)
    st = rep.states[0]
    p, w = st["pressure"], st["weight"]
    peak = float(p.max(initial=0.0))
    return SubmodelResult(peak, float(np.sum(p * w)), 1e3 * float(np.sum(w[p > MIN_FRACTION * peak])),
                          rep.max_penetration_mm * 1e3, int(basis.N), int(m.t.shape[1]),
                          time.perf_counter() - t0, rep.newton_iterations, u, st, basis)
