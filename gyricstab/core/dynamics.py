"""The nonlinear equations of motion of the tethered antenna (paper Eqs. 24–39).

One job: the state derivative ``Y' = f(t, Y)`` of :class:`EquationsOfMotion`, its pieces
(generalized forces, inputs, the mass matrix) and the mass solve :func:`solve_mass`.

The state is ``Y = (w_R, p1', p2', theta, p1, p2)`` (18 numbers, all resolved in the body
frame F_R): the inertial angular velocity of the body [rad/s], the rates of the end-mass
positions as seen in F_R [m/s], the 1-2-3 Euler angles of F_R relative to the orbital frame
F_O [rad], and the end-mass positions relative to the body's mass centre [m].

The mass matrix of Eq. 30a is never inverted as a whole: with the end-mass velocities
``v_i = p_i' + w x p_i`` it factors as ``M = S^T blockdiag(I_R, mu (x) 1) S`` with a unit
triangular ``S``, so the solve costs two 3x3 solves and stays as well conditioned as I_R and
the reduced-mass matrix mu themselves (the full M is badly conditioned when I_R is small
against the system inertia).  :func:`solve_mass` is the one place this factorization is
written; :func:`gyricstab.core.eq54.mass_inverse` applies it to the identity.

The kernels are written so that complex arguments pass through unchanged (no ``abs``, no
conjugation), which lets the tests differentiate them by complex step.

Examples
--------
>>> import numpy as np
>>> from gyricstab.model.presets import plate_antenna
>>> from gyricstab.analysis.equilibrium import equilibrium
>>> system = plate_antenna()
>>> eq = equilibrium(system)
>>> eom = EquationsOfMotion(system)
>>> Y = eom.equilibrium_state(eq)
>>> bool(np.max(np.abs(eom(0.0, Y))) < 1e-9)
True
"""

from __future__ import annotations

import math

import numpy as np

from .arrays import SystemArrays, system_inertia
from .kinematics import (
    E2,
    cross,
    dcm_123,
    dot,
    euler_rate_matrix,
    euler_rate_matrix_dot,
    euler_rates,
    kepler_true_anomaly,
    skew,
)
from .tethers import tether_forces

__all__ = ["EquationsOfMotion", "solve_mass"]


def solve_mass(
    p: np.ndarray, rhs: np.ndarray, body_inertia_inv: np.ndarray, reduced_mass_inv: np.ndarray
) -> np.ndarray:
    """Solve ``M(p) v' = rhs`` (Eq. 30a) through the factorization ``M = S^T B S``.

    ``B = blockdiag(I_R, mu (x) 1)`` and ``S`` is unit triangular (``S v = (w', p_i'' - p_i x
    w')``), so ``v' = S^-1 B^-1 S^-T rhs`` costs a 3x3 and a 2x2 solve, whose inverses are
    given: the result is as accurate as I_R and mu are conditioned, however badly the
    assembled M is (its attitude Schur complement is I_R).

    Parameters
    ----------
    p : array (..., 2, 3)
        End-mass positions [m, F_R].
    rhs : array (..., 9)
        Right-hand sides (generalized forces on (w, p1, p2)) on the last axis; broadcast
        against ``p``.  For a matrix ``X`` of right-hand sides in its columns pass ``X.T``
        and transpose the result.
    body_inertia_inv : array (..., 3, 3)
        ``I_R^-1`` [1/(kg m^2)].
    reduced_mass_inv : array (..., 2, 2)
        ``mu^-1`` [1/kg] (:attr:`~gyricstab.core.arrays.SystemArrays.reduced_masses`).

    Returns
    -------
    numpy.ndarray (..., 9)
        ``v' = (w', p1'', p2'')``.

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.core.arrays import SystemArrays
    >>> from gyricstab.model.presets import plate_antenna
    >>> s = plate_antenna()
    >>> eom, a = EquationsOfMotion(s), SystemArrays.from_system(s)
    >>> p = np.array([[3.0, -1.0, 290.0], [2.0, 1.0, -295.0]])
    >>> rhs = np.arange(9.0)
    >>> v = solve_mass(p, rhs, np.linalg.inv(a.body_inertia), np.linalg.inv(a.reduced_masses))
    >>> bool(np.allclose(eom.mass_matrix(p) @ v, rhs, rtol=0, atol=1e-9))
    True
    """
    p = np.asarray(p)
    rhs = np.asarray(rhs)
    r = rhs[..., 3:9].reshape(*rhs.shape[:-1], 2, 3)
    torque = rhs[..., 0:3] - cross(p[..., 0, :], r[..., 0, :]) - cross(p[..., 1, :], r[..., 1, :])
    wdot = (body_inertia_inv @ torque[..., None])[..., 0]
    z = reduced_mass_inv @ r
    pdd = z + cross(p, wdot[..., None, :])
    return np.concatenate([wdot, pdd.reshape(*pdd.shape[:-2], 6)], -1)


