"""Eq. 54 against an independent linearization of the nonlinear equations, and its limits.

The reference is a complex-step differentiation of ``EquationsOfMotion.residual`` (the
second-order form of Eqs. 30a and 35–37, written without any of Eq. 54's algebra).  Complex
step has no subtractive cancellation, so the agreement is limited only by rounding, and the
1e-7 relative bar of the issue is met with orders of magnitude to spare.
"""

from __future__ import annotations

import numpy as np
import pytest
from systems import asymmetric_system, dumbbell

import gyricstab as gs
from gyricstab.analysis.linearize import linearize
from gyricstab.core.arrays import SystemArrays, system_inertia
from gyricstab.core.dynamics import EquationsOfMotion
from gyricstab.core.eq54 import eq54_matrices, state_matrix
from gyricstab.core.kinematics import E2, cross, dcm_123, skew
from gyricstab.core.tethers import tether_forces

H = 1e-30  # complex step


def residual_part(eom: EquationsOfMotion, part: str):
    """One physical part of the residual M v' + N - g - T (same sign convention as Eq. 54)."""

    def f(q, qd, qdd):
        if part == "inertial":  # M v' + N
            return eom.residual(0.0, q, qd, qdd) - gravity(q, qd) - tether(q, qd)
        return {"gravity": gravity, "tether": tether}[part](q, qd)

    def gravity(q, qd):
        # -(g, g_1, g_2) of Eqs. 30d-e, written out again here
        p = q[3:9].reshape(2, 3)
        o3 = dcm_123(q[0:3])[:, 2]
        w2 = float(eom.arrays.rate) ** 2
        inertia = system_inertia(eom.arrays, p)
        c = eom.arrays.reduced_masses @ p
        g_s = 3.0 * w2 * cross(o3, inertia @ o3)
        g_i = -w2 * (c - 3.0 * o3 * (c @ o3)[:, None])
        return -np.concatenate([g_s, g_i.ravel()])

    def tether(q, qd):
        forces, _ = tether_forces(eom.arrays, q[3:9].reshape(2, 3), qd[3:9].reshape(2, 3))
        return -np.concatenate([np.zeros(3), forces.ravel()])

    return f


def cs_jacobian(f, q0, which: int) -> np.ndarray:
    z = np.zeros(9, dtype=complex)
    J = np.zeros((9, 9))
    for k in range(9):
        args = [q0.astype(complex), z.copy(), z.copy()]
        args[which][k] += 1j * H
        J[:, k] = f(*args).imag / H
    return J


def rel_err(a, b) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.fixture(scope="module")
def asym():
    system = asymmetric_system()
    lin = linearize(system)
    eom = EquationsOfMotion(system)
    q0 = np.concatenate([np.zeros(3), lin.equilibrium.p1, lin.equilibrium.p2])
    return system, lin, eom, q0


def test_fixture_is_really_asymmetric(asym):
    system, lin, _, _ = asym
    ks = {t.k for t in system.tethers}
    assert len(ks) == len(system.tethers)
    assert system.p1.mass != system.p2.mass and system.mass_tether is not None
    # the end masses sit off the axis, and the body inertia has products of inertia
    assert np.min(np.abs(lin.equilibrium.p1[:2])) > 1.0
    body = system.body.inertia_matrix
    assert np.min(np.abs(body[[0, 0, 1], [1, 2, 2]])) > 10.0
    # ...that cancel those of the masses: the system inertia is diagonal (Eq. 53)
    inertia = lin.system_inertia
    assert np.max(np.abs(inertia - np.diag(np.diag(inertia)))) < 1e-9 * inertia.max()


@pytest.mark.parametrize(
    ("name", "part", "which"),
    [
        ("mass", "inertial", 2),
        ("gyric", "inertial", 1),
        ("centrifugal", "inertial", 0),
        ("gravity", "gravity", 0),
        ("elastic", "tether", 0),
        ("damping", "tether", 1),
    ],
)
def test_each_matrix_matches_complex_step(asym, name, part, which):
    _, lin, eom, q0 = asym
    numeric = cs_jacobian(residual_part(eom, part), q0, which)
    assert rel_err(getattr(lin, name), numeric) < 1e-12


