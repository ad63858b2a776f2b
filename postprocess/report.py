"""The self-contained HTML report of a ``swg run``: the paper comparison, pictures and details.

One file, readable offline: no external CSS, scripts or fonts, images embedded as base64 data
URIs. It is written to a temporary file in the target folder and moved into place at the end
(:func:`common.files.write_text_atomic`), so a failure part way (an unreadable image, a full
disk) leaves an earlier report untouched.

The page skeleton (head, CSS, the order of the sections) is the ``string.Template``
``postprocess/templates/report.html``, shipped as package data: ``$title`` and ``$summary``
take escaped text, ``$comparison``, ``$pictures``, ``$sweep``, ``$details`` and ``$notes`` the
sections' HTML. The repeated fragments (table rows, figures, section heads) are the small
templates below. ``string.Template`` does no escaping: every value from the run goes through
:func:`_e` before it is substituted, and only fragments built here are substituted unescaped.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
from collections.abc import Iterable, Iterator
from functools import cache
from importlib.resources import files
from pathlib import Path
from string import Template
from typing import Any

from common.files import write_text_atomic

from .compare import compare, find, pair, stress_reduction_percent
from .comparison_table import comparison_rows
from .report_rows import fea_rows, mesh_rows, number, planar_rows
from .summary import DesignSummary, LevelSummary

ImageSpec = Path | str | None | tuple[Path | str | None, str]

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

# The fragments. ``head``, ``sub``, ``rows``, ``cells``, ``attrs``, ``items`` and ``note`` take
# HTML built in this module, ``mime``, ``data`` and ``span`` values that need no escaping; every
# other placeholder takes text from the run, which the caller passes through _e.
_CELL = Template('<td class="n">${text}</td>')
_HEAD = Template("<th>${text}</th>")
_GROUP_HEAD = Template('<th colspan="${span}">${text}</th>')
_SECTION = Template("<h2>${title}</h2>\n")

_COMPARISON = Template(
    "<h2>Computed against the paper</h2>\n"
    '<table>\n<tr><th rowspan="2">figure</th>${head}</tr>\n<tr>${sub}</tr>\n${rows}</table>\n'
    "<p>Deviation: computed minus paper (percent of the paper value in brackets); intervals "
    "end by end, start / end, deg. Rows in italics are swg's own figures: the paper has none.</p>\n")
_COMPARISON_ROW = Template('<tr${attrs}><td class="f">${figure}</td>${cells}</tr>\n')

_FIGURE = Template('<figure><img src="data:${mime};base64,${data}" alt="${caption}">'
                   "<figcaption>${caption}</figcaption></figure>\n")
_MISSING = Template('<p class="na">${caption}: not available: ${reason}</p>\n')

_SWEEP = Template("<h2>Torque sweep</h2>\n"
                  '<table>\n<tr><th rowspan="2">torque (N m)</th>${head}</tr>\n<tr>${sub}</tr>\n'
                  "${rows}</table>\n${note}")
_SWEEP_ROW = Template("<tr>${cells}</tr>\n")
_SWEEP_NOTE = Template("<p>Reduction: 100 (${base} - ${cand}) / ${base} at the same torque.</p>\n")

_DESIGN = Template("<h3>${name}</h3>\n")
_KV_TABLE = Template("<h4>${title}</h4>\n<table>\n${rows}\n</table>\n")
_KV_ROW = Template('<tr><th class="k">${key}</th><td class="v">${value}</td></tr>')

_NOTES = Template("<h2>Notes</h2>\n<ul>\n${items}\n</ul>\n")
_NOTE = Template("<li>${text}</li>")


@cache
def _page() -> Template:
    """The page skeleton; read through importlib.resources, so an installed swg finds it too."""
    return Template((files(__package__) / "templates" / "report.html").read_text(encoding="utf-8"))


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _td(text: Any) -> str:
    """A numeric cell: monospace, right-aligned."""
    return _CELL.substitute(text=_e(text))


def _heads(texts: Iterable[str]) -> str:
    """Plain header cells, one per text."""
    return "".join(_HEAD.substitute(text=_e(t)) for t in texts)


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


def _title(run: dict) -> str:
    """The page's title and heading (text, not escaped)."""
    date = run.get("date") or _dt.date.today().isoformat()
    return f"swg: case {run.get('case', '?')}, preset {run.get('preset', '?')}, {date}"


# --- the comparison table -------------------------------------------------------------------

def _comparison_table(comparison: dict) -> str:
    names = comparison["designs"]
    head = "".join(_GROUP_HEAD.substitute(span=3, text=_e(n)) for n in names)
    rows = []
    for row in comparison_rows(comparison):
        cells = []
        for n in names:
            c = row.cells.get(n)
            cells += [_td(c.computed), _td(c.paper), _td(c.deviation)] if c else [_td("")] * 3
        # italics mark swg's own rows (the note below the table says so): no ", swg only" here
        rows.append(_COMPARISON_ROW.substitute(attrs=' class="swg"' if row.swg_only else "",
                                               figure=_e(row.figure.removesuffix(", swg only")),
                                               cells="".join(cells)))
    return _COMPARISON.substitute(head=head, sub=_heads(("computed", "paper", "deviation")) * len(names),
                                  rows="".join(rows))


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
    if path is not None:
        mime = _MIME.get(path.suffix.lower())
        if not path.exists():
            reason = f"no file {path.name}"
        elif mime is None and not path.is_dir():
            reason = f"{path.suffix or 'no'} is not an image type"
        else:
            data = base64.b64encode(path.read_bytes()).decode("ascii")
            return _FIGURE.substitute(mime=mime, data=data, caption=_e(caption))
    return _MISSING.substitute(caption=_e(caption), reason=_e(reason))


