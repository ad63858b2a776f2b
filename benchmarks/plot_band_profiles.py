"""Pressure across the most loaded flank bands of a solved design, against each band's Hertz
ellipse (postprocess.hertz: its force between the two flank curvatures).

    .venv/bin/python benchmarks/plot_band_profiles.py OUT_DIR DESIGN [PNG] [--bands 8]

OUT_DIR is a `swg solve` / `swg run` folder (DESIGN/contact.csv and summary.json). The bands
with a Hertz figure are taken largest first; each panel shows the FE pressure of the contact
points along the flank (s from the band's force-weighted centre, um) and the ellipse
p0 sqrt(1 - (s / b)^2) around that centre. docs/fine_bands_traditional.png is the `fine`
preset's traditional design (docs/fea.md, "What the peak needs").
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from postprocess.summary import DesignSummary  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", type=Path)
    ap.add_argument("design")
    ap.add_argument("png", type=Path, nargs="?")
    ap.add_argument("--bands", type=int, default=8)
    args = ap.parse_args()
    d = args.out / args.design
    summary = DesignSummary.from_json(json.loads((d / "summary.json").read_text()))
    rows = list(csv.DictReader(open(d / "contact.csv")))
    bands = sorted((b for b in summary.bands if b["hertz_p0_mpa"]), key=lambda b: -b["hertz_p0_mpa"])[:args.bands]
    cols = min(4, len(bands))
    fig, axs = plt.subplots((len(bands) + cols - 1) // cols, cols, figsize=(3.6 * cols, 3.0 * ((len(bands) + cols - 1) // cols)),
                            squeeze=False)
    for ax, b in zip(axs.ravel(), bands):
        s0, s1 = b["s_mm"]
        pts = np.array(sorted((float(r["s_mm"]), float(r["pressure_mpa"])) for r in rows
                              if int(r["tooth"]) == b["tooth"] and r["side"] == b["side"]
                              and s0 - 0.01 <= float(r["s_mm"]) <= s1 + 0.01))
        s, p = pts[:, 0], pts[:, 1]
        centre = float(np.sum(s * p) / np.sum(p))
        half = 1e-3 * b["hertz_half_width_um"]
        x = np.linspace(-half, half, 201)
        ax.plot(1e3 * (s - centre), p, ".-", ms=3, lw=0.8, label="FE")
        ax.plot(1e3 * x, b["hertz_p0_mpa"] * np.sqrt(np.clip(1 - (x / half) ** 2, 0, None)), "r-", lw=1, label="Hertz")
        ax.set_xlim(-2.5e3 * half, 2.5e3 * half)
        ax.set_title(f"tooth {b['tooth']} {b['side']}, s {centre:.3f} mm\nFE {b['peak_mpa']:.0f} / Hertz "
                     f"{b['hertz_p0_mpa']:.0f} MPa", fontsize=8)
        ax.set_xlabel("s from the band centre (um)", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axs.ravel()[len(bands):]:
        ax.set_visible(False)
    axs[0, 0].set_ylabel("contact pressure (MPa)", fontsize=8)
    axs[0, 0].legend(fontsize=7)
    fig.suptitle(f"{args.design}: flank bands against their Hertz ellipses ({summary.preset or ''} preset, "
                 f"{summary.applied_torque_nm:g} N m)", fontsize=9)
    fig.tight_layout()
    png = args.png or d / "band_profiles.png"
    fig.savefig(png, dpi=90)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
