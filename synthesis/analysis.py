"""Planar meshing analysis with rigid teeth under the exact kinematics.

For phi1 over [-90, 90] deg the right flank of FS tooth 0 is placed in the CS frame and its
signed clearance to the right side of CS tooth space 0 is taken at dense flank samples. By the
symmetry of the elliptical generator the left flank at phi1 is the mirror image of the right
flank at -phi1, so this one sweep covers both flanks over [0, 90] deg.

Contact points are local minima of the clearance along the flank that lie below the contact
tolerance; linked from one phi1 to the next they form contact tracks. From the tracks:

* meshing intervals: the phi1 ranges of the right (working) flank's tracks in [0, 90] deg;
* double-point meshing: phi1 where two tracks are active on the flank at once;
* re-entry meshing: flank points crossed twice by the contact point (enter, leave, re-enter).

Teeth in mesh count FS teeth, each at its own phi1, whose smaller flank clearance is below the
loaded-contact threshold (3 um in the paper).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .curves import Curve, signed_distance
from .designs import Design
from .profiles import ToothSide

PIECE_NAMES = ("root_land", "fillet", "dedendum", "addendum", "tip_land")


@dataclass
class FlankSamples:
    """Dense samples of the working pieces of one FS flank, with arc-length coordinate s."""

    points: np.ndarray
    s: np.ndarray
    piece: np.ndarray
    curves: list[Curve]

    @classmethod
    def of(cls, side: ToothSide, spacing_um: float = 0.5) -> "FlankSamples":
        pts, ss, pc, s0 = [], [], [], 0.0
        pieces = side.pieces[1:]
        for k, c in enumerate(pieces, start=1):
            L = c.length()
            n = max(8, int(np.ceil(L / (spacing_um * 1e-3))) + 1)
            t = np.linspace(0.0, 1.0, n)
            if k > 1:
                t = t[1:]
            pts.append(c(t))
            ss.append(s0 + _arc_coordinate(c, t))
            pc.append(np.full(len(t), k))
            s0 += L
        return cls(np.vstack(pts), np.concatenate(ss), np.concatenate(pc), pieces)


def _arc_coordinate(c: Curve, t: np.ndarray) -> np.ndarray:
    p = c(np.linspace(0.0, 1.0, 2001))
    cum = np.r_[0.0, np.cumsum(np.hypot(*np.diff(p, axis=0).T))]
    return np.interp(t, np.linspace(0.0, 1.0, 2001), cum)


@dataclass
class ContactTrack:
    """A contact point followed over phi1 on one flank."""

    phi1: list[float] = field(default_factory=list)
    s: list[float] = field(default_factory=list)
    gap: list[float] = field(default_factory=list)
    piece: list[int] = field(default_factory=list)

    @property
    def interval(self) -> tuple[float, float]:
        return self.phi1[0], self.phi1[-1]


@dataclass
class MeshingAnalysis:
    """Results of the planar meshing analysis of one design (angles in deg, lengths in um/mm)."""

    phi1_deg: np.ndarray
    clearance_um: np.ndarray
    contacts: list[np.ndarray]
    tracks: list[ContactTrack]
    meshing_intervals_deg: list[list[float]]
    double_point_deg: list[list[float]]
    reentry_flank_mm: list[list[float]]
    min_clearance_um: float
    min_clearance_phi1_deg: float
    tooth_phi1_deg: np.ndarray
    tooth_clearance_um: np.ndarray
    teeth_in_mesh_sector: int
    teeth_in_mesh_full: int
    flank_length_mm: float

    @property
    def active_angle_deg(self) -> float:
        return float(sum(b - a for a, b in self.meshing_intervals_deg))

    def summary(self) -> dict:
        return {
            "meshing_intervals_deg": [[round(a, 3), round(b, 3)] for a, b in self.meshing_intervals_deg],
            "active_angle_deg": round(self.active_angle_deg, 3),
            "teeth_in_mesh_sector": self.teeth_in_mesh_sector,
            "teeth_in_mesh_full": self.teeth_in_mesh_full,
            "double_point_phi1_deg": [[round(a, 3), round(b, 3)] for a, b in self.double_point_deg],
            "reentry_count": len(self.reentry_flank_mm),
            "reentry_flank_mm": [[round(a, 4), round(b, 4)] for a, b in self.reentry_flank_mm],
            "min_clearance_um": round(self.min_clearance_um, 4),
            "min_clearance_phi1_deg": round(self.min_clearance_phi1_deg, 3),
            "contact_tracks": [
                {"phi1_deg": [round(t.phi1[0], 3), round(t.phi1[-1], 3)],
                 "flank_mm": [round(min(t.s), 4), round(max(t.s), 4)],
                 "fs_pieces": sorted({PIECE_NAMES[p] for p in t.piece})}
                for t in self.tracks
            ],
        }


def flank_clearance(design: Design, flank: FlankSamples, cs_chain: list[Curve],
                    phi1: np.ndarray) -> np.ndarray:
    """Signed clearance (mm) of every flank sample to the CS side at every phi1 (rad)."""
    kin = design.gear.kinematics
    p2 = kin.to_cs(flank.points[None, :, :], np.asarray(phi1)[:, None])
    d, _, _ = signed_distance(p2, cs_chain, near=0.03)
    return d


def contact_points(d: np.ndarray, s: np.ndarray, tol: float) -> np.ndarray:
    """Contact points of one clearance profile d(s): local minima below ``tol`` (mm).

    A run of samples below the tolerance is one contact; its point is the parabola-refined
    minimum. Returns rows (s, gap, sample index).
    """
    below = d < tol
    if not below.any():
        return np.zeros((0, 3))
    edges = np.diff(np.r_[0, below.astype(int), 0])
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    out = []
    for a, b in zip(starts, ends):
        i = a + int(np.argmin(d[a:b]))
        si, gi = s[i], d[i]
        if 0 < i < len(d) - 1:
            y0, y1, y2 = d[i - 1], d[i], d[i + 1]
            den = y0 - 2 * y1 + y2
            if den > 0:
                delta = 0.5 * (y0 - y2) / den
                h = s[i + 1] - s[i] if delta > 0 else s[i] - s[i - 1]
                si, gi = s[i] + delta * h, y1 - 0.25 * (y0 - y2) * delta
        out.append((si, gi, i))
    return np.array(out)


def _link_tracks(phi1_deg: np.ndarray, contacts: list[np.ndarray], piece: np.ndarray,
                 max_jump_mm: float) -> list[ContactTrack]:
    tracks: list[ContactTrack] = []
    open_tracks: list[ContactTrack] = []
    for ph, cp in zip(phi1_deg, contacts):
        still_open = []
        used = set()
        for tr in open_tracks:
            if len(cp) == 0:
                continue
            j = int(np.argmin(np.abs(cp[:, 0] - tr.s[-1])))
            if j not in used and abs(cp[j, 0] - tr.s[-1]) < max_jump_mm:
                used.add(j)
                tr.phi1.append(float(ph))
                tr.s.append(float(cp[j, 0]))
                tr.gap.append(float(cp[j, 1]))
                tr.piece.append(int(piece[int(cp[j, 2])]))
                still_open.append(tr)
        for j in range(len(cp)):
            if j not in used:
                tr = ContactTrack([float(ph)], [float(cp[j, 0])], [float(cp[j, 1])], [int(piece[int(cp[j, 2])])])
                tracks.append(tr)
                still_open.append(tr)
        open_tracks = still_open
    return tracks


def _merge(intervals: list[tuple[float, float]], gap: float) -> list[list[float]]:
    out: list[list[float]] = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + gap:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return out


def _reentry(tracks: list[ContactTrack], bin_mm: float = 0.001) -> list[list[float]]:
    """Flank intervals crossed by the contact point at two separate times."""
    if not tracks:
        return []
    s_all = np.concatenate([t.s for t in tracks])
    bins = np.arange(s_all.min(), s_all.max() + bin_mm, bin_mm)
    passes = np.zeros(len(bins), int)
    for t in tracks:
        s = np.asarray(t.s)
        if len(s) == 1:
            continue
        # split the track where its direction along the flank reverses: each monotone part is one pass
        ds = np.sign(np.diff(s))
        ds[ds == 0] = 1
        cut = np.nonzero(ds[1:] != ds[:-1])[0] + 1
        for part in np.split(np.arange(len(s)), cut + 0):
            lo_i, hi_i = part[0], min(part[-1] + 1, len(s) - 1)
            lo, hi = sorted((s[lo_i], s[hi_i]))
            passes[(bins >= lo) & (bins <= hi)] += 1
    multi = passes >= 2
    edges = np.diff(np.r_[0, multi.astype(int), 0])
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    return [[float(bins[a]), float(bins[b - 1])] for a, b in zip(starts, ends) if b - a >= 3]


def analyse(design: Design, *, step_deg: float = 0.1, contact_tol_um: float = 0.5,
            mesh_tol_um: float = 3.0, sector_deg: float = 90.0) -> MeshingAnalysis:
    """Planar meshing analysis of one design.

    Parameters
    ----------
    step_deg : float
        phi1 step (deg) of the sweep; interval ends are then refined by bisection.
    contact_tol_um : float
        Clearance (um) below which a local minimum counts as a contact point.
    mesh_tol_um : float
        Clearance (um) below which a tooth counts as in mesh (loaded contact).
    """
    gear = design.gear
    flank = FlankSamples.of(design.fs)
    cs_chain = design.cs.pieces
    tol = contact_tol_um * 1e-3
    phi1_deg = np.arange(-90.0, 90.0 + step_deg / 2, step_deg)
    phi1 = np.radians(phi1_deg)
    contacts, clearance = [], np.empty(len(phi1))
    chunk = 64
    for k in range(0, len(phi1), chunk):
        d = flank_clearance(design, flank, cs_chain, phi1[k:k + chunk])
        clearance[k:k + chunk] = d.min(axis=1)
        contacts.extend(contact_points(row, flank.s, tol) for row in d)
    working = phi1_deg >= 0.0
    max_jump = 0.05
    tracks = _link_tracks(phi1_deg[working], [c for c, w in zip(contacts, working) if w],
                          flank.piece, max_jump)

    def has_contact(ph_deg: float) -> int:
        d = flank_clearance(design, flank, cs_chain, np.radians([ph_deg]))[0]
        return len(contact_points(d, flank.s, tol))

    # union of the tracks' phi1 ranges, then each end refined by bisection on "any contact"
    coarse = _merge([tr.interval for tr in tracks], gap=1.5 * step_deg)
    meshing = []
    for a, b in coarse:
        a = _refine_edge(has_contact, a - step_deg, a) if a > 0 else a
        b = _refine_edge(has_contact, b, b + step_deg, falling=True) if b < 90 else b
        meshing.append([a, b])
    double = _double_point(phi1_deg[working], [c for c, w in zip(contacts, working) if w], step_deg)
    i_min = int(np.argmin(clearance))
    # teeth in mesh: every FS tooth at its own phi1, both flanks (left flank = mirror at -phi1)
    idx = np.arange(gear.z_f)
    ph_t = gear.tooth_phi1(idx)
    ph_t = (ph_t + np.pi) % (2 * np.pi) - np.pi
    # the double wave repeats every 180 deg; fold into [-90, 90]
    ph_fold = np.where(ph_t > np.pi / 2, ph_t - np.pi, np.where(ph_t < -np.pi / 2, ph_t + np.pi, ph_t))
    right = flank_clearance(design, flank, cs_chain, ph_fold).min(axis=1)
    left = flank_clearance(design, flank, cs_chain, -ph_fold).min(axis=1)
    tooth_clear = np.minimum(right, left) * 1e3
    in_mesh = tooth_clear < mesh_tol_um
    deg_t = np.degrees(ph_t) % 360.0
    sector = (deg_t >= 0.0) & (deg_t < sector_deg)
    return MeshingAnalysis(
        phi1_deg=phi1_deg, clearance_um=clearance * 1e3, contacts=contacts, tracks=tracks,
        meshing_intervals_deg=meshing, double_point_deg=double, reentry_flank_mm=_reentry(tracks),
        min_clearance_um=float(clearance[i_min] * 1e3), min_clearance_phi1_deg=float(phi1_deg[i_min]),
        tooth_phi1_deg=deg_t, tooth_clearance_um=tooth_clear,
        teeth_in_mesh_sector=int(np.count_nonzero(in_mesh & sector)),
        teeth_in_mesh_full=int(np.count_nonzero(in_mesh)),
        flank_length_mm=float(flank.s[-1]),
    )


def _refine_edge(has_contact, lo: float, hi: float, falling: bool = False,
                 tol_deg: float = 1e-4) -> float:
    """Bisection for the phi1 (deg) where contact starts (or, ``falling``, ends) in [lo, hi]."""
    for _ in range(40):
        if hi - lo < tol_deg:
            break
        mid = 0.5 * (lo + hi)
        inside = has_contact(mid) > 0
        if inside != falling:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def _double_point(phi1_deg: np.ndarray, contacts: list[np.ndarray], step: float) -> list[list[float]]:
    multi = np.array([len(c) >= 2 for c in contacts])
    edges = np.diff(np.r_[0, multi.astype(int), 0])
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    return [[float(phi1_deg[a]), float(phi1_deg[b - 1])] for a, b in zip(starts, ends)]
