"""Case files: TOML in, validated inputs out, one clear error for bad input.

A case file has the sections ``[gear]``, ``[profile]``, ``[analysis]``, the optional ``[mesh]``,
``[fea]`` and ``[paper]`` (the paper's figures, not an input) and an optional list ``designs``.
Every value has a unit in its name. :func:`load_case` raises :class:`CaseError` naming the
offending field and the fix; the CLI turns it into one line and exit status 2.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from dataclasses import dataclass, field

from fea.gear_model import FEASettings
from fea.material import Material
from meshing.model import MeshSettings
from postprocess.compare import DESIGN_FIGURES, OVERALL_FIGURES
from synthesis.designs import DESIGNS
from synthesis.errors import InputError
from synthesis.gear import Gear
from synthesis.pipeline import AnalysisSettings, SynthesisInputs
from synthesis.profiles import Modification


class CaseError(InputError):
    """Invalid case input: ``field`` is the dotted TOML key, the message says how to fix it."""


def _get(table: dict, section: str, key: str, kind: type, default: Any = None):
    """Typed value of ``section.key``; required when ``default`` is None."""
    field = f"{section}.{key}"
    if key not in table:
        if default is None:
            raise CaseError(field, f"missing; add `{key} = ...` to the [{section}] table")
        return default
    v = table[key]
    if kind is float and isinstance(v, int) and not isinstance(v, bool):
        v = float(v)
    if kind is int and isinstance(v, float) and v.is_integer():
        raise CaseError(field, f"must be an integer (got {v!r}); write it without a decimal point")
    if not isinstance(v, kind) or (isinstance(v, bool) and kind is not bool):
        raise CaseError(field, f"must be a {kind.__name__} (got {v!r})")
    if kind is float and not math.isfinite(v):
        raise CaseError(field, f"must be finite (got {v!r})")
    return v


def _table(data: dict, name: str) -> dict:
    t = data.get(name, {})
    if not isinstance(t, dict):
        raise CaseError(name, "must be a table")
    return t


def _positive(field: str, v: float) -> float:
    if v <= 0:
        raise CaseError(field, f"must be positive (got {v!r})")
    return v


def _nonneg(field: str, v: float) -> float:
    if v < 0:
        raise CaseError(field, f"must not be negative (got {v!r})")
    return v


PRESETS = ("quick", "paper", "fine")
# Bump a stage's version when its code changes what it computes from the same inputs.
KEY_VERSION = {"synth": 1, "mesh": 1, "solve": 2}


@dataclass
class Case:
    """A validated case: the synthesis inputs and the mesh presets."""

    name: str
    synthesis: SynthesisInputs
    mesh: dict[str, MeshSettings] = field(default_factory=dict)
    fea: FEASettings = field(default_factory=FEASettings)
    fea_presets: dict[str, FEASettings] = field(default_factory=dict)  # [fea.<preset>] overrides
    data: dict = field(default_factory=dict)  # the parsed TOML, for content keys
    paper: dict = field(default_factory=dict)  # the paper's figures ([paper]), for the comparison

    def key(self, stage: str, preset: str | None = None) -> str:
        """Content key of a stage's inputs: reuse an earlier result only when it matches.

        ``synth`` depends on [gear], [profile], [analysis]; ``mesh`` on every table but [fea];
        ``solve`` on all of them. The ``designs`` list never enters: a design's result does not
        depend on which others are run. Nor does [paper]: it holds the paper's figures for the
        comparison, not inputs, and editing it must not force re-meshing or re-solving.
        """
        import hashlib
        import json

        tables = {k: v for k, v in self.data.items() if k not in ("name", "description", "designs", "paper")}
        if stage == "synth":
            tables = {k: v for k, v in tables.items() if k in ("gear", "profile", "analysis")}
        elif stage == "mesh":
            tables.pop("fea", None)
        for t in ("mesh", "fea"):  # a preset's stages depend on its own [mesh.<p>] / [fea.<p>] only
            if isinstance(tables.get(t), dict):
                tables[t] = {k: v for k, v in tables[t].items() if k not in PRESETS or k == preset}
        blob = json.dumps({"stage": stage, "preset": preset, "tables": tables, "version": KEY_VERSION[stage]},
                          sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def fea_preset(self, preset: str) -> FEASettings:
        """The FE settings of a mesh preset: ``[fea]`` with that preset's ``[fea.<preset>]`` keys."""
        return self.fea_presets.get(preset, self.fea)

    def mesh_preset(self, preset: str) -> MeshSettings:
        if preset not in self.mesh:
            raise CaseError("--preset", f"unknown preset {preset!r}; the case defines {', '.join(self.mesh) or 'none'}")
        return self.mesh[preset]


