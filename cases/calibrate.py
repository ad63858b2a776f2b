"""Calibrating an unstated input on one design: solve it for a published figure.

The paper gives the traditional design's peak contact pressure but not the torque that made it.
:func:`calibrate` finds the input value (the torque by default) at which the design's computed
figure equals the target, by regula falsi (Illinois) on log(figure) against log(input): a
contact pressure grows about as a power of the load, so the iteration is nearly linear there.
Every evaluation is a variant of the study with that design alone; the last one, at the
calibrated value, is run with every design of the study, so the others' figures are predictions.
"""

from __future__ import annotations

import math
from typing import Callable

from .study import Study, Variant

SIGNIFICANT = 4  # digits of an iterate: reruns meet the same values (and keys)


def _rounded(x: float) -> float:
    return float(f"{x:.{SIGNIFICANT}g}")


def calibrate(study: Study, run: Callable[[list[Variant]], dict[str, dict]], say) -> tuple[dict[str, dict], dict]:
    """Solve ``study.calibration``; ``run`` runs variants and returns their records.

    Returns (records of every variant run, the calibration summary: input, design, figure,
    target, the iterates [[value, figure]], the calibrated value, converged, and why not)."""
    cal = study.calibration
    records: dict[str, dict] = {}
    iterates: list[list[float]] = []
    summary = {"input": cal.input, "design": cal.design, "figure": cal.figure, "target": cal.target,
               "iterates": iterates, "value": None, "converged": False, "reason": ""}

    def figure(x: float) -> float | None:
        v = study.variant(((cal.input, x),), "calibrate", designs=(cal.design,), where="calibrate")
        rec = run([v])[v.name]
        records[v.name] = rec
        if rec["status"] != "done":
            summary["reason"] = f"{cal.input} = {x:g}: {rec.get('reason', 'failed')}"
            return None
        y = rec["run"]["designs"][cal.design]["fea"][cal.figure]
        iterates.append([x, y])
        say(f"calibration: {cal.input} = {x:g} gives {cal.design} {cal.figure} {y:g} (target {cal.target:g})")
        return y

    def done(y: float) -> bool:
        return abs(y / cal.target - 1.0) <= cal.rtol

    lo, hi = (_rounded(b) for b in cal.bracket)
    ylo, yhi = figure(lo), None
    if ylo is not None:
        yhi = figure(hi)
    if ylo is None or yhi is None:
        return records, summary
    best = min(iterates, key=lambda p: abs(math.log(p[1] / cal.target)))
    a, fa = math.log(lo), math.log(ylo / cal.target)
    b, fb = math.log(hi), math.log(yhi / cal.target)
    if fa * fb > 0 and not done(best[1]):
        summary["reason"] = (f"the target {cal.target:g} is not between {ylo:g} ({cal.input} = {lo:g}) and "
                             f"{yhi:g} ({cal.input} = {hi:g}); widen calibrate.bracket")
        return records, summary
    while not done(best[1]) and len(iterates) < cal.max_runs:
        x = _rounded(math.exp(b - fb * (b - a) / (fb - fa)))
        if any(x == p[0] for p in iterates):  # the rounding is the resolution
            break
        y = figure(x)
        if y is None:
            return records, summary
        fc = math.log(y / cal.target)
        if fc * fb < 0:
            a, fa = b, fb
        else:
            fa /= 2.0  # Illinois: the retained end's weight halved, so it is not kept for ever
        b, fb = math.log(x), fc
        best = min(iterates, key=lambda p: abs(math.log(p[1] / cal.target)))
    summary["value"] = best[0]
    summary["converged"] = done(best[1])
    if not summary["converged"]:
        summary["reason"] = (f"closest {cal.figure} {best[1]:g} after {len(iterates)} runs, "
                             f"{100 * (best[1] / cal.target - 1):+.2f} % off the target")
    say(f"calibration: {cal.input} = {best[0]:g}; every design there")
    final = study.variant(((cal.input, best[0]),), "calibrated", where="calibrate")
    records.update(run([final]))
    summary["variant"] = final.name
    return records, summary
