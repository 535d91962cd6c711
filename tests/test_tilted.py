"""Tilted relative equilibria and stiff tethers in low orbit (issue 11, items 1 and 2).

* The nine equations and their analytic Jacobian; the batched solve; the tilted state at rest
  in the package's equations of motion *and* in the independent Newtonian model
  (tests/independent_model.py), on seeded random asymmetric designs.
* Eq. 54 about the tilted state, in coordinates relative to it (the rotated system): each
  matrix equals a complex-step linearization of the nonlinear equations taken along those
  coordinates, has the symmetry the theorems need, and every eigenvalue matches both
  nonlinear models to 1e-9 |lambda| or its resolution.
* The principal-axis assignment, the degenerate square plate, and nadir-aligned designs
  unchanged.
* Stiff tethers (strain 1e-10): tensions against a 40-digit solve (tests/mp_reference.py),
  attitude eigenvalues against Eq. 54 at that solve, and the tension-accuracy threshold of
  the fast path.
* The state-space model and the simulation about a tilted equilibrium.

Each bound states the number reached when it was written.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pandas as pd
import pytest
import scipy.linalg as sla
from independent_model import IndependentModel, extended_precision_eigenvalues, log_rotation
from mp_reference import mp_equilibrium
from scipy.optimize import linear_sum_assignment
from systems import asymmetric_system, random_design, v_bridle

import gyricstab as gs
import gyricstab.core.eq53 as eq53_module
from gyricstab.analysis.statespace import to_statespace
from gyricstab.core.arrays import SystemArrays
from gyricstab.core.dynamics import EquationsOfMotion
from gyricstab.core.eq53 import (
    LAGRANGE,
    TENSION_RTOL,
    assignment_stability,
    half_turns,
    relative_equilibrium_jacobian,
    relative_equilibrium_residual,
    solve_equilibrium,
    solve_positions,
    solve_relative_equilibrium,
)
from gyricstab.core.eq54 import (
    eq54_matrices,
    eq54_relative,
    mass_inverse,
    relative_state_map,
    relative_to_absolute,
    rotate_positions,
    rotated_arrays,
    state_matrix,
)
from gyricstab.core.kinematics import dcm_123, euler_123_from_dcm
from gyricstab.core.tethers import tether_forces

EPS = np.finfo(float).eps
H = 1e-30  # complex step
#: seeded random asymmetric designs whose tilted equilibrium is taut (0.3 .. 7 deg)
SEEDS = (0, 1, 2, 4, 5, 6)
#: a guess off the equilibrium [m]
OFF = np.array([[0.6, -0.4, 0.8], [-0.5, 0.7, -0.9]])


def guess_of(system, scale=0.0):
    return np.array([system.p1.position, system.p2.position]) + scale * OFF


def matched(a, b):
    rows, cols = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    return a[rows], b[cols]


def resolution(A):
    """The eigenvalues of A and what double precision resolves of each: eps |A| kappa_i."""
    lam, vl, vr = sla.eig(A, left=True, right=True)
    kappa = (np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0)
             / np.abs(np.sum(vl.conj() * vr, axis=0)))
    return lam, EPS * np.linalg.norm(A) * kappa


def assert_eigenvalues_match(lam, A_ref):
    """Each eigenvalue of ``lam`` within max(1e-9 |lambda|, 10 x its resolution in A_ref)."""
    ref, res = resolution(A_ref)
    rows, cols = linear_sum_assignment(np.abs(lam[:, None] - ref[None, :]))
    err = np.abs(lam[rows] - ref[cols])
    tol = np.maximum(1e-9 * np.abs(ref[cols]), 10.0 * res[cols])
    assert np.all(err <= tol), (err / np.abs(ref[cols])).max()
    return (err / np.maximum(np.abs(ref[cols]), 1e-300)).max()


class Case:
    """One design: its equilibrium, Eq. 54 about it, and the nonlinear models there."""

    def __init__(self, system):
        self.system = system
        self.arrays = SystemArrays.from_system(system)
        self.eq = gs.equilibrium(system)
        self.lin = gs.linearize(system, self.eq)
        self.theta = self.eq.attitude
        self.p = self.eq.positions
        self.eom = EquationsOfMotion(system)
        self.Y = self.eom.equilibrium_state(self.eq)

    @functools.cached_property
    def A_eom(self):
        A = np.zeros((18, 18))
        for j in range(18):
            y = self.Y.astype(complex)
            y[j] += 1j * H
            A[:, j] = self.eom(0.0, y).imag / H
        return A

    @functools.cached_property
    def independent(self):
        m = IndependentModel(self.system)
        return m, m.nominal_state(self.p[0], self.p[1], log_rotation(dcm_123(self.theta).T))


@functools.cache
def random_case(seed):
    return Case(random_design(seed))


# -- the equations and the solver -----------------------------------------------------------
@pytest.mark.parametrize("seed", SEEDS[:3])
def test_jacobian_matches_complex_step_off_the_solution(seed):
    c = random_case(seed)
    rng = np.random.default_rng(seed)
    for _ in range(2):
        th = c.theta + 0.05 * rng.normal(size=3)
        p = c.p + 2.0 * rng.normal(size=(2, 3))
        J = relative_equilibrium_jacobian(c.arrays, th, p)
        x0 = np.concatenate([th, p.ravel()])
        Jc = np.zeros((9, 9))
        for j in range(9):
            x = x0.astype(complex)
            x[j] += 1j * H
            ra, rf, _ = relative_equilibrium_residual(c.arrays, x[:3], x[3:].reshape(2, 3))
            Jc[:, j] = np.concatenate([ra, rf.ravel()]).imag / H
        # reached: 2.4e-14 of each row's largest entry
        assert (np.abs(J - Jc) / np.abs(Jc).max(1, keepdims=True)).max() <= 1e-12


def test_batched_solve_equals_one_by_one_and_keeps_the_fast_path():
    """The asymmetric system over stiffness x rate: principal only at its nominal point, so
    the nominal point stays on the fast (nadir) path and the others are tilted; one batched
    solve equals each member alone."""
    base = SystemArrays.from_system(asymmetric_system())
    items = [dataclasses.replace(base, k=base.k * f, pp_k=base.pp_k * f, rate=np.asarray(r))
             for f, r in [(0.6, 0.8), (1.0, 1.0), (1.7, 1.2), (1.3, 0.9), (0.8, 1.3)]]
    guess = guess_of(asymmetric_system())
    sol = solve_equilibrium(SystemArrays.stack(items), guess)
    assert sol.converged.all() and sol.taut.all()
    assert sol.method.tolist() == ["tilted", "nadir", "tilted", "tilted", "tilted"]
    assert np.array_equal(sol.attitude[1], np.zeros(3))
    assert np.degrees(np.abs(sol.attitude[[0, 2, 3, 4]])).max(-1).min() > 0.01
    for i, a in enumerate(items):
        one = solve_equilibrium(a, guess)
        # reached: identical to the last bit
        assert np.abs(one.attitude - sol.attitude[i]).max() <= 1e-13
        assert np.abs(one.p - sol.p[i]).max() <= 1e-11
    assert sol.iterations.max() <= 12  # reached 5 .. 9 (the fast solve's included)


def _hard_batch():
    """The asymmetric design over soft to stiff tethers: some members slack, two that the
    relative solve does not converge, line searches that backtrack far."""
    base = SystemArrays.from_system(asymmetric_system())
    items = [dataclasses.replace(base, k=base.k * f, pp_k=base.pp_k * f, rate=np.asarray(r))
             for f, r in [(0.05, 0.56), (0.1, 0.8), (0.3, 1.2), (1.0, 0.6), (0.03, 0.7),
                          (2.0, 1.5)]]
    return items, guess_of(asymmetric_system())


def test_relative_solve_with_backtracking_members_equals_each_member_alone():
    """The relative solve's line search evaluates again only the members still
    backtracking; every member's result stays its own, to the last bit."""
    items, guess = _hard_batch()
    sol = solve_equilibrium(SystemArrays.stack(items), guess)
    assert not sol.converged.all() and sol.converged.any()
    for i, a in enumerate(items):
        one = solve_equilibrium(a, guess)
        for name in ("attitude", "p", "p_lo", "tensions", "iterations", "converged"):
            assert np.array_equal(getattr(one, name), getattr(sol, name)[i]), (i, name)


