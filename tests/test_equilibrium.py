"""The equilibrium (Eq. 53) and the inverse design problem."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from systems import asymmetric_system

import gyricstab as gs
from gyricstab.core.arrays import SystemArrays, system_inertia
from gyricstab.core.eq53 import residual_torque, solve_positions
from gyricstab.core.tethers import tether_forces
from gyricstab.errors import ConvergenceError, OffSideError, SlackTetherError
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


def test_non_diagonal_inertia_tilts_the_equilibrium_to_cancel_the_nadir_torque():
    # body products of inertia I12 = 1e3, I13 = 2e4, I23 = 5e2 (the end masses of the square
    # plate add none), w_c = 2: held at theta = 0 the torque would be w_c^2 (-4 I23, 3 I13,
    # I12) = (-8e3, 2.4e5, 4e3) N m (issue 11: such designs used to be refused); the
    # equilibrium is tilted instead, and its torque is zero to rounding
    s = plate_antenna().replace("body.inertia", [[900000.0, 1e3, 2e4], [1e3, 900000.0, 5e2],
                                                  [2e4, 5e2, 1666666.0]])
    s = s.replace("orbit.rate", 2.0)
    eq = gs.equilibrium(s)
    nadir = residual_torque(eq.system_inertia, 2.0)  # the products move little with theta
    np.testing.assert_allclose(residual_torque(s.body.inertia_matrix, 2.0),
                               [-4 * 4.0 * 5e2, 3 * 4.0 * 2e4, 4.0 * 1e3], rtol=1e-15)
    assert eq.tilted and eq.method == "tilted" and eq.pinned is None
    assert np.abs(eq.attitude_torque).max() <= 1e-12 * np.abs(nadir).max()
    # the orbital inertia is diagonal (to rounding of trace(I)) and the EOM are at rest
    off = eq.orbital_inertia[[1, 0, 0], [2, 2, 1]]
    assert np.abs(off).max() <= 1e-13 * np.trace(eq.orbital_inertia)
    eom = gs.EquationsOfMotion(s)
    dY = eom(0.0, eom.equilibrium_state(eq))
    force = np.abs(eq.tensions).sum()
    assert np.abs(dY[0:3]).max() * 9e5 <= 1e-12 * np.abs(eq.positions).max() * force
    assert np.abs(dY[3:9]).max() * 200.0 <= 1e-12 * force
    assert np.abs(dY[9:18]).max() == 0.0


def _tilted_system(rate=1.3):
    """The asymmetric system with products of inertia added to its body: the system's
    centroidal inertia has all three products, so the nadir attitude is not an equilibrium.
    Returns the system and its end masses at their balanced positions (the end-mass
    partitions of Eq. 53 do not involve the body's inertia)."""
    base = asymmetric_system(rate=rate)
    body = base.body.inertia_matrix + np.array([[0.0, 3.0e4, -5.0e4],
                                                [3.0e4, 0.0, 7.0e4],
                                                [-5.0e4, 7.0e4, 0.0]])
    s = dataclasses.replace(base, body=gs.RigidBody(base.body.mass, body))
    arrays = SystemArrays.from_system(s)
    p, _, _, ok = solve_positions(arrays, np.array([s.p1.position, s.p2.position]))
    assert ok
    return s, arrays, p


def test_residual_torque_is_the_torque_of_the_nonlinear_equations():
    """residual_torque against the nonlinear equations of motion at the nadir state.

    State: F_R = F_O (theta = 0), w_R = -w_c e2, the end masses at their balanced positions
    p_i with p_i' = 0.  The total angular momentum about the centroid is
    H = I_R w + sum_ij mu_ij p_i x (w x p_j + p_j'); at p' = 0 its rate seen in F_R is
    H' = I w' + sum_i c_i x p_i'' (I the system inertia, c_i = sum_j mu_ij p_j), and
    H' + w x H = 3 w_c^2 o3 x I o3 (gravity gradient on the whole system).  So
    I w' + sum_i c_i x p_i'' must equal w_c^2 (-4 I23, 3 I13, I12).

    Two consequences are checked as well.  The end masses are in force balance, so at this
    instant they do not accelerate inertially (p_i'' = -w' x p_i): the whole torque acts on
    the body alone, I_R w' = torque.  And with the end masses held in F_R (p'' = 0: a rigid
    system) the attitude acceleration is I^-1 torque: the residual of the attitude rows of
    Eq. 30a vanishes there.
    """
    s, arrays, p = _tilted_system()
    wc = 1.3
    inertia = system_inertia(arrays, p)
    off = inertia[[1, 0, 0], [2, 2, 1]]  # I23, I13, I12
    assert np.all(np.abs(off) > 1e4)  # all three products present
    torque = residual_torque(inertia, wc)

    eom = gs.EquationsOfMotion(s)
    Y = np.concatenate([-wc * np.array([0.0, 1.0, 0.0]), np.zeros(6), np.zeros(3), p.ravel()])
    Yd = eom(0.0, Y)
    wdot, pdd = Yd[0:3], Yd[3:9].reshape(2, 3)
    c = s.reduced_masses @ p
    hdot = inertia @ wdot + np.cross(c[0], pdd[0]) + np.cross(c[1], pdd[1])
    scale = np.max(np.abs(torque))
    np.testing.assert_allclose(hdot, torque, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(s.body.inertia_matrix @ wdot, torque, rtol=0,
                               atol=1e-12 * scale)
    np.testing.assert_allclose(pdd, -np.cross(wdot, p), rtol=0,
                               atol=1e-12 * np.max(np.abs(np.cross(wdot, p))))
    # w_R = -w_c e2 is the rate of F_O: no Euler-angle rates; and p' = 0
    np.testing.assert_array_equal(Yd[9:12], 0.0)
    np.testing.assert_array_equal(Yd[12:18], 0.0)

    held = np.concatenate([np.linalg.solve(inertia, torque), np.zeros(6)])
    q = np.concatenate([np.zeros(3), p.ravel()])
    r = eom.residual(0.0, q, np.zeros(9), held)
    np.testing.assert_allclose(r[0:3], 0.0, rtol=0, atol=1e-12 * scale)


def test_equilibrium_of_a_tilted_system_is_at_rest_in_the_nonlinear_equations():
    """The system of the test above, whose nadir state feels the torque residual_torque:
    its equilibrium has all three attitude offsets, cancels that torque, and the nonlinear
    equations stay at rest there (issue 11: it used to be refused with that torque)."""
    s, arrays, p = _tilted_system()
    torque = residual_torque(system_inertia(arrays, p), 1.3)
    eq = gs.equilibrium(s)
    assert np.all(np.abs(eq.attitude) > 1e-4)  # roll, pitch and yaw offsets [rad]
    assert np.abs(eq.attitude_torque).max() <= 1e-12 * np.abs(torque).max()
    eom = gs.EquationsOfMotion(s)
    dY = eom(0.0, eom.equilibrium_state(eq))
    force = np.abs(eq.tensions).sum()
    assert np.abs(dY[0:3]).max() * np.abs(s.body.inertia_matrix).max() <= \
        1e-12 * np.abs(eq.positions).max() * force
    assert np.abs(dY[3:9]).max() * np.abs(s.reduced_masses).max() <= 1e-12 * force
    assert np.abs(dY[9:18]).max() == 0.0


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


def test_batched_solve_with_backtracking_members_equals_each_member_alone():
    """The line search evaluates again only the members still backtracking; each member's
    iterates must stay its own, bit for bit, whatever the rest of the batch does."""
    from gyricstab.core.eq53 import _damped_step, balance, tidal_stiffness

    systems = [plate_antenna(stiffness=k, rate=r) for k in (50.0, 200.0, 1e3)
               for r in (0.5, 2.0, 3.0)]
    arrays = SystemArrays.stack([SystemArrays.from_system(s) for s in systems])
    guess = np.broadcast_to([[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]], (len(systems), 2, 3))
    r, _ = balance(arrays, guess)
    step, trial, r_trial, n_trial, lengths = _damped_step(arrays, np.array(guess), r,
                                                           tidal_stiffness(arrays))
    assert (lengths < 1.0).any() and (lengths == 1.0).any()  # both kinds in the batch
    # each length is the first halving that does not increase the imbalance
    norm = np.sqrt(np.sum(r**2, axis=(-2, -1)))
    assert np.all(n_trial <= norm)
    np.testing.assert_array_equal(trial, guess + lengths[:, None, None] * step)
    np.testing.assert_array_equal(r_trial, balance(arrays, trial)[0])
    longer = guess + np.minimum(2.0 * lengths, 1.0)[:, None, None] * step
    r_longer = balance(arrays, longer)[0]
    assert np.all(np.sqrt(np.sum(r_longer**2, axis=(-2, -1)))[lengths < 1.0]
                  > norm[lengths < 1.0])
    p, residual, iterations, ok = solve_positions(arrays, guess, max_iter=40)
    for i, s in enumerate(systems):
        alone = solve_positions(SystemArrays.from_system(s), guess[i], max_iter=40)
        assert np.array_equal(p[i], alone[0]) and residual[i] == alone[1]
        assert (iterations[i], ok[i]) == (alone[2], alone[3])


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


def _raw_solve(system):
    """The solve before its design-side check (one system as a batch of one)."""
    from gyricstab.core.eq53 import _solve_flat

    a = SystemArrays.from_system(system).flatten()
    guess = np.array([[system.p1.position, system.p2.position]])
    return _solve_flat(a, guess, 60, 1e-13), guess[0]


def test_end_masses_pulled_into_the_body_are_refused_with_the_same_message_in_a_sweep():
    """Corner tethers of 50 m, shorter than their 72.1 m reach from a corner of the 120 m x
    80 m plate to its centre, pull both end masses into the plate. That is a root of the
    model's balance (converged, every tension positive), but no configuration of the design:
    gs.equilibrium refuses it, naming both end masses, and a sweep's row says the same."""
    system = plate_antenna(length=120.0, width=80.0, tether_length=50.0)
    raw, _ = _raw_solve(system)
    assert raw.converged[0] and raw.taut[0] and np.abs(raw.p).max() < 1e-20
    on_plane = r"\[0, 0, -?[\d.e+-]+\] m"  # (z within rounding of 0)
    with pytest.raises(OffSideError, match=rf"P1 ends at {on_plane} \(started at \[0, 0, 50\] m\), "
                                           rf"P2 at {on_plane} \(started at \[0, 0, -50\] m\)"):
        gs.equilibrium(system)
    df = gs.sweep(plate_antenna(length=120.0, width=80.0), {"tethers.length": [50.0, 300.0]},
                  workers=1, progress=False)
    assert df["status"].tolist() == ["no_equilibrium", "ok"]
    with pytest.raises(OffSideError) as err:
        gs.equilibrium(plate_antenna(length=120.0, width=80.0).replace("tethers.length", 50.0))
    assert df["message"][0] == f"OffSideError: {' '.join(str(err.value).split())}"


def test_end_masses_started_on_one_side_that_meet_are_refused():
    """P1 started below the plate, on the P2 side, on the same corner tethers as P2: both
    balance at one point below (converged, taut, each on the side it started on). Two end
    masses at one point are no configuration of the design: refused, naming both starts,
    and a sweep's row says the same."""
    system = plate_antenna(length=120.0, width=80.0)
    below = system.replace("masses.P1.position", [0.0, 0.0, -100.0])
    raw, _ = _raw_solve(below)
    assert raw.converged[0] and raw.taut[0]
    np.testing.assert_allclose(raw.p[0, 0], raw.p[0, 1], rtol=1e-12)  # one point
    with pytest.raises(OffSideError, match=r"with the end masses apart: both end at "
                                           r"\[0, 0, -[\d.]+\] m \(started at \[0, 0, -100\]"):
        gs.equilibrium(below)
    df = gs.sweep(below, {"orbit.rate": [1.0]}, workers=1, progress=False)
    assert df["status"].tolist() == ["no_equilibrium"]
    assert df["message"][0].startswith("OffSideError: no equilibrium found with the end "
                                       "masses apart")
    gs.equilibrium(system.replace("masses.P1.position", [0.0, 0.0, 100.0]))  # above: fine


def test_a_swing_across_the_body_is_solved_again_on_the_design_side():
    """Soft tethers at a high orbit rate: Newton's first steps swing the end masses of the
    reference antenna across the body, and the solve converges to the mirror image of the
    far equilibrium (P1 5.5 km below). Solved again from the design's directions at that
    distance, it lands on the design's side in a few steps: the mirror image of the first,
    every tension positive, balanced."""
    from gyricstab.model.presets import reference_systems

    system = reference_systems()["reference-antenna"][1].replace(
        "tethers.stiffness", 1427.38).replace("orbit.rate", 3.0)
    raw, _ = _raw_solve(system)
    assert raw.converged[0] and raw.taut[0]
    assert raw.p[0, 0, 2] < -5000.0 and raw.p[0, 1, 2] > 5000.0  # swung across
    eq = gs.equilibrium(system)
    assert eq.p1[2] > 5000.0 and eq.p2[2] < -5000.0 and eq.tensions.min() > 0
    np.testing.assert_allclose(eq.positions, -raw.p[0], rtol=1e-12, atol=1e-9)
    assert eq.residual <= 1e-9 * eq.tensions.max()
    assert eq.iterations > raw.iterations[0]  # both solves counted


def test_the_side_is_judged_in_the_orbital_axes_for_a_tilted_equilibrium():
    """A tilted equilibrium turns the body, not the side its end masses hang on. A random
    asymmetric design settles with its body turned over (attitude 177, 80, 125 deg): in the
    body's axes both end masses are behind the plane of their starting positions, in the
    orbital axes each is on its own side, and gs.equilibrium accepts it. The asymmetric test
    design at soft tethers and a high rate swings both end masses to the nadir side (its body
    turned by 91 degrees): refused, with the position resolved in the orbital axes."""
    from systems import random_design

    from gyricstab.core.eq53 import on_design_side

    d = random_design(11)
    system = d.replace("tethers.stiffness", 0.05 * d.tethers[0].k)
    eq = gs.equilibrium(system)
    g = np.array([system.p1.position, system.p2.position])
    assert np.degrees(np.abs(eq.attitude)).max() > 90.0 and eq.tensions.min() > 0
    assert np.all(np.sum(eq.positions * g, -1) < 0)  # behind, in the body's axes
    assert on_design_side(eq.positions, g, eq.attitude)

    k, rate = np.geomspace(3e2, 3e5, 32)[3], np.linspace(0.3, 3.0, 32)[19]
    tilted = asymmetric_system().replace("tethers.stiffness", float(k)).replace(
        "orbit.rate", float(rate))
    raw, _ = _raw_solve(tilted)
    assert raw.converged[0] and raw.taut[0]
    assert np.degrees(np.abs(raw.attitude[0])).max() > 60.0
    with pytest.raises(OffSideError, match=r"P1 ends at \[-1.4\d+, 0.45\d+, -817.8\d+\] m "
                                           r"\(started at \[7, -4, 250\] m\)"):
        gs.equilibrium(tilted)


@pytest.mark.parametrize("z", [20.0, 1e-3, 5e3, 1e30])
def test_a_start_inside_or_far_beyond_the_tethers_reach_finds_the_taut_equilibrium(z):
    """An end mass started where all its tethers are slack (inside their reach, near the
    body) balanced pushing tethers, and one started 1e30 m out ended there too: refused as
    slack designs. The start is moved along its direction to where the tethers are just taut
    (core.eq53.taut_start): the design's equilibrium, in gs.equilibrium and a sweep alike."""
    system = plate_antenna(length=120.0, width=80.0)
    ref = gs.equilibrium(system)
    moved = system.replace("masses.P1.position", [0.0, 0.0, z])
    eq = gs.equilibrium(moved)
    np.testing.assert_allclose(eq.positions, ref.positions, rtol=1e-12, atol=1e-9)
    df = gs.sweep(moved, {"orbit.rate": [1.0]}, workers=1, progress=False)
    assert df["status"][0] == "ok"
    assert df["min_tension_N"][0] == pytest.approx(eq.tensions.min(), rel=1e-12)


def test_a_start_at_the_mass_centre_is_named_in_the_slack_message():
    system = plate_antenna(length=120.0, width=80.0).replace("masses.P1.position",
                                                               [0.0, 0.0, 0.0])
    with pytest.raises(SlackTetherError, match=r"masses\.P1\.position \[0, 0, 0\] m starts "
                                               r"within its tethers' attachments"):
        gs.equilibrium(system)
    df = gs.sweep(system, {"orbit.rate": [1.0]}, workers=1, progress=False)
    assert "masses.P1.position [0, 0, 0] m starts within" in df["message"][0]