_MESH_KEYS = {  # key: (type, default); defaults are the quick preset's
    "flank_size_um": (float, None), "far_flank_size_um": (float, None), "coarse_size_um": (float, None),
    "rim_layers": (int, 3), "refine_depth_um": (float, 10.0), "grading": (float, 0.8),
    "engage_clearance_um": (float, 10.0), "curvature_elements": (int, 8), "far_curvature_elements": (int, 3),
    "band_size_um": (float, 0.0), "band_within_um": (float, 3.0), "band_reach_um": (float, 15.0),
}


def parse_mesh(data: dict) -> dict[str, MeshSettings]:
    """The ``[mesh]`` table: shared inputs and one sub-table per preset."""
    m = _table(data, "mesh")
    r_out = _get(m, "mesh", "cs_outer_radius_mm", float, 25.0)
    order = _get(m, "mesh", "element_order", int, 2)
    out = {}
    for key, table in m.items():
        if key in ("cs_outer_radius_mm", "element_order"):
            continue
        if key not in PRESETS or not isinstance(table, dict):
            raise CaseError(f"mesh.{key}", f"unknown key; presets are tables named {', '.join(PRESETS)}")
        section = f"mesh.{key}"
        for k in table:
            if k not in _MESH_KEYS:
                raise CaseError(f"{section}.{k}", f"unknown key; expected one of {', '.join(_MESH_KEYS)}")
        values = {k: _get(table, section, k, kind, default) for k, (kind, default) in _MESH_KEYS.items()}
        out[key] = MeshSettings(**values, cs_outer_radius_mm=r_out, order=order)
    return out


