"""The ``swg`` command line.

Every subcommand reads a case file, prints progress on stderr, writes results into a temporary
folder and moves them into place only when everything succeeded, so a failed run never damages
earlier results. Bad input ends with one line ``swg: error: FIELD: what to do`` and exit 2.
``swg study`` is :mod:`cases.cli_study`'s; the exit statuses and progress lines are
:mod:`cases.console`'s.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

from cases import resources
from cases.case import CaseError, load_case
from cases.cli_study import add_study_command
from cases.console import EXIT_INPUT, EXIT_MODEL, progress
from cases.paths import check_out, clean_stale
from cases.run import design_mesh, run_case, solve_design, write_synthesis
from cases.stages import summary as synth_summary, synthesize_case, warnings as synth_warnings
from common.errors import InputError
from common.files import publish, staging
from fea.gear.gear_model import ModelError
from postprocess.summary import DESIGN, DesignSummary
from synthesis.designs import DESIGNS
from synthesis.pipeline import synthesize

# names of fea.verification.verify.PROBLEMS (listed here so `swg synth` does not import the FE stage)
VERIFY_PROBLEMS = ("lame", "patch", "friction", "hertz", "roller", "torsion", "mounting", "submodel")


def _load(args: argparse.Namespace):
    """The ``--out`` folder and the case, both checked before any work; then the staging folders
    that killed runs left in ``--out`` are removed. Returns (out, case)."""
    out = check_out(args.out)
    case = load_case(args.case)
    if args.design:
        if len(set(args.design)) != len(args.design):
            raise CaseError("--design", f"names a design twice ({', '.join(args.design)}); give each once")
        case.synthesis.designs = tuple(args.design)
    if getattr(args, "submodels", False):
        case = case.with_submodels()
    if out is not None:
        clean_stale(out)
    return out, case


def _synthesize(inp, say):
    """The synthesis (cases.stages), its warnings on stderr whether quiet or not."""
    result = synthesize_case(inp, progress=say, synth=synthesize)
    for w in synth_warnings(result):
        print(f"swg: warning: {w}", file=sys.stderr, flush=True)
    return result


def cmd_synth(args: argparse.Namespace) -> int:
    out, case = _load(args)
    inp = case.synthesis
    say = progress(args.quiet)
    result = _synthesize(inp, say)
    summary = synth_summary(result)
    if out is not None:
        write_synthesis(result, out, case.key("synth") if not args.design else None, say)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        _print_synth_table(summary)
    return 0


def _meshable_designs(args: argparse.Namespace):
    """What every command that meshes starts with: the case, its mesh preset checked, the
    designs synthesized and their outlines checked. Returns (out, case, settings, result, say)."""
    from meshing.pipeline import check_profile, check_settings

    out, case = _load(args)
    settings = case.mesh_preset(args.preset)
    inp = case.synthesis
    check_settings(settings, inp.gear, f"mesh.{args.preset}")
    resources.check_mesh(settings, inp.gear, f"mesh.{args.preset}")
    if args.command in ("solve", "run"):
        resources.check_solve(settings, inp.gear, f"mesh.{args.preset}")
    say = progress(args.quiet)
    result = _synthesize(inp, say)
    for design in result.designs.values():
        check_profile(design)
    return out, case, settings, result, say


def cmd_mesh(args: argparse.Namespace) -> int:
    from meshing.pipeline import mesh_design, write_outputs

    out, case, settings, result, say = _meshable_designs(args)
    import gmsh

    gmsh.initialize(["-noenv"], readConfigFiles=False)
    summary = {}
    try:
        with staging(out, "mesh") as tmp:
            gmsh.option.setNumber("General.Terminal", 0)
            for name, design in result.designs.items():
                res = mesh_design(gmsh, design, result.analyses[name], settings, args.preset, progress=say)
                say(f"{name}: {res.summary['elements']} elements, {res.summary['nodes']} nodes, "
                    f"max flank deviation {res.summary['max_flank_deviation_um']:.2g} um, writing files")
                write_outputs(gmsh, res, tmp / name)
                (tmp / name / "mesh.json").write_text(json.dumps(res.summary, indent=2) + "\n")
                (tmp / name / "mesh.key").write_text(case.key("mesh", args.preset) + "\n")
                summary[name] = res.summary
                gmsh.model.remove()
            publish(tmp, out)
    finally:
        gmsh.finalize()
    if args.json:
        print(json.dumps({"designs": summary}, indent=2))
    else:
        keys = ("nodes", "elements", "element_type", "flank_element_um", "max_flank_deviation_um", "min_quality", "seconds")
        names = list(summary)
        print(f"{'':<24}" + "".join(f"  {n:>22}" for n in names))
        for k in keys:
            print(f"{k:<24}" + "".join(f"  {str(summary[n][k]):>22}" for n in names))
    return 0


def cmd_solve(args: argparse.Namespace) -> int:
    out, case, _, result, say = _meshable_designs(args)
    summary = {}
    for name, design in result.designs.items():
        try:
            summary[name] = solve_design(case, name, design, result.analyses[name], args.preset, out, say)
        except ModelError as e:
            msg = str(e)
            raise ModelError(msg if msg.startswith(f"{name}: ") else f"{name}: {msg}") from None
    if args.json:
        print(json.dumps({"designs": {n: s.to_json() for n, s in summary.items()}}, indent=2))
    else:
        _print_fea_table(summary)
    return 0


# the rows of the FE table ``swg solve`` and ``swg run`` print
_FEA_TABLE = (DESIGN.peak_contact_pressure_mpa, DESIGN.peak_flank_pressure_mpa, DESIGN.hertz_peak_mpa,
              DESIGN.teeth_in_contact, DESIGN.two_band_teeth, DESIGN.max_von_mises_mpa, DESIGN.reaction_torque_nm,
              DESIGN.wave_generator_torque_nm, DESIGN.max_penetration_um, DESIGN.newton_iterations, DESIGN.dofs,
              DESIGN.seconds)


def _print_fea_table(summary: dict[str, DesignSummary]) -> None:
    names = list(summary)
    print(f"{'':<28}" + "".join(f"  {n:>14}" for n in names))
    for k in _FEA_TABLE:
        print(f"{k:<28}" + "".join(f"  {str(getattr(summary[n], k)):>14}" for n in names))


def cmd_run(args: argparse.Namespace) -> int:
    out, case = _load(args)
    settings = case.mesh_preset(args.preset)  # an unknown preset fails before any work
    resources.check_mesh(settings, case.synthesis.gear, f"mesh.{args.preset}")
    need = resources.check_solve(settings, case.synthesis.gear, f"mesh.{args.preset}")
    resources.check_jobs(args.jobs, need, len(case.synthesis.designs))
    say = progress(args.quiet)
    run = run_case(case, args.preset, out, say, case_path=Path(args.case), jobs=args.jobs, quiet=args.quiet,
                   submodels=args.submodels)
    say(f"report: {out / 'report.html'}")
    if args.json:
        print(json.dumps(run, indent=2))
    else:
        _print_fea_table({n: DesignSummary.from_json(d["fea"]) for n, d in run["designs"].items()})
        if "stress_reduction_percent" in run:
            print(f"peak contact pressure reduction, conjugate against traditional: "
                  f"{run['stress_reduction_percent']:.2f} % (paper {case.paper.get('stress_reduction_percent', '-')} %)")
        print(f"report: {out / 'report.html'}")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """The gear model as a CalculiX/Abaqus deck (fea/calculix/gear_deck.py): DIR/<design>/gear.inp."""
    from fea.calculix.gear_deck import gear_deck
    from fea.calculix.inp import write_inp

    out, case, _, result, say = _meshable_designs(args)
    inp = case.synthesis
    fea = case.fea_preset(args.preset)
    if fea.flexspline != fea.circular_spline:
        raise CaseError("fea.circular_spline", "the deck writer takes one material for both bodies; "
                                               "export with equal [fea.flexspline] and [fea.circular_spline]")
    thickness = fea.face_width_mm if fea.plane == "stress" else 1.0
    written = {}
    for name, design in result.designs.items():
        with staging(out, name) as tmp:
            data = design_mesh(case, name, design, result.analyses[name], args.preset, out, tmp, say)
            # ccx forces are totals over the section thickness: in plane stress that is the whole
            # torque; in plane strain (1 mm) the torque per mm of face width
            torque = fea.torque_nm * 1e3 / (1.0 if fea.plane == "stress" else fea.face_width_mm)
            spec = gear_deck(data, inp.gear, torque=torque, material=fea.flexspline, plane=fea.plane,
                             thickness=thickness, penalty_flank=fea.flank_penalty,
                             penalty_wg=fea.wave_generator_penalty, friction=fea.friction or None)
            say(f"{name}: writing gear.inp ({len(spec.nodes)} nodes, {len(spec.triangles)} elements)")
            write_inp(tmp / "gear.inp", spec)
            publish(tmp, out / name)
            written[name] = str(out / name / "gear.inp")
    if args.json:
        print(json.dumps({"decks": written}, indent=2))
    else:
        for name, path in written.items():
            print(f"{name}: {path}  (run: ccx -i {Path(path).with_suffix('')})")
    return 0


def cmd_verify(args: argparse.Namespace) -> int:
    from fea.verification.verify import PROBLEMS

    names = list(PROBLEMS) if args.problem == "all" else [args.problem]
    say = progress(args.quiet)
    checks = []
    for name in names:
        say(f"verification problem: {name}")
        checks += PROBLEMS[name](**({"progress": say} if name == "mounting" else {}))
    ok = all(c.passed for c in checks)
    if args.json:
        print(json.dumps({"checks": [c.to_json() for c in checks], "passed": ok}, indent=2))
    else:
        width = max(len(c.quantity) for c in checks)
        for c in checks:
            print(f"{c.problem:<7} {c.quantity:<{width}} {c.computed:12.4f} {c.closed_form:12.4f} "
                  f"{c.error_percent:+8.3f} %  (tol {c.tolerance_percent} %)  {'ok' if c.passed else 'FAILED'}")
    return 0 if ok else 1


def _print_synth_table(summary: dict) -> None:
    def ivs(v):
        return ", ".join(f"{a:.3f}-{b:.3f}" for a, b in v) or "none"

    rows = [
        ("meshing intervals (deg)", lambda d: ivs(d["meshing_intervals_deg"])),
        ("  primary: addendum on addendum", lambda d: ivs(d["intervals_by_pairing_deg"]["primary"])),
        ("  secondary: convex on concave", lambda d: ivs(d["secondary_intervals_deg"])),
        ("  edge-conjugate action, CS", lambda d: ivs([d["conjugate_action_phi1_deg"]["cs_dedendum"]])
         if "conjugate_action_phi1_deg" in d else "-"),
        ("active angle (deg)", lambda d: f"{d['active_angle_deg']:.3f}"),
        ("teeth in mesh, 90 deg sector", lambda d: str(d["teeth_in_mesh_sector"])),
        ("teeth in mesh, full circle", lambda d: str(d["teeth_in_mesh_full"])),
        ("double-point phi1 (deg)", lambda d: ivs(d["double_point_phi1_deg"])),
        ("re-entry flank regions", lambda d: str(d["reentry_count"])),
        ("min clearance (um)", lambda d: f"{d['min_clearance_um']:.4f}"),
    ]
    names = list(summary["designs"])
    w = max(len(r[0]) for r in rows)
    print(" " * w + "".join(f"  {n:>28}" for n in names))
    for label, f in rows:
        print(f"{label:<{w}}" + "".join(f"  {f(summary['designs'][n]):>28}" for n in names))


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line, like every other bad input (``--help`` still shows usage)."""

    def error(self, message: str):
        self.exit(EXIT_INPUT, f"swg: error: {_printable(message)} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="swg", description="Strain wave gear S-profile synthesis and contact analysis.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    def command(name, func, help_, description, json_help, case=True, design=True, out=None,
                case_meta=("CASE", "TOML case file, e.g. cases/paper.toml")):
        """A subcommand; ``out`` (help text) adds the required --out DIR and the --preset option."""
        sp = sub.add_parser(name, help=help_, description=description)
        if out is not None:
            sp.add_argument("--out", metavar="DIR", required=True, help=out)
            sp.add_argument("--preset", default="quick", help="mesh preset of the case: quick (default), paper or fine (the paper mesh with 2 um bands)")
        if case:
            sp.add_argument("case", metavar=case_meta[0], help=case_meta[1])
        sp.add_argument("--json", action="store_true", help=json_help)
        if design:
            sp.add_argument("--design", action="append", choices=DESIGNS, help="only this design (repeatable)")
        sp.add_argument("--quiet", action="store_true", help="no progress messages on stderr")
        sp.add_argument("--debug", action="store_true", help="show the traceback of an unexpected error")
        sp.set_defaults(func=func)
        return sp

    s = command("synth", cmd_synth, "synthesize both designs and run the planar meshing analysis",
                "Build the traditional and edge-conjugate S-profiles of a case and analyse their meshing with "
                "rigid teeth (intervals, double-point and re-entry meshing, teeth in mesh).",
                "print the results as one JSON object on stdout")
    s.add_argument("--out", metavar="DIR", help="write profiles (CSV, DXF), plots and synthesis.json to DIR")
    command("mesh", cmd_mesh, "mesh the flexspline and circular spline rings with gmsh",
                "Synthesize the designs, then mesh both 360 deg rings (second-order triangles, exact flank "
                "curves, tagged flanks) and write mesh.msh, mesh.vtu, mesh.npz and a picture per design.",
                "print the mesh figures as one JSON object on stdout", out="write DIR/<design>/mesh.* here")
    command("solve", cmd_solve, "mesh, mount and load the 360 deg gear model (FE contact)",
                 "Mesh each design (or reuse DIR/<design>/mesh.npz when its inputs are unchanged), mount the "
                 "flexspline on the rigid wave generator, apply the case torque and write result.vtu, contact.csv "
                 "and summary.json per design. Exit status 3 when the model cannot be solved as set up.",
                 "print the FE figures as one JSON object on stdout", out="write DIR/<design>/ here")
    command("run", cmd_run, "the whole comparison: synthesis, mesh, FE solve of every design, report",
                "Run every stage for every design of the case, reusing the stages whose inputs did not change "
                "(a rerun after an interruption picks up where it stopped), then write DIR/report.html: the "
                "comparison with the paper, contact-pattern maps, pressure along the flanks, load shares, sector "
                "renders and the torque sweep. Exit status 3 when the FE model cannot be solved as set up.",
                "print designs, stress reduction and the paper comparison as one JSON object on stdout",
                out="write DIR/report.html and DIR/<design>/ here")
    for name in ("solve", "run"):
        sub.choices[name].add_argument("--submodels", action="store_true",
                                       help="resolve every loaded band by a local submodel (fea.gear.submodel); the "
                                            "headline peak then comes from them (or set fea.submodels in the case)")
    sub.choices["run"].add_argument("--jobs", type=int, default=1, metavar="N",
                                    help="solve N designs at once, one process each (quick preset: 2 on two cores, "
                                         "about 3 GB each; the paper preset needs 6.2 GB per design)")
    add_study_command(command)
    ex = command("export", cmd_export, "write the gear model as a CalculiX/Abaqus input deck",
                 "Mesh each design (or reuse DIR/<design>/mesh.npz) and write DIR/<design>/gear.inp: both rings, "
                 "the wave generator as a driven ring of elements, all flank contact pairs with the case's penalty "
                 "and friction, mounting then torque (docs/calculix.md).", "print the deck paths as JSON",
                 out="write DIR/<design>/gear.inp here")
    ex.add_argument("--format", choices=["inp"], default="inp", help="deck format (inp: CalculiX/Abaqus)")
    v = command("verify", cmd_verify, "run the FE solver on problems with closed-form answers",
                "Lame thick ring, contact patch test, Hertz line contact, the NAFEMS-style roller and the "
                "mounting of a plain ring on the rigid wave generator: computed value, closed form, error in "
                "per cent and the tolerance. Exit status 1 if any check fails.",
                "print the checks as one JSON object on stdout", case=False, design=False)
    v.add_argument("problem", nargs="?", default="all", choices=["all", *VERIFY_PROBLEMS])
    return p


def _printable(text: str) -> str:
    """``text`` on one line: control characters (an argument with a newline) escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def _one_line(e: BaseException) -> str:
    return _printable(" ".join(str(e).split()))


def main(argv: list[str] | None = None) -> int:
    """``swg ARGV``: exit 0, 2 for bad input (one line naming the field), 3 for a model that
    cannot be solved, 1 for anything unforeseen (one line; ``--debug`` shows the traceback)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    debug = getattr(args, "debug", False)
    with warnings.catch_warnings():
        if not debug:  # numpy's overflow notes: the checks on the results say what went wrong
            warnings.simplefilter("ignore", RuntimeWarning)
        try:
            return args.func(args)
        except InputError as e:
            print(f"swg: error: {_one_line(e)}", file=sys.stderr)
            return EXIT_INPUT
        except ModelError as e:
            print(f"swg: error: {_one_line(e)}", file=sys.stderr)
            return EXIT_MODEL
        except KeyboardInterrupt:
            print("swg: interrupted", file=sys.stderr)
            return 130
        except OSError as e:
            if debug:
                raise
            print(f"swg: error: {_one_line(e)}", file=sys.stderr)
            return 1
        except Exception as e:  # noqa: BLE001 (the one place every unforeseen error ends)
            if debug:
                raise
            print(f"swg: error: unexpected {type(e).__name__}: {_one_line(e)[:300]} "
                  f"(rerun with --debug for the traceback)", file=sys.stderr)
            return 1


if __name__ == "__main__":
    sys.exit(main())
