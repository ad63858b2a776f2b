"""The gear model end to end on the small demonstration gear (cases/small.toml, 60/62 teeth).

`swg run` solves both designs once per session (tests/conftest.py); these tests check equilibrium and the
contact solution against physical truths, the files it writes, and the exit status 3 of setups
that cannot be solved. Tolerances: the Newton tolerance is 1e-7 of the largest force, so the
torque balance closes far below 0.1 %; contact-force moments integrate the same Gauss-point
pressures the solver used, so they match the reaction to the residual's size as well.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from cases.case import load_case
from conftest import run_cli as _run

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "cases" / "small.toml"


@pytest.fixture(scope="module")
def solved(small_run):
    """The conjugate design of the session's run: (out folder, its summary, stderr)."""
    d, run, err = small_run
    return d, run["designs"]["conjugate"]["fea"], err


def test_summary_agrees_with_the_mesh_and_contact_it_writes(solved):
    """summary.json against the files of the same solve: 2 dofs per P2 node of mesh.npz, the teeth
    and the peak of contact.csv, the Newton iterations of the load steps, the two-band teeth
    among the teeth in contact."""
    d, s, _ = solved
    assert s["converged"] is True
    assert s["dofs"] == 2 * np.load(d / "conjugate" / "mesh.npz")["points"].shape[0]
    rows = list(csv.DictReader(open(d / "conjugate" / "contact.csv")))
    assert s["teeth_in_contact"] == len({int(r["tooth"]) for r in rows})
    # the small case runs without submodels: the headline is the global peak, written to 4 decimals
    assert s["peak_contact_pressure_mpa"] == pytest.approx(max(float(r["pressure_mpa"]) for r in rows), abs=1e-3)
    assert s["newton_iterations"] == sum(st["newton_iterations"] for st in s["load_steps"]) > 0
    assert len(s["two_band_tooth_ids"]) == s["two_band_teeth"]
    assert set(s["two_band_tooth_ids"]) <= {int(r["tooth"]) for r in rows}


def test_torque_balance(solved):
    """CS rim reaction plus generator reaction equals the applied torque (equilibrium)."""
    _, s, _ = solved
    T = load_case(SMALL).fea.torque_nm
    assert s["reaction_torque_nm"] + s["wave_generator_torque_nm"] == pytest.approx(T, rel=1e-3)
    # the generator is frictionless and nearly symmetric: the teeth carry almost all of it
    assert abs(s["wave_generator_torque_nm"]) < 0.05 * T


def test_contact_moment_is_the_transmitted_torque(solved):
    """The moment of the flank contact forces on the FS equals the CS rim's reaction (the
    torque goes through the teeth and nowhere else), and the contact points are consistent."""
    d, s, _ = solved
    assert s["teeth_torque_nm"] == pytest.approx(s["reaction_torque_nm"], rel=1e-3)
    rows = list(csv.DictReader(open(d / "conjugate" / "contact.csv")))
    assert rows and all(float(r["pressure_mpa"]) > 0 for r in rows)
    # penetrations of contact points stay within the stated tolerance (0.05 um)
    assert max(-float(r["gap_um"]) for r in rows) <= load_case(SMALL).fea.penetration_tol_um + 1e-9
    assert s["max_penetration_um"] <= load_case(SMALL).fea.penetration_tol_um
    teeth = {int(r["tooth"]) for r in rows}
    assert len(teeth) >= s["teeth_in_contact"] >= 2


def test_peak_is_near_the_hertz_peak_of_its_band(solved):
    """The flank peak against Hertz's p0 of the most loaded band (its FE force, the profiles'
    curvatures). The small case's quick flank elements (60 um) are wider than these bands, which
    smears them below p0 (by 13 % and 18 % for this gear's two designs); 25 % below, or an
    overshoot past 5 %, means the contact or the Hertz figure broke."""
    _, s, _ = solved
    assert 0.75 * s["hertz_peak_mpa"] < s["peak_flank_pressure_mpa"] < 1.05 * s["hertz_peak_mpa"]
    assert s["peak_contact_pressure_mpa"] >= s["peak_facet_pressure_mpa"]  # a facet averages its points
    assert s["rotation_urad"] > 0  # a positive torque turns the FS counter-clockwise


