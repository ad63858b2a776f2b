"""Tests for synthesis.envelope: edge-conjugate points against closed-form envelopes, alpha shapes, fits."""

from __future__ import annotations

import numpy as np
import pytest

from synthesis.curves import Curve
from synthesis.envelope import alpha_boundary, apply, edge_conjugate_points, fit_profile, meshing_function
from synthesis.kinematics import Kinematics

UM = 1e-3  # one micrometre in mm
NORMAL_TOL = 0.05 * UM  # issue requirement on the envelope accuracy


# -- rack rolling on a pitch circle: the envelope of a straight flank is an involute ---------------
R_P = 10.0  # pitch radius (mm)
ALPHA = np.radians(20.0)  # pressure angle
R_B = R_P * np.cos(ALPHA)  # base circle
PHI_MAX = 0.15


def rolling_motion(phi):
    """M(phi) = Rot(phi) @ Trans(r_p phi, 0): the rack frame seen from the gear, shape (..., 3, 3)."""
    phi = np.asarray(phi, dtype=float)
    c, s, tx = np.cos(phi), np.sin(phi), R_P * phi
    M = np.zeros(phi.shape + (3, 3))
    M[..., 0, 0], M[..., 0, 1], M[..., 0, 2] = c, -s, c * tx
    M[..., 1, 0], M[..., 1, 1], M[..., 1, 2] = s, c, s * tx
    M[..., 2, 2] = 1.0
    return M


def rolling_dmotion(phi):
    """Analytic d/dphi of :func:`rolling_motion`."""
    phi = np.asarray(phi, dtype=float)
    c, s, tx = np.cos(phi), np.sin(phi), R_P * phi
    D = np.zeros(phi.shape + (3, 3))
    D[..., 0, 0], D[..., 0, 1], D[..., 0, 2] = -s, -c, -s * tx + c * R_P
    D[..., 1, 0], D[..., 1, 1], D[..., 1, 2] = c, -s, c * tx + s * R_P
    return D


def involute(x):
    return np.tan(x) - x


def rack_flank(u_half: float = 0.8, n: int = 300) -> Curve:
    """Straight flank through the pitch point (0, r_p), inclined by alpha from the tooth axis.

    Direction (sin alpha, cos alpha) (upwards, away from the gear): the material of the rack tooth is on the
    left (-x side), the normal (cos alpha, -sin alpha) points into the clearance.
    """
    u = np.linspace(-u_half, u_half, n)
    return Curve(np.c_[u * np.sin(ALPHA), R_P + u * np.cos(ALPHA)], "rack flank")


@pytest.fixture(scope="module")
def rack_envelope():
    curve = rack_flank()
    phi = np.linspace(-PHI_MAX, PHI_MAX, 301)
    return curve, phi, edge_conjugate_points(curve, rolling_motion, rolling_dmotion, phi)


def test_rolling_dmotion_matches_finite_difference():
    # sanity of the test's own motion: central difference with h = 1e-6, truncation h^2/6 * |M'''| ~ 1e-12
    # * r_p, roundoff eps * 2 / h ~ 4e-10: 1e-8.
    phi = np.linspace(-0.2, 0.2, 9)
    h = 1e-6
    fd = (rolling_motion(phi + h) - rolling_motion(phi - h)) / (2 * h)
    np.testing.assert_allclose(rolling_dmotion(phi), fd, atol=1e-8)


def test_rack_flank_orientation():
    curve = rack_flank()
    # a straight line interpolated by a spline: normal exact to roundoff.
    np.testing.assert_allclose(curve.normal(0.5), [np.cos(ALPHA), -np.sin(ALPHA)], atol=1e-12)