def _level(args, lengths):
    """The natural level function ``|W J^-1 r(x + t dx)|`` of :func:``_line_search``'s
    arguments at each member's length ``t``."""
    a, (th, ph, pl), step, Jinv, wgt, _, _, (pin, pv, isc, fsc) = args
    ph_t, pl_t = eq53_module.dd_add(ph, pl, lengths[:, None, None] * step[:, 3:9].reshape(-1, 2, 3))
    th_t = th + lengths[:, None] * step[:, 0:3]
    pc = eq53_module._pieces(a, th_t, ph_t, pl_t)
    r = eq53_module._scaled(pc, th_t, pin, pv, isc, fsc)
    corr = wgt * (Jinv @ r[..., None])[..., 0]
    return np.sqrt(np.sum(corr**2, -1))


def test_line_search_rounds_take_the_first_acceptable_halving(monkeypatch):
    """Several halvings a round give, bit for bit, what one halving at a time gives, and
    that is the first acceptable length: the one taken passes the test, twice it fails."""
    items, guess = _hard_batch()
    calls = []
    search = eq53_module._line_search

    def recorded(*args, **kwargs):
        out = search(*args, **kwargs)
        calls.append((args, out))
        return out

    monkeypatch.setattr(eq53_module, "_line_search", recorded)
    solve_equilibrium(SystemArrays.stack(items), guess)
    monkeypatch.undo()
    far = [c for c in calls if c[1][-1].min() < 0.1]  # searches that backtracked far
    assert len(far) >= 3
    for args, out in far:
        for per_round in (1, 3, 7):
            again = search(*args, per_round=per_round)
            assert np.array_equal(again[-1], out[-1])  # the lengths
            for x, y in zip(again[:3] + again[4:5], out[:3] + out[4:5], strict=True):
                assert np.array_equal(x, y)
        merit, size, t = args[5], args[6], out[-1]
        taken, floor = _level(args, t), 1e-14 * (size + 1.0)
        passes = (taken <= (1.0 - 0.25 * t) * merit) | (taken <= floor) | (t < 1e-9)
        assert passes.all()
        longer = t < 1.0
        twice = _level(args, np.minimum(2.0 * t, 1.0))
        fails = ~((twice <= (1.0 - 0.5 * t) * merit) | (twice <= floor)) | ~np.isfinite(twice)
        assert fails[longer].all()


