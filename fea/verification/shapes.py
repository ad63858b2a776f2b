"""Small gmsh models for the verification problems (quarter annulus, blocks, roller).

Each builder creates its geometry and physical groups in the current gmsh model;
:func:`mesh_data` meshes it (6-node triangles, mid-side nodes on the curves) into the arrays the
gear meshes use (:class:`meshing.io.MeshData`), :func:`mesh` into the scikit-fem mesh of those
arrays with its boundaries and bodies.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

import numpy as np

from meshing.io import MeshData, extract, to_skfem

if TYPE_CHECKING:
    from skfem import MeshTri2


def mesh_data(build: Callable, bodies: tuple[str, ...], order: int = 2) -> MeshData:
    """Run ``build(gmsh)`` in a fresh gmsh session and mesh it; ``bodies`` names the 2D groups in
    the order of their body ids."""
    import gmsh

    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("verify")
        build(gmsh)
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.setOrder(order)
        data = extract(gmsh, bodies)
    finally:
        gmsh.finalize()
    return data


def mesh(build: Callable, bodies: tuple[str, ...], order: int = 2) -> MeshTri2:
    """The scikit-fem mesh of :func:`mesh_data`, with its ``boundaries`` and ``subdomains``."""
    return to_skfem(mesh_data(build, bodies, order))


def quarter_annulus(a: float, b: float, size: float) -> Callable:
    """Quarter ring a < r < b in x, y >= 0; groups ring, inner, outer, x0 (x = 0), y0 (y = 0)."""

    def build(gmsh):
        g = gmsh.model.geo
        o = g.addPoint(0, 0, 0)
        p = [g.addPoint(a, 0, 0), g.addPoint(b, 0, 0), g.addPoint(0, b, 0), g.addPoint(0, a, 0)]
        y0 = g.addLine(p[0], p[1])
        outer = g.addCircleArc(p[1], o, p[2])
        x0 = g.addLine(p[2], p[3])
        inner = g.addCircleArc(p[3], o, p[0])
        s = g.addPlaneSurface([g.addCurveLoop([y0, outer, x0, inner])])
        g.synchronize()
        gmsh.model.addPhysicalGroup(2, [s], name="ring")
        for name, c in (("inner", inner), ("outer", outer), ("x0", x0), ("y0", y0)):
            gmsh.model.addPhysicalGroup(1, [c], name=name)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)

    return build


def polar_stress(x: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(r, sigma_rr, sigma_tt) from Cartesian stresses s = (sxx, syy, sxy) at points x (2, ...)."""
    r = np.hypot(x[0], x[1])
    c, sn = x[0] / r, x[1] / r
    srr = s[0] * c**2 + s[1] * sn**2 + 2 * s[2] * c * sn
    stt = s[0] * sn**2 + s[1] * c**2 - 2 * s[2] * c * sn
    return r, srr, stt


def _rectangle(g, x0, y0, x1, y1, size):
    p = [g.addPoint(x0, y0, 0, size), g.addPoint(x1, y0, 0, size), g.addPoint(x1, y1, 0, size),
         g.addPoint(x0, y1, 0, size)]
    lines = [g.addLine(p[0], p[1]), g.addLine(p[1], p[2]), g.addLine(p[2], p[3]), g.addLine(p[3], p[0])]
    return g.addPlaneSurface([g.addCurveLoop(lines)]), lines  # bottom, right, top, left


def stacked_blocks(width: float, h_lower: float, h_upper: float, size_lower: float,
                   size_upper: float) -> Callable:
    """Two blocks touching along y = 0 with non-matching meshes (separate nodes).

    Groups: bodies ``lower``, ``upper``; lines ``{lower,upper}_{bottom,right,top,left}``.
    """

    def build(gmsh):
        g = gmsh.model.geo
        s1, l1 = _rectangle(g, 0.0, -h_lower, width, 0.0, size_lower)
        s2, l2 = _rectangle(g, 0.0, 0.0, width, h_upper, size_upper)
        g.synchronize()
        gmsh.model.addPhysicalGroup(2, [s1], name="lower")
        gmsh.model.addPhysicalGroup(2, [s2], name="upper")
        for body, lines in (("lower", l1), ("upper", l2)):
            for side, c in zip(("bottom", "right", "top", "left"), lines):
                gmsh.model.addPhysicalGroup(1, [c], name=f"{body}_{side}")

    return build


