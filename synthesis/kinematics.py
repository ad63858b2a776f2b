"""Exact kinematics of a strain wave gear with an elliptical wave generator.

Frames follow the paper: S1 on the flexspline (FS) section, origin on the deformed neutral
curve, Y1 along the tooth axis; S2 on the fixed circular spline (CS), Y2 through the centre of
the CS tooth space engaged by the reference FS tooth. ``phi1`` (rad) is the polar angle of the
FS section on the deformed neutral curve, measured from the wave generator's major axis, and is
the independent variable everywhere.

The neutral layer is inextensible: the ellipse's semi-minor axis ``b`` is chosen so that its
perimeter equals ``2 pi r_m`` (exact complete elliptic integral), and the arc-length mapping
``r_m phi = s(phi1)`` uses the exact incomplete elliptic integral.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipe, ellipeinc


def ellipse_perimeter(a: float, b: float) -> float:
    """Exact perimeter (mm) of an ellipse with semi-axes ``a >= b > 0`` (mm)."""
    return 4.0 * a * float(ellipe(1.0 - (b / a) ** 2))


def perimeter_preserving_b(r_m: float, a: float) -> float:
    """Semi-minor axis b (mm) such that the ellipse (a, b) has perimeter ``2 pi r_m``.

    Requires ``r_m < a < pi r_m / 2`` (a stretched circle of radius r_m).
    """
    target = 2.0 * np.pi * r_m
    return brentq(lambda b: ellipse_perimeter(a, b) - target, 1e-9 * a, a, xtol=1e-15, rtol=1e-15)


@dataclass(frozen=True)
class Kinematics:
    """Exact wave-generator kinematics of one gear pair.

    Parameters
    ----------
    r_m : float
        Radius of the undeformed FS neutral layer (mm).
    a : float
        Semi-major axis of the deformed neutral curve (mm), ``r_m + w0 m``.
    z_f, z_c : int
        Tooth counts of flexspline and circular spline.
    """

    r_m: float
    a: float
    z_f: int
    z_c: int

    @property
    def b(self) -> float:
        """Perimeter-preserving semi-minor axis (mm)."""
        return _b_cached(self.r_m, self.a)

    @property
    def ratio(self) -> float:
        """z_f / z_c."""
        return self.z_f / self.z_c

    # -- neutral curve -------------------------------------------------------------------
    def radius(self, phi1, order: int = 0):
        """Polar radius r(phi1) (mm) of the neutral ellipse and its derivatives up to ``order`` (<= 2).

        Returns a tuple ``(r, r', r'')`` truncated to ``order + 1`` entries.
        """
        a, b = self.a, self.b
        phi1 = np.asarray(phi1, dtype=float)
        s, c = np.sin(phi1), np.cos(phi1)
        D = a * a * s * s + b * b * c * c
        r = a * b / np.sqrt(D)
        if order == 0:
            return (r,)
        d1 = (a * a - b * b) * 2.0 * s * c  # D'
        r1 = -0.5 * a * b * D ** -1.5 * d1
        if order == 1:
            return r, r1
        d2 = (a * a - b * b) * 2.0 * (c * c - s * s)  # D''
        r2 = a * b * (0.75 * D ** -2.5 * d1 * d1 - 0.5 * D ** -1.5 * d2)
        return r, r1, r2

    def arc_length(self, phi1):
        """Arc length (mm) of the neutral ellipse from the major axis to polar angle phi1 (rad)."""
        a, b = self.a, self.b
        phi1 = np.asarray(phi1, dtype=float)
        # parametric angle t of the ellipse X = b sin t, Y = a cos t: tan phi1 = (b/a) tan t
        t = np.arctan2(a * np.sin(phi1), b * np.cos(phi1))
        t = t + 2.0 * np.pi * np.round((phi1 - t) / (2.0 * np.pi))
        m = 1.0 - (b / a) ** 2
        quarter = float(ellipe(m))
        # s(t) = a [E(pi/2) - E(pi/2 - t)], valid for any real t by the odd/periodic extension
        return a * (quarter - ellipeinc(np.pi / 2 - t, m))

    def phi(self, phi1):
        """Undeformed angle phi (rad) of the section at deformed polar angle phi1 (rad)."""
        return self.arc_length(phi1) / self.r_m

    def phi1_from_phi(self, phi, tol: float = 1e-14, max_iter: int = 50):
        """Inverse of the arc-length mapping: phi1 (rad) such that ``phi(phi1) = phi``.

        Newton iteration on the exact mapping; converges to ``tol`` rad.
        """
        phi = np.asarray(phi, dtype=float)
        x = phi.copy()
        for _ in range(max_iter):
            r, r1 = self.radius(x, order=1)
            f = self.phi(x) - phi
            dx = f / (np.sqrt(r * r + r1 * r1) / self.r_m)
            x = x - dx
            if np.all(np.abs(dx) < tol):
                break
        return x

    # -- angles --------------------------------------------------------------------------
    def angles(self, phi1, derivatives: bool = False):
        """Return (r, gamma, beta) at phi1, and with ``derivatives`` also (r', gamma', beta').

        gamma = phi1 - phi2 with phi2 = (z_f/z_c) phi; mu = arctan(-r'/r); beta = gamma + mu.
        Derivatives are with respect to phi1.
        """
        r, r1, r2 = self.radius(phi1, order=2)
        phi2 = self.ratio * self.phi(phi1)
        gamma = np.asarray(phi1) - phi2
        mu = np.arctan(-r1 / r)
        beta = gamma + mu
        if not derivatives:
            return r, gamma, beta
        ds = np.sqrt(r * r + r1 * r1)
        dgamma = 1.0 - self.ratio * ds / self.r_m
        dmu = (r1 * r1 - r * r2) / (r * r + r1 * r1)
        return r, gamma, beta, r1, dgamma, dgamma + dmu

    def mu(self, phi1):
        """Normal rotation mu = arctan(-r'/r) (rad) of the FS section."""
        r, r1 = self.radius(phi1, order=1)
        return np.arctan(-r1 / r)

    def gamma(self, phi1):
        """Angular position gamma = phi1 - phi2 (rad) of the FS section in the CS frame."""
        return self.angles(phi1)[1]

    def beta(self, phi1):
        """Total normal engagement angle beta = gamma + mu (rad)."""
        return self.angles(phi1)[2]

    # -- coordinate transformation S1 -> S2 ------------------------------------------------
    def M21(self, phi1) -> np.ndarray:
        """Homogeneous transform(s) S1 -> S2, shape (..., 3, 3)."""
        r, gamma, beta = self.angles(phi1)
        cb, sb = np.cos(beta), np.sin(beta)
        M = np.zeros(np.shape(beta) + (3, 3))
        M[..., 0, 0], M[..., 0, 1], M[..., 0, 2] = cb, sb, r * np.sin(gamma)
        M[..., 1, 0], M[..., 1, 1], M[..., 1, 2] = -sb, cb, r * np.cos(gamma)
        M[..., 2, 2] = 1.0
        return M

    def dM21(self, phi1) -> np.ndarray:
        """Derivative dM21/dphi1, shape (..., 3, 3)."""
        r, gamma, beta, r1, dg, db = self.angles(phi1, derivatives=True)
        cb, sb = np.cos(beta), np.sin(beta)
        sg, cg = np.sin(gamma), np.cos(gamma)
        D = np.zeros(np.shape(beta) + (3, 3))
        D[..., 0, 0], D[..., 0, 1], D[..., 0, 2] = -sb * db, cb * db, r1 * sg + r * cg * dg
        D[..., 1, 0], D[..., 1, 1], D[..., 1, 2] = -cb * db, -sb * db, r1 * cg - r * sg * dg
        return D

    def to_cs(self, p1: np.ndarray, phi1) -> np.ndarray:
        """Map points p1 (..., 2) in S1 to S2 at phi1 (broadcast)."""
        M = self.M21(phi1)
        p1 = np.asarray(p1, dtype=float)
        x = M[..., 0, 0] * p1[..., 0] + M[..., 0, 1] * p1[..., 1] + M[..., 0, 2]
        y = M[..., 1, 0] * p1[..., 0] + M[..., 1, 1] * p1[..., 1] + M[..., 1, 2]
        return np.stack([x, y], axis=-1)

    def to_fs(self, p2: np.ndarray, phi1) -> np.ndarray:
        """Map points p2 (..., 2) in S2 to S1 at phi1 (inverse of :meth:`to_cs`)."""
        M = self.M21(phi1)
        p2 = np.asarray(p2, dtype=float)
        dx, dy = p2[..., 0] - M[..., 0, 2], p2[..., 1] - M[..., 1, 2]
        x = M[..., 0, 0] * dx + M[..., 1, 0] * dy
        y = M[..., 0, 1] * dx + M[..., 1, 1] * dy
        return np.stack([x, y], axis=-1)

    def meshing_function(self, p1: np.ndarray, n1: np.ndarray, phi1) -> np.ndarray:
        """Normalised meshing function n . v12 for FS points p1 with unit normals n1 (S1).

        ``n1^T W21^T (dM21/dphi1) r1`` divided by the speed of the point, so the value is the
        cosine of the angle between normal and relative velocity (dimensionless, in [-1, 1]).
        Zero where the FS profile touches its envelope.
        """
        M, D = self.M21(phi1), self.dM21(phi1)
        p1, n1 = np.asarray(p1, float), np.asarray(n1, float)
        vx = D[..., 0, 0] * p1[..., 0] + D[..., 0, 1] * p1[..., 1] + D[..., 0, 2]
        vy = D[..., 1, 0] * p1[..., 0] + D[..., 1, 1] * p1[..., 1] + D[..., 1, 2]
        # velocity back in S1 (W^T v), dotted with the S1 normal
        wx = M[..., 0, 0] * vx + M[..., 1, 0] * vy
        wy = M[..., 0, 1] * vx + M[..., 1, 1] * vy
        speed = np.hypot(wx, wy)
        return (n1[..., 0] * wx + n1[..., 1] * wy) / np.where(speed > 0, speed, 1.0)


@lru_cache(maxsize=64)
def _b_cached(r_m: float, a: float) -> float:
    return perimeter_preserving_b(r_m, a)
