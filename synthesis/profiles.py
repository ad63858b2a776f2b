"""Tooth profiles: the frames and pieces of a tooth side, and its assembly from addendum and dedendum.

Conventions. The FS profile lives in S1 (origin on the neutral layer, Y1 along the tooth axis),
the CS profile in S2 (origin at the gear centre, Y2 through tooth space 0). "Right" is +X. Every
piece is oriented counter-clockwise about its body's material (material on the left). One side
of a tooth is the chain ``[root_land, fillet, dedendum, blend, addendum, tip_round, tip_land]``
(``blend``: the curvature-continuous transition across the pitch circle; ``tip_round``: the optional circular edge
round between addendum and tip land, absent at radius 0): for the FS the
right flank of tooth 0 from the middle of the next tooth space (angle +pi/z_f) to the tooth axis;
for the CS the right side of tooth space 0 from the space centre to the middle of the CS tooth
(angle +pi/z_c). The other side is the mirror image about the Y axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .curves import Curve, mirror_x
from .gear import Gear

PIECE_NAMES = ("root_land", "fillet", "dedendum", "blend", "addendum", "tip_round", "tip_land")

# samples per piece: dense enough that quintic interpolation error is far below a nanometre
N_FLANK = 400
N_ARC = 120


def polar(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Radius and polar angle from +Y towards +X of points (..., 2)."""
    return np.hypot(p[..., 0], p[..., 1]), np.arctan2(p[..., 0], p[..., 1])


def from_polar(R, psi) -> np.ndarray:
    """Points from radius and polar angle (from +Y towards +X)."""
    R, psi = np.broadcast_arrays(np.asarray(R, float), np.asarray(psi, float))
    return np.stack([R * np.sin(psi), R * np.cos(psi)], axis=-1)


def hermite_blend(p0: np.ndarray, d0: np.ndarray, p1: np.ndarray, d1: np.ndarray, n: int = N_ARC,
                  k0: float = 0.0, k1: float = 0.0) -> np.ndarray:
    """Quintic Hermite curve from p0 (unit tangent d0, signed curvature k0, 1/mm) to p1 (d1, k1).

    Tangent magnitudes are the chord length L; the second derivatives L^2 k n (n the left
    normal, no tangential part) give the curve the end curvatures, so it joins both neighbours
    with continuous curvature (G2).
    """
    L = np.linalg.norm(p1 - p0)
    s = np.linspace(0.0, 1.0, n)[:, None]
    s3, s4, s5 = s**3, s**4, s**5
    h0, h5 = 1 - 10 * s3 + 15 * s4 - 6 * s5, 10 * s3 - 15 * s4 + 6 * s5
    h1, h4 = s - 6 * s3 + 8 * s4 - 3 * s5, -4 * s3 + 7 * s4 - 3 * s5
    h2, h3 = 0.5 * s**2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5, 0.5 * s3 - s4 + 0.5 * s5

    def left(d):
        return np.array([-d[1], d[0]])

    a0, a1 = L**2 * k0 * left(d0), L**2 * k1 * left(d1)
    return h0 * p0 + h1 * L * d0 + h2 * a0 + h3 * a1 + h4 * L * d1 + h5 * p1


def signed_curvature(c: Curve, t: float) -> float:
    """Signed curvature (1/mm, positive turning left) of a curve at parameter t."""
    _, d1, d2 = c.evaluate(np.array([t]))
    d1, d2 = d1[0], d2[0]
    return float((d1[0] * d2[1] - d1[1] * d2[0]) / np.hypot(*d1) ** 3)


def point_at_radius(curve: Curve, radius: float, centre_y: float) -> float:
    """Parameter t of the first crossing of the curve with the gear circle of ``radius`` (mm).

    ``centre_y`` is added to the curve's Y to get gear-centred coordinates (r_m for S1).
    """
    t = np.linspace(0.0, 1.0, 4001)
    p = curve(t)
    R = np.hypot(p[:, 0], p[:, 1] + centre_y)
    f = R - radius
    k = np.nonzero(np.sign(f[:-1]) != np.sign(f[1:]))[0]
    if len(k) == 0:
        raise ValueError(f"curve {curve.name!r} does not cross radius {radius:.4f} mm")
    lo, hi = t[k[0]], t[k[0] + 1]
    flo = f[k[0]]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        q = curve(np.array([mid]))[0]
        fm = np.hypot(q[0], q[1] + centre_y) - radius
        if np.sign(fm) == np.sign(flo):
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


