"""The Newton system matrix of all dofs on one CSR pattern that only grows, filled in place.

Summing the bulk and contact matrices and slicing out the free dofs would make four full-size
copies per Newton step, most of a paper-preset step's time and memory
(docs/studies/linear_solvers.md). Here the terms are added into one data array by precomputed slots:
the bulk's slots are found once per pattern (its matrices keep their pattern), the contact's
few thousand entries every step. Fixed dofs stay in the system as diagonal rows and columns
(their right-hand side is zero), so nothing is sliced; and PARDISO sees the same pattern every
step, so it keeps its symbolic analysis (:mod:`fea.core.linsolve`). Contact couplings not seen before
are inserted into the pattern, which is rare once a load step's contact zone is known.
"""

from __future__ import annotations

from itertools import count

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix

from .fastasm import ElementMatrices

_SERIAL = count()  # tells systems apart in the versions they stamp on their matrices


class SystemMatrix:
    """Sum of sparse n x n matrices on a growing pattern, diagonal at the ``fixed`` dofs.

    Parameters
    ----------
    n : int
        Number of dofs.
    fixed : numpy.ndarray
        Dofs held at their current values (their rows and columns become diagonal, at the mean
        size of the other diagonal entries).
    """

    def __init__(self, n: int, fixed: np.ndarray):
        self.n = n
        self.fixed = np.zeros(n, bool)
        self.fixed[np.asarray(fixed, dtype=np.int64)] = True
        self.indptr = self.indices = None
        self.growths = 0  # pattern growths (each one costs PARDISO a new analysis)
        self._cache: dict[tuple, tuple] = {}  # index-buffer addresses -> (the buffers, slots)
        self._upper = None
        self._data = None  # the matrix's data, reused by every assembly
        self._reserved: list = []  # the patterns reserve took last
        self._pending: list = []  # reserved before the first assembly
        self._serial = next(_SERIAL)

    @property
    def version(self) -> tuple[int, int]:
        """(this system, pattern growths): the patterns of one system only grow, so a matrix of
        a later version contains every entry of an earlier one (explicit zeros included, which a
        sparse sum would drop)."""
        return (self._serial, self.growths)

    def reserve(self, pattern) -> None:
        """Put the entries of ``pattern`` (sparse, n x n; its values are ignored) into the
        pattern: couplings that later terms may have (the contact's, :meth:`fea.core.contact_pair.ContactPair.reserve`).
        Each pattern object is taken once; missing entries are inserted as one growth."""
        if pattern is None or any(pattern is p for p in self._reserved):
            return
        self._reserved = self._reserved[-3:] + [pattern]  # the last few, to skip them next time
        if self.indices is None:  # the first assembly takes it into its union
            self._pending.append(pattern)
            return
        t = _canonical(pattern)
        rows = np.repeat(np.arange(self.n, dtype=np.int64), np.diff(t.indptr))
        absent = _find(self.indptr, self.indices, self.n, rows, t.indices) < 0
        if absent.any():
            self._insert(rows[absent] * self.n + t.indices[absent])

    def assemble(self, terms: list) -> csr_matrix:
        """The sum of ``terms`` (sparse, n x n, or element matrices; None skipped) on the pattern.

        The matrix shares its data with the system: the next call overwrites it (copy it to
        keep it)."""
        terms = [_canonical(t) for t in terms if t is not None and t.nnz]
        if self.indices is None:
            self._grow(terms + [_canonical(p) for p in self._pending])
            self._pending = []
        slots = [self._slots(t) for t in terms]
        missing = [_keys(t, s < 0, self.n) for t, s in zip(terms, slots) if (s < 0).any()]
        if missing:
            self._insert(np.unique(np.concatenate(missing)))
            slots = [self._slots(t) for t in terms]
        # one data buffer for every step: a fresh array of hundreds of MB costs its page faults
        # on every step, worst when another process competes for memory (docs/studies/linear_solvers.md)
        if self._data is None or len(self._data) != len(self.indices):
            self._data = np.zeros(len(self.indices))
        else:
            self._data.fill(0.0)
        data = self._data
        for t, s in zip(terms, slots):
            # np.add.at, not data[s] += ...: several times faster on the paper preset's FS entries
            # (docs/studies/linear_solvers.md)
            if isinstance(t, ElementMatrices):  # element entries straight into the pattern
                np.add.at(data, self._composed(t, s), t.values)
            else:  # a canonical term has one entry per slot
                np.add.at(data, s, t.data)
        data[self._held] = 0.0
        # the held dofs' diagonal at the size of the others (any value gives du = 0 there; one
        # far from the stiffness would worsen the conditioning PARDISO's pivoting sees)
        free_diagonal = data[self._free_diagonal] if len(self._free_diagonal) else np.ones(1)
        data[self._diagonal] = float(np.mean(np.abs(free_diagonal)))
        A = csr_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))
        A.has_sorted_indices = True
        A.has_canonical_format = True
        A.swg_pattern = self.version  # for fea.core.linsolve: a later version's pattern contains this one
        return A

    def upper(self, A: csr_matrix) -> csr_matrix:
        """The upper triangle of an assembled A (PARDISO's symmetric input), on cached indices
        (and data: the next call overwrites it)."""
        if self._upper is None:
            rows = np.repeat(np.arange(self.n, dtype=np.int64), np.diff(self.indptr))
            keep = self.indices >= rows
            indptr = np.zeros(self.n + 1, dtype=self.indptr.dtype)
            np.cumsum(np.bincount(rows[keep], minlength=self.n), out=indptr[1:])
            self._upper = (np.nonzero(keep)[0], self.indices[keep], indptr, np.empty(int(keep.sum())))
        pos, indices, indptr, data = self._upper
        U = csr_matrix((np.take(A.data, pos, out=data), indices, indptr), shape=A.shape)
        U.has_sorted_indices = True
        U.swg_pattern = self.version
        return U

    def _slots(self, t: csr_matrix) -> np.ndarray:
        """Positions of t's entries in the pattern (-1 where absent); cached for matrices that
        keep their pattern (the bulk's: the same index buffer every step)."""
        key = _pattern_key(t)
        hit = self._cache.get(key)
        if hit is not None:
            return hit[1]
        rows = np.repeat(np.arange(self.n, dtype=np.int64), np.diff(t.indptr))
        s = _find(self.indptr, self.indices, self.n, rows, t.indices)
        if t.nnz > 0.1 * len(self.indices) and s.min() >= 0:  # a bulk matrix: keep its slots (and buffers)
            s = _compact(s)
            self._cache[key] = ((t.indices, t.indptr), s)
        return s

    def _composed(self, t: ElementMatrices, s: np.ndarray) -> np.ndarray:
        """Positions in the pattern of t's element entries (its slots through s, t's pattern in
        this one), cached like the bulk slots (:meth:`_insert` regathers them from the shifted
        ones)."""
        key = ("element", t.slot.__array_interface__["data"][0], len(t.slot), _pattern_key(t))
        hit = self._cache.get(key)
        if hit is None:
            hit = self._cache[key] = ((t.slot,), _compact(s[t.slot]))
        return hit[1]

    def _grow(self, terms: list) -> None:
        """The first pattern: the union of the terms' patterns and the fixed diagonal."""
        held = np.nonzero(self.fixed)[0]
        P = coo_matrix((np.ones(len(held)), (held, held)), shape=(self.n, self.n)).tocsr()
        for t in terms:
            P = P + csr_matrix((np.ones(t.nnz), t.indices, t.indptr), shape=t.shape)
        P.sum_duplicates()
        P.sort_indices()
        self.indptr, self.indices = P.indptr, P.indices
        rows = np.repeat(np.arange(self.n, dtype=np.int64), np.diff(self.indptr))
        self._held = np.nonzero(self.fixed[rows] | self.fixed[self.indices])[0]
        self._diagonal = _find(self.indptr, self.indices, self.n, held, held)
        free = np.nonzero(~self.fixed)[0]
        self._free_diagonal = _find(self.indptr, self.indices, self.n, free, free)
        self._free_diagonal = self._free_diagonal[self._free_diagonal >= 0]
        self._cache.clear()
        self._upper = None
        self.growths += 1

    def _insert(self, keys: np.ndarray) -> None:
        """Insert the entries ``keys`` (row * n + column, ascending; a few contact couplings)
        missing from the pattern in place of a new union: the cached bulk slots and the held
        positions shift by the number of entries inserted before them (far cheaper than a full union
        and new slots at the paper preset's size). One growth: PARDISO analyses the new pattern."""
        r, c = keys // self.n, keys % self.n
        at = _find(self.indptr, self.indices, self.n, r, c, insertion=True)  # ascending with keys
        wide = len(self.indices) + len(at) >= 2 ** 31  # 32-bit cached slots no longer fit
        moved = lambda pos: (pos + np.searchsorted(at, pos, side="right")).astype(  # noqa: E731
            np.int64 if wide else pos.dtype)
        # sorted slots shift by a searchsorted of them; the element slots are not sorted (a
        # searchsorted of them is ten times slower), so they are regathered from their term's
        # shifted slots
        cache = {k: (ref, moved(s)) for k, (ref, s) in self._cache.items() if k[0] != "element"}
        for k, (ref, s) in self._cache.items():
            if k[0] == "element":
                cache[k] = (ref, cache[k[3]][1][ref[0]] if k[3] in cache else moved(s))
        self._cache = cache
        placed = at + np.arange(len(at))  # where the new entries land
        self._held = np.sort(np.r_[moved(self._held), placed[self.fixed[r] | self.fixed[c]]])
        self._diagonal = moved(self._diagonal)
        self._free_diagonal = moved(self._free_diagonal)
        self.indices = np.insert(self.indices, at, c.astype(self.indices.dtype))
        self.indptr = self.indptr + np.r_[0, np.cumsum(np.bincount(r, minlength=self.n))].astype(self.indptr.dtype)
        self._upper = None
        self.growths += 1


