"""Submodels: the global field's interpolation at patch points, and the patch cut."""

from types import SimpleNamespace

import numpy as np
import pytest
from skfem import Basis, ElementTriP2, ElementVector

from fea.gear.probe import probe_matrix
from fea.verification.shapes import annulus, mesh


@pytest.fixture(scope="module")
def ring():
    m = mesh(annulus(1.0, 2.0, 0.3), ("ring",))
    return m, Basis(m, ElementVector(ElementTriP2()), intorder=1)


def test_probe_reproduces_a_linear_field_on_curved_elements(ring):
    # an isoparametric P2 space holds every linear field exactly, curved edges included: the
    # interpolation at any point, the exact circle's points too, is the field to roundoff
    m, basis = ring
    X = basis.doflocs
    u = np.empty(basis.N)
    u[0::2] = 0.3 + 2.0 * X[0, 0::2] - 0.5 * X[1, 0::2]
    u[1::2] = -1.0 + 0.7 * X[0, 1::2] + 1.5 * X[1, 1::2]
    rng = np.random.default_rng(1)
    r, t = np.sqrt(rng.uniform(1.0, 4.0, 400)), rng.uniform(0, 2 * np.pi, 400)
    r[:20] = 2.0  # on the outer circle, just outside the P2 chords
    x = np.vstack([r * np.cos(t), r * np.sin(t)])
    v = (probe_matrix(basis, x, np.arange(m.t.shape[1])) @ u).reshape(2, -1)
    np.testing.assert_allclose(v[0], 0.3 + 2.0 * x[0] - 0.5 * x[1], atol=1e-11)
    np.testing.assert_allclose(v[1], -1.0 + 0.7 * x[0] + 1.5 * x[1], atol=1e-11)


def test_probe_refuses_a_point_outside_the_body(ring):
    m, basis = ring
    with pytest.raises(ValueError, match="outside the global body"):
        probe_matrix(basis, np.array([[0.5], [0.0]]), np.arange(m.t.shape[1]))


def test_penalty_ladder_climbs_by_decades_to_the_end():
    from fea.gear.patch import penalty_ladder

    assert penalty_ladder(1e7, 1e9) == pytest.approx([1e7, 1e8, 1e9])
    assert penalty_ladder(1e7, 3e8) == pytest.approx([1e7, 1e8, 3e8])
    assert penalty_ladder(1e9, 1e9) == [1e9]


def test_force_match_meets_a_hardening_contact_force():
    # a line contact stiffens as it spreads: F(t) = a t^1.5 (t the approach); the secant steps
    # must meet the target to the relative tolerance in a few solves
    from fea.gear.patch import force_match

    class Rep:
        def __init__(self, F):
            self.states = [SimpleNamespace(pressure=np.array([F]), weight=np.array([1.0]))]
            self.newton_iterations = 1

    a, t0 = 2.0e6, 1e-4

    def solve(u):
        return u, Rep(a * u[0] ** 1.5)

    u0 = np.array([t0])
    u, rep, t, n = force_match(solve, u0, Rep(a * t0 ** 1.5), np.array([1.0]), target=30.0, rel=1e-6)
    assert a * u[0] ** 1.5 == pytest.approx(30.0, rel=1e-6)
    assert t == pytest.approx(u[0] - t0) and n <= 8


def test_submodel_error_adds_mesh_and_cut_moves_in_quadrature():
    from fea.gear.patch import SubmodelResult
    from fea.gear.submodel import submodel_error

    def res(p):
        return SubmodelResult(p, 1.0, 1.0, 0.0, 1, 1, 0.0, 0, np.zeros(0), {})

    e = submodel_error(res(1000.0), res(1003.0), res(996.0))
    assert e["mesh"] == pytest.approx(0.3) and e["cut"] == pytest.approx(0.4)
    assert e["percent"] == pytest.approx(0.5)


