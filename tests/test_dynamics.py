"""Energy (Jacobi integral) of the nonlinear model: conserved without damping on a circular
orbit, decreasing with tether damping; and the kinematics between the state Y and the
coordinates (q, q'), held to the equations of motion."""

from __future__ import annotations

import numpy as np
import pytest

import gyricstab as gs
from gyricstab.analysis.simulate import jacobi_integral, simulate
from gyricstab.core import energy
from gyricstab.core.dynamics import EquationsOfMotion
from gyricstab.core.kinematics import coordinates_from_states, state_from_coordinates

KICK = {"theta1": 0.02, "theta2": 0.02, "theta3": -0.01, "p1_x": 0.3, "p2_z_dot": 0.01}


def test_equilibrium_is_stationary_point_of_jacobi_integral():
    s = gs.plate_antenna(length=120.0, width=80.0)
    eom = EquationsOfMotion(s)
    Y0 = eom.equilibrium_state(gs.equilibrium(s))
    # dJ/dq = 0 at equilibrium along coordinate directions (velocities held at w_R = -w_c e2)
    for k in range(9, 18):
        h = 1e-6 * (1.0 if k < 12 else 300.0)
        e = np.zeros(18)
        e[k] = h
        slope = (jacobi_integral(s, Y0 + e) - jacobi_integral(s, Y0 - e)) / (2 * h)
        assert abs(slope) < 1e-6 * abs(jacobi_integral(s, Y0)) / (1.0 if k < 12 else 300.0)


@pytest.mark.parametrize("rtol", [1e-7, 1e-9])
def test_jacobi_integral_conserved_without_damping(rtol):
    system = gs.plate_antenna(length=120.0, width=80.0, damping=0.0)
    res = simulate(system, orbits=10.0, initial=KICK, rtol=rtol, samples_per_orbit=50)
    J = res.jacobi
    eom = EquationsOfMotion(system)
    J_eq = float(jacobi_integral(system, eom.equilibrium_state(res.equilibrium)))
    drift = np.abs(J - J[0]).max() / (J[0] - J_eq)
    # over 10 orbits the error stays below 100 rtol of the perturbation energy
    # (reached: 1.9e-6 at rtol 1e-7, 9.7e-9 at rtol 1e-9)
    assert J[0] - J_eq > 0
    assert drift <= 100 * rtol


def test_jacobi_integral_decreases_with_damping():
    system = gs.plate_antenna(length=120.0, width=80.0, damping=200.0)
    res = simulate(system, orbits=3.0, initial=KICK, rtol=1e-9, samples_per_orbit=50)
    J = res.jacobi
    eom = EquationsOfMotion(system)
    J_eq = float(jacobi_integral(system, eom.equilibrium_state(res.equilibrium)))
    excess = J - J_eq
    assert np.all(np.diff(J) <= 1e-7 * excess[0])  # never increases (to integration error)
    # the tether vibration (most of the kick's energy is in the attitude libration, which
    # is only lightly damped) has damped out: reached a 0.8 % drop, against the 1e-8 the
    # undamped model conserves at this rtol
    assert excess[0] - excess[-1] > 1e-3 * excess[0]


def test_kinematics_are_those_of_the_equations_of_motion():
    s = gs.TetheredSystem(**{**gs.plate_antenna().__dict__,
                             "orbit": gs.Orbit(rate=1.0, eccentricity=0.1)})
    eom = EquationsOfMotion(s)
    Y0 = eom.equilibrium_state(gs.equilibrium(s))
    rng = np.random.default_rng(7)
    Y = Y0 + np.concatenate([0.3 * rng.normal(size=(6, 3)), rng.normal(size=(6, 6)),
                             0.5 * rng.normal(size=(6, 3)), rng.normal(size=(6, 6))], 1)
    t = rng.uniform(0.0, 6.0, size=6)
    nu_dot = np.array([eom.orbit_state(ti)[1] for ti in t])
    q, qdot = coordinates_from_states(Y, nu_dot)
    for k in range(6):
        f = eom(t[k], Y[k])
        # the same Euler rates, to the bit, and the same positions and their rates
        assert np.array_equal(qdot[k, 0:3], f[9:12])
        assert np.array_equal(q[k], np.concatenate([Y[k, 9:12], Y[k, 12:18]]))
        assert np.array_equal(qdot[k, 3:9], f[12:18])
        back = state_from_coordinates(q[k], qdot[k], nu_dot[k])
        assert np.abs(back - Y[k]).max() <= 1e-14 * np.abs(Y[k]).max()


def test_jacobi_integral_of_the_system_is_that_of_its_arrays():
    s = gs.plate_antenna(length=120.0, width=80.0)
    eom = EquationsOfMotion(s)
    Y = eom.equilibrium_state(gs.equilibrium(s)) + 1e-3
    for tension_only in (True, False):
        assert jacobi_integral(s, Y, tension_only) == energy.jacobi_integral(
            eom.arrays, Y, tension_only)
