"""The public kernels of gyricstab.core, each against an independent statement of what it
computes: kinematics, the tether law, the mass solve, the Eq. 53 attitude partition and the
first-order form of Eq. 54."""

from __future__ import annotations

import numpy as np
import pytest
from systems import asymmetric_system

import gyricstab as gs
from gyricstab.core.arrays import SystemArrays, system_inertia
from gyricstab.core.dynamics import EquationsOfMotion, solve_mass
from gyricstab.core.eq53 import (
    design_lengths,
    design_tensions,
    principal_axes_aligned,
    residual_torque,
    solve_positions,
)
from gyricstab.core.eq54 import COORDINATES, STATE_NAMES, mass_inverse, state_matrix
from gyricstab.core.kinematics import (
    E2,
    angular_velocity,
    dcm_123,
    euler_rate_matrix,
    euler_rate_matrix_dot,
    euler_rates,
    kepler_true_anomaly,
)
from gyricstab.core.tethers import tether_forces, tether_tension, unstrained_length
from gyricstab.errors import ParameterError

RNG = np.random.default_rng(20240611)


# -- kinematics ---------------------------------------------------------------------------
def test_euler_rates_and_angular_velocity_are_inverse_maps_batched():
    theta = RNG.uniform(-1.2, 1.2, size=(4, 5, 3))
    omega = RNG.normal(size=(4, 5, 3))
    rates = euler_rates(theta, omega)
    assert rates.shape == (4, 5, 3)
    # Omega = Pi theta' (Eq. 35), with Pi assembled on its own
    Pi = euler_rate_matrix(theta)
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", Pi, rates), omega, rtol=0,
                               atol=1e-12)
    np.testing.assert_allclose(angular_velocity(theta, rates), omega, rtol=0, atol=1e-12)
    # a batch gives what its members give one by one, to the bit
    for idx in [(0, 0), (3, 4), (2, 1)]:
        assert np.array_equal(rates[idx], euler_rates(theta[idx], omega[idx]))
        assert np.array_equal(angular_velocity(theta, rates)[idx],
                              angular_velocity(theta[idx], rates[idx]))


def test_angular_velocity_is_the_rotation_rate_of_the_direction_cosines():
    """dC/dt = -Omega^x C for C = C_RO (F_O fixed): the rate of C from a complex step along
    theta', against Omega from theta'."""
    h = 1e-30
    for _ in range(5):
        theta, rate = RNG.uniform(-1, 1, 3), RNG.normal(size=3)
        C = dcm_123(theta)
        C_dot = dcm_123(theta + 1j * h * rate).imag / h
        W = -C_dot @ C.T  # = Omega^x
        omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
        np.testing.assert_allclose(angular_velocity(theta, rate), omega, rtol=0, atol=1e-13)


def test_euler_rate_matrix_dot_is_the_time_derivative_batched():
    h = 1e-30
    theta, rate = RNG.uniform(-1, 1, (6, 3)), RNG.normal(size=(6, 3))
    numeric = euler_rate_matrix(theta + 1j * h * rate).imag / h
    np.testing.assert_allclose(euler_rate_matrix_dot(theta, rate), numeric, rtol=0, atol=1e-14)


def test_kepler_true_anomaly_solves_keplers_equation():
    M = np.linspace(-7.0, 7.0, 57)
    for e in (0.0, 0.1, 0.5, 0.9):
        nu = kepler_true_anomaly(M, e)
        E = 2.0 * np.arctan(np.sqrt((1 - e) / (1 + e)) * np.tan(nu / 2))
        wrapped = np.angle(np.exp(1j * (E - e * np.sin(E) - M)))
        assert np.abs(wrapped).max() < 1e-13


# -- the tether law -----------------------------------------------------------------------
def test_tether_tension_is_the_law_with_its_damping_term():
    x = np.array([[3.0, 4.0, 12.0], [0.0, 0.0, 2.0]])  # s = 13, 2
    v = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    T, s = tether_tension(x, np.array([10.0, 5.0]), np.array([12.0, 3.0]),
                          np.array([2.0, 7.0]), v)
    np.testing.assert_array_equal(s, [13.0, 2.0])
    # k (s - l) + d (x . v) / s
    np.testing.assert_allclose(T, [10.0 * 1.0 + 2.0 * 3.0 / 13.0, 5.0 * -1.0 + 7.0 * -1.0],
                               rtol=1e-15)
    T_only, _ = tether_tension(x, np.array([10.0, 5.0]), np.array([12.0, 3.0]),
                               np.array([2.0, 7.0]), v, tension_only=True)
    np.testing.assert_array_equal(T_only, [T[0], 0.0])