def test_reduction_error_from_the_peak_errors():
    from postprocess.compare import stress_reduction_error_percent

    # r = 100 (1 - c / t): dr = 100 (c / t) sqrt(e_t^2 + e_c^2) with relative errors e (percent / 100)
    t = {"peak_contact_pressure_mpa": 8000.0, "peak_contact_pressure_error_percent": 0.3}
    c = {"peak_contact_pressure_mpa": 7600.0, "peak_contact_pressure_error_percent": 0.4}
    assert stress_reduction_error_percent(t, c) == pytest.approx(0.95 * 0.5)
    assert stress_reduction_error_percent(t, {"peak_contact_pressure_mpa": 7600.0}) is None


def test_the_reduction_takes_the_global_drive_once_for_both_designs():
    # with the bands' own errors known, those add in quadrature and the drive's measured move of
    # the reduction is added once: the two peaks' drive errors are not independent
    from postprocess.compare import REDUCTION_DRIVE_ERROR_POINTS, stress_reduction_error_percent

    t = {"peak_contact_pressure_mpa": 8000.0, "peak_contact_pressure_error_percent": 1.24,
         "peak_contact_pressure_band_error_percent": 0.3}
    c = {"peak_contact_pressure_mpa": 7600.0, "peak_contact_pressure_error_percent": 1.27,
         "peak_contact_pressure_band_error_percent": 0.4}
    assert stress_reduction_error_percent(t, c) == pytest.approx(np.hypot(0.95 * 0.5, REDUCTION_DRIVE_ERROR_POINTS))
    # an older summary without the band's share: the whole errors, as if independent
    old = {k: v for k, v in c.items() if k != "peak_contact_pressure_band_error_percent"}
    assert stress_reduction_error_percent(t, old) == pytest.approx(0.95 * np.hypot(1.24, 1.27))


def test_hertz_patch_groups_lie_where_they_belong():
    # the cut of each half-disk patch lies on its circle, the axis on x = 0, the surfaces on the
    # cylinder arc and the block top: the OCC intersection kept the exact curves
    from fea.verification.hertz_submodel import _hertz_patch
    from meshing.io import to_skfem
    from meshing.submodel import Patch, PatchSizes, patch_mesh

    R, rc = 10.0, 0.5
    spots = np.c_[np.linspace(0.0, 0.2, 5), np.zeros(5)]
    pm = patch_mesh(_hertz_patch(R, 6.4, 6.4), [Patch(b, np.zeros(2), rc, spots) for b in ("cylinder", "block")],
                    PatchSizes(20.0, 100.0, 100.0, 0.3),
                    classify=lambda body, pts: f"{body}_axis" if np.all(np.abs(pts[:, 0]) < 1e-9) else None)
    m = to_skfem(pm)

    def nodes(group):
        return m.p[:, np.unique(m.facets[:, m.boundaries[group]])]

    for b in ("cylinder", "block"):
        np.testing.assert_allclose(np.hypot(*nodes(f"{b}_cut")), rc, rtol=1e-9)
        np.testing.assert_allclose(nodes(f"{b}_axis")[0], 0.0, atol=1e-12)
    arc = nodes("cylinder_surface")
    np.testing.assert_allclose(np.hypot(arc[0], arc[1] - R), R, rtol=1e-9)
    np.testing.assert_allclose(nodes("block_surface")[1], 0.0, atol=1e-12)


