"""The computed figures against the paper's: the figure table, values, deviations, reductions.

:data:`FIGURES` is the table of compared figures (label, unit, where swg reads each).
:func:`compare` pairs each figure swg computes (planar analysis of ``swg synth`` and the FE
summary of ``swg solve``) with the number the paper publishes for it (the case's ``[paper]``
table, :attr:`cases.case.Case.paper`) and returns the ``"paper"`` object of ``swg run --json``.
A figure the paper has no number for is still listed (paper value None), so the report shows
what swg computed beside the paper's figures; a figure swg has not computed (no FE run) has a
computed value of None.

Deviations are computed minus paper: absolute in the figure's unit, and relative (percent of the
paper value) for scalar figures whose unit is not itself a percentage. Intervals deviate end by
end, in deg. The stress reduction of the candidate design against the baseline
(:func:`stress_reduction_percent`, its error :func:`stress_reduction_error_percent`) is a figure
of the table and of ``swg run --json``. The rows of the report's leading table are made by
:mod:`postprocess.comparison_table`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .summary import DESIGN, DesignSummary

Interval = list[float]  # [start, end], deg


@dataclass(frozen=True)
class Figure:
    """One compared figure.

    ``name`` is the key in ``[paper.<design>]`` (``scope == "design"``) or ``[paper]``
    (``scope == "overall"``); ``kind`` is ``"number"``, ``"intervals"`` or ``"text"`` (swg's
    own words, no deviation); ``digits`` the
    decimals shown; ``statement`` the paper's words per design where it gives no number.
    """

    name: str
    label: str
    unit: str
    scope: str
    kind: str
    digits: int
    get: Callable[..., Any]
    swg_only: bool = False
    statement: dict[str, str] = field(default_factory=dict)


def _planar(key: str) -> Callable[..., Any]:
    return lambda d, **_: d.get("planar", {}).get(key)


def _summary(d: dict) -> DesignSummary:
    """The FE summary of a design's ``{"planar", "fea"}`` (every figure None without an FE run)."""
    return DesignSummary.from_json(d.get("fea") or {})


def _fea(name: str) -> Callable[..., Any]:
    return lambda d, **_: getattr(_summary(d), name)


def _primary(d: dict, **_) -> Any:
    # the paper's primary interval is addendum-on-addendum contact: swg's "primary" pairing
    return d.get("planar", {}).get("intervals_by_pairing_deg", {}).get("primary")


TIP_ROUND = "FS tip round"


def peak_region(d: dict, **_) -> str | None:
    """Where a design's headline peak sits, and whether it can be a converged figure.

    ``d`` is ``{"planar": ..., "fea": ...}``; the tip round's flank stretch comes from the planar
    summary (``flank_pieces_mm``), matched to the FE flank coordinate within 2 um.
    """
    f = _summary(d)
    at = f.peak_contact_at
    s = at.s_mm if at else None
    if s is None:
        return None
    rnd = (d.get("planar", {}).get("flank_pieces_mm") or {}).get("tip_round")
    on_round = bool(rnd) and rnd[0] - 2e-3 <= s <= rnd[1] + 2e-3
    if f.peak_contact_source == "submodel":
        err = f.peak_contact_pressure_error_percent
        return (f"{TIP_ROUND if on_round else 'flank band'}, s = {s:.4f} mm: resolved by a submodel"
                + (f" (+- {err:.2f} %)" if err is not None else ""))
    if at.side == "tip":
        return "FS tip land"
    if on_round:
        return f"{TIP_ROUND}, s = {s:.4f} mm: not resolved, Hertz does not hold"
    # an older summary may lack either figure: it then counts as 0 MPa
    if (f.peak_flank_pressure_mpa or 0.0) < (f.peak_contact_pressure_mpa or 0.0):
        return f"FS tip corner, s = {s:.4f} mm: edge contact, singular"
    return f"flank band, s = {s:.4f} mm"


def _engaged_percent(d: dict, z_f: int | None = None, **_) -> float | None:
    full = d.get("planar", {}).get("teeth_in_mesh_full")
    if full is None or not z_f:
        return None
    return 100.0 * full / z_f


