"""`swg run`: every stage for both designs, reuse of unchanged stages, the report, bad input.

The session's run of the small demonstration gear (tests/conftest.py) is the subject; the
physics of its FE results is checked in test_gear_model.py, the pictures in
test_postprocess_plots.py, the HTML in test_report.py.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from cases.case import load_case
from conftest import run_cli as _run

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "cases" / "small.toml"


def test_run_json_carries_both_stages_per_design(small_run):
    _, run, _ = small_run
    assert set(run["designs"]) == {"traditional", "conjugate"}
    for d in run["designs"].values():
        assert {"meshing_intervals_deg", "teeth_in_mesh_full"} <= set(d["planar"])
        assert {"peak_contact_pressure_mpa", "teeth_in_contact", "converged"} <= set(d["fea"])
        assert d["mesh"]["nodes"] > 0
    t, c = (run["designs"][n]["fea"]["peak_contact_pressure_mpa"] for n in ("traditional", "conjugate"))
    assert run["stress_reduction_percent"] == pytest.approx(100 * (t - c) / t, abs=1e-3)
    assert "paper" in run


def test_torque_sweep_levels_and_monotonic_response(small_run):
    """The sweep holds every case level; the rotation and the peak pressure grow with the
    torque (a stiffening contact: more load, more closure, higher pressure)."""
    _, run, _ = small_run
    fea = load_case(SMALL).fea
    for name, d in run["designs"].items():
        sweep = d["sweep"]
        assert [s["torque_nm"] for s in sweep] == pytest.approx([lv * fea.torque_nm for lv in fea.torque_levels])
        rot = [s["rotation_urad"] for s in sweep]
        peak = [s["peak_contact_pressure_mpa"] for s in sweep]
        assert all(b > a for a, b in zip(rot, rot[1:])), (name, rot)
        assert all(b > a for a, b in zip(peak, peak[1:])), (name, peak)
        # equilibrium at every level: CS rim + generator = applied torque. The Newton tolerance is
        # 1e-7 of the largest force, the mounting's; measured 6.6e-4 at half torque, so 0.1 %
        for s in sweep:
            assert s["cs_torque_nm"] + s["wave_generator_torque_nm"] == pytest.approx(s["torque_nm"], rel=1e-3)
        # the headline state is the sweep's 100 % level, with a level above it solved later
        assert fea.torque_levels[-1] > 1.0
        full = next(s for s in sweep if s["torque_nm"] == pytest.approx(fea.torque_nm))
        assert full["peak_contact_pressure_mpa"] == pytest.approx(d["fea"]["peak_contact_pressure_mpa"])
        assert full["cs_torque_nm"] == pytest.approx(d["fea"]["reaction_torque_nm"], abs=1e-5)


def test_report_is_self_contained(small_run):
    d, run, _ = small_run
    html = (d / "report.html").read_text()
    assert "<link" not in html and not re.search(r"src=\"https?:", html)
    # contact map, flank pressure, load share, sweep, the planar plots at least
    assert html.count("data:image/png;base64,") >= 7
    assert f"{run['stress_reduction_percent']:.2f}" in html
    assert json.loads((d / "run.json").read_text())["designs"].keys() == run["designs"].keys()
    assert not list(d.glob(".*tmp*"))


def test_rerun_reuses_every_stage(small_run, tmp_path):
    d, run, _ = small_run
    out = tmp_path / "again"
    shutil.copytree(d, out)
    code, text, err = _run(["run", str(SMALL), "--out", str(out), "--json"])
    assert code == 0, err
    assert err.count("reusing the solve") == 2 and "synthesis: outputs unchanged" in err
    assert "Newton" not in err
    assert json.loads(text)["designs"]["conjugate"]["fea"] == run["designs"]["conjugate"]["fea"]


def test_interrupted_run_resumes_at_the_unfinished_design_and_a_failure_keeps_the_report(
        small_run, tmp_path, monkeypatch):
    """The conjugate solve is missing (its key gone, as after an interruption): only it is
    solved again. Here that solve fails (exit 3): the earlier report stays as it was."""
    import cases.run as runner
    from fea.gear.gear_model import ModelError

    d, _, _ = small_run
    out = tmp_path / "resume"
    shutil.copytree(d, out)
    (out / "conjugate" / "solve.key").unlink()
    before = (out / "report.html").read_bytes()
    called = []

    def failing(case, name, *args, **kw):
        called.append(name)
        raise ModelError("the torque step to 2.000 N m did not converge")

    monkeypatch.setattr(runner, "solve_design", failing)
    code, _, err = _run(["run", str(SMALL), "--out", str(out), "--quiet"])
    assert code == 3 and called == ["conjugate"]
    assert err.count("\n") == 1 and "did not converge" in err
    assert (out / "report.html").read_bytes() == before
    assert not list(out.glob(".*tmp*"))


def _case_with(tmp_path: Path, extra: str) -> Path:
    head, fea = SMALL.read_text().split("[fea]\n")
    p = tmp_path / "case.toml"
    p.write_text(head + "[fea]\n" + extra + "\n" + fea)
    return p


@pytest.mark.parametrize("argv, field", [
    (["--design", "helical"], "--design"),
    (["--preset", "coarse"], "--preset"),
])
def test_bad_arguments_are_one_line_exit_2(tmp_path, argv, field):
    code, _, err = _run(["run", str(SMALL), "--out", str(tmp_path / "o"), *argv])
    assert code == 2 and err.count("\n") == 1 and field in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_output_folder_that_is_a_file(tmp_path):
    f = tmp_path / "o"
    f.write_text("x")
    code, _, err = _run(["run", str(SMALL), "--out", str(f)])
    assert code == 2 and err.count("\n") == 1 and "--out" in err and f.read_text() == "x"


def test_a_stage_that_fails_leaves_no_report(tmp_path):
    """A generator 0.25 mm too large: the mounted FS overlaps the CS (FE stage, exit 3)."""
    case = _case_with(tmp_path, "wave_generator_deflection_mm = 0.75")
    out = tmp_path / "o"
    code, _, err = _run(["run", str(case), "--design", "conjugate", "--out", str(out), "--quiet"])
    assert code == 3 and err.count("\n") == 1 and "does not fit" in err
    assert not (out / "report.html").exists() and not list(out.glob(".*tmp*"))


def test_a_preset_fea_table_overrides_its_keys_for_that_preset_only(tmp_path):
    """[fea.<preset>] changes the named keys for that preset's solve, inherits the rest, and
    enters only that preset's solve key: a tighter gap for the paper mesh re-solves no quick run."""
    text = SMALL.read_text()
    base = load_case(SMALL)
    p = tmp_path / "case.toml"
    p.write_text(text + '\n[fea.paper]\npenetration_tol_um = 0.005\ncontact_weighting = "node"\n')
    case = load_case(p)
    paper, quick = case.fea_preset("paper"), case.fea_preset("quick")
    assert (paper.penetration_tol_um, paper.contact_weighting) == (0.005, "node")
    assert paper.torque_nm == base.fea.torque_nm and paper.friction == base.fea.friction
    assert quick == base.fea == case.fea
    assert case.key("solve", "quick") == base.key("solve", "quick")
    assert case.key("solve", "paper") != base.key("solve", "paper")
    assert case.key("mesh", "paper") == base.key("mesh", "paper")


