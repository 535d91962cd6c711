"""Batched verdicts of stacks of mass-normalized gyric systems: the sweeps' fast path.

:func:`classify_batch` decides a point only where the answer cannot differ from
:func:`gyricstab.theory.stability.assess`, and leaves every other point to it.  It is built
from the pieces ``assess`` uses: the spectral toolkit (:mod:`gyricstab.theory.spectral`) for
the state matrix, resolutions, inverse iteration, the pervasiveness noise and first-order
growth rates, and the theorem registry (:mod:`gyricstab.theory.theorems`), whose entries'
batched rules turn what the spectrum shows clearly into verdicts.

Examples
--------
>>> import numpy as np
>>> out = classify_batch(np.diag([1.0, 2.0])[None], np.zeros((1, 2, 2)),
...                      0.01 * np.eye(2)[None])
>>> out["decided"].tolist(), out["verdict"].tolist()
([True], ['asymptotically_stable'])
"""

from __future__ import annotations

import numpy as np

from gyricstab.theory.spectral import (
    ZERO_RTOL,
    condition_numbers,
    damping_clear,
    first_order_growth,
    inertia_counts,
    inverse_iteration,
    normalized_state_matrix,
    resolution_cap,
    resolution_from_condition,
)
from gyricstab.theory.theorems import REGISTRY, BatchFacts, theorem_index

__all__ = ["classify_batch"]

_EPS = np.finfo(float).eps


def classify_batch(Km, Gm, Dm, rtol: float = ZERO_RTOL, separation: float = 10.0,
                   max_near: int = 4) -> dict[str, np.ndarray]:
    """Verdicts of a stack of mass-normalized gyric systems, where they are clear-cut.

    The fast path of the sweeps.  It decides a point only where the answer cannot differ
    from :func:`gyricstab.theory.stability.assess`, and leaves every other point
    (``decided = False``) to it:

    * the dense eigenvalues of the state matrix (eigenvalues only);
    * eigenvalues farther from the imaginary axis than ``RESOLUTION_SAFETY * sqrt(eps) *
      ||A||_F`` (the largest resolution
      :func:`~gyricstab.theory.spectral.eigenvalue_resolution` ever assigns) are resolved
      whatever their condition number;
    * for each of the (at most ``max_near``) eigenvalues nearer the axis, one step of
      inverse iteration gives the right and left eigenvectors, hence the condition number
      and the resolution ``res_j``.  A real part beyond ``separation * res_j`` stands; below
      ``res_j / separation`` the first-order perturbation estimate
      ``-w u^H D u / u^H (2 w - i G) u`` is used
      when ``D`` clearly acts on the mode (``|D u|`` above ten times the rounding noise of
      ``assess``'s pervasive-damping test);
    * a single zero eigenvalue of ``K`` on which ``D`` vanishes (``v0^T D v0 = 0``) gives a
      double zero eigenvalue with a Jordan chain (a solution ``K x = -(G + D) v0`` exists
      exactly when ``v0^T D v0 = 0``): drift, the free yaw of a square antenna.

    Then each point goes to the theorem of :data:`~gyricstab.theory.theorems.REGISTRY` that
    applies to it (presuming damping, where there is some, to be pervasive), and that
    theorem's batched rule decides or not.  Decided are: asymptotically stable with K > 0
    (Kelvin–Tait–Chetaev, damping pervasive), unstable where the theorem does not hinge on
    pervasiveness, drift from one free coordinate, and, with no damping at all, stable for
    K > 0 (Kelvin–Tait–Chetaev) or drift for K >= 0 with one free coordinate (energy bounds
    everything but it).  Clusters of near-axis eigenvalues, marginal damping, even negative
    index with damping and anything the theorems and eigenvalues disagree on are left to
    ``assess``.

    Parameters
    ----------
    Km, Gm, Dm : array (N, n, n)
        ``L^-1 X L^-T`` of stiffness, gyric and damping matrices, ``M = L L^T``
        (:func:`~gyricstab.theory.spectral.mass_normalize`).
    rtol : float
        Zero tolerance factor of the inertia (as :func:`gyricstab.theory.stability.inertia`).
    separation : float
        How many resolutions a real part must clear to count as resolved.
    max_near : int
        Points with more near-axis eigenvalues (upper half-plane) are left undecided.

    Returns
    -------
    dict of arrays over N
        ``decided`` (bool), ``verdict``, ``theorem`` (str, ``""`` where undecided),
        ``max_real`` (float), ``min_damping_ratio`` (float), ``pervasive`` (object: True,
        False or None), ``n_neg``, ``n_zero`` (int), ``eigenvalues`` (N, 2n) complex,
        ``growth`` (N, 2n): the real parts used (perturbation estimates where they apply).

    Examples
    --------
    >>> J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    >>> K = np.stack([np.diag([1.0, 2.0]), np.diag([-1.0, 2.0])])
    >>> out = classify_batch(K, 0.5 * np.stack([J, J]), 0.01 * np.stack([np.eye(2)] * 2))
    >>> out["verdict"].tolist(), out["theorem"].tolist()
    (['asymptotically_stable', 'unstable'], ['kelvin_tait_chetaev', \
'thomson_tait_chetaev_odd_index'])
    """
    Km, Gm, Dm = (np.asarray(x, dtype=float) for x in (Km, Gm, Dm))
    N = Km.shape[0]
    _, n_zero, n_neg = inertia_counts(np.linalg.eigvalsh(Km), rtol)
    gz = ~np.any(Gm != 0, axis=(-2, -1))
    dz = ~np.any(Dm != 0, axis=(-2, -1))
    A = normalized_state_matrix(Km, Gm, Dm)
    with np.errstate(all="ignore"):
        w = np.linalg.eigvals(A)
    normA = np.linalg.norm(A, axis=(-2, -1))
    growth = w.real.copy()
    finite = np.all(np.isfinite(w), -1)
    undecided = ~finite

    free = _free_coordinate(Km, Dm, n_zero)
    undecided |= (n_zero == 1) & ~free | (n_zero > 1)
    zero_pair = _zero_pair(w, free)
    growth[zero_pair] = 0.0

    near = (np.abs(w.real) <= resolution_cap(normA)[:, None]) & (w.imag >= 0) & ~zero_pair
    undecided |= near.sum(-1) > max_near
    rows, cols = np.nonzero(near & ~undecided[:, None])
    if len(rows):
        _near_axis(Km, Gm, Dm, w, normA, rows, cols, separation, growth, undecided)

    facts = BatchFacts(n_neg, n_zero, gz, dz, pervasive=~dz, resolved=~undecided,
                       growing=np.any(growth > 0, -1), free=free, finite=finite)
    verdict, theorem, pervasive, undamped = _decide(facts, N)
    growth[undamped] = 0.0
    decided = verdict != ""
    return {
        "decided": decided, "verdict": verdict, "theorem": theorem,
        "max_real": np.where(decided, growth.max(-1), np.nan),
        "min_damping_ratio": np.where(decided, _min_damping_ratio(w, growth, zero_pair),
                                      np.nan),
        "pervasive": pervasive, "n_neg": n_neg, "n_zero": n_zero, "eigenvalues": w,
        "growth": growth,
    }


