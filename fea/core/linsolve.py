"""Sparse direct solves: MKL PARDISO (pypardiso) when it is installed, SuperLU otherwise.

PARDISO is faster than SuperLU on the gear's matrices and needs less memory
(docs/studies/linear_solvers.md); it installs from PyPI as a wheel (with MKL). SuperLU stays the
fallback so swg runs wherever scipy does.

Symmetric systems (frictionless contact) use PARDISO's symmetric indefinite factorisation
(mtype -2, the upper triangle only), faster than its general LU.

PARDISO's symbolic analysis (fill-reducing ordering, phase 11) costs a multiple of its numerical
factorisation on these matrices. It depends only on the sparsity pattern, and a Newton step changes the pattern only where
contact points switch. So every matrix is embedded in the union of the
patterns analysed so far (:class:`_Pardiso`): the analysis is redone only when a new coupling
appears, and otherwise a Newton step costs one numerical factorisation and one substitution.

Most loaded Newton steps need not even that: a solve asked for with ``rtol`` first tries a few
iterations of :func:`fea.core.krylov.fgmres` with the LU PARDISO holds (of an earlier matrix on the
same pattern) as the preconditioner, and factorises only when they do not reach ``rtol``.
"""

from __future__ import annotations

import ctypes
from functools import cache

import numpy as np
from scipy.sparse import csr_matrix, triu
from scipy.sparse.linalg import spsolve

from .krylov import fgmres


@cache
def _pypardiso():
    """pypardiso, imported at the first solve (None without it): loading MKL takes seconds that a
    command which never solves (a refused case, a plot) need not pay."""
    try:  # pragma: no cover - depends on the installation
        import pypardiso
    except ImportError:  # pragma: no cover
        return None
    return pypardiso


def backend() -> str:
    """The sparse direct solver :func:`solve` uses by default: "pardiso" when pypardiso imports
    (with its MKL), else "superlu"."""
    return "pardiso" if _pypardiso() is not None else "superlu"


_SOLVERS: dict[int, "_Pardiso"] = {}
# calling MKL directly needs the handle's ctypes function and state (pypardiso 0.4.x)
_DIRECT_STATE = ("_mkl_pardiso", "pt", "_pt_type", "perm", "iparm", "msglvl", "mtype")


@cache
def phased() -> bool:
    """Whether pypardiso has the separate phases swg keeps its analysis with (set_phase,
    _call_pardiso, _check_A, _check_b: pypardiso 0.4.x)."""
    pp = _pypardiso()
    return pp is not None and all(hasattr(pp.PyPardisoSolver, m)
                                  for m in ("set_phase", "_call_pardiso", "_check_A", "_check_b"))


# a value no stiffness entry can cancel: union-pattern entries that A lacks are this, not 0
_TINY = 1e-300
# relative residual above which a solve is redone from a fresh analysis (or with matching): with
# held dofs as unit rows the paper-preset matrix (2.3 M dofs) reached only 1e-7, at the stiffness
# scale (fea.core.system) 1e-12; a Newton step accurate to 1e-6 still converges (its error is 1e-6 of
# a residual that is itself shrinking)
_REFINE_TOL = 1e-6
# Krylov iterations on the held LU before a new factorisation (one is a substitution, a product
# with the matrix and an orthogonalisation: a fraction of an LU and its substitution); and they
# give up once the residual after iteration j is above KRYLOV_PACE ** j. Measured beside every
# loaded solve of both quick models (docs/studies/newton.md, "Newton directions from the last
# LU"): few of the histories the pace stopped would have reached 1e-2 within five iterations, most
# of those at four or five (about the break-even), so it saves more than it loses.
KRYLOV_MAXITER = 5
KRYLOV_PACE = 0.45


