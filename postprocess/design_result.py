"""Solved designs read back for the report's figures, and the angles of their contact points.

:func:`load_design` reads a design's ``summary.json`` and ``contact.csv`` (written by
:mod:`postprocess.results`) into a :class:`DesignResult`, so the figures
(:mod:`postprocess.contact_plots`, :mod:`postprocess.load_plots`) can be redrawn without the FE
model. Beside it: the mean angle of each contacted tooth, the most loaded teeth and the angle
windows that hold contact, which the figures' broken angle axes share.

Angles: the position of a contact point on the gear is its angle from the wave generator's major
axis (+y), ``degrees(arctan2(x, y))``, positive towards +x. It is wrapped into
[``ANGLE_START``, ``ANGLE_START`` + 360) deg = [-90, 270) deg so that neither major axis (0 and
180 deg), where the teeth mesh, is split across the ends of the axis.

Units: mm for positions and the flank coordinate s (from the FS root along the flank), deg for
angles; load shares are fractions of the torque.
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from .summary import DesignSummary

ANGLE_START = -90.0


@dataclass
class DesignResult:
    """One solved design: its summary and its contact points (one per contact Gauss point).

    Attributes
    ----------
    name : str
        Design name (the folder's name).
    summary : dict
        ``summary.json`` as read.
    tooth : ndarray of int
        FS tooth id of each contact point.
    side : ndarray of str
        ``right``, ``left`` or ``tip``.
    s_mm, x_mm, y_mm : ndarray
        Flank coordinate from the FS root (mm) and position (mm) of each point.
    pressure_mpa : ndarray
        Contact pressure (MPa).
    gap_um : ndarray
        Normal gap (um, negative: penetration).
    folder : Path, optional
        The folder read (None for a result built in memory); not compared.
    """

    name: str
    summary: dict
    tooth: np.ndarray
    side: np.ndarray
    s_mm: np.ndarray
    x_mm: np.ndarray
    y_mm: np.ndarray
    pressure_mpa: np.ndarray
    gap_um: np.ndarray
    folder: Path | None = field(default=None, compare=False)

    @property
    def angle_deg(self) -> np.ndarray:
        """Angle (deg) of every contact point from the major axis, in [-90, 270)."""
        return contact_angle_deg(self.x_mm, self.y_mm)

    @cached_property
    def fea(self) -> DesignSummary:
        """The summary as a record (figures an older summary.json lacks read as None)."""
        return DesignSummary.from_json(self.summary)

    @property
    def load_share(self) -> dict[int, float]:
        """Share of the torque per tooth (fraction), from ``summary.json``'s ``load_share``."""
        return {int(k): float(v) for k, v in (self.fea.load_share or {}).items()}

    @property
    def edge_teeth(self) -> list[int]:
        """Teeth whose contact reaches the end of the FS flank (``edge_contact_teeth``)."""
        return [int(t) for t in self.fea.edge_contact_teeth or []]


def contact_angle_deg(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Angle (deg) of the points (x, y) (mm) from the major axis +y, wrapped into [-90, 270)."""
    a = np.degrees(np.arctan2(x, y))
    return (a - ANGLE_START) % 360.0 + ANGLE_START


def load_design(folder: str | os.PathLike, name: str | None = None) -> DesignResult:
    """Read ``folder/summary.json`` and ``folder/contact.csv`` of a solved design.

    Parameters
    ----------
    folder : path-like
        A design's output folder of ``swg solve``.
    name : str, optional
        Design name; the folder's name by default.

    Returns
    -------
    DesignResult
    """
    folder = Path(folder)
    summary = json.loads((folder / "summary.json").read_text())
    with open(folder / "contact.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))

    def col(key: str, dtype=float) -> np.ndarray:
        return np.array([dtype(r[key]) for r in rows], dtype=dtype)

    return DesignResult(name=name or folder.name, summary=summary, tooth=col("tooth", int),
                        side=np.array([r["side"] for r in rows], dtype=str), s_mm=col("s_mm"),
                        x_mm=col("x_mm"), y_mm=col("y_mm"), pressure_mpa=col("pressure_mpa"),
                        gap_um=col("gap_um"), folder=folder)


def tooth_angles(design: DesignResult) -> dict[int, float]:
    """Mean angle (deg, in [-90, 270)) of each contacted tooth's contact points.

    The mean is taken on the circle so that a tooth straddling the wrap angle stays whole.
    """
    out = {}
    a = np.radians(design.angle_deg)
    for t in np.unique(design.tooth):
        m = design.tooth == t
        mean = np.degrees(np.arctan2(np.sin(a[m]).mean(), np.cos(a[m]).mean()))
        out[int(t)] = float((mean - ANGLE_START) % 360.0 + ANGLE_START)
    return out


def most_loaded_teeth(design: DesignResult, n: int) -> list[int]:
    """The ``n`` teeth with the largest ``load_share``, largest first (ties: smaller id first)."""
    return most_loaded(design.load_share, n)


def most_loaded(share: dict[int, float], n: int) -> list[int]:
    """The ``n`` teeth of ``share`` (tooth id to fraction of the torque) with the largest share,
    largest first (ties: smaller id first)."""
    return sorted(share, key=lambda t: (-share[t], t))[:n]


def angle_windows(designs: dict[str, DesignResult], *, gap_deg: float = 20.0, pad_deg: float = 4.0
                  ) -> list[tuple[float, float]]:
    """Angle ranges (deg) that hold every design's contact points, for a broken angle axis.

    The teeth mesh in two zones around the two ends of the major axis, a quarter of the
    circle or less each: drawing the whole circle would leave most of the picture empty. The
    contact angles of all designs are split where consecutive ones are more than ``gap_deg``
    apart, and each group is padded by ``pad_deg``. Without any contact: the whole circle.
    """
    a = np.sort(np.concatenate([d.angle_deg for d in designs.values()] + [np.zeros(0)]))
    if not a.size:
        return [(ANGLE_START, ANGLE_START + 360.0)]
    cut = np.nonzero(np.diff(a) > gap_deg)[0]
    lo = np.r_[a[0], a[cut + 1]]
    hi = np.r_[a[cut], a[-1]]
    return [(float(l - pad_deg), float(h + pad_deg)) for l, h in zip(lo, hi)]