def arc(centre: np.ndarray, radius: float, a0: float, a1: float, n: int = N_ARC) -> np.ndarray:
    """Points on a circular arc; angles (rad) are polar angles from +Y towards +X about centre."""
    a = np.linspace(a0, a1, n)
    return centre + radius * np.stack([np.sin(a), np.cos(a)], axis=-1)


@dataclass
class ToothSide:
    """One side of a tooth (FS) or tooth space (CS) as pieces in the gear's own frame.

    ``frame_offset`` is the Y position of the gear centre in that frame (-r_m for S1, 0 for S2).
    """

    root_land: Curve
    fillet: Curve
    dedendum: Curve
    blend: Curve
    addendum: Curve
    tip_land: Curve
    frame_offset: float
    fillet_radius: float
    blend_um: float = 0.0
    blend_dedendum_um: float = 0.0
    tip_round: Curve | None = None
    tip_radius_um: float = 0.0

    @property
    def pieces(self) -> list[Curve]:
        """The pieces in chain order; ``tip_round`` only where the edge is rounded."""
        rnd = [self.tip_round] if self.tip_round is not None else []
        return [self.root_land, self.fillet, self.dedendum, self.blend, self.addendum, *rnd, self.tip_land]

    def mirrored(self) -> "ToothSide":
        """The opposite side: mirror image about the Y axis, reversed to keep CCW orientation."""
        M = mirror_x()

        def flip(c: Curve | None) -> Curve | None:
            return None if c is None else c.transformed(M).reversed()

        return ToothSide(*[flip(p) for p in (self.root_land, self.fillet, self.dedendum, self.blend,
                                             self.addendum, self.tip_land)],
                         frame_offset=self.frame_offset, fillet_radius=self.fillet_radius,
                         blend_um=self.blend_um, blend_dedendum_um=self.blend_dedendum_um,
                         tip_round=flip(self.tip_round), tip_radius_um=self.tip_radius_um)


class TipRoundError(ValueError):
    """A tip round that does not fit on its tooth; ``body`` is "fs" or "cs"."""

    def __init__(self, body: str, message: str):
        super().__init__(message)
        self.body = body


@dataclass
class TipRound:
    """A circular round of the tooth edge between the addendum and the tip land.

    ``t`` is the addendum's parameter at the tangent point (the addendum ends there), ``arc``
    the round's points from that point to its tangent point on the tip circle (the tip land
    starts there), ``centre`` its centre, all in the gear's own frame (mm).
    """

    t: float
    arc: np.ndarray
    centre: np.ndarray
    radius_mm: float


def tip_round(addendum: Curve, *, body: str, gear: Gear, radius_um: float) -> TipRound | None:
    """The round of radius ``radius_um`` tangent to the convex addendum and to the tip circle.

    The centre lies ``r`` inside the material along the addendum's normal at the tangent point,
    and ``r`` inside the tip circle (FS: at gear radius ``r_af - r``; CS: ``r_ac + r``); the
    tangent point on the addendum is the root of that radius condition in the addendum's
    parameter, found by bisection (the addendum is convex and far flatter than the round, so the
    condition changes sign once). Returns None at radius 0 (a sharp edge).
    """
    if radius_um <= 0.0:
        return None
    fs = body == "fs"
    r = radius_um * 1e-3
    off = np.array([0.0, gear.r_m if fs else 0.0])  # frame -> gear-centred
    r_tip = gear.r_af if fs else gear.r_ac
    target = r_tip - r if fs else r_tip + r

    def excess(t: np.ndarray) -> np.ndarray:
        c = addendum(t) - r * addendum.normal(t) + off  # the normal points out of the material
        d = np.hypot(c[..., 0], c[..., 1]) - target
        return d if fs else -d

    grid = np.linspace(0.0, 1.0, 2001)
    f = excess(grid)
    if f[-1] <= 0.0 or f[0] >= 0.0:
        raise TipRoundError(body, f"a round of {radius_um:g} um does not fit on the {body} addendum; "
                                  "use a smaller radius")
    k = int(np.nonzero(f < 0.0)[0][-1])
    lo, hi = grid[k], grid[k + 1]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(np.array([mid]))[0] < 0.0 else (lo, mid)
    t = 0.5 * (lo + hi)
    p = addendum(np.array([t]))[0]
    centre = p - r * addendum.normal(np.array([t]))[0]
    cg = centre + off
    q = cg * (r_tip / np.hypot(*cg)) - off
    a0, a1 = np.arctan2(*(p - centre)), np.arctan2(*(q - centre))
    da = (a1 - a0 + np.pi) % (2 * np.pi) - np.pi
    return TipRound(float(t), arc(centre, r, a0, a0 + da), centre, r)


