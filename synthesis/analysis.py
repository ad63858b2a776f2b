"""Planar meshing analysis with rigid teeth under the exact kinematics.

For phi1 over [-90, 90] deg the right flank of FS tooth 0 is placed in the CS frame and its
signed clearance to the right side of CS tooth space 0 is taken at dense flank samples. By the
symmetry of the elliptical generator the left flank at phi1 is the mirror image of the right
flank at -phi1, so this one sweep covers both flanks over [0, 90] deg.

Points of both flanks are classed by radius into addendum (convex), pitch blend and dedendum
(concave). Contact points are local minima of the clearance along the flank below the contact
tolerance, found separately for each pairing, as in the paper's table:

* ``primary``: FS addendum on CS addendum (convex on convex, the lambda = 1/2 S-tooth contact);
* ``fs_addendum_on_cs_dedendum`` and ``cs_addendum_on_fs_dedendum``: a convex flank on a concave
  one, the secondary (conjugate) contact near the major axis;
* ``pitch_zone``: either point lies in a pitch blend (the transition across a pitch circle),
  where the S-profile turns from convex to concave;
* ``dedendum_on_dedendum``: never expected; reported if it occurs.

Linked from one phi1 to the next the contact points form tracks. From them: meshing intervals
(phi1 ranges in [0, 90] deg with contact), double-point meshing (two contact points on one FS
flank at one phi1) and re-entry meshing (a flank point crossed twice by the contact point).
Teeth in mesh count FS teeth, each at its own phi1, whose smaller flank clearance is below the
loaded-contact threshold (3 um in the paper).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from scipy.signal import find_peaks

from .curves import Chain, Curve
from .designs import Design
from .profiles import ToothSide
# largest move of a contact point along the flank between two phi1 steps of one track: the
# fastest measured (the secondary contact leaving the FS tip) is about 25 um per 0.25 deg
MAX_JUMP_MM = 0.03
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


@dataclass
class ContactTrack:
    """A contact point followed over phi1 (deg) on the FS flank (s in mm, gap in mm)."""

    pairing: str
    phi1: list[float] = field(default_factory=list)
    s: list[float] = field(default_factory=list)
    gap: list[float] = field(default_factory=list)

    @property
    def interval(self) -> tuple[float, float]:
        return self.phi1[0], self.phi1[-1]


@dataclass
class MeshingAnalysis:
    """Planar meshing analysis of one design (angles in deg, clearances in um, flank s in mm)."""

    phi1_deg: np.ndarray
    clearance_um: np.ndarray
    tracks: list[ContactTrack]
    intervals_deg: dict[str, list[list[float]]]
    meshing_intervals_deg: list[list[float]]
    double_point_deg: list[list[float]]
    reentry_flank_mm: list[list[float]]
    min_clearance_um: float
    min_clearance_phi1_deg: float
    tooth_phi1_deg: np.ndarray
    tooth_clearance_um: np.ndarray
    tooth_clearance_right_um: np.ndarray
    tooth_clearance_left_um: np.ndarray
    teeth_in_mesh_sector: int
    teeth_in_mesh_full: int
    flank_s_mm: dict[str, list[float]]
    settings: dict

    @property
    def active_angle_deg(self) -> float:
        return float(sum(b - a for a, b in self.meshing_intervals_deg))

    def summary(self) -> dict:
        r = lambda v, n=3: [[round(a, n), round(b, n)] for a, b in v]  # noqa: E731
        return {
            "meshing_intervals_deg": r(self.meshing_intervals_deg),
            "active_angle_deg": round(self.active_angle_deg, 3),
            "intervals_by_pairing_deg": {k: r(v) for k, v in self.intervals_deg.items()},
            # convex flank on a concave one, either way round: the paper's secondary interval
            "secondary_intervals_deg": r(_merge([tuple(iv) for k in ("fs_addendum_on_cs_dedendum",
                                                                      "cs_addendum_on_fs_dedendum")
                                                 for iv in self.intervals_deg[k]], gap=0.0)),
            "teeth_in_mesh_sector": self.teeth_in_mesh_sector,
            "teeth_in_mesh_full": self.teeth_in_mesh_full,
            "double_point_phi1_deg": r(self.double_point_deg),
            "reentry_count": len(self.reentry_flank_mm),
            "reentry_flank_mm": r(self.reentry_flank_mm, 4),
            "min_clearance_um": round(self.min_clearance_um, 4),
            "min_clearance_phi1_deg": round(self.min_clearance_phi1_deg, 3),
            "contact_tracks": [
                {"pairing": t.pairing, "phi1_deg": [round(t.phi1[0], 3), round(t.phi1[-1], 3)],
                 "flank_mm": [round(min(t.s), 4), round(max(t.s), 4)]} for t in self.tracks],
            "flank_pieces_mm": {k: [round(a, 4), round(b, 4)] for k, (a, b) in self.flank_s_mm.items()},
            "settings": self.settings,
        }


ADDENDUM, PITCH, DEDENDUM = 0, 1, 2


def _zone(R: np.ndarray, r_p: float, side, outward: bool) -> np.ndarray:
    """Zone of points at radius R (mm): addendum, pitch blend or dedendum of ``side``."""
    h_a, h_d = side.blend_um * 1e-3, side.blend_dedendum_um * 1e-3
    above = R >= r_p + h_a if outward else R <= r_p - h_a
    below = R <= r_p - h_d if outward else R >= r_p + h_d
    return np.where(above, ADDENDUM, np.where(below, DEDENDUM, PITCH))


class _Sweeper:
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


def _pairing(fs_zone: int, cs_zone: int) -> str:
    if fs_zone == PITCH or cs_zone == PITCH:
        return "pitch_zone"
    return {(ADDENDUM, ADDENDUM): "primary", (ADDENDUM, DEDENDUM): "fs_addendum_on_cs_dedendum",
            (DEDENDUM, ADDENDUM): "cs_addendum_on_fs_dedendum",
            (DEDENDUM, DEDENDUM): "dedendum_on_dedendum"}[(int(fs_zone), int(cs_zone))]


def contact_points(d: np.ndarray, s: np.ndarray, tol: float, prominence: float = 5e-5,
                   piece: np.ndarray | None = None) -> np.ndarray:
    """Contact points of one clearance profile d(s) (mm): local minima below ``tol``.

    Each run of samples below the tolerance holds at least its lowest point; further minima in
    the run count when they stand out by ``prominence`` (mm) from the rise between them. Points
    are parabola-refined where the three samples around the minimum lie on one smooth piece
    (``piece``: piece index per sample); at a corner, such as the tip edge, d(s) has a kink and
    the sample itself is kept. Returns rows (s, gap, sample index).
    """
    below = d < tol
    if not below.any():
        return np.zeros((0, 3))
    out = []
    for a, b in _runs(below):
        seg = d[a:b + 1]
        idx = set(find_peaks(-seg, prominence=prominence)[0].tolist()) | {int(np.argmin(seg))}
        for j in sorted(idx):
            i = a + j
            si, gi = s[i], d[i]
            smooth = piece is None or (0 < i < len(d) - 1 and piece[i - 1] == piece[i] == piece[i + 1])
            if 0 < i < len(d) - 1 and smooth:
                y0, y1, y2 = d[i - 1], d[i], d[i + 1]
                den = y0 - 2.0 * y1 + y2
                if den > 0:
                    delta = 0.5 * (y0 - y2) / den
                    si = s[i] + delta * (s[i + 1] - s[i] if delta > 0 else s[i] - s[i - 1])
                    gi = y1 - 0.25 * (y0 - y2) * delta
            out.append((si, gi, i))
    return np.array(out)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.diff(np.r_[0, mask.astype(int), 0])
    return list(zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1))


def _link(phi1_deg: np.ndarray, contacts: list[np.ndarray], pairing: str,
          max_jump_mm: float) -> list[ContactTrack]:
    """Link contact points of successive phi1 into tracks (nearest point within max_jump)."""
    tracks: list[ContactTrack] = []
    live: list[ContactTrack] = []
    for ph, cp in zip(phi1_deg, contacts):
        nxt, used = [], set()
        for tr in live:
            if len(cp) == 0:
                continue
            j = int(np.argmin(np.abs(cp[:, 0] - tr.s[-1])))
            if j not in used and abs(cp[j, 0] - tr.s[-1]) < max_jump_mm:
                used.add(j)
                tr.phi1.append(float(ph))
                tr.s.append(float(cp[j, 0]))
                tr.gap.append(float(cp[j, 1]))
                nxt.append(tr)
        for j in range(len(cp)):
            if j not in used:
                tr = ContactTrack(pairing, [float(ph)], [float(cp[j, 0])], [float(cp[j, 1])])
                tracks.append(tr)
                nxt.append(tr)
        live = nxt
    return tracks


def _merge(intervals: list[tuple[float, float]], gap: float) -> list[list[float]]:
    out: list[list[float]] = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + gap:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return out


def _bisect_edge(inside, lo: float, hi: float, rising: bool, tol_deg: float = 1e-5) -> float:
    """phi1 (deg) in [lo, hi] where ``inside`` switches (off -> on if rising, on -> off if not)."""
    while hi - lo > tol_deg:
        mid = 0.5 * (lo + hi)
        if inside(mid) == rising:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def _refined_intervals(grid_deg: np.ndarray, on: np.ndarray, inside, lo_deg: float, hi_deg: float,
                       step: float) -> list[list[float]]:
    out = []
    for a, b in _runs(on):
        start, end = grid_deg[a], grid_deg[b]
        if start > lo_deg:
            start = _bisect_edge(inside, start - step, start, rising=True)
        if end < hi_deg:
            end = _bisect_edge(inside, end, end + step, rising=False)
        out.append([float(start), float(end)])
    return out


def _reentry(tracks: list[ContactTrack], bin_mm: float = 0.001, min_bins: int = 3) -> list[list[float]]:
    """Flank intervals (mm) crossed by the contact point at two separate times.

    Each monotone part of a track (split where the contact point reverses along the flank) is
    one pass over the flank points it covers; points with two or more passes re-enter contact.
    """
    passes_parts = []
    for t in tracks:
        s = np.asarray(t.s)
        if len(s) < 2:
            continue
        ds = np.sign(np.diff(s))
        ds[ds == 0] = 1
        cut = np.nonzero(ds[1:] != ds[:-1])[0] + 1
        bounds = np.r_[0, cut, len(s) - 1]
        for a, b in zip(bounds[:-1], bounds[1:]):
            passes_parts.append(sorted((s[a], s[b])))
    if not passes_parts:
        return []
    lo = min(p[0] for p in passes_parts)
    hi = max(p[1] for p in passes_parts)
    bins = np.arange(lo, hi + bin_mm, bin_mm)
    passes = np.zeros(len(bins), int)
    for a, b in passes_parts:
        passes[(bins >= a) & (bins <= b)] += 1
    return [[float(bins[a]), float(bins[b])] for a, b in _runs(passes >= 2) if b - a + 1 >= min_bins]


def analyse(design: Design, *, step_deg: float = 0.25, contact_tol_um: float = 1.0,
            mesh_tol_um: float = 3.0, sector_deg: float = 90.0, spacing_um: float = 1.0,
            distinct_um: float = 10.0) -> MeshingAnalysis:
    """Planar meshing analysis of one design.

    Parameters
    ----------
    step_deg : float
        phi1 step (deg) of the sweep; interval ends are refined by bisection to 1e-5 deg.
    contact_tol_um : float
        Clearance (um) below which a local minimum counts as a contact point.
    mesh_tol_um : float
        Clearance (um) below which a tooth counts as in mesh (loaded contact, paper: 3 um).
    spacing_um : float
        Spacing of the flank samples (um); minima are refined by a parabola.
    distinct_um : float
        Two contact points closer than this along the flank (um) are one point.
    """
    gear = design.gear
    sw = _Sweeper(design, spacing_um)
    fl = sw.flank
    tol = contact_tol_um * 1e-3
    grid = np.arange(-90.0, 90.0 + step_deg / 2, step_deg)
    # screen with every 10th sample: the distance changes at most as fast as s (|dd/ds| <= 1), so
    # the true minimum lies at most half a coarse spacing below the coarse one; a factor 2 spare
    stride = 10
    coarse = sw.clearance(np.radians(grid), stride=stride)
    clearance = coarse.copy()
    contacts = {k: [np.zeros((0, 2)) for _ in grid] for k in PAIRINGS}
    near = np.nonzero(coarse < 2.0 * (tol + 0.5 * stride * spacing_um * 1e-3))[0]
    for k0 in range(0, len(near), 48):
        idx = near[k0:k0 + 48]
        d, cs_zone = sw(np.radians(grid[idx]))
        clearance[idx] = d.min(axis=1)
        for i, row, zrow in zip(idx, d, cs_zone):
            for k, v in sw.contacts(row, zrow, tol).items():
                contacts[k][i] = v

    def contacts_at(ph_deg: float) -> dict[str, np.ndarray]:
        d, z = sw(np.radians([ph_deg]))
        return sw.contacts(d[0], z[0], tol)

    def n_distinct(cps: list[np.ndarray]) -> int:
        s = np.sort(np.concatenate([c[:, 0] for c in cps])) if cps else np.zeros(0)
        return int(len(s) and 1 + np.count_nonzero(np.diff(s) > distinct_um * 1e-3))

    work = grid >= 0.0
    g = grid[work]
    tracks, intervals = [], {}
    for k in PAIRINGS:
        cps = [c for c, w in zip(contacts[k], work) if w]
        tracks += _link(g, cps, k, max_jump_mm=MAX_JUMP_MM)
        on = np.array([len(c) > 0 for c in cps])
        intervals[k] = _refined_intervals(g, on, lambda ph, k=k: len(contacts_at(ph)[k]) > 0,
                                          0.0, 90.0, step_deg)
    meshing = _merge([tuple(iv) for v in intervals.values() for iv in v], gap=0.0)
    n_pts = np.array([n_distinct([contacts[k][i] for k in PAIRINGS]) for i in np.nonzero(work)[0]])
    double = _refined_intervals(g, n_pts >= 2, lambda ph: n_distinct(list(contacts_at(ph).values())) >= 2,
                                0.0, 90.0, step_deg)
    i_min = int(np.argmin(clearance))
    fine = np.clip(grid[i_min] + np.linspace(-step_deg, step_deg, 41), -90.0, 90.0)
    cl_fine = sw.clearance(np.radians(fine))
    # teeth in mesh: every FS tooth at its own phi1, both flanks (left flank = mirror at -phi1);
    # the double wave repeats every 180 deg, so fold phi1 into [-90, 90]
    ph_t = np.degrees(gear.tooth_phi1(np.arange(gear.z_f)))
    fold = (ph_t + 90.0) % 180.0 - 90.0
    right = sw.clearance(np.radians(fold)) * 1e3
    left = sw.clearance(np.radians(-fold)) * 1e3
    tooth_clear = np.minimum(right, left)
    in_mesh = tooth_clear < mesh_tol_um
    sector = (ph_t % 360.0) < sector_deg
    pieces = {}
    for k, name in enumerate(fl.names[1:], start=1):
        s_k = fl.s[fl.piece == k]
        pieces[name] = [float(s_k.min()), float(s_k.max())]
    return MeshingAnalysis(
        phi1_deg=grid, clearance_um=clearance * 1e3, tracks=tracks, intervals_deg=intervals,
        meshing_intervals_deg=meshing, double_point_deg=double, reentry_flank_mm=_reentry(tracks),
        min_clearance_um=float(cl_fine.min() * 1e3), min_clearance_phi1_deg=float(fine[np.argmin(cl_fine)]),
        tooth_phi1_deg=ph_t % 360.0, tooth_clearance_um=tooth_clear,
        tooth_clearance_right_um=right, tooth_clearance_left_um=left,
        teeth_in_mesh_sector=int(np.count_nonzero(in_mesh & sector)),
        teeth_in_mesh_full=int(np.count_nonzero(in_mesh)), flank_s_mm=pieces,
        settings={"step_deg": step_deg, "contact_tolerance_um": contact_tol_um,
                  "mesh_tolerance_um": mesh_tol_um, "flank_spacing_um": spacing_um},
    )


def band_spots(design: Design, engage_um: float, within_um: float, spacing_um: float = 1.0
               ) -> dict[tuple[int, str], tuple[np.ndarray, np.ndarray, int]]:
    """Where the loaded contact bands will lie: for every FS tooth and side whose rigid clearance
    at its phi1 is below ``engage_um``, the flank samples whose clearance is within ``within_um``
    of that tooth's smallest (the bands spread from the minima as the load closes the gap), as
    ``(fs_points, cs_points, cs_space)``: the samples in the FS side frame, their feet on the CS
    side (CS frame, the reference tooth space), both (n, 2) in mm, and the CS tooth space that
    foot lies in. With z_c - z_f = 2 the FS falls one CS space behind per half turn of the wave
    generator, so FS tooth i at phi1 meets space i + floor((phi1 + 90 deg) / 180 deg): checked
    against the paper preset's loaded bands, whose points lie within 0.4-0.8 um of these feet.
    Left flanks are the mirror images of the right flank at -phi1, as in :func:`analyse`."""
    gear = design.gear
    sw = _Sweeper(design, spacing_um)
    pts = sw.flank.points
    unfolded = np.degrees(gear.tooth_phi1(np.arange(gear.z_f)))
    ph = (unfolded + 90.0) % 180.0 - 90.0
    space = (np.arange(gear.z_f) + np.floor((unfolded + 90.0) / 180.0).astype(int)) % gear.z_c
    mirror = np.array([-1.0, 1.0])
    out = {}
    for side, sign in (("right", 1.0), ("left", -1.0)):
        p2 = sw.kin.to_cs(pts[None, :, :], np.radians(sign * ph)[:, None])
        d, piece, t = sw.chain.signed_distance(p2, near=0.03)
        for i in np.nonzero(d.min(axis=1) < engage_um * 1e-3)[0]:
            sel = np.nonzero(d[i] < d[i].min() + within_um * 1e-3)[0]
            foot = np.empty((len(sel), 2))
            for k, c in enumerate(sw.pieces):
                on = piece[i, sel] == k
                if on.any():
                    foot[on] = c(t[i, sel][on])
            fs, cs = pts[sel], foot
            if side == "left":
                fs, cs = fs * mirror, cs * mirror
            out[(int(i), side)] = (fs, cs, int(space[i]))
    return out
