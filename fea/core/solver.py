"""Newton's method for elastic bodies in penalty contact, with augmented-Lagrangian updates."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .contact_pair import ContactPair
from .contact_state import ContactState
from .elasticity import LinearBulk
from .newton_step import _backtrack, _forcing, _Linear
from .system import SystemMatrix


# The relative residual below which a frictional Newton step is taken whole, without the line
# search: the merit (potential plus a friction term) is not the residual's potential, and near
# the solution it rejects Newton's step or accepts tiny ones (docs/studies/load_path.md).
FRICTION_FULL_STEP = 1e-3

# When the Krylov iterations are tried: after a step that switched at most this many contact rows,
# after a step whose direction they gave, and at the start of a loop that resumes an earlier one
# of the same load (a multiplier update, the tight pass). Not at a new load's first step, nor in
# the active-set phase: there most tries fail, each costing a substitution and a product with
# the matrix (docs/studies/newton.md).
KRYLOV_ROWS = 25

# A frictional Newton loop whose residuals repeat (a period of 2 to 8 iterations, each within
# 1 %) is in a limit cycle that its full steps (FRICTION_FULL_STEP) cannot leave; from the first
# repeat every step of the loop is scaled by this (docs/studies/friction_cycles.md).
CYCLE_DAMPING = 0.5


class ConvergenceError(RuntimeError):
    """Newton did not converge; ``history`` holds the residual norms."""

    def __init__(self, message: str, history: list[float]):
        super().__init__(message)
        self.history = history


@dataclass
class SolveReport:
    newton_iterations: int = 0
    al_updates: int = 0
    max_penetration_mm: float = 0.0
    history: list[float] = field(default_factory=list)
    states: list[ContactState] = field(default_factory=list)  # per pair, consistent with the returned u
    reaction: float = 0.0  # generalised reaction of the constraint (torque, N mm per unit thickness)
    scale: float = 0.0     # largest force norm seen (the residual's reference)
    chatter: list[int] = field(default_factory=list)  # contact points that switched, per iteration
    last_active: list | None = None  # active sets of the last converged Newton loop
    switched: list = field(default_factory=list)  # per pair: slave facets that switched last
    floor: float = 0.0  # the largest residual accepted as a floor (flat, below the loose tolerance)
    first_pass: np.ndarray | None = None  # u after the first pass, before any multiplier update
    krylov_steps: int = 0  # Newton directions from Krylov iterations on an older LU (no new factorisation)


def solve_contact(bulk, f_ext: np.ndarray, fixed: np.ndarray, u: np.ndarray, pairs: list[ContactPair],
                  tol: float = 1e-9, max_iter: int = 40, penetration_tol_mm: float = 1e-5,
                  max_al: int = 20, progress=None, constraint: tuple | None = None,
                  loose_tol: float = 1e-5, system: SystemMatrix | None = None,
                  extrapolate: bool = False, krylov: bool = False) -> tuple[np.ndarray, SolveReport]:
    """Solve f_int(u) = f_ext + f_contact(u) for u with ``u[fixed]`` held at its given values.

    ``bulk`` is a sparse stiffness K (small strain) or an object with ``internal(u) -> (f_int,
    tangent)``, ``state(u) -> (f_int, [tangent terms], stored energy)`` and ``energy(u)``
    (:class:`~fea.core.elasticity.SVKBulk`, total Lagrangian; :class:`~fea.core.elasticity.SumBulk`).

    Newton iterations until the relative residual is below ``tol`` and the active set is
    stable, or until it stays flat below ``loose_tol`` for four iterations (a floor,
    ``report.floor``); then
    augmented-Lagrangian multiplier updates until no pressed point penetrates or stands off by
    ``penetration_tol_mm``. Raises :class:`ConvergenceError` with the residual history otherwise.
    ``report.first_pass`` is the state before the first update: from zero multipliers, the
    penalty solution (the gear model's predictor of its next load level).

    ``constraint = (c, theta)`` adds the linear constraint c . u = theta (a driven mean rotation,
    :mod:`fea.core.constraints`); its reaction (the torque) is ``report.reaction``. The first step
    meets the constraint exactly (full step); later steps stay on it, so the potential restricted
    to the constraint remains a valid merit function for the line search.

    ``system`` is the :class:`~fea.core.system.SystemMatrix` of these fixed dofs to reuse (its
    pattern and slots carry over from earlier load steps); a new one by default.

    ``extrapolate``: each multiplier update after the first is stretched to the limit of the
    geometric series its last two updates suggest, ``lambda + d / (1 - rho)`` with ``rho`` the
    ratio of the two updates (projected, clipped to [0, 0.9]). Where the penalty is soft against
    the contact (the gear's 2 um bands at 1e7 MPa/mm: the gap shrinks by 3-5 % per plain update)
    this replaces tens of updates by a few; the fixed point is the same (d = 0), and an update
    that made the gaps worse is followed by a plain one.

    ``krylov``: Newton directions may come from Krylov iterations on the LU of an earlier step
    (:func:`fea.core.linsolve.solve` with ``rtol``, the forcing term of
    :func:`fea.core.newton_step._forcing`) instead of a new factorisation. The converged state is
    the same (the residual and the active set decide convergence, not the direction); a
    direction the line search rejects is recomputed exactly.
    """
    say = progress or (lambda msg: None)
    if not hasattr(bulk, "internal"):
        bulk = LinearBulk(bulk)
    n = len(u)
    held = np.zeros(n, bool)
    held[np.asarray(fixed, dtype=np.int64)] = True
    free = np.nonzero(~held)[0]  # a mask: setdiff1d is slow on the mounting's held dofs
    if system is None or not np.array_equal(system.fixed, held):
        system = SystemMatrix(n, fixed)
    report = SolveReport()

    def potential(v: np.ndarray) -> float:
        return bulk.energy(v) - float(f_ext @ v) + sum(p.energy(v) for p in pairs)

    # Augmented-Lagrangian passes solve only to a loose tolerance; the tight one is asked for
    # once the penetration is within bounds (exact solves of multipliers about to change are
    # wasted: they halve the Newton iterations of a gear step). Each pass waits for its active
    # set to settle: passes stopped unsettled at the loose tolerance saved the gear's 200 % level
    # a few steps but left the NAFEMS roller's multiplier loop stalled at 0.125 um (tolerance
    # 0.05 um) after its 20 updates.
    loose = max(tol, loose_tol)

    def newton(v: np.ndarray, target: float, resumed: bool) -> tuple[np.ndarray, list[ContactState]]:
        return _newton(bulk, f_ext, free, v, pairs, system, target, max_iter, constraint, report, say,
                       potential, floor=loose, krylov=tol if krylov else None, resumed=resumed)

    return _multiplier_loop(newton, u, pairs, report, say, (loose, tol), penetration_tol_mm, max_al, extrapolate)


def _multiplier_loop(newton, u: np.ndarray, pairs, report: SolveReport, say, targets: tuple[float, float],
                     penetration_tol_mm: float, max_al: int, extrapolate: bool) -> tuple[np.ndarray, SolveReport]:
    """:func:`solve_contact`'s augmented-Lagrangian loop: a :func:`_pass` of ``newton(u, target,
    resumed)`` per multiplier update until no pressed row penetrates or stands off by
    ``penetration_tol_mm``, at most ``max_al`` updates (else :class:`ConvergenceError`)."""
    steps, last_err = {}, np.inf  # per pair: the last multiplier update (extrapolate)
    for al in range(max_al + 1):
        # the first pass starts a new load; later ones resume it (their LU is of nearly this matrix)
        u, states, pen, err = _pass(newton, u, targets, penetration_tol_mm, resumed=al > 0)
        if al == 0:
            report.first_pass = u.copy()
        report.states = states
        report.max_penetration_mm = pen
        report.al_updates = al
        say(f"  augmented Lagrangian {al}: max penetration {pen * 1e3:.3e} um"
            + (f", max gap of a pressed point {err * 1e3:.3e} um" if err > pen else ""))
        if err < penetration_tol_mm:
            return u, report
        improved = err <= last_err
        for i, p in enumerate(pairs):
            before = p.lam.copy() if extrapolate else None
            p.update_multipliers(u)
            if extrapolate:
                p.lam = _extrapolated(before, p.lam, steps, i, improved)
        last_err = err
        report.last_active = None  # new multipliers: the active set must settle again
    raise ConvergenceError(f"the gap of the pressed points stayed at {err * 1e3:.3g} um after {max_al} "
                           f"multiplier updates (tolerance {penetration_tol_mm * 1e3:.3g} um)", report.history)


def _pass(newton, u: np.ndarray, targets: tuple[float, float], penetration_tol_mm: float, resumed: bool):
    """One multiplier pass: Newton to the loose target, then to the tight one when the pressed
    rows' gaps are already within ``penetration_tol_mm``. Returns (u, states, the largest
    penetration, the largest gap of a pressed row) in mm."""
    loose, tol = targets
    target = loose
    while True:
        u, states = newton(u, target, resumed)
        resumed = True
        # the (weighted) gaps of the pressed constraint rows: a pressed row must touch, neither
        # penetrate nor, with a multiplier larger than its pressure (a predicted one), stand off
        pen = max((float(np.max(-st.row_gap[st.row_active], initial=0.0)) for st in states), default=0.0)
        err = max((float(np.max(np.abs(st.row_gap[st.row_active]), initial=0.0)) for st in states),
                  default=0.0)
        if err >= penetration_tol_mm or target <= tol:
            return u, states, pen, err
        target = tol


class Terms(NamedTuple):
    """Everything a Newton iteration needs at one u (:func:`_terms`)."""

    fc: np.ndarray      # contact force
    Kc: list            # the pairs' contact tangents
    states: list[ContactState]  # the pairs' contact states
    f_int: np.ndarray   # internal force
    K: object           # internal tangent (terms)
    potential: float    # the line search's merit, less the constraint's work


def _newton(bulk, f_ext, free, u, pairs, system, tol, max_iter, constraint, report, say, potential, floor=0.0,
            krylov=None, resumed=False):
    """Newton iterations with backtracking until the residual is below ``tol`` and the active set
    is stable (a step switched no contact row), or it stays on a ``floor``; returns (u, states).
    ``krylov``, the solve's final tolerance, lets directions come from Krylov iterations on the
    held LU (``KRYLOV_ROWS``; ``resumed``: this loop continues an earlier one of the same load)."""
    prev_active = report.last_active  # a converged earlier call counts as a stable active set
    n, held = system.n, system.fixed
    at = None  # the terms at u, when the line search has evaluated them (its full step)
    seen = []  # the residuals of this call's iterations
    timing = ""  # where the previous step's time went: long steps show why they are long
    krylov_last = False  # the previous direction came from Krylov iterations on an older LU
    damped = False  # a limit cycle was seen: every step from there on is damped
    for it in range(max_iter):
        t0 = time.perf_counter()
        terms = at if at is not None else _terms(bulk, pairs, u, n, f_ext)
        at = None
        act = [st.row_active for st in terms.states]
        r, res = _residual(terms, f_ext, free, constraint, report)
        seen.append(res)
        stable = prev_active is not None and _equal(act, prev_active)
        note = _count_switches(report, pairs, act, prev_active)
        say(f"  Newton {it:2d}: residual {res:.3e}{note}{timing}")
        if (res < tol and stable) or _stop_on_floor(seen, floor, report, say, it):
            report.last_active = act
            return u, terms.states
        A, grew = _assemble(system, pairs, terms)
        t1 = time.perf_counter()
        sym = all(getattr(p, "mu", 0.0) == 0.0 for p in pairs)  # friction makes the tangent unsymmetric
        near = resumed if it == 0 else krylov_last or (report.chatter[-1] if report.chatter else 0) <= KRYLOV_ROWS
        lin = _Linear(system, A, np.where(held, 0.0, r), sym, constraint)
        eta = _forcing(res, seen[-2] if len(seen) > 1 else None, krylov) if krylov and near else None
        T0 = report.reaction
        du, dT, g = lin.direction(u, eta)
        report.reaction = T0 + dT

        def work(v: np.ndarray) -> float:  # the constraint's work, at the current reaction
            return report.reaction * float(constraint[0] @ v) if constraint else 0.0

        t2 = time.perf_counter()
        alpha = 1.0
        if not sym and not damped and (period := _cycle(seen)):
            damped = True
            say(f"  Newton {it:2d}: the residuals repeat every {period} iterations: steps scaled by "
                f"{CYCLE_DAMPING:g} from here")
        # backtracking on the total potential (the residual is its negative gradient), less
        # the constraint's work: the active set cannot cycle when every step lowers it. A step
        # that still has to meet the constraint (g != 0) is taken whole.
        if damped and abs(g) < 1e-15:
            alpha = CYCLE_DAMPING
        elif abs(g) < 1e-15:
            pi0, slope = terms.potential - work(u), -float(r @ du)
            # the full step is tried with all the terms of the next iteration: taken (most steps),
            # they are its assembly, and the merit costs no second contact projection
            full = _terms(bulk, pairs, u + du, n, f_ext)
            # with friction the merit is not the residual's potential, and near the solution it
            # cannot judge Newton's step: it is taken whole below FRICTION_FULL_STEP
            if full.potential - work(u + du) <= pi0 + 1e-4 * slope or (not sym and res < FRICTION_FULL_STEP):
                at = full
            elif not lin.info["factorised"]:
                # an approximate direction the merit rejects: the exact one decides the step
                du, dT, g = lin.direction(u, None)
                report.reaction = T0 + dT
                pi0, slope = terms.potential - work(u), -float(r @ du)
                full = _terms(bulk, pairs, u + du, n, f_ext)
                if full.potential - work(u + du) <= pi0 + 1e-4 * slope:
                    at = full
            if at is None:
                alpha, at = _backtrack(lambda v: potential(v) - work(v), u, du, pi0, slope, sym, full)
        u = u + alpha * du
        krylov_last = not lin.info["factorised"]
        report.krylov_steps += krylov_last
        timing = _timing(it, t0, t1, t2, grew, lin, alpha)
        report.newton_iterations += 1
        prev_active = act
    err = ConvergenceError(f"Newton did not converge in {max_iter} iterations", report.history)
    err.chatter = report.chatter[-5:]
    err.switched = report.switched  # per pair: slave facets whose contact status switched last
    raise err


def _residual(terms: Terms, f_ext, free, constraint, report: SolveReport) -> tuple[np.ndarray, float]:
    """The residual at the terms' u and its norm over the free dofs relative to the largest
    load seen (external, contact, internal, constraint: ``report.scale``); kept in the history."""
    r = f_ext + terms.fc - terms.f_int
    if constraint is not None:
        r = r + constraint[0] * report.reaction  # the constraint's force on the structure
    report.scale = max(report.scale, np.linalg.norm(f_ext), np.linalg.norm(terms.fc), np.linalg.norm(terms.f_int),
                       abs(report.reaction) * (np.linalg.norm(constraint[0]) if constraint else 0.0), 1e-30)
    res = np.linalg.norm(r[free]) / report.scale
    report.history.append(float(res))
    return r, res


def _count_switches(report: SolveReport, pairs, act: list, prev_active: list | None) -> str:
    """Record the contact rows the last step switched (the chatter); their progress note."""
    if prev_active is None:
        return ""
    report.chatter.append(sum(int(np.count_nonzero(a != b)) for a, b in zip(act, prev_active)))
    report.switched = [p.row_facets(a != b) for p, a, b in zip(pairs, act, prev_active)]
    return f", {report.chatter[-1]} contact rows switched" if report.chatter[-1] else ""


def _on_floor(seen: list[float], floor: float) -> bool:
    """A floor: the residual below ``floor`` (the loose tolerance every multiplier pass accepts)
    and flat to 1 % over four iterations. Newton then steps back and forth across a non-smooth
    detail of the contact (a point at the kink of max(0, lambda - eps g), or whose closest master
    facet alternates) without getting closer (docs/studies/newton_steps.md); the state is kept."""
    return seen[-1] < floor and len(seen) >= 4 and max(seen[-4:]) <= 1.01 * min(seen[-4:])


def _stop_on_floor(seen: list[float], floor: float, report: SolveReport, say, it: int) -> bool:
    """Whether the loop stops on a floor (:func:`_on_floor`), which is then reported."""
    if not _on_floor(seen, floor):
        return False
    moved = report.chatter[-1] if report.chatter else 0
    say(f"  Newton {it:2d}: the residual stays at {seen[-1]:.3e} (below {floor:.0e}) over four iterations, "
        f"{moved} contact points switching: accepted as the floor")
    report.floor = max(report.floor, seen[-1])
    return True


def _cycle(seen: list[float]) -> int:
    """The period (2-8) with which the last residuals repeat, each within 1 %, or 0."""
    for p in range(2, 9):
        if len(seen) >= 2 * p and all(abs(seen[-k] - seen[-k - p]) <= 0.01 * seen[-k] for k in range(1, p + 1)):
            return p
    return 0


def _assemble(system: SystemMatrix, pairs, terms: Terms):
    """All dofs in one system, diagonal at the fixed ones (their right-hand side is zero), with
    the couplings the contact expects in this load step already in its pattern. Returns the
    matrix and a progress note of a pattern growth (it costs the linear solver a new analysis)."""
    grown, size = system.growths, len(system.indices) if system.indices is not None else 0
    for p in pairs:
        system.reserve(getattr(p, "reserved", None))
    A = system.assemble(terms.K + terms.Kc)
    grew = f", pattern grown by {len(system.indices) - size} entries" if system.growths > grown and size else ""
    return A, grew


def _timing(it: int, t0: float, t1: float, t2: float, grew: str, lin: _Linear, alpha: float) -> str:
    """Where step ``it``'s time went (assembly, linear solve, line search), for its progress line."""
    how = ("" if not lin.spent else f" by {lin.spent} Krylov iterations on an older LU" if not lin.info["factorised"]
           else f" after {lin.spent} Krylov iterations")
    return (f"  (step {it}: assembly {t1 - t0:.1f} s{grew}, linear solve {t2 - t1:.1f} s{how}, "
            f"line search and the next terms {time.perf_counter() - t2:.1f} s"
            + (f", step length {alpha:.4g})" if alpha < 1 else ")"))


