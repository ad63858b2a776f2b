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

from fea.core.material import Material
from fea.gear.gear_model import FEASettings
from fea.gear.submodel import SubmodelSettings
from meshing.model import MeshSettings
from postprocess.compare import DESIGN_FIGURES, OVERALL_FIGURES
from synthesis.designs import DESIGNS
from synthesis.gear import Gear
from synthesis.pipeline import AnalysisSettings, SynthesisInputs
from synthesis.addenda import Modification

from . import rules
from .schema import ANALYSIS, FEA, GEAR, MATERIAL, MESH, MESH_PRESET, PROFILE, CaseError, as_fields, read, \
    refuse_unknown, show

__all__ = ["Case", "CaseError", "PRESETS", "load_case", "parse_case", "parse_fea", "parse_mesh", "parse_paper"]


PRESETS = ("quick", "paper", "fine")
# Bump a stage's version when its code changes what it computes from the same inputs.
KEY_VERSION = {"synth": 2, "mesh": 3, "solve": 6}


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

    def with_submodels(self) -> "Case":
        """This case with ``submodels = true`` in [fea] and every [fea.<preset>] (``--submodels``):
        the solve's content key changes with it, so results with and without submodels never mix."""
        f = {k: ({**v, "submodels": True} if k in PRESETS and isinstance(v, dict) else v)
             for k, v in self.data.get("fea", {}).items()}
        case = parse_case({**self.data, "fea": {**f, "submodels": True}})
        case.synthesis.designs = self.synthesis.designs
        return case

    def mesh_preset(self, preset: str) -> MeshSettings:
        if preset not in self.mesh:
            raise CaseError("--preset", f"unknown preset {preset!r}; the case defines {', '.join(self.mesh) or 'none'}")
        return self.mesh[preset]


TOP_LEVEL = ("name", "description", "gear", "profile", "analysis", "designs", "mesh", "fea", "paper")
MATERIALS = ("flexspline", "circular_spline")


def _table(data: dict, name: str, section: str | None = None) -> dict:
    """``data[name]`` as a table ({} when absent); ``section``: its dotted name for the message."""
    t = data.get(name, {})
    if not isinstance(t, dict):
        section = section or name
        raise CaseError(section, f"must be a table (a [{section}] header with `key = value` lines below it), "
                                 f"got {show(t)}")
    return t


def parse_mesh(data: dict, gear: Gear | None = None) -> dict[str, MeshSettings]:
    """The ``[mesh]`` table: shared inputs and one sub-table per preset, in the case's order;
    with ``gear``, also the rules that relate them to the teeth (cases.rules)."""
    m = _table(data, "mesh")
    refuse_unknown(m, "mesh", [*MESH.names, *PRESETS])
    shared = read(m, "mesh", MESH)
    if gear is not None:
        rules.mesh(shared, gear)
    out = {}
    for preset in (k for k in m if k in PRESETS):
        section = f"mesh.{preset}"
        t = _table(m, preset, section)
        refuse_unknown(t, section, MESH_PRESET.names)
        values = read(t, section, MESH_PRESET)
        if gear is not None:
            rules.mesh_preset(values, gear, section)
        out[preset] = MeshSettings(**as_fields(MESH_PRESET, values), **as_fields(MESH, shared))
    return out


def _section(data: dict, table) -> dict:
    """The values of one flat table (gear, profile, analysis): unknown keys refused, ranges checked."""
    t = _table(data, table.name)
    refuse_unknown(t, table.name, table.names)
    return read(t, table.name, table)


def _designs(data: dict) -> list[str]:
    designs = data.get("designs", list(DESIGNS))
    if not isinstance(designs, list) or not designs or not all(isinstance(d, str) for d in designs):
        raise CaseError("designs", f"must be a non-empty list of names from {list(DESIGNS)} (got {show(designs)})")
    for d in designs:
        if d not in DESIGNS:
            raise CaseError("designs", f"unknown design {show(d)}; choose from {', '.join(DESIGNS)}")
    rules.designs(designs)
    return designs


def parse_case(data: dict) -> Case:
    """Validate a parsed case (dict from TOML) and build its inputs: every key's type and range
    (cases.schema), then the rules between keys (cases.rules), before any stage runs."""
    refuse_unknown(data, "", TOP_LEVEL, "top-level key")
    if "gear" not in data:
        raise CaseError("gear", "missing [gear] table (module_mm, z_f, z_c, w0, ha, hf, rim_thickness_mm)")
    g = _section(data, GEAR)
    rules.gear(g)
    gear = Gear(**as_fields(GEAR, g))
    p = _section(data, PROFILE)
    rules.profile(p, gear)
    a = _section(data, ANALYSIS)
    rules.analysis(a, gear)
    inputs = SynthesisInputs(gear, Modification(**as_fields(PROFILE, p, Modification)),
                             analysis=AnalysisSettings(**as_fields(ANALYSIS, a)), designs=tuple(_designs(data)),
                             **as_fields(PROFILE, p))
    for k in ("name", "description"):
        if not isinstance(data.get(k, ""), str):
            raise CaseError(k, f"must be a string (got {show(data[k])})")
    fea = parse_fea_presets(data, gear)
    return Case(data.get("name", "case"), inputs, parse_mesh(data, gear), fea.pop(None), fea, data,
                parse_paper(data))


