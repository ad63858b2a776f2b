"""CalculiX decks (fea/calculix/inp.py) and the opt-in cross-check of swg's contact solver against ccx.

The deck-structure tests on a two-block mesh run by default (no ccx, about 2 s). The tests that
need the gear mesh are marked ``calculix`` and run only with ``pytest -m calculix`` (per test, not
``pytestmark``, so that the fast ones stay in the default suite); the cross-check skips if ``ccx``
(Debian ``calculix-ccx``) is not on PATH. The measured differences behind the tolerances are in
docs/calculix.md.
"""

import re
import shutil

import numpy as np
import pytest

from fea.calculix.inp import Contact, DeckSpec, Step, ccw_triangles, line_faces, mean_rotation_equation, write_inp
from fea.core.material import STEEL, Material
from fea.verification.shapes import mesh_data, stacked_blocks


def parse_deck(path) -> dict:
    """Nodes, elements (id -> node ids), surfaces (name -> [(element, face)]), node sets."""
    nodes, elements, surfaces, nsets = {}, {}, {}, {}
    kind, name = None, None
    for line in open(path):
        line = line.strip()
        if line.startswith("*"):
            kw = line.upper()
            kind = None
            if kw.startswith("*NODE,"):
                kind = "node"
            elif kw.startswith("*ELEMENT") and "CPE6" in kw:
                kind = "element"
            elif kw.startswith("*SURFACE,"):
                kind, name = "surface", re.search(r"NAME=(\w+)", kw).group(1)
                surfaces[name] = []
            elif kw.startswith("*NSET,"):
                kind, name = "nset", re.search(r"NSET=(\w+)", kw).group(1)
                nsets[name] = []
            continue
        parts = [p.strip() for p in line.split(",") if p.strip()]
        if kind == "node":
            nodes[int(parts[0])] = (float(parts[1]), float(parts[2]))
        elif kind == "element":
            elements[int(parts[0])] = [int(p) for p in parts[1:]]
        elif kind == "surface":
            surfaces[name].append((int(parts[0]), int(parts[1][1:])))
        elif kind == "nset":
            nsets[name] += [int(p) for p in parts]
    return {"nodes": nodes, "elements": elements, "surfaces": surfaces, "nsets": nsets}


@pytest.fixture(scope="module")
def blocks():
    return mesh_data(stacked_blocks(2.0, 1.0, 1.0, 0.13, 0.21), ("lower", "upper"))


def test_two_body_deck_structure(blocks, tmp_path):
    d = blocks
    tri = d.triangles.copy()
    tri[::2] = tri[::2][:, [0, 2, 1, 5, 4, 3]]  # half the elements clockwise: the writer must turn them
    top = np.unique(d.group("upper_top"))
    spec = DeckSpec(d.points, tri, {"LOWER": (np.nonzero(d.body == 0)[0], Material(70_000.0, 0.33)),
                                    "UPPER": (np.nonzero(d.body == 1)[0], STEEL)},
                    surfaces={"SLAVE": d.group("upper_bottom"), "MASTER": d.group("lower_top")},
                    node_sets={"BOT": np.unique(d.group("lower_bottom")), "TOP": top},
                    fixed={"BOT": (1, 2)}, contacts=[Contact("SLAVE", "MASTER", 1e5, friction=0.1)],
                    steps=[Step(displacements=[(top, np.tile([0.0, -1e-3], (len(top), 1)))],
                                print_sets=("BOT",))])
    path = tmp_path / "blocks.inp"
    write_inp(path, spec)
    deck = parse_deck(path)
    assert len(deck["elements"]) == len(d.triangles)
    assert len(deck["nodes"]) == len(d.points)
    X = lambda ids: np.array([deck["nodes"][i] for i in ids])
    for conn in deck["elements"].values():
        p = X(conn)
        a, b = p[1] - p[0], p[2] - p[0]
        assert a[0] * b[1] - a[1] * b[0] > 0  # counter-clockwise
        # mid-edge nodes of edges (1,2), (2,3), (3,1): the blocks' elements are straight-sided
        np.testing.assert_allclose(p[3:], 0.5 * (p[:3] + p[[1, 2, 0]]), atol=1e-12)
    for name, lines in (("SLAVE", d.group("upper_bottom")), ("MASTER", d.group("lower_top"))):
        faces = deck["surfaces"][name]
        assert len(faces) == len(lines)
        got = set()
        for e, s in faces:
            conn = deck["elements"][e]
            assert s in (1, 2, 3)
            got.add((frozenset((conn[s - 1], conn[s % 3])), conn[s + 2]))  # face corners and its mid node
        assert got == {(frozenset((a + 1, b + 1)), m + 1) for a, b, m in lines}
    assert deck["nsets"]["BOT"] and deck["nsets"]["TOP"]
    text = path.read_text()
    for card in ("*CONTACT PAIR, INTERACTION=I0, TYPE=SURFACE TO SURFACE",
                 "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR", "*FRICTION", "*SOLID SECTION, ELSET=UPPER",
                 "*STATIC", "*CONTACT FILE", "*END STEP"):
        assert card in text


