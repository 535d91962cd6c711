"""The spectral toolkit of gyric systems: every numerical convention of the theory, once.

:func:`gyricstab.theory.stability.assess` (one system, every detail) and
:func:`gyricstab.theory.classify.classify_batch` (stacks of systems, the sweeps' fast path)
are built from these functions, so that they see the same matrices, the same tolerances and
the same noise model.  Everything here works on plain arrays; most functions accept stacks
``(..., n, n)``.

Conventions
-----------
* **Mass normalization** (:func:`mass_normalize`): ``Km = L^-1 K L^-T``, ``Gm``, ``Dm``
  likewise, with ``M = L L^T`` and ``L^-1 = inv(cholesky(M))`` (the one that batches).  By
  Sylvester's law the inertia of ``Km`` is that of ``K``; ``Km`` is in s^-2 for every
  coordinate, so the tolerances below are unit-consistent.  The state matrix of the
  normalized system is :func:`normalized_state_matrix`.
* **Zero tolerance** (:func:`zero_tolerance`): an eigenvalue of a symmetric ``n x n`` matrix
  counts as zero when ``|mu| <= ZERO_RTOL * n * eps * max|eig|`` (``ZERO_RTOL = 100``).
* **Sort order** (:func:`sort_order`): by ``|Im|``, then ``Re``, then ``Im > 0`` first.
* **Decoupled blocks** (:func:`coupled_blocks`): the eigenvalues of a stack of state or
  stiffness matrices are computed block by block where the stack's nonzero pattern splits
  into disconnected groups (:func:`block_eig`, :func:`block_eigh`): the spectrum of the
  whole, with eigenvectors exactly zero off their block.
* **Eigenvalue resolution** (:func:`eigenvalue_resolution`): ``res_j = RESOLUTION_SAFETY *
  eps * ||A||_F * kappa_j`` (:func:`resolution_from_condition`, ``RESOLUTION_SAFETY = 10``),
  ``kappa_j`` the eigenvalue's condition number, capped at ``1/sqrt(eps)``; no resolution
  exceeds :func:`resolution_cap`.  A real part with ``|Re| <= res_j`` is noise.
* **Clusters** (:func:`clusters`): single linkage, ``i ~ j`` when ``|w_i - w_j| <= res_i +
  res_j``.
* **Rounding noise** (:func:`rounding_noise`) of ``X V`` when ``V`` is a computed near-null
  space of a pencil ``Q`` with the other singular pairs ``(s_j, v_j)``: ``RESOLUTION_SAFETY
  eps (s_Q sqrt(sum_j ||X v_j||^2 / s_j^2) + ||X||)`` (first-order subspace perturbation).
  The damping acts on ``V`` when ``sigma_min(Dm V)`` clears ``PERVASIVE_MARGIN = 1`` noise
  (the pervasive-damping test: :func:`restricted_null`, :func:`damping_clear`); a structural
  block (``G`` or ``D`` on the null space of ``K``) is nonzero when it clears
  ``NOISE_MARGIN = 10`` noises.  The derivation is in docs/accuracy.md.
* **Cross-check** (:func:`cross_check_bounds`): a dense real part's sign is certain beyond
  ``CROSS_CHECK_BAND = 10`` resolutions; the theorem and the eigenvalues disagree only where
  no sign within that band reconciles them.
* **Precision limits** (:func:`precision_notes`): what double precision could not resolve
  (a stiffness eigenvalue counted as zero above the eigensolver's rounding
  :func:`zero_floor`, an eigenvalue not resolved even in modulus, a real part below
  resolution with no estimate, a non-finite damping ratio, a pervasive margin within
  :data:`PRECISION_BAND`), said in words.
* **Krein energy** (:func:`krein_energy`, :func:`krein_matrix`) of an undamped mode ``i w``,
  ``u^H (2 w I - i Gm) u``; its sign is the Krein signature (the mode's energy is ``w``
  times it).
* **First-order growth rates** (:func:`first_order_growth`, :func:`cluster_growth`): by
  damping, ``d lambda = -w u^H Dm u / u^H (2 w I - i Gm) u`` for one mode, ``-w mu`` with
  ``(V^H Dm V) c = mu (V^H (2 w I - i Gm) V) c`` for a cluster.

Examples
--------
>>> import numpy as np
>>> from gyricstab.theory.spectral import mass_normalize, normalized_state_matrix, sort_order
>>> nm = mass_normalize(np.diag([4.0, 1.0]), np.zeros((2, 2)), np.zeros((2, 2)),
...                     np.diag([4.0, 9.0]))
>>> nm.stiffness.tolist()
[[1.0, 0.0], [0.0, 9.0]]
>>> w = np.linalg.eigvals(normalized_state_matrix(nm.stiffness, nm.gyric, nm.damping))
>>> np.round(w[sort_order(w)].imag, 12).tolist()
[1.0, -1.0, 3.0, -3.0]
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
import scipy.linalg as sla

__all__ = [
    "CLUSTER_GAP",
    "CROSS_CHECK_BAND",
    "NOISE_MARGIN",
    "PERVASIVE_MARGIN",
    "PRECISION_BAND",
    "RESOLUTION_SAFETY",
    "ZERO_RTOL",
    "CrossCheck",
    "FirstOrder",
    "MassNormalized",
    "NullSplit",
    "axis_damping_margin",
    "axis_pencil",
    "block_eig",
    "block_eigh",
    "cluster_growth",
    "cluster_labels",
    "clusters",
    "condition_numbers",
    "congruence",
    "coupled_blocks",
    "cross_check_bounds",
    "damping_clear",
    "eigenvalue_resolution",
    "eigenvalue_verdict",
    "first_order_growth",
    "gap_to_others",
    "inertia_counts",
    "inverse_iteration",
    "krein_energy",
    "krein_matrix",
    "mass_normalize",
    "min_damping_ratio",
    "normalized_state_matrix",
    "null_split",
    "pencil_rayleigh",
    "precision_notes",
    "quadratic_pencil",
    "resolution_cap",
    "resolution_from_condition",
    "restricted_null",
    "rounding_noise",
    "sort_order",
    "sorted_eigenvalues",
    "spectral_verdict",
    "spectrum_precision",
    "state_matrix",
    "zero_eigenvalues",
    "zero_floor",
    "zero_tolerance",
]

_EPS = np.finfo(float).eps

ZERO_RTOL = 100.0
"""Safety factor of the zero tolerance ``ZERO_RTOL * n * eps * max|eig|``."""

RESOLUTION_SAFETY = 10.0
"""Safety factor of the eigenvalue resolution ``eps * ||A||_F * kappa_j``."""

NOISE_MARGIN = 10.0
"""How many rounding noises a structural quantity (a block of ``G`` or ``D`` on the null
space of ``K``) must clear to count as nonzero."""

PERVASIVE_MARGIN = 1.0
"""How many rounding noises (:func:`rounding_noise`) ``sigma_min(Dm V)`` must clear for the
damping to count as acting on an undamped eigenspace ``V`` (the pervasive-damping test).  The
noise is already a bound with the safety :data:`RESOLUTION_SAFETY` over the first-order
backward-error estimate (docs/accuracy.md): measured against 40 digits the computed
``sigma_min`` is within 0.015 noises of the exact one, and a mode the damping misses exactly
shows at most 0.03 noises."""

PRECISION_BAND = 0.3
"""A pervasive margin in ``(PRECISION_BAND * PERVASIVE_MARGIN, PERVASIVE_MARGIN]`` is
*precision-limited*: the damping is not certified to act, but neither is it surely absent
(exactly missed modes measure below 0.03)."""

CROSS_CHECK_BAND = 10.0
"""The theorem-vs-eigenvalue cross-check takes the sign of a dense real part as certain only
beyond ``CROSS_CHECK_BAND`` times its resolution (:func:`cross_check_bounds`)."""


# --------------------------------------------------------------------------------------
# matrices
# --------------------------------------------------------------------------------------
class MassNormalized(NamedTuple):
    """The mass-normalized matrices of :func:`mass_normalize` (a named tuple).

    Examples
    --------
    >>> Li, Gm, Dm, Km = mass_normalize(4.0 * np.eye(1), [[0.0]], [[0.4]], [[8.0]])
    >>> Li.tolist(), Dm.tolist(), Km.tolist()
    ([[0.5]], [[0.1]], [[2.0]])
    """

    inverse_factor: np.ndarray
    """``L^-1`` with ``M = L L^T`` (lower triangular)."""
    gyric: np.ndarray
    """``Gm = L^-1 G L^-T``, exactly skew-symmetric."""
    damping: np.ndarray
    """``Dm = L^-1 D L^-T``, exactly symmetric."""
    stiffness: np.ndarray
    """``Km = L^-1 K L^-T``, exactly symmetric."""


def mass_normalize(mass, gyric, damping, stiffness) -> MassNormalized:
    """Mass-normalize ``M q'' + (G + D) q' + K q = 0``: ``y = L^T q`` with ``M = L L^T``.

    ``L^-1 = inv(cholesky(M))``; ``Km = L^-1 K L^-T`` and ``Dm`` are returned as their
    exactly symmetric parts, ``Gm`` as its exactly skew part.  Accepts stacks ``(..., n, n)``
    (the inputs should be symmetric, resp. skew, already).

    Parameters
    ----------
    mass, gyric, damping, stiffness : array_like, shape (..., n, n)

    Returns
    -------
    MassNormalized
        ``(inverse_factor, gyric, damping, stiffness)``.

    Raises
    ------
    numpy.linalg.LinAlgError
        ``M`` is not positive definite.

    Examples
    --------
    >>> M = np.array([[2.0, 0.5], [0.5, 1.0]])
    >>> nm = mass_normalize(M, np.zeros((2, 2)), np.zeros((2, 2)), M)
    >>> bool(np.allclose(nm.stiffness, np.eye(2)))
    True
    >>> stack = mass_normalize(np.stack([M, 2 * M]), np.zeros((2, 2, 2)),
    ...                        np.zeros((2, 2, 2)), np.stack([M, M]))
    >>> np.round(stack.stiffness[:, 0, 0], 12).tolist()
    [1.0, 0.5]
    """
    Li = np.linalg.inv(np.linalg.cholesky(np.asarray(mass, dtype=float)))
    return MassNormalized(Li, congruence(Li, gyric, skew=True), congruence(Li, damping),
                          congruence(Li, stiffness))


def congruence(inverse_factor, X, skew: bool = False) -> np.ndarray:
    """``L^-1 X L^-T``, made exactly symmetric (or skew): the transform of
    :func:`mass_normalize`, for one more matrix of the same mass.

    Examples
    --------
    >>> Li = np.diag([0.5, 1.0])
    >>> congruence(Li, np.array([[4.0, 1.0], [1.0, 2.0]])).tolist()
    [[1.0, 0.5], [0.5, 2.0]]
    """
    Y = inverse_factor @ np.asarray(X, dtype=float) @ np.swapaxes(inverse_factor, -1, -2)
    return 0.5 * (Y - np.swapaxes(Y, -1, -2)) if skew else 0.5 * (Y + np.swapaxes(Y, -1, -2))


def state_matrix(mass, gyric, damping, stiffness) -> np.ndarray:
    """First-order state matrix of ``M q'' + (G + D) q' + K q = 0`` on ``x = (q, q')``.

    ``A = [[0, I], [-M^-1 K, -M^-1 (G + D)]]``.  No validation (a kernel); accepts stacks.
    For a mass-normalized system use :func:`normalized_state_matrix`.

    Parameters
    ----------
    mass, gyric, damping, stiffness : array_like, shape (..., n, n)
        The four matrices (broadcast against each other).

    Returns
    -------
    numpy.ndarray, shape (..., 2n, 2n)

    Examples
    --------
    >>> state_matrix(2.0 * np.eye(1), np.zeros((1, 1)), [[0.4]], [[8.0]]).tolist()
    [[0.0, 1.0], [-4.0, -0.2]]
    """
    M = np.asarray(mass, dtype=float)
    G = np.asarray(gyric, dtype=float)
    D = np.asarray(damping, dtype=float)
    K = np.asarray(stiffness, dtype=float)
    M, G, D, K = np.broadcast_arrays(M, G, D, K)
    n = M.shape[-1]
    lower = -np.linalg.solve(M, np.concatenate([K, G + D], axis=-1))
    upper = np.concatenate(
        [np.zeros(M.shape), np.broadcast_to(np.eye(n), M.shape)], axis=-1
    )
    return np.concatenate([upper, lower], axis=-2)


def normalized_state_matrix(stiffness, gyric, damping=None) -> np.ndarray:
    """``A = [[0, I], [-Km, -(Gm + Dm)]]``, the state matrix of a mass-normalized system.

    Parameters
    ----------
    stiffness, gyric : array_like, shape (..., n, n)
        ``Km`` and ``Gm``.
    damping : array_like, shape (..., n, n), optional
        ``Dm``; omitted: the undamped problem ``[[0, I], [-Km, -Gm]]``.

    Returns
    -------
    numpy.ndarray, shape (..., 2n, 2n)

    Examples
    --------
    >>> normalized_state_matrix([[4.0]], [[0.0]], [[0.2]]).tolist()
    [[0.0, 1.0], [-4.0, -0.2]]
    >>> normalized_state_matrix(np.zeros((5, 3, 3)), np.zeros((5, 3, 3))).shape
    (5, 6, 6)
    """
    Km = np.asarray(stiffness, dtype=float)
    C = np.asarray(gyric, dtype=float)
    if damping is not None:
        C = C + np.asarray(damping, dtype=float)
    n = Km.shape[-1]
    A = np.zeros((*Km.shape[:-2], 2 * n, 2 * n))
    A[..., :n, n:] = np.eye(n)
    A[..., n:, :n] = -Km
    A[..., n:, n:] = -C
    return A


def coupled_blocks(*matrices) -> list[np.ndarray]:
    """The groups of indices that a stack of square matrices couples: the connected
    components of the union of their nonzero patterns (made symmetric) over the whole stack.

    The state matrix of a nadir-aligned symmetric design decouples exactly (its coupling
    entries are exact zeros, kept so by the Cholesky factor of a block-structured mass
    matrix): the in-plane coordinates (pitch, the end masses' x and z, and their rates) from
    the out-of-plane ones (roll, yaw, the end masses' y).  Its eigenvalues are then those of
    the blocks (:func:`block_eig`).

    Parameters
    ----------
    *matrices : array_like, shape (..., n, n)
        Matrices over one index set.

    Returns
    -------
    list of numpy.ndarray
        The indices of each group, ascending, the groups ordered by their first index; one
        group of all ``n`` when nothing decouples.

    Examples
    --------
    >>> K = np.array([[2.0, 0.0, 1.0], [0.0, 3.0, 0.0], [1.0, 0.0, 4.0]])
    >>> [b.tolist() for b in coupled_blocks(K, np.zeros((3, 3)))]
    [[0, 2], [1]]
    """
    pattern = None
    for X in matrices:
        X = np.asarray(X)
        nz = np.any(X.reshape(-1, *X.shape[-2:]) != 0, axis=0)
        pattern = nz if pattern is None else pattern | nz
    return [np.array(b) for b in _components(pattern.shape[-1], pattern.tobytes())]


@functools.lru_cache(maxsize=256)
def _components(n: int, pattern: bytes) -> tuple[tuple[int, ...], ...]:
    """The connected components of an ``n x n`` boolean pattern (its bytes): a sweep's
    chunks and assess's calls see the same few patterns again and again."""
    pattern = np.frombuffer(pattern, dtype=bool).reshape(n, n)
    # reachability by repeated squaring (at most log2(n) products of a small 0/1 matrix;
    # a graph library costs more than the eigenvalues it saves here)
    reach = (pattern | pattern.T | np.eye(n, dtype=bool)).astype(float)
    while True:
        nxt = (reach @ reach > 0).astype(float)
        if np.array_equal(nxt, reach):
            break
        reach = nxt
    blocks, seen = [], np.zeros(n, dtype=bool)
    for i in range(n):
        if not seen[i]:
            b = np.flatnonzero(reach[i])
            seen[b] = True
            blocks.append(tuple(b.tolist()))
    return tuple(blocks)


def block_eig(A, vectors: bool = True, blocks=None):
    """Eigenvalues (and right eigenvectors) of a stack of matrices, block by block where the
    stack's nonzero pattern decouples (:func:`coupled_blocks`).

    The eigenvalues of a matrix that is block diagonal up to a permutation are those of its
    blocks, and its eigenvectors are theirs, zero elsewhere: the same spectrum as
    ``numpy.linalg.eig`` of the whole (to rounding: the blocks' backward errors are at most
    the whole's, and every eigenvalue keeps its condition number), at about 0.57 of its
    work on the aligned symmetric designs (state blocks of 10 and 8 instead of 18).  The
    eigenvalues behind the verdicts (the sweep's batch, its modes table and
    :func:`gyricstab.theory.stability.assess`) come from here, so that they see the very
    same numbers.

    Parameters
    ----------
    A : array_like, shape (..., m, m)
    vectors : bool
        Also the unit right eigenvectors (as ``numpy.linalg.eig``).
    blocks : list of array, optional
        :func:`coupled_blocks` of ``A``, where the caller has it.

    Returns
    -------
    w : numpy.ndarray, shape (..., m)
        Each block's eigenvalues in turn (not sorted: :func:`sort_order`); real when every
        block's are, as ``numpy.linalg.eig`` returns them.
    X : numpy.ndarray, shape (..., m, m)
        Only with ``vectors``: column ``j`` the eigenvector of ``w[..., j]``.

    Examples
    --------
    >>> A = np.array([[0.0, 0.0, 1.0], [0.0, -2.0, 0.0], [-4.0, 0.0, 0.0]])
    >>> w, X = block_eig(A)
    >>> np.round(w, 12).tolist(), bool(np.allclose(A @ X, X * w))
    ([2j, -2j, (-2+0j)], True)
    """
    A = np.asarray(A, dtype=float)
    if blocks is None:
        blocks = coupled_blocks(A)
    with np.errstate(all="ignore"):
        if len(blocks) == 1:
            return np.linalg.eig(A) if vectors else np.linalg.eigvals(A)
        if vectors:
            return _by_blocks(A, blocks, np.linalg.eig)
        return _by_blocks(A, blocks, lambda Ab: (np.linalg.eigvals(Ab), None))[0]


def _by_blocks(A, blocks, solve):
    """``solve`` (giving eigenvalues and eigenvectors, or None for the vectors) on each block
    of ``A``, put together: the eigenvalues block after block, each block's vectors on its
    own rows and columns, zero elsewhere."""
    parts = [solve(A[..., b[:, None], b]) for b in blocks]
    dtype = np.result_type(*(p[0] for p in parts))
    w = np.empty(A.shape[:-1], dtype=dtype)
    X = np.zeros(A.shape, dtype=dtype) if parts[0][1] is not None else None
    col = 0
    for b, (wb, Xb) in zip(blocks, parts, strict=True):
        k = len(b)
        w[..., col:col + k] = wb
        if X is not None:
            X[..., b[:, None], np.arange(col, col + k)] = Xb
        col += k
    return w, X


def block_eigh(S):
    """``numpy.linalg.eigh`` of a stack of symmetric matrices, block by block where the stack's
    nonzero pattern decouples (:func:`coupled_blocks`): ascending eigenvalues, and unit
    eigenvectors that vanish off their block.

    The stiffness matrices of every gyric system the package analyses go through here (the
    inertia counts, the null vectors), so that the sweep's batch and
    :func:`gyricstab.theory.stability.assess` count the same zeros.

    Examples
    --------
    >>> ev, V = block_eigh(np.array([[2.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 2.0]]))
    >>> np.round(ev, 12).tolist(), np.abs(np.round(V[:, 0], 12)).tolist()
    ([-1.0, 1.0, 3.0], [0.0, 1.0, 0.0])
    """
    S = np.asarray(S, dtype=float)
    blocks = coupled_blocks(S)
    if len(blocks) == 1:
        return np.linalg.eigh(S)
    ev, V = _by_blocks(S, blocks, np.linalg.eigh)
    order = np.argsort(ev, axis=-1, kind="stable")
    return (np.take_along_axis(ev, order, -1),
            np.take_along_axis(V, order[..., None, :], -1))


def quadratic_pencil(stiffness, gyric, lam) -> np.ndarray:
    """``Q(lambda) = lambda^2 I + lambda C + Km`` (``C = Gm``, or ``Gm + Dm``), one matrix.

    Examples
    --------
    >>> quadratic_pencil(np.diag([1.0, 4.0]), np.zeros((2, 2)), 1j).real.tolist()
    [[0.0, 0.0], [0.0, 3.0]]
    """
    Km = np.asarray(stiffness, dtype=float)
    return lam * lam * np.eye(Km.shape[-1]) + lam * np.asarray(gyric) + Km


def axis_pencil(stiffness, gyric, frequency) -> np.ndarray:
    """``Q0(i w) = Km - w^2 I + i w Gm`` on the imaginary axis (Hermitian), for stacks.

    Parameters
    ----------
    stiffness, gyric : array_like, shape (..., n, n)
    frequency : float or array_like, shape (...)

    Examples
    --------
    >>> Q = axis_pencil(np.diag([1.0, 4.0]), np.array([[0.0, 1.0], [-1.0, 0.0]]), 2.0)
    >>> Q.tolist()
    [[(-3+0j), 2j], [-2j, 0j]]
    """
    Km = np.asarray(stiffness, dtype=float)
    w = np.asarray(frequency, dtype=float)[..., None, None]
    return Km - (w * w) * np.eye(Km.shape[-1]) + 1j * w * np.asarray(gyric, dtype=float)


# --------------------------------------------------------------------------------------
# symmetric eigenvalues: zero tolerance and inertia
# --------------------------------------------------------------------------------------
def zero_tolerance(eigenvalues: np.ndarray, rtol: float = ZERO_RTOL) -> np.ndarray:
    """Scale-aware zero tolerance for the eigenvalues of symmetric matrices.

    ``tol = rtol * n * eps * max|eig|`` over the last axis: the backward error of a dense
    symmetric eigensolver is a small multiple of ``eps * ||S||_2``, and the matrices we are
    given usually carry rounding of that order from being assembled.

    Parameters
    ----------
    eigenvalues : array_like, shape (..., n)
        Eigenvalues of one symmetric matrix per row.
    rtol : float, optional
        Safety factor (default :data:`ZERO_RTOL`).

    Returns
    -------
    numpy.ndarray, shape (...)
        The tolerance per matrix (0 for a zero matrix).

    Examples
    --------
    >>> bool(zero_tolerance([1.0, -3.0, 0.0]) == 100 * 3 * np.finfo(float).eps * 3.0)
    True
    """
    ev = np.asarray(eigenvalues, dtype=float)
    n = ev.shape[-1]
    return rtol * n * _EPS * np.max(np.abs(ev), axis=-1, initial=0.0)


def zero_eigenvalues(eigenvalues, rtol: float = ZERO_RTOL) -> np.ndarray:
    """Which eigenvalues count as zero (:func:`zero_tolerance`), for stacks ``(..., n)``.

    Examples
    --------
    >>> zero_eigenvalues([2.0, 1e-16, -1.0]).tolist()
    [False, True, False]
    """
    ev = np.asarray(eigenvalues, dtype=float)
    return np.abs(ev) <= zero_tolerance(ev, rtol)[..., None]


def inertia_counts(eigenvalues, rtol: float = ZERO_RTOL) -> tuple[np.ndarray, ...]:
    """``(n_pos, n_zero, n_neg)`` of symmetric eigenvalues ``(..., n)`` (:func:`zero_tolerance`).

    Examples
    --------
    >>> [int(c) for c in inertia_counts([2.0, 1e-16, -1.0, -3.0])]
    [1, 1, 2]
    """
    ev = np.asarray(eigenvalues, dtype=float)
    tol = zero_tolerance(ev, rtol)[..., None]
    return (np.sum(ev > tol, axis=-1), np.sum(np.abs(ev) <= tol, axis=-1),
            np.sum(ev < -tol, axis=-1))


# --------------------------------------------------------------------------------------
# eigenvalues of the state matrix: order, resolution, clusters
# --------------------------------------------------------------------------------------
def sort_order(values, axis: int = -1) -> np.ndarray:
    """Indices of the one eigenvalue order: ``|Im|`` ascending, then ``Re``, then ``Im > 0``.

    A complex-conjugate pair appears as ``a + ib, a - ib``; restricted to ``Im >= 0`` this is
    the order by frequency, then real part.

    Examples
    --------
    >>> sort_order(np.array([1 - 2j, -3 + 0j, 1 + 2j])).tolist()
    [1, 2, 0]
    """
    v = np.asarray(values, dtype=complex)
    return np.lexsort((-v.imag, v.real, np.abs(v.imag)), axis=axis)


def sorted_eigenvalues(values: np.ndarray) -> np.ndarray:
    """Eigenvalues in the order of :func:`sort_order` along the last axis.

    Examples
    --------
    >>> v = sorted_eigenvalues(np.array([1 - 2j, -3 + 0j, 1 + 2j, 0.5j, -0.5j]))
    >>> (v.real + 0.0).tolist(), (v.imag + 0.0).tolist()
    ([-3.0, 0.0, 0.0, 1.0, 1.0], [0.0, 0.5, -0.5, 2.0, -2.0])
    """
    v = np.asarray(values, dtype=complex)
    return np.take_along_axis(v, sort_order(v), axis=-1)


def resolution_from_condition(norm_a, kappa) -> np.ndarray:
    """``RESOLUTION_SAFETY * eps * ||A||_F * kappa``: how well an eigenvalue is resolved.

    Examples
    --------
    >>> bool(resolution_from_condition(1.0, 1.0) == 10 * np.finfo(float).eps)
    True
    """
    return RESOLUTION_SAFETY * _EPS * norm_a * kappa


def resolution_cap(norm_a) -> np.ndarray:
    """``RESOLUTION_SAFETY * sqrt(eps) * ||A||_F``: no resolution is larger.

    Examples
    --------
    >>> bool(resolution_cap(1.0) == 10 * np.sqrt(np.finfo(float).eps))
    True
    """
    return RESOLUTION_SAFETY * np.sqrt(_EPS) * norm_a


def eigenvalue_resolution(A) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigenvalues, right eigenvectors and their resolution, for one matrix or a stack.

    ``res_j = RESOLUTION_SAFETY * eps * ||A||_F * kappa_j``, ``kappa_j`` the condition number of
    eigenvalue ``j`` (``||x_j|| ||y_j|| / |y_j^H x_j|``, the left eigenvectors ``y_j^H`` being the
    rows of ``X^-1``).  ``kappa_j = 1/sqrt(eps)`` when the computed eigenvector matrix is
    singular (an exact Jordan block, whose eigenvalues are good to ``~ sqrt(eps) ||A||``).

    Returns
    -------
    w : numpy.ndarray (..., N) complex
    X : numpy.ndarray (..., N, N) complex, unit columns
    res : numpy.ndarray (..., N) float

    Examples
    --------
    >>> w, X, res = eigenvalue_resolution(np.array([[0.0, 1.0], [-4.0, 0.0]]))
    >>> bool(np.all(res < 1e-13)), bool(np.all(np.abs(w.real) < res))
    (True, True)
    """
    A = np.asarray(A, dtype=float)
    w, X = block_eig(A)
    N = A.shape[-1]
    flatX = X.reshape(-1, N, N)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        try:  # the whole stack at once; one singular member sends us to the slow path
            Y = np.linalg.inv(flatX)
            kappa = np.linalg.norm(flatX, axis=-2) * np.linalg.norm(Y, axis=-1)
        except np.linalg.LinAlgError:
            kappa = np.empty(flatX.shape[:2])
            for i, x in enumerate(flatX):
                try:
                    kappa[i] = np.linalg.norm(x, axis=0) * np.linalg.norm(np.linalg.inv(x), axis=1)
                except np.linalg.LinAlgError:
                    kappa[i] = np.inf
    # A (nearly) defective eigenvalue has a huge or infinite first-order condition number, but
    # rounding moves the eigenvalues of a 2x2 Jordan block only by ~sqrt(eps) ||A||: cap
    # kappa there, or the "resolution" of a free yaw angle would swallow every attitude mode.
    kappa = np.where(np.isfinite(kappa), np.minimum(kappa, 1.0 / np.sqrt(_EPS)),
                     1.0 / np.sqrt(_EPS)).reshape(w.shape)
    normA = np.linalg.norm(A, axis=(-2, -1))[..., None]
    return w, X, resolution_from_condition(normA, kappa)


def inverse_iteration(stiffness, damped_gyric, shift, start) -> tuple[np.ndarray, np.ndarray]:
    """One step of inverse iteration on ``A = [[0, I], [-Km, -C]]`` at ``shift``, both sides.

    ``(A - s) x = (0, r)`` and ``(A - s)^H y = (r, 0)`` reduce to the ``n x n`` quadratic
    pencil ``Q(s) = Km + s C + s^2 I``: ``x = (x1, s x1)`` with ``Q x1 = -r``, and ``y =
    (C^T y2 + conj(s) y2, y2)`` with ``Q^H y2 = -r``.  Batched over the leading axis; a
    singular stack gives NaN vectors.

    Parameters
    ----------
    stiffness, damped_gyric : array (k, n, n)
        ``Km`` and ``C = Gm + Dm``.
    shift : array (k,) complex
    start : array (k, n, 1) complex
        The start vector ``r``.

    Returns
    -------
    x, y : numpy.ndarray (k, 2n) complex
        Right and left eigenvector estimates (unnormalized).

    Examples
    --------
    >>> x, y = inverse_iteration(np.array([[[4.0]]]), np.array([[[0.0]]]),
    ...                          np.array([2j + 1e-9]), np.ones((1, 1, 1), dtype=complex))
    >>> kappa = condition_numbers(x, y)
    >>> bool(abs(kappa[0] - 1.25) < 1e-6)   # ||x|| ||y|| / |y^H x| of w^2 = 4
    True
    """
    Km = np.asarray(stiffness, dtype=float)
    C = np.asarray(damped_gyric, dtype=float)
    n = Km.shape[-1]
    k = len(shift)
    # Q and Q^H in one stacked solve (the same bits as two)
    Q = np.empty((2, k, n, n), dtype=complex)
    np.multiply(shift[:, None, None], C, out=Q[0])
    Q[0] += Km
    Q[0].reshape(k, n * n)[:, :: n + 1] += (shift**2)[:, None]
    Q[1] = np.conj(np.swapaxes(Q[0], -1, -2))
    rhs = np.broadcast_to(-np.asarray(start), (2, k, n, 1)).reshape(2 * k, n, 1)
    with np.errstate(all="ignore"):
        try:
            both = np.linalg.solve(Q.reshape(2 * k, n, n), rhs)[..., 0]
            x1, y2 = both[:k], both[k:]
        except np.linalg.LinAlgError:
            x1 = y2 = np.full((k, n), np.nan + 0j)
        x = np.concatenate([x1, shift[:, None] * x1], -1)
        y1 = np.einsum("kji,kj->ki", C, y2) + np.conj(shift)[:, None] * y2
        y = np.concatenate([y1, y2], -1)
    return x, y


def condition_numbers(x, y) -> np.ndarray:
    """Eigenvalue condition numbers ``||x|| ||y|| / |y^H x|`` of right/left pairs ``(..., N)``.

    Examples
    --------
    >>> condition_numbers(np.array([[1.0, 0.0]]), np.array([[1.0, 1.0]])).round(6).tolist()
    [1.414214]
    """
    with np.errstate(all="ignore"):
        return (np.linalg.norm(x, axis=-1) * np.linalg.norm(y, axis=-1)
                / np.abs(np.sum(np.conj(y) * x, -1)))


def cluster_labels(w, res) -> np.ndarray:
    """Single-linkage cluster labels of eigenvalues, for stacks ``(..., N)``.

    ``i ~ j`` when ``|w_i - w_j| <= res_i + res_j``; the label of an eigenvalue is the smallest
    index in its cluster (the transitive closure of ``~``, by repeated squaring of the
    adjacency matrix).  :func:`clusters` lists the same clusters of one spectrum.

    Examples
    --------
    >>> cluster_labels(np.array([1.0, 3.0, 1.0 + 1e-9, 1.0 + 2e-8]), np.full(4, 1e-8)).tolist()
    [0, 1, 0, 0]
    """
    w = np.asarray(w)
    res = np.asarray(res, dtype=float)
    N = w.shape[-1]
    d = np.abs(w[..., :, None] - w[..., None, :])
    reach = (d <= (res[..., :, None] + res[..., None, :])).astype(np.float32)
    reach[..., np.arange(N), np.arange(N)] = 1.0  # NaN eigenvalues are their own cluster
    if np.count_nonzero(reach) == reach.size // max(N, 1):  # every one alone
        return np.broadcast_to(np.arange(N), w.shape).copy()
    for _ in range(max(1, int(np.ceil(np.log2(max(N, 2)))))):
        grown = ((reach @ reach) > 0).astype(np.float32)
        if np.array_equal(grown, reach):
            break
        reach = grown
    return np.argmax(reach > 0, axis=-1)


def clusters(w: np.ndarray, res: np.ndarray) -> list[np.ndarray]:
    """Single-linkage clusters of eigenvalues: ``i ~ j`` when ``|w_i - w_j| <= res_i + res_j``.

    Returns
    -------
    list of numpy.ndarray of int
        The indices of each cluster (ascending), clusters in order of their first member
        (:func:`cluster_labels` of one spectrum).

    Examples
    --------
    >>> [c.tolist() for c in clusters(np.array([1.0, 1.0 + 1e-9, 3.0]), np.full(3, 1e-8))]
    [[0, 1], [2]]
    """
    labels = cluster_labels(np.asarray(w), np.asarray(res))
    return [np.nonzero(labels == r)[0] for r in np.unique(labels)]


def spectral_verdict(real_parts, resolution):
    """Coarse verdict from real parts alone, for stacks ``(..., N)``.

    ``"unstable"`` if some ``Re > res``, ``"asymptotically_stable"`` if every ``Re < -res``,
    else ``"marginal"`` (eigenvalues on the imaginary axis within resolution: the structure,
    which :func:`gyricstab.theory.stability.assess` examines, decides between ``stable`` and
    ``drift``).

    Examples
    --------
    >>> spectral_verdict([[-1.0, -2.0], [-1.0, 1e-20], [0.5, -1.0]], 1e-15).tolist()
    ['asymptotically_stable', 'marginal', 'unstable']
    """
    re = np.asarray(real_parts, dtype=float)
    res = np.broadcast_to(np.asarray(resolution, dtype=float), re.shape)
    unstable = np.any(re > res, axis=-1)
    asym = np.all(re < -res, axis=-1)
    out = np.where(unstable, "unstable", np.where(asym, "asymptotically_stable", "marginal"))
    return out.astype(object).astype(str)


# --------------------------------------------------------------------------------------
# near-null spaces and their noise: pervasiveness
# --------------------------------------------------------------------------------------
class NullSplit(NamedTuple):
    """The singular-vector split of :func:`null_split` (a named tuple).

    Examples
    --------
    >>> null_split(np.diag([2.0, 1e-15]), 1).basis_sv.tolist()
    [1e-15]
    """

    basis: np.ndarray
    """``(..., n, m)``: the right singular vectors of the ``m`` smallest singular values."""
    others: np.ndarray
    """``(..., n, n - m)``: the other right singular vectors."""
    others_sv: np.ndarray
    """``(..., n - m)``: their singular values."""
    basis_sv: np.ndarray
    """``(..., m)``: the ``m`` smallest singular values."""


def null_split(Q, m: int) -> NullSplit:
    """Split the right singular vectors of ``Q`` into the ``m`` smallest and the rest.

    Examples
    --------
    >>> s = null_split(np.diag([3.0, 1e-14, 2.0]), 1)
    >>> np.abs(s.basis[:, 0]).tolist(), s.others_sv.tolist()
    ([0.0, 1.0, 0.0], [3.0, 2.0])
    """
    _, s, Vh = np.linalg.svd(Q)
    V_all = np.conj(np.swapaxes(Vh, -1, -2))
    n = np.shape(Q)[-1]
    k = min(m, n)
    return NullSplit(V_all[..., :, n - k:], V_all[..., :, : n - k], s[..., : n - k],
                     s[..., n - k:])


def rounding_noise(X, others, svals, scale, norm=None) -> np.ndarray:
    """Rounding noise of ``X V`` when ``V`` is a computed near-null space (first order).

    ``RESOLUTION_SAFETY eps (scale sqrt(sum_j ||X v_j||^2 / s_j^2) + ||X||_2)`` with ``(s_j,
    v_j)`` the other singular pairs of the pencil (``s_j`` floored at ``eps * scale``) and
    ``scale`` the pencil's size; 0 for ``X = 0``.  For stacks: ``X (..., n, n)``, ``others
    (..., n, k)``, ``svals (..., k)``, ``scale (...)``; ``norm`` is ``||X||_2`` when the caller
    has it already (``numpy.linalg.norm(X, 2, axis=(-2, -1))``).

    Examples
    --------
    >>> X = np.diag([1.0, 0.0])
    >>> float(rounding_noise(X, np.array([[1.0], [0.0]]), np.array([2.0]), 4.0)) > 0
    True
    >>> float(rounding_noise(np.zeros((2, 2)), np.eye(2)[:, :1], np.array([2.0]), 4.0))
    0.0
    """
    X = np.asarray(X)
    scale = np.asarray(scale, dtype=float)
    normX = np.linalg.norm(X, 2, axis=(-2, -1)) if norm is None else np.asarray(norm)
    s = np.maximum(svals, _EPS * np.maximum(scale, 1e-300)[..., None])
    contrib = np.linalg.norm(X @ others, axis=-2) / s
    noise = RESOLUTION_SAFETY * _EPS * (scale * np.linalg.norm(contrib, axis=-1) + normX)
    return np.where(normX == 0, 0.0, noise)


def restricted_null(X, V, noise: float) -> tuple[np.ndarray, float]:
    """Basis (within span ``V``) of the ``c`` with ``||X V c|| <= PERVASIVE_MARGIN noise``.

    Returns
    -------
    basis : numpy.ndarray (m, k)
        Coefficients (in the columns of ``V``) of the near-null vectors of ``X V``.
    margin : float
        ``sigma_min(X V) / noise``: how clearly ``X`` acts on every vector of ``span V``
        (the pervasive-damping margin when ``X = Dm``).

    Examples
    --------
    >>> basis, margin = restricted_null(np.diag([1.0, 0.0]), np.eye(2), 1e-15)
    >>> basis.shape, float(margin)
    ((2, 1), 0.0)
    """
    if V.shape[1] == 0:
        return np.zeros((0, 0), dtype=complex), np.inf
    _, s, Wh = np.linalg.svd(X @ V)
    s_full = np.zeros(V.shape[1])
    s_full[: len(s)] = s
    thr = PERVASIVE_MARGIN * noise
    k = int(np.sum(s_full <= thr))
    W = Wh.conj().T
    basis = W[:, V.shape[1] - k:] if k else np.zeros((V.shape[1], 0), dtype=complex)
    margin = s_full[-1] / noise if noise > 0 else (np.inf if s_full[-1] > 0 else 0.0)
    return basis, margin


def damping_clear(stiffness, gyric, damping, frequency, action) -> np.ndarray:
    """Whether damping visibly acts on near-axis modes: the batched pervasiveness test.

    ``action = |Dm u| / |u|`` of a mode near ``i w`` must clear :data:`PERVASIVE_MARGIN` times the
    :func:`rounding_noise` of ``Dm`` on the near-null vector of ``Q0(i w)``
    (:func:`axis_pencil`), with scale ``||Km|| + w^2 + w ||Gm||``: the test
    :func:`gyricstab.theory.stability.assess` applies to each cluster.

    Parameters
    ----------
    stiffness, gyric, damping : array (k, n, n)
    frequency, action : array (k,)

    Examples
    --------
    >>> K, G = np.diag([1.0, 4.0])[None], np.zeros((1, 2, 2))
    >>> D = np.diag([1e-12, 0.0])[None]
    >>> damping_clear(K, G, D, np.array([1.0]), np.array([1e-12])).tolist()
    [True]
    """
    om = np.asarray(frequency, dtype=float)
    split = null_split(axis_pencil(stiffness, gyric, om), 1)
    nK = np.linalg.norm(stiffness, 2, axis=(-2, -1))
    nG = np.linalg.norm(gyric, 2, axis=(-2, -1))
    scale = nK + om**2 + om * nG
    noise = rounding_noise(np.asarray(damping, dtype=float).astype(complex), split.others,
                           split.others_sv, scale)
    return action > PERVASIVE_MARGIN * noise


def axis_damping_margin(stiffness, gyric, damping, frequency) -> np.ndarray:
    """The pervasive-damping margin of a single undamped mode near ``i w``, for stacks.

    ``|Dm u| / noise`` with ``u`` the smallest right singular vector of the Hermitian
    ``Q0(i w)`` (:func:`axis_pencil`) and the noise of :func:`rounding_noise` over the other
    singular pairs, scale ``s_Q = ||Km||_2 + w^2 + w ||Gm||_2``: assess's margin on that
    mode, taken at ``w`` (the batch takes the damped frequency, which differs from the
    undamped one at second order in ``D``).

    Parameters
    ----------
    stiffness, gyric, damping : array (k, n, n)
    frequency : array (k,)

    Examples
    --------
    >>> K, G = np.diag([1.0, 4.0])[None], np.zeros((1, 2, 2))
    >>> D = np.diag([0.0, 1.0])[None]
    >>> axis_damping_margin(K, G, D, np.array([1.0])).tolist()   # the damping misses x1
    [0.0]
    """
    om = np.asarray(frequency, dtype=float)
    Km = np.asarray(stiffness, dtype=float)
    Gm = np.asarray(gyric, dtype=float)
    Dm = np.asarray(damping, dtype=float)
    Q = axis_pencil(Km, Gm, om)
    split = null_split(0.5 * (Q + np.conj(np.swapaxes(Q, -1, -2))), 1)
    nK = np.linalg.norm(Km, 2, axis=(-2, -1))
    nG = np.linalg.norm(Gm, 2, axis=(-2, -1))
    noise = rounding_noise(Dm.astype(complex), split.others, split.others_sv,
                           nK + om**2 + om * nG)
    action = np.linalg.norm(np.einsum("kij,kj->ki", Dm, split.basis[..., 0]), axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(noise > 0, action / np.where(noise > 0, noise, 1.0),
                        np.where(action > 0, np.inf, 0.0))


# --------------------------------------------------------------------------------------
# Krein energy and first-order growth rates
# --------------------------------------------------------------------------------------
def krein_energy(vectors, gyric, frequency) -> np.ndarray:
    """``Re u^H (2 w I - i Gm) u`` of modes ``u`` near ``i w`` of a mass-normalized system.

    For an undamped mode its sign is the Krein signature (the mode's energy ``u^H (w^2 M + K)
    u`` is ``w`` times it, in the original coordinates ``u^H (2 w M - i G) u``); to first
    order in the damping the same holds for the damped mode shape.

    Parameters
    ----------
    vectors : array (..., n) complex
    gyric : array (..., n, n)
    frequency : array (...)

    Examples
    --------
    >>> J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    >>> u = np.array([[1.0, 1j], [1.0, -1j]]) / np.sqrt(2)
    >>> krein_energy(u, 3.0 * np.stack([J, J]), np.array([1.0, 1.0])).round(12).tolist()
    [5.0, -1.0]
    """
    u = np.asarray(vectors)
    om = np.asarray(frequency, dtype=float)
    Gu = np.einsum("...ij,...j->...i", np.asarray(gyric, dtype=float), u)
    return np.real(np.einsum("...i,...i->...", np.conj(u), 2 * om[..., None] * u - 1j * Gu))


def krein_matrix(V, gyric, frequency: float) -> np.ndarray:
    """``V^H (2 w I - i Gm) V`` (Hermitian part) on a basis ``V`` of an undamped eigenspace.

    Its eigenvalues' signs are the Krein signatures of the modes of the cluster at ``i w``;
    a zero eigenvalue means a Jordan block.

    Examples
    --------
    >>> np.round(krein_matrix(np.eye(2), np.zeros((2, 2)), 1.5).real, 12).tolist()
    [[3.0, 0.0], [0.0, 3.0]]
    """
    w = frequency
    H = V.conj().T @ (2 * w * V - 1j * (gyric @ V))
    return 0.5 * (H + H.conj().T)


class FirstOrder(NamedTuple):
    """The first-order damping estimates of :func:`first_order_growth` (a named tuple).

    Examples
    --------
    >>> fo = first_order_growth(np.ones((1, 1), dtype=complex), np.zeros((1, 1, 1)),
    ...                         np.full((1, 1, 1), 0.2), np.array([2.0]))
    >>> fo.damping_work.tolist(), fo.energy.tolist()
    ([0.2], [4.0])
    """

    growth: np.ndarray
    """``-w u^H Dm u / u^H (2 w I - i Gm) u`` [1/s]."""
    damping_work: np.ndarray
    """``Re u^H Dm u``."""
    energy: np.ndarray
    """:func:`krein_energy`."""


def first_order_growth(vectors, gyric, damping, frequency) -> FirstOrder:
    """Growth rates of single modes ``i w`` by first-order perturbation in the damping.

    ``d lambda = -w u^H Dm u / u^H (2 w I - i Gm) u`` (``-d/(2m)`` for one oscillator), for
    stacks: ``vectors (k, n)``, ``gyric, damping (k, n, n)``, ``frequency (k,)``.  For a
    cluster of modes use :func:`cluster_growth`.

    Examples
    --------
    >>> fo = first_order_growth(np.array([[1.0 + 0j]]), np.zeros((1, 1, 1)),
    ...                         np.array([[[0.2]]]), np.array([2.0]))
    >>> fo.growth.tolist()
    [-0.1]
    """
    u = np.asarray(vectors)
    om = np.asarray(frequency, dtype=float)
    uDu = np.real(np.einsum("ki,kij,kj->k", np.conj(u), np.asarray(damping, dtype=float), u))
    energy = krein_energy(u, gyric, om)
    with np.errstate(all="ignore"):
        growth = -om * uDu / energy
    return FirstOrder(growth, uDu, energy)


#: The relative rounding bound of ``x^H Dm x`` above which it is formed again in twice the
#: precision (:func:`_damping_form`).
FORM_RTOL = 1e-9


def _damping_form(ab, damping, exact=None) -> tuple[np.ndarray, np.ndarray]:
    """``Re x^H D x = a^T D a + b^T D b`` for stacks ``ab = (a, b)`` (k, n, 2), ``x = a +
    i b``, ``D`` symmetric, and its bound ``n eps |x|^T |D| |x|``.

    The plain sum where that rounding bound is below :data:`FORM_RTOL` of it; else in twice
    the precision: ``D a`` and ``D b`` by :func:`~gyricstab.core.exact.dot2`, then their dot
    products with ``a``, ``b`` by it again (the modes the damping barely reaches, whose terms
    cancel), on ``exact(rows)`` where given (the vectors of those rows formed in twice the
    precision too).  The bound stays what the form of the double ``D`` resolves: its entries
    are rounded themselves."""
    D = np.asarray(damping, dtype=float)
    d = np.sum(ab * (D @ ab), (-2, -1))
    aab = np.abs(ab)
    bound = D.shape[-1] * _EPS * np.sum(aab * (np.abs(D) @ aab), (-2, -1))
    redo = np.flatnonzero(~(bound <= FORM_RTOL * np.abs(d)))
    if len(redo):
        from ..core.exact import dot2

        abr = ab[redo] if exact is None else exact(redo)
        a, b, Dr = abr[:, :, 0], abr[:, :, 1], D[redo]
        Dx = np.concatenate([dot2(Dr, a[:, None, :]), dot2(Dr, b[:, None, :])], -1)
        d[redo] = dot2(np.concatenate([a, b], -1), Dx)
    return d, bound


#: A near-axis eigenvalue nearer another one than ``CLUSTER_GAP`` times its resolution is
#: taken as in a cluster (its dense eigenvector is then a mix of the cluster's).
CLUSTER_GAP = 1e3


def gap_to_others(w, cols) -> np.ndarray:
    """The distance of eigenvalue ``w[k, cols[k]]`` to the nearest other eigenvalue of its
    row ``w[k]`` (its exact conjugate apart), for stacks ``w (k, N)``, ``cols (k,)``.

    Examples
    --------
    >>> gap_to_others(np.array([[1j, -1j, 1.1j]]), np.array([0])).round(12).tolist()
    [0.1]
    """
    w = np.asarray(w)
    k = np.arange(len(cols))
    lam = w[k, cols]
    gap = np.abs(w - lam[:, None])
    gap[k, cols] = np.inf
    gap[np.abs(w - np.conj(lam)[:, None]) == 0] = np.inf
    return gap.min(-1)


def pencil_rayleigh(vectors, stiffness, gyric, damping, near, physical=None):
    """The eigenvalue nearest ``near`` that an eigenvector of the damped pencil gives:
    the root of ``m s^2 + (g + d) s + k = 0``, ``m = x^H x``, ``g = x^H Gm x``, ``d = x^H Dm
    x``, ``k = x^H Km x`` (``x^H Q(s) x = 0`` at the eigenvalue), and the bound of its real
    part that the damping form resolves.

    For a simple eigenvalue this holds to all orders in the damping, and its error is second
    order in the vector's: the pencil is Hermitian on the axis, so left and right vectors of a
    weakly damped mode differ by the damping.  Its real part comes from ``d``, so a weakly
    damped mode's decay rate is found to many digits where the dense eigenvalue's real part
    is below its resolution -- including where the damping is strong on other modes and
    first-order perturbation (:func:`first_order_growth`) fails (docs/accuracy.md).

    ``d`` is formed in twice the precision (:func:`_damping_form`) where its rounding bound
    exceeds :data:`FORM_RTOL` of it: for a mode the damping barely reaches, ``x`` lies near
    the null space of ``Dm`` and the terms of ``x^H Dm x`` cancel (a plain sum was off by up
    to 8e-2 of ``d`` on one-tether designs).  With ``physical = (L^-1, D)`` (``Dm = L^-1 D
    L^-T``) it is formed as ``z^T D z``, ``z = L^-T x``, on the damping matrix itself: the
    congruence rounds ``Dm``'s entries on the scale of the large ones it mixes, and on a mode
    the damping barely reaches that gave ``x^H Dm x < 0`` (the wrong sign of a decay rate
    1e-19 of ``|lambda|``; the review's tether at the body's mass centre).  The bound is
    ``|ds/dd|`` times the form's ``n eps |z|^T |D| |z|`` (the entries of ``D`` are rounded
    themselves): within it the sign of the real part is not resolved.  The smaller root is
    taken from the larger by Vieta's rule (no cancellation in its real part).

    Parameters
    ----------
    vectors : array (k, n) complex
        Eigenvectors (their displacement part, mass-normalized coordinates).
    stiffness, gyric, damping : array (k, n, n)
        ``Km``, ``Gm``, ``Dm`` (``damping`` is not used with ``physical``).
    near : array (k,) complex
        The eigenvalue each vector belongs to (the root nearest it is returned).
    physical : (array (k, n, n), array (k, n, n)), optional
        ``L^-1`` and ``D``: the damping form on ``D`` itself.

    Returns
    -------
    root : numpy.ndarray (k,) complex
    bound : numpy.ndarray (k,)
        What the form resolves of ``root.real``.

    Examples
    --------
    >>> K, G, D = np.array([[[4.0]]]), np.zeros((1, 1, 1)), np.array([[[1e-9]]])
    >>> s, bound = pencil_rayleigh(np.ones((1, 1), dtype=complex), K, G, D, np.array([2j]))
    >>> float(s[0].real), round(float(s[0].imag), 12)      # -d / 2, sqrt(4 - d^2 / 4)
    (-5e-10, 2.0)
    >>> bool(bound[0] < 1e-24)
    True
    """
    x = np.asarray(vectors, dtype=complex)
    ab = np.stack([x.real, x.imag], -1)  # (k, n, 2): x = a + i b, real products only

    def applied(A):
        return np.asarray(A, dtype=float) @ ab

    Kab, Gab = applied(stiffness), applied(gyric)
    m = np.sum(ab * ab, (-2, -1))
    c = np.sum(ab * Kab, (-2, -1))  # x^H K x = a^T K a + b^T K b (K symmetric)
    g = 2.0 * np.sum(ab[..., 0] * Gab[..., 1], -1)  # x^H G x = 2i a^T G b (G skew)
    if physical is None:
        d, form = _damping_form(ab, damping)
    else:  # on z = L^-T x, itself in twice the precision where the form needs it
        from ..core.exact import dot2

        Lt = np.swapaxes(np.asarray(physical[0], dtype=float), -1, -2)

        def exact(rows):
            return np.stack([dot2(Lt[rows], ab[rows, None, :, k]) for k in (0, 1)], -1)

        d, form = _damping_form(Lt @ ab, np.asarray(physical[1], dtype=float), exact)
    b = 1j * g + d
    with np.errstate(all="ignore"):
        disc = np.sqrt(b * b - 4.0 * m * c + 0j)
        plus, minus = -b + disc, -b - disc
        big = np.where(np.abs(plus) >= np.abs(minus), plus, minus) / (2.0 * m)
        small = (c / m) / big
        root = np.where(np.abs(big - near) <= np.abs(small - near), big, small)
        bound = np.abs(root / (2.0 * m * root + b)) * form  # |ds/dd| times the form's bound
    return root, bound


def cluster_growth(V, damping, krein: np.ndarray, frequency: float):
    """First-order growth rates of a cluster of undamped modes at ``i w`` (basis ``V``).

    ``-w mu`` with ``(V^H Dm V) c = mu H c``, ``H`` the :func:`krein_matrix`: the modes the
    damping splits the cluster into, with the Krein sign ``sign(c^H H c)`` of each.

    Returns
    -------
    growth : numpy.ndarray (m,)
        In the order of ``|mu|`` ascending.
    signs : list of int
        Krein signatures, same order.

    Examples
    --------
    >>> g, s = cluster_growth(np.eye(2), np.diag([0.2, 0.4]), 4.0 * np.eye(2), 2.0)
    >>> np.round(g, 12).tolist(), s
    ([-0.1, -0.2], [1, 1])
    """
    Dv = V.conj().T @ damping @ V
    Dv = 0.5 * (Dv + Dv.conj().T)
    mu, C = sla.eig(Dv, krein)
    order = np.argsort(np.abs(mu))
    growth = np.array([-frequency * float(np.real(mu[j])) for j in order])
    signs = [int(np.sign(np.real(C[:, j].conj() @ krein @ C[:, j]))) for j in order]
    return growth, signs


# --------------------------------------------------------------------------------------
# the cross-check and the precision limits
# --------------------------------------------------------------------------------------
def eigenvalue_verdict(growth, on_axis, defective) -> np.ndarray:
    """The eigenvalues' verdict from the growth rates as reported, for stacks ``(..., N)``.

    ``unstable`` if some growth rate is > 0, else ``drift`` if an on-axis eigenvalue is
    defective, else ``stable`` if one is on the axis, else ``asymptotically_stable``.

    Parameters
    ----------
    growth : array (..., N)
        The growth rates reported.
    on_axis, defective : array (..., N) bool
        On the imaginary axis (growth exactly 0); defective there.

    Returns
    -------
    numpy.ndarray (...) of str

    Examples
    --------
    >>> eigenvalue_verdict([[-1.0, 0.0], [-1.0, 2.0]], [[False, True], [False, False]],
    ...                    [[False, False], [False, False]]).tolist()
    ['stable', 'unstable']
    """
    g = np.asarray(growth, dtype=float)
    on = np.asarray(on_axis, dtype=bool)
    df = np.asarray(defective, dtype=bool)
    out = np.where(np.any(g > 0, -1), "unstable",
                   np.where(np.any(df & on, -1), "drift",
                            np.where(np.any(on, -1), "stable", "asymptotically_stable")))
    return np.asarray(out).astype(object).astype(str)


class CrossCheck(NamedTuple):
    """What the eigenvalues allow, for :func:`cross_check_bounds` (a named tuple).

    Examples
    --------
    >>> cross_check_bounds([[1e-14 + 1j, -1.0]], [[1e-15, 1e-15]], [[1e-14, -1.0]],
    ...                    [[True, True]], [[False, False]], [[False, False]]).n_possible.tolist()
    [1]
    """

    verdicts: tuple
    """Three ``(...,)`` arrays of str: the eigenvalues' verdict with every uncertain sign taken
    negative, zero (on the axis) and positive."""
    n_sure: np.ndarray
    """Growth rates > 0 whose sign is certain."""
    n_possible: np.ndarray
    """Growth rates that may be > 0 (the certain ones and the uncertain ones)."""
    uncertain: np.ndarray
    """``(..., N)``: dense real parts within ``band`` resolutions of zero."""


def cross_check_bounds(eigenvalues, resolution, growth, dense, on_axis, defective,
                       band: float = CROSS_CHECK_BAND, unresolved=None) -> CrossCheck:
    """The eigenvalue verdicts and unstable-root counts the spectrum allows, for stacks.

    A dense real part taken as resolved (``dense``, ``|Re| > res``) may still have the wrong
    sign when the resolution, a first-order bound with a safety factor, is underestimated
    (an ill-conditioned or clustered eigenvalue, whose condition number comes from the same
    rounded eigenvectors): within ``band * res`` its sign is *uncertain*.  First-order
    estimates and structural zeros are taken as they are; an ``unresolved`` real part
    (reported 0: no estimate resolves its sign) is uncertain too.  The theorem and the
    eigenvalues disagree only if no choice of the uncertain signs reconciles them
    (docs/accuracy.md).

    Parameters
    ----------
    eigenvalues, resolution, growth : array (..., N)
        Dense eigenvalues, their resolution, the growth rates reported.
    dense, on_axis, defective : array (..., N) bool
        Growth from the dense value; on the axis; defective there.
    band : float
    unresolved : array (..., N) bool, optional

    Returns
    -------
    CrossCheck

    Examples
    --------
    >>> cc = cross_check_bounds([[2e-15 + 1j, 5e-12 + 2j]], [[1e-15, 1e-15]],
    ...                         [[2e-15, 5e-12]], [[True, True]], [[False, False]],
    ...                         [[False, False]])
    >>> [v.tolist() for v in cc.verdicts], cc.n_sure.tolist(), cc.n_possible.tolist()
    ([['unstable'], ['unstable'], ['unstable']], [1], [2])
    """
    w = np.asarray(eigenvalues)
    res = np.asarray(resolution, dtype=float)
    g = np.asarray(growth, dtype=float)
    on = np.asarray(on_axis, dtype=bool)
    df = np.asarray(defective, dtype=bool)
    unsure = np.asarray(dense, dtype=bool) & (np.abs(w.real) <= band * res)
    if unresolved is not None:
        unsure = unsure | np.asarray(unresolved, dtype=bool)
    mag = np.where(unsure, np.maximum(np.abs(g), np.finfo(float).tiny), 0.0)
    verdicts = (eigenvalue_verdict(np.where(unsure, -mag, g), on & ~unsure, df),
                eigenvalue_verdict(np.where(unsure, 0.0, g), on | unsure, df & ~unsure),
                eigenvalue_verdict(np.where(unsure, mag, g), on & ~unsure, df))
    n_sure = np.sum((g > 0) & ~unsure, -1)
    n_possible = np.sum((g > 0) | unsure, -1)
    return CrossCheck(verdicts, n_sure, n_possible, unsure)


def zero_floor(eigenvalues) -> np.ndarray:
    """``n * eps * max|eig|``: the symmetric eigensolver's own rounding, for stacks ``(..., n)``.

    An eigenvalue counted as zero (:func:`zero_tolerance`, 100 times this) but above this
    floor may be a genuine, unresolved small eigenvalue: :func:`precision_notes` says so.

    Examples
    --------
    >>> bool(zero_floor([1.0, 0.0]) == 2 * np.finfo(float).eps)
    True
    """
    ev = np.asarray(eigenvalues, dtype=float)
    return ev.shape[-1] * _EPS * np.max(np.abs(ev), axis=-1, initial=0.0)


def min_damping_ratio(eigenvalues, growth) -> np.ndarray:
    """The smallest damping ratio ``-g / |g + i Im w|`` over the eigenvalues with ``Im >= 0``,
    nan where that is 0 (for stacks ``(..., N)``; nan where every one is nan).

    Examples
    --------
    >>> min_damping_ratio(np.array([[-1.0 + 1j, -1.0 - 1j, 0j]]), np.array([[-1.0, -1.0, 0.0]]))
    array([0.70710678])
    """
    w = np.asarray(eigenvalues)
    g = np.asarray(growth, dtype=float)
    absl = np.hypot(g, w.imag)
    with np.errstate(all="ignore"):
        zeta = np.where((w.imag >= 0) & (absl > 0), -g / absl + 0.0, np.nan)
    return np.where(np.all(np.isnan(zeta), -1), np.nan,
                    np.nanmin(np.where(np.isnan(zeta), np.inf, zeta), -1))


def precision_notes(stiffness_eigenvalues, zero_tol, zeta, unresolved, lost, margin,
                    damped) -> tuple[np.ndarray, np.ndarray]:
    """Which verdicts double precision limited, and a sentence saying what, for stacks.

    Parameters
    ----------
    stiffness_eigenvalues : array (P, n)
        Eigenvalues of ``Km``.
    zero_tol : array (P,)
        Their zero tolerance (:func:`zero_tolerance`).
    zeta : array (P,)
        The smallest damping ratio reported (:func:`min_damping_ratio`).
    unresolved : array (P,) int
        Eigenvalues (``Im >= 0``) with ``|Re|`` below resolution and no estimate that resolves
        its sign.
    lost : array (P,) int
        Eigenvalues (``Im >= 0``, not a structural zero) with ``|lambda| <= resolution``:
        not resolved even in modulus.
    margin : array (P,)
        The pervasive margin.
    damped : array (P,) bool
        ``D`` is not zero.

    Returns
    -------
    limited : numpy.ndarray (P,) bool
    note : numpy.ndarray (P,) object
        ``""`` where nothing limited the precision; else the reasons, joined by ``"; "``.

    Examples
    --------
    >>> lim, note = precision_notes(np.array([[1e-14, 1.0]]), np.array([1e-13]), [0.1], [0], [0],
    ...                             [1e6], [True])
    >>> bool(lim[0]), note[0].split(' (')[0]
    (True, '1 stiffness eigenvalue(s) counted as zero lie above the eigensolver rounding')
    """
    kev = np.abs(np.asarray(stiffness_eigenvalues, dtype=float))
    tol = np.asarray(zero_tol, dtype=float)
    floor = zero_floor(kev)
    big = np.max(kev, -1, initial=0.0)
    hidden = (kev <= tol[:, None]) & (kev > floor[:, None])
    zeta = np.asarray(zeta, dtype=float)
    unresolved = np.asarray(unresolved)
    lost = np.asarray(lost)
    margin = np.asarray(margin, dtype=float)
    band = (np.asarray(damped, dtype=bool) & (margin > PRECISION_BAND * PERVASIVE_MARGIN)
            & (margin <= PERVASIVE_MARGIN))
    P = kev.shape[0]
    note = np.full(P, "", dtype=object)
    limited = np.zeros(P, dtype=bool)
    flagged = hidden.any(-1) | (lost > 0) | (unresolved > 0) | ~np.isfinite(zeta) | band
    for p in np.nonzero(flagged)[0].tolist():
        why = []
        if hidden[p].any():
            rel = kev[p][hidden[p]] / big[p]
            span = f"{rel.min():.2g}" + (f" .. {rel.max():.2g}" if len(rel) > 1 else "")
            why.append(f"{len(rel)} stiffness eigenvalue(s) counted as zero lie above the "
                       f"eigensolver rounding ({span} of the largest; floor "
                       f"{floor[p] / big[p]:.2g}, tolerance {tol[p] / big[p]:.2g}): the "
                       "spread of K exceeds double precision")
        if lost[p]:
            why.append(f"{int(lost[p])} eigenvalue(s) not resolved even in modulus "
                       "(|lambda| <= resolution): the spectrum spans more than double "
                       "precision resolves")
        if unresolved[p]:
            why.append(f"{int(unresolved[p])} eigenvalue(s) with |Re| below resolution and "
                       "no estimate that resolves its sign (growth reported as 0)")
        if not np.isfinite(zeta[p]):
            why.append("the smallest damping ratio is not finite")
        if band[p]:
            why.append(f"the damping acts on a mode only within rounding noise (pervasive "
                       f"margin {margin[p]:.2g}, certified above {PERVASIVE_MARGIN:g}): "
                       "not certified pervasive")
        limited[p] = True
        note[p] = "; ".join(why)
    return limited, note


def spectrum_precision(stiffness_eigenvalues, rtol, eigenvalues, resolution, growth,
                       structural, unresolved, margin, damped) -> tuple[np.ndarray, np.ndarray]:
    """:func:`precision_notes` of analysed spectra (stacks ``(P, N)``): what ``assess`` flags.

    ``structural``: growth kept at its value by the structure (a zero, or on the axis);
    ``unresolved``: below resolution with no estimate.  An eigenvalue with ``Im >= 0`` that
    is neither and has ``|lambda| <= res`` is not resolved even in modulus.

    Examples
    --------
    >>> w = np.array([[1e-20 + 1e-3j, 1e-20 - 1e-3j]])
    >>> lim, note = spectrum_precision(np.array([[1.0]]), ZERO_RTOL, w, np.full((1, 2), 1.0),
    ...                                np.zeros((1, 2)), np.zeros((1, 2), bool),
    ...                                np.zeros((1, 2), bool), [0.0], [False])
    >>> bool(lim[0]), note[0].split(":")[0]
    (True, '1 eigenvalue(s) not resolved even in modulus (|lambda| <= resolution)')
    """
    kev = np.asarray(stiffness_eigenvalues, dtype=float)
    w = np.asarray(eigenvalues)
    upper = w.imag >= 0
    unres = np.asarray(unresolved, dtype=bool) & upper
    lost = upper & ~np.asarray(structural, dtype=bool) & ~unres & (
        np.hypot(w.real, w.imag) <= np.asarray(resolution, dtype=float))
    return precision_notes(kev, zero_tolerance(kev, rtol), min_damping_ratio(w, growth),
                           unres.sum(-1), lost.sum(-1), margin, damped)
