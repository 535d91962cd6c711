"""Attitude kinematics: cross products, the 1-2-3 direction cosines, Euler rates, Kepler.

One job: the geometry of frames and angles that the equations of motion, the linearization
and the simulator share (paper Eqs. 34–37).  The body frame F_R is reached from the orbital
frame F_O by the 1-2-3 Euler angles ``theta``; ``Omega`` is the angular velocity of F_R
relative to F_O, resolved in F_R.  (The body's *inertial* angular velocity is
``w_R = Omega - nu' C_RO e2``, Eq. 36, with ``nu'`` the orbit's true-anomaly rate.)

Every function broadcasts over leading batch dimensions (the last axis holds the three
components) and lets complex arguments pass through unchanged (no ``abs``, no conjugation),
so that the tests can differentiate through them by complex step.

Examples
--------
>>> import numpy as np
>>> theta = np.array([0.1, -0.2, 0.3])
>>> omega = np.array([1e-3, 2e-3, -5e-4])
>>> bool(np.allclose(angular_velocity(theta, euler_rates(theta, omega)), omega))
True
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "E2",
    "E3",
    "angular_velocity",
    "coordinates_from_states",
    "cross",
    "dcm_123",
    "dot",
    "euler_123_from_dcm",
    "euler_rate_matrix",
    "euler_rate_matrix_dot",
    "euler_rates",
    "kepler_true_anomaly",
    "skew",
    "state_from_coordinates",
]

#: Unit vector e2 (orbit normal direction of F_O: the pitch axis at equilibrium).
E2 = np.array([0.0, 1.0, 0.0])
#: Unit vector e3 (nadir direction of F_O).
E3 = np.array([0.0, 0.0, 1.0])


def skew(v: np.ndarray) -> np.ndarray:
    """The cross-product matrix ``v^x`` (``v^x u = v x u``) of vectors ``v`` of shape (..., 3).

    Parameters
    ----------
    v : array_like, shape (..., 3)

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)

    Examples
    --------
    >>> import numpy as np
    >>> skew(np.array([1.0, 2.0, 3.0])) @ np.array([0.0, 0.0, 1.0])
    array([ 2., -1.,  0.])
    """
    v = np.asarray(v)
    z = np.zeros_like(v[..., 0])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack(
        [np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2
    )


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` along the last axis, broadcast over the leading ones.

    Written out component by component: :func:`numpy.cross` is slow on small arrays.

    Parameters
    ----------
    a, b : numpy.ndarray, shape (..., 3)

    Returns
    -------
    numpy.ndarray, shape (..., 3)

    Examples
    --------
    >>> import numpy as np
    >>> cross(np.array([1.0, 0.0, 0.0]), np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    array([[ 0.,  0.,  1.],
           [ 0., -1.,  0.]])
    """
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        -1,
    )


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a . b`` along the last axis (no conjugation: complex arguments pass through).

    For 3-vectors it is written out, ``a1 b1 + a2 b2 + a3 b3`` (the same sum, to the bit, as
    :func:`numpy.sum` over the axis, and several times faster on small batched arrays).

    Examples
    --------
    >>> import numpy as np
    >>> float(dot(np.array([1.0, 2.0, 3.0]), np.array([4.0, 5.0, 6.0])))
    32.0
    """
    a = np.asarray(a)
    b = np.asarray(b)
    if a.shape[-1:] == (3,) and b.shape[-1:] == (3,):
        return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]
    return np.sum(a * b, axis=-1)


def dcm_123(theta: np.ndarray) -> np.ndarray:
    """Direction cosine matrix C_RO of Eq. 34 (F_O components -> F_R components).

    Parameters
    ----------
    theta : array_like, shape (..., 3)
        The 1-2-3 Euler angles of F_R relative to F_O [rad].

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Its columns are e1, e2, e3 of F_O resolved in F_R (column 3: nadir, o3).

    Examples
    --------
    >>> import numpy as np
    >>> bool(np.allclose(dcm_123(np.zeros(3)), np.eye(3)))
    True
    >>> C = dcm_123(np.array([0.0, 0.0, np.pi / 2]))   # a quarter turn in yaw
    >>> C @ np.array([1.0, 0.0, 0.0])
    array([ 6.123234e-17, -1.000000e+00,  0.000000e+00])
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


