"""Export of the tooth geometry: point outlines, a CSV of every flank piece, and DXF drawings.

Coordinates are gear-centred and in millimetres for both bodies: the FS (S1, origin on the
neutral layer) is shifted by ``+r_m`` in Y, the CS frame S2 is already gear-centred. The FS is
drawn undeformed (as manufactured). Polar angles are measured from +Y towards +X, as in
:mod:`synthesis.profiles`.

Orientation follows the package convention: every outline runs counter-clockwise about the
material (material on the left). For the external FS this is counter-clockwise about the gear
centre, so one FS tooth runs from the middle of the space on its right (+pi/z_f) over the right
flank, the tip and the left flank to the middle of the space on its left (-pi/z_f). For the
internal CS, whose material lies outside, it is clockwise about the centre: one tooth space runs
from the middle of the CS tooth on its left (-pi/z_c) to the middle of the CS tooth on its right
(+pi/z_c).

Every writer writes a temporary file in the target directory and moves it onto the target with
:func:`os.replace` (:func:`common.files.atomic_target`), so a failure never leaves a half-written
file behind.

DXF entities are dense ``LWPOLYLINE`` s rather than ``SPLINE`` s: the vertices are points of the
design curves themselves (no refit, no reader-dependent interpretation of fit points, knots or
end tangents; the curves are degree-5 splines, which not every CAM reader takes), every reader
handles them, and a whole gear is one closed entity. Vertices are at most 1 um apart and closer
in tight bends (the traditional design's pitch blend has a radius of curvature of a few um), so
the chord error stays near 2 nm, far below the micron-level differences between the designs.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from common.files import atomic_target, write_text_atomic
from common.geometry import rotation

from .curves import Curve
from .designs import Design
from .gear import Gear
from .profiles import PIECE_NAMES, ToothSide

BODIES = ("fs", "cs")
FLANKS = ("left", "right")
CSV_COLUMNS = ("body", "flank", "piece", "x_mm", "y_mm")

# consecutive points closer than this (mm) are one point: the joints of the pieces agree to
# ~1e-14 mm, the closest genuine samples are ~1e-4 mm apart
_SAME_POINT_MM = 1e-9
# DXF vertex spacing (um) of the one-tooth and the whole-gear polylines: the whole gear (an
# overview for CAD, 160 teeth) gets coarser vertices and a 10 nm chord error, 1/5 of the size
DXF_SPACING_UM = 1.0
DXF_GEAR_SPACING_UM = 5.0
DXF_GEAR_CHORD_NM = 10.0
# target chord error (nm) of resampled polylines: in tight bends points come closer than that
CHORD_TOL_NM = 2.0


# -- outlines ------------------------------------------------------------------------------
def _check_body(side: ToothSide, body: str, gear: Gear) -> tuple[int, float]:
    """Tooth count and Y shift to gear-centred coordinates; check the side fits ``body``."""
    if body not in BODIES:
        raise ValueError(f"body must be 'fs' or 'cs', not {body!r}")
    z, shift = (gear.z_f, gear.r_m) if body == "fs" else (gear.z_c, 0.0)
    if abs(side.frame_offset + shift) > 1e-9:
        raise ValueError(f"side has frame_offset {side.frame_offset!r}, expected {-shift!r} for body {body!r}")
    return z, shift


def _piece_points(curve: Curve, max_spacing_um: float | None, chord_tol_nm: float = CHORD_TOL_NM) -> np.ndarray:
    """The piece's own samples, or points on its spline at most ``max_spacing_um`` apart.

    Resampled points are spread by the local curvature kappa as well, with steps no longer
    than sqrt(8 chord_tol / kappa), so the polyline's chord error (sagitta h^2 kappa / 8) stays
    near ``chord_tol_nm`` even in tight bends such as the pitch blends. Resampled pieces keep
    their exact end points, so the joints between pieces are unchanged.
    """
    if max_spacing_um is None:
        return curve.points
    h_max, tol = max_spacing_um * 1e-3, chord_tol_nm * 1e-6
    u = np.linspace(0.0, 1.0, 8 * len(curve.points) + 1)
    _, d1, d2 = curve.evaluate(u)
    speed = np.hypot(d1[:, 0], d1[:, 1])
    kappa = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed**3
    h = np.minimum(h_max, np.sqrt(8.0 * tol / np.maximum(kappa, 1e-300)))
    rate = speed / h  # points per unit parameter
    count = np.r_[0.0, np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(u))]
    n = max(1, int(np.ceil(count[-1])))
    while True:
        p = curve(np.interp(np.linspace(0.0, count[-1], n + 1), count, u))
        p[0], p[-1] = curve.points[0], curve.points[-1]
        if np.max(np.hypot(*np.diff(p, axis=0).T)) <= h_max:
            return p
        n = int(np.ceil(1.05 * n)) + 1


def _dedupe(points: np.ndarray, tol: float = _SAME_POINT_MM) -> np.ndarray:
    """Drop points that coincide (within ``tol`` mm) with the previous kept point."""
    keep = np.ones(len(points), bool)
    last = points[0]
    for i in range(1, len(points)):
        if np.hypot(*(points[i] - last)) <= tol:
            keep[i] = False
        else:
            last = points[i]
    return points[keep]


def _chain(pieces: list[Curve], max_spacing_um: float | None, chord_tol_nm: float) -> np.ndarray:
    return np.vstack([_piece_points(c, max_spacing_um, chord_tol_nm) for c in pieces])


def tooth_outline(side: ToothSide, body: str, gear: Gear, *, max_spacing_um: float | None = None,
                  chord_tol_nm: float = CHORD_TOL_NM) -> np.ndarray:
    """Polyline of one full FS tooth or CS tooth space, gear-centred (mm), open.

    Parameters
    ----------
    side : ToothSide
        Right side as stored in :class:`~synthesis.designs.Design` (``design.fs`` in S1 or
        ``design.cs`` in S2); the left side is its mirror image.
    body : {"fs", "cs"}
        Which gear ``side`` belongs to.
    gear : Gear
        Gear data (tooth counts, neutral-layer radius).
    max_spacing_um : float, optional
        If given, every piece is resampled on its spline so that consecutive points are at most
        this far apart (um) and the chord error stays near ``chord_tol_nm`` (nm); by default
        the pieces' own samples are used.

    Returns
    -------
    (n, 2) ndarray
        Points counter-clockwise about the material, no two consecutive points equal. FS: one
        tooth from the middle of the space on its right (polar angle +pi/z_f) over the right
        flank, the tip land and the left flank to the middle of the space on its left (-pi/z_f).
        CS: one tooth space from the middle of the CS tooth on its left (-pi/z_c) over the left
        side, the root land and the right side to the middle of the CS tooth on its right
        (+pi/z_c).
    """
    _, shift = _check_body(side, body, gear)
    right = _chain(side.pieces, max_spacing_um, chord_tol_nm)
    # the mirrored side's pieces are each reversed, so as a chain they run in reverse list order
    left = _chain(side.mirrored().pieces[::-1], max_spacing_um, chord_tol_nm)
    # FS: right side from the space middle to the tooth axis, then the left side onwards.
    # CS: left side from the tooth middle to the space centre, then the right side onwards.
    pts = np.vstack([right, left] if body == "fs" else [left, right])
    return _dedupe(pts + np.array([0.0, shift]))


def gear_outline(side: ToothSide, body: str, gear: Gear, *, max_spacing_um: float | None = None,
                 chord_tol_nm: float = CHORD_TOL_NM) -> np.ndarray:
    """Closed polyline of the whole gear boundary, gear-centred (mm).

    Tooth (space) i is :func:`tooth_outline` rotated about the gear centre by 2 pi i / z in
    the direction the outline runs: counter-clockwise for the FS, clockwise for the CS, so the
    boundary stays counter-clockwise about the material. Consecutive teeth share their end
    point (the middle of the space / CS tooth), which is kept once.

    Parameters
    ----------
    side, body, gear, max_spacing_um, chord_tol_nm
        As for :func:`tooth_outline`.

    Returns
    -------
    (z * (n - 1), 2) ndarray
        With n the number of points of :func:`tooth_outline`. The polyline is closed: the last
        point connects to the first, which is not repeated.
    """
    z, _ = _check_body(side, body, gear)
    tooth = tooth_outline(side, body, gear, max_spacing_um=max_spacing_um, chord_tol_nm=chord_tol_nm)
    sense = 1.0 if body == "fs" else -1.0
    step = rotation(sense * 2.0 * np.pi / z)
    gap = np.hypot(*(step @ tooth[0] - tooth[-1]))
    if gap > _SAME_POINT_MM:
        raise ValueError(f"{body} tooth outline does not end where the next one starts (gap {gap:.3g} mm)")
    body_pts = tooth[:-1]
    return np.vstack([body_pts @ rotation(sense * 2.0 * np.pi * i / z).T for i in range(z)])


# -- CSV -----------------------------------------------------------------------------------
def _sides(design: Design) -> Iterator[tuple[str, str, ToothSide, float]]:
    """(body, flank, side, Y shift to gear-centred) for both flanks of both gears."""
    gear = design.gear
    for body, side in (("fs", design.fs), ("cs", design.cs)):
        _, shift = _check_body(side, body, gear)
        yield body, "left", side.mirrored(), shift
        yield body, "right", side, shift


def _csv_lines(design: Design) -> Iterator[str]:
    for body, flank, side, shift in _sides(design):
        for name, curve in zip(PIECE_NAMES, side.pieces):
            for x, y in curve.points + np.array([0.0, shift]):
                yield f"{body},{flank},{name},{x:.9f},{y:.9f}\n"


def write_profiles_csv(design: Design, path: str | os.PathLike) -> Path:
    """Write every piece of both flanks of both gears to one plain CSV file.

    The header is ``body,flank,piece,x_mm,y_mm``, then one row per sample point: ``body`` is
    ``fs`` or ``cs``, ``flank`` ``left`` or ``right``, ``piece`` one of ``root_land, fillet,
    dedendum, addendum, tip_land``. Coordinates are gear-centred, in mm with 9 decimals. Each
    piece's points run counter-clockwise about its gear's material; a piece's end point repeats
    as the next piece's first point. The FS is tooth 0 (undeformed), the CS tooth space 0. There
    is no comment line: ``numpy.genfromtxt(names=True)`` and spreadsheet imports would take it
    for the header.

    Parameters
    ----------
    design : Design
    path : path-like
        Target file; written atomically.

    Returns
    -------
    Path
        ``path``.
    """
    header = ",".join(CSV_COLUMNS) + "\n"
    return write_text_atomic(path, itertools.chain([header], _csv_lines(design)), newline="")


# -- DXF -----------------------------------------------------------------------------------
def _write_polyline_dxf(points: np.ndarray, path: Path, *, closed: bool, layer: str) -> None:
    import ezdxf
    from ezdxf import units

    doc = ezdxf.new("R2010", setup=False)
    doc.units = units.MM  # $INSUNITS = 4
    doc.header["$MEASUREMENT"] = 1  # metric
    doc.layers.add(layer)
    pl = doc.modelspace().add_lwpolyline([], close=closed, dxfattribs={"layer": layer})
    # set the vertex array in one go: add_lwpolyline/append_points append vertex by vertex with
    # a numpy concatenate each (quadratic: minutes for a whole gear). Columns: x, y, start
    # width, end width, bulge.
    pl.lwpoints.set(np.column_stack([points, np.zeros((len(points), 3))]))
    with atomic_target(path) as tmp:
        doc.saveas(tmp)


def write_dxf(design: Design, directory: str | os.PathLike, *, max_spacing_um: float = DXF_SPACING_UM) -> list[Path]:
    """Write the design's FS and CS geometry as DXF R2010 drawings in millimetres.

    Files (each one ``LWPOLYLINE`` on layer ``<design>_<file stem>``, gear-centred, $INSUNITS=4):

    * ``fs_tooth.dxf``: FS tooth 0, open polyline (see :func:`tooth_outline`);
    * ``cs_tooth.dxf``: CS tooth space 0, open polyline;
    * ``fs_gear.dxf``, ``cs_gear.dxf``: the whole gear boundary, closed polyline
      (see :func:`gear_outline`).

    Parameters
    ----------
    design : Design
    directory : path-like
        Created if missing; each file is written atomically.
    max_spacing_um : float
        Largest distance (um) between consecutive vertices of the one-tooth drawings (the
        whole-gear drawings use ``DXF_GEAR_SPACING_UM`` and ``DXF_GEAR_CHORD_NM``); the
        vertices lie on the design curves' splines.

    Returns
    -------
    list of Path
        The four files in the order above.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    gear = design.gear
    out = []
    plan = (("tooth", False, tooth_outline, max_spacing_um, CHORD_TOL_NM),
            ("gear", True, gear_outline, DXF_GEAR_SPACING_UM, DXF_GEAR_CHORD_NM))
    for kind, closed, outline, spacing, chord in plan:
        for body, side in (("fs", design.fs), ("cs", design.cs)):
            path = directory / f"{body}_{kind}.dxf"
            pts = outline(side, body, gear, max_spacing_um=spacing, chord_tol_nm=chord)
            _write_polyline_dxf(pts, path, closed=closed, layer=f"{design.name}_{body}_{kind}")
            out.append(path)
    order = ["fs_tooth.dxf", "cs_tooth.dxf", "fs_gear.dxf", "cs_gear.dxf"]
    return sorted(out, key=lambda p: order.index(p.name))
