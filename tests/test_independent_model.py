"""The package against an independent model (tests/independent_model.py).

The independent model is Newtonian, 24 states in the Hill frame (the system centroid's own
Clohessy-Wiltshire motion included), attitude as a rotation vector with the inertial angular
velocity; it was derived without reading the package's dynamics, linearization or equilibrium
code.  Compared here: the equilibrium (end-mass positions, tensions), the 18 eigenvalues of
the linearized motion, and (if :mod:`gyricstab.analysis.simulate` exists) nonlinear motion.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from independent_model import (
    OMEGA,
    V1,
    V2,
    VB,
    IndependentModel,
    coordinates_from_state,
    extended_precision_eigenvalues,
    state_from_coordinates,
)
from scipy.integrate import solve_ivp
from scipy.optimize import linear_sum_assignment
from systems import asymmetric_system

import gyricstab as gs

SYSTEMS = {
    "square": lambda: gs.plate_antenna(),
    "plate-120x80": lambda: gs.plate_antenna(length=120.0, width=80.0),
    "leo-120x80": lambda: gs.plate_antenna(length=120.0, width=80.0, altitude=500e3, EA=1e5,
                                           stiffness=None, damping=5.0),
    "asymmetric": asymmetric_system,
}
EPS = np.finfo(float).eps
LEO = {
    "leo-120x80": SYSTEMS["leo-120x80"],
    "leo-square": lambda: gs.plate_antenna(altitude=500e3, EA=1e5, stiffness=None, damping=5.0),
}


class Case:
    """Everything computed once per system: both models' equilibria and spectra."""

    def __init__(self, system):
        self.system = system
        self.model = IndependentModel(system)
        self.p1, self.p2, self.tensions, self.residual = self.model.equilibrium()
        self.x0 = self.model.nominal_state(self.p1, self.p2)
        self.jac = self.model.jacobian(self.x0)
        P = self.model.centroid_split()
        self.jac_split = P @ self.jac @ np.linalg.inv(P)  # (centroid, internal) coordinates
        self.eq = gs.equilibrium(system)
        self.package_eigenvalues = gs.linearize(system).eigenvalues()
        self.rho = np.abs(self.package_eigenvalues).max()


@functools.cache
def case(name: str) -> Case:
    return Case(SYSTEMS[name]())


