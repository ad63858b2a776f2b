"""Mesh convergence of the peak contact pressure on a sector of the gear model.

The full 360 deg model costs minutes per solve at the quick preset and about an hour at 4 um
flank elements, so the flank size is first fixed on the reduced model of the CalculiX
cross-check (fea/calculix/reduced.py): five FS teeth (about tooth -11, phi1 near -25 deg, where both
designs mesh on their primary flanks) in their mounted (rigid-tooth) position and the CS teeth beside them, cut out of the gear mesh of each flank size, the FS rim
turned by ``theta``, CS rim held, plane strain, frictionless, penalty 1e7 MPa/mm with
augmented-Lagrangian updates until the penetration is below 0.02 um.

Per flank size: sector dofs, peak facet-averaged and Gauss-point pressure, torque, and a
Richardson extrapolation over the three finest sizes. Run:
`.venv/bin/python benchmarks/convergence_sector.py [--design traditional] [--sizes 30 15 7.5 3.75]`
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from postprocess.convergence import write_sequence  # noqa: E402
from cases.case import load_case  # noqa: E402
from fea.calculix.reduced import Reduced, build, solve_swg  # noqa: E402
from meshing.pipeline import mesh_alone  # noqa: E402
from synthesis.pipeline import synthesize  # noqa: E402


# Cached: the studies that run in one process (tests/test_benchmarks.py) synthesize and mesh a
# design once; callers only read what these return.
@functools.cache
def synthesized(case_path: str, design: str):
    """(case, synthesis result) of one design of the case file."""
    case = load_case(case_path)
    inp = case.synthesis
    inp.designs = (design,)
    return case, synthesize(inp)


def sector(case, res, design: str, preset: str, h: float, centre: int = -11):
    """The reduced sector model (fea.calculix.reduced) cut out of the gear mesh at engaging-flank size
    ``h`` (um): every other input of ``preset``, the refine depth at least 2 h."""
    base = case.mesh_preset(preset)
    settings = replace(base, flank_size_um=h, far_flank_size_um=max(base.far_flank_size_um, h),
                       refine_depth_um=max(base.refine_depth_um, 2 * h))
    mres = mesh_alone(res.designs[design], res.analyses[design], settings, preset)
    return build(mres.data, case.synthesis.gear, centre=centre)


@functools.cache
def case_sector(case_path: str, design: str, preset: str, h: float, centre: int = -11) -> Reduced:
    """:func:`sector` of one design of the case file (flank size ``h`` um, FS tooth ``centre``
    at its middle)."""
    case, res = synthesized(case_path, design)
    return sector(case, res, design, preset, h, centre)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--case", default=str(ROOT / "cases" / "paper.toml"))
    ap.add_argument("--design", default="traditional")
    ap.add_argument("--preset", default="quick")
    ap.add_argument("--sizes", type=float, nargs="+", default=[30.0, 15.0, 7.5, 3.75])
    ap.add_argument("--theta-urad", type=float, default=50.0)
    ap.add_argument("--centre-tooth", type=int, default=-11,
                    help="FS tooth at the sector's centre (-11: phi1 about -25 deg, inside both designs' primary "
                         "interval on the side a positive rim rotation loads)")
    ap.add_argument("--eps", type=float, default=1e7)
    ap.add_argument("--penetration-um", type=float, default=0.02)
    ap.add_argument("--out", default=str(ROOT / "out" / "convergence_sector.json"))
    args = ap.parse_args()
    case, res = synthesized(args.case, args.design)
    rows = []
    for h in args.sizes:
        t0 = time.perf_counter()
        red = sector(case, res, args.design, args.preset, h, args.centre_tooth)
        t1 = time.perf_counter()
        r = solve_swg(red, args.theta_urad * 1e-6, args.eps, penetration_tol_mm=args.penetration_um * 1e-3)
        row = {"flank_size_um": h, "sector_nodes": int(len(red.data.points)),
               "peak_facet_mpa": round(r["peak_facet"], 3), "peak_gauss_mpa": round(r["peak_gauss"], 3),
               "torque_n_mm_per_mm": round(r["torque"], 3), "active_facets": r["active_facets"],
               "penetration_um": round(r["penetration"] * 1e3, 5), "newton": r["newton"],
               "mesh_seconds": round(t1 - t0, 1), "solve_seconds": round(time.perf_counter() - t1, 1)}
        print(json.dumps(row), flush=True)
        rows.append(row)
    write_sequence({"design": args.design, "theta_urad": args.theta_urad}, rows,
                   {"richardson_facet": "peak_facet_mpa", "richardson_gauss": "peak_gauss_mpa",
                    "richardson_torque": "torque_n_mm_per_mm"}, args.out)


if __name__ == "__main__":
    main()
