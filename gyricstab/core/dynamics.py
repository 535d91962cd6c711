"""The nonlinear equations of motion of the tethered antenna (paper Eqs. 24–39).

The state is ``Y = (w_R, p1', p2', theta, p1, p2)`` (18 numbers, all resolved in the body
frame F_R): the inertial angular velocity of the body [rad/s], the rates of the end-mass
positions as seen in F_R [m/s], the 1-2-3 Euler angles of F_R relative to the orbital frame
F_O [rad], and the end-mass positions relative to the body's mass centre [m].

The mass matrix of Eq. 30a is never inverted as a whole: with the end-mass velocities
``v_i = p_i' + w x p_i`` it factors as ``M = S^T blockdiag(I_R, mu (x) 1) S`` with a unit
triangular ``S``, so the solve costs two 3x3 solves and stays as well conditioned as I_R and
the reduced-mass matrix mu themselves (the full M is badly conditioned when I_R is small
against the system inertia).

All kernels broadcast over leading batch dimensions and are written so that complex
arguments pass through unchanged (no ``abs``, no conjugation), which lets the tests
differentiate them by complex step.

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

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError

__all__ = [
    "EquationsOfMotion",
    "SystemArrays",
    "dcm_123",
    "euler_rate_matrix",
    "kepler_true_anomaly",
    "skew",
    "system_inertia",
    "tether_damping",
    "tether_forces",
    "tether_stiffness",
]

E2 = np.array([0.0, 1.0, 0.0])
E3 = np.array([0.0, 0.0, 1.0])


def skew(v: np.ndarray) -> np.ndarray:
    """The cross-product matrix ``v^x`` (``v^x u = v x u``) of vectors ``v`` of shape (..., 3).

    Examples
    --------
    >>> skew(np.array([1.0, 2.0, 3.0])) @ np.array([0.0, 0.0, 1.0])
    array([ 2., -1.,  0.])
    """
    v = np.asarray(v)
    z = np.zeros_like(v[..., 0])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack(
        [np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2
    )


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # np.cross is slow for small arrays and fine for complex; write it out.
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        -1,
    )


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum(a * b, axis=-1)


def dcm_123(theta: np.ndarray) -> np.ndarray:
    """Direction cosine matrix C_RO of Eq. 34 (F_O components -> F_R components).

    Examples
    --------
    >>> np.allclose(dcm_123(np.zeros(3)), np.eye(3))
    True
    """
    t = np.asarray(theta)
    c1, c2, c3 = np.cos(t[..., 0]), np.cos(t[..., 1]), np.cos(t[..., 2])
    s1, s2, s3 = np.sin(t[..., 0]), np.sin(t[..., 1]), np.sin(t[..., 2])
    return np.stack(
        [
            np.stack([c2 * c3, c1 * s3 + s1 * s2 * c3, s1 * s3 - c1 * s2 * c3], -1),
            np.stack([-c2 * s3, c1 * c3 - s1 * s2 * s3, s1 * c3 + c1 * s2 * s3], -1),
            np.stack([s2, -s1 * c2, c1 * c2], -1),
        ],
        -2,
    )


def euler_rate_matrix(theta: np.ndarray) -> np.ndarray:
    """[Pi] of Eq. 35: ``Omega = Pi(theta) theta'`` (F_R components)."""
    t = np.asarray(theta)
    c2, c3 = np.cos(t[..., 1]), np.cos(t[..., 2])
    s2, s3 = np.sin(t[..., 1]), np.sin(t[..., 2])
    z = np.zeros_like(c2)
    o = np.ones_like(c2)
    return np.stack(
        [np.stack([c2 * c3, s3, z], -1), np.stack([-c2 * s3, c3, z], -1), np.stack([s2, z, o], -1)],
        -2,
    )


