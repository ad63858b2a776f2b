"""Fill and factorisation of the loaded Newton matrix against the contact's reservation reach.

Builds the gear model of one design from a mesh, mounts the FS, turns FS-CS contact on at the
mounted state and reserves the flank couplings at each reach (``ContactPair.pattern_reach_mm``),
then times PARDISO's analysis, LU factorisation (best of two) and substitution of the loaded tangent, with
PARDISO's own memory report and the entries of its factors. ``--iparm K=V`` sets PARDISO
parameters on top of swg's (numbered from 1, as pypardiso and MKL's Fortran documentation do;
e.g. ``2=2`` for the serial METIS ordering, ``2=0`` for minimum degree), ``--symmetric`` times
the symmetric-indefinite factorisation of the symmetrised tangent instead (docs/fea.md, PARDISO's
settings). This is also the time of one factorisation of the stiffness to set
against a whole solve. Run: `.venv/bin/python benchmarks/bench_reach.py MESH.npz [--reach 10 20 30]`
(MESH.npz from `swg mesh` or a run's <design>/mesh.npz; the paper preset needs about 5 GB);
figures quoted in docs/studies/pardiso_settings.md, docs/studies/reserved_couplings.md and
docs/studies/amd_machine.md.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.sparse import triu

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.machine import describe  # noqa: E402
from cases.case import load_case  # noqa: E402
from fea.core import linsolve  # noqa: E402
from fea.core.system import SystemMatrix  # noqa: E402
from fea.gear.gear_model import GearModel  # noqa: E402
from meshing.io import MeshData, to_skfem  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("mesh")
    ap.add_argument("--case", default=str(ROOT / "cases" / "paper.toml"))
    ap.add_argument("--reach", type=float, nargs="+", default=[10.0, 20.0, 30.0], help="um")
    ap.add_argument("--iparm", nargs="*", default=[], metavar="K=V", help="PARDISO iparm(K) = V (1-based)")
    ap.add_argument("--symmetric", action="store_true", help="the symmetrised tangent, mtype -2")
    args = ap.parse_args()
    print(json.dumps({"machine": describe()}), flush=True)
    try:
        iparm = [tuple(int(x) for x in kv.split("=")) for kv in args.iparm]
    except ValueError:
        sys.exit("bench_reach: --iparm takes K=V pairs of integers, e.g. --iparm 2=0")
    if linsolve.backend() != "pardiso" or not linsolve.phased():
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
        M = A
        if args.symmetric:
            A = ((A + A.T) * 0.5).tocsr()
            M = triu(A, format="csr")
        h = linsolve._Pardiso(-2 if args.symmetric else 11)
        for k, v in iparm:
            h.handle.set_iparm(k, v)
        h.handle.iparm[17] = -1  # report the factors' entries
        h.handle._check_A(M)
        rhs = h.handle._check_b(M, b)
        times = {}
        # the factorisation twice: the first after an analysis also allocates (best of the two)
        for phase, name in ((11, "analysis"), (22, "factorisation"), (22, "factorisation"), (33, "substitution")):
            t = time.perf_counter()
            x = h._phase(phase, M, rhs)
            times[name] = round(min(time.perf_counter() - t, times.get(name, np.inf)), 2)
        ip = h.handle.iparm
        print(json.dumps({"reach_um": reach, "reserved_entries": int(P.nnz), "matrix_entries": int(A.nnz),
                          "reserve_s": round(t_reserve, 2), **{f"{k}_s": v for k, v in times.items()},
                          "pardiso_peak_mb": round(max(ip[14], ip[15] + ip[16]) / 1024),
                          "factor_entries_m": round(ip[17] / 1e6, 2), "iparm": args.iparm,
                          "residual": float(linsolve._residual(A, x, b))}), flush=True)
        h.handle.free_memory(everything=True)


if __name__ == "__main__":
    main()
