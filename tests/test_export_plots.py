"""Tests for synthesis.export (outlines, CSV, DXF) and synthesis.plots (PNG figures).

They use the session's synthesis of the paper's case (tests/conftest.py).
"""

from __future__ import annotations

import csv
import dataclasses
from collections import Counter

import numpy as np
import pytest

from synthesis import export, plots
from synthesis.profiles import polar

UM = 1e-3  # one micrometre in mm
# points closer than this (mm) are one point: export._SAME_POINT_MM, the dedupe tolerance
SAME_POINT_MM = export._SAME_POINT_MM


@pytest.fixture(scope="module")
def result(paper_result):
    return paper_result


CASES = [(name, body) for name in ("traditional", "conjugate") for body in ("fs", "cs")]


def _side(result, name, body):
    return getattr(result.designs[name], body)


def _signed_area(p: np.ndarray) -> float:
    """Shoelace area (mm^2) of the polygon p, closed from the last point to the first."""
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _radii(gear, body):
    """(smallest, largest) radius of the body's boundary: root and tip circles."""
    return (gear.r_ff, gear.r_af) if body == "fs" else (gear.r_ac, gear.r_fc)


# -- outlines --------------------------------------------------------------------------------
@pytest.mark.parametrize("name, body", CASES)
def test_tooth_outline_is_one_ccw_tooth_without_duplicates(result, gear, name, body):
    p = export.tooth_outline(_side(result, name, body), body, gear)
    steps = np.hypot(*np.diff(p, axis=0).T)
    assert steps.min() > SAME_POINT_MM
    z = gear.z_f if body == "fs" else gear.z_c
    _, psi = polar(p)
    start, end = (np.pi / z, -np.pi / z) if body == "fs" else (-np.pi / z, np.pi / z)
    # the lands are built by from_polar at exactly +-pi/z: only rounding (~1e-15 rad) remains
    assert psi[0] == pytest.approx(start, abs=1e-12)
    assert psi[-1] == pytest.approx(end, abs=1e-12)
    # closed through the gear centre: counter-clockwise (positive) for the FS tooth with its
    # material inside; the CS material lies outside, so CCW about it is clockwise about the centre
    area = _signed_area(np.vstack([p, [[0.0, 0.0]]]))
    assert area > 0 if body == "fs" else area < 0
    # locally too: on the tooth axis the outline runs over the FS tip towards -x (material below,
    # on the left) and along the CS root land towards +x (material above, on the left)
    i = int(np.argmin(np.abs(p[:, 0])))
    assert np.sign(p[i + 1, 0] - p[i, 0]) == (-1.0 if body == "fs" else 1.0)
    R = np.hypot(*p.T)
    lo, hi = _radii(gear, body)
    # root and tip circles bound the tooth; 1e-9 mm covers rounding of the land arcs (~1e-14 mm)
    assert lo - 1e-9 <= R.min() and R.max() <= hi + 1e-9


@pytest.mark.parametrize("name, body", CASES)
def test_gear_outline_repeats_the_tooth_z_times(result, gear, name, body):
    side = _side(result, name, body)
    tooth = export.tooth_outline(side, body, gear)
    g = export.gear_outline(side, body, gear)
    z = gear.z_f if body == "fs" else gear.z_c
    # consecutive teeth share the end point, kept once; the closing point is not repeated
    assert len(g) == z * (len(tooth) - 1)
    closed = np.vstack([g, g[:1]])
    assert np.hypot(*np.diff(closed, axis=0).T).min() > SAME_POINT_MM
    R = np.hypot(*g.T)
    lo, hi = _radii(gear, body)
    # the tip land is an arc at the addendum circle, truncated there by 60 bisections: rounding only
    assert (R.max() if body == "fs" else R.min()) == pytest.approx(hi if body == "fs" else lo, abs=1e-9)
    # the root land lies on the root circle and the fillet is tangent to it: 1e-6 mm (brief)
    assert (R.min() if body == "fs" else R.max()) == pytest.approx(lo if body == "fs" else hi, abs=1e-6)
    area = _signed_area(g)
    assert area > 0 if body == "fs" else area < 0
    # tooth 1 is tooth 0 turned by one pitch (CCW for the FS, CW for the CS): rounding only
    a = (1.0 if body == "fs" else -1.0) * 2.0 * np.pi / z
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    n = len(tooth) - 1
    np.testing.assert_allclose(g[n:2 * n], tooth[:-1] @ rot.T, rtol=0, atol=1e-12)


