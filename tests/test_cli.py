"""The swg command line: JSON interface, outputs, and one clear error line for bad input."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from cases.cli import main

ROOT = Path(__file__).resolve().parents[1]
PAPER = (ROOT / "cases" / "paper.toml").read_text()


def run_swg(*args, cwd=None):
    """The installed console entry point, as a user runs it (no traceback may leak)."""
    return subprocess.run([sys.executable, "-m", "cases.cli", *args], capture_output=True, text=True,
                          cwd=cwd or ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})


def _case(tmp_path, text, name="case.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


BAD_CASES = [
    ("missing field", lambda t: t.replace("z_f = 160", ""), "gear.z_f"),
    ("z_c <= z_f", lambda t: t.replace("z_c = 162", "z_c = 158"), "gear.z_c"),
    ("z_c - z_f not 2", lambda t: t.replace("z_c = 162", "z_c = 164"), "gear.z_c"),
    ("negative module", lambda t: t.replace("module_mm = 0.268", "module_mm = -0.268"), "gear.module_mm"),
    ("clearance below zero", lambda t: re.sub(r"(?m)^clearance_um = 10.0", "clearance_um = -1.0", t),
     "profile.clearance_um"),
    ("not TOML", lambda t: t + "\n[gear\n", "CASE"),
    ("unknown design", lambda t: t.replace('designs = ["traditional", "conjugate"]', 'designs = ["involute"]'), "designs"),
    ("wrong type", lambda t: t.replace("w0 = 1.0", 'w0 = "one"'), "gear.w0"),
    ("unknown preset FE key", lambda t: t + "\n[fea.quick]\nflank_size_um = 2.0\n", "fea.quick.flank_size_um"),
    ("bad preset FE value", lambda t: t + "\n[fea.quick]\npenetration_tol_um = 2.0\n", "fea.quick.penetration_tol_um"),
]


@pytest.mark.parametrize("label,edit,field", BAD_CASES, ids=[b[0] for b in BAD_CASES])
def test_bad_case_is_one_clear_line_and_exit_2(tmp_path, label, edit, field):
    case = _case(tmp_path, edit(PAPER))
    out = tmp_path / "out"
    r = run_swg("synth", str(case), "--out", str(out), "--quiet")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"swg: error: {field}")
    assert "Traceback" not in r.stderr and r.stdout == ""
    assert not out.exists()


def test_interfering_profile_is_refused(tmp_path):
    # c = 0: the traditional dedendum is the bare image of the mating addendum at phi1 = 0, which
    # the exact motion cuts into by about 1 um
    # (only [profile]'s key: the mesh presets' engage_clearance_um ends in the same text)
    case = _case(tmp_path, re.sub(r"(?m)^clearance_um = 10.0", "clearance_um = 0.0", PAPER)
                 .replace('designs = ["traditional", "conjugate"]', 'designs = ["traditional"]'))
    out = tmp_path / "out"
    r = run_swg("synth", str(case), "--out", str(out), "--quiet")
    assert r.returncode == 2
    assert re.match(r"swg: error: profile\.clearance_um: the traditional design interferes by [0-9.]+ um",
                    r.stderr.strip())
    assert not out.exists() and not list(tmp_path.glob(".out.tmp-*"))


def test_out_that_is_a_file(tmp_path):
    f = tmp_path / "taken"
    f.write_text("x")
    r = run_swg("synth", str(ROOT / "cases" / "paper.toml"), "--out", str(f), "--quiet")
    assert r.returncode == 2 and r.stderr.startswith("swg: error: --out") and f.read_text() == "x"


def test_missing_case_file(tmp_path):
    r = run_swg("synth", str(tmp_path / "nope.toml"))
    assert r.returncode == 2 and "no such case file" in r.stderr


@pytest.mark.parametrize("argv", [["--help"], ["synth", "--help"]])
def test_help(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 0
    assert "usage: swg" in capsys.readouterr().out


def test_json_interface(paper_result, monkeypatch, capsys):
    # the CLI prints what the pipeline computed; reuse the session's result to keep this fast
    import cases.cli as cli
    monkeypatch.setattr(cli, "synthesize", lambda inp, progress=None: paper_result)
    assert main(["synth", str(ROOT / "cases" / "paper.toml"), "--json", "--quiet"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["designs"]) == {"traditional", "conjugate"}
    for d in data["designs"].values():
        for key in ("meshing_intervals_deg", "active_angle_deg", "teeth_in_mesh_sector", "teeth_in_mesh_full",
                    "double_point_phi1_deg", "reentry_count", "min_clearance_um"):
            assert key in d
        assert all(len(iv) == 2 and iv[0] <= iv[1] for iv in d["meshing_intervals_deg"])


def test_out_writes_profiles_and_plots_and_keeps_old_results_on_failure(paper_result, monkeypatch, tmp_path):
    import cases.cli as cli
    monkeypatch.setattr(cli, "synthesize", lambda inp, progress=None: paper_result)
    out = tmp_path / "res"
    assert main(["synth", str(ROOT / "cases" / "paper.toml"), "--out", str(out), "--quiet"]) == 0
    files = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    for name in ("traditional", "conjugate"):
        assert f"{name}/profiles.csv" in files
        for dxf in ("fs_tooth.dxf", "cs_tooth.dxf", "fs_gear.dxf", "cs_gear.dxf"):
            assert f"{name}/{dxf}" in files
    assert "synthesis.json" in files and any(f.endswith(".png") for f in files)
    before = {f: (out / f).read_bytes() for f in files}

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr("synthesis.plots.plot_all", boom)
    assert main(["synth", str(ROOT / "cases" / "paper.toml"), "--out", str(out), "--quiet"]) == 1
    assert {f: (out / f).read_bytes() for f in files} == before
    assert not list(tmp_path.glob(".res.tmp-*"))
