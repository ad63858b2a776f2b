"""Study: the flexspline (with its teeth) mounted on the rigid wave generator.

Mounts the FS of the paper's conjugate design (quick mesh) on the inextensible elliptical
generator with small-strain and with total Lagrangian (St Venant-Kirchhoff) kinematics, and
measures (1) how far apart the two place the flank nodes of the teeth near the major axis and
(2) how far each is from the rigid-tooth kinematic placement the synthesis assumes
(M01: rotation phi1 + mu about the deformed neutral point). Figures go to docs/studies/mounting.md.

Run: `.venv/bin/python benchmarks/study_mounting.py [--steps 3] [--preset quick]`
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from skfem import Basis, ElementTriP2, ElementVector, asm

from cases.case import load_case
from fea.core.contact import RigidContact
from fea.core.elasticity import LinearBulk, SVKBulk, stiffness
from fea.core.facets import FacetSet
from fea.core.material import STEEL
from fea.core.solver import solve_contact
from fea.gear.mounting import guess
from fea.gear.wave_generator import WaveGenerator
from meshing.io import extract, to_skfem
from meshing.pipeline import mesh_design
from synthesis.pipeline import synthesize

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--preset", default="quick")
    ap.add_argument("--eps", type=float, default=1e5)
    ap.add_argument("--guess", action="store_true", help="start from the kinematic field in one step")
    args = ap.parse_args()
    import gmsh

    case = load_case(ROOT / "cases" / "paper.toml")
    inp = case.synthesis
    inp.designs = ("conjugate",)
    res = synthesize(inp)
    design, analysis = res.designs["conjugate"], res.analyses["conjugate"]
    gear = inp.gear
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    t = time.perf_counter()
    mres = mesh_design(gmsh, design, analysis, case.mesh_preset(args.preset), args.preset)
    gmsh.finalize()
    gm = to_skfem(mres.data)
    m = gm.mesh
    print(f"mesh {args.preset}: {mres.summary['elements']} elements ({time.perf_counter() - t:.1f} s)")
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e)
    fs = Basis(m, e, elements=m.subdomains["fs_body"])
    lam, mu = STEEL.lame("strain")
    n = basis.N
    # FS dofs only: everything touching a CS element is held
    fs_dofs = np.unique(fs.element_dofs)
    cs_dofs = np.setdiff1d(np.arange(n), fs_dofs)
    # rotation and sideways shift: u_x = 0 at the inner-rim vertices nearest the +-Y axis
    rim = np.unique(m.facets[:, m.boundaries["fs_inner_rim"]])
    top = rim[np.argmin(np.abs(np.arctan2(m.p[0, rim], m.p[1, rim])))]
    bot = rim[np.argmin(np.abs(np.arctan2(m.p[0, rim], -m.p[1, rim])))]
    fixed = np.r_[cs_dofs, basis.nodal_dofs[0, [top, bot]]]
    slave = FacetSet.of(basis, m.boundaries["fs_inner_rim"])
    wg = WaveGenerator.inextensible(gear.r_m, gear.w0 * gear.m, gear.rim_thickness / 2)
    K = asm(stiffness, fs, lam=lam, mu=mu)
    results = {}
    for name, bulk in (("small strain", LinearBulk(K)), ("total Lagrangian", SVKBulk([(fs, lam, mu)]))):
        t = time.perf_counter()
        u = guess(basis, fs_dofs, gear.kinematics) if args.guess else np.zeros(n)
        u[fixed] = 0.0
        contact = None
        steps = 1 if args.guess else args.steps
        for k in range(1, steps + 1):
            wk = WaveGenerator.inextensible(gear.r_m, gear.w0 * gear.m * k / steps, gear.rim_thickness / 2)
            lam_prev = None if contact is None else contact.lam
            contact = RigidContact(slave, wk.distance, args.eps)
            if lam_prev is not None:
                contact.lam = lam_prev
            u, rep = solve_contact(bulk, np.zeros(n), fixed, u, [contact], max_iter=60)
            print(f"  {name}: step {k}/{steps}, {rep.newton_iterations} Newton iterations, "
                  f"penetration {rep.max_penetration_mm * 1e3:.2e} um")
        results[name] = u
        print(f"{name}: {time.perf_counter() - t:.1f} s")
    # flank nodes of the FS teeth within 60 deg of either major axis
    X = basis.doflocs
    pts, owner = [], []
    for i in range(gear.z_f):
        ang = np.degrees(2 * np.pi * i / gear.z_f) % 180.0
        if min(ang, 180.0 - ang) > 60.0:
            continue
        for side in ("right", "left"):
            f = m.boundaries[f"fs_t{i:03d}_{side}"]
            nodes = np.unique(np.r_[basis.nodal_dofs[0, np.unique(m.facets[:, f])], basis.facet_dofs[0, f]])
            pts.append(nodes)
            owner.append(np.full(len(nodes), i))
    d0 = np.concatenate(pts)
    owner = np.concatenate(owner)
    d1 = d0 + 1  # y dofs are interleaved after x for both nodal and facet dofs

    def placed(u):
        return np.stack([X[0, d0] + u[d0], X[1, d1] + u[d1]], axis=1)

    xs, xt = placed(results["small strain"]), placed(results["total Lagrangian"])
    diff = np.linalg.norm(xs - xt, axis=1) * 1e3
    print(f"flank nodes of {len(np.unique(owner))} teeth: |TL - small strain| max {diff.max():.3f} um, "
          f"RMS {np.sqrt(np.mean(diff ** 2)):.3f} um")
    # rigid-tooth kinematic placement of each tooth (frame S0 of the generator)
    kin = gear.kinematics
    phi1 = kin.phi1_from_phi(2 * np.pi * owner / gear.z_f)
    r, r1 = kin.radius(phi1, order=1)
    mu_ = np.arctan(-r1 / r)
    ang0 = 2 * np.pi * owner / gear.z_f
    # undeformed point in the tooth frame S1: rotate back by the tooth's angle, shift by r_m
    c0, s0 = np.cos(ang0), np.sin(ang0)
    P = np.stack([X[0, d0], X[1, d1]], axis=1)
    p1 = np.stack([c0 * P[:, 0] - s0 * P[:, 1], s0 * P[:, 0] + c0 * P[:, 1] - gear.r_m], axis=1)
    c1, s1 = np.cos(phi1 + mu_), np.sin(phi1 + mu_)
    xk = np.stack([c1 * p1[:, 0] + s1 * p1[:, 1] + r * np.sin(phi1), -s1 * p1[:, 0] + c1 * p1[:, 1] + r * np.cos(phi1)], axis=1)
    for name, x in (("small strain", xs), ("total Lagrangian", xt)):
        dk = np.linalg.norm(x - xk, axis=1) * 1e3
        near = np.abs(np.degrees(ang0) % 180.0) < 5.0
        print(f"{name} vs rigid-tooth kinematics: max {dk.max():.2f} um, RMS {np.sqrt(np.mean(dk ** 2)):.2f} um, "
              f"within 5 deg of the major axis max {dk[near].max():.2f} um")


if __name__ == "__main__":
    main()
