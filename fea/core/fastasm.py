"""Vectorised total Lagrangian St Venant-Kirchhoff assembly for vector P2 triangles.

scikit-fem assembles a bilinear form by calling it once per pair of local basis functions
(144 calls for vector P2), too slow for a Newton loop on the flexspline. Here the
whole element matrix comes from one einsum over the scalar shape-function gradients:
``K = integral (B^T D B + delta_cd grad N_j . S grad N_i)`` with B the nonlinear strain matrix
(Voigt, engineering shear) and S the second Piola-Kirchhoff stress. Checked against the forms
of :mod:`fea.core.elasticity` to roundoff (tests/test_elasticity.py).
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix


# elements per block of the element loop: the block's temporaries stay in cache, where all
# elements at once make every temporary hundreds of MB (docs/studies/linear_solvers.md)
BLOCK = 1024
# threads over the blocks: numpy's einsum, matmul and ufunc loops release the GIL, and nothing
# else runs while the elements are evaluated (PARDISO's threads are idle then). OMP_NUM_THREADS
# caps them as it caps MKL's (cases.run gives each of its side-by-side solves one thread).
def _thread_cap() -> int:
    """OMP_NUM_THREADS's first level (it may list nested ones, "4,2"), 2 when unset or unreadable."""
    try:
        return int(os.environ.get("OMP_NUM_THREADS", "2").split(",")[0])
    except ValueError:
        return 2


THREADS = max(1, min(2, os.cpu_count() or 1, _thread_cap()))
_POOL: ThreadPoolExecutor | None = None


def _map_blocks(fn, nel: int) -> list:
    """[fn(slice) for each block of BLOCK elements], on THREADS threads, in block order."""
    global _POOL
    blocks = [slice(s, min(nel, s + BLOCK)) for s in range(0, nel, BLOCK)]
    if THREADS < 2 or len(blocks) < 4:
        return [fn(e) for e in blocks]
    if _POOL is None:
        _POOL = ThreadPoolExecutor(THREADS)
    return list(_POOL.map(fn, blocks))


