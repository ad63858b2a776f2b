"""The clearance sweep of the planar analysis: the FS flank placed in the CS frame at given phi1.

Dense samples of the working pieces of one FS flank (:class:`FlankSamples`) are carried into the
CS frame by the exact kinematics, and their signed clearance to the right side of CS tooth space
0 is taken (:class:`Sweeper`). Either partner of a contact point is classed by radius into
addendum (convex), pitch blend or dedendum (concave), which names the contact's pairing
(:data:`PAIRINGS`). Units: mm, phi1 in rad where the argument says ``_rad``, in deg otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .curves import Chain, Curve
from .designs import Design
from .profiles import ToothSide
from .tracks import contact_points

PAIRINGS = ("primary", "fs_addendum_on_cs_dedendum", "cs_addendum_on_fs_dedendum", "pitch_zone",
            "dedendum_on_dedendum")


@dataclass
class FlankSamples:
    """Dense samples of the working pieces of one FS flank, with arc length s (mm) from the root."""

    points: np.ndarray
    s: np.ndarray
    piece: np.ndarray
    names: tuple[str, ...] = ()  # piece index -> name (index 0, the root land, is not sampled)

    @classmethod
    def of(cls, side: ToothSide, spacing_um: float = 1.0) -> "FlankSamples":
        pts, ss, pc, s0 = [], [], [], 0.0
        for k, c in enumerate(side.pieces[1:], start=1):
            L = c.length()
            n = max(8, int(np.ceil(L / (spacing_um * 1e-3))) + 1)
            t = np.linspace(0.0, 1.0, n)[(1 if k > 1 else 0):]
            pts.append(c(t))
            ss.append(s0 + _arc_coordinate(c, t))
            pc.append(np.full(len(t), k))
            s0 += L
        return cls(np.vstack(pts), np.concatenate(ss), np.concatenate(pc), tuple(c.name for c in side.pieces))


def _arc_coordinate(c: Curve, t: np.ndarray) -> np.ndarray:
    u = np.linspace(0.0, 1.0, 2001)
    p = c(u)
    cum = np.r_[0.0, np.cumsum(np.hypot(*np.diff(p, axis=0).T))]
    return np.interp(t, u, cum)


ADDENDUM, PITCH, DEDENDUM = 0, 1, 2


def _zone(R: np.ndarray, r_p: float, side, outward: bool) -> np.ndarray:
    """Zone of points at radius R (mm): addendum, pitch blend or dedendum of ``side``."""
    h_a, h_d = side.blend_um * 1e-3, side.blend_dedendum_um * 1e-3
    above = R >= r_p + h_a if outward else R <= r_p - h_a
    below = R <= r_p - h_d if outward else R >= r_p + h_d
    return np.where(above, ADDENDUM, np.where(below, DEDENDUM, PITCH))


class Sweeper:
    """Clearance of the FS flank samples to the CS side at given phi1, with contact zones.

    Flank points are told apart by radius: addendum beyond the pitch blend, dedendum inside it,
    and the pitch zone (the blend across the pitch circle) in between.
    """

    def __init__(self, design: Design, spacing_um: float):
        gear = design.gear
        self.kin = gear.kinematics
        self.flank = FlankSamples.of(design.fs, spacing_um)
        self.pieces = design.cs.pieces
        self.chain = Chain(self.pieces)
        R_fs = np.hypot(self.flank.points[:, 0], self.flank.points[:, 1] + gear.r_m)
        self.fs_zone = _zone(R_fs, gear.r_pf, design.fs, outward=True)
        self.r_pc, self.cs_side = gear.r_pc, design.cs

    def __call__(self, phi1_rad: np.ndarray, stride: int = 1) -> tuple[np.ndarray, np.ndarray | None]:
        """Signed clearance (mm) and the zone of the CS foot, shape (n_phi, n_samples)."""
        pts = self.flank.points[::stride]
        p2 = self.kin.to_cs(pts[None, :, :], np.asarray(phi1_rad)[:, None])
        d, piece, t = self.chain.signed_distance(p2, near=0.03)
        if stride > 1:
            return d, None
        foot_R = np.empty(d.shape)
        for k, c in enumerate(self.pieces):
            sel = piece == k
            foot_R[sel] = np.hypot(*c(t[sel]).T)
        return d, _zone(foot_R, self.r_pc, self.cs_side, outward=False)

    def clearance(self, phi1_rad: np.ndarray, stride: int = 1) -> np.ndarray:
        """Smallest signed clearance (mm) over the flank at each phi1 (every ``stride``-th sample)."""
        return self(phi1_rad, stride)[0].min(axis=1)

    def contacts(self, d_row: np.ndarray, cs_zone_row: np.ndarray, tol: float) -> dict[str, np.ndarray]:
        """Contact points (s, gap) of one clearance profile, grouped by pairing."""
        cp = contact_points(d_row, self.flank.s, tol, piece=self.flank.piece)
        out = {k: [] for k in PAIRINGS}
        for si, gi, i in cp:
            out[_pairing(self.fs_zone[int(i)], cs_zone_row[int(i)])].append((si, gi))
        return {k: np.array(v).reshape(-1, 2) for k, v in out.items()}

    def contacts_at(self, phi1_deg: float, tol: float) -> dict[str, np.ndarray]:
        """Contact points (s, gap) at one phi1 (deg), grouped by pairing."""
        d, z = self(np.radians([phi1_deg]))
        return self.contacts(d[0], z[0], tol)


def _pairing(fs_zone: int, cs_zone: int) -> str:
    if fs_zone == PITCH or cs_zone == PITCH:
        return "pitch_zone"
    return {(ADDENDUM, ADDENDUM): "primary", (ADDENDUM, DEDENDUM): "fs_addendum_on_cs_dedendum",
            (DEDENDUM, ADDENDUM): "cs_addendum_on_fs_dedendum",
            (DEDENDUM, DEDENDUM): "dedendum_on_dedendum"}[(int(fs_zone), int(cs_zone))]