def test_a_failed_band_submodel_leaves_the_global_headline():
    # a band the submodel could not resolve may be the peak: the headline stays the global
    # model's, and the summary says why
    from postprocess.results import GLOBAL_DRIVE_ERROR_PERCENT, submodel_headline

    rows = [{"tooth": 3, "side": "left", "s_mm": [0.1, 0.2], "centre_mm": [0.0, 1.0], "peak_mpa": 800.0,
             "submodel_peak_mpa": 900.0, "submodel_error_percent": 0.2},
            {"tooth": 5, "side": "right", "s_mm": [0.1, 0.2], "peak_mpa": 790.0,
             "submodel_failed": "ConvergenceError: stalled"}]
    from postprocess.summary import DesignSummary

    summary = DesignSummary.from_json({"peak_contact_pressure_mpa": 800.0})
    out = submodel_headline(summary, rows, z_f=160).to_json()
    assert out["peak_contact_pressure_mpa"] == 800.0 and "global_peak_contact_pressure_mpa" not in out
    assert "ConvergenceError" in out["warnings"][0]
    ok = submodel_headline(summary, rows[:1], z_f=160).to_json()
    assert ok["peak_contact_pressure_mpa"] == 900.0 and ok["global_peak_contact_pressure_mpa"] == 800.0
    assert ok["peak_contact_pressure_error_percent"] == pytest.approx(np.hypot(0.2, GLOBAL_DRIVE_ERROR_PERCENT), abs=1e-3)
    assert ok["peak_contact_pressure_band_error_percent"] == pytest.approx(0.2)
    assert ok["peak_contact_at"]["s_mm"] == pytest.approx(0.15)


def test_a_failed_band_is_stood_in_for_by_its_mirror_half_a_turn_away():
    # under the two-lobe generator FS teeth i and i + z_f / 2 mesh alike: a resolved mirror band
    # with the same global peak (within 0.5 %) stands in, its error widened by the global difference
    from postprocess.results import GLOBAL_DRIVE_ERROR_PERCENT, submodel_headline
    from postprocess.summary import DesignSummary

    def rows(mirror_peak: float, tooth: int = 58) -> list[dict]:
        return [{"tooth": 138, "side": "left", "s_mm": [0.1, 0.2], "peak_mpa": 800.0,
                 "submodel_failed": "ConvergenceError: stalled"},
                {"tooth": tooth, "side": "left", "s_mm": [0.1, 0.2], "centre_mm": [0.0, 1.0], "peak_mpa": mirror_peak,
                 "submodel_peak_mpa": 950.0, "submodel_error_percent": 0.3}]

    summary = DesignSummary.from_json({"peak_contact_pressure_mpa": 800.0})
    out = submodel_headline(summary, rows(802.0), z_f=160).to_json()
    assert out["peak_contact_pressure_mpa"] == 950.0 and out["peak_contact_source"] == "submodel"
    assert out["peak_contact_pressure_error_percent"] == pytest.approx(
        np.sqrt(0.3 ** 2 + 0.25 ** 2 + GLOBAL_DRIVE_ERROR_PERCENT ** 2), abs=1e-3)
    assert out["submodels"][0]["submodel_stand_in"] == 58 and "tooth 58 stands in" in out["warnings"][0]
    # no stand-in: global peaks 1 % apart, the band on another tooth, or no tooth half a turn away
    for bad, z_f in ((rows(808.0), 160), (rows(802.0, tooth=57), 160), (rows(802.0), 161)):
        out = submodel_headline(summary, bad, z_f=z_f).to_json()
        assert out["peak_contact_pressure_mpa"] == 800.0 and "the global model's" in out["warnings"][0]


def test_a_comparison_mixes_no_submodel_peak_with_a_global_one():
    from cases.run import _like_for_like

    designs = {"traditional": {"fea": {"peak_contact_pressure_mpa": 8100.0, "global_peak_contact_pressure_mpa": 6400.0,
                                       "peak_contact_source": "submodel", "peak_contact_pressure_error_percent": 0.7}},
               "conjugate": {"fea": {"peak_contact_pressure_mpa": 5850.0}}}
    _like_for_like(designs, lambda msg: None)
    t = designs["traditional"]["fea"]
    assert t["peak_contact_pressure_mpa"] == 6400.0 and t["submodel_peak_contact_pressure_mpa"] == 8100.0
    assert t["peak_contact_pressure_error_percent"] is None