@pytest.mark.parametrize("seed", SEEDS)
def test_tilted_state_is_at_rest_in_both_nonlinear_models(seed):
    c = random_case(seed)
    assert c.eq.method == "tilted" and c.eq.tilted
    assert np.degrees(np.abs(c.theta)).max() > 0.2  # really tilted (0.3 .. 7 deg)
    dY = c.eom(0.0, c.Y)
    force = np.abs(c.eq.tensions).sum()
    size = np.abs(c.p).max()
    # reached: body angular acceleration x I_R <= 7.5e-15 of size x sum |T|; end-mass
    # accelerations x mu <= 5e-14 of sum |T| (the state in double); Euler-angle rates 0
    assert np.abs(dY[0:3]).max() * np.abs(c.arrays.body_inertia).max() <= 1e-12 * size * force
    assert np.abs(dY[3:9]).max() * np.abs(c.arrays.reduced_masses).max() <= 1e-12 * force
    assert np.abs(dY[9:18]).max() == 0.0
    m, x = c.independent
    f = m.rhs(0.0, x)
    trans = np.concatenate([f[3:6], f[15:18], f[21:24]]) * np.repeat([m.m_body, *m.m], 3)
    # reached: <= 7e-14 (forces and torque)
    assert np.abs(trans).max() <= 1e-12 * force
    assert np.abs(f[9:12]).max() * np.abs(m.inertia).max() <= 1e-12 * size * force
    assert np.abs(f[6:9]).max() <= 1e-12 * m.w
    # and the residual torque of the kernel is zero to rounding
    I_scale = np.trace(c.eq.orbital_inertia) * float(c.arrays.rate) ** 2
    assert np.abs(c.eq.attitude_torque).max() <= 1e-13 * I_scale  # reached 8e-17


def test_half_turns_are_equilibria_too():
    c = random_case(SEEDS[1])
    force = np.abs(c.eq.tensions).sum()
    for th in half_turns(c.theta):
        eq = dataclasses.replace(c.eq, attitude=th)
        dY = c.eom(0.0, c.eom.equilibrium_state(eq))
        assert np.abs(dY[3:9]).max() * np.abs(c.arrays.reduced_masses).max() <= 1e-12 * force
        assert np.abs(dY[0:3]).max() * np.abs(c.arrays.body_inertia).max() <= \
            1e-12 * np.abs(c.p).max() * force


def test_euler_angles_round_trip():
    rng = np.random.default_rng(3)
    th = rng.uniform(-3.0, 3.0, (50, 3))
    th[:, 1] = rng.uniform(-1.5, 1.5, 50)
    assert np.abs(euler_123_from_dcm(dcm_123(th)) - th).max() <= 1e-14


# -- Eq. 54 about the tilted state ------------------------------------------------------------
@pytest.mark.parametrize("seed", SEEDS)
def test_eq54_relative_has_the_symmetry_the_theorems_need(seed):
    lin = random_case(seed).lin
    assert lin.frame == "F_R'"
    for key in ("mass", "damping", "elastic", "centrifugal", "gravity"):
        m = getattr(lin, key)
        assert np.abs(m - m.T).max() <= 1e-14 * np.abs(m).max()  # reached 1e-16
    G = lin.gyric
    assert np.abs(G + G.T).max() <= 1e-14 * np.abs(G).max()
    # the system inertia in the coordinates' frame is F_O's: diagonal
    I = lin.system_inertia
    assert np.abs(I - np.diag(np.diag(I))).max() <= 1e-13 * np.trace(I)


