"""`swg solve` per preset and design: wall time, peak memory, dofs, Newton iterations.

Each solve runs in a process of its own (its peak resident memory is that process's, from
os.wait4), reusing BENCH_OUT/<preset>/<design>/mesh.npz when present so the figures are the
solve's. Run: `.venv/bin/python benchmarks/bench_solve.py [--preset quick paper] [--design ...]`
(the paper preset takes about 6.2 GB per design); figures quoted in docs/studies/speed.md.
The time of one factorisation of the same model: `benchmarks/bench_linsolve.py` (quick preset),
`benchmarks/bench_reach.py` (any mesh).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.machine import describe  # noqa: E402
from postprocess.summary import DESIGN, DesignSummary  # noqa: E402


def solve(case: Path, preset: str, design: str, out: Path) -> dict:
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "cases.cli", "solve", str(case), "--preset", preset, "--design",
                          design, "--out", str(out), "--json", "--quiet"], stdout=subprocess.PIPE, cwd=ROOT)
    text = p.stdout.read()
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        return {"preset": preset, "design": design, "error": f"exit {os.waitstatus_to_exitcode(status)}"}
    s = json.loads(text)["designs"][design]
    f = DesignSummary.from_json(s)
    return {"preset": preset, "design": design, "summary": s, DESIGN.dofs: f.dofs,
            DESIGN.newton_iterations: f.newton_iterations,
            DESIGN.mounting_newton_iterations: f.mounting_newton_iterations, "solve_seconds": f.seconds,
            "wall_seconds": round(wall, 1),
            "peak_rss_gb": round(usage.ru_maxrss / 1024 ** 2, 2),  # ru_maxrss is in kB on Linux
            "torque_levels": len(f.sweep or [])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--case", default=str(ROOT / "cases" / "paper.toml"))
    ap.add_argument("--preset", nargs="+", default=["quick"])
    ap.add_argument("--design", nargs="+", default=["traditional", "conjugate"])
    ap.add_argument("--out", default=str(ROOT / "out" / "bench_solve"))
    args = ap.parse_args()
    print(json.dumps({"machine": describe()}), flush=True)
    rows = []
    for preset in args.preset:
        for design in args.design:
            rows.append(solve(Path(args.case), preset, design, Path(args.out) / preset))
            rows[-1].pop("summary", None)
            print(json.dumps(rows[-1]), flush=True)
    print(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