def _pictures(images: dict[str, ImageSpec]) -> Iterator[str]:
    """The picture sections, read one image at a time (lazily: a large report is streamed)."""
    groups: dict[str, list[str]] = {}
    for key in images:
        groups.setdefault(_section_of(key), []).append(key)
    for title in _ORDER:
        if title in groups:
            yield _SECTION.substitute(title=_e(title))
            for key in groups[title]:
                yield _figure(key, images[key])


# --- torque sweep -----------------------------------------------------------------------------

# the torque level a design was not solved at: every figure empty
_NO_LEVEL = LevelSummary.from_json({})


def _sweeps(run: dict, names: list[str]) -> dict[str, list[LevelSummary]]:
    return {n: [LevelSummary.from_json(s) for s in run["designs"][n].get("sweep") or []] for n in names}


def _levels(sweeps: dict[str, list[LevelSummary]]) -> list[float]:
    return sorted({round(float(s.torque_nm), 6) for levels in sweeps.values() for s in levels})


def _at(sweep: list[LevelSummary], torque: float) -> LevelSummary:
    for s in sweep:
        if round(float(s.torque_nm), 6) == torque:
            return s
    return _NO_LEVEL


def _mpa(x: Any) -> str:
    return "" if x is None else f"{float(x):.2f}"


def _reduction_at(b: float | None, c: float | None) -> str:
    return "" if b is None or c is None or b == 0 else f"{stress_reduction_percent(b, c):.2f}"


def _sweep_table(run: dict) -> str:
    names = list(run.get("designs", {}))
    sweeps = _sweeps(run, names)
    levels = _levels(sweeps)
    if not levels:
        return ""
    bc = pair(names)
    cols = ("peak (MPa)", "away from edges (MPa)", "teeth in contact", "two-band teeth")
    head = "".join(_GROUP_HEAD.substitute(span=len(cols), text=_e(n)) for n in names)
    head += _GROUP_HEAD.substitute(span=2, text=_e("reduction (%)")) if bc else ""
    sub = _heads(cols) * len(names) + (_heads(("peak", "away from edges")) if bc else "")
    rows = []
    for t in levels:
        at = {n: _at(sweeps[n], t) for n in names}
        cells = [_td(f"{t:.3f}")]
        for n in names:
            s = at[n]
            cells += [_td(_mpa(s.peak_contact_pressure_mpa)), _td(_mpa(s.peak_flank_pressure_mpa)),
                      _td(number(s.teeth_in_contact)), _td(number(s.two_band_teeth))]
        if bc:
            base, cand = at[bc[0]], at[bc[1]]
            cells += [_td(_reduction_at(base.peak_contact_pressure_mpa, cand.peak_contact_pressure_mpa)),
                      _td(_reduction_at(base.peak_flank_pressure_mpa, cand.peak_flank_pressure_mpa))]
        rows.append(_SWEEP_ROW.substitute(cells="".join(cells)))
    note = _SWEEP_NOTE.substitute(base=_e(bc[0]), cand=_e(bc[1])) if bc else ""
    return _SWEEP.substitute(head=head, sub=sub, rows="".join(rows), note=note)


# --- per-design details (rows from postprocess.report_rows) ------------------------------------

def _kv_table(title: str, rows: list[tuple[str, str]]) -> str:
    # rows with nothing to say (a figure this run did not produce) are left out
    body = "\n".join(_KV_ROW.substitute(key=_e(k), value=_e(v)) for k, v in rows if v.strip())
    return _KV_TABLE.substitute(title=_e(title), rows=body)


def _details(run: dict) -> str:
    out = [_SECTION.substitute(title=_e("Details per design"))]
    for name, d in run.get("designs", {}).items():
        out.append(_DESIGN.substitute(name=_e(name)))
        if d.get("fea"):
            out.append(_kv_table("FE model", fea_rows(DesignSummary.from_json(d["fea"]))))
        if d.get("mesh"):
            out.append(_kv_table("mesh", mesh_rows(d["mesh"])))
        if d.get("planar"):
            out.append(_kv_table("planar analysis (rigid teeth)", planar_rows(d["planar"])))
    return "".join(out)


def _notes(notes: list[str] | None) -> str:
    if not notes:
        return ""
    return _NOTES.substitute(items="\n".join(_NOTE.substitute(text=_e(n)) for n in notes))


# --- the document -----------------------------------------------------------------------------

def _comparison_of(run: dict) -> dict:
    # a run without a "paper" object still gets its computed columns
    if run.get("paper"):
        return run["paper"]
    designs = {n: {k: d.get(k, {}) for k in ("planar", "fea")} for n, d in run.get("designs", {}).items()}
    return compare(designs, {})


def _document(run: dict, images: dict[str, ImageSpec], notes: list[str] | None) -> str:
    comparison = _comparison_of(run)
    return _page().substitute(title=_e(_title(run)), summary=_e(_summary(run, comparison)),
                              comparison=_comparison_table(comparison), pictures="".join(_pictures(images)),
                              sweep=_sweep_table(run), details=_details(run), notes=_notes(notes))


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
    write_text_atomic(path, [_document(run, images, notes)])
    return path
