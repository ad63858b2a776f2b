"""Global-local analysis: a fine patch of both bodies around a loaded band, driven at its cut.

The global model sets the load sharing and the deformation; the submodel resolves one contact.
Its cut boundaries (meshing.submodel) take the global displacement, interpolated with the
global P2 shape functions (:func:`probe_matrix`), and the submodel solves the same
formulation (total Lagrangian or small strain per body, penalty contact with augmented
Lagrangian updates) with the gap enforced to ``penetration_tol_um``. Its start is the global
field interpolated at every patch dof. Frictionless: between elastically alike bodies (the steel
flexspline and circular spline; Dundurs' beta = 0) the shear traction of friction leaves the
normal pressure unchanged (Johnson, Contact Mechanics, 7.1), so the frictionless patch resolves
the pressure of the frictional global contact; the case refuses unlike bodies with friction.

The FS cut is then moved rigidly until the patch carries the global band force
(:func:`force_match`): the force is an integral the global model converges, the local stiffness
of its unresolved band is not. Per band it reports the peak pressure, the band width, the band
force and the driven patch's force against the global band's (the check of the cut).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.spatial import cKDTree
from skfem import Basis, ElementTriP2, ElementVector

from ..core.contact_pair import ContactPair
from ..core.contact_state import ContactState
from ..core.elasticity import LinearBulk, SumBulk, SVKBulk
from ..core.facets import FacetSet
from ..core.fastasm import small_strain_stiffness
from ..core.solver import ConvergenceError, solve_contact

MIN_FRACTION = 0.02  # a contact point carries more than this fraction of the patch's peak
# The gap enforced at most to this fraction of the band's elastic deformation (its peak times its
# half-width over E*): at light loads the penalty alone presses less than the case's absolute
# tolerance, and its compliance, a fifth of the elastic one on a 1 um band at 1e9 MPa/mm, then
# flattens the band (docs/studies/paper_study.md, "Light loads").
BAND_TOLERANCE = 0.01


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


@dataclass
class PatchBody:
    """One body of a submodel: its group in the patch mesh, its material (Lame constants, MPa)
    and its formulation ("total_lagrangian" or "small_strain")."""

    name: str
    lam: float
    mu: float
    formulation: str


@dataclass
class PatchProblem:
    """A submodel ready to solve, in plain arrays (it travels to a worker process).

    ``u0`` is the global field at every patch dof: the cut's values and the start of Newton.
    """

    data: object              # meshing.io.MeshData of the patch (meshing.submodel.patch_mesh)
    u0: np.ndarray
    bodies: list[PatchBody]
    slave: str
    master: str
    eps: float                # penalty (MPa/mm)
    search_mm: float
    eps_start: float = 1e7    # the first rung of the penalty ladder (penalty_ladder)
    weighting: str = "node"   # constraint rows (fea.core.contact_base): "node" (mortar) or "point"
    force_n_per_mm: float | None = None  # the band force to meet by moving the slave's cut (force_match)
    approach: tuple[float, float] = (0.0, 0.0)  # unit direction of that move (into the master)
    penetration_tol_um: float = 0.001
    axis: tuple[str, ...] = ()  # groups held at u_x = 0 (the symmetry axis of a verification patch)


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
    state: ContactState  # the patch's flank contact, without its coupling
    driven_force_n_per_mm: float = float("nan")  # before any force match: the check of the cut
    shift_um: float = 0.0  # the slave cut's move that met the global band force


def patch_start(patch, drives: dict) -> np.ndarray:
    """The global field at every dof of the patch mesh: ``drives[body](X (2, P)) -> u (2, P)``."""
    m = patch.mesh
    basis = Basis(m, ElementVector(ElementTriP2()), intorder=1)
    u = np.zeros(basis.N)
    for name, drive in drives.items():
        dofs = np.unique(basis.element_dofs[:, m.subdomains[name]])
        xd = dofs[dofs % 2 == 0]  # vector dofs interleave: x at 2k, y at 2k + 1
        u[xd], u[xd + 1] = drive(basis.doflocs[:, xd])
    return u


def solve_patch(problem: PatchProblem, tol: float = 1e-9, progress=None) -> SubmodelResult:
    """Hold every body's cut at the global field and solve the patch's contact (the slave's
    surface against the master's), the gap enforced to ``penetration_tol_um`` by the
    augmented-Lagrangian updates."""
    from meshing.io import to_skfem

    t0 = time.perf_counter()
    m = to_skfem(problem.data).mesh
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e, intorder=1)
    held, bulks = [], []
    for b in problem.bodies:
        held.append(basis.get_dofs(m.boundaries[f"{b.name}_cut"]).all())
        part = (Basis(m, e, elements=m.subdomains[b.name]), b.lam, b.mu)
        bulks.append(SVKBulk([part]) if b.formulation == "total_lagrangian" else
                     LinearBulk(small_strain_stiffness(part[0], b.lam, b.mu)))
    for g in problem.axis:
        d = basis.get_dofs(m.boundaries[g])
        held.append(np.concatenate([d.nodal["u^1"], d.facet["u^1"]]))
    fixed = np.unique(np.concatenate(held))
    pair = ContactPair(FacetSet.of(basis, m.boundaries[f"{problem.slave}_surface"]),
                       FacetSet.of(basis, m.boundaries[f"{problem.master}_surface"]), problem.eps,
                       search_mm=problem.search_mm, weighting=problem.weighting)
    pair.geometric_tangent = True
    bulk = bulks[0] if len(bulks) == 1 else SumBulk(bulks)
    u, newton = problem.u0.copy(), 0
    rungs = penalty_ladder(problem.eps_start, problem.eps)
    gap_tol_um = problem.penetration_tol_um
    for k, eps in enumerate(rungs):
        pair.eps = eps
        last = k == len(rungs) - 1
        u, rep = solve_contact(bulk, np.zeros(basis.N), fixed, u, [pair], tol=tol, progress=progress,
                               penetration_tol_mm=gap_tol_um * 1e-3 if last else np.inf)
        newton += rep.newton_iterations
    peak = float(rep.states[0].pressure.max(initial=0.0))
    band_tol_um = BAND_TOLERANCE * band_deformation_um(problem.bodies, peak, _width_um(rep.states[0], peak))
    if 0.0 < band_tol_um < gap_tol_um:
        gap_tol_um = band_tol_um
        u, rep = solve_contact(bulk, np.zeros(basis.N), fixed, u, [pair], tol=tol, progress=progress,
                               penetration_tol_mm=gap_tol_um * 1e-3)
        newton += rep.newton_iterations
    driven = _force(rep.states[0])
    shift = 0.0
    if problem.force_n_per_mm is not None:
        def solve(v):
            return solve_contact(bulk, np.zeros(basis.N), fixed, v, [pair], tol=tol, progress=progress,
                                 penetration_tol_mm=gap_tol_um * 1e-3)

        dofs = np.unique(basis.element_dofs[:, m.subdomains[problem.slave]])
        move = np.zeros(basis.N)
        move[dofs[dofs % 2 == 0]], move[dofs[dofs % 2 == 0] + 1] = problem.approach
        u, rep, shift, n = force_match(solve, u, rep, move, problem.force_n_per_mm)
        newton += n
    st = rep.states[0]
    peak = float(st.pressure.max(initial=0.0))
    return SubmodelResult(peak, _force(st), _width_um(st, peak),
                          rep.max_penetration_mm * 1e3, int(basis.N), int(m.t.shape[1]),
                          time.perf_counter() - t0, newton, u, st, driven, 1e3 * shift)


def _force(state: ContactState) -> float:
    return float(np.sum(state.pressure * state.weight))


def _width_um(state: ContactState, peak: float) -> float:
    """The band's width (um): the length of its points above MIN_FRACTION of ``peak``."""
    return 1e3 * float(np.sum(state.weight[state.pressure > MIN_FRACTION * peak]))


def band_deformation_um(bodies: list[PatchBody], peak_mpa: float, width_um: float) -> float:
    """The elastic deformation that shapes a band (um): peak pressure times half-width over the
    contact modulus of the first two bodies, 1 / E* = 1 / E1' + 1 / E2' with the plane modulus
    E' = 4 mu (lam + mu) / (lam + 2 mu) (E / (1 - nu^2) in plane strain, E in plane stress)."""
    plane = [4.0 * b.mu * (b.lam + b.mu) / (b.lam + 2.0 * b.mu) for b in bodies[:2]]
    e_star = 1.0 / sum(1.0 / e for e in plane)
    return peak_mpa * 0.5 * width_um / e_star


def force_match(solve, u: np.ndarray, rep, move: np.ndarray, target: float, rel: float = 1e-4,
                stiffness: float = 3e4, max_steps: int = 8):
    """Move the slave body's cut rigidly by t ``move`` until the contact force is ``target``
    (N/mm, to ``rel``): secant steps on t from the driven state, the first from a contact
    ``stiffness`` guess (N/mm per mm of approach; a line contact of steel teeth is about
    E* / 4). Returns (u, report, t in mm, Newton iterations).

    The global model puts a converged force through the band (an integral: quick and paper
    presets agree to 0.2 %), but its unresolved band is too stiff or too soft locally, so the
    displacement it imposes at the cut moves that force by about 0.5 % per doubling of the cut
    radius: matching the force removes the cut radius from the peak.
    """
    F, t, prev, newton = _force(rep.states[0]), 0.0, None, 0
    for _ in range(max_steps):
        if abs(F - target) <= rel * target:
            return u, rep, t, newton
        k = stiffness if prev is None or prev[1] == F else (F - prev[1]) / (t - prev[0])
        dt = (target - F) / k
        prev = (t, F)
        t += dt
        u, rep = solve(u + dt * move)
        F, newton = _force(rep.states[0]), newton + rep.newton_iterations
    raise ConvergenceError(f"the submodel's band force stayed at {F:.5g} N/mm against the global {target:.5g} "
                           f"after {max_steps} cut moves", [])


def penalty_ladder(start: float, end: float) -> list[float]:
    """Penalties (MPa/mm) from ``start`` up to ``end`` by factors of ten. The driven patch starts
    from the global field, whose unresolved band penetrates the exact fine flanks by up to a
    fraction of a um: a stiff penalty from there overshoots the active set and Newton stalls, so
    each rung starts from the last one's solution."""
    rungs = [start]
    while rungs[-1] * 10.0 < end * (1 - 1e-9):
        rungs.append(rungs[-1] * 10.0)
    return sorted(set(rungs + [end]))


@dataclass(frozen=True)
class SubmodelSettings:
    """Inputs of the gear's band submodels (the case's ``[fea]`` keys ``submodel_*``).

    radius_um : cut radius about the band's peak point, both bodies.
    band_size_um, band_reach_um, cut_size_um, grading : the patch mesh (meshing.submodel.PatchSizes).
    penalty : contact penalty (MPa/mm) on mortar rows, reached by a ladder from the global one.
    penetration_tol_um : the gap enforced on the pressed points; a 2 um band on a 4.5 um round
        needs 0.001 um (0.005 um leaves its peak 0.5 % low).
    fraction : bands whose global peak is within this fraction of the design's peak are cut.
    match_force : move the FS cut until the band carries the global band force (:func:`force_match`).
    error_estimate : also solve each band at twice the band size and at half the cut radius
        (:func:`submodel_error`).
    """

    radius_um: float = 40.0
    band_size_um: float = 0.1
    band_reach_um: float = 2.0
    cut_size_um: float = 4.0
    grading: float = 0.3
    penalty: float = 1e9
    penetration_tol_um: float = 0.001
    fraction: float = 0.5
    match_force: bool = True
    error_estimate: bool = True


@dataclass
class BandSubmodel:
    """One band's submodel next to what the global model gave the same band (N/mm, MPa, um)."""

    tooth: int
    cs_space: int
    problem: PatchProblem
    global_peak_mpa: float
    global_force_n_per_mm: float
    centre_mm: tuple[float, float]

    def force_difference_percent(self, result: SubmodelResult) -> float:
        """The band force of the patch driven by the global field alone (before any force match)
        against the global model's, per cent: the check of the cut."""
        return 100.0 * (result.driven_force_n_per_mm - self.global_force_n_per_mm) / self.global_force_n_per_mm


def _reference(model, u: np.ndarray, x: np.ndarray, body: int, iterations: int = 3) -> np.ndarray:
    """Reference positions (2, P) of deformed points x (2, P) of body 0 (FS) or 1 (CS):
    fixed-point X = x - u(X), converged to nanometres in a few passes where u varies slowly.
    A contact point lies up to the gap tolerance off the other body's surface: its field is
    extrapolated from the nearest element."""
    els = model.parts[body][0].tind
    X = x.copy()
    for _ in range(iterations):
        X = x - (probe_matrix(model.basis, X, els, outside=0.1) @ u).reshape(2, -1)
    return X


def band_submodel(model, design, u: np.ndarray, state: ContactState, mask: np.ndarray,
                  settings: SubmodelSettings = SubmodelSettings()) -> BandSubmodel:
    """The submodel of one loaded band of the solved gear model, meshed and driven, ready for
    :func:`solve_patch`.

    Parameters
    ----------
    model : fea.gear.gear_model.GearModel
    design : synthesis.designs.Design
        The design the model was meshed from (its exact flank geometry).
    u : array
        The global displacement (mm) of the state to resolve.
    state : fea.core.contact_state.ContactState
        Its flank contact state (``model.flank_contact``).
    mask : bool array (F, Q)
        The band's slave Gauss points.
    """
    from meshing.submodel import Patch, PatchSizes, patch_mesh, tooth_builder

    from ..core.facets import _shape

    p, w = state.pressure, state.weight
    f, q = np.unravel_index(np.argmax(np.where(mask, p, -np.inf)), p.shape)
    S = model.flank_contact.slave
    N = _shape(state.xi)[0]  # (F, Q, 3)
    X_fs = np.einsum("fqi,fid->fqd", N, S.X)[mask].T
    x = state.points[mask].T
    X_cs = _reference(model, u, x, 1)
    peak = int(np.argmax(p[mask]))
    tooth = int(model.slave_tooth[f])
    z_c = model.gear.z_c
    c_cs = X_cs[:, peak]
    space = int(np.round(np.arctan2(c_cs[0], c_cs[1]) * z_c / (2 * np.pi))) % z_c
    radius = settings.radius_um * 1e-3
    patches = [Patch("fs_body", X_fs[:, peak], radius, X_fs.T), Patch("cs_body", c_cs, radius, X_cs.T)]
    sizes = PatchSizes(settings.band_size_um, settings.band_reach_um, settings.cut_size_um, settings.grading)
    pm = patch_mesh(tooth_builder(design, tooth, space), patches, sizes)
    bodies, drives = [], {}
    for k, name in enumerate(("fs_body", "cs_body")):
        basis_k, lam, mu = model.parts[k]
        bodies.append(PatchBody(name, lam, mu, model.body_formulation(k)))
        drives[name] = lambda X, els=basis_k.tind: (probe_matrix(model.basis, X, els) @ u).reshape(2, -1)
    force = float(np.sum((p * w)[mask]))
    n = state.normal[f, q]
    problem = PatchProblem(pm.data, patch_start(pm, drives), bodies, "fs_body", "cs_body", settings.penalty,
                           model.settings.search_um * 1e-3, eps_start=min(model.settings.flank_penalty, settings.penalty),
                           penetration_tol_um=settings.penetration_tol_um,
                           force_n_per_mm=force if settings.match_force else None,
                           approach=(-float(n[0]), -float(n[1])))
    return BandSubmodel(tooth, space, problem, float(p[f, q]), force, (float(X_fs[0, peak]), float(X_fs[1, peak])))


def submodel_error(main: SubmodelResult, coarse: SubmodelResult, half_cut: SubmodelResult) -> dict[str, float]:
    """Error estimate (per cent of the peak) of a band's submodel peak from two more solves:
    ``coarse`` with twice the band size (its move bounds the mesh error of the finer one) and
    ``half_cut`` with half the cut radius (the peak moves by a similar amount per doubling of
    the radius, measured from 10 to 80 um: docs/studies/submodels.md). Both added in quadrature:
    ``{"mesh": .., "cut": .., "percent": ..}``."""
    mesh = 100.0 * abs(main.peak_mpa - coarse.peak_mpa) / main.peak_mpa
    cut = 100.0 * abs(main.peak_mpa - half_cut.peak_mpa) / main.peak_mpa
    return {"mesh": mesh, "cut": cut, "percent": float(np.hypot(mesh, cut))}


SUBMODEL_FAILURES = (ConvergenceError, ValueError, ArithmeticError, RuntimeError, np.linalg.LinAlgError)


def _solve_one(problem: PatchProblem) -> SubmodelResult | str:
    """A patch's result, or the one-line reason it could not be solved."""
    try:
        res = solve_patch(problem)
    except SUBMODEL_FAILURES as e:
        return f"{type(e).__name__}: {e}"
    res.u = np.zeros(0)  # the patch field stays in the worker: the figures travel back
    return res


def solve_patches(problems: list[PatchProblem], workers: int = 1, progress=None) -> list[SubmodelResult | str]:
    """Solve independent submodels, in ``workers`` processes (spawned: a forked copy of a
    process holding MKL threads may hang) or in this one; results in the order given, a
    patch that failed as the one-line reason."""
    say = progress or (lambda msg: None)
    out: list[SubmodelResult | str] = []

    def done(res: SubmodelResult | str) -> None:
        out.append(res)
        say(f"  submodel solve {len(out)}/{len(problems)}: " + (f"failed: {res}" if isinstance(res, str) else
            f"peak {res.peak_mpa:.1f} MPa, {res.dofs} dofs, {res.seconds:.1f} s"))

    if workers <= 1 or len(problems) <= 1:
        for p in problems:
            done(_solve_one(p))
        return out
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        for f in [pool.submit(_solve_one, p) for p in problems]:
            done(f.result())
    return out