def _pattern_key(t) -> tuple:
    """The cache key of a term's pattern: the addresses of its index buffers and its size."""
    return (t.indices.__array_interface__["data"][0], t.nnz, t.indptr.__array_interface__["data"][0])


def _compact(slots: np.ndarray) -> np.ndarray:
    """Cached slots as 32-bit integers while the pattern allows: half the memory of the FS's
    27 M element slots at the paper preset (:meth:`_insert` widens them when it must)."""
    return slots.astype(np.int32) if len(slots) and slots.max() < 2 ** 31 - 1 else slots


def _keys(t: csr_matrix, mask: np.ndarray, n: int) -> np.ndarray:
    """row * n + column of t's entries where ``mask``."""
    rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(t.indptr))
    return rows[mask] * n + t.indices[mask]


def _canonical(t):
    if isinstance(t, ElementMatrices):  # canonical by construction
        return t
    t = t.tocsr()
    if not t.has_canonical_format:
        t.sum_duplicates()
    return t


def _find(indptr: np.ndarray, indices: np.ndarray, n: int, rows: np.ndarray, cols: np.ndarray,
          insertion: bool = False) -> np.ndarray:
    """CSR positions of the entries (rows, cols) in a sorted pattern, -1 where absent (or, with
    ``insertion``, where each would be inserted); ``rows`` ascending. Only the rows asked for are
    searched (the contact's few thousand, or all of them for the bulk)."""
    rows = np.asarray(rows, dtype=np.int64)
    if len(rows) == 0:
        return np.zeros(0, dtype=np.int64)
    touched = rows[np.r_[True, rows[1:] != rows[:-1]]]
    start = indptr[touched].astype(np.int64)
    length = indptr[touched + 1].astype(np.int64) - start
    first = np.cumsum(length) - length  # where each touched row begins in the gathered segment
    pos = np.repeat(start - first, length) + np.arange(int(length.sum()), dtype=np.int64)
    keys = np.repeat(touched, length) * n + indices[pos]
    want = rows * n + np.asarray(cols, dtype=np.int64)
    i = np.searchsorted(keys, want)
    if insertion:  # the row's start plus the entries of the row before the wanted column
        return indptr[rows].astype(np.int64) + i - np.searchsorted(keys, rows * n)
    i = np.minimum(i, len(keys) - 1)
    return np.where(keys[i] == want, pos[i], -1)
