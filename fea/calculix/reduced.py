"""A reduced gear model that swg and CalculiX solve identically: the opt-in cross-check.

A sector of both rings around the generator's major axis (+Y), cut radially through the middle
of tooth spaces, with the flexspline already in its rigid-tooth mounted position
(:func:`fea.gear.mounting.kinematic_displacement`, within 0.3 um of the total Lagrangian mounting)
taken as its stress-free reference. Loading: the CS outer rim is held, the FS inner rim turns
rigidly by ``theta`` about the origin (prescribed displacements of all its nodes), the cut edges
are free. Linear elastic, small strain, plane strain per unit thickness, frictionless, pure
penalty contact (ccx has no augmented-Lagrangian updates for face-to-face penalty contact, so
swg runs without them): FS flanks and tips of the sector's teeth as slaves, CS flanks, tips and
roots as masters. Compared: the reaction torque on the FS rim and the peak contact pressure.
"""

from __future__ import annotations

import os
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from meshing.io import MeshData

from ..core.material import STEEL, Material
from ..gear.mounting import kinematic_displacement


@dataclass
class Reduced:
    """The sector mesh in its mounted reference and the names of its boundary groups."""

    data: MeshData
    slave: list[str]   # FS flank and tip groups
    master: list[str]  # CS flank, tip and root groups

    def lines(self, names: list[str]) -> np.ndarray:
        return np.vstack([self.data.group(n) for n in names])

    def nodes(self, name: str) -> np.ndarray:
        return np.unique(self.data.group(name))

    def rotation(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        """FS inner-rim nodes and their displacements (mm) for the rim's rigid rotation."""
        n = self.nodes("fs_inner_rim")
        return n, rotation_displacement(self.data.points[n], theta)


def rotation_displacement(X: np.ndarray, theta: float) -> np.ndarray:
    """Displacements (N, 2) mm of points X (N, 2) in a rigid rotation theta (rad, + counter-
    clockwise about +Z) about the origin; exact, not linearised (they differ by 1e-4 um here)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * X[:, 0] - s * X[:, 1], s * X[:, 0] + c * X[:, 1]], axis=1) - X


def _angle_deg(x: np.ndarray) -> np.ndarray:
    return np.degrees(np.arctan2(x[..., 0], x[..., 1]))  # from +Y towards +X, as the kinematics


def sector(data: MeshData, half_deg: tuple[float, float], centre_deg: float = 0.0) -> MeshData:
    """Sub-mesh of the triangles whose centroid lies within (FS, CS) half angles of the polar
    angle ``centre_deg`` (from +Y towards +X; 0 is the major axis).

    Nodes are renumbered; boundary lines of kept triangles keep their groups, and the new cut
    edges form the groups ``fs_cut`` and ``cs_cut``.
    """
    cen = data.points[data.triangles[:, :3]].mean(axis=1)
    off = (_angle_deg(cen) - centre_deg + 180.0) % 360.0 - 180.0
    keep = np.abs(off) <= np.where(data.body == 0, half_deg[0], half_deg[1])
    tri, body = data.triangles[keep], data.body[keep]
    used = np.unique(tri)
    new = np.full(len(data.points), -1, dtype=np.int64)
    new[used] = np.arange(len(used))
    # a boundary line survives when its mid node does: that node belongs to its one triangle only
    ok = new[data.lines[:, 2]] >= 0
    lines, groups = new[data.lines[ok]], data.line_group[ok]
    tri = new[tri]
    edges = np.concatenate([tri[:, [0, 1, 3]], tri[:, [1, 2, 4]], tri[:, [2, 0, 5]]])
    edge_body = np.tile(body, 3)
    mids, count = np.unique(edges[:, 2], return_counts=True)
    free = np.isin(edges[:, 2], mids[count == 1]) & ~np.isin(edges[:, 2], lines[:, 2])
    names = list(data.group_names) + ["fs_cut", "cs_cut"]
    cut_group = np.where(edge_body[free] == 0, len(names) - 2, len(names) - 1)
    return MeshData(data.points[used], tri, body, np.vstack([lines, edges[free]]),
                    np.concatenate([groups, cut_group]).astype(np.int32), names, list(data.body_names))


def build(data: MeshData, gear, teeth: int = 2, centre: int = 0) -> Reduced:
    """The reduced model: FS teeth centre-teeth..centre+teeth (0: about +Y, the major axis)
    and the CS teeth beside them.

    The FS is cut through the spaces at (teeth + 1/2) FS pitches from +Y, the CS through the
    spaces at (teeth + 1) CS pitches (CS tooth j sits at (j + 1/2) pitches, so the CS spaces
    that straddle the outermost FS teeth stay whole). FS nodes are moved to the mounted position.
    """
    half = (360.0 * (teeth + 0.5) / gear.z_f, 360.0 * (teeth + 1.0) / gear.z_c)
    sub = sector(data, half, centre_deg=360.0 * centre / gear.z_f)
    fs_nodes = np.unique(sub.triangles[sub.body == 0])
    pts = sub.points.copy()
    pts[fs_nodes] += kinematic_displacement(pts[fs_nodes], gear.kinematics)
    sub.points = pts
    fs_teeth = [i % gear.z_f for i in range(centre - teeth, centre + teeth + 1)]
    cs_teeth = [j % gear.z_c for j in range(centre - teeth - 2, centre + teeth + 2)]
    slave = [f"fs_t{i:03d}_{k}" for i in fs_teeth for k in ("right", "left", "tip")]
    master = [f"cs_t{j:03d}_{k}" for j in cs_teeth for k in ("right", "left", "tip", "root")]
    have = set(sub.group_names[g] for g in np.unique(sub.line_group))
    return Reduced(sub, [n for n in slave if n in have], [n for n in master if n in have])


@dataclass
class SectorSystem:
    """The sector's P2 plane-strain system: stiffness, the held dofs (FS rim, CS outer rim) and
    the FS rim's nodes, shared by :func:`solve_swg` and the load-path study."""

    mesh: object
    basis: object
    K: object
    rim_x: np.ndarray   # the FS rim's x dofs, per node
    rim_y: np.ndarray
    fixed: np.ndarray
    rim_points: np.ndarray  # (N, 2) mm

    def facets(self, names: list[str]) -> np.ndarray:
        return np.concatenate([self.mesh.boundaries[n] for n in names])

    def turned(self, theta: float) -> np.ndarray:
        """Displacements with the FS rim turned rigidly by theta (rad), zero elsewhere."""
        u = np.zeros(self.basis.N)
        u[self.rim_x], u[self.rim_y] = rotation_displacement(self.rim_points, theta).T
        return u


def sector_system(model: Reduced, material: Material = STEEL) -> SectorSystem:
    """Assemble the sector of ``model`` (plane strain, per unit thickness)."""
    from skfem import Basis, ElementTriP2, ElementVector, asm

    from meshing.io import to_skfem

    from ..core.elasticity import stiffness

    m = to_skfem(model.data)
    basis = Basis(m, ElementVector(ElementTriP2()))
    lam, mu = material.lame("strain")
    K = asm(stiffness, basis, lam=lam, mu=mu)
    rd = basis.get_dofs(m.boundaries["fs_inner_rim"])
    rx, ry = np.r_[rd.nodal["u^1"], rd.facet["u^1"]], np.r_[rd.nodal["u^2"], rd.facet["u^2"]]  # per node
    fixed = np.r_[rx, ry, basis.get_dofs(m.boundaries["cs_outer_rim"]).all()]
    return SectorSystem(m, basis, K, rx, ry, fixed, basis.doflocs[:, rx].T)


def solve_swg(model: Reduced, theta: float, eps: float, material: Material = STEEL,
              penetration_tol_mm: float = np.inf, weighting: str = "point", extrapolate: bool = False,
              friction: float = 0.0) -> dict:
    """swg's solution: reaction torque (N mm per mm of thickness), peak facet-averaged,
    Gauss-point and constraint-row pressures (MPa; the rows are the slave nodes with
    ``weighting="node"``, see :mod:`fea.core.contact_base`), the active slave facets and the largest
    penetration (mm); and the contact state, the pair and the skfem mesh.

    Pure penalty by default (as ccx); a finite ``penetration_tol_mm`` adds augmented-Lagrangian
    updates until the penetration is below it (the mesh convergence study). ``friction``: the
    Coulomb coefficient of the flanks, slip counted from the unloaded state (frictionless by
    default, as the mesh study)."""
    from ..core.contact_pair import ContactPair
    from ..core.contact_state import facet_pressure
    from ..core.facets import FacetSet
    from ..core.solver import solve_contact

    t0 = time.perf_counter()
    sy = sector_system(model, material)
    m, basis, K, rx, ry, fixed, X = sy.mesh, sy.basis, sy.K, sy.rim_x, sy.rim_y, sy.fixed, sy.rim_points
    u = sy.turned(theta)
    facets = sy.facets
    pair = ContactPair(FacetSet.of(basis, facets(model.slave)), FacetSet.of(basis, facets(model.master)), eps,
                       search_mm=0.03, weighting=weighting, mu=friction)
    if friction > 0:
        pair.set_reference(np.zeros(basis.N))  # slip from the unloaded teeth: one step of sliding
    # points at the edge of the contact zone switch on and off near a relative residual of 1e-8
    u, rep = solve_contact(K, np.zeros(basis.N), fixed, u, [pair], tol=1e-7, max_iter=60,
                           penetration_tol_mm=penetration_tol_mm, max_al=60, extrapolate=extrapolate)
    fc, _, st = pair.assemble(u, basis.N)
    R = K @ u - fc  # what the held dofs exert on the structure
    # the gap at the slave nodes themselves: comparable with ccx's nodal CPRESS (eps x overclosure)
    g_node = pair.master(u, pair.slave.positions(u))[0]
    return {"torque": float(np.sum(X[:, 0] * R[ry] - X[:, 1] * R[rx])),
            "rim_force": float(np.hypot(R[rx].sum(), R[ry].sum())),
            "peak_facet": float(facet_pressure(st).max()), "peak_gauss": float(st.pressure.max()),
            "peak_row": float(st.row_pressure.max()),
            "peak_nodal": float(eps * max(0.0, -np.min(g_node))),
            "active_facets": int(st.active.any(axis=1).sum()), "penetration": rep.max_penetration_mm,
            "newton": rep.newton_iterations, "seconds": time.perf_counter() - t0,
            "state": st, "pair": pair, "mesh": m}  # for post-processing (benchmarks/study_tolerance.py)


def deck(model: Reduced, theta: float, eps: float, material: Material = STEEL):
    """The same problem as a :class:`fea.calculix.inp.DeckSpec` (plane strain, thickness 1 mm)."""
    from .inp import Contact, DeckSpec, Step

    d = model.data
    rim, disp = model.rotation(theta)
    return DeckSpec(
        d.points, d.triangles,
        {"FS": (np.nonzero(d.body == 0)[0], material), "CS": (np.nonzero(d.body == 1)[0], material)},
        surfaces={"FS_FLANKS": model.lines(model.slave), "CS_FLANKS": model.lines(model.master)},
        node_sets={"FS_RIM": rim, "CS_RIM": model.nodes("cs_outer_rim")},
        fixed={"CS_RIM": (1, 2)},
        contacts=[Contact("FS_FLANKS", "CS_FLANKS", eps)],
        steps=[Step(displacements=[(rim, disp)], increments=(0.25, 1.0, 1e-4, 0.5),
                    print_sets=("FS_RIM",))],
        heading=f"swg reduced gear model, FS rim rotation {theta:.6g} rad, penalty {eps:.6g} MPa/mm")


def solve_ccx(model: Reduced, theta: float, eps: float, workdir: str | Path, ccx: str = "ccx") -> dict:
    """Write the deck, run ccx in ``workdir`` and read its answer: torque and rim_force as
    :func:`solve_swg`; peak_ip (its integration points), peak_nodal (CPRESS, eps x nodal
    overclosure), peak_nodal_facet, the CF resultant and moment of the pair, and the run time."""
    from .inp import write_inp
    from .readers import read_dat, read_frd

    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    write_inp(workdir / "reduced.inp", deck(model, theta, eps))
    t0 = time.perf_counter()
    # one thread: the machine is shared, and the answer must not depend on the thread count
    run = subprocess.run([ccx, "-i", "reduced"], cwd=workdir, capture_output=True, text=True,
                         env=dict(os.environ, OMP_NUM_THREADS="1"))
    seconds = time.perf_counter() - t0
    (workdir / "ccx.log").write_text(run.stdout + run.stderr)
    if run.returncode != 0 or "Job finished" not in run.stdout:
        raise RuntimeError(f"ccx failed (exit {run.returncode}); see {workdir / 'ccx.log'}")
    dat = read_dat(workdir / "reduced.dat")
    rf = dat["RF FS_RIM"]
    X = model.data.points[rf[:, 0].astype(int) - 1]
    cf = dat["CF FS_FLANKS"]
    ids, cont = read_frd(workdir / "reduced.frd")
    p = np.zeros(len(model.data.points))
    p[ids - 1] = cont[:, 3]
    # ccx's nodal pressures with a P2 facet's weights (1/6, 1/6, 2/3): the closest ccx's output
    # comes to swg's facet average, which integrates the Gauss-point pressure instead
    lines = model.lines(model.slave)
    facet = (p[lines[:, 0]] + p[lines[:, 1]]) / 6.0 + 2.0 * p[lines[:, 2]] / 3.0
    return {"torque": float(np.sum(X[:, 0] * rf[:, 2] - X[:, 1] * rf[:, 1])),
            "rim_force": float(np.hypot(rf[:, 1].sum(), rf[:, 2].sum())),
            "peak_ip": float(dat["CSTR"][:, 2].max()), "peak_nodal": float(p.max()),
            "peak_nodal_facet": float(facet.max()), "contact_force": float(np.hypot(cf[0], cf[1])),
            "contact_moment": float(cf[5]), "seconds": seconds}
