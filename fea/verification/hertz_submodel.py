"""Verification problem of the submodels: the Hertz problem (:func:`fea.verification.hertz.hertz`)
solved coarsely, then resolved by patches of both bodies (:mod:`fea.gear.patch`) driven at
their cuts by the coarse solution (:func:`fea.gear.probe.probe_matrix`).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from meshing.submodel import Patch, PatchSizes, patch_mesh

from ..core.contact_state import facet_pressure
from ..core.material import Material
from ..core.solver import solve_contact
from ..gear.patch import PatchBody, PatchProblem, SubmodelResult, patch_start, solve_patch
from ..gear.probe import probe_matrix
from .checks import Check
from .hertz import CylinderOnBlock, cylinder_on_block_system

B_EST = 0.16  # the Hertz half-width (mm) the global model is laid out for, as in hertz()


def _hertz_patch(R: float, W: float, H: float) -> Callable:
    """The quarter cylinder on block of :func:`fea.verification.shapes.cylinder_on_block` in the OCC kernel, for
    :func:`meshing.submodel.patch_mesh` (bodies ``cylinder`` and ``block``)."""
    def build(gmsh):
        occ = gmsh.model.occ
        quarter = occ.addRectangle(0.0, 0.0, 0.0, R, R)
        cyl, _ = occ.intersect([(2, occ.addDisk(0.0, R, 0.0, R, R))], [(2, quarter)])
        return {"cylinder": [cyl[0][1]], "block": [occ.addRectangle(0.0, -H, 0.0, W, H)]}

    return build


def _global_solve(R: float, delta: float, eps: float, steel: Material, h_global: float,
                  progress) -> tuple[CylinderOnBlock, np.ndarray, float, float]:
    """The coarse global quarter model pushed by ``delta`` (mm): (model, displacement in mm,
    line load P in N/mm, Hertz p0 of P in MPa)."""
    W = H = 40 * B_EST
    g = cylinder_on_block_system(R, W, H, steel, steel, h_global, 1.6 * B_EST, 1.0)
    n = g.K.shape[0]
    pair = g.pair(eps, 1.6 * B_EST)
    u = np.zeros(n)
    u[g.top] = -delta
    u, rep = solve_contact(g.K, np.zeros(n), g.fixed, u, [pair], progress=progress, penetration_tol_mm=1e-5)
    P = -2.0 * float((g.K @ u)[g.top].sum())
    Es = steel.contact_modulus(steel, "strain")
    p0 = float(np.sqrt(P * Es / (np.pi * R)))
    if progress:
        progress(f"submodel: global model {n} dofs, peak {rep.states[0].pressure.max():.2f} MPa (Hertz {p0:.2f})")
    return g, u, P, p0


def _patch_solver(g: CylinderOnBlock, u: np.ndarray, R: float, b: float, steel: Material, h_global: float,
                  progress) -> Callable[[float, float, float], SubmodelResult]:
    """``solve(k, eps_patch, tol_um)``: the patches cut at k b (b the Hertz half-width, mm) about
    the contact, driven by the global displacement ``u``, solved at penalty ``eps_patch``
    (MPa/mm) to the gap tolerance ``tol_um``. Each cut radius is meshed and driven once."""
    W = H = 40 * B_EST
    lam, mu = steel.lame("strain")
    m = g.mesh

    def drive(body):
        els = m.subdomains[body]
        return lambda X: (probe_matrix(g.basis, X, els) @ u).reshape(2, -1)

    sizes = PatchSizes(band_size_um=1e3 * b / 50, band_reach_um=1e3 * 1.2 * b, cut_size_um=1e3 * h_global, grading=0.3)
    names = ("cylinder", "block")
    bodies = [PatchBody(body, lam, mu, "small_strain") for body in names]
    cut: dict[float, tuple] = {}  # k -> the patch mesh and its driven start (the soft-penalty solve reuses one)

    def solve(k: float, eps_patch: float, tol_um: float) -> SubmodelResult:
        if k not in cut:
            spots = np.c_[np.linspace(0.0, 1.2 * b, 25), np.zeros(25)]
            pm = patch_mesh(_hertz_patch(R, W, H), [Patch(body, np.zeros(2), k * b, spots) for body in names], sizes,
                            classify=lambda body, pts: f"{body}_axis" if np.all(np.abs(pts[:, 0]) < 1e-9) else None)
            cut[k] = pm, patch_start(pm, {body: drive(body) for body in names})
        pm, start = cut[k]
        problem = PatchProblem(pm, start, bodies,
                               "cylinder", "block", eps_patch, 1.6 * B_EST, eps_start=eps_patch,
                               penetration_tol_um=tol_um, axis=tuple(f"{body}_axis" for body in names))
        return solve_patch(problem, progress=progress)

    return solve


def _cut_checks(solve: Callable, radii_b: tuple[float, float], eps: float, P: float, p0: float,
                progress) -> list[Check]:
    """Each cut radius's peak against p0 (MPa) and line load against the global P (N/mm), and
    the peak's move between the two radii."""
    checks, peaks = [], []
    for k in radii_b:
        res = solve(k, eps, 0.005)
        peaks.append(res.peak_mpa)
        if progress:
            progress(f"submodel, cut at {k:g} b: {res.dofs} dofs, peak {res.peak_mpa:.2f} MPa (Hertz {p0:.2f}), "
                     f"facet average {facet_pressure(res.state).max():.2f}, line load {2 * res.force_n_per_mm:.2f} "
                     f"(global {P:.2f}) N/mm, {res.seconds:.1f} s")
        checks += [Check("submodel", f"cut at {k:g} b: peak Gauss-point pressure (MPa)", res.peak_mpa, p0, 0.5),
                   Check("submodel", f"cut at {k:g} b: line load (N/mm)", 2 * res.force_n_per_mm, P, 0.5)]
    checks.append(Check("submodel", f"peak at a {radii_b[1]:g} b cut against a {radii_b[0]:g} b cut (MPa)",
                        peaks[1], peaks[0], 0.2))
    return checks


