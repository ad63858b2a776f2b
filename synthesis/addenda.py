"""The shared convex S-addenda: the rack approximation and its planar modification.

Both designs start from the same pair of convex addenda (lambda = 1/2): the rack
approximation's S-addenda wrapped on the pitch circles (:func:`rack_addenda`), relieved along
their normals until they no longer interfere under the exact elliptical kinematics, then given
the safety margin and the pitch relief (:func:`modify_addenda`). Frames and orientation are those
of :mod:`synthesis.profiles`: the FS addendum in S1, the CS one in S2, both from the pitch point
towards the tip.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .clearance import parabolic_max, swept_distances
from .curves import Curve
from .gear import Gear
from .profiles import N_FLANK, from_polar


def rack_addenda(gear: Gear, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Convex S-addenda of the rack approximation (lambda = 1/2), wrapped on the pitch circles.

    Returns ``(fs, cs)``: the FS right-flank addendum in S1 and the addendum on the right side of
    CS tooth space 0 in S2, both from the pitch point towards the tip, at rack parameters
    ``theta`` (rad; theta = 2 phi of the rack motion).
    """
    m, k = gear.m, gear.w0
    x_f = 0.25 * m * (np.pi - theta + k * np.sin(theta))
    y_f = 0.5 * k * m * (1.0 - np.cos(theta))
    x_c = 0.25 * m * (np.pi + theta - k * np.sin(theta))
    y_c = -0.5 * k * m * (1.0 - np.cos(theta))
    fs = from_polar(gear.r_pf + y_f, x_f / gear.r_pf)
    fs[:, 1] -= gear.r_m  # S1 origin on the neutral layer
    cs = from_polar(gear.r_pc + y_c, x_c / gear.r_pc)
    return fs, cs


@dataclass
class Modification:
    """Planar modification of the convex addenda (see :func:`modify_addenda`).

    Parameters
    ----------
    margin_um : float
        Clearance left at the contact point of the modified addenda (um).
    pitch_relief_um : float
        Extra relief of the two addenda together at the pitch point (um).
    pitch_relief_theta_deg : float
        Rack parameter theta (deg) where the pitch relief has faded to zero.
    """

    margin_um: float = 0.1
    pitch_relief_um: float = 0.0
    pitch_relief_theta_deg: float = 20.0


@dataclass
class ModifiedAddenda:
    """Result of the planar modification: modified addenda and what was removed."""

    fs: np.ndarray
    cs: np.ndarray
    theta: np.ndarray
    relief_fs_um: np.ndarray
    relief_cs_um: np.ndarray
    interference_before_um: float
    interference_after_um: float
    iterations: int
    history_um: list[float] = field(default_factory=list)


def _phi1_sweep(gear: Gear, step_deg: float = 0.25) -> np.ndarray:
    """phi1 grid (rad) over the rack model's engagement range with some margin."""
    end = np.degrees(gear.theta_max) / 2.0 + 6.0
    return np.radians(np.arange(0.0, end + step_deg / 2, step_deg))


def _normals(points: np.ndarray) -> np.ndarray:
    return Curve(points).normal(_chord_param(points))


def _chord_param(points: np.ndarray) -> np.ndarray:
    c = np.r_[0.0, np.cumsum(np.hypot(*np.diff(points, axis=0).T))]
    return c / c[-1]


