"""Planar parametric curves: quintic splines through dense samples, with closest-point projection.

Every tooth profile in swg is a chain of :class:`Curve` pieces oriented counter-clockwise about
the material (material on the left of the direction of increasing parameter), so that a signed
distance is positive in the clearance and negative inside the material.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline
from scipy.spatial import cKDTree


@dataclass
class Curve:
    """A planar curve p(t), t in [0, 1], interpolating ``points`` (mm) with a quintic spline.

    The parameter is the normalised cumulative chord length of the samples, so samples should
    be dense and smooth; interpolation error is then far below a nanometre.
    """

    points: np.ndarray
    name: str = ""
    spline: BSpline = field(init=False, repr=False)
    _d1: BSpline = field(init=False, repr=False)
    _d2: BSpline = field(init=False, repr=False)
    _tree: cKDTree = field(init=False, repr=False)
    _t: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        p = np.asarray(self.points, dtype=float)
        keep = np.r_[True, np.hypot(*np.diff(p, axis=0).T) > 1e-12]
        p = p[keep]
        if len(p) < 6:
            raise ValueError(f"curve {self.name!r} needs at least 6 distinct points")
        chord = np.r_[0.0, np.cumsum(np.hypot(*np.diff(p, axis=0).T))]
        t = chord / chord[-1]
        self.points = p
        self._t = t
        self.spline = make_interp_spline(t, p, k=5)
        self._d1 = self.spline.derivative(1)
        self._d2 = self.spline.derivative(2)
        self._tree = cKDTree(p)

    # -- evaluation ----------------------------------------------------------------------
    def __call__(self, t) -> np.ndarray:
        return self.spline(np.clip(t, 0.0, 1.0))

    def tangent(self, t) -> np.ndarray:
        """Unit tangent at t."""
        d = self._d1(np.clip(t, 0.0, 1.0))
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def normal(self, t) -> np.ndarray:
        """Unit normal pointing out of the material (to the right of the tangent)."""
        tx, ty = np.moveaxis(self.tangent(t), -1, 0)
        return np.stack([ty, -tx], axis=-1)

    def length(self) -> float:
        """Arc length (mm), by Gauss-Legendre quadrature on the spline."""
        x, w = np.polynomial.legendre.leggauss(8)
        knots = np.unique(self._t)
        a, b = knots[:-1, None], knots[1:, None]
        tt = 0.5 * (b - a) * x + 0.5 * (a + b)
        speed = np.linalg.norm(self._d1(tt.ravel()), axis=-1).reshape(tt.shape)
        return float(np.sum(0.5 * (b - a) * w * speed))

    def sample(self, n: int) -> np.ndarray:
        """n points evenly spaced in the parameter."""
        return self(np.linspace(0.0, 1.0, n))

    def reversed(self) -> "Curve":
        return Curve(self.points[::-1].copy(), self.name)

    def transformed(self, M: np.ndarray) -> "Curve":
        """Image of the curve under a homogeneous 3x3 transform (a rigid motion or mirror)."""
        p = self.points @ M[:2, :2].T + M[:2, 2]
        return Curve(p, self.name)

    # -- projection ----------------------------------------------------------------------
    def project(self, p: np.ndarray, iterations: int = 8) -> tuple[np.ndarray, np.ndarray]:
        """Closest points on the curve to ``p`` (..., 2).

        Returns ``(t, signed_distance)``; the distance (mm) is positive on the right of the
        curve (outside the material) and negative on its left. Feet beyond an end are clamped to
        the end point.
        """
        p = np.asarray(p, dtype=float)
        shape = p.shape[:-1]
        q = p.reshape(-1, 2)
        _, idx = self._tree.query(q)
        t = self._t[idx]
        for _ in range(iterations):
            c, d1, d2 = self.spline(t), self._d1(t), self._d2(t)
            r = c - q
            g = np.einsum("ij,ij->i", d1, r)
            h = np.einsum("ij,ij->i", d2, r) + np.einsum("ij,ij->i", d1, d1)
            step = g / np.where(h > 0, h, np.einsum("ij,ij->i", d1, d1))
            t = np.clip(t - step, 0.0, 1.0)
        c, d1 = self.spline(t), self._d1(t)
        r = q - c
        dist = np.hypot(r[:, 0], r[:, 1])
        cross = r[:, 0] * d1[:, 1] - r[:, 1] * d1[:, 0]
        sign = np.where(cross >= 0.0, 1.0, -1.0)
        return t.reshape(shape), (sign * dist).reshape(shape)


def signed_distance(p: np.ndarray, chain: list[Curve]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed distance (mm) from points p (..., 2) to a chain of curves.

    Returns ``(distance, piece_index, t)`` of the nearest piece.
    """
    best_d = best_i = best_t = None
    for i, c in enumerate(chain):
        t, d = c.project(p)
        if best_d is None:
            best_d, best_i, best_t = d, np.zeros(d.shape, int), t
        else:
            closer = np.abs(d) < np.abs(best_d)
            best_d = np.where(closer, d, best_d)
            best_i = np.where(closer, i, best_i)
            best_t = np.where(closer, t, best_t)
    return best_d, best_i, best_t


def mirror_x() -> np.ndarray:
    """Homogeneous mirror about the Y axis."""
    return np.diag([-1.0, 1.0, 1.0])
