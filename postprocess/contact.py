"""Contact along the flanks: flank coordinate, contact points, bands per flank, teeth in contact.

The FS flank coordinate ``s`` (mm) is the arc length along the undeformed flank group from its
root end, as in the planar analysis (synthesis.sweep.FlankSamples): fillet, dedendum, pitch
blend, addendum. Tip lands run from their end nearer the tooth's right flank.

A contact point is a slave Gauss point whose pressure exceeds ``min_fraction`` (2 %) of the
model's peak: below that the penalty pressure at the edge of a band is the gap's roundoff, not
load. A band is a maximal run of contact points in ``s`` order; a flank with two bands is the FE
counterpart of double-point meshing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .summary import BandFigures, FlankLocation, HertzLocation

SIDES = ("right", "left", "tip")
MIN_FRACTION = 0.02


@dataclass
class Band:
    tooth: int
    side: str
    s_start_mm: float
    s_end_mm: float
    peak_mpa: float
    mean_mpa: float
    force_n: float
    edge: bool = False  # reaches the end of the FS flank (tip or root corner): edge contact
    hertz_p0_mpa: float = float("nan")  # Hertz line contact of this force and curvature (postprocess.hertz)
    hertz_half_width_um: float = float("nan")

    @property
    def length_mm(self) -> float:
        return self.s_end_mm - self.s_start_mm

    def to_json(self) -> dict:
        return {"tooth": self.tooth, "side": self.side, "s_mm": [round(self.s_start_mm, 5), round(self.s_end_mm, 5)],
                "length_um": round(1e3 * self.length_mm, 3), "peak_mpa": round(self.peak_mpa, 3),
                "mean_mpa": round(self.mean_mpa, 3), "force_n": round(self.force_n, 4), "edge": self.edge,
                "hertz_p0_mpa": _finite(self.hertz_p0_mpa, 3), "hertz_half_width_um": _finite(self.hertz_half_width_um, 3)}


def _finite(v: float, digits: int) -> float | None:
    return round(float(v), digits) if np.isfinite(v) else None


def flank_coordinates(X: np.ndarray, ends: np.ndarray, group: np.ndarray, xi: np.ndarray
                      ) -> tuple[np.ndarray, dict[int, float]]:
    """Arc length s (mm) at points xi (Q,) or (F, Q) of every facet along its group's chain, and the
    length (mm) of every group.

    X (F, 3, 2) reference nodes (end 0, end 1, middle); ends (F, 2) end-node ids; group (F,)
    group id. Each group is walked from its end nearest the gear centre (the FS root).
    """
    g8, w8 = np.polynomial.legendre.leggauss(8)
    g8, w8 = 0.5 * (g8 + 1), 0.5 * w8

    def speed(t):  # |dX/dxi| at t (F, k)
        dN = np.stack([4 * t - 3, 4 * t - 1, 4 - 8 * t], axis=-1)  # (..., 3)
        return np.linalg.norm(np.einsum("fka,fad->fkd", dN, X), axis=-1)

    F = len(X)
    xi = np.broadcast_to(xi, (F, np.shape(xi)[-1]))
    length = (speed(np.broadcast_to(g8, (F, 8))) * w8).sum(axis=1)
    # arc from end 0 to each xi: 8-point rule on [0, xi]
    t = xi[..., None] * g8  # (F, Q, 8)
    partial = (speed(t.reshape(F, -1)).reshape(t.shape) * w8).sum(axis=2) * xi
    s = np.zeros(xi.shape)
    total = {}
    for gid in np.unique(group):
        idx = np.nonzero(group == gid)[0]
        at = {}
        for f in idx:
            for k in (0, 1):
                at.setdefault(int(ends[f, k]), []).append(f)
        tips = [n for n, fs in at.items() if len(fs) == 1]
        r = {n: np.hypot(*X[at[n][0], 0 if ends[at[n][0], 0] == n else 1]) for n in tips}
        node = min(tips, key=lambda n: (round(r[n], 9), n)) if tips else int(ends[idx[0], 0])
        seen, s0, f = set(), 0.0, at[node][0]
        while f is not None and f not in seen:
            seen.add(f)
            forward = ends[f, 0] == node
            s[f] = s0 + (partial[f] if forward else length[f] - partial[f])
            s0 += length[f]
            node = int(ends[f, 1] if forward else ends[f, 0])
            f = next((g for g in at[node] if g not in seen), None)
        total[int(gid)] = float(length[idx].sum())
    return s, total


CORNER_DEG = 20.0  # a sharp FS tip edge turns by about 58 deg; a meshed round by a few at most


def tip_corners(X: np.ndarray, ends: np.ndarray, tooth: np.ndarray, side: np.ndarray) -> dict[int, bool]:
    """Whether each working flank (group id ``tooth * 3 + side``) meets its tip land at a corner.

    X (F, 3, 2) reference nodes (end 0, end 1, middle), ends (F, 2) end-node ids. The flank's
    tip end is its free end farthest from the gear centre; the corner is the angle between the
    flank facet's and the tip-land facet's tangents at that node, above :data:`CORNER_DEG`. A
    tip round (synthesis.profiles.tip_round) joins them tangentially: no corner.
    """
    def tangent(f: int, node: int) -> np.ndarray:
        t = 0.0 if ends[f, 0] == node else 1.0
        d = np.array([4 * t - 3, 4 * t - 1, 4 - 8 * t]) @ X[f]
        return d / np.linalg.norm(d)

    group = tooth * len(SIDES) + side
    tip_facet = {}
    for f in np.nonzero(side == SIDES.index("tip"))[0]:
        for n in ends[f]:
            tip_facet[int(n)] = int(f)
    out = {}
    for g in np.unique(group[side < 2]):
        idx = np.nonzero(group == g)[0]
        count: dict[int, list[int]] = {}
        for f in idx:
            for n in ends[f]:
                count.setdefault(int(n), []).append(int(f))
        free = [n for n, fs in count.items() if len(fs) == 1]
        radius = {n: np.hypot(*X[count[n][0], 0 if ends[count[n][0], 0] == n else 1]) for n in free}
        n = max(free, key=lambda k: radius[k]) if free else None
        if n is None or n not in tip_facet:
            out[int(g)] = True
            continue
        c = abs(float(tangent(count[n][0], n) @ tangent(tip_facet[n], n)))
        out[int(g)] = bool(np.degrees(np.arccos(min(c, 1.0))) > CORNER_DEG)
    return out


def bands(s: np.ndarray, p: np.ndarray, w: np.ndarray, tooth: np.ndarray, side: np.ndarray, peak: float,
          thickness: float, lengths: dict[int, float], min_fraction: float = MIN_FRACTION,
          edge_um: float = 2.0, corners: dict[int, bool] | None = None, merge_um: float = 5.0) -> list[Band]:
    """Contact bands of every flank from Gauss-point s (F, Q), pressure p, weight w (mm), the
    facets' tooth and side ids; forces in N over ``thickness`` (mm). A band of a working flank
    within ``edge_um`` of its root end, or of its tip end where that end is a corner
    (``corners``, from :func:`tip_corners`; every end by default), is an edge contact (``lengths``:
    group id -> mm): a corner of the FS tooth bears on the CS, and its pressure is singular
    (mesh-dependent). A band on a tip round reaching the tip land is a smooth contact. Runs of
    contact points less than ``merge_um`` apart are one band: a single Gauss point dipping under
    the threshold inside a band is not a second contact (the double-point bands of the conjugate
    design lie 16-60 um apart)."""
    out = []
    key = tooth * len(SIDES) + side
    hot = p > min_fraction * peak
    for k in np.unique(key[hot.any(axis=1)]):
        sel = key == k
        ss, pp, ww, hh = s[sel].ravel(), p[sel].ravel(), w[sel].ravel(), hot[sel].ravel()
        # weightless points (the padding of segment rules, fea.core.contact_pair) carry nothing and must
        # neither start a band nor split one
        real = ww > 0
        ss, pp, ww, hh = ss[real], pp[real], ww[real], hh[real]
        o = np.argsort(ss)
        ss, pp, ww, hh = ss[o], pp[o], ww[o], hh[o]
        edges = np.diff(np.r_[0, hh.astype(int), 0])
        for a, b in _runs(ss, np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0], merge_um * 1e-3):
            f = float(np.sum(pp[a:b] * ww[a:b]))
            s0, s1 = float(ss[a]), float(ss[b - 1])
            sharp_tip = corners is None or corners.get(int(k), True)
            edge = k % len(SIDES) < 2 and (s0 < edge_um * 1e-3 or
                                           (sharp_tip and s1 > lengths[int(k)] - edge_um * 1e-3))
            out.append(Band(int(k // len(SIDES)), SIDES[k % len(SIDES)], s0, s1, float(pp[a:b].max()),
                            f / float(np.sum(ww[a:b])), f * thickness, bool(edge)))
    return out


def _runs(s: np.ndarray, starts: np.ndarray, ends: np.ndarray, gap: float) -> list[tuple[int, int]]:
    """Index ranges [a, b) of the runs, neighbours closer than ``gap`` (mm) in s joined."""
    out: list[tuple[int, int]] = []
    for a, b in zip(starts, ends):
        if out and s[a] - s[out[-1][1] - 1] < gap:
            out[-1] = (out[-1][0], int(b))
        else:
            out.append((int(a), int(b)))
    return out


def summary(band_list: list[Band]) -> BandFigures:
    """Teeth in contact, two-band teeth, and each tooth's share of the total contact force."""
    teeth = sorted({b.tooth for b in band_list})
    per_flank = {}
    for b in band_list:
        per_flank.setdefault((b.tooth, b.side), []).append(b)
    two = sorted({t for (t, side), bs in per_flank.items() if len(bs) >= 2 and side != "tip"})
    total = sum(b.force_n for b in band_list) or 1.0
    share = {t: sum(b.force_n for b in band_list if b.tooth == t) / total for t in teeth}
    inner = [b for b in band_list if not b.edge and b.side != "tip"]
    top = max(inner, key=lambda b: b.peak_mpa, default=None)
    hz = max((b for b in inner if np.isfinite(b.hertz_p0_mpa)), key=lambda b: b.hertz_p0_mpa, default=None)
    return BandFigures(
        teeth_in_contact=len(teeth), two_band_teeth=len(two), two_band_tooth_ids=two,
        tip_contact_teeth=sorted({b.tooth for b in band_list if b.side == "tip"}),
        edge_contact_teeth=sorted({b.tooth for b in band_list if b.edge}),
        peak_flank_pressure_mpa=round(top.peak_mpa if top else 0.0, 3),
        # where: the sweep keeps only these figures per level, so the location goes with them
        peak_flank_at=FlankLocation(tooth=top.tooth, side=top.side,
                                    s_mm=round(0.5 * (top.s_start_mm + top.s_end_mm), 5)) if top else None,
        hertz_peak_mpa=round(hz.hertz_p0_mpa, 3) if hz else None,
        hertz_peak_at=HertzLocation(tooth=hz.tooth, side=hz.side, s_mm=round(0.5 * (hz.s_start_mm + hz.s_end_mm), 5),
                                    half_width_um=round(hz.hertz_half_width_um, 3), fe_peak_mpa=round(hz.peak_mpa, 3))
        if hz else None,
        load_share={int(t): round(v, 5) for t, v in share.items()})