def _increase(key: str, source: str) -> Callable[..., Any]:
    """Relative increase, percent, of ``key`` from the baseline design to the candidate."""
    def get(base: dict, cand: dict, **_) -> float | None:
        b, c = base.get(source, {}).get(key), cand.get(source, {}).get(key)
        return None if b is None or c is None or b == 0 else 100.0 * (c - b) / b
    return get


def _reduction(name: str) -> Callable[..., Any]:
    def get(base: dict, cand: dict, **_) -> float | None:
        b, c = getattr(_summary(base), name), getattr(_summary(cand), name)
        return None if b is None or c is None or b == 0 else stress_reduction_percent(b, c)
    return get


# The rows of the report's table, in order. Paper statements cite paper.txt by section.
FIGURES: tuple[Figure, ...] = (
    Figure("primary_intervals_deg", "primary meshing interval", "deg", "design", "intervals", 3, _primary),
    Figure("secondary_intervals_deg", "secondary meshing interval", "deg", "design", "intervals", 3,
           _planar("secondary_intervals_deg")),
    Figure("active_angle_deg", "total active angle", "deg", "design", "number", 2, _planar("active_angle_deg")),
    Figure("teeth_in_mesh_sector", "teeth in mesh, 90 deg sector", "teeth", "design", "number", 0,
           _planar("teeth_in_mesh_sector")),
    Figure("teeth_in_mesh_full", "teeth in mesh, full circle", "teeth", "design", "number", 0,
           _planar("teeth_in_mesh_full")),
    Figure("teeth_engaged_percent", "flexspline teeth engaged", "%", "design", "number", 1, _engaged_percent),
    Figure("teeth_in_mesh_increase_percent", "increase of teeth in mesh vs traditional", "%", "overall", "number", 1,
           _increase("teeth_in_mesh_sector", "planar")),
    # "Design Instance and Meshing Analysis", items 1 and 2: both phenomena, no numbers
    Figure("double_point_phi1_deg", "double-point meshing", "deg", "design", "intervals", 3,
           _planar("double_point_phi1_deg"), statement={"conjugate": "occurs (no number)"}),
    Figure("reentry_count", "re-entry meshing, flank stretches", "", "design", "number", 0,
           _planar("reentry_count"), statement={"conjugate": "occurs (no number)"}),
    Figure(DESIGN.peak_contact_pressure_mpa, "peak contact pressure", "MPa", "design", "number", 2,
           _fea(DESIGN.peak_contact_pressure_mpa)),
    Figure(DESIGN.peak_contact_pressure_error_percent, "error of the peak contact pressure", "%", "design", "number", 2,
           _fea(DESIGN.peak_contact_pressure_error_percent), swg_only=True),
    Figure("peak_contact_region", "where the peak sits", "", "design", "text", 0, peak_region, swg_only=True),
    Figure(DESIGN.peak_flank_pressure_mpa, "peak contact pressure away from tip-edge contacts", "MPa",
           "design", "number", 2, _fea(DESIGN.peak_flank_pressure_mpa), swg_only=True),
    # the resolution-free figure: the most loaded flank band's Hertz peak from its force and the
    # two flank curvatures (postprocess.hertz; docs/fea.md, "What the peak needs")
    Figure(DESIGN.hertz_peak_mpa, "Hertz peak of the most loaded flank band", "MPa", "design", "number", 2,
           _fea(DESIGN.hertz_peak_mpa), swg_only=True),
    Figure(DESIGN.teeth_in_contact, "teeth in contact (FE)", "teeth", "design", "number", 0,
           _fea(DESIGN.teeth_in_contact)),
    # load sharing as a gear designer reads it: teeth carrying >= 1 % of the contact force
    # (postprocess.results.LOAD_SHARE_THRESHOLD), beside the planar teeth in mesh above
    Figure(DESIGN.teeth_carrying_load, "teeth carrying 1 % of the load or more (FE)", "teeth", "design", "number", 0,
           _fea(DESIGN.teeth_carrying_load), swg_only=True),
    Figure(DESIGN.root_max_principal_mpa, "peak max principal stress, FS root fillets", "MPa", "design", "number", 1,
           _fea(DESIGN.root_max_principal_mpa), swg_only=True),
    Figure(DESIGN.torsional_stiffness_nm_per_arcmin, "FS torsional stiffness (upper half of the torque)", "N m/arcmin",
           "design", "number", 2, _fea(DESIGN.torsional_stiffness_nm_per_arcmin), swg_only=True),
    # "Finite Element Analysis and Contact Stress Validation": "On several teeth in the conjugate design"
    Figure(DESIGN.two_band_teeth, "teeth with two contact bands (FE)", "teeth", "design", "number", 0,
           _fea(DESIGN.two_band_teeth), statement={"conjugate": "several"}),
    Figure("stress_reduction_percent", "peak contact stress reduction vs traditional", "%", "overall", "number", 2,
           _reduction(DESIGN.peak_contact_pressure_mpa)),
    Figure("flank_stress_reduction_percent", "stress reduction away from tip-edge contacts", "%", "overall",
           "number", 2, _reduction(DESIGN.peak_flank_pressure_mpa), swg_only=True),
    Figure("hertz_stress_reduction_percent", "reduction of the bands' Hertz peak", "%", "overall", "number", 2,
           _reduction(DESIGN.hertz_peak_mpa), swg_only=True),
)