def parse_case(data: dict) -> Case:
    """Validate a parsed case (dict from TOML) and build its inputs."""
    known = {"name", "description", "gear", "profile", "analysis", "designs", "mesh", "fea", "paper"}
    for key in data:
        if key not in known:
            raise CaseError(key, f"unknown top-level key; expected one of {', '.join(sorted(known))}")
    if "gear" not in data or not isinstance(data["gear"], dict):
        raise CaseError("gear", "missing [gear] table (module_mm, z_f, z_c, w0, ha, hf, rim_thickness_mm)")
    g = data["gear"]
    m = _positive("gear.module_mm", _get(g, "gear", "module_mm", float))
    z_f = _get(g, "gear", "z_f", int)
    z_c = _get(g, "gear", "z_c", int)
    if z_f < 20:
        raise CaseError("gear.z_f", f"needs at least 20 teeth for a strain wave gear (got {z_f})")
    if z_c <= z_f:
        raise CaseError("gear.z_c", f"must exceed z_f (got z_c = {z_c}, z_f = {z_f}); the circular spline has more teeth")
    if z_c - z_f != 2:
        raise CaseError("gear.z_c", f"must be z_f + 2 = {z_f + 2} for a double-wave elliptical generator (got {z_c})")
    w0 = _positive("gear.w0", _get(g, "gear", "w0", float))
    ha = _positive("gear.ha", _get(g, "gear", "ha", float))
    hf = _positive("gear.hf", _get(g, "gear", "hf", float))
    s = _positive("gear.rim_thickness_mm", _get(g, "gear", "rim_thickness_mm", float))
    if 2.0 * ha / w0 >= 2.0:
        raise CaseError("gear.ha", f"the rack addendum reaches at most w0 m; need ha < w0 (got ha = {ha}, w0 = {w0})")
    if hf <= ha:
        raise CaseError("gear.hf", f"must exceed ha so the mating tip clears the root (got hf = {hf}, ha = {ha})")
    r_ff = m * z_f / 2 - hf * m
    if s >= r_ff:
        raise CaseError("gear.rim_thickness_mm", f"must be smaller than the FS root radius {r_ff:.3f} mm (got {s})")
    if w0 * m >= 0.25 * (r_ff - s / 2):
        raise CaseError("gear.w0", "radial deformation w0 m must be small against the neutral radius")
    gear = Gear(m, z_f, z_c, w0, ha, hf, s)
    p = _table(data, "profile")
    mod = Modification(
        margin_um=_nonneg("profile.modification_margin_um", _get(p, "profile", "modification_margin_um", float, 0.1)),
        pitch_relief_um=_nonneg("profile.pitch_relief_um", _get(p, "profile", "pitch_relief_um", float, 0.0)),
        pitch_relief_theta_deg=_positive("profile.pitch_relief_theta_deg",
                                         _get(p, "profile", "pitch_relief_theta_deg", float, 20.0)),
    )
    clearance = _get(p, "profile", "clearance_um", float, 10.0)
    if clearance < 0:
        raise CaseError("profile.clearance_um", f"must not be below zero (got {clearance}); it is the backlash-adjustment gap")
    if clearance > 0.2 * m * 1e3:
        raise CaseError("profile.clearance_um", f"is larger than 0.2 m = {0.2 * m * 1e3:.0f} um; the dedendum would lose contact")
    blend = _positive("profile.blend_um", _get(p, "profile", "blend_um", float, 6.0))
    if blend * 1e-3 >= 0.5 * ha * m:
        raise CaseError("profile.blend_um", f"must be below half the addendum ({0.5 * ha * m * 1e3:.0f} um)")
    blend_radius = _positive("profile.blend_min_radius_um", _get(p, "profile", "blend_min_radius_um", float, 5.0))
    tips = []
    for body in ("fs", "cs"):
        key = f"{body}_tip_radius_um"
        r = _nonneg(f"profile.{key}", _get(p, "profile", key, float, 0.0))
        if r * 1e-3 >= 0.3 * ha * m:
            raise CaseError(f"profile.{key}", f"must be below 0.3 of the addendum ({0.3 * ha * m * 1e3:.0f} um) "
                                              f"so the round stays an edge break (got {r})")
        tips.append(r)
    a = _table(data, "analysis")
    ana = AnalysisSettings(
        contact_tolerance_um=_positive("analysis.contact_tolerance_um", _get(a, "analysis", "contact_tolerance_um", float, 1.0)),
        mesh_tolerance_um=_positive("analysis.mesh_tolerance_um", _get(a, "analysis", "mesh_tolerance_um", float, 3.0)),
        step_deg=_positive("analysis.step_deg", _get(a, "analysis", "step_deg", float, 0.25)),
    )
    if ana.step_deg > 1.0:
        raise CaseError("analysis.step_deg", f"must be at most 1 deg to resolve the meshing intervals (got {ana.step_deg})")
    designs = data.get("designs", list(DESIGNS))
    if not isinstance(designs, list) or not designs or not all(isinstance(d, str) for d in designs):
        raise CaseError("designs", f"must be a non-empty list of names from {list(DESIGNS)}")
    for d in designs:
        if d not in DESIGNS:
            raise CaseError("designs", f"unknown design {d!r}; choose from {', '.join(DESIGNS)}")
    inputs = SynthesisInputs(gear, mod, clearance, blend, blend_radius, ana, tuple(designs), *tips)
    name = data.get("name", "case")
    if not isinstance(name, str):
        raise CaseError("name", "must be a string")
    fea = parse_fea_presets(data)
    return Case(name, inputs, parse_mesh(data), fea.pop(None), fea, data, parse_paper(data))


