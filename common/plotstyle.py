"""The figures' common style: resolution, design colours, an off-screen figure, atomic PNGs.

Figures are drawn on matplotlib's Agg canvas directly (:class:`matplotlib.figure.Figure` with
:class:`~matplotlib.backends.backend_agg.FigureCanvasAgg`): no screen is needed, pyplot's global
figure list is not touched and the process-wide backend is not switched.
"""

from __future__ import annotations

import os
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .files import atomic_target

DPI = 150
DESIGN_COLOURS = {"traditional": "tab:blue", "conjugate": "tab:red"}


def design_colour(name: str, k: int) -> str:
    """Colour of design ``name``, the ``k``-th drawn (from 0): its own in :data:`DESIGN_COLOURS`,
    else matplotlib's cycle colour ``C{k + 2}``."""
    return DESIGN_COLOURS.get(name, f"C{k + 2}")


def new_figure(width: float, height: float) -> Figure:
    """A constrained-layout figure of ``width`` x ``height`` inches on its own Agg canvas."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_png(fig: Figure, path: str | os.PathLike) -> Path:
    """Write ``fig`` as a PNG (dpi :data:`DPI`) atomically: a temporary file renamed onto ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_target(path) as tmp:
        fig.savefig(tmp, format="png", dpi=DPI)
    return path
