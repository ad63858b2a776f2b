"""The converged headline's cost: global solve plus band submodels, against the `fine` preset.

Per design and global preset, `swg solve` with the case's submodels (cases/paper.toml turns
them on): wall time, peak resident memory, the headline peak with its error, and the global
peak of the same band. Every preset's global model drives the same submodels, so the fine
preset (`--preset quick paper fine`) is a third drive for them and the reference of the
cost; with it, the last lines set every band's submodel peak and force against the fine drive's.
Each solve runs in a process of its own (benchmarks/bench_solve.py). Run:
`.venv/bin/python benchmarks/bench_submodel.py [--design ...] [--preset quick paper fine]`
(default: the paper preset, about 7.5 GB per design; the fine preset takes up to 13 GB). Figures
quoted in docs/studies/submodel_drive.md.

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
            DESIGN.submodels: len(subs), "submodel_seconds": round(sum(r.get("submodel_seconds", 0.0) for r in subs), 1),
            "bands": {f"{r['tooth']} {r['side']}": {k: r.get(k) for k in ("peak_mpa", "submodel_peak_mpa", "submodel_force_n")}
                      for r in subs}}


def agreement(rows: list[dict], reference: str = "fine") -> list[dict]:
    """Per design and band resolved by both: the submodel peak and band force of every other
    preset's drive against the ``reference`` preset's, per cent, and the wall-time ratio."""
    ref = {r["design"]: r for r in rows if r["preset"] == reference and "bands" in r}
    out = []
    for r in rows:
        f = ref.get(r["design"])
        if f is None or r is f or "bands" not in r:
            continue
        for band, b in r["bands"].items():
            g = f["bands"].get(band)
            if g is None or b["submodel_peak_mpa"] is None or g["submodel_peak_mpa"] is None:
                continue
            out.append({"design": r["design"], "preset": r["preset"], "band": band,
                        "peak_percent": round(100 * (b["submodel_peak_mpa"] / g["submodel_peak_mpa"] - 1), 3),
                        "force_percent": round(100 * (b["submodel_force_n"] / g["submodel_force_n"] - 1), 3),
                        "time_ratio": round(r["wall_seconds"] / f["wall_seconds"], 3)})
    return out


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
    for a in agreement(rows):
        print(json.dumps(a))


if __name__ == "__main__":
    main()
