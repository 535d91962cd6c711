"""Attitude kinematics on plain arrays: Euler-angle rates, and the state ``Y`` against the
coordinates ``(q, q')``.

The state of :mod:`gyricstab.core.dynamics` is ``Y = (w_R, p1', p2', theta, p1, p2)``; the
linear model's coordinates are ``q = (theta, p1, p2)`` [rad, m] with rates
``q' = (theta', p1', p2')``.  They differ only in the attitude rate: Eq. 36,
``w_R = Pi(theta) theta' - nu' C_RO e2``, with ``Pi`` of Eq. 35
(:func:`~gyricstab.core.dynamics.euler_rate_matrix`) and nu' the orbit rate.

Examples
--------
>>> import numpy as np
>>> q = np.r_[0.01, -0.02, 0.03, 1.0, 2.0, 3.0, -1.0, -2.0, -3.0]
>>> qdot = np.r_[1e-3, 2e-3, -3e-3, np.zeros(6)]
>>> Y = state_from_coordinates(q, qdot, 1.0)
>>> q2, qdot2 = coordinates_from_states(Y[None], np.array([1.0]))
>>> bool(np.allclose(q2[0], q) and np.allclose(qdot2[0], qdot, rtol=0, atol=1e-15))
True
"""

from __future__ import annotations

import numpy as np

from .dynamics import dcm_123, euler_rate_matrix

__all__ = ["coordinates_from_states", "euler_rates", "state_from_coordinates"]


def euler_rates(theta: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Euler-angle rates ``theta' = Pi(theta)^-1 Omega`` (the inverse below Eq. 35).

    The same expression as the equations of motion's
    (:class:`~gyricstab.core.dynamics.EquationsOfMotion`); singular at ``cos(theta2) = 0``.

    Parameters
    ----------
    theta : array (..., 3)
        1-2-3 Euler angles of F_R relative to F_O [rad].
    omega : array (..., 3)
        Angular velocity of F_R relative to F_O, in F_R [rad/s].

    Returns
    -------
    ndarray (..., 3)

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.core.dynamics import euler_rate_matrix
    >>> theta, rates = np.array([0.1, 0.2, 0.3]), np.array([1.0, -2.0, 0.5])
    >>> bool(np.allclose(euler_rates(theta, euler_rate_matrix(theta) @ rates), rates))
    True
    """
    c2, c3 = np.cos(theta[..., 1]), np.cos(theta[..., 2])
    s3, t2 = np.sin(theta[..., 2]), np.tan(theta[..., 1])
    w1, w2, w3 = omega[..., 0], omega[..., 1], omega[..., 2]
    return np.stack(
        [(c3 * w1 - s3 * w2) / c2, s3 * w1 + c3 * w2, -c3 * t2 * w1 + s3 * t2 * w2 + w3], -1
    )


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