def penetration(gear: Gear, fs: np.ndarray, cs: np.ndarray, phi1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest penetration (mm, positive inside) of every sample of each addendum over phi1.

    Only tangential (interior-foot) distances count; corners are handled by the other side.
    """
    kin = gear.kinematics
    fs_curve, cs_curve = Curve(fs), Curve(cs)
    df = swept_distances(kin, fs, [cs_curve], phi1, moving="fs")
    dc = swept_distances(kin, cs, [fs_curve], phi1, moving="cs")
    pf = parabolic_max(np.where(df.foot_interior, -df.d, -np.inf), phi1)
    pc = parabolic_max(np.where(dc.foot_interior, -dc.d, -np.inf), phi1)
    return np.where(np.isfinite(pf), pf, -np.inf), np.where(np.isfinite(pc), pc, -np.inf)


def modify_addenda(gear: Gear, mod: Modification, n: int = N_FLANK, max_iter: int = 6,
                   tol_um: float = 1e-3) -> ModifiedAddenda:
    """Remove the interference of the rack addenda under the exact kinematics.

    The rack-approximation addenda interfere by several um under the exact elliptical motion.
    Each addendum is relieved along its normal by half of its own largest penetration over
    phi1 (the two addenda are congruent, lambda = 1/2, so the relief is shared equally); the
    sweep is repeated on the relieved profiles until the remaining penetration is below
    ``tol_um``. Then both get half the safety margin and half of a pitch-point relief that
    fades quadratically in the rack parameter theta from ``pitch_relief_um`` at the pitch point
    to zero at ``pitch_relief_theta_deg``; that relief sets where the primary meshing interval
    begins. The addenda are computed past the addendum circle and truncated after modifying so
    the tip radius stays exactly h_a* m above the pitch circle.
    """
    theta_end = gear.theta_max + np.radians(4.0)
    theta = np.linspace(np.radians(0.2), theta_end, n)
    fs0, cs0 = rack_addenda(gear, theta)
    nf, nc = _normals(fs0), _normals(cs0)
    phi1 = _phi1_sweep(gear)
    relief_f = np.zeros(n)
    relief_c = np.zeros(n)
    history = []
    before = None
    it = 0
    for it in range(1, max_iter + 1):
        fs = fs0 - relief_f[:, None] * nf
        cs = cs0 - relief_c[:, None] * nc
        pf, pc = penetration(gear, fs, cs, phi1)
        worst = max(np.max(pf), np.max(pc)) * 1e3
        history.append(float(worst))
        if before is None:
            before = worst
        if worst < tol_um:
            break
        relief_f += 0.5 * np.maximum(pf, 0.0)
        relief_c += 0.5 * np.maximum(pc, 0.0)
    ts = np.radians(mod.pitch_relief_theta_deg)
    extra = 0.5e-3 * (mod.margin_um + mod.pitch_relief_um * np.clip(1.0 - theta / ts, 0.0, None) ** 2)
    relief_f = relief_f + extra
    relief_c = relief_c + extra
    fs = fs0 - relief_f[:, None] * nf
    cs = cs0 - relief_c[:, None] * nc
    pf, pc = penetration(gear, fs, cs, phi1)
    after = max(np.max(pf), np.max(pc)) * 1e3
    fs = _truncate(fs, gear.r_af, frame_offset=gear.r_m, outward=True)
    cs = _truncate(cs, gear.r_ac, frame_offset=0.0, outward=False)
    return ModifiedAddenda(fs, cs, theta, relief_f * 1e3, relief_c * 1e3, float(before),
                           float(after), it, history)


def _truncate(points: np.ndarray, radius: float, frame_offset: float, outward: bool) -> np.ndarray:
    """Cut a pitch-to-tip addendum at the addendum circle ``radius`` (gear-centred, mm).

    ``frame_offset`` is the Y shift of the frame origin from the gear centre (r_m for S1).
    The crossing is found on the interpolating spline, so the end point lies on the circle.
    """
    c = Curve(points)
    g = points.copy()
    g[:, 1] += frame_offset
    R = np.hypot(g[:, 0], g[:, 1])
    f = (R - radius) if outward else (radius - R)
    k = int(np.argmax(f > 0))
    if f[k] <= 0:
        raise ValueError("addendum does not reach the addendum circle")
    t = _chord_param(points)
    lo, hi = t[k - 1], t[k]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        p = c(np.array([mid]))[0] + np.array([0.0, frame_offset])
        fm = (np.hypot(*p) - radius) if outward else (radius - np.hypot(*p))
        lo, hi = (lo, mid) if fm > 0 else (mid, hi)
    tt = np.linspace(0.0, 0.5 * (lo + hi), len(points))
    return c(tt)

