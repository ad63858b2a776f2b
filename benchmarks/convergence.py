"""Mesh convergence of the gear model's peak contact pressure, and what each solve costs.

Solves one design at several engaging-flank element sizes (every other mesh input from the
chosen preset), and records per size: dofs, peak contact pressure (all contact, and on the
flanks away from edge contacts), teeth in contact, Newton iterations, wall time and peak memory,
plus the time of one factorisation of the loaded tangent for comparison. A Richardson
extrapolation over the three finest sizes estimates the converged peak (order from the data).

Run: `.venv/bin/python benchmarks/convergence.py [--design traditional] [--sizes 30 15 8]
[--preset quick] [--out out/convergence.json]`.
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cases.case import load_case  # noqa: E402
from fea.core.linsolve import solve  # noqa: E402
from fea.gear.gear_model import GearModel  # noqa: E402
from fea.gear.load_path import load_torque  # noqa: E402
from meshing.io import to_skfem  # noqa: E402
from meshing.pipeline import mesh_alone  # noqa: E402
from postprocess.convergence import write_sequence  # noqa: E402
from postprocess.results import evaluate  # noqa: E402
from postprocess.summary import DESIGN  # noqa: E402
from synthesis.pipeline import synthesize  # noqa: E402

# the summary's figures every row takes as they are
FIGURES = (DESIGN.peak_contact_pressure_mpa, DESIGN.peak_flank_pressure_mpa, DESIGN.peak_facet_pressure_mpa,
           DESIGN.teeth_in_contact, DESIGN.two_band_teeth)


def factor_seconds(model: GearModel, u: np.ndarray) -> float:
    """Time of one factorisation + solve of the loaded tangent (bulk + contact)."""
    f, K = model.bulk.internal(u)
    Kc = sum(p.assemble(u, model.dofs)[1] for p in (model.generator_contact, model.flank_contact))
    free = np.setdiff1d(np.arange(model.dofs), model.cs_fixed)
    A = (K + Kc)[free][:, free]
    t0 = time.perf_counter()
    solve(A, np.ones(len(free)), symmetric=model.settings.friction == 0)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--case", default=str(ROOT / "cases" / "paper.toml"))
    ap.add_argument("--design", default="traditional")
    ap.add_argument("--preset", default="quick")
    ap.add_argument("--sizes", type=float, nargs="+", default=[30.0, 15.0, 8.0])
    ap.add_argument("--out", default=str(ROOT / "out" / "convergence.json"))
    args = ap.parse_args()
    case = load_case(args.case)
    inp = case.synthesis
    inp.designs = (args.design,)
    res = synthesize(inp)
    rows = []
    for h in args.sizes:
        base = case.mesh_preset(args.preset)
        settings = replace(base, flank_size_um=h, far_flank_size_um=max(base.far_flank_size_um, h))
        t0 = time.perf_counter()
        mres = mesh_alone(res.designs[args.design], res.analyses[args.design], settings, args.preset)
        t_mesh = time.perf_counter() - t0
        model = GearModel(to_skfem(mres.data), inp.gear, case.fea_preset(args.preset))
        print(f"flank {h} um: {model.dofs} dofs, meshed in {t_mesh:.1f} s", flush=True)
        t1 = time.perf_counter()
        u0, rep = model.mount(progress=None)
        sol = load_torque(model, u0, progress=lambda m: print(m, flush=True) if "step" in m or "closure:" in m else None)
        t_solve = time.perf_counter() - t1
        summary, _, _ = evaluate(model, sol, time.perf_counter() - t0)
        row = {"flank_size_um": h, "dofs": model.dofs, "elements": mres.summary["elements"],
               **{k: getattr(summary, k) for k in FIGURES},
               DESIGN.edge_contact_teeth: len(summary.edge_contact_teeth),
               DESIGN.max_von_mises_mpa: summary.max_von_mises_mpa,
               DESIGN.reaction_torque_nm: summary.reaction_torque_nm,
               "newton_iterations": sol.newton_iterations + rep.newton_iterations,
               "mesh_seconds": round(t_mesh, 1), "solve_seconds": round(t_solve, 1),
               "factorisation_seconds": round(factor_seconds(model, sol.u), 2),
               "peak_rss_gb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6, 2)}
        print(json.dumps(row), flush=True)
        rows.append(row)
        del model, sol, mres
    write_sequence({"design": args.design, "preset": args.preset}, rows,
                   {"richardson_peak": DESIGN.peak_contact_pressure_mpa, "richardson_flank_peak": DESIGN.peak_flank_pressure_mpa},
                   args.out)


if __name__ == "__main__":
    main()
