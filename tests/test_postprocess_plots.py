"""Figures of the comparison report (postprocess.contact_plots and load_plots, on results read by
postprocess.design_result) and the sector render (postprocess.render, its off-screen probe
postprocess.offscreen), on small synthetic results written to tmp_path."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import PathCollection
from matplotlib.image import imread

from common.plotstyle import DPI
from postprocess import contact_plots, design_result, load_plots, offscreen, render

R_FLANK = 21.5  # mm, radius of the fake contact points


def _write_design(folder: Path, points: list[tuple], summary: dict) -> Path:
    """points: (tooth, side, s_mm, angle_deg, pressure_mpa); positions on a circle of R_FLANK."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "summary.json").write_text(json.dumps(summary))
    with open(folder / "contact.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["tooth", "side", "s_mm", "x_mm", "y_mm", "pressure_mpa", "gap_um"])
        for tooth, side, s, a, p in points:
            x, y = R_FLANK * np.sin(np.radians(a)), R_FLANK * np.cos(np.radians(a))
            w.writerow([tooth, side, f"{s:.6f}", f"{x:.6f}", f"{y:.6f}", f"{p:.4f}", "-0.01"])
    return folder


@pytest.fixture
def designs(tmp_path) -> dict[str, design_result.DesignResult]:
    # tooth pitch 2.25 deg (160 teeth); teeth 0-2 around the +y major axis, 80-81 around -y.
    # "traditional": narrow bands, one singular tip-edge point (5000 MPa) on tooth 1
    trad = [(0, "left", 0.30, 0.0, 400.0), (0, "left", 0.31, 0.02, 700.0),
            (1, "left", 0.40, 2.25, 800.0), (1, "left", 0.42, 2.27, 5000.0),
            (2, "left", 0.25, 4.5, 300.0), (80, "left", 0.30, 180.0, 500.0),
            (81, "left", 0.35, 182.25, 900.0)]
    conj = [(0, "left", 0.10, 0.0, 100.0), (0, "left", 0.12, 0.02, 200.0), (0, "left", 0.30, 0.03, 150.0),
            (1, "right", 0.20, 2.25, 250.0), (1, "left", 0.42, 2.27, 3000.0),
            (2, "tip", 0.05, 4.5, 20.0), (80, "left", 0.15, 180.0, 120.0), (81, "left", 0.20, -177.75, 600.0)]
    a = _write_design(tmp_path / "traditional", trad, {
        "peak_contact_pressure_mpa": 5000.0, "peak_flank_pressure_mpa": 900.0, "teeth_in_contact": 5,
        "edge_contact_teeth": [1], "load_share": {"0": 0.1, "1": 0.5, "2": 0.2, "80": 0.15, "81": 0.05}})
    b = _write_design(tmp_path / "conjugate", conj, {
        "peak_contact_pressure_mpa": 3000.0, "peak_flank_pressure_mpa": 600.0, "teeth_in_contact": 5,
        "edge_contact_teeth": [1], "load_share": {"0": 0.3, "1": 0.3, "2": 0.01, "80": 0.19, "81": 0.2}})
    return {"traditional": design_result.load_design(a), "conjugate": design_result.load_design(b)}


def _png_shape(path: Path) -> tuple[int, int]:
    img = imread(path)
    assert img.ndim == 3 and np.ptp(img) > 0  # decodes, and is not one flat colour
    return img.shape[:2]


def _size_px(width_in: float, height_in: float) -> tuple[int, int]:
    # savefig without bbox_inches="tight": exactly figsize * dpi pixels (rounded)
    return round(height_in * DPI), round(width_in * DPI)


# -- loader --------------------------------------------------------------------------------
def test_load_design_reads_arrays_and_angles(designs):
    d = designs["conjugate"]
    assert d.name == "conjugate"
    assert d.tooth.dtype.kind == "i" and list(d.tooth[:3]) == [0, 0, 0]
    assert list(d.side[3:6]) == ["right", "left", "tip"]
    assert d.pressure_mpa[4] == 3000.0
    # the csv holds positions to 1e-6 mm at r = 21.5 mm: angles good to ~1e-5 deg
    assert d.angle_deg[[0, 3, 6]] == pytest.approx([0.0, 2.25, 180.0], abs=1e-4)
    # -177.75 deg wraps into [-90, 270): 182.25
    assert d.angle_deg[7] == pytest.approx(182.25, abs=1e-4)
    assert d.load_share == {0: 0.3, 1: 0.3, 2: 0.01, 80: 0.19, 81: 0.2}
    assert d.edge_teeth == [1]


def test_load_design_without_contact(tmp_path):
    d = design_result.load_design(_write_design(tmp_path / "none", [], {"load_share": {}}))
    assert d.tooth.size == 0 and d.pressure_mpa.size == 0
    out = contact_plots.plot_contact_map({"none": d}, tmp_path / "map.png")
    assert _png_shape(out) == _size_px(14.0, 3.3 + 1.0)


# -- contact map ---------------------------------------------------------------------------
def test_contact_map_shares_one_colour_scale(designs, tmp_path):
    out = contact_plots.plot_contact_map(designs, tmp_path / "map.png")
    assert _png_shape(out) == _size_px(14.0, 3.3 * 2 + 1.0)

    fig = contact_plots.contact_map_figure(designs)
    # every scatter of every panel and the colourbar's colour strip (the last axes)
    coloured = [c for ax in fig.axes for c in ax.collections if c.get_array() is not None]
    assert any(c in fig.axes[-1].collections for c in coloured)
    norms = {(c.norm.vmin, c.norm.vmax) for c in coloured}
    assert len(norms) == 1  # one scale
    vmin, vmax = norms.pop()
    # the top is the larger away-from-edges peak of the two designs, the bottom 2 % of it
    assert vmax == 900.0 and vmin == pytest.approx(0.02 * 900.0)
    # both designs appear in both angle windows (around 0 and 180 deg) with colour
    def scatters(ax, coloured: bool):
        return [c for c in ax.collections if isinstance(c, PathCollection) and (c.get_array() is not None) == coloured]

    panels_with_points = sum(1 for ax in fig.axes if scatters(ax, True))
    assert panels_with_points == 4
    for d in designs.values():
        ordinary = ~np.isin(d.tooth, d.edge_teeth)
        assert d.pressure_mpa[ordinary].max() <= vmax  # no ordinary band is clipped
    # the singular tip-edge points above the scale are ringed: one per design
    rings = [c for ax in fig.axes for c in scatters(ax, False)]
    assert sum(len(c.get_offsets()) for c in rings) == 2


def test_pressure_scale_falls_back_to_a_percentile(designs):
    for d in designs.values():
        d.summary.pop("peak_flank_pressure_mpa")
    _, vmax, note = contact_plots.pressure_scale(designs)
    pooled = np.concatenate([d.pressure_mpa for d in designs.values()])
    assert vmax == pytest.approx(np.percentile(pooled, 98.0))
    assert "percentile" in note


def test_angle_windows_cover_every_contact(designs):
    windows = design_result.angle_windows(designs)
    assert len(windows) == 2  # the two meshing zones, 180 deg apart
    for d in designs.values():
        a = d.angle_deg
        assert all(any(lo <= x <= hi for lo, hi in windows) for x in a)


# -- flank pressure, load share, sweep -----------------------------------------------------
def test_most_loaded_teeth_are_the_largest_shares(designs):
    assert design_result.most_loaded_teeth(designs["traditional"], 3) == [1, 2, 80]
    # tie 0.3 / 0.3: the smaller id first
    assert design_result.most_loaded_teeth(designs["conjugate"], 3) == [0, 1, 81]
    assert design_result.most_loaded_teeth(designs["conjugate"], 10) == [0, 1, 81, 80, 2]


def test_flank_pressure_draws_the_most_loaded_teeth(designs, tmp_path, monkeypatch):
    figures = []
    real_save = contact_plots.save_png
    monkeypatch.setattr(contact_plots, "save_png", lambda fig, path: figures.append(fig) or real_save(fig, path))
    out = contact_plots.plot_flank_pressure(designs, tmp_path / "flank.png", teeth=2)
    assert _png_shape(out) == _size_px(11.0, 6.0)
    labels = [t.get_text() for t in figures[0].axes[0].get_legend().get_texts()]
    teeth = {(lab.split(":")[0], int(lab.split("tooth ")[1].split(",")[0])) for lab in labels}
    assert teeth == {("traditional", 1), ("traditional", 2), ("conjugate", 0), ("conjugate", 1)}
    # conjugate tooth 1 has contact on both flanks: one line each
    assert sum(lab.startswith("conjugate: #2 tooth 1,") for lab in labels) == 2


def test_load_share_and_sweep_pngs(designs, tmp_path):
    assert _png_shape(load_plots.plot_load_share(designs, tmp_path / "share.png")) == _size_px(12.0, 5.5)
    sweep = {name: [{"torque_nm": t, "peak_contact_pressure_mpa": 100 * t, "peak_flank_pressure_mpa": 50 * t,
                     "teeth_in_contact": int(t)} for t in (22.0, 5.5, 11.0)] for name in designs}
    assert _png_shape(load_plots.plot_sweep(sweep, tmp_path / "sweep.png")) == _size_px(12.0, 5.0)


# -- sector render -------------------------------------------------------------------------
def _annulus_triangles(r0: float, r1: float, n: int) -> list[np.ndarray]:
    """Straight-sided triangle6 corners+midpoints (6, 2) of an annulus cut into n sectors."""
    t = np.radians(np.linspace(0.0, 360.0, n + 1))
    out = []
    for k in range(n):
        corners = ((r0, t[k]), (r0, t[k + 1]), (r1, t[k + 1]), (r1, t[k]))
        p = [np.array([r * np.sin(a), r * np.cos(a)]) for r, a in corners]
        for a, b, c in ((p[0], p[1], p[2]), (p[0], p[2], p[3])):
            out.append(np.array([a, b, c, (a + b) / 2, (b + c) / 2, (c + a) / 2]))
    return out


def _write_vtu(path: Path, *, n: int = 72, scale: float = 1.0) -> Path:
    """A two-ring result like write_vtu's: FS r 20-21, CS r 21.2-22, 5 deg cells; the FS outer
    edge is the flank (line3), loaded (100 MPa x scale) within 10 deg of the major axis."""
    import meshio

    tris = _annulus_triangles(20.0, 21.0, n) + _annulus_triangles(21.2, 22.0, n)
    pts = np.vstack(tris)
    tri = np.arange(len(pts)).reshape(-1, 6)
    t = np.radians(np.linspace(0.0, 360.0, n + 1))
    ends = np.c_[21.0 * np.sin(t), 21.0 * np.cos(t)]
    mids = 21.0 * np.c_[np.sin(0.5 * (t[:-1] + t[1:])), np.cos(0.5 * (t[:-1] + t[1:]))]
    base = len(pts)
    pts = np.vstack([pts, ends, mids])
    lines = np.c_[base + np.arange(n), base + np.arange(1, n + 1), base + n + 1 + np.arange(n)]
    mid_angle = np.degrees(np.arctan2(mids[:, 0], mids[:, 1]))
    pressure = np.where(np.abs(mid_angle) < 10.0, 100.0 * scale, 0.0)
    body = np.r_[np.zeros(len(tri) // 2), np.ones(len(tri) // 2)]
    nan_t = np.full(len(tri), np.nan)
    mesh = meshio.Mesh(
        np.c_[pts, np.zeros(len(pts))], [("triangle6", tri), ("line3", lines)],
        point_data={"displacement": np.c_[1e-3 * pts / 21.0, np.zeros(len(pts))],
                    "von_mises": np.full(len(pts), 50.0 * scale)},
        cell_data={"contact_pressure": [nan_t, pressure], "gap_um": [nan_t, np.zeros(n)],
                   "slip_um": [nan_t, np.zeros(n)], "contact_status": [np.full(len(tri), -1.0), (pressure > 0) * 1.0],
                   "body": [body, np.zeros(n)]})
    mesh.write(path, file_format="vtu")
    return path


def _centroid_angles(mesh) -> np.ndarray:
    # straight-sided cells: VTK's cell centre is the corners' mean, computed here independently
    conn = np.asarray(mesh.cell_connectivity)
    off = np.asarray(mesh.cell_offsets)
    corners = [conn[off[i]:off[i] + (3 if mesh.celltypes[i] == render.QUADRATIC_TRIANGLE else 2)]
               for i in range(mesh.n_cells)]
    c = np.array([mesh.points[k].mean(axis=0) for k in corners])
    return np.degrees(np.arctan2(c[:, 0], c[:, 1]))


@pytest.mark.parametrize("centre", [0.0, 180.0, -45.0])
def test_crop_sector_keeps_exactly_the_cells_in_the_window(tmp_path, centre):
    pv = pytest.importorskip("pyvista")
    mesh = pv.read(_write_vtu(tmp_path / "r.vtu"))
    half = 12.0
    inside = np.abs((_centroid_angles(mesh) - centre + 180.0) % 360.0 - 180.0) <= half
    sector = render.crop_sector(mesh, centre, half)
    # centroids lie 1.7 deg or more from the window edges (5 deg cells, edges at 12 deg off
    # multiples of 5 deg), so no cell is on the fence and the counts must agree exactly
    assert sector.n_cells == inside.sum() > 0
    kept = _centroid_angles(sector)
    assert np.all(np.abs((kept - centre + 180.0) % 360.0 - 180.0) <= half)
    assert set(np.unique(sector.celltypes)) == {render.QUADRATIC_EDGE, render.QUADRATIC_TRIANGLE}
    assert "von_mises" in sector.point_data and "contact_pressure" in sector.cell_data


def _can_render() -> None:
    try:
        offscreen.check_offscreen()
    except RuntimeError as e:
        if os.environ.get("CI"):  # CI's machine is set up by the Makefile to render
            raise
        pytest.skip(str(e))


def test_sector_ranges_are_common_to_all_files(tmp_path):
    pytest.importorskip("pyvista")
    _can_render()  # sector_ranges checks first that the limits can serve a picture
    a, b = _write_vtu(tmp_path / "a.vtu"), _write_vtu(tmp_path / "b.vtu", scale=2.0)
    vm, p = render.sector_ranges([a, b], centre_deg=0.0, half_width_deg=12.0)
    # constant fields: the percentile is the value itself; b doubles both. The pressure scale is
    # logarithmic, PRESSURE_SPAN below the largest facet pressure
    span = render.PRESSURE_SPAN
    assert vm == pytest.approx((0.0, 100.0)) and p == pytest.approx((200.0 / span, 200.0))
    vm_a, p_a = render.sector_ranges([a], centre_deg=0.0, half_width_deg=12.0)
    assert vm_a == pytest.approx((0.0, 50.0)) and p_a == pytest.approx((100.0 / span, 100.0))


def test_render_sector_draws_bodies_and_contact(tmp_path):
    pytest.importorskip("pyvista")
    _can_render()
    vtu = _write_vtu(tmp_path / "r.vtu")
    out = render.render_sector(vtu, tmp_path / "sector.png", centre_deg=0.0, half_width_deg=30.0,
                               clim=(0.0, 100.0), window_size=(400, 300))
    img = imread(out)[..., :3]
    assert img.shape[:2] == (300, 400)
    assert img.var() > 0
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    # von Mises 50 of 0-100: viridis' middle teal (0.13, 0.57, 0.55) drawn unlit, so exactly
    # that colour up to the 256-entry lookup table and 8-bit PNG (well within 0.1); the two
    # rings fill about 9 % of this picture (5 % leaves room for the framing margins)
    teal = (np.abs(r - 0.13) < 0.1) & (np.abs(g - 0.57) < 0.1) & (np.abs(b - 0.55) < 0.1)
    assert teal.mean() > 0.05
    # contact dots: the pressure map runs yellow to red (red 1, blue 0); nothing else drawn
    # is that warm: viridis' middle has red 0.13, the text is black, the background white.
    # One 12-pixel dot alone is 144 pixels
    warm = (r > 0.8) & (b < 0.3)
    assert warm.sum() > 100


def test_a_tenth_of_the_largest_pressure_shows_mid_scale(tmp_path):
    """The pressure scale is logarithmic over PRESSURE_SPAN (100): the file's 100 MPa facets under
    a scale topped at 1000 MPa sit at its middle, autumn_r's orange (1, 0.5, 0); on a linear scale
    they would be at a tenth, nearly the bottom yellow (1, 0.9, 0)."""
    pytest.importorskip("pyvista")
    _can_render()
    out = render.render_sector(_write_vtu(tmp_path / "r.vtu"), tmp_path / "s.png", centre_deg=0.0,
                               half_width_deg=30.0, clim=(0.0, 100.0), pressure_clim=render._pressure_clim(1000.0),
                               window_size=(400, 300))
    img = imread(out)[..., :3]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    warm = (r > 0.8) & (b < 0.3)
    assert warm.sum() > 100
    assert abs(float(np.median(g[warm])) - 0.5) < 0.1  # the 256-entry lookup table and 8-bit PNG


def test_render_sector_outside_the_mesh_says_so(tmp_path):
    pytest.importorskip("pyvista")
    _can_render()
    with pytest.raises(ValueError, match="no cell"):
        render.render_sector(_write_vtu(tmp_path / "r.vtu"), tmp_path / "x.png", centre_deg=0.0,
                             half_width_deg=0.5)


def test_probe_failure_is_one_runtime_error_not_a_hang(monkeypatch):
    pytest.importorskip("pyvista")
    monkeypatch.setattr(offscreen, "_probe_result", None)
    monkeypatch.setattr(offscreen, "_PROBE", "import time; time.sleep(60)")
    import time

    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match="cannot render off screen") as err:
        offscreen.check_offscreen(timeout_s=2.0)
    # two window classes at most share the 2 s budget; 10 s leaves room for a loaded machine
    assert time.monotonic() - t0 < 10.0
    assert "\n" not in str(err.value)
    # the failure is kept: a second call fails at once, without probing again
    t1 = time.monotonic()
    with pytest.raises(RuntimeError):
        offscreen.check_offscreen(timeout_s=2.0)
    assert time.monotonic() - t1 < 0.5
    monkeypatch.setattr(offscreen, "_PROBE", "raise SystemExit('no GL here')")
    monkeypatch.setattr(offscreen, "_probe_result", None)
    with pytest.raises(RuntimeError, match="no GL here"):
        offscreen.check_offscreen(timeout_s=20.0)