def _free_coordinate(Km, Dm, n_zero) -> np.ndarray:
    """Points with one zero eigenvalue of ``K`` on whose null vector ``v0`` the damping
    vanishes (``v0^T D v0 = 0``): a free coordinate, the double zero is a Jordan block."""
    N, n = Km.shape[0], Km.shape[-1]
    one = np.nonzero(n_zero == 1)[0]
    free = np.zeros(N, dtype=bool)
    if len(one):  # the null vector v0, only where there is exactly one
        kev1, kvec1 = np.linalg.eigh(Km[one])
        v0 = kvec1[np.arange(len(one)), :, np.argmin(np.abs(kev1), -1)]
        d0 = np.einsum("ni,nij,nj->n", v0, Dm[one], v0)
        normD = np.linalg.norm(Dm[one], axis=(-2, -1))  # Frobenius: a bound on the 2-norm
        free[one] = d0 <= ZERO_RTOL * n * _EPS * normD
    return free


def _zero_pair(w, free) -> np.ndarray:
    """The two eigenvalues nearest zero of the points with a free coordinate."""
    zero_pair = np.zeros(w.shape, dtype=bool)
    if np.any(free):
        two = np.argsort(np.abs(w), -1)[:, :2]
        rows = np.nonzero(free)[0]
        zero_pair[rows[:, None], two[rows]] = True
    return zero_pair