def _extrapolated(before: np.ndarray, plain: np.ndarray, steps: dict, key: int, improved: bool) -> np.ndarray:
    """The multipliers after an update from ``before`` to ``plain``, stretched along the update
    by 1 / (1 - rho), rho = (d . d_last) / |d_last|^2 in [0, 0.9], when the last update
    ``steps[key]`` exists and ``improved`` (the gaps got smaller since); ``steps`` keeps d."""
    d = plain - before
    last = steps.get(key)
    steps[key] = d
    if last is None or not improved or not last.any():
        return plain
    rho = float(np.clip(d @ last / (last @ last), 0.0, 0.9))
    return np.maximum(0.0, before + d / (1.0 - rho))


def _equal(a: list, b: list) -> bool:
    """The same active sets, pair by pair."""
    return all(np.array_equal(x, y) for x, y in zip(a, b))


def _terms(bulk, pairs, u, n, f_ext) -> Terms:
    """The :class:`Terms` at u, from one contact projection and one pass over the elements."""
    fc, Kc, states = _contact(pairs, u, n)
    f_int, K, stored = bulk.state(u)
    pot = stored - float(f_ext @ u) + sum(p.state_energy(st) for p, st in zip(pairs, states))
    return Terms(fc, Kc, states, f_int, K, pot)


def _contact(pairs, u, n):
    """Contact force, the pairs' tangents (a list) and their states."""
    fc = np.zeros(n)
    Kc, states = [], []
    for p in pairs:
        f, K, state = p.assemble(u, n)
        fc += f
        Kc.append(K)
        states.append(state)
    return fc, Kc, states