class EquationsOfMotion:
    """The first-order nonlinear equations of motion ``Y' = f(t, Y)`` (Eq. 39).

    Parameters
    ----------
    system : TetheredSystem
        The configuration.  Its orbit may be eccentric: the true anomaly, its rate and
        acceleration and ``mu / R_c^3`` are then evaluated exactly from Kepler's equation,
        with t = 0 at periapsis.
    tension_only : bool
        Tension-only tethers (Eqs. 25–26); ``False`` makes them two-sided springs.

    Notes
    -----
    Gravity is to first order in (size / orbit radius), Eqs. 18–23.  The centroid's orbit
    decouples (Eq. 28) and is not integrated.

    Examples
    --------
    >>> import numpy as np
    >>> import gyricstab as gs
    >>> system = gs.plate_antenna()
    >>> eom = gs.EquationsOfMotion(system)
    >>> Y0 = eom.equilibrium_state(gs.equilibrium(system))   # Y = (w_R, p1', p2', theta, p1, p2)
    >>> bool(np.abs(eom(0.0, Y0)).max() < 1e-9)              # at rest at the equilibrium
    True
    >>> eom.tensions(Y0).round(1)[:2]                         # [N]
    array([45340.1, 45340.1])
    """

    def __init__(self, system, tension_only: bool = True):
        self.system = system
        self.arrays = SystemArrays.from_system(system)
        self.tension_only = tension_only
        a = self.arrays
        self._mu = a.reduced_masses
        self._mu_inv = np.linalg.inv(self._mu)
        self._IR = a.body_inertia
        self._IR_inv = np.linalg.inv(self._IR)
        self._n = float(a.rate)
        self._e = float(a.eccentricity)

    # -- orbit ------------------------------------------------------------------------
    def orbit_state(self, t: float) -> tuple[float, float, float, float]:
        """True anomaly nu, nu' [rad/s], nu'' [rad/s^2] and mu / R_c^3 [1/s^2] at time t [s]."""
        n, e = self._n, self._e
        if e == 0.0:
            return n * t, n, 0.0, n * n
        nu = float(kepler_true_anomaly(n * t, e))
        q = 1.0 + e * math.cos(nu)
        f = (1.0 - e * e) ** 1.5
        nu_dot = n * q * q / f
        nu_ddot = -2.0 * n * q * e * math.sin(nu) * nu_dot / f
        return nu, nu_dot, nu_ddot, n * n * q**3 / (1.0 - e * e) ** 3

    # -- pieces -----------------------------------------------------------------------
    def generalized_forces(self, t: float, Y: np.ndarray):
        """Right-hand side of Eq. 30a, ``g + T - N``, and the tether tensions.

        Returns ``(rhs (9,), tensions (n_tethers,), system inertia (3, 3))``.
        """
        a = self.arrays
        w = Y[0:3]
        pdot = Y[3:9].reshape(2, 3)
        theta = Y[9:12]
        p = Y[12:18].reshape(2, 3)
        _, _, _, grav = self.orbit_state(t)
        C = dcm_123(theta)
        o3 = C[:, 2]
        mu = self._mu
        c = mu @ p
        cdot = mu @ pdot
        inertia = system_inertia(a, p)
        # Eq. 30b: N_s = w x I w + 2 sum_i (w c_i^T - c_i^T w 1) p_i'
        n_s = cross(w, inertia @ w) + 2.0 * (
            w * dot(c, pdot).sum() - (pdot * dot(c, w)[:, None]).sum(0)
        )
        # Eq. 30c: N_i = 2 w x c_i' + w x (w x c_i)
        n_i = 2.0 * cross(w, cdot) + cross(w, cross(w, c))
        # Eqs. 30d, 30e with o3 resolved in F_R; mu / R^3 is exact on an eccentric orbit.
        g_s = 3.0 * grav * cross(o3, inertia @ o3)
        g_i = -grav * (c - 3.0 * o3 * (c @ o3)[:, None])
        forces, tensions = tether_forces(a, p, pdot, self.tension_only)
        rhs = np.concatenate([g_s - n_s, (g_i + forces - n_i).ravel()])
        return rhs, tensions, inertia

    def input_forces(self, p: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Generalized forces (9,) of external inputs ``u = (tau, F1, F2)`` [N m, N, N; F_R].

        ``tau`` is a couple on the body; ``F_i`` a force on end mass i.  A force on an end
        mass also accelerates the system's centroid, which the relative coordinates feel as
        ``-m_i/m_T (F1 + F2)``, and exerts the moment ``(r + p_i) x F_i = c_i x F_i / m_i``
        about the centroid.  Add the result to the right-hand side of Eq. 30a.
        """
        p = np.asarray(p).reshape(2, 3)
        u = np.asarray(u)
        tau, f = u[0:3], u[3:9].reshape(2, 3)
        m = self.arrays.masses
        c = self._mu @ p
        torque = tau + cross(c[0], f[0]) / m[0] + cross(c[1], f[1]) / m[1]
        total = f[0] + f[1]
        rel = f - (m / float(self.arrays.total_mass))[:, None] * total
        return np.concatenate([torque, rel.ravel()])

    def solve_mass(self, p: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve ``M(p) v' = rhs`` (Eq. 30a) through the factorization M = S^T B S."""
        return solve_mass(np.asarray(p).reshape(2, 3), rhs, self._IR_inv, self._mu_inv)

    def mass_matrix(self, p: np.ndarray) -> np.ndarray:
        """The 9x9 mass matrix [M] of Eq. 30a at end-mass positions ``p`` (2, 3)."""
        p = np.asarray(p).reshape(2, 3)
        c = self._mu @ p
        M = np.zeros((9, 9), dtype=np.result_type(p, float))
        M[0:3, 0:3] = system_inertia(self.arrays, p)
        for i in range(2):
            M[0:3, 3 + 3 * i : 6 + 3 * i] = skew(c[i])
            M[3 + 3 * i : 6 + 3 * i, 0:3] = -skew(c[i])
            for j in range(2):
                M[3 + 3 * i : 6 + 3 * i, 3 + 3 * j : 6 + 3 * j] = self._mu[i, j] * np.eye(3)
        return M

    def __call__(self, t: float, Y: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        """The state derivative Y' = f(t, Y) of Eq. 39.

        ``u = (tau, F1, F2)`` (9,), optional: a body couple and forces on the end masses
        [N m, N; F_R] (see :meth:`input_forces`).
        """
        Y = np.asarray(Y)
        rhs, _, _ = self.generalized_forces(t, Y)
        if u is not None:
            rhs = rhs + self.input_forces(Y[12:18], u)
        vdot = self.solve_mass(Y[12:18], rhs)
        _, nu_dot, _, _ = self.orbit_state(t)
        theta = Y[9:12]
        # Eq. 36: w_R = Omega - nu' C e2, so Omega = w_R + nu' (o2 in F_R).
        omega_rel = Y[0:3] + nu_dot * dcm_123(theta)[:, 1]
        return np.concatenate([vdot, euler_rates(theta, omega_rel), Y[3:9]])

    def tensions(self, Y: np.ndarray) -> np.ndarray:
        """Tension of every tether [N] in the system's tether order, at state Y."""
        Y = np.asarray(Y)
        _, ten = tether_forces(
            self.arrays, Y[12:18].reshape(2, 3), Y[3:9].reshape(2, 3), self.tension_only
        )
        return self.arrays.in_system_order(ten)

    # -- second-order form ------------------------------------------------------------
    def residual(self, t: float, q: np.ndarray, qdot: np.ndarray, qddot: np.ndarray):
        """``M(q) v' - (g + T - N)`` in generalized coordinates q = (theta, p1, p2).

        Zero along every solution; its Jacobians with respect to q'', q' and q at the
        equilibrium are the matrices of Eq. 54 (used by the tests as the independent
        linearization).
        """
        theta, th_d, th_dd = q[0:3], qdot[0:3], qddot[0:3]
        _, nu_dot, nu_ddot, _ = self.orbit_state(t)
        C = dcm_123(theta)
        Pi = euler_rate_matrix(theta)
        omega = Pi @ th_d
        w = omega - nu_dot * C[:, 1]
        # d/dt of Pi(theta) theta', and of C e2 (dC/dt = -Omega^x C): Eq. 37
        dPi = euler_rate_matrix_dot(theta, th_d)
        wdot = Pi @ th_dd + dPi @ th_d - nu_ddot * C[:, 1] + nu_dot * cross(omega, C[:, 1])
        Y = np.concatenate([w, qdot[3:9], theta, q[3:9]])
        rhs, _, _ = self.generalized_forces(t, Y)
        v_dot = np.concatenate([wdot, qddot[3:9]])
        return self.mass_matrix(q[3:9]) @ v_dot - rhs

    def equilibrium_state(self, eq) -> np.ndarray:
        """The state Y at an :class:`~gyricstab.Equilibrium` (circular orbit): at rest in F_O
        at the attitude ``eq.attitude`` (``w_R = -w_c o2``, the orbit's rate in F_R)."""
        theta = np.asarray(getattr(eq, "attitude", np.zeros(3)), dtype=float)
        w = -self._n * (dcm_123(theta)[:, 1] if theta.any() else E2)
        return np.concatenate([w, np.zeros(6), theta, eq.p1, eq.p2])
