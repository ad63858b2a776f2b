"""Verification problem of the mounting: a plain ring (the paper's FS rim, no teeth) pushed onto
the rigid elliptical wave generator (:class:`fea.gear.wave_generator.WaveGenerator`).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..core.contact_rigid import RigidContact
from ..core.facets import FacetSet
from ..core.material import Material
from ..core.solver import solve_contact
from ..gear.wave_generator import WaveGenerator
from .checks import Check, one_body
from .shapes import annulus


def ring_mounting(r_m: float = 21.024, s: float = 0.43, w: float = 0.268, size: float = 0.1,
                  eps: float = 1e6, material: Material = Material(206_000.0, 0.3), steps: int = 5,
                  progress: Callable[[str], None] | None = None) -> tuple[list[Check], dict[str, float]]:
    """A plain ring (the paper's FS rim, no teeth) pushed onto the rigid elliptical generator.

    Frictionless unilateral contact, plane strain, mounted in ``steps`` growing inextensible
    ellipses (mean radius ``r_m``, rim thickness ``s``, deflection ``w``, element ``size``, all
    mm). The ring's rotation and sideways shift are held by u_x = 0 at its two nodes on the Y
    axis, which symmetry leaves unloaded. Checks: the contact forces balance and the two holding
    nodes carry no load, both against the total contact force to within the l1 norm of Newton's
    final residual and the holding reactions (the most they can leave unbalanced); the inner
    surface sits on the contour at the major axis; the ring must lift off near the minor axis
    (reported with the lift-off angle in the returned figures).
    """
    r_in, r_out = r_m - s / 2, r_m + s / 2
    m, basis, K, _, _ = one_body(annulus(r_in, r_out, size), "ring", material)
    n = K.shape[0]
    nd = basis.nodal_dofs
    axis = np.nonzero((np.abs(m.p[0, :m.t.max() + 1]) < 1e-9) & (np.abs(np.abs(m.p[1, :m.t.max() + 1]) - r_in) < 1e-9))[0]
    fixed = nd[0, axis]
    slave = FacetSet.of(basis, m.boundaries["inner"])
    u = np.zeros(n)
    rep = None
    contact = None
    for k in range(1, steps + 1):
        wg = WaveGenerator.inextensible(r_m, w * k / steps, s / 2)
        lam_prev = contact.lam if contact is not None else None
        contact = RigidContact(slave, wg.distance, eps)
        if lam_prev is not None:
            contact.lam = lam_prev
        if progress:
            progress(f"mounting step {k}/{steps}: w = {w * k / steps * 1e3:.1f} um")
        u, rep = solve_contact(K, np.zeros(n), fixed, u, [contact], progress=progress)
    st = rep.states[0]
    f_c, _, _ = contact.assemble(u, n)
    total = float(np.sum(st.pressure * st.weight))
    resultant = np.array([f_c[nd[0]].sum() + f_c[basis.facet_dofs[0]].sum(),
                          f_c[nd[1]].sum() + f_c[basis.facet_dofs[1]].sum()])
    reaction = K @ u - f_c
    held = float(np.abs(reaction[fixed]).max())
    # the internal forces sum to zero (rigid translations), so the contact forces' resultant is
    # what Newton's residual and the holding reactions leave: at most their l1 norm
    unbalanced = float(np.abs(reaction).sum()) / total
    x = st.points.reshape(-1, 2)
    p = st.pressure.ravel()
    ang = np.degrees(np.arctan2(np.abs(x[:, 0]), np.abs(x[:, 1])))  # 0 at the major axis
    lift = float(ang[p > 0].max())
    gap_minor = float(st.gap.ravel()[np.argmax(ang)] * 1e3)
    top = np.argmin(ang)
    minor = ang > ang.max() - 1.0  # Gauss points within 1 deg of the minor axis
    checks = [
        Check("mounting", "contact force resultant / total contact force", float(np.linalg.norm(resultant)) / total,
              0.0, 100.0 * unbalanced, 1.0),
        Check("mounting", "load on the holding nodes / total contact force", held / total, 0.0, 100.0 * unbalanced,
              1.0),
        Check("mounting", "inner surface on the contour at the major axis: gap (um)", float(st.gap.ravel()[top] * 1e3),
              0.0, 0.01, 1.0),
        Check("mounting", "lift-off: contact pressure at the minor axis (MPa)", float(p[minor].max()), 0.0, 1e-9, 1.0),
    ]
    info = {"lift_off_angle_deg": 90.0 - lift, "contact_half_angle_deg": lift, "gap_at_minor_axis_um": gap_minor,
            "total_contact_force_n_per_mm": total, "max_penetration_um": rep.max_penetration_mm * 1e3}
    return checks, info


def mounting(progress: Callable[[str], None] | None = None) -> list[Check]:
    """:func:`ring_mounting` with the paper's FS rim; its figures go to the progress stream."""
    checks, info = ring_mounting(progress=progress)
    if progress:
        progress("mounting: " + ", ".join(f"{k} {v:.4g}" for k, v in info.items()))
    return checks
