"""Total Lagrangian St Venant-Kirchhoff forms against their defining properties."""

import numpy as np
from skfem import Basis, ElementTriP2, ElementVector, MeshTri2, asm

from fea.core.elasticity import stiffness, svk_energy, svk_internal, svk_tangent

LAM, MU = 1.2e5, 8.0e4


def _basis():
    return Basis(MeshTri2.init_circle(3), ElementVector(ElementTriP2()))


def _field(b, U):
    """Dof vector of a displacement given at the dof locations as (2, N)."""
    u = np.zeros(b.N)
    for c in (0, 1):
        for d in (b.nodal_dofs, b.facet_dofs):
            u[d[c]] = U[c, d[c]]
    return u


def test_tangent_at_rest_is_the_small_strain_stiffness():
    b = _basis()
    K0 = asm(svk_tangent, b, u=b.interpolate(np.zeros(b.N)), lam=LAM, mu=MU)
    Ks = asm(stiffness, b, lam=LAM, mu=MU)
    # identical forms at F = I: roundoff only
    assert abs(K0 - Ks).max() < 1e-12 * abs(Ks).max()


def test_rigid_rotation_is_stress_free():
    # frame indifference: a 30 deg rotation has E = 0, so no internal force and no energy
    # (roundoff of cos^2 + sin^2 on forces of order lambda: 1e-9 relative)
    b = _basis()
    th = np.radians(30.0)
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    u = _field(b, R @ b.doflocs - b.doflocs)
    f = asm(svk_internal, b, u=b.interpolate(u), lam=LAM, mu=MU)
    assert np.abs(f).max() < 1e-9 * LAM
    assert abs(svk_energy.assemble(b, u=b.interpolate(u), lam=LAM, mu=MU)) < 1e-12 * LAM


def _state_and_direction(seed: int):
    """The basis, a random displacement of about 1 % strain and a random direction."""
    b = _basis()
    rng = np.random.default_rng(seed)
    return b, 1e-2 * rng.standard_normal(b.N), rng.standard_normal(b.N)


def test_tangent_is_consistent():
    # central differences of the internal force along a random direction, step 1e-6:
    # truncation O(h^2) and roundoff ~1e-16 / h leave about 1e-9 relative
    b, u, du = _state_and_direction(0)
    K = asm(svk_tangent, b, u=b.interpolate(u), lam=LAM, mu=MU)
    h = 1e-6
    f = [asm(svk_internal, b, u=b.interpolate(u + s * h * du), lam=LAM, mu=MU) for s in (1, -1)]
    fd = (f[0] - f[1]) / (2 * h)
    assert np.abs(K @ du - fd).max() < 1e-7 * np.abs(fd).max()


def test_internal_force_is_the_energy_gradient():
    b, u, du = _state_and_direction(1)
    f = asm(svk_internal, b, u=b.interpolate(u), lam=LAM, mu=MU)
    h = 1e-6
    W = [svk_energy.assemble(b, u=b.interpolate(u + s * h * du), lam=LAM, mu=MU) for s in (1, -1)]
    assert abs((W[0] - W[1]) / (2 * h) - f @ du) < 1e-6 * abs(f @ du)


def test_vectorised_assembly_matches_the_forms():
    # fea.core.fastasm builds the same element matrices in one einsum: equal to roundoff
    from skfem import ElementTriP2

    from fea.core.fastasm import SVKAssembler

    b = _basis()
    rng = np.random.default_rng(2)
    u = 1e-2 * rng.standard_normal(b.N)
    f, K = SVKAssembler(b, Basis(b.mesh, ElementTriP2()), LAM, MU).assemble(u)
    f1, K1 = SVKAssembler(b, None, LAM, MU).assemble(u)  # gradients from the vector basis
    assert np.array_equal(f, f1) and abs(K - K1).max() == 0.0
    f0 = asm(svk_internal, b, u=b.interpolate(u), lam=LAM, mu=MU)
    K0 = asm(svk_tangent, b, u=b.interpolate(u), lam=LAM, mu=MU)
    assert np.abs(f - f0).max() < 1e-12 * np.abs(f0).max()
    assert abs(K - K0).max() < 1e-12 * abs(K0).max()
    e = SVKAssembler(b, Basis(b.mesh, ElementTriP2()), LAM, MU).energy(u)
    e0 = svk_energy.assemble(b, u=b.interpolate(u), lam=LAM, mu=MU)
    assert abs(e - e0) < 1e-12 * abs(e0)
    # the line search's merit comes with the Newton terms (fea.core.solver._terms): the same energy,
    # force and element matrices from the one pass (bitwise: the same blocks summed in order)
    fs, Ks, es = SVKAssembler(b, None, LAM, MU).element_state(u)
    assert es == e and np.array_equal(fs, f) and abs(Ks.tocsr() - K).max() == 0.0