def _material(f: dict, section: str) -> Material:
    t = _table(f, section.split(".")[-1]) if section.split(".")[-1] in f else {}
    for k in t:
        if k not in ("E_mpa", "nu"):
            raise CaseError(f"{section}.{k}", "unknown key; expected E_mpa, nu")
    E = _positive(f"{section}.E_mpa", _get(t, section, "E_mpa", float, 206_000.0))
    nu = _get(t, section, "nu", float, 0.3)
    if not 0.0 <= nu < 0.5:
        raise CaseError(f"{section}.nu", f"must lie in [0, 0.5) (got {nu})")
    return Material(E, nu)


_FEA_KEYS = {  # TOML key: (FEASettings field, type, default, check)
    "torque_nm": ("torque_nm", float, 22.0, "positive"),
    "face_width_mm": ("face_width_mm", float, 6.0, "positive"),
    "plane": ("plane", str, "stress", ("stress", "strain")),
    "formulation": ("formulation", str, "total_lagrangian", ("total_lagrangian", "small_strain")),
    "friction": ("friction", float, 0.0, "nonneg"),
    "wave_generator_deflection_mm": ("wave_generator_deflection_mm", float, -1.0, "positive"),
    "wave_generator_penalty_mpa_per_mm": ("wave_generator_penalty", float, 1e5, "positive"),
    "flank_penalty_mpa_per_mm": ("flank_penalty", float, 1e7, "positive"),
    "penetration_tol_um": ("penetration_tol_um", float, 0.05, "positive"),
    "contact_weighting": ("contact_weighting", str, "point", ("point", "node")),
    "extrapolate_multipliers": ("extrapolate_multipliers", bool, False, None),
    "krylov_directions": ("krylov_directions", bool, True, None),
    "contact_search_um": ("search_um", float, 30.0, "positive"),
    "newton_tol": ("tol", float, 1e-7, "positive"),
    "max_newton_iterations": ("max_iter", int, 40, "positive"),
    "torque_levels": ("torque_levels", list, [0.25, 0.5, 1.0], "levels"),
}


def _levels(v: list, field: str = "fea.torque_levels") -> tuple[float, ...]:
    """Torque levels: positive fractions of torque_nm including 1.0, solved in the given order."""
    fix = "write fractions of torque_nm in load order, e.g. [0.25, 0.5, 1.0, 2.0]"
    if not v or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and 0 < x <= 10 for x in v):
        raise CaseError(field, f"must be a list of numbers in (0, 10] (got {v!r}); {fix}")
    if 1.0 not in v or len(set(v)) != len(v):
        raise CaseError(field, f"must contain 1.0 (the requested torque) once (got {v!r}); {fix}")
    return tuple(float(x) for x in v)


def parse_fea(data: dict) -> FEASettings:
    """The ``[fea]`` table: load, bodies, contact and solver inputs (all optional)."""
    return parse_fea_presets(data)[None]


def parse_fea_presets(data: dict) -> dict[str | None, FEASettings]:
    """``[fea]`` (key None) and, per mesh preset, ``[fea.<preset>]``: the keys of ``[fea]`` that
    differ for that preset (a finer mesh wants a tighter gap tolerance), the rest inherited."""
    f = _table(data, "fea")
    allowed = [*_FEA_KEYS, "flexspline", "circular_spline", *PRESETS]
    for k in f:
        if k not in allowed:
            raise CaseError(f"fea.{k}", f"unknown key; expected one of {', '.join(allowed)}")
    base = {k: v for k, v in f.items() if k not in PRESETS}
    out = {None: _fea_settings(base, f, "fea")}
    for preset in PRESETS:
        if preset not in f:
            continue
        over = _table(f, preset)
        for k in over:
            if k not in _FEA_KEYS:
                raise CaseError(f"fea.{preset}.{k}", f"unknown key; a preset may set {', '.join(_FEA_KEYS)}")
        out[preset] = _fea_settings({**base, **over}, f, f"fea.{preset}", over)
    return out


