"""A study's results: one row per variant, the CSV and JSON, the plots and a self-contained HTML.

The rows come from the variants' records (``swg run --json`` of each derived case): the varied
inputs, every design's converged peak with its error estimate, Hertz peak, teeth in contact and
two-band teeth, the reduction with its error, the solve time. The HTML has one plot per varied
input (both peaks and the reduction against it, error bars), a tornado chart of the reduction's
sensitivity around the base case and, when the study calibrates an input, its iterates.
"""

from __future__ import annotations

import base64
import csv
import html
import json
import math
from pathlib import Path
from string import Template
from typing import Any

import numpy as np

from common.plotstyle import DESIGN_COLOURS, new_figure, save_png

from .summary import DESIGN, DesignSummary

QUEUED = "queued"  # the status of a variant not solved yet, in the outputs of a running study
# (column suffix, summary figure) of every design's columns
DESIGN_COLUMNS = (("peak_mpa", DESIGN.peak_contact_pressure_mpa),
                  ("peak_error_percent", DESIGN.peak_contact_pressure_error_percent),
                  ("hertz_peak_mpa", DESIGN.hertz_peak_mpa), ("teeth_in_contact", DESIGN.teeth_in_contact),
                  ("two_band_teeth", DESIGN.two_band_teeth), ("teeth_carrying_load", DESIGN.teeth_carrying_load),
                  ("root_max_principal_mpa", DESIGN.root_max_principal_mpa),
                  ("stiffness_nm_per_arcmin", DESIGN.torsional_stiffness_nm_per_arcmin),
                  ("peak_source", DESIGN.peak_contact_source))


def rows(records: dict[str, dict], inputs: dict[str, Any], designs: tuple[str, ...]) -> list[dict]:
    """One row per variant record. ``inputs``: varied input -> its base value (a variant that
    does not set an input has the base value there)."""
    out = []
    for name, rec in records.items():
        settings = dict(rec.get("settings", []))
        row = {"variant": name, "kind": rec.get("kind", ""), "status": rec.get("status", ""),
               "reason": rec.get("reason", ""), "preset": rec.get("preset", "")}
        row.update({k: settings.get(k, base) for k, base in inputs.items()})
        run = rec.get("run") or {}
        for d in designs:
            fea = DesignSummary.from_json(run.get("designs", {}).get(d, {}).get("fea", {}))
            row.update({f"{d}_{col}": getattr(fea, key) for col, key in DESIGN_COLUMNS})
            # the rigid teeth's count within 3 um, next to the FE counts
            row[f"{d}_planar_teeth_in_mesh"] = run.get("designs", {}).get(d, {}).get("planar", {}).get(
                "teeth_in_mesh_full")
        row["reduction_percent"] = run.get("stress_reduction_percent")
        row["reduction_error_percent"] = run.get("stress_reduction_error_percent")
        row["seconds"] = rec.get("seconds")
        out.append(row)
    return out


def write_csv(table: list[dict], path: Path) -> Path:
    """The rows as CSV (empty cells for missing figures)."""
    columns = list(dict.fromkeys(k for r in table for k in r))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, columns, restval="")
        w.writeheader()
        w.writerows({k: ("" if v is None else v) for k, v in r.items()} for r in table)
    return path


def _numeric(values: list) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _line(table: list[dict], name: str, base: Any) -> list[dict]:
    """The done rows of the base and of the one-at-a-time variants of ``name``, in input order."""
    rs = [r for r in table if r["status"] == "done" and (r["kind"] == "base" or
          (r["kind"] == "vary" and r["variant"].startswith(f"{name}=")))]
    return sorted(rs, key=lambda r: (r[name] if _numeric([r[name] for r in rs]) else str(r[name])))


def _x(rs: list[dict], name: str):
    vals = [r[name] for r in rs]
    if _numeric(vals):
        return np.array(vals, float), None
    return np.arange(len(vals), dtype=float), [str(v) for v in vals]


def _values(rs: list[dict], key: str) -> np.ndarray:
    """One figure of every row, NaN where it is missing."""
    return np.array([np.nan if r[key] is None else r[key] for r in rs], float)


