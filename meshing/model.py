"""gmsh model of the two rings: exact B-spline teeth, physical groups, size field, P2 mesh.

Bodies. The flexspline (FS) is a ring from ``r_ff - s`` to its z_f teeth; the circular spline
(CS) a ring from its z_c internal teeth to ``cs_outer_radius``. Both are undeformed, as made;
they overlap near the minor axis (the FS tips reach past the CS tips) until the FEA mounts the
FS on the wave generator. They are two separate plane surfaces with separate nodes.

Physical groups (dimension 1 unless said):

* ``fs_body``, ``cs_body`` (dimension 2);
* ``fs_inner_rim``, ``cs_outer_rim``;
* ``{body}_t{i:03d}_{side}``: the working flank (fillet, dedendum, blend, addendum and, where
  the edge is rounded, tip round) of one side
  of FS tooth i or of CS tooth space i, side ``left`` or ``right`` (``right`` towards larger
  polar angle, the sense in which phi1 grows). CS space i is the one FS tooth i engages;
* ``{body}_t{i:03d}_tip``: the tip land of FS tooth i, or of the CS tooth right of space i;
* ``{body}_t{i:03d}_root``: the root land of the FS space right of tooth i, or of CS space i.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from synthesis.designs import Design

from .geometry import SideSplines, SplinePiece, rotation, side_splines

WORKING = ("fillet", "dedendum", "blend", "addendum", "tip_round")  # tip_round only where rounded


@dataclass
class MeshSettings:
    """Element sizes (um) and grading of one mesh preset.

    Parameters
    ----------
    flank_size_um : float
        Element size on the flanks that can engage.
    far_flank_size_um : float
        Element size on the flanks of teeth far from engagement.
    coarse_size_um : float
        Largest element size (CS body far from the teeth).
    rim_layers : int
        Least number of elements through the FS rim thickness (sets the FS size limit s / n).
    refine_depth_um : float
        Depth below an engaging flank meshed with the flank size.
    grading : float
        Growth of the element size per unit distance away from a refined curve (0.3: each
        element at most about 30 % larger than its neighbour).
    engage_clearance_um : float
        A flank is refined if its rigid-tooth clearance at its tooth's phi1 is below this.
    curvature_elements : int
        Elements per full turn on the fillets and pitch blends of engaging sides.
    far_curvature_elements : int
        The same on the other sides (they only need valid, well-shaped elements).
    band_size_um : float
        Element size where the loaded contact bands will lie (0: no band refinement): the flank
        stretches whose rigid clearance is within ``band_within_um`` of their tooth's smallest
        (:func:`synthesis.analysis.band_spots`), on the FS and on the CS, to ``band_reach_um``
        around them, then graded at ``grading``.
    """

    flank_size_um: float
    far_flank_size_um: float
    coarse_size_um: float
    rim_layers: int = 4
    refine_depth_um: float = 20.0
    grading: float = 0.3
    engage_clearance_um: float = 30.0
    curvature_elements: int = 24
    far_curvature_elements: int = 6
    band_size_um: float = 0.0
    band_within_um: float = 3.0
    band_reach_um: float = 15.0
    cs_outer_radius_mm: float = 25.0
    order: int = 2


@dataclass
class RingTopology:
    """gmsh curve tags of every piece: ``pieces[(body, i, side, name)] = tag``."""

    pieces: dict[tuple[str, int, str, str], int] = field(default_factory=dict)
    surfaces: dict[str, int] = field(default_factory=dict)
    rims: dict[str, int] = field(default_factory=dict)


class _Points:
    """OCC points, one per distinct junction (merged on a 1e-9 mm grid)."""

    def __init__(self, occ):
        self.occ = occ
        self.tags: dict[tuple[int, int], int] = {}
        self.construction: list[int] = []  # interior control points, removed once at the end

    def junction(self, p: np.ndarray) -> int:
        key = (int(round(p[0] * 1e9)), int(round(p[1] * 1e9)))
        if key not in self.tags:
            self.tags[key] = self.occ.addPoint(float(p[0]), float(p[1]), 0.0)
        return self.tags[key]


def _add_bspline(occ, points: _Points, sp: SplinePiece) -> int:
    """Exact OCC B-spline of a fitted piece; its interior control points are construction points."""
    c = sp.control
    first, last = points.junction(c[0]), points.junction(c[-1])
    inner = [occ.addPoint(float(x), float(y), 0.0) for x, y in c[1:-1]]
    u, mult = np.unique(np.round(sp.knots, 14), return_counts=True)
    tag = occ.addBSpline([first, *inner, last], degree=sp.degree, knots=u.tolist(),
                         multiplicities=mult.tolist())
    points.construction += inner
    return tag


def _tooth_curves(occ, points: _Points, splines: SideSplines, angle: float, body: str, i: int,
                  topo: RingTopology) -> list[int]:
    """Curves of one tooth (FS) or tooth space (CS) in loop order; records their tags."""
    R = rotation(angle)
    order = (("right", splines.right), ("left", splines.left))
    if body == "cs":
        order = order[::-1]  # a CS space runs from its left side to its right side
    tags = []
    names = {"right": [p.name for p in splines.right], "left": [p.name for p in splines.left]}
    for side, pieces in order:
        for name, sp in zip(names[side], pieces):
            tag = _add_bspline(occ, points, sp.transformed(R))
            topo.pieces[(body, i, side, name)] = tag
            tags.append(tag)
    return tags


def build_geometry(gmsh, design: Design, settings: MeshSettings) -> RingTopology:
    """Create both rings in the current gmsh model (OCC kernel) and their physical groups."""
    gear = design.gear
    occ = gmsh.model.occ
    topo = RingTopology()
    points = _Points(occ)
    # FS: teeth in loop order 0, z-1, ..., 1 (counter-clockwise about the material seen from +Z)
    fs = side_splines(design.fs)
    loop = []
    for i in [0, *range(gear.z_f - 1, 0, -1)]:
        loop += _tooth_curves(occ, points, fs, 2 * np.pi * i / gear.z_f, "fs", i, topo)
    fs_teeth = occ.addCurveLoop(loop)
    r_in = gear.r_ff - gear.rim_thickness
    inner = occ.addCircle(0.0, 0.0, 0.0, r_in)
    topo.rims["fs_inner_rim"] = inner
    fs_surface = occ.addPlaneSurface([fs_teeth, occ.addCurveLoop([inner])])
    cs = side_splines(design.cs)
    loop = []
    for i in range(gear.z_c):
        loop += _tooth_curves(occ, points, cs, 2 * np.pi * i / gear.z_c, "cs", i, topo)
    cs_teeth = occ.addCurveLoop(loop)
    outer = occ.addCircle(0.0, 0.0, 0.0, settings.cs_outer_radius_mm)
    topo.rims["cs_outer_rim"] = outer
    cs_surface = occ.addPlaneSurface([occ.addCurveLoop([outer]), cs_teeth])
    occ.synchronize()
    topo.surfaces = {"fs_body": fs_surface, "cs_body": cs_surface}
    _physical_groups(gmsh, gear, topo)
    return topo


def group_names(body: str, z: int) -> list[str]:
    """Names of the per-tooth boundary groups of one body, in tag order."""
    out = []
    for i in range(z):
        out += [f"{body}_t{i:03d}_right", f"{body}_t{i:03d}_left", f"{body}_t{i:03d}_tip", f"{body}_t{i:03d}_root"]
    return out


def _physical_groups(gmsh, gear, topo: RingTopology) -> None:
    pg = gmsh.model.addPhysicalGroup
    for name, tag in topo.surfaces.items():
        pg(2, [tag], name=name)
    for name, tag in topo.rims.items():
        pg(1, [tag], name=name)
    for body, z in (("fs", gear.z_f), ("cs", gear.z_c)):
        nxt = (lambda i: (i + 1) % z)
        for i in range(z):
            p = topo.pieces
            for side in ("right", "left"):
                pg(1, [p[(body, i, side, n)] for n in WORKING if (body, i, side, n) in p],
                   name=f"{body}_t{i:03d}_{side}")
            if body == "fs":
                tip = [p[(body, i, "right", "tip_land")], p[(body, i, "left", "tip_land")]]
                # the FS space right of tooth i lies between tooth i and tooth i + 1
                root = [p[(body, i, "right", "root_land")], p[(body, nxt(i), "left", "root_land")]]
            else:
                tip = [p[(body, i, "right", "tip_land")], p[(body, nxt(i), "left", "tip_land")]]
                root = [p[(body, i, "right", "root_land")], p[(body, i, "left", "root_land")]]
            pg(1, tip, name=f"{body}_t{i:03d}_tip")
            pg(1, root, name=f"{body}_t{i:03d}_root")
