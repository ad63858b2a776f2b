"""The converged headline's cost: global solve plus band submodels, against the `fine` preset.

Per design and global preset, `swg solve` with the case's submodels (cases/paper.toml turns
them on): wall time, peak resident memory, the headline peak with its error, and the global
peak of the same band. Every preset's global model drives the same submodels, so the fine
preset (`--preset quick paper fine`) is a third drive for them and the reference of the
cost. Each solve runs in a process of its own (benchmarks/bench_solve.py). Run:
`.venv/bin/python benchmarks/bench_submodel.py [--design ...] [--preset quick paper fine]`
(default: the paper preset, about 6.2 GB per design; the fine preset takes about 13 GB). Figures
quoted in docs/studies/submodels.md.

The fine preset (2 um band elements) does not resolve a band on a 4.5 um tip round: its peak is
a global figure like the paper preset's, not a reference for the submodel's (the reference is
the submodel's own convergence, docs/studies/submodels.md).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.bench_solve import solve  # noqa: E402
from benchmarks.machine import describe  # noqa: E402
from postprocess.summary import DESIGN, DesignSummary  # noqa: E402


def figures(row: dict) -> dict:
    """The benchmark's figures of one `bench_solve.solve` row."""
    s = DesignSummary.from_json(row.pop("summary", {}))
    subs = s.submodels or []
    # without submodels the headline is the global model's peak
    glob = s.global_peak_contact_pressure_mpa
    glob = s.peak_contact_pressure_mpa if glob is None else glob
    return {**row, DESIGN.peak_contact_pressure_mpa: s.peak_contact_pressure_mpa,
            DESIGN.peak_contact_pressure_error_percent: s.peak_contact_pressure_error_percent,
            DESIGN.global_peak_contact_pressure_mpa: glob,
            DESIGN.submodels: len(subs), "submodel_seconds": round(sum(r["submodel_seconds"] for r in subs), 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--case", default=str(ROOT / "cases" / "paper.toml"))
    ap.add_argument("--design", nargs="+", default=["traditional", "conjugate"])
    ap.add_argument("--preset", nargs="+", default=["paper"], choices=["quick", "paper", "fine"],
                    help="the global presets (fine: about 13 GB per design)")
    ap.add_argument("--out", default=str(ROOT / "out" / "bench_submodel"))
    args = ap.parse_args()
    print(json.dumps({"machine": describe()}), flush=True)
    rows = []
    for design in args.design:
        for preset in args.preset:
            rows.append(figures(solve(Path(args.case), preset, design, Path(args.out) / preset)))
            print(json.dumps(rows[-1]), flush=True)
    print(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
