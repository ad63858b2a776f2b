"""The self-contained HTML report of a ``swg run``: the paper comparison, pictures and details.

One file, readable offline: no external CSS, scripts or fonts, images embedded as base64 data
URIs. It is written to a temporary file in the target folder and moved into place at the end
(:func:`common.files.write_text_atomic`), so a failure part way (an unreadable image, a full
disk) leaves an earlier report untouched. All text from the run is HTML-escaped.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from common.files import write_text_atomic

from .compare import compare, comparison_rows, find, pair, stress_reduction_percent

ImageSpec = Path | str | None | tuple[Path | str | None, str]

_STYLE = """
body { font-family: sans-serif; max-width: 80em; margin: 1em auto; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.92em; }
th, td { border: 1px solid #999; padding: 0.2em 0.5em; vertical-align: top; }
th { background: #eee; }
td.n { font-family: monospace; text-align: right; white-space: nowrap; }
td.f { min-width: 18em; }
td.v { font-family: monospace; }
th.k { text-align: left; font-weight: normal; }
tr.swg td { color: #555; font-style: italic; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #ccc; }
figcaption, p.na { font-size: 0.9em; color: #444; }
p.na { font-style: italic; }
"""

# Sections of the pictures, in report order: the first whose pattern occurs in the image key
# takes it. Planar plots first, so "contact_position" is not taken for a contact map.
_SECTIONS = (
    ("Planar analysis (rigid teeth)", ("tooth_pairs", "clearance", "contact_position", "planar")),
    ("Contact pattern", ("contact_map", "contact_pattern", "pattern")),
    ("Pressure along the flank", ("pressure",)),
    ("Load share", ("load_share", "share")),
    ("Sector renders", ("sector", "render")),
    ("Torque sweep", ("sweep",)),
)
_ORDER = ("Contact pattern", "Pressure along the flank", "Load share", "Sector renders", "Torque sweep",
          "Planar analysis (rigid teeth)", "Other figures")
_MIME = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".gif": "image/gif"}


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _num(x: Any, digits: int = 3) -> str:
    """Display text of a number (ints as ints), or of anything else as given; None is empty."""
    if x is None:
        return ""
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return f"{x:.{digits}f}"
    return str(x)


def _td(text: Any) -> str:
    """A numeric cell: monospace, right-aligned."""
    return f'<td class="n">{_e(text)}</td>'


# --- title and summary ----------------------------------------------------------------------

def _reduction(run: dict, comparison: dict) -> tuple[float | None, float | None]:
    """(computed, paper) stress reduction, percent; computed from compare() or the run's own."""
    e = find(comparison, "stress_reduction_percent")
    computed = e["computed"] if e else None
    if computed is None:
        computed = run.get("stress_reduction_percent")
    return computed, (e["paper"] if e else None)


def _summary(run: dict, comparison: dict) -> str:
    computed, paper = _reduction(run, comparison)
    bc = pair(comparison["designs"])
    paper_text = f"; the paper reports {paper:.2f} %" if paper is not None else ""
    if computed is None or bc is None:
        return f"No FE stress comparison in this run{paper_text}."
    verb = "below" if computed >= 0 else "above"
    where = [(n, (find(comparison, "peak_contact_region", n) or {}).get("computed")) for n in bc]
    open_ = [f"{n}: {w.split(',')[0]}" for n, w in where if w and not w.startswith("flank band")
             and "resolved by a submodel" not in w]
    caveat = (f" This is not a converged figure and no error band can be given: the mesh does not resolve "
              f"the peaks ({'; '.join(open_)}; see the first table).") if open_ else ""
    err = run.get("stress_reduction_error_percent")
    band = f" +- {err:.2f}" if err is not None and not open_ else ""
    return (f"The {bc[1]} design's peak contact pressure is {abs(computed):.2f}{band} % {verb} the {bc[0]} "
            f"design's (computed, preset {run.get('preset', '?')}){paper_text}.{caveat}")


def _head(run: dict, comparison: dict) -> str:
    date = run.get("date") or _dt.date.today().isoformat()
    title = f"swg: case {run.get('case', '?')}, preset {run.get('preset', '?')}, {date}"
    return (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n<title>{_e(title)}</title>\n'
            f"<style>{_STYLE}</style>\n</head>\n<body>\n<h1>{_e(title)}</h1>\n"
            f"<p>{_e(_summary(run, comparison))}</p>\n")


# --- the comparison table -------------------------------------------------------------------

def _comparison_table(comparison: dict) -> str:
    names = comparison["designs"]
    head = "".join(f'<th colspan="3">{_e(n)}</th>' for n in names)
    sub = "<th>computed</th><th>paper</th><th>deviation</th>" * len(names)
    out = ["<h2>Computed against the paper</h2>",
           '<table>\n<tr><th rowspan="2">figure</th>' + head + "</tr>\n<tr>" + sub + "</tr>"]
    for row in comparison_rows(comparison):
        cls = ' class="swg"' if row.swg_only else ""
        cells = []
        for n in names:
            c = row.cells.get(n)
            cells += [_td(c.computed), _td(c.paper), _td(c.deviation)] if c else [_td("")] * 3
        # italics mark swg's own rows (the note below the table says so): no ", swg only" here
        out.append(f"<tr{cls}><td class=\"f\">{_e(row.figure.removesuffix(', swg only'))}</td>{''.join(cells)}</tr>")
    out.append("</table>")
    out.append("<p>Deviation: computed minus paper (percent of the paper value in brackets); intervals "
               "end by end, start / end, deg. Rows in italics are swg's own figures: the paper has none.</p>")
    return "\n".join(out) + "\n"


# --- pictures ---------------------------------------------------------------------------------

def _section_of(key: str) -> str:
    k = key.lower()
    for title, patterns in _SECTIONS:
        if any(p in k for p in patterns):
            return title
    return "Other figures"


def _spec(key: str, value: ImageSpec) -> tuple[Path | None, str, str]:
    """(path or None, caption, reason it is missing) of an ``images`` value.

    The caption defaults to the key. ``(None, text)`` says why a picture was not produced (a
    render that failed): the text is then the reason, not a caption.
    """
    default = key.replace("_", " ")
    if isinstance(value, tuple):
        path, text = value
        if path is None:
            return None, default, text or "not produced in this run"
        return Path(path), text, ""
    return (Path(value) if value is not None else None), default, "not produced in this run"


def _figure(key: str, value: ImageSpec) -> str:
    """One embedded picture, or the line saying why it is not available.

    A path that exists but cannot be read (a directory, no permission) raises: that is a fault
    of the run, and the report is not written rather than silently incomplete.
    """
    path, caption, reason = _spec(key, value)
    if path is None:
        return f'<p class="na">{_e(caption)}: not available: {_e(reason)}</p>\n'
    if not path.exists():
        return f'<p class="na">{_e(caption)}: not available: no file {_e(path.name)}</p>\n'
    mime = _MIME.get(path.suffix.lower())
    if mime is None and not path.is_dir():
        return f'<p class="na">{_e(caption)}: not available: {_e(path.suffix or "no")} is not an image type</p>\n'
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img src="data:{mime};base64,{data}" alt="{_e(caption)}">'
            f"<figcaption>{_e(caption)}</figcaption></figure>\n")


def _pictures(images: dict[str, ImageSpec]) -> Iterator[str]:
    """The picture sections, read one image at a time (lazily: a large report is streamed)."""
    groups: dict[str, list[str]] = {}
    for key in images:
        groups.setdefault(_section_of(key), []).append(key)
    for title in _ORDER:
        if title in groups:
            yield f"<h2>{_e(title)}</h2>\n"
            for key in groups[title]:
                yield _figure(key, images[key])


# --- torque sweep -----------------------------------------------------------------------------

def _levels(run: dict, names: list[str]) -> list[float]:
    torques = {round(float(s["torque_nm"]), 6) for n in names for s in run["designs"][n].get("sweep") or []}
    return sorted(torques)


def _at(sweep: list[dict], torque: float) -> dict:
    for s in sweep:
        if round(float(s["torque_nm"]), 6) == torque:
            return s
    return {}


def _mpa(x: Any) -> str:
    return "" if x is None else f"{float(x):.2f}"


def _reduction_at(base: dict, cand: dict, key: str) -> str:
    b, c = base.get(key), cand.get(key)
    return "" if b is None or c is None or b == 0 else f"{stress_reduction_percent(b, c):.2f}"


def _sweep_table(run: dict) -> str:
    names = list(run.get("designs", {}))
    levels = _levels(run, names)
    if not levels:
        return ""
    bc = pair(names)
    cols = ("peak (MPa)", "away from edges (MPa)", "teeth in contact", "two-band teeth")
    head = "".join(f'<th colspan="{len(cols)}">{_e(n)}</th>' for n in names)
    red = '<th colspan="2">reduction (%)</th>' if bc else ""
    sub = "".join(f"<th>{_e(c)}</th>" for c in cols) * len(names)
    sub += "<th>peak</th><th>away from edges</th>" if bc else ""
    out = ["<h2>Torque sweep</h2>", '<table>\n<tr><th rowspan="2">torque (N m)</th>' + head + red + "</tr>",
           "<tr>" + sub + "</tr>"]
    for t in levels:
        at = {n: _at(run["designs"][n].get("sweep") or [], t) for n in names}
        cells = [_td(f"{t:.3f}")]
        for n in names:
            s = at[n]
            cells += [_td(_mpa(s.get("peak_contact_pressure_mpa"))), _td(_mpa(s.get("peak_flank_pressure_mpa"))),
                      _td(_num(s.get("teeth_in_contact"))), _td(_num(s.get("two_band_teeth")))]
        if bc:
            cells += [_td(_reduction_at(at[bc[0]], at[bc[1]], "peak_contact_pressure_mpa")),
                      _td(_reduction_at(at[bc[0]], at[bc[1]], "peak_flank_pressure_mpa"))]
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    if bc:
        out.append(f"<p>Reduction: 100 ({_e(bc[0])} - {_e(bc[1])}) / {_e(bc[0])} at the same torque.</p>")
    return "\n".join(out) + "\n"


# --- per-design details -----------------------------------------------------------------------

def _ids(x: Any) -> str:
    return ", ".join(str(i) for i in x) if x else "none"


def _hertz(fea: dict) -> str:
    """The bands' largest Hertz peak, its band and the FE peak there (postprocess.hertz)."""
    at = fea.get("hertz_peak_at")
    if not at:
        return "n/a"
    return (f"{_num(fea.get('hertz_peak_mpa'), 2)} (tooth {at['tooth']} {at['side']}, half-width "
            f"{_num(at['half_width_um'], 2)} um; FE peak of that band {_num(at['fe_peak_mpa'], 2)})")


def _von_mises(fea: dict) -> str:
    parts = [f"{body.replace('_', ' ')} {_num(v.get('max_von_mises_mpa'), 1)} MPa ({v.get('region', '?')})"
             for body, v in (fea.get("von_mises") or {}).items()]
    return "; ".join(parts) or _num(fea.get("max_von_mises_mpa"), 1)


def _torque(fea: dict) -> str:
    r, a = fea.get("reaction_torque_nm"), fea.get("applied_torque_nm")
    if r is None:
        return ""
    if not a:
        return f"{r:.3f}"
    return f"{r:.3f} (applied {a:.3f}, {100.0 * (r - a) / a:+.2f} %)"


def _fea_rows(fea: dict) -> list[tuple[str, str]]:
    peak_at = fea.get("peak_contact_at") or {}
    where = (f"tooth {peak_at.get('tooth')}, {peak_at.get('side')} flank, s = {_num(peak_at.get('s_mm'), 4)} mm"
             if peak_at else "")
    return [
        ("preset", _num(fea.get("preset"))),
        ("degrees of freedom", _num(fea.get("dofs"))),
        ("Newton iterations", _num(fea.get("newton_iterations"))
         + ("" if fea.get("converged", True) else " (not converged)")),
        ("solve time (s)", _num(fea.get("seconds"), 1)),
        ("reaction torque (N m)", _torque(fea)),
        ("max penetration (um)", _num(fea.get("max_penetration_um"), 4)),
        ("peak contact pressure (MPa)", _num(fea.get("peak_contact_pressure_mpa"), 2)),
        ("peak at", where),
        ("peak away from tip-edge contacts (MPa)", _num(fea.get("peak_flank_pressure_mpa"), 2)),
        ("Hertz peak of the most loaded band (MPa; its force and flank curvatures)", _hertz(fea)),
        ("teeth in contact", _num(fea.get("teeth_in_contact"))),
        ("teeth with two contact bands", f"{_num(fea.get('two_band_teeth'))}: {_ids(fea.get('two_band_tooth_ids'))}"),
        ("edge-contact teeth (tip corner)", _ids(fea.get("edge_contact_teeth"))),
        ("von Mises max, region", _von_mises(fea)),
    ]


def _spans(x: Any) -> str:
    return ", ".join(f"{a:.3f}–{b:.3f}" for a, b in x) if x else "none"


def _planar_rows(p: dict) -> list[tuple[str, str]]:
    rows = [
        ("meshing intervals (deg)", _spans(p.get("meshing_intervals_deg"))),
        ("active angle (deg)", _num(p.get("active_angle_deg"), 3)),
    ]
    for pairing, spans in (p.get("intervals_by_pairing_deg") or {}).items():
        if spans:
            rows.append((f"by pairing: {pairing.replace('_', ' ')} (deg)", _spans(spans)))
    rows += [
        ("teeth in mesh, sector / full circle",
         f"{_num(p.get('teeth_in_mesh_sector'))} / {_num(p.get('teeth_in_mesh_full'))}"),
        ("double-point meshing, phi1 (deg)", _spans(p.get("double_point_phi1_deg"))),
        ("re-entry meshing, flank stretches (mm)",
         f"{_num(p.get('reentry_count'))}: {_spans(p.get('reentry_flank_mm'))}"),
        ("min clearance (um) at phi1 (deg)",
         f"{_num(p.get('min_clearance_um'), 4)} at {_num(p.get('min_clearance_phi1_deg'))}"),
        ("backlash clearance (um)", _num(p.get("clearance_um"), 1)),
    ]
    for label, key in (("spline fit residual (um)", "fit_residual_um"),
                       ("conjugate action, phi1 (deg)", "conjugate_action_phi1_deg")):
        if key in p:
            rows.append((label, "; ".join(f"{k.replace('_', ' ')} {_fmt_any(v)}" for k, v in p[key].items())))
    return rows


def _fmt_any(v: Any) -> str:
    if isinstance(v, list) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v):
        return f"{v[0]:.3f}–{v[1]:.3f}"
    return f"{v:.2g}" if isinstance(v, float) else str(v)


def _mesh_rows(m: dict) -> list[tuple[str, str]]:
    fl = m.get("flank_element_um")
    return [
        ("nodes / elements", f"{_num(m.get('nodes'))} / {_num(m.get('elements'))} {m.get('element_type', '')}"),
        ("flank element (um)", f"{fl[0]:.2f}–{fl[1]:.2f}" if fl else ""),
        ("max flank deviation (um)", _num(m.get("max_flank_deviation_um"), 6)),
        ("min element quality (SICN)", _num(m.get("min_quality"), 3)),
        ("meshing time (s)", _num(m.get("seconds"), 1)),
    ]


def _kv_table(title: str, rows: list[tuple[str, str]]) -> str:
    # rows with nothing to say (a figure this run did not produce) are left out
    body = "\n".join(f'<tr><th class="k">{_e(k)}</th><td class="v">{_e(v)}</td></tr>'
                     for k, v in rows if v.strip())
    return f"<h4>{_e(title)}</h4>\n<table>\n{body}\n</table>\n"


def _details(run: dict) -> str:
    out = ["<h2>Details per design</h2>\n"]
    for name, d in run.get("designs", {}).items():
        out.append(f"<h3>{_e(name)}</h3>\n")
        if d.get("fea"):
            out.append(_kv_table("FE model", _fea_rows(d["fea"])))
        if d.get("mesh"):
            out.append(_kv_table("mesh", _mesh_rows(d["mesh"])))
        if d.get("planar"):
            out.append(_kv_table("planar analysis (rigid teeth)", _planar_rows(d["planar"])))
    return "".join(out)


def _notes(notes: list[str] | None) -> str:
    if not notes:
        return ""
    items = "\n".join(f"<li>{_e(n)}</li>" for n in notes)
    return f"<h2>Notes</h2>\n<ul>\n{items}\n</ul>\n"


# --- the document -----------------------------------------------------------------------------

def _comparison_of(run: dict) -> dict:
    # a run without a "paper" object still gets its computed columns
    if run.get("paper"):
        return run["paper"]
    designs = {n: {k: d.get(k, {}) for k in ("planar", "fea")} for n, d in run.get("designs", {}).items()}
    return compare(designs, {})


def _document(run: dict, images: dict[str, ImageSpec], notes: list[str] | None) -> Iterator[str]:
    comparison = _comparison_of(run)
    yield _head(run, comparison)
    yield _comparison_table(comparison)
    yield from _pictures(images)
    yield _sweep_table(run)
    yield _details(run)
    yield _notes(notes)
    yield "</body>\n</html>\n"


def write_report(run: dict, images: dict[str, ImageSpec], path: Path | str,
                 notes: list[str] | None = None) -> Path:
    """Write the run's HTML report.

    Parameters
    ----------
    run : dict
        The ``swg run --json`` object: ``case``, ``preset``, ``designs`` (per design ``planar``,
        ``mesh``, ``fea``, ``sweep``; any may be missing), ``stress_reduction_percent`` (%),
        ``paper`` (:func:`postprocess.compare.compare`'s output; computed here when absent) and
        optionally ``date`` (defaults to today).
    images : dict
        Picture key -> PNG path, ``None`` (not produced), ``(path, caption)`` or ``(None, reason)``
        (not produced, and why). Keys are grouped into sections by name (contact map, pressure,
        load share, sector/render, sweep, planar plots); a missing file is shown as such.
    path : Path or str
        The HTML file; its folder is created if missing.
    notes : list of str, optional
        Caveats, shown as bullet points at the end.

    Returns
    -------
    Path
        ``path``. On any failure (an image path that cannot be read, a full disk) nothing is
        replaced: an earlier report stays as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(path, _document(run, images, notes))
    return path
