"""Sensitivity of the planar figures to the inputs the paper leaves out.

Varies one input of cases/paper.toml at a time (rim thickness, backlash clearance c, contact
tolerance, blend extent and radius) and prints the figures the paper reports for both designs.
Run: `.venv/bin/python benchmarks/sensitivity.py` (about a minute).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from cases.case import load_case
from synthesis.gear import Gear
from synthesis.pipeline import synthesize

ROOT = Path(__file__).resolve().parents[1]


def row(label: str, inp) -> None:
    r = synthesize(inp)
    cells = []
    for name in ("traditional", "conjugate"):
        s = r.analyses[name].summary()
        prim = s["intervals_by_pairing_deg"]["primary"]
        p = f"{prim[0][0]:.2f}-{prim[-1][1]:.2f}" if prim else "-"
        cells.append(f"{p:>12} {s['active_angle_deg']:6.2f} {s['teeth_in_mesh_sector']:3d} {s['teeth_in_mesh_full']:4d}")
    act = r.designs["conjugate"].info["conjugate_action_phi1_deg"]["cs_dedendum"]
    print(f"{label:<28} {cells[0]}   {cells[1]}   {act[0]:.2f}-{act[1]:.2f}")


def main() -> None:
    base = load_case(ROOT / "cases" / "paper.toml").synthesis
    print(f"{'input':<28} {'trad primary':>12} {'active':>6} {'sec':>3} {'full':>4}   "
          f"{'conj primary':>12} {'active':>6} {'sec':>3} {'full':>4}   CS conj. action")
    row("paper case", base)
    for s in (0.35, 0.50):
        g = base.gear
        row(f"rim_thickness_mm = {s}", replace(base, gear=Gear(g.m, g.z_f, g.z_c, g.w0, g.ha, g.hf, s)))
    for c in (5.0, 20.0):
        row(f"clearance_um = {c}", replace(base, clearance_um=c))
    for tol in (0.5, 2.0):
        row(f"contact_tolerance_um = {tol}", replace(base, analysis=replace(base.analysis, contact_tolerance_um=tol)))
    for h in (3.0, 10.0):
        row(f"blend_um = {h}", replace(base, blend_um=h))
    for r in (10.0, 20.0):
        row(f"blend_min_radius_um = {r}", replace(base, blend_min_radius_um=r))


if __name__ == "__main__":
    main()