class SVKAssembler:
    """Internal force and tangent of one body on its vector P2 basis (scikit-fem numbers vector
    local dof k as scalar function k // 2, component k % 2: the gradient of function 2i is that
    of scalar function i in its first row). ``scalar``, a scalar P2 basis on the same elements,
    is an older way to give the same gradients."""

    def __init__(self, vector, scalar=None, lam: float = 0.0, mu: float = 0.0):
        self.vb = vector
        self.lam, self.mu = lam, mu
        if scalar is None:
            self.dN = np.stack([vector.basis[2 * i][0].grad[0] for i in range(6)])  # (6, 2, nel, nq)
        else:
            self.dN = np.stack([b[0].grad for b in scalar.basis])
        self.dx = vector.dx  # (nel, nq)
        self.dofs = vector.element_dofs  # (12, nel)
        self.D = np.array([[lam + 2 * mu, lam, 0.0], [lam, lam + 2 * mu, 0.0], [0.0, 0.0, mu]])
        nel = self.dofs.shape[1]
        n = vector.N
        # the CSR pattern never changes: map every element entry to its slot once (one sort of
        # the entry keys), then each assembly is one bincount. Entries run element by element
        # (e, k, l): consecutive writes then land in the same few rows (in (k, l, e) order each
        # (k, l) is a pass over the whole matrix)
        dT = self.dofs.T.astype(np.int64)
        keys = (dT[:, :, None] * n + dT[:, None, :]).ravel()
        unique, slot = _unique_inverse(keys)
        self.slot = slot.astype(np.int32) if len(unique) < 2 ** 31 else slot  # half the memory
        self.indices = (unique % n).astype(np.int32)
        self.indptr = np.zeros(n + 1, dtype=np.int32)
        np.cumsum(np.bincount(unique // n, minlength=n), out=self.indptr[1:])
        self._rows = dT.ravel()  # (e, k): the force's scatter
        self._f = np.empty((nel, 12))
        self._K = np.empty((nel, 12, 12))  # reused: fresh pages of 300 MB per step cost time too
        self._last = None  # (u, internal force, element matrices, energy) of the last element_state

    def _block(self, u: np.ndarray, e: slice, tangent: bool = True):
        """Element force (12, ne), tangent (ne, 12, 12) and energy of the elements e."""
        dN, w = self.dN[:, :, e], self.dx[e]  # (6, 2, ne, nq), (ne, nq)
        ue = u[self.dofs[:, e]]
        # deformation gradient F_cl = delta_cl + sum_i u_ic dN_i/dx_l, shape (2, 2, ne, nq)
        F = np.stack([np.einsum("ie,ileq->leq", ue[0::2], dN), np.einsum("ie,ileq->leq", ue[1::2], dN)])
        F[0, 0] += 1.0
        F[1, 1] += 1.0
        E = 0.5 * np.einsum("kieq,kjeq->ijeq", F, F)
        E[0, 0] -= 0.5
        E[1, 1] -= 0.5
        trE = E[0, 0] + E[1, 1]
        energy = float(np.sum(w * (0.5 * self.lam * trE ** 2 + self.mu * np.einsum("ijeq,ijeq->eq", E, E))))
        S = 2 * self.mu * E
        S[0, 0] += self.lam * trE
        S[1, 1] += self.lam * trE
        # nonlinear strain matrix B (3, 12, ne, nq), Voigt with engineering shear: local dof (i, c)
        B = np.empty((3, 6, 2) + w.shape)
        for c in (0, 1):
            B[0, :, c] = F[c, 0][None] * dN[:, 0]
            B[1, :, c] = F[c, 1][None] * dN[:, 1]
            B[2, :, c] = F[c, 0][None] * dN[:, 1] + F[c, 1][None] * dN[:, 0]
        B = B.reshape((3, 12) + w.shape)
        Sw = np.stack([S[0, 0], S[1, 1], S[0, 1]]) * w  # (3, ne, nq)
        f = np.einsum("akeq,aeq->ke", B, Sw)
        if not tangent:
            return f, None, energy
        # K_e = sum_q w B_q^T D B_q (material) + w dN_i . S dN_j (geometric, on both
        # components): batched matrix products with the element as the batch index, the (strain
        # component, point) pairs stacked as rows, so BLAS does the sums in one call per block
        ne, nq = w.shape
        Bm = B.transpose(2, 0, 3, 1).reshape(ne, 3 * nq, 12)  # (e, (a, q), k)
        DB = np.einsum("ab,bkeq,eq->eaqk", self.D, B, w).reshape(ne, 3 * nq, 12)
        K = np.matmul(Bm.transpose(0, 2, 1), DB)  # (e, 12, 12)
        dNm = dN.transpose(2, 0, 1, 3).reshape(ne, 6, 2 * nq)  # (e, i, (m, q))
        SdN = np.einsum("mneq,jneq,eq->emqj", S, dN, w).reshape(ne, 2 * nq, 6)
        G = np.matmul(dNm, SdN)  # (e, 6, 6)
        Kv = K.reshape(ne, 6, 2, 6, 2)
        Kv[:, :, 0, :, 0] += G
        Kv[:, :, 1, :, 1] += G
        return f, K, energy

    def element_terms(self, u: np.ndarray) -> tuple[np.ndarray, "ElementMatrices"]:
        """(internal force vector, tangent as element matrices) at the displacement u. The
        element matrices live in a buffer the next call overwrites."""
        return self.element_state(u)[:2]

    def element_state(self, u: np.ndarray) -> tuple[np.ndarray, "ElementMatrices", float]:
        """:meth:`element_terms` and the stored energy (N mm per unit thickness), in one pass.

        A call at the displacement of the last one returns its result without a new pass: every
        Newton loop of :func:`fea.core.solver.solve_contact` after a multiplier update or before the
        tight tolerance starts where the last one ended, and a pass over the FS is not cheap."""
        last = self._last
        if last is not None and np.array_equal(last[0], u):
            return last[1].copy(), last[2], last[3]
        f, K = self._f, self._K

        def block(e: slice) -> float:
            fb, Kb, eb = self._block(u, e)
            f[e], K[e] = fb.T, Kb  # disjoint rows: the threads never write the same entry
            return eb

        energy = sum(_map_blocks(block, self.dofs.shape[1]), 0.0)  # summed in block order
        fint = np.bincount(self._rows, weights=f.ravel(), minlength=self.vb.N)
        K = ElementMatrices(K.reshape(-1), self.slot, self.indices, self.indptr, self.vb.N)
        self._last = (u.copy(), fint.copy(), K, energy)
        return fint, K, energy

    def assemble(self, u: np.ndarray):
        """(internal force vector, tangent matrix) at the displacement u."""
        fint, K = self.element_terms(u)
        return fint, K.tocsr()

    def energy(self, u: np.ndarray) -> float:
        """Stored energy (St Venant-Kirchhoff) at the displacement u (N mm per unit thickness)."""
        return sum(_map_blocks(lambda e: self._block(u, e, tangent=False)[2], self.dofs.shape[1]), 0.0)


@dataclass
class ElementMatrices:
    """A sparse n x n matrix as the sum of element matrices: ``values[i]`` adds to the entry at
    position ``slot[i]`` of the CSR pattern (``indices``, ``indptr``). :class:`fea.core.system.SystemMatrix`
    scatters the values straight into its own pattern (one pass instead of two: the element sum,
    then its copy into the system's)."""

    values: np.ndarray   # (E * 144,) element entries, element by element
    slot: np.ndarray     # (E * 144,) their positions in the pattern
    indices: np.ndarray  # the pattern (sorted, canonical)
    indptr: np.ndarray
    n: int

    @property
    def nnz(self) -> int:
        return len(self.indices)

    @property
    def shape(self) -> tuple[int, int]:
        return (self.n, self.n)

    def tocsr(self) -> csr_matrix:
        data = np.zeros(self.nnz)
        np.add.at(data, self.slot, self.values)  # steadier than a bincount on the paper-preset FS
        K = csr_matrix((data, self.indices, self.indptr), shape=self.shape)
        K.has_sorted_indices = True  # and no duplicates: nothing may rewrite the shared pattern
        K.has_canonical_format = True
        return K


def _unique_inverse(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(keys, return_inverse=True)`` by one stable argsort, which is faster on keys
    that come element by element in runs (docs/studies/linear_solvers.md). On random keys it
    gains nothing."""
    order = np.argsort(keys, kind="stable")
    ordered = keys[order]
    first = np.empty(len(keys), bool)
    first[:1] = True
    np.not_equal(ordered[1:], ordered[:-1], out=first[1:])
    inverse = np.empty(len(keys), np.int64)
    inverse[order] = np.cumsum(first) - 1
    return ordered[first], inverse


def small_strain_stiffness(vector, lam: float, mu: float) -> csr_matrix:
    """Small-strain stiffness of one body: the SVK tangent at u = 0 (F = I, S = 0), many
    times faster than ``asm(stiffness, ...)`` (docs/studies/linear_solvers.md)."""
    return SVKAssembler(vector, None, lam, mu).assemble(np.zeros(vector.N))[1]