def assemble_side(addendum: np.ndarray, dedendum: np.ndarray, *, body: str, gear: Gear,
                  blend_um: float = 6.0, blend_min_radius_um: float = 5.0, tip_radius_um: float = 0.0) -> ToothSide:
    """Join addendum and dedendum with a G2 (curvature-continuous) blend at the pitch circle, add
    fillet and lands.

    Parameters
    ----------
    addendum : (n, 2) array
        Convex addendum from the pitch point to the tip, in the gear's frame.
    dedendum : (n, 2) array
        Concave dedendum from the root end to the pitch circle, in the gear's frame.
    body : {"fs", "cs"}
    blend_um : float
        Radial extent (um) of the blend on either side of the pitch circle.
    blend_min_radius_um : float
        Smallest radius of curvature (um) the blend may have. Where the dedendum is set back
        from the addendum (the backlash-adjustment step), the blend reaches further down the
        dedendum, up to a third of its height, until its curvature allows this radius: a sharp
        kink would be an artificial notch for the FEA and a sliver trap for the mesh.
    tip_radius_um : float
        Radius (um) of the round between addendum and tip land (:func:`tip_round`); 0 leaves
        the sharp edge.
    """
    fs = body == "fs"
    off = gear.r_m if fs else 0.0  # add to frame Y to get gear-centred coordinates
    r_p, r_tip = (gear.r_pf, gear.r_af) if fs else (gear.r_pc, gear.r_ac)
    pitch = (np.pi / gear.z_f) if fs else (np.pi / gear.z_c)
    sgn = 1.0 if fs else -1.0  # +: radius grows along the flank towards the tip
    add, ded0 = Curve(addendum, "addendum"), Curve(dedendum, "dedendum")
    h = blend_um * 1e-3
    rnd = tip_round(add, body=body, gear=gear, radius_um=tip_radius_um)
    ta = point_at_radius(add, r_p + sgn * h, off)
    if rnd is not None and rnd.t <= ta:
        raise TipRoundError(body, f"a round of {tip_radius_um:g} um reaches into the {body} pitch blend; "
                                  "use a smaller radius")
    add = Curve(add(np.linspace(ta, 1.0 if rnd is None else rnd.t, N_FLANK)), "addendum")
    h_ded, h_max = h, gear.hf * gear.m / 3.0
    while True:
        td = point_at_radius(ded0, r_p - sgn * h_ded, off)
        ded = Curve(ded0(np.linspace(0.0, td, N_FLANK)), "dedendum")
        blend = Curve(hermite_blend(ded.points[-1], ded.tangent(np.array([1.0]))[0], add.points[0],
                                    add.tangent(np.array([0.0]))[0], k0=signed_curvature(ded, 1.0),
                                    k1=signed_curvature(add, 0.0)), "blend")
        if min_radius(blend) >= blend_min_radius_um * 1e-3 or h_ded >= h_max:
            break
        h_ded = min(1.25 * h_ded, h_max)

    fillet, root, rho = _root_fillet(ded, body=body, gear=gear)
    tip_end = (add.points[-1] if rnd is None else rnd.arc[-1]) + np.array([0.0, off])
    _, psi_tip = polar(tip_end)
    tip_axis = 0.0 if fs else pitch
    if (fs and psi_tip <= tip_axis) or (not fs and psi_tip >= tip_axis):
        raise TipRoundError(body, f"a round of {tip_radius_um:g} um is wider than the {body} tip land; "
                                  "use a smaller radius")
    # the land lies on the tip circle: its radius, not the round's end point (equal to 1e-12 mm)
    r_land = r_tip if rnd is not None else np.hypot(*tip_end)
    tip = from_polar(r_land, np.linspace(psi_tip, tip_axis, N_ARC)) - np.array([0.0, off])
    return ToothSide(Curve(root, "root_land"), Curve(fillet, "fillet"), ded, blend, add,
                     Curve(tip, "tip_land"), -off if off else 0.0, float(rho), blend_um,
                     float(h_ded * 1e3), None if rnd is None else Curve(rnd.arc, "tip_round"),
                     float(tip_radius_um) if rnd is not None else 0.0)