def _series(ax, x: np.ndarray, y: np.ndarray, err: np.ndarray, colour: str, label: str) -> bool:
    """A line through the points: filled markers with error bars where the figure has an error
    estimate, open markers where it has none (a comparison that fell back to the global peaks).
    Returns whether any point is open."""
    known = ~np.isnan(err)
    ax.plot(x, y, "-", color=colour, label=label)
    ax.errorbar(x[known], y[known], yerr=err[known], fmt="o", capsize=3, color=colour)
    bare = ~known & ~np.isnan(y)
    ax.plot(x[bare], y[bare], "o", mfc="white", color=colour)
    return bool(bare.any())


def plot_input(table: list[dict], name: str, base: Any, designs: tuple[str, ...], paper_reduction: float | None,
               path: Path) -> Path | None:
    """Both peaks and the reduction against one varied input: error bars where a figure has its
    error estimate, open markers where it has none (the global peaks of a run whose submodels
    failed); the peaks on a log axis when they span more than a factor of 20."""
    rs = _line(table, name, base)
    if len(rs) < 2:
        return None
    x, labels = _x(rs, name)
    fig = new_figure(9.0, 3.4)
    ax1, ax2 = fig.subplots(1, 2)
    open_points, peaks = False, []
    for k, d in enumerate(designs):
        y = _values(rs, f"{d}_peak_mpa")
        peaks.append(y)
        open_points |= _series(ax1, x, y, _values(rs, f"{d}_peak_error_percent") * y / 100.0,
                               DESIGN_COLOURS.get(d, f"C{k}"), d)
    y = _values(rs, "reduction_percent")
    open_points |= _series(ax2, x, y, _values(rs, "reduction_error_percent"), "k", "swg")
    if open_points:  # a legend entry for the open markers, on both panels
        for ax in (ax1, ax2):
            ax.plot([], [], "o", mfc="white", color="0.4", label="no error estimate (global peaks)")
    finite = np.concatenate(peaks) if peaks else np.zeros(0)
    finite = finite[np.isfinite(finite) & (finite > 0)]
    if finite.size and finite.max() / finite.min() > 20:  # light and rated loads on one axis
        ax1.set_yscale("log")
    if paper_reduction is not None:
        ax2.axhline(paper_reduction, ls="--", color="tab:green", label=f"paper {paper_reduction:g} %")
    for ax, ylabel in ((ax1, "peak contact pressure (MPa)"), (ax2, "reduction of the peak (%)")):
        ax.set_xlabel(name)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.axvline(x[[r["kind"] == "base" for r in rs]][0], color="0.6", lw=0.8)
        if labels:
            ax.set_xticks(x, labels)
        elif x.min() > 0 and x.max() / x.min() > 20:
            ax.set_xscale("log")
        ax.legend(fontsize=8)
    return save_png(fig, path)


def sensitivity(table: list[dict], inputs: dict[str, Any]) -> list[dict]:
    """Per one-at-a-time input: the reduction at its lowest and highest value (the base case's
    among them), minus the base case's (percentage points), with their error estimates, sorted
    by the span, largest first. Where the base case's reduction has an error estimate, a value
    whose reduction has none (the global peaks of a run whose submodels failed) is left out and
    named in ``left_out``: a span never mixes converged figures with global ones."""
    base = [r for r in table if r["kind"] == "base" and r["status"] == "done" and r["reduction_percent"] is not None]
    if not base:
        return []
    r0 = base[0]["reduction_percent"]
    estimated = base[0]["reduction_error_percent"] is not None
    out = []
    for name, b in inputs.items():
        rs = [r for r in _line(table, name, b) if r["reduction_percent"] is not None]
        left_out = [r[name] for r in rs if estimated and r["reduction_error_percent"] is None]
        rs = [r for r in rs if not estimated or r["reduction_error_percent"] is not None]
        if len(rs) < 2:
            continue
        lo, hi = rs[0], rs[-1]
        out.append({"input": name, "low": lo[name], "high": hi[name], "base": b,
                    "at_low": lo["reduction_percent"] - r0, "at_high": hi["reduction_percent"] - r0,
                    "error_low": lo["reduction_error_percent"], "error_high": hi["reduction_error_percent"],
                    "left_out": left_out})
    return sorted(out, key=lambda s: -max(abs(s["at_low"]), abs(s["at_high"])))