def _distance_to_polyline(q: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Distance (mm) of points q to the polyline P (both ordered along the same curve)."""
    A, B = P[:-1], P[1:]
    j = np.clip(np.searchsorted(np.cumsum(np.r_[0.0, np.hypot(*np.diff(P, axis=0).T)]),
                                np.cumsum(np.r_[0.0, np.hypot(*np.diff(q, axis=0).T)])) - 1, 0, len(A) - 1)
    best = np.full(len(q), np.inf)
    for dj in range(-3, 4):  # the arc-length guess is good to a vertex or two
        k = np.clip(j + dj, 0, len(A) - 1)
        ab = B[k] - A[k]
        t = np.clip(np.einsum("ij,ij->i", q - A[k], ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
        best = np.minimum(best, np.hypot(*(A[k] + t[:, None] * ab - q).T))
    return best


@pytest.mark.parametrize("name, body", CASES)
def test_resampled_outline_spacing_and_chord_error(result, gear, name, body):
    side = _side(result, name, body)
    native = export.tooth_outline(side, body, gear)
    p = export.tooth_outline(side, body, gear, max_spacing_um=1.0)
    # the requested vertex spacing, plus rounding
    assert np.hypot(*np.diff(p, axis=0).T).max() <= 1.0 * UM + 1e-12
    np.testing.assert_array_equal(p[[0, -1]], native[[0, -1]])
    # native samples lie on the splines the polyline follows; the curvature-adaptive steps aim
    # at export.CHORD_TOL_NM = 2 nm of sagitta, 5 nm leaves room for that estimate
    assert _distance_to_polyline(native, p).max() < 5e-6


def test_outline_rejects_wrong_body(result, gear):
    with pytest.raises(ValueError):
        export.tooth_outline(result.designs["conjugate"].cs, "fs", gear)
    with pytest.raises(ValueError):
        export.tooth_outline(result.designs["conjugate"].fs, "ring", gear)


# -- CSV -------------------------------------------------------------------------------------
def _read_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_profiles_csv_round_trip(result, gear, tmp_path):
    design = result.designs["conjugate"]
    path = export.write_profiles_csv(design, tmp_path / "profiles.csv")
    header, rows = _read_csv(path)
    assert header == ["body", "flank", "piece", "x_mm", "y_mm"]
    counts = Counter((r[0], r[1], r[2]) for r in rows)
    for body in ("fs", "cs"):
        side = getattr(design, body)
        for flank in ("left", "right"):
            for piece, curve in zip(export.PIECE_NAMES, side.pieces):
                assert counts[(body, flank, piece)] == len(curve.points)
    assert len(counts) == 2 * 2 * len(export.PIECE_NAMES)
    xy = np.array([[float(r[3]), float(r[4])] for r in rows])
    assert np.isfinite(xy).all()
    # numpy reads the same file, header as field names
    data = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert len(data) == len(rows)
    np.testing.assert_array_equal(np.c_[data["x_mm"], data["y_mm"]], xy)
    # values are the gear-centred samples; 9 decimals round to 5e-10 mm
    sel = [i for i, r in enumerate(rows) if r[:3] == ["fs", "right", "addendum"]]
    np.testing.assert_allclose(xy[sel], design.fs.addendum.points + [0.0, gear.r_m], rtol=0, atol=5e-10)
    sel = [i for i, r in enumerate(rows) if r[:3] == ["cs", "left", "dedendum"]]
    np.testing.assert_allclose(xy[sel], design.cs.mirrored().dedendum.points, rtol=0, atol=5e-10)


def test_writers_leave_no_partial_file(result, tmp_path, monkeypatch):
    design = result.designs["traditional"]
    target = tmp_path / "profiles.csv"
    target.write_text("old\n")

    def failing_lines(design):
        yield "fs,left,root_land,0.0,0.0\n"
        raise RuntimeError("disk full")

    monkeypatch.setattr(export, "_csv_lines", failing_lines)
    with pytest.raises(RuntimeError):
        export.write_profiles_csv(design, target)
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["profiles.csv"]

    import ezdxf.document

    def failing_saveas(self, filename, *a, **k):
        with open(filename, "w") as f:
            f.write("  0\nSECTION\n")
        raise OSError("disk full")

    monkeypatch.setattr(ezdxf.document.Drawing, "saveas", failing_saveas)
    (tmp_path / "fs_tooth.dxf").write_text("old\n")
    with pytest.raises(OSError):
        export.write_dxf(design, tmp_path)
    assert (tmp_path / "fs_tooth.dxf").read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fs_tooth.dxf", "profiles.csv"]


# -- DXF -------------------------------------------------------------------------------------
def test_dxf_files_read_back(result, gear, tmp_path):
    import ezdxf

    design = result.designs["conjugate"]
    files = export.write_dxf(design, tmp_path / "dxf")
    assert [f.name for f in files] == ["fs_tooth.dxf", "cs_tooth.dxf", "fs_gear.dxf", "cs_gear.dxf"]
    for f in files:
        body, kind = f.stem.split("_")
        doc = ezdxf.readfile(f)
        assert doc.dxfversion == "AC1024"  # R2010
        assert doc.header["$INSUNITS"] == 4  # millimetres
        entities = list(doc.modelspace())
        assert [e.dxftype() for e in entities] == ["LWPOLYLINE"]
        pl = entities[0]
        assert pl.closed == (kind == "gear")
        if kind == "tooth":
            ref = export.tooth_outline(getattr(design, body), body, gear, max_spacing_um=export.DXF_SPACING_UM)
        else:
            ref = export.gear_outline(getattr(design, body), body, gear, max_spacing_um=export.DXF_GEAR_SPACING_UM,
                                      chord_tol_nm=export.DXF_GEAR_CHORD_NM)
        pts = np.array(pl.get_points("xy"))
        assert pts.shape == ref.shape
        # ezdxf writes shortest round-trip float text: the vertices come back bit for bit
        np.testing.assert_array_equal(pts, ref)


# -- plots -----------------------------------------------------------------------------------
def _check_png(path):
    import matplotlib.image

    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    img = matplotlib.image.imread(path)
    assert img.shape[0] > 300 and img.shape[1] > 300
    assert np.ptp(img[..., :3]) > 0  # something was drawn


def test_plot_all_writes_pngs(result, tmp_path):
    paths = plots.plot_all(result, tmp_path / "plots")
    assert [p.name for p in paths] == ["tooth_pairs.png", "clearance.png", "contact_position.png"]
    for p in paths:
        _check_png(p)
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == sorted(p.name for p in paths)


def test_plots_with_one_design(result, tmp_path):
    one = dataclasses.replace(result, designs={"traditional": result.designs["traditional"]},
                              analyses={"traditional": result.analyses["traditional"]})
    for p in plots.plot_all(one, tmp_path):
        _check_png(p)
