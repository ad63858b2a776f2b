"""Prototype of the gear model: mount the FS (total Lagrangian), then FS-CS contact under a
driven mean rotation of the FS inner rim; prints the reaction torque and contact figures.

A study for the FEA issue, not the `swg solve` command: plane strain per unit thickness,
frictionless, quick mesh, one design. Run:
`.venv/bin/python benchmarks/study_gear.py [--design conjugate] [--theta-urad 50]`
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from skfem import Basis, ElementTriP2, ElementVector

from cases.case import load_case
from fea.core.constraints import mean_rotation
from fea.core.contact import ContactPair, RigidContact, facet_pressure
from fea.core.elasticity import SVKBulk
from fea.core.facets import FacetSet
from fea.core.material import STEEL
from fea.core.solver import solve_contact
from fea.gear.mounting import guess
from fea.gear.wave_generator import WaveGenerator
from meshing.io import to_skfem
from meshing.pipeline import mesh_design
from synthesis.pipeline import synthesize

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--design", default="conjugate")
    ap.add_argument("--theta-urad", type=float, default=50.0)
    ap.add_argument("--eps", type=float, default=1e5, help="generator penalty (MPa/mm)")
    ap.add_argument("--eps-flank", type=float, default=1e6, help="FS-CS penalty (MPa/mm)")
    ap.add_argument("--tol", type=float, default=1e-7, help="relative residual (roundoff stalls near 3e-9)")
    args = ap.parse_args()
    import gmsh

    case = load_case(ROOT / "cases" / "paper.toml")
    inp = case.synthesis
    inp.designs = (args.design,)
    res = synthesize(inp)
    design, analysis = res.designs[args.design], res.analyses[args.design]
    gear = inp.gear
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    mres = mesh_design(gmsh, design, analysis, case.mesh_preset("quick"), "quick")
    gmsh.finalize()
    m = to_skfem(mres.data).mesh
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e)
    lam, mu = STEEL.lame("strain")
    parts = [(Basis(m, e, elements=m.subdomains[b]), lam, mu) for b in ("fs_body", "cs_body")]
    bulk = SVKBulk(parts)
    n = basis.N
    fs_dofs = np.unique(parts[0][0].element_dofs)
    cs_fixed = basis.get_dofs(m.boundaries["cs_outer_rim"]).all()
    wg = WaveGenerator.inextensible(gear.r_m, gear.w0 * gear.m, gear.rim_thickness / 2)
    rim = FacetSet.of(basis, m.boundaries["fs_inner_rim"])
    # 1) mount: FS only (CS held), FS rotation and shift held at two rim nodes
    t0 = time.perf_counter()
    rimv = np.unique(m.facets[:, m.boundaries["fs_inner_rim"]])
    top = rimv[np.argmin(np.abs(np.arctan2(m.p[0, rimv], m.p[1, rimv])))]
    bot = rimv[np.argmin(np.abs(np.arctan2(m.p[0, rimv], -m.p[1, rimv])))]
    cs_dofs = np.setdiff1d(np.arange(n), fs_dofs)
    wgc = RigidContact(rim, wg.distance, args.eps)
    u = guess(basis, fs_dofs, gear.kinematics)
    u[cs_dofs] = 0.0
    u[basis.nodal_dofs[0, [top, bot]]] = 0.0
    fs_bulk = SVKBulk(parts[:1])
    u, rep = solve_contact(fs_bulk, np.zeros(n), np.r_[cs_dofs, basis.nodal_dofs[0, [top, bot]]], u, [wgc],
                           max_iter=60)
    print(f"mounted: {rep.newton_iterations} iterations, {time.perf_counter() - t0:.1f} s")
    # 2) FS-CS contact on: FS flanks and tips of the teeth within 70 deg of a major axis
    def groups(body, kinds):
        out = []
        for i in range(gear.z_f if body == "fs" else gear.z_c):
            ang = np.degrees(2 * np.pi * i / (gear.z_f if body == "fs" else gear.z_c)) % 180.0
            if min(ang, 180.0 - ang) <= 70.0:
                out += [m.boundaries[f"{body}_t{i:03d}_{k}"] for k in kinds]
        return np.concatenate(out)

    pair = ContactPair(FacetSet.of(basis, groups("fs", ("right", "left", "tip"))),
                       FacetSet.of(basis, groups("cs", ("right", "left", "tip", "root"))), args.eps_flank,
                       search_mm=0.03)
    c = mean_rotation(basis, m.boundaries["fs_inner_rim"])
    theta0 = float(c @ u)
    t0 = time.perf_counter()
    u, rep = solve_contact(bulk, np.zeros(n), cs_fixed, u, [wgc, pair], max_iter=60, tol=args.tol,
                           constraint=(c, theta0 + args.theta_urad * 1e-6), progress=print)
    st = rep.states[1]
    pf = facet_pressure(st)
    active_facets = np.nonzero(st["active"].any(axis=1))[0]
    print(f"loaded: {rep.newton_iterations} iterations, {time.perf_counter() - t0:.1f} s; rotation "
          f"{args.theta_urad} urad -> torque {rep.reaction / 1e3:.3f} N m per mm of face width")
    print(f"peak facet pressure {pf.max():.1f} MPa, slave facets in contact {len(active_facets)}, "
          f"max penetration {rep.max_penetration_mm * 1e3:.4f} um")


if __name__ == "__main__":
    main()
