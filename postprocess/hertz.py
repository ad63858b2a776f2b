"""Hertz line-contact estimate of a contact band: its peak pressure from its force and curvatures.

A flank band of this gear is about 10 um wide (the 22 N m over some 40 teeth) and the FE peak
needs about five P2 elements across it to converge: on the sector of the mesh study it is
1227-1276 MPa at 1.875 um flank elements and any tight gap tolerance, but up to 1433 (point rows)
or 1536 (mortar rows) at 3.75 um with the gap enforced, and 996-1015 at 3.75 um with the 0.05 um
tolerance (docs/fea.md, "What the peak needs").
The band's force converges far sooner (an integral: the torque agrees to 0.8 % over the same
study). So each band also gets the Hertz peak of a line contact carrying its force between the
two flank curvatures at its peak point,

    p0 = sqrt(P E* / (pi R*)),  b = sqrt(4 P R* / (pi E*)),  1/R* = kappa_FS + kappa_CS,

with P the band's force per unit thickness (N/mm), kappa a flank's curvature (1/mm, positive
convex), and E* the contact modulus (:meth:`fea.material.Material.contact_modulus`). On the
sector's most loaded band it gives 1236-1242 MPa from 7.5 to 1.875 um flank elements and from
0.05 to 0.001 um of tolerance, where the FE peak ranges from 996 to 2040 MPa; at 1.875 um the
FE peak of that band is 1242.8 MPa against 1242.2. It is a closed form, not a model: it holds while b is small
against R* and the band is not at a flank's end (an edge contact is singular); conformal flanks
(1/R* <= 0) have none.
"""

from __future__ import annotations

import numpy as np


def line_contact(force_n_per_mm: float, kappa_sum_per_mm: float, estar_mpa: float) -> tuple[float, float]:
    """Hertz peak pressure p0 (MPa) and half-width b (mm) of a line contact carrying P (N/mm)
    between bodies of relative curvature 1/R* (1/mm); (nan, nan) where 1/R* <= 0 or P <= 0."""
    if not kappa_sum_per_mm > 0 or force_n_per_mm <= 0:
        return float("nan"), float("nan")
    R = 1.0 / kappa_sum_per_mm
    return (float(np.sqrt(force_n_per_mm * estar_mpa / (np.pi * R))),
            float(np.sqrt(4.0 * force_n_per_mm * R / (np.pi * estar_mpa))))


def curvature(nodes: np.ndarray, x0: np.ndarray, outward: np.ndarray, window_mm: float) -> float:
    """Signed curvature (1/mm, positive where the body is convex) of a boundary at x0 from its
    ``nodes`` (P, 2) within ``window_mm`` of x0; ``outward`` is the body's outward normal there.

    The nodes' height along the normal is fitted as a polynomial of their tangential position
    (degree 4, fewer for fewer nodes), so a straight boundary gives 0 and a circle of radius R
    gives 1/R to O((window / R)^4). nan with fewer than three nodes."""
    pts = nodes[np.linalg.norm(nodes - x0, axis=1) < window_mm]
    if len(pts) < 3:
        return float("nan")
    nrm = outward / np.linalg.norm(outward)
    t = (pts - x0) @ np.array([-nrm[1], nrm[0]])
    y = (pts - x0) @ nrm
    c = np.polynomial.polynomial.polyfit(t, y, min(4, len(pts) - 1))
    slope, second = c[1], 2.0 * c[2]
    # a convex boundary falls away from its outward normal: y'' < 0
    return float(-second / (1.0 + slope ** 2) ** 1.5)
