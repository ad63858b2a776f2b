"""Tests for synthesis.kinematics.Kinematics (exact elliptical wave-generator kinematics).

The reference gear is the paper's: m = 0.268 mm, z_f = 160, z_c = 162, w0 = 1.0, h_f* = 0.75, with a
rim thickness s = 0.43 mm (docs/synthesis.md: about 0.01 m z_f), so r_m = 21.024 mm, a = 21.292 mm.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from synthesis.kinematics import Kinematics, ellipse_perimeter

EPS = np.finfo(float).eps

# -- the paper's gear ------------------------------------------------------------------------
M_MOD = 0.268  # module (mm)
Z_F, Z_C = 160, 162
W0 = 1.0
HF_STAR = 0.75
RIM_S = 0.43  # rim thickness (mm)
R_PF = M_MOD * Z_F / 2.0  # FS pitch radius, 21.44 mm
R_FF = R_PF - HF_STAR * M_MOD  # FS root radius
R_M = R_FF - RIM_S / 2.0  # neutral layer radius, mid-rim
A = R_M + W0 * M_MOD  # semi-major axis of the deformed neutral curve


@pytest.fixture(scope="module")
def kin() -> Kinematics:
    return Kinematics(r_m=R_M, a=A, z_f=Z_F, z_c=Z_C)


def _rotation_blocks(M: np.ndarray) -> np.ndarray:
    return M[..., :2, :2]


# -- perimeter preservation --------------------------------------------------------------------
def test_radii_of_paper_gear():
    # plain arithmetic on exactly representable inputs: double-precision roundoff only.
    assert R_PF == pytest.approx(21.44, abs=1e-12)
    assert R_M == pytest.approx(21.024, abs=1e-12)
    assert A == pytest.approx(21.292, abs=1e-12)


def test_b_is_perimeter_preserving(kin):
    # brentq runs with xtol = rtol = 1e-15 on b and dP/db ~ pi, so the perimeter is exact to a few ulp;
    # 1e-12 relative leaves a wide margin for the elliptic-integral evaluation (ellipe is ~1 ulp accurate).
    assert ellipse_perimeter(kin.a, kin.b) == pytest.approx(2.0 * np.pi * R_M, rel=1e-12)


def test_b_offset_from_naive_minor_axis(kin):
    # docs/synthesis.md: b = r_m - w0 m - about 1.7 um; computed value is -1.719 um, the band
    # (-1.8, -1.6) um is a physical plausibility window, not a numerical tolerance.
    diff = kin.b - (R_M - W0 * M_MOD)
    assert -1.8e-3 < diff < -1.6e-3
    assert kin.b < kin.a


# -- characteristic angles -----------------------------------------------------------------
def test_phi_and_gamma_at_quarter_turn(kin):
    # phi(90 deg) is a quarter perimeter over r_m = pi/2 up to roundoff of E(m) and brentq (~1e-16 rad);
    # 1e-12 rad is double-precision roundoff with margin.
    assert float(kin.phi(np.pi / 2)) == pytest.approx(np.pi / 2, abs=1e-12)
    # gamma(90 deg) = pi/2 (1 - z_f/z_c) = pi/z_c: half a CS pitch (1.111 deg for 162 teeth), same roundoff.
    assert float(kin.gamma(np.pi / 2)) == pytest.approx(np.pi / Z_C, abs=1e-12)
    assert np.degrees(float(kin.gamma(np.pi / 2))) == pytest.approx(180.0 / Z_C, abs=1e-10)


def test_angles_vanish_on_major_axis(kin):
    # at phi1 = 0 every quantity is an odd function evaluated at 0: exact zero up to roundoff.
    assert abs(float(kin.phi(0.0))) <= 1e-15
    assert abs(float(kin.gamma(0.0))) <= 1e-15
    assert abs(float(kin.beta(0.0))) <= 1e-15
    assert abs(float(kin.mu(0.0))) <= 1e-15


def test_mu_vanishes_on_both_axes(kin):
    # r' = (a^2 - b^2) sin cos ... vanishes on the axes; at 90 deg cos(pi/2) ~ 6e-17 is roundoff, so mu ~ 1e-17.
    for phi1 in (0.0, np.pi / 2, -np.pi / 2, np.pi):
        assert abs(float(kin.mu(phi1))) <= 1e-14
    # and mu is not trivially zero in between (sanity of the test); the magnitude ~ (a-b)/r_m ~ 0.0128
    assert abs(float(kin.mu(np.pi / 4))) > 1e-3


def test_radius_on_axes(kin):
    # r(0) = a and r(90 deg) = b from the closed form: double-precision roundoff only.
    r0 = float(kin.radius(0.0)[0])
    r90 = float(kin.radius(np.pi / 2)[0])
    assert r0 == pytest.approx(kin.a, abs=1e-12)
    assert r90 == pytest.approx(kin.b, abs=1e-12)


def test_M21_on_axes(kin):
    # closed-form values of the transform at the axes: double-precision roundoff (entries are O(r) = 21 mm).
    M0 = kin.M21(0.0)
    np.testing.assert_allclose(M0, [[1, 0, 0], [0, 1, kin.a], [0, 0, 1]], atol=1e-12)
    M90 = kin.M21(np.pi / 2)
    g = np.pi / Z_C
    np.testing.assert_allclose(M90[:2, 2], [kin.b * np.sin(g), kin.b * np.cos(g)], atol=1e-12)


# -- arc length ----------------------------------------------------------------------------
@pytest.mark.parametrize("phi1", [-4.0, -np.pi, -2.0, -1.0, -0.3, 0.05, 0.7, np.pi / 2, 1.9, 2.6, 3.5, 5.0, 7.0])
def test_arc_length_against_quadrature(kin, phi1):
    def speed(x):
        r, r1 = kin.radius(x, order=1)
        return float(np.sqrt(r * r + r1 * r1))

    # integrate piecewise over at most a quarter turn so quad's roundoff-limited error estimate stays small
    edges = np.linspace(0.0, phi1, int(np.ceil(abs(phi1) / (np.pi / 2))) + 1)
    parts = [quad(speed, lo, hi, epsabs=1e-12, epsrel=0.0, limit=200) for lo, hi in zip(edges[:-1], edges[1:])]
    ref, err = sum(p[0] for p in parts), sum(p[1] for p in parts)
    # adaptive Gauss-Kronrod on a smooth periodic integrand: its error estimate is below ~3e-12 mm; the
    # closed form (incomplete elliptic integral) is exact to roundoff ~1e-14 mm (|s| <= 150 mm): 1e-11 mm.
    assert err < 1e-11
    assert float(kin.arc_length(phi1)) == pytest.approx(ref, abs=1e-11)


def test_arc_length_odd_and_periodic(kin):
    x = np.linspace(-3.0, 3.0, 61)
    quarter = 2.0 * np.pi * R_M / 4.0
    # odd symmetry and one-perimeter-per-turn: identities of the ellipse, roundoff on values up to 250 mm.
    np.testing.assert_allclose(kin.arc_length(-x), -kin.arc_length(x), atol=1e-12)
    np.testing.assert_allclose(kin.arc_length(x + 2 * np.pi) - kin.arc_length(x), 4 * quarter, atol=1e-11)


# -- inverse mapping -------------------------------------------------------------------------
def test_phi1_from_phi_inverts_phi(kin):
    phi = np.linspace(-np.pi, np.pi, 721)
    phi1 = kin.phi1_from_phi(phi)
    # Newton to 1e-14 rad on a mapping with slope ~1: error is roundoff of phi (~4e-16 rad per unit) x a few.
    np.testing.assert_allclose(kin.phi(phi1), phi, rtol=0, atol=1e-12)
    # and the other way round (phi1 -> phi -> phi1)
    x = np.linspace(-np.pi, np.pi, 721)
    np.testing.assert_allclose(kin.phi1_from_phi(kin.phi(x)), x, rtol=0, atol=1e-12)


def test_phi1_from_phi_scalar(kin):
    # scalar input is accepted; tolerance as above (Newton to 1e-14, roundoff-limited).
    x = kin.phi1_from_phi(2.0 * np.pi / Z_F)
    assert float(kin.phi(x)) == pytest.approx(2.0 * np.pi / Z_F, abs=1e-12)


# -- rigid motion ----------------------------------------------------------------------------
PHI1_GRID = np.linspace(-3.5, 3.5, 141)


def test_M21_rotation_orthonormal(kin):
    M = kin.M21(PHI1_GRID)
    assert M.shape == (len(PHI1_GRID), 3, 3)
    R = _rotation_blocks(M)
    # cos/sin of the same angle: orthonormality to a few ulp; 1e-14 is double-precision roundoff.
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(2), R.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-14)
    np.testing.assert_array_equal(M[..., 2, :], np.broadcast_to([0.0, 0.0, 1.0], (len(PHI1_GRID), 3)))


def test_M21_preserves_distances(kin):
    rng = np.random.default_rng(1)
    p = rng.uniform(-1.0, 1.0, size=(len(PHI1_GRID), 2))
    q = rng.uniform(-1.0, 1.0, size=(len(PHI1_GRID), 2))
    P, Q = kin.to_cs(p, PHI1_GRID), kin.to_cs(q, PHI1_GRID)
    # images are ~21 mm from the origin; subtracting them loses ~eps*21 mm = 5e-15 mm: roundoff.
    np.testing.assert_allclose(np.linalg.norm(P - Q, axis=1), np.linalg.norm(p - q, axis=1), atol=1e-13)


def test_to_cs_matches_matrix_product(kin):
    rng = np.random.default_rng(2)
    p = rng.uniform(-1.0, 1.0, size=(len(PHI1_GRID), 2))
    M = kin.M21(PHI1_GRID)
    ref = np.einsum("nij,nj->ni", M, np.c_[p, np.ones(len(p))])[:, :2]
    # two evaluations of the same products in a different order: roundoff on ~21 mm values.
    np.testing.assert_allclose(kin.to_cs(p, PHI1_GRID), ref, atol=1e-13)


def test_to_fs_inverts_to_cs(kin):
    rng = np.random.default_rng(3)
    p = rng.uniform(-1.0, 1.0, size=(len(PHI1_GRID), 2))
    # round trip through a ~21 mm translation: roundoff of eps*21 mm ~ 5e-15 mm, far below 1e-12 mm.
    np.testing.assert_allclose(kin.to_fs(kin.to_cs(p, PHI1_GRID), PHI1_GRID), p, atol=1e-12)
    # broadcasting: one point, many phi1
    back = kin.to_fs(kin.to_cs(np.array([0.1, 0.3]), PHI1_GRID), PHI1_GRID)
    np.testing.assert_allclose(back, np.broadcast_to([0.1, 0.3], back.shape), atol=1e-12)


# -- derivatives against central finite differences --------------------------------------------
# r(phi1) ~ r_m + ((a - b)/2) cos 2 phi1 + ..., so |r^(k)| <= ~2^(k-1) (a - b) (plus small harmonics).
# A central difference of step h has truncation error h^2/6 |f'''| (first derivative) or h^2/12 |f''''|
# (second difference), and roundoff ~eps |f| / h (resp. 4 eps |f| / h^2), f ~ 21 mm.
H1 = 1e-4


def _bound_first(h, third, scale):
    """Truncation h^2/6 |f'''| plus roundoff eps |f|/h, both with a safety factor of 3."""
    return 3.0 * (h * h / 6.0 * third + EPS * scale / h)


def test_radius_first_derivative_fd(kin):
    x = PHI1_GRID
    r, r1 = kin.radius(x, order=1)
    fd = (kin.radius(x + H1)[0] - kin.radius(x - H1)[0]) / (2 * H1)
    # truncation h^2/6 |r'''| with |r'''| <~ 4 (a - b) = 2.2 mm, roundoff eps*21/h: ~1.1e-8 mm with factor 3.
    tol = _bound_first(H1, 4.0 * (kin.a - kin.b), kin.a)
    np.testing.assert_allclose(r1, fd, rtol=0, atol=tol)


def test_radius_second_derivative_fd(kin):
    x = PHI1_GRID
    r, r1, r2 = kin.radius(x, order=2)
    # (a) central difference of the analytic r': same truncation/roundoff budget as above with |r''''| ~ 8(a-b).
    fd1 = (kin.radius(x + H1, order=1)[1] - kin.radius(x - H1, order=1)[1]) / (2 * H1)
    np.testing.assert_allclose(r2, fd1, rtol=0, atol=_bound_first(H1, 8.0 * (kin.a - kin.b), kin.a))
    # (b) second difference of r itself with a larger step h = 1e-3 to keep roundoff 4 eps r / h^2 ~ 2e-8 small:
    # truncation h^2/12 |r''''| ~ 1e-6/12 * 4.3 = 3.6e-7 mm; tolerance 3x the sum.
    h = 1e-3
    fd2 = (kin.radius(x + h)[0] - 2 * r + kin.radius(x - h)[0]) / h**2
    tol = 3.0 * (h * h / 12.0 * 8.0 * (kin.a - kin.b) + 4 * EPS * kin.a / h**2)
    np.testing.assert_allclose(r2, fd2, rtol=0, atol=tol)