DESIGN_FIGURES = tuple(f.name for f in FIGURES if f.scope == "design")
OVERALL_FIGURES = tuple(f.name for f in FIGURES if f.scope == "overall")
BASELINE, CANDIDATE = "traditional", "conjugate"


# The global drive's share of the reduction's error, percentage points: the largest move of the
# reduction between the quick, paper and fine presets' drives of the submodels (3.48, 2.93, 3.42 %;
# docs/studies/submodel_drive.md). Both designs' headline bands gain force together under a
# finer drive, so the reduction moves far less than the two peaks' drive errors in quadrature.
REDUCTION_DRIVE_ERROR_POINTS = 0.55


def stress_reduction_error_percent(trad: dict, conj: dict) -> float | None:
    """Error (percentage points) of the stress reduction 100 (1 - c / t) from the two FE
    summaries. Where both carry their bands' own errors (``peak_contact_pressure_band_error_percent``,
    the submodels' mesh and cut), those add in quadrature, 100 (c / t) sqrt(b_c^2 + b_t^2), and
    the global drive's REDUCTION_DRIVE_ERROR_POINTS with them; otherwise the peaks' whole errors
    (``peak_contact_pressure_error_percent``) add as if independent. None unless both have one."""
    t, c = DesignSummary.from_json(trad), DesignSummary.from_json(conj)
    ratio = c.peak_contact_pressure_mpa / t.peak_contact_pressure_mpa
    bt, bc = t.peak_contact_pressure_band_error_percent, c.peak_contact_pressure_band_error_percent
    if bt is not None and bc is not None:
        return float(np.hypot(ratio * np.hypot(bt, bc), REDUCTION_DRIVE_ERROR_POINTS))
    et, ec = t.peak_contact_pressure_error_percent, c.peak_contact_pressure_error_percent
    if et is None or ec is None:
        return None
    return float(ratio * (et ** 2 + ec ** 2) ** 0.5)


def stress_reduction_percent(trad_peak: float, conj_peak: float) -> float:
    """Reduction of the peak contact stress, percent of the traditional peak.

    Parameters
    ----------
    trad_peak, conj_peak : float
        Peak contact pressure of the traditional (baseline) and conjugate design, MPa.

    Returns
    -------
    float
        ``100 (trad_peak - conj_peak) / trad_peak``, %; negative when the conjugate peak is higher.
    """
    if trad_peak == 0:
        raise ValueError("the traditional peak is zero: no reduction can be stated")
    return 100.0 * (trad_peak - conj_peak) / trad_peak


def pair(names: list[str]) -> tuple[str, str] | None:
    """(baseline, candidate) design names: traditional and conjugate, else the first two."""
    if BASELINE in names and CANDIDATE in names:
        return BASELINE, CANDIDATE
    return (names[0], names[1]) if len(names) >= 2 else None


def _overlap(a: Interval, b: Interval) -> float:
    return min(a[1], b[1]) - max(a[0], b[0])


