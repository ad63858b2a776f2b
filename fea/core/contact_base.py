"""Penalty contact of a slave P2 boundary: its quadrature points, constraint rows, pressure,
force, tangent and potential, whatever the master.

Pressure is ``p = max(0, lambda - eps g)``: pure penalty with ``lambda = 0``, augmented
Lagrangian when the multipliers ``lambda`` (one per constraint row) are updated between solves
until the penetration is below a tolerance. The masters: a deformable facet set
(:class:`fea.core.contact_pair.ContactPair`) or a rigid curve
(:class:`fea.core.contact_rigid.RigidContact`).

Units: mm, N (per unit thickness), MPa; ``eps`` in MPa/mm (pressure per unit penetration).
The tangent is the penalty term ``eps B^T B`` with the normal and projection frozen within a
Newton step; ``ContactPair.geometric_tangent`` adds their variation (exact, but measured slower
on the gear: the active set settles later).

Friction (``mu > 0``): regularised Coulomb, ``tau = -mu p phi(g_T)`` with
``phi(g) = g / sqrt(g^2 + delta^2)``, where g_T is the relative tangential displacement of the
slave point and its master point since the reference state (the start of the load step, set by
:meth:`_SlaveContact.set_reference`). Slip far beyond ``delta`` (0.05 um by default) gives the
full Coulomb traction; below it the contact sticks elastically. Its tangent is not symmetric.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix, diags

from .contact_state import ContactState
from .facets import FacetSet, _shape

GAUSS = 6


# eq=False: the fields are arrays, whose == is elementwise; a state compares (and hashes) by identity
@dataclass(frozen=True, eq=False)
class _Coupling:
    """How the slave points of a :class:`~fea.core.contact_state.ContactState` feed the
    constraint rows and the dofs: the assembly's data, internal to the contact modules
    (:class:`_SlaveContact` and its subclasses).

    Attributes
    ----------
    rows : int array (F, Q, m)
        The constraint rows each point feeds (m = 3, the facet's nodes, for node rows; 1 for
        point rows).
    row_coef : array (F, Q, m)
        The point's coefficient in each of those rows (the slave shape function for node rows, 1
        for point rows).
    weight : array (F, Q)
        Arc-length weight (mm) of the point, zero where it found no master (it does not count).
    found : bool array (F, Q)
        The point found a master (a finite gap).
    coef : array (F, Q, k)
        d(gap)/d(dofs) along the normal: the slave facet's shape functions, then minus the
        master facet's (k = 6 on a deformable master, 3 on a rigid one).
    dofs : int array (F, Q, k, 2)
        The (x, y) dofs those coefficients act on.
    tangent : array (F, Q, 2) or None
        Unit tangent of the friction slip; None without friction or before a reference.
    """

    rows: np.ndarray
    row_coef: np.ndarray
    weight: np.ndarray
    found: np.ndarray
    coef: np.ndarray
    dofs: np.ndarray
    tangent: np.ndarray | None


class _SlaveContact:
    """Gauss points of a slave facet set, penalty / augmented-Lagrangian pressure, assembly.

    The non-penetration condition is imposed on weighted gaps, one per constraint row:

    - ``weighting="node"`` (mortar): a row per slave node A, with the gap
      ``g_A = int N_A g / int N_A`` and the pressure field ``p = sum_A N_A p_A`` (quadratic, like
      the displacements). Two conditions per P2 facet, which the master can meet;
    - ``weighting="point"`` (the default): a row per slave Gauss point (``g_A = g(x_q)``), six conditions per
      facet. On non-matching P2 meshes no displacement meets them all: at a tight gap tolerance
      the multipliers of neighbouring points drift apart without end, and the peak pressure
      follows the penalty (docs/fea.md, "The gap tolerance decides the peaks").

    Both are the same discrete potential ``sum_A W_A <lambda_A - eps g_A>^2 / (2 eps)`` with
    ``W_A = int N_A`` (``W_A`` = the point's weight for ``"point"``), so one code path serves
    both. Subclasses find, for the current slave points, the gap, the master normal and the
    master's shape-function coefficients and dofs (none for a rigid master): :meth:`master`.
    """

    def __init__(self, slave: FacetSet, eps: float, mu: float = 0.0, delta_mm: float = 5e-5,
                 weighting: str = "point"):
        if weighting not in ("node", "point"):
            raise ValueError(f"weighting must be 'node' or 'point', not {weighting!r}")
        self.slave, self.eps = slave, eps
        self.mu, self.delta = mu, delta_mm
        self.weighting = weighting
        xi, w = np.polynomial.legendre.leggauss(GAUSS)
        self.xi, self.w = 0.5 * (xi + 1.0), 0.5 * w
        self.N, self.dN = _shape(self.xi)
        F = len(slave.facets)
        if weighting == "node":
            # a node is told by its x dof; every point feeds the rows of its facet's three nodes
            _, inv = np.unique(slave.dofs[:, :, 0], return_inverse=True)
            self.n_rows = int(inv.max()) + 1 if F else 0
            self._facet_rows = inv.reshape(F, 3)
        else:
            self.n_rows = F * GAUSS
            self._facet_rows = np.arange(F * GAUSS).reshape(F, GAUSS)
        self.lam = np.zeros(self.n_rows)  # multipliers (MPa), one per constraint row
        self.u_ref = None  # reference displacement of the friction slip
        self.reserved = None  # pattern of the couplings kept in the Newton system (reserve)

    def set_reference(self, u: np.ndarray) -> None:
        """Measure friction slip from the displacement ``u`` (the start of a load step)."""
        self.u_ref = u.copy()

    def _slip(self, u, coef, dofs, n):
        """Tangential relative displacement g_T (F, Q) since the reference, and the tangent t."""
        t = np.stack([-n[..., 1], n[..., 0]], axis=-1)
        du = (u - self.u_ref)[dofs]  # (F, Q, k, 2)
        rel = np.einsum("fqa,fqak->fqk", coef, du)
        return np.einsum("fqk,fqk->fq", rel, t), t

    def slave_points(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Current slave Gauss points (F, Q, 2) and their reference arc-length weights (F, Q)."""
        x = np.einsum("qa,fak->fqk", self.N, self.slave.positions(u))
        # small strain: integrate on the undeformed boundary
        jac = np.linalg.norm(np.einsum("qa,fak->fqk", self.dN, self.slave.X), axis=-1)
        return x, self.w[None, :] * jac

    def master(self, u: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(gap (F, Q), normal (F, Q, 2), coefficients (F, Q, k), dofs (F, Q, k, 2)); gap inf = none."""
        raise NotImplementedError

    def _quadrature(self, u: np.ndarray):
        """The slave points at ``u``: parameters xi (F, Q), arc-length weights (F, Q), positions
        (F, Q, 2) and :meth:`master` of them. Here the Gauss points of every facet."""
        x, wq = self.slave_points(u)
        return np.broadcast_to(self.xi, wq.shape), wq, x, self.master(u, x)

    def _row_map(self, N: np.ndarray):
        """Rows and coefficients (F, Q, m) through which points with slave shape functions
        ``N`` (F, Q, 3) feed the rows."""
        F, Q, _ = N.shape
        if self.weighting == "node":
            return np.broadcast_to(self._facet_rows[:, None, :], (F, Q, 3)), N
        return self._facet_rows[..., None], np.ones((F, Q, 1))

    def _rows(self, c: _Coupling, values: np.ndarray) -> np.ndarray:
        """Row integrals sum_q c_Aq w_q values_q of a point field (F, Q)."""
        return np.bincount(c.rows.ravel(), weights=(c.row_coef * (c.weight * values)[..., None]).ravel(),
                           minlength=self.n_rows)

    @staticmethod
    def _at_points(c: _Coupling, rows: np.ndarray) -> np.ndarray:
        """A row field interpolated at the points (F, Q): sum_A c_Aq rows_A."""
        return np.einsum("fqm,fqm->fq", c.row_coef, rows[c.rows])

    def row_facets(self, rows: np.ndarray) -> np.ndarray:
        """The slave facets that the constraint rows flagged in ``rows`` (bool, n_rows) act on."""
        return np.nonzero(rows[self._facet_rows].any(axis=1))[0]

    def _evaluate(self, u: np.ndarray) -> ContactState:
        """Points, their projections, the row gaps and pressures, and the slip at ``u``."""
        xi, wq, x, (g, n, cm, dm) = self._quadrature(u)
        Ns = _shape(xi)[0]
        rix, rco = self._row_map(Ns)
        found = np.isfinite(g)
        Fs, Q = g.shape
        # B: d(gap)/d(dofs): slave shape functions along n, master ones against it
        coef = np.concatenate([Ns, -cm], axis=-1)
        dofs = np.concatenate([np.broadcast_to(self.slave.dofs[:, None], (Fs, Q, 3, 2)), dm], axis=2)
        friction = self.mu > 0 and self.u_ref is not None
        gt, t = self._slip(u, coef, dofs, np.where(found[..., None], n, 0.0)) if friction else (None, None)
        # points without a master do not count
        c = _Coupling(rix, rco, np.where(found, wq, 0.0), found, coef, dofs, t)
        W = self._rows(c, np.ones_like(g))
        on = W > 0
        g_row = np.full(self.n_rows, np.inf)
        g_row[on] = self._rows(c, np.where(found, g, 0.0))[on] / W[on]
        trial = self.lam - self.eps * np.where(on, g_row, 0.0)
        # closed (touching) rows count as active so a body held only by contact is not free
        active = on & (trial >= 0.0)
        p_row = np.where(active, trial, 0.0)
        slip, slip_row = np.zeros_like(g), np.zeros(self.n_rows)
        if friction:
            slip = np.where(found, gt, 0.0)
            slip_row[on] = self._rows(c, slip)[on] / W[on]
        found_w = found & (wq > 0)  # weightless points (padding) carry no pressure
        pt_active = found_w & (active[rix] & (rco != 0)).any(axis=-1)
        return ContactState(gap=g, pressure=np.where(found_w, self._at_points(c, p_row), 0.0), weight=wq,
                            points=x, xi=xi, normal=n, active=pt_active, slip=np.where(pt_active, slip, 0.0),
                            row_gap=g_row, row_weight=W, row_pressure=p_row, row_active=active,
                            row_slip=slip_row, coupling=c)

    def _row_matrix(self, vec: np.ndarray, c: _Coupling, rows: np.ndarray, ndofs: int):
        """Sparse (len(rows), ndofs) matrix of sum_q c_Aq w_q vec_q (vec: (F, Q, 2) direction
        along which the points' coefficients act), for the given rows."""
        coef, dofs, rix, rco = c.coef, c.dofs, c.rows, c.row_coef
        k = 2 * coef.shape[-1]
        compact = np.full(self.n_rows, -1)
        compact[rows] = np.arange(len(rows))
        sel = c.found[..., None] & (compact[rix] >= 0) & (rco != 0)  # (F, Q, m)
        f, q, m = np.nonzero(sel)
        B = (coef[f, q, :, None] * vec[f, q, None, :]).reshape(-1, k)
        val = (rco[f, q, m] * c.weight[f, q])[:, None] * B
        r = np.repeat(compact[rix[f, q, m]], k)
        return coo_matrix((val.ravel(), (r, dofs[f, q].reshape(-1, k).ravel())), shape=(len(rows), ndofs)).tocsr()

    @staticmethod
    def _point_force(c: _Coupling, vec: np.ndarray, traction: np.ndarray, ndofs: int) -> np.ndarray:
        """int traction B along vec (F, Q, 2): the nodal force of a traction given at the points."""
        f, q = np.nonzero(c.found & (traction != 0))
        coef, dofs = c.coef[f, q], c.dofs[f, q]  # (P, k), (P, k, 2)
        val = (coef[:, :, None] * vec[f, q, None, :]) * (traction[f, q] * c.weight[f, q])[:, None, None]
        return np.bincount(dofs.ravel(), weights=val.ravel(), minlength=ndofs)

    def assemble(self, u: np.ndarray, ndofs: int) -> tuple[np.ndarray, csr_matrix, ContactState]:
        """Contact force vector (added to the external load side) and penalty tangent.

        Returns ``(f_c, K_c, state)``: f_c (ndofs,) in N per unit thickness, K_c sparse (ndofs,
        ndofs) in N/mm per unit thickness, and the :class:`ContactState` at ``u`` (without its
        coupling: the assembly's data stays here).
        """
        st = self._evaluate(u)
        c = st.coupling
        n = st.normal
        # the force is int p B with p interpolated from the rows: per point, as with one row each
        f = self._point_force(c, n, st.pressure, ndofs)
        act = np.nonzero(st.row_active)[0]
        G = self._row_matrix(n, c, act, ndofs)
        W = st.row_weight[act]
        K = G.T @ diags(self.eps / W) @ G
        if self.mu > 0 and self.u_ref is not None and len(act):
            ga, pa = st.row_slip[act], st.row_pressure[act]
            root = np.sqrt(ga ** 2 + self.delta ** 2)
            phi, dphi = ga / root, self.delta ** 2 / root ** 3
            t = c.tangent
            fric = -self.mu * self._at_points(c, _scatter(self.n_rows, act, pa * phi))
            f += self._point_force(c, t, fric, ndofs)
            T = self._row_matrix(t, c, act, ndofs)
            # K = sum_A [eps/W G G^T - mu phi eps/W T G^T + mu p phi'/W T T^T]  (not symmetric)
            K = K + T.T @ diags(-self.mu * self.eps * phi / W) @ G + T.T @ diags(self.mu * pa * dphi / W) @ T
        geometric = self._geometric(st, u, ndofs)
        if geometric is not None:
            K = K + geometric
        return f, K.tocsr(), replace(st, coupling=None)

    def _geometric(self, st: ContactState, u: np.ndarray, ndofs: int):
        """The tangent's terms from the variation of the normal and of the projection
        (``- sum_q w_q p_q d2g_q / du2``), or None where they are left out: the rigid
        generator's (of order p / R, by an estimate 1e-5 of its penalty) and, unless asked
        for, the flanks' (ContactPair)."""
        return None

    def energy(self, u: np.ndarray) -> float:
        """Contact potential sum_A W_A <lambda_A - eps g_A>^2 / (2 eps): its gradient is -f_c.

        With friction, plus the dissipation-like term sum_A W_A mu p_A sqrt(g_T,A^2 + delta^2),
        whose gradient at fixed p is the friction force: not a potential (friction has none), a
        merit function for the line search that is exact where the pressure does not change.
        """
        return self.state_energy(self._evaluate(u))

    def state_energy(self, state: ContactState) -> float:
        """:meth:`energy` (N mm per unit thickness) at the displacement :meth:`assemble` returned
        ``state`` for, from its row pressures and slips (no second projection)."""
        p, w = state.row_pressure, state.row_weight
        e = float(np.sum(w * p ** 2) / (2.0 * self.eps))
        if self.mu > 0 and self.u_ref is not None:
            e += float(np.sum(w * self.mu * p * (np.sqrt(state.row_slip ** 2 + self.delta ** 2) - self.delta)))
        return e

    def update_multipliers(self, u: np.ndarray) -> float:
        """Augmented-Lagrangian update lambda <- max(0, lambda - eps g) of every row; returns
        the max penetration of the rows left pressed."""
        g = self._evaluate(u).row_gap
        on = np.isfinite(g)
        self.lam = np.where(on, np.maximum(0.0, self.lam - self.eps * np.where(on, g, 0.0)), 0.0)
        pen = -g[self.lam > 0]
        return float(pen.max()) if pen.size else 0.0


def _incidence(rows: np.ndarray, cols: np.ndarray, n_rows: int, n_cols: int):
    """A 0/1 sparse matrix with an entry at every (row, col) given (repeats merged)."""
    H = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_rows, n_cols)).tocsr()
    H.data[:] = 1.0
    return H


def _scatter(n: int, idx: np.ndarray, values: np.ndarray) -> np.ndarray:
    out = np.zeros(n)
    out[idx] = values
    return out
