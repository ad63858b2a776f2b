"""The FE solver against closed forms (docs/fea.md); tolerances from the issue."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fea.core.facets import _project, _shape
from fea.core.material import Material
from fea.verification import verify

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", ["lame", "patch", "hertz", "roller", "torsion", "submodel"])
def test_verification_problem(name):
    checks = verify.PROBLEMS[name]()
    assert checks
    for c in checks:
        # each check carries its own tolerance: Lame 0.5 % (of the peak hoop stress), patch test
        # 0.5 %, Hertz p0 1 % and b 2 %, roller p0 2 % of the published 3585 MPa, torsion 0.1 %
        # (measured 3e-5 %: P2 on circular arcs); submodel p0 and line load 0.5 %, its cut-radius
        # move 0.2 % (the submodel issue; measured -0.02 %, -0.03 % and 0.002 %)
        assert c.passed, c.to_json()


def test_quadratic_shape_functions():
    xi = np.linspace(0, 1, 11)
    N, dN = _shape(xi)
    np.testing.assert_allclose(N.sum(axis=1), 1.0, atol=1e-15)  # partition of unity
    np.testing.assert_allclose(dN.sum(axis=1), 0.0, atol=1e-14)
    np.testing.assert_allclose(_shape(np.array([0.0, 1.0, 0.5]))[0], np.eye(3), atol=1e-15)


def test_projection_onto_a_circular_p2_segment():
    # a P2 segment through three points of the unit circle; its closest point to (2 cos t, 2 sin t)
    # is near the circle point at angle t, and the outward normal points away from the centre
    a = np.radians([10.0, 40.0, 25.0])
    seg = np.stack([np.cos(a), np.sin(a)], axis=1)[None]
    t = np.radians(30.0)
    x = np.array([[2 * np.cos(t), 2 * np.sin(t)]])
    # nodes run counter-clockwise (material inside): the right of the tangent is outward, sign +1
    eta, y, n = _project(x, seg, np.array([1.0]))
    # the quadratic interpolant of the arc deviates from the circle by ~(15 deg)^4 / 384 ~ 1e-5
    assert abs(np.hypot(*y[0]) - 1.0) < 1e-4
    assert np.dot(n[0], y[0]) > 0.999
    # the residual (x - y) is normal to the segment at the foot
    d = x[0] - y[0]
    assert abs(d[0] * n[0][1] - d[1] * n[0][0]) < 1e-10


def test_contact_modulus():
    s, a = Material(210_000.0, 0.3), Material(70_000.0, 0.3)
    # steel on aluminium, plane strain: E* = 57 692 MPa
    assert s.contact_modulus(a, "strain") == pytest.approx(57_692.3, rel=1e-5)


def test_swg_verify_json():
    r = subprocess.run([sys.executable, "-m", "cases.cli", "verify", "lame", "--json", "--quiet"],
                       capture_output=True, text=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["passed"] and all({"computed", "closed_form", "error_percent"} <= set(c) for c in data["checks"])


def test_ring_lifts_off_the_generator_near_the_minor_axis():
    # the contact forces balance and the two holding nodes carry nothing (symmetry), both to the
    # l1 norm of Newton's final residual, which varies from run to run with the threaded solves
    # (resultants 2.5e-9 to 1.2e-8 of the total seen, against a bound near 5e-7); the rim sits
    # on the contour at the major axis
    from fea.verification.ring_mounting import ring_mounting

    checks, info = ring_mounting(steps=3)
    assert all(c.passed for c in checks), [c.to_json() for c in checks]
    # contact about each major axis only; the rim stands off the contour at the minor axis
    assert 10.0 < info["contact_half_angle_deg"] < 80.0
    assert info["gap_at_minor_axis_um"] > 1.0


def test_cli_lists_every_problem():
    from cases.cli import VERIFY_PROBLEMS

    assert set(VERIFY_PROBLEMS) == set(verify.PROBLEMS)


def test_newton_with_the_driven_rotation_reproduces_the_torsion_torque():
    # the same annulus in torsion through solve_contact's constraint path (Newton, no contact):
    # the reaction must equal the closed-form torque to the discretisation error (3e-7 measured)
    from fea.core.constraints import mean_rotation
    from fea.core.solver import solve_contact
    from fea.verification.checks import one_body
    from fea.verification.shapes import annulus

    a, b, theta = 10.0, 20.0, 1e-3
    mat = Material(210_000.0, 0.3)
    m, basis, K, _, mu = one_body(annulus(a, b, 0.5), "ring", mat)
    c = mean_rotation(basis, m.boundaries["inner"])
    fixed = basis.get_dofs(m.boundaries["outer"]).all()
    u, rep = solve_contact(K, np.zeros(basis.N), fixed, np.zeros(basis.N), [], constraint=(c, theta))
    assert c @ u == pytest.approx(theta, rel=1e-12)
    assert rep.reaction == pytest.approx(4 * np.pi * mu * theta * a**2 * b**2 / (b**2 - a**2), rel=1e-5)
