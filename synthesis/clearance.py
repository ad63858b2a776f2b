"""Signed clearance between a moving FS profile and a fixed CS profile under exact kinematics.

Both profiles are chains of :class:`~synthesis.curves.Curve` pieces oriented with the material
on the left, so a signed distance is positive in the gap and negative inside the mating body.
The minimum distance between two curves is attained either at an interior pair of points with
aligned normals or at an end point of one of them, so the clearance is the smaller of the two
one-sided distances: FS samples against the CS chain and CS samples against the FS chain.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .curves import Curve, signed_distance
from .kinematics import Kinematics


@dataclass
class DistanceField:
    """Signed distances d[i, j] (mm) of samples j of one profile to the other at phi1[i].

    ``foot_interior`` marks distances whose foot point is interior to a piece of the other chain
    (tangential contact); ``False`` means the nearest point is a chain end.
    """

    phi1: np.ndarray
    d: np.ndarray
    foot_interior: np.ndarray
    piece: np.ndarray
    t: np.ndarray


def swept_distances(kin: Kinematics, points: np.ndarray, chain: list[Curve], phi1: np.ndarray,
                    moving: str = "fs", near: float | None = 0.05) -> DistanceField:
    """Distances of one profile's points to the other profile's chain at every phi1 (rad).

    ``moving = "fs"``: FS points (S1, mm) against the CS chain (S2); ``"cs"``: CS points (S2)
    against the FS chain (S1). ``near`` as in :meth:`Chain.signed_distance`.
    """
    phi1 = np.asarray(phi1)
    to_other = kin.to_cs if moving == "fs" else kin.to_fs
    d, piece, t = signed_distance(to_other(points[None, :, :], phi1[:, None]), chain, near)
    return DistanceField(phi1, d, _interior(piece, t, len(chain)), piece, t)


def _interior(piece: np.ndarray, t: np.ndarray, n_pieces: int, eps: float = 1e-9) -> np.ndarray:
    # a foot at a joint between two pieces is interior to the chain
    at_start = (t <= eps) & (piece == 0)
    at_end = (t >= 1.0 - eps) & (piece == n_pieces - 1)
    return ~(at_start | at_end)


def parabolic_max(values: np.ndarray, x: np.ndarray, axis: int = 0) -> np.ndarray:
    """Maximum along ``axis`` of samples of a smooth function, refined by a parabola.

    Three-point parabolic interpolation around the discrete maximum; at the ends of the grid
    the sample itself is returned. ``x`` is the (uniform) grid along ``axis``.
    """
    v = np.moveaxis(values, axis, 0)
    i = np.argmax(v, axis=0)
    n = v.shape[0]
    inner = (i > 0) & (i < n - 1)
    ic = np.clip(i, 1, n - 2)
    cols = np.arange(v.shape[1]) if v.ndim > 1 else None
    if v.ndim == 1:
        y0, y1, y2 = v[ic - 1], v[ic], v[ic + 1]
        vmax = v[i]
    else:
        y0, y1, y2 = v[ic - 1, cols], v[ic, cols], v[ic + 1, cols]
        vmax = v[i, cols]
    den = y0 - 2.0 * y1 + y2
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = np.where(den < 0, 0.5 * (y0 - y2) / den, 0.0)
        peak = y1 - 0.25 * (y0 - y2) * delta
    return np.where(inner & np.isfinite(peak), np.maximum(peak, vmax), vmax)
