"""Fill and factorisation of the loaded Newton matrix against the contact's reservation reach.

Builds the gear model of one design from a mesh, mounts the FS, turns FS-CS contact on at the
mounted state and reserves the flank couplings at each reach (``ContactPair.pattern_reach_mm``),
then times PARDISO's analysis, LU factorisation (best of two) and substitution of the loaded tangent, with
PARDISO's own memory report. This is also the time of one factorisation of the stiffness to set
against a whole solve. Run: `.venv/bin/python benchmarks/bench_reach.py MESH.npz [--reach 10 20 30]`
(MESH.npz from `swg mesh` or a run's <design>/mesh.npz; the paper preset needs about 5 GB and
5 min); figures quoted in docs/fea.md.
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

from cases.case import load_case  # noqa: E402
from fea import linsolve  # noqa: E402
from fea.gear_model import GearModel  # noqa: E402
from fea.system import SystemMatrix  # noqa: E402
from meshing.io import MeshData, to_skfem  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("mesh")
    ap.add_argument("--case", default=str(ROOT / "cases" / "paper.toml"))
    ap.add_argument("--reach", type=float, nargs="+", default=[10.0, 20.0, 30.0], help="um")
    args = ap.parse_args()
    if linsolve.BACKEND != "pardiso" or not linsolve._DIRECT:
        sys.exit("bench_reach: needs pypardiso with its phase interface")
    case = load_case(args.case)
    model = GearModel(to_skfem(MeshData.load_npz(args.mesh)), case.synthesis.gear, case.fea)
    u, _ = model.mount()
    pair = model.flank_contact
    pair.set_reference(u)
    _, bulk = model.bulk.internal_terms(u)
    contact = [p.assemble(u, model.dofs)[1] for p in model.pairs]
    b = np.where(np.isin(np.arange(model.dofs), model.cs_fixed), 0.0, 1.0)
    for reach in args.reach:
        pair.forget_reserved()
        pair.pattern_reach_mm = reach * 1e-3
        t = time.perf_counter()
        P = pair.reserve(u, model.dofs)
        t_reserve = time.perf_counter() - t
        system = SystemMatrix(model.dofs, model.cs_fixed)
        system.reserve(P)
        A = system.assemble(bulk + contact)
        h = linsolve._Pardiso(11)
        h.handle._check_A(A)
        rhs = h.handle._check_b(A, b)
        times = {}
        # the factorisation twice: the first after an analysis also allocates (best of the two)
        for phase, name in ((11, "analysis"), (22, "factorisation"), (22, "factorisation"), (33, "substitution")):
            t = time.perf_counter()
            x = h._phase(phase, A, rhs)
            times[name] = round(min(time.perf_counter() - t, times.get(name, np.inf)), 2)
        ip = h.handle.iparm
        print(json.dumps({"reach_um": reach, "reserved_entries": int(P.nnz), "matrix_entries": int(A.nnz),
                          "reserve_s": round(t_reserve, 2), **{f"{k}_s": v for k, v in times.items()},
                          "pardiso_peak_mb": round(max(ip[14], ip[15] + ip[16]) / 1024),
                          "residual": float(linsolve._residual(A, x, b))}), flush=True)
        h.handle.free_memory(everything=True)


if __name__ == "__main__":
    main()
