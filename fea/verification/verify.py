"""Verification problems with closed-form answers (``swg verify``).

Each function solves one problem and returns a list of checks: name, computed value, closed
form, error in per cent and the tolerance it must meet.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np
from skfem import Basis, ElementTriP2, ElementVector, FacetBasis, asm, condense, solve

from ..core.elasticity import pressure, stiffness, stress_at_points
from ..core.material import Material
from .shapes import cylinder_on_block, mesh, polar_stress, quarter_annulus, stacked_blocks

if TYPE_CHECKING:
    from ..core.contact_state import ContactState


@dataclass
class Check:
    """One verified quantity; the error is relative to ``scale`` (default: the closed form)."""

    problem: str
    quantity: str
    computed: float
    closed_form: float
    tolerance_percent: float
    scale: float | None = None

    @property
    def error_percent(self) -> float:
        ref = abs(self.closed_form) if self.scale is None else self.scale
        return 100.0 * (self.computed - self.closed_form) / ref

    @property
    def passed(self) -> bool:
        return abs(self.error_percent) <= self.tolerance_percent

    def to_json(self) -> dict:
        d = asdict(self)
        d["error_percent"] = round(self.error_percent, 4)
        d["passed"] = bool(self.passed)
        return {k: (float(v) if isinstance(v, np.floating) else v) for k, v in d.items()}


def _one_body(build, body: str, material: Material, plane: str = "strain"):
    """Mesh one body and assemble its small-strain stiffness: (mesh, vector P2 basis, K, lam, mu)."""
    m = mesh(build, (body,)).mesh
    basis = Basis(m, ElementVector(ElementTriP2()))
    lam, mu = material.lame(plane)
    return m, basis, asm(stiffness, basis, lam=lam, mu=mu), lam, mu


def lame(a: float = 10.0, b: float = 20.0, p: float = 100.0, size: float = 0.5,
         material: Material = Material(210_000.0, 0.3)) -> list[Check]:
    """Thick ring under internal pressure p (MPa), plane strain, quarter model with symmetry.

    Closed form: sigma_rr = A - B/r^2, sigma_tt = A + B/r^2, A = p a^2/(b^2 - a^2), B = A b^2.
    Checked: the largest hoop and radial stress errors over all quadrature points, relative to
    the peak hoop stress sigma_tt(a) (the radial stress vanishes at r = b, so a pointwise
    relative error means nothing there); tolerance 0.5 %.
    """
    m, basis, K, lam, mu = _one_body(quarter_annulus(a, b, size), "ring", material)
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


def _dofs(basis, facets, component: str) -> np.ndarray:
    d = basis.get_dofs(facets)
    return np.concatenate([d.nodal[component], d.facet[component]])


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
    from ..core.contact_pair import ContactPair
    from ..core.contact_state import facet_pressure
    from ..core.facets import FacetSet
    from ..core.solver import solve_contact

    gm = mesh(stacked_blocks(2.0, 1.0, 1.0, 0.13, 0.21), ("lower", "upper"))
    m = gm.mesh
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e)
    K = _two_body_stiffness(m, e, {"lower": lower, "upper": upper})
    f = asm(pressure, FacetBasis(m, e, facets=m.boundaries["upper_top"]), p=p)
    fixed = np.concatenate([_dofs(basis, m.boundaries["lower_left"], "u^1"),
                            _dofs(basis, m.boundaries["upper_left"], "u^1"),
                            _dofs(basis, m.boundaries["lower_bottom"], "u^2")])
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
    from ..core.contact_pair import ContactPair
    from ..core.facets import FacetSet
    from ..core.solver import solve_contact

    W = 2.0
    gm = mesh(stacked_blocks(W, 1.0, 1.0, 0.13, 0.21), ("lower", "upper"))
    m = gm.mesh
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e)
    steel = Material(210_000.0, 0.3)
    K = _two_body_stiffness(m, e, {"lower": steel, "upper": steel})
    f = asm(pressure, FacetBasis(m, e, facets=m.boundaries["upper_top"]), p=p)
    drag = _dofs(basis, m.boundaries["upper_top"], "u^1")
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


def _two_body_stiffness(m, e, materials: dict[str, Material], plane: str = "strain"):
    K = None
    for name, mat in materials.items():
        lam, mu = mat.lame(plane)
        Kb = asm(stiffness, Basis(m, e, elements=m.subdomains[name]), lam=lam, mu=mu)
        K = Kb if K is None else K + Kb
    return K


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

    mesh: object
    basis: Basis
    K: object
    top: np.ndarray
    fixed: np.ndarray

    def pair(self, eps: float, search_mm: float, weighting: str = "point"):
        """The contact of the cylinder's arc (slave) on the block's top (master)."""
        from ..core.contact_pair import ContactPair
        from ..core.facets import FacetSet

        b = self.mesh.boundaries
        return ContactPair(FacetSet.of(self.basis, b["cyl_arc"]), FacetSet.of(self.basis, b["block_top"]), eps,
                           search_mm=search_mm, weighting=weighting)


def cylinder_on_block_system(R: float, W: float, H: float, cyl: Material, block: Material, h_contact: float,
                             zone: float, h_far: float) -> CylinderOnBlock:
    """Mesh and linear system of the quarter model (sizes in mm: radius R, block W x H, elements
    h_contact within ``zone`` of the contact, h_far elsewhere)."""
    m = mesh(cylinder_on_block(R, W, H, h_contact, zone, h_far), ("cylinder", "block")).mesh
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e)
    K = _two_body_stiffness(m, e, {"cylinder": cyl, "block": block})
    top = _dofs(basis, m.boundaries["cyl_top"], "u^2")
    fixed = np.concatenate([_dofs(basis, m.boundaries["cyl_axis"], "u^1"), _dofs(basis, m.boundaries["block_axis"], "u^1"),
                            _dofs(basis, m.boundaries["block_bottom"], "u^2"), top])
    return CylinderOnBlock(m, basis, K, top, fixed)


def _cylinder_on_block(R: float, W: float, H: float, cyl: Material, block: Material, eps: float,
                       h_contact: float, zone: float, h_far: float, delta: float, steps: int = 1,
                       progress=None, penetration_tol_mm: float = 1e-5):
    """Quarter model of a cylinder pushed by ``delta`` onto a block: (line load P, contact state)."""
    from ..core.solver import solve_contact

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
    from ..core.contact_state import facet_pressure

    p0_h = np.sqrt(P * Es / (np.pi * R)) if p0_ref is None else p0_ref
    b_h = np.sqrt(4 * P * R / (np.pi * Es))
    p0, b = hertz_fit(state)
    return [Check(problem, "peak facet-averaged pressure (MPa)", float(facet_pressure(state).max()), float(p0_h), tol_p0),
            Check(problem, "peak Gauss-point pressure (MPa)", float(state.pressure.max()), float(p0_h), tol_p0),
            Check(problem, "peak pressure p0, Hertz fit (MPa)", p0, float(p0_h), tol_p0),
            Check(problem, "half-width b (mm)", b, float(b_h), tol_b)]


def hertz(R: float = 10.0, delta: float = 6e-3, eps: float = 1e7, steel: Material = Material(210_000.0, 0.3),
          h_contact: float = 0.006, progress=None) -> list[Check]:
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


def roller(eps: float = 1e6, progress=None) -> list[Check]:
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




def ring_mounting(r_m: float = 21.024, s: float = 0.43, w: float = 0.268, size: float = 0.1,
                  eps: float = 1e6, material: Material = Material(206_000.0, 0.3), steps: int = 5,
                  progress=None) -> tuple[list[Check], dict]:
    """A plain ring (the paper's FS rim, no teeth) pushed onto the rigid elliptical generator.

    Frictionless unilateral contact, plane strain, mounted in ``steps`` growing inextensible
    ellipses. The ring's rotation and sideways shift are held by u_x = 0 at its two nodes on
    the Y axis, which symmetry leaves unloaded. Checks: the contact forces balance (resultant
    against the total contact force), the two holding nodes carry no load, the inner surface
    sits on the contour at the major axis; the ring must lift off near the minor axis (reported
    with the lift-off angle).
    """
    from ..core.contact_rigid import RigidContact
    from ..core.facets import FacetSet
    from ..core.solver import solve_contact
    from ..gear.wave_generator import WaveGenerator
    from .shapes import annulus

    r_in, r_out = r_m - s / 2, r_m + s / 2
    m, basis, K, _, _ = _one_body(annulus(r_in, r_out, size), "ring", material)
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
    x = st.points.reshape(-1, 2)
    p = st.pressure.ravel()
    ang = np.degrees(np.arctan2(np.abs(x[:, 0]), np.abs(x[:, 1])))  # 0 at the major axis
    lift = float(ang[p > 0].max())
    gap_minor = float(st.gap.ravel()[np.argmax(ang)] * 1e3)
    top = np.argmin(ang)
    minor = ang > ang.max() - 1.0  # Gauss points within 1 deg of the minor axis
    checks = [
        Check("mounting", "contact force resultant / total contact force", float(np.linalg.norm(resultant)) / total,
              0.0, 1e-6, 1.0),
        Check("mounting", "load on the holding nodes / total contact force", held / total, 0.0, 1e-6, 1.0),
        Check("mounting", "inner surface on the contour at the major axis: gap (um)", float(st.gap.ravel()[top] * 1e3),
              0.0, 0.01, 1.0),
        Check("mounting", "lift-off: contact pressure at the minor axis (MPa)", float(p[minor].max()), 0.0, 1e-9, 1.0),
    ]
    info = {"lift_off_angle_deg": 90.0 - lift, "contact_half_angle_deg": lift, "gap_at_minor_axis_um": gap_minor,
            "total_contact_force_n_per_mm": total, "max_penetration_um": rep.max_penetration_mm * 1e3}
    return checks, info


def torsion(a: float = 10.0, b: float = 20.0, theta: float = 1e-3, size: float = 0.5,
            material: Material = Material(210_000.0, 0.3)) -> list[Check]:
    """Annulus in torsion: the mean rotation of the inner rim driven by a Lagrange multiplier
    (the torque step's constraint), the outer rim held, plane strain.

    The multiplier spreads a uniform shear over the inner rim, so the closed form of a ring
    under a torque T holds: mean inner rotation theta = T / (4 pi mu) (1/a^2 - 1/b^2), that is
    T = 4 pi mu theta a^2 b^2 / (b^2 - a^2) per unit thickness. Tolerance 0.1 %.
    """
    from ..core.constraints import mean_rotation, solve_bordered
    from ..core.linsolve import solve as lin_solve
    from .shapes import annulus

    m, basis, K, _, mu = _one_body(annulus(a, b, size), "ring", material)
    c = mean_rotation(basis, m.boundaries["inner"])
    free = np.setdiff1d(np.arange(basis.N), basis.get_dofs(m.boundaries["outer"]).all())
    du, T = solve_bordered(lin_solve, K[free][:, free], np.zeros(len(free)), c[free], theta)
    exact = 4 * np.pi * mu * theta * a**2 * b**2 / (b**2 - a**2)
    return [Check("torsion", "reaction torque of the driven mean rotation (N mm/mm)", T, float(exact), 0.1),
            Check("torsion", "mean rotation reached (rad)", float(c[free] @ du), theta, 1e-9)]


def mounting(progress=None) -> list[Check]:
    """:func:`ring_mounting` with the paper's FS rim; its figures go to the progress stream."""
    checks, info = ring_mounting(progress=progress)
    if progress:
        progress("mounting: " + ", ".join(f"{k} {v:.4g}" for k, v in info.items()))
    return checks


PROBLEMS = {"lame": lame, "patch": patch, "friction": friction, "hertz": hertz, "roller": roller, "torsion": torsion,
            "mounting": mounting}


def _hertz_patch(R: float, W: float, H: float):
    """The quarter cylinder on block of :func:`fea.verification.shapes.cylinder_on_block` in the OCC kernel, for
    :func:`meshing.submodel.patch_mesh` (bodies ``cylinder`` and ``block``)."""
    def build(gmsh):
        occ = gmsh.model.occ
        quarter = occ.addRectangle(0.0, 0.0, 0.0, R, R)
        cyl, _ = occ.intersect([(2, occ.addDisk(0.0, R, 0.0, R, R))], [(2, quarter)])
        return {"cylinder": [cyl[0][1]], "block": [occ.addRectangle(0.0, -H, 0.0, W, H)]}

    return build


def submodel(R: float = 10.0, delta: float = 6e-3, eps: float = 1e7, steel: Material = Material(210_000.0, 0.3),
             h_global: float = 0.04, radii_b: tuple[float, float] = (4.0, 6.0), progress=None) -> list[Check]:
    """Submodel of the Hertz problem (:func:`hertz`) driven by a coarse global solution.

    The global quarter model has contact elements of ``h_global`` (b / 4, where :func:`hertz` uses
    b / 26); half-disks of radius ``radii_b`` times the Hertz half-width about the contact are cut
    from both bodies, meshed at b / 50 over the band, and driven at their cuts by the global
    displacement (symmetry u_x = 0 kept on x = 0). Closed form: p0 = sqrt(P E* / (pi R)) of the
    global model's line load P. Checked: each submodel's peak Gauss-point pressure, 0.5 %; the
    peak's move between the two cut radii, 0.2 %; the submodel's line load against the global
    one, 0.5 % (the cut passes the load on); and with a penalty as soft as the gear's light-load
    bands see, the peak against the Hertz p0 of the patch's own line load, 0.5 %
    (:data:`fea.gear.submodel.BAND_TOLERANCE`).
    """
    from meshing.submodel import Patch, PatchSizes, patch_mesh

    from ..core.contact_state import facet_pressure
    from ..core.solver import solve_contact
    from ..gear.submodel import PatchBody, PatchProblem, patch_start, probe_matrix, solve_patch

    b_est = 0.16
    W = H = 40 * b_est
    g = cylinder_on_block_system(R, W, H, steel, steel, h_global, 1.6 * b_est, 1.0)
    n = g.K.shape[0]
    pair = g.pair(eps, 1.6 * b_est)
    u = np.zeros(n)
    u[g.top] = -delta
    u, rep = solve_contact(g.K, np.zeros(n), g.fixed, u, [pair], progress=progress, penetration_tol_mm=1e-5)
    P = -2.0 * float((g.K @ u)[g.top].sum())
    Es = steel.contact_modulus(steel, "strain")
    p0 = float(np.sqrt(P * Es / (np.pi * R)))
    if progress:
        progress(f"submodel: global model {n} dofs, peak {rep.states[0].pressure.max():.2f} MPa (Hertz {p0:.2f})")
    b = float(np.sqrt(4 * P * R / (np.pi * Es)))
    lam, mu = steel.lame("strain")
    m = g.mesh

    def drive(body):
        els = m.subdomains[body]
        return lambda X: (probe_matrix(g.basis, X, els) @ u).reshape(2, -1)

    sizes = PatchSizes(band_size_um=1e3 * b / 50, band_reach_um=1e3 * 1.2 * b, cut_size_um=1e3 * h_global, grading=0.3)
    names = ("cylinder", "block")
    bodies = [PatchBody(body, lam, mu, "small_strain") for body in names]

    cut: dict[float, tuple] = {}  # k -> the patch mesh and its driven start (the soft-penalty solve reuses one)

    def patch(k: float, eps_patch: float, tol_um: float):
        if k not in cut:
            spots = np.c_[np.linspace(0.0, 1.2 * b, 25), np.zeros(25)]
            pm = patch_mesh(_hertz_patch(R, W, H), [Patch(body, np.zeros(2), k * b, spots) for body in names], sizes,
                            classify=lambda body, pts: f"{body}_axis" if np.all(np.abs(pts[:, 0]) < 1e-9) else None)
            cut[k] = pm, patch_start(pm, {body: drive(body) for body in names})
        pm, start = cut[k]
        problem = PatchProblem(pm.data, start, bodies,
                               "cylinder", "block", eps_patch, 1.6 * b_est, eps_start=eps_patch,
                               penetration_tol_um=tol_um, axis=tuple(f"{body}_axis" for body in names))
        return solve_patch(problem, progress=progress)

    checks, peaks = [], []
    for k in radii_b:
        res = patch(k, eps, 0.005)
        peaks.append(res.peak_mpa)
        if progress:
            progress(f"submodel, cut at {k:g} b: {res.dofs} dofs, peak {res.peak_mpa:.2f} MPa (Hertz {p0:.2f}), "
                     f"facet average {facet_pressure(res.state).max():.2f}, line load {2 * res.force_n_per_mm:.2f} "
                     f"(global {P:.2f}) N/mm, {res.seconds:.1f} s")
        checks += [Check("submodel", f"cut at {k:g} b: peak Gauss-point pressure (MPa)", res.peak_mpa, p0, 0.5),
                   Check("submodel", f"cut at {k:g} b: line load (N/mm)", 2 * res.force_n_per_mm, P, 0.5)]
    checks.append(Check("submodel", f"peak at a {radii_b[1]:g} b cut against a {radii_b[0]:g} b cut (MPa)",
                        peaks[1], peaks[0], 0.2))
    # The gear's light-load bands in the same numbers: a penalty compliance a fifth of the elastic
    # one (E* / (eps b) = 0.2) and an absolute gap tolerance above the band's deformation
    # (1.5 p0 b / E*), so the penalty alone meets it. The band tolerance must still return Hertz:
    # p0 of the patch's own line load (the drive is not the point here).
    deformation_um = 1e3 * p0 * b / Es
    res = patch(radii_b[0], Es / (0.2 * b), 1.5 * deformation_um)
    own = float(np.sqrt(2 * res.force_n_per_mm * Es / (np.pi * R)))
    if progress:
        progress(f"submodel, soft penalty: peak {res.peak_mpa:.2f} MPa (Hertz {own:.2f}), "
                 f"penetration {res.max_penetration_um:.2g} um")
    checks.append(Check("submodel", "penalty compliance 0.2 of the elastic: peak Gauss-point pressure (MPa)",
                        res.peak_mpa, own, 0.5))
    return checks


PROBLEMS["submodel"] = submodel
