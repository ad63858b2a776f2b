"""One Newton step of :func:`fea.core.solver.solve_contact`: its direction (the system bordered
by the driven constraint, solved exactly or by Krylov iterations on an older LU to a forcing
term) and the backtracking line search on the merit.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .constraints import solve_bordered
from .linsolve import solve
from .system import SystemMatrix

if TYPE_CHECKING:
    from .solver import Terms


# The largest relative error of a Newton direction from Krylov iterations on an older LU
# (``krylov=True``, fea.core.linsolve): a step then lowers the linearised residual at least a
# hundredfold, while the loops' tails lower the true one by 2-10x a step. Each direction is also
# asked for a third of the residual it is expected to leave (:func:`_forcing`).
KRYLOV_ETA = 1e-2


class _Linear:
    """The Newton direction of one step: the system ``A`` du = ``rhs``, bordered by the
    constraint when there is one; ``info`` and ``spent`` (Krylov iterations) of its solves."""

    def __init__(self, system: SystemMatrix, A, rhs: np.ndarray, sym: bool, constraint):
        self.system, self.A, self.rhs, self.sym, self.constraint = system, A, rhs, sym, constraint
        self.info: dict = {}
        self.spent = 0

    def _solve(self, M, b, eta):
        x = solve(M, b, symmetric=self.sym, upper=self.system.upper(M) if self.sym else None, rtol=eta,
                  info=self.info)
        self.spent += self.info["krylov"]
        return x

    def direction(self, u: np.ndarray, eta: float | None):
        """(du, the reaction's change dT, the constraint's remaining gap g); ``eta``: the
        relative accuracy asked of Krylov iterations on an older LU, None for an exact solve."""
        if self.constraint is None:
            return self._solve(self.A, self.rhs, eta), 0.0, 0.0
        c, theta = self.constraint
        g = theta - float(c @ u)
        du, dT = solve_bordered(lambda M, b: self._solve(M, b, eta), self.A, self.rhs,
                                np.where(self.system.fixed, 0.0, c), g)
        return du, dT, g


def _forcing(res: float, previous: float | None, target: float) -> float:
    """The relative accuracy asked of a Newton direction at residual ``res`` (the last one
    ``previous``) towards ``target``: a third of the residual the step is expected to leave, the
    larger of ``target`` and ``res`` times the last contraction, at most :data:`KRYLOV_ETA`
    (Eisenstat and Walker's idea: no more accuracy than the nonlinear error leaves useful)."""
    q = 1.0 if previous is None or previous <= 0 else min(1.0, res / previous)
    return float(min(KRYLOV_ETA, 0.3 * max(target / max(res, 1e-300), q)))


def _backtrack(merit, u: np.ndarray, du: np.ndarray, pi0: float, slope: float, sym: bool, full: Terms):
    """Halve the step until the merit falls by Armijo's condition; returns (step length, the
    terms at the step when they are known, else None). At the smallest step: frictionless, it
    is taken (the merit is the exact potential, so this only happens at roundoff); with friction
    the merit is not the residual's potential (friction has none) and near the solution Newton's
    full step is right: backtracking further only stalls (docs/studies/newton_steps.md)."""
    alpha = 1.0
    while True:
        alpha *= 0.5
        if merit(u + alpha * du) <= pi0 + 1e-4 * alpha * slope:
            return alpha, None
        if alpha <= 1e-4 or (not sym and alpha <= 1e-3):
            return (1.0, full) if not sym else (alpha, None)
