"""Calibration of the one unknown that sets the traditional design's primary interval.

The planar modification relieves each addendum by its swept interference plus half a safety
margin; the clearance it leaves grows away from the deepest point (phi1 near 39 deg), and the
primary interval starts where it falls below the contact tolerance. This script finds by
bisection the margin for which the traditional interval starts at the paper's 9.561 deg, with
every other input from cases/paper.toml. Only the traditional design is used.

Run: `.venv/bin/python benchmarks/calibrate_margin.py`
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from cases.case import load_case
from synthesis.analysis import analyse
from synthesis.designs import traditional
from synthesis.addenda import modify_addenda

ROOT = Path(__file__).resolve().parents[1]
TARGET_START_DEG = 9.561  # paper, traditional primary interval


def primary_interval(inp, add, tip_radius_um: float = 0.0) -> tuple[float, float]:
    """The traditional design's primary interval (deg) from modified addenda ``add``, with equal
    FS and CS tip rounds of ``tip_radius_um``."""
    d = traditional(inp.gear, add, inp.clearance_um, inp.blend_um, inp.blend_min_radius_um,
                    (tip_radius_um, tip_radius_um))
    a = analyse(d, step_deg=inp.analysis.step_deg, contact_tol_um=inp.analysis.contact_tolerance_um,
                mesh_tol_um=inp.analysis.mesh_tolerance_um)
    (s, e), = a.intervals_deg["primary"]
    return s, e


def start_deg(inp, margin_um: float) -> tuple[float, float]:
    add = modify_addenda(inp.gear, replace(inp.modification, margin_um=margin_um))
    return primary_interval(inp, add, inp.fs_tip_radius_um)


def main() -> None:
    inp = load_case(ROOT / "cases" / "paper.toml").synthesis
    lo, hi = 0.0, 0.5
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        s, e = start_deg(inp, mid)
        print(f"margin {mid:.5f} um -> primary interval {s:.3f}-{e:.3f} deg")
        # a larger margin leaves more clearance: the interval starts later
        lo, hi = (lo, mid) if s > TARGET_START_DEG else (mid, hi)
    print(f"calibrated modification_margin_um = {0.5 * (lo + hi):.4f} (case file rounds to 0.1)")


if __name__ == "__main__":
    main()
