"""The equilibrium (Eq. 53) and the inverse design problem."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from systems import asymmetric_system

import gyricstab as gs
from gyricstab.core.arrays import SystemArrays
from gyricstab.core.eq53 import solve_positions
from gyricstab.core.tethers import tether_forces
from gyricstab.errors import ConvergenceError, EquilibriumError, SlackTetherError
from gyricstab.model.presets import plate_antenna


def test_reference_balance_by_hand():
    """Symmetric case: 4 tethers at angle a hold P1 against 3 w_c^2 c_z along nadir."""
    s = plate_antenna()
    eq = gs.equilibrium(s)
    z = eq.p1[2]
    mu = s.reduced_masses
    c_z = mu[0, 0] * eq.p1[2] + mu[0, 1] * eq.p2[2]
    span = np.hypot(np.hypot(50.0, 50.0), z)
    tension = 2e4 * (span - 300.0)
    assert 4 * tension * z / span == pytest.approx(3.0 * c_z, rel=1e-12)
    assert eq.tensions == pytest.approx(np.full(8, tension), rel=1e-12)
    assert np.allclose(eq.p1[:2], 0) and eq.p2[2] == pytest.approx(-z, rel=1e-14)


def test_asymmetric_equilibrium_balances_every_force():
    s = asymmetric_system()
    eq = gs.equilibrium(s)
    arrays = SystemArrays.from_system(s)
    forces, _ = tether_forces(arrays, eq.positions)
    c = s.reduced_masses @ eq.positions
    need = np.array([0.0, 1.0, -3.0]) * c  # w_c = 1
    assert np.max(np.abs(forces - need)) < 1e-9 * np.max(np.abs(need))
    assert eq.iterations < 15
    eom = gs.EquationsOfMotion(s)
    assert np.max(np.abs(eom(0.0, eom.equilibrium_state(eq)))) < 1e-10


def test_leo_equilibrium_stretch_is_tiny_but_resolved():
    s = plate_antenna(altitude=500e3, EA=1e5, stiffness=None)
    eq = gs.equilibrium(s)
    stretch = eq.tensions[0] / s.tethers[0].k
    assert 1e-7 < stretch / 300.0 < 1e-5
    # residual force small against the tensions themselves (~0.05 N)
    assert eq.residual < 1e-9 * eq.tensions.max()


def test_design_lengths_puts_masses_where_wanted():
    base = asymmetric_system()
    want1, want2 = np.array([3.0, -2.0, 240.0]), np.array([-1.0, 2.0, -230.0])
    s = gs.design_lengths(base, want1, want2)
    # (the body inertia was tuned for the old positions, so solve the mass partitions only)
    p, _, _, ok = solve_positions(SystemArrays.from_system(s), np.array([want1, want2]) + 5.0)
    assert ok
    assert np.allclose(p, [want1, want2], rtol=0, atol=1e-9)


def test_design_minimum_norm_spreads_tension_evenly_when_symmetric():
    s = plate_antenna(stand_off=250.0)
    eq = gs.equilibrium(s)
    assert np.ptp(eq.tensions) < 1e-9 * eq.tensions.max()
    assert eq.p1[2] == pytest.approx(250.0, rel=1e-12)


def test_design_with_EA_uses_l_equals_EA_s_over_EA_plus_T():
    s = plate_antenna(stand_off=250.0, EA=1e5, stiffness=None)
    eq = gs.equilibrium(s)
    assert eq.p1[2] == pytest.approx(250.0, rel=1e-12)


def test_design_rejects_a_pushing_tether():
    # Wanted P1 far along-track: the tethers on the near side would have to push.
    with pytest.raises(SlackTetherError, match="body-P1"):
        gs.design_lengths(plate_antenna(), (400.0, 0.0, 50.0), (0.0, 0.0, -290.0))


def test_slack_tether_is_named():
    s = plate_antenna()
    tethers = list(s.tethers)
    tethers[1] = dataclasses.replace(tethers[1], length=500.0)  # much longer than the others
    s = dataclasses.replace(s, tethers=tuple(tethers))
    with pytest.raises(SlackTetherError, match=r"body-P1#1 \(T = -"):
        gs.equilibrium(s)


def test_non_diagonal_inertia_reports_residual_torque():
    s = plate_antenna().replace("body.inertia", [[900000.0, 0, 2e4], [0, 900000.0, 0],
                                                   [2e4, 0, 1666666.0]])
    with pytest.raises(EquilibriumError) as info:
        gs.equilibrium(s)
    msg = str(info.value)
    assert "not diagonal" in msg and "I13" in msg
    # residual torque w_c^2 (-4 I23, 3 I13, I12) = (0, 6e4, 0)
    assert "6e+04" in msg or "60000" in msg


def test_non_convergence_says_how_far_it_got():
    with pytest.raises(ConvergenceError, match=r"force imbalance .* N at p1"):
        gs.equilibrium(plate_antenna(), max_iter=1)


def test_batched_solve_equals_single_solves():
    systems = [plate_antenna(stiffness=k) for k in (1e4, 3e4, 1e5)] + [
        plate_antenna(stiffness=2e4, tether_length=250.0)
    ]
    arrays = SystemArrays.stack([SystemArrays.from_system(s) for s in systems])
    guess = np.array([[s.p1.position, s.p2.position] for s in systems])
    p, _, _, ok = solve_positions(arrays, guess)
    assert ok.all()
    for s, pb in zip(systems, p, strict=True):
        eq = gs.equilibrium(s)
        assert np.array_equal(pb, eq.positions)


def test_equilibrium_on_an_eccentric_orbit_is_the_circular_one():
    """The start of a simulation at periapsis: the equilibrium of the circular orbit of the
    same mean motion, to the bit."""
    circular = plate_antenna(length=120.0, width=80.0)
    eq0 = gs.equilibrium(circular)
    for e in (0.01, 0.3, 0.9):
        eq = gs.equilibrium(circular.replace("orbit.eccentricity", e))
        assert np.array_equal(eq.positions, eq0.positions)
        assert np.array_equal(eq.tensions, eq0.tensions)
        assert eq.system.orbit.eccentricity == e