def test_result_vtu_fields(solved):
    import meshio

    d, _, _ = solved
    m = meshio.read(d / "conjugate" / "result.vtu")
    assert {"displacement", "von_mises"} <= set(m.point_data)
    assert {"contact_pressure", "gap_um", "slip_um", "contact_status"} <= set(m.cell_data)
    u = m.point_data["displacement"]
    # the generator pushes the rim out by w0 m = 0.5 mm on the major axis (within the rim's
    # own bending, a few per cent)
    assert np.nanmax(np.hypot(u[:, 0], u[:, 1])) == pytest.approx(0.5, rel=0.1)


def test_mesh_is_reused_unless_a_mesh_input_changes(solved, tmp_path, monkeypatch):
    """cases.run.design_mesh loads out/<design>/mesh.npz when the mesh key matches (also when only
    [fea] changed) and meshes again when a [mesh] input changed."""
    import cases.run as run

    d, _, _ = solved
    calls, said = [], []

    def mesh_alone(*args, **kw):
        calls.append(args)
        raise RuntimeError("meshed")

    monkeypatch.setattr("meshing.pipeline.mesh_alone", mesh_alone)
    case = load_case(SMALL)
    for text in (SMALL.read_text(), _case_with(tmp_path, "friction = 0.3").read_text()):
        p = tmp_path / "reuse.toml"
        p.write_text(text)
        data = run.design_mesh(load_case(p), "conjugate", None, None, "quick", d, tmp_path, said.append)
        assert data.points.shape == np.load(d / "conjugate" / "mesh.npz")["points"].shape
    assert not calls and all("reusing" in m for m in said)
    changed = SMALL.read_text().replace("flank_size_um = 60.0", "flank_size_um = 59.0", 1)
    assert changed != SMALL.read_text() and case.key("mesh", "quick") != load_case(_write(tmp_path, changed)).key(
        "mesh", "quick")
    with pytest.raises(RuntimeError, match="meshed"):
        run.design_mesh(load_case(_write(tmp_path, changed)), "conjugate", None, None, "quick", d, tmp_path,
                        said.append)
    assert len(calls) == 1


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "changed.toml"
    p.write_text(text)
    return p


def _case_with(tmp_path: Path, extra: str) -> Path:
    """The small case with [fea] lines set (each replaced if its key is there already)."""
    keys = {ln.split("=")[0].strip() for ln in extra.splitlines()}
    head, fea = SMALL.read_text().split("[fea]\n")
    lines = [ln for ln in fea.splitlines() if ln.split("=")[0].strip() not in keys]
    text = head + "[fea]\n" + extra + "\n" + "\n".join(lines) + "\n"
    p = tmp_path / "case.toml"
    p.write_text(text)
    return p


def test_generator_too_large_exits_3_and_keeps_earlier_results(tmp_path):
    case = _case_with(tmp_path, "wave_generator_deflection_mm = 0.75")
    out = tmp_path / "out"
    (out / "conjugate").mkdir(parents=True)
    (out / "conjugate" / "summary.json").write_text("{\"earlier\": true}\n")
    code, _, err = _run(["solve", str(case), "--design", "conjugate", "--out", str(out), "--quiet"])
    assert code == 3, err
    assert "does not fit" in err
    assert json.loads((out / "conjugate" / "summary.json").read_text()) == {"earlier": True}
    assert not list(out.glob(".*tmp*"))


@pytest.mark.parametrize("extra, field", [("torque_nm = -1.0", "fea.torque_nm"), ("plane = \"shell\"", "fea.plane"),
                                          ("penetration_tol_um = 2.0", "fea.penetration_tol_um"),
                                          ("contact_weighting = \"mortar\"", "fea.contact_weighting"),
                                          ("colour = 1", "fea.colour")])
def test_bad_fea_input_is_one_line_exit_2(tmp_path, extra, field):
    case = _case_with(tmp_path, extra)
    code, _, err = _run(["solve", str(case), "--out", str(tmp_path / "o"), "--quiet"])
    assert code == 2
    assert err.count("\n") == 1 and field in err


