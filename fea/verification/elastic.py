"""Verification problems of linear elasticity without contact: the thick ring under pressure
(Lame) and the annulus in torsion driven by the torque step's mean-rotation constraint.
"""

from __future__ import annotations

import numpy as np
from skfem import FacetBasis, asm, condense, solve

from ..core.constraints import mean_rotation, solve_bordered
from ..core.elasticity import pressure, stress_at_points
from ..core.linsolve import solve as lin_solve
from ..core.material import Material
from .checks import Check, one_body
from .shapes import annulus, polar_stress, quarter_annulus


def lame(a: float = 10.0, b: float = 20.0, p: float = 100.0, size: float = 0.5,
         material: Material = Material(210_000.0, 0.3)) -> list[Check]:
    """Thick ring under internal pressure p (MPa), plane strain, quarter model with symmetry.

    Closed form: sigma_rr = A - B/r^2, sigma_tt = A + B/r^2, A = p a^2/(b^2 - a^2), B = A b^2.
    Checked: the largest hoop and radial stress errors over all quadrature points, relative to
    the peak hoop stress sigma_tt(a) (the radial stress vanishes at r = b, so a pointwise
    relative error means nothing there); tolerance 0.5 %.
    """
    m, basis, K, lam, mu = one_body(quarter_annulus(a, b, size), "ring", material)
    fb = FacetBasis(m, basis.elem, facets=m.boundaries["inner"])
    f = asm(pressure, fb, p=p)
    # symmetry: u_x = 0 on x = 0, u_y = 0 on y = 0
    D = np.concatenate([basis.get_dofs(m.boundaries["x0"]).nodal["u^1"],
                        basis.get_dofs(m.boundaries["x0"]).facet["u^1"],
                        basis.get_dofs(m.boundaries["y0"]).nodal["u^2"],
                        basis.get_dofs(m.boundaries["y0"]).facet["u^2"]])
    u = solve(*condense(K, f, D=D))
    s = stress_at_points(basis, u, lam, mu)
    r, srr, stt = polar_stress(np.asarray(basis.global_coordinates()), s)
    A = p * a**2 / (b**2 - a**2)
    B = A * b**2
    ref_tt, ref_rr = A + B / r**2, A - B / r**2
    peak = A + B / a**2
    i = np.unravel_index(np.argmax(np.abs(stt - ref_tt)), stt.shape)
    j = np.unravel_index(np.argmax(np.abs(srr - ref_rr)), srr.shape)
    k = np.unravel_index(np.argmin(r), r.shape)
    return [
        Check("lame", "hoop stress, worst quadrature point (MPa)", float(stt[i]), float(ref_tt[i]), 0.5, peak),
        Check("lame", "radial stress, worst quadrature point (MPa)", float(srr[j]), float(ref_rr[j]), 0.5, peak),
        Check("lame", "hoop stress next to the bore (MPa)", float(stt[k]), float(A + B / r[k] ** 2), 0.5),
    ]


def torsion(a: float = 10.0, b: float = 20.0, theta: float = 1e-3, size: float = 0.5,
            material: Material = Material(210_000.0, 0.3)) -> list[Check]:
    """Annulus in torsion: the mean rotation of the inner rim driven by a Lagrange multiplier
    (the torque step's constraint), the outer rim held, plane strain.

    The multiplier spreads a uniform shear over the inner rim, so the closed form of a ring
    under a torque T holds: mean inner rotation theta = T / (4 pi mu) (1/a^2 - 1/b^2), that is
    T = 4 pi mu theta a^2 b^2 / (b^2 - a^2) per unit thickness. Tolerance 0.1 %.
    """
    m, basis, K, _, mu = one_body(annulus(a, b, size), "ring", material)
    c = mean_rotation(basis, m.boundaries["inner"])
    free = np.setdiff1d(np.arange(basis.N), basis.get_dofs(m.boundaries["outer"]).all())
    du, T = solve_bordered(lin_solve, K[free][:, free], np.zeros(len(free)), c[free], theta)
    exact = 4 * np.pi * mu * theta * a**2 * b**2 / (b**2 - a**2)
    return [Check("torsion", "reaction torque of the driven mean rotation (N mm/mm)", T, float(exact), 0.1),
            Check("torsion", "mean rotation reached (rad)", float(c[free] @ du), theta, 1e-9)]
