"""Batched verdicts of stacks of mass-normalized gyric systems: the sweeps' fast path.

:func:`classify_batch` gives, for every point, what :func:`gyricstab.theory.stability.assess`
gives.  It is built from the pieces ``assess`` uses: the spectral toolkit
(:mod:`gyricstab.theory.spectral`) for the state matrix, resolutions, inverse iteration, the
pervasiveness noise and first-order growth rates; the theorem registry
(:mod:`gyricstab.theory.theorems`), whose entries' batched rules turn what the spectrum shows
clearly into verdicts; and, for what its screen cannot decide, assess's analysis itself,
batched (:func:`gyricstab.theory.spectrum.analyse_stack`).  The margins of the screen are
derived in docs/accuracy.md.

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
    CLUSTER_GAP,
    CROSS_CHECK_BAND,
    NOISE_MARGIN,
    PERVASIVE_MARGIN,
    PRECISION_BAND,
    RESOLUTION_SAFETY,
    ZERO_RTOL,
    FirstOrder,
    axis_damping_margin,
    block_eig,
    block_eigh,
    condition_numbers,
    coupled_blocks,
    eigenvalue_resolution,
    first_order_growth,
    gap_to_others,
    inertia_counts,
    inverse_iteration,
    normalized_state_matrix,
    pencil_rayleigh,
    precision_notes,
    resolution_cap,
    resolution_from_condition,
    sort_order,
    spectrum_precision,
    zero_tolerance,
)
from gyricstab.theory.spectrum import SOURCES, analyse_stack
from gyricstab.theory.theorems import REGISTRY, BatchFacts, theorem_index

__all__ = ["DAMPING_SAFETY", "MISSED_CERTAIN", "MISSED_MARGIN", "RESOLUTION_BAND",
           "classify_batch"]

_EPS = np.finfo(float).eps

RESOLUTION_BAND = 1.25
"""A near-axis real part within this factor of its resolution estimated by inverse iteration
gets the resolution ``assess`` computes (eig and the inverse of its eigenvectors) instead."""

DAMPING_SAFETY = 10.0
"""How many times assess's pervasive-damping threshold the damping on a weak mode must clear
(against an upper bound of the noise) for the batch to call it pervasive there."""

MISSED_MARGIN = 0.5 * NOISE_MARGIN
"""At most this margin (against a lower bound of the noise), the damping may miss the mode:
a computed null vector of a mode the damping misses exactly shows ``|Dm u|`` of the order of
the rounding noise itself (margins of 1 to 2 here, 1e-11 in assess's SVD when a symmetry keeps
the zeros).  Such a mode is then checked by assess's own test at its frequency
(:func:`~gyricstab.theory.spectral.axis_damping_margin`), which must be at most a tenth of
the precision band (:data:`MISSED_CERTAIN`)."""

MISSED_CERTAIN = 0.1 * PRECISION_BAND * PERVASIVE_MARGIN
"""assess's margin at most this: the damping surely misses the mode, and assess does not
flag it as precision-limited (its band starts at ``PRECISION_BAND * PERVASIVE_MARGIN``)."""


def classify_batch(Km, Gm, Dm, rtol: float = ZERO_RTOL, separation: float = RESOLUTION_BAND,
                   max_near: int | None = None, stiffness_eigen: tuple | None = None,
                   physical: tuple | None = None) -> dict[str, np.ndarray]:
    """Verdicts of a stack of mass-normalized gyric systems, as assess gives them.

    The fast path of the sweeps: every column equals what
    :func:`gyricstab.theory.stability.assess` gives (verdict, theorem, largest growth rate,
    smallest damping ratio, pervasiveness, inertia counts).  A cheap screen decides almost
    every point; the points it cannot decide go through
    :func:`~gyricstab.theory.spectrum.analyse_stack` (assess's own analysis, batched:
    ``analysed``).  Only a point with non-finite eigenvalues is left undecided
    (``decided = False``).  The screen:

    * the dense eigenvalues of the state matrix (eigenvalues only);
    * eigenvalues farther from the imaginary axis than ``RESOLUTION_SAFETY * sqrt(eps) *
      ||A||_F`` (the largest resolution
      :func:`~gyricstab.theory.spectral.eigenvalue_resolution` ever assigns) are resolved
      whatever their condition number, and those nearer than ``10 eps ||A||_F /
      separation`` (the smallest resolution, over the band) are not;
    * for the eigenvalues in between, one step of inverse iteration gives the right and
      left eigenvectors, hence the condition number and the resolution ``res_j``; where the
      real part is within a factor ``separation`` of it, the resolution is computed as
      assess computes it (eig and the inverse of its eigenvectors, for those points only),
      so that dense and first-order values are chosen exactly as assess chooses them;
    * an unresolved mode gets the first-order estimate ``-w u^H D u / u^H (2 w - i G) u``
      of its undamped mode ``u`` (inverse iteration on the undamped pencil), refined to all
      orders in the damping on its damped mode (:func:`~gyricstab.theory.spectral.pencil_rayleigh`,
      as assess refines it), where the
      damping surely passes assess's pervasive-damping test on it (:data:`DAMPING_SAFETY`),
      or growth 0 where it surely fails (the damping misses the mode: :data:`MISSED_MARGIN`,
      not pervasive); in between, and for clusters, the point goes to the analysis;
    * a single zero eigenvalue of ``K`` on which ``D`` vanishes (``v0^T D v0 = 0``, and
      assess's test on ``v0`` surely fails) gives a double zero eigenvalue with a Jordan
      chain (a solution ``K x = -(G + D) v0`` exists exactly when ``v0^T D v0 = 0``): drift,
      the free yaw of a square antenna.

    Where the stack decouples exactly (an aligned symmetric design: in-plane and out-of-plane
    coordinates, :func:`~gyricstab.theory.spectral.coupled_blocks`), the eigenvalues come
    block by block, as assess computes them, and each near-axis mode's pencils are solved on
    its own block (its exact eigenvectors vanish off it).

    Then each point goes to the theorem of :data:`~gyricstab.theory.theorems.REGISTRY` that
    applies to it, and that theorem's batched rule decides or not (the damping is pervasive
    where every real part is resolved or estimated with the damping acting on the mode).
    The rules decide: asymptotically stable (or, damping missing a mode, stable) with K > 0
    (Kelvin–Tait–Chetaev), unstable for an odd index or with pervasive damping
    (Thomson–Tait–Chetaev), unstable from the eigenvalues, drift from one free coordinate,
    and, with no damping at all, stable for K > 0 or drift for K >= 0 with one free
    coordinate.  ``pervasive`` is None on rows where neither the verdict nor the theorem
    needed it (unstable by an odd index).

    Parameters
    ----------
    Km, Gm, Dm : array (N, n, n)
        ``L^-1 X L^-T`` of stiffness, gyric and damping matrices, ``M = L L^T``
        (:func:`~gyricstab.theory.spectral.mass_normalize`).
    rtol : float
        Zero tolerance factor of the inertia (as :func:`gyricstab.theory.stability.inertia`).
    separation : float
        The band (a factor) around its estimated resolution within which a real part gets
        the resolution assess computes (default :data:`RESOLUTION_BAND`; the result does
        not depend on it, only the work: a wider band computes more resolutions exactly).
    max_near : int, optional
        Points with more near-axis eigenvalues (upper half-plane) go to the analysis
        (default: no limit).
    stiffness_eigen : (array (N, n), array (N, n, n)), optional
        :func:`~gyricstab.theory.spectral.block_eigh` of ``Km``, where the caller has it
        (a sweep's points that share their stiffness); default: computed here.
    physical : (array (N, n, n), array (N, n, n)), optional
        ``L^-1`` and the damping ``D`` itself, as assess has them: the decay rates of the
        modes the damping barely reaches are formed on ``D``
        (:func:`~gyricstab.theory.spectral.pencil_rayleigh`); a point where one of them is
        within what that form resolves goes to the analysis.

    Returns
    -------
    dict of arrays over N
        ``decided`` (bool), ``analysed`` (bool: decided by the batched analysis rather than
        the screen), ``verdict``, ``theorem`` (str, ``""`` where undecided),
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
    # as assess: its inertia counts, the null vector
    kev, kvec = block_eigh(Km) if stiffness_eigen is None else stiffness_eigen
    _, n_zero, n_neg = inertia_counts(kev, rtol)
    gz = ~np.any(Gm != 0, axis=(-2, -1))
    dz = ~np.any(Dm != 0, axis=(-2, -1))
    A = normalized_state_matrix(Km, Gm, Dm)
    # block by block where the coordinates decouple exactly (aligned symmetric designs:
    # in-plane and out-of-plane), as assess computes them
    blocks = coupled_blocks(A)
    w = block_eig(A, vectors=False, blocks=blocks)
    groups, col_group = _coordinate_groups(blocks, Km.shape[-1])
    normA = np.linalg.norm(A, axis=(-2, -1))
    growth = w.real.copy()
    finite = np.all(np.isfinite(w), -1)
    undecided = ~finite

    free = _free_coordinate(kev, kvec, Dm, n_zero)
    undecided |= (n_zero == 1) & ~free | (n_zero > 1)
    zero_pair = _zero_pair(w, free)
    growth[zero_pair] = 0.0

    cap_all = resolution_cap(normA)[:, None]
    near = (np.abs(w.real) <= cap_all) & (w.imag >= 0) & ~zero_pair
    # an eigenvalue that may not be resolved even in modulus: assess flags it, its analysis
    undecided |= np.any(near & (np.hypot(w.real, w.imag) <= cap_all), -1)
    if max_near is not None:
        undecided |= near.sum(-1) > max_near
    rows, cols = np.nonzero(near & ~undecided[:, None])
    missed = np.zeros(N, dtype=bool)
    if len(rows):
        missed = _near_axis(Km, Gm, Dm, A, w, normA, np.max(np.abs(kev), -1), rows, cols,
                            separation, growth, undecided, (groups, col_group[cols]),
                            physical)

    # resolved: every real part clears its resolution, or the damping clearly acts on the
    # mode and its first-order estimate stands in, or clearly misses it and it stays on the
    # axis.  The damping is pervasive where there is some and it misses no mode (one it
    # missed would have stayed on the axis, unresolved)
    facts = BatchFacts(n_neg, n_zero, gz, dz, pervasive=~dz & ~undecided & ~missed,
                       resolved=~undecided, growing=np.any(growth > 0, -1), free=free,
                       finite=finite, missed=missed & ~undecided)
    verdict, theorem, pervasive, undamped = _decide(facts, N)
    growth[undamped] = 0.0
    zeta = _assess_damping_ratio(w, growth)
    # the screen's points: only the stiffness and the damping ratio can limit the precision
    # (every eigenvalue it decides is resolved, estimated or structural, and the margins it
    # relies on are clear of the precision band)
    nothing = np.zeros(N, dtype=int)
    limited, note = precision_notes(kev, zero_tolerance(kev, rtol), zeta, nothing, nothing,
                                    np.zeros(N), ~dz)
    # what the screen leaves, the analysis of assess decides (batched, to the bit)
    rest = np.nonzero((verdict == "") & finite)[0]
    for part in _analysable(Km, Gm, Dm, rest, rtol, gz, dz, physical):
        idx, full = part
        limited[idx], note[idx] = spectrum_precision(
            kev[idx], rtol, full.eigenvalues, full.resolution, full.growth,
            full.source == SOURCES.index("structure"), full.source == SOURCES.index("unresolved"),
            full.undamped.margin, ~dz[idx])
        verdict[idx] = full.verdict
        theorem[idx] = full.theorem
        pervasive[idx] = full.pervasive.tolist()
        order = np.argsort(sort_order(w[idx]), -1)  # back to the order of w
        growth[idx] = np.take_along_axis(full.growth, order, -1)
        zeta[idx] = _assess_damping_ratio(full.eigenvalues, full.growth)
    decided = verdict != ""
    analysed = np.zeros(N, dtype=bool)
    analysed[rest] = decided[rest]
    return {
        "decided": decided, "analysed": analysed, "verdict": verdict, "theorem": theorem,
        "max_real": np.where(decided, growth.max(-1), np.nan),
        "min_damping_ratio": np.where(decided, zeta, np.nan),
        "pervasive": pervasive, "n_neg": n_neg, "n_zero": n_zero, "eigenvalues": w,
        "growth": growth, "precision_limited": np.where(decided, limited, False),
        "precision_note": np.where(decided, note, "").astype(object),
    }


def _analysable(Km, Gm, Dm, rest, rtol, gz, dz, physical=None):
    """The batched analysis of the points ``rest``: ``(indices, StackAnalysis)`` parts; a
    point on which LAPACK fails is left out (undecided: the sweep's one-by-one fallback then
    reports assess's error)."""
    if not len(rest):
        return []

    def analysed(idx):
        phys = None if physical is None else (physical[0][idx], physical[1][idx])
        return analyse_stack(Km[idx], Gm[idx], Dm[idx], rtol, gyric_zero=gz[idx],
                             damping_zero=dz[idx], physical=phys)

    try:
        return [(rest, analysed(rest))]
    except np.linalg.LinAlgError:
        parts = []
        for i in rest:
            one = np.array([i])
            try:
                parts.append((one, analysed(one)))
            except np.linalg.LinAlgError:
                continue
        return parts


def _assess_damping_ratio(w, growth) -> np.ndarray:
    """The smallest damping ratio of the modes ``assess`` reports (``Im >= 0``): ``-g /
    |g + i Im w|``, nan where that is 0 (:func:`gyricstab.theory.modes.damping_ratio`)."""
    absl = np.hypot(growth, w.imag)
    with np.errstate(all="ignore"):
        zeta = np.where((w.imag >= 0) & (absl > 0), -growth / absl + 0.0, np.nan)
    return np.where(np.all(np.isnan(zeta), -1), np.nan,
                    np.nanmin(np.where(np.isnan(zeta), np.inf, zeta), -1))


def _free_coordinate(kev, kvec, Dm, n_zero) -> np.ndarray:
    """Points with one zero eigenvalue of ``K`` on whose null vector ``v0`` the damping
    vanishes (``v0^T D v0 = 0``): a free coordinate, the double zero is a Jordan block.

    The damping must also fail assess's pervasive-damping test on ``v0`` surely, below its
    precision band: ``||Dm v0||`` at most ``PRECISION_BAND * PERVASIVE_MARGIN`` times a lower
    bound of its rounding noise, ``RESOLUTION_SAFETY eps ||Dm||_F / sqrt(n)`` (its last term,
    ``||Dm||_2`` bounded below), so that the damping is reported not pervasive, and not
    precision-limited, as assess reports it.
    """
    N, n = kev.shape
    one = np.nonzero(n_zero == 1)[0]
    free = np.zeros(N, dtype=bool)
    if len(one):  # the null vector v0, only where there is exactly one
        v0 = kvec[one, :, np.argmin(np.abs(kev[one]), -1)]
        d0 = np.einsum("ni,nij,nj->n", v0, Dm[one], v0)
        normD = np.linalg.norm(Dm[one], axis=(-2, -1))  # Frobenius: a bound on the 2-norm
        action = np.linalg.norm(np.einsum("nij,nj->ni", Dm[one], v0), axis=-1)
        floor = RESOLUTION_SAFETY * _EPS * normD / np.sqrt(n)
        # assess's margin on v0 at most PRECISION_BAND * PERVASIVE_MARGIN: not pervasive, and
        # not within its precision band either (docs/accuracy.md)
        free[one] = (d0 <= ZERO_RTOL * n * _EPS * normD) & (
            action <= PRECISION_BAND * PERVASIVE_MARGIN * floor)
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


def _coordinate_groups(blocks, n: int):
    """The coordinate groups of the decoupled blocks of a stack of state matrices
    (:func:`~gyricstab.theory.spectral.coupled_blocks`; each holds coordinates ``i`` and their
    rates ``i + n``) and, per column of :func:`~gyricstab.theory.spectral.block_eig`'s
    eigenvalues, the group it belongs to."""
    groups = [b[b < n] for b in blocks]
    return groups, np.repeat(np.arange(len(blocks)), [len(b) for b in blocks])


def _in_groups(groups, which, fn, matrices, rows, vectors, n_out: int):
    """``fn(*matrices[rows], *vectors)`` for modes that each lie in one coordinate group
    (``which``), each group's modes on that group's sub-matrices: the exact modes of a
    block-diagonal system vanish off their block, so are these estimates (as the eigenvectors
    assess takes from :func:`~gyricstab.theory.spectral.block_eig`).  ``matrices`` are the
    stacks ``(N, n, n)`` and ``rows`` (k,) the mode's point in them; ``vectors`` are
    ``(k, n, ...)`` or per-mode arrays ``(k,)``; ``fn`` returns arrays ``(k, m * n_g)`` for
    ``m`` stacked vectors, put back at ``m`` copies of the group's coordinates
    (``n_out = m * n``).  One group: ``fn`` on the whole matrices."""
    if len(groups) == 1:
        return fn(*(X[rows] for X in matrices), *vectors)
    n = matrices[0].shape[-1]
    k = len(which)
    outs = None
    for g, ix in enumerate(groups):
        sel = np.flatnonzero(which == g)
        if not len(sel):
            continue
        # one gather each: the group's block of the mode's point
        sub = [X[rows[sel][:, None, None], ix[:, None], ix] for X in matrices]
        vec = [v[sel[:, None], ix] if np.ndim(v) > 1 else v[sel] for v in vectors]
        res = fn(*sub, *vec)
        res = res if isinstance(res, tuple) else (res,)
        if outs is None:
            outs = tuple(np.zeros((k, n_out), dtype=r.dtype) for r in res)
        at = np.concatenate([ix + j * n for j in range(n_out // n)])
        for o, r in zip(outs, res, strict=True):
            o[sel[:, None], at] = r
    return outs if len(outs) > 1 else outs[0]


def _near_axis(Km, Gm, Dm, A, w, normA, norm_K, rows, cols, band, growth,
               undecided, grouping, physical=None) -> np.ndarray:
    """Resolve the near-axis eigenvalues ``w[rows, cols]`` (in place on ``growth`` and
    ``undecided``) as :func:`~gyricstab.theory.stability.assess` does: the dense real part
    where it clears its resolution, else the first-order estimate, refined on the damped
    mode, where the damping clearly acts on the mode."""
    n = Km.shape[-1]
    lam = w[rows, cols]
    # the nearest other eigenvalue (its conjugate apart): a cluster is left to the analysis
    gap = gap_to_others(w[rows], cols)
    floor = resolution_from_condition(normA[rows], 1.0)  # kappa = 1
    cap = resolution_cap(normA[rows])
    start = _start_vector(n, len(rows))
    re = lam.real.copy()
    om = lam.imag
    # below floor / band a real part is unresolved whatever its condition number (>= 1)
    deep = np.abs(re) < floor / band
    kappa = np.ones(len(rows))
    res = floor.copy()
    groups, group_of = grouping  # the coordinate group of each mode (aligned designs: two)
    some = np.nonzero(~deep)[0]
    vec = np.full((len(rows), n), np.nan + 0j)  # the damped modes found (displacements)
    if len(some):
        x, y = _in_groups(groups, group_of[some], _damped_iteration, (Km, Gm, Dm),
                          rows[some], (lam[some] + floor[some] * (1 + 1j), start[some]), 2 * n)
        kappa[some] = condition_numbers(x, y)
        vec[some] = x[:, :n]
        with np.errstate(all="ignore"):
            res[some] = np.minimum(resolution_from_condition(normA[rows[some]], kappa[some]),
                                   cap[some])
    with np.errstate(all="ignore"):
        ratio = np.abs(re) / res
    # too near its resolution for the estimated condition number to decide: the resolution
    # (and the eigenvalue) as assess computes them, eig and the inverse of its vectors
    exact = ~deep & np.isfinite(kappa) & (ratio > 1.0 / band) & (ratio < band)
    if np.any(exact):
        pts = np.unique(rows[exact])
        we, _, rese = eigenvalue_resolution(A[pts])
        mine = np.isin(rows, pts)
        at = np.searchsorted(pts, rows[mine])
        j = np.argmin(np.abs(we[at] - lam[mine][:, None]), -1)
        res[mine] = rese[at, j]
        re[mine] = we[at, j].real
    resolved = np.abs(re) > res
    # the undamped mode (inverse iteration on the undamped pencil at the same frequency):
    # the estimate assess makes, -w u^H D u / u^H (2 w - i G) u with u the undamped mode
    fo = FirstOrder(np.full(len(rows), np.nan), np.zeros(len(rows)), np.zeros(len(rows)))
    u = np.zeros((len(rows), n), dtype=complex)
    weak = np.nonzero(~resolved & (om > 0))[0]
    if len(weak):
        rw = rows[weak]
        with np.errstate(all="ignore"):
            u[weak] = _in_groups(groups, group_of[weak], _undamped_mode, (Km, Gm), rw,
                                 (1j * om[weak] + floor[weak] * (1 + 1j), start[weak]), n)
            f = first_order_growth(u[weak], Gm[rw], Dm[rw], om[weak])
        for k in range(3):
            fo[k][weak] = f[k]
        # the deep ones: their resolution from the undamped mode's condition number (the
        # pencil is Hermitian on the axis: the left vector is the right one)
        dw = weak[deep[weak]]
        if len(dw):
            ud, sd = u[dw], 1j * om[dw]
            x0 = np.concatenate([ud, sd[:, None] * ud], -1)
            y0 = np.concatenate([np.einsum("kji,kj->ki", Gm[rows[dw]], ud)
                                 + np.conj(sd)[:, None] * ud, ud], -1)
            kappa[dw] = condition_numbers(x0, y0)
            with np.errstate(all="ignore"):
                res[dw] = np.minimum(resolution_from_condition(normA[rows[dw]], kappa[dw]),
                                     cap[dw])
    damped = np.zeros(len(rows), dtype=bool)
    missed = np.zeros(len(rows), dtype=bool)
    if len(weak):
        rw = rows[weak]
        nG = np.linalg.norm(Gm[rw], axis=(-2, -1))  # ||Gm||_2 within [F / sqrt(n), F]
        lo, hi = _damping_margin(Km[rw], Gm[rw], Dm[rw], om[weak], u[weak], norm_K[rw],
                                 (nG / np.sqrt(n), nG), groups)
        # assess's test (margin > PERVASIVE_MARGIN) surely passes, or surely fails: the damping
        # misses the mode, which stays on the axis (assess: a "structure" estimate, growth 0)
        damped[weak] = (lo > DAMPING_SAFETY * PERVASIVE_MARGIN) & (fo.damping_work[weak] > 0)
        maybe = np.nonzero(hi <= MISSED_MARGIN)[0]
        if len(maybe):  # assess's own margin at the frequency, clear of its precision band
            wm = weak[maybe]
            missed[wm] = axis_damping_margin(Km[rows[wm]], Gm[rows[wm]], Dm[rows[wm]],
                                             om[wm]) <= MISSED_CERTAIN
    # inverse iteration mixes in other modes by ~res/gap: keep clear of clusters
    clustered = gap <= CLUSTER_GAP * np.maximum(res, floor)
    usable = ~resolved & damped & (om > 0) & (np.abs(fo.growth) <= 10.0 * res)
    bad = ~np.isfinite(kappa) | clustered | ~(resolved | usable | missed)
    undecided[rows[bad]] = True
    with np.errstate(invalid="ignore"):
        value = np.where(resolved, re, np.where(missed, 0.0, fo.growth))
    pick = ~bad
    # a usable estimate refined to all orders in the damping on the mode's damped vector, as
    # assess refines it (spectral.pencil_rayleigh; the clusters are not usable here)
    refine = np.nonzero(pick & ~resolved & ~missed & (om > 0))[0]
    if len(refine):
        need = refine[np.isnan(vec[refine, 0])]
        if len(need):  # (the right vector only: inverse_iteration's x1)
            vec[need] = _in_groups(groups, group_of[need], _damped_mode, (Km, Gm, Dm),
                                   rows[need], (lam[need] + floor[need] * (1 + 1j),
                                                start[need]), n)
        rr = rows[refine]
        phys = None if physical is None else (physical[0][rr], physical[1][rr])
        q, bound = pencil_rayleigh(vec[refine], Km[rr], Gm[rr],
                                   Dm[rr] if phys is None else None, lam[refine], phys)
        q = q.real
        value[refine] = np.where(np.isfinite(q), q, value[refine])
        # within what its form resolves (twice assess's band: the vectors differ), assess
        # reports the real part as unresolved: the point goes to the analysis
        unsure = refine[~(np.abs(q) > 2.0 * CROSS_CHECK_BAND * bound)]
        undecided[rows[unsure]] = True
        pick[unsure] = False
    growth[rows[pick], cols[pick]] = value[pick]
    # the conjugate partner gets the same growth rate
    partner = np.argmin(np.abs(w[rows] - np.conj(lam)[:, None]), -1)
    conj = pick & (om > 0)
    growth[rows[conj], partner[conj]] = value[conj]
    out = np.zeros(len(undecided), dtype=bool)
    out[rows[missed & ~bad]] = True
    return out


def _damped_iteration(Km, Gm, Dm, s, start):
    """:func:`~gyricstab.theory.spectral.inverse_iteration` on the damped pencil."""
    return inverse_iteration(Km, Gm + Dm, s, start)


def _damped_mode(Km, Gm, Dm, s, start) -> np.ndarray:
    """One step of inverse iteration on the damped pencil ``Km + s (Gm + Dm) + s^2 I`` at the
    shifts ``s`` (k,), from ``start`` (k, n, 1): the damped modes' displacements (k, n), the
    right half of :func:`_damped_iteration`."""
    return np.linalg.solve(_pencil(Km, Gm + Dm, s), -start)[..., 0]


def _undamped_mode(Km, Gm, s, start) -> np.ndarray:
    """One step of inverse iteration on the undamped pencil ``Km + s Gm + s^2 I`` at the
    shifts ``s`` (k,), from ``start`` (k, n, 1): the undamped modes (k, n)."""
    return np.linalg.solve(_pencil(Km, Gm, s), -start)[..., 0]


def _pencil(Km, C, s) -> np.ndarray:
    """``Km + s C + s^2 I`` for stacks and shifts ``s (k,)``, in few passes."""
    k, n = Km.shape[0], Km.shape[-1]
    Q = np.empty((k, n, n), dtype=complex)
    np.multiply(s[:, None, None], C, out=Q)
    Q += Km
    Q.reshape(k, n * n)[:, :: n + 1] += (s * s)[:, None]
    return Q


def _damping_margin(Km, Gm, Dm, om, u, nK, nG, groups=None) -> tuple[np.ndarray, np.ndarray]:
    """Bounds ``(lo, hi)`` of the pervasive-damping margin assess finds on the undamped mode
    ``u`` at ``i om``: ``|Dm u| / |u|`` over bounds of its rounding noise (docs/accuracy.md).

    Assess's noise is ``RESOLUTION_SAFETY eps (s_Q sqrt(sum_j ||Dm v_j||^2 / s_j^2) +
    ||Dm||_2)`` over the other singular pairs ``(s_j, v_j)`` of the Hermitian ``Q0(i om)``,
    ``s_Q = ||Km||_2 + om^2 + om ||Gm||_2``.  The sum is ``||Q_d^-1 Dm||_F^2`` for ``Q_d =
    Q0 + s_Q u u^H / |u|^2`` (the null direction deflated) less the deflated direction's own
    term ``(|Dm u| / (|u| s_Q))^2``: one solve instead of a decomposition.  ``||Dm||_2`` lies
    between ``||Dm||_F / sqrt(n)`` and ``||Dm||_F``; ``nK`` is ``||Km||_2`` (the largest
    eigenvalue modulus), ``nG`` the bounds ``(low, high)`` of ``||Gm||_2``.

    Where the coordinates decouple (``groups``, with ``u`` zero off its own group), ``Q_d``
    and ``Dm`` are block diagonal: ``||Q_d^-1 Dm||_F^2`` is the sum over the blocks, each
    solved alone (the deflation term vanishes outside ``u``'s block).
    """
    n = Km.shape[-1]
    scale_lo, scale = nK + om * om + om * nG[0], nK + om * om + om * nG[1]
    uu = np.real(np.sum(np.conj(u) * u, -1))
    nD = np.linalg.norm(Dm, axis=(-2, -1))
    total2 = np.zeros(len(om))
    with np.errstate(all="ignore"):
        for ix in groups if groups is not None else [np.arange(n)]:
            sub = (slice(None), ix[:, None], ix)
            Q = _pencil(Km[sub], Gm[sub], 1j * om)
            uu_h = u[:, ix, None] * np.conj(u[:, ix])[:, None, :]
            uu_h *= (scale / uu)[:, None, None]
            Q += uu_h
            total2 += np.linalg.norm(np.linalg.solve(Q, Dm[sub].astype(complex)),
                                     axis=(-2, -1)) ** 2
        total = np.sqrt(total2)
        action = np.linalg.norm(np.einsum("kij,kj->ki", Dm, u), axis=-1) / np.sqrt(uu)
        # less the deflated direction's own term ||Dm u|| / (s_Q + mu_1), mu_1 ~ 0
        spread = np.sqrt(np.maximum(total**2 - (action / scale) ** 2, 0.0))
        noise_hi = RESOLUTION_SAFETY * _EPS * (scale * spread + nD)
        noise_lo = RESOLUTION_SAFETY * _EPS * (scale_lo * spread + nD / np.sqrt(n))
        return action / noise_hi, np.where(noise_lo > 0, action / noise_lo, np.inf)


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