def test_non_convergence_diagnosis_names_residuals_and_teeth():
    from fea.core.solver import ConvergenceError
    from fea.gear.gear_model import _diagnosis

    e = ConvergenceError("Newton did not converge in 40 iterations", [1.0, 1e-2, 3e-4, 2e-4, 3e-4, 2e-4])
    e.chatter = [12, 9, 11]
    e.switched = [np.array([], int), np.array([3, 4, 10])]
    msg = _diagnosis(e, tooth=np.array([0, 0, 1, 5, 5, 7, 7, 8, 8, 9, 12]))
    assert "2.0e-04" in msg and "[12, 9, 11]" in msg and "FS teeth [5, 12]" in msg


def test_export_writes_the_calculix_deck_with_the_case_torque(solved):
    d, _, _ = solved
    code, out, err = _run(["export", str(SMALL), "--design", "conjugate", "--out", str(d), "--json", "--quiet"])
    assert code == 0, err
    deck = Path(json.loads(out)["decks"]["conjugate"]).read_text()
    assert deck.count("*CONTACT PAIR") == 2 and "*MODEL CHANGE" in deck
    cload = deck.split("*CLOAD")[1].splitlines()[1]
    # plane stress: ccx forces are totals over the face width, so the whole torque in N mm
    assert float(cload.split(",")[2]) == pytest.approx(load_case(SMALL).fea.torque_nm * 1e3)
    assert "*FRICTION" not in deck  # the small case is frictionless


@pytest.mark.slow
def test_torque_beyond_the_teeth_exits_3(tmp_path):
    """5000 N m on the 60-tooth demonstration gear: exit 3 with the torque reached (about 5 min)."""
    case = _case_with(tmp_path, "torque_nm = 5000.0")
    code, _, err = _run(["solve", str(case), "--design", "conjugate", "--out", str(tmp_path / "o"), "--quiet"])
    assert code == 3
    assert "exceed what the teeth can carry" in err and "Traceback" not in err
    assert not (tmp_path / "o" / "conjugate" / "summary.json").exists()


def test_a_torque_below_the_first_press_is_reached(tmp_path):
    """0.05 N m is less than the first torque step's predictor carries (the FS turned 20 urad past
    its flank closure): Newton must turn it back to the torque asked for."""
    case = _case_with(tmp_path, "torque_nm = 0.05\ntorque_levels = [1.0]")  # the first step is the torque
    code, out, err = _run(["solve", str(case), "--design", "conjugate", "--out", str(tmp_path / "o"), "--json",
                           "--quiet"])
    assert code == 0, err
    s = json.loads(out)["designs"]["conjugate"]
    assert s["reaction_torque_nm"] + s["wave_generator_torque_nm"] == pytest.approx(0.05, rel=1e-3)
    assert s["load_steps"][-1]["kind"] == "torque_nm"


@pytest.mark.parametrize("design", ["traditional", "conjugate"])
def test_closure_is_the_rigid_turn_that_closes_the_first_flank(solved, design):
    """fea.gear.load_path.closure linearises the flank gaps in a rigid turn of the mounted FS. Turned 0.5
    urad short of it, none of the points the turn closes touches; 0.5 urad past it, one does.
    0.5 urad moves the teeth by 0.007 um (small gear); the linearisation's error (the second-order
    terms of the turn and the flanks' curvature over its slide) left 1e-4 um at the closure here.
    The conjugate design's front flanks overlap when mounted: its closure is negative."""
    from fea.gear.gear_model import GearModel
    from fea.gear.load_path import closure
    from meshing.io import MeshData, to_skfem

    d, _, _ = solved
    case = load_case(SMALL)
    model = GearModel(to_skfem(MeshData.load_npz(d / design / "mesh.npz")), case.synthesis.gear, case.fea)
    u, _ = model.mount()
    theta = closure(model, u)
    pair = model.flank_contact

    def gaps(angle):
        v = model.turn(u, angle)
        return pair.master(v, pair.slave_points(v)[0])[0]

    short, past = gaps(theta - 0.5e-6), gaps(theta + 0.5e-6)
    closing = np.isfinite(short) & np.isfinite(past) & (past < short)
    assert short[closing].min() > 0 > past[closing].min()
    assert (theta > 0) == (design == "traditional")