def test_rack_envelope_is_involute(rack_envelope):
    _, phi, env = rack_envelope
    P = env.points
    R = np.hypot(P[:, 0], P[:, 1])
    psi = np.arctan2(P[:, 0], P[:, 1])  # polar angle from +Y towards +X, as in fit_profile
    assert np.all(R > R_B)
    a_R = np.arccos(R_B / R)
    # psi(r_p) = 0 (the pitch point is on the flank at phi = 0); the rack's right flank generates the
    # branch psi = +(inv a_R - inv alpha): the envelope point moves to +x as it climbs above the pitch circle.
    dev = {sign: R * (psi - sign * (involute(a_R) - involute(ALPHA))) * np.cos(a_R) for sign in (1, -1)}
    # the other branch is far away (sanity: the branch choice is not ambiguous)
    assert np.max(np.abs(dev[-1])) > 100 * NORMAL_TOL
    # bisection to 1e-15 in t on an exactly interpolated straight line: the error is roundoff, far below
    # the 0.05 um issue requirement.
    assert np.max(np.abs(dev[1])) < NORMAL_TOL


def test_rack_envelope_coverage(rack_envelope):
    _, phi, env = rack_envelope
    assert len(env.points) >= 100
    assert env.candidates >= len(env.points)
    # contact at phi is on the rack flank at u = -r_p phi sin(alpha); its distance from the gear centre is the
    # radius of the envelope point (the motion is rigid), so the envelope spans [R(+phi_max), R(-phi_max)].
    def radius_at(ph):
        u = -R_P * ph * np.sin(ALPHA)
        return np.hypot(u * np.sin(ALPHA) + R_P * ph, R_P + u * np.cos(ALPHA))

    r_lo, r_hi = radius_at(PHI_MAX), radius_at(-PHI_MAX)
    R = np.hypot(*env.points.T)
    # at least 95 % of the analytic radial range must be covered (points at the end positions phi = +-phi_max
    # lie on the boundary of the swept region too, so in practice the whole range is found).
    assert R.min() <= r_lo + 0.025 * (r_hi - r_lo)
    assert R.max() >= r_hi - 0.025 * (r_hi - r_lo)
    assert np.all((R >= r_lo - 1e-9) & (R <= r_hi + 1e-9))
    # and the generating phi values cover the whole motion grid
    assert env.phi.min() == pytest.approx(-PHI_MAX) and env.phi.max() == pytest.approx(PHI_MAX)


def test_rack_envelope_generating_points(rack_envelope):
    curve, _, env = rack_envelope
    # the generating rack point is the foot of the instant centre on the flank, u = -r_p phi sin(alpha);
    # exact straight-line spline + bisection to ~1e-15 in t (length 1.6 mm): 1e-9 mm is roundoff with margin.
    u = -R_P * env.phi * np.sin(ALPHA)
    np.testing.assert_allclose(curve(env.t), np.c_[u * np.sin(ALPHA), R_P + u * np.cos(ALPHA)], atol=1e-9)
    # the envelope points are the images of the generating points
    np.testing.assert_allclose(env.points, apply(rolling_motion(env.phi), curve(env.t)), atol=1e-12)


def test_rack_envelope_meshing_residual(rack_envelope):
    _, _, env = rack_envelope
    # 60 bisections leave the root to ~1e-18 in t; the meshing cosine there is roundoff, 1e-10 is the
    # requirement.
    assert np.all(np.isfinite(env.residual))
    assert np.max(np.abs(env.residual)) < 1e-10


def test_rack_envelope_independent_of_flank_orientation():
    # the envelope is a property of the swept set: the reversed flank (material on the other side) must give
    # the same points (same tolerance as the involute check).
    phi = np.linspace(-PHI_MAX, PHI_MAX, 151)
    fwd = edge_conjugate_points(rack_flank(), rolling_motion, rolling_dmotion, phi)
    rev = edge_conjugate_points(rack_flank().reversed(), rolling_motion, rolling_dmotion, phi)
    assert len(fwd.points) >= 100 and len(rev.points) >= 100
    key = lambda e: e.points[np.lexsort((e.points[:, 1], e.phi))]  # noqa: E731
    a, b = key(fwd), key(rev)
    assert a.shape == b.shape
    np.testing.assert_allclose(a, b, atol=NORMAL_TOL)


