"""Linear elastic materials and the plane idealisation (units: MPa)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """Isotropic linear elastic material.

    Parameters
    ----------
    E : float
        Young's modulus (MPa).
    nu : float
        Poisson's ratio.
    """

    E: float
    nu: float

    def lame(self, plane: str = "strain") -> tuple[float, float]:
        """Lame parameters (lambda, mu) in MPa for ``plane`` = "strain" or "stress".

        Plane stress uses the reduced lambda* = 2 lambda mu / (lambda + 2 mu).
        """
        lam = self.E * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))
        mu = self.E / (2.0 * (1.0 + self.nu))
        if plane == "strain":
            return lam, mu
        if plane == "stress":
            return 2.0 * lam * mu / (lam + 2.0 * mu), mu
        raise ValueError(f"plane must be 'strain' or 'stress', not {plane!r}")

    def contact_modulus(self, other: "Material", plane: str = "strain") -> float:
        """Hertz contact modulus E* (MPa): 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 in plane strain,
        1/E1 + 1/E2 in plane stress."""
        if plane == "strain":
            return 1.0 / ((1 - self.nu**2) / self.E + (1 - other.nu**2) / other.E)
        return 1.0 / (1.0 / self.E + 1.0 / other.E)


STEEL = Material(206_000.0, 0.3)
