"""Verification problems of contact between two flat blocks (:func:`fea.verification.shapes.stacked_blocks`):
the patch test (uniform pressure across non-matching meshes) and Coulomb sliding.
"""

from __future__ import annotations

import numpy as np
from skfem import Basis, ElementTriP2, ElementVector, FacetBasis, asm

from ..core.contact_pair import ContactPair
from ..core.contact_state import facet_pressure
from ..core.elasticity import pressure
from ..core.facets import FacetSet
from ..core.material import Material
from ..core.solver import solve_contact
from .checks import Check, bodies_stiffness, component_dofs
from .shapes import mesh, stacked_blocks


def patch(p: float = 10.0, eps: float = 1e5, upper: Material = Material(210_000.0, 0.3),
          lower: Material = Material(70_000.0, 0.33), weighting: str | None = None) -> list[Check]:
    """Contact patch test: two blocks (steel on aluminium), non-matching meshes, uniform pressure.

    Closed form: sigma_yy = -p everywhere, so the contact pressure is p on every slave facet.
    Frictionless, plane strain, u_x = 0 on the left edges (symmetry), u_y = 0 under the lower
    block. Checked: the largest deviation of the facet-averaged pressure from p; 0.5 %.

    The penalty (1e5 MPa/mm, about E h / 0.7 of the slave facets) is moderate and the augmented-
    Lagrangian updates remove the penetration: with 1e7 MPa/mm the Gauss-point gaps over-
    constrain the non-matching interface and the facet pressures scatter by 1.5 % (measured).
    ``weighting=None`` checks both rows: the Gauss-point rows at ``eps`` and the node (mortar)
    rows at the gear's 1e7 MPa/mm, which pass at any penalty.
    """
    if weighting is None:
        return patch(p, eps, upper, lower, "point") + [
            Check(c.problem, f"mortar rows, 1e7 MPa/mm: {c.quantity}", c.computed, c.closed_form, c.tolerance_percent)
            for c in patch(p, 1e7, upper, lower, "node")]
    m = mesh(stacked_blocks(2.0, 1.0, 1.0, 0.13, 0.21), ("lower", "upper"))
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e)
    K = bodies_stiffness(m, e, {"lower": lower, "upper": upper})
    f = asm(pressure, FacetBasis(m, e, facets=m.boundaries["upper_top"]), p=p)
    fixed = np.concatenate([component_dofs(basis, m.boundaries["lower_left"], "u^1"),
                            component_dofs(basis, m.boundaries["upper_left"], "u^1"),
                            component_dofs(basis, m.boundaries["lower_bottom"], "u^2")])
    slave = FacetSet.of(basis, m.boundaries["upper_bottom"])
    master = FacetSet.of(basis, m.boundaries["lower_top"])
    pair = ContactPair(slave, master, eps, weighting=weighting)
    u, rep = solve_contact(K, f, fixed, np.zeros(K.shape[0]), [pair])
    state = rep.states[0]
    pf = facet_pressure(state)
    worst = pf[np.argmax(np.abs(pf - p))]
    total = float((state.pressure * state.weight).sum())
    return [Check("patch", "facet pressure, worst slave facet (MPa)", float(worst), p, 0.5),
            Check("patch", "resultant contact force (N/mm)", total, p * 2.0, 0.5)]


def friction(p: float = 10.0, mu: float = 0.1, slide_um: float = 5.0, eps: float = 1e5) -> list[Check]:
    """Coulomb sliding: the patch-test blocks pressed by p, then the upper block's top dragged
    sideways by ``slide_um`` (far beyond the 0.05 um regularisation): every interface point
    slides, so the tangential reaction of the dragged face is mu times the normal force p W,
    whatever the pressure distribution. Checked: that reaction, 0.5 %; and the interface
    slip, which must exceed the regularisation everywhere (full sliding)."""
    W = 2.0
    m = mesh(stacked_blocks(W, 1.0, 1.0, 0.13, 0.21), ("lower", "upper"))
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e)
    steel = Material(210_000.0, 0.3)
    K = bodies_stiffness(m, e, {"lower": steel, "upper": steel})
    f = asm(pressure, FacetBasis(m, e, facets=m.boundaries["upper_top"]), p=p)
    drag = component_dofs(basis, m.boundaries["upper_top"], "u^1")
    bottom = basis.get_dofs(m.boundaries["lower_bottom"]).all()
    pair = ContactPair(FacetSet.of(basis, m.boundaries["upper_bottom"]),
                       FacetSet.of(basis, m.boundaries["lower_top"]), eps, mu=mu)
    n = K.shape[0]
    u, _ = solve_contact(K, f, np.r_[bottom, drag], np.zeros(n), [pair])
    pair.set_reference(u)
    u[drag] += slide_um * 1e-3
    u, rep = solve_contact(K, f, np.r_[bottom, drag], u, [pair])
    fc, _, state = pair.assemble(u, n)
    reaction = float(np.sum((K @ u - f - fc)[drag]))
    slip = np.abs(state.slip[state.active])
    return [Check("friction", "tangential reaction of the dragged face (N/mm)", reaction, mu * p * W, 0.5),
            Check("friction", "smallest interface slip / regularisation", float(slip.min() / pair.delta),
                  float(slide_um * 1e-3 / pair.delta), 100.0 * (1.0 - 10.0 * pair.delta / (slide_um * 1e-3)))]