class _Pardiso:
    """One PARDISO handle of a matrix type, keeping its symbolic analysis across solves."""

    def __init__(self, mtype: int):
        self.handle = _pypardiso().PyPardisoSolver(mtype=mtype)
        self.direct = phased() and all(hasattr(self.handle, a) for a in _DIRECT_STATE)
        self.mtype = mtype
        self.pattern = None  # (indptr, indices): the union of the patterns analysed
        self.analyses = 0
        self.residuals: list[float] = []  # relative residual of every solve (a diagnosis)
        self._one_based = None  # (indices, indptr, ia, ja) of the last pattern called
        self.factored = False  # whether PARDISO holds an LU on the analysed pattern
        self.matching = mtype != 11
        if mtype == 11:
            self._set_matching(False)
        elif mtype == -2:
            # MKL's values for a symmetric indefinite matrix (Bunch-Kaufman pivots, perturbation
            # 1e-8, no scaling or matching) with the parallel nested dissection, set explicitly:
            # with iparm 1 = 0 (all defaults) every substitution runs two refinement steps
            # (docs/studies/pardiso_settings.md)
            for i, v in ((1, 1), (2, 3), (10, 8), (21, 1)):
                self.handle.set_iparm(i, v)

    def _set_matching(self, on: bool) -> None:
        """MKL's settings for an unsymmetric matrix (pypardiso numbers iparm from 1, as MKL's
        Fortran documentation does) with or without its weighted matching and scaling (iparm 11,
        13), which are meant for saddle-point systems; this tangent is a stiffness with a strong
        diagonal and small unsymmetric friction terms. On the paper-preset model (2.3 M dofs)
        without them the factorisation and the solve were faster, to the same residual (1.5e-7
        against 1.0e-7, with the held dofs as unit rows; 1e-12 loaded, at the stiffness scale). A
        solve that misses the residual tolerance anyway is redone with them (:meth:`solve`).

        The ordering is minimum degree (iparm 2 = 0). On the loaded paper-preset matrix (1.14 M
        dofs, 27.7 M entries, two threads; docs/studies/pardiso_settings.md) its analysis was
        faster than METIS's nested dissection (serial or parallel), with 9 % fewer factor entries
        (117.5 M against 128.9 M), the same LU time and residual, and a slightly longer
        substitution. A whole traditional paper-preset solve spent less time in its linear solves
        than with the parallel METIS (every figure the same to the digit). (MKL's improved
        two-level factorisation, iparm 24 = 10, shortened the LU, but it needs nested dissection
        and it crashed quick-preset solves with a general protection fault inside MKL, at varying
        addresses: not used.)"""
        for i, v in ((1, 1), (2, 0), (10, 13), (11, int(on)), (13, int(on))):
            self.handle.set_iparm(i, v)
        self.matching = on

    def _phase(self, phase: int, M, b):
        self.handle.set_phase(phase)
        if not self.direct:
            return self.handle._call_pardiso(M, b)
        # pypardiso's call converts both index arrays to one-based copies on every phase, a fifth
        # of a loaded paper-preset Newton step (docs/studies/linear_solvers.md): here they are
        # converted once per pattern and MKL is called with them directly
        if self._one_based is None or not _same(self._one_based[0], M.indices) or \
                not _same(self._one_based[1], M.indptr):
            self._one_based = (M.indices, M.indptr, (M.indptr + 1).astype(np.int32),
                               (M.indices + 1).astype(np.int32))
        ia, ja = self._one_based[2:]
        h = self.handle
        x = np.zeros_like(b)
        error = ctypes.c_int32(0)
        i32, f64 = ctypes.POINTER(ctypes.c_int32), ctypes.POINTER(ctypes.c_double)
        h._mkl_pardiso(h.pt.ctypes.data_as(ctypes.POINTER(h._pt_type[0])), ctypes.byref(ctypes.c_int32(1)),
                       ctypes.byref(ctypes.c_int32(1)), ctypes.byref(ctypes.c_int32(h.mtype)),
                       ctypes.byref(ctypes.c_int32(h.phase)), ctypes.byref(ctypes.c_int32(M.shape[0])),
                       M.data.ctypes.data_as(f64), ia.ctypes.data_as(i32), ja.ctypes.data_as(i32),
                       h.perm.ctypes.data_as(i32), ctypes.byref(ctypes.c_int32(1 if b.ndim == 1 else b.shape[1])),
                       h.iparm.ctypes.data_as(i32), ctypes.byref(ctypes.c_int32(h.msglvl)),
                       b.ctypes.data_as(f64), x.ctypes.data_as(f64), ctypes.byref(error))
        if error.value != 0:
            raise _pypardiso().pardiso_wrapper.PyPardisoError(error.value)
        return np.ascontiguousarray(x)

    def _on_pattern(self, M) -> bool:
        """Whether M's sorted CSR pattern is the analysed one (the same arrays, as
        :class:`fea.core.system.SystemMatrix` hands over, or equal ones)."""
        if self.pattern is None or not M.has_sorted_indices:
            return False
        indptr, indices = self.pattern
        if _same(M.indices, indices) and _same(M.indptr, indptr):
            return True
        return M.shape[0] + 1 == len(indptr) and M.nnz == len(indices) and np.array_equal(M.indptr, indptr) \
            and np.array_equal(M.indices, indices)

    def near(self, M, b: np.ndarray, A, rtol: float, info: dict) -> np.ndarray | None:
        """x with ||A x - b|| <= rtol ||b|| from Krylov iterations on the held LU, or None when
        there is none on M's pattern or they do not reach ``rtol`` (:data:`KRYLOV_MAXITER`,
        :data:`KRYLOV_PACE`). ``info["krylov"]`` counts the iterations spent."""
        if not (phased() and self.factored and self._on_pattern(M)):
            return None
        self.handle._check_A(M)
        cols = b.reshape(len(b), -1)
        x = np.empty_like(cols)
        for k in range(cols.shape[1]):
            res = fgmres(A.__matmul__, lambda v: self._phase(33, M, np.ascontiguousarray(v)),
                         np.ascontiguousarray(cols[:, k]), rtol, KRYLOV_MAXITER, KRYLOV_PACE)
            info["krylov"] = info.get("krylov", 0) + res.iterations
            if res.x is None:
                return None
            x[:, k] = res.x
        return x.reshape(b.shape)

    def solve(self, M, b: np.ndarray, A=None) -> np.ndarray:
        """x with A x = b, where M is what PARDISO takes (A, or its upper triangle when symmetric)."""
        if not phased():  # a pypardiso without its phase interface: analyse every time
            return self.handle.solve(M, b)
        A = M if A is None else A
        fresh = False
        version = getattr(M, "swg_pattern", None)
        if self._on_pattern(M):
            E = M
        elif version is not None and M.has_sorted_indices:
            # a fea.core.system matrix on a grown pattern: it contains the analysed one, so it is
            # analysed as it is (a union would also drop the explicit zeros it carries)
            E, fresh = M, True
        else:
            P = self.pattern
            grown = P is None or len(P[0]) != M.shape[0] + 1
            if grown:
                E = M.tocsr(copy=True)
            else:  # M's values on the union pattern
                E = (M + csr_matrix((np.full(len(P[1]), _TINY), P[1], P[0]), shape=M.shape)).tocsr()
            E.sum_duplicates()
            E.sort_indices()
            fresh = grown or E.nnz != len(P[1])
        self.handle._check_A(E)
        b = self.handle._check_b(E, b)
        if fresh:
            self._analyse(E)
        x = self._factor_solve(E, b)
        res = _residual(A, x, b)
        if res > _REFINE_TOL and not fresh:  # an ordering for other values pivots badly: start afresh
            self._analyse(E)
            x = self._factor_solve(E, b)
            res = _residual(A, x, b)
        if res > _REFINE_TOL and not self.matching:  # pivots perturbed without matching: use it
            self._set_matching(True)
            self._analyse(E)
            x = self._factor_solve(E, b)
            res = _residual(A, x, b)
        self.residuals.append(res)
        return x

    def _factor_solve(self, E, b):
        self._phase(22, E, b)
        self.factored = True
        return self._phase(33, E, b)

    def _analyse(self, E) -> None:
        self.factored = False
        self.pattern = (E.indptr, E.indices)  # E is never written to afterwards
        self._phase(11, E, np.zeros((E.shape[0], 1)))
        self.analyses += 1


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether a and b are the same array in memory. Not ``a is b``: scipy's CSR constructor
    stores a view of the index arrays it is given, so every matrix fea.core.system assembles has
    new index objects on the same buffers (the one-based copies were remade on every solve:
    24 % of a loaded paper-preset step, py-spy). The caller keeps a reference to a, so its
    buffer cannot be freed and reused while compared."""
    ia, ib = a.__array_interface__, b.__array_interface__
    return ia["data"] == ib["data"] and ia["shape"] == ib["shape"] and ia["strides"] == ib["strides"] \
        and a.dtype == b.dtype


def _residual(M, x: np.ndarray, b: np.ndarray) -> float:
    r = M @ x - b
    return float(np.linalg.norm(r) / max(np.linalg.norm(b), 1e-300))


def solve(A, b: np.ndarray, backend: str | None = None, symmetric: bool = False, upper=None,
          rtol: float | None = None, info: dict | None = None) -> np.ndarray:
    """Solve A x = b (b of shape (n,) or (n, k)) for a sparse A; ``symmetric`` promises A = A^T,
    ``upper`` may hand over its upper triangle (:meth:`fea.core.system.SystemMatrix.upper`).

    With ``rtol`` (PARDISO only) an approximate x, ``||A x - b|| <= rtol ||b||``, may come from
    Krylov iterations on the LU of an earlier matrix on A's pattern (:meth:`_Pardiso.near`);
    otherwise A is factorised. ``info`` (a dict) receives ``krylov``, the iterations spent, and
    ``factorised``, whether A was factorised."""
    info = {} if info is None else info
    info.update(krylov=0, factorised=True)
    b = np.asarray(b, dtype=float)
    if backend in (None, "pardiso") and _pypardiso() is not None:
        mtype = -2 if symmetric else 11
        solver = _SOLVERS.get(mtype)
        if solver is None:
            solver = _SOLVERS[mtype] = _Pardiso(mtype)
        if symmetric:
            M = upper if upper is not None else triu(A, format="csr")
        else:  # a CSR matrix as it is: a new wrapper would lose its fea.core.system pattern version
            M = A if getattr(A, "format", None) == "csr" else csr_matrix(A)
        if rtol is not None:
            x = solver.near(M, b, A, rtol, info)
            if x is not None:
                info["factorised"] = False
                return x
        return solver.solve(M, b, A)
    return spsolve(A.tocsc(), b)
