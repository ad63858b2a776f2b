"""Studies: variants derived from a study file, run as Dask tasks, resumed, calibrated, tabulated.

The end-to-end tests run a small study of the small demonstration gear (quick preset, rated
level only) on a Dask scheduler and two workers started here as separate processes on
127.0.0.1, compare its rows with `swg run` of the same derived case, then kill a study mid-way
and check that the rerun solves only what is missing.
"""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from cases.calibrate import calibrate
from cases.case import CaseError
from cases.study import load_study
from cases.study_run import PRESET_MEMORY_GB, local_workers, recorded
from postprocess.study import rows, sensitivity, write_outputs

from conftest import ROOT, run_cli

SMALL = ROOT / "cases" / "small.toml"


def _study(tmp_path: Path, body: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(f'name = "t"\ncase = "{SMALL}"\npreset = "quick"\n{body}')
    return p


def test_variants_one_at_a_time_grid_and_set(tmp_path):
    s = load_study(_study(tmp_path, """
[set]
"fea.torque_levels" = [1.0]
[inputs]
tip = ["profile.fs_tip_radius_um", "profile.cs_tip_radius_um"]
[vary]
"fea.torque_nm" = [1.0, 2.0]
tip = [3.0]
[[grid]]
"fea.friction" = [0.0, 0.1]
"fea.face_width_mm" = [4.0, 8.0]
"""))
    names = [v.name for v in s.variants()]
    # torque 2.0 and friction 0 / face width 4 are the base case's values: the same derived case
    assert names == ["base", "fea.torque_nm=1", "tip=3", "fea.friction=0+fea.face_width_mm=8",
                     "fea.friction=0.1+fea.face_width_mm=4", "fea.friction=0.1+fea.face_width_mm=8"]
    vs = {v.name: v for v in s.variants()}
    assert vs["tip=3"].data["profile"]["fs_tip_radius_um"] == vs["tip=3"].data["profile"]["cs_tip_radius_um"] == 3.0
    assert all(v.data["fea"]["torque_levels"] == [1.0] for v in vs.values())
    assert len({v.key for v in vs.values()}) == len(vs)
    assert s.base_value("fea.torque_nm") == 2.0 and s.base_value("fea.torque_levels") == [1.0]
    # the key is the derived case's content: the same study read again gives the same keys
    assert [v.key for v in load_study(tmp_path / "s.toml").variants()] == [v.key for v in vs.values()]


@pytest.mark.parametrize("body, field", [
    ('[vary]\n"fea.friction" = [-0.1]\n', "vary.fea.friction"),
    ('[vary]\n"fea.torq" = [1.0]\n', "vary.fea.torq"),
    ('[vary]\n"fea.friction" = 0.1\n', "vary.fea.friction"),
    ('[vary]\n"fea.friction" = [0.1, 0.1]\n', "vary.fea.friction"),
    ('[vary]\ntorque = [1.0]\n', "vary.torque"),
    ('[set]\n"fea.torque_levels" = [0.5]\n', "set"),
    ('[[grid]]\n"gear.rim_thickness_mm" = [0.0]\n', "grid[0].gear.rim_thickness_mm"),
    ('[calibrate]\ntarget = 100.0\nbracket = [2.0, 1.0]\n', "calibrate.bracket"),
    ('[calibrate]\nbracket = [0.1, 1.0]\n', "calibrate.target"),  # the small case has no [paper]
    ('unknown = 1\n', "unknown"),
    ('preset = "coarse"\n', "preset"),
])
def test_bad_study_names_the_field(tmp_path, body, field):
    p = tmp_path / "s.toml"
    p.write_text(f'name = "t"\ncase = "{SMALL}"\n{body}')
    with pytest.raises(CaseError) as e:
        load_study(p)
    assert e.value.field == field, str(e.value)


def test_bad_study_is_one_line_and_exit_2(tmp_path):
    p = _study(tmp_path, '[vary]\n"fea.friction" = [-0.1]\n')
    code, out, err = run_cli(["study", str(p), "--out", str(tmp_path / "o")])
    assert code == 2 and err.count("\n") == 1 and err.startswith("swg: error: vary.fea.friction:"), err
    assert not (tmp_path / "o").exists()


def test_local_workers_fit_cores_and_memory():
    assert local_workers("quick", cores=2, available_gb=22.0) == 2
    assert local_workers("paper", cores=2, available_gb=10.0) == 1  # 6.2 GB each
    assert local_workers("fine", cores=8, available_gb=4.0) == 1  # never fewer than one
    assert local_workers("quick", cores=8, available_gb=10.0) == int(10.0 // PRESET_MEMORY_GB["quick"])


def _power_law_runner(peak_at, designs=("traditional", "conjugate")):
    """A stand-in for the cluster: every variant 'solves' to a peak given by peak_at(torque)."""
    calls = []

    def run(variants):
        out = {}
        for v in variants:
            t = dict(v.settings)["fea.torque_nm"]
            calls.append((t, v.designs, v.start_from))
            fea = {d: {"fea": {"peak_contact_pressure_mpa": peak_at(t) * (1.0 if d == "traditional" else 0.8)}}
                   for d in v.designs}
            out[v.name] = {"status": "done", "run": {"designs": fea}, "settings": [list(s) for s in v.settings]}
        return out

    return run, calls


def test_calibration_finds_the_torque_of_a_power_law(tmp_path):
    # p = 600 MPa (T / 2 N m)^0.55: the target 141.82 is at T = 2 (141.82 / 600)^(1 / 0.55)
    s = load_study(_study(tmp_path, "[calibrate]\ntarget = 141.82\nbracket = [0.02, 2.0]\nrtol = 0.001\n"))
    run, calls = _power_law_runner(lambda t: 600.0 * (t / 2.0) ** 0.55)
    records, summary = calibrate(s, run, lambda m: None)
    exact = 2.0 * (141.82 / 600.0) ** (1 / 0.55)
    assert summary["converged"]
    # 1 / 0.55 times the figure's tolerance, plus the iterate's rounding to 4 digits
    assert math.isclose(summary["value"], exact, rel_tol=0.001 / 0.55 + 5e-4)
    # a power law is a line in log-log: the first step (exponent 0.5) lands near, the secant on it
    assert len(summary["iterates"]) <= 3
    assert all(d == ("traditional",) for _, d, _ in calls[:-1]) and calls[-1][1] == ("traditional", "conjugate")
    assert summary["variant"] in records
    # the calibrated variant starts from the calibrating design's solve at the value found
    best = next(n for n, r in records.items() if r["settings"] == [["fea.torque_nm", summary["value"]]]
                and n.startswith("calibrate-"))
    assert calls[-1][2] == best


def test_a_variant_starts_from_the_solved_designs_of_another(tmp_path):
    """start_from copies the design folders with a solve.key (hard links where possible), never
    over a folder the variant has, and nothing of a design that was not solved."""
    from cases.study_run import start_from

    src, out = tmp_path / "src", tmp_path / "out"
    (src / "traditional").mkdir(parents=True)
    (src / "traditional" / "solve.key").write_text("abc\n")
    (src / "traditional" / "summary.json").write_text("{}")
    (src / "conjugate").mkdir()
    (src / "conjugate" / "mesh.npz").write_text("half-done")
    assert start_from(src, out) == ["traditional"]
    assert (out / "traditional" / "solve.key").read_text() == "abc\n" and not (out / "conjugate").exists()
    (out / "traditional" / "summary.json").unlink()
    assert start_from(src, out) == []  # the variant's own folder is never replaced
    assert not (out / "traditional" / "summary.json").exists()
    assert start_from(tmp_path / "missing", out) == []


def test_calibration_brackets_a_figure_that_is_no_power_law(tmp_path):
    # p = 50 + 300 T^0.8 MPa (an offset: the log-log slope runs from 0 to 0.8): secant steps
    # bracket the target, regula falsi closes in; the exact root by bisection of the same law
    s = load_study(_study(tmp_path, "[calibrate]\ntarget = 141.82\nbracket = [0.02, 2.0]\nrtol = 0.001\n"))
    law = lambda t: 50.0 + 300.0 * t ** 0.8  # noqa: E731
    run, calls = _power_law_runner(law)
    _, summary = calibrate(s, run, lambda m: None)
    lo, hi = 0.02, 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if law(mid) < 141.82 else (lo, mid)
    assert summary["converged"] and abs(law(summary["value"]) / 141.82 - 1) <= 0.001
    assert math.isclose(summary["value"], lo, rel_tol=0.001 / 0.6 + 5e-4)  # slope there about 0.6
    assert all(0.02 <= t <= 2.0 for t, _, _ in calls) and len(summary["iterates"]) <= 6


def test_calibration_says_when_the_target_is_outside_the_bracket(tmp_path):
    s = load_study(_study(tmp_path, "[calibrate]\ntarget = 5000.0\nbracket = [0.02, 2.0]\n"))
    run, calls = _power_law_runner(lambda t: 600.0 * (t / 2.0) ** 0.55)
    _, summary = calibrate(s, run, lambda m: None)
    assert summary["value"] is None and "widen the bracket" in summary["reason"] and len(calls) == 2


def _record(name, kind, settings, trad, conj, err=1.0):
    designs = {"traditional": {"fea": {"peak_contact_pressure_mpa": trad, "peak_contact_pressure_error_percent": err,
                                       "teeth_in_contact": 40}},
               "conjugate": {"fea": {"peak_contact_pressure_mpa": conj, "peak_contact_pressure_error_percent": err,
                                     "teeth_in_contact": 42}}}
    return {"kind": kind, "status": "done", "settings": settings, "seconds": 1.0,
            "run": {"designs": designs, "stress_reduction_percent": 100 * (1 - conj / trad),
                    "stress_reduction_error_percent": 1.4}}


def test_rows_sensitivity_and_outputs(tmp_path):
    recs = {"base": _record("base", "base", [], 100.0, 90.0),
            "a=1": _record("a=1", "vary", [["a", 1.0]], 50.0, 40.0),
            "a=3": _record("a=3", "vary", [["a", 3.0]], 150.0, 145.0),
            "b=0": _record("b=0", "vary", [["b", 0.0]], 100.0, 89.0),
            "b=1": {"kind": "vary", "status": "failed", "exit": 3, "reason": "no convergence", "settings": [["b", 1.0]]}}
    # global peaks only (its submodels failed): no error estimate, so no place in the tornado
    recs["a=9"] = _record("a=9", "vary", [["a", 9.0]], 100.0, 40.0)
    del recs["a=9"]["run"]["stress_reduction_error_percent"]
    inputs = {"a": 2.0, "b": 0.5}
    table = rows(recs, inputs, ("traditional", "conjugate"))
    assert [r["a"] for r in table] == [2.0, 1.0, 3.0, 2.0, 2.0, 9.0]  # the base value where not varied
    assert table[4]["traditional_peak_mpa"] is None and table[4]["reason"] == "no convergence"
    sens = sensitivity(table, inputs)
    # a moves the reduction from 10 % to 20 % (a = 1) and 3.33 % (a = 3; a = 9's 60 % is a global
    # figure, left out); b only to 11 %
    assert [s["input"] for s in sens] == ["a", "b"]
    assert math.isclose(sens[0]["at_low"], 10.0) and math.isclose(sens[0]["at_high"], 100 * (1 - 145 / 150) - 10.0)
    assert sens[0]["left_out"] == [9.0] and sens[0]["error_high"] == 1.4 and sens[1]["left_out"] == []
    meta = {"name": "t", "case": "small.toml", "preset": "quick", "designs": ["traditional", "conjugate"],
            "vary": ["a", "b"], "inputs": inputs, "paper": {"stress_reduction_percent": 24.36}}
    paths = write_outputs(meta, recs, None, tmp_path)
    with open(paths["csv"]) as f:
        got = list(csv.DictReader(f))
    assert len(got) == 6 and float(got[1]["traditional_peak_mpa"]) == 50.0 and got[4]["status"] == "failed"
    page = paths["html"].read_text()
    assert page.count("data:image/png;base64,") == 3  # the tornado and one plot per input
    assert "no convergence" in page
    assert json.loads(paths["json"].read_text())["sensitivity"][0]["input"] == "a"


_SPANS: list = []  # (variant folder, start, end) of the stand-in solves, in this process


def _fake_run(case_toml, preset, folder, threads=None, start=None):
    """A stand-in for run_variant: the peak of a power law of the torque, after 0.3 s."""
    import tomllib

    t0 = time.perf_counter()
    data = tomllib.loads(case_toml)
    time.sleep(0.3)
    peak = 600.0 * (data["fea"]["torque_nm"] / 2.0) ** 0.55
    _SPANS.append((Path(folder).name, t0, time.perf_counter()))
    return {"status": "done", "exit": 0, "seconds": 0.3,
            "run": {"designs": {d: {"fea": {"peak_contact_pressure_mpa": peak}} for d in data["designs"]}}}


def test_on_one_worker_the_variants_wait_for_the_calibration(tmp_path, monkeypatch):
    """The calibration's solves follow one another; with one worker the variants may not take it
    between them (they would hold it for a whole variant): no variant overlaps a calibration
    solve, and every variant is solved once. The solves are stand-ins (a power law) on an
    in-process cluster."""
    import contextlib

    from distributed import Client, LocalCluster

    import cases.study_run as study_run

    @contextlib.contextmanager
    def one_worker(scheduler, preset, workers, say):
        with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cl, \
                Client(cl) as c:
            yield c, 1

    _SPANS.clear()
    monkeypatch.setattr(study_run, "run_variant", _fake_run)
    monkeypatch.setattr(study_run, "client", one_worker)
    monkeypatch.setattr(study_run, "POLL_SECONDS", 0.1)
    s = load_study(_study(tmp_path, '[vary]\n"fea.friction" = [0.05, 0.2]\n'
                                    "[calibrate]\ntarget = 141.82\nbracket = [0.02, 2.0]\nrtol = 0.001\n"))
    records, summary = study_run.run_study(s, tmp_path / "out", say=lambda m: None)
    assert summary["converged"] and {"base", "fea.friction=0.05", "fea.friction=0.2"} <= set(records)
    spans = list(_SPANS)
    cal = [(a, b) for n, a, b in spans if n.startswith("calibrate")]
    for n, a, b in spans:
        if not n.startswith("calibrate"):
            assert a >= max(e for _, e in cal) - 1e-3, (n, spans)  # after the last calibration solve
    assert len(spans) == len({n for n, _, _ in spans})
    # run again: nothing is solved, and every record, the calibration's too, reaches on_record;
    # the variants reused together arrive together (one rewrite of the outputs, not one each)
    _SPANS.clear()
    seen = []
    again, _ = study_run.run_study(s, tmp_path / "out", say=lambda m: None, on_record=seen.append)
    assert not _SPANS and set().union(*seen) == set(again) == set(records)
    assert {"base", "fea.friction=0.05", "fea.friction=0.2"} <= max(seen, key=len).keys()


# -- end to end: a separately started scheduler and workers, a killed study resumed -----------------
# one design: a study's machinery is the same for one or two, and each variant costs half
STUDY = """
designs = ["traditional"]
[set]
"fea.torque_levels" = [1.0]
[vary]
"fea.friction" = [0.1]
"fea.torque_nm" = [1.0]
"""


def _dask(*args: str) -> subprocess.Popen:
    return subprocess.Popen([str(Path(sys.executable).parent / "dask"), *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)


@pytest.fixture(scope="module")
def scheduled_study(tmp_path_factory):
    """The small study on `dask scheduler` and two `dask worker` processes on 127.0.0.1:
    (study file, out folder, swg study's stderr)."""
    d = tmp_path_factory.mktemp("study")
    sched_file = d / "scheduler.json"
    procs = [_dask("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                   "--scheduler-file", str(sched_file))]
    try:
        for _ in range(2):
            procs.append(_dask("worker", "--scheduler-file", str(sched_file), "--nthreads", "1",
                               "--no-dashboard", "--host", "127.0.0.1"))
        t0 = time.time()
        while not sched_file.is_file() and time.time() - t0 < 60:
            time.sleep(0.5)
        address = json.loads(sched_file.read_text())["address"]
        study = _study(d, STUDY)
        code, _, err = run_cli(["study", str(study), "--out", str(d / "out"), "--scheduler", address])
        assert code == 0, err[-3000:]
        yield study, d / "out", err
    finally:
        for p in procs[::-1]:
            os.killpg(p.pid, signal.SIGTERM)
            p.wait(timeout=30)


def _csv(out: Path) -> dict[str, dict]:
    with open(out / "study.csv") as f:
        return {r["variant"]: r for r in csv.DictReader(f)}


def test_study_on_a_separate_scheduler_matches_single_runs(scheduled_study, tmp_path):
    study, out, err = scheduled_study
    assert "connecting to the Dask scheduler at tcp://127.0.0.1:" in err and "3/3 done" in err
    table = _csv(out)
    assert list(table) == ["base", "fea.friction=0.1", "fea.torque_nm=1"]
    # one variant again as a plain `swg run` of its derived case, written here from the small case
    import tomllib

    data = tomllib.loads(SMALL.read_text())
    data["designs"] = ["traditional"]
    data["fea"].update(torque_levels=[1.0], friction=0.1)
    case = tmp_path / "case.toml"
    case.write_text(tomli_w.dumps(data))
    code, stdout, err = run_cli(["run", str(case), "--out", str(tmp_path / "run"), "--json", "--quiet"])
    assert code == 0, err
    single = json.loads(stdout)
    row = table["fea.friction=0.1"]
    fea = single["designs"]["traditional"]["fea"]
    # the same inputs and code: equal but for the threads' floating-point order (1e-9 of the solver's tolerance)
    assert math.isclose(float(row["traditional_peak_mpa"]), fea["peak_contact_pressure_mpa"], rel_tol=1e-6)
    assert int(row["traditional_teeth_in_contact"]) == fea["teeth_in_contact"]
    # one design has no reduction, and the study says so rather than inventing one
    assert "conjugate_peak_mpa" not in row and row["reduction_percent"] == "" and "stress_reduction_percent" not in single


def test_killed_study_resumes_with_only_the_missing_variant(scheduled_study):
    study, out, _ = scheduled_study
    more = study.with_name("more.toml")
    more.write_text(study.read_text().replace('"fea.torque_nm" = [1.0]', '"fea.torque_nm" = [1.0, 3.0]'))
    new = out / "variants" / "fea.torque_nm=3"
    p = subprocess.Popen([sys.executable, "-m", "cases.cli", "study", str(more), "--out", str(out), "--workers", "1"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        t0 = time.time()
        while not (new / "run.log").is_file() and time.time() - t0 < 120 and p.poll() is None:
            time.sleep(0.5)
        time.sleep(5.0)  # into the variant's run
    finally:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
    assert (new / "run.log").is_file() and not (new / "variant.json").exists()
    code, _, err = run_cli(["study", str(more), "--out", str(out), "--workers", "1"])
    assert code == 0, err[-3000:]
    assert err.count("reusing its result") == 3 and "1 to solve" in err, err
    table = _csv(out)
    assert list(table) == ["base", "fea.friction=0.1", "fea.torque_nm=1", "fea.torque_nm=3"]
    assert all(r["status"] == "done" for r in table.values())
    assert recorded(new, load_study(more).variants()[-1].key)["status"] == "done"


def test_another_clone_reuses_the_solved_variants_of_a_study_json(scheduled_study, tmp_path):
    """study.json carries every record with its content key: a fresh DIR seeded from it
    (--reuse) solves nothing and tabulates the same figures."""
    study, out, _ = scheduled_study
    fresh = tmp_path / "fresh"
    code, _, err = run_cli(["study", str(study), "--out", str(fresh), "--workers", "1",
                            "--reuse", str(out / "study.json")])
    assert code == 0, err[-3000:]
    # out may hold a fourth variant (the resumption test's): it is seeded but not this study's
    assert "variant records taken from" in err and err.count("reusing its result") == 3 and "to solve" not in err
    table, earlier = _csv(fresh), _csv(out)
    assert list(table) == ["base", "fea.friction=0.1", "fea.torque_nm=1"]
    assert all(table[n] == earlier[n] for n in table)
    code, _, err = run_cli(["study", str(study), "--out", str(tmp_path / "x"), "--reuse", str(study)])
    assert code == 2 and "--reuse" in err and "Traceback" not in err


def test_only_swgs_own_refusals_are_reused(tmp_path):
    """A variant swg refuses (exit 2 with its one-line error) is recorded as refused and reused
    (unless the study retries failures); a failure without swg's error line (a library that
    exits 2, a killed worker) is tried again."""
    from cases.study_run import RECORD, run_variant

    bad = run_variant('name = "x"\n', "quick", str(tmp_path / "bad"))  # a case without its tables
    assert bad["status"] == "failed" and bad["exit"] == 2 and bad["refused"], bad
    for folder, rec in (("bad", bad), ("mkl", {"status": "failed", "exit": 2, "refused": False,
                                               "reason": "Intel oneMKL FATAL ERROR: Cannot load libmkl_rt.so"})):
        (tmp_path / folder).mkdir(exist_ok=True)
        (tmp_path / folder / RECORD).write_text(json.dumps({"key": "k", **rec}))
    assert recorded(tmp_path / "bad", "k")["reason"] == bad["reason"]
    assert recorded(tmp_path / "mkl", "k") is None and recorded(tmp_path / "bad", "other") is None
    assert recorded(tmp_path / "bad", "k", retry_failed=True) is None  # `swg study --retry-failed`


def test_input_plots_mark_figures_without_an_error_estimate():
    # a figure without its error (the global peaks of a run whose submodels failed) must not look
    # like a converged one: open marker, no error bar; the others get their bars
    from common.plotstyle import new_figure
    from postprocess.study import _series

    ax = new_figure(4.0, 3.0).subplots()
    x, y = np.array([0.1, 1.0, 22.0]), np.array([-56.1, 11.6, 3.46])
    assert _series(ax, x, y, np.array([np.nan, np.nan, 1.0]), "k", "swg")
    bars = ax.containers[0]
    assert list(bars.lines[0].get_xdata()) == [22.0]  # the one point with an error
    open_marker = ax.get_lines()[-1]
    assert list(open_marker.get_xdata()) == [0.1, 1.0] and open_marker.get_markerfacecolor() == "white"
    assert not _series(new_figure(4.0, 3.0).subplots(), x, y, np.ones(3), "k", "swg")
