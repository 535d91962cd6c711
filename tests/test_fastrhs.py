"""Tests of gyricstab.core.fastrhs: the fast right-hand side against the equations of motion,
its analytic Jacobian against complex-step and central differences, and the tension law
against the array kernel's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from systems import asymmetric_system

import gyricstab as gs
from gyricstab.core.fastrhs import FastRHS
from gyricstab.core.tethers import tension, tether_forces

STABLE = dict(length=120.0, width=80.0)
ROOT = Path(__file__).resolve().parents[1]


def _random_states(system, count, seed):
    rhs = FastRHS(system)
    eq = gs.equilibrium(system)
    Y0 = rhs.eom.equilibrium_state(eq)
    n = system.orbit.mean_motion
    L = np.abs(eq.positions).max()
    rng = np.random.default_rng(seed)
    for _ in range(count):
        dY = np.concatenate([0.3 * n * rng.normal(size=3), 0.01 * n * L * rng.normal(size=6),
                             0.3 * rng.normal(size=3), 2e-3 * L * rng.normal(size=6)])
        yield rhs, Y0 + dY, rng.uniform(0.0, 10.0 / n), np.concatenate(
            [[n] * 3, [n * L] * 6, [1.0] * 3, [L] * 6])


SYSTEMS = {
    "square": lambda: gs.plate_antenna(),
    "asymmetric": asymmetric_system,
    "leo": lambda: gs.plate_antenna(altitude=500e3, EA=1e5, damping=50.0),
    "eccentric": lambda: gs.TetheredSystem(**{**gs.plate_antenna(**STABLE).__dict__,
                                               "orbit": gs.Orbit(rate=1.0, eccentricity=0.2)}),
}


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_fast_rhs_equals_equations_of_motion(name):
    for rhs, Y, t, _ in _random_states(SYSTEMS[name](), 4, 1):
        f_fast, f_ref = rhs.f(t, Y), rhs.eom(t, Y)
        # reached: <= 1.2e-11 of the largest derivative
        assert np.abs(f_fast - f_ref).max() <= 1e-10 * np.abs(f_ref).max()
        assert np.array_equal(rhs(t, Y), f_fast)


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_analytic_jacobian_equals_complex_step(name):
    h = 1e-30
    for rhs, Y, t, D in _random_states(SYSTEMS[name](), 4, 2):
        J = rhs.jac(t, Y)
        Jc = np.stack([np.imag(rhs.eom(t, Y + 1j * h * e)) / h for e in np.eye(18)], 1)
        # compare on the scaled state (angles, metres, rates on one footing): reached 4e-13
        Js, Jcs = J * D / D[:, None], Jc * D / D[:, None]
        assert np.abs(Js - Jcs).max() <= 1e-10 * np.abs(Jcs).max()
        big = np.abs(Jcs) > 1e-6 * np.abs(Jcs).max()
        assert (np.abs(Js - Jcs)[big] / np.abs(Jcs)[big]).max() <= 1e-8


def test_analytic_jacobian_with_slack_tethers_switched_off():
    system = gs.plate_antenna()
    rhs, Y, t, _ = next(_random_states(system, 1, 3))
    flags = (True, False, True, True, False, True, True, True)
    J = rhs.jac(t, Y, flags)
    Jd = np.empty((18, 18))
    for j in range(18):  # central differences of the switched rhs (smooth within a mode)
        hj = 1e-6 * max(abs(Y[j]), 1e-3)
        e = np.zeros(18)
        e[j] = hj
        Jd[:, j] = (rhs.f(t, Y + e, flags) - rhs.f(t, Y - e, flags)) / (2 * hj)
    assert np.abs(J - Jd).max() <= 1e-6 * np.abs(J).max()


@pytest.mark.parametrize("name", ["asymmetric", "with P1-P2 tether"])
def test_tensions_and_events_follow_the_tether_law_of_the_array_kernel(name):
    system = asymmetric_system() if name == "asymmetric" else gs.load_system(
        ROOT / "sweeps" / "systems" / "with-mass-tether.toml")
    rhs = FastRHS(system)
    assert rhs.n_tethers == len(system.tethers)
    for rhs, Y, _, _ in _random_states(system, 3, 4):
        Y = Y.copy()
        Y[14] -= 0.5 * Y[14]  # P1 well inside its tethers' reach: some would push
        smooth = np.array(rhs.tensions(Y))
        _, ref = tether_forces(rhs.arrays, Y[12:18].reshape(2, 3), Y[3:9].reshape(2, 3),
                               tension_only=False)
        assert np.abs(smooth - ref).max() <= 1e-12 * np.abs(ref).max()
        assert (smooth < 0).any() and (smooth > 0).any()
        assert [rhs.tension_event(j)(0.0, Y) for j in range(rhs.n_tethers)] == list(smooth)
        # pointwise tension-only law = the array kernel's with its tension_only
        f_pointwise = rhs.f(0.0, Y)
        assert np.abs(f_pointwise - rhs.eom(0.0, Y)).max() <= 1e-10 * np.abs(f_pointwise).max()
        # active flags: exactly the taut ones reproduce the pointwise law
        assert np.array_equal(rhs.f(0.0, Y, tuple(smooth > 0)), f_pointwise)


def test_tension_law():
    # stretched 1 m at k = 1000 N/m, span 5 m lengthening at 0.4 m/s with d = 10 N s/m
    T, s = tension(1000.0, 4.0, 10.0, 3.0, 0.0, 4.0, 0.0, 0.0, 0.5)
    assert (T, s) == (1004.0, 5.0)
    T, s = tension(1000.0, 6.0, 0.0, 0.0, 5.0, 0.0, 9.0, 9.0, 9.0)  # 1 m short: pushes
    assert (T, s) == (-1000.0, 5.0)


def test_counters():
    system = gs.plate_antenna()
    rhs, Y, t, _ = next(_random_states(system, 1, 5))
    rhs.f(t, Y)
    rhs.jac(t, Y)
    assert (rhs.nfev, rhs.njev) == (1, 1)  # the Jacobian's own call of f is not counted
