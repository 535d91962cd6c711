"""The generic stationary damped gyric system ``M q'' + (G + D) q' + K q = 0``.

:class:`GyricSystem` holds the four matrices of any such system (the antenna of the paper, a
rotor, a spinning spacecraft, a textbook two-degree-of-freedom example), checks the properties
the stability theorems rely on, and gives the first-order state matrix and the quadratic
eigenproblem.

Validation tolerances (all relative to the matrix's own size, so that they do not depend on
units):

* symmetry of ``M``, ``D``, ``K``: ``||S - S^T||_F <= SYMMETRY_RTOL * ||S||_F``;
  skewness of ``G``: ``||G + G^T||_F <= SYMMETRY_RTOL * ||G||_F``
  (``SYMMETRY_RTOL = 1e-10``).  Within that tolerance the matrices are stored as their exactly
  symmetric (or skew) parts.
* definiteness: an eigenvalue ``mu`` of an ``n x n`` symmetric matrix counts as zero when
  ``|mu| <= ZERO_RTOL * n * eps * max|eig|`` (``ZERO_RTOL = 100``, ``eps`` the float64 machine
  epsilon), the rule :func:`gyricstab.theory.spectral.zero_tolerance` implements and the whole
  theory shares.  ``M`` must pass a Cholesky factorization *and* have its smallest eigenvalue
  above that tolerance; ``D`` must have no eigenvalue below minus that tolerance.

The state matrix, the eigenvalue order and the tolerances are those of the spectral toolkit,
:mod:`gyricstab.theory.spectral`.

Examples
--------
>>> import numpy as np
>>> from gyricstab.theory.gyric import GyricSystem
>>> sys = GyricSystem(np.eye(2), [[0.0, 5.0], [-5.0, 0.0]], np.zeros((2, 2)),
...                   np.diag([-1.0, -2.0]))
>>> sys.n, sys.coordinates
(2, ('q1', 'q2'))
>>> lam = sys.eigenvalues()
>>> np.round(lam.imag, 4).tolist()
[0.3021, -0.3021, 4.6807, -4.6807]
>>> bool(np.all(np.abs(lam.real) < 1e-12))
True
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gyricstab.errors import MatrixError, ParameterError
from gyricstab.theory.spectral import (
    block_eig,
    sort_order,
    sorted_eigenvalues,
    state_matrix,
    zero_tolerance,
)

__all__ = [
    "MAX_ENTRY",
    "SYMMETRY_RTOL",
    "GyricSystem",
    "real_matrix",
]

SYMMETRY_RTOL = 1e-10
"""Largest accepted relative asymmetry ``||S - S^T||_F / ||S||_F`` (skewness for ``G``)."""

MAX_ENTRY = 1e150
"""The largest magnitude of a matrix entry: the squares and norms of the analysis stay
finite (an entry of 1e308 overflowed in the symmetry test)."""


def real_matrix(name: str, value, n: int | None = None, *, stack: bool = False) -> np.ndarray:
    """``value`` as a real, finite, square float matrix (``stack``: a stack ``(..., n, n)``);
    else a MatrixError naming ``name`` and what is wrong.

    >>> real_matrix("K", [[1, 0], [0, 2]]).dtype
    dtype('float64')
    >>> real_matrix("K", [[1.0, 2.0]])
    Traceback (most recent call last):
    ...
    gyricstab.errors.MatrixError: K: expected a square 2-D matrix, got shape (1, 2)
    """
    raw = value
    if np.iscomplexobj(value):  # float() would drop the imaginary part, with a warning
        raw = np.asarray(value)
        if np.any(raw.imag != 0):
            bad = tuple(int(i) for i in np.argwhere(raw.imag != 0)[0])
            raise MatrixError(f"{name}: complex entry {complex(raw[bad])!r} at index {bad}: "
                              "expected a real matrix")
        raw = raw.real
    try:
        a = np.array(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise MatrixError(f"{name}: not a real numeric array ({exc})") from None
    if (a.ndim < 2 if stack else a.ndim != 2) or a.shape[-1] != a.shape[-2]:
        what = "square matrices (..., n, n)" if stack else "a square 2-D matrix"
        raise MatrixError(f"{name}: expected {what}, got shape {a.shape}")
    if a.shape[-1] == 0:
        raise MatrixError(f"{name}: empty matrix")
    if n is not None and a.shape[-1] != n:
        raise MatrixError(
            f"{name}: shape {a.shape} does not match the mass matrix ({n}, {n})"
        )
    if not np.all(np.isfinite(a)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        raise MatrixError(f"{name}: non-finite entry {a[bad]!r} at index {bad}")
    if np.any(np.abs(a) > MAX_ENTRY):  # (norms and products of it would overflow)
        bad = tuple(int(i) for i in np.argwhere(np.abs(a) > MAX_ENTRY)[0])
        raise MatrixError(f"{name}: entry {float(a[bad])!r} at index {bad}: expected "
                          f"entries of magnitude at most {MAX_ENTRY:g}")
    return a


def _symmetric_part(name: str, a: np.ndarray, skew: bool = False) -> np.ndarray:
    sign = -1.0 if skew else 1.0
    norm = np.linalg.norm(a)
    defect = np.linalg.norm(a - sign * a.T)
    rel = defect / norm if norm > 0 else 0.0
    if rel > SYMMETRY_RTOL:
        what = "skew-symmetric" if skew else "symmetric"
        measure = "||A + A^T||/||A||" if skew else "||A - A^T||/||A||"
        raise MatrixError(
            f"{name}: not {what}: relative {'symmetric part' if skew else 'asymmetry'} "
            f"{measure} = {rel:.3e} > {SYMMETRY_RTOL:.0e}"
        )
    return 0.5 * (a + sign * a.T)


class GyricSystem:
    """A stationary damped gyric system ``M q'' + (G + D) q' + K q = 0``.

    Parameters
    ----------
    mass : array_like, shape (n, n)
        ``M``, symmetric positive definite.
    gyric : array_like, shape (n, n)
        ``G``, skew-symmetric (gyroscopic/Coriolis terms).
    damping : array_like, shape (n, n)
        ``D``, symmetric positive semidefinite.
    stiffness : array_like, shape (n, n)
        ``K``, symmetric (may be indefinite or singular).
    coordinates : sequence of str, optional
        Names of the ``n`` coordinates (default ``q1`` to ``qn``).
    name : str, optional
        A name for the system.

    Raises
    ------
    MatrixError
        A matrix is not square, not of the common size, not finite, not (skew-)symmetric
        within :data:`SYMMETRY_RTOL`, or the mass is not positive definite / the damping not
        positive semidefinite within :func:`zero_tolerance`.  The message names the matrix and
        gives the measured relative asymmetry or the offending eigenvalue.
    ParameterError
        ``coordinates`` has the wrong length or repeated names.

    Notes
    -----
    Instances are immutable: the matrices are stored as read-only float64 copies.

    Examples
    --------
    >>> s = GyricSystem(np.diag([2.0, 1.0]), np.zeros((2, 2)), np.diag([0.4, 0.0]),
    ...                 np.diag([8.0, 1.0]), coordinates=["x", "y"])
    >>> lam = s.eigenvalues()
    >>> (np.round(lam.real, 4) + 0.0).tolist(), np.round(lam.imag, 4).tolist()
    ([0.0, 0.0, -0.1, -0.1], [1.0, -1.0, 1.9975, -1.9975])
    >>> lam, u = s.eigen()
    >>> np.round(np.abs(u[:, 0]), 6).tolist()
    [0.0, 1.0]
    """

    __slots__ = ("_coordinates", "_damping", "_gyric", "_mass", "_name", "_stiffness")

    def __init__(self, mass, gyric, damping, stiffness,
                 coordinates: Sequence[str] | None = None, name: str | None = None):
        M = real_matrix("mass", mass, None)
        n = M.shape[0]
        G = real_matrix("gyric", gyric, n)
        D = real_matrix("damping", damping, n)
        K = real_matrix("stiffness", stiffness, n)
        M = _symmetric_part("mass", M)
        G = _symmetric_part("gyric", G, skew=True)
        D = _symmetric_part("damping", D)
        K = _symmetric_part("stiffness", K)

        # judged on the unit-diagonal M (the coordinates' units differ: kg m^2 beside kg,
        # so a light end mass is not a near-null direction of a heavy body's M)
        diag = np.diagonal(M)
        scale = 1.0 / np.sqrt(np.where(diag > 0, diag, 1.0))
        ev_m = np.linalg.eigvalsh(scale[:, None] * M * scale[None, :])
        try:
            np.linalg.cholesky(M)
            chol_ok = bool(np.all(diag > 0))
        except np.linalg.LinAlgError:
            chol_ok = False
        if not chol_ok or ev_m[0] <= zero_tolerance(ev_m):
            raise MatrixError(
                f"mass: not positive definite: smallest eigenvalue {ev_m[0]:.6e} of the mass "
                f"matrix scaled to a unit diagonal (largest {ev_m[-1]:.6e}, zero tolerance "
                f"{float(zero_tolerance(ev_m)):.3e})"
            )
        ev_d = np.linalg.eigvalsh(D)
        if ev_d[0] < -zero_tolerance(ev_d):
            raise MatrixError(
                f"damping: not positive semidefinite: eigenvalue {ev_d[0]:.6e} < 0 "
                f"(largest {ev_d[-1]:.6e}, zero tolerance {float(zero_tolerance(ev_d)):.3e})"
            )

        if coordinates is None:
            coords = tuple(f"q{i + 1}" for i in range(n))
        else:
            coords = tuple(str(c) for c in coordinates)
            if len(coords) != n:
                raise ParameterError("coordinates", list(coords), f"{n} names")
            if len(set(coords)) != n:
                raise ParameterError("coordinates", list(coords), "distinct names")
        for a in (M, G, D, K):
            a.setflags(write=False)
        object.__setattr__(self, "_mass", M)
        object.__setattr__(self, "_gyric", G)
        object.__setattr__(self, "_damping", D)
        object.__setattr__(self, "_stiffness", K)
        object.__setattr__(self, "_coordinates", coords)
        object.__setattr__(self, "_name", name)

    def __setattr__(self, key, value):
        raise AttributeError(f"GyricSystem is immutable (cannot set {key!r})")

    # -- read-only properties -------------------------------------------------------------
    @property
    def mass(self) -> np.ndarray:
        """``M`` (read-only float64 array, symmetric)."""
        return self._mass

    @property
    def gyric(self) -> np.ndarray:
        """``G`` (read-only float64 array, skew-symmetric)."""
        return self._gyric

    @property
    def damping(self) -> np.ndarray:
        """``D`` (read-only float64 array, symmetric positive semidefinite)."""
        return self._damping

    @property
    def stiffness(self) -> np.ndarray:
        """``K`` (read-only float64 array, symmetric)."""
        return self._stiffness

    @property
    def coordinates(self) -> tuple[str, ...]:
        """Names of the coordinates."""
        return self._coordinates

    @property
    def name(self) -> str | None:
        """The system's name, or None."""
        return self._name

    @property
    def n(self) -> int:
        """Number of coordinates (the state has ``2 n``)."""
        return self._mass.shape[0]

    def __repr__(self) -> str:
        label = f" {self._name!r}" if self._name else ""
        return f"<GyricSystem{label} n={self.n} coordinates={self._coordinates}>"

    def to_gyric(self) -> GyricSystem:
        """Return ``self`` (so that :func:`gyricstab.assess` treats all models alike)."""
        return self

    # -- derived models -------------------------------------------------------------------
    def _replace(self, **kw) -> GyricSystem:
        args = dict(mass=self._mass, gyric=self._gyric, damping=self._damping,
                    stiffness=self._stiffness, coordinates=self._coordinates, name=self._name)
        args.update(kw)
        return GyricSystem(**args)

    def undamped(self) -> GyricSystem:
        """A copy with ``D = 0``.

        Examples
        --------
        >>> s = GyricSystem(np.eye(1), np.zeros((1, 1)), [[1.0]], [[4.0]])
        >>> s.undamped().damping.tolist()
        [[0.0]]
        """
        return self._replace(damping=np.zeros_like(self._damping))

    def scaled(self, time_unit: float) -> GyricSystem:
        """The same system with time measured in units of ``time_unit`` seconds.

        With ``t = T tau`` the equation becomes ``M q_tautau + T (G + D) q_tau + T^2 K q = 0``,
        so the eigenvalues of the scaled system are ``T`` times the original ones (in units of
        ``1/T``).  ``time_unit = 1 / w_c`` gives eigenvalues in units of the orbit rate.

        Examples
        --------
        >>> s = GyricSystem(np.eye(1), np.zeros((1, 1)), [[0.0]], [[4.0]])
        >>> np.round(s.scaled(0.5).eigenvalues().imag, 12).tolist()
        [1.0, -1.0]
        """
        T = float(time_unit)
        if not (np.isfinite(T) and T > 0):
            raise ParameterError("time_unit", time_unit, "a positive finite number of seconds")
        return self._replace(gyric=T * self._gyric, damping=T * self._damping,
                             stiffness=T * T * self._stiffness)

    # -- linear algebra -------------------------------------------------------------------
    def state_matrix(self) -> np.ndarray:
        """``A = [[0, I], [-M^-1 K, -M^-1 (G + D)]]`` (2n x 2n) on ``x = (q, q')``."""
        return state_matrix(self._mass, self._gyric, self._damping, self._stiffness)

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of :meth:`state_matrix`, sorted by
        :func:`~gyricstab.theory.spectral.sort_order`."""
        return sorted_eigenvalues(block_eig(self.state_matrix(), vectors=False))

    def eigen(self) -> tuple[np.ndarray, np.ndarray]:
        """Solve the quadratic eigenproblem ``(lambda^2 M + lambda (G + D) + K) u = 0``.

        Returns
        -------
        eigenvalues : numpy.ndarray, shape (2n,)
            Sorted as :meth:`eigenvalues`.
        vectors : numpy.ndarray, shape (n, 2n), complex
            Column ``j`` is ``u_j``, the top half of the state eigenvector, scaled to unit
            2-norm with its largest-modulus component real and positive.
        """
        w, X = block_eig(self.state_matrix())
        order = sort_order(w)
        w = w[order]
        U = X[: self.n, order]
        return w, _normalize_columns(U)

    modes = eigen


def _normalize_columns(U: np.ndarray) -> np.ndarray:
    U = np.array(U, dtype=complex)
    for j in range(U.shape[1]):
        col = U[:, j]
        k = int(np.argmax(np.abs(col)))
        if abs(col[k]) == 0:
            continue
        col = col * (abs(col[k]) / col[k])
        U[:, j] = col / np.linalg.norm(col)
    return U

