"""Tests of gyricstab.theory.gyric: validation, state matrix, quadratic eigenproblem."""

import numpy as np
import pytest

from gyricstab.errors import MatrixError, ParameterError
from gyricstab.theory.gyric import GyricSystem
from gyricstab.theory.spectral import sorted_eigenvalues, state_matrix, zero_tolerance

J = np.array([[0.0, 1.0], [-1.0, 0.0]])


def _sys(**kw):
    args = dict(mass=np.diag([2.0, 3.0]), gyric=0.5 * J, damping=np.diag([0.1, 0.0]),
                stiffness=np.array([[4.0, 1.0], [1.0, 5.0]]))
    args.update(kw)
    return GyricSystem(**args)


def test_properties_are_float_readonly_and_named():
    s = _sys(coordinates=["a", "b"], name="toy")
    assert s.n == 2 and s.coordinates == ("a", "b") and s.name == "toy"
    for a in (s.mass, s.gyric, s.damping, s.stiffness):
        assert a.dtype == np.float64
        with pytest.raises(ValueError):
            a[0, 0] = 1.0
    with pytest.raises(AttributeError):
        s.n = 3
    assert _sys().coordinates == ("q1", "q2")


def test_state_matrix_blocks():
    s = _sys()
    A = s.state_matrix()
    Minv = np.linalg.inv(s.mass)
    np.testing.assert_array_equal(A[:2, :2], 0.0)
    np.testing.assert_array_equal(A[:2, 2:], np.eye(2))
    np.testing.assert_allclose(A[2:, :2], -Minv @ s.stiffness, rtol=1e-14)
    np.testing.assert_allclose(A[2:, 2:], -Minv @ (s.gyric + s.damping), rtol=1e-14)


def test_state_matrix_accepts_stacks():
    rng = np.random.default_rng(1)
    M = np.stack([np.eye(3) * (1 + i) for i in range(4)])
    K = rng.normal(size=(4, 3, 3))
    A = state_matrix(M, np.zeros((3, 3)), np.zeros((3, 3)), K)
    assert A.shape == (4, 6, 6)
    np.testing.assert_allclose(A[2, 3:, :3], -K[2] / 3.0)


@pytest.mark.parametrize("method", ["eigen", "modes"])
def test_quadratic_eigenproblem_residual_and_normalization(method):
    # modes() is documented as the same solve as eigen(): check what it returns, not that
    # the attribute exists
    s = _sys()
    lam, U = getattr(s, method)()
    assert lam.shape == (4,) and U.shape == (2, 4)
    np.testing.assert_allclose(lam, s.eigenvalues())
    for j in range(4):
        u = U[:, j]
        r = (lam[j] ** 2 * s.mass + lam[j] * (s.gyric + s.damping) + s.stiffness) @ u
        assert np.linalg.norm(r) < 1e-12 * (1 + abs(lam[j]) ** 2)
        assert abs(np.linalg.norm(u) - 1) < 1e-14
        k = np.argmax(np.abs(u))
        assert abs(u[k].imag) < 1e-15 and u[k].real > 0


def test_single_oscillator_exact():
    s = GyricSystem([[2.0]], [[0.0]], [[0.4]], [[8.0]])
    lam = s.eigenvalues()
    # 2 s^2 + 0.4 s + 8 = 0 -> s = -0.1 +- i sqrt(4 - 0.01)
    np.testing.assert_allclose(lam, [-0.1 + 1j * np.sqrt(3.99), -0.1 - 1j * np.sqrt(3.99)],
                               rtol=1e-14)


def test_sorting_is_deterministic():
    v = np.array([2 - 1j, 2 + 1j, -5.0, 0.3j, -0.3j, 1.0])
    out = sorted_eigenvalues(v)
    np.testing.assert_array_equal(out, [-5.0, 1.0, 0.3j, -0.3j, 2 + 1j, 2 - 1j])
    np.testing.assert_array_equal(sorted_eigenvalues(out[::-1]), out)


def test_undamped_and_scaled():
    s = _sys()
    assert not np.any(s.undamped().damping)
    np.testing.assert_array_equal(s.undamped().gyric, s.gyric)
    T = 0.25
    np.testing.assert_allclose(s.scaled(T).eigenvalues(), T * s.eigenvalues(), rtol=1e-12)
    with pytest.raises(ParameterError):
        s.scaled(-1.0)


