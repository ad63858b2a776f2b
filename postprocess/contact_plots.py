"""Figures of where and how hard the flanks touch: the contact-pattern map, pressure along the flank.

Inputs are solved designs read back by :func:`postprocess.design_result.load_design`, so the
figures can be redrawn without the FE model. Figures are drawn on matplotlib's Agg canvas
through :func:`common.plotstyle.new_figure` (no pyplot state, no screen) and written atomically
by :func:`common.plotstyle.save_png`; every ``plot_*`` function writes one PNG and returns its path.
Angles are those of :mod:`postprocess.design_result`: from the major axis (+y), in [-90, 270) deg.

Units: mm for the flank coordinate s (from the FS root along the flank), MPa for pressures, deg
for angles.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.ticker import MultipleLocator

from common.plotstyle import design_colour, new_figure, save_png

from .contact import MIN_FRACTION
from .design_result import DesignResult, angle_windows, most_loaded_teeth, tooth_angles

# marker per flank side: the side is told by the marker because the same flank coordinate s
# (root to tip) is used on both flanks
SIDE_MARKERS = {"right": "^", "left": "v", "tip": "D"}
RANK_STYLES = ("-", "--", ":", "-.")
RANK_MARKERS = ("o", "s", "^", "D")
CMAP = "viridis"
# the contact map's colour scale falls back to this percentile of all contact-point pressures
# when a summary lacks the away-from-edges peak
FALLBACK_PERCENTILE = 98.0


# -- contact map ---------------------------------------------------------------------------
def pressure_scale(designs: dict[str, DesignResult]) -> tuple[float, float, str]:
    """Common colour limits (MPa) of the contact map and how the top was chosen.

    The top is the largest away-from-edges peak (``peak_flank_pressure_mpa``) of the designs:
    the few tip-edge points above it are singular (their value grows with mesh refinement)
    and would squeeze every ordinary band into the bottom colour. If a summary lacks that
    figure, the top is the 98th percentile of all designs' contact-point pressures. The
    bottom is ``MIN_FRACTION`` (2 %) of the top, postprocess.contact's threshold of a contact
    point, so the logarithmic scale spans the loads that count as contact.

    Returns
    -------
    (vmin, vmax, note) : float, float, str
        ``note`` says what the top is, for the colourbar label.
    """
    pressures = np.concatenate([d.pressure_mpa for d in designs.values()] + [np.zeros(0)])
    flank = [d.fea.peak_flank_pressure_mpa for d in designs.values()]
    if designs and all(f is not None and f > 0 for f in flank):
        vmax, note = float(max(flank)), "largest away-from-edges peak"
    elif pressures.size:
        vmax, note = float(np.percentile(pressures, FALLBACK_PERCENTILE)), f"{FALLBACK_PERCENTILE:g}th percentile"
    else:
        vmax, note = 1.0, "no contact"
    if pressures.size:
        vmax = min(vmax, float(pressures.max()))
    vmax = max(vmax, 1e-6)
    return MIN_FRACTION * vmax, vmax, note


def contact_map_figure(designs: dict[str, DesignResult]) -> Figure:
    """The contact-pattern map (see :func:`plot_contact_map`) as an unsaved figure.

    Every panel's scatter uses the one :class:`~matplotlib.colors.LogNorm` that the colourbar
    shows (``fig.axes[i].collections[j].norm``).
    """
    n = max(len(designs), 1)
    windows = angle_windows(designs)
    fig = new_figure(14.0, 3.3 * n + 1.0)
    axes = fig.subplots(n, len(windows), sharex="col", sharey=True, squeeze=False,
                        width_ratios=[hi - lo for lo, hi in windows])
    vmin, vmax, note = pressure_scale(designs)
    norm = LogNorm(vmin=vmin, vmax=vmax)
    mappable = None
    s_max = max([float(d.s_mm.max()) for d in designs.values() if d.s_mm.size] + [0.1])
    for row, (name, d) in zip(axes, designs.items()):
        for ax, (lo, hi) in zip(row, windows):
            mappable = _contact_points(ax, d, norm, vmax, lo, hi) or mappable
            _tooth_axis(ax, d, lo, hi)
            ax.set_xlim(lo, hi)
            ax.xaxis.set_major_locator(MultipleLocator(10.0))
            ax.grid(True, lw=0.3, alpha=0.5)
        peak, teeth = d.fea.peak_flank_pressure_mpa, d.fea.teeth_in_contact
        row[0].set_title(f"{name}: {len(np.unique(d.tooth)) if teeth is None else teeth} teeth in "
                         f"contact, away-from-edges peak {peak if peak is not None else float('nan'):.0f} MPa, "
                         f"edge-contact teeth {d.edge_teeth}", fontsize=9, loc="left")
        row[0].set_ylabel("s on the FS flank (mm from the root)\nmarker: flank side")
        handles = {}
        for ax in row:
            for h, lab in zip(*ax.get_legend_handles_labels()):
                handles.setdefault(lab, h)
        if handles:
            row[-1].legend(handles.values(), handles.keys(), fontsize=7, loc="upper right")
    axes[0, 0].set_ylim(0.0, 1.08 * s_max)
    fig.supxlabel("angle of the contact point from the major axis (deg), degrees(arctan2(x, y));"
                  " the axis is broken where no tooth is in contact", fontsize=10)
    if mappable is None:  # no contact anywhere: still show the (nominal) scale
        from matplotlib.cm import ScalarMappable

        mappable = ScalarMappable(norm=norm, cmap=CMAP)
    fig.colorbar(mappable, ax=axes.ravel().tolist(), extend="max", pad=0.01,
                 label=f"contact pressure (MPa), log scale, one for all panels;\n"
                       f"top {vmax:.0f} MPa = {note}; points above it ringed")
    fig.suptitle("Contact pattern on the flexspline flanks (contact Gauss points; tooth ids on top)")
    return fig


def _contact_points(ax, d: DesignResult, norm, vmax: float, lo: float, hi: float):
    """Scatter of one design's contact points within the angles [lo, hi] (deg), a marker per
    flank side; returns a mappable (None when no point is drawn)."""
    a = d.angle_deg
    window = (a >= lo) & (a <= hi)
    mappable = None
    for side, marker in SIDE_MARKERS.items():
        m = window & (d.side == side)
        if not m.any():
            continue
        order = np.argsort(d.pressure_mpa[m])  # high pressures drawn last, on top
        label = f"{side} flank" if side != "tip" else "tip land (s from its right end)"
        mappable = ax.scatter(a[m][order], d.s_mm[m][order], c=d.pressure_mpa[m][order], norm=norm, cmap=CMAP,
                              marker=marker, s=16, lw=0, label=label)
    hot = window & (d.pressure_mpa > vmax)
    if hot.any():
        ax.scatter(a[hot], d.s_mm[hot], s=50, facecolors="none", edgecolors="k", lw=0.8,
                   label=f"above the colour scale (max {d.pressure_mpa.max():.0f} MPa)")
    return mappable


def _tooth_axis(ax, d: DesignResult, lo: float, hi: float, *, spacing_deg: float = 4.0) -> None:
    """Tooth ids along the top edge, sparsely: the edge-contact teeth and multiples of 5.

    A label closer than ``spacing_deg`` to one already placed is dropped (edge-contact teeth
    are placed first), so neighbouring ids do not print over each other.
    """
    angles = {t: a for t, a in tooth_angles(d).items() if lo <= a <= hi}
    wanted = [t for t in d.edge_teeth if t in angles] + sorted(t for t in angles if t % 5 == 0)
    placed: list[int] = []
    for t in wanted:
        if t not in placed and all(abs(angles[t] - angles[p]) >= spacing_deg for p in placed):
            placed.append(t)
    top = ax.secondary_xaxis("top")
    top.set_xticks([angles[t] for t in placed], [str(t) for t in placed], fontsize=7)
    top.tick_params(length=2, pad=1)


def plot_contact_map(designs: dict[str, DesignResult], path: str | os.PathLike) -> Path:
    """Contact-pattern map of the designs, one panel each, one shared colour scale.

    x: angle (deg) of each contact Gauss point from the major axis, in [-90, 270), tooth ids
    along the top; y: flank coordinate s (mm from the FS root); marker: flank side (right,
    left, tip land); colour: contact pressure (MPa) on one logarithmic scale for all panels,
    topped at the designs' largest away-from-edges peak (:func:`pressure_scale`); the singular
    tip-edge points above it are ringed.

    The designs' panels are stacked with a shared angle axis so that the same tooth lines up in
    all of them; the angle axis is broken into the zones that hold contact (:func:`angle_windows`).

    Parameters
    ----------
    designs : dict of str to DesignResult
    path : path-like
        PNG file to write.

    Returns
    -------
    Path
    """
    return save_png(contact_map_figure(designs), path)


# -- pressure along the flank --------------------------------------------------------------
def plot_flank_pressure(designs: dict[str, DesignResult], path: str | os.PathLike, teeth: int = 3) -> Path:
    """Contact pressure (MPa) along the flank s (mm) of each design's ``teeth`` most loaded teeth.

    Most loaded: largest ``load_share`` (:func:`most_loaded_teeth`). One colour per design,
    line style and marker per rank (the two teeth of the gear's two meshing zones carry nearly
    the same load and draw the same curve: the markers keep both visible); each flank with
    contact is one line through its Gauss points. Tip-land points are left out: their s runs
    along the tip land, not along the flank.

    Parameters
    ----------
    designs : dict of str to DesignResult
    path : path-like
        PNG file to write.
    teeth : int
        Number of teeth per design.

    Returns
    -------
    Path
    """
    fig = new_figure(11.0, 6.0)
    ax = fig.add_subplot()
    for k, (name, d) in enumerate(designs.items()):
        c = design_colour(name, k)
        share = d.load_share
        for rank, t in enumerate(most_loaded_teeth(d, teeth)):
            style, marker = RANK_STYLES[rank % len(RANK_STYLES)], RANK_MARKERS[rank % len(RANK_MARKERS)]
            size = 9 if rank % 2 == 0 else 4  # a hollow large marker around a small filled one
            for side in ("right", "left"):
                m = (d.tooth == t) & (d.side == side)
                if not m.any():
                    continue
                o = np.argsort(d.s_mm[m])
                edge = ", edge contact" if t in d.edge_teeth else ""
                label = f"{name}: #{rank + 1} tooth {t}, {side} flank ({100 * share[t]:.1f} % of the torque{edge})"
                ax.plot(d.s_mm[m][o], d.pressure_mpa[m][o], ls=style, marker=marker, ms=size,
                        mfc="none" if rank % 2 == 0 else c, color=c, lw=1.2, zorder=3 + rank, label=label)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("s on the FS flank (mm from the root)")
    ax.set_ylabel("contact pressure at the Gauss points (MPa)")
    ax.set_title(f"Pressure along the flank of the {teeth} most loaded teeth per design "
                 "(largest load share; line style and marker = rank)", fontsize=10)
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(fontsize=8)
    return save_png(fig, path)
