"""Planar parametric curves: quintic splines through dense samples, with closest-point projection.

Every tooth profile in swg is a chain of :class:`Curve` pieces oriented counter-clockwise about
the material (material on the left of the direction of increasing parameter), so that a signed
distance is positive in the clearance and negative inside the material.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import BSpline, PPoly, make_interp_spline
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
    _pp: tuple = field(init=False, repr=False)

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
        ppx = PPoly.from_spline((self.spline.t, self.spline.c[:, 0], 5))
        ppy = PPoly.from_spline((self.spline.t, self.spline.c[:, 1], 5))
        self._pp = (ppx.x, np.stack([ppx.c, ppy.c], axis=-1))

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Point, first and second derivative at parameters t (one interval search, Horner)."""
        x, c = self._pp
        t = np.clip(np.asarray(t, dtype=float), 0.0, 1.0)
        i = np.clip(np.searchsorted(x, t, side="right") - 1, 0, len(x) - 2)
        # skip zero-length intervals of the repeated end knots
        h = (t - x[i])[..., None]
        ci = c[:, i]
        p = ci[0]
        d1 = np.zeros_like(p)
        d2 = np.zeros_like(p)
        for k in range(1, c.shape[0]):
            d2 = d2 * h + 2.0 * d1
            d1 = d1 * h + p
            p = p * h + ci[k]
        return p, d1, d2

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
    def project(self, p: np.ndarray, near: float | None = None, iterations: int = 4,
                t0: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Closest points on the curve to ``p`` (..., 2).

        Returns ``(t, signed_distance)``; the distance (mm) is positive on the right of the
        curve (outside the material) and negative on its left. Feet beyond an end are clamped to
        the end point. With ``near`` (mm), only points whose nearest sample lies within that
        distance are refined by Newton's method; the others keep the distance to the nearest
        sample, signed by the local tangent (exact enough far from the curve, and cheap).
        ``t0`` (flattened starting parameters) replaces the KD-tree search; every point is
        then refined.
        """
        p = np.asarray(p, dtype=float)
        shape = p.shape[:-1]
        q = p.reshape(-1, 2)
        if t0 is None:
            dist0, idx = self._tree.query(q)
            t = self._t[idx].copy()
            sel = np.arange(len(q)) if near is None else np.nonzero(dist0 < near)[0]
        else:
            t = np.asarray(t0, dtype=float).copy()
            sel = np.arange(len(q))
        qs, ts = q[sel], t[sel]
        for _ in range(iterations):
            c, d1, d2 = self.evaluate(ts)
            r = c - qs
            g = np.einsum("ij,ij->i", d1, r)
            hh = np.einsum("ij,ij->i", d2, r) + np.einsum("ij,ij->i", d1, d1)
            step = g / np.where(hh > 0, hh, np.einsum("ij,ij->i", d1, d1))
            ts = np.clip(ts - step, 0.0, 1.0)
        t[sel] = ts
        c, d1, _ = self.evaluate(t)

        r = q - c
        dist = np.hypot(r[:, 0], r[:, 1])
        cross = r[:, 0] * d1[:, 1] - r[:, 1] * d1[:, 0]
        sign = np.where(cross >= 0.0, 1.0, -1.0)
        return t.reshape(shape), (sign * dist).reshape(shape)


@dataclass
class Chain:
    """Consecutive curve pieces (each oriented with the material on its left).

    One KD-tree over all pieces' samples finds the nearest piece; Newton's method then refines
    the foot on that piece and, where the foot clamps at a joint, on its neighbour.
    """

    pieces: list[Curve]
    _tree: cKDTree = field(init=False, repr=False)
    _owner: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._tree = cKDTree(np.vstack([c.points for c in self.pieces]))
        self._owner = np.concatenate([np.full(len(c.points), k) for k, c in enumerate(self.pieces)])
        self._t0 = np.concatenate([c._t for c in self.pieces])
        self._pts = np.vstack([c.points for c in self.pieces])
        self._tan = np.vstack([c._d1(c._t) for c in self.pieces])

    def signed_distance(self, p: np.ndarray, near: float | None = None
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance (mm) from points p (..., 2); returns ``(d, piece, t)`` of the foot.

        ``near`` as in :meth:`Curve.project`: points farther than that from every sample keep
        the distance to the nearest sample.
        """
        p = np.asarray(p, dtype=float)
        shape = p.shape[:-1]
        q = p.reshape(-1, 2)
        dist0, idx = self._tree.query(q)
        nearest = self._owner[idx]
        piece = nearest.copy()
        t = self._t0[idx].copy()
        # far points keep the nearest sample, signed by its tangent
        r = q - self._pts[idx]
        cross = r[:, 0] * self._tan[idx, 1] - r[:, 1] * self._tan[idx, 0]
        d = np.where(cross >= 0.0, dist0, -dist0)
        close = np.arange(len(q)) if near is None else np.nonzero(dist0 < near)[0]
        starts = np.r_[0, np.cumsum([len(c.points) for c in self.pieces])]
        best = np.full(len(q), np.inf)
        # Newton on the piece of the nearest sample; where the foot runs to a joint, the
        # neighbour gets its turn from the shared end point
        for k, c in enumerate(self.pieces):
            sel = close[nearest[close] == k]
            if len(sel):
                tk, dk = c.project(q[sel], None, t0=c._t[idx[sel] - starts[k]])
                d[sel], t[sel], best[sel] = dk, tk, np.abs(dk)
        for k, c in enumerate(self.pieces):
            from_next = close[(nearest[close] == k + 1) & (t[close] <= 1e-12)]
            from_prev = close[(nearest[close] == k - 1) & (t[close] >= 1.0 - 1e-12)]
            for sel, t_start in ((from_next, 1.0), (from_prev, 0.0)):
                if len(sel) == 0:
                    continue
                tk, dk = c.project(q[sel], None, t0=np.full(len(sel), t_start))
                closer = np.abs(dk) < best[sel]
                ii = sel[closer]
                d[ii], t[ii], piece[ii], best[ii] = dk[closer], tk[closer], k, np.abs(dk[closer])
        return d.reshape(shape), piece.reshape(shape), t.reshape(shape)


def signed_distance(p: np.ndarray, chain: list[Curve],
                    near: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed distance (mm) from points p (..., 2) to a chain of curves: ``(d, piece, t)``."""
    return Chain(chain).signed_distance(p, near)


def mirror_x() -> np.ndarray:
    """Homogeneous mirror about the Y axis."""
    return np.diag([-1.0, 1.0, 1.0])