def test_angle_derivatives_fd(kin):
    x = PHI1_GRID
    r, g, b, r1, dg, db = kin.angles(x, derivatives=True)
    _, gp, bp = kin.angles(x + H1)
    _, gm, bm = kin.angles(x - H1)
    # gamma''' and beta''' are O((a - b)/r_m) ~ 0.05 rad; angles are O(4) rad so roundoff eps*4/h ~ 1e-11.
    tol = _bound_first(H1, 1.0, 4.0)
    np.testing.assert_allclose(dg, (gp - gm) / (2 * H1), rtol=0, atol=tol)
    np.testing.assert_allclose(db, (bp - bm) / (2 * H1), rtol=0, atol=tol)


def test_dM21_fd(kin):
    x = PHI1_GRID
    D = kin.dM21(x)
    fd = (kin.M21(x + H1) - kin.M21(x - H1)) / (2 * H1)
    # translation entries r sin(gamma), r cos(gamma): third derivative dominated by r''' <~ 4 (a - b) plus
    # r gamma'^3-type terms (<1e-2 mm); rotation entries have third derivative O(beta'^3) << 1.
    # roundoff eps * 21 mm / h: total ~1.1e-8 with factor 3 (observed max 3.6e-9).
    tol = _bound_first(H1, 4.0 * (kin.a - kin.b) + 0.1, kin.a)
    np.testing.assert_allclose(D, fd, rtol=0, atol=tol)
    np.testing.assert_array_equal(D[..., 2, :], 0.0)


