"""Patches for submodels: each body cut by a disk around a loaded band, meshed finely.

A patch of one body is its exact geometry (the B-splines of the global mesh, or a verification
shape) intersected with a disk about the band's reference position (an OCC boolean, so the
flank inside the disk is the same curve, trimmed). Its boundary splits into the **cut** (on the
circle: driven by the global displacement) and the **surface** (the body's own boundary: free,
or in contact); a builder may name further groups (a symmetry axis).

Elements are ``band_size_um`` within ``band_reach_um`` of the band spots, growing at
``grading`` (size per unit distance) up to ``cut_size_um``, the global mesh's size at the cut.

Groups of a patch mesh, for a body group ``B`` of the builder: ``B`` (dimension 2), ``B_cut``,
``B_surface`` and any named by ``classify``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from synthesis.designs import Design

from .geometry import rotation, side_splines
from .io import MeshData, extract
from .model import _add_bspline, _Points


@dataclass(frozen=True)
class PatchSizes:
    """Element sizes (um) and grading of a patch mesh (the gear's defaults:
    fea.gear.submodel.SubmodelSettings)."""

    band_size_um: float
    band_reach_um: float
    cut_size_um: float
    grading: float


@dataclass
class Patch:
    """Where one body's patch lies: disk centre (mm, reference configuration), radius (mm) and
    the reference positions (k, 2) of the band spots that get the band size."""

    body: str
    centre: np.ndarray
    radius: float
    spots: np.ndarray


class PatchError(ValueError):
    """A patch that cannot be cut (the disk misses the body, or cuts it in more than one piece)."""


def _on_circle(pts: np.ndarray, centre: np.ndarray, radius: float) -> bool:
    return bool(np.all(np.abs(np.hypot(*(pts - centre).T) - radius) < 1e-6 * max(radius, 1e-3)))


def _curve_samples(gmsh, tag: int, n: int = 7) -> np.ndarray:
    lo, hi = gmsh.model.getParametrizationBounds(1, tag)
    t = np.linspace(lo[0], hi[0], n)
    return np.asarray(gmsh.model.getValue(1, tag, t.tolist())).reshape(-1, 3)[:, :2]


def patch_mesh(build: Callable, patches: list[Patch], sizes: PatchSizes,
               classify: Callable[[str, np.ndarray], str | None] | None = None, order: int = 2) -> MeshData:
    """Mesh the patches of the bodies ``build(gmsh)`` creates: their arrays, body ids in the order of
    ``patches``.

    Parameters
    ----------
    build : callable
        ``build(gmsh) -> {body group name: [OCC surface tags]}`` creates the bodies (or a chunk of
        each that contains its disk) in the current model, without synchronising groups.
    patches : list of Patch
        One per body to cut; each body's surfaces are intersected with its own disk (bodies may
        overlap in the reference configuration: they stay separate, with separate nodes).
    sizes : PatchSizes
    classify : callable, optional
        ``classify(body, points (n, 2)) -> group name or None`` for a non-cut boundary curve;
        None puts it in ``B_surface``.
    """
    import gmsh

    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("patch")
        occ = gmsh.model.occ
        bodies = build(gmsh)
        cut = {}
        for p in patches:
            disk = occ.addDisk(float(p.centre[0]), float(p.centre[1]), 0.0, p.radius, p.radius)
            out, _ = occ.intersect([(2, s) for s in bodies[p.body]], [(2, disk)])
            if len(out) != 1:
                raise PatchError(f"the {p.radius * 1e3:.1f} um disk at ({p.centre[0]:.4f}, {p.centre[1]:.4f}) mm "
                                 f"cuts {p.body} into {len(out)} pieces (one expected): choose a smaller radius")
            cut[p.body] = out[0][1]
        occ.synchronize()
        groups: dict[str, list[int]] = {}
        for p in patches:
            s = cut[p.body]
            gmsh.model.addPhysicalGroup(2, [s], name=p.body)
            for _, c in gmsh.model.getBoundary([(2, s)], oriented=False):
                pts = _curve_samples(gmsh, abs(c))
                name = f"{p.body}_cut" if _on_circle(pts, p.centre, p.radius) else None
                if name is None and classify is not None:
                    name = classify(p.body, pts)
                groups.setdefault(name or f"{p.body}_surface", []).append(abs(c))
        for name, curves in groups.items():
            gmsh.model.addPhysicalGroup(1, sorted(set(curves)), name=name)
        _size(gmsh, patches, sizes)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.setOrder(order)
        data = extract(gmsh, tuple(p.body for p in patches))
    finally:
        gmsh.finalize()
    return data


def _size(gmsh, patches: list[Patch], sizes: PatchSizes) -> None:
    spots = np.vstack([p.spots for p in patches])
    tree = cKDTree(spots)
    h, reach = sizes.band_size_um * 1e-3, sizes.band_reach_um * 1e-3
    coarse, rate = sizes.cut_size_um * 1e-3, sizes.grading

    def size(dim, tag, x, y, z, lc):
        d = tree.query((x, y))[0]
        return min(coarse, h + rate * max(0.0, d - reach))

    gmsh.model.mesh.setSizeCallback(size)
    for key in ("MeshSizeExtendFromBoundary", "MeshSizeFromPoints", "MeshSizeFromCurvature"):
        gmsh.option.setNumber(f"Mesh.{key}", 0)
    gmsh.option.setNumber("Mesh.MeshSizeMax", coarse)
    gmsh.option.setNumber("Mesh.MeshSizeMin", h)


def tooth_builder(design: Design, fs_tooth: int, cs_space: int, rim_depth_mm: float = 0.2) -> Callable:
    """A ``build`` for :func:`patch_mesh`: FS teeth ``fs_tooth`` -+ 1 and CS spaces ``cs_space``
    -+ 1 as in the global mesh (meshing.model), each chunk closed ``rim_depth_mm`` beyond its root
    circle by two radial lines and a chord. Body groups ``fs_body``, ``cs_body``."""
    gear = design.gear

    def chunk(occ, points, splines, body, z, i, close):
        order = (("right", splines.right), ("left", splines.left))
        if body == "cs":
            order = order[::-1]
        teeth = [i + 1, i, i - 1] if body == "fs" else [i - 1, i, i + 1]
        curves = []
        for k in teeth:
            R = rotation(2 * np.pi * (k % z) / z)
            for _, pieces in order:
                curves += [_add_bspline(occ, points, sp.transformed(R)) for sp in pieces]
        # the chain's end points (exact: the clamped splines' end control points)
        first = splines.right[0] if body == "fs" else splines.left[0]
        last = splines.left[-1] if body == "fs" else splines.right[-1]
        a = first.transformed(rotation(2 * np.pi * (teeth[0] % z) / z)).control[0]
        b = last.transformed(rotation(2 * np.pi * (teeth[-1] % z) / z)).control[-1]
        pa, pb = points.junction(a), points.junction(b)
        qa = occ.addPoint(*(a * (close / np.hypot(*a))), 0.0)
        qb = occ.addPoint(*(b * (close / np.hypot(*b))), 0.0)
        closing = [occ.addLine(pb, qb), occ.addLine(qb, qa), occ.addLine(qa, pa)]
        return occ.addPlaneSurface([occ.addCurveLoop(curves + closing)])

    def build(gmsh):
        occ = gmsh.model.occ
        points = _Points(occ)
        fs = chunk(occ, points, side_splines(design.fs), "fs", gear.z_f, fs_tooth, gear.r_ff - rim_depth_mm)
        cs = chunk(occ, points, side_splines(design.cs), "cs", gear.z_c, cs_space, gear.r_fc + rim_depth_mm)
        return {"fs_body": [fs], "cs_body": [cs]}

    return build
