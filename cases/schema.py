"""The case schema: every key of every table with its type, unit, range and the reason for it.

One :class:`Key` per TOML key, one list per table. Defaults are not repeated here: they are read
from the dataclass the key fills (``owner``: :class:`synthesis.pipeline.SynthesisInputs`,
:class:`meshing.model.MeshSettings`, :class:`fea.gear.gear_model.FEASettings`, ...), so a key with
no default there is required. Adding a key is one line in its table. Ranges that depend on other
keys (the addendum inside the rim, tolerances in order) are the cross-field rules of
:mod:`cases.rules`; ``python -m cases.schema`` prints the tables as markdown (docs/case-keys.md).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass
from typing import Any, Iterable

from common.errors import InputError
from fea.core.material import STEEL
from fea.gear.gear_model import FEASettings
from fea.gear.submodel import SubmodelSettings
from meshing.model import MeshSettings
from synthesis.gear import Gear
from synthesis.pipeline import AnalysisSettings, SynthesisInputs
from synthesis.addenda import Modification


class CaseError(InputError):
    """Invalid case input: ``field`` is the dotted TOML key, the message says how to fix it."""


REQUIRED = object()
_NO_DEFAULT = object()
KIND_NAMES = {float: "a number", int: "an integer", str: "a string", bool: "true or false", list: "a list"}


@dataclass(frozen=True)
class Key:
    """One TOML key: ``kind`` and ``unit``, the range [lo, hi] (``lo_open``: lo excluded; None:
    unbounded), or the allowed ``choices``, and ``why`` that range. ``owner.attr`` is the
    dataclass field it fills (default: the key's name, the table's owner), whose default applies;
    ``default`` is for owners that have none (``REQUIRED``: the key must be given)."""

    name: str
    kind: type
    unit: str
    lo: float | None = None
    hi: float | None = None
    why: str = ""
    attr: str = ""
    owner: type | None = None
    choices: tuple = ()
    lo_open: bool = False
    hi_open: bool = False
    default: Any = _NO_DEFAULT

    @property
    def field(self) -> str:
        return self.attr or self.name


@dataclass(frozen=True)
class Table:
    """A TOML table: its keys, filling ``owner`` unless a key names its own."""

    name: str
    owner: type | None
    keys: tuple[Key, ...]

    def __getitem__(self, name: str) -> Key:
        return next(k for k in self.keys if k.name == name)

    @property
    def names(self) -> list[str]:
        return [k.name for k in self.keys]

    def default(self, key: Key) -> Any:
        """The key's default: from its owner dataclass, else ``key.default``; REQUIRED if none."""
        owner = key.owner or self.owner
        if owner is not None:
            f = {f.name: f for f in dataclasses.fields(owner)}[key.field]
            if f.default is not dataclasses.MISSING:
                return f.default
            if f.default_factory is not dataclasses.MISSING:
                return f.default_factory()
        return REQUIRED if key.default is _NO_DEFAULT else key.default


