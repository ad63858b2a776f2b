"""Study files: a base case and the inputs to vary, turned into derived cases (variants).

A study file (TOML) names its base case and what to vary::

    name = "paper_study"
    case = "paper.toml"            # relative to the study file
    preset = "quick"
    [set]                          # optional: keys set in every variant, the base included
    "fea.torque_levels" = [0.5, 1.0]
    [inputs]                       # optional: one name for keys that move together
    tip_radius_um = ["profile.fs_tip_radius_um", "profile.cs_tip_radius_um"]
    [vary]                         # one at a time around the base case
    "fea.torque_nm" = [11.0, 44.0]
    tip_radius_um = [2.0, 9.0]
    [[grid]]                       # every combination of its inputs
    "fea.friction" = [0.0, 0.15]
    "gear.rim_thickness_mm" = [0.35, 0.5]
    [calibrate]                    # an input solved for a target figure (cases.calibrate)
    input = "fea.torque_nm"

Every variant is the base case with some keys set; it is validated like any case file, so a
bad value fails before anything is solved, naming the study field and the case rule. Its
content key (the solve key of every design, the designs and the preset) names its results: a
rerun reuses every variant whose key matches.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from postprocess.summary import DESIGN

from .case import PRESETS, Case, CaseError, parse_case

__all__ = ["Calibration", "Study", "Variant", "folder_name", "load_study"]

TOP_LEVEL = ("name", "description", "case", "preset", "designs", "set", "inputs", "vary", "grid", "calibrate")
PRESET_INPUT = "preset"  # the one varied input that is not a case key


@dataclass(frozen=True)
class Variant:
    """One derived case: the base with ``settings`` ((input, value) pairs) applied."""

    name: str
    kind: str  # "base", "vary", "grid", "calibrate" (one design) or "calibrated" (all, at the value found)
    settings: tuple[tuple[str, Any], ...]
    preset: str
    designs: tuple[str, ...]
    data: dict = field(compare=False, hash=False, repr=False)
    # a variant whose design folders this one starts from (swg run reuses those whose keys match)
    start_from: str = field(default="", compare=False)

    @property
    def key(self) -> str:
        """Content key of the variant's results (cases.case.Case.key of the solve stage)."""
        case = parse_case(self.data)
        blob = json.dumps({"solve": case.key("solve", self.preset), "preset": self.preset,
                           "designs": list(self.designs)}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    @property
    def folder(self) -> str:
        """The variant's folder name under DIR/variants/."""
        return folder_name(self.name)


def folder_name(variant: str) -> str:
    """The folder of a variant's files under DIR/variants/."""
    return re.sub(r"[^A-Za-z0-9._=+-]", "_", variant)[:120]


@dataclass(frozen=True)
class Calibration:
    """Solve ``input`` for ``design``'s ``figure`` equal to ``target`` (log-log regula falsi)."""

    input: str
    design: str
    figure: str
    target: float
    bracket: tuple[float, float]
    rtol: float
    max_runs: int
    exponent: float = 0.5  # d log(figure) / d log(input) of the first step: p0 ~ sqrt(load), Hertz line contact


@dataclass
class Study:
    """A validated study: the base case, its variants' inputs and an optional calibration."""

    name: str
    case_path: Path
    base: Case
    preset: str
    designs: tuple[str, ...]
    inputs: dict[str, tuple[str, ...]]
    vary: dict[str, list]
    grids: list[dict[str, list]]
    calibration: Calibration | None = None
    description: str = ""
    fixed: dict[str, Any] = field(default_factory=dict)  # [set]

    def variant(self, settings: tuple[tuple[str, Any], ...], kind: str, designs: tuple[str, ...] | None = None,
                where: str = "vary") -> Variant:
        """The base case with ``settings`` applied, validated (CaseError on ``where``.input)."""
        data = copy.deepcopy(self.base.data)
        data["designs"] = list(designs or self.designs)
        preset = self.preset
        for path, value in self.fixed.items():
            _set(data, path, value)
        for name, value in settings:
            if name == PRESET_INPUT:
                preset = value
                continue
            for path in self.inputs.get(name, (name,)):
                _set(data, path, value)
        try:
            case = parse_case(data)
            case.mesh_preset(preset)
        except CaseError as e:
            shown = ", ".join(f"{n} = {_show(v)}" for n, v in settings)
            raise CaseError(f"{where}.{settings[0][0]}" if settings else "set",
                            f"the variant {shown} is not a valid case: {e}") from None
        label = "+".join(f"{n}={_show(v)}" for n, v in settings) or "base"
        prefix = {"calibrate": "calibrate-", "calibrated": "calibrated-"}.get(kind, "")
        return Variant(prefix + label, kind, settings, preset, tuple(data["designs"]), data)

    def variants(self) -> list[Variant]:
        """The base, every one-at-a-time value and every grid point, each derived case once
        (a value equal to the base's is the base)."""
        out = [self.variant((), "base")]
        for name, values in self.vary.items():
            out += [self.variant(((name, v),), "vary") for v in values]
        for k, grid in enumerate(self.grids):
            names = list(grid)
            out += [self.variant(tuple(zip(names, combo)), "grid", where=f"grid[{k}]")
                    for combo in itertools.product(*grid.values())]
        seen, unique = set(), []
        for v in out:
            if v.key not in seen:
                seen.add(v.key)
                unique.append(v)
        return unique

    def meta(self) -> dict:
        """What the study outputs need besides the records: name, case, preset, designs, the
        varied inputs with their base values, the base case's [paper] figures."""
        names = [*self.vary, *(k for g in self.grids for k in g), *([self.calibration.input] if self.calibration else [])]
        return {"name": self.name, "case": self.case_path.name, "preset": self.preset, "designs": list(self.designs),
                "vary": list(self.vary), "inputs": {n: self.base_value(n) for n in dict.fromkeys(names)},
                "paper": self.base.paper}

    def base_value(self, name: str) -> Any:
        """The base case's value of a varied input (the first key of a named group)."""
        if name == PRESET_INPUT:
            return self.preset
        path = self.inputs.get(name, (name,))[0]
        return self.fixed[path] if path in self.fixed else _get(self.base.data, path)


def _show(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _set(data: dict, path: str, value: Any) -> None:
    *tables, last = path.split(".")
    t = data
    for name in tables:
        t = t.setdefault(name, {})
        if not isinstance(t, dict):
            raise CaseError(path, f"{name} is not a table in the base case")
    t[last] = value


def _get(data: dict, path: str) -> Any:
    """The base case's value at ``path`` (None where the case leaves it to the default)."""
    t: Any = data
    for name in path.split("."):
        if not isinstance(t, dict) or name not in t:
            return None
        t = t[name]
    return t


def _flatten(table: dict, prefix: str = "") -> dict[str, Any]:
    """``{"fea": {"torque_nm": [..]}}`` (unquoted dotted keys) as ``{"fea.torque_nm": [..]}``."""
    flat = {}
    for k, v in table.items():
        if isinstance(v, dict):
            flat.update(_flatten(v, f"{prefix}{k}."))
        else:
            flat[f"{prefix}{k}"] = v
    return flat


def _values(table: dict, section: str, inputs: dict) -> dict[str, list]:
    out = {}
    for name, values in _flatten(table).items():
        where = f"{section}.{name}"
        if not isinstance(values, list) or not values:
            raise CaseError(where, "give a non-empty list of values, e.g. [11.0, 44.0]")
        if name == PRESET_INPUT and any(v not in PRESETS for v in values):
            raise CaseError(where, f"presets are {', '.join(PRESETS)}")
        if name != PRESET_INPUT and name not in inputs and "." not in name:
            raise CaseError(where, "name a case key as table.key (e.g. fea.torque_nm), "
                                   "or define the name in [inputs]")
        if len(set(map(str, values))) != len(values):
            raise CaseError(where, "gives a value twice; give each once")
        out[name] = values
    return out


def _calibration(t: Any, base: Case) -> Calibration | None:
    if t is None:
        return None
    if not isinstance(t, dict):
        raise CaseError("calibrate", "must be a table ([calibrate])")
    unknown = set(t) - {"input", "design", "figure", "target", "bracket", "rtol", "max_runs", "exponent"}
    if unknown:
        raise CaseError(f"calibrate.{sorted(unknown)[0]}", "is not a key of [calibrate] (input, design, figure, "
                                                          "target, bracket, rtol, max_runs, exponent)")
    design = t.get("design", "traditional")
    figure = t.get("figure", DESIGN.peak_contact_pressure_mpa)
    target = t.get("target", base.paper.get(design, {}).get(figure))
    if not isinstance(target, (int, float)) or isinstance(target, bool) or not target > 0:
        raise CaseError("calibrate.target", f"give the target {figure} (a positive number); the base case's "
                                            f"[paper.{design}] has none")
    bracket = t.get("bracket")
    if (not isinstance(bracket, list) or len(bracket) != 2 or not all(_positive(b) for b in bracket)
            or not bracket[0] < bracket[1]):
        raise CaseError("calibrate.bracket", "give [low, high], two positive values of the input, low < high")
    rtol, runs = t.get("rtol", 0.005), t.get("max_runs", 10)
    if not _positive(rtol) or rtol >= 0.5:
        raise CaseError("calibrate.rtol", "give a relative tolerance between 0 and 0.5, e.g. 0.005")
    if not isinstance(runs, int) or isinstance(runs, bool) or not 2 <= runs <= 50:
        raise CaseError("calibrate.max_runs", "give an integer from 2 to 50")
    exponent = t.get("exponent", 0.5)
    if not _positive(exponent) or exponent > 10:
        raise CaseError("calibrate.exponent", "give the figure's power of the input, a positive number "
                                              "(0.5 for a contact pressure against the load)")
    if not isinstance(t.get("input", "fea.torque_nm"), str):
        raise CaseError("calibrate.input", "name a case key, e.g. fea.torque_nm")
    return Calibration(t.get("input", "fea.torque_nm"), design, figure, float(target),
                       (float(bracket[0]), float(bracket[1])), float(rtol), runs, float(exponent))


def _positive(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0


def load_study(path: str | Path) -> Study:
    """Read and validate a study file; every problem is a CaseError naming the study field."""
    from .case import load_case

    path = Path(path)
    if not path.is_file():
        raise CaseError("STUDY", f"no such study file: {path}")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8-sig"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise CaseError("STUDY", f"{path} is not a valid TOML study file: {e}") from None
    unknown = set(data) - set(TOP_LEVEL)
    if unknown:
        raise CaseError(sorted(unknown)[0], f"is not a study key ({', '.join(TOP_LEVEL)})")
    if not isinstance(data.get("case"), str):
        raise CaseError("case", "name the base case file, relative to the study file (e.g. case = \"paper.toml\")")
    case_path = (path.parent / data["case"]).resolve()
    try:
        base = load_case(case_path)
    except CaseError as e:
        raise CaseError("case", f"{data['case']}: {e}") from None
    preset = data.get("preset", "quick")
    if preset not in PRESETS:
        raise CaseError("preset", f"is {preset!r}; presets are {', '.join(PRESETS)}")
    designs = data.get("designs", list(base.synthesis.designs))
    if not isinstance(designs, list) or not designs or not all(isinstance(d, str) for d in designs):
        raise CaseError("designs", "give a list of design names, e.g. [\"traditional\", \"conjugate\"]")
    inputs = {}
    for name, paths in data.get("inputs", {}).items():
        if not isinstance(paths, list) or not paths or not all(isinstance(p, str) and "." in p for p in paths):
            raise CaseError(f"inputs.{name}", "give a list of case keys as table.key")
        inputs[name] = tuple(paths)
    fixed = _flatten(data.get("set", {}))
    if any("." not in k for k in fixed):
        raise CaseError(f"set.{next(k for k in fixed if '.' not in k)}", "name a case key as table.key")
    vary = _values(data.get("vary", {}), "vary", inputs)
    grids = data.get("grid", [])
    if not isinstance(grids, list):
        raise CaseError("grid", "write each grid as [[grid]] with its inputs and values")
    grids = [_values(g, f"grid[{k}]", inputs) for k, g in enumerate(grids)]
    study = Study(str(data.get("name", path.stem)), case_path, base, preset, tuple(designs), inputs, vary, grids,
                  _calibration(data.get("calibrate"), base), str(data.get("description", "")), fixed)
    study.variants()  # every derived case validated before anything runs
    return study
