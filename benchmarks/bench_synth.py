"""Benchmark of `swg synth cases/paper.toml --json`: wall time of the whole command and its stages.

Run: `make bench` (or `.venv/bin/python benchmarks/bench_synth.py [--repeat N]`). Prints a
table; docs/synthesis.md quotes its figures. The goal from the issue: under 5 s on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    walls, stages = [], []
    swg = [sys.executable, "-m", "cases.cli", "synth", str(ROOT / "cases" / "paper.toml"), "--json", "--quiet"]
    for _ in range(args.repeat):
        t = time.perf_counter()
        r = subprocess.run(swg, capture_output=True, text=True, cwd=ROOT, check=True)
        walls.append(time.perf_counter() - t)
        stages.append(json.loads(r.stdout)["seconds"])
    print(f"swg synth cases/paper.toml --json   ({args.repeat} runs)")
    print(f"  wall time   median {statistics.median(walls):.2f} s   min {min(walls):.2f} s   max {max(walls):.2f} s")
    for key in stages[0]:
        vals = [s[key] for s in stages]
        print(f"  {key:<24} median {statistics.median(vals):.3f} s")
    print("  (the rest of the wall time is interpreter start-up and imports)")


if __name__ == "__main__":
    main()