def cylinder_on_block(R: float, width: float, depth: float, h_contact: float, zone: float,
                      h_far: float, rate: float = 0.3) -> Callable:
    """Quarter cylinder (x >= 0, below its centre (0, R)) touching a block [0, W] x [-H, 0] at the
    origin, separate nodes. Elements of size ``h_contact`` within ``zone`` of the contact point,
    growing at ``rate`` to ``h_far``.

    Groups: bodies ``cylinder``, ``block``; lines ``cyl_arc``, ``cyl_top``, ``cyl_axis``,
    ``block_top``, ``block_bottom``, ``block_axis``, ``block_right``.
    """

    def build(gmsh):
        g = gmsh.model.geo
        c = g.addPoint(0, R, 0)
        a0, a1, a2 = g.addPoint(0, 0, 0), g.addPoint(R, R, 0), g.addPoint(0, R, 0)
        arc = g.addCircleArc(a0, c, a1)
        top = g.addLine(a1, a2)
        axis = g.addLine(a2, a0)
        s1 = g.addPlaneSurface([g.addCurveLoop([arc, top, axis])])
        b0, b1, b2, b3 = (g.addPoint(0, 0, 0), g.addPoint(0, -depth, 0), g.addPoint(width, -depth, 0),
                          g.addPoint(width, 0, 0))
        baxis, bottom, right, btop = g.addLine(b0, b1), g.addLine(b1, b2), g.addLine(b2, b3), g.addLine(b3, b0)
        s2 = g.addPlaneSurface([g.addCurveLoop([baxis, bottom, right, btop])])
        g.synchronize()
        pg = gmsh.model.addPhysicalGroup
        pg(2, [s1], name="cylinder")
        pg(2, [s2], name="block")
        for name, cv in (("cyl_arc", arc), ("cyl_top", top), ("cyl_axis", axis), ("block_top", btop),
                         ("block_bottom", bottom), ("block_axis", baxis), ("block_right", right)):
            pg(1, [cv], name=name)
        f = gmsh.model.mesh.field
        d2 = f.add("Distance")
        f.setNumbers(d2, "PointsList", [a0, b0])
        t2 = f.add("Threshold")
        f.setNumber(t2, "InField", d2)
        f.setNumber(t2, "SizeMin", h_contact)
        f.setNumber(t2, "SizeMax", h_far)
        f.setNumber(t2, "DistMin", zone)
        f.setNumber(t2, "DistMax", zone + (h_far - h_contact) / rate)
        f.setAsBackgroundMesh(t2)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeMax", h_far)

    return build


def annulus(r_in: float, r_out: float, size: float) -> Callable:
    """Full ring r_in < r < r_out, nodes at the four axis points; groups ring, inner, outer."""

    def build(gmsh):
        g = gmsh.model.geo
        o = g.addPoint(0, 0, 0)
        loops = []
        arcs = {}
        for name, r in (("outer", r_out), ("inner", r_in)):
            p = [g.addPoint(r * np.sin(k * np.pi / 2), r * np.cos(k * np.pi / 2), 0) for k in range(4)]
            arcs[name] = [g.addCircleArc(p[k], o, p[(k + 1) % 4]) for k in range(4)]
            loops.append(g.addCurveLoop(arcs[name]))
        s = g.addPlaneSurface(loops)
        g.synchronize()
        gmsh.model.addPhysicalGroup(2, [s], name="ring")
        for name, cs in arcs.items():
            gmsh.model.addPhysicalGroup(1, cs, name=name)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)

    return build
