"""A submodel's patch problem and its solve: a fine patch of both bodies around one contact,
driven at its cut.

The global model sets the load sharing and the deformation; the submodel resolves one contact.
Its cut boundaries (meshing.submodel) take the global displacement, interpolated with the
global P2 shape functions (:func:`fea.gear.probe.probe_matrix`), and the submodel solves the
same formulation (total Lagrangian or small strain per body, penalty contact with augmented
Lagrangian updates) with the gap enforced to ``penetration_tol_um``. Its start is the global
field interpolated at every patch dof. Frictionless: between elastically alike bodies (the steel
flexspline and circular spline; Dundurs' beta = 0) the shear traction of friction leaves the
normal pressure unchanged (Johnson, Contact Mechanics, 7.1), so the frictionless patch resolves
the pressure of the frictional global contact; the case refuses unlike bodies with friction.

The slave cut may then be moved rigidly until the patch carries the global band force
(:func:`force_match`): the force is an integral the global model converges, the local stiffness
of its unresolved band is not. The gear's band submodels are set up in :mod:`fea.gear.submodel`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from skfem import Basis, ElementTriP2, ElementVector

from meshing.io import MeshData, to_skfem

from ..core.contact_pair import ContactPair
from ..core.contact_state import ContactState
from ..core.elasticity import LinearBulk, SumBulk, SVKBulk
from ..core.facets import FacetSet
from ..core.fastasm import small_strain_stiffness
from ..core.solver import ConvergenceError, SolveReport, solve_contact

MIN_FRACTION = 0.02  # a contact point carries more than this fraction of the patch's peak
# The gap enforced at most to this fraction of the band's elastic deformation (its peak times its
# half-width over E*): at light loads the penalty alone presses less than the case's absolute
# tolerance, and its compliance, a fifth of the elastic one on a 1 um band at 1e9 MPa/mm, then
# flattens the band (docs/studies/paper_study.md, "Light loads").
BAND_TOLERANCE = 0.01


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

    data: MeshData            # the patch mesh (meshing.submodel.patch_mesh)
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


def patch_start(patch: MeshData, drives: dict[str, Callable[[np.ndarray], np.ndarray]]) -> np.ndarray:
    """The global field (mm) at every dof of the patch mesh: ``drives[body](X (2, P)) -> u (2, P)``."""
    m = to_skfem(patch)
    basis = Basis(m, ElementVector(ElementTriP2()), intorder=1)
    u = np.zeros(basis.N)
    for name, drive in drives.items():
        dofs = np.unique(basis.element_dofs[:, m.subdomains[name]])
        xd = dofs[dofs % 2 == 0]  # vector dofs interleave: x at 2k, y at 2k + 1
        u[xd], u[xd + 1] = drive(basis.doflocs[:, xd])
    return u


def solve_patch(problem: PatchProblem, tol: float = 1e-9,
                progress: Callable[[str], None] | None = None) -> SubmodelResult:
    """Hold every body's cut at the global field and solve the patch's contact (the slave's
    surface against the master's), the gap enforced to ``penetration_tol_um`` by the
    augmented-Lagrangian updates."""
    t0 = time.perf_counter()
    m = to_skfem(problem.data)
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


def force_match(solve: Callable[[np.ndarray], tuple[np.ndarray, SolveReport]], u: np.ndarray, rep: SolveReport,
                move: np.ndarray, target: float, rel: float = 1e-4, stiffness: float = 3e4,
                max_steps: int = 8) -> tuple[np.ndarray, SolveReport, float, int]:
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