def _material(f: dict, name: str) -> Material:
    section = f"fea.{name}"
    t = _table(f, name, section)
    refuse_unknown(t, section, MATERIAL.names)
    v = read(t, section, MATERIAL)
    return Material(v["E_mpa"], v["nu"])


def _levels(v: Any, field: str = "fea.torque_levels") -> tuple[float, ...]:
    """Torque levels: positive fractions of torque_nm including 1.0, solved in the given order."""
    fix = "write fractions of torque_nm in load order, e.g. [0.25, 0.5, 1.0, 2.0]"
    if not isinstance(v, list) or not v or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and 0 < x <= 10 for x in v):
        raise CaseError(field, f"must be a list of numbers in (0, 10] (got {show(v)}); {fix}")
    if 1.0 not in v or len(set(v)) != len(v):
        raise CaseError(field, f"must contain 1.0 (the requested torque) once, each level once (got {show(v)}); {fix}")
    return tuple(float(x) for x in v)


def parse_fea(data: dict) -> FEASettings:
    """The ``[fea]`` table: load, bodies, contact and solver inputs (all optional)."""
    return parse_fea_presets(data)[None]


def parse_fea_presets(data: dict, gear: Gear | None = None) -> dict[str | None, FEASettings]:
    """``[fea]`` (key None) and, per mesh preset, ``[fea.<preset>]``: the keys of ``[fea]`` that
    differ for that preset (a finer mesh wants a tighter gap tolerance), the rest inherited."""
    f = _table(data, "fea")
    refuse_unknown(f, "fea", [*FEA.names, *MATERIALS, *PRESETS])
    materials = {name: _material(f, name) for name in MATERIALS}
    base = {k: v for k, v in f.items() if k not in PRESETS and k not in MATERIALS}
    out = {None: _fea_settings(base, "fea", None, materials, gear)}
    for preset in PRESETS:
        if preset not in f:
            continue
        over = _table(f, preset, f"fea.{preset}")
        refuse_unknown(over, f"fea.{preset}", FEA.names)
        out[preset] = _fea_settings({**base, **over}, f"fea.{preset}", over, materials, gear)
    return out


def _fea_settings(f: dict, section: str, named: dict | None, materials: dict, gear: Gear | None) -> FEASettings:
    """FEASettings from the keys ``f``; errors name ``section`` for the keys in ``named``
    (all of them when None) and ``fea`` for the inherited ones."""
    def where(key):
        return section if named is None or key in named else "fea"

    values = {}
    for key in FEA.keys:
        v = read(f, where(key.name), FEA, [key.name])[key.name]
        values[key.name] = _levels(v, f"{where(key.name)}.{key.name}") if key.name == "torque_levels" and \
            key.name in f else v
    if gear is not None:
        rules.fea(values, gear, where)
    fs, cs = materials["flexspline"], materials["circular_spline"]
    if values["submodels"] and values["friction"] > 0 and (fs.E, fs.nu) != (cs.E, cs.nu):
        # elastically alike bodies (Dundurs' beta = 0) keep a contact's normal pressure whatever
        # its shear traction, so a frictionless patch resolves it; unlike ones do not
        raise CaseError(f"{where('submodels')}.submodels", "submodels are frictionless, which resolves the "
                        "pressure of a frictional contact only between bodies of the same E and nu: set "
                        "fea.submodels = false, fea.friction = 0 or the same material for both bodies")
    return FEASettings(**as_fields(FEA, values), submodel=SubmodelSettings(**as_fields(FEA, values, SubmodelSettings)),
                       **materials)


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
    refuse_unknown(table, section, known, "figure")
    return {k: _paper_value(f"{section}.{k}", v) for k, v in table.items()}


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


MAX_CASE_BYTES = 1 << 20  # a case file is a few kB; this bounds what the parser is given


def _decode(raw: bytes, path: Path) -> str:
    """The text of a case file: UTF-8 (a BOM allowed), or a CaseError saying what it is instead."""
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise CaseError("CASE", f"{path} is UTF-16 text; save it as UTF-8")
    if b"\x00" in raw:
        raise CaseError("CASE", f"{path} is a binary file, not a TOML case file")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = raw[:e.start].count(b"\n") + 1
        raise CaseError("CASE", f"{path} is not UTF-8 text (byte 0x{raw[e.start]:02x} on line {line}); "
                                "save it as UTF-8") from None


def load_case(path: str | Path) -> Case:
    """Read and validate a TOML case file; every failure to read it is a CaseError on CASE."""
    from .paths import check_length

    path = Path(path)
    check_length(path, "CASE")
    try:
        if not path.is_file():
            raise CaseError("CASE", f"no such case file: {path}")
        if path.stat().st_size > MAX_CASE_BYTES:
            raise CaseError("CASE", f"{path} is larger than {MAX_CASE_BYTES >> 20} MiB; a case file is a few kB")
        raw = path.read_bytes()
    except OSError as e:
        raise CaseError("CASE", f"cannot read {path}: {e.strerror or e}") from None
    text = _decode(raw, path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise CaseError("CASE", f"{path} is not valid TOML: {e}") from None
    except RecursionError:
        raise CaseError("CASE", f"{path} nests arrays or tables too deep for a case file") from None
    except ValueError as e:  # an integer literal beyond Python's digit limit
        raise CaseError("CASE", f"{path} holds a value that cannot be read: {e}") from None
    return parse_case(data)
