"""Does the load path enter the band peaks? Multipliers carried between load levels or not.

The gear model applies its torque level by level (``[fea] torque_levels``). This study takes the
sector of the mesh study (fea/calculix/reduced.py: five FS teeth and the CS teeth beside them, FS rim
turned, plane strain, frictionless, node rows) and turns the rim to ``theta`` either in one step
or over levels (theta / 4, theta / 2, theta and theta / 2, theta), starting each level's
multipliers

* from zero (what GearModel does),
* from the last level's multipliers scaled by the ratio of the rotations (the former rule), or
* from the last level's multipliers unscaled,

and reports per final state the largest band's FE peak against its Hertz figure
(benchmarks/study_tolerance.band_hertz), Newton steps and multiplier updates.

Run: `.venv/bin/python benchmarks/study_load_path.py [--size 1.875] [--penalty 1e7] [--tol-um 0.005]`
(`--paths 0 1` for some of the paths; the demonstration gear: `--case cases/small.toml
--centre-tooth -6`, as in study_tolerance.py); figures quoted in docs/studies/fine_preset.md ("It was
the load path", "The load path on the sector, and the rule since").
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from convergence_sector import case_sector  # noqa: E402
from study_tolerance import band_hertz  # noqa: E402

from fea.calculix.reduced import sector_system  # noqa: E402
from fea.core.contact_pair import ContactPair  # noqa: E402
from fea.core.facets import FacetSet  # noqa: E402
from fea.core.solver import solve_contact  # noqa: E402

PATHS = [("one step", (1.0,), "zero"), ("levels, from zero", (0.5, 1.0), "zero"),
         ("levels, from zero", (0.25, 0.5, 1.0), "zero"), ("levels, scaled", (0.5, 1.0), "scaled"),
         ("levels, scaled", (0.25, 0.5, 1.0), "scaled"), ("levels, unscaled", (0.5, 1.0), "unscaled")]


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default=str(ROOT / "cases" / "paper.toml"))
    ap.add_argument("--design", default="traditional")
    ap.add_argument("--size", type=float, default=1.875, help="flank element size (um)")
    ap.add_argument("--theta-urad", type=float, default=50.0)
    ap.add_argument("--centre-tooth", type=int, default=-11,
                    help="FS tooth at the sector's centre (-11: the paper case's, see convergence_sector.py)")
    ap.add_argument("--penalty", type=float, default=1e7, help="MPa/mm")
    ap.add_argument("--tol-um", type=float, default=0.005, help="gap tolerance (um)")
    ap.add_argument("--plain", action="store_true", help="plain multiplier updates (default: extrapolated)")
    ap.add_argument("--paths", type=int, nargs="+", choices=range(len(PATHS)), default=list(range(len(PATHS))),
                    metavar="I", help="which load paths, by index: " + "; ".join(
                        f"{i} {name} {levels}" for i, (name, levels, _) in enumerate(PATHS)) + " (default: all)")
    ap.add_argument("--out", default=str(ROOT / "out" / "study_load_path.json"))
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    red = case_sector(args.case, args.design, "quick", args.size, args.centre_tooth)
    sy = sector_system(red)
    m, basis = sy.mesh, sy.basis
    rows = []
    for name, levels, start in (PATHS[i] for i in args.paths):
        pair = ContactPair(FacetSet.of(basis, sy.facets(red.slave)), FacetSet.of(basis, sy.facets(red.master)),
                           args.penalty, search_mm=0.03, weighting="node")
        u, newton, al, t0 = np.zeros(basis.N), 0, 0, time.perf_counter()
        for k, f in enumerate(levels):
            if k:
                pair.update_multipliers(u)
                pair.lam = {"zero": 0.0 * pair.lam, "scaled": pair.lam * f / levels[k - 1], "unscaled": pair.lam}[start]
            held = np.r_[sy.rim_x, sy.rim_y]  # the rim turns to the level; the rest starts where it was
            u[held] = sy.turned(f * args.theta_urad * 1e-6)[held]
            u, rep = solve_contact(sy.K, np.zeros(basis.N), sy.fixed, u, [pair], tol=1e-7, max_iter=60,
                                   penetration_tol_mm=args.tol_um * 1e-3, max_al=80, extrapolate=not args.plain)
            newton, al = newton + rep.newton_iterations, al + rep.al_updates
        _, _, st = pair.assemble(u, basis.N)
        h = band_hertz(red, {"state": st, "pair": pair, "mesh": m})
        row = {"path": name, "levels": list(levels), "fe_peak_mpa": h["fe_peak_of_that_band_mpa"],
               "hertz_peak_mpa": h["hertz_peak_mpa"], "band": h["hertz_band"],
               "fe_over_hertz": round(h["fe_peak_of_that_band_mpa"] / h["hertz_peak_mpa"], 4),
               "newton": newton, "al_updates": al, "seconds": round(time.perf_counter() - t0, 1)}
        print(json.dumps(row), flush=True)
        rows.append(row)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps({"design": args.design, "flank_size_um": args.size, "penalty_mpa_per_mm": args.penalty,
                                          "tolerance_um": args.tol_um, "theta_urad": args.theta_urad, "rows": rows},
                                         indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
