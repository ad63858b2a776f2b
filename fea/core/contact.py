"""Penalty contact between curved P2 boundaries: slave quadrature points onto master facets.

Segment-to-segment: the gap is taken at the Gauss points
of every slave facet, each projected (Newton, closest point) onto the curved quadratic master
facets found by a KD-tree; node-to-segment with quadratic elements is avoided because it gives
alternating corner and mid-side pressures. Pressure is ``p = max(0, lambda - eps g)``: pure
penalty with ``lambda = 0``, augmented Lagrangian when the multipliers ``lambda`` (one per slave
Gauss point) are updated between solves until the penetration is below a tolerance.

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
from scipy.spatial import cKDTree

from .facets import FacetSet, _kink, _project, _shape

GAUSS = 6


# eq=False: the fields are arrays, whose == is elementwise; a state compares (and hashes) by identity
@dataclass(frozen=True, eq=False)
class _Coupling:
    """How the slave points of a :class:`ContactState` feed the constraint rows and the dofs:
    the assembly's data, internal to this module.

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


@dataclass(frozen=True, eq=False)
class ContactState:
    """The contact of one slave facet set at one displacement (:meth:`_SlaveContact.assemble`).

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
    coupling : _Coupling or None
        The assembly's data, internal to this module; None in the states
        :meth:`_SlaveContact.assemble` returns.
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

    def master(self, u: np.ndarray, x: np.ndarray):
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


class ContactPair(_SlaveContact):
    """One slave facet set against one deformable master facet set.

    Parameters
    ----------
    slave, master : FacetSet
    eps : float
        Penalty stiffness (MPa/mm).
    search_mm : float
        Slave points farther than this from every master node are not projected (no contact).
    """

    # node rows: facets this close (mm) to the master get segment-wise rules (_quadrature); a
    # row can press only within lambda / eps of the master, far less than 2 um here
    segment_reach_mm = 0.002

    def __init__(self, slave: FacetSet, master: FacetSet, eps: float, search_mm: float = 0.05, mu: float = 0.0,
                 weighting: str = "point"):
        super().__init__(slave, eps, mu, weighting=weighting)
        self.master_set, self.search_mm = master, search_mm
        # slave points this close (mm) to the master at a step's start reserve their couplings
        # with every master facet this close: more than a load step closes and slides (the full
        # torque turns the teeth by about 6 um). 20 um reserves 3.3 M entries on the paper-preset
        # model against 0.9 M at 10 um, for the same LU time (benchmarks/bench_reach.py)
        self.pattern_reach_mm = 0.02
        # a later step adds to the reservation only where a pair this close (mm) is missing: the
        # pairs the last reservation left out that drift into the reach without coming near
        # grew the pattern at the start of every torque level (for couplings no level used;
        # docs/studies/newton.md). 5 um is more than the largest torque level
        # closes (the traditional 200 % level turns the teeth by 4.5 um: 211 urad at 21.5 mm);
        # a pair that does close from farther still enters the pattern, as one growth
        self.pattern_need_mm = 0.005
        # the gap's second derivative in the tangent (_geometric): off, because it made the gear
        # solves slower. It makes the tangent exact (the quick model's Newton direction missed
        # the force's change by 11 % without it, 0.01 % with it) and the last steps of a pass
        # quadratic, but the active set then took longer to settle: quick preset, traditional,
        # 25 % level 41 Newton steps against 23 (frictionless) and the 200 % level cut back
        # after 40 (friction 0.1); conjugate, the same 48 steps (docs/studies/newton.md)
        self.geometric_tangent = False
        self._pairs = np.zeros(0, dtype=np.int64)  # slave facet * M + master facet, reserved
        self._ref = None  # reference coordinate of every master dof (_dof_reference)

    def set_reference(self, u: np.ndarray) -> None:
        """Measure friction slip from ``u`` and :meth:`reserve` the couplings the step may need."""
        super().set_reference(u)
        self.reserve(u, len(u))

    def _geometric(self, st: ContactState, u: np.ndarray, ndofs: int):
        """``- sum_q w_q p_q H_q``, H_q the Hessian of the gap of pressed point q in the dofs of
        its slave facet and master facet: the normal turns and the closest point slides with
        them. With d = x_s - x_m(xi), L^2 = |x_m,xi|^2, kappa = n . x_m,xi,xi, A = L^2 - g kappa,
        a = x_m,xi . dd and b = n . dx_m,xi (linear in the dofs), the closest point moves by
        dxi = (a + g b) / A, and

            H = -(A / L^2) (dxi b^T + b dxi^T + kappa dxi dxi^T) + (g / L^2) b b^T.

        Without them the tangent's error is of the order p / eps against the penalty, but not
        against the stiffness of the soft modes (the gear's rotation under torque): there
        Newton converged linearly, halving the residual per step once the active set held
        (docs/studies/newton.md). Points clamped to a facet end (eta 0 or 1) keep the frozen
        tangent; the friction traction's turning tangent vector is left out (mu times smaller).
        Only with ``geometric_tangent``, which is off (see there)."""
        if not self.geometric_tangent:
            return None
        c = st.coupling
        p, w = st.pressure, c.weight
        f, q = np.nonzero(c.found & (p > 0) & (w > 0))
        coef, dofs = c.coef[f, q], c.dofs[f, q]  # (P, 6), (P, 6, 2)
        Nm = -coef[:, 3:]
        eta = Nm[:, 1] + 0.5 * Nm[:, 2]  # P2 shape functions reproduce the parameter
        inner = (eta > 1e-9) & (eta < 1.0 - 1e-9)
        f, q, coef, dofs, eta = f[inner], q[inner], coef[inner], dofs[inner], eta[inner]
        if len(f) == 0:
            return None
        ref = self._dof_reference(ndofs)
        xm = ref[dofs[:, 3:]] + u[dofs[:, 3:]]  # (P, 3, 2) master nodes now
        dN = _shape(eta)[1]
        t = np.einsum("pa,pak->pk", dN, xm)
        tt = 4.0 * (xm[:, 0] + xm[:, 1] - 2.0 * xm[:, 2])
        n, g = st.normal[f, q], st.gap[f, q]
        L2 = np.einsum("pk,pk->p", t, t)
        kappa = np.einsum("pk,pk->p", n, tt)
        A = L2 - g * kappa
        a = coef[:, :, None] * t[:, None, :]  # (P, 6, 2)
        b = np.zeros_like(a)
        b[:, 3:] = dN[:, :, None] * n[:, None, :]
        a, b = a.reshape(-1, 12), b.reshape(-1, 12)
        dxi = (a + g[:, None] * b) / A[:, None]
        outer = lambda x, y: x[:, :, None] * y[:, None, :]  # noqa: E731
        H = -(A / L2)[:, None, None] * (outer(dxi, b) + outer(b, dxi) + kappa[:, None, None] * outer(dxi, dxi)) \
            + (g / L2)[:, None, None] * outer(b, b)
        val = -(w[f, q] * p[f, q])[:, None, None] * H
        d = dofs.reshape(-1, 12)
        rows, cols = np.repeat(d, 12, axis=1), np.tile(d, (1, 12))
        return coo_matrix((val.ravel(), (rows.ravel(), cols.ravel())), shape=(ndofs, ndofs)).tocsr()

    def _dof_reference(self, ndofs: int) -> np.ndarray:
        """Reference coordinate of every master dof (its x or y), indexed by dof."""
        ref = self._ref
        if ref is None or len(ref) != ndofs:
            ref = self._ref = np.zeros(ndofs)
            ref[self.master_set.dofs] = self.master_set.X
        return ref

    def forget_reserved(self) -> None:
        """Drop the reserved couplings: the next :meth:`reserve` starts from none."""
        self.reserved, self._pairs = None, np.zeros(0, dtype=np.int64)

    def reserve(self, u: np.ndarray, ndofs: int):
        """Add to :attr:`reserved` (a sparse pattern, ndofs x ndofs) the couplings of every
        (slave facet, master facet) pair within ``pattern_reach_mm`` of each other at ``u``.

        The Newton system puts them into its pattern once (:meth:`fea.core.system.SystemMatrix.reserve`),
        so a contact zone that spreads or slides during the step finds its entries in place: each
        new coupling costs PARDISO a new symbolic analysis (10-15 s at the paper preset), and the
        closest facets of the open points, a set that changed with every assembly, grew the
        pattern in most Newton steps. Once a reservation is made, a later one adds to it only
        when a pair within ``pattern_need_mm`` is missing.
        """
        if self.pattern_reach_mm <= 0:
            return self.reserved
        ms, r = self.master_set, self.pattern_reach_mm
        x, _ = self.slave_points(u)
        g, _, _, dm = self.master(u, x)
        fi, qi = np.nonzero(np.isfinite(g) & (g < r))
        if len(fi) == 0:
            return self.reserved
        mid = ms.dofs[:, 2, 0]
        order = np.argsort(mid)
        closest = order[np.searchsorted(mid, dm[fi, qi, 2, 0], sorter=order)]
        # master facets with a node within the reach of the point (the closest one included:
        # its nodes may lie farther on a coarse mesh)
        nodes_x = ms.positions(u).reshape(-1, 2)
        nodes = cKDTree(nodes_x).query_ball_point(x[fi, qi], r)
        hits = np.repeat(np.arange(len(fi)), [len(h) for h in nodes])
        node = np.concatenate(nodes).astype(np.int64)
        facets = np.concatenate([node // 3, closest])
        slaves = np.concatenate([fi[hits], fi]).astype(np.int64)
        found = slaves * len(mid) + facets
        if self.reserved is not None:
            # every pair within pattern_need_mm already reserved: the step cannot close the
            # others, and adding them would cost a growth (a new analysis) for couplings it
            # does not use
            near = np.r_[np.linalg.norm(nodes_x[node] - x[fi[hits], qi[hits]], axis=1),
                         g[fi, qi]] < self.pattern_need_mm
            if np.isin(found[near], self._pairs).all():
                return self.reserved
        pair = np.unique(np.r_[found, self._pairs])
        if self.reserved is not None and np.array_equal(pair, self._pairs):
            return self.reserved
        s, m = pair // len(mid), pair % len(mid)
        dofs = np.concatenate([self.slave.dofs[s].reshape(-1, 6), ms.dofs[m].reshape(-1, 6)], axis=1)
        if self.weighting == "point":
            rows, cols = np.repeat(dofs, 12, axis=1).ravel(), np.tile(dofs, (1, 12)).ravel()
            P = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(ndofs, ndofs)).tocsr()  # only its pattern counts
        else:
            # a node's row couples the dofs of its facets and of their masters: every pair's
            # facet and master for its three nodes, and the nodes' other facets
            node3 = self._facet_rows
            touched = np.unique(node3[s])
            fo, ao = np.nonzero(np.isin(node3, touched))
            H = _incidence(np.r_[np.repeat(node3[s], 12, axis=1).ravel(), np.repeat(node3[fo, ao], 6)],
                           np.r_[np.tile(dofs, (1, 3)).ravel(), self.slave.dofs[fo].reshape(-1)],
                           self.n_rows, ndofs)
            P = (H.T @ H).tocsr()
        self.reserved, self._pairs = P, pair
        return P

    def _quadrature(self, u: np.ndarray):
        """Node rows: Gauss points per segment of the slave facet between the kinks of the master.

        The gap and the master's shape functions are smooth only on each master facet, so a rule
        over the whole slave facet integrates their kinks inexactly (0.6 % on the patch test).
        Near the master (within ``segment_reach_mm``, or with a pressed row) a facet is split where
        its closest master facet changes: at the point whose offset from the shared master node
        is normal to the master there. The split points move with ``u``; the integrand is
        continuous across them, so the tangent needs no term for that. Facets get GAUSS points
        per segment, padded to the same count with weightless copies of their end point.
        """
        if self.weighting != "node" or self.segment_reach_mm <= 0:
            return super()._quadrature(u)
        S, ms = self.slave, self.master_set
        pos, F = S.positions(u), len(S.facets)
        xs = np.r_[0.0, self.xi, 1.0]  # ends and Gauss points: where the master facet changes
        xp = np.einsum("sa,fak->fsk", _shape(xs)[0], pos)
        geometry = self._master_geometry(u)
        g, n, mf, eta = self._closest(geometry, xp)
        fin = np.isfinite(g)
        near = (fin & (g < self.segment_reach_mm)).any(axis=1) | (self.lam[self._facet_rows] > 0).any(axis=1)
        fi, ki = np.nonzero(fin[:, :-1] & fin[:, 1:] & (mf[:, :-1] != mf[:, 1:]) & near[:, None])
        cut = _kink(pos[fi], xs[ki], xs[ki + 1], geometry[0], ms.dofs[:, :2, 0], mf[fi, ki], mf[fi, ki + 1])
        count = np.bincount(fi, minlength=F)
        n_seg = int(count.max(initial=0)) + 1
        Q = GAUSS * n_seg
        take = np.r_[np.arange(1, GAUSS + 1), np.full(Q - GAUSS, GAUSS + 1)]  # unsplit: Gauss points, then end 1
        xi = np.broadcast_to(xs[take], (F, Q)).copy()
        wx = np.zeros((F, Q))
        wx[:, :GAUSS] = self.w
        x, g, n, mf, eta = xp[:, take], g[:, take], n[:, take], mf[:, take], eta[:, take]
        split = np.nonzero(count)[0]
        if len(split):
            bounds = np.ones((F, n_seg + 1))
            bounds[:, 0] = 0.0
            slot = np.arange(len(fi)) - np.searchsorted(fi, fi)  # fi is sorted (np.nonzero)
            bounds[fi, 1 + slot] = cut
            b = np.sort(bounds[split], axis=1)
            length = np.diff(b, axis=1)
            xi[split] = (b[:, :-1, None] + length[..., None] * self.xi).reshape(len(split), Q)
            wx[split] = (length[..., None] * self.w).reshape(len(split), Q)
            x[split] = np.einsum("fqa,fak->fqk", _shape(xi[split])[0], pos[split])
            g[split], n[split], mf[split], eta[split] = self._closest(geometry, x[split])
        jac = np.linalg.norm(np.einsum("fqa,fak->fqk", _shape(xi)[1], S.X), axis=-1)
        return xi, wx * jac, x, (g, n, _shape(eta)[0], ms.dofs[mf])

    def master(self, u: np.ndarray, x: np.ndarray):
        """Closest point on the curved master facets of every slave Gauss point (KD-tree, Newton)."""
        g, n, f, eta = self.closest(u, x)
        Nm, _ = _shape(eta)
        return g, n, Nm, self.master_set.dofs[f]

    def closest(self, u: np.ndarray, x: np.ndarray):
        """For points x (..., 2): gap, master normal, closest master facet (index into the
        master set) and its parameter eta in [0, 1]; gap inf (facet 0) where none is in reach.
        ``u = None``: the reference geometry."""
        return self._closest(self._master_geometry(u), x)

    def _master_geometry(self, u: np.ndarray | None):
        """Current master facets (M, 3, 2) and a KD-tree over their nodes, for :meth:`_closest`."""
        xm = self.master_set.X if u is None else self.master_set.positions(u)
        return xm, cKDTree(xm.reshape(-1, 2))

    def _closest(self, geometry, x: np.ndarray):
        """:meth:`closest` on a :meth:`_master_geometry`."""
        ms = self.master_set
        xm, tree = geometry
        flat = x.reshape(-1, 2)
        dist, idx = tree.query(flat, k=6, distance_upper_bound=self.search_mm)
        n_pts = len(flat)
        best_g, best_abs = np.full(n_pts, np.inf), np.full(n_pts, np.inf)
        best_f, best_eta, best_n = np.zeros(n_pts, int), np.zeros(n_pts), np.zeros((n_pts, 2))
        facet = idx // 3
        for k in range(idx.shape[1]):
            # a facet met again through another of its nodes projects to the same point, never a
            # strictly better one: skipped (about half the projections, the cost of the search)
            ok = np.isfinite(dist[:, k]) & ~(facet[:, :k] == facet[:, k:k + 1]).any(axis=1)
            if not ok.any():
                continue
            pts = np.nonzero(ok)[0]
            fac = facet[pts, k]
            eta, y, n = _project(flat[pts], xm[fac], ms.outward[fac])
            g = np.einsum("ij,ij->i", flat[pts] - y, n)
            d = np.linalg.norm(flat[pts] - y, axis=1)
            better = d < best_abs[pts]
            sel = pts[better]
            best_abs[sel], best_g[sel], best_f[sel] = d[better], g[better], fac[better]
            best_eta[sel], best_n[sel] = eta[better], n[better]
        shp = x.shape[:-1]
        return best_g.reshape(shp), best_n.reshape(shp + (2,)), best_f.reshape(shp), best_eta.reshape(shp)


class RigidContact(_SlaveContact):
    """Slave facets against a rigid curve given by its signed distance function.

    ``distance(x)`` returns (signed distance, positive on the free side; unit normal pointing to
    the free side) for points x (P, 2).
    """

    def __init__(self, slave: FacetSet, distance, eps: float, weighting: str = "point"):
        super().__init__(slave, eps, weighting=weighting)
        self.distance = distance

    def assemble(self, u: np.ndarray, ndofs: int):
        if self.weighting == "node" and self.reserved is None:
            # a node's row couples the nodes of its two facets, which no element does: the
            # couplings of the whole (small) slave surface are reserved once
            node3 = self._facet_rows
            H = _incidence(np.repeat(node3, 6, axis=1).ravel(), np.repeat(self.slave.dofs.reshape(-1, 1, 6), 3,
                                                                            axis=1).ravel(), self.n_rows, ndofs)
            self.reserved = (H.T @ H).tocsr()
        return super().assemble(u, ndofs)

    def master(self, u: np.ndarray, x: np.ndarray):
        g, n = self.distance(x.reshape(-1, 2))
        shp = x.shape[:2]
        return g.reshape(shp), n.reshape(shp + (2,)), np.zeros(shp + (0,)), np.zeros(shp + (0, 2), dtype=int)


def facet_pressure(state: ContactState) -> np.ndarray:
    """Facet-averaged contact pressure (MPa, (F,)) of every slave facet: integral of p / length."""
    return (state.pressure * state.weight).sum(axis=1) / state.weight.sum(axis=1)