def test_no_other_rate_or_acceleration_terms(asym):
    # gravity and tethers do not depend on accelerations; gravity not on rates
    _, _, eom, q0 = asym
    assert np.max(np.abs(cs_jacobian(residual_part(eom, "gravity"), q0, 1))) == 0.0
    assert np.max(np.abs(cs_jacobian(residual_part(eom, "tether"), q0, 2))) == 0.0


def test_totals_match_complex_step(asym):
    _, lin, eom, q0 = asym
    f = lambda q, qd, qdd: eom.residual(0.0, q, qd, qdd)  # noqa: E731
    assert rel_err(lin.mass, cs_jacobian(f, q0, 2)) < 1e-12
    assert rel_err(lin.gyric + lin.damping, cs_jacobian(f, q0, 1)) < 1e-12
    assert rel_err(lin.stiffness, cs_jacobian(f, q0, 0)) < 1e-12


def test_state_matrix_matches_first_order_equations(asym):
    """A (on x = (dq, dq')) against the complex-step Jacobian of f(t, Y), Eq. 39."""
    system, lin, eom, _ = asym
    Y0 = eom.equilibrium_state(lin.equilibrium)
    J = np.zeros((18, 18))
    for k in range(18):
        Y = Y0.astype(complex)
        Y[k] += 1j * H
        J[:, k] = eom(0.0, Y).imag / H
    # dY = T dx: dw = dtheta' - w_c e2^x dtheta; the rest are the same numbers reordered
    wc = system.orbit.rate
    T = np.zeros((18, 18))
    T[0:3, 9:12] = np.eye(3)
    T[0:3, 0:3] = -wc * skew(E2)
    T[3:9, 12:18] = np.eye(6)
    T[9:18, 0:9] = np.eye(9)
    A_numeric = np.linalg.solve(T, J @ T)
    A = lin.state_matrix()
    assert rel_err(A, A_numeric) < 1e-10
    # and the eigenvalues agree, each to 1e-9 of the spectral radius
    lam = np.sort_complex(np.linalg.eigvals(A))
    lam_num = np.sort_complex(np.linalg.eigvals(A_numeric))
    assert np.max(np.abs(lam - lam_num)) < 1e-9 * np.max(np.abs(lam))


def test_structure_at_equilibrium(asym):
    _, lin, _, _ = asym
    for name in ("mass", "damping", "elastic", "centrifugal", "gravity"):
        m = getattr(lin, name)
        assert np.max(np.abs(m - m.T)) <= 1e-12 * np.max(np.abs(m)), name
    assert np.max(np.abs(lin.gyric + lin.gyric.T)) <= 1e-12 * np.max(np.abs(lin.gyric))
    assert np.linalg.eigvalsh(lin.mass).min() > 0
    assert np.linalg.eigvalsh(lin.damping).min() > -1e-9 * np.abs(lin.damping).max()


def test_centrifugal_and_gravity_not_symmetric_off_equilibrium():
    """C and g are symmetric only where the system inertia is diagonal (Eq. 53)."""
    system = gs.plate_antenna(length=120.0, width=80.0)
    arrays = SystemArrays.from_system(system)
    eq = gs.equilibrium(system)
    p = eq.positions + np.array([[3.0, 2.0, 0.0], [0.0, 0.0, 0.0]])  # move P1 off the axis
    mats = eq54_matrices(arrays, p)
    for name in ("centrifugal", "gravity"):
        m = mats[name]
        assert np.max(np.abs(m - m.T)) > 1e-6 * np.max(np.abs(m)), name
    for name in ("mass", "elastic", "damping"):
        m = mats[name]
        assert np.max(np.abs(m - m.T)) <= 1e-12 * np.max(np.abs(m)), name
    g = mats["gyric"]
    assert np.max(np.abs(g + g.T)) <= 1e-12 * np.max(np.abs(g))


