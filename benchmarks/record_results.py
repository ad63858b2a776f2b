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

KEYS = ("peak_contact_pressure_mpa", "peak_contact_pressure_error_percent", "global_peak_contact_pressure_mpa",
        "submodels", "peak_flank_pressure_mpa", "peak_facet_pressure_mpa", "hertz_peak_mpa",
        "hertz_peak_at", "teeth_in_contact",
        "two_band_teeth", "two_band_tooth_ids", "edge_contact_teeth", "rotation_urad", "reaction_torque_nm",
        "wave_generator_torque_nm", "dofs", "newton_iterations", "seconds", "preset")


def main(out: Path, target: Path) -> None:
    designs = {}
    for f in sorted(out.glob("*/summary.json")):
        s = json.loads(f.read_text())
        designs[f.parent.name] = {k: s[k] for k in KEYS if k in s}
        if "sweep" in s:
            designs[f.parent.name]["sweep"] = s["sweep"]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    target.write_text(json.dumps({"source": str(out), "commit": commit, "designs": designs}, indent=2) + "\n")
    print(f"wrote {target} ({', '.join(designs)})")


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2] if len(sys.argv) > 2 else "docs/results_paper_preset.json"))
