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

The sweep and the zones are :mod:`synthesis.sweep`'s, the contact points, tracks and intervals
:mod:`synthesis.tracks`'; this module puts them together.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .designs import Design
from .gear import Gear
from .sweep import PAIRINGS, Sweeper
from .tracks import (MAX_JUMP_MM, ContactTrack, link_tracks, merge_intervals, reentry_intervals,
                     refined_intervals)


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
            "secondary_intervals_deg": r(merge_intervals([tuple(iv) for k in ("fs_addendum_on_cs_dedendum",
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
    sector_deg : float
        The teeth in mesh of ``teeth_in_mesh_sector`` are those whose phi1 (deg) lies in
        [0, ``sector_deg``).
    spacing_um : float
        Spacing of the flank samples (um); minima are refined by a parabola.
    distinct_um : float
        Two contact points closer than this along the flank (um) are one point.
    """
    sw = Sweeper(design, spacing_um)
    tol = contact_tol_um * 1e-3
    grid = np.arange(-90.0, 90.0 + step_deg / 2, step_deg)
    clearance, contacts = _sweep(sw, grid, tol, spacing_um)
    tracks, intervals = _tracks_and_intervals(sw, grid, contacts, tol, step_deg)
    meshing = merge_intervals([tuple(iv) for v in intervals.values() for iv in v], gap=0.0)
    double = _double_point(sw, grid, contacts, tol, step_deg, distinct_um)
    min_um, min_phi1_deg = _min_clearance(sw, grid, clearance, step_deg)
    ph_t, right, left = _tooth_clearances(sw, design.gear)
    tooth_clear = np.minimum(right, left)
    in_mesh = tooth_clear < mesh_tol_um
    sector = (ph_t % 360.0) < sector_deg
    return MeshingAnalysis(
        phi1_deg=grid, clearance_um=clearance * 1e3, tracks=tracks, intervals_deg=intervals,
        meshing_intervals_deg=meshing, double_point_deg=double, reentry_flank_mm=reentry_intervals(tracks),
        min_clearance_um=min_um, min_clearance_phi1_deg=min_phi1_deg,
        tooth_phi1_deg=ph_t % 360.0, tooth_clearance_um=tooth_clear,
        tooth_clearance_right_um=right, tooth_clearance_left_um=left,
        teeth_in_mesh_sector=int(np.count_nonzero(in_mesh & sector)),
        teeth_in_mesh_full=int(np.count_nonzero(in_mesh)), flank_s_mm=_flank_pieces(sw),
        settings={"step_deg": step_deg, "contact_tolerance_um": contact_tol_um,
                  "mesh_tolerance_um": mesh_tol_um, "flank_spacing_um": spacing_um},
    )


def _sweep(sw: Sweeper, grid: np.ndarray, tol: float, spacing_um: float
           ) -> tuple[np.ndarray, dict[str, list[np.ndarray]]]:
    """Smallest clearance (mm) at every phi1 of ``grid`` (deg), and the contact points (s, gap)
    of each pairing there (none where the flank is clear by far)."""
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
    return clearance, contacts


def _tracks_and_intervals(sw: Sweeper, grid: np.ndarray, contacts: dict[str, list[np.ndarray]], tol: float,
                          step_deg: float) -> tuple[list[ContactTrack], dict[str, list[list[float]]]]:
    """The contact tracks and the meshing intervals (deg) of each pairing over phi1 in [0, 90] deg."""
    work = grid >= 0.0
    g = grid[work]
    tracks, intervals = [], {}
    for k in PAIRINGS:
        cps = [c for c, w in zip(contacts[k], work) if w]
        tracks += link_tracks(g, cps, k, max_jump_mm=MAX_JUMP_MM)
        on = np.array([len(c) > 0 for c in cps])
        intervals[k] = refined_intervals(g, on, lambda ph, k=k: len(sw.contacts_at(ph, tol)[k]) > 0,
                                         0.0, 90.0, step_deg)
    return tracks, intervals


def _n_distinct(cps: list[np.ndarray], distinct_um: float) -> int:
    """Number of contact points (rows s, gap) that lie more than ``distinct_um`` apart on the flank."""
    s = np.sort(np.concatenate([c[:, 0] for c in cps])) if cps else np.zeros(0)
    return int(len(s) and 1 + np.count_nonzero(np.diff(s) > distinct_um * 1e-3))


def _double_point(sw: Sweeper, grid: np.ndarray, contacts: dict[str, list[np.ndarray]], tol: float,
                  step_deg: float, distinct_um: float) -> list[list[float]]:
    """phi1 intervals (deg) in [0, 90] with two or more distinct contact points on the flank."""
    work = grid >= 0.0
    n_pts = np.array([_n_distinct([contacts[k][i] for k in PAIRINGS], distinct_um) for i in np.nonzero(work)[0]])
    return refined_intervals(grid[work], n_pts >= 2,
                             lambda ph: _n_distinct(list(sw.contacts_at(ph, tol).values()), distinct_um) >= 2,
                             0.0, 90.0, step_deg)


def _min_clearance(sw: Sweeper, grid: np.ndarray, clearance: np.ndarray, step_deg: float) -> tuple[float, float]:
    """The smallest clearance (um) and its phi1 (deg), taken on 41 phi1 within one step either
    side of the grid's smallest."""
    i_min = int(np.argmin(clearance))
    fine = np.clip(grid[i_min] + np.linspace(-step_deg, step_deg, 41), -90.0, 90.0)
    cl_fine = sw.clearance(np.radians(fine))
    return float(cl_fine.min() * 1e3), float(fine[np.argmin(cl_fine)])


def _tooth_clearances(sw: Sweeper, gear: Gear) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every FS tooth's phi1 (deg, not folded) and the smallest clearance (um) of its right and
    of its left flank there."""
    # both flanks of each tooth at its own phi1 (left flank = mirror at -phi1); the double wave
    # repeats every 180 deg, so fold phi1 into [-90, 90]
    ph_t = np.degrees(gear.tooth_phi1(np.arange(gear.z_f)))
    fold = (ph_t + 90.0) % 180.0 - 90.0
    right = sw.clearance(np.radians(fold)) * 1e3
    left = sw.clearance(np.radians(-fold)) * 1e3
    return ph_t, right, left


def _flank_pieces(sw: Sweeper) -> dict[str, list[float]]:
    """Flank range s (mm) of each sampled piece of the FS flank, by piece name."""
    fl = sw.flank
    pieces = {}
    for k, name in enumerate(fl.names[1:], start=1):
        s_k = fl.s[fl.piece == k]
        pieces[name] = [float(s_k.min()), float(s_k.max())]
    return pieces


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
    sw = Sweeper(design, spacing_um)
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
