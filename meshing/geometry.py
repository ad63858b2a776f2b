"""Ring geometry of the flexspline and the circular spline for gmsh (OpenCASCADE kernel).

Each piece of a synthesized tooth side (root land, fillet, dedendum, addendum, tip land) enters
gmsh as an exact B-spline: the synthesized quintic spline is refitted by least squares on fewer
knots until it deviates from the synthesized curve by less than ``FIT_TOL_MM`` (1 nm), and its
control points, knots and degree are handed to ``occ.addBSpline``. Rotating the control points
rotates the curve exactly, so every tooth is the same curve turned by 2 pi i / z.

Tooth numbering follows the kinematics: FS tooth i and CS tooth space i are centred at polar
angle 2 pi i / z measured from +Y towards +X (clockwise seen from +Z), the sense in which phi1
grows. "right" is the side towards larger angle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline, make_lsq_spline

from common.geometry import rotation as plane_rotation
from synthesis.curves import Curve
from synthesis.gear import Gear
from synthesis.profiles import PIECE_NAMES, ToothSide

FIT_TOL_MM = 1e-6
DEGREE = 5


@dataclass
class SplinePiece:
    """A clamped B-spline (control points in mm, knots, degree) fitted to one synthesized piece."""

    name: str
    control: np.ndarray
    knots: np.ndarray
    degree: int
    deviation_mm: float

    def evaluate(self, u: np.ndarray) -> np.ndarray:
        return BSpline(self.knots, self.control, self.degree)(u)

    def transformed(self, M: np.ndarray) -> "SplinePiece":
        """Image under a 2x2 linear map plus shift: M is 3x3 homogeneous."""
        return SplinePiece(self.name, self.control @ M[:2, :2].T + M[:2, 2], self.knots, self.degree,
                           self.deviation_mm)


def fit_piece(curve: Curve, tol: float = FIT_TOL_MM, degree: int = DEGREE) -> SplinePiece:
    """Least-squares clamped B-spline through ``curve`` with as few interior knots as keep the
    deviation (mm, checked on 8x the samples against the synthesized spline) below ``tol``.

    The end points are interpolated exactly (clamped knots and end conditions), so pieces that
    met in synthesis still meet.
    """
    t = curve._t
    p = curve.points
    check = np.linspace(0.0, 1.0, 8 * len(t))
    ref = curve(check)
    n_int = 2
    while True:
        inner = np.quantile(t, np.linspace(0.0, 1.0, n_int + 2)[1:-1])
        knots = np.r_[[0.0] * (degree + 1), inner, [1.0] * (degree + 1)]
        w = np.ones(len(t))
        w[[0, -1]] = 1e6  # pin the end points
        try:
            s = make_lsq_spline(t, p, knots, k=degree, w=w)
        except (np.linalg.LinAlgError, ValueError):
            s = None
        if s is not None:
            dev = float(np.max(np.linalg.norm(s(check) - ref, axis=1)))
            if dev < tol:
                c = s.c.copy()
                c[0], c[-1] = p[0], p[-1]  # clamped: the end control points are the end points
                return SplinePiece(curve.name, c, knots, degree, dev)
        if n_int > len(t) // 2:
            raise ValueError(f"piece {curve.name!r} cannot be fitted to {tol * 1e6:.1f} nm")
        n_int = int(n_int * 1.5) + 1


@dataclass
class SideSplines:
    """The five pieces of one side of tooth 0 (gear-centred, mm), right and left."""

    right: list[SplinePiece]
    left: list[SplinePiece]


def side_splines(side: ToothSide) -> SideSplines:
    """Fit every piece of ``side`` (its own frame) and return them gear-centred, both sides."""
    shift = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, -side.frame_offset], [0.0, 0.0, 1.0]])
    right = [fit_piece(c).transformed(shift) for c in side.pieces]
    mirror = np.diag([-1.0, 1.0, 1.0])
    # mirrored pieces run the other way: reverse control points and knots so the left side is
    # again counter-clockwise about the material, and its pieces in reverse order
    left = []
    for sp in reversed(right):
        m = sp.transformed(mirror)
        left.append(SplinePiece(m.name, m.control[::-1].copy(), 1.0 - m.knots[::-1], m.degree, m.deviation_mm))
    return SideSplines(right, left)


def rotation(angle: float) -> np.ndarray:
    """Homogeneous rotation (3, 3) by ``angle`` (rad) from +Y towards +X (clockwise about +Z)."""
    R = np.eye(3)
    R[:2, :2] = plane_rotation(angle).T
    return R


def ring_radii(gear: Gear, cs_outer_radius: float) -> tuple[float, float]:
    """FS inner radius (root radius minus rim thickness) and CS outer radius (mm)."""
    return gear.r_ff - gear.rim_thickness, cs_outer_radius