def test_mass_inverse_is_the_inverse(asym):
    _, lin, _, _ = asym
    assert np.max(np.abs(lin.mass_inverse() @ lin.mass - np.eye(9))) < 1e-12


def test_mass_inverse_survives_a_tiny_body_inertia():
    """M0's attitude Schur complement is I_R: with I_R 1e-10 of the system inertia, M0 has
    a condition number over 1e12, and the structured inverse still gives I_R^-1 exactly in
    its attitude block (a generic inverse of the assembled M0 cannot: I_R is rounded away
    in I_sys = I_R + ...)."""
    system = gs.plate_antenna().replace("body.inertia", (1e-3, 1e-3, 2e-3))
    lin = linearize(system)
    Minv = lin.mass_inverse()
    assert np.linalg.cond(lin.mass) > 1e12
    assert np.allclose(Minv[0:3, 0:3], np.diag([1e3, 1e3, 500.0]), rtol=1e-12, atol=0)
    assert np.max(np.abs(Minv - Minv.T)) <= 1e-12 * np.max(np.abs(Minv))


# -- closed-form limits -----------------------------------------------------------------
def _gravity_gradient_frequencies(inertia: np.ndarray, wc: float) -> np.ndarray:
    I1, I2, I3 = np.diag(inertia)
    k1, k3 = (I2 - I3) / I1, (I2 - I1) / I3
    pitch = wc * np.sqrt(3.0 * (I1 - I3) / I2)
    # s^4 + s^2 w^2 (1 + 3 k1 + k1 k3) + 4 k1 k3 w^4 = 0, in s^2 = -w^2 x
    b = 1.0 + 3.0 * k1 + k1 * k3
    x = np.roots([1.0, -b, 4.0 * k1 * k3])
    return np.sort(np.r_[pitch, wc * np.sqrt(x.real)])


def _lowest_frequencies(lin, n: int = 3) -> np.ndarray:
    lam = lin.eigenvalues()
    w = np.sort(lam.imag[lam.imag > 0])
    return w[:n]


def test_rigid_limit_tends_to_gravity_gradient_body_like_one_over_k():
    errors = []
    for k in (1e4, 1e5, 1e6):
        system = gs.plate_antenna(length=120.0, width=80.0, stiffness=k, damping=0.0)
        lin = linearize(system)
        expected = _gravity_gradient_frequencies(lin.system_inertia, 1.0)
        got = _lowest_frequencies(lin)
        errors.append(np.max(np.abs(got - expected) / expected))
    errors = np.array(errors)
    assert errors[-1] < 2e-4
    # error ~ 1/k: each decade of stiffness divides it by ~10
    ratios = errors[:-1] / errors[1:]
    assert np.all((ratios > 8.0) & (ratios < 12.0)), ratios


def test_rigid_limit_in_orbit_units_for_leo():
    system = gs.plate_antenna(length=120.0, width=80.0, altitude=500e3, EA=1e7, stiffness=None,
                              damping=0.0)
    lin = linearize(system)
    wc = system.orbit.mean_motion
    expected = _gravity_gradient_frequencies(lin.system_inertia, wc)
    got = _lowest_frequencies(lin)
    assert np.max(np.abs(got - expected) / expected) < 1e-6


def test_dumbbell_out_of_plane_is_exactly_2wc_and_in_plane_tends_to_sqrt3():
    in_plane = []
    for k in (1e3, 1e4, 1e5, 1e6):
        lam = linearize(dumbbell(stiffness=k)).eigenvalues()
        w = lam.imag[lam.imag > 1e-6]
        # out of plane: the tether's geometric stiffness T/L = 3 w_c^2 mu plus w_c^2: 2 w_c
        assert np.min(np.abs(w - 2.0)) < 1e-9
        in_plane.append(w[np.argmin(np.abs(w - np.sqrt(3.0)))])
    err = np.abs(np.array(in_plane) - np.sqrt(3.0))
    assert err[-1] < 2e-4
    assert np.all(np.diff(err) < 0)  # monotone approach