# -- meshing function ------------------------------------------------------------------------
def test_meshing_function_on_tooth_axis_at_major_axis(kin):
    p1 = np.array([0.0, 0.5])  # point on the tooth axis Y1
    n1 = np.array([0.0, 1.0])  # normal along Y1
    f = float(kin.meshing_function(p1, n1, 0.0))
    # a cosine: bounded by 1 up to roundoff (1e-15).
    assert np.isfinite(f)
    assert abs(f) <= 1.0 + 1e-15
    # by the mirror symmetry of the wave generator about its major axis the value is 0 there; the terms are
    # products of sin(0), so only roundoff remains.
    assert abs(f) <= 1e-12


def test_meshing_function_odd_in_phi1(kin):
    # Mirror symmetry P = diag(-1, 1): M21(-phi1) = P M21(phi1) P and dM21(-phi1) = -P dM21(phi1) P, so for
    # a point and normal on the tooth axis f(-phi1) = -f(phi1). Values are cosines: roundoff ~1e-15.
    x = np.linspace(0.0, 1.5, 31)
    p1, n1 = np.array([0.0, 0.3]), np.array([0.0, 1.0])
    fp = kin.meshing_function(p1, n1, x)
    fm = kin.meshing_function(p1, n1, -x)
    np.testing.assert_allclose(fm, -fp, atol=1e-13)
    assert np.all(np.abs(fp) <= 1.0 + 1e-15)


