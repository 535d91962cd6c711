"""The variational equations ``Phi' = J(t) Phi`` along a periodic motion, and their monodromy.

One job: the linear algebra of Floquet theory on plain arrays.  The physics (``f`` and its
analytic Jacobian ``J = df/dY``) is :class:`~gyricstab.core.fastrhs.FastRHS`; this module
only integrates ``Phi' = J(t) Phi`` and represents ``J(t)`` along one period.

:class:`TrigInterpolant`
    The trigonometric (Fourier) interpolant of samples of a ``T``-periodic array at ``K``
    equispaced times.  Along a smooth periodic motion ``J(t)`` is an analytic periodic
    function, so the interpolant converges geometrically in ``K``: a few dozen samples of
    the Jacobian represent it to rounding, and every later evaluation costs one small
    matrix product instead of a Jacobian evaluation.  ``mean()`` is the trapezoidal rule
    over the period, spectrally accurate for periodic integrands (it gives the integrated
    trace of Liouville's formula).
:func:`magnus_monodromy`
    ``Phi(t0 + T, t0)`` as a product of exponentials of the fourth- or sixth-order Magnus
    expansion on Gauss-Legendre nodes.  Each step is the exponential of a matrix: a frozen
    fast oscillation (a stiff tether mode) is propagated exactly, at any step size, with
    neither the step-size limit of an explicit method nor the numerical damping of an
    implicit one; the error comes from the *variation* of ``J`` over a step (order ``h^4``
    or ``h^6``).
:func:`variational_fun`
    The combined system ``(Y, Phi)' = (f(t, Y), J(t, Y) Phi)`` for
    :func:`scipy.integrate.solve_ivp`: the independent (and slower) way to the same matrix.

Examples
--------
A Mathieu oscillator ``x'' + (a + 2 q cos 2t) x = 0`` over its period pi: the multipliers of
``Phi' = J(t) Phi`` have product 1 (Liouville, ``tr J = 0``), and both routes agree.

>>> import numpy as np
>>> from scipy.integrate import solve_ivp
>>> a, q = 1.5, 0.3
>>> def J(t):
...     t = np.atleast_1d(t)
...     out = np.zeros((t.size, 2, 2))
...     out[:, 0, 1] = 1.0
...     out[:, 1, 0] = -(a + 2 * q * np.cos(2 * t))
...     return out
>>> M = magnus_monodromy(J, np.pi, steps=128).matrix
>>> round(float(np.linalg.det(M)), 12)
1.0
>>> ref = solve_ivp(lambda t, z: (J(t)[0] @ z.reshape(2, 2)).ravel(), (0, np.pi),
...                 np.eye(2).ravel(), method="DOP853", rtol=1e-13, atol=1e-14)
>>> bool(np.abs(M - ref.y[:, -1].reshape(2, 2)).max() < 1e-11)
True
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["MagnusResult", "TrigInterpolant", "balancing", "expm_batch", "magnus_monodromy",
           "variational_fun"]

# Gauss-Legendre nodes on [0, 1] and the weights of each order's quadrature
_S3, _S15 = math.sqrt(3.0), math.sqrt(15.0)
_NODES = {4: np.array([0.5 - _S3 / 6.0, 0.5 + _S3 / 6.0]),
          6: np.array([0.5 - _S15 / 10.0, 0.5, 0.5 + _S15 / 10.0])}
_WEIGHTS = {4: np.array([0.5, 0.5]), 6: np.array([5.0, 8.0, 5.0]) / 18.0}


# Pade 13 coefficients and its norm bound theta_13 (Higham 2005, "The scaling and squaring
# method for the matrix exponential revisited", Table 2.3 and Eq. 2.9)
_PADE13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
           1187353796428800.0, 129060195264000.0, 10559470521600.0, 670442572800.0,
           33522128640.0, 1323241920.0, 40840800.0, 960960.0, 16380.0, 182.0, 1.0)
_THETA13 = 5.371920351148152


def balancing(A) -> np.ndarray:
    """The diagonal ``d`` (powers of two) that balances ``A``: ``D^-1 A D``, ``D = diag(d)``,
    has rows and columns of comparable norms (LAPACK ``gebal`` without permutation).

    The exponential of a badly scaled matrix is accurate only to ``eps ||A||``: for the
    variational equations of a tethered antenna (tether rates of 1e4 w_c beside attitude
    rates of w_c) that is an error of 1e-9 in the attitude multipliers of one orbit, which
    balancing brings down to rounding (1e-12).

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[0.0, 1e-4], [-1e4, 0.0]])
    >>> d = balancing(A)
    >>> B = A * (d[None, :] / d[:, None])
    >>> float(np.abs(A).max()), round(float(np.abs(B).max()), 2)
    (10000.0, 1.22)
    >>> bool(np.allclose(np.linalg.eigvals(B), np.linalg.eigvals(A)))
    True
    """
    from scipy.linalg import matrix_balance

    _, (d, _) = matrix_balance(np.asarray(A, dtype=float), permute=False, separate=True)
    return np.asarray(d, dtype=float)


def expm_batch(A) -> np.ndarray:
    """The matrix exponentials of a stack of square matrices (..., n, n).

    Scaling and squaring with the degree-13 Pade approximant (Higham 2005), written on
    numpy's batched ``matmul`` and ``solve``: for the small matrices of the variational
    equations this is one vectorized pass instead of a loop of ``scipy.linalg.expm`` calls
    (whose BLAS threading, on 18 x 18 matrices, can cost a hundred times the arithmetic).
    Each matrix is scaled by its own power of two.

    Examples
    --------
    >>> import numpy as np
    >>> from scipy.linalg import expm
    >>> rng = np.random.default_rng(1)
    >>> A = rng.normal(size=(5, 4, 4)) * np.array([0.01, 1.0, 10.0, 50.0, 200.0])[:, None, None]
    >>> E = expm_batch(A)
    >>> bool(all(np.allclose(E[k], expm(A[k]), rtol=1e-11, atol=0) for k in range(3)))
    True
    """
    A = np.asarray(A, dtype=float)
    shape = A.shape
    n = shape[-1]
    A = A.reshape(-1, n, n)
    norm = np.abs(A).sum(axis=-2).max(axis=-1)  # 1-norm of each
    with np.errstate(divide="ignore"):
        s = np.maximum(0, np.ceil(np.log2(norm / _THETA13))).astype(int)
    s = np.where(norm > 0, s, 0)
    A = A / (2.0 ** s)[:, None, None]
    b = _PADE13
    eye = np.broadcast_to(np.eye(n), A.shape)
    A2 = A @ A
    A4 = A2 @ A2
    A6 = A4 @ A2
    U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2)
             + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * eye)
    V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 \
        + b[0] * eye
    E = np.linalg.solve(V - U, V + U)
    # squaring a step of a violently unstable flow (far along a trial Newton iterate) may
    # overflow: the result is then inf, which the callers read as a failed step
    with np.errstate(over="ignore", invalid="ignore"):
        for r in range(1, int(s.max(initial=0)) + 1):
            sel = s >= r
            E[sel] = E[sel] @ E[sel]
    return E.reshape(shape)


class TrigInterpolant:
    """The trigonometric interpolant of a ``T``-periodic array sampled at ``t_k = k T / K``.

    Parameters
    ----------
    samples : array_like, shape (K, ...)
        Values at ``t_k = t0 + k T / K``, ``k = 0 .. K-1``.
    period : float
        ``T`` [s].
    t0 : float
        Time of the first sample [s].

    Attributes
    ----------
    coefficients : ndarray (K // 2 + 1, ...)
        The one-sided discrete Fourier coefficients ``rfft(samples) / K``.
    period, t0 : float

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(8) * 2 * np.pi / 8
    >>> f = TrigInterpolant(np.cos(t) + 0.5 * np.sin(3 * t), 2 * np.pi)
    >>> bool(abs(f(np.array([0.3]))[0] - (np.cos(0.3) + 0.5 * np.sin(0.9))) < 1e-15)
    True
    >>> round(float(f.mean()), 15)
    0.0
    """

    def __init__(self, samples, period: float, t0: float = 0.0):
        samples = np.asarray(samples, dtype=float)
        K = samples.shape[0]
        self.period = float(period)
        self.t0 = float(t0)
        self.size = K
        self.coefficients = np.fft.rfft(samples, axis=0) / K
        w = np.full(self.coefficients.shape[0], 2.0)
        w[0] = 1.0
        if K % 2 == 0:
            w[-1] = 1.0  # the Nyquist term: real, counted once
        self._weights = w

    def __call__(self, t) -> np.ndarray:
        """Values at times ``t`` (m,): an array (m, ...)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        m = np.arange(self.coefficients.shape[0])
        phase = np.exp(2j * np.pi / self.period * np.outer(t - self.t0, m)) * self._weights
        return np.real(np.tensordot(phase, self.coefficients, axes=1))

    def mean(self) -> np.ndarray:
        """The mean over one period (the trapezoidal rule on the samples)."""
        return np.real(self.coefficients[0]).copy()

    def tail(self) -> float:
        """Largest magnitude of the highest third of the Fourier coefficients, relative to
        the largest coefficient: how far the series has decayed (rounding is ~1e-16)."""
        c = np.abs(self.coefficients).reshape(self.coefficients.shape[0], -1).max(axis=1)
        top = max(1, len(c) // 3)
        scale = c.max()
        return float(c[-top:].max() / scale) if scale > 0 else 0.0


class MagnusResult(NamedTuple):
    """What :func:`magnus_monodromy` returns (a named tuple).

    Examples
    --------
    >>> import numpy as np
    >>> res = magnus_monodromy(lambda t: np.zeros((np.size(t), 1, 1)), 1.0, steps=4)
    >>> res.matrix.tolist(), res.integrated_trace, res.steps
    ([[1.0]], 0.0, 4)
    """

    matrix: np.ndarray
    """``Phi(t0 + T, t0)``."""
    integrated_trace: float
    """The Gauss quadrature of ``int tr J dt`` the exponentials used (``log det`` of the
    product in exact arithmetic)."""
    steps: int
    """Steps taken."""


def magnus_monodromy(jac_at, period: float, steps: int, order: int = 6,
                     t0: float = 0.0) -> MagnusResult:
    """``Phi(t0 + T, t0)`` of ``Phi' = J(t) Phi`` by the Magnus expansion of order 4 or 6.

    ``steps`` equal steps ``h = T / steps``; on each, ``Omega`` is the truncated Magnus
    series from ``J`` at the Gauss-Legendre nodes (2 for order 4: ``Omega = h/2 (A1 + A2) +
    sqrt(3)/12 h^2 [A2, A1]``; 3 for order 6, Blanes, Casas and Ros 2000), and the step
    propagator is ``expm(Omega)``.

    Parameters
    ----------
    jac_at : callable
        ``jac_at(times)`` with times (m,) returns ``J`` at them, an array (m, n, n).
    period : float
        ``T``.
    steps : int
        Number of steps (>= 1).
    order : {4, 6}
    t0 : float

    Returns
    -------
    MagnusResult

    Examples
    --------
    A constant ``J`` is propagated exactly, whatever the step:

    >>> import numpy as np
    >>> from scipy.linalg import expm
    >>> A = np.array([[0.0, 1.0], [-400.0, -0.1]])       # 20 rad/s, lightly damped
    >>> res = magnus_monodromy(lambda t: np.broadcast_to(A, (np.size(t), 2, 2)), 2 * np.pi,
    ...                        steps=3)
    >>> ref = expm(2 * np.pi * A)
    >>> bool(np.abs(res.matrix - ref).max() < 1e-10 * np.abs(ref).max())
    True
    """
    if order not in _NODES:
        raise ValueError(f"order = {order!r}: expected 4 or 6")
    steps = int(steps)
    if steps < 1:
        raise ValueError(f"steps = {steps!r}: expected a positive integer")
    h = float(period) / steps
    c = _NODES[order]
    times = t0 + (np.arange(steps)[:, None] + c[None, :]).ravel() * h
    A = np.asarray(jac_at(times), dtype=float)
    n = A.shape[-1]
    A = A.reshape(steps, len(c), n, n)
    traces = np.trace(A, axis1=-2, axis2=-1)  # (steps, nodes)
    integrated_trace = float(h * (traces @ _WEIGHTS[order]).sum())

    def comm(x, y):
        return x @ y - y @ x

    if order == 4:
        A1, A2 = A[:, 0], A[:, 1]
        omega = 0.5 * h * (A1 + A2) + (_S3 / 12.0) * h * h * comm(A2, A1)
    else:
        A1, A2, A3 = A[:, 0], A[:, 1], A[:, 2]
        a1 = h * A2
        a2 = (_S15 / 3.0) * h * (A3 - A1)
        a3 = (10.0 / 3.0) * h * (A3 - 2.0 * A2 + A1)
        c1 = comm(a1, a2)
        c2 = -(1.0 / 60.0) * comm(a1, 2.0 * a3 + c1)
        omega = a1 + a3 / 12.0 + (1.0 / 240.0) * comm(-20.0 * a1 - a3 + c1, a2 + c2)
    E = expm_batch(omega)
    M = np.eye(n)
    for k in range(steps):
        M = E[k] @ M
    return MagnusResult(M, integrated_trace, steps)


def variational_fun(f, jac, n: int = 18):
    """The right-hand side of the combined system ``z = (Y, vec Phi)`` for ``solve_ivp``.

    ``z' = (f(t, Y), J(t, Y) Phi)``, ``Phi`` stored row by row after the ``n`` states.

    Parameters
    ----------
    f, jac : callable
        ``f(t, Y)`` (n,) and ``jac(t, Y)`` (n, n).
    n : int
        Number of states.

    Examples
    --------
    >>> import numpy as np
    >>> fun = variational_fun(lambda t, y: -y, lambda t, y: -np.eye(2), n=2)
    >>> fun(0.0, np.r_[1.0, 2.0, np.eye(2).ravel()]).tolist()
    [-1.0, -2.0, -1.0, -0.0, -0.0, -1.0]
    """
    def fun(t, z):
        y = z[:n]
        phi = z[n:].reshape(n, n)
        return np.concatenate([f(t, y), (jac(t, y) @ phi).ravel()])

    return fun
