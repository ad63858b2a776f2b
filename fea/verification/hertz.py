"""Verification problems of curved line contact: a cylinder pressed onto a block (quarter model,
:func:`fea.verification.shapes.cylinder_on_block`), against Hertz (steel on steel) and against
the NAFEMS-style roller's reference (steel on aluminium).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np
from skfem import Basis, ElementTriP2, ElementVector

from ..core.contact_pair import ContactPair
from ..core.contact_state import ContactState, facet_pressure
from ..core.facets import FacetSet
from ..core.material import Material
from ..core.solver import solve_contact
from .checks import Check, bodies_stiffness, component_dofs
from .shapes import cylinder_on_block, mesh

if TYPE_CHECKING:
    from scipy.sparse import csr_matrix
    from skfem import MeshTri2


def hertz_fit(state: ContactState) -> tuple[float, float]:
    """Peak pressure p0 (MPa) and half-width b (mm) of a Hertz ellipse fitted to the Gauss-point
    pressures: p^2 = p0^2 (1 - x^2 / b^2), least squares over the points above 30 % of the peak
    (the edge of the band is resolved only to an element)."""
    p = state.pressure.ravel()
    x = state.points[..., 0].ravel()
    sel = p > 0.3 * p.max()
    A = np.c_[np.ones(sel.sum()), x[sel] ** 2]
    c0, c1 = np.linalg.lstsq(A, p[sel] ** 2, rcond=None)[0]
    return float(np.sqrt(c0)), float(np.sqrt(-c0 / c1))


@dataclass
class CylinderOnBlock:
    """The quarter model of a cylinder on a block (symmetry on x = 0): mesh, basis, stiffness of
    both bodies, the cylinder top's vertical dofs (pushed) and every held dof (symmetry, block
    bottom, cylinder top)."""

    mesh: MeshTri2
    basis: Basis
    K: csr_matrix
    top: np.ndarray
    fixed: np.ndarray

    def pair(self, eps: float, search_mm: float, weighting: str = "point") -> ContactPair:
        """The contact of the cylinder's arc (slave) on the block's top (master): penalty ``eps``
        (MPa/mm), search radius ``search_mm`` (mm)."""
        b = self.mesh.boundaries
        return ContactPair(FacetSet.of(self.basis, b["cyl_arc"]), FacetSet.of(self.basis, b["block_top"]), eps,
                           search_mm=search_mm, weighting=weighting)


def cylinder_on_block_system(R: float, W: float, H: float, cyl: Material, block: Material, h_contact: float,
                             zone: float, h_far: float) -> CylinderOnBlock:
    """Mesh and linear system of the quarter model (sizes in mm: radius R, block W x H, elements
    h_contact within ``zone`` of the contact, h_far elsewhere)."""
    m = mesh(cylinder_on_block(R, W, H, h_contact, zone, h_far), ("cylinder", "block"))
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e)
    K = bodies_stiffness(m, e, {"cylinder": cyl, "block": block})
    top = component_dofs(basis, m.boundaries["cyl_top"], "u^2")
    fixed = np.concatenate([component_dofs(basis, m.boundaries["cyl_axis"], "u^1"),
                            component_dofs(basis, m.boundaries["block_axis"], "u^1"),
                            component_dofs(basis, m.boundaries["block_bottom"], "u^2"), top])
    return CylinderOnBlock(m, basis, K, top, fixed)


def _cylinder_on_block(R: float, W: float, H: float, cyl: Material, block: Material, eps: float,
                       h_contact: float, zone: float, h_far: float, delta: float, steps: int = 1,
                       progress: Callable[[str], None] | None = None, penetration_tol_mm: float = 1e-5) -> Callable:
    """Quarter model of a cylinder pushed onto a block: ``load(d)`` pushes the cylinder's top down
    by d (mm) and returns (line load P in N/mm, contact state)."""
    model = cylinder_on_block_system(R, W, H, cyl, block, h_contact, zone, h_far)
    K, top_y, fixed = model.K, model.top, model.fixed
    n = K.shape[0]
    pair = model.pair(eps, zone)

    def load(d: float):
        u = np.zeros(n)
        rep = None
        for k in range(1, steps + 1):
            u[top_y] = -d * k / steps
            u, rep = solve_contact(K, np.zeros(n), fixed, u, [pair], progress=progress,
                                   penetration_tol_mm=penetration_tol_mm)
        return -2.0 * float((K @ u)[top_y].sum()), rep.states[0]

    load.pair = pair  # its facets' reference geometry (the band estimate's test reads the curvatures)
    return load


def _hertz_checks(problem: str, P: float, R: float, Es: float, state: ContactState, tol_p0: float, tol_b: float,
                  p0_ref: float | None = None) -> list[Check]:
    p0_h = np.sqrt(P * Es / (np.pi * R)) if p0_ref is None else p0_ref
    b_h = np.sqrt(4 * P * R / (np.pi * Es))
    p0, b = hertz_fit(state)
    return [Check(problem, "peak facet-averaged pressure (MPa)", float(facet_pressure(state).max()), float(p0_h), tol_p0),
            Check(problem, "peak Gauss-point pressure (MPa)", float(state.pressure.max()), float(p0_h), tol_p0),
            Check(problem, "peak pressure p0, Hertz fit (MPa)", p0, float(p0_h), tol_p0),
            Check(problem, "half-width b (mm)", b, float(b_h), tol_b)]


def hertz(R: float = 10.0, delta: float = 6e-3, eps: float = 1e7, steel: Material = Material(210_000.0, 0.3),
          h_contact: float = 0.006, progress: Callable[[str], None] | None = None) -> list[Check]:
    """Hertz line contact, plane strain: steel cylinder R on a steel block, frictionless.

    Quarter model (symmetry on x = 0); the cylinder's top is pushed down by ``delta`` (mm),
    the block's bottom is held. The line load P is the reaction (twice the half model's).
    Closed form: p0 = sqrt(P E* / (pi R)), b = sqrt(4 P R / (pi E*)). Tolerances: p0 1 %, b 2 %.
    The block is 40 b deep and wide, b / R about 0.016, contact elements b / 26.
    """
    b_est = 0.16
    load = _cylinder_on_block(R, 40 * b_est, 40 * b_est, steel, steel, eps, h_contact, 1.6 * b_est, 1.0,
                              delta, progress=progress)
    P, state = load(delta)
    return _hertz_checks("hertz", P, R, steel.contact_modulus(steel, "strain"), state, 1.0, 2.0)


def roller(eps: float = 1e6, progress: Callable[[str], None] | None = None) -> list[Check]:
    """NAFEMS-style roller: steel cylinder R 50 mm (E 210 GPa) on an aluminium block 200 x 200 mm
    (E 70 GPa), nu 0.3, plane strain, 35 kN/mm, frictionless. Reference p0 = 3585 MPa
    (b = 6.215 mm, b/R = 0.12, so FE codes sit 1-1.5 % above Hertz).

    The load is reached by a secant iteration on the cylinder's displacement; the remaining load
    error (below 0.1 %) is scaled out with p0 ~ sqrt(P). Tolerance 2 % on p0.
    """
    steel, alu = Material(210_000.0, 0.3), Material(70_000.0, 0.3)
    R, P_target = 50.0, 35_000.0
    # 0.05 um of penetration against a 6.2 mm half-width and a 0.1 mm approach: the gear's tolerance
    load = _cylinder_on_block(R, 100.0, 200.0, steel, alu, eps, 0.25, 10.0, 10.0, 0.0, progress=progress,
                              penetration_tol_mm=5e-5)
    d0, d1 = 0.20, 0.25
    P0, _ = load(d0)
    P1, state = load(d1)
    for _ in range(4):
        if abs(P1 - P_target) < 1e-3 * P_target:
            break
        d0, d1, P0 = d1, d1 + (P_target - P1) * (d1 - d0) / (P1 - P0), P1
        P1, state = load(d1)
    Es = steel.contact_modulus(alu, "strain")
    checks = _hertz_checks("roller", P1, R, Es, state, 2.0, 2.0, p0_ref=3585.0 * np.sqrt(P1 / P_target))
    return checks[:2]