def plot_tornado(sens: list[dict], base_reduction: float, path: Path) -> Path | None:
    """The reduction's change at each input's lowest and highest value, one bar pair per input,
    with the error estimates of those values' reductions."""
    if not sens:
        return None
    fig = new_figure(7.5, 0.55 * len(sens) + 1.4)
    ax = fig.subplots()
    y = np.arange(len(sens))[::-1]
    bars = {"error_kw": {"ecolor": "0.3", "capsize": 2, "lw": 0.8}}
    ax.barh(y, [s["at_low"] for s in sens], xerr=_values(sens, "error_low"), color="tab:blue",
            label="lowest value", **bars)
    ax.barh(y, [s["at_high"] for s in sens], xerr=_values(sens, "error_high"), color="tab:orange", alpha=0.8,
            label="highest value", **bars)
    labels = [f"{s['input']}\n{s['low']} .. {s['high']} (base {s['base']})"
              + (f"\nno converged figure at {', '.join(map(str, s['left_out']))}" if s["left_out"] else "")
              for s in sens]
    ax.set_yticks(y, labels, fontsize=8)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_xlabel(f"change of the reduction from the base case's {base_reduction:.2f} % (points)")
    ax.grid(alpha=0.3, axis="x")
    ax.legend(fontsize=8)
    return save_png(fig, path)


def plot_calibration(cal: dict, path: Path) -> Path | None:
    """The calibrated design's figure against the input at every iterate, log-log, and the target."""
    pts = np.array(cal.get("iterates") or [], float)
    if len(pts) < 2:
        return None
    fig = new_figure(5.5, 3.6)
    ax = fig.subplots()
    order = np.argsort(pts[:, 0])
    ax.loglog(pts[order, 0], pts[order, 1], "o-", color=DESIGN_COLOURS.get(cal["design"], "k"), label=cal["design"])
    ax.axhline(cal["target"], ls="--", color="tab:green", label=f"target {cal['target']:g}")
    if cal.get("value"):
        ax.axvline(cal["value"], color="0.5", lw=0.8)
    ax.set_xlabel(cal["input"])
    ax.set_ylabel(cal["figure"])
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return save_png(fig, path)


_PAGE = Template("""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>swg study: $name</title>
<style>body{font-family:sans-serif;max-width:75em;margin:1em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:.9em}th,td{border:1px solid #999;padding:.2em .4em}
th{background:#eee}td{font-family:monospace;text-align:right;white-space:nowrap}td.t{text-align:left}
img{max-width:100%;border:1px solid #ccc}.bad{color:#a00}</style></head>
<body><h1>swg study: $name</h1>
<p>$summary</p>
$calibration
$figures
<h2>Every variant</h2>
$table
</body></html>
""")


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _img(path: Path | None, caption: str) -> str:
    if path is None:
        return ""
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f'<figure><img src="data:image/png;base64,{data}" alt="{_e(caption)}"><figcaption>{_e(caption)}</figcaption></figure>'


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return _e(f"{v:.4g}" if math.isfinite(v) else "")
    return _e("" if v is None else v)


def _html_table(table: list[dict]) -> str:
    columns = list(dict.fromkeys(k for r in table for k in r))
    head = "".join(f"<th>{_e(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f'<td class="{"t" if isinstance(r.get(c), str) else ""}">{_cell(r.get(c))}</td>'
                                    for c in columns) + "</tr>\n" for r in table)
    return f"<table><tr>{head}</tr>\n{body}</table>"


