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
from typing import Callable

import numpy as np

from scipy.spatial import cKDTree

from synthesis.analysis import MeshingAnalysis, band_spots
from synthesis.designs import Design
from synthesis.profiles import min_radius

from .geometry import rotation
from .model import WORKING, MeshSettings, RingTopology, build_geometry


@dataclass
class GmshReport:
    """What gmsh reports of the mesh it made, for the meshing stage's checks and summary: element
    count, minimum SICN quality, seconds, and the engaged flanks (tooth index, side) that got the
    flank size. The mesh itself is read out as :class:`meshing.io.MeshData` (node counts come from
    those arrays: the gmsh model also holds the B-splines' construction points)."""

    elements: int
    min_quality: float
    seconds: float
    engaged: list[tuple[int, str]] = field(default_factory=list)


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


def _threshold(f, curves: list[int], size: float, dist_min: float, rate: float, coarse: float,
               sampling: int) -> int:
    """Size ``size`` (mm) within ``dist_min`` of the curves, then growing by ``rate`` (size per
    unit distance) up to ``coarse``."""
    dist_max = dist_min + max(coarse - size, 0.0) / rate
    dist = f.add("Distance")
    f.setNumbers(dist, "CurvesList", curves)
    f.setNumber(dist, "Sampling", sampling)
    thr = f.add("Threshold")
    f.setNumber(thr, "InField", dist)
    f.setNumber(thr, "SizeMin", size)
    f.setNumber(thr, "SizeMax", coarse)
    f.setNumber(thr, "DistMin", dist_min)
    f.setNumber(thr, "DistMax", dist_max)
    return thr


def _size_field(gmsh, design: Design, topo: RingTopology, settings: MeshSettings,
                engaged: list[tuple[int, str]]) -> None:
    """Background size field: the smallest of the refinement zones below, never above coarse.

    * engaging flanks: flank size to ``refine_depth_um``;
    * every other tooth boundary: far-flank size;
    * pitch blends, fillets and tip rounds: sized by their smallest radius of curvature,
      ``curvature_elements`` per turn on engaging sides, ``far_curvature_elements`` elsewhere;

    each growing away from its curves by ``grading`` (size per unit distance), so the size never
    jumps between neighbouring elements (no slivers);
    * the FS body: at most s / rim_layers.
    """
    f = gmsh.model.mesh.field
    um = 1e-3
    coarse = settings.coarse_size_um * um
    fine = {topo.pieces[(body, i, side, n)] for body in ("fs", "cs") for i, side in engaged for n in WORKING
            if (body, i, side, n) in topo.pieces}
    fields = []
    if fine:
        h = settings.flank_size_um * um
        # Distance samples per curve: two per flank element on the longest piece (~0.2 mm)
        fields.append(_threshold(f, sorted(fine), h, settings.refine_depth_um * um, settings.grading,
                                 coarse, int(np.ceil(0.2 / (0.5 * h)))))
    far = [t for t in topo.pieces.values() if t not in fine]
    fields.append(_threshold(f, far, settings.far_flank_size_um * um, 0.5 * settings.refine_depth_um * um,
                             settings.grading, coarse, 20))
    engaged_set = set(engaged)
    for body in ("fs", "cs"):
        side = getattr(design, body)
        rounds = [("tip_round", side.tip_radius_um * 1e-3)] if side.tip_round is not None else []
        for name, radius in (("blend", min_radius(side.blend)), ("fillet", side.fillet_radius), *rounds):
            piece_len = getattr(side, name).length()
            for near, per_turn in ((True, settings.curvature_elements), (False, settings.far_curvature_elements)):
                h = min(2.0 * np.pi * radius / per_turn, settings.far_flank_size_um * um)
                curves = [t for (b, i, s_, n), t in topo.pieces.items()
                          if b == body and n == name and ((i, s_) in engaged_set) == near]
                if name == "tip_round":
                    # two edges on a round of a few um let gmsh close a triangle with all three
                    # vertices on the arc (SICN 0.005 once curved): at least three where the
                    # round engages, exactly one (a curved P2 edge) elsewhere
                    if near:
                        h = min(h, piece_len / 3.0)
                    else:
                        h = piece_len
                        for c in curves:
                            gmsh.model.mesh.setTransfiniteCurve(c, 2)
                if curves:
                    fields.append(_threshold(f, curves, h, 2.0 * h, settings.grading, coarse,
                                             int(np.ceil(piece_len / (0.5 * h))) + 2))
    rim = f.add("Constant")
    f.setNumber(rim, "VIn", design.gear.rim_thickness / settings.rim_layers)
    f.setNumber(rim, "VOut", coarse)
    f.setNumbers(rim, "SurfacesList", [topo.surfaces["fs_body"]])
    fields.append(rim)
    mn = f.add("Min")
    f.setNumbers(mn, "FieldsList", fields)
    f.setAsBackgroundMesh(mn)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeMax", coarse)
    # accuracy of the 1D size integration: gmsh's default 1e-9 costs seconds on thousands of curves
    gmsh.option.setNumber("Mesh.LcIntegrationPrecision", 1e-3)


