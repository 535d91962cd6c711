"""The kernels of Eq. 54, batched: its six matrices, the mass inverse, the state matrix.

One job: the linearized equations of motion at the nadir-pointing equilibrium,

    M0 dq'' + (G + D) dq' + (K + C + g) dq = 0,    dq = (dtheta, dp1, dp2),

as arrays.  Each matrix is assembled from the closed-form expressions of the paper (Eqs.
42–54) with its misprints corrected (docs/errata.md): the tether blocks of Eq. 47 without the
spurious factor 2, and the rate terms of Eqs. 48–49 multiplying dtheta'.  The tests check
every matrix against a complex-step linearization of
:class:`gyricstab.core.dynamics.EquationsOfMotion`.

:func:`eq54_matrices` works on a whole batch of systems at once (the sweeps use it);
:func:`gyricstab.analysis.linearize.linearize` wraps one system into a
:class:`~gyricstab.analysis.linearize.LinearizedSystem`.  :data:`COORDINATES` and
:data:`STATE_NAMES` name the coordinates and the first-order states for every layer above.

Examples
--------
>>> import numpy as np
>>> from gyricstab.core.arrays import SystemArrays
>>> from gyricstab.core.eq53 import solve_positions
>>> from gyricstab.model.presets import plate_antenna
>>> a = SystemArrays.from_system(plate_antenna(length=120.0, width=80.0))
>>> p, *_ = solve_positions(a, [[0, 0, 300.0], [0, 0, -300.0]])
>>> m = eq54_matrices(a, p)
>>> A = state_matrix(m["elastic"] + m["centrifugal"] + m["gravity"], m["gyric"] + m["damping"],
...                  mass_inverse=mass_inverse(a, p))
>>> A.shape, bool(np.linalg.eigvals(A).real.max() < 0)
((18, 18), True)
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .arrays import SystemArrays, system_inertia
from .dynamics import solve_mass
from .kinematics import (
    E2,
    E3,
    angular_velocity,
    dcm_123,
    euler_123_from_dcm,
    euler_rate_matrix,
    euler_rates,
    skew,
)
from .tethers import tether_damping, tether_stiffness

__all__ = [
    "COORDINATES",
    "STATE_NAMES",
    "absolute_state",
    "eq54_damping",
    "eq54_matrices",
    "eq54_relative",
    "mass_inverse",
    "relative_state",
    "relative_state_map",
    "relative_to_absolute",
    "rotate_positions",
    "rotated_arrays",
    "state_matrix",
]

#: Names of the 9 generalized coordinates dq, in order [rad, rad, rad, m x 6].
COORDINATES: tuple[str, ...] = (
    "theta1", "theta2", "theta3", "p1_x", "p1_y", "p1_z", "p2_x", "p2_y", "p2_z",
)

#: Names of the 18 first-order states x = (dq, dq'): the coordinates, then their rates
#: (``theta1_dot`` .. ``p2_z_dot``).
STATE_NAMES: tuple[str, ...] = COORDINATES + tuple(f"{c}_dot" for c in COORDINATES)

_E2X = skew(E2)
_E3X = skew(E3)
_EYE = np.eye(3)
_EYE9 = np.eye(9)


def _blocks(a11, a1i, ai1, aij) -> np.ndarray:
    """Assemble a (..., 9, 9) matrix from its attitude/end-mass blocks.

    a11 (..., 3, 3); a1i, ai1 (..., 2, 3, 3) over i; aij (..., 2, 2, 3, 3).
    """
    shape = a11.shape[:-2]
    out = np.zeros((*shape, 9, 9), dtype=np.result_type(a11, a1i, ai1, aij))
    out[..., 0:3, 0:3] = a11
    for i in range(2):
        r = slice(3 + 3 * i, 6 + 3 * i)
        out[..., 0:3, r] = a1i[..., i, :, :]
        out[..., r, 0:3] = ai1[..., i, :, :]
        for j in range(2):
            out[..., r, 3 + 3 * j : 6 + 3 * j] = aij[..., i, j, :, :]
    return out


def eq54_matrices(arrays: SystemArrays, p: np.ndarray, tensions=None) -> dict[str, np.ndarray]:
    """The six matrices of Eq. 54 at end-mass positions ``p`` (..., 2, 3), batched.

    Parameters
    ----------
    arrays : SystemArrays
        One system or a batch; w_c is ``arrays.rate`` (the orbit is taken as circular).
    p : array (..., 2, 3)
        End-mass positions [m, F_R]; they should be an equilibrium (then C and g are
        symmetric and G skew), e.g. from :func:`gyricstab.core.eq53.solve_positions`.
    tensions : array (..., n_tethers), optional
        The tensions there [N], internal order: the elastic block is then built from them
        (:func:`~gyricstab.core.tethers.tether_stiffness`), as accurate as they are, for
        stiff tethers whose ``1 - l/s`` in double is not.

    Returns
    -------
    dict of str to numpy.ndarray
        Keys ``mass, gyric, damping, elastic, centrifugal, gravity`` (M0, G, D, K, C, g),
        each of shape (..., 9, 9), SI units on dq = (dtheta [rad], dp1 [m], dp2 [m]).

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.core.arrays import SystemArrays
    >>> from gyricstab.core.eq53 import solve_positions
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.stack([SystemArrays.from_system(plate_antenna(rate=r))
    ...                         for r in (1.0, 2.0)])
    >>> p, *_ = solve_positions(a, [[0, 0, 300.0], [0, 0, -300.0]])
    >>> m = eq54_matrices(a, p)
    >>> m["gyric"].shape, bool(np.allclose(m["gyric"], -np.swapaxes(m["gyric"], -1, -2)))
    ((2, 9, 9), True)
    """
    w = arrays.rate[..., None, None]
    w4 = arrays.rate[..., None, None, None]
    mu = arrays.reduced_masses
    I = system_inertia(arrays, p)
    c = np.einsum("...ij,...jk->...ik", mu, p)  # (..., 2, 3)
    cx = skew(c)  # (..., 2, 3, 3)
    mu_blk = mu[..., :, :, None, None]  # (..., 2, 2, 1, 1)

    # M0: Eq. 52
    mass = _blocks(I, cx, -cx, mu_blk * _EYE)

    # G: Eq. 54
    Ie2 = I @ E2
    g11 = w * (skew(Ie2) - I @ _E2X - _E2X @ I)
    c2 = c[..., 1][..., None, None]  # e2^T c_i
    g1i = 2.0 * w4 * (c2 * _EYE - E2[:, None] * c[..., None, :])
    e2x_c = np.einsum("kl,...il->...ik", _E2X, c)  # e2^x c_i
    gi1 = w4 * (_E2X @ cx + cx @ _E2X + skew(e2x_c))
    gij = -2.0 * w4[..., None] * mu_blk * _E2X
    gyric = _blocks(g11, g1i, gi1, gij)

    # C: Eq. 54 (centrifugal)
    w2 = w**2
    w2_4 = w4**2
    c11 = -w2 * ((skew(Ie2) - _E2X @ I) @ _E2X)
    c1i = -w2_4 * (e2x_c[..., :, None] * E2[None, :] + c2 * _E2X)
    ci1 = -w2_4 * ((_E2X @ cx + skew(e2x_c)) @ _E2X)
    cij = w2_4[..., None] * mu_blk * (_E2X @ _E2X)
    centrifugal = _blocks(c11, c1i, ci1, cij)

    # g: Eq. 54 (gravity gradient)
    Ie3 = I @ E3
    c3 = c[..., 2][..., None, None]  # e3^T c_i
    e3x_c = np.einsum("kl,...il->...ik", _E3X, c)
    q11 = 3.0 * w2 * ((skew(Ie3) - _E3X @ I) @ _E3X)
    q1i = 3.0 * w2_4 * (e3x_c[..., :, None] * E3[None, :] + c3 * _E3X)
    qi1 = -3.0 * w2_4 * ((E3[:, None] * c[..., None, :] + c3 * _EYE) @ _E3X)
    qij = w2_4[..., None] * mu_blk * (_EYE - 3.0 * np.outer(E3, E3))
    gravity = _blocks(q11, q1i, qi1, qij)

    elastic = np.zeros((*I.shape[:-2], 9, 9))
    elastic[..., 3:, 3:] = tether_stiffness(arrays, p, tensions)
    damping = eq54_damping(arrays, p)
    return {
        "mass": mass, "gyric": gyric, "damping": damping, "elastic": elastic,
        "centrifugal": centrifugal, "gravity": gravity,
    }


def eq54_damping(arrays: SystemArrays, p: np.ndarray, attitude=None) -> np.ndarray:
    """D of Eq. 54 alone, the one matrix that the tethers' damping enters (the equilibrium
    and the other five do not depend on it): ``eq54_matrices(arrays, p)["damping"]``, or with
    ``attitude``, ``eq54_relative(arrays, attitude, p)["damping"]``, bit for bit.

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.core.arrays import SystemArrays
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna(damping=10.0))
    >>> p = np.array([[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]])
    >>> bool(np.array_equal(eq54_damping(a, p), eq54_matrices(a, p)["damping"]))
    True
    """
    if attitude is not None and np.asarray(attitude, dtype=float).any():
        arrays, p = rotated_arrays(arrays, attitude), rotate_positions(attitude, p)
    damping = np.zeros((*np.shape(p)[:-2], 9, 9))
    damping[..., 3:, 3:] = tether_damping(arrays, p)
    return damping


def rotated_arrays(arrays: SystemArrays, attitude) -> SystemArrays:
    """The same system described in the body-fixed frame F_R' that is F_O at the attitude.

    With ``C = C_RO(attitude)`` (Eq. 34) a vector's components go as ``x' = C^T x``: the
    body inertia becomes ``C^T I_R C`` and the attachment points ``C^T a``; everything else
    (masses, tethers, orbit) is unchanged.  Eqs. 24–39 are written in a body-fixed frame and
    hold in any constant one, so at a relative equilibrium with attitude ``theta0`` the
    rotated system is an ordinary nadir-aligned design at its own Eq. 53 equilibrium
    (``theta' = 0``, positions :func:`rotate_positions`).

    Parameters
    ----------
    arrays : SystemArrays
    attitude : array (..., 3)
        1-2-3 Euler angles of F_R relative to F_O [rad] (broadcast with the batch).

    Returns
    -------
    SystemArrays

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna(length=120.0, width=80.0))
    >>> r = rotated_arrays(a, np.array([0.0, 0.0, np.pi / 2]))     # a quarter-turn in yaw
    >>> np.diag(r.body_inertia).round(3), r.attach[0].round(12) + 0.0
    (array([1200000.   ,  533333.333, 1733333.333]), array([-40.,  60.,   0.]))
    """
    C = dcm_123(attitude)
    inertia = np.einsum("...ki,...kl,...lj->...ij", C, arrays.body_inertia, C)
    attach = np.einsum("...ki,...tk->...ti", C, arrays.attach)
    return dataclasses.replace(arrays, body_inertia=inertia, attach=attach)


def rotate_positions(attitude, p: np.ndarray) -> np.ndarray:
    """End-mass positions in F_R': ``p' = C_RO(attitude)^T p`` (..., 2, 3) [m].

    Examples
    --------
    >>> import numpy as np
    >>> p = np.array([[1.0, 0.0, 300.0], [0.0, 0.0, -300.0]])
    >>> rotate_positions(np.array([0.0, 0.0, np.pi / 2]), p).round(12) + 0.0
    array([[   0.,    1.,  300.],
           [   0.,    0., -300.]])
    """
    return np.einsum("...ki,...mk->...mi", dcm_123(attitude), p)


def eq54_relative(arrays: SystemArrays, attitude, p, tensions=None) -> dict[str, np.ndarray]:
    """Eq. 54 about a relative equilibrium at any attitude, in coordinates relative to it.

    The coordinates are ``dq = (dtheta', dp1', dp2')``: the 1-2-3 Euler angles of the
    body-fixed frame F_R' (:func:`rotated_arrays`: F_R' is F_O at the equilibrium) relative to
    F_O, and the end-mass displacements in F_R' components.  The matrices are
    :func:`eq54_matrices` of the rotated system at ``p' = C^T p``; they are the exact
    linearization of the nonlinear equations in those coordinates (the equations are
    covariant under a constant change of body frame) and have the symmetry of Eq. 54 (M, D,
    K, C, g symmetric, G skew).  At ``attitude = 0`` they are :func:`eq54_matrices` itself.
    The map to the absolute coordinates is :func:`relative_to_absolute`.

    Parameters
    ----------
    arrays : SystemArrays
    attitude : array (..., 3)
        The equilibrium attitude theta0 [rad].
    p : array (..., 2, 3)
        The equilibrium positions [m, F_R].
    tensions : array (..., n_tethers), optional
        The tensions there [N] (see :func:`eq54_matrices`).

    Returns
    -------
    dict of str to numpy.ndarray
        As :func:`eq54_matrices`.

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.core.eq53 import solve_relative_equilibrium
    >>> from gyricstab.model.presets import plate_antenna
    >>> body = [[6e5, 0.0, 2e4], [0.0, 1.2e6, 0.0], [2e4, 0.0, 1.7e6]]
    >>> a = SystemArrays.from_system(plate_antenna().replace("body.inertia", body))
    >>> sol = solve_relative_equilibrium(a, [[0, 0, 300.0], [0, 0, -300.0]])
    >>> m = eq54_relative(a, sol.attitude, sol.p, sol.tensions)
    >>> M = m["mass"]
    >>> bool(np.abs(M - M.T).max() <= 1e-15 * np.abs(M).max()), float(M[0, 2])  # I'13 = 0
    (True, 0.0)
    """
    attitude = np.asarray(attitude, dtype=float)
    if not attitude.any():
        return eq54_matrices(arrays, p, tensions)
    return eq54_matrices(rotated_arrays(arrays, attitude), rotate_positions(attitude, p),
                         tensions)


def relative_to_absolute(attitude) -> tuple[np.ndarray, np.ndarray]:
    """``(T, R)`` (..., 9, 9): ``dq = T dq'`` and the equations' rows ``res = R res'``.

    ``dq = (dtheta, dp1, dp2)`` are the package's absolute coordinates (Euler angles of F_R
    relative to F_O, positions in F_R), ``dq'`` those of :func:`eq54_relative`.  From
    ``C_RO(theta) = C0 C_R'O(theta')`` and ``dC = -[Pi dtheta]^x C`` (Eq. 35),
    ``Pi(theta0) dtheta = C0 dtheta'`` at ``theta' = 0``, and ``dp = C0 dp'``:
    ``T = blockdiag(Pi(theta0)^-1 C0, C0, C0)``; the rows (F_R components of torques and
    forces) go as ``R = blockdiag(C0, C0, C0)``.  So a linearization in the absolute
    coordinates, ``(M, G + D, K + C + g)``, gives the relative one as ``R^T (.) T``: not a
    congruence (``T != R``), which is why the absolute one is not symmetric.

    Parameters
    ----------
    attitude : array (..., 3)
        theta0 [rad]; ``cos(theta2) != 0``.

    Examples
    --------
    >>> import numpy as np
    >>> T, R = relative_to_absolute(np.zeros(3))
    >>> bool(np.array_equal(T, np.eye(9)) and np.array_equal(R, np.eye(9)))
    True
    """
    attitude = np.asarray(attitude, dtype=float)
    C = dcm_123(attitude)
    Pi = euler_rate_matrix(attitude)
    shape = C.shape[:-2]
    T = np.zeros((*shape, 9, 9))
    R = np.zeros((*shape, 9, 9))
    T[..., 0:3, 0:3] = np.linalg.solve(Pi, C)
    for b in range(3):
        R[..., 3 * b:3 * b + 3, 3 * b:3 * b + 3] = C
        if b:
            T[..., 3 * b:3 * b + 3, 3 * b:3 * b + 3] = C
    return T, R


def relative_state_map(attitude, rate: float) -> np.ndarray:
    """``Phi`` (18 x 18) with ``dY = Phi x``: relative first-order states to the nonlinear ones.

    ``x = (dq', dq'_dot)`` are the states of Eq. 54 in the coordinates of
    :func:`eq54_relative`; ``Y = (w_R, p1', p2', theta, p1, p2)`` the state of
    :class:`~gyricstab.core.dynamics.EquationsOfMotion`.  At the equilibrium (attitude
    theta0, ``C0 = C_RO(theta0)``, ``o2 = C0 e2``, circular orbit of rate w_c):
    ``dtheta = Pi(theta0)^-1 C0 dtheta'``, ``dp = C0 dp'``, ``dp_dot = C0 dp'_dot`` and, from
    ``w_R = C0 Pi(theta') theta'_dot - w_c C_RO(theta) e2`` with ``do2 = o2 x C0 dtheta'``,
    ``dw_R = C0 dtheta'_dot - w_c [o2 x] C0 dtheta'``.  The linearization of the nonlinear
    equations is ``Phi^-1 (dY'/dY) Phi`` (the tests hold it to the state matrix).

    Examples
    --------
    >>> import numpy as np
    >>> Phi = relative_state_map(np.zeros(3), 2.0)
    >>> Phi[0:3, 0:3]                     # dw_R = dtheta_dot - w_c e2 x dtheta
    array([[ 0.,  0., -2.],
           [ 0.,  0.,  0.],
           [ 2.,  0.,  0.]])
    """
    attitude = np.asarray(attitude, dtype=float)
    C0 = dcm_123(attitude)
    Phi = np.zeros((18, 18))
    Phi[0:3, 0:3] = -float(rate) * skew(C0[:, 1]) @ C0
    Phi[0:3, 9:12] = C0
    for b in range(2):
        Phi[3 + 3 * b:6 + 3 * b, 12 + 3 * b:15 + 3 * b] = C0
        Phi[12 + 3 * b:15 + 3 * b, 3 + 3 * b:6 + 3 * b] = C0
    Phi[9:12, 0:3] = np.linalg.solve(euler_rate_matrix(attitude), C0)
    return Phi


def absolute_state(attitude, positions, x, nu_dot: float) -> np.ndarray:
    """The nonlinear state ``Y`` (18,) of a relative state ``x = (dq', dq'_dot)`` (18,), exactly.

    ``C_RO(theta) = C0 C_R'O(dtheta')``, ``p = p0 + C0 dp'``, ``p_dot = C0 dp'_dot`` (rates
    seen in the body), ``w_R = C0 Pi(dtheta') dtheta'_dot - nu' C_RO(theta) e2`` (Eqs.
    35–36), with ``C0 = C_RO(attitude)`` and ``nu'`` the orbit rate at that instant.
    :func:`relative_state` is the inverse.

    Parameters
    ----------
    attitude : array (3,)
        The equilibrium attitude theta0 [rad].
    positions : array (2, 3)
        The equilibrium positions [m, F_R].
    x : array (18,)
        ``(dtheta', dp1', dp2', dtheta'_dot, dp1'_dot, dp2'_dot)``.
    nu_dot : float
        [rad/s].

    Examples
    --------
    >>> import numpy as np
    >>> th0, p0 = np.array([0.1, -0.2, 0.7]), np.array([[1.0, 2.0, 300.0], [0.0, 0.0, -290.0]])
    >>> x = np.linspace(-1e-3, 1e-3, 18)
    >>> Y = absolute_state(th0, p0, x, 1.1)
    >>> bool(np.allclose(relative_state(th0, p0, Y[None], np.array([1.1]))[0], x, rtol=0,
    ...                  atol=1e-13))      # (the positions: to rounding of 300 m)
    True
    """
    attitude = np.asarray(attitude, dtype=float)
    C0 = dcm_123(attitude)
    x = np.asarray(x, dtype=float)
    if x[0:3].any():
        C = C0 @ dcm_123(x[0:3])
        theta = euler_123_from_dcm(C)
    else:  # the equilibrium attitude itself, to the bit
        C, theta = C0, attitude.copy()
    omega = C0 @ angular_velocity(x[0:3], x[9:12])
    w = omega - nu_dot * C[:, 1]
    p = np.asarray(positions, dtype=float).ravel() + np.kron(np.eye(2), C0) @ x[3:9]
    pdot = np.kron(np.eye(2), C0) @ x[12:18]
    return np.concatenate([w, pdot, theta, p])


def relative_state(attitude, positions, Y, nu_dot) -> np.ndarray:
    """The relative states ``x`` (N, 18) of nonlinear states ``Y`` (N, 18), exactly.

    The inverse of :func:`absolute_state`; ``nu_dot`` (N,) is the orbit rate at each state.

    Examples
    --------
    >>> import numpy as np
    >>> Y = absolute_state(np.zeros(3), np.zeros((2, 3)), np.r_[1e-3, np.zeros(17)], 1.0)
    >>> relative_state(np.zeros(3), np.zeros((2, 3)), Y[None], np.ones(1))[0, :3]
    array([0.001, 0.   , 0.   ])
    """
    C0 = dcm_123(np.asarray(attitude, dtype=float))
    Y = np.asarray(Y, dtype=float)
    C = dcm_123(Y[:, 9:12])
    rel = np.swapaxes(C0, -1, -2) @ C  # C_R'O
    dtheta = euler_123_from_dcm(rel)
    omega = Y[:, 0:3] + np.asarray(nu_dot)[:, None] * C[:, :, 1]  # Omega in F_R
    omega_rel = omega @ C0  # C0^T Omega, F_R'
    dp = (Y[:, 12:18] - np.asarray(positions, dtype=float).ravel()).reshape(-1, 2, 3) @ C0
    dpdot = Y[:, 3:9].reshape(-1, 2, 3) @ C0
    n = len(Y)
    return np.concatenate([dtheta, dp.reshape(n, 6), euler_rates(dtheta, omega_rel),
                           dpdot.reshape(n, 6)], 1)


def mass_inverse(arrays: SystemArrays, p: np.ndarray) -> np.ndarray:
    """M0^-1 (..., 9, 9) from the factorization M0 = S^T blockdiag(I_R, mu (x) 1) S.

    :func:`gyricstab.core.dynamics.solve_mass` applied to the identity.  As accurate as I_R
    and mu are conditioned, however small I_R is against the system inertia (then M0 itself
    is badly conditioned: its attitude Schur complement is I_R).

    Parameters
    ----------
    arrays : SystemArrays
        One system or a batch.
    p : array (..., 2, 3)
        End-mass positions [m, F_R].

    Returns
    -------
    numpy.ndarray (..., 9, 9)

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.core.arrays import SystemArrays
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna())
    >>> p = np.array([[0.0, 0.0, 290.0], [0.0, 0.0, -290.0]])
    >>> M0 = eq54_matrices(a, p)["mass"]
    >>> bool(np.abs(mass_inverse(a, p) @ M0 - np.eye(9)).max() < 1e-10)
    True
    """
    p = np.asarray(p)
    IR_inv = np.linalg.inv(arrays.body_inertia)[..., None, :, :]
    mu_inv = np.linalg.inv(arrays.reduced_masses)[..., None, :, :]
    # row j of the solve is M0^-1 e_j, i.e. column j of M0^-1
    return np.swapaxes(solve_mass(p[..., None, :, :], _EYE9, IR_inv, mu_inv), -1, -2)


def state_matrix(stiffness, rate_matrix, mass_inverse=None, mass=None) -> np.ndarray:
    """The first-order state matrix ``A = [[0, 1], [-M^-1 K, -M^-1 (G + D)]]`` on ``(q, q')``.

    The one place the first-order form of ``M q'' + (G + D) q' + K q = 0`` is assembled.
    ``M^-1`` is given (``mass_inverse``, e.g. the structured inverse of
    :func:`mass_inverse`), or ``M`` itself (``mass``: then ``M^-1 [K, G + D]`` by one
    :func:`numpy.linalg.solve`), or neither: ``M = 1`` (mass-normalized coordinates).  No
    validation (a kernel); accepts stacks and any size n.

    Parameters
    ----------
    stiffness : array (..., n, n)
        K (for Eq. 54 the total stiffness K + C + g).
    rate_matrix : array (..., n, n)
        G + D, everything that multiplies q'.
    mass_inverse : array (..., n, n), optional
    mass : array (..., n, n), optional

    Returns
    -------
    numpy.ndarray (..., 2n, 2n)

    Examples
    --------
    >>> import numpy as np
    >>> state_matrix([[8.0]], [[0.4]], mass_inverse=[[0.5]]).tolist()
    [[0.0, 1.0], [-4.0, -0.2]]
    >>> state_matrix([[8.0]], [[0.4]], mass=[[2.0]]).tolist()
    [[0.0, 1.0], [-4.0, -0.2]]
    >>> state_matrix(np.eye(2), np.zeros((2, 2))).shape       # M = 1
    (4, 4)
    """
    K = np.asarray(stiffness)
    C = np.asarray(rate_matrix)
    n = K.shape[-1]
    if mass is not None:
        M = np.asarray(mass, dtype=float)
        M, K, C = np.broadcast_arrays(M, np.asarray(K, dtype=float), np.asarray(C, dtype=float))
        lower = -np.linalg.solve(M, np.concatenate([K, C], axis=-1))
        shape = lower.shape[:-2]
        A = np.zeros((*shape, 2 * n, 2 * n))
        A[..., 0:n, n:] = np.eye(n)
        A[..., n:, :] = lower
        return A
    if mass_inverse is not None:
        m_inv = np.asarray(mass_inverse)
        lower_k, lower_c = -m_inv @ K, -m_inv @ C
    else:
        lower_k, lower_c = -K, -C
    shape = np.broadcast_shapes(lower_k.shape[:-2], lower_c.shape[:-2])
    A = np.zeros((*shape, 2 * n, 2 * n))
    A[..., 0:n, n:] = np.eye(n)
    A[..., n:, 0:n] = lower_k
    A[..., n:, n:] = lower_c
    return A