def test_a_preset_mesh_table_enters_only_its_own_keys():
    """Editing [mesh.fine] re-meshes and re-solves no other preset."""
    import copy

    from cases.case import parse_case

    data = copy.deepcopy(load_case(ROOT / "cases" / "paper.toml").data)
    edited = copy.deepcopy(data)
    edited["mesh"]["fine"]["band_size_um"] = 1.0
    a, b = parse_case(data), parse_case(edited)
    for stage in ("mesh", "solve"):
        assert a.key(stage, "paper") == b.key(stage, "paper") and a.key(stage, "quick") == b.key(stage, "quick")
        assert a.key(stage, "fine") != b.key(stage, "fine")


def test_load_share_is_the_same_in_both_wave_zones(small_run):
    """The double-wave generator loads two zones half a turn apart alike: tooth k and tooth
    k + z_f / 2 carry the same share of the torque (within 0.002, ten times the mesh's own
    asymmetry measured on this run); the shares add up to the whole torque, and the teeth
    carrying load are those with at least LOAD_SHARE_THRESHOLD of it."""
    from postprocess.results import LOAD_SHARE_THRESHOLD

    _, run, _ = small_run
    z_f = load_case(SMALL).synthesis.gear.z_f
    for name, d in run["designs"].items():
        share = {int(k): v for k, v in d["fea"]["load_share"].items()}
        assert sum(share.values()) == pytest.approx(1.0, abs=1e-5 * len(share)), name
        for k, v in share.items():
            assert share.get((k + z_f // 2) % z_f, 0.0) == pytest.approx(v, abs=0.002), (name, k)
        assert d["fea"]["teeth_carrying_load"] == sum(v >= LOAD_SHARE_THRESHOLD for v in share.values())


def test_fs_root_stress_is_at_least_the_rims_bending_at_the_major_axis(small_run):
    """A thin ring bent into the generator's cos 2 theta shape of amplitude w = w0 m gains the
    curvature 3 w / r_m^2 at the ends of the major axis (Y), so its outer fibre, where the FS
    root fillets are, carries E (s / 2) 3 w / r_m^2 in tension (plane stress); the fillets'
    concentration and the tooth loads only add to it. The peak sits in the fillets, within 30 deg
    of the major axis (beyond it the bending term is below half its peak)."""
    import math

    case = load_case(SMALL)
    g = case.synthesis.gear
    nominal = case.fea.flexspline.E * 0.5 * g.rim_thickness * 3.0 * g.w0 * g.m / g.r_m**2
    for name, d in small_run[1]["designs"].items():
        fea = d["fea"]
        x, y = fea["root_max_principal_at_mm"]
        assert fea["root_max_principal_mpa"] >= nominal, (name, fea["root_max_principal_mpa"], nominal)
        assert g.r_ff - 1e-3 <= math.hypot(x, y) < g.r_ff + 0.25 * (g.ha + g.hf) * g.m
        assert abs(math.degrees(math.atan2(abs(x), abs(y)))) < 30.0, (name, x, y)



def _zone(angles_deg, pressures):
    from types import SimpleNamespace

    a = np.asarray(angles_deg, float)
    return SimpleNamespace(y_mm=np.ones_like(a), angle_deg=a, pressure_mpa=np.asarray(pressures, float))


@pytest.mark.parametrize("angles, inside", [
    (np.linspace(-43.0, -36.0, 8), (-43.0, -36.0)),  # light load: flanks 36-43 deg off the axis
    (np.linspace(10.0, 25.0, 9), (0.0, 25.0)),      # a zone near the axis: shown from the axis on
    (np.linspace(-2.0, 3.0, 5), (-2.0, 3.0)),       # the conjugate's major-axis teeth
])
def test_the_pictures_sector_holds_the_loaded_zone(angles, inside):
    """The sector of the renders covers every loaded point of the +y half (with the 2 % / 98 %
    pressure quantiles it may trim a tail, not these equal loads), and is at most 30 deg wide."""
    from cases.run import SECTOR_HALF_MAX_DEG, meshing_zone_deg

    centre, half = meshing_zone_deg(_zone(angles, np.ones(len(angles))))
    assert centre - half <= min(inside) and max(inside) <= centre + half
    assert half <= SECTOR_HALF_MAX_DEG


def test_a_zone_wider_than_the_sector_is_shown_about_its_heaviest_pressures():
    from cases.run import SECTOR_HALF_MAX_DEG, meshing_zone_deg

    a = np.linspace(0.0, 60.0, 601)
    centre, half = meshing_zone_deg(_zone(a, a))  # pressure rising with the angle: weighted centre 40 deg
    assert half == SECTOR_HALF_MAX_DEG and abs(centre - 40.0) < 0.1
