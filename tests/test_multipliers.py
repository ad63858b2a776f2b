"""Augmented-Lagrangian multipliers: where a load level starts them, multipliers that start too
large, and the Newton loop's floor (fea/core/solver.py, fea/gear/load_path.py).

Every torque level of the gear starts its flank multipliers from zero
(``fea.gear.load_path._apply_torque``). Until stop 14 it started them from the last level's pressures
scaled by the torque ratio; the answer then depended on the load path, because the carried
distribution keeps the last level's narrower band, whose edge the updates at a soft penalty
remove only slowly, and the loop stops once the gaps are within the tolerance. Checked on the
Hertz cylinder below, with the gear's ratio of penalty to contact stiffness.

Multipliers may also start too large (a user's restart, or a pressure that falls): such a point
is pressed (p = lambda - eps g > 0) while it stands off the master (g > 0), a force at a
distance. The multiplier loop must therefore stop on the gap of every pressed point, not on the
penetration alone. Checked on the contact patch (two blocks, non-matching meshes, uniform
pressure p, whose exact contact pressure is p): from multipliers 1.8 times too large, the loop
ends with every pressed point within the tolerance of its master and the pressure p again, as
from zero multipliers. With the penetration as the only criterion it would stop at once with the
blocks 0.8 p / eps = 0.08 um apart. Beyond twice the pressure the first update,
lambda <- lambda - eps g = p, opens the point at the standing-off state (lambda - eps g < 0); on
the patch every point would open and the block, held by the contact alone, would be free.

Also here: the contact energy the line search reads off an assembled state (its full step's
terms are the next iteration's) equals the contact energy of a fresh projection; and a residual
that a non-smooth detail keeps flat is accepted as a floor below the loose tolerance only.
"""

import numpy as np
import pytest
from skfem import Basis, ElementTriP2, ElementVector, FacetBasis, asm

from fea.core.contact_pair import ContactPair
from fea.core.contact_state import facet_pressure
from fea.core.elasticity import pressure
from fea.core.facets import FacetSet
from fea.core.material import Material
from fea.core.solver import solve_contact
from fea.verification.checks import bodies_stiffness, component_dofs
from fea.verification.hertz import cylinder_on_block_system
from fea.verification.shapes import mesh, stacked_blocks

STEEL = Material(210_000.0, 0.3)

P, EPS, TOL_MM = 10.0, 1e5, 1e-5


def test_multipliers_too_large_are_brought_down_to_the_contact_pressure():
    m = mesh(stacked_blocks(2.0, 1.0, 1.0, 0.13, 0.21), ("lower", "upper"))
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e)
    steel, aluminium = Material(210_000.0, 0.3), Material(70_000.0, 0.33)
    K = bodies_stiffness(m, e, {"lower": aluminium, "upper": steel})
    f = asm(pressure, FacetBasis(m, e, facets=m.boundaries["upper_top"]), p=P)
    fixed = np.concatenate([component_dofs(basis, m.boundaries["lower_left"], "u^1"),
                            component_dofs(basis, m.boundaries["upper_left"], "u^1"),
                            component_dofs(basis, m.boundaries["lower_bottom"], "u^2")])
    pair = ContactPair(FacetSet.of(basis, m.boundaries["upper_bottom"]),
                       FacetSet.of(basis, m.boundaries["lower_top"]), EPS)
    u0, rep0 = solve_contact(K, f, fixed, np.zeros(K.shape[0]), [pair], penetration_tol_mm=TOL_MM)

    pair.lam = 1.8 * rep0.states[0].row_pressure  # a prediction 1.8 times too large
    u, rep = solve_contact(K, f, fixed, u0, [pair], penetration_tol_mm=TOL_MM)
    st = rep.states[0]
    assert rep.al_updates >= 1  # the loop had to act: the first solve stands off
    assert np.abs(st.row_gap[st.row_active]).max() < TOL_MM
    # the patch's closed form, within the 0.5 % of the verification problem
    np.testing.assert_allclose(facet_pressure(st), P, rtol=5e-3)
    # the same state as from zero multipliers: both within the gap tolerance of touching, so
    # their displacements differ by about that tolerance (1e-5 mm), nowhere by 3e-5 mm
    assert np.abs(u - u0).max() < 3 * TOL_MM