@pytest.mark.parametrize("seed", SEEDS)
def test_eq54_relative_is_the_linearization_in_relative_coordinates(seed):
    """Complex-step Jacobians of EquationsOfMotion.residual in absolute coordinates, taken
    along dq_abs = T dq' with the rows resolved in F_R' (R^T), equal Eq. 54 of the rotated
    system, matrix by matrix; the raw absolute mass matrix is not symmetric."""
    c = random_case(seed)
    T, R = c.lin.to_absolute()
    q0 = np.concatenate([c.theta, c.p.ravel()])

    def jac(which, along):
        out = np.zeros((9, 9))
        for j in range(9):
            args = [q0.astype(complex), np.zeros(9, complex), np.zeros(9, complex)]
            args[which] = args[which] + 1j * H * along[:, j]
            out[:, j] = c.eom.residual(0.0, *args).imag / H
        return out

    lin = c.lin
    want = {2: lin.mass, 1: lin.gyric + lin.damping, 0: lin.stiffness}
    for which, W in want.items():
        got = R.T @ jac(which, T)
        # reached: <= 1.1e-14 of the largest entry (M, G + D, K + C + g)
        assert np.abs(got - W).max() <= 1e-12 * np.abs(W).max()
    M_abs = jac(2, np.eye(9))
    assert np.abs(M_abs - M_abs.T).max() > 1e-3 * np.abs(M_abs).max()  # reached 0.009 .. 0.26


@pytest.mark.parametrize("seed", SEEDS)
def test_eigenvalues_match_both_nonlinear_models(seed):
    c = random_case(seed)
    lam = c.lin.eigenvalues()
    # the package's nonlinear equations, linearized by complex step (reached 6.3e-14 |lam|)
    assert assert_eigenvalues_match(lam, c.A_eom) <= 1e-9
    # the independent model: its 24 x 24 Jacobian, the centroid split off (1.4e-13 |lam|)
    m, x = c.independent
    P = m.centroid_split()
    internal = (P @ m.jacobian(x) @ np.linalg.inv(P))[6:, 6:]
    assert assert_eigenvalues_match(lam, internal) <= 1e-9


def test_relative_matrices_are_eq54_of_the_rotated_system_and_zero_attitude_changes_nothing():
    c = random_case(SEEDS[0])
    rot = rotated_arrays(c.arrays, c.theta)
    pr = rotate_positions(c.theta, c.p)
    direct = eq54_matrices(rot, pr)
    for key, W in direct.items():
        assert np.abs(getattr(c.lin, key) - W).max() <= 1e-13 * max(np.abs(W).max(), 1.0)
    assert np.array_equal(c.lin.mass_inverse(), mass_inverse(rot, pr))
    s = gs.plate_antenna(length=120.0, width=80.0)
    a = SystemArrays.from_system(s)
    p, *_ = solve_positions(a, guess_of(s))
    for key, W in eq54_matrices(a, p).items():
        assert np.array_equal(eq54_relative(a, np.zeros(3), p)[key], W)
    T, R = relative_to_absolute(np.zeros(3))
    assert np.array_equal(T, np.eye(9)) and np.array_equal(R, np.eye(9))


# -- the principal-axis assignment and the degenerate case -----------------------------------
def _near_square(dI, I12):
    base = gs.plate_antenna()
    inertia = base.body.inertia_matrix.copy()
    inertia[0, 0] += dI
    inertia[0, 1] = inertia[1, 0] = I12
    inertia[2, 2] -= abs(dI) + 2 * abs(I12)  # keep the thin plate's triangle inequality
    return base.replace("body.inertia", inertia.tolist())


@pytest.mark.parametrize(("dI", "I12", "ranks"), [
    (1e3, 1e3, (2, 1, 0)), (-1e3, 2e3, (1, 2, 0)), (1e3, 3e4, (2, 1, 0)), (0.0, 1e3, None),
])
def test_large_yaw_follows_the_design_assignment(dI, I12, ranks):
    """Nearly equal moments with a product of inertia: tens of degrees of yaw.  The end
    masses sit on the nadir axis and add equally to I1 and I2, so tan(2 yaw) = -2 I12 /
    (I11 - I22) exactly; the solve takes the root of least rotation, i.e. the assignment
    continued from the design.  (Exactly 45 deg, I11 = I22: Newton from theta = 0 would meet
    an exactly singular yaw Jacobian; the principal start does not.)"""
    s = _near_square(dI, I12)
    eq = gs.equilibrium(s)
    psi = -0.5 * np.arctan2(2 * I12, dI)
    expected = (psi + np.pi / 4) % (np.pi / 2) - np.pi / 4
    if dI == 0.0:
        assert abs(abs(eq.attitude[2]) - np.pi / 4) <= 1e-13
    else:
        # the yaw is resolved to ~eps I / (I11 - I22) ~ 1e-11 (reached 1.7e-12)
        assert abs(eq.attitude[2] - expected) <= 1e-10
        assert eq.assignment == ranks
    assert np.abs(eq.attitude[:2]).max() <= 1e-14 and eq.pinned is None