TOOTH = "a tooth is (ha + hf) m high"
GEAR = Table("gear", Gear, (
    Key("module_mm", float, "mm", 0.02, 10.0, "strain wave gears run modules of about 0.1 to 1 mm", attr="m"),
    Key("z_f", int, "", 20, 1000, "a double-wave gear needs 20 teeth at least; 1000 is a ratio of 500"),
    Key("z_c", int, "", 22, 1002, "the circular spline has z_f + 2 teeth (cases.rules)"),
    Key("w0", float, "", 0.5, 2.0, "the radial deformation coefficient of double-wave gears lies near 1"),
    Key("ha", float, "", 0.1, 1.0, "below 0.1 no addendum is left to mesh; h_a* of these gears is 0.5-0.8"),
    Key("hf", float, "", 0.1, 2.0, "the dedendum must exceed ha (cases.rules) and leave a rim under the root"),
    Key("rim_thickness_mm", float, "mm", 0.0, None, "0.1 m to 3 m (cases.rules)", attr="rim_thickness",
        lo_open=True),
))
PROFILE = Table("profile", SynthesisInputs, (
    Key("clearance_um", float, "um", 0.0, None, "the backlash-adjustment gap; at most 0.2 m (cases.rules)"),
    Key("modification_margin_um", float, "um", 0.0, None, "a fraction of a um; at most 0.01 m (cases.rules)",
        attr="margin_um", owner=Modification),
    Key("pitch_relief_um", float, "um", 0.0, None, "at most 0.1 m (cases.rules)", owner=Modification),
    Key("pitch_relief_theta_deg", float, "deg", 0.0, None, "rack parameter where the relief has faded; "
        "below the tip's (cases.rules)", owner=Modification, lo_open=True),
    Key("blend_um", float, "um", 0.0, None, "below half the addendum (cases.rules)", lo_open=True),
    Key("blend_min_radius_um", float, "um", 0.0, None, "below a tenth of the tooth height (cases.rules)",
        lo_open=True),
    Key("fs_tip_radius_um", float, "um", 0.0, None, "round of the FS tooth edge, 0 for a sharp one; an edge "
        "break, below 0.3 of the addendum (cases.rules)"),
    Key("cs_tip_radius_um", float, "um", 0.0, None, "round of the CS tooth edge, as fs_tip_radius_um"),
))
ANALYSIS = Table("analysis", AnalysisSettings, (
    Key("contact_tolerance_um", float, "um", 0.01, None, "far above the geometric accuracy (< 0.001 um); "
        "not above mesh_tolerance_um (cases.rules)"),
    Key("mesh_tolerance_um", float, "um", 0.01, None, "the loaded-contact threshold (3 um in the paper); "
        "at most 0.05 m, or every tooth counts as in mesh (cases.rules)"),
    Key("step_deg", float, "deg", 0.01, 1.0, "interval ends are refined by bisection to 1e-5 deg, so a finer "
        "sweep only costs time and memory; above 1 deg it misses meshing intervals"),
))
MESH = Table("mesh", MeshSettings, (
    Key("cs_outer_radius_mm", float, "mm", 0.0, None, "beyond the CS root circle by a rim, within twice it "
        "(cases.rules)", lo_open=True),
    Key("element_order", int, "", choices=(1, 2), why="3-node or 6-node triangles", attr="order"),
))
MESH_PRESET = Table("mesh.<preset>", MeshSettings, (
    Key("flank_size_um", float, "um", 0.0, None, "at most a quarter of the tooth height (cases.rules); the "
        "element estimate bounds it below", lo_open=True),
    Key("far_flank_size_um", float, "um", 0.0, None, "not below flank_size_um, at most a quarter tooth",
        lo_open=True),
    Key("coarse_size_um", float, "um", 0.0, None, "not below far_flank_size_um, at most the CS rim radius",
        lo_open=True),
    Key("rim_layers", int, "", 1, 100, "elements through the FS rim; 4 already carry its bending"),
    Key("refine_depth_um", float, "um", 0.0, None, "at most the tooth height (cases.rules)"),
    Key("grading", float, "", 0.0, 2.0, "size growth per unit distance; 0 would never grow", lo_open=True),
    Key("engage_clearance_um", float, "um", 0.0, None, "at most a module: beyond, every flank is engaging"),
    Key("curvature_elements", int, "", 3, 360, "per full turn: 3 is the least that follows a fillet"),
    Key("far_curvature_elements", int, "", 3, 360, "per full turn on the sides far from engagement"),
    Key("band_size_um", float, "um", 0.0, None, "0 switches band refinement off; at most flank_size_um"),
    Key("band_within_um", float, "um", 0.0, None, "at most engage_clearance_um (cases.rules)", lo_open=True),
    Key("band_reach_um", float, "um", 0.0, None, "at most the tooth height (cases.rules)", lo_open=True),
))
PENALTY = "softer lets the bodies sink into each other, stiffer leaves the system ill-conditioned"
FEA = Table("fea", FEASettings, (
    Key("torque_nm", float, "N m", 0.0, 1.0e4, "the largest strain wave gears carry a few thousand N m",
        lo_open=True),
    Key("face_width_mm", float, "mm", 0.01, 1000.0, "the plane-stress thickness of the teeth"),
    Key("plane", str, "", choices=("stress", "strain"), why="plane stress (face width) or plane strain"),
    Key("formulation", str, "", choices=("total_lagrangian", "small_strain"), why="of the flexspline"),
    Key("friction", float, "", 0.0, 1.0, "a Coulomb coefficient above 1 is not a lubricated steel flank"),
    Key("wave_generator_deflection_mm", float, "mm", 0.0, None, "default w0 m; below a quarter of the neutral "
        "radius (cases.rules)", lo_open=True),
    Key("wave_generator_penalty_mpa_per_mm", float, "MPa/mm", 1.0e2, 1.0e10, PENALTY,
        attr="wave_generator_penalty"),
    Key("flank_penalty_mpa_per_mm", float, "MPa/mm", 1.0e3, 1.0e11, PENALTY, attr="flank_penalty"),
    Key("penetration_tol_um", float, "um", 1.0e-4, 1.0, "far below the few-um clearances, above roundoff",
        hi_open=True),
    Key("contact_weighting", str, "", choices=("point", "node"), why="Gauss-point or mortar (node) rows"),
    Key("extrapolate_multipliers", bool, "", why="extrapolate the multiplier updates"),
    Key("krylov_directions", bool, "", why="Newton directions from Krylov iterations on an older LU"),
    Key("contact_search_um", float, "um", 1.0, None, "beyond the gaps that close under load, within a "
        "tooth pitch (cases.rules)", attr="search_um"),
    Key("newton_tol", float, "", 1.0e-12, 1.0e-3, "relative residual: roundoff stalls near 3e-9, above 1e-3 "
        "the state is not in equilibrium", attr="tol"),
    Key("max_newton_iterations", int, "", 1, 1000, "per load step", attr="max_iter"),
    Key("torque_levels", list, "", why="fractions of torque_nm in (0, 10], 1.0 once, in load order"),
    Key("submodels", bool, "", why="resolve the loaded bands by local submodels (fea.gear.submodel)"),
    Key("submodel_radius_um", float, "um", 5.0, 300.0, "far beyond a band (a few um), within a tooth",
        attr="radius_um", owner=SubmodelSettings),
    Key("submodel_band_size_um", float, "um", 0.005, 2.0, "elements over the band: five or more across it",
        attr="band_size_um", owner=SubmodelSettings),
    Key("submodel_band_reach_um", float, "um", 0.0, 50.0, "the band's fine zone beyond its global extent",
        attr="band_reach_um", owner=SubmodelSettings),
    Key("submodel_cut_size_um", float, "um", 0.1, 50.0, "about the global mesh's size at the cut",
        attr="cut_size_um", owner=SubmodelSettings),
    Key("submodel_penalty_mpa_per_mm", float, "MPa/mm", 1.0e5, 1.0e12, PENALTY, attr="penalty",
        owner=SubmodelSettings),
    Key("submodel_penetration_tol_um", float, "um", 1.0e-4, 0.1, "the converged gap tolerance",
        attr="penetration_tol_um", owner=SubmodelSettings),
    Key("submodel_fraction", float, "", 0.0, 1.0, "bands within this fraction of the peak are resolved",
        attr="fraction", owner=SubmodelSettings, lo_open=True),
    Key("submodel_match_force", bool, "", why="move the FS cut until the band carries the global band force",
        attr="match_force", owner=SubmodelSettings),
    Key("submodel_error_estimate", bool, "", why="two more solves per band (twice the band size, half the cut "
        "radius) give the peak's error", attr="error_estimate", owner=SubmodelSettings),
))
MATERIAL = Table("fea.flexspline", None, (
    Key("E_mpa", float, "MPa", 1.0e3, 1.0e6, "from stiff polymers (a few GPa) to carbide (0.7 TPa)",
        default=STEEL.E),
    Key("nu", float, "", 0.0, 0.5, "Poisson's ratio of an isotropic solid lies below 0.5", default=STEEL.nu,
        hi_open=True),
))
TABLES = (GEAR, PROFILE, ANALYSIS, MESH, MESH_PRESET, FEA, MATERIAL)


