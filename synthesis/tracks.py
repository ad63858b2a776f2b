"""Contact points along a flank and what follows them over phi1: tracks, intervals, re-entry.

A clearance profile along the FS flank (mm, over flank arc length s) has its contact points at
the local minima below the contact tolerance (:func:`contact_points`). Linked from one phi1 to
the next they form tracks (:class:`ContactTrack`, :func:`link_tracks`); the phi1 ranges where a
condition holds on the sweep's grid become intervals with bisection-refined ends
(:func:`refined_intervals`), and flank points passed twice by the contact point are re-entry
meshing (:func:`reentry_intervals`). All of it works on plain arrays; the geometry behind the
clearance is :mod:`synthesis.sweep`'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from scipy.signal import find_peaks

# largest move of a contact point along the flank between two phi1 steps of one track: the
# fastest measured (the secondary contact leaving the FS tip) is about 25 um per 0.25 deg
MAX_JUMP_MM = 0.03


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
    """(first, last) index, both inclusive, of every run of True in ``mask``."""
    edges = np.diff(np.r_[0, mask.astype(int), 0])
    return list(zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1))


def link_tracks(phi1_deg: np.ndarray, contacts: list[np.ndarray], pairing: str,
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


def merge_intervals(intervals: list[tuple[float, float]], gap: float) -> list[list[float]]:
    """Union of intervals (a, b), those at most ``gap`` apart joined, in ascending order."""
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


def refined_intervals(grid_deg: np.ndarray, on: np.ndarray, inside, lo_deg: float, hi_deg: float,
                      step: float) -> list[list[float]]:
    """The runs of ``on`` over ``grid_deg`` as phi1 intervals (deg), their ends refined.

    An end inside (``lo_deg``, ``hi_deg``) is bisected within one grid ``step`` (deg) to where
    ``inside(phi1_deg)`` switches; an end on the range's bound stays there.
    """
    out = []
    for a, b in _runs(on):
        start, end = grid_deg[a], grid_deg[b]
        if start > lo_deg:
            start = _bisect_edge(inside, start - step, start, rising=True)
        if end < hi_deg:
            end = _bisect_edge(inside, end, end + step, rising=False)
        out.append([float(start), float(end)])
    return out


def reentry_intervals(tracks: list[ContactTrack], bin_mm: float = 0.001, min_bins: int = 3) -> list[list[float]]:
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