def test_start_at_zero_reaches_the_same_equilibrium_on_moderate_tilts():
    for seed in SEEDS[:3]:
        c = random_case(seed)
        other = solve_relative_equilibrium(c.arrays, guess_of(c.system), start="zero")
        assert np.abs(other.attitude - c.theta).max() <= 1e-11  # reached 5.7e-15 rad
        assert tuple(other.assignment) == c.eq.assignment


def test_another_assignment_is_the_stable_one():
    """The 80 (along-track) x 120 m plate: its own assignment puts the larger moment about
    along-track (roll-yaw unstable); the report says a quarter-turn about nadir reaches the
    Lagrange assignment; solved with that assignment, the equilibrium is a 90 deg yaw and
    Eq. 54 about it is stable."""
    s = gs.plate_antenna(length=80.0, width=120.0)
    eq = gs.equilibrium(s)
    rep = eq.assignment_report()
    assert eq.assignment == (2, 1, 0) and not eq.tilted
    assert rep["region"] == "unstable-roll-yaw" and rep["other_is_stable"]
    assert "quarter-turn about nadir" in rep["message"] and rep["message"] in eq.describe()
    assert max(gs.linearize(s, eq).eigenvalues().real) > 0.5  # reached 0.61 w_c
    a = SystemArrays.from_system(s)
    alt = solve_relative_equilibrium(a, guess_of(s), assignment=LAGRANGE)
    assert alt.converged and alt.taut and tuple(alt.assignment) == LAGRANGE
    assert abs(abs(alt.attitude[2]) - np.pi / 2) <= 1e-14
    m = eq54_relative(a, alt.attitude, alt.p, alt.tensions)
    rot = rotated_arrays(a, alt.attitude)
    A = state_matrix(m["elastic"] + m["centrifugal"] + m["gravity"], m["gyric"] + m["damping"],
                     mass_inverse=mass_inverse(rot, rotate_positions(alt.attitude, alt.p)))
    assert np.linalg.eigvals(A).real.max() < 0  # reached -5.5e-6 w_c


def test_assignment_regions():
    assert assignment_stability([2.0, 3.0, 1.5]) == "lagrange"
    k1, k3 = -0.05, -0.1  # DeBra-Delp, I2 = 1
    I1 = (1 - k3) / (1 - k1 * k3)
    assert assignment_stability([I1, 1.0, 1 - k1 * I1]) == "debra-delp"
    assert assignment_stability([1.0, 3.0, 2.0]) == "unstable-pitch"
    assert assignment_stability([3.0, 2.0, 1.5]) == "unstable-roll-yaw"
    assert assignment_stability([3.0, 3.0, 1.5]) == "marginal"


@pytest.mark.parametrize("stiff", [False, True])
def test_square_plate_pins_yaw_and_reports_the_neutral_direction(stiff):
    s = gs.plate_antenna(altitude=500e3, EA=3e8) if stiff else gs.plate_antenna()
    eq = gs.equilibrium(s)
    assert eq.pinned == "yaw theta3" and np.array_equal(eq.attitude, np.zeros(3))
    # a turn of the whole deformed system about nadir, the end masses fixed in F_R (exact)
    assert np.abs(eq.neutral - np.eye(9)[2]).max() <= 1e-12
    assert "yaw theta3 is held at 0" in eq.describe()
    lin = gs.linearize(s, eq)
    assert np.abs(lin.stiffness[2]).max() <= 1e-12 * np.abs(lin.stiffness).max()


@pytest.mark.parametrize("make", [
    lambda: gs.plate_antenna(),
    lambda: gs.plate_antenna(length=120.0, width=80.0),
    lambda: asymmetric_system(),
    lambda: gs.plate_antenna(length=120.0, width=80.0, altitude=500e3, EA=1e5,
                             stiffness=None, damping=5.0),
])
def test_nadir_designs_keep_the_fast_solve_to_the_bit(make):
    s = make()
    a = SystemArrays.from_system(s)
    eq = gs.equilibrium(s)
    p0, *_ = solve_positions(a, guess_of(s))
    assert eq.method == "nadir" and not eq.tilted
    assert np.array_equal(eq.positions, p0)
    _, T0 = tether_forces(a, p0, tension_only=False)
    assert np.array_equal(eq.tensions, a.in_system_order(T0))
    lin = gs.linearize(s, eq)
    for key, W in eq54_matrices(a, p0).items():
        assert np.array_equal(getattr(lin, key), W)


