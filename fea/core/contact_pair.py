"""Penalty contact of a slave facet set against a deformable master facet set.

Segment-to-segment: the gap is taken at the Gauss points of every slave facet, each projected
(Newton, closest point) onto the curved quadratic master facets found by a KD-tree;
node-to-segment with quadratic elements is avoided because it gives alternating corner and
mid-side pressures. The pressure, force and tangent are :mod:`fea.core.contact_base`'s; here the
search, the projection, the segment rules of node rows, the gap's second derivative and the
couplings a load step may need (:meth:`ContactPair.reserve`). Units: mm, MPa.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.spatial import cKDTree

from .contact_base import GAUSS, _incidence, _SlaveContact
from .contact_state import ContactState
from .facets import FacetSet, _kink, _project, _shape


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
        # torque turns the teeth by about 6 um); a wider reach costs entries, not LU time
        # (docs/studies/reserved_couplings.md, benchmarks/bench_reach.py)
        self.pattern_reach_mm = 0.02
        # a later step adds to the reservation only where a pair this close (mm) is missing: the
        # pairs the last reservation left out that drift into the reach without coming near
        # grew the pattern at the start of every torque level (for couplings no level used;
        # docs/studies/newton.md). 5 um is more than the largest torque level
        # closes (the traditional 200 % level turns the teeth by 4.5 um: 211 urad at 21.5 mm);
        # a pair that does close from farther still enters the pattern, as one growth
        self.pattern_need_mm = 0.005
        # the gap's second derivative in the tangent (_geometric): off, because it made the gear
        # solves slower. It makes the tangent exact and the last steps of a pass quadratic, but
        # the active set then takes longer to settle (docs/studies/newton.md)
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

    def reserve(self, u: np.ndarray, ndofs: int) -> csr_matrix | None:
        """Add to :attr:`reserved` (a sparse pattern, ndofs x ndofs) the couplings of every
        (slave facet, master facet) pair within ``pattern_reach_mm`` of each other at ``u``.

        The Newton system puts them into its pattern once (:meth:`fea.core.system.SystemMatrix.reserve`),
        so a contact zone that spreads or slides during the step finds its entries in place: each
        new coupling costs PARDISO a new symbolic analysis (seconds at the paper preset), and the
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

    def master(self, u: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Closest point on the curved master facets of every slave Gauss point (KD-tree, Newton)."""
        g, n, f, eta = self.closest(u, x)
        Nm, _ = _shape(eta)
        return g, n, Nm, self.master_set.dofs[f]

    def closest(self, u: np.ndarray | None, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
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
