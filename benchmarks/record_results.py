"""Record the figures of a solved run for the opt-in `pytest -m paper` regression.

    .venv/bin/python benchmarks/record_results.py OUT_DIR [docs/results_paper_preset.json]

OUT_DIR is a `swg run` (or `swg solve`) output folder with <design>/summary.json files; the
figures that tests/test_regression_paper.py checks are written with the commit that made them.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from postprocess.summary import DESIGN

# the summary's figures the regression checks (the sweep goes with them, below)
KEYS = (DESIGN.peak_contact_pressure_mpa, DESIGN.peak_contact_pressure_error_percent,
        DESIGN.peak_contact_pressure_band_error_percent, DESIGN.global_peak_contact_pressure_mpa,
        DESIGN.submodels, DESIGN.peak_flank_pressure_mpa, DESIGN.peak_facet_pressure_mpa, DESIGN.hertz_peak_mpa,
        DESIGN.hertz_peak_at, DESIGN.teeth_in_contact, DESIGN.two_band_teeth, DESIGN.two_band_tooth_ids,
        DESIGN.edge_contact_teeth, DESIGN.rotation_urad, DESIGN.reaction_torque_nm, DESIGN.wave_generator_torque_nm,
        DESIGN.dofs, DESIGN.newton_iterations, DESIGN.seconds, DESIGN.preset)


def main(out: Path, target: Path) -> None:
    designs = {}
    for f in sorted(out.glob("*/summary.json")):
        s = json.loads(f.read_text())
        # as JSON: a figure an older summary lacks stays out of the record
        designs[f.parent.name] = {k: s[k] for k in KEYS if k in s}
        if DESIGN.sweep in s:
            designs[f.parent.name][DESIGN.sweep] = s[DESIGN.sweep]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    target.write_text(json.dumps({"source": str(out), "commit": commit, "designs": designs}, indent=2) + "\n")
    print(f"wrote {target} ({', '.join(designs)})")


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2] if len(sys.argv) > 2 else "docs/results_paper_preset.json"))
