"""Benchmark of `swg mesh`: wall time, peak memory and size per preset and design.

Run: `.venv/bin/python benchmarks/bench_mesh.py [--preset quick paper] [--design traditional conjugate]`.
Each run is a fresh process (synthesis included, as a user runs it); the mesh stage's own
seconds come from its JSON. docs/meshing.md quotes the figures. Goal from the issue: the
`paper` preset for one design in under 60 s on this 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHILD = """
import resource, sys, json
from cases.cli import main
code = main(sys.argv[1:])
print(json.dumps({"peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}), file=sys.stderr)
sys.exit(code)
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--preset", nargs="+", default=["quick", "paper"])
    ap.add_argument("--design", nargs="+", default=["traditional", "conjugate"])
    args = ap.parse_args()
    print(f"{'preset':<7} {'design':<12} {'wall s':>7} {'mesh s':>7} {'peak MB':>8} {'elements':>9} {'nodes':>9} "
          f"{'flank um':>13} {'dev um':>8} {'SICN':>5}")
    for preset in args.preset:
        for design in args.design:
            with tempfile.TemporaryDirectory() as out:
                t = time.perf_counter()
                r = subprocess.run([sys.executable, "-c", CHILD, "mesh", str(ROOT / "cases" / "paper.toml"),
                                    "--preset", preset, "--design", design, "--out", out, "--json", "--quiet"],
                                   capture_output=True, text=True, cwd=ROOT, check=True)
                wall = time.perf_counter() - t
            s = json.loads(r.stdout)["designs"][design]
            rss = json.loads(r.stderr.strip().splitlines()[-1])["peak_rss_mb"]
            h = s["flank_element_um"]
            print(f"{preset:<7} {design:<12} {wall:7.1f} {s['seconds']:7.1f} {rss:8.0f} {s['elements']:9d} "
                  f"{s['nodes']:9d} {h[0]:6.2f}-{h[1]:<6.2f} {s['max_flank_deviation_um']:8.1e} {s['min_quality']:5.2f}")


if __name__ == "__main__":
    main()
