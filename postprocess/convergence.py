"""Richardson extrapolation of a mesh convergence sequence."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def richardson(h: list[float], values: list[float]) -> dict:
    """Extrapolated value and observed order from the three finest (h, value) pairs.

    Needs a constant refinement ratio between them; a sequence that is not monotone has no
    asymptotic range yet, and is reported as such rather than extrapolated.
    """
    (h1, p1), (h2, p2), (h3, p3) = sorted(zip(h, values))[:3]
    r = h2 / h1
    if (p2 - p1) == 0 or (p3 - p2) / (p2 - p1) <= 0:
        return {"extrapolated": None, "order": None, "note": "not monotone: no asymptotic range"}
    order = float(np.log((p3 - p2) / (p2 - p1)) / np.log(r))
    ext = p1 + (p1 - p2) / (r ** order - 1.0)
    return {"extrapolated": float(ext), "order": order, "finest_error_percent": float(100 * (p1 - ext) / ext)}


def write_sequence(out: dict, rows: list[dict], figures: dict[str, str], path: str | Path) -> None:
    """Write a convergence study's JSON to ``path`` (and print it): ``out`` with ``rows`` and, once
    three sizes are solved, ``figures`` (output name -> row key) extrapolated in ``flank_size_um``."""
    out = {**out, "rows": rows}
    if len(rows) >= 3:
        hs = [r["flank_size_um"] for r in rows]
        out.update({name: richardson(hs, [r[key] for r in rows]) for name, key in figures.items()})
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))