def _calibration_html(cal: dict | None, table: list[dict], designs: tuple[str, ...], paper: dict) -> str:
    if not cal:
        return ""
    rows_ = [r for r in table if r["variant"] == cal.get("variant")]
    lines = [f"<h2>Calibration of {_e(cal['input'])}</h2>",
             f"<p>{_e(cal['input'])} solved for the {_e(cal['design'])} design's {_e(cal['figure'])} = "
             f"{cal['target']:g}: "]
    if cal.get("value") is None:
        lines.append(f'<span class="bad">not found: {_e(cal.get("reason"))}</span></p>')
    else:
        state = "converged" if cal.get("converged") else f'<span class="bad">not converged: {_e(cal.get("reason"))}</span>'
        lines.append(f"{_e(cal['input'])} = <b>{cal['value']:g}</b> ({state}, {len(cal['iterates'])} runs).</p>")
    if rows_ and rows_[0]["status"] == "done":
        r = rows_[0]
        items = []
        for d in designs:
            p, e = r[f"{d}_peak_mpa"], r[f"{d}_peak_error_percent"]
            ref = paper.get(d, {}).get(DESIGN.peak_contact_pressure_mpa)
            items.append(f"<li>{_e(d)}: {p:.2f} MPa" + (f" &plusmn; {e:.2f} %" if e is not None else "")
                         + (f" (paper {ref:g} MPa)" if ref is not None else "") + "</li>")
        red, err = r["reduction_percent"], r["reduction_error_percent"]
        if red is not None:
            ref = paper.get("stress_reduction_percent")
            items.append(f"<li>reduction {red:.2f} %" + (f" &plusmn; {err:.2f}" if err is not None else "")
                         + (f" (paper {ref:g} %)" if ref is not None else "") + "</li>")
        lines.append(f"<p>There, every design:</p><ul>{''.join(items)}</ul>")
    return "\n".join(lines)


def write_outputs(study: dict, records: dict[str, dict], calibration: dict | None, folder: Path) -> dict[str, Path]:
    """study.csv, study.json, study.html (and the plots) of a finished study into ``folder``.

    ``study``: name, case, preset, designs, inputs (varied input -> base value), paper (the base
    case's [paper] figures)."""
    designs, inputs, paper = tuple(study["designs"]), study["inputs"], study.get("paper", {})
    table = rows(records, inputs, designs)
    paths = {"csv": write_csv(table, folder / "study.csv")}
    sens = sensitivity(table, {k: v for k, v in inputs.items() if k in study.get("vary", inputs)})
    # the records (with their content keys) let another clone reuse these solves: swg study --reuse
    solved = {n: r for n, r in records.items() if r.get("status") != QUEUED}
    (folder / "study.json").write_text(json.dumps({**study, "rows": table, "sensitivity": sens,
                                                   "calibration": calibration, "records": solved},
                                                  indent=2, default=str) + "\n")
    paths["json"] = folder / "study.json"
    figs = []
    base = [r for r in table if r["kind"] == "base" and r["status"] == "done"]
    if base and base[0]["reduction_percent"] is not None:
        figs.append(_img(plot_tornado(sens, base[0]["reduction_percent"], folder / "tornado.png"),
                         "Sensitivity of the reduction to each input around the base case"))
    for k, name in enumerate(study.get("vary", {})):
        figs.append(_img(plot_input(table, name, inputs[name], designs, paper.get("stress_reduction_percent"),
                                    folder / f"input_{k}.png"), f"Peaks and reduction against {name}"))
    cal_html = _calibration_html(calibration, table, designs, paper)
    if calibration:
        cal_html += _img(plot_calibration(calibration, folder / "calibration.png"), "Calibration iterates")
    failed = [r for r in table if r["status"] not in ("done", QUEUED)]
    queued = sum(r["status"] == QUEUED for r in table)
    summary = (f"Base case {_e(study['case'])}, {_e(study['preset'])} preset: {len(table)} variants, "
               f"{len(table) - len(failed) - queued} solved, {len(failed)} failed"
               + (f", {queued} not solved yet (the study is running or was stopped)" if queued else "")
               + "".join(f'<br><span class="bad">{_e(r["variant"])}: {_e(r["reason"])}</span>' for r in failed))
    page = _PAGE.substitute(name=_e(study["name"]), summary=summary, calibration=cal_html,
                            figures="<h2>Inputs</h2>\n" + "\n".join(f for f in figs if f) if any(figs) else "",
                            table=_html_table(table))
    (folder / "study.html").write_text(page, encoding="utf-8")
    paths["html"] = folder / "study.html"
    return paths