# -- a circle translated along a circle: envelope is two concentric circles -----------------------
RHO = 1.0  # radius of the moving circle (mm)
R_C = 5.0  # radius of the centre's path (mm)


def translation_motion(phi):
    """Pure translation by (R_c sin phi, R_c cos phi), shape (..., 3, 3)."""
    phi = np.asarray(phi, dtype=float)
    M = np.zeros(phi.shape + (3, 3))
    M[..., 0, 0] = M[..., 1, 1] = M[..., 2, 2] = 1.0
    M[..., 0, 2], M[..., 1, 2] = R_C * np.sin(phi), R_C * np.cos(phi)
    return M


def translation_dmotion(phi):
    phi = np.asarray(phi, dtype=float)
    D = np.zeros(phi.shape + (3, 3))
    D[..., 0, 2], D[..., 1, 2] = R_C * np.cos(phi), -R_C * np.sin(phi)
    return D


def test_translated_circle_envelope_two_branches():
    # A 330 deg counter-clockwise arc (material inside, on the left), gap of 30 deg centred on +X. Over
    # phi in [-1, 1] rad the contact points +-(sin phi, cos phi) stay within +-57 deg of the Y axis, so they
    # never fall into the gap and both branches are complete. (A fully closed curve is avoided because the
    # non-periodic quintic spline would have a kink at the seam.)
    th = np.radians(np.linspace(15.0, 345.0, 331))
    curve = Curve(np.c_[RHO * np.cos(th), RHO * np.sin(th)], "circle arc")
    np.testing.assert_allclose(curve.normal(0.5), [-1.0, 0.0], atol=1e-9)  # outward normal at 180 deg
    phi = np.linspace(-1.0, 1.0, 201)
    env = edge_conjugate_points(curve, translation_motion, translation_dmotion, phi)

    R = np.hypot(*env.points.T)
    d_in, d_out = np.abs(R - (R_C - RHO)), np.abs(R - (R_C + RHO))
    # every refined root of n . v = 0 at fixed phi is a point whose normal is radial, i.e. on R_c +- rho;
    # the spline interpolates the circle to ~1e-13 mm (quintic, 1 deg spacing), far below 0.05 um.
    assert np.all(np.minimum(d_in, d_out) < NORMAL_TOL)
    inner, outer = d_in < NORMAL_TOL, d_out < NORMAL_TOL
    # both branches, each at (nearly) every phi of the grid
    assert inner.sum() >= 0.9 * len(phi) and outer.sum() >= 0.9 * len(phi)
    assert np.unique(env.phi[inner]).size >= 0.9 * len(phi)
    assert np.unique(env.phi[outer]).size >= 0.9 * len(phi)
    # position along each branch: the point sits on the ray through the centre at angle phi
    psi = np.arctan2(env.points[:, 0], env.points[:, 1])
    np.testing.assert_allclose(psi, env.phi, atol=1e-9)
    assert np.max(np.abs(env.residual)) < 1e-10


# -- alpha shapes -----------------------------------------------------------------------------
def test_alpha_boundary_square_grid():
    n = 30
    g = np.linspace(0.0, 1.0, n)
    X, Y = np.meshgrid(g, g)
    P = np.c_[X.ravel(), Y.ravel()]
    h = g[1] - g[0]
    perimeter = np.flatnonzero((P[:, 0] == 0) | (P[:, 0] == 1) | (P[:, 1] == 0) | (P[:, 1] == 1))
    assert len(perimeter) == 4 * (n - 1)
    # grid triangles have circumradius h / sqrt(2) = 0.71 h; any alpha above that keeps them all, and the
    # shape is the full square (convex, so large alpha changes nothing).
    for alpha in (1.0 * h, 2.0 * h, 5.0 * h, 100.0):
        b = alpha_boundary(P, alpha)
        np.testing.assert_array_equal(np.sort(b), perimeter)