# -- stiff tethers in LEO ---------------------------------------------------------------------
STIFF = {
    "plate EA=3e8": lambda: gs.plate_antenna(altitude=500e3, EA=3e8),
    "plate 120x80 k=3e6": lambda: gs.plate_antenna(altitude=500e3, length=120.0, width=80.0,
                                                   stiffness=3e6),
    "V bridle": lambda: v_bridle(),
    "random, tilted": lambda: random_design(3, altitude=500e3, stiffness_scale=300.0,
                                            tilt_deg=5.0, offset=4.0),
}


@functools.cache
def stiff_case(name, scale):
    s = STIFF[name]()
    a = SystemArrays.from_system(s)
    sol = solve_equilibrium(a, guess_of(s, scale))
    # the reference holds the angles the solve held (the square plate's yaw is free)
    pinned = (0, 1, 2) if sol.method == "nadir-resolved" else \
        ((int(sol.pinned),) if sol.pinned >= 0 else ())
    th_m, p_m, T_m, _ = mp_equilibrium(a, sol.attitude, sol.p + sol.p_lo, pinned=pinned)
    return s, a, sol, th_m, p_m, T_m


@pytest.mark.parametrize("scale", [0.0, 1.0])
@pytest.mark.parametrize("name", list(STIFF))
def test_stiff_tensions_against_40_digits(name, scale):
    """From the designed guess and from one ~1 m off (where the double solve stops on its
    step criterion with tensions 4e-5 .. 4e-4 off, or does not converge: the V bridle): the
    tensions to 1e-8 (the issue's bound; reached <= 6e-16), the attitude to 1e-13 rad."""
    s, a, sol, th_m, _, T_m = stiff_case(name, scale)
    strain = (sol.tensions / (a.k[0] * a.length[0] if a.k.size else 1.0)).max()
    assert 1e-11 < strain < 1e-9  # the case (reached 6e-11 .. 4e-10)
    assert sol.converged and sol.taut and sol.method in ("nadir-resolved", "tilted")
    assert np.max(np.abs(sol.tensions - T_m) / T_m) <= 1e-11
    assert np.abs(sol.attitude - th_m).max() <= 1e-13
    eq = gs.equilibrium(s)
    assert np.max(np.abs(a.in_system_order(T_m) - eq.tensions) / eq.tensions) <= TENSION_RTOL


@pytest.mark.parametrize("name", list(STIFF))
def test_stiff_attitude_eigenvalues_against_the_40_digit_equilibrium(name):
    """Eq. 54 as linearize builds it against Eq. 54 at the 40-digit equilibrium: the
    attitude eigenvalues (|lambda| < 10 w_c) within 1e-8 w_c (reached 0 for the nadir
    designs, whose rounded 40-digit positions and tensions are the solve's own, and 1.2e-10
    w_c for the tilted one: the double eigen-solve of an 18 x 18 whose tether modes are
    ~1e5 w_c)."""
    s, a, sol, th_m, p_m, T_m = stiff_case(name, 0.0)
    w = float(a.rate)

    def slow(theta, p, T):
        m = eq54_relative(a, theta, p, T)
        rot = rotated_arrays(a, theta)
        A = state_matrix(m["elastic"] + m["centrifugal"] + m["gravity"],
                         m["gyric"] + m["damping"],
                         mass_inverse=mass_inverse(rot, rotate_positions(theta, p)))
        lam = np.linalg.eigvals(A)
        return lam[np.abs(lam) < 10 * w]

    lam = gs.linearize(s).eigenvalues()
    mine, ref = lam[np.abs(lam) < 10 * w], slow(th_m, p_m, T_m)
    assert mine.size == ref.size >= 6
    got, want = matched(mine, ref)
    assert np.abs(got - want).max() <= 1e-8 * w
    if name == "V bridle":
        # the elastic block from 1 - l/s in double (eq54_matrices without the tensions) is
        # off by ~1e-6 in the geometric stiffness T/s, which alone holds the masses across
        # the bridle: reached 7.7e-6 w_c (docs/errata.md)
        plain = eq54_matrices(a, sol.p)
        A = state_matrix(plain["elastic"] + plain["centrifugal"] + plain["gravity"],
                         plain["gyric"] + plain["damping"], mass_inverse=mass_inverse(a, sol.p))
        bad = np.linalg.eigvals(A)
        got, want = matched(bad[np.abs(bad) < 10 * w], ref)
        assert np.abs(got - want).max() > 1e-7 * w