def test_tether_forces_are_the_tensions_along_the_tethers():
    system = asymmetric_system()
    a = SystemArrays.from_system(system)
    p = gs.equilibrium(system).positions + RNG.normal(size=(2, 3))
    pdot = RNG.normal(size=(2, 3))
    forces, tensions = tether_forces(a, p, pdot, tension_only=False)
    expected = np.zeros((2, 3))
    for j, t in enumerate(system.tethers):
        if t.is_body_tether:  # from the attachment to the mass
            x, rate = p[t.mass_index] - np.array(t.attach), pdot[t.mass_index]
        else:  # from P1 to P2
            x, rate = p[1] - p[0], pdot[1] - pdot[0]
        s = np.linalg.norm(x)
        T = t.k * (s - t.length) + t.damping * (x @ rate) / s
        assert a.in_system_order(tensions)[j] == pytest.approx(T, rel=1e-12)
        if t.is_body_tether:
            expected[t.mass_index] -= T * x / s
        else:
            expected[1] -= T * x / s
            expected[0] += T * x / s
    np.testing.assert_allclose(forces, expected, rtol=0, atol=1e-9 * np.abs(expected).max())


def test_unstrained_length_inverts_the_tension_law():
    s, T = 310.0, 4.2e4
    for kwargs in ({"stiffness": 2e4}, {"EA": 1e6}):
        length = unstrained_length(s, T, **kwargs)
        k = kwargs.get("stiffness", kwargs.get("EA", 0.0) / length)
        back, _ = tether_tension(np.array([0.0, 0.0, s]), k, length)
        assert back == pytest.approx(T, rel=1e-12)


# -- arrays ---------------------------------------------------------------------------------
def test_flatten_take_and_system_order():
    items = [SystemArrays.from_system(gs.plate_antenna(rate=r, stiffness=k))
             for r in (0.5, 1.0) for k in (1e4, 2e4, 3e4)]
    a = SystemArrays.stack(items)
    flat = a.flatten()
    assert flat.batch_shape == (6,) and flat.k.shape == (6, 8)
    np.testing.assert_array_equal(a.take([4]).k[0], items[4].k)
    one = SystemArrays.from_system(gs.plate_antenna()).flatten()
    assert one.batch_shape == (1,) and one.body_inertia.shape == (1, 3, 3)
    s = asymmetric_system()
    sa = SystemArrays.from_system(s)
    values = np.arange(float(sa.n_tethers))
    back = sa.in_system_order(values)
    for internal, system_index in enumerate(sa.order):
        assert back[system_index] == values[internal]


# -- the mass solve -------------------------------------------------------------------------
@pytest.mark.parametrize("make", [gs.plate_antenna, asymmetric_system])
def test_solve_mass_inverts_the_mass_matrix_batched(make):
    system = make()
    eom = EquationsOfMotion(system)
    a = eom.arrays
    IRi, mui = np.linalg.inv(a.body_inertia), np.linalg.inv(a.reduced_masses)
    p = gs.equilibrium(system).positions + RNG.normal(size=(7, 2, 3))
    rhs = RNG.normal(size=(7, 9)) * 1e3
    v = solve_mass(p, rhs, IRi, mui)
    for i in range(7):
        M = eom.mass_matrix(p[i])  # assembled from Eq. 30a directly
        np.testing.assert_allclose(M @ v[i], rhs[i], rtol=0, atol=1e-9 * np.abs(rhs[i]).max())
        assert np.array_equal(v[i], eom.solve_mass(p[i].ravel(), rhs[i]))


def test_mass_inverse_is_the_mass_solve_of_the_identity():
    system = asymmetric_system()
    a = SystemArrays.from_system(system)
    p = gs.equilibrium(system).positions
    Minv = mass_inverse(a, p)
    eom = EquationsOfMotion(system)
    for j in range(9):
        assert np.array_equal(Minv[:, j], eom.solve_mass(p, np.eye(9)[j]))
    # batched: each member as alone
    b = SystemArrays.stack([a, a])
    pb = np.stack([p, p + 1.0])
    Mb = mass_inverse(b, pb)
    assert np.array_equal(Mb[0], Minv) and np.array_equal(Mb[1], mass_inverse(a, p + 1.0))


# -- Eq. 53: the attitude partition ---------------------------------------------------------
def test_residual_torque_is_the_gravity_gradient_and_gyroscopic_torque_at_theta_0():
    """The torque on the system held at theta = 0 with w_R = -w_c e2, from the equations of
    motion themselves (Eq. 30a's attitude row: 3 w^2 e3 x I e3 - w x I w), for inertias with
    every product of inertia non-zero."""
    system = gs.plate_antenna()
    eq = gs.equilibrium(system)
    for rate in (0.7, 1.0, 2.5):
        for _ in range(3):
            products = RNG.normal(size=3) * 1e4
            body = np.diag([9e5, 1.0e6, 1.2e6])
            body[0, 1] = body[1, 0] = products[0]
            body[0, 2] = body[2, 0] = products[1]
            body[1, 2] = body[2, 1] = products[2]
            s = system.replace("body.inertia", body.tolist()).replace("orbit.rate", rate)
            eom = EquationsOfMotion(s)
            Y = np.concatenate([-rate * E2, np.zeros(6), np.zeros(3), eq.p1, eq.p2])
            rhs, _, inertia = eom.generalized_forces(0.0, Y)
            torque = residual_torque(inertia, rate)
            np.testing.assert_allclose(torque, rhs[0:3], rtol=1e-12,
                                       atol=1e-9 * np.abs(rhs[0:3]).max())
            assert torque[0] == pytest.approx(-4.0 * rate**2 * inertia[1, 2], rel=1e-15)
            assert torque[1] == pytest.approx(3.0 * rate**2 * inertia[0, 2], rel=1e-15)
            assert torque[2] == pytest.approx(rate**2 * inertia[0, 1], rel=1e-15)