def band_points(design: Design, settings: MeshSettings) -> np.ndarray:
    """The band spots (synthesis.analysis.band_spots) of both bodies in the mesh's frame (P, 2) mm:
    FS tooth i turned by 2 pi i / z_f about the gear centre, CS space j by 2 pi j / z_c, as the
    geometry places them (meshing.model)."""
    gear = design.gear
    out = []
    for (i, _), (fs, cs, j) in band_spots(design, settings.engage_clearance_um, settings.band_within_um).items():
        for pts, offset, angle in ((fs, design.fs.frame_offset, 2 * np.pi * i / gear.z_f),
                                   (cs, design.cs.frame_offset, 2 * np.pi * j / gear.z_c)):
            R = rotation(angle)[:2, :2]
            out.append((pts - [0.0, offset]) @ R.T)
    return np.vstack(out) if out else np.zeros((0, 2))


def _band_size(gmsh, design: Design, settings: MeshSettings) -> int:
    """A size callback: ``band_size_um`` within ``band_reach_um`` of the band spots, graded at
    ``grading`` beyond (never above what the background field asks). Returns the spot count."""
    pts = band_points(design, settings)
    if not len(pts):
        return 0
    tree = cKDTree(pts)
    h, reach, rate = settings.band_size_um * 1e-3, settings.band_reach_um * 1e-3, settings.grading
    r = np.hypot(pts[:, 0], pts[:, 1])
    lo, hi = float(r.min()) - 0.5, float(r.max()) + 0.5  # the ring of the teeth: elsewhere no query

    def size(dim, tag, x, y, z, lc):
        rr = (x * x + y * y) ** 0.5
        if rr < lo or rr > hi:
            return lc
        d = tree.query((x, y), distance_upper_bound=reach + (lc - h) / rate)[0]
        return lc if not np.isfinite(d) else min(lc, h + rate * max(0.0, d - reach))

    gmsh.model.mesh.setSizeCallback(size)
    return len(pts)


def generate(gmsh, design: Design, analysis: MeshingAnalysis, settings: MeshSettings,
             progress: Callable[[str], None] | None = None) -> tuple[RingTopology, GmshReport]:
    """Build the geometry and mesh it in the current gmsh session; the mesh stays in gmsh
    (:func:`meshing.io.extract` reads it out)."""
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    gmsh.model.add(design.name)
    say(f"{design.name}: geometry ({design.gear.z_f} + {design.gear.z_c} teeth as exact B-splines)")
    topo = build_geometry(gmsh, design, settings)
    engaged = engaged_flanks(design, analysis, settings.engage_clearance_um)
    _size_field(gmsh, design, topo, settings, engaged)
    if settings.band_size_um > 0:
        n = _band_size(gmsh, design, settings)
        say(f"{design.name}: {settings.band_size_um:g} um elements around {n} band spots")
    gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay
    # one thread: gmsh's threaded 2D meshing gives meshes of the same inputs a few dozen triangles
    # apart, enough to move edge-contact peaks; one thread gives the same mesh bitwise
    # (tests/test_meshing.py; docs/studies/gap_tolerance.md)
    gmsh.option.setNumber("General.NumThreads", 1)
    gmsh.option.setNumber("Mesh.MaxNumThreads2D", 1)
    say(f"{design.name}: meshing ({len(engaged)} engaging flanks per body)")
    gmsh.model.mesh.generate(2)
    if settings.order > 1:
        say(f"{design.name}: order {settings.order} (mid-side nodes on the B-splines)")
        gmsh.model.mesh.setOrder(settings.order)
    _, tags, _ = gmsh.model.mesh.getElements(2)
    etags = np.concatenate(tags)
    q = gmsh.model.mesh.getElementQualities(etags.tolist(), "minSICN")
    return topo, GmshReport(len(etags), float(np.min(q)), time.perf_counter() - t0, engaged)
