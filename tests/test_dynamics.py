"""Energy (Jacobi integral) of the nonlinear model: conserved without damping on a circular
orbit, decreasing with tether damping."""

from __future__ import annotations

import numpy as np
import pytest

import gyricstab as gs
from gyricstab.analysis.simulate import jacobi_integral, simulate
from gyricstab.core.dynamics import EquationsOfMotion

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
