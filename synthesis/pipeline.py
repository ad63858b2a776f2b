"""The synthesis stage as one function: case inputs -> both designs and their meshing analysis."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from common.errors import InputError

from .addenda import Modification, ModifiedAddenda, modify_addenda
from .analysis import MeshingAnalysis, analyse
from .designs import DESIGNS, ConjugateFlank, Design, conjugate, traditional
from .gear import Gear
from .profiles import TipRoundError


INTERFERENCE_TOL_UM = 0.05  # far above the geometric error (< 1e-3 um), far below 1 um


class SynthesisError(InputError):
    """A case whose profiles cannot be built or interfere."""


@dataclass
class AnalysisSettings:
    """Planar meshing analysis settings (see :func:`synthesis.analysis.analyse`)."""

    contact_tolerance_um: float = 1.0
    mesh_tolerance_um: float = 3.0
    step_deg: float = 0.25


@dataclass
class SynthesisInputs:
    """Everything the synthesis stage needs; built from a case file by ``cases.case``."""

    gear: Gear
    modification: Modification = field(default_factory=Modification)
    clearance_um: float = 10.0
    blend_um: float = 6.0
    blend_min_radius_um: float = 5.0
    analysis: AnalysisSettings = field(default_factory=AnalysisSettings)
    designs: tuple[str, ...] = DESIGNS
    fs_tip_radius_um: float = 0.0  # round of the FS tooth edge (profiles.tip_round); 0: sharp
    cs_tip_radius_um: float = 0.0


@dataclass
class SynthesisResult:
    inputs: SynthesisInputs
    addenda: ModifiedAddenda
    designs: dict[str, Design]
    analyses: dict[str, MeshingAnalysis]
    conjugate_flanks: dict[str, ConjugateFlank]
    seconds: dict[str, float]

    def to_json(self) -> dict:
        """The ``swg synth --json`` object."""
        out = {}
        for name, a in self.analyses.items():
            d = a.summary()
            d.update(self.designs[name].info)
            out[name] = d
        return {
            "designs": out,
            "modification": {
                "interference_before_um": round(self.addenda.interference_before_um, 4),
                "interference_after_um": round(self.addenda.interference_after_um, 4),
                "iterations": self.addenda.iterations,
                "margin_um": self.inputs.modification.margin_um,
            },
            "seconds": {k: round(v, 3) for k, v in self.seconds.items()},
        }


def synthesize(inp: SynthesisInputs, progress=None) -> SynthesisResult:
    """Build the requested designs from the shared modified addenda and analyse each.

    ``progress`` is an optional callable taking a one-line message.
    """
    say = progress or (lambda msg: None)

    seconds = {}
    t = time.perf_counter()
    say("modifying the rack addenda against the exact kinematics")
    add = modify_addenda(inp.gear, inp.modification)
    seconds["modification"] = time.perf_counter() - t
    designs, flanks, analyses = {}, {}, {}
    tips = (inp.fs_tip_radius_um, inp.cs_tip_radius_um)
    for name in inp.designs:
        t = time.perf_counter()
        say(f"{name}: building flanks")
        try:
            if name == "traditional":
                designs[name] = traditional(inp.gear, add, inp.clearance_um, inp.blend_um, inp.blend_min_radius_um,
                                            tips)
            elif name == "conjugate":
                designs[name], flanks = conjugate(inp.gear, add, inp.blend_um, inp.blend_min_radius_um, tips)
            else:
                raise SynthesisError("designs", f"unknown design {name!r}; choose from {', '.join(DESIGNS)}")
        except SynthesisError:
            raise
        except TipRoundError as e:
            raise SynthesisError(f"profile.{e.body}_tip_radius_um", str(e)) from None
        except ValueError as e:
            raise SynthesisError("gear", f"{name} profile cannot be built: {e}") from None
        seconds[f"{name}_profiles"] = time.perf_counter() - t
        t = time.perf_counter()
        say(f"{name}: planar meshing analysis")
        s = inp.analysis
        analyses[name] = analyse(designs[name], step_deg=s.step_deg, contact_tol_um=s.contact_tolerance_um,
                                 mesh_tol_um=s.mesh_tolerance_um)
        seconds[f"{name}_analysis"] = time.perf_counter() - t
        a = analyses[name]
        if a.min_clearance_um < -INTERFERENCE_TOL_UM:
            field = "profile.clearance_um" if name == "traditional" else "profile.modification_margin_um"
            raise SynthesisError(field, f"the {name} design interferes by {-a.min_clearance_um:.3f} um at "
                                        f"phi1 = {a.min_clearance_phi1_deg:.2f} deg; increase it")
    return SynthesisResult(inp, add, designs, analyses, flanks, seconds)
