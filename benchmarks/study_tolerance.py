"""How the peak contact pressure depends on the contact penalty and the gap tolerance.

The flank contacts of this gear are narrow: a Hertz estimate with the 22 N m shared by about 40
teeth (2.6 N/mm of face) and a relative radius near 0.5 mm gives a half-width of about 4 um and
an elastic approach of a few hundredths of a um. A gap tolerance of 0.05 um (the augmented-
Lagrangian loop's, ``penetration_tol_um``) is then no longer small against the deformation it
is meant to leave untouched. This study measures it on the sector model of the mesh convergence
study (fea/calculix/reduced.py: five FS teeth and the CS teeth beside them, FS rim turned by ``theta``,
plane strain, frictionless): per flank size, the peak Gauss-point and facet-averaged pressures
for every (penalty, tolerance) pair, pure penalty included (tolerance ``inf``), and the largest
Hertz peak of the bands (postprocess.hertz), which needs no resolution of the band.

Run: `.venv/bin/python benchmarks/study_tolerance.py [--design traditional] [--sizes 7.5 3.75]`
(the demonstration gear: `--case cases/small.toml --centre-tooth -6`, phi1 about -35 deg, the middle
of both designs' primary interval); figures quoted in docs/studies/gap_tolerance.md ("The gap tolerance decides the peaks").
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

from convergence_sector import case_sector  # noqa: E402  (the mesh study's sector, benchmarks/)
from fea.calculix.reduced import solve_swg  # noqa: E402
from fea.core.material import STEEL  # noqa: E402
from fea.core.solver import ConvergenceError  # noqa: E402
from postprocess.hertz import band_peaks  # noqa: E402

# (penalty MPa/mm, gap tolerance um): the gear case's 1e7 / 0.05 first, then tighter, then stiffer
PAIRS = [(1e7, 0.05), (1e7, 0.02), (1e7, 0.005), (1e7, 0.001), (1e8, 0.005), (1e8, 0.001), (1e9, float("inf"))]


def band_hertz(red, r: dict) -> dict:
    """The largest Hertz peak of the sector's flank bands (postprocess.hertz.band_peaks: each
    slave flank group's force between the two facet curvatures at its peak; plane strain
    steel), with that band's FE peak."""
    st, pair, m = r["state"], r["pair"], r["mesh"]
    p, w = st.pressure, st.weight
    where = {int(f): k for k, name in enumerate(red.slave) for f in m.boundaries[name]}
    group = np.array([where[int(f)] for f in pair.slave.facets])
    bands = [k for k in np.unique(group) if p[group == k].max() > 0]
    pts, force = [], []
    for k in bands:
        inside = (group == k)[:, None] & (p > 0)
        peak = np.unravel_index(np.argmax(np.where(inside, p, -np.inf)), p.shape)
        n = st.normal[peak]
        s = (st.points - st.points[peak]) @ np.array([-n[1], n[0]])  # along the flank
        pts.append([peak] + [np.unravel_index(np.argmax(np.where(inside, v, -np.inf)), p.shape) for v in (s, -s)])
        force.append(float((p[group == k] * w[group == k]).sum()))
    p0, half = band_peaks(pair, st, np.array(pts), np.array(force), STEEL.contact_modulus(STEEL, "strain"))
    if not np.isfinite(p0).any():
        return {"hertz_peak_mpa": None}
    i = int(np.nanargmax(p0))
    return {"hertz_peak_mpa": round(float(p0[i]), 2), "hertz_band": red.slave[bands[i]],
            "hertz_half_width_um": round(1e3 * float(half[i]), 3),
            "fe_peak_of_that_band_mpa": round(float(p[group == bands[i]].max()), 2)}


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default=str(ROOT / "cases" / "paper.toml"))
    ap.add_argument("--design", default="traditional")
    ap.add_argument("--sizes", type=float, nargs="+", default=[7.5, 3.75], help="flank element sizes (um)")
    ap.add_argument("--theta-urad", type=float, default=50.0)
    ap.add_argument("--centre-tooth", type=int, default=-11,
                    help="FS tooth at the sector's centre (-11: the paper case's, see convergence_sector.py)")
    ap.add_argument("--weighting", default="point", choices=("point", "node"),
                    help="constraint rows: slave nodes (mortar) or Gauss points (fea.core.contact_base)")
    ap.add_argument("--friction", type=float, default=0.0, help="Coulomb coefficient of the flanks (default 0)")
    ap.add_argument("--extrapolate", action="store_true", help="extrapolated multiplier updates (fea.core.solver)")
    ap.add_argument("--pairs", type=float, nargs="+", help="penalty tolerance ... (default: the table's)")
    ap.add_argument("--out", default=str(ROOT / "out" / "study_tolerance.json"))
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    rows = []
    for h in args.sizes:
        red = case_sector(args.case, args.design, "quick", h, args.centre_tooth)
        pairs = PAIRS if not args.pairs else list(zip(args.pairs[::2], args.pairs[1::2]))
        for eps, tol in pairs:
            t0 = time.perf_counter()
            row = {"flank_size_um": h, "penalty_mpa_per_mm": eps, "tolerance_um": tol}
            try:
                r = solve_swg(red, args.theta_urad * 1e-6, eps, penetration_tol_mm=tol * 1e-3, weighting=args.weighting,
                              extrapolate=args.extrapolate, friction=args.friction)
                row.update(peak_gauss_mpa=round(r["peak_gauss"], 2), peak_row_mpa=round(r["peak_row"], 2),
                           peak_facet_mpa=round(r["peak_facet"], 2),
                           torque_n_mm_per_mm=round(r["torque"], 3), penetration_um=round(r["penetration"] * 1e3, 5),
                           newton=r["newton"], **band_hertz(red, r))
            except ConvergenceError as e:
                row["error"] = str(e)
            row["seconds"] = round(time.perf_counter() - t0, 1)
            print(json.dumps(row), flush=True)
            rows.append(row)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps({"design": args.design, "weighting": args.weighting, "theta_urad": args.theta_urad, "rows": rows},
                                         indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