def test_line_faces_rejects_foreign_lines(blocks):
    tri, _ = ccw_triangles(blocks.points, blocks.triangles)
    lines = blocks.group("upper_bottom").copy()
    elem, face = line_faces(tri, lines, len(blocks.points))
    assert len(elem) == len(lines) and set(face) <= {1, 2, 3}
    lines[0, 2] = lines[1, 2]  # wrong mid node
    with pytest.raises(ValueError):
        line_faces(tri, lines, len(blocks.points))


def test_mean_rotation_equation_reads_a_rigid_rotation(blocks):
    # c . u of a rigid rotation theta is theta, whatever the lines' shape
    lines = np.vstack([blocks.group("upper_top"), blocks.group("upper_right")])
    nodes, dofs, coef = mean_rotation_equation(blocks.points, lines, ref_node=-1)
    theta = 3e-4
    X = blocks.points[nodes[:-1]]
    u = np.where(dofs[:-1] == 1, -theta * X[:, 1], theta * X[:, 0])
    assert np.dot(coef[:-1], u) == pytest.approx(theta, rel=1e-12)
    assert coef[-1] == -1.0 and abs(coef[0]) == np.abs(coef[:-1]).max()


# -- opt-in: the same reduced gear model in swg and in ccx ---------------------------------------
@pytest.fixture(scope="module")
def quick_mesh(paper_result):
    """The quick mesh of the conjugate design (about 10 s)."""
    import gmsh

    from cases.case import load_case
    from meshing.pipeline import mesh_design
    from tests.conftest import PAPER_CASE

    case = load_case(PAPER_CASE)
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        res = mesh_design(gmsh, paper_result.designs["conjugate"], paper_result.analyses["conjugate"],
                          case.mesh_preset("quick"), "quick")
    finally:
        gmsh.finalize()
    return res.data


@pytest.fixture(scope="module")
def reduced(quick_mesh, gear):
    from fea.calculix.reduced import build

    return build(quick_mesh, gear)


@pytest.mark.calculix
def test_full_gear_deck(quick_mesh, gear, tmp_path):
    # no ccx needed, but the mesh takes 10 s: opt-in with the cross-check
    from fea.calculix.gear_deck import gear_deck
    from fea.gear.wave_generator import WaveGenerator

    d = quick_mesh
    spec = gear_deck(d, gear, torque=22_000.0, thickness=10.0)
    write_inp(tmp_path / "gear.inp", spec)
    text = (tmp_path / "gear.inp").read_text()
    wg_nodes = spec.node_sets["WG_NODES"]
    assert len(spec.triangles) == len(d.triangles) + 2 * len(d.group("fs_inner_rim"))
    # step 1 drives the WG's outer face onto the generator contour (exact offset-curve distance)
    nodes, disp = spec.steps[0].displacements[0]
    outer = np.unique(spec.surfaces["WG_S"])
    moved = spec.nodes[outer] + disp[np.searchsorted(nodes, outer)]
    wg = WaveGenerator.inextensible(gear.r_m, gear.w0 * gear.m, gear.rim_thickness / 2.0)
    assert np.abs(wg.distance(moved)[0]).max() < 1e-9
    assert np.array_equal(nodes, wg_nodes)
    n_teeth = sum(len(d.group(f"fs_t{i:03d}_{k}")) for i in range(gear.z_f) for k in ("right", "left", "tip"))
    assert len(spec.surfaces["FS_TEETH"]) == n_teeth
    second_step = text.index("*STEP", text.index("*STEP") + 1)
    assert text.index("*MODEL CHANGE, TYPE=CONTACT PAIR, REMOVE\nFS_TEETH, CS_TEETH") < second_step
    assert "*MODEL CHANGE, TYPE=CONTACT PAIR, ADD\nFS_TEETH, CS_TEETH" in text
    assert text.count("*STEP, NLGEOM") == 2 and "*EQUATION" in text
    ref = spec.node_sets["REF"][0]
    assert spec.steps[1].loads[0][0] == [ref] and spec.steps[1].loads[0][1][0][0] == 22_000.0


THETA, EPS = 50e-6, 1e6  # rad, MPa/mm: peak pressure about 125 MPa


@pytest.mark.calculix
def test_reduced_model_matches_calculix(reduced, tmp_path):
    if shutil.which("ccx") is None:
        pytest.skip("ccx (CalculiX, Debian package calculix-ccx) is not on PATH")
    from fea.calculix.reduced import solve_ccx, solve_swg

    swg = solve_swg(reduced, THETA, EPS)
    ccx = solve_ccx(reduced, THETA, EPS, tmp_path)
    assert 50.0 < swg["peak_facet"] < 150.0
    # integral quantities: same penalty, so only the contact quadrature differs (measured 0.02 %)
    assert ccx["torque"] == pytest.approx(swg["torque"], rel=2e-3)
    assert ccx["rim_force"] == pytest.approx(swg["rim_force"], rel=2e-3)
    assert ccx["contact_moment"] == pytest.approx(-ccx["torque"], rel=1e-4)  # ccx's own balance
    # eps x overclosure at the slave nodes, the same definition in both (measured 0.13 %)
    assert ccx["peak_nodal"] == pytest.approx(swg["peak_nodal"], rel=1e-2)
    # peaks over each code's own integration points, which sit at different places (measured 0.46 %)
    assert ccx["peak_ip"] == pytest.approx(swg["peak_gauss"], rel=2e-2)
