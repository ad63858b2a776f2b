"""Checks of a generated mesh against the synthesized geometry (the figures ``swg mesh`` reports)."""

from __future__ import annotations

import re

import numpy as np

from synthesis.curves import Chain
from synthesis.designs import Design

from .geometry import rotation
from .io import MeshData

GROUP = re.compile(r"^(fs|cs)_t(\d{3})_(right|left|tip|root)$")


def _tooth_frame(points: np.ndarray, body: str, index: int, z: int, mirror: bool) -> np.ndarray:
    """Gear-centred points of tooth ``index`` turned back onto tooth 0 (and mirrored)."""
    R = rotation(-2.0 * np.pi * index / z)
    p = points @ R[:2, :2].T
    if mirror:
        p = p * np.array([-1.0, 1.0])
    return p


def _land_to_tooth0(p: np.ndarray, body: str, index: int, z: int, kind: str) -> np.ndarray:
    """Nodes of a land group, each half mapped onto the right side of tooth (space) 0.

    FS tips and CS roots straddle the axis of their own index: the half left of it is mirrored.
    FS roots and CS tips straddle the half pitch to the next index: that half is turned back
    by one pitch and mirrored.
    """
    q = _tooth_frame(p, body, index, z, mirror=False)
    psi = np.arctan2(q[:, 0], q[:, 1])
    if (body == "fs") == (kind == "tip"):
        other = psi < 0.0
        q[other] = q[other] * np.array([-1.0, 1.0])
    else:
        other = psi > np.pi / z
        q[other] = _tooth_frame(q[other], body, 1, z, mirror=True)
    return q


def flank_deviation_um(data: MeshData, design: Design) -> dict[str, float]:
    """Largest distance (um) of any boundary node of the teeth, mid-side nodes included, from the
    synthesized tooth side it belongs to, per body (``fs``/``cs``) and over both (``max``).

    Every tooth-boundary group is turned back onto tooth 0 (left sides mirrored onto the right
    side) and its nodes projected on the synthesized chain of pieces.
    """
    gear = design.gear
    out = {}
    for body, z in (("fs", gear.z_f), ("cs", gear.z_c)):
        side = getattr(design, body)
        chain = Chain(side.pieces)
        shift = np.array([0.0, side.frame_offset])  # gear-centred -> the side's own frame
        pts = []
        for g, name in enumerate(data.group_names):
            m = GROUP.match(name)
            if not m or m.group(1) != body:
                continue
            i = int(m.group(2))
            nodes = np.unique(data.lines[data.line_group == g].ravel())
            p = data.points[nodes]
            if m.group(3) in ("right", "left"):
                pts.append(_tooth_frame(p, body, i, z, mirror=m.group(3) == "left"))
            else:
                pts.append(_land_to_tooth0(p, body, i, z, m.group(3)))
        allp = np.vstack(pts) + shift
        d = np.abs(chain.signed_distance(allp)[0])
        out[body] = float(d.max() * 1e3)
    out["max"] = max(out["fs"], out["cs"])
    return out


def shared_nodes(data: MeshData) -> int:
    """Number of nodes used by both bodies (must be zero: the bodies are never merged)."""
    fs = np.unique(data.triangles[data.body == 0])
    cs = np.unique(data.triangles[data.body == 1])
    return int(np.intersect1d(fs, cs).size)


def group_counts(data: MeshData) -> dict[str, int]:
    """Non-empty tooth-flank groups per body (expect 2 z per body)."""
    counts = {"fs": 0, "cs": 0}
    present = np.unique(data.line_group)
    for g in present:
        m = GROUP.match(data.group_names[g])
        if m and m.group(3) in ("right", "left"):
            counts[m.group(1)] += 1
    return counts


def flank_element_um(data: MeshData, names: list[str]) -> tuple[float, float]:
    """Smallest and largest chord (um) of the boundary elements of the groups ``names``."""
    idx = [data.group_names.index(n) for n in names if n in data.group_names]
    lines = data.lines[np.isin(data.line_group, idx)]
    if len(lines) == 0:
        return float("nan"), float("nan")
    h = np.linalg.norm(data.points[lines[:, 1]] - data.points[lines[:, 0]], axis=1) * 1e3
    return float(h.min()), float(h.max())