def _euler_rates(theta: np.ndarray, omega: np.ndarray) -> np.ndarray:
    # theta' = Pi^-1 Omega, written out (the inverse below Eq. 35); singular at cos(theta2) = 0.
    c2, c3 = np.cos(theta[..., 1]), np.cos(theta[..., 2])
    s3, t2 = np.sin(theta[..., 2]), np.tan(theta[..., 1])
    w1, w2, w3 = omega[..., 0], omega[..., 1], omega[..., 2]
    return np.stack(
        [(c3 * w1 - s3 * w2) / c2, s3 * w1 + c3 * w2, -c3 * t2 * w1 + s3 * t2 * w2 + w3], -1
    )


def kepler_true_anomaly(mean_anomaly: np.ndarray, e: float) -> np.ndarray:
    """True anomaly from mean anomaly by Newton's method on Kepler's equation.

    Converges to machine precision for 0 <= e < 1 (start at E = M + e sin M, at most 50
    iterations; typically 3–6).

    Examples
    --------
    >>> round(float(kepler_true_anomaly(np.pi / 2, 0.0)), 12)
    1.570796326795
    """
    M = np.asarray(mean_anomaly, dtype=float)
    if e == 0.0:
        return M.copy()
    E = M + e * np.sin(M)
    for _ in range(50):
        dE = (E - e * np.sin(E) - M) / (1.0 - e * np.cos(E))
        E = E - dE
        if np.all(np.abs(dE) < 1e-15 * (1.0 + np.abs(E))):
            break
    return 2.0 * np.arctan2(np.sqrt(1.0 + e) * np.sin(E / 2), np.sqrt(1.0 - e) * np.cos(E / 2))


@dataclass(frozen=True)
class SystemArrays:
    """The numbers of a :class:`~gyricstab.model.system.TetheredSystem`, as arrays.

    Every field may carry leading batch dimensions (one entry per sweep point); the tether
    *structure* (how many body tethers, which end mass each holds, whether a P1–P2 tether
    exists) is shared by the batch.  ``order`` maps the internal tether order (body tethers,
    then the P1–P2 tether) to the system's tether list.
    """

    body_mass: np.ndarray  # (...)
    body_inertia: np.ndarray  # (..., 3, 3)
    masses: np.ndarray  # (..., 2)
    tether_mass: np.ndarray  # (nb,) int: 0 for P1, 1 for P2
    attach: np.ndarray  # (..., nb, 3)
    length: np.ndarray  # (..., nb)
    k: np.ndarray  # (..., nb)
    d: np.ndarray  # (..., nb)
    has_pp: bool
    pp_length: np.ndarray  # (...)
    pp_k: np.ndarray  # (...)
    pp_d: np.ndarray  # (...)
    rate: np.ndarray  # (...) w_c [rad/s]
    eccentricity: np.ndarray  # (...)
    order: tuple[int, ...]
    names: tuple[str, ...]

    @classmethod
    def from_system(cls, system) -> SystemArrays:
        """Arrays of one system (no batch dimension)."""
        body = [t for t in system.tethers if t.is_body_tether]
        pp = system.mass_tether
        order = [system.tethers.index(t) for t in body] + (
            [system.tethers.index(pp)] if pp is not None else []
        )
        return cls(
            body_mass=np.asarray(system.body.mass, dtype=float),
            body_inertia=system.body.inertia_matrix,
            masses=np.array([system.p1.mass, system.p2.mass]),
            tether_mass=np.array([t.mass_index for t in body], dtype=int),
            attach=np.array([t.attach for t in body], dtype=float).reshape(len(body), 3),
            length=np.array([t.length for t in body], dtype=float),
            k=np.array([t.k for t in body], dtype=float),
            d=np.array([t.damping for t in body], dtype=float),
            has_pp=pp is not None,
            pp_length=np.asarray(pp.length if pp else 1.0, dtype=float),
            pp_k=np.asarray(pp.k if pp else 0.0, dtype=float),
            pp_d=np.asarray(pp.damping if pp else 0.0, dtype=float),
            rate=np.asarray(system.orbit.mean_motion, dtype=float),
            eccentricity=np.asarray(system.orbit.eccentricity, dtype=float),
            order=tuple(order),
            names=tuple(system.tethers[i].name for i in order),
        )

    @classmethod
    def stack(cls, items: list[SystemArrays]) -> SystemArrays:
        """Stack single-system arrays of one tether structure into a batch."""
        first = items[0]
        for it in items[1:]:
            if (
                it.has_pp != first.has_pp
                or it.tether_mass.shape != first.tether_mass.shape
                or np.any(it.tether_mass != first.tether_mass)
            ):
                raise ParameterError(
                    "tethers",
                    f"end masses {it.tether_mass.tolist()}, P1-P2 tether {bool(it.has_pp)}",
                    "the same tether structure at every sweep point (end masses "
                    f"{first.tether_mass.tolist()}, P1-P2 tether {bool(first.has_pp)})",
                )

        def st(name: str) -> np.ndarray:
            return np.stack([getattr(it, name) for it in items])

        return cls(
            body_mass=st("body_mass"), body_inertia=st("body_inertia"), masses=st("masses"),
            tether_mass=first.tether_mass, attach=st("attach"), length=st("length"),
            k=st("k"), d=st("d"), has_pp=first.has_pp, pp_length=st("pp_length"),
            pp_k=st("pp_k"), pp_d=st("pp_d"), rate=st("rate"),
            eccentricity=st("eccentricity"), order=first.order, names=first.names,
        )

    _BATCHED = ("body_mass", "body_inertia", "masses", "attach", "length", "k", "d",
                "pp_length", "pp_k", "pp_d", "rate", "eccentricity")

    def take(self, idx) -> SystemArrays:
        """The batch members ``idx`` (an index array or mask over the batch dimension)."""
        fields = {name: np.asarray(getattr(self, name))[idx] for name in self._BATCHED}
        return SystemArrays(tether_mass=self.tether_mass, has_pp=self.has_pp,
                            order=self.order, names=self.names, **fields)

    # (cached: the Newton iterations and line searches ask for these at every evaluation)
    @functools.cached_property
    def total_mass(self) -> np.ndarray:
        """m_T [kg]."""
        return self.body_mass + self.masses.sum(-1)

    @functools.cached_property
    def reduced_masses(self) -> np.ndarray:
        """mu_ij = m_i (delta_ij - m_j / m_T), shape (..., 2, 2)."""
        m = self.masses
        eye = np.eye(2)
        return m[..., :, None] * (eye - m[..., None, :] / self.total_mass[..., None, None])

    @functools.cached_property
    def one_hot(self) -> np.ndarray:
        """(2, nb): 1 where body tether t holds end mass m (per-mass sums by matmul)."""
        return (np.arange(2)[:, None] == self.tether_mass[None, :]).astype(float)

    @property
    def n_tethers(self) -> int:
        """Number of tethers (body tethers plus the P1–P2 tether)."""
        return self.tether_mass.shape[0] + int(self.has_pp)