def show(v: Any, width: int = 40) -> str:
    """A value for a message, cut short (a 400-digit integer or a long list is not helpful)."""
    try:
        s = repr(v)
    except ValueError:  # an integer beyond Python's digit limit for str()
        return "a very long integer"
    return s if len(s) <= width else s[:width - 4] + " ..."


def refuse_unknown(table: dict, section: str, allowed: Iterable[str], what: str = "key") -> None:
    """CaseError for the first key of ``table`` not in ``allowed``, suggesting the nearest one."""
    allowed = list(allowed)
    for k in table:
        if k not in allowed:
            near = difflib.get_close_matches(str(k), allowed, n=1, cutoff=0.6)
            hint = f"did you mean `{near[0]}`?" if near else f"expected one of {', '.join(allowed)}"
            raise CaseError(f"{section}.{k}" if section else str(k), f"unknown {what}; {hint}")


def _interval(key: Key) -> str:
    lo = "-inf" if key.lo is None else f"{key.lo:g}"
    hi = "inf" if key.hi is None else f"{key.hi:g}"
    return f"{'(' if key.lo_open or key.lo is None else '['}{lo}, {hi}{')' if key.hi_open or key.hi is None else ']'}"


def value(table: dict, section: str, key: Key, default: Any) -> Any:
    """The typed, range-checked value of ``section.key`` (``default`` when absent)."""
    field = f"{section}.{key.name}"
    if key.name not in table:
        if default is REQUIRED:
            raise CaseError(field, f"missing; add `{key.name} = ...` to the [{section}] table")
        return default
    v = table[key.name]
    if key.kind is float and isinstance(v, int) and not isinstance(v, bool):
        try:
            v = float(v)
        except OverflowError:
            raise CaseError(field, f"is far too large (got {show(v)})") from None
    if key.kind is int and isinstance(v, float) and v.is_integer():
        raise CaseError(field, f"must be an integer (got {show(v)}); write it without a decimal point")
    if not isinstance(v, key.kind) or (isinstance(v, bool) and key.kind is not bool):
        raise CaseError(field, f"must be {KIND_NAMES[key.kind]} (got {show(v)})")
    if key.kind is float and not math.isfinite(v):
        raise CaseError(field, f"must be finite (got {show(v)})")
    if key.choices and v not in key.choices:
        raise CaseError(field, f"must be one of {', '.join(map(str, key.choices))} (got {show(v)})")
    if key.kind in (int, float):
        low = key.lo is not None and (v <= key.lo if key.lo_open else v < key.lo)
        high = key.hi is not None and (v >= key.hi if key.hi_open else v > key.hi)
        if low or high:
            unit = f" {key.unit}" if key.unit else ""
            raise CaseError(field, f"must lie in {_interval(key)}{unit} (got {show(v)}): {key.why}")
    return v


