"""The gear model's load path after mounting: flank closure, then the torque levels.

1. *Closure.* FS-CS contact on, the mounting's holds released. The FS is free to turn until
   teeth touch, so the torque cannot act on the mounted state itself: the rigid rotation that
   closes its first flank gap is found (:func:`closure`), and the first torque step starts from
   the mounted FS turned ``CLOSURE_PRESS_URAD`` beyond it, where teeth press and the tangent
   resists the torque from the first Newton step on.
2. *Torque.* The pure torque T on the inner rim (the load vector ``T c``, whose work on any
   rigid rotation is T times the angle), applied in load steps from the mounted state that are
   cut back when Newton fails (:func:`load_torque`).

The mounting itself is :meth:`fea.gear.gear_model.GearModel.mount`. Units: mm, N, MPa; torques
in the model are per unit thickness (:attr:`fea.gear.gear_model.GearModel.scale`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..core.contact_state import ContactState
from ..core.solver import ConvergenceError, SolveReport
from .gear_model import GearModel, ModelError, _diagnosis

# The first torque step's predictor: the mounted FS turned this far (urad) beyond the rotation
# that closes its first flank gap, 0.4 um of approach at the pitch radius. Its teeth press, so
# the tangent resists the torque; where it is wrong, Newton's line search corrects it
# (docs/studies/load_path.md).
CLOSURE_PRESS_URAD = 20.0


@dataclass
class StepLog:
    """One solved load step: what was applied and what it took."""

    name: str
    value: float
    newton_iterations: int
    al_updates: int
    seconds: float
    reaction_nm: float
    residual_floor: float = 0.0  # a flat residual accepted below the loose tolerance (fea.core.solver)
    krylov_steps: int = 0  # Newton directions from Krylov iterations on an older LU (no factorisation)


@dataclass
class GearSolution:
    """Displacement and contact state of the loaded model, with the load-path log."""

    u: np.ndarray
    u_mounted: np.ndarray
    states: list[ContactState]  # [generator, flanks]: their contact states
    steps: list[StepLog] = field(default_factory=list)
    history: list[float] = field(default_factory=list)
    rotation_rad: float = 0.0   # mean FS rim rotation from the mounted state
    max_penetration_um: float = 0.0
    torque_nm: float = 0.0      # the applied torque of this state
    # torques of :meth:`GearModel.reactions`, taken when the state was reached: the contact
    # multipliers and friction references move on with later torque levels
    reactions: dict = field(default_factory=dict)

    @property
    def newton_iterations(self) -> int:
        return sum(s.newton_iterations for s in self.steps)


def closure(model: GearModel, u: np.ndarray) -> float:
    """The rigid rotation (rad, positive as a positive torque turns the FS) of the FS at ``u``
    that closes its first flank gap with the CS.

    To first order in the rotation: a rigid turn d theta moves a slave point x by
    d theta (-y, x), which changes its gap by d theta n . (-y, x) (n the master normal); the
    smallest -g / (n . (-y, x)) over the points the turn closes. Tens of urad move the teeth by
    tenths of a um, along which the flanks' curvature changes the gap by far less. Negative
    where the mounted flanks already overlap. Raises :class:`fea.gear.gear_model.ModelError`
    when no flank is within the contact search of closing.
    """
    fc = model.flank_contact
    x, _ = fc.slave_points(u)
    g, n = fc.master(u, x)[:2]
    rate = n[..., 1] * x[..., 0] - n[..., 0] * x[..., 1]  # d gap / d theta
    closing = np.isfinite(g) & (rate < 0)
    if not closing.any():
        raise ModelError(f"no flexspline flank is within {model.settings.search_um:.3g} um of a circular spline "
                         "flank that a positive torque would close: the flanks never touch (check the "
                         "profiles' clearance, fea.contact_search_um)")
    return float(np.min(-g[closing] / rate[closing]))


def extrapolate(model: GearModel, u: np.ndarray, u0: np.ndarray, rotated: float, angle: float) -> np.ndarray:
    """The predictor of a torque step: the last increment ``u - u0`` (which turned the FS by
    ``rotated`` rad) scaled to turn it by ``angle`` more, so the teeth, rim and CS deform
    with the rotation as they did in the last step; a rigid :meth:`GearModel.turn` without one."""
    if rotated <= 0:
        return model.turn(u, angle)
    return u + (angle / rotated) * (u - u0)


def load_torque(model: GearModel, u_mounted: np.ndarray, progress: Callable[[str], None] | None = None,
                on_level: Callable[[GearSolution], None] | None = None) -> GearSolution:
    """Apply the torque levels in turn (``model.settings.torque_levels``) from the mounted state,
    the first one from the FS turned past its flank closure (:func:`closure`).

    Returns the state at the requested torque (level 1.0); ``on_level(solution)`` is called
    with the state of every level as it is reached.
    """
    if 1.0 not in model.settings.torque_levels:
        raise ValueError("settings.torque_levels must contain 1.0, the requested torque")
    say = progress or (lambda msg: None)
    sol = GearSolution(u_mounted.copy(), u_mounted, [])
    theta0 = float(model.rotation @ u_mounted)
    closed = closure(model, u_mounted)
    say(f"closure: the first flank gap closes at a rigid turn of {closed * 1e6:.2f} urad")
    # (rotation, model torque, displacement) of the last two penalty states (the closed rigid
    # turn, then each level's first pass from zero flank multipliers): the predictor's secant
    # (two displacement vectors, not one per step)
    penalty = [(closed, 0.0, model.turn(u_mounted, closed))]
    u, level, result = u_mounted, 0.0, None
    for goal in model.settings.torque_levels:
        u, rep = _apply_torque(model, u, theta0, level, goal, penalty, sol, progress)
        level = goal
        snap = GearSolution(u, u_mounted, rep.states, list(sol.steps), list(sol.history),
                            float(model.rotation @ u) - theta0, rep.max_penetration_mm * 1e3,
                            goal * model.settings.torque_nm, model.reactions(u))
        if on_level is not None:
            on_level(snap)
        if goal == 1.0:
            result = snap
    return result


def _predictor(model: GearModel, penalty: list, torque: float) -> np.ndarray:
    """The start of a torque step to the model torque ``torque`` (N mm per unit thickness), from
    the last penalty states (see :func:`_apply_torque`)."""
    if len(penalty) < 2:  # the first step: the closed rigid turn, pressed a little further
        return model.turn(penalty[-1][2], CLOSURE_PRESS_URAD * 1e-6)
    (r0, t0_, u0), (r1, t1_, u1) = penalty[-2:]
    k = (t1_ - t0_) / (r1 - r0) if r1 != r0 else 0.0
    pred = 0.7 * (torque - t1_) / k if k > 0 else 0.0  # contact stiffens: aim short
    return extrapolate(model, u1, u0, r1 - r0, pred)


def _apply_torque(model: GearModel, u: np.ndarray, theta0: float, level: float, goal: float, penalty: list,
                  sol: GearSolution, progress) -> tuple[np.ndarray, SolveReport]:
    """Torque control from ``level`` to ``goal`` (fractions of the requested torque), cut back
    when Newton fails. ``penalty`` keeps the last two penalty states (rotation from the
    mounted state, model torque, u; one, the closed rigid turn, before the first step).
    Returns (u, report)."""
    say = progress or (lambda msg: None)
    s, c, target = model.settings, model.rotation, model.settings.torque_nm * 1e3 * model.scale
    pitch = 2 * np.pi / model.gear.z_f
    step, cut, rep = goal - level, 0, None
    while rep is None or abs(goal - level) > 1e-12:
        nxt = goal if abs(step) >= abs(goal - level) else level + step
        # the step's first pass is a penalty solve (below): it starts from the last penalty
        # state, not from the converged one, whose teeth the zeroed multipliers would let go
        # and Newton then chatters (docs/studies/fine_preset.md, "The load path on the sector")
        guess = _predictor(model, penalty, nxt * target)
        # every level's flank multipliers start from zero: the penalty solution has the band's
        # smooth (Hertz) shape, which the updates then only scale down. Multipliers carried from
        # the last level keep its narrower band's edge as a kink that the updates at a soft
        # penalty remove by a few percent each, so the answer depended on the path: on the sector,
        # carried (scaled) multipliers gave a band peak 1.12x its Hertz figure, 0.994x from zero,
        # as one step (docs/studies/fine_preset.md; docs/fea.md, the gear model's load path)
        model.flank_contact.lam = np.zeros_like(model.flank_contact.lam)
        t0 = time.perf_counter()
        say(f"torque step: {nxt * s.torque_nm:.3f} N m ({100 * nxt:.0f} %)")
        model.flank_contact.set_reference(u)
        try:
            u_try, rep_try = model.solve(model.bulk, nxt * target * c, model.cs_fixed, guess, model.pairs, progress)
        except ConvergenceError as e:
            cut += 1
            if cut > s.max_cutbacks:
                raise ModelError(f"the torque step to {nxt * s.torque_nm:.3f} N m did not converge after "
                                 f"{s.max_cutbacks} cutbacks ({_diagnosis(e, model.slave_tooth)}); the torque "
                                 "may exceed what the teeth can carry") from None
            step /= 2.0
            say(f"  no convergence: cutting the step back to {100 * step:.1f} % ({_diagnosis(e, model.slave_tooth)})")
            continue
        rot = float(c @ u_try) - theta0
        if rot > pitch / 4:
            raise ModelError(f"the flexspline turned {np.degrees(rot):.3f} deg (over a quarter pitch) under "
                             f"{nxt * s.torque_nm:.3f} N m: the torque exceeds what the teeth can carry")
        u, level, rep = u_try, nxt, rep_try
        penalty[:] = penalty[-1:] + [(float(c @ rep.first_pass) - theta0, nxt * target, rep.first_pass)]
        sol.history += rep.history
        sol.steps.append(StepLog("torque_nm", nxt * s.torque_nm, rep.newton_iterations, rep.al_updates,
                                 time.perf_counter() - t0, nxt * s.torque_nm, rep.floor, rep.krylov_steps))
    return u, rep
