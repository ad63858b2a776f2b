"""The rigid elliptical wave generator: its contour and the signed distance to it.

The generator touches the flexspline's inner surface, not its neutral layer, so its contour is
the neutral ellipse (semi-axes a along Y, b along X, perimeter 2 pi r_m) offset inward by half
the rim thickness. An offset of an ellipse is not an ellipse; the distance to the offset curve is
the distance to the ellipse minus the offset, with the same normal, so it is exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synthesis.kinematics import perimeter_preserving_b


@dataclass(frozen=True)
class WaveGenerator:
    """Rigid contour: the ellipse (a along Y, b along X, mm) offset inward by ``offset`` (mm)."""

    a: float
    b: float
    offset: float

    @classmethod
    def inextensible(cls, r_m: float, w: float, offset: float) -> "WaveGenerator":
        """Generator that stretches a neutral circle r_m by w on its major axis, perimeter kept."""
        a = r_m + w
        return cls(a, perimeter_preserving_b(r_m, a), offset)

    def ellipse(self, t: np.ndarray) -> np.ndarray:
        """Neutral ellipse points at parametric angle t (from +Y towards +X)."""
        return np.stack([self.b * np.sin(t), self.a * np.cos(t)], axis=-1)

    def distance(self, x: np.ndarray, iterations: int = 12) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance (mm) of points x (P, 2) from the contour, positive outside, and the
        unit outward normal at the foot point."""
        a, b = self.a, self.b
        t = np.arctan2(x[:, 0] / b, x[:, 1] / a)
        for _ in range(iterations):
            s, c = np.sin(t), np.cos(t)
            E = np.stack([b * s, a * c], axis=1)
            dE = np.stack([b * c, -a * s], axis=1)
            r = E - x
            f = np.einsum("ij,ij->i", r, dE)
            fp = np.einsum("ij,ij->i", dE, dE) - np.einsum("ij,ij->i", r, E)
            t = t - f / fp
        s, c = np.sin(t), np.cos(t)
        E = np.stack([b * s, a * c], axis=1)
        n = np.stack([a * s, b * c], axis=1)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        d = np.einsum("ij,ij->i", x - E, n)
        return d + self.offset, n