def interval_deviation(computed: list[Interval], paper: list[Interval]) -> tuple[list[list[float]], str]:
    """Deviation of each paper interval's ends from its best-matching computed interval.

    Each paper interval is matched with the computed interval it overlaps most (or lies
    nearest to); computed intervals nobody matched are named in the note, so a count mismatch
    is not hidden.

    Returns
    -------
    deviations : list of [float, float]
        Per paper interval, [start, end] of computed minus paper, deg ([] when either side is empty).
    note : str
        Unmatched intervals, or "".
    """
    if not paper or not computed:
        if paper == computed:
            return [], ""
        what = "computed" if computed else "paper"
        other = "paper gives none" if computed else "swg computes none"
        return [], f"{other}; {what}: " + ", ".join(span_text(i, 3) for i in (computed or paper))
    used: set[int] = set()
    out = []
    for p in paper:
        j = max(range(len(computed)), key=lambda k: _overlap(computed[k], p))
        used.add(j)
        out.append([_round(computed[j][0] - p[0]), _round(computed[j][1] - p[1])])
    extra = [computed[k] for k in range(len(computed)) if k not in used]
    note = ("also computed: " + ", ".join(span_text(i, 3) for i in extra)) if extra else ""
    return out, note


def span_text(i: Interval, digits: int) -> str:
    """Display text of the interval ``i`` (deg): ``start–end`` to ``digits`` decimals."""
    return f"{i[0]:.{digits}f}–{i[1]:.{digits}f}"


def _round(x: float) -> float:
    # deviations of rounded inputs: drop float noise, keep 1e-6 of the unit
    return round(float(x), 6)


def _number_entry(computed: Any, paper: Any, unit: str) -> dict:
    if computed is None or paper is None:
        return {"deviation": None, "deviation_percent": None}
    dev = _round(computed - paper)
    pct = None if unit == "%" or paper == 0 else _round(100.0 * (computed - paper) / abs(paper))
    return {"deviation": dev, "deviation_percent": pct}


def _entry(fig: Figure, design: str | None, computed: Any, paper: Any) -> dict:
    e = {"name": fig.name, "label": fig.label, "design": design, "unit": fig.unit, "kind": fig.kind,
         "swg_only": fig.swg_only, "computed": computed, "paper": paper}
    if fig.kind == "text":
        e.update(deviation=None, deviation_percent=None)
    elif fig.kind == "intervals":
        if computed is None or paper is None:
            e.update(deviation=None, deviation_percent=None)
        else:
            dev, note = interval_deviation(computed, paper)
            e.update(deviation=dev, deviation_percent=None)
            if note:
                e["note"] = note
    else:
        e.update(_number_entry(computed, paper, fig.unit))
    if design is not None and design in fig.statement:
        e["paper_statement"] = fig.statement[design]
    return e


def compare(designs: dict[str, dict], paper: dict, z_f: int | None = None) -> dict:
    """Every figure of :data:`FIGURES`, computed against the paper's.

    Parameters
    ----------
    designs : dict
        ``{NAME: {"planar": <swg synth --json designs[NAME]>, "fea": <summary.json>}}``;
        either part may be missing (its figures are then computed as None).
    paper : dict
        The case's ``[paper]`` table: overall figures at the top, per-design figures in
        sub-tables named after the designs.
    z_f : int, optional
        Flexspline teeth, for the percentage of teeth engaged (omitted without it).

    Returns
    -------
    dict
        ``{"baseline", "candidate", "designs", "figures": [entry, ...]}``; an entry has ``name``,
        ``label``, ``design`` (None for overall figures), ``unit``, ``kind``, ``swg_only``,
        ``computed``, ``paper``, ``deviation`` (computed - paper, in ``unit``; per paper
        interval ``[start, end]`` in deg), ``deviation_percent`` (of the paper value; None for
        intervals and percentages) and optionally ``note`` and ``paper_statement``.
    """
    names = list(designs)
    bc = pair(names)
    figures = []
    for fig in FIGURES:
        if fig.scope == "design":
            for name in names:
                computed = fig.get(designs[name], z_f=z_f)
                figures.append(_entry(fig, name, computed, paper.get(name, {}).get(fig.name)))
        elif bc is not None:
            computed = fig.get(designs[bc[0]], designs[bc[1]])
            figures.append(_entry(fig, None, computed, paper.get(fig.name)))
    return {"baseline": bc[0] if bc else None, "candidate": bc[1] if bc else None,
            "designs": names, "figures": figures}


def find(comparison: dict, name: str, design: str | None = None) -> dict | None:
    """The entry of figure ``name`` (and ``design``; None for overall figures), or None."""
    for e in comparison.get("figures", []):
        if e["name"] == name and e["design"] == design:
            return e
    return None
