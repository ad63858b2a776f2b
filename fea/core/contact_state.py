"""The contact state of one slave facet set at one displacement, as the contact assembly
(:mod:`fea.core.contact_base`) hands it to the solver and the post-processing, and the facet
average of its pressure. Units: mm, MPa.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .contact_base import _Coupling


# eq=False: the fields are arrays, whose == is elementwise; a state compares (and hashes) by identity
@dataclass(frozen=True, eq=False)
class ContactState:
    """The contact of one slave facet set at one displacement, as
    :meth:`fea.core.contact_base._SlaveContact.assemble` returns it.

    F slave facets, Q points per facet (the Gauss points, or with segment rules the points of
    every segment, padded with weightless copies), n_rows constraint rows (``n_rows`` of the
    contact: a row per slave node or per slave point).

    Attributes
    ----------
    gap : array (F, Q)
        Normal gap (mm) of every slave point to its master, negative in penetration; inf where
        no master is in reach.
    pressure : array (F, Q)
        Contact pressure (MPa) at the points, interpolated from the rows' pressures; zero at
        points without a master and at weightless ones.
    weight : array (F, Q)
        Arc-length quadrature weight (mm) of the points on the undeformed slave boundary.
    points : array (F, Q, 2)
        Current position (mm) of the points.
    xi : array (F, Q)
        Parameter of the points on their slave facet, in [0, 1].
    normal : array (F, Q, 2)
        Unit normal of the master at the points' projections, towards its free side (the
        slave); zero where no master is in reach.
    active : bool array (F, Q)
        The point has a master, a weight and feeds a pressed (active) row.
    slip : array (F, Q)
        Tangential relative displacement (mm) since the friction reference, zero at the points
        not active and without friction.
    row_gap : array (n_rows,)
        Weighted gap (mm) of every row, ``int N_A g / int N_A``; inf for rows with no weight.
    row_weight : array (n_rows,)
        Weight W_A (mm) of every row, ``int N_A`` over the points with a master.
    row_pressure : array (n_rows,)
        Pressure (MPa) of every row, ``max(0, lambda - eps g_A)`` where active.
    row_active : bool array (n_rows,)
        The row is pressed or closed (``lambda - eps g_A >= 0``).
    row_slip : array (n_rows,)
        Weighted tangential slip (mm) of every row; zero without friction.
    coupling : fea.core.contact_base._Coupling or None
        The assembly's data, internal to the contact modules; None in the states
        :meth:`~fea.core.contact_base._SlaveContact.assemble` returns.
    """

    gap: np.ndarray
    pressure: np.ndarray
    weight: np.ndarray
    points: np.ndarray
    xi: np.ndarray
    normal: np.ndarray
    active: np.ndarray
    slip: np.ndarray
    row_gap: np.ndarray
    row_weight: np.ndarray
    row_pressure: np.ndarray
    row_active: np.ndarray
    row_slip: np.ndarray
    coupling: _Coupling | None = None


def facet_pressure(state: ContactState) -> np.ndarray:
    """Facet-averaged contact pressure (MPa, (F,)) of every slave facet: integral of p / length."""
    return (state.pressure * state.weight).sum(axis=1) / state.weight.sum(axis=1)
