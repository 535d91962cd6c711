"""Systems and an independent reference for the Floquet tests (built here, so each test states
them).

``near_rigid(kp)``
    A body whose inertia dominates (1e6 kg m^2 about the pitch axis) with two 0.2 kg end
    masses held 50 m off each face by four tethers at 45 deg (attached 50 m out along both
    body axes, so that they hold the masses laterally): the whole system turns as a rigid body,
    its pitch inertia ratio ``k_p = (I1 - I3) / I2`` (system inertia at equilibrium, the
    package's axes: 1 along-track, 2 negative orbit normal = pitch axis, 3 nadir) set
    exactly, and the tether modes (13 to 15 w_c) well away from the attitude: its pitch
    frequency is the rigid body's sqrt(3 k_p) w_c to 1.3e-5.  The body's
    moments are ``B2 = 1e6``, ``B3 = 0.6 (1 - k_p) B2`` and ``B1`` solved so that the
    *system* has the wanted ``k_p``; then ``k3 = (I2 - I1) / I3 = 2/3`` and ``k1 > k3``: the
    Lagrange region on the circular orbit.

``pitch_*``: planar pitch of a rigid body on an elliptic orbit (Beletsky), written in the true
    anomaly nu as the independent variable, so that it shares nothing with the package (no
    Kepler equation, no state vector, no Jacobian):

        (1 + e cos nu) theta'' - 2 e sin nu (theta' + 1) + 3 k_p sin theta cos theta = 0

    (``'`` = d/dnu, theta about the orbit normal).  Its small-amplitude periodic solution is
    ``theta = 2 e sin nu / (3 k_p - 1)`` to first order; its 2 x 2 monodromy over nu = 0 ..
    2 pi has the pitch multipliers (the same as over one orbit in time).  The package's
    pitch angle theta2 is about the *negative* orbit normal, so its sign is the opposite;
    amplitudes and multipliers do not depend on it.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

import gyricstab as gs


def near_rigid(kp: float, *, mass: float = 0.2, stand_off: float = 50.0, arm: float = 50.0,
               stiffness: float = 31.2, damping: float = 0.0, b3_fraction: float = 0.6,
               pitch_inertia: float = 1.0e6, rate: float = 1.0) -> gs.TetheredSystem:
    """The near-rigid test body with pitch inertia ratio ``kp`` (module notes)."""
    B2 = pitch_inertia
    B3 = b3_fraction * (1.0 - kp) * B2
    corners = [(sx * arm, sy * arm, 0.0) for sx in (1.0, -1.0) for sy in (1.0, -1.0)]
    span = float(np.hypot(np.sqrt(2.0) * arm, stand_off))
    tethers = tuple(gs.Tether("body", mass_name, length=0.995 * span, stiffness=stiffness,
                              damping=damping, attach=c)
                    for mass_name in ("P1", "P2") for c in corners)

    def build(B1: float) -> gs.TetheredSystem:
        return gs.TetheredSystem(
            orbit=gs.Orbit(rate=rate), body=gs.RigidBody(1000.0, (B1, B2, B3)),
            p1=gs.PointMass(mass, (0.0, 0.0, stand_off)),
            p2=gs.PointMass(mass, (0.0, 0.0, -stand_off)), tethers=tethers,
            name=f"near-rigid body, k_p = {kp:.6g}")

    trial = build(B3 + kp * B2)
    # the end masses' share of the system inertia (independent of the body's inertia)
    share = np.diag(gs.equilibrium(trial).system_inertia) - np.array([B3 + kp * B2, B2, B3])
    return build(kp * (B2 + share[1]) + B3 + share[2] - share[0])


def inertia_ratio(system) -> float:
    """``k_p = (I1 - I3) / I2`` of the system inertia at equilibrium."""
    inertia = gs.equilibrium(system).system_inertia
    return float((inertia[0, 0] - inertia[2, 2]) / inertia[1, 1])


def body_inertia_for(kp: float, **options) -> tuple:
    """The body inertia (principal moments) of ``near_rigid(kp, **options)``."""
    return tuple(float(x) for x in np.diag(near_rigid(kp, **options).body.inertia_matrix))


# -- the planar pitch reference -------------------------------------------------------------
def _pitch_rhs(nu, y, kp, e):
    th, thp = y
    return [thp, (2.0 * e * np.sin(nu) * (thp + 1.0) - 3.0 * kp * np.sin(th) * np.cos(th))
            / (1.0 + e * np.cos(nu))]


def _pitch_map(y0, kp, e, dense=False):
    return solve_ivp(_pitch_rhs, (0.0, 2.0 * np.pi), y0, args=(kp, e), method="DOP853",
                     rtol=1e-12, atol=1e-14, dense_output=dense)


def pitch_periodic(kp: float, e: float, guess=None) -> np.ndarray:
    """``(theta, theta')`` at nu = 0 of the periodic pitch motion (from ``guess``, else from
    the first-order solution)."""
    if guess is None:
        guess = [0.0, 2.0 * e / (3.0 * kp - 1.0)]
    with warnings.catch_warnings():  # "not making good progress" once at the solution
        warnings.simplefilter("ignore", RuntimeWarning)
        y0 = fsolve(lambda y: _pitch_map(y, kp, e).y[:, -1] - y, guess, xtol=1e-13)
    residual = np.abs(_pitch_map(y0, kp, e).y[:, -1] - y0).max()
    assert residual < 1e-11, (kp, e, residual)
    return y0


def pitch_amplitude(kp: float, e: float, y0) -> float:
    """Half the range of theta over the orbit."""
    theta = _pitch_map(y0, kp, e, dense=True).sol(np.linspace(0.0, 2.0 * np.pi, 4001))[0]
    return 0.5 * float(theta.max() - theta.min())


def pitch_multipliers(kp: float, e: float, y0) -> np.ndarray:
    """The two pitch multipliers (eigenvalues of the 2 x 2 monodromy)."""
    def rhs(nu, z):
        th = z[0]
        q = 1.0 + e * np.cos(nu)
        J = np.array([[0.0, 1.0], [-3.0 * kp * np.cos(2.0 * th) / q, 2.0 * e * np.sin(nu) / q]])
        return np.concatenate([_pitch_rhs(nu, z[:2], kp, e), (J @ z[2:].reshape(2, 2)).ravel()])

    sol = solve_ivp(rhs, (0.0, 2.0 * np.pi), np.concatenate([y0, np.eye(2).ravel()]),
                    method="DOP853", rtol=1e-12, atol=1e-14)
    return np.linalg.eigvals(sol.y[2:, -1].reshape(2, 2))


def pitch_trace(kp: float, e: float) -> float:
    """tr of the pitch monodromy (det = 1): stable for |tr| < 2."""
    return float(np.real(np.sum(pitch_multipliers(kp, e, pitch_periodic(kp, e)))))
