"""Tests of gyricstab.theory.stability: inertia, pervasive damping, theorems, modes, report."""

import json
import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import gyricstab as gs
from gyricstab.theory.classify import classify_batch
from gyricstab.theory.gyric import GyricSystem
from gyricstab.theory.modes import coordinate_label
from gyricstab.theory.spectral import eigenvalue_resolution, spectral_verdict
from gyricstab.theory.stability import StabilityWarning, assess, inertia, is_positive_definite
from gyricstab.theory.theorems import theorem_verdict

J = np.array([[0.0, 1.0], [-1.0, 0.0]])
EPS = np.finfo(float).eps
SYSTEMS = Path(__file__).resolve().parents[1] / "sweeps" / "systems"


def run(M, G, D, K, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error", StabilityWarning)
        return assess(GyricSystem(M, G, D, K, **kw))


# ---------------------------------------------------------------- kernels
def test_inertia_tolerance_is_scale_aware():
    n = 3
    for scale in (1e-8, 1.0, 1e8):
        tol = 100 * n * EPS * scale
        S = scale * np.diag([1.0, 0.0, -1.0])
        assert inertia(S).tolist() == [1, 1, 1]
        assert inertia(S + np.diag([0, 0.5 * tol, 0])).tolist() == [1, 1, 1]
        assert inertia(S + np.diag([0, 2.0 * tol, 0])).tolist() == [2, 0, 1]
        assert inertia(S - np.diag([0, 2.0 * tol, 0])).tolist() == [1, 0, 2]


def test_inertia_is_congruence_invariant_on_a_stack():
    rng = np.random.default_rng(0)
    S = np.diag([3.0, -2.0, 0.0, 5.0])
    T = rng.normal(size=(50, 4, 4))
    stack = T @ S @ np.swapaxes(T, -1, -2)
    out = inertia(stack)
    assert out.shape == (50, 3)
    assert np.all(out == [2, 1, 1])


def test_cholesky_positive_definite():
    assert is_positive_definite(np.array([[2.0, 1.0], [1.0, 2.0]]))
    assert not is_positive_definite(np.array([[1.0, 2.0], [2.0, 1.0]]))
    assert not is_positive_definite(np.diag([1.0, 1e-20]))
    out = is_positive_definite(np.stack([np.eye(3), np.diag([1, -1, 1.0]), 2 * np.eye(3)]))
    assert out.tolist() == [True, False, True]


def test_resolution_grows_for_a_near_jordan_block():
    _, _, res = eigenvalue_resolution(np.array([[0.0, 1.0], [1e-20, 0.0]]))
    assert np.all(res > 1e-9)  # kappa ~ 1/sqrt(eps) or worse
    _w, _, res = eigenvalue_resolution(np.diag([1.0, 2.0]))
    assert np.all(res <= 10 * EPS * np.sqrt(5) * 1.0001)


def test_theorem_table():
    t, v = theorem_verdict([0, 0, 1, 2, 2, 2, 0, 1, 2], [0, 0, 0, 0, 0, 0, 1, 0, 1],
                           [False, True, False, False, False, False, True, True, False],
                           [False, True, False, True, False, False, True, False, False],
                           [True, False, False, False, True, False, False, True, True])
    assert t.tolist() == ["kelvin_tait_chetaev", "lagrange_dirichlet",
                          "thomson_tait_chetaev_odd_index", "gyroscopic_stabilization",
                          "thomson_tait_chetaev_pervasive", "eigenvalues", "lagrange_dirichlet",
                          "chetaev_no_gyric", "eigenvalues"]
    assert v.tolist() == ["asymptotically_stable", "stable", "unstable", "", "unstable", "",
                          "drift", "unstable", ""]


def test_spectral_verdict_stack():
    re = np.array([[-1.0, -1e-3], [-1.0, 1e-3], [-1.0, 1e-18]])
    assert spectral_verdict(re, 1e-15).tolist() == ["asymptotically_stable", "unstable",
                                                     "marginal"]


def test_classify_batch_damping_ratio_and_pervasiveness_of_uncoupled_oscillators():
    """Uncoupled unit-mass oscillators q'' + d q' + k q = 0: eigenvalues -d/2 +- i sqrt(k -
    d^2/4), |lambda| = sqrt(k), so zeta = d / (2 sqrt(k)) for each; the smallest is the
    point's min_damping_ratio, the largest -d/2 its max_real.  K > 0 with every mode damped:
    asymptotically stable, damping pervasive."""
    k = np.array([[1.0, 4.0], [9.0, 1.0], [2.0, 3.0]])
    d = np.array([[0.2, 0.1], [0.6, 0.6], [0.5, 0.05]])
    Km = np.stack([np.diag(x) for x in k])
    Dm = np.stack([np.diag(x) for x in d])
    out = classify_batch(Km, np.zeros_like(Km), Dm)
    assert out["decided"].tolist() == [True] * 3
    assert out["verdict"].tolist() == ["asymptotically_stable"] * 3
    assert out["theorem"].tolist() == ["kelvin_tait_chetaev"] * 3
    assert out["pervasive"].tolist() == [True] * 3
    zeta = d / (2.0 * np.sqrt(k))  # (0.1, 0.025), (0.1, 0.3), (0.177, 0.0144)
    np.testing.assert_allclose(out["min_damping_ratio"], zeta.min(-1), rtol=1e-12)
    np.testing.assert_allclose(out["max_real"], (-d / 2).max(-1), rtol=1e-12)


def test_coordinate_labels():
    names = ["theta1", "theta2", "theta3", "p1_x", "p1_y", "p1_z", "p2_x", "p2_y", "p2_z", "x"]
    assert [coordinate_label(c) for c in names] == [
        "roll", "pitch", "yaw", "P1 along-track", "P1 cross-track", "P1 axial",
        "P2 along-track", "P2 cross-track", "P2 axial", "x"]


# ---------------------------------------------------------------- textbook cases
def test_positive_stiffness_pervasive_damping():
    K = np.array([[3.0, -1.0], [-1.0, 2.0]])
    r = run(np.eye(2), 0.7 * J, np.diag([0.2, 0.0]), K)
    assert (r.verdict, r.theorem, r.damping_pervasive, r.consistent) == (
        "asymptotically_stable", "kelvin_tait_chetaev", True, True)
    assert r.inertia == {"mass": (2, 0, 0), "stiffness": (2, 0, 0), "damping": (1, 1, 0)}
    assert r.max_real < 0 and r.strongly_stable is True
    assert all(m.krein == 1 for m in r.modes)


def test_positive_stiffness_no_damping_is_stable_not_asymptotic():
    r = run(np.eye(2), np.zeros((2, 2)), np.zeros((2, 2)), np.diag([1.0, 4.0]))
    assert (r.verdict, r.theorem) == ("stable", "lagrange_dirichlet")
    assert [round(m.frequency, 12) for m in r.modes] == [1.0, 2.0]
    assert r.max_real == 0.0 and not r.damping_pervasive


def test_positive_stiffness_non_pervasive_damping():
    # D acts on q1 only, and G = 0: the q2 mode keeps D u = 0
    r = run(np.eye(2), np.zeros((2, 2)), np.diag([0.3, 0.0]), np.diag([1.0, 4.0]))
    assert (r.verdict, r.theorem, r.damping_pervasive) == ("stable", "kelvin_tait_chetaev",
                                                           False)
    undamped = [m for m in r.modes if m.on_axis]
    assert len(undamped) == 1 and abs(undamped[0].frequency - 2.0) < 1e-12
    assert undamped[0].growth_rate == 0.0 and not undamped[0].defective


def test_non_pervasive_on_a_repeated_eigenvalue():
    # K = I: the eigenspace of i is 2-D; D = diag(d, 0) vanishes on e2 inside it
    r = run(np.eye(2), np.zeros((2, 2)), np.diag([1e-3, 0.0]), np.eye(2))
    assert not r.damping_pervasive and r.verdict == "stable"
    # with a coupling D the restriction to the eigenspace is regular
    D = np.array([[1.0, 0.5], [0.5, 1.0]]) * 1e-3
    r = run(np.eye(2), np.zeros((2, 2)), D, np.eye(2))
    assert r.damping_pervasive and r.verdict == "asymptotically_stable"
    rates = sorted(m.growth_rate for m in r.modes)
    np.testing.assert_allclose(rates, [-0.75e-3, -0.25e-3], rtol=1e-3)


def _gyro(g, c1=1.0, c2=2.0, D=None):
    return run(np.eye(2), g * J, np.zeros((2, 2)) if D is None else D, np.diag([-c1, -c2]))


def test_gyroscopic_stabilization_boundary():
    gstar = 1.0 + math.sqrt(2.0)
    above = _gyro(1.001 * gstar)
    assert (above.verdict, above.theorem, above.consistent) == (
        "stable", "gyroscopic_stabilization", True)
    assert np.max(np.abs(above.eigenvalues.real)) < 1e-12
    assert sorted(m.krein for m in above.modes) == [-1, 1]  # mixed signatures
    below = _gyro(0.999 * gstar)
    assert (below.verdict, below.theorem) == ("unstable", "gyroscopic_stabilization")
    assert below.n_unstable == 2 and below.strongly_stable is None
    # far above the boundary the frequencies are the roots of s^4 + (g^2 - 3) s^2 + 2
    g = 5.0
    r = _gyro(g)
    b = g * g - 3.0
    w2 = np.array([(b - math.sqrt(b * b - 8)) / 2, (b + math.sqrt(b * b - 8)) / 2])
    np.testing.assert_allclose([m.frequency for m in r.modes], np.sqrt(w2), rtol=1e-12)


@pytest.mark.parametrize("d", [1e-2, 1e-6])
def test_gyroscopic_stabilization_destroyed_by_damping(d):
    r = _gyro(5.0, D=d * np.eye(2))
    assert (r.verdict, r.theorem, r.consistent) == (
        "unstable", "thomson_tait_chetaev_pervasive", True)
    assert r.n_unstable == 2
    assert np.sum(r.eigenvalues.real > 0) == 2
    # the negative-energy (slow) mode is the one destabilized
    slow = min(r.modes, key=lambda m: m.frequency)
    assert slow.krein == -1 and slow.growth_rate > 0


def test_weak_damping_gyroscopic_below_resolution():
    # D so weak that the dense real parts are noise: the perturbation values decide
    r = _gyro(5.0e4, c1=1e8, c2=2e8, D=1e-9 * np.eye(2))
    slow = min(r.modes, key=lambda m: m.frequency)
    assert r.verdict == "unstable" and r.consistent
    assert slow.growth_source == "perturbation" and slow.growth_rate > 0


def test_odd_index_unstable():
    rng = np.random.default_rng(3)
    G = rng.normal(size=(3, 3))
    r = run(np.eye(3), G - G.T, np.diag([1.0, 0.0, 0.5]), np.diag([-1.0, 2.0, 3.0]))
    assert (r.verdict, r.theorem, r.consistent) == (
        "unstable", "thomson_tait_chetaev_odd_index", True)
    assert r.n_unstable % 2 == 1


def test_singular_stiffness_free_direction_drifts():
    # q1 has no stiffness and no damping: double zero eigenvalue, one eigenvector
    r = run(np.eye(2), np.zeros((2, 2)), np.diag([0.0, 0.4]), np.diag([0.0, 1.0]),
            coordinates=["theta3", "theta2"])
    assert (r.verdict, r.theorem) == ("drift", "eigenvalues")
    drift = [m for m in r.modes if m.defective]
    assert drift and all(m.label == "yaw" for m in drift)
    assert r.inertia["stiffness"] == (1, 1, 0)


def test_singular_stiffness_damped_free_direction_is_stable():
    r = run(np.eye(2), np.zeros((2, 2)), np.diag([0.5, 0.4]), np.diag([0.0, 1.0]))
    assert (r.verdict, r.theorem, r.consistent) == ("stable", "eigenvalues", True)
    zero = [m for m in r.modes if m.natural_frequency == 0.0]
    assert len(zero) == 1 and not zero[0].defective
    # the other root of the free direction: -d = -0.5
    assert any(abs(m.growth_rate + 0.5) < 1e-12 for m in r.modes)


def test_singular_stiffness_undamped_lagrange_dirichlet_drift():
    r = run(np.eye(2), np.zeros((2, 2)), np.zeros((2, 2)), np.diag([0.0, 1.0]))
    assert (r.verdict, r.theorem, r.consistent) == ("drift", "lagrange_dirichlet", True)


def test_free_directions_coupled_by_gyric_are_stable():
    # K = 0, G = g J: q'' + g J q' = 0 -> eigenvalues 0, 0 (semisimple), +-i g
    r = run(np.eye(2), 3.0 * J, np.zeros((2, 2)), np.zeros((2, 2)))
    assert r.verdict == "stable"
    assert any(abs(m.frequency - 3.0) < 1e-12 for m in r.modes)


def test_weak_damping_perturbation_exact_diagonal():
    # stiff and soft oscillators: ||A|| ~ 1e8 so the dense real parts resolve only ~1e-6
    m = np.array([2.0, 5.0, 1.0])
    k = np.array([2e8, 5e-2, 3.0])
    d = np.array([4e-3, 2e-14, 6e-12])
    r = run(np.diag(m), np.zeros((3, 3)), np.diag(d), np.diag(k))
    assert r.verdict == "asymptotically_stable" and r.damping_pervasive
    for mode, mi, ki, di in zip(r.modes, m[[1, 2, 0]], k[[1, 2, 0]], d[[1, 2, 0]],
                                strict=True):
        assert abs(mode.frequency - math.sqrt(ki / mi)) < 1e-9 * math.sqrt(ki / mi)
        np.testing.assert_allclose(mode.growth_rate, -di / (2 * mi), rtol=1e-8)
        assert mode.growth_rate < 0
    soft = r.modes[0]
    assert soft.growth_source == "perturbation"
    assert soft.resolution > 1e3 * abs(soft.growth_rate)  # dense could not resolve it
    np.testing.assert_allclose(soft.damping_ratio, d[1] / (2 * math.sqrt(k[1] * m[1])),
                               rtol=1e-8)
    np.testing.assert_allclose(r.max_real, -2e-14 / 10.0, rtol=1e-8)
    assert r.modes[0].frequency == pytest.approx(0.1, rel=1e-12)


def test_weak_damping_through_coupling_is_pervasive():
    # antenna-like: a soft mode damped only through its coupling to a stiff damped one
    c = 1e-2
    K = np.array([[1e4, c], [c, 1e-6]])
    D = np.diag([0.1, 0.0])
    r = run(np.eye(2), np.zeros((2, 2)), D, K, coordinates=["p1_z", "theta3"])
    assert r.damping_pervasive and r.pervasive_margin > 1e3
    assert (r.verdict, r.theorem, r.consistent) == (
        "asymptotically_stable", "kelvin_tait_chetaev", True)
    soft = r.modes[0]
    assert soft.label == "yaw" and soft.growth_source == "perturbation"

    # reference: Newton on the scalar characteristic function (well conditioned here)
    def f(s):
        return (s * s + 0.1 * s + 1e4) * (s * s + 1e-6) - c * c

    def fp(s):
        return (2 * s + 0.1) * (s * s + 1e-6) + (s * s + 0.1 * s + 1e4) * 2 * s

    s = complex(0.0, soft.frequency)
    for _ in range(30):
        s -= f(s) / fp(s)
    assert s.real < 0
    np.testing.assert_allclose(soft.growth_rate, s.real, rtol=1e-6)
    np.testing.assert_allclose(soft.frequency, s.imag, rtol=1e-12)


def test_modal_damping_rotated_exact():
    rng = np.random.default_rng(7)
    Q, _ = np.linalg.qr(rng.normal(size=(4, 4)))
    k = np.array([1e8, 1.0, 4.0, 2.5e-5])
    d = np.array([1.0, 2e-12, 0.0, 4e-13])
    K = Q @ np.diag(k) @ Q.T
    D = Q @ np.diag(d) @ Q.T
    r = assess(GyricSystem(np.eye(4), np.zeros((4, 4)), D, K))
    # mode 3 (k = 4) has no damping: non-pervasive, stays on the axis
    assert not r.damping_pervasive and r.verdict == "stable" and r.consistent
    exact = {math.sqrt(ki): -di / 2 for ki, di in zip(k, d, strict=True)}
    for m in r.modes:
        w = min(exact, key=lambda x: abs(x - m.frequency))
        if exact[w] == 0.0:
            assert m.growth_rate == 0.0 and m.on_axis
        else:
            # D carries the rounding of its assembly: eps * ||D|| absolute
            np.testing.assert_allclose(m.growth_rate, exact[w], rtol=1e-6, atol=10 * EPS)


# ---------------------------------------------------------------- rigid gravity-gradient body
def rigid_gg(I1, I2, I3, wc, d=0.0):
    """Linearized roll/pitch/yaw of a rigid body on a circular orbit (axis 1 along-track,
    2 orbit-normal, 3 nadir): I1 phi'' + 4 wc^2 (I2 - I3) phi + wc (I2 - I1 - I3) psi' = 0,
    I2 theta'' + 3 wc^2 (I1 - I3) theta = 0, I3 psi'' + wc^2 (I2 - I1) psi
    - wc (I2 - I1 - I3) phi' = 0."""
    M = np.diag([I1, I2, I3])
    a = wc * (I2 - I1 - I3)
    G = np.zeros((3, 3))
    G[0, 2], G[2, 0] = a, -a
    K = np.diag([4 * wc**2 * (I2 - I3), 3 * wc**2 * (I1 - I3), wc**2 * (I2 - I1)])
    D = d * np.diag([I1, I2, I3])
    return M, G, D, K


class _Rigid:
    def __init__(self, I, wc, d=0.0):
        self.orbit_rate = wc
        self.system_inertia = np.diag(I)
        self._g = GyricSystem(*rigid_gg(*I, wc, d), coordinates=["theta1", "theta2", "theta3"])

    def to_gyric(self):
        return self._g


WC = 1.1e-3


def _rigid_frequencies(I1, I2, I3, wc):
    """Attitude frequencies of a rigid body in the gravity gradient (Hughes, ch. 9): pitch
    wc sqrt(3 (I1 - I3) / I2); roll and yaw wc sqrt(x), x the roots of
    x^2 - (1 + 3 k1 + k1 k3) x + 4 k1 k3 = 0 (the characteristic polynomial
    s^4 + s^2 wc^2 (1 + 3 k1 + k1 k3) + 4 k1 k3 wc^4 at s^2 = -x wc^2)."""
    k1, k3 = (I2 - I3) / I1, (I2 - I1) / I3
    b = 1.0 + 3.0 * k1 + k1 * k3
    disc = math.sqrt(b * b - 16.0 * k1 * k3)
    x = np.array([(b - disc) / 2.0, (b + disc) / 2.0])
    return np.sort(np.r_[wc * math.sqrt(3.0 * (I1 - I3) / I2), wc * np.sqrt(x)])


@pytest.mark.parametrize(("system", "theorem"), [
    # Lagrange region (k1 > k3 > 0), stiff tethers
    (gs.plate_antenna(length=120.0, width=80.0, stiffness=1e8), "kelvin_tait_chetaev"),
    # DeBra-Delp region (k1, k3 < 0, roll/yaw gyroscopically stabilized): 2 kg end masses,
    # body inertia (2, 1, 1.05) x 1e6 kg m^2
    (gs.load_system(SYSTEMS / "light-masses.toml").replace(
        "body.inertia", [[2e6, 0, 0], [0, 1e6, 0], [0, 0, 1.05e6]]).replace(
        "tethers.stiffness", 1e6), "thomson_tait_chetaev_pervasive"),
])
def test_stiff_tethers_give_the_rigid_body_attitude_frequencies(system, theorem):
    """With tethers much stiffer than the orbit rate the antenna moves as one rigid body of
    the system's inertia: the attitude frequencies of the undamped linear model (Eq. 54)
    are the rigid body's, to O((w_att / w_tether)^2) (measured 1e-6 .. 1e-7), and the
    rigid-body model rigid_gg that the tests below use gives them too."""
    lin = gs.linearize(system)
    wc = lin.orbit_rate
    I1, I2, I3 = np.diag(lin.system_inertia)
    expect = _rigid_frequencies(I1, I2, I3, wc)
    lam = lin.to_gyric().undamped().eigenvalues()
    freqs = np.sort(lam.imag[lam.imag > 0])
    assert freqs[3] > 30 * freqs[2]  # the tether modes are far above the attitude ones
    np.testing.assert_allclose(freqs[:3], expect, rtol=1e-5)
    rigid = GyricSystem(*rigid_gg(I1, I2, I3, wc))
    w = rigid.eigenvalues()
    assert np.max(np.abs(w.real)) < 1e-12 * np.max(np.abs(w))
    np.testing.assert_allclose(np.sort(w.imag[w.imag > 0]), expect, rtol=1e-10)
    # and the damped antenna falls in the rigid body's region of the theorems
    report = assess(lin)
    assert report.theorem == theorem
    assert assess(_Rigid((I1, I2, I3), wc, d=1e-6)).theorem == theorem


def test_rigid_body_lagrange_region():
    I = (3.0e4, 4.0e4, 2.0e4)
    r = assess(_Rigid(I, WC))
    assert (r.verdict, r.theorem) == ("stable", "kelvin_tait_chetaev")
    assert r.k1 == pytest.approx(2 / 3) and r.k3 == pytest.approx(0.5)
    pitch = [m for m in r.modes if m.label == "pitch"]
    assert len(pitch) == 1
    np.testing.assert_allclose(pitch[0].frequency_wc, math.sqrt(3 * (3 - 2) / 4), rtol=1e-10)
    rd = assess(_Rigid(I, WC, d=1e-6))
    assert (rd.verdict, rd.theorem, rd.consistent) == (
        "asymptotically_stable", "kelvin_tait_chetaev", True)


def test_rigid_body_debra_delp_region():
    I = (2.0e4, 1.0e4, 1.05e4)  # k1 = -0.025, k3 = -0.952: DeBra–Delp region
    r = assess(_Rigid(I, WC))
    assert r.k1 < 0 and r.k3 < 0
    assert (r.verdict, r.theorem) == ("stable", "gyroscopic_stabilization")
    assert sorted(m.krein for m in r.modes) == [-1, 1, 1]
    rd = assess(_Rigid(I, WC, d=1e-6))
    assert (rd.verdict, rd.theorem, rd.consistent) == (
        "unstable", "thomson_tait_chetaev_pervasive", True)
    assert rd.n_unstable == 2


@pytest.mark.parametrize(("I", "theorem"), [((3.0e4, 2.5e4, 1.0e4),
                                             "thomson_tait_chetaev_odd_index"),
                                            ((1.0e4, 2.5e4, 3.0e4), "gyroscopic_stabilization")])
def test_rigid_body_k1k3_negative_unstable(I, theorem):
    r = assess(_Rigid(I, WC))
    assert r.k1 * r.k3 < 0
    assert (r.verdict, r.theorem, r.consistent) == ("unstable", theorem, True)


# ---------------------------------------------------------------- randomized agreement
def _random_case(rng, n, kind):
    A = rng.normal(size=(n, n))
    M = A @ A.T + n * np.eye(n)
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    B = rng.normal(size=(n, n))
    G = rng.uniform(0, 3) * (B - B.T)
    C = rng.normal(size=(n, rng.integers(1, n + 1)))
    D = rng.uniform(0.01, 1) * C @ C.T
    k = rng.uniform(0.5, 3.0, size=n)
    expect = None
    if kind == "pos":
        pass
    elif kind == "odd":
        k[: 2 * rng.integers(0, (n + 1) // 2) + 1] *= -1
    elif kind == "even":
        k[: 2 * rng.integers(1, n // 2 + 1)] *= -1
    elif kind == "even_undamped":
        # strong gyric coupling of the two unstable directions: sometimes stabilizing
        k[:2] *= -1
        D = np.zeros((n, n))
        G = G + rng.uniform(0, 40) * (np.outer(Q[:, 0], Q[:, 1]) - np.outer(Q[:, 1], Q[:, 0]))
    elif kind == "singular_damped_null":
        # K >= 0 singular, G = 0, damping acting on the null direction -> stable
        k[0] = 0.0
        G = np.zeros((n, n))
        expect = "stable"
    elif kind == "singular_undamped_null":
        # K >= 0 singular, G = 0, damping vanishing on the null direction -> drift
        k[0] = 0.0
        G = np.zeros((n, n))
        expect = "drift"
    elif kind == "zero_gyric":
        G = np.zeros((n, n))
    K = Q @ np.diag(k) @ Q.T
    # stiffness in the mass metric: K -> L K L^T keeps the inertia
    L = np.linalg.cholesky(M)
    K = L @ K @ L.T
    v = np.linalg.solve(L.T, Q[:, 0])  # null vector of K when k[0] = 0
    v /= np.linalg.norm(v)
    if kind == "singular_damped_null":
        D = D + np.outer(v, v)
    elif kind == "singular_undamped_null":
        P = np.eye(n) - np.outer(v, v)
        D = P @ D @ P
    return M, G, D, K, expect


RANDOM_CASES = 2100
RANDOM_KINDS = ("pos", "odd", "even", "even_undamped", "singular_damped_null",
                "singular_undamped_null", "zero_gyric")


def random_theorem_cases(start: int, stop: int) -> dict:
    """Assess cases start..stop-1 of the seeded random sequence and check each against its
    eigenvalues; return the counts of (kind, verdict).  (The cases before ``start`` are
    drawn too, so that every case is the same whichever slice runs it.)"""
    rng = np.random.default_rng(20240607)
    counts: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("error", StabilityWarning)
        for i in range(stop):
            n = int(rng.integers(2, 10))
            kind = RANDOM_KINDS[i % len(RANDOM_KINDS)]
            M, G, D, K, expect = _random_case(rng, n, kind)
            if i < start:
                continue
            r = assess(GyricSystem(M, G, D, K))
            assert r.consistent, (i, kind, r.reason)
            if expect is not None:
                assert r.verdict == expect, (i, kind, n, r.verdict, r.reason)
            # eigenvalue counts against the dense solver where it resolves
            lam = r.eigenvalues
            if r.verdict == "unstable":
                assert r.max_real > 0, (i, kind)
            if r.verdict == "asymptotically_stable":
                assert np.all(lam.real < 0), (i, kind)
            if kind == "odd":
                assert r.theorem == "thomson_tait_chetaev_odd_index", (i, kind)
            if kind == "pos":
                assert r.theorem == "kelvin_tait_chetaev", (i, kind)
                assert r.verdict == "asymptotically_stable", (i, kind)
            if kind == "even":
                assert r.verdict == "unstable", (i, kind)
                assert r.n_unstable == r.inertia["stiffness"][2], (i, kind)
            if kind == "even_undamped":
                stable = bool(np.max(np.abs(lam.real)) < 1e-8 * np.max(np.abs(lam)))
                assert r.verdict == ("stable" if stable else "unstable"), (i, kind)
            key = f"{kind}:{r.verdict}"
            counts[key] = counts.get(key, 0) + 1
    return counts


def test_random_theorem_agrees_with_eigenvalues():
    """2100 random systems of every kind: the theorem, the verdict and the eigenvalues agree.

    The cases run in two halves in parallel child processes with single-threaded BLAS:
    these are matrices of at most 18 x 18, for which BLAS threads only spin (and, on a busy
    machine, made this test 3x slower).  The cases and the checks are those of
    ``random_theorem_cases(0, RANDOM_CASES)``, which runs them in this process."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    code = ("import json, sys; sys.path.insert(0, sys.argv[1]); import test_stability as t; "
            "print(json.dumps(t.random_theorem_cases(int(sys.argv[2]), int(sys.argv[3]))))")
    half = RANDOM_CASES // 2
    procs = [subprocess.Popen([sys.executable, "-c", code, str(Path(__file__).parent),
                               str(a), str(b)], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=env)
             for a, b in ((0, half), (half, RANDOM_CASES))]
    counts: dict = {}
    for proc in procs:
        out, err = proc.communicate()
        assert proc.returncode == 0, err
        for key, v in json.loads(out).items():
            counts[key] = counts.get(key, 0) + v
    assert sum(counts.values()) == RANDOM_CASES
    assert counts.get("even_undamped:stable", 0) > 0
    assert counts.get("even_undamped:unstable", 0) > 0


# ---------------------------------------------------------------- report
def _report():
    return assess(_Rigid((3.0e4, 4.0e4, 2.0e4), WC, d=1e-6))


def test_str_contains_verdict_reason_and_table():
    s = str(_report())
    assert s.startswith("verdict: asymptotically_stable  (theorem: kelvin_tait_chetaev)")
    assert "Kelvin–Tait–Chetaev" in s and "freq/w_c" in s
    assert "pitch" in s and "roll" in s and "yaw" in s
    assert "k1 = 0.666667, k3 = 0.5" in s


def test_to_dict_is_json():
    d = _report().to_dict()
    text = json.dumps(d, allow_nan=False)
    back = json.loads(text)
    assert back["verdict"] == "asymptotically_stable"
    assert back["inertia"]["stiffness"] == [3, 0, 0]
    assert len(back["eigenvalues"]) == 6 and len(back["eigenvalues"][0]) == 2
    assert len(back["modes"]) == 3 and back["modes"][0]["growth_source"] in (
        "dense", "perturbation")


def test_to_pandas():
    df = _report().to_pandas()
    assert len(df) == 3
    assert {"frequency", "frequency_wc", "damping_ratio", "log_decrement", "label",
            "krein", "growth_rate"} <= set(df.columns)
    # one row a mode, sorted by frequency: the rigid body's (the damping, zeta ~ 5e-4,
    # shifts them by ~zeta^2 / 2)
    assert sorted(df["label"]) == ["pitch", "roll", "yaw"]
    np.testing.assert_allclose(df["frequency"], _rigid_frequencies(3.0e4, 4.0e4, 2.0e4, WC),
                               rtol=1e-6)
    np.testing.assert_allclose(df["frequency_wc"], df["frequency"] / WC, rtol=1e-15)


def _successive_peak_log_ratio(m, c, k):
    """ln(x_n / x_(n+1)) of successive maxima of m x'' + c x' + k x = 0, integrated
    numerically from x = 1, x' = 0 (the maxima are where x' falls through zero)."""
    from scipy.integrate import solve_ivp

    def peak(t, y):
        return y[1]

    peak.direction = -1.0
    period = 2 * np.pi / math.sqrt(k / m)
    sol = solve_ivp(lambda t, y: [y[1], -(c * y[1] + k * y[0]) / m], (0.0, 4.5 * period),
                    [1.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14, events=peak)
    later = sol.t_events[0] > 0.5 * period  # (the start, x' = 0, may count as an event)
    x = np.r_[1.0, sol.y_events[0][later, 0]]
    assert len(x) >= 4 and np.all(x > 0)
    return np.log(x[:-1] / x[1:])


def test_log_decrement_is_the_log_ratio_of_successive_peaks():
    """The log decrement of a mode is ln(x_n / x_(n+1)) for successive peaks of its free
    motion: checked on two uncoupled oscillators (zeta = 0.1 and 0.3) integrated in time."""
    m, k, c = np.array([2.0, 1.0]), np.array([8.0, 9.0]), np.array([0.8, 1.8])
    r = run(np.diag(m), np.zeros((2, 2)), np.diag(c), np.diag(k))
    df = r.to_pandas()
    assert df["damping_ratio"].tolist() == pytest.approx([0.1, 0.3], rel=1e-12)
    for j in range(2):
        ratios = _successive_peak_log_ratio(m[j], c[j], k[j])
        np.testing.assert_allclose(ratios, ratios[0], rtol=1e-9)  # constant, as it must be
        assert r.modes[j].log_decrement == pytest.approx(ratios[0], rel=1e-8)
        assert df["log_decrement"][j] == r.modes[j].log_decrement


def test_inconsistency_warns(monkeypatch):
    import gyricstab.theory.spectrum as spectrum
    import gyricstab.theory.stability as st

    def fake(n_neg, n_zero, gz, dz, perv):
        return np.array("kelvin_tait_chetaev"), np.array("unstable")

    monkeypatch.setattr(spectrum, "theorem_verdict", fake)  # where assess's analysis asks
    with pytest.warns(StabilityWarning, match="eigenvalues give 'stable'"):
        r = st.assess(GyricSystem(np.eye(1), [[0.0]], [[0.0]], [[1.0]]))
    assert not r.consistent and r.eigenvalue_verdict == "stable"
    assert "INCONSISTENT" in r.reason and "WARNING" in str(r)


def test_numerical_core_does_not_import_pandas():
    import subprocess
    import sys

    code = ("import sys, gyricstab.theory.gyric, gyricstab.theory.stability; "
            "print('pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_gyroscopic_stabilization_exactly_on_the_boundary_drifts():
    # g = sqrt(c1) + sqrt(c2): the two frequencies collide at (c1 c2)^(1/4) in a Jordan block
    r = _gyro(1.0 + math.sqrt(2.0))
    assert r.verdict == "drift"
    assert all(m.defective for m in r.modes)
    np.testing.assert_allclose([m.frequency for m in r.modes], 2.0**0.25, rtol=1e-6)


def test_report_gives_the_slowest_e_folding_time_in_orbits():
    # issue 15: a damping ratio of 1e-12 is "asymptotically stable" and decays in ~1e11
    # orbits; the report says so, from the largest real part and the orbit period.

    leo = gs.assess(gs.linearize(gs.load_system("sweeps/systems/leo-plate-120x80.toml")))
    period = 2 * np.pi / leo.orbit_rate
    assert leo.efold_orbits == pytest.approx(1.0 / (-leo.max_real * period), rel=1e-12)
    assert leo.efold_orbits > 1e10
    assert f"e-folding time {leo.efold_orbits:.3g} orbits" in str(leo)
    assert leo.to_dict()["efold_orbits"] == pytest.approx(leo.efold_orbits, rel=1e-12)
    drift = gs.assess(gs.linearize(gs.plate_antenna()))  # the square plate: yaw drift
    assert drift.efold_orbits == float("inf") and "e-folding" not in str(drift)
