"""The comparison with the paper as the report's leading table: a row per figure, text per design.

:func:`comparison_rows` turns :func:`postprocess.compare.compare`'s output into :class:`Row`
objects, in :data:`postprocess.compare.FIGURES` order, whose cells hold display text: the
computed value, the paper's, and the deviation (computed minus paper, in the figure's unit, with
the percentage of the paper value for scalar figures; intervals end by end, in deg). The report
(:mod:`postprocess.report`) escapes the text and lays the rows out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .compare import FIGURES, Figure, span_text


@dataclass
class Cell:
    """One design's three columns of a row, as display text."""

    computed: str = ""
    paper: str = ""
    deviation: str = ""


@dataclass
class Row:
    """One row of the comparison table: the figure (label and unit) and a cell per design."""

    figure: str
    cells: dict[str, Cell]
    swg_only: bool = False
    overall: bool = False


def format_value(value: Any, kind: str, digits: int) -> str:
    """Display text of a figure's value: numbers to ``digits`` decimals, intervals as a-b lists."""
    if value is None:
        return ""
    if kind == "text":
        return str(value)
    if kind == "intervals":
        return ", ".join(span_text(i, digits) for i in value) if value else "none"
    return f"{value:.{digits}f}"


def format_deviation(entry: dict, digits: int) -> str:
    """Display text of an entry's deviation: ``+1.23 MPa (+0.9 %)`` or ``-0.014 / +0.206`` per interval."""
    dev = entry.get("deviation")
    note = entry.get("note", "")
    if dev is None:
        return ""
    if entry["kind"] == "intervals":
        text = "; ".join(f"{a:+.{digits}f} / {b:+.{digits}f}" for a, b in dev) or ("match" if not note else "")
        return "; ".join(t for t in (text, note) if t)
    text = f"{dev:+.{digits}f}"
    if entry.get("deviation_percent") is not None:
        text += f" ({entry['deviation_percent']:+.1f} %)"
    return text


def _label(fig: Figure) -> str:
    # counts read as counts: "teeth in mesh (teeth)" says nothing
    text = f"{fig.label} ({fig.unit})" if fig.unit and fig.unit != "teeth" else fig.label
    return f"{text}, swg only" if fig.swg_only else text


def comparison_rows(comparison: dict) -> list[Row]:
    """The rows of the report's leading table, in :data:`FIGURES` order.

    Parameters
    ----------
    comparison : dict
        :func:`compare`'s output.

    Returns
    -------
    list of Row
        Per-design figures give a cell per design; overall figures (increase, reduction) sit in
        the candidate's cell, the baseline's reading "baseline", as in the paper's table.
    """
    by_key = {(e["name"], e["design"]): e for e in comparison["figures"]}
    names = comparison["designs"]
    rows = []
    for fig in FIGURES:
        cells = {}
        if fig.scope == "design":
            for name in names:
                e = by_key.get((fig.name, name))
                if e is not None:
                    paper = format_value(e["paper"], fig.kind, fig.digits) or e.get("paper_statement", "")
                    cells[name] = Cell(format_value(e["computed"], fig.kind, fig.digits), paper,
                                       format_deviation(e, fig.digits))
        else:
            e = by_key.get((fig.name, None))
            if e is None:
                continue
            cells[comparison["baseline"]] = Cell("baseline", "" if fig.swg_only else "baseline", "")
            cells[comparison["candidate"]] = Cell(format_value(e["computed"], fig.kind, fig.digits),
                                                  format_value(e["paper"], fig.kind, fig.digits),
                                                  format_deviation(e, fig.digits))
        rows.append(Row(_label(fig), cells, fig.swg_only, fig.scope == "overall"))
    return rows

