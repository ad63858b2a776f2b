"""Calibrating an unstated input on one design: solve it for a published figure.

The paper gives the traditional design's peak contact pressure but not the torque that made it.
:func:`calibrate` finds the input value (the torque by default) at which the design's computed
figure equals the target on log(figure) against log(input), where a contact pressure is about
a power of the load: from the bracket's low end a first step along the power law of
``calibrate.exponent`` (0.5, Hertz line contact), then secant steps through the last two
points, regula falsi where a secant would leave the iterates' bracket of the target; every step
stays inside ``calibrate.bracket``.
Every evaluation is a variant of the study with that design alone; the last one, at the
calibrated value, is run with every design of the study, so the others' figures are predictions;
it starts from the calibrating design's solve at that value instead of repeating it.
"""

from __future__ import annotations

import math
from dataclasses import replace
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

    def at(x: float, kind: str = "calibrate") -> Variant:
        """The variant at ``x``: the calibrating design alone while calibrating, every design once calibrated."""
        return study.variant(((cal.input, x),), kind, designs=(cal.design,) if kind == "calibrate" else None,
                             where="calibrate")

    def figure(x: float) -> float | None:
        v = at(x)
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

    def best(points: list[list[float]]) -> list[float]:
        return min(points, key=lambda p: abs(math.log(p[1] / cal.target)))

    lo, hi = (_rounded(b) for b in cal.bracket)
    if figure(lo) is None:
        return records, summary
    below = above = None  # the nearest iterates under and over the target, once there are both
    while not done(best(iterates)[1]) and len(iterates) < cal.max_runs:
        (x1, y1), f1 = iterates[-1], math.log(iterates[-1][1] / cal.target)
        if len(iterates) == 1:  # one point: the power law of cal.exponent through it
            x = x1 * math.exp(-f1 / cal.exponent)
        else:  # the secant through the last two points (log-log), towards the target
            x0, y0 = iterates[-2]
            slope = math.log(y1 / y0) / math.log(x1 / x0) if x1 != x0 else 0.0
            x = x1 * math.exp(-f1 / (slope if slope > 0 else cal.exponent))
        if below and above and not min(below[0], above[0]) < x < max(below[0], above[0]):
            # a secant out of the bracket: regula falsi between its ends
            (xa, ya), (xb, yb) = below, above
            fa, fb = math.log(ya / cal.target), math.log(yb / cal.target)
            x = math.exp(math.log(xa) - fa * (math.log(xb) - math.log(xa)) / (fb - fa))
        x = _rounded(min(max(x, lo), hi))
        if any(x == p[0] for p in iterates):
            if not (below and above):
                summary["reason"] = (f"the target {cal.target:g} is not reached within calibrate.bracket "
                                     f"[{lo:g}, {hi:g}] (the figure is {y1:g} at {x1:g}); widen the bracket")
                return records, summary
            break  # the iterates' rounding is the resolution
        y = figure(x)
        if y is None:
            return records, summary
        points = [p for p in iterates if p[1] < cal.target], [p for p in iterates if p[1] >= cal.target]
        below = max(points[0], key=lambda p: p[1]) if points[0] else None
        above = min(points[1], key=lambda p: p[1]) if points[1] else None
    x_best, y_best = best(iterates)
    summary["value"] = x_best
    summary["converged"] = done(y_best)
    if not summary["converged"]:
        summary["reason"] = (f"closest {cal.figure} {y_best:g} after {len(iterates)} runs, "
                             f"{100 * (y_best / cal.target - 1):+.2f} % off the target")
    say(f"calibration: {cal.input} = {x_best:g}; every design there")
    final = replace(at(x_best, "calibrated"), start_from=at(x_best).name)
    records.update(run([final]))
    summary["variant"] = final.name
    return records, summary