def _patch():
    m = mesh(stacked_blocks(2.0, 1.0, 1.0, 0.13, 0.21), ("lower", "upper"))
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e)
    K = bodies_stiffness(m, e, {"lower": Material(70_000.0, 0.33), "upper": Material(210_000.0, 0.3)})
    f = asm(pressure, FacetBasis(m, e, facets=m.boundaries["upper_top"]), p=P)
    fixed = np.concatenate([component_dofs(basis, m.boundaries["lower_left"], "u^1"),
                            component_dofs(basis, m.boundaries["upper_left"], "u^1"),
                            component_dofs(basis, m.boundaries["lower_bottom"], "u^2")])
    return m, basis, K, f, fixed


def test_extrapolated_multiplier_updates_reach_the_same_state_in_fewer_updates():
    # a penalty soft against the blocks (1e4 MPa/mm, against E / h of about 5e5 at the 0.13 mm
    # master facets) and a tight gap (1 nm): the plain loop shrinks the gap slowly (measured: 13
    # updates; 44 at 3e3, 134 at 1e3), like the gear's 1e7 MPa/mm on 2 um bands. Extrapolated:
    # 4 updates (7, 17). Both end within the gap tolerance of touching, so both carry the patch's
    # closed form (0.5 %) and their displacements differ by about the tolerance
    m, basis, K, f, fixed = _patch()
    runs = {}
    for x in (False, True):
        pair = ContactPair(FacetSet.of(basis, m.boundaries["upper_bottom"]),
                           FacetSet.of(basis, m.boundaries["lower_top"]), 1e4)
        u, rep = solve_contact(K, f, fixed, np.zeros(K.shape[0]), [pair], penetration_tol_mm=1e-6, max_al=60,
                               extrapolate=x)
        st = rep.states[0]
        assert np.abs(st.row_gap[st.row_active]).max() < 1e-6
        np.testing.assert_allclose(facet_pressure(st), P, rtol=5e-3)
        runs[x] = u, rep.al_updates
    assert runs[True][1] <= runs[False][1] / 2
    assert np.abs(runs[True][0] - runs[False][0]).max() < 3e-6


def _cylinder(h: float = 0.03):
    """Steel cylinder R 10 mm pushed onto a steel block (fea.verification.hertz.hertz's quarter model) with
    contact elements h: five across the half-width b = 0.16 mm, as the gear's 2 um facets across
    its 10 um bands."""
    return cylinder_on_block_system(10.0, 6.4, 6.4, STEEL, STEEL, h, 0.256, 1.0)


def test_a_load_level_from_zero_multipliers_ends_where_one_step_ends():
    # The penalty (6e6 MPa/mm) is of the order of the contact's stiffness at the element scale,
    # E* / h = 4e6 MPa/mm, and the gap tolerance (0.03 um) is 2 % of the Hertz separation at the
    # band's edge (b^2 / 2R = 1.3 um). Three push levels (1/4, 1/2, 1), each level's multipliers
    # from zero, end where one push ends (measured: the same peak to 1e-5), within the 1 % of
    # fea.verification.hertz.hertz of the closed form (measured -0.17 %). Started from the last level's
    # pressures scaled by the push ratio (the former rule) the same levels end 4.8 % high: the
    # last level's band edge stays in the profile. With the gear's own ratios (penalty 0.18 of
    # E* / h, tolerance 8 % of the edge separation: 7e5 MPa/mm, 0.1 um) the carried multipliers
    # end 10 % above one push, as the gear's bands did (11 %), and one push 2 % below Hertz.
    model = _cylinder()
    K, top, fixed = model.K, model.top, model.fixed
    delta, tol = 6e-3, 3e-5

    def push(levels, carry):
        pair = model.pair(6e6, 0.256, weighting="node")
        u = np.zeros(K.shape[0])
        for k, d in enumerate(levels):
            if k:
                pair.update_multipliers(u)
                pair.lam = pair.lam * d / levels[k - 1] if carry else np.zeros_like(pair.lam)
            u[top] = -d
            u, rep = solve_contact(K, np.zeros(K.shape[0]), fixed, u, [pair], penetration_tol_mm=tol, max_al=40)
        line_load = -2.0 * float((K @ u)[top].sum())  # N/mm, both halves
        return float(rep.states[0].pressure.max()), line_load

    one, P = push([delta], False)
    path, _ = push([delta / 4, delta / 2, delta], False)
    carried, _ = push([delta / 4, delta / 2, delta], True)
    p0 = np.sqrt(P * STEEL.contact_modulus(STEEL, "strain") / (np.pi * 10.0))
    assert path == pytest.approx(one, rel=1e-4)
    assert one == pytest.approx(p0, rel=1e-2)
    assert carried > 1.02 * one  # what the test guards against: the path in the answer