def test_zero_tolerance_stack():
    tol = zero_tolerance(np.array([[1.0, 2.0], [0.0, 0.0]]))
    assert tol[1] == 0.0 and tol[0] == 100 * 2 * np.finfo(float).eps * 2.0


@pytest.mark.parametrize(
    ("kw", "name", "fragment"),
    [
        (dict(mass=np.ones((2, 3))), "mass", "square"),
        (dict(stiffness=np.eye(3)), "stiffness", "does not match"),
        (dict(gyric=np.eye(3)), "gyric", "does not match"),
        (dict(mass=np.array([[2.0, 0.1], [0.0, 3.0]])), "mass", "asymmetry"),
        (dict(mass=np.diag([1.0, -1.0])), "mass", "-1.000000e+00"),
        (dict(mass=np.diag([1.0, 0.0])), "mass", "positive definite"),
        (dict(gyric=np.array([[0.0, 1.0], [1.0, 0.0]])), "gyric", "skew"),
        (dict(damping=np.diag([1.0, -0.5])), "damping", "-5.000000e-01"),
        (dict(stiffness=np.array([[1.0, 2.0], [0.0, 1.0]])), "stiffness", "asymmetry"),
        (dict(damping=np.array([[np.nan, 0.0], [0.0, 1.0]])), "damping", "non-finite"),
        (dict(stiffness=np.array([[np.inf, 0.0], [0.0, 1.0]])), "stiffness", "non-finite"),
        (dict(mass=np.ones(2)), "mass", "square"),
    ],
)
def test_bad_matrices(kw, name, fragment):
    with pytest.raises(MatrixError) as exc:
        _sys(**kw)
    msg = str(exc.value)
    assert msg.startswith(name + ":") and fragment in msg


def test_asymmetry_is_measured_in_message():
    with pytest.raises(MatrixError, match=r"= 3\.921e-02"):
        _sys(mass=np.array([[2.0, 0.1], [0.0, 3.0]]))


def test_tiny_asymmetry_is_accepted_and_symmetrized():
    K = np.array([[4.0, 1.0], [1.0 + 1e-14, 5.0]])
    s = _sys(stiffness=K)
    np.testing.assert_array_equal(s.stiffness, s.stiffness.T)


def test_bad_coordinates():
    with pytest.raises(ParameterError):
        _sys(coordinates=["a"])
    with pytest.raises(ParameterError):
        _sys(coordinates=["a", "a"])


def test_a_light_end_mass_beside_a_heavy_body_is_positive_definite():
    """1e-7 kg end masses beside moments of 7e5 kg m^2: the smallest eigenvalue of M is
    1e-7 of its largest, a zero to a tolerance relative to the largest, but the coordinates'
    units differ. Judged on the unit-diagonal M it is positive definite (a sweep took it, assess
    refused it); a singular M is still refused."""
    import gyricstab as gs

    tethers = tuple(gs.Tether("body", n, length=99.9999, stiffness=1e-2, attach=(0, 0, 0))
                    for n in ("P1", "P2"))
    s = gs.TetheredSystem(gs.Orbit(altitude=500e3), gs.RigidBody(1000.0, (6e5, 7e5, 2e5)),
                          gs.PointMass(1e-7, (0, 0, 100.0)), gs.PointMass(1e-7, (0, 0, -100.0)),
                          tethers)
    verdict = gs.assess(gs.linearize(s)).verdict
    assert verdict == gs.sweep(s, {"orbit.altitude": [500e3]}, workers=1,
                               progress=False)["verdict"][0] == "stable"
    M = np.array([[2.0, 2.0], [2.0, 2.0 + 1e-15]])
    with pytest.raises(MatrixError, match="mass: not positive definite"):
        GyricSystem(M, np.zeros((2, 2)), np.zeros((2, 2)), np.eye(2))


def test_an_entry_beyond_the_range_is_refused_without_overflow_warnings():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the symmetry test overflowed into RuntimeWarnings
        with pytest.raises(MatrixError, match=r"mass: entry 1e\+308 at index \(0, 0\): "
                                              r"expected entries of magnitude at most 1e\+150"):
            GyricSystem(np.eye(2) * 1e308, np.zeros((2, 2)), np.zeros((2, 2)), np.eye(2))
        GyricSystem(np.eye(2) * 1e100, np.zeros((2, 2)), np.zeros((2, 2)), np.eye(2))