def system_inertia(arrays: SystemArrays, p: np.ndarray) -> np.ndarray:
    """Centroidal inertia of the system, Eq. 30f, for end-mass positions ``p`` (..., 2, 3)."""
    mu = arrays.reduced_masses
    c = np.einsum("...ij,...jk->...ik", mu, p)  # c_i = sum_j mu_ij p_j
    pc = np.einsum("...ik,...ik->...", p, c)  # sum_ij mu_ij p_i . p_j
    outer = np.einsum("...ik,...il->...kl", p, c)  # sum_ij mu_ij p_i p_j^T
    return arrays.body_inertia + pc[..., None, None] * np.eye(3) - outer


def tether_forces(
    arrays: SystemArrays,
    p: np.ndarray,
    pdot: np.ndarray | None = None,
    tension_only: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Resultant tether forces on P1 and P2 and every tether's tension (Eqs. 24–27).

    Parameters
    ----------
    arrays : SystemArrays
    p : array (..., 2, 3)
        End-mass positions relative to the body mass centre [m, F_R].
    pdot : array (..., 2, 3), optional
        Their rates seen in F_R [m/s] (the damping term); zero when omitted.
    tension_only : bool
        Apply the tension-only law (T = 0 where k (s - l) + d s' < 0).  The equilibrium
        search turns it off so that a slack tether shows up as a negative tension.

    Returns
    -------
    forces : array (..., 2, 3)
        T_1 and T_2 [N, F_R].
    tensions : array (..., n_tethers)
        Tension of each tether [N], in the internal order (body tethers, then P1–P2).
    """
    idx = arrays.tether_mass
    pm = p[..., idx, :]  # (..., nb, 3)
    s_vec = pm - arrays.attach
    s = np.sqrt(_dot(s_vec, s_vec))
    tension = arrays.k * (s - arrays.length)
    if pdot is not None:
        tension = tension + arrays.d * _dot(s_vec, pdot[..., idx, :]) / s
    if tension_only:
        tension = np.where(np.real(tension) > 0.0, tension, 0.0)
    each = -(tension / s)[..., None] * s_vec  # force on the mass, towards the attachment
    forces = np.einsum("mt,...ti->...mi", arrays.one_hot, each)
    tensions = [tension]
    if arrays.has_pp:
        sp_vec = p[..., 1, :] - p[..., 0, :]
        sp = np.sqrt(_dot(sp_vec, sp_vec))
        tp = arrays.pp_k * (sp - arrays.pp_length)
        if pdot is not None:
            tp = tp + arrays.pp_d * _dot(sp_vec, pdot[..., 1, :] - pdot[..., 0, :]) / sp
        if tension_only:
            tp = np.where(np.real(tp) > 0.0, tp, 0.0)
        f1 = (tp / sp)[..., None] * sp_vec  # pulls P1 towards P2
        forces = forces + np.stack([f1, -f1], -2)
        tensions.append(tp[..., None])
    return forces, np.concatenate(tensions, -1)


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
        n_s = _cross(w, inertia @ w) + 2.0 * (
            w * _dot(c, pdot).sum() - (pdot * _dot(c, w)[:, None]).sum(0)
        )
        # Eq. 30c: N_i = 2 w x c_i' + w x (w x c_i)
        n_i = 2.0 * _cross(w, cdot) + _cross(w, _cross(w, c))
        # Eqs. 30d, 30e with o3 resolved in F_R; mu / R^3 is exact on an eccentric orbit.
        g_s = 3.0 * grav * _cross(o3, inertia @ o3)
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
        torque = tau + _cross(c[0], f[0]) / m[0] + _cross(c[1], f[1]) / m[1]
        total = f[0] + f[1]
        rel = f - (m / float(self.arrays.total_mass))[:, None] * total
        return np.concatenate([torque, rel.ravel()])

    def solve_mass(self, p: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve ``M(p) v' = rhs`` (Eq. 30a) through the factorization M = S^T B S."""
        p = p.reshape(2, 3)
        torque = rhs[0:3] - _cross(p[0], rhs[3:6]) - _cross(p[1], rhs[6:9])
        wdot = self._IR_inv @ torque
        z = self._mu_inv @ rhs[3:9].reshape(2, 3)
        pdd = z + _cross(p, wdot[None, :])
        return np.concatenate([wdot, pdd.ravel()])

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
        return np.concatenate([vdot, _euler_rates(theta, omega_rel), Y[3:9]])

    def tensions(self, Y: np.ndarray) -> np.ndarray:
        """Tension of every tether [N] in the system's tether order, at state Y."""
        Y = np.asarray(Y)
        _, ten = tether_forces(
            self.arrays, Y[12:18].reshape(2, 3), Y[3:9].reshape(2, 3), self.tension_only
        )
        out = np.empty_like(ten)
        out[list(self.arrays.order)] = ten
        return out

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
        dPi = _euler_rate_matrix_dot(theta, th_d)
        wdot = Pi @ th_dd + dPi @ th_d - nu_ddot * C[:, 1] + nu_dot * _cross(omega, C[:, 1])
        Y = np.concatenate([w, qdot[3:9], theta, q[3:9]])
        rhs, _, _ = self.generalized_forces(t, Y)
        v_dot = np.concatenate([wdot, qddot[3:9]])
        return self.mass_matrix(q[3:9]) @ v_dot - rhs

    def equilibrium_state(self, eq) -> np.ndarray:
        """The state Y at an :class:`~gyricstab.Equilibrium` (circular orbit)."""
        return np.concatenate([-self._n * E2, np.zeros(6), np.zeros(3), eq.p1, eq.p2])


def _euler_rate_matrix_dot(theta: np.ndarray, th_d: np.ndarray) -> np.ndarray:
    c2, c3 = np.cos(theta[1]), np.cos(theta[2])
    s2, s3 = np.sin(theta[1]), np.sin(theta[2])
    d2, d3 = th_d[1], th_d[2]
    z = 0.0 * d2
    return np.array(
        [
            [-s2 * c3 * d2 - c2 * s3 * d3, c3 * d3, z],
            [s2 * s3 * d2 - c2 * c3 * d3, -s3 * d3, z],
            [c2 * d2, z, z],
        ]
    )


def _axial_block(s_vec: np.ndarray, k, length) -> np.ndarray:
    """``k [(1 - l/s) 1 + (l/s) u u^T]`` for tether spans ``s_vec`` (..., 3)."""
    s = np.sqrt(_dot(s_vec, s_vec))
    u = s_vec / s[..., None]
    ratio = (length / s)[..., None, None]
    uu = u[..., :, None] * u[..., None, :]
    return np.asarray(k)[..., None, None] * ((1.0 - ratio) * np.eye(3) + ratio * uu)


def _damping_block(s_vec: np.ndarray, d) -> np.ndarray:
    """``d u u^T`` for tether spans ``s_vec`` (..., 3)."""
    uu = s_vec[..., :, None] * s_vec[..., None, :] / _dot(s_vec, s_vec)[..., None, None]
    return np.asarray(d)[..., None, None] * uu


def _assemble(arrays: SystemArrays, body_blocks: np.ndarray, pp_block) -> np.ndarray:
    """The 6x6 matrix over (p1, p2) from per-tether 3x3 blocks: each body tether's on its
    mass's diagonal, the P1–P2 tether's as [[B, -B], [-B, B]]."""
    per_mass = np.einsum("mt,...tij->...mij", arrays.one_hot, body_blocks)
    out = np.zeros((*per_mass.shape[:-3], 6, 6), dtype=per_mass.dtype)
    out[..., 0:3, 0:3] = per_mass[..., 0, :, :]
    out[..., 3:6, 3:6] = per_mass[..., 1, :, :]
    if pp_block is not None:
        out[..., 0:3, 0:3] += pp_block
        out[..., 3:6, 3:6] += pp_block
        out[..., 0:3, 3:6] -= pp_block
        out[..., 3:6, 0:3] -= pp_block
    return out


def tether_stiffness(arrays: SystemArrays, p: np.ndarray) -> np.ndarray:
    """Elastic stiffness of the tethers, ``-dT/dp`` (6x6 over (p1, p2)), at positions p.

    For each taut tether of stiffness k, unstrained length l, span s and direction u this is
    ``k [(1 - l/s) 1 + (l/s) u u^T]``: the same form for body tethers ([K_Ri]) and the P1–P2
    tether ([K_p]).  The paper's Eq. 47 prints [K_Ri] with a spurious factor 2 (see
    docs/errata.md).  The smooth (two-sided) law is used: at an equilibrium every tether is
    taut.
    """
    body = _axial_block(p[..., arrays.tether_mass, :] - arrays.attach, arrays.k, arrays.length)
    pp = None
    if arrays.has_pp:
        pp = _axial_block(p[..., 1, :] - p[..., 0, :], arrays.pp_k, arrays.pp_length)
    return _assemble(arrays, body, pp)


def tether_damping(arrays: SystemArrays, p: np.ndarray) -> np.ndarray:
    """Viscous damping of the tethers, ``-dT/dp'`` (6x6), at positions p: ``sum d u u^T``.

    The paper's Eq. 47 prints [D_Ri] with a spurious factor 2 (docs/errata.md).
    """
    body = _damping_block(p[..., arrays.tether_mass, :] - arrays.attach, arrays.d)
    pp = _damping_block(p[..., 1, :] - p[..., 0, :], arrays.pp_d) if arrays.has_pp else None
    return _assemble(arrays, body, pp)