def test_meshing_function_is_cosine_of_relative_velocity(kin):
    # Independent evaluation: relative velocity in S2 from a finite difference of to_cs, normal rotated by
    # W21; the cosine agrees with the analytic one to the finite-difference truncation (h^2 |v''|/6 / |v|).
    rng = np.random.default_rng(4)
    x = np.linspace(-1.5, 1.5, 31)
    p1 = rng.uniform(-0.5, 0.5, size=(len(x), 2))
    ang = rng.uniform(0, 2 * np.pi, size=len(x))
    n1 = np.c_[np.cos(ang), np.sin(ang)]
    f = kin.meshing_function(p1, n1, x)
    h = 1e-5
    v = (kin.to_cs(p1, x + h) - kin.to_cs(p1, x - h)) / (2 * h)
    W = kin.M21(x)[:, :2, :2]
    nw = np.einsum("nij,nj->ni", W, n1)
    ref = np.sum(nw * v, axis=1) / np.linalg.norm(v, axis=1)
    # |v| >= 2.4e-3 mm/rad on this sample, so truncation (1e-10/6 * ~2 mm)/|v| ~ 1.4e-8 and roundoff
    # (eps * 21 mm / h)/|v| ~ 2e-7 of the cosine: 1e-6 covers both.
    np.testing.assert_allclose(f, ref, atol=1e-6)


