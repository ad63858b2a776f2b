"""The meshing stage on the paper's gear at the quick preset: geometry, tags, quality, IO.

Both designs are meshed once for the module; the files are read back from the small gear's run.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cases.case import load_case
from meshing.checks import GROUP
from meshing.geometry import fit_piece, side_splines
from meshing.io import MeshData, from_meshio, to_skfem
from meshing.pipeline import MeshError, check_profile, check_settings, mesh_alone, mesh_design

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "cases" / "paper.toml"


@pytest.fixture(scope="module")
def quick():
    return load_case(PAPER).mesh_preset("quick")


@pytest.fixture(scope="module")
def meshes(paper_result, quick):
    import gmsh

    out = {}
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    try:
        for name, design in paper_result.designs.items():
            out[name] = mesh_design(gmsh, design, paper_result.analyses[name], quick, "quick")
            gmsh.model.remove()
    finally:
        gmsh.finalize()
    return out


@pytest.mark.parametrize("design", ["traditional", "conjugate"])
@pytest.mark.parametrize("body", ["fs", "cs"])
def test_pieces_enter_gmsh_as_exact_bsplines(paper_result, design, body):
    side = getattr(paper_result.designs[design], body)
    for c in side.pieces:
        sp = fit_piece(c)
        # refit tolerance of the module: 1 nm, checked on 8x the samples
        assert sp.deviation_mm < 1e-6
        # clamped: the end points are the synthesized ones, so neighbouring pieces still meet
        np.testing.assert_array_equal(sp.control[0], c.points[0])
        np.testing.assert_array_equal(sp.control[-1], c.points[-1])
        u = np.linspace(0, 1, 7)
        np.testing.assert_allclose(sp.evaluate(u)[[0, -1]], c.points[[0, -1]], atol=1e-13)
    ss = side_splines(side)
    # the left side is the mirror of the right, run backwards: its first point mirrors the
    # right side's last (the tooth axis / tooth-middle end), exactly
    np.testing.assert_allclose(ss.left[0].control[0] * [-1, 1], ss.right[-1].control[-1], atol=1e-15)


@pytest.mark.parametrize("design", ["traditional", "conjugate"])
def test_mesh_figures(meshes, paper_result, quick, design):
    res = meshes[design]
    s = res.summary
    gear = paper_result.inputs.gear
    # issue requirement: every boundary node, mid-side nodes included, within 0.1 um of the
    # synthesized flank; the nodes sit on the exact B-splines, measured about 1e-3 um
    assert s["max_flank_deviation_um"] < 0.1
    # no inverted or degenerate element: gmsh's minimum SICN is 1 for an ideal triangle and 0
    # for a degenerate one; 0.2 leaves room for the curved P2 elements along the fillets
    assert s["min_quality"] > 0.2
    assert s["shared_nodes"] == 0
    assert s["flank_groups"] == {"fs": 2 * gear.z_f, "cs": 2 * gear.z_c}
    assert s["element_type"] == "triangle6"
    # the size field holds the engaging flanks at the flank size; gmsh's 1D meshing rounds the
    # element count per curve, so the longest element may be a few per cent over
    assert s["flank_element_um"][1] <= 1.1 * quick.flank_size_um
    assert s["engaging_flanks"] > 80


def test_a_remesh_of_the_same_inputs_is_the_same_mesh(meshes, paper_result, quick):
    """The 2D meshing runs on one thread (meshing/mesh.py): with two, gmsh's threads gave meshes
    of the same inputs a few dozen elements apart (107 103 / 107 123 triangles, quick traditional),
    and the quick preset's peak contact pressures moved by up to 16 % between them (edge
    contacts), so `make run` and the regression figures were not repeatable. A second mesh in a
    fresh gmsh session must equal the first one bitwise."""
    again = mesh_alone(paper_result.designs["traditional"], paper_result.analyses["traditional"], quick,
                       "quick").data
    first = meshes["traditional"].data
    for name in ("points", "triangles", "body", "lines", "line_group"):
        assert np.array_equal(getattr(first, name), getattr(again, name)), name
    assert first.group_names == again.group_names


def test_every_tooth_is_tagged(meshes, paper_result):
    res = meshes["conjugate"]
    data = res.data
    gear = paper_result.inputs.gear
    names = set(data.group_names)
    for body, z in (("fs", gear.z_f), ("cs", gear.z_c)):
        for i in range(z):
            for part in ("right", "left", "tip", "root"):
                assert f"{body}_t{i:03d}_{part}" in names
    assert {"fs_inner_rim", "cs_outer_rim"} <= names
    present = set(np.unique(data.line_group))
    assert all(data.group_names.index(n) in present for n in names)
    assert all(GROUP.match(n) or n.endswith("_rim") for n in names)


def test_rims(meshes, paper_result, quick):
    data = meshes["conjugate"].data
    gear = paper_result.inputs.gear
    inner = np.unique(data.group("fs_inner_rim"))
    outer = np.unique(data.group("cs_outer_rim"))
    # nodes on the exact circles (roundoff of OCC's circle evaluation)
    np.testing.assert_allclose(np.hypot(*data.points[inner].T), gear.r_ff - gear.rim_thickness, atol=1e-12)
    np.testing.assert_allclose(np.hypot(*data.points[outer].T), quick.cs_outer_radius_mm, atol=1e-12)


def test_tooth_zero_is_on_the_major_axis(meshes, paper_result):
    data = meshes["conjugate"].data
    gear = paper_result.inputs.gear
    # FS tooth 0's tip land is centred on +Y; so is the root land of CS tooth space 0
    for name, r in (("fs_t000_tip", gear.r_af), ("cs_t000_root", gear.r_fc)):
        p = data.points[np.unique(data.group(name))]
        assert abs(p[:, 0].min() + p[:, 0].max()) < 1e-9
        np.testing.assert_allclose(np.hypot(*p.T), r, atol=1e-9)


def test_mesh_area_matches_the_synthesized_geometry(meshes, paper_result):
    # P2 isoparametric quadrature integrates 1 over the curved elements: the body areas must
    # match the exact areas of the synthesized outlines (dense polygon, 1 um spacing, minus the
    # circle). Chords of curved P2 edges leave O(h^4) errors: 1e-6 relative is safe.
    from skfem import Basis, ElementTriP2, Functional

    from synthesis.export import gear_outline

    gm = to_skfem(meshes["conjugate"].data)
    gear = paper_result.inputs.gear
    design = paper_result.designs["conjugate"]

    @Functional
    def one(w):
        return 1.0 + 0.0 * w.x[0]

    def shoelace(p):
        x, y = p[:, 0], p[:, 1]
        return 0.5 * abs(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))

    r_in = gear.r_ff - gear.rim_thickness
    exact = {"fs_body": shoelace(gear_outline(design.fs, "fs", gear, max_spacing_um=1.0)) - np.pi * r_in**2,
             "cs_body": np.pi * 25.0**2 - shoelace(gear_outline(design.cs, "cs", gear, max_spacing_um=1.0))}
    for name, area in exact.items():
        basis = Basis(gm, ElementTriP2(), elements=gm.subdomains[name])
        assert one.assemble(basis) == pytest.approx(area, rel=1e-6)


def test_msh_loads_with_meshio_and_scikit_fem_and_keeps_tags(small_run):
    """The files `swg run` writes (here the small gear's: the reader's work grows with the
    groups, 1,300 on the paper gear) load in meshio and scikit-fem with their tags."""
    import json

    import meshio
    from skfem import MeshTri2
    from skfem.io.meshio import from_meshio as skfem_from_meshio

    d = small_run[0] / "conjugate"
    assert {p.name for p in d.iterdir()} >= {"mesh.msh", "mesh.vtu", "mesh.npz", "mesh_sector.png"}
    m = meshio.read(d / "mesh.msh")
    assert "fs_t017_right" in m.cell_sets and "cs_body" in m.cell_sets
    # scikit-fem's own reader (skfem.io.meshio.from_file is this on meshio.read) gives the
    # MeshTri2 with its two bodies; its line groups are lost, so swg rebuilds them
    sk = skfem_from_meshio(m)
    assert isinstance(sk, MeshTri2) and set(sk.subdomains) == {"fs_body", "cs_body"}
    gm = to_skfem(from_meshio(m))
    ref = to_skfem(MeshData.load_npz(d / "mesh.npz"))
    assert set(gm.boundaries) == set(ref.boundaries)
    for name in ("fs_t017_right", "cs_t005_left", "fs_inner_rim", "cs_t061_tip"):
        a = np.sort(gm.p[:, gm.facets[:, gm.boundaries[name]]].reshape(2, -1).T, axis=0)
        b = np.sort(ref.p[:, ref.facets[:, ref.boundaries[name]]].reshape(2, -1).T, axis=0)
        # binary msh: the coordinates come back bit for bit
        np.testing.assert_array_equal(a, b)
    v = meshio.read(d / "mesh.vtu")
    nodes = json.loads((d / "mesh.json").read_text())["nodes"]
    assert {c.type for c in v.cells} == {"triangle6", "line3"} and len(v.points) == nodes


def test_bad_sizes_are_refused(paper_result, quick):
    gear = paper_result.inputs.gear
    with pytest.raises(MeshError, match="mesh.quick.flank_size_um: must be positive"):
        check_settings(replace(quick, flank_size_um=0.0), gear, "mesh.quick")
    with pytest.raises(MeshError, match="too large for a 362 um tooth"):
        check_settings(replace(quick, far_flank_size_um=500.0), gear, "mesh.quick")
    with pytest.raises(MeshError, match="mesh.quick.band_size_um: must lie in"):
        check_settings(replace(quick, band_size_um=2 * quick.flank_size_um), gear, "mesh.quick")
    with pytest.raises(MeshError, match="mesh.quick.band_reach_um: must be positive"):
        check_settings(replace(quick, band_size_um=10.0, band_reach_um=0.0), gear, "mesh.quick")


def test_self_intersecting_profile_is_refused(paper_result):
    # push the FS addendum of the design past the half pitch: the tooth runs into its neighbour
    design = paper_result.designs["traditional"]
    fs = design.fs
    from synthesis.curves import Curve

    bad_add = Curve(fs.addendum.points * [3.0, 1.0], "addendum")
    bad = replace(design, fs=replace(fs, addendum=bad_add))
    with pytest.raises(MeshError, match="intersects itself or its neighbour"):
        check_profile(bad)
    check_profile(design)  # the real one is fine


def _run(*args):
    return subprocess.run([sys.executable, "-m", "cases.cli", *args], capture_output=True, text=True, cwd=ROOT,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


def test_cli_bad_mesh_input_leaves_nothing(tmp_path):
    case = tmp_path / "case.toml"
    case.write_text(PAPER.read_text().replace("flank_size_um = 30.0", "flank_size_um = -1.0"))
    out = tmp_path / "out"
    r = _run("mesh", str(case), "--out", str(out), "--quiet")
    assert r.returncode == 2
    assert r.stderr.strip().startswith("swg: error: mesh.quick.flank_size_um: must lie in (0, inf) um (got -1.0)")
    assert not out.exists() and not list(tmp_path.glob(".out.tmp-*"))
    r = _run("mesh", str(PAPER), "--out", str(out), "--preset", "coarse", "--quiet")
    assert r.returncode == 2 and "unknown preset 'coarse'" in r.stderr
