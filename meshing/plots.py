"""Picture of a mesh: a sector around the major axis and a zoom on an engaging flank."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection

from common.plotstyle import new_figure, save_png

COLOURS = ("tab:blue", "tab:red")  # FS, CS


def _edges(points: np.ndarray, tri: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Element edges as 3-point polylines (corner, mid-side node, corner): curved P2 edges."""
    t = tri[keep]
    if t.shape[1] == 6:
        segs = [t[:, [0, 3, 1]], t[:, [1, 4, 2]], t[:, [2, 5, 0]]]
    else:
        segs = [t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]
    return np.concatenate([points[s] for s in segs])


def _panel(ax, data, centre: np.ndarray, half: float, title: str) -> None:
    c = data.points[data.triangles[:, :3]].mean(axis=1)
    near = np.all(np.abs(c - centre) < 1.3 * half, axis=1)
    for b, colour in enumerate(COLOURS):
        keep = near & (data.body == b)
        ax.add_collection(LineCollection(_edges(data.points, data.triangles, keep), colors=colour,
                                         linewidths=0.3))
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")


def plot_sector(result, path: str | Path) -> Path:
    """Sector of about five teeth around +Y, and a zoom on the right flank of FS tooth 0.

    The FS (blue) is undeformed, so near the major axis its tooth 0 stands in CS tooth space 0
    (red) without touching; the FEA mounts it on the wave generator.
    """
    data = result.data
    s = result.summary
    fig = new_figure(13.0, 6.5)
    ax1, ax2 = fig.subplots(1, 2)
    R = np.hypot(*data.points.T)
    top = float(np.median(R[R > np.percentile(R, 5)]))
    _panel(ax1, data, np.array([0.0, top]), 0.75, f"{result.design}: sector at the major axis (FS blue, CS red)")
    # zoom on the FS pitch point of tooth 0's right flank
    fs_right = data.group("fs_t000_right")
    p = data.points[np.unique(fs_right)]
    pitch = p[np.argmin(np.abs(np.hypot(*p.T) - np.median(np.hypot(*p.T))))]
    _panel(ax2, data, pitch, 0.06, f"zoom: FS tooth 0 right flank, flank elements "
                                   f"{s['flank_element_um'][0]:.1f}-{s['flank_element_um'][1]:.1f} um")
    fig.suptitle(f"{s['elements']} {s['element_type']} elements, {s['nodes']} nodes, preset {s['preset']}, "
                 f"max flank deviation {s['max_flank_deviation_um']:.2g} um, min SICN {s['min_quality']:.2f}",
                 fontsize=10)
    return save_png(fig, path)