# -- property-based tests over the valid parameter space ------------------------------------
def _kin_from(m: float, half_z: int, w0: float) -> Kinematics:
    z_f = 2 * half_z
    s = 0.01 * m * z_f
    r_m = m * z_f / 2.0 - HF_STAR * m - s / 2.0
    return Kinematics(r_m=r_m, a=r_m + w0 * m, z_f=z_f, z_c=z_f + 2)


gears = st.builds(
    _kin_from,
    st.floats(0.1, 2.0, allow_nan=False, allow_infinity=False),
    st.integers(30, 200),  # z_f even in [60, 400]
    st.floats(0.6, 1.4, allow_nan=False, allow_infinity=False),
)


@settings(max_examples=50, deadline=None)
@given(gears)
def test_prop_perimeter_preserved(k):
    # brentq to 1e-15 relative: perimeter exact to roundoff; 1e-12 relative is generous.
    assert ellipse_perimeter(k.a, k.b) == pytest.approx(2 * np.pi * k.r_m, rel=1e-12)
    # an ellipse with a + b = 2 r_m is longer than the circle, so b sits strictly below r_m - w0 m
    assert k.b < 2 * k.r_m - k.a
    assert 0 < k.b < k.r_m < k.a


@settings(max_examples=50, deadline=None)
@given(gears)
def test_prop_gamma_at_quarter_turn(k):
    # phi(pi/2) = pi/2 by perimeter preservation; roundoff of the elliptic integrals ~1e-16 rad.
    assert float(k.phi(np.pi / 2)) == pytest.approx(np.pi / 2, abs=1e-12)
    assert float(k.gamma(np.pi / 2)) == pytest.approx(np.pi / k.z_c, abs=1e-12)


@settings(max_examples=50, deadline=None)
@given(gears)
def test_prop_phi_monotone(k):
    x = np.linspace(0.0, np.pi / 2, 400)
    phi = k.phi(x)
    # dphi/dphi1 = sqrt(r^2 + r'^2)/r_m >= b/r_m > 0.9, so each step of 3.9e-3 rad must increase phi by
    # at least 0.9 x 3.9e-3 (exact inequality, roundoff is 1e-16).
    assert np.all(np.diff(phi) > 0.9 * (x[1] - x[0]))
    assert float(phi[0]) == 0.0


@settings(max_examples=50, deadline=None)
@given(gears, st.floats(-np.pi, np.pi, allow_nan=False))
def test_prop_inverse_round_trip(k, phi):
    # Newton to 1e-14 rad; roundoff of phi near pi is ~4e-16: 1e-12 rad is a wide margin.
    phi1 = k.phi1_from_phi(phi)
    assert float(k.phi(phi1)) == pytest.approx(phi, abs=1e-12)
    assert float(k.phi1_from_phi(k.phi(phi))) == pytest.approx(phi, abs=1e-12)


@settings(max_examples=50, deadline=None)
@given(gears)
def test_prop_M21_rotation_orthonormal(k):
    R = k.M21(np.linspace(-np.pi, np.pi, 37))[:, :2, :2]
    # cos/sin of one angle: double-precision roundoff.
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(2), R.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-14)