def matched(a, b):
    """a and b (same length) paired one to one, minimizing the total distance."""
    rows, cols = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    return a[rows], b[cols]


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_equilibrium_positions_and_tensions(name):
    c = case(name)
    # reached: <= 6e-14 m (asymmetric), 0 or 1e-19 m for the plates
    np.testing.assert_allclose(c.p1, c.eq.p1, rtol=0, atol=1e-9)
    np.testing.assert_allclose(c.p2, c.eq.p2, rtol=0, atol=1e-9)
    # reached: <= 2.3e-14 relative
    scale = np.abs(c.tensions).max()
    assert np.abs(c.tensions - np.asarray(c.eq.tensions)).max() <= 1e-9 * scale
    assert np.all(c.tensions > 0)


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_equilibrium_is_one_of_the_full_model(name):
    """Only the end masses' force balance was solved; the body's force and torque balance
    (and the attitude kinematics) must then hold too: the package's systems are built with a
    system inertia that is diagonal at equilibrium."""
    c = case(name)
    m = c.model
    size = np.abs(np.concatenate([c.p1, c.p2])).max()
    # a tension is k (s - l): its rounding error is ~eps k l, whatever the tension
    force_scale = max(k * l for *_, l, k, _ in m.tethers)
    assert np.abs(c.residual[VB]).max() * m.m_body <= 1e-12 * force_scale
    torque = m.inertia @ c.residual[OMEGA]
    assert np.abs(torque).max() <= 1e-12 * force_scale * size
    for i, v in ((0, V1), (1, V2)):
        assert np.abs(c.residual[v]).max() * m.m[i] <= 1e-12 * force_scale
    kinematic = np.concatenate([c.residual[:3], c.residual[6:9], c.residual[12:15],
                                c.residual[18:21]])
    assert np.abs(kinematic).max() == 0.0


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_centroid_motion_decouples_and_is_clohessy_wiltshire(name):
    c = case(name)
    J = c.jac_split
    scale = np.abs(J).max()
    # reached: <= 2e-17 of the largest entry
    assert np.abs(J[:6, 6:]).max() <= 1e-12 * scale
    assert np.abs(J[6:, :6]).max() <= 1e-12 * scale
    w = c.model.w
    cw = np.linalg.eigvals(J[:6, :6])
    expected = np.array([0, 0, 1j * w, 1j * w, -1j * w, -1j * w])
    got, want = matched(cw, expected)
    drift = want == 0
    assert np.abs(got - want)[~drift].max() <= 1e-12 * c.rho
    # the along-track drift is a Jordan block: rounding of ~eps rho^2 in an entry splits its
    # double zero by ~sqrt(eps) rho (reached: 2.4e-10 .. 3e-9 rho)
    assert np.abs(got[drift]).max() <= np.sqrt(EPS) * c.rho


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_internal_eigenvalues_match_package(name):
    """The 18 internal eigenvalues of the independent model against lin.eigenvalues()."""
    c = case(name)
    mine = np.linalg.eigvals(c.jac_split[6:, 6:])
    assert mine.size == c.package_eigenvalues.size == 18
    got, want = matched(mine, c.package_eigenvalues)
    err = np.abs(got - want)
    # the square plate's free yaw: a double zero (a Jordan block, resolved to ~sqrt(eps) rho
    # like the centroid's drift); the others have none
    zero = np.abs(want) < 1e-6 * c.rho
    assert zero.sum() == (2 if name == "square" else 0)
    assert np.all(err[zero] <= np.sqrt(EPS) * c.rho)
    # reached (relative to the spectral radius): square 2.7e-15 (its yaw zeros 1e-9),
    # 120x80 3.2e-15, LEO 120x80 5.5e-14 (the slow attitude modes: double-precision
    # conditioning of this model's 24-state form; the package is closer to the 45-digit
    # reference), asymmetric 1.3e-15
    assert err[~zero].max() <= 1e-12 * c.rho
    # and each to 1e-9 of itself (reached: <= 8.8e-11, the LEO attitude modes)
    assert np.all(err[~zero] <= 1e-9 * np.abs(want[~zero]))


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_full_spectrum_minus_centroid_matches_package(name):
    """The brief's form: all 24 eigenvalues, the centroid's 0, 0, +-iw, +-iw taken out."""
    c = case(name)
    w = c.model.w
    full = np.linalg.eigvals(c.jac)
    centroid = np.array([0, 0, 1j * w, 1j * w, -1j * w, -1j * w])
    rows, _ = linear_sum_assignment(np.abs(full[:, None] - centroid[None, :]))
    rest = np.delete(full, rows)
    got, want = matched(rest, c.package_eigenvalues)
    # reached: square 4.5e-9, 120x80 2.9e-9, LEO 1.7e-9, asymmetric 1.2e-8 -- all from the
    # two Jordan-block double zeros (centroid drift; free yaw), which eig resolves only to
    # ~sqrt(eps); the test above removes the centroid exactly and reaches ~1e-15
    assert np.abs(got - want).max() <= 1e-7 * c.rho


@pytest.mark.parametrize("name", list(LEO))
def test_extended_precision_reference(name):
    """The package's LEO spectrum against this model solved in 45 digits: the attitude
    modes' real parts (damping ratios ~1e-12) are resolved, not rounding noise."""
    pytest.importorskip("mpmath")
    system = LEO[name]()
    ref = extended_precision_eigenvalues(system)
    pkg = gs.linearize(system).eigenvalues()
    rho = np.abs(ref).max()
    got, want = matched(pkg, ref)
    # reached: 3.4e-15 (both)
    assert np.abs(got - want).max() <= 1e-13 * rho
    slow = (np.abs(want) < 1e-2 * rho) & (np.abs(want) > 1e-9 * rho)
    assert slow.sum() >= 4
    # reached: |d Re| / |Re| <= 4.1 % (120 x 80) and 1.0 % (square), Re ~ 1e-15 .. 2e-14 at
    # |lambda| ~ 1e-3, with the eigenvalues of the decoupled blocks; 0.8 % and 4.0 % from the
    # whole 18 x 18 matrix: at this level the rounding of any equivalent computation moves
    # them by a few per cent (docs/performance.md)
    assert np.all(np.abs(got.real - want.real)[slow] <= 0.05 * np.abs(want.real)[slow])
    assert np.all(want.real[slow] < 0)


COORDS = ["theta1", "theta2", "theta3", "p1_x", "p1_y", "p1_z", "p2_x", "p2_y", "p2_z"]
PERTURBATION = {"theta1": 0.02, "theta2": -0.01, "theta3": 0.015, "p1_x": 0.3, "p2_y": -0.2,
                "theta3_dot": 2e-3, "p1_z_dot": 0.01}


