"""Flexible GMRES, preconditioned on the right: Newton directions from an older factorisation.

A Newton step of the loaded gear changes its tangent only where contact rows switch and by the
few um the teeth moved. The LU of an earlier step is then an almost
exact inverse, and a few Krylov iterations with it (one substitution and one product with the
matrix each) give the new direction to the accuracy a Newton step needs, for less than a new
factorisation: an iteration costs a fraction of an LU and its substitution
(docs/studies/newton.md, "Newton directions from the last LU").

Right preconditioning, x = Z y with z_j = P v_j, keeps the residual that GMRES minimises the
true one, b - A x, so the tolerance is a statement about the linear system itself; "flexible"
(Z stored, Saad 1993) costs one vector per iteration and allows any P.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class KrylovResult:
    x: np.ndarray | None  # the solution; None when the tolerance was not met
    residual: float       # ||b - A x|| / ||b|| reached (GMRES's estimate, exact in exact arithmetic)
    iterations: int
    history: list[float]  # the relative residual after each iteration


def fgmres(matvec, precondition, b: np.ndarray, rtol: float, maxiter: int,
           pace: float | None = None) -> KrylovResult:
    """Solve A x = b to ``||b - A x|| <= rtol ||b||`` in at most ``maxiter`` iterations.

    Parameters
    ----------
    matvec, precondition : callable
        v -> A v and v -> P v (P approximates the inverse of A).
    b : numpy.ndarray
        Right-hand side, shape (n,).
    rtol : float
        Relative residual to reach.
    maxiter : int
        Largest number of iterations (no restarts: each one costs a stored vector of n).
    pace : float, optional
        Give up early when the residual after iteration j is above ``pace ** j``: a
        preconditioner that far from the inverse is not worth the iterations left (the caller
        factorises instead).

    Returns
    -------
    KrylovResult
        ``x`` is None when ``rtol`` was not reached (or the pace was lost).
    """
    beta = float(np.linalg.norm(b))
    if beta == 0.0:
        return KrylovResult(np.zeros_like(b), 0.0, 0, [])
    V, Z = [b / beta], []
    H = np.zeros((maxiter + 1, maxiter))
    cs, sn = np.zeros(maxiter), np.zeros(maxiter)
    g = np.zeros(maxiter + 1)
    g[0] = beta
    history: list[float] = []
    for j in range(maxiter):
        Z.append(precondition(V[j]))
        w = matvec(Z[j])
        for i in range(j + 1):  # modified Gram-Schmidt
            H[i, j] = float(w @ V[i])
            w = w - H[i, j] * V[i]
        h = H[j + 1, j] = float(np.linalg.norm(w))
        for i in range(j):  # the earlier Givens rotations on the new column
            H[i, j], H[i + 1, j] = cs[i] * H[i, j] + sn[i] * H[i + 1, j], -sn[i] * H[i, j] + cs[i] * H[i + 1, j]
        d = float(np.hypot(H[j, j], H[j + 1, j]))
        cs[j], sn[j] = H[j, j] / d, H[j + 1, j] / d
        H[j, j], H[j + 1, j] = d, 0.0
        g[j + 1], g[j] = -sn[j] * g[j], cs[j] * g[j]
        rel = abs(g[j + 1]) / beta
        history.append(rel)
        done = rel <= rtol
        if done or j + 1 == maxiter or (pace is not None and rel > pace ** (j + 1)):
            if not done:
                return KrylovResult(None, rel, j + 1, history)
            y = np.linalg.solve(np.triu(H[:j + 1, :j + 1]), g[:j + 1])
            return KrylovResult(sum(yi * zi for yi, zi in zip(y, Z)), rel, j + 1, history)
        V.append(w / h)
    raise AssertionError("unreachable")  # pragma: no cover
