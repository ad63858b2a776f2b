"""Calibration of the tip rounds on the traditional design's primary interval end.

The paper gives no tip geometry. Its traditional primary interval ends at 49.589 deg, where the
FS and CS tips leave each other's addendum; a round of the tooth edges shortens the working
addenda and moves that end to smaller phi1. The FS and CS rounds are taken equal (the modified
addenda are congruent, lambda = 1/2, and equal rounds keep them so), and this script finds by
bisection the radius for which the traditional interval ends at 49.589 deg, with every other
input from cases/paper.toml. Only the traditional design is used; the conjugate design's
figures with that radius are then predictions.

Run: `.venv/bin/python benchmarks/calibrate_tip_round.py`
"""

from __future__ import annotations

from pathlib import Path

from calibrate_margin import primary_interval
from cases.case import load_case
from synthesis.addenda import modify_addenda

ROOT = Path(__file__).resolve().parents[1]
TARGET_END_DEG = 49.589  # paper, traditional primary interval


def main() -> None:
    inp = load_case(ROOT / "cases" / "paper.toml").synthesis
    add = modify_addenda(inp.gear, inp.modification)
    lo, hi = 0.0, 10.0
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        s, e = primary_interval(inp, add, mid)
        print(f"tip radius {mid:.4f} um -> primary interval {s:.3f}-{e:.3f} deg", flush=True)
        # a larger round shortens the addenda: the interval ends earlier
        lo, hi = (mid, hi) if e > TARGET_END_DEG else (lo, mid)
    print(f"calibrated fs_tip_radius_um = cs_tip_radius_um = {0.5 * (lo + hi):.3f}")


if __name__ == "__main__":
    main()