def read(data: dict, section: str, table: Table, only: Iterable[str] | None = None) -> dict[str, Any]:
    """``{key name: value}`` of every key of ``table`` (or those in ``only``) read from ``data``
    under the section name ``section`` (for messages), unknown keys refused first."""
    names = table.names if only is None else list(only)
    return {n: value(data, section, table[n], table.default(table[n])) for n in names}


def as_fields(table: Table, values: dict[str, Any], owner: type | None = None) -> dict[str, Any]:
    """The dataclass keyword arguments of ``values`` whose key fills ``owner`` (default the table's)."""
    owner = owner or table.owner
    return {table[n].field: v for n, v in values.items() if (table[n].owner or table.owner) is owner}


def markdown() -> str:
    """The tables as markdown: key, type, unit, default, range, reason."""
    lines = ["# Case keys", "", "Generated by `python -m cases.schema` from cases/schema.py; "
             "tests/test_case_schema.py checks it is current. Ranges that depend on other keys are "
             "the cross-field rules of cases/rules.py.", ""]
    for t in TABLES:
        name = "fea.flexspline] / [fea.circular_spline" if t is MATERIAL else t.name
        lines += [f"## [{name}]", "", "| key | type | unit | default | range | why |", "|---|---|---|---|---|---|"]
        for k in t.keys:
            d = t.default(k)
            d = "required" if d is REQUIRED else ("w0 m" if d is None else repr(d))
            rng = ", ".join(map(str, k.choices)) if k.choices else (_interval(k) if k.kind in (int, float) else "")
            lines.append(f"| `{k.name}` | {k.kind.__name__} | {k.unit} | {d} | {rng} | {k.why} |")
        lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":
    print(markdown(), end="")
