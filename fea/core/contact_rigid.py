"""Penalty contact of a slave facet set against a rigid curve (the wave generator): the
master is a signed distance function, so the gap has no master dofs. Units: mm, MPa.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.sparse import csr_matrix

from .contact_base import _incidence, _SlaveContact
from .contact_state import ContactState
from .facets import FacetSet


class RigidContact(_SlaveContact):
    """Slave facets against a rigid curve given by its signed distance function.

    ``distance(x)`` returns (signed distance, positive on the free side; unit normal pointing to
    the free side) for points x (P, 2).
    """

    def __init__(self, slave: FacetSet, distance: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], eps: float,
                 weighting: str = "point"):
        super().__init__(slave, eps, weighting=weighting)
        self.distance = distance

    def assemble(self, u: np.ndarray, ndofs: int) -> tuple[np.ndarray, csr_matrix, ContactState]:
        """:meth:`_SlaveContact.assemble`; node rows first reserve their couplings."""
        if self.weighting == "node" and self.reserved is None:
            # a node's row couples the nodes of its two facets, which no element does: the
            # couplings of the whole (small) slave surface are reserved once
            node3 = self._facet_rows
            H = _incidence(np.repeat(node3, 6, axis=1).ravel(), np.repeat(self.slave.dofs.reshape(-1, 1, 6), 3,
                                                                            axis=1).ravel(), self.n_rows, ndofs)
            self.reserved = (H.T @ H).tocsr()
        return super().assemble(u, ndofs)

    def master(self, u: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The distance and normal at the points x (F, Q, 2); a rigid master has no dofs."""
        g, n = self.distance(x.reshape(-1, 2))
        shp = x.shape[:2]
        return g.reshape(shp), n.reshape(shp + (2,)), np.zeros(shp + (0,)), np.zeros(shp + (0, 2), dtype=int)
