"""Issue 25's malformed inputs: each ends with exit 2 (3 for the solve), one `swg: error: FIELD`
line, no traceback and nothing written; the typos name the key and suggest the real one."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from bad_inputs import CASES, PAPER, ROOT, set_key
from conftest import run_cli


def _write(path: Path, content) -> Path:
    (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    return path


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def assert_one_error(code: int, err: str, field: str, expected: int = 2) -> None:
    lines = err.strip().splitlines()
    assert code == expected, err
    assert len(lines) == 1 and lines[0].startswith(f"swg: error: {field}"), err
    assert "Traceback" not in err and " a int" not in err


@pytest.mark.parametrize("label,edit,field", CASES, ids=[c[0] for c in CASES])
def test_bad_case_is_one_line_exit_2_and_leaves_results(tmp_path, label, edit, field):
    case = _write(tmp_path / "case.toml", edit(PAPER))
    out = tmp_path / "out"
    out.mkdir()
    (out / "synthesis.json").write_text("{}\n")
    before = _snapshot(out)
    code, stdout, err = run_cli(["synth", str(case), "--out", str(out), "--quiet", "--json"])
    assert_one_error(code, err, field)
    assert stdout == "" and _snapshot(out) == before and not list(out.glob(".*tmp*"))


@pytest.mark.parametrize("label", ["latin-1 byte in a comment", "deeply nested array", "integer beyond float"])
def test_bad_case_in_a_process_of_its_own(tmp_path, label):
    label, edit, field = next(c for c in CASES if c[0] == label)
    case = _write(tmp_path / "case.toml", edit(PAPER))
    r = subprocess.run([sys.executable, "-m", "cases.cli", "synth", str(case), "--quiet"], capture_output=True,
                       text=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert_one_error(r.returncode, r.stderr, field)


def test_typos_suggest_the_real_key(tmp_path):
    case = _write(tmp_path / "c.toml", set_key(PAPER, "fea", "fricton", "0.1"))
    code, _, err = run_cli(["synth", str(case), "--quiet"])
    assert_one_error(code, err, "fea.fricton: unknown key; did you mean `friction`?")


def test_out_paths_are_refused_before_any_work(tmp_path):
    paper = str(ROOT / "cases" / "paper.toml")
    f = tmp_path / "file"
    f.write_text("x")
    for out in (f, f / "below", tmp_path / ("x" * 300), tmp_path / "/".join(["abcdefgh"] * 600)):
        code, _, err = run_cli(["synth", paper, "--out", str(out), "--quiet"])
        assert_one_error(code, err, "--out")
    assert f.read_text() == "x"


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_unwritable_out_is_refused(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    code, _, err = run_cli(["synth", str(ROOT / "cases" / "paper.toml"), "--out", str(locked / "o"), "--quiet"])
    assert_one_error(code, err, "--out")


def test_case_path_too_long(tmp_path):
    code, _, err = run_cli(["synth", str(tmp_path / ("c" * 300 + ".toml")), "--quiet"])
    assert_one_error(code, err, "CASE")


@pytest.mark.parametrize("jobs", ["0", "-1", "4096"])
def test_jobs_is_checked_before_any_work(tmp_path, jobs):
    out = tmp_path / "o"
    code, _, err = run_cli(["run", str(ROOT / "cases" / "small.toml"), "--out", str(out), "--jobs", jobs, "--quiet"])
    assert_one_error(code, err, "--jobs")
    assert not out.exists()


def test_absurd_mesh_is_refused_before_meshing(tmp_path):
    """Sizes inside their ranges whose mesh would be absurd: the element estimate names the key."""
    text = set_key(set_key(PAPER, "mesh.quick", "flank_size_um", "0.05"), "mesh.quick", "band_size_um", "0.0")
    case = _write(tmp_path / "c.toml", text)
    out = tmp_path / "o"
    code, _, err = run_cli(["mesh", str(case), "--out", str(out), "--quiet"])
    assert_one_error(code, err, "mesh.quick.flank_size_um: the mesh would have about")
    assert not out.exists()


def test_design_without_contact_is_a_loud_warning(tmp_path):
    """The paper gear at w0 = 0.9: the traditional addenda never interfere, so the modification
    only removes material and the margin leaves a gap everywhere (no meshing interval)."""
    case = _write(tmp_path / "c.toml", set_key(PAPER, "gear", "w0", "0.9").replace(
        'designs = ["traditional", "conjugate"]', 'designs = ["traditional"]'))
    code, out, err = run_cli(["synth", str(case), "--json", "--quiet"])
    assert code == 0, err
    summary = json.loads(out)
    assert summary["designs"]["traditional"]["meshing_intervals_deg"] == []
    assert len(summary["warnings"]) == 1 and summary["warnings"][0].startswith("traditional: the teeth never come")
    assert err.startswith("swg: warning: traditional: the teeth never come into contact")


def test_unforeseen_error_is_one_line_and_debug_shows_it(monkeypatch):
    import cases.cli as cli

    def bug(*a, **k):
        raise KeyError("oops")

    monkeypatch.setattr(cli, "synthesize", bug)
    code, _, err = run_cli(["synth", str(ROOT / "cases" / "paper.toml"), "--quiet"])
    assert code == 1 and err.count("\n") == 1 and "unexpected KeyError" in err and "--debug" in err
    with pytest.raises(KeyError):
        cli.main(["synth", str(ROOT / "cases" / "paper.toml"), "--quiet", "--debug"])


def test_numerical_failure_in_the_synthesis_is_an_input_error(monkeypatch):
    import cases.cli as cli

    def breaks(*a, **k):
        raise IndexError("index 7 is out of bounds")

    monkeypatch.setattr(cli, "synthesize", breaks)
    code, _, err = run_cli(["synth", str(ROOT / "cases" / "paper.toml"), "--quiet"])
    assert_one_error(code, err, "gear: these [gear] and [profile] inputs do not give a tooth profile (IndexError")


def test_numerical_failure_in_the_fe_stage_is_a_model_error():
    from cases.run import numerical_failures_as_model_errors
    from fea.gear.gear_model import ModelError

    with pytest.raises(ModelError, match="conjugate: the FE model cannot be solved as set up .ValueError"):
        with numerical_failures_as_model_errors("conjugate"):
            raise ValueError("data must be finite")  # what cKDTree says of a blown-up displacement


def test_stale_staging_folders_are_removed(tmp_path):
    from cases.paths import STALE_SECONDS, clean_stale

    dead = tmp_path / ".mesh.tmp-999999999-abc"  # beyond any pid_max
    mine = tmp_path / f".synthesis.tmp-{os.getpid()}-abc"
    old = tmp_path / "conjugate" / ".conjugate.tmp-xyz"  # no process id: its age decides
    for d in (dead, mine, old):
        d.mkdir(parents=True)
        (d / "mesh.npz").write_text("partial")
    past = os.path.getmtime(old) - STALE_SECONDS - 10
    for p in (old / "mesh.npz", old):
        os.utime(p, (past, past))
    gone = clean_stale(tmp_path)
    assert set(gone) == {dead, old} and mine.is_dir()
