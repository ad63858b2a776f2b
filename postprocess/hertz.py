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
convex), and E* the contact modulus (:meth:`fea.core.material.Material.contact_modulus`). On the
sector's most loaded band it gives 1236-1242 MPa from 7.5 to 1.875 um flank elements and from
0.05 to 0.001 um of tolerance, where the FE peak ranges from 996 to 2040 MPa; at 1.875 um the
FE peak of that band is 1242.8 MPa against 1242.2. It is a closed form, not a model: it holds while b is small
against R* and the band is not at a flank's end (an edge contact is singular); conformal flanks
(1/R* <= 0) have none.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from fea.core.contact_state import ContactState


def line_contact(force_n_per_mm: float, kappa_sum_per_mm: float, estar_mpa: float) -> tuple[float, float]:
    """Hertz peak pressure p0 (MPa) and half-width b (mm) of a line contact carrying P (N/mm)
    between bodies of relative curvature 1/R* (1/mm); (nan, nan) where 1/R* <= 0 or P <= 0."""
    if not kappa_sum_per_mm > 0 or force_n_per_mm <= 0:
        return float("nan"), float("nan")
    R = 1.0 / kappa_sum_per_mm
    return (float(np.sqrt(force_n_per_mm * estar_mpa / (np.pi * R))),
            float(np.sqrt(4.0 * force_n_per_mm * R / (np.pi * estar_mpa))))


def facet_curvature(X: np.ndarray, xi: float, outward: np.ndarray) -> float:
    """Signed curvature (1/mm, positive where the body is convex) of a P2 boundary facet with
    nodes X (3, 2: end 0, end 1, middle; all on the exact curve, as the mesh stage puts them) at
    its parameter xi in [0, 1]; ``outward`` is the body's outward normal there.

    The facet's own quadratic: a circle of radius R through its three nodes gives 1/R to
    O((h / R)^2), a straight facet 0, and it is local, so a band on a 6 um pitch blend sees the
    blend's curvature, not an average with its neighbours."""
    d1 = (4 * xi - 3) * X[0] + (4 * xi - 1) * X[1] + (4 - 8 * xi) * X[2]
    d2 = 4.0 * (X[0] + X[1] - 2.0 * X[2])
    speed2 = float(d1 @ d1)
    t = d1 / np.sqrt(speed2)
    k = (d2 - (d2 @ t) * t) / speed2  # curvature vector: towards the centre of curvature
    return float(-k @ (outward / np.linalg.norm(outward)))


def band_peaks(pair, state: ContactState, points: np.ndarray, force_n_per_mm: np.ndarray, estar_mpa: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """Hertz p0 (MPa) and half-width b (mm) of bands of a :class:`fea.core.contact_pair.ContactPair` state.

    ``points`` (B, K, 2): per band the (slave facet, Gauss point) of its peak, then of the
    points across the band where the curvature must hold (its two ends, and where the FE band is
    narrower than the Hertz one, the Hertz edges: postprocess.results); ``force_n_per_mm`` (B,):
    its force per unit thickness. The relative curvature is taken at each point from the FS
    facet and the CS facet closest to it (reference geometry: the mounting turns a tooth by about
    0.03 rad and bends it little, the CS hardly moves). nan where Hertz does not hold: the
    relative curvature changes by more than a quarter across the band (a pitch blend's end), b
    exceeds R* / 20 (a band on the traditional design's 5.8 um pitch blend has b / R* near 0.1,
    and its figure jumped between torque levels), or the flanks are conformal.
    """
    S, M = pair.slave, pair.master_set
    n, x = state.normal, state.points
    fq = np.asarray(points).reshape(-1, 2)
    _, nm, m, eta = pair.closest(None, x[fq[:, 0], fq[:, 1]])
    kappa = np.array([facet_curvature(S.X[f], float(state.xi[f, q]), -n[f, q]) + facet_curvature(M.X[mi], float(e), nn)
                      for (f, q), mi, e, nn in zip(fq, m, eta, nm)]).reshape(len(points), -1)
    p0, half = np.full(len(kappa), np.nan), np.full(len(kappa), np.nan)
    for i, ((k0, *ends), P) in enumerate(zip(kappa, force_n_per_mm)):
        a, b = line_contact(float(P), k0, estar_mpa)
        if np.isfinite(a) and b * k0 <= 0.05 and all(abs(k - k0) <= 0.25 * k0 for k in ends):
            p0[i], half[i] = a, b
    return p0, half