@pytest.mark.parametrize(("name", "initial"), [
    ("plate-120x80", {"theta1": 1e-3}),
    ("plate-120x80", PERTURBATION),
    ("asymmetric", PERTURBATION),
])
def test_nonlinear_motion_matches_simulator(name, initial):
    simulate = pytest.importorskip("gyricstab.analysis.simulate").simulate
    c = case(name)
    res = simulate(c.system, orbits=2.0, initial=initial, samples_per_orbit=40, rtol=1e-11)
    assert res.slack_intervals == {}
    df = res.to_pandas()
    q = df[COORDS].to_numpy()
    qdot = df[[k + "_dot" for k in COORDS]].to_numpy()
    # the package's starting point is the equilibrium plus the perturbation
    start = np.concatenate([np.zeros(3), c.p1, c.p2])
    for k, v in initial.items():
        rate = k.endswith("_dot")
        i = COORDS.index(k.removesuffix("_dot"))
        expected = v if rate else start[i] + v
        assert (qdot if rate else q)[0, i] == pytest.approx(expected, rel=1e-12, abs=1e-12)
    # integrate the independent model from the same coordinates
    m = c.model
    x0 = state_from_coordinates(m, q[0], qdot[0])
    t = df["time_s"].to_numpy()
    sol = solve_ivp(m.rhs, (t[0], t[-1]), x0, method="DOP853", rtol=1e-12, atol=1e-12,
                    t_eval=t)
    assert sol.success
    mine = [coordinates_from_state(m, x) for x in sol.y.T]
    q_m = np.array([a for a, _, _ in mine])
    qdot_m = np.array([b for _, b, _ in mine])
    centroid = np.array([g for _, _, g in mine])
    assert np.abs(centroid).max() <= 1e-9  # the centroid stays at the reference point
    amp_angle = np.abs(q[:, :3]).max()
    amp_pos = np.abs(q[:, 3:] - start[3:]).max()
    err_angle = np.abs(q_m[:, :3] - q[:, :3]).max()
    err_pos = np.abs(q_m[:, 3:] - q[:, 3:]).max()
    err_rate = np.abs(qdot_m[:, :3] - qdot[:, :3]).max()
    # reached (2 orbits): angles 3e-11 .. 2.5e-9 of their amplitude (<= 3.6e-12 rad),
    # positions <= 6.2e-10 m, Euler rates <= 3.7e-9 of their amplitude
    assert err_angle <= 1e-6 * amp_angle
    assert err_pos <= 1e-6 * max(amp_pos, 1e-3)
    assert err_rate <= 1e-6 * np.abs(qdot[:, :3]).max()


def test_simultaneous_slack_keeps_mirror_symmetry():
    """A kick with no y components: the motion must stay symmetric under y -> -y, so the
    mirror-image tethers go slack and taut together, and match the independent model."""
    simulate = pytest.importorskip("gyricstab.analysis.simulate").simulate
    c = case("plate-120x80")
    res = simulate(c.system, orbits=0.05, initial={"p1_x_dot": 30.0, "p2_z_dot": 70.0},
                   samples_per_orbit=4000, rtol=1e-11)
    df = res.to_pandas()
    q = df[COORDS].to_numpy()
    qdot = df[[k + "_dot" for k in COORDS]].to_numpy()
    assert set(res.slack_intervals) == {f"body-P2#{i}" for i in range(4)}
    # y -> -y: theta1, theta3, p1_y, p2_y stay zero
    assert np.abs(q[:, [0, 2, 4, 7]]).max() <= 1e-9
    m = c.model
    t = df["time_s"].to_numpy()
    sol = solve_ivp(m.rhs, (t[0], t[-1]), state_from_coordinates(m, q[0], qdot[0]),
                    method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t)
    q_m = np.array([coordinates_from_state(m, x)[0] for x in sol.y.T])
    # (an unsymmetric slack kick, {"p1_z_dot": -60, "theta1": 0.01}, with the TypeError
    # patched, matches to 1.7e-12 rad and 5e-10 m)
    assert np.abs(q_m[:, :3] - q[:, :3]).max() <= 1e-6 * np.abs(q[:, :3]).max()
    assert np.abs(q_m[:, 3:] - q[:, 3:]).max() <= 1e-6