def _start_vector(n: int, k: int) -> np.ndarray:
    """The (fixed, pseudo-random) start vector of inverse iteration, ``(k, n, 1)``."""
    rng = np.random.default_rng(12345)
    r = (rng.standard_normal(n) + 1j * rng.standard_normal(n))[None, :, None]
    return np.broadcast_to(r, (k, n, 1))


def _near_axis(Km, Gm, Dm, w, normA, rows, cols, separation, growth, undecided) -> None:
    """Resolve the near-axis eigenvalues ``w[rows, cols]`` (in place on ``growth`` and
    ``undecided``): condition numbers by inverse iteration, first-order estimates."""
    n = Km.shape[-1]
    lam = w[rows, cols]
    # the nearest other eigenvalue (its conjugate apart): a cluster is left to assess
    gap = np.abs(w[rows] - lam[:, None])
    gap[np.arange(len(rows)), cols] = np.inf
    gap[np.abs(w[rows] - np.conj(lam)[:, None]) == 0] = np.inf
    gap = gap.min(-1)
    floor = resolution_from_condition(normA[rows], 1.0)  # kappa = 1
    shift = lam + floor * (1 + 1j)
    x, y = inverse_iteration(Km[rows], Gm[rows] + Dm[rows], shift, _start_vector(n, len(rows)))
    kappa = condition_numbers(x, y)
    with np.errstate(all="ignore"):
        res = np.minimum(resolution_from_condition(normA[rows], kappa),
                         resolution_cap(normA[rows]))
        u = x[:, :n]
        om = lam.imag
        fo = first_order_growth(u, Gm[rows], Dm[rows], om)
        uu = np.real(np.sum(np.conj(u) * u, -1))
    # inverse iteration mixes in other modes by ~res/gap: keep clear of clusters
    clustered = gap <= 1e3 * np.maximum(res, floor)
    resolved = np.abs(lam.real) > separation * res
    damped = np.zeros(len(rows), dtype=bool)
    weak = np.nonzero(~resolved & (om > 0) & (fo.damping_work > 0))[0]
    if len(weak):
        rw = rows[weak]
        Du = np.linalg.norm(np.einsum("kij,kj->ki", Dm[rw], u[weak]), axis=-1)
        damped[weak] = damping_clear(Km[rw], Gm[rw], Dm[rw], om[weak], Du / np.sqrt(uu[weak]))
    # the estimate applies to an oscillating mode on the axis whose dense real part is
    # clearly below resolution (assess makes the same choice); the band in between
    # (res / separation .. separation * res) is left to assess
    below = np.abs(lam.real) < res / separation
    usable = below & damped & (om > 0) & (np.abs(fo.growth) <= separation * res)
    bad = ~np.isfinite(kappa) | clustered | ~(resolved | usable)
    undecided[rows[bad]] = True
    pick = usable & ~bad
    growth[rows[pick], cols[pick]] = fo.growth[pick]
    # the conjugate partner gets the same growth rate
    partner = np.argmin(np.abs(w[rows] - np.conj(lam)[:, None]), -1)
    growth[rows[pick], partner[pick]] = fo.growth[pick]


def _decide(facts: BatchFacts, N: int):
    """Each point to the registry entry that applies; that entry's batched rule decides."""
    verdict = np.full(N, "", dtype=object)
    theorem = np.full(N, "", dtype=object)
    pervasive = np.full(N, None, dtype=object)
    undamped = np.zeros(N, dtype=bool)
    index = theorem_index(facts)
    for i, t in enumerate(REGISTRY):
        mine = index == i
        if not np.any(mine):
            continue
        for outcome in t.batched(facts):
            hit = mine & outcome.mask
            verdict[hit] = outcome.verdict
            theorem[hit] = t.id
            pervasive[hit] = outcome.pervasive
            if outcome.undamped:
                undamped |= hit
    return verdict, theorem, pervasive, undamped


def _min_damping_ratio(w, growth, zero_pair) -> np.ndarray:
    """Smallest ``-growth / |w|`` over the upper half-plane (the free pair apart)."""
    with np.errstate(all="ignore"):
        absw = np.abs(w)
        zeta = np.where((w.imag >= 0) & (absw > 0) & ~zero_pair, -growth / absw, np.nan)
        return np.where(np.all(np.isnan(zeta), -1), np.nan,
                        np.nanmin(np.where(np.isnan(zeta), np.inf, zeta), -1))
