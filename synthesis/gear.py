"""Basic gear data of a strain wave gear pair: radii and the exact kinematics."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .kinematics import Kinematics


@dataclass(frozen=True)
class Gear:
    """Basic data of the flexspline (FS) / circular spline (CS) pair.

    Parameters
    ----------
    m : float
        Module (mm).
    z_f, z_c : int
        Tooth counts; ``z_c - z_f = 2`` for the double-wave elliptical generator.
    w0 : float
        Radial deformation coefficient (the wave generator stretches the neutral layer to
        ``a = r_m + w0 m`` on its major axis).
    ha, hf : float
        Addendum and dedendum coefficients h_a*, h_f*.
    rim_thickness : float
        FS rim thickness s under the teeth (mm); the neutral layer is mid-rim.
    """

    m: float
    z_f: int
    z_c: int
    w0: float
    ha: float
    hf: float
    rim_thickness: float

    @property
    def r_pf(self) -> float:
        """FS pitch radius (mm)."""
        return self.m * self.z_f / 2.0

    @property
    def r_pc(self) -> float:
        """CS pitch radius (mm)."""
        return self.m * self.z_c / 2.0

    @property
    def r_af(self) -> float:
        """FS tip radius (mm)."""
        return self.r_pf + self.ha * self.m

    @property
    def r_ff(self) -> float:
        """FS root radius (mm)."""
        return self.r_pf - self.hf * self.m

    @property
    def r_ac(self) -> float:
        """CS tip radius (mm), internal teeth."""
        return self.r_pc - self.ha * self.m

    @property
    def r_fc(self) -> float:
        """CS root radius (mm)."""
        return self.r_pc + self.hf * self.m

    @property
    def r_m(self) -> float:
        """Radius of the undeformed FS neutral layer (mm), mid-rim."""
        return self.r_ff - self.rim_thickness / 2.0

    @property
    def a(self) -> float:
        """Semi-major axis of the deformed neutral curve (mm)."""
        return self.r_m + self.w0 * self.m

    @cached_property
    def kinematics(self) -> Kinematics:
        return Kinematics(self.r_m, self.a, self.z_f, self.z_c)

    @property
    def theta_max(self) -> float:
        """Rack parameter (rad) at which the rack addendum reaches h_a* m."""
        return float(np.arccos(1.0 - 2.0 * self.ha / self.w0))

    def tooth_phi1(self, indices) -> np.ndarray:
        """phi1 (rad) of FS teeth ``indices``: tooth i sits at undeformed angle 2 pi i / z_f."""
        phi = 2.0 * np.pi * np.asarray(indices, dtype=float) / self.z_f
        return self.kinematics.phi1_from_phi(phi)
