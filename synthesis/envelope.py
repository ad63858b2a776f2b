"""Effective edge-conjugate point method: numerical envelope of a moving planar curve.

The paper's recipe, step by step:

1. sweep a base curve p(t) with a one-parameter motion M(phi): a point cloud of the swept region;
2. take the boundary of the cloud (the paper uses MATLAB ``boundary``, an alpha shape; here an
   alpha shape from :class:`scipy.spatial.Delaunay`, see :func:`alpha_boundary`);
3. keep boundary points whose meshing function n . v is near zero, and refine each one by a
   root of the meshing equation in t at its fixed phi (``brentq``), so the accuracy does not
   depend on the sampling step;
4. the caller fits a smoothing spline through the kept points (:func:`fit_profile`).

Only points on the boundary of the swept region are kept: envelope branches hidden inside the
region (undercut, swallowtails) cannot touch a mating flank and are dropped by step 2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.interpolate import make_smoothing_spline
from scipy.optimize import brentq
from scipy.spatial import Delaunay

from .curves import Curve

Motion = Callable[[np.ndarray], np.ndarray]


def apply(M: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Apply homogeneous transform(s) M (..., 3, 3) to points p (..., 2)."""
    x = M[..., 0, 0] * p[..., 0] + M[..., 0, 1] * p[..., 1] + M[..., 0, 2]
    y = M[..., 1, 0] * p[..., 0] + M[..., 1, 1] * p[..., 1] + M[..., 1, 2]
    return np.stack([x, y], axis=-1)