# -- the paper's misprint in Eq. 47 -----------------------------------------------------
def _printed_eq47(lin) -> tuple[np.ndarray, np.ndarray]:
    """[K_Ri] and [D_Ri] as printed in the paper (with the factor 2 on the dyads)."""
    system = lin.system
    p = lin.equilibrium.positions
    K = np.zeros((6, 6))
    D = np.zeros((6, 6))
    for t in system.body_tethers:
        i = t.mass_index
        s_vec = p[i] - np.array(t.attach)
        s = np.linalg.norm(s_vec)
        dyad = np.outer(s_vec, s_vec)
        blk = (s**2 * t.k * (s - t.length) * np.eye(3) + 2 * t.k * t.length * dyad) / s**3
        K[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] += blk
        D[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] += 2 * t.damping * np.outer(s_vec, s_vec) / s**2
    return K, D


def test_printed_eq47_is_wrong_and_corrected_form_is_right(asym):
    _, lin, eom, q0 = asym
    K_num = cs_jacobian(residual_part(eom, "tether"), q0, 0)[3:, 3:]
    K_printed, D_printed = _printed_eq47(lin)
    pp = lin.elastic[3:, 3:] - _body_only(lin)  # the P1-P2 part, unaffected by the misprint
    assert rel_err(K_printed + pp, K_num) > 0.1
    assert rel_err(lin.elastic[3:, 3:], K_num) < 1e-12
    D_num = cs_jacobian(residual_part(eom, "tether"), q0, 1)[3:, 3:]
    assert rel_err(D_printed, D_num) > 0.5


def _body_only(lin) -> np.ndarray:
    system = lin.system.replace("tether_P1P2.stiffness", 1e-300)
    arrays = SystemArrays.from_system(system)
    return eq54_matrices(arrays, lin.equilibrium.positions)["elastic"][3:, 3:]


def test_printed_eq47_shifts_reference_eigenvalues_by_several_orbit_rates():
    lin = linearize(gs.plate_antenna())
    K_printed, D_printed = _printed_eq47(lin)
    mats = lin.matrices()
    mats["elastic"] = np.zeros((9, 9))
    mats["elastic"][3:, 3:] = K_printed
    mats["damping"] = np.zeros((9, 9))
    mats["damping"][3:, 3:] = D_printed
    stiffness = mats["elastic"] + mats["centrifugal"] + mats["gravity"]
    A_printed = state_matrix(stiffness, mats["gyric"] + mats["damping"],
                             mass_inverse=lin.mass_inverse())
    lam_printed = np.sort_complex(np.linalg.eigvals(A_printed))
    lam = np.sort_complex(lin.eigenvalues())
    shift = np.max(np.abs(np.sort(np.abs(lam_printed.imag)) - np.sort(np.abs(lam.imag))))
    assert shift > 5.0  # in units of w_c = 1 rad/s


# -- eccentric orbits ---------------------------------------------------------------------
def _eccentric(e: float) -> gs.TetheredSystem:
    base = gs.plate_antenna(length=120.0, width=80.0)
    return base.replace("orbit.eccentricity", e)


@pytest.mark.parametrize("e", [1e-9, 0.3])
def test_linearize_refuses_an_eccentric_orbit(e):
    system = _eccentric(e)
    with pytest.raises(gs.errors.ParameterError) as info:
        linearize(system)
    err = info.value
    assert err.field == "orbit.eccentricity" and err.value == e
    assert "0 (Eq. 54 holds on a circular orbit; use simulate for eccentric orbits)" in str(err)
    # also with the equilibrium given (it exists: the circular one at the mean motion)
    with pytest.raises(gs.errors.ParameterError, match=r"orbit\.eccentricity"):
        linearize(system, gs.equilibrium(system))


def test_linearize_accepts_a_circular_orbit_set_explicitly():
    lin = linearize(_eccentric(0.0))
    assert np.array_equal(lin.mass, linearize(gs.plate_antenna(length=120.0, width=80.0)).mass)