def test_residual_torque_batched_and_zero_on_principal_axes():
    inertia = RNG.normal(size=(3, 4, 3, 3))
    inertia = inertia + np.swapaxes(inertia, -1, -2)
    rate = RNG.uniform(0.5, 2.0, size=(3, 4))
    torque = residual_torque(inertia, rate)
    assert torque.shape == (3, 4, 3)
    assert np.array_equal(torque[1, 2], residual_torque(inertia[1, 2], rate[1, 2]))
    assert not residual_torque(np.diag([1.0, 2.0, 3.0]), 1.3).any()


def test_principal_axes_check_at_its_threshold():
    diag = np.diag([1e6, 2e6, 3e6])
    for i, j in ((0, 1), (0, 2), (1, 2)):
        near, far = diag.copy(), diag.copy()
        near[i, j] = near[j, i] = 0.99e-9 * 3e6
        far[i, j] = far[j, i] = 1.01e-9 * 3e6
        np.testing.assert_array_equal(principal_axes_aligned(np.stack([diag, near, far])),
                                      [True, True, False])


def test_equilibrium_cancels_the_residual_torque_of_the_kernel():
    """A body with products of inertia: at theta = 0 the kernel's torque is (2e4, 6e4, 3e3)
    N m (w_c = 1); the equilibrium tilts until it vanishes (issue 11: it used to be refused
    with that torque in the message)."""
    s = gs.plate_antenna().replace("body.inertia", [[900000.0, 3e3, 2e4], [3e3, 900000.0, -5e3],
                                                   [2e4, -5e3, 1666666.0]])
    a = SystemArrays.from_system(s)
    p, *_ = solve_positions(a, [s.p1.position, s.p2.position])
    torque = residual_torque(system_inertia(a, p), 1.0)
    np.testing.assert_allclose(torque, [2e4, 6e4, 3e3], rtol=1e-12)  # w_c = 1, -4 (-5e3), ...
    eq = gs.equilibrium(s)
    assert eq.tilted
    np.testing.assert_allclose(eq.attitude_torque, 0.0, rtol=0, atol=1e-12 * 6e4)
    np.testing.assert_allclose(residual_torque(eq.orbital_inertia, 1.0), eq.attitude_torque,
                               rtol=0, atol=1e-12 * 6e4)


# -- design ---------------------------------------------------------------------------------
def test_design_kernel_and_validating_layer_agree():
    base = gs.plate_antenna()
    want = ([0.0, 0.0, 280.0], [0.0, 0.0, -280.0])
    kernel = design_lengths(base, *want)
    assert kernel == gs.design_lengths(base, *want)
    a = SystemArrays.from_system(kernel)
    tensions, spans, miss, need = design_tensions(a, np.array(want))
    assert miss < 1e-9 * need
    np.testing.assert_allclose(spans, [np.linalg.norm(np.array(want[t.mass_index]) - t.attach)
                                       for t in kernel.tethers], rtol=1e-15)
    eq = gs.equilibrium(kernel)
    np.testing.assert_allclose(eq.tensions, tensions, rtol=1e-9)
    with pytest.raises(ParameterError, match="p1"):
        gs.design_lengths(base, [0.0, np.nan, 280.0], want[1])


# -- the first-order form -------------------------------------------------------------------
def test_state_matrix_forms_agree():
    lin = gs.linearize(asymmetric_system())
    K, C = lin.stiffness, lin.gyric + lin.damping
    A = state_matrix(K, C, mass_inverse=lin.mass_inverse())
    assert np.array_equal(A, lin.state_matrix())
    A_solve = state_matrix(K, C, mass=lin.mass)
    assert np.abs(A_solve - A).max() < 1e-10 * np.abs(A).max()
    # the generic kernel of the theory layer is the mass= form, to the bit
    from gyricstab.theory.gyric import state_matrix as gyric_state_matrix

    assert np.array_equal(A_solve, gyric_state_matrix(lin.mass, lin.gyric, lin.damping, K))
    # mass-normalized: [[0, 1], [-K, -C]]
    A1 = state_matrix(K, C)
    assert np.array_equal(A1[9:, :9], -K) and np.array_equal(A1[:9, 9:], np.eye(9))
    # batched
    Ab = state_matrix(np.stack([K, 2 * K]), np.stack([C, C]),
                      mass_inverse=np.stack([lin.mass_inverse()] * 2))
    assert np.array_equal(Ab[0], A)


def test_names_of_coordinates_and_states():
    assert len(COORDINATES) == 9 and len(STATE_NAMES) == 18
    assert STATE_NAMES[:9] == COORDINATES and STATE_NAMES[9] == "theta1_dot"
    from gyricstab.analysis import simulate, statespace

    assert statespace.STATE_NAMES is STATE_NAMES
    assert simulate.STATE_NAMES == STATE_NAMES