def _soft_penalty_check(solve: Callable, k: float, R: float, b: float, p0: float, Es: float, progress) -> Check:
    """The gear's light-load bands in the same numbers: a penalty compliance a fifth of the elastic
    one (E* / (eps b) = 0.2) and an absolute gap tolerance above the band's deformation
    (1.5 p0 b / E*), so the penalty alone meets it. The band tolerance must still return Hertz:
    p0 of the patch's own line load (the drive is not the point here)."""
    deformation_um = 1e3 * p0 * b / Es
    res = solve(k, Es / (0.2 * b), 1.5 * deformation_um)
    own = float(np.sqrt(2 * res.force_n_per_mm * Es / (np.pi * R)))
    if progress:
        progress(f"submodel, soft penalty: peak {res.peak_mpa:.2f} MPa (Hertz {own:.2f}), "
                 f"penetration {res.max_penetration_um:.2g} um")
    return Check("submodel", "penalty compliance 0.2 of the elastic: peak Gauss-point pressure (MPa)",
                 res.peak_mpa, own, 0.5)


def submodel(R: float = 10.0, delta: float = 6e-3, eps: float = 1e7, steel: Material = Material(210_000.0, 0.3),
             h_global: float = 0.04, radii_b: tuple[float, float] = (4.0, 6.0),
             progress: Callable[[str], None] | None = None) -> list[Check]:
    """Submodel of the Hertz problem (:func:`fea.verification.hertz.hertz`) driven by a coarse
    global solution.

    The global quarter model (cylinder radius ``R`` mm pushed by ``delta`` mm, penalty ``eps``
    MPa/mm) has contact elements of ``h_global`` mm (b / 4, where :func:`fea.verification.hertz.hertz`
    uses b / 26); half-disks of radius ``radii_b`` times the Hertz half-width about the contact
    are cut from both bodies, meshed at b / 50 over the band, and driven at their cuts by the
    global displacement (symmetry u_x = 0 kept on x = 0). Closed form: p0 = sqrt(P E* / (pi R))
    of the global model's line load P. Checked: each submodel's peak Gauss-point pressure, 0.5 %;
    the peak's move between the two cut radii, 0.2 %; the submodel's line load against the
    global one, 0.5 % (the cut passes the load on); and with a penalty as soft as the gear's
    light-load bands see, the peak against the Hertz p0 of the patch's own line load, 0.5 %
    (:data:`fea.gear.patch.BAND_TOLERANCE`).
    """
    g, u, P, p0 = _global_solve(R, delta, eps, steel, h_global, progress)
    Es = steel.contact_modulus(steel, "strain")
    b = float(np.sqrt(4 * P * R / (np.pi * Es)))
    solve = _patch_solver(g, u, R, b, steel, h_global, progress)
    checks = _cut_checks(solve, radii_b, eps, P, p0, progress)
    checks.append(_soft_penalty_check(solve, radii_b[0], R, b, p0, Es, progress))
    return checks
