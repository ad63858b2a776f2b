"""Mounting the flexspline on the wave generator: the kinematic first guess.

The synthesis assumes an inextensible neutral layer that follows the generator's ellipse, with
every section rigid and normal to it. Applied to every material point of the FS (undeformed
polar angle phi, distance d from the neutral circle), that gives a displacement field within a
third of a micron of the total Lagrangian solution at the flanks (benchmarks/study_mounting.py).
Newton started from it finds the contact zone at once instead of in a dozen load steps.
"""

from __future__ import annotations

import numpy as np

from synthesis.kinematics import Kinematics


def kinematic_displacement(points: np.ndarray, kin: Kinematics) -> np.ndarray:
    """Displacements (N, 2) of undeformed points (N, 2) (gear-centred, mm) under the ring
    kinematics of the generator's major axis on +Y: the section at undeformed angle phi goes to
    polar angle phi1(phi) on the ellipse and turns by mu = arctan(-r'/r).

    Every radial line is a section here; the synthesis turns a whole tooth with the section
    through its axis instead, which differs across a tooth by the change of the rim's curvature
    times the distance from the neutral layer (about 0.1 um at the tip): fine for a first guess.
    """
    R = np.hypot(points[:, 0], points[:, 1])
    phi = np.arctan2(points[:, 0], points[:, 1])  # from +Y towards +X, as the kinematics
    phi1 = kin.phi1_from_phi(phi)
    r, r1 = kin.radius(phi1, order=1)
    mu = np.arctan(-r1 / r)
    d = R - kin.r_m  # distance from the neutral circle along the section (its radial line)
    ang = phi1 + mu  # the section's axis turns by phi1 + mu from +Y (clockwise seen from +Z)
    x = r * np.sin(phi1) + d * np.sin(ang)
    y = r * np.cos(phi1) + d * np.cos(ang)
    return np.stack([x - points[:, 0], y - points[:, 1]], axis=1)


def guess(basis, dofs: np.ndarray, kin: Kinematics) -> np.ndarray:
    """Global displacement vector with the kinematic field on ``dofs`` (x and y interleaved per
    node, as scikit-fem's vector P2 numbering), zero elsewhere."""
    u = np.zeros(basis.N)
    X = basis.doflocs
    nd, fd = basis.nodal_dofs, basis.facet_dofs
    for comp_x, comp_y in ((nd[0], nd[1]), (fd[0], fd[1])):
        sel = np.isin(comp_x, dofs)
        ix, iy = comp_x[sel], comp_y[sel]
        disp = kinematic_displacement(np.stack([X[0, ix], X[1, iy]], axis=1), kin)
        u[ix], u[iy] = disp[:, 0], disp[:, 1]
    return u