def _fea_settings(f: dict, materials: dict, section: str, named: dict | None = None) -> FEASettings:
    """FEASettings from the keys ``f``; errors name ``section`` for the keys in ``named``
    (all of them by default) and ``fea`` for the inherited ones."""
    def where(key):
        return section if named is None or key in named else "fea"

    values = {}
    for key, (name, kind, default, check) in _FEA_KEYS.items():
        v = _get(f, where(key), key, kind, default)
        if key == "wave_generator_deflection_mm" and key not in f:
            values[name] = None
            continue
        if check == "levels":
            v = _levels(v, f"{where(key)}.{key}")
        elif check == "positive":
            _positive(f"{where(key)}.{key}", v)
        elif check == "nonneg":
            _nonneg(f"{where(key)}.{key}", v)
        elif check is not None and v not in check:
            raise CaseError(f"{where(key)}.{key}", f"must be one of {', '.join(check)} (got {v!r})")
        values[name] = v
    if values["friction"] > 1.0:
        raise CaseError(f"{where('friction')}.friction",
                        f"a Coulomb coefficient above 1 is not a lubricated steel flank (got {values['friction']})")
    if values["penetration_tol_um"] >= 1.0:
        raise CaseError(f"{where('penetration_tol_um')}.penetration_tol_um",
                        "must be far below 1 um (the clearances are a few um); use 0.05")
    return FEASettings(**values, flexspline=_material(materials, "fea.flexspline"),
                       circular_spline=_material(materials, "fea.circular_spline"))


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _paper_value(field: str, v: Any) -> float | int | list[list[float]]:
    """A reference figure: a finite number, or a list of [start, end] pairs (intervals, [] = none)."""
    if _is_number(v):
        return v
    fix = "write a number, or a list of [start, end] pairs such as [[9.561, 49.589]] ([] for none)"
    if not isinstance(v, list):
        raise CaseError(field, f"must be a number or a list of intervals (got {v!r}); {fix}")
    out = []
    for item in v:
        if not (isinstance(item, list) and len(item) == 2 and all(_is_number(x) for x in item)):
            raise CaseError(field, f"entry {item!r} is not a [start, end] pair of numbers; {fix}")
        if item[0] > item[1]:
            raise CaseError(field, f"interval {item!r} starts after it ends; write [start, end]")
        out.append([float(item[0]), float(item[1])])
    return out


def _paper_figures(table: dict, section: str, known: tuple[str, ...]) -> dict:
    out = {}
    for k, v in table.items():
        if k not in known:
            raise CaseError(f"{section}.{k}", f"unknown figure; expected one of {', '.join(known)}")
        out[k] = _paper_value(f"{section}.{k}", v)
    return out


def parse_paper(data: dict) -> dict:
    """The optional ``[paper]`` table: the paper's figures, keyed as the computed ones.

    Overall figures (e.g. ``stress_reduction_percent``) sit at the top; per-design figures in
    ``[paper.<design>]``. Key names are those of :data:`postprocess.compare.FIGURES`, so a typo
    is an error rather than a figure silently left out of the comparison.
    """
    t = _table(data, "paper")
    out: dict = {}
    for k, v in t.items():
        if isinstance(v, dict):
            if k not in DESIGNS:
                raise CaseError(f"paper.{k}", f"unknown design table; name it after a design: {', '.join(DESIGNS)}")
            out[k] = _paper_figures(v, f"paper.{k}", DESIGN_FIGURES)
        else:
            out.update(_paper_figures({k: v}, "paper", OVERALL_FIGURES))
    return out


def load_case(path: str | Path) -> Case:
    """Read and validate a TOML case file."""
    path = Path(path)
    if not path.is_file():
        raise CaseError("CASE", f"no such case file: {path}")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise CaseError("CASE", f"{path} is not valid TOML: {e}") from None
    return parse_case(data)
