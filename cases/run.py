"""The stages of a case run one after another, each reused when its inputs did not change.

``swg run`` = synthesis -> mesh -> solve per design -> postprocess (plots, renders, report).
Every stage writes into a temporary folder (:func:`common.files.staging`) and publishes it whole
(:func:`common.files.publish`), with a ``*.key`` file holding the content key of its inputs
(:meth:`cases.case.Case.key`); a rerun reuses every stage whose key file matches, so a run
interrupted after one design's solve picks up at the next design.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from common.files import publish, staging
from postprocess.summary import DESIGN, DesignSummary
from synthesis.pipeline import SynthesisResult


def matches(folder: Path, stage: str, key: str, *needed: str) -> bool:
    """Whether ``folder`` holds a finished ``stage`` for inputs of content ``key``."""
    f = folder / f"{stage}.key"
    return f.is_file() and f.read_text().strip() == key and all((folder / n).is_file() for n in needed)


def write_synthesis(result: SynthesisResult, out: Path, key: str | None = None, say=None) -> dict:
    """Profiles (CSV, DXF per design), the planar plots and synthesis.json into ``out``.
    Returns the ``swg synth --json`` object."""
    from synthesis import export, plots

    from .stages import summary as synth_summary

    say = say or (lambda msg: None)
    summary = synth_summary(result)
    with staging(out, "synthesis") as tmp:
        say(f"writing profiles and plots to {out}")
        for name, design in result.designs.items():
            d = tmp / name
            d.mkdir()
            export.write_profiles_csv(design, d / "profiles.csv")
            export.write_dxf(design, d)
        plots.plot_all(result, tmp)
        (tmp / "synthesis.json").write_text(json.dumps(summary, indent=2) + "\n")
        if key is not None:
            (tmp / "synth.key").write_text(key + "\n")
        publish(tmp, out)
    return summary


def design_mesh(case, name: str, design, analysis, preset: str, out: Path, tmp: Path, say):
    """MeshData of one design: reuse out/<design>/mesh.npz when its content key matches, else
    mesh it and write the mesh files into ``tmp`` (published with the design's results)."""
    from meshing.io import MeshData
    from meshing.pipeline import mesh_alone

    key = case.key("mesh", preset)
    old = out / name
    if matches(old, "mesh", key, "mesh.npz", "mesh.json"):
        say(f"{name}: reusing {old / 'mesh.npz'} (inputs unchanged)")
        return MeshData.load_npz(old / "mesh.npz")
    res = mesh_alone(design, analysis, case.mesh_preset(preset), preset, progress=say, write_to=tmp)
    say(f"{name}: {res.summary['elements']} elements, {res.summary['nodes']} nodes")
    (tmp / "mesh.json").write_text(json.dumps(res.summary, indent=2) + "\n")
    (tmp / "mesh.key").write_text(key + "\n")
    return res.data


def solve_design(case, name: str, design, analysis, preset: str, out: Path, say) -> DesignSummary:
    """Mesh (or reuse), mount, load and evaluate one design; publish out/<design>/ (result.vtu,
    contact.csv, summary.json with the torque sweep, solve.key). Returns the summary. Raises
    fea.gear.gear_model.ModelError when the model cannot be solved as set up."""
    fea = case.fea_preset(preset)
    t0 = time.perf_counter()
    with staging(out, name) as tmp:
        data = design_mesh(case, name, design, analysis, preset, out, tmp, say)
        with numerical_failures_as_model_errors(name):
            s = _solve(case, name, design, data, fea, preset, t0, tmp, say)
        publish(tmp, out / name)
    return s


@contextmanager
def numerical_failures_as_model_errors(name: str) -> Iterator[None]:
    """A numerical failure inside the FE stage (inputs that passed the case rules, a model that
    still cannot be solved: overflow, a singular matrix, non-finite displacements reaching the
    contact search) as fea.gear.gear_model.ModelError, exit 3, rather than a traceback."""
    import numpy as np

    from fea.gear.gear_model import ModelError

    try:
        yield
    except ModelError:
        raise
    except (ValueError, ArithmeticError, IndexError, RuntimeError, np.linalg.LinAlgError) as e:
        raise ModelError(f"{name}: the FE model cannot be solved as set up ({type(e).__name__}: {e}); "
                         "check the [fea] load and contact inputs") from None


def _solve(case, name: str, design, data, fea, preset: str, t0: float, tmp: Path, say) -> DesignSummary:
    """Mount, load and evaluate one meshed design; write its results into ``tmp``."""
    from fea.gear.gear_model import GearModel
    from fea.gear.load_path import load_torque
    from meshing.io import to_skfem
    from postprocess.results import evaluate, level_summary, submodel_headline, submodels, torsional_stiffness, \
        write_contact_csv, write_vtu

    model = GearModel(to_skfem(data), case.synthesis.gear, fea)
    say(f"{name}: {model.dofs} dofs, torque {fea.torque_nm} N m, face width {fea.face_width_mm} mm, "
        f"plane {fea.plane}, {fea.formulation.replace('_', ' ')}, friction {fea.friction}")
    u0, rep = model.mount(progress=say)
    overlap = model.check_mounted(u0)
    say(f"{name}: mounted in {rep.newton_iterations} Newton iterations; largest FS-CS overlap {overlap:.3f} um")
    sweep = []
    sol = load_torque(model, u0, progress=say, on_level=lambda lv: sweep.append(level_summary(model, lv)))
    s, c, st = evaluate(model, sol, time.perf_counter() - t0)
    curve, stiffness = torsional_stiffness(sweep, fea.torque_nm)
    s = dataclasses.replace(s, mounted_overlap_um=round(overlap, 4), mounting_newton_iterations=rep.newton_iterations,
                            preset=preset, sweep=sweep, torsional_curve_nm_arcmin=curve,
                            torsional_stiffness_nm_per_arcmin=stiffness)
    if fea.submodels:
        say(f"{name}: submodels of the bands within {100 * fea.submodel.fraction:g} % of the peak")
        s = submodel_headline(s, submodels(model, design, sol, c, fea.submodel, say, workers=_workers()),
                              z_f=case.synthesis.gear.z_f)
        s = dataclasses.replace(s, submodel_settings=dataclasses.asdict(fea.submodel))
    say(f"{name}: peak contact pressure {s.peak_contact_pressure_mpa:.2f} MPa, "
        f"{s.teeth_in_contact} teeth in contact, writing results")
    write_contact_csv(model, sol.states[1], c, tmp / "contact.csv")
    write_vtu(model, sol, c, st, tmp / "result.vtu")
    (tmp / "summary.json").write_text(json.dumps(s.to_json(), indent=2) + "\n")
    (tmp / "solve.key").write_text(case.key("solve", preset) + "\n")
    return s


def _workers() -> int:
    """Processes for a design's submodels: one where ``swg run --jobs`` already gives every design
    a core of its own (OMP_NUM_THREADS=1), else the machine's cores, at most two."""
    if os.environ.get("OMP_NUM_THREADS") == "1":
        return 1
    return max(1, min(2, os.cpu_count() or 1))


def solved(case, name: str, preset: str, out: Path) -> dict | None:
    """The summary of an earlier solve of this design with the same inputs, or None."""
    folder = out / name
    if matches(folder, "solve", case.key("solve", preset), "summary.json", "contact.csv", "result.vtu"):
        return json.loads((folder / "summary.json").read_text())
    return None


def solve_in_parallel(case_path: Path, names: list[str], preset: str, out: Path, say, quiet: bool,
                      submodels: bool = False) -> None:
    """Solve designs side by side, each in a ``swg solve`` process of its own (one MKL thread
    each: on two cores the single-threaded assembly, contact and line search then overlap).
    Every design that converges is published even when another fails (a rerun reuses it);
    the first failure is raised as fea.gear.gear_model.ModelError with the child's message."""
    from fea.gear.gear_model import ModelError

    env = {**os.environ, "MKL_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    procs, last = {}, {}

    def relay(name: str, stream) -> None:
        for line in stream:
            last[name] = line.rstrip("\n")
            if not quiet:
                print(f"  [{name}] {last[name]}", file=sys.stderr, flush=True)

    threads = []
    for name in names:
        say(f"{name}: solving in a process of its own")
        procs[name] = subprocess.Popen([sys.executable, "-m", "cases.cli", "solve", str(case_path), "--design", name,
                                        "--preset", preset, "--out", str(out), *(["--submodels"] if submodels else [])],
                                       stdout=subprocess.DEVNULL,
                                       stderr=subprocess.PIPE, text=True, env=env)
        threads.append(threading.Thread(target=relay, args=(name, procs[name].stderr), daemon=True))
        threads[-1].start()
    try:
        codes = {name: p.wait() for name, p in procs.items()}
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
    for t in threads:
        t.join(timeout=5)
    for name, code in codes.items():
        if code != 0:
            msg = last.get(name, "").removeprefix("swg: ").removeprefix("error: ")
            raise ModelError(msg if code == 3 else f"{name}: swg solve exited with status {code}: {msg}")


def run_case(case, preset: str, out: Path, say, case_path: Path | None = None, jobs: int = 1,
             quiet: bool = False, submodels: bool = False) -> dict:
    """Synthesis, mesh and solve of every design of ``case`` (each reused when its inputs are
    unchanged), then the comparison: plots, sector renders and DIR/report.html. Returns the
    ``swg run --json`` object. ``jobs`` > 1 solves that many designs at once (one process each,
    from ``case_path``; about 3 GB each at the quick preset, 6.2 GB at the paper preset)."""
    from meshing.pipeline import check_profile, check_settings

    from .stages import synthesize_case, warnings

    check_settings(case.mesh_preset(preset), case.synthesis.gear, f"mesh.{preset}")
    result = synthesize_case(case.synthesis, progress=say)
    for w in warnings(result):
        print(f"swg: warning: {w}", file=sys.stderr, flush=True)
    for design in result.designs.values():
        check_profile(design)
    key = case.key("synth")
    if matches(out, "synth", key, "synthesis.json"):
        say("synthesis: outputs unchanged, kept")
        planar = json.loads((out / "synthesis.json").read_text())
    else:
        planar = write_synthesis(result, out, key, say)
    earlier = {n: solved(case, n, preset, out) for n in result.designs}
    todo = [n for n, fea in earlier.items() if fea is None]
    for name in result.designs:
        if name not in todo:
            say(f"{name}: reusing the solve in {out / name} (inputs unchanged)")
    if jobs > 1 and len(todo) > 1 and case_path is not None:
        solve_in_parallel(case_path, todo, preset, out, say, quiet, submodels)
        earlier.update({n: solved(case, n, preset, out) for n in todo})
    designs = {}
    for name, design in result.designs.items():
        fea = earlier[name]
        if fea is None:
            fea = solve_design(case, name, design, result.analyses[name], preset, out, say).to_json()
        designs[name] = {"planar": planar["designs"][name],
                         "mesh": json.loads((out / name / "mesh.json").read_text()),
                         "fea": fea, "sweep": fea.get(DESIGN.sweep, [])}
    return report(case, preset, out, designs, say)


def report(case, preset: str, out: Path, designs: dict, say) -> dict:
    """Plots, renders and report.html of solved designs; returns the ``swg run --json`` object."""
    from postprocess import compare
    from postprocess.contact_plots import plot_contact_map, plot_flank_pressure
    from postprocess.design_result import load_design
    from postprocess.load_plots import plot_load_share, plot_sweep
    from postprocess.report import write_report

    _like_for_like(designs, say)
    run = {"case": case.name, "preset": preset, "designs": designs}
    names = list(designs)
    if "traditional" in designs and "conjugate" in designs:
        run["stress_reduction_percent"] = round(compare.stress_reduction_percent(
            DesignSummary.from_json(designs["traditional"]["fea"]).peak_contact_pressure_mpa,
            DesignSummary.from_json(designs["conjugate"]["fea"]).peak_contact_pressure_mpa), 3)
        err = compare.stress_reduction_error_percent(designs["traditional"]["fea"], designs["conjugate"]["fea"])
        if err is not None:
            run["stress_reduction_error_percent"] = round(err, 3)
    run["paper"] = compare.compare(designs, case.paper, z_f=case.synthesis.gear.z_f)
    say("plotting the contact patterns, load shares and torque sweep")
    with staging(out, "report") as tmp:
        data = {n: load_design(out / n) for n in names}
        images = {"contact_map": plot_contact_map(data, tmp / "contact_map.png"),
                  "flank_pressure": plot_flank_pressure(data, tmp / "flank_pressure.png"),
                  "load_share": plot_load_share(data, tmp / "load_share.png"),
                  "sweep": plot_sweep({n: d["sweep"] for n, d in designs.items()}, tmp / "torque_sweep.png")}
        images.update(_renders(out, names, data, tmp, say))
        for p in ("tooth_pairs.png", "clearance.png", "contact_position.png"):
            images[p.removesuffix(".png")] = out / p
        say("writing report.html")
        write_report(run, images, tmp / "report.html", notes=_notes(designs))
        (tmp / "run.json").write_text(json.dumps(run, indent=2) + "\n")
        publish(tmp, out)
    return run


def _like_for_like(designs: dict, say) -> None:
    """Compare like with like: where one design's headline is a submodel's and another's is
    not (its band's submodel failed), every design's headline goes back to the global model's
    for the comparison (the submodel peak kept as ``submodel_peak_contact_pressure_mpa``)."""
    summaries = {n: DesignSummary.from_json(d["fea"]) for n, d in designs.items()}
    if len({s.peak_contact_source for s in summaries.values()}) < 2:
        return
    for name, d in designs.items():
        f = summaries[name]
        if f.peak_contact_source == "submodel":
            # patched as JSON, keys in today's order: an older record keeps the keys it has
            d["fea"] = {**d["fea"], DESIGN.peak_contact_pressure_mpa: f.global_peak_contact_pressure_mpa,
                        DESIGN.submodel_peak_contact_pressure_mpa: f.peak_contact_pressure_mpa,
                        DESIGN.peak_contact_source: "global", DESIGN.peak_contact_pressure_error_percent: None,
                        DESIGN.peak_contact_pressure_band_error_percent: None}
    say("warning: not every design's headline peak was resolved by its submodels: the comparison uses "
        "the global models' peaks (not converged)")


SECTOR_HALF_MAX_DEG = 15.0  # the widest sector whose teeth stay large enough to read
SECTOR_MARGIN_DEG = 2.0     # beyond the outermost loaded points (about a pitch of the paper's gear)


def meshing_zone_deg(*designs) -> tuple[float, float]:
    """Centre and half-width (deg from the major axis, +y) of the sector the pictures show: the
    loaded zone of the +y half of the gear (the other half repeats it), from 2 % to 98 % of the
    contact pressure by angle plus a margin (each design weighted alike), reaching to the major
    axis when that fits in the widest sector; a zone wider than that is shown about its
    pressure-weighted centre. ``designs``: :class:`postprocess.design_result.DesignResult` objects."""
    import numpy as np

    a, w = [], []
    for d in designs:
        half = d.y_mm > 0
        if half.any() and d.pressure_mpa[half].sum() > 0:
            a.append(d.angle_deg[half])
            w.append(d.pressure_mpa[half] / d.pressure_mpa[half].sum())
    if not a:
        return 0.0, SECTOR_HALF_MAX_DEG
    a, w = np.concatenate(a), np.concatenate(w)
    order = np.argsort(a)
    c = np.cumsum(w[order]) / np.sum(w)
    lo = float(a[order][np.searchsorted(c, 0.02)]) - SECTOR_MARGIN_DEG
    hi = float(a[order][min(np.searchsorted(c, 0.98), len(c) - 1)]) + SECTOR_MARGIN_DEG
    if max(hi, 0.0) - min(lo, 0.0) <= 2 * SECTOR_HALF_MAX_DEG:
        lo, hi = min(lo, 0.0), max(hi, 0.0)
    if hi - lo > 2 * SECTOR_HALF_MAX_DEG:
        return float(np.average(a, weights=w)), SECTOR_HALF_MAX_DEG
    return 0.5 * (lo + hi), 0.5 * (hi - lo)


# the torque's deformation (a few um at the teeth) magnified on the true mounted shape: enough to
# see the rim wind up and the loaded flanks close, little enough to keep the teeth in mesh
RENDER_EXAGGERATION = 20.0


def _renders(out: Path, names: list[str], data: dict, tmp: Path, say) -> dict:
    """Sector renders of every design on one view and one colour scale (the sector of their
    loaded zones; ``data``: the DesignResult per name); a design whose picture cannot be made
    gets (None, reason)."""
    from postprocess import render

    centre, half = meshing_zone_deg(*(data[n] for n in names))
    vtus = [out / n / "result.vtu" for n in names]
    images = {}
    try:
        vm, pr = render.sector_ranges(vtus, centre_deg=centre, half_width_deg=half)
    except RuntimeError as e:
        return {f"render_{n}": (None, str(e)) for n in names}
    for n, v in zip(names, vtus):
        say(f"{n}: rendering the sector {centre - half:.0f} to {centre + half:.0f} deg")
        try:
            images[f"render_{n}"] = render.render_sector(v, tmp / f"sector_{n}.png", centre_deg=centre,
                                                         half_width_deg=half, clim=vm, pressure_clim=pr,
                                                         exaggeration=RENDER_EXAGGERATION)
        except RuntimeError as e:
            images[f"render_{n}"] = (None, str(e))
    return images


def _notes(designs: dict) -> list[str]:
    """Caveats a reader of the comparison needs, drawn from the results themselves."""
    from postprocess import compare

    notes = []
    for name, d in designs.items():
        f = DesignSummary.from_json(d["fea"])
        if f.peak_contact_source == "submodel":
            sm = f.submodel_settings or {}
            notes.append(f"{name}: the peak ({f.peak_contact_pressure_mpa:.1f} MPa, global model "
                         f"{f.global_peak_contact_pressure_mpa:.1f}) comes from submodels of the "
                         f"{len(f.submodels)} bands within {100 * sm.get('fraction', 0.0):g} % of the peak: "
                         f"{sm.get('band_size_um', 0.0):g} um elements over the band, "
                         "the cut driven by the global field and moved until the band carries the global band force; "
                         "its error adds the band's mesh and cut errors and the global drive's (docs/fea.md, Submodels).")
        elif (compare.peak_region(d) or "").startswith(compare.TIP_ROUND):
            notes.append(f"{name}: the peak ({f.peak_contact_pressure_mpa:.1f} MPa) sits on the FS tip round: "
                         "a smooth contact, but of a few-um radius, whose band no preset resolves; the band "
                         "straddles the round's junction with the addendum, where the curvature jumps, so it has "
                         "no Hertz figure. It is not a converged figure (docs/results.md).")
        if f.edge_contact_teeth:
            notes.append(f"{name}: FS teeth {f.edge_contact_teeth} bear on a corner of the tooth (a sharp tip or "
                         f"root edge; [profile] fs_tip_radius_um rounds it): the pressure there is singular and "
                         f"grows with mesh refinement. Away from these edges the peak is "
                         f"{f.peak_flank_pressure_mpa:.1f} MPa (headline {f.peak_contact_pressure_mpa:.1f} MPa).")
        resolved = f.peak_contact_source == "submodel"
        other = "the global model's other pressures (flank peaks, the torque sweep)" if resolved else "contact pressures"
        if f.preset == "quick":
            notes.append(f"{name}: quick preset (30 um flank elements): {other} are not mesh-converged "
                         "(up to 2x off, docs/studies/mesh_convergence.md); "
                         "the paper preset's 4 um are not converged either (19 % low at the gap tolerance, docs/fea.md "
                         "'What the peak needs'); the bands' Hertz peak (hertz_peak_mpa) does not need the resolution.")
        elif f.preset == "paper":
            notes.append(f"{name}: paper preset (4 um flank elements, 2-3 across the 10 um bands): on the mesh study's "
                         "sector the peak at this gap tolerance (0.05 um) is 19 % below the converged one, which "
                         "equals its band's Hertz peak (docs/fea.md, 'What the peak needs'); the bands' Hertz peak "
                         f"here is {f.hertz_peak_mpa:.1f} MPa." if f.hertz_peak_mpa else
                         f"{name}: paper preset: see docs/fea.md, 'What the peak needs', for the peak's resolution.")
    notes.append("The torque, face width, rim thickness, clearance and friction are not in the paper (case-file "
                 "inputs with their sources in cases/paper.toml); absolute pressures depend on them, the "
                 "comparison of the designs less so.")
    return notes
