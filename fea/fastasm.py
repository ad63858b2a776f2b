"""Vectorised total Lagrangian St Venant-Kirchhoff assembly for vector P2 triangles.

scikit-fem assembles a bilinear form by calling it once per pair of local basis functions
(144 calls for vector P2); the SVK tangent then takes 5 s on the quick flexspline. Here the
whole element matrix comes from one einsum over the scalar shape-function gradients:
``K = integral (B^T D B + delta_cd grad N_j . S grad N_i)`` with B the nonlinear strain matrix
(Voigt, engineering shear) and S the second Piola-Kirchhoff stress. Checked against the forms
of :mod:`fea.elasticity` to roundoff (tests/test_elasticity.py).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix


class SVKAssembler:
    """Internal force and tangent of one body; ``vector`` and ``scalar`` are P2 bases on the
    same elements (scikit-fem numbers vector local dof k as scalar function k // 2, component
    k % 2)."""

    def __init__(self, vector, scalar, lam: float, mu: float):
        self.vb = vector
        self.lam, self.mu = lam, mu
        self.dN = np.stack([b[0].grad for b in scalar.basis])  # (6, 2, nel, nq)
        self.dx = vector.dx  # (nel, nq)
        self.dofs = vector.element_dofs  # (12, nel)
        self.D = np.array([[lam + 2 * mu, lam, 0.0], [lam, lam + 2 * mu, 0.0], [0.0, 0.0, mu]])
        nel = self.dofs.shape[1]
        rows = np.broadcast_to(self.dofs[:, None, :], (12, 12, nel)).ravel()
        cols = np.broadcast_to(self.dofs[None, :, :], (12, 12, nel)).ravel()
        # the CSR pattern never changes: map every element entry to its slot once, then each
        # assembly is one bincount (COO to CSR conversion was a third of the assembly time)
        n = vector.N
        P = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)).tocsr()
        P.sum_duplicates()
        P.sort_indices()
        keys = np.repeat(np.arange(n, dtype=np.int64), np.diff(P.indptr)) * n + P.indices
        self.slot = np.searchsorted(keys, rows.astype(np.int64) * n + cols)
        self.indptr, self.indices = P.indptr, P.indices

    def assemble(self, u: np.ndarray):
        """(internal force vector, tangent matrix) at the displacement u."""
        dN = self.dN
        ue = u[self.dofs]  # (12, nel)
        ux, uy = ue[0::2], ue[1::2]  # (6, nel)
        # deformation gradient F_cl = delta_cl + sum_i u_ic dN_i/dx_l, shape (2, 2, nel, nq)
        H = np.stack([np.einsum("ie,ileq->leq", ux, dN), np.einsum("ie,ileq->leq", uy, dN)])
        F = H.copy()
        F[0, 0] += 1.0
        F[1, 1] += 1.0
        C = np.einsum("kieq,kjeq->ijeq", F, F)
        E = 0.5 * C
        E[0, 0] -= 0.5
        E[1, 1] -= 0.5
        trE = E[0, 0] + E[1, 1]
        S = 2 * self.mu * E
        S[0, 0] += self.lam * trE
        S[1, 1] += self.lam * trE
        # nonlinear strain matrix B (3, 12, nel, nq): local dof k = (i, c)
        nel, nq = self.dx.shape
        B = np.empty((3, 6, 2, nel, nq))
        for c in (0, 1):
            B[0, :, c] = F[c, 0][None] * dN[:, 0]
            B[1, :, c] = F[c, 1][None] * dN[:, 1]
            B[2, :, c] = F[c, 0][None] * dN[:, 1] + F[c, 1][None] * dN[:, 0]
        B = B.reshape(3, 12, nel, nq)
        Sv = np.stack([S[0, 0], S[1, 1], S[0, 1]])  # Voigt (3, nel, nq)
        # batched matrix products per quadrature point: a quarter faster than one einsum over
        # all indices (1.0 s against 1.3-1.4 s on the quick FS), no (nel, nq, 12, 12) temporary
        f = np.zeros((nel, 12))
        Km = np.zeros((nel, 12, 12))
        G = np.zeros((nel, 6, 6))
        for q in range(nq):
            w = self.dx[:, q][:, None, None]
            Bq = np.ascontiguousarray(B[..., q].transpose(2, 0, 1))  # (nel, 3, 12)
            BtW = Bq.transpose(0, 2, 1) * w  # (nel, 12, 3)
            f += (BtW @ Sv[:, :, q].T[:, :, None])[..., 0]
            Km += BtW @ (self.D @ Bq)
            a = np.ascontiguousarray(dN[..., q].transpose(2, 0, 1))  # (nel, 6, 2)
            G += (a * w) @ S[..., q].transpose(2, 0, 1) @ a.transpose(0, 2, 1)
        Km = Km.transpose(1, 2, 0).reshape(6, 2, 6, 2, nel)
        G = G.transpose(1, 2, 0)
        f = f.T
        Km[:, 0, :, 0] += G
        Km[:, 1, :, 1] += G
        n = self.vb.N
        fint = np.bincount(self.dofs.ravel(), weights=f.ravel(), minlength=n)
        data = np.bincount(self.slot, weights=Km.reshape(12, 12, nel).ravel(), minlength=len(self.indices))
        K = csr_matrix((data, self.indices, self.indptr), shape=(n, n))
        K.has_sorted_indices = True  # and no duplicates: nothing may rewrite the shared pattern
        return fint, K
