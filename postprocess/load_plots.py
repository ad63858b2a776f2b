"""Figures of how the load is carried: the share of the torque per tooth, the torque sweep.

Inputs are solved designs read back by :func:`postprocess.design_result.load_design` and the
torque sweep of their summaries. Figures are drawn on matplotlib's Agg canvas through
:func:`common.plotstyle.new_figure` (no pyplot state, no screen) and written atomically by
:func:`common.plotstyle.save_png`; every ``plot_*`` function writes one PNG and returns its path.
Angles are those of :mod:`postprocess.design_result`: from the major axis (+y), in [-90, 270) deg.

Units: N m for torques, MPa for pressures, percent of the torque for load shares, deg for angles.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.ticker import MultipleLocator

from common.plotstyle import design_colour, new_figure, save_png

from .design_result import DesignResult, angle_windows, most_loaded, tooth_angles
from .summary import LevelSummary


# -- load share ----------------------------------------------------------------------------
def plot_load_share(designs: dict[str, DesignResult], path: str | os.PathLike) -> Path:
    """Share of the torque per tooth (%) against the tooth's angle (deg), both designs on one axes.

    A tooth's angle is the mean angle of its contact points (:func:`tooth_angles`); teeth of the
    load share without a contact point are left out. Lines join neighbouring teeth only. The
    angle axis is broken into the zones with contact like the contact map's
    (:func:`angle_windows`).

    Parameters
    ----------
    designs : dict of str to DesignResult
        The solved designs; each one's ``load_share`` gives the shares.
    path : path-like
        PNG file to write; returned.
    """
    windows = angle_windows(designs)
    fig = new_figure(12.0, 5.5)
    axes = fig.subplots(1, len(windows), sharey=True, squeeze=False, width_ratios=[hi - lo for lo, hi in windows])[0]
    for k, (name, d) in enumerate(designs.items()):
        angles = tooth_angles(d)
        share = {t: v for t, v in d.load_share.items() if t in angles}
        teeth = sorted(share, key=lambda t: angles[t])
        a = np.array([angles[t] for t in teeth])
        v = 100.0 * np.array([share[t] for t in teeth])
        # break the line between teeth that are not neighbours: a gap of more than 1.5 tooth
        # pitches, the pitch taken as the smallest spacing found
        step = np.diff(a)
        pitch = float(step.min()) if step.size else 1.0
        cut = np.nonzero(step > 1.5 * pitch)[0] + 1
        a_line, v_line = np.insert(a, cut, np.nan), np.insert(v, cut, np.nan)
        top = most_loaded(share, 1)
        label = (f"{name}: {len(teeth)} teeth, largest {100 * share[top[0]]:.2f} % (tooth {top[0]})"
                 if top else f"{name}: no tooth in contact")
        c = design_colour(name, k)
        for ax, (lo, hi) in zip(axes, windows):
            ax.plot(a_line, v_line, "-", color=c, lw=1.0)
            ax.plot(a, v, "o", color=c, ms=4, label=label)
    for ax, (lo, hi) in zip(axes, windows):
        ax.set_xlim(lo, hi)
        ax.xaxis.set_major_locator(MultipleLocator(10.0))
        ax.grid(True, lw=0.3, alpha=0.5)
    axes[0].set_ylim(bottom=0.0)
    axes[0].set_ylabel("share of the torque (%)")
    axes[-1].legend(fontsize=8, loc="upper right")
    fig.supxlabel("tooth angle from the major axis (deg), mean of its contact points; the axis is broken "
                  "where no tooth is in contact", fontsize=10)
    fig.suptitle("Load share per tooth")
    return save_png(fig, path)


# -- torque sweep --------------------------------------------------------------------------
def plot_sweep(sweep: dict[str, list[dict]], path: str | os.PathLike) -> Path:
    """Torque sweep: peak pressures and teeth in contact against the applied torque, both designs.

    Parameters
    ----------
    sweep : dict of str to list of dict
        Per design, the JSON of one :class:`postprocess.summary.LevelSummary` per solved torque,
        with at least ``torque_nm`` (N m), ``peak_contact_pressure_mpa``,
        ``peak_flank_pressure_mpa`` (MPa) and ``teeth_in_contact``.
    path : path-like
        PNG file to write.

    Returns
    -------
    Path
    """
    fig = new_figure(12.0, 5.0)
    ax_p, ax_n = fig.subplots(1, 2)
    for k, (name, runs) in enumerate(sweep.items()):
        levels = sorted((LevelSummary.from_json(r) for r in runs), key=lambda r: r.torque_nm)
        T = [r.torque_nm for r in levels]
        c = design_colour(name, k)
        ax_p.plot(T, [r.peak_contact_pressure_mpa for r in levels], "-o", color=c, ms=4,
                  label=f"{name}: peak (tip edges included)")
        ax_p.plot(T, [r.peak_flank_pressure_mpa for r in levels], "--s", color=c, ms=4, mfc="none",
                  label=f"{name}: peak away from the flank edges")
        hz = [(t, r.hertz_peak_mpa) for t, r in zip(T, levels) if r.hertz_peak_mpa is not None]
        if hz:  # the resolution-free figure (postprocess.hertz)
            ax_p.plot(*zip(*hz), ":^", color=c, ms=4, label=f"{name}: Hertz peak of the bands")
        ax_n.plot(T, [r.teeth_in_contact for r in levels], "-o", color=c, ms=4, label=name)
    ax_p.set_xlabel("applied torque (N m)")
    ax_p.set_ylabel("contact pressure (MPa)")
    ax_p.set_title("Peak contact pressure")
    ax_n.set_xlabel("applied torque (N m)")
    ax_n.set_ylabel("teeth in contact")
    ax_n.set_title("Teeth in contact")
    ax_n.yaxis.get_major_locator().set_params(integer=True)
    for ax in (ax_p, ax_n):
        ax.set_xlim(left=0.0)
        ax.set_ylim(bottom=0.0)
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.legend(fontsize=8)
    fig.suptitle("Torque sweep")
    return save_png(fig, path)
