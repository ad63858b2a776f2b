"""Sparse direct solvers on the gear model's own Newton matrix.

Builds the quick-preset model of one design, mounts the FS, switches FS-CS contact on at the
mounted state and assembles the tangent of the loaded system (SVK FS + linear CS + generator and
flank contact, CS rim held): the matrix every Newton step of ``swg solve`` factorises. Times one
factorisation + solve with each available backend, best of ``--repeat``, and the relative
residual. Run: `.venv/bin/python benchmarks/bench_linsolve.py [--design conjugate]
[--mesh out/quick/conjugate/mesh.npz]`; figures quoted in docs/studies/linear_solvers.md.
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
from fea.gear.gear_model import GearModel  # noqa: E402
from meshing.io import MeshData, to_skfem  # noqa: E402


def _mesh(case, design: str, path: str | None) -> MeshData:
    if path:
        return MeshData.load_npz(path)
    from meshing.pipeline import mesh_alone
    from synthesis.pipeline import synthesize

    inp = case.synthesis
    inp.designs = (design,)
    res = synthesize(inp)
    return mesh_alone(res.designs[design], res.analyses[design], case.mesh_preset("quick"), "quick").data


def backends():
    """(name, solve(A, b)) for every solver that imports here."""
    from scipy.sparse import csr_matrix, triu
    from scipy.sparse.linalg import splu

    out = [("SuperLU (scipy)", lambda A, b: splu(A.tocsc()).solve(b))]
    try:
        import pypardiso

        def pardiso(mtype):
            def run(A, b):
                s = pypardiso.PyPardisoSolver(mtype=mtype)
                return s.solve(triu(A, format="csr") if mtype != 11 else csr_matrix(A), b)
            return run

        out += [("PARDISO LU (mtype 11)", pardiso(11)), ("PARDISO symmetric (mtype -2)", pardiso(-2))]
    except ImportError:
        pass
    try:
        from sksparse.cholmod import cholesky

        out.append(("CHOLMOD (scikit-sparse)", lambda A, b: cholesky(A.tocsc())(b)))
    except ImportError:
        pass
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--design", default="conjugate")
    ap.add_argument("--mesh", default=None, help="mesh.npz to reuse (else mesh the quick preset)")
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    case = load_case(ROOT / "cases" / "paper.toml")
    model = GearModel(to_skfem(_mesh(case, args.design, args.mesh)), case.synthesis.gear, case.fea)
    u, _ = model.mount()
    f, K = model.bulk.internal(u)
    Kc = sum(p.assemble(u, model.dofs)[1] for p in (model.generator_contact, model.flank_contact))
    free = np.setdiff1d(np.arange(model.dofs), model.cs_fixed)
    A = (K + Kc)[free][:, free].tocsr()
    b = np.random.default_rng(0).standard_normal(A.shape[0])
    rows = []
    for name, run in backends():
        times = []
        try:
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                x = run(A, b)
                times.append(time.perf_counter() - t0)
        except Exception as e:  # a backend that refuses this matrix is a result too
            rows.append({"solver": name, "error": f"{type(e).__name__}: {e}"})
            print(json.dumps(rows[-1]), flush=True)
            continue
        res = float(np.linalg.norm(A @ x - b) / np.linalg.norm(b))
        rows.append({"solver": name, "seconds": round(min(times), 2), "relative_residual": res})
        print(json.dumps(rows[-1]), flush=True)
    print(json.dumps({"design": args.design, "dofs": int(A.shape[0]), "nnz": int(A.nnz), "rows": rows}, indent=2))


if __name__ == "__main__":
    main()