@pytest.mark.filterwarnings("ignore:The iteration is not making good progress")
def test_stiff_plate_against_the_independent_model_in_45_digits():
    """A fully independent reference: the independent model linearized and solved in 45
    digits (reached 1.4e-10 w_c)."""
    s = STIFF["plate EA=3e8"]()
    w = s.orbit.mean_motion
    lam = gs.linearize(s).eigenvalues()
    full = extended_precision_eigenvalues(s)
    got, want = matched(lam[np.abs(lam) < 10 * w], full[np.abs(full) < 10 * w])
    assert np.abs(got - want).max() <= 1e-8 * w


@pytest.mark.parametrize(("EA", "method"), [
    (1e5, "nadir"), (1e6, "nadir-resolved"), (3e7, "nadir-resolved"), (3e8, "nadir-resolved"),
])
def test_fast_path_threshold(EA, method):
    """The double solve is kept where it holds the tensions to 1e-8 by the worst-case bound
    of ``_tensions_resolved`` (a strain above ~2e-7), and replaced below: the LEO plate at
    EA = 1e5 (strain 5.5e-7) keeps it (reached 1.7e-10 off the 40-digit tensions); at 1e6,
    3e7, 3e8 (strains 5.5e-8, 1.8e-9, 1.8e-10) the double solve alone is 7.6e-10, 1.1e-8 and
    1.9e-7 off, the resolved solve 3e-16."""
    s = gs.plate_antenna(altitude=500e3, EA=EA)
    a = SystemArrays.from_system(s)
    sol = solve_equilibrium(a, guess_of(s))
    assert str(sol.method) == method
    _, _, T_m, _ = mp_equilibrium(a, np.zeros(3), sol.p + sol.p_lo, pinned=(0, 1, 2))
    err = np.max(np.abs(sol.tensions - T_m) / T_m)
    assert err <= (TENSION_RTOL if method == "nadir" else 1e-14)
    if EA == 3e8:  # what the double solve alone would give
        p, *_ = solve_positions(a, guess_of(s))
        _, T0 = tether_forces(a, p, tension_only=False)
        assert np.max(np.abs(T0 - T_m) / T_m) > TENSION_RTOL  # reached 1.9e-7


# -- the state-space model and the simulation about a tilted equilibrium --------------------
def test_state_space_A_and_B_match_complex_step_about_a_tilted_equilibrium():
    """A and B of x' = Phi^-1 f(Y0 + Phi x, u), u in F_R, by complex step of the nonlinear
    equations with inputs (as tests/test_statespace.py does for the aligned case); the
    outputs are the coordinates resolved in F_R: C x = the F_R components of dp and of the
    small rotation Pi(theta0) dtheta."""
    c = random_case(SEEDS[1])
    model = to_statespace(c.lin)
    assert model.state_frame == "F_R'"
    Phi = relative_state_map(c.theta, c.lin.orbit_rate)
    Phi_inv = np.linalg.inv(Phi)
    A = np.empty((18, 18))
    for j in range(18):
        A[:, j] = (Phi_inv @ c.eom(0.0, c.Y + 1j * H * Phi[:, j], np.zeros(9))).imag / H
    B = np.empty((18, 9))
    for j in range(9):
        du = np.zeros(9, dtype=complex)
        du[j] = 1j * H
        B[:, j] = (Phi_inv @ c.eom(0.0, c.Y.astype(complex), du)).imag / H

    def rel(X, X_ref):
        row = np.abs(X_ref).max(1, keepdims=True)
        col = np.abs(X_ref).max(0, keepdims=True)
        scale = np.minimum(np.where(row > 0, row, np.inf), col)
        return float(np.max(np.abs(X - X_ref) / scale))

    assert rel(model.A, A) <= 1e-12  # reached 6e-15 (4e-14 over the six designs)
    assert rel(model.B, B) <= 1e-12  # reached 7e-14 (9e-14 over the six designs)
    from gyricstab.core.kinematics import euler_rate_matrix

    dY = Phi  # the nonlinear state's change per unit of each state of the model
    want = np.vstack([euler_rate_matrix(c.theta) @ dY[9:12], dY[12:18]])  # F_R components
    assert np.abs(model.C - want).max() <= 1e-14


def test_simulation_stays_at_rest_at_a_tilted_equilibrium():
    c = random_case(SEEDS[0])
    res = gs.simulate(c.system, orbits=0.5, samples_per_orbit=20)
    assert res.success
    assert np.abs(res.euler[0] - c.theta).max() == 0.0
    d = res.perturbation()
    # reached: 1e-12 m, 3e-16 rad over half an orbit (the integrator's tolerance)
    assert np.abs(d[:, 3:9]).max() <= 1e-9 * np.abs(c.p).max()
    assert np.abs(d[:, 0:3]).max() <= 1e-10
    kick = gs.simulate(c.system, orbits=0.2, initial={"theta1": 1e-4}, samples_per_orbit=20)
    assert abs(kick.perturbation()[0, 0] - 1e-4) <= 1e-16