def test_alpha_boundary_annulus_has_no_interior_points():
    radii = np.linspace(1.0, 2.0, 11)
    theta = np.linspace(0.0, 2 * np.pi, 120, endpoint=False)
    RR, TT = np.meshgrid(radii, theta)
    P = np.c_[(RR * np.cos(TT)).ravel(), (RR * np.sin(TT)).ravel()]
    rad = RR.ravel()
    on_rings = np.flatnonzero((rad == 1.0) | (rad == 2.0))
    # cells are ~0.1 x (0.05 .. 0.1): circumradius <= ~0.075; the hole's triangles have circumradius ~1.
    for alpha in (0.1, 0.2, 0.5):
        b = alpha_boundary(P, alpha)
        assert np.all((rad[b] == 1.0) | (rad[b] == 2.0)), "interior point on the boundary"
        np.testing.assert_array_equal(np.sort(b), on_rings)
    # with alpha beyond the hole's circumradius the hole fills: only the outer ring remains
    b = alpha_boundary(P, 10.0)
    np.testing.assert_array_equal(np.sort(b), np.flatnonzero(rad == 2.0))


# -- profile fit -------------------------------------------------------------------------------
def _polar_curve(R):
    return 0.05 + 0.02 * (R - 10.0) + 0.01 * (R - 10.0) ** 2 + 0.003 * np.sin(3.0 * R)


def _polar_points(R):
    psi = _polar_curve(R)
    return np.c_[R * np.sin(psi), R * np.cos(psi)]


def test_fit_profile_exact_points_small_lambda():
    rng = np.random.default_rng(0)
    R = np.sort(rng.uniform(9.5, 10.5, 200))
    pts = _polar_points(R)[rng.permutation(200)]  # order must not matter
    fit = fit_profile(pts, lam=1e-12)
    # noise-free data and a nearly interpolating spline: residual ~1e-6 um (lam = 1e-12 and roundoff of the
    # spline solve); 1e-3 um is the requirement.
    assert fit.residual_um < 1e-3
    assert fit.radius[0] == pytest.approx(R.min()) and fit.radius[-1] == pytest.approx(R.max())
    assert np.all(np.diff(fit.radius) > 0)
    # the fitted curve itself: cubic-spline interpolation error ~h^4 |f''''| plus natural end conditions,
    # observed 1e-4 um in R psi; 1e-2 um leaves a margin.
    assert np.max(np.abs(fit.radius * (fit.psi - _polar_curve(fit.radius)))) < 1e-2 * UM


def test_fit_profile_exact_points_default_lambda():
    R = np.linspace(9.5, 10.5, 200)
    fit = fit_profile(_polar_points(R))
    # requirement from the brief: exact samples of a smooth curve must fit to 1e-3 um.
    assert fit.residual_um < 1e-3


def test_fit_profile_default_lambda_far_below_one_micrometre():
    R = np.linspace(9.5, 10.5, 200)
    fit = fit_profile(_polar_points(R))
    # docs/synthesis.md: fit residual "must be far below 1 um"; 0.1 um is an order of magnitude below.
    assert fit.residual_um < 0.1


# -- consistency with the gear kinematics ----------------------------------------------------------
def test_meshing_function_matches_kinematics():
    # envelope.meshing_function evaluates (W n) . (dM p) / |dM p|, Kinematics.meshing_function
    # n . (W^T dM p) / |W^T dM p|: the same cosine, so they agree to roundoff (1e-13 on a cosine).
    m, z_f = 0.268, 160
    r_m = m * z_f / 2 - 0.75 * m - 0.43 / 2
    kin = Kinematics(r_m=r_m, a=r_m + m, z_f=z_f, z_c=z_f + 2)
    rng = np.random.default_rng(5)
    phi1 = np.linspace(-1.5, 1.5, 41)
    p = rng.uniform(-0.5, 0.5, size=(len(phi1), 2))
    ang = rng.uniform(0, 2 * np.pi, size=len(phi1))
    n = np.c_[np.cos(ang), np.sin(ang)]
    np.testing.assert_allclose(meshing_function(kin.M21(phi1), kin.dM21(phi1), p, n),
                               kin.meshing_function(p, n, phi1), atol=1e-13)