def _root_fillet(ded: Curve, *, body: str, gear: Gear) -> tuple[np.ndarray, np.ndarray, float]:
    """The root fillet and root land of a side whose dedendum is ``ded`` (gear's frame, mm).

    The fillet is the circle tangent to the dedendum at its root end and to the root circle;
    the root land runs on the root circle from the middle of the tooth space (FS) or the
    space centre (CS) to the fillet. Returns ``(fillet, root_land, radius)``: the two pieces'
    points and the fillet radius (mm).
    """
    fs = body == "fs"
    off = gear.r_m if fs else 0.0  # add to frame Y to get gear-centred coordinates
    r_root = gear.r_ff if fs else gear.r_fc
    pitch = (np.pi / gear.z_f) if fs else (np.pi / gear.z_c)
    e = ded.points[0]
    t0 = -ded.tangent(np.array([0.0]))[0]  # direction leaving the flank towards the root
    nrm = np.array([-t0[1], t0[0]])  # left of t0: the gap side, where the centre lies
    ec = e + np.array([0.0, off])
    rho = _fillet_radius(ec, nrm, r_root, inside=fs)
    if rho is None or rho <= 0:
        raise ValueError(f"{body} root fillet does not fit between dedendum and root circle")
    oc = ec + rho * nrm
    R_o, psi_o = polar(oc)
    tangency = from_polar(r_root, psi_o)
    a_e = np.arctan2(*(ec - oc))
    a_t = np.arctan2(*(tangency - oc))
    da = (a_e - a_t + np.pi) % (2 * np.pi) - np.pi
    fillet = arc(oc, rho, a_t, a_t + da) - np.array([0.0, off])
    root_psi = pitch if fs else 0.0
    if (fs and psi_o > root_psi) or (not fs and psi_o < root_psi):
        raise ValueError(f"{body} root fillet (radius {rho*1e3:.1f} um) runs past the middle of the tooth space")
    root = from_polar(r_root, np.linspace(root_psi, psi_o, N_ARC)) - np.array([0.0, off])
    return fillet, root, rho


def min_radius(c: Curve) -> float:
    """Smallest radius of curvature (mm) of a curve, from its spline derivatives."""
    _, d1, d2 = c.evaluate(np.linspace(0.0, 1.0, 400))
    k = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(d1[:, 0], d1[:, 1]) ** 3
    return float(1.0 / max(k.max(), 1e-300))


def _fillet_radius(e: np.ndarray, nrm: np.ndarray, r_root: float, inside: bool) -> float | None:
    """Radius of the circle through e with centre e + rho nrm tangent to the root circle.

    FS (``inside``): the circle lies outside the root circle, |c| = r_root + rho.
    CS: the circle lies inside the root circle, |c| = r_root - rho.
    """
    s = 1.0 if inside else -1.0
    # |e + rho n|^2 = (r_root + s rho)^2  ->  linear in rho since |n| = 1
    num = r_root**2 - e @ e
    den = 2.0 * (e @ nrm) - 2.0 * s * r_root
    if abs(den) < 1e-15:
        return None
    return num / den