def euler_123_from_dcm(C: np.ndarray) -> np.ndarray:
    """The 1-2-3 Euler angles ``theta`` of a direction cosine matrix ``C = C_RO(theta)``.

    The inverse of :func:`dcm_123` (Eq. 34): ``theta2 = asin(C31)``,
    ``theta1 = atan2(-C32, C33)``, ``theta3 = atan2(-C21, C11)``.  Of the two angle triples
    that give the same ``C``, the one with ``theta2`` in [-pi/2, pi/2] is returned, the other
    two angles in (-pi, pi].  Singular at ``theta2 = +-pi/2`` (gimbal lock), where only
    ``theta1 +- theta3`` is determined.

    Parameters
    ----------
    C : array_like, shape (..., 3, 3)
        A rotation matrix (F_O components -> F_R components).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        [rad].

    Examples
    --------
    >>> import numpy as np
    >>> theta = np.array([[0.1, -0.2, 0.3], [-3.0, 1.5, 2.0]])
    >>> bool(np.allclose(euler_123_from_dcm(dcm_123(theta)), theta, rtol=0, atol=1e-14))
    True
    >>> euler_123_from_dcm(np.eye(3))
    array([0., 0., 0.])
    """
    C = np.asarray(C)
    th2 = np.arcsin(np.clip(C[..., 2, 0], -1.0, 1.0))
    th1 = np.arctan2(-C[..., 2, 1], C[..., 2, 2])
    th3 = np.arctan2(-C[..., 1, 0], C[..., 0, 0])
    out = np.stack([th1, th2, th3], -1) + 0.0  # (+ 0.0: no negative zeros)
    return np.where(out <= -np.pi, out + 2.0 * np.pi, out)  # (-pi, pi]


def euler_rate_matrix(theta: np.ndarray) -> np.ndarray:
    """[Pi] of Eq. 35: ``Omega = Pi(theta) theta'`` (F_R components).

    Parameters
    ----------
    theta : array_like, shape (..., 3)
        1-2-3 Euler angles [rad].

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)

    Examples
    --------
    >>> import numpy as np
    >>> bool(np.allclose(euler_rate_matrix(np.zeros(3)), np.eye(3)))
    True
    """
    t = np.asarray(theta)
    c2, c3 = np.cos(t[..., 1]), np.cos(t[..., 2])
    s2, s3 = np.sin(t[..., 1]), np.sin(t[..., 2])
    z = np.zeros_like(c2)
    o = np.ones_like(c2)
    return np.stack(
        [np.stack([c2 * c3, s3, z], -1), np.stack([-c2 * s3, c3, z], -1), np.stack([s2, z, o], -1)],
        -2,
    )


