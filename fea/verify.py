"""Verification problems with closed-form answers (``swg verify``).

Each function solves one problem and returns a list of checks: name, computed value, closed
form, error in per cent and the tolerance it must meet.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from skfem import Basis, ElementTriP2, ElementVector, FacetBasis, asm, condense, solve

from .elasticity import pressure, stiffness, stress_at_points
from .material import Material
from .shapes import mesh, polar_stress, quarter_annulus, stacked_blocks


@dataclass
class Check:
    problem: str
    quantity: str
    computed: float
    closed_form: float
    tolerance_percent: float

    @property
    def error_percent(self) -> float:
        return 100.0 * (self.computed - self.closed_form) / abs(self.closed_form)

    @property
    def passed(self) -> bool:
        return abs(self.error_percent) <= self.tolerance_percent

    def to_json(self) -> dict:
        d = asdict(self)
        d["error_percent"] = round(self.error_percent, 4)
        d["passed"] = self.passed
        return d


def lame(a: float = 10.0, b: float = 20.0, p: float = 100.0, size: float = 0.5,
         material: Material = Material(210_000.0, 0.3)) -> list[Check]:
    """Thick ring under internal pressure p (MPa), plane strain, quarter model with symmetry.

    Closed form: sigma_rr = A - B/r^2, sigma_tt = A + B/r^2, A = p a^2/(b^2 - a^2), B = A b^2.
    Checked: the largest hoop and radial stress errors over all quadrature points, relative to
    the peak hoop stress sigma_tt(a); tolerance 0.5 %.
    """
    gm = mesh(quarter_annulus(a, b, size), ("ring",))
    m = gm.mesh
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e)
    lam, mu = material.lame("strain")
    K = asm(stiffness, basis, lam=lam, mu=mu)
    fb = FacetBasis(m, e, facets=m.boundaries["inner"])
    f = asm(pressure, fb, p=p)
    # symmetry: u_x = 0 on x = 0, u_y = 0 on y = 0
    D = np.concatenate([basis.get_dofs(m.boundaries["x0"]).nodal["u^1"],
                        basis.get_dofs(m.boundaries["x0"]).facet["u^1"],
                        basis.get_dofs(m.boundaries["y0"]).nodal["u^2"],
                        basis.get_dofs(m.boundaries["y0"]).facet["u^2"]])
    u = solve(*condense(K, f, D=D))
    s = stress_at_points(basis, u, lam, mu)
    r, srr, stt = polar_stress(basis.global_coordinates().value, s)
    A = p * a**2 / (b**2 - a**2)
    B = A * b**2
    ref_tt, ref_rr = A + B / r**2, A - B / r**2
    peak = A + B / a**2
    i = np.unravel_index(np.argmax(np.abs(stt - ref_tt)), stt.shape)
    j = np.unravel_index(np.argmax(np.abs(srr - ref_rr)), srr.shape)
    return [
        Check("lame", "hoop stress, worst quadrature point (MPa)", float(stt[i]), float(ref_tt[i]),
              0.5 * peak / abs(ref_tt[i])),
        Check("lame", "radial stress, worst quadrature point (MPa)", float(srr[j]), float(ref_rr[j]),
              0.5 * peak / max(abs(ref_rr[j]), 1e-12)),
        Check("lame", "peak hoop stress at r = a (MPa)", float(stt[np.unravel_index(np.argmin(r), r.shape)]),
              float(A + B / np.min(r) ** 2), 0.5),
    ]


def _dofs(basis, facets, component: str) -> np.ndarray:
    d = basis.get_dofs(facets)
    return np.concatenate([d.nodal[component], d.facet[component]])


def patch(p: float = 10.0, eps: float = 1e5, upper: Material = Material(210_000.0, 0.3),
          lower: Material = Material(70_000.0, 0.33)) -> list[Check]:
    """Contact patch test: two blocks (steel on aluminium), non-matching meshes, uniform pressure.

    Closed form: sigma_yy = -p everywhere, so the contact pressure is p on every slave facet.
    Frictionless, plane strain, u_x = 0 on the left edges (symmetry), u_y = 0 under the lower
    block. Checked: the largest deviation of the facet-averaged pressure from p; 0.5 %.

    The penalty (1e5 MPa/mm, about E h / 0.7 of the slave facets) is moderate and the augmented-
    Lagrangian updates remove the penetration: with 1e7 MPa/mm the Gauss-point gaps over-
    constrain the non-matching interface and the facet pressures scatter by 1.5 % (measured).
    """
    from .contact import ContactPair, FacetSet, facet_pressure
    from .solver import solve_contact

    gm = mesh(stacked_blocks(2.0, 1.0, 1.0, 0.13, 0.21), ("lower", "upper"))
    m = gm.mesh
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e)
    bodies = {"lower": lower, "upper": upper}
    K = None
    for name, mat in bodies.items():
        lam, mu = mat.lame("strain")
        b = Basis(m, e, elements=m.subdomains[name])
        Kb = asm(stiffness, b, lam=lam, mu=mu)
        K = Kb if K is None else K + Kb
    f = asm(pressure, FacetBasis(m, e, facets=m.boundaries["upper_top"]), p=p)
    fixed = np.concatenate([_dofs(basis, m.boundaries["lower_left"], "u^1"),
                            _dofs(basis, m.boundaries["upper_left"], "u^1"),
                            _dofs(basis, m.boundaries["lower_bottom"], "u^2")])
    slave = FacetSet.of(basis, m.boundaries["upper_bottom"])
    master = FacetSet.of(basis, m.boundaries["lower_top"])
    pair = ContactPair(slave, master, eps)
    u, rep = solve_contact(K, f, fixed, np.zeros(K.shape[0]), [pair])
    state = rep.states[0]
    pf = facet_pressure(state)
    worst = pf[np.argmax(np.abs(pf - p))]
    total = float((state["pressure"] * state["weight"]).sum())
    return [Check("patch", "facet pressure, worst slave facet (MPa)", float(worst), p, 0.5),
            Check("patch", "resultant contact force (N/mm)", total, p * 2.0, 0.5)]
