"""The analysis of :func:`gyricstab.theory.stability.assess`, for stacks of systems.

:func:`analyse_stack` does, for ``P`` mass-normalized systems at once, everything ``assess``
computes to reach its verdict: the inertia of ``Km``, the structure of the undamped problem
(:func:`~gyricstab.theory.undamped.analyse_undamped_batch`), the dense eigenvalues with their
resolution, each eigenvalue matched to its undamped estimate (:func:`match_estimates`), the
growth rate reported for each (dense where resolved, else the estimate's, else 0), the
eigenvalues' verdict, the theorem of the registry and its verdict.  ``assess`` is this on a
stack of one, plus the modes and the report; :func:`gyricstab.theory.classify.classify_batch`
runs it on the points its cheap screen cannot decide.  Stacked LAPACK calls give the same bits
as one-by-one calls, and every formula is the one ``assess`` applied one system at a time, so
the two agree to the bit.

Examples
--------
>>> import numpy as np
>>> J = np.array([[0.0, 1.0], [-1.0, 0.0]])
>>> s = analyse_stack(np.diag([-1.0, -2.0])[None], 5.0 * J[None], 0.01 * np.eye(2)[None])
>>> s.verdict.tolist(), s.theorem.tolist(), s.pervasive.tolist()
(['unstable'], ['thomson_tait_chetaev_pervasive'], [True])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gyricstab.theory.spectral import (
    CLUSTER_GAP,
    CROSS_CHECK_BAND,
    ZERO_RTOL,
    block_eigh,
    cross_check_bounds,
    eigenvalue_resolution,
    gap_to_others,
    inertia_counts,
    normalized_state_matrix,
    pencil_rayleigh,
    quadratic_pencil,
    sort_order,
    zero_eigenvalues,
)
from gyricstab.theory.theorems import Facts, theorem_agrees, theorem_by_id, theorem_verdict
from gyricstab.theory.undamped import UndampedBatch, analyse_undamped_batch

__all__ = ["SOURCES", "StackAnalysis", "analyse_stack", "match_estimates",
           "unresolved_defective"]

_EPS = np.finfo(float).eps

SOURCES = ("dense", "perturbation", "structure", "unresolved")
"""Where a growth rate comes from (``StackAnalysis.source`` indexes this tuple)."""


@dataclass
class StackAnalysis:
    """Result of :func:`analyse_stack`: per point and per eigenvalue, as arrays.

    Attributes
    ----------
    eigenvalues, vectors, resolution : numpy.ndarray (P, N), (P, N, N), (P, N)
        Dense eigenvalues of the state matrix in :func:`~gyricstab.theory.spectral.sort_order`,
        their right eigenvectors and resolutions.
    growth : numpy.ndarray (P, N)
        The growth rate reported per eigenvalue.
    source : numpy.ndarray (P, N) int
        Index into :data:`SOURCES`.
    perturbation : numpy.ndarray (P, N)
        The matched first-order estimate's real part (nan where there is none).
    agrees : numpy.ndarray (P, N) int
        Where both resolve, whether dense and perturbation agree (1, 0; -1: not compared).
    on_axis, defective : numpy.ndarray (P, N) bool
    krein : numpy.ndarray (P, N) int
        Krein signature of the matched undamped mode (0 for None).
    eigenvalue_verdict, theorem, theorem_verdict, verdict : numpy.ndarray (P,) str
    consistent : numpy.ndarray (P,) bool
    n_unstable, n_pos, n_zero, n_neg : numpy.ndarray (P,) int
    gyric_zero, damping_zero, pervasive : numpy.ndarray (P,) bool
    undamped : UndampedBatch
    stiffness_eigenvalues : numpy.ndarray (P, n)
        Of ``Km`` (:func:`~gyricstab.theory.spectral.block_eigh`), as the inertia counts.

    Examples
    --------
    >>> s = analyse_stack(np.diag([1.0, 4.0])[None], np.zeros((1, 2, 2)), 0.1 * np.eye(2)[None])
    >>> s.verdict.tolist(), [SOURCES[k] for k in s.source[0]]
    (['asymptotically_stable'], ['dense', 'dense', 'dense', 'dense'])
    """

    eigenvalues: np.ndarray
    vectors: np.ndarray
    resolution: np.ndarray
    growth: np.ndarray
    source: np.ndarray
    perturbation: np.ndarray
    agrees: np.ndarray
    on_axis: np.ndarray
    defective: np.ndarray
    krein: np.ndarray
    eigenvalue_verdict: np.ndarray
    theorem: np.ndarray
    theorem_verdict: np.ndarray
    verdict: np.ndarray
    consistent: np.ndarray
    n_unstable: np.ndarray
    n_pos: np.ndarray
    n_zero: np.ndarray
    n_neg: np.ndarray
    gyric_zero: np.ndarray
    damping_zero: np.ndarray
    pervasive: np.ndarray
    undamped: UndampedBatch
    stiffness_eigenvalues: np.ndarray


def analyse_stack(Km, Gm, Dm, rtol: float = ZERO_RTOL, gyric_zero=None,
                  damping_zero=None, physical=None) -> StackAnalysis:
    """Everything :func:`~gyricstab.theory.stability.assess` decides, for a stack.

    Parameters
    ----------
    Km, Gm, Dm : array (P, n, n)
        Mass-normalized stiffness, gyric and damping matrices
        (:func:`~gyricstab.theory.spectral.mass_normalize`).
    rtol : float
        Safety factor of the inertia zero tolerance.
    gyric_zero, damping_zero : array (P,) bool, optional
        Whether ``G`` (resp. ``D``) is exactly zero (default: whether ``Gm``, ``Dm`` are).
    physical : (array (P, n, n), array (P, n, n)), optional
        ``L^-1`` and the damping ``D`` itself: the decay rates of the modes the damping
        barely reaches are formed on ``D`` (:func:`~gyricstab.theory.spectral.pencil_rayleigh`).

    Returns
    -------
    StackAnalysis

    Examples
    --------
    >>> K = np.stack([np.diag([1.0, 2.0]), np.diag([0.0, 2.0])])
    >>> s = analyse_stack(K, np.zeros((2, 2, 2)), np.zeros((2, 2, 2)))
    >>> s.verdict.tolist(), s.theorem.tolist()
    (['stable', 'drift'], ['lagrange_dirichlet', 'lagrange_dirichlet'])
    """
    Km, Gm, Dm = (np.asarray(x, dtype=float) for x in (Km, Gm, Dm))
    P = Km.shape[0]
    if gyric_zero is None:
        gyric_zero = ~np.any(Gm != 0, axis=(-2, -1))
    if damping_zero is None:
        damping_zero = ~np.any(Dm != 0, axis=(-2, -1))
    gyric_zero = np.asarray(gyric_zero, dtype=bool)
    damping_zero = np.asarray(damping_zero, dtype=bool)
    kev, kvec = block_eigh(Km)
    zero_mask = zero_eigenvalues(kev, rtol)
    n_pos, n_zero, n_neg = inertia_counts(kev, rtol)
    und = analyse_undamped_batch(Km, Gm, Dm, kev, kvec, zero_mask, ~damping_zero)
    w, X, res = eigenvalue_resolution(normalized_state_matrix(Km, Gm, Dm))
    order = sort_order(w)
    rows = np.arange(P)[:, None]
    w, res, X = w[rows, order], res[rows, order], X[rows[:, :, None], np.arange(X.shape[1])[
        None, :, None], order[:, None, :]]
    lam, pert, krein, defect, valid = _expanded(und)
    match = match_estimates(w, res, lam, valid)
    rates = _rates(w, X, res, match, lam, pert, krein, defect, Km, Gm, Dm, physical)
    growth, source, pvalue, agrees, on_axis, defective, kr = rates

    ev_verdict = np.where(np.any(growth > 0, -1), "unstable",
                          np.where(np.any(defective & on_axis, -1), "drift",
                                   np.where(np.any(on_axis, -1), "stable",
                                            "asymptotically_stable"))).astype(object)
    n_unstable = np.sum(growth > 0, -1)
    check = cross_check_bounds(w, res, growth, source == 0, on_axis, defective,
                               unresolved=source == SOURCES.index("unresolved"))
    pervasive = und.pervasive
    theorem = np.empty(P, dtype=object)
    th_verdict = np.empty(P, dtype=object)
    consistent = np.ones(P, dtype=bool)
    verdict = ev_verdict.copy()
    keys = np.stack([n_neg, n_zero, gyric_zero, damping_zero, pervasive], -1).astype(int)
    groups: dict = {}
    for k, row in enumerate(map(tuple, keys.tolist())):
        groups.setdefault(row, []).append(k)
    for row, members in groups.items():
        mine = np.zeros(P, dtype=bool)
        mine[members] = True
        row = np.array(row)
        t, v = theorem_verdict(*row[:2], *row[2:].astype(bool))
        t, v = str(t), str(v)
        theorem[mine], th_verdict[mine] = t, v
        if v:  # a disagreement no uncertain sign reconciles (docs/accuracy.md)
            roots = theorem_by_id(t).unstable_roots
            f = Facts(int(row[0]), int(row[1]), bool(row[2]), bool(row[3]), bool(row[4]))
            consistent[mine] = theorem_agrees(v, None if roots is None else roots(f),
                                              check.verdicts, check.n_sure,
                                              check.n_possible)[mine]
            verdict[mine] = v
    return StackAnalysis(
        eigenvalues=w, vectors=X, resolution=res, growth=growth, source=source,
        perturbation=pvalue, agrees=agrees, on_axis=on_axis, defective=defective, krein=kr,
        eigenvalue_verdict=ev_verdict.astype(str), theorem=theorem.astype(str),
        theorem_verdict=th_verdict.astype(str), verdict=verdict.astype(str),
        consistent=consistent, n_unstable=n_unstable, n_pos=n_pos, n_zero=n_zero,
        n_neg=n_neg, gyric_zero=gyric_zero, damping_zero=damping_zero, pervasive=pervasive,
        undamped=und, stiffness_eigenvalues=kev)


def _expanded(und: UndampedBatch):
    """Each estimate and, where ``Im > 0``, its conjugate right after it: (P, 2E) arrays."""
    P, E = und.est_lam.shape
    valid_e = np.arange(E) < und.est_count[:, None]
    lam = np.empty((P, 2 * E), dtype=complex)
    lam[:, 0::2] = und.est_lam
    lam[:, 1::2] = np.conj(und.est_lam)
    valid = np.empty((P, 2 * E), dtype=bool)
    valid[:, 0::2] = valid_e
    valid[:, 1::2] = valid_e & (und.est_lam.imag > 0)
    twice = np.repeat  # each field of an estimate holds for its conjugate too
    return (lam, twice(und.est_perturbation, 2, -1), twice(und.est_krein, 2, -1),
            twice(und.est_defective, 2, -1), valid)


def match_estimates(w, res, est, valid) -> np.ndarray:
    """The estimate matched to every dense eigenvalue (index, or -1), for stacks.

    Nearest first, each estimate at most once, within ``max(10 res_j, 2 |Re e|, 1e-6 |w_j|)``:
    the pairs are taken in the order ``numpy.argsort`` gives their distances (ties included:
    for each point, that of the distance matrix of its valid estimates, flattened), a pair
    beyond its distance or whose eigenvalue or estimate is already taken being skipped.

    Parameters
    ----------
    w, res : array (P, N)
        Dense eigenvalues and their resolution.
    est : array (P, E) complex
        The estimates (each estimate and its conjugate).
    valid : array (P, E) bool
        Which entries of ``est`` are estimates (the others are skipped).

    Examples
    --------
    >>> w = np.array([[1j, -1j, -1.0 + 0j]])
    >>> match_estimates(w, np.full((1, 3), 1e-12), np.array([[1j, -1j]]),
    ...                 np.ones((1, 2), bool)).tolist()
    [[0, 1, -1]]
    """
    w, est = np.asarray(w), np.asarray(est)
    valid = np.asarray(valid, dtype=bool)
    P, N = w.shape
    match = np.full((P, N), -1)
    keep = np.argsort(~valid, axis=-1, kind="stable")  # the valid estimates first, in order
    count = valid.sum(-1)
    for L in sorted(set(count.tolist())):
        if L == 0:
            continue
        pts = np.nonzero(count == L)[0]
        cols = keep[pts, :L]
        E = np.take_along_axis(est[pts], cols, -1)
        wp, rp = w[pts], res[pts]
        dist = np.abs(wp[:, :, None] - E[:, None, :])
        allow = np.maximum(np.maximum(10.0 * rp[:, :, None], 2.0 * np.abs(E.real)[:, None, :]),
                           1e-6 * np.hypot(wp.real, wp.imag)[:, :, None])
        flat = dist.reshape(len(pts), -1)
        order = np.argsort(flat, axis=-1)
        rank = np.empty_like(order)
        np.put_along_axis(rank, order, np.arange(flat.shape[-1])[None, :], -1)
        big = flat.shape[-1]
        rank = np.where((dist <= allow).reshape(len(pts), -1), rank, big).reshape(dist.shape)
        # greedy in that order: a pair first in its row and in its column among the pairs left
        # is taken by it (nothing before it can take its eigenvalue or estimate), so every
        # such pair is taken at once, round after round
        while True:
            first = ((rank == rank.min(-1, keepdims=True)) & (rank == rank.min(-2, keepdims=True))
                     & (rank < big))
            q, j, e = np.nonzero(first)
            if not len(q):
                break
            match[pts[q], j] = cols[q, e]
            rank[q, j, :] = big
            rank[q, :, e] = big
    return match


def _rates(w, X, res, match, lam, pert, krein, defect, Km, Gm, Dm, physical=None):
    """The dense real part where resolved; else the estimate's (for a simple oscillatory
    mode refined to all orders in the damping on its dense eigenvector ``X``:
    :func:`~gyricstab.theory.spectral.pencil_rayleigh`, unresolved where that is within
    ``CROSS_CHECK_BAND`` times what its damping form resolves); else 0 (unresolved)."""
    have = match >= 0
    mi = np.where(have, match, 0)
    e_lam = np.take_along_axis(lam, mi, -1)
    e_pert = np.take_along_axis(pert, mi, -1) & have
    e_krein = np.where(have, np.take_along_axis(krein, mi, -1), 0)
    e_def = np.take_along_axis(defect, mi, -1) & have
    p = np.where(e_pert, e_lam.real, np.nan)
    resolved = np.abs(w.real) > res
    est_growth = np.where(e_pert, e_lam.real, 0.0)
    # first-order perturbation fails where the damping is strong on modes the weakly damped
    # one couples to (heavily damped tethers: 45-fold in low orbit); its own vector does not
    pp, jj = np.nonzero(~resolved & e_pert & (w.imag != 0))
    if len(pp):
        alone = gap_to_others(w[pp], jj) > CLUSTER_GAP * res[pp, jj]
        n = Km.shape[-1]
        phys = None if physical is None else (physical[0][pp], physical[1][pp])
        q, bound = pencil_rayleigh(X[pp, :n, jj], Km[pp], Gm[pp],
                                   Dm[pp] if phys is None else None, w[pp, jj], phys)
        # a mode near another keeps its first-order value (its dense vector is a mix), the
        # bound its form has on that vector
        q = np.where(alone, q.real, est_growth[pp, jj])
        ok = np.isfinite(q)
        est_growth[pp[ok], jj[ok]] = q[ok]
        # its sign not resolved (a mode the damping barely reaches, 1e-19 of |lambda|)
        lost = ok & ~(np.abs(q) > CROSS_CHECK_BAND * bound)
        est_growth[pp[lost], jj[lost]] = 0.0
        have = have.copy()
        have[pp[lost], jj[lost]] = False
    growth = np.where(resolved, w.real, np.where(have, est_growth, 0.0))
    source = np.where(resolved, 0, np.where(have, np.where(e_pert, 1, 2), 3))
    with np.errstate(invalid="ignore"):
        agrees = np.where(resolved & e_pert,
                          (np.abs(w.real - p) <= res + 0.1 * np.abs(p)).astype(int), -1)
    on_axis = ~resolved & (growth == 0.0)
    defective = ~resolved & have & e_def & (growth == 0.0)
    for pp, j in zip(*np.nonzero(~resolved & ~have), strict=True):
        defective[pp, j] = unresolved_defective(w[pp], res[pp], int(j), Km[pp], Gm[pp],
                                                Dm[pp])
    return growth, source, p, agrees, on_axis, defective, e_krein


def unresolved_defective(w, res, j: int, Km, Gm, Dm) -> bool:
    """Structure at an unmatched axis eigenvalue ``w_j`` of one system: fewer singular values
    of the damped pencil at ``i Im w_j`` below tolerance than the size of its cluster.

    Examples
    --------
    >>> w = np.array([1e-20 + 1j, 1e-20 - 1j])
    >>> unresolved_defective(w, np.full(2, 1e-15), 0, np.eye(1), np.zeros((1, 1)),
    ...                      np.zeros((1, 1)))
    False
    """
    n = Km.shape[0]
    cl = np.abs(w - w[j]) <= res + res[j]
    lam = complex(w[j].imag * 1j)
    C = Gm + Dm
    s = np.linalg.svd(quadratic_pencil(Km, C, lam), compute_uv=False)
    nC = np.linalg.norm(C, 2)
    scaleQ = np.linalg.norm(Km, 2) + abs(lam) ** 2 + abs(lam) * nC
    tol = 10.0 * res[cl].max() * (2 * abs(lam) + nC) + ZERO_RTOL * n * _EPS * scaleQ
    return bool(np.sum(s <= tol) < np.sum(cl))