def euler_rate_matrix_dot(theta: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
    """The time derivative of [Pi] (Eq. 35) along a motion with angles ``theta`` and rates
    ``theta_dot``: ``d/dt Pi(theta) = sum_k dPi/dtheta_k theta_k'`` (used in Eq. 37).

    Parameters
    ----------
    theta, theta_dot : array_like, shape (..., 3)
        Euler angles [rad] and their rates [rad/s].

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)

    Examples
    --------
    >>> import numpy as np
    >>> theta, rate = np.array([0.1, 0.2, 0.3]), np.array([0.0, 1.0, -2.0])
    >>> h = 1e-30   # complex step
    >>> numeric = euler_rate_matrix(theta + 1j * h * rate).imag / h
    >>> bool(np.allclose(euler_rate_matrix_dot(theta, rate), numeric, rtol=1e-14, atol=0))
    True
    """
    theta = np.asarray(theta)
    th_d = np.asarray(theta_dot)
    c2, c3 = np.cos(theta[..., 1]), np.cos(theta[..., 2])
    s2, s3 = np.sin(theta[..., 1]), np.sin(theta[..., 2])
    d2, d3 = th_d[..., 1], th_d[..., 2]
    z = 0.0 * d2
    return np.stack(
        [
            np.stack([-s2 * c3 * d2 - c2 * s3 * d3, c3 * d3, z], -1),
            np.stack([s2 * s3 * d2 - c2 * c3 * d3, -s3 * d3, z], -1),
            np.stack([c2 * d2, z, z], -1),
        ],
        -2,
    )


def euler_rates(theta: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Euler-angle rates from the relative angular velocity: ``theta' = Pi(theta)^-1 Omega``.

    The inverse of [Pi] below Eq. 35, written out; singular where ``cos(theta2) = 0`` (the
    1-2-3 angles' gimbal lock).

    Parameters
    ----------
    theta : array_like, shape (..., 3)
        1-2-3 Euler angles of F_R relative to F_O [rad].
    omega : array_like, shape (..., 3)
        Angular velocity of F_R relative to F_O, in F_R [rad/s] (``Omega``; for the body's
        inertial rate ``w_R`` add ``nu' C_RO e2`` first, Eq. 36).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``theta'`` [rad/s].

    See Also
    --------
    angular_velocity : the inverse map.

    Examples
    --------
    >>> import numpy as np
    >>> euler_rates(np.zeros(3), np.array([1.0, 2.0, 3.0]))
    array([1., 2., 3.])
    >>> theta = np.array([[0.1, 0.2, 0.3], [0.0, -1.0, 2.0]])     # a batch of two
    >>> omega = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    >>> bool(np.allclose(angular_velocity(theta, euler_rates(theta, omega)), omega))
    True
    """
    theta = np.asarray(theta)
    omega = np.asarray(omega)
    c2, c3 = np.cos(theta[..., 1]), np.cos(theta[..., 2])
    s3, t2 = np.sin(theta[..., 2]), np.tan(theta[..., 1])
    w1, w2, w3 = omega[..., 0], omega[..., 1], omega[..., 2]
    return np.stack(
        [(c3 * w1 - s3 * w2) / c2, s3 * w1 + c3 * w2, -c3 * t2 * w1 + s3 * t2 * w2 + w3], -1
    )


def angular_velocity(theta: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
    """The relative angular velocity from Euler rates: ``Omega = Pi(theta) theta'`` (Eq. 35).

    Parameters
    ----------
    theta, theta_dot : array_like, shape (..., 3)
        1-2-3 Euler angles of F_R relative to F_O [rad] and their rates [rad/s].

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``Omega`` in F_R [rad/s] (the body's inertial rate is ``Omega - nu' C_RO e2``,
        Eq. 36).

    See Also
    --------
    euler_rates : the inverse map.

    Examples
    --------
    >>> import numpy as np
    >>> angular_velocity(np.array([0.0, np.pi / 2, 0.0]), np.array([1.0, 0.0, 0.0]))
    array([6.123234e-17, 0.000000e+00, 1.000000e+00])
    """
    theta_dot = np.asarray(theta_dot)
    return (euler_rate_matrix(theta) @ theta_dot[..., None])[..., 0]


def state_from_coordinates(q: np.ndarray, qdot: np.ndarray, nu_dot: float) -> np.ndarray:
    """The state ``Y`` (18,) from coordinates ``q`` (9,) and their rates ``q'`` (9,).

    ``nu_dot`` is the orbit rate nu' [rad/s] at that instant (Eq. 36).

    Examples
    --------
    >>> import numpy as np
    >>> Y = state_from_coordinates(np.zeros(9), np.zeros(9), 2.0)
    >>> Y[0:3]                          # at rest in F_O: w_R = -nu' e2
    array([ 0., -2.,  0.])
    """
    theta = q[0:3]
    w = euler_rate_matrix(theta) @ qdot[0:3] - nu_dot * dcm_123(theta)[:, 1]
    return np.concatenate([w, qdot[3:9], theta, q[3:9]])


def coordinates_from_states(Y: np.ndarray, nu_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates ``q`` and rates ``q'`` (N, 9) of states ``Y`` (N, 18).

    ``nu_dot`` (N,) is the orbit rate nu' [rad/s] at each state (Eq. 36).

    Examples
    --------
    >>> import numpy as np
    >>> Y = state_from_coordinates(np.zeros(9), np.r_[0.0, 0.1, 0.0, np.zeros(6)], 1.0)
    >>> q, qdot = coordinates_from_states(Y[None], np.array([1.0]))
    >>> qdot[0, 0:3]
    array([0. , 0.1, 0. ])
    """
    theta = Y[:, 9:12]
    C = dcm_123(theta)
    omega = Y[:, 0:3] + nu_dot[:, None] * C[:, :, 1]
    q = np.concatenate([theta, Y[:, 12:18]], 1)
    qdot = np.concatenate([euler_rates(theta, omega), Y[:, 3:9]], 1)
    return q, qdot


def _kepler_scalar(M: float, e: float) -> float:
    """:func:`kepler_true_anomaly` of one float, in plain floats (the same iteration and
    stopping rule; ~20x faster than numpy on a scalar)."""
    E = M + e * math.sin(M)
    for _ in range(50):
        dE = (E - e * math.sin(E) - M) / (1.0 - e * math.cos(E))
        E = E - dE
        if abs(dE) < 1e-15 * (1.0 + abs(E)):
            break
    return 2.0 * math.atan2(math.sqrt(1.0 + e) * math.sin(E / 2),
                            math.sqrt(1.0 - e) * math.cos(E / 2))


def kepler_true_anomaly(mean_anomaly: np.ndarray, e: float) -> np.ndarray:
    """True anomaly from mean anomaly by Newton's method on Kepler's equation.

    Converges to machine precision for 0 <= e < 1 (start at E = M + e sin M, at most 50
    iterations; typically 3–6).

    Parameters
    ----------
    mean_anomaly : array_like
        ``M = w_c t`` [rad] (t = 0 at periapsis).
    e : float
        Eccentricity, 0 <= e < 1.

    Returns
    -------
    numpy.ndarray
        True anomaly ``nu`` [rad], of the shape of ``mean_anomaly``.

    Examples
    --------
    >>> import numpy as np
    >>> round(float(kepler_true_anomaly(np.pi / 2, 0.0)), 12)
    1.570796326795
    >>> bool(np.isclose(kepler_true_anomaly(np.pi, 0.5), np.pi))   # apoapsis
    True
    """
    if isinstance(mean_anomaly, float) and e != 0.0:  # one time (the ODE right-hand sides)
        return np.float64(_kepler_scalar(mean_anomaly, float(e)))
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