def test_the_contact_energy_of_an_assembled_state_is_the_contact_energy():
    # the line search takes the merit of its full step from the terms it assembles there
    # (ContactPair.state_energy, no second projection): equal to ContactPair.energy, with the
    # friction term, for a pressed, slid interface (bitwise: the same sums)
    m = mesh(stacked_blocks(2.0, 1.0, 1.0, 0.13, 0.21), ("lower", "upper"))
    basis = Basis(m, ElementVector(ElementTriP2()))
    pair = ContactPair(FacetSet.of(basis, m.boundaries["upper_bottom"]),
                       FacetSet.of(basis, m.boundaries["lower_top"]), EPS, mu=0.1)
    u = np.zeros(basis.N)
    upper = basis.get_dofs(elements=m.subdomains["upper"])
    pair.set_reference(u)
    u[upper.nodal["u^1"]] = u[upper.facet["u^1"]] = 2e-5  # slid by 20 nm, pressed by 0.2 um
    u[upper.nodal["u^2"]] = u[upper.facet["u^2"]] = -2e-4
    pair.lam[:] = 1.0
    _, _, state = pair.assemble(u, basis.N)
    assert state.active.all() and np.abs(state.slip).max() > 0
    assert pair.state_energy(state) == pair.energy(u)


class _Kinked:
    """A bulk whose internal force k u + j(u), j = c above u = a and -c/3 below it, jumps across
    the solution's place (f = k a lies inside the jump): Newton, with the tangent k, steps from
    one side of the kink to the other and its residual cannot fall below about c / (3 k a). A
    model of the paper preset's 200 % level, whose residual sat at 1.624e-6 / 1.625e-6 for 35
    iterations (a contact point on the kink of max(0, lambda - eps g)). The jump is asymmetric
    and a off any binary fraction, so no bisection of the line search lands on the kink."""

    def __init__(self, c: float, k: float = 1.0, a: float = 1.0 + 1.234567e-7, n: int = 3):
        from scipy.sparse import identity
        self.c, self.k, self.a, self.K = c, k, a, identity(n, format="csr") * k

    def state(self, u):
        j = np.where(u > self.a, self.c, -self.c / 3)
        return self.k * u + j, [self.K], float(np.sum(0.5 * self.k * u ** 2 + j * (u - self.a)))

    def internal_terms(self, u):
        return self.state(u)[:2]

    def internal(self, u):
        return self.state(u)[0], self.K

    def energy(self, u):
        return self.state(u)[2]


def test_a_flat_residual_below_the_loose_tolerance_is_accepted_as_a_floor_and_reported():
    from fea.core.solver import ConvergenceError

    f_ext, fixed = np.ones(3), np.zeros(0, dtype=int)
    # a floor near 1.6e-7 of the load: below the loose tolerance (1e-5), the state is kept
    u, rep = solve_contact(_Kinked(1e-6), f_ext, fixed, np.full(3, 1.3), [], tol=1e-9)
    assert 1e-7 < rep.floor < 1e-5
    assert np.abs(u - 1.0).max() < 1e-5  # on the kink to within the jump's c / k
    # a floor above it (2.6e-5) is no convergence: the error, not a state
    with pytest.raises(ConvergenceError):
        solve_contact(_Kinked(1e-4), f_ext, fixed, np.full(3, 1.3), [], tol=1e-9)


def test_a_limit_cycle_of_the_residual_is_told_from_convergence_and_from_a_floor():
    """`_cycle` finds the period of residuals that repeat (the 44 N m step of the study's
    torque variant sat in a period-6 cycle, each value within 1 % of the one six before);
    a contracting sequence (a Newton tail lowers the residual 2-10x a step) has none."""
    from fea.core.solver import _cycle

    six = [1.582e-05, 1.820e-05, 2.127e-05, 2.125e-05, 2.197e-05, 1.996e-05]
    assert _cycle([8e-3, 1e-3, 1e-4] + six * 2) == 6
    assert _cycle([3e-3] + [2.2e-4, 2.0e-4] * 2) == 2
    assert _cycle([v * 1.02 ** i for i, v in enumerate(six * 2)]) == 0  # drifting 2 % a step
    assert _cycle([1e-2 * 0.7 ** i for i in range(20)]) == 0  # slow but steady contraction
    assert _cycle(six + six[:5]) == 0  # one value short of a second period