def test_analyze_reports_the_attitude_in_degrees(tmp_path, capsys):
    from gyricstab.cli import main
    from gyricstab.model.io import write_system

    path = tmp_path / "tilted.toml"
    write_system(random_design(SEEDS[0]), path)
    assert main(["analyze", str(path)]) == 0
    out = capsys.readouterr().out
    deg = ", ".join(format(float(x), ".6g") for x in random_case(SEEDS[0]).eq.attitude_deg)
    assert f"= ({deg}) deg" in out
    assert "F_R' (= F_O there)" in out
    assert main(["analyze", str(path), "--json"]) == 0
    import json

    doc = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(doc["equilibrium"]["attitude_deg"],
                               random_case(SEEDS[0]).eq.attitude_deg, rtol=1e-15)


def test_a_sweep_does_not_depend_on_its_chunks_where_the_continuation_runs():
    """A random asymmetric design (an independent review's, tests/data/conv_design.toml) over
    orbit rate x stiffness: members the relative solve's stiffness continuation takes over
    ran as many stages as the softest member of their batch needed, so whether one converged
    depended on the points it shared a chunk with (two points converged in a chunk of 36 and
    not alone, to an extreme equilibrium). Each member now runs its own stages: the frame is
    the same, bit for bit, for chunks of 36 and of 1."""
    from pathlib import Path

    system = gs.load_system(Path(__file__).parent / "data" / "conv_design.toml")
    axes = {"orbit.rate": [0.5, 0.8, 1.1, 1.4, 1.7, 2.0],
            "tethers.stiffness": [7545.58, 18953.6, 47609.4, 119589.0, 300395.0, 754558.0]}
    together = gs.sweep(system, axes, workers=1, progress=False)
    alone = gs.sweep(system, axes, workers=1, chunk_size=1, progress=False)
    pd.testing.assert_frame_equal(together, alone, check_exact=True)
    assert set(together["status"]) == {"ok", "error", "no_equilibrium"}


def test_single_tethers_at_the_mass_centre_reach_the_body_s_own_principal_axes():
    """An independent review's design (tests/data/cm_tethers.toml): each end mass on one
    tether attached at the body's mass centre, a body inertia with products. The tethers then
    exert no torque on the body, so at equilibrium the body's own principal axes lie on the
    orbital axes and the end masses on the local vertical, whatever the end masses weigh. The
    body has to turn 8-10 degrees while the end masses keep to the vertical, so in F_R they
    swing about 15 m sideways, and a straight Newton step stretches the 1e3 N/m tether by
    y^2 / 2s: the solve stalled (ConvergenceError) for end masses from 1e-3 kg up, before its
    arc stage (the end masses moving on arcs about their attachments)."""
    from pathlib import Path

    system = gs.load_system(Path(__file__).parent / "data" / "cm_tethers.toml")
    a = SystemArrays.from_system(system)
    sol = solve_equilibrium(a, guess_of(system, 0.0))
    assert sol.converged and sol.taut and sol.method == "tilted"
    th_m, p_m, T_m, _ = mp_equilibrium(a, sol.attitude, sol.p + sol.p_lo)
    assert np.abs(sol.attitude - th_m).max() <= 1e-13
    assert np.abs(sol.p + sol.p_lo - p_m).max() <= 1e-13 * np.abs(p_m).max()
    assert np.max(np.abs(sol.tensions - T_m) / T_m) <= 1e-11
    # the closed form: the body's inertia diagonal in F_O, the end masses on the vertical
    C = dcm_123(sol.attitude)  # columns: the orbital axes in F_R
    body_O = C.T @ a.body_inertia @ C
    assert np.abs(body_O - np.diag(np.diag(body_O))).max() <= 1e-12 * np.trace(body_O)
    p_O = (sol.p + sol.p_lo) @ C
    assert np.abs(p_O[:, 0:2]).max() <= 1e-12 * np.abs(p_O[:, 2]).max()
    lam = np.linalg.eigvalsh(a.body_inertia)
    assert np.allclose(np.sort(np.diag(body_O)), lam, rtol=1e-13, atol=0)
    # and the batched solve of a sweep over one end mass's weight finds the same attitude
    axes = {"masses.P1.mass": [1e-3, 1.0, 10.0, 1e3, 1e4]}
    rows = gs.sweep(system, axes, workers=1, progress=False)
    assert (rows["status"] == "ok").all()
    # member by member: the same bits one point a chunk
    pd.testing.assert_frame_equal(rows, gs.sweep(system, axes, workers=1, chunk_size=1,
                                                 progress=False), check_exact=True)
    att = rows[["attitude_roll_deg", "attitude_pitch_deg", "attitude_yaw_deg"]].to_numpy()
    assert np.abs(att - np.degrees(sol.attitude)).max() <= 1e-10