def test_element_state_repeated_at_the_same_displacement():
    # a Newton loop that starts where the last one ended asks for the state at the same u again:
    # it is handed back unchanged, and a caller writing into the force it got cannot alter it;
    # at another u (also one changed in place) the state is computed afresh
    from fea.core.fastasm import SVKAssembler

    b = _basis()
    rng = np.random.default_rng(3)
    u, v = 1e-2 * rng.standard_normal((2, b.N))
    a = SVKAssembler(b, None, LAM, MU)
    f, K, e = a.element_state(u)
    K = K.tocsr()
    f[:] = 0.0
    f2, K2, e2 = a.element_state(u.copy())
    f0, K0, e0 = SVKAssembler(b, None, LAM, MU).element_state(u)
    assert e2 == e0 and np.array_equal(f2, f0) and abs(K2.tocsr() - K0.tocsr()).max() == 0.0
    u[:] = v  # the same array, new values
    f3, K3, e3 = a.element_state(u)
    fv, Kv, ev = SVKAssembler(b, None, LAM, MU).element_state(v)
    assert e3 == ev and np.array_equal(f3, fv) and abs(K3.tocsr() - Kv.tocsr()).max() == 0.0
    assert abs(K3.tocsr() - K).max() > 0.0


def test_the_threaded_element_pass_is_bitwise_the_serial_one(monkeypatch):
    # fea.core.fastasm evaluates its element blocks on two threads: each block writes its own rows
    # and the energies are summed in block order, so the state is the serial one bit for bit
    # (blocks of 8 elements put this small mesh on the threaded path)
    import fea.core.fastasm as fa

    b = _basis()
    u = 1e-2 * np.random.default_rng(4).standard_normal(b.N)
    monkeypatch.setattr(fa, "BLOCK", 8)
    out = {}
    for threads in (1, 2):
        monkeypatch.setattr(fa, "THREADS", threads)
        a = fa.SVKAssembler(b, None, LAM, MU)
        f, K, e = a.element_state(u)
        out[threads] = f, K.values.copy(), e, a.energy(u)
    assert b.mesh.t.shape[1] >= 4 * 8  # enough blocks for the threads
    (f1, K1, e1, E1), (f2, K2, e2, E2) = out[1], out[2]
    assert np.array_equal(f1, f2) and np.array_equal(K1, K2) and e1 == e2 and E1 == E2


def test_vectorised_small_strain_stiffness_matches_the_form():
    # fea.core.fastasm.small_strain_stiffness (the CS bulk of the gear model) is the SVK tangent at
    # rest: equal to scikit-fem's small-strain form to roundoff, on a body of some elements only
    from fea.core.fastasm import small_strain_stiffness

    m = MeshTri2.init_circle(3)
    part = np.nonzero(m.p[0, m.t[:3]].mean(axis=0) > 0.0)[0]
    b = Basis(m, ElementVector(ElementTriP2()), elements=part)
    K = small_strain_stiffness(b, LAM, MU)
    Ks = asm(stiffness, b, lam=LAM, mu=MU)
    assert abs(K - Ks).max() < 1e-12 * abs(Ks).max()


def test_entry_slots_are_numpys_unique_and_inverse():
    """The assembler's sort of its entry keys (fea.core.fastasm._unique_inverse) gives exactly
    np.unique's values and inverse, on element-ordered keys with repeats, one key and none."""
    from fea.core.fastasm import _unique_inverse

    rng = np.random.default_rng(1)
    dofs = np.sort(rng.integers(0, 400, (300, 12)), axis=1)
    keys = (dofs[:, :, None] * 400 + dofs[:, None, :]).ravel()
    for k in (keys, keys[:1], keys[:0]):
        values, inverse = _unique_inverse(k)
        expected, expected_inverse = np.unique(k, return_inverse=True)
        assert np.array_equal(values, expected)
        assert np.array_equal(inverse, expected_inverse.ravel())