def meshing_function(M: np.ndarray, dM: np.ndarray, p: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Normalised meshing function: cosine between the moving normal and the point velocity.

    With M the motion and dM its derivative with respect to the motion parameter, the velocity
    of a curve point in the fixed frame is ``dM p`` and its normal is ``W n`` (W the rotation
    part of M). Zero on the envelope (the meshing equation n . v12 = 0).
    """
    v = np.stack([dM[..., 0, 0] * p[..., 0] + dM[..., 0, 1] * p[..., 1] + dM[..., 0, 2],
                  dM[..., 1, 0] * p[..., 0] + dM[..., 1, 1] * p[..., 1] + dM[..., 1, 2]], axis=-1)
    nw = np.stack([M[..., 0, 0] * n[..., 0] + M[..., 0, 1] * n[..., 1],
                   M[..., 1, 0] * n[..., 0] + M[..., 1, 1] * n[..., 1]], axis=-1)
    speed = np.linalg.norm(v, axis=-1)
    return np.einsum("...i,...i->...", nw, v) / np.where(speed > 0, speed, 1.0)


def alpha_boundary(points: np.ndarray, alpha: float) -> np.ndarray:
    """Indices of the points on the boundary of the alpha shape of a 2D point cloud.

    Triangles of the Delaunay triangulation with circumradius below ``alpha`` (mm) form the
    shape; its boundary edges are those used by exactly one kept triangle. ``alpha`` plays the
    role of MATLAB's shrink factor: large gives the convex hull, small punches holes.
    """
    tri = Delaunay(points)
    s = tri.simplices
    a, b, c = points[s[:, 0]], points[s[:, 1]], points[s[:, 2]]
    la = np.linalg.norm(b - c, axis=1)
    lb = np.linalg.norm(c - a, axis=1)
    lc = np.linalg.norm(a - b, axis=1)
    area2 = np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    circumradius = la * lb * lc / np.where(area2 > 0, 2.0 * area2, np.inf)
    kept = s[circumradius < alpha]
    edges = np.sort(np.concatenate([kept[:, [0, 1]], kept[:, [1, 2]], kept[:, [2, 0]]]), axis=1)
    key = edges[:, 0].astype(np.int64) * len(points) + edges[:, 1]
    uniq, count = np.unique(key, return_counts=True)
    single = uniq[count == 1]
    return np.unique(np.r_[single // len(points), single % len(points)])


@dataclass
class Envelope:
    """Effective edge-conjugate points of a swept curve.

    Attributes
    ----------
    points : (n, 2) array
        Envelope points in the fixed frame (mm), refined on the meshing equation.
    t : (n,) array
        Parameter of the generating point on the base curve.
    phi : (n,) array
        Motion parameter (rad) at which the point is generated.
    residual : (n,) array
        Meshing function left at the refined points (dimensionless cosine).
    candidates : int
        Boundary points of the cloud before the meshing-equation filter.
    """

    points: np.ndarray
    t: np.ndarray
    phi: np.ndarray
    residual: np.ndarray
    candidates: int


def edge_conjugate_points(curve: Curve, motion: Motion, dmotion: Motion, phi: np.ndarray,
                          n_t: int = 200, alpha_factor: float = 2.0,
                          filter_tol: float = 0.3) -> Envelope:
    """Effective edge-conjugate points of ``curve`` swept by ``motion`` over the grid ``phi``.

    Parameters
    ----------
    curve : Curve
        Base profile in the moving frame (mm); its normal must point out of the material.
    motion, dmotion : callable
        ``motion(phi)`` gives the homogeneous transform(s) moving frame -> fixed frame, shape
        (..., 3, 3); ``dmotion`` its derivative with respect to phi.
    phi : array
        Motion parameter grid (rad), increasing.
    n_t : int
        Samples along the base curve.
    alpha_factor : float
        Alpha radius as a multiple of the largest grid spacing of the cloud.
    filter_tol : float
        Largest |n . v| (cosine) for a boundary point to be refined. The value only has to
        exceed the change of the meshing function across one grid cell; the refinement then
        fixes the accuracy.
    """
    t = np.linspace(0.0, 1.0, n_t)
    p, n = curve(t), curve.normal(t)
    M = motion(phi)
    cloud = apply(M[:, None], p[None, :])  # (n_phi, n_t, 2)
    h_t = np.linalg.norm(np.diff(cloud, axis=1), axis=-1).max()
    h_phi = np.linalg.norm(np.diff(cloud, axis=0), axis=-1).max()
    alpha = alpha_factor * max(h_t, h_phi)
    flat = cloud.reshape(-1, 2)
    bidx = alpha_boundary(flat, alpha)
    i_phi, i_t = np.divmod(bidx, n_t)
    f = meshing_function(M[i_phi], dmotion(phi)[i_phi], p[i_t], n[i_t])
    sel = np.abs(f) < filter_tol
    i_phi, i_t = i_phi[sel], i_t[sel]

    roots, i_phi = _refine_roots(curve, motion, dmotion, phi, t, i_phi, i_t)
    # one root per (phi, root) pair: neighbouring candidates converge to the same point
    key = np.unique(np.c_[i_phi, np.round(roots * 1e9)], axis=0, return_index=True)[1]
    i_phi, roots = i_phi[key], roots[key]
    ph = phi[i_phi]
    Mp, pr = motion(ph), curve(roots)
    res = meshing_function(Mp, dmotion(ph), pr, curve.normal(roots))
    return Envelope(apply(Mp, pr), roots, ph, res, int(len(bidx)))


def _refine_roots(curve: Curve, motion: Motion, dmotion: Motion, phi: np.ndarray, t: np.ndarray,
                  i_phi: np.ndarray, i_t: np.ndarray, iterations: int = 60):
    """Roots in t of the meshing function at fixed phi, bracketed next to each candidate.

    Vectorised bisection on the bracketing grid interval: 60 halvings of one grid step leave
    an error far below 1e-15 in t (sub-picometre on the curve).
    """
    def f(tt, ip):
        ph = phi[ip]
        return meshing_function(motion(ph), dmotion(ph), curve(tt), curve.normal(tt))

    n_t = len(t)
    lo = np.full(len(i_t), -1)
    for shift in (0, -1, 1, -2):
        a = np.clip(i_t + shift, 0, n_t - 2)
        fa, fb = f(t[a], i_phi), f(t[a + 1], i_phi)
        ok = (lo < 0) & (fa * fb <= 0)
        lo[ok] = a[ok]
    sel = lo >= 0
    i_phi, lo = i_phi[sel], lo[sel]
    a, b = t[lo].copy(), t[lo + 1].copy()
    fa = f(a, i_phi)
    for _ in range(iterations):
        mid = 0.5 * (a + b)
        fm = f(mid, i_phi)
        left = fa * fm <= 0
        b = np.where(left, mid, b)
        a = np.where(left, a, mid)
        fa = np.where(left, fa, fm)
    return 0.5 * (a + b), i_phi


@dataclass
class ProfileFit:
    """Smoothing-spline fit of envelope points as a polar function psi(R).

    Attributes
    ----------
    radius : (n,) array
        Sample radii (mm) of the fitted profile, increasing.
    psi : (n,) array
        Polar angle (rad) from the tooth (space) axis at those radii.
    residual_um : float
        Largest normal distance (um) of the envelope points from the fitted curve.
    """

    radius: np.ndarray
    psi: np.ndarray
    residual_um: float


def fit_profile(points: np.ndarray, n: int = 400, lam: float = 1e-10) -> ProfileFit:
    """Fit a smoothing spline psi(R) through envelope points given in a gear frame (mm).

    Polar angle psi is measured from the +Y axis towards +X. The fit is made on the arc
    coordinate R psi against R, both scaled by the radial extent of the points so ``lam``
    (:func:`scipy.interpolate.make_smoothing_spline`) is dimensionless. Edge-conjugate points
    are exact to about 1e-14 mm, so the default only regularises (residual ~1e-7 um);
    generalised cross-validation over-smooths such noise-free data by microns.
    """
    R = np.hypot(points[:, 0], points[:, 1])
    psi = np.arctan2(points[:, 0], points[:, 1])
    order = np.argsort(R)
    R, psi = R[order], psi[order]
    keep = np.r_[True, np.diff(R) > 1e-9]
    R, psi = R[keep], psi[keep]
    L = R[-1] - R[0]
    y0 = float(np.mean(R * psi))
    s = make_smoothing_spline((R - R[0]) / L, (R * psi - y0) / L, lam=lam)

    def arc(r):
        return s((r - R[0]) / L) * L + y0

    slope = s.derivative()((R - R[0]) / L)
    # normal distance ~ arc deviation times the cosine of the flank inclination
    resid = (R * psi - arc(R)) / np.sqrt(1.0 + slope**2)
    rr = np.linspace(R[0], R[-1], n)
    return ProfileFit(rr, arc(rr) / rr, float(np.max(np.abs(resid)) * 1e3))


def trace_branch(curve: Curve, motion: Motion, dmotion: Motion, env: Envelope, mask: np.ndarray,
                 n: int = 600) -> Envelope:
    """Densify one envelope branch between and just beyond its effective points.

    The effective points ``env[mask]`` (one branch, found on the cloud's boundary) fix which
    branch and which phi range are effective; the meshing equation is then solved in t on a
    fine phi grid near the interpolated t, and the branch is closed exactly where its
    generating point reaches an end of the base curve (t = 0 or 1).
    """
    ph, tt = env.phi[mask], env.t[mask]
    o = np.argsort(ph)
    ph, tt = ph[o], tt[o]
    step = np.median(np.diff(ph)) if len(ph) > 1 else 1e-3

    def f(t, p):
        return meshing_function(motion(p), dmotion(p), curve(t), curve.normal(t))

    fine = np.linspace(ph[0] - 6 * step, ph[-1] + 6 * step, n)
    guess = np.interp(fine, ph, tt, left=np.nan, right=np.nan)
    # linear extrapolation of t beyond the first/last effective point
    if len(ph) > 1:
        lo, hi = np.isnan(guess) & (fine < ph[0]), np.isnan(guess) & (fine > ph[-1])
        guess[lo] = tt[0] + (fine[lo] - ph[0]) * (tt[1] - tt[0]) / (ph[1] - ph[0])
        guess[hi] = tt[-1] + (fine[hi] - ph[-1]) * (tt[-1] - tt[-2]) / (ph[-1] - ph[-2])
    w = 4.0 * max(np.max(np.abs(np.diff(tt))), 1e-3)
    k = 33
    grid = np.clip(guess[:, None] + np.linspace(-w, w, k)[None, :], 0.0, 1.0)
    fg = f(grid, fine[:, None])
    sign_change = fg[:, :-1] * fg[:, 1:] <= 0
    centre = np.abs(np.linspace(-w, w, k)[:-1])
    score = np.where(sign_change, centre[None, :], np.inf)
    j = np.argmin(score, axis=1)
    ok = np.isfinite(score[np.arange(n), j]) & (grid[np.arange(n), j] < grid[np.arange(n), j + 1])
    a, b = grid[np.arange(n), j][ok], grid[np.arange(n), j + 1][ok]
    pf = fine[ok]
    fa = f(a, pf)
    for _ in range(60):
        mid = 0.5 * (a + b)
        fm = f(mid, pf)
        left = fa * fm <= 0
        b, a, fa = np.where(left, mid, b), np.where(left, a, mid), np.where(left, fa, fm)
    troot = 0.5 * (a + b)
    # close the branch exactly where its generating point runs off an end of the base curve
    ends_t, ends_p = [], []
    for edge, last in ((0, 0), (-1, -1)):
        g_edge = guess[edge]
        if 0.0 <= g_edge <= 1.0 or len(pf) == 0:
            continue
        t_end = 0.0 if g_edge < 0.0 else 1.0
        lo_p, hi_p = sorted((pf[last], fine[edge]))

        def g(p, t_end=t_end):
            return float(f(np.array([t_end]), np.array([p]))[0])

        ps = np.linspace(lo_p, hi_p, 41)
        gv = np.array([g(p) for p in ps])
        sc = np.nonzero(gv[:-1] * gv[1:] <= 0)[0]
        if len(sc):
            ends_p.append(brentq(g, ps[sc[0]], ps[sc[0] + 1], xtol=1e-15))
            ends_t.append(t_end)
    troot = np.r_[troot, ends_t]
    pf = np.r_[pf, ends_p]
    o = np.argsort(pf)
    troot, pf = troot[o], pf[o]
    M = motion(pf)
    res = meshing_function(M, dmotion(pf), curve(troot), curve.normal(troot))
    return Envelope(apply(M, curve(troot)), troot, pf, res, env.candidates)
