"""Mesh generation: size field from the planar analysis, second-order triangles, quality.

Engaging flanks (rigid-tooth clearance at their tooth's phi1 below ``engage_clearance_um``, from
the planar meshing analysis) get the flank element size to a depth ``refine_depth_um`` and a
linear grading to the coarse size over ``grading_um``; the other flanks get the far-flank size;
the FS body never exceeds s / rim_layers so its rim carries bending; fillets are resolved by
curvature. Elements are 6-node triangles with their mid-side nodes on the exact B-splines.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from synthesis.analysis import MeshingAnalysis
from synthesis.designs import Design

from .model import WORKING, MeshSettings, RingTopology, build_geometry


@dataclass
class GeneratedMesh:
    """What gmsh produced, plus the figures ``swg mesh --json`` reports."""

    nodes: int
    elements: int
    element_type: str
    min_quality: float
    seconds: float
    engaged: dict[str, list[tuple[int, str]]] = field(default_factory=dict)


def engaged_flanks(design: Design, analysis: MeshingAnalysis, clearance_um: float) -> list[tuple[int, str]]:
    """(tooth index, side) of every FS flank whose rigid clearance is below ``clearance_um``.

    CS tooth space i faces FS tooth i, so the same list marks the CS sides.
    """
    out = []
    for i, (cr, cl) in enumerate(zip(analysis.tooth_clearance_right_um, analysis.tooth_clearance_left_um)):
        if cr < clearance_um:
            out.append((i, "right"))
        if cl < clearance_um:
            out.append((i, "left"))
    return out


def _size_field(gmsh, design: Design, topo: RingTopology, settings: MeshSettings,
                engaged: list[tuple[int, str]]) -> None:
    f = gmsh.model.mesh.field
    um = 1e-3
    fine_curves = [topo.pieces[(body, i, side, n)] for body in ("fs", "cs") for i, side in engaged for n in WORKING]
    fields = []
    if fine_curves:
        dist = f.add("Distance")
        f.setNumbers(dist, "CurvesList", fine_curves)
        # samples per curve: a few per flank element on the longest working piece (~0.2 mm)
        f.setNumber(dist, "Sampling", int(np.ceil(0.25 / (0.5 * settings.flank_size_um * um))))
        thr = f.add("Threshold")
        f.setNumber(thr, "InField", dist)
        f.setNumber(thr, "SizeMin", settings.flank_size_um * um)
        f.setNumber(thr, "SizeMax", settings.coarse_size_um * um)
        f.setNumber(thr, "DistMin", settings.refine_depth_um * um)
        f.setNumber(thr, "DistMax", (settings.refine_depth_um + settings.grading_um) * um)
        fields.append(thr)
    # every other tooth boundary gets the far-flank size, graded the same way
    far = [t for (body, i, side, n), t in topo.pieces.items() if t not in set(fine_curves)]
    dist2 = f.add("Distance")
    f.setNumbers(dist2, "CurvesList", far)
    f.setNumber(dist2, "Sampling", 20)
    thr2 = f.add("Threshold")
    f.setNumber(thr2, "InField", dist2)
    f.setNumber(thr2, "SizeMin", settings.far_flank_size_um * um)
    f.setNumber(thr2, "SizeMax", settings.coarse_size_um * um)
    f.setNumber(thr2, "DistMin", 0.5 * settings.refine_depth_um * um)
    f.setNumber(thr2, "DistMax", settings.grading_um * um)
    fields.append(thr2)
    # the FS rim: at least rim_layers elements through its thickness
    rim = f.add("Constant")
    f.setNumber(rim, "VIn", design.gear.rim_thickness / settings.rim_layers)
    f.setNumber(rim, "VOut", settings.coarse_size_um * um)
    f.setNumbers(rim, "SurfacesList", [topo.surfaces["fs_body"]])
    fields.append(rim)
    mn = f.add("Min")
    f.setNumbers(mn, "FieldsList", fields)
    f.setAsBackgroundMesh(mn)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", settings.curvature_elements)
    gmsh.option.setNumber("Mesh.MeshSizeMax", settings.coarse_size_um * um)
    gmsh.option.setNumber("Mesh.LcIntegrationPrecision", 1e-3)


def generate(gmsh, design: Design, analysis: MeshingAnalysis, settings: MeshSettings,
             progress=None) -> tuple[RingTopology, GeneratedMesh]:
    """Build the geometry and mesh it in the current gmsh session."""
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    gmsh.model.add(design.name)
    say(f"{design.name}: geometry ({design.gear.z_f} + {design.gear.z_c} teeth as exact B-splines)")
    topo = build_geometry(gmsh, design, settings)
    engaged = engaged_flanks(design, analysis, settings.engage_clearance_um)
    _size_field(gmsh, design, topo, settings, engaged)
    gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay
    gmsh.option.setNumber("General.NumThreads", 2)
    gmsh.option.setNumber("Mesh.MaxNumThreads2D", 2)
    say(f"{design.name}: meshing ({len(engaged)} engaging flanks per body)")
    gmsh.model.mesh.generate(2)
    if settings.order > 1:
        say(f"{design.name}: order {settings.order} (mid-side nodes on the B-splines)")
        gmsh.model.mesh.setOrder(settings.order)
    types, tags, _ = gmsh.model.mesh.getElements(2)
    etags = np.concatenate(tags)
    q = gmsh.model.mesh.getElementQualities(etags.tolist(), "minSICN")
    node_tags, _, _ = gmsh.model.mesh.getNodes()
    name = gmsh.model.mesh.getElementProperties(int(types[0]))[0]
    return topo, GeneratedMesh(len(node_tags), len(etags), name, float(np.min(q)),
                               time.perf_counter() - t0, {"flanks": engaged})
