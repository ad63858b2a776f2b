"""The synthesis stage as the CLI runs it: numerical failures as input errors, warnings for
designs that cannot carry load.

:func:`synthesis.pipeline.synthesize` raises :class:`common.errors.InputError` for what it
foresees. The case rules (cases.rules) keep the inputs inside the domain where it works; what
still fails numerically (a ValueError from a curve that cannot be built, a non-finite figure) is
the inputs together not describing a gear, so it is a CaseError on the tables that set the
tooth geometry, with the failure named, rather than a traceback.
"""

from __future__ import annotations

import math

import numpy as np

from common.errors import InputError
from synthesis.pipeline import SynthesisInputs, SynthesisResult, synthesize

from .schema import CaseError

GEOMETRY = "gear"


def synthesize_case(inputs: SynthesisInputs, progress=None, synth=synthesize) -> SynthesisResult:
    """:func:`synthesize`, with numerical failures and non-finite figures as CaseError."""
    try:
        result = synth(inputs, progress=progress)
    except InputError:
        raise
    except (ValueError, ArithmeticError, IndexError, np.linalg.LinAlgError) as e:
        raise CaseError(GEOMETRY, f"these [gear] and [profile] inputs do not give a tooth profile "
                        f"({type(e).__name__}: {e}); move w0, ha, hf, rim_thickness_mm or the "
                        "[profile] margins towards cases/paper.toml's") from None
    for name, d in result.to_json()["designs"].items():
        for k in ("active_angle_deg", "min_clearance_um", "teeth_in_mesh_full"):
            if not math.isfinite(d[k]):
                raise CaseError(GEOMETRY, f"the {name} design's {k} is not finite; these [gear] and [profile] "
                                          "inputs do not give a sound tooth profile")
    return result


def warnings(result: SynthesisResult) -> list[str]:
    """One line per design whose teeth never come into contact in the planar analysis."""
    out = []
    tol = result.inputs.analysis.contact_tolerance_um
    for name, a in result.analyses.items():
        if not a.meshing_intervals_deg:
            out.append(f"{name}: the teeth never come into contact (no meshing interval: the smallest "
                       f"clearance is {a.min_clearance_um:.3g} um, above analysis.contact_tolerance_um = {tol} um), "
                       "so the design carries no load; check gear.w0, gear.ha and profile.modification_margin_um")
    return out


def summary(result: SynthesisResult) -> dict:
    """The ``swg synth --json`` object: :meth:`SynthesisResult.to_json` with its ``warnings``."""
    s = result.to_json()
    s["warnings"] = warnings(result)
    return s
