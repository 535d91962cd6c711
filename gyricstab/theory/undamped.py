"""The undamped problem ``Km`` + ``Gm`` and what the damping does to it, to first order.

:func:`analyse_undamped` is the structural half of :func:`gyricstab.theory.stability.assess`:
for every cluster of eigenvalues of the undamped problem (:func:`~gyricstab.theory.spectral.
clusters`) it finds the eigenspace, whether it is semisimple, the Krein signatures of its
modes, whether the damping acts on all of it (pervasiveness) and where the damping moves its
eigenvalues (first-order perturbation).  The numerical conventions are those of
:mod:`gyricstab.theory.spectral`:

* **Pervasive damping.**  No eigenvector ``u`` of the undamped problem (``D = 0``) has
  ``D u = 0``.  For every cluster of undamped eigenvalues (repeated ones included) the numerical
  eigenspace ``V`` of ``Q0(lambda) = lambda^2 I + lambda Gm + Km`` is computed and
  ``sigma_min(Dm V)`` compared with the rounding noise of ``Dm V``
  (:func:`~gyricstab.theory.spectral.rounding_noise`, with ``s_Q = ||Km|| + |lambda|^2 +
  |lambda| ||Gm||``).  The test is proportional to ``D`` itself: a damping ratio of 1e-12 is
  found pervasive as long as it does not vanish on a mode.  The ratio ``sigma_min(Dm V) /
  noise`` over all clusters is the ``margin``.  For ``lambda = 0`` (singular ``K``) ``V`` is
  the null space of ``K``; damping acting on it counts as pervasive there.
* **Growth rates of weakly damped modes.**  For a semisimple undamped eigenvalue ``i w``
  with eigenspace ``V`` the pencil ``Q0(i w)`` is Hermitian, left eigenvectors are right ones,
  and first-order perturbation by ``D`` gives ``d lambda = -w mu`` with ``mu`` the eigenvalues
  of ``(V^H D V) c = mu (V^H (2 w I - i G) V) c``
  (:func:`~gyricstab.theory.spectral.cluster_growth`).
* **Krein signature** of an undamped mode ``i w`` (``w > 0``): the sign of its energy
  (:func:`~gyricstab.theory.spectral.krein_matrix`).  A stable undamped system is *strongly
  stable* when it has no zero eigenvalue and every (numerically) repeated frequency has modes
  of one signature only.

Examples
--------
>>> import numpy as np
>>> J = np.array([[0.0, 1.0], [-1.0, 0.0]])
>>> u = analyse_undamped(np.diag([-1.0, -2.0]), 5.0 * J, 0.01 * np.eye(2),
...                      np.zeros((2, 0)), np.eye(2), np.array([-2.0, -1.0]), True)
>>> u.pervasive, u.strongly, sorted(e.krein for e in u.estimates)
(True, True, [-1, 1])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gyricstab.theory.spectral import (
    NOISE_MARGIN,
    PERVASIVE_MARGIN,
    ZERO_RTOL,
    axis_pencil,
    cluster_growth,
    cluster_labels,
    clusters,
    eigenvalue_resolution,
    normalized_state_matrix,
    rounding_noise,
)

__all__ = ["Estimate", "UndampedAnalysis", "UndampedBatch", "analyse_undamped",
           "analyse_undamped_batch"]

_EPS = np.finfo(float).eps


@dataclass
class Estimate:
    """Where the damped problem has an eigenvalue, from the undamped one.

    Attributes
    ----------
    lam : complex
        The estimated damped eigenvalue.
    kind : str
        ``"perturbation"`` (first order in ``D``) or ``"structure"`` (exactly there: on the
        axis, or zero).
    krein : int or None
        Krein signature of the undamped mode.
    defective : bool
        Part of a Jordan block the damping does not break.

    Examples
    --------
    >>> Estimate(-1e-3 + 2j, "perturbation", 1, False).kind
    'perturbation'
    """

    lam: complex
    kind: str
    krein: int | None
    defective: bool


@dataclass
class UndampedAnalysis:
    """Result of :func:`analyse_undamped`.

    Attributes
    ----------
    estimates : list of Estimate
        One per undamped eigenvalue with ``Im >= 0`` (its conjugate is implied).
    pervasive : bool
        The damping acts on every eigenspace of the undamped problem.
    margin : float
        Smallest ``sigma_min(Dm V) / noise`` over the eigenspaces (0 without damping).
    strongly : bool or None
        Strongly stable undamped problem (None if it is not stable).
    krein_margin : float or None
        Smallest relative gap between frequencies of opposite Krein signature.
    undamped_stable : bool
        The undamped problem is stable.

    Examples
    --------
    >>> UndampedAnalysis([], True, 12.0, True, None, True).margin
    12.0
    """

    estimates: list
    pervasive: bool
    margin: float
    strongly: bool | None
    krein_margin: float | None
    undamped_stable: bool


@dataclass
class UndampedBatch:
    """Result of :func:`analyse_undamped_batch`: the undamped structure of a stack, as arrays.

    The estimates of point ``p`` are ``est_lam[p, :est_count[p]]`` (one per undamped
    eigenvalue with ``Im >= 0``, in the order of :attr:`UndampedAnalysis.estimates`).

    Attributes
    ----------
    est_lam : numpy.ndarray (P, E) complex
        :attr:`Estimate.lam`.
    est_perturbation : numpy.ndarray (P, E) bool
        :attr:`Estimate.kind` is ``"perturbation"`` (else ``"structure"``).
    est_krein : numpy.ndarray (P, E) int
        :attr:`Estimate.krein` (0 for None).
    est_defective : numpy.ndarray (P, E) bool
    est_count : numpy.ndarray (P,) int
    pervasive, margin, undamped_stable, zero_present : numpy.ndarray (P,)
        As :class:`UndampedAnalysis` (``zero_present``: a cluster at zero was analysed).
    krein_modes : list of list of (float, int)
        Per point, the ``(w, sign)`` of every semisimple axis mode (for strong stability).
    resolution : numpy.ndarray (P, 2n)
        The resolution of the undamped eigenvalues.

    Examples
    --------
    >>> b = analyse_undamped_batch(np.eye(1)[None], np.zeros((1, 1, 1)), np.zeros((1, 1, 1)),
    ...                            np.ones((1, 1)), np.eye(1)[None], np.zeros((1, 1), bool),
    ...                            np.zeros(1, bool))
    >>> b.est_lam[0, :b.est_count[0]].tolist(), b.pervasive.tolist()
    ([1j], [False])
    """

    est_lam: np.ndarray
    est_perturbation: np.ndarray
    est_krein: np.ndarray
    est_defective: np.ndarray
    est_count: np.ndarray
    pervasive: np.ndarray
    margin: np.ndarray
    undamped_stable: np.ndarray
    zero_present: np.ndarray
    krein_modes: list
    resolution: np.ndarray

    def analysis(self, p: int) -> UndampedAnalysis:
        """Point ``p`` as the :class:`UndampedAnalysis` of :func:`analyse_undamped`."""
        stable = bool(self.undamped_stable[p])
        return UndampedAnalysis(
            estimates=self.estimates(p), pervasive=bool(self.pervasive[p]),
            margin=float(self.margin[p]),
            strongly=_strongly_stable(stable, bool(self.zero_present[p]), self.krein_modes[p],
                                      self.resolution[p]),
            krein_margin=_krein_margin(self.krein_modes[p]), undamped_stable=stable)

    def estimates(self, p: int) -> list:
        """The :class:`Estimate` list of point ``p``."""
        return [Estimate(complex(self.est_lam[p, j]),
                         "perturbation" if self.est_perturbation[p, j] else "structure",
                         int(self.est_krein[p, j]) or None, bool(self.est_defective[p, j]))
                for j in range(int(self.est_count[p]))]


def analyse_undamped(Km, Gm, Dm, zero_basis, zero_others, zero_evals,
                     has_damping: bool) -> UndampedAnalysis:
    """Structure of the undamped problem and first-order estimates for the damped one.

    One system; :func:`analyse_undamped_batch` does the same for a stack (this function is
    that one on a stack of one).

    Parameters
    ----------
    Km, Gm, Dm : array (n, n)
        The mass-normalized stiffness, gyric and damping matrices.
    zero_basis, zero_others : array (n, g), (n, n - g)
        Eigenvectors of ``Km`` with zero, resp. non-zero eigenvalues.
    zero_evals : array (n - g,)
        The non-zero eigenvalues of ``Km``.
    has_damping : bool
        ``D`` is not exactly zero.

    Returns
    -------
    UndampedAnalysis

    Examples
    --------
    >>> u = analyse_undamped(np.eye(1), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 0)),
    ...                      np.eye(1), np.ones(1), False)
    >>> u.estimates[0].lam, u.estimates[0].kind, u.strongly
    (1j, 'structure', True)
    """
    zb, zo = np.asarray(zero_basis, dtype=float), np.asarray(zero_others, dtype=float)
    g0 = zb.shape[1]
    kvec = np.concatenate([zb, zo], axis=1)
    kev = np.concatenate([np.zeros(g0), np.asarray(zero_evals, dtype=float)])
    mask = np.arange(kvec.shape[1]) < g0
    b = analyse_undamped_batch(np.asarray(Km, dtype=float)[None], np.asarray(Gm, dtype=float)[None],
                               np.asarray(Dm, dtype=float)[None], kev[None], kvec[None],
                               mask[None], np.array([bool(has_damping)]))
    return b.analysis(0)


def analyse_undamped_batch(Km, Gm, Dm, kev, kvec, zero_mask, has_damping) -> UndampedBatch:
    """:func:`analyse_undamped` for a stack of ``P`` systems, batched over their clusters.

    Every cluster of every point is analysed as :func:`analyse_undamped` analyses it (the
    same formulas, the same LAPACK calls on the same matrices: stacked calls give the same
    bits), grouped by size so that each step is one stacked call.

    Parameters
    ----------
    Km, Gm, Dm : array (P, n, n)
    kev, kvec : array (P, n), (P, n, n)
        ``numpy.linalg.eigh`` of ``Km``.
    zero_mask : array (P, n) bool
        Which eigenvalues of ``Km`` count as zero.
    has_damping : array (P,) bool

    Returns
    -------
    UndampedBatch

    Examples
    --------
    >>> J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    >>> K = np.diag([-1.0, -2.0])
    >>> kev, kvec = np.linalg.eigh(K)
    >>> b = analyse_undamped_batch(K[None], 5.0 * J[None], 0.01 * np.eye(2)[None], kev[None],
    ...                            kvec[None], np.zeros((1, 2), bool), np.ones(1, bool))
    >>> b.pervasive.tolist(), sorted(b.est_krein[0, :b.est_count[0]].tolist())
    ([True], [-1, 1])
    """
    Km, Gm, Dm = (np.asarray(x, dtype=float) for x in (Km, Gm, Dm))
    P, n = Km.shape[0], Km.shape[-1]
    N = 2 * n
    zero_mask = np.asarray(zero_mask, dtype=bool)
    has_damping = np.asarray(has_damping, dtype=bool)
    # the 2-norms (numpy.linalg.norm(x, 2) is the largest singular value): one stacked call
    nK, nG, nD = np.linalg.svd(np.stack([Km, Gm, Dm]), compute_uv=False).max(-1)
    w0, _, res0 = eigenvalue_resolution(normalized_state_matrix(Km, Gm))
    labels = cluster_labels(w0, res0)
    g0 = zero_mask.sum(-1)
    # the clusters as records, in the order of (point, first member)
    rp, rr = np.nonzero(labels == np.arange(N))
    counts = np.bincount((np.arange(P)[:, None] * N + labels).ravel(),
                         minlength=P * N).reshape(P, N)
    start = np.cumsum(counts, -1) - counts
    order = np.argsort(labels, axis=-1, kind="stable")
    R = len(rp)
    m_rec = counts[rp, rr]
    st = _State(P, n, R, has_damping, rp)
    kind = np.zeros(R, dtype=int)  # 0 skipped (mirror), 1 zero, 2 axis, 3 off the axis
    centre = np.zeros(R, dtype=complex)
    spread = np.zeros(R)
    on_axis = np.zeros(R, dtype=bool)
    for m in _distinct(m_rec):
        sel = np.nonzero(m_rec == m)[0]
        idx = order[rp[sel][:, None], start[rp[sel], rr[sel]][:, None] + np.arange(m)]
        lam = w0[rp[sel][:, None], idx]
        r = res0[rp[sel][:, None], idx]
        ax = np.all(np.abs(lam.real) <= r, axis=-1)
        zero = np.any(np.abs(lam) <= r, axis=-1) & (g0[rp[sel]] > 0)
        c = np.mean(lam, axis=-1)
        mirror = (c.imag < 0) & ax
        kind[sel] = np.where(zero, 1, np.where(mirror, 0, np.where(ax, 2, 3)))
        centre[sel] = c
        spread[sel] = np.max(np.abs(lam - c[:, None]), -1) + np.max(r, -1)
        on_axis[sel] = ax
    st.undamped_stable &= np.bincount(rp, ~on_axis, minlength=P) == 0
    st.zero_present[rp[kind == 1]] = True
    st.counts[:] = np.where(kind == 2, m_rec, 0)
    zero_recs = np.nonzero(kind == 1)[0]
    if len(zero_recs):
        st.counts[zero_recs] = np.maximum(m_rec[zero_recs], g0[rp[zero_recs]])
    st.allocate()
    pencil = np.nonzero(kind >= 2)[0]
    if len(pencil):
        _pencil_clusters(st, Km, Gm, Dm, (nK, nG, nD), pencil, kind == 2, m_rec, centre,
                         spread)
    for m0, gz in {(int(m_rec[k]), int(g0[rp[k]])) for k in zero_recs}:
        sel = zero_recs[(m_rec[zero_recs] == m0) & (g0[rp[zero_recs]] == gz)]
        _zero_clusters(st, Km, Gm, Dm, kev, kvec, zero_mask, (nK, nG, nD), sel, m0, gz)
    margin = np.zeros(P)
    hm = np.nonzero(st.has_margin)[0]
    if len(hm):  # min over each point's records (records are in point order)
        first = np.ones(len(hm), dtype=bool)
        first[1:] = rp[hm[1:]] != rp[hm[:-1]]
        margin[rp[hm[first]]] = np.minimum.reduceat(st.margins[hm], np.nonzero(first)[0])
    failed = np.bincount(rp[hm], st.margins[hm] <= PERVASIVE_MARGIN, minlength=P) > 0
    pervasive = has_damping & ~failed
    return UndampedBatch(st.lam, st.pert, st.krein, st.defective, st.est_count, pervasive,
                         margin, st.undamped_stable, st.zero_present, st.krein_lists(),
                         res0)


class _State:
    """The records of a batch and the estimates, margins and Krein modes found so far."""

    def __init__(self, P: int, n: int, R: int, has_damping, rp):
        self.P, self.n, self.R, self.rp = P, n, R, rp
        self.has_damping = has_damping
        self.undamped_stable = np.ones(P, dtype=bool)
        self.zero_present = np.zeros(P, dtype=bool)
        self.counts = np.zeros(R, dtype=int)
        self.margins = np.zeros(R)
        self.has_margin = np.zeros(R, dtype=bool)
        self.krein_items: list = []  # (record, position, w, sign)

    def allocate(self) -> None:
        """Estimate slots: record ``k`` owns ``offset[k] .. offset[k] + counts[k]``."""
        first = np.ones(self.R, dtype=bool)
        first[1:] = self.rp[1:] != self.rp[:-1]
        cum = np.cumsum(self.counts) - self.counts
        base = np.maximum.accumulate(np.where(first, cum, 0))
        self.offset = cum - base
        self.est_count = np.bincount(self.rp, self.counts, minlength=self.P).astype(int)
        E = max(int(self.est_count.max(initial=0)), 1)
        self.lam = np.zeros((self.P, E), dtype=complex)
        self.pert = np.zeros((self.P, E), dtype=bool)
        self.krein = np.zeros((self.P, E), dtype=int)
        self.defective = np.zeros((self.P, E), dtype=bool)

    def put(self, recs, j: int, lam, pert, krein, defective) -> None:
        """Estimate ``j`` of each record in ``recs``."""
        if len(recs) == 0:
            return
        p, col = self.rp[recs], self.offset[recs] + j
        self.lam[p, col] = lam
        self.pert[p, col] = pert
        self.krein[p, col] = krein
        self.defective[p, col] = defective

    def note_margin(self, recs, margin) -> None:
        self.margins[recs] = margin
        self.has_margin[recs] = True

    def krein_lists(self) -> list:
        out: list = [[] for _ in range(self.P)]
        for rec, _, w, sgn in sorted(self.krein_items, key=lambda t: (t[0], t[1])):
            out[int(self.rp[rec])].append((w, sgn))
        return out


def _distinct(values) -> list:
    """The distinct values of a small integer array, ascending (``np.unique``, cheaper)."""
    return sorted(set(np.asarray(values).tolist()))


def _cplx(re, im) -> np.ndarray:
    """``complex(re, im)`` elementwise (no arithmetic: the signs of zeros are kept)."""
    re, im = np.broadcast_arrays(np.asarray(re, dtype=float), np.asarray(im, dtype=float))
    out = np.empty(re.shape, dtype=complex)
    out.real, out.imag = re, im
    return out


def _noise_and_null(Dm, V, others, svals, scale, normD):
    """The damping margin of ``span V`` (stacked): noise, margin and the null coefficients'
    count, as :func:`~gyricstab.theory.spectral.rounding_noise` and
    :func:`~gyricstab.theory.spectral.restricted_null` give them one by one."""
    noise = rounding_noise(Dm, others, svals, scale, normD)
    k, g = V.shape[0], V.shape[-1]
    if g == 0:
        return noise, np.full(k, np.inf), np.zeros((k, 0, 0), dtype=complex)
    _, s, Wh = np.linalg.svd(Dm @ V)
    s_full = np.zeros((k, g))
    s_full[:, : s.shape[-1]] = s
    thr = PERVASIVE_MARGIN * noise
    kz = np.sum(s_full <= thr[:, None], -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        margin = np.where(noise > 0, s_full[:, -1] / np.where(noise > 0, noise, 1.0),
                          np.where(s_full[:, -1] > 0, np.inf, 0.0))
    W = np.conj(np.swapaxes(Wh, -1, -2))
    return noise, margin, (W, kz)


def _pencil_clusters(st: _State, Km, Gm, Dm, norms, recs, axis_mask, m_rec, centre,
                     spread) -> None:
    """The clusters away from zero: eigenspace, damping on it, Krein signs, estimates."""
    nK, nG, nD = norms
    n = st.n
    p = st.rp[recs]
    c = centre[recs]
    ax = axis_mask[recs]
    w = c.imag
    # |c| and c^2 as Python's complex scalars give them (the one-by-one analysis did them
    # so): hypot, the C library's pow for |c|^2, the schoolbook product for c^2
    absc = np.hypot(c.real, c.imag)
    scaleQ = nK[p] + np.array([a ** 2 for a in absc.tolist()]) + absc * nG[p]
    Qa = axis_pencil(Km[p], Gm[p], w)
    Qa = 0.5 * (Qa + np.conj(np.swapaxes(Qa, -1, -2)))
    Q = Qa
    off = np.nonzero(~ax)[0]
    if len(off):
        co = c[off]
        c2 = _cplx(co.real * co.real - co.imag * co.imag, co.real * co.imag + co.imag * co.real)
        Q = Qa.copy()
        Q[off] = c2[:, None, None] * np.eye(n) + co[:, None, None] * Gm[p[off]] + Km[p[off]]
    dQ = np.where(ax, 2 * w + nG[p], 2 * absc + nG[p])
    tolQ = 10.0 * spread[recs] * dQ + ZERO_RTOL * n * _EPS * scaleQ
    _, s, Vh = np.linalg.svd(Q)
    V_all = np.conj(np.swapaxes(Vh, -1, -2))
    m = m_rec[recs]
    for mm in _distinct(m):
        kk = min(int(mm), n)
        in_m = np.nonzero(m == mm)[0]
        basis_sv = s[in_m, n - kk:]
        g = np.sum(basis_sv <= tolQ[in_m, None], -1)
        for gg in _distinct(g):
            sub = in_m[g == gg]
            V = V_all[sub][:, :, n - kk:]
            if gg < mm:
                V = V[:, :, int(mm) - int(gg):]
            others, osv = V_all[sub][:, :, : n - kk], s[sub, : n - kk]
            damped = st.has_damping[p[sub]]
            null_w = np.zeros(len(sub), dtype=int)
            W = None
            if np.any(damped):
                ds = np.nonzero(damped)[0]
                _, margin, null = _noise_and_null(Dm[p[sub[ds]]], V[ds], others[ds], osv[ds],
                                                  scaleQ[sub[ds]], nD[p[sub[ds]]])
                st.note_margin(recs[sub[ds]], margin)
                if V.shape[-1]:
                    W = (ds, null[0], null[1])
                    null_w[ds] = null[1]
            on = np.nonzero(ax[sub])[0]
            if len(on):
                _axis_modes(st, Gm, Dm, recs[sub[on]], V[on], w[sub[on]], int(mm), int(gg),
                            spread[recs[sub[on]]], dQ[sub[on]], null_w[on],
                            _null_basis(W, on, V.shape[-1]))


def _null_basis(W, on, g: int):
    """The null coefficients (``W[:, :, g - kz:]``) of the records ``on`` (None if none)."""
    if W is None:
        return [None] * len(on)
    ds, Wfull, kz = W
    where = {int(d): i for i, d in enumerate(ds)}
    out = []
    for j in on:
        i = where.get(int(j))
        out.append(None if i is None else Wfull[i][:, g - int(kz[i]):])
    return out


def _axis_modes(st: _State, Gm, Dm, recs, V, w, m: int, g: int, spread, dQ, k0,
                Wnull) -> None:
    """On-axis clusters at ``i w`` (stacked, one size ``m`` and rank ``g``): semisimple?
    Krein signs; where the damping moves them."""
    n = st.n
    p = st.rp[recs]
    H = np.conj(np.swapaxes(V, -1, -2)) @ (2 * w[:, None, None] * V - 1j * (Gm[p] @ V))
    H = 0.5 * (H + np.conj(np.swapaxes(H, -1, -2)))
    hev = np.linalg.eigh(H)[0]
    tolH = 10.0 * (ZERO_RTOL * n * _EPS * dQ + spread * 2.0)
    semisimple = (g == m) & np.all(np.abs(hev) > tolH[:, None], -1)
    bad = np.nonzero(~semisimple)[0]
    st.undamped_stable[p[bad]] = False
    for j in range(m):
        st.put(recs[bad], j, _cplx(0.0, w[bad]), False, 0, True)
    good = np.nonzero(semisimple)[0]
    if not len(good):
        return
    sign = np.sign(hev[good]).astype(int)
    for i, k in enumerate(good):
        st.krein_items.extend((int(recs[k]), j, float(w[k]), int(sign[i, j]))
                              for j in range(g))
    plain = good[~st.has_damping[p[good]]]
    for j in range(m):
        st.put(recs[plain], j, _cplx(0.0, w[plain]), False, np.sign(hev[plain, j]).astype(int),
               False)
    damped = good[st.has_damping[p[good]]]
    if not len(damped):
        return
    # modes on which D vanishes stay on the axis; semisimple iff H restricted is regular
    for kz in _distinct(k0[damped]):
        grp = damped[k0[damped] == kz]
        kz = int(kz)
        if kz:
            Wn = np.stack([Wnull[k] for k in grp])
            Hw = np.conj(np.swapaxes(Wn, -1, -2)) @ H[grp] @ Wn
            hw = np.linalg.eigvalsh(0.5 * (Hw + np.conj(np.swapaxes(Hw, -1, -2))))
            defect = ~np.all(np.abs(hw) > tolH[grp, None], -1)
            for j in range(kz):
                st.put(recs[grp], j, _cplx(0.0, w[grp]), False, np.sign(hw[:, j]).astype(int),
                       defect)
        if m - kz <= 0:
            continue
        if m == 1:
            # cluster_growth of one mode: sla.eig of 1 x 1 matrices is this division
            Dv = np.conj(np.swapaxes(V[grp], -1, -2)) @ Dm[p[grp]] @ V[grp]
            Dv = 0.5 * (Dv + np.conj(np.swapaxes(Dv, -1, -2)))
            mu = Dv[:, 0, 0] / H[grp, 0, 0]
            growth = -w[grp] * np.real(mu)
            st.put(recs[grp], 0, _cplx(growth, w[grp]), True,
                   np.sign(np.real(H[grp, 0, 0])).astype(int), False)
            continue
        for k in grp:
            growth, signs = cluster_growth(V[k], Dm[p[k]], H[k], float(w[k]))
            for j in range(kz, m):
                st.put(recs[k:k + 1], j, complex(growth[j], w[k]), True, signs[j], False)


def _zero_clusters(st: _State, Km, Gm, Dm, kev, kvec, zero_mask, norms, recs, m0: int,
                   g0: int) -> None:
    """The clusters at zero (singular ``K``), of one size ``m0`` and null rank ``g0``: null
    space, semisimplicity, estimates."""
    nK, nG, nD = norms
    p = st.rp[recs]
    perm = np.argsort(~zero_mask[p], axis=-1, kind="stable")
    cols = np.take_along_axis(kvec[p], perm[:, None, :], axis=-1)
    V0, others = cols[:, :, :g0], cols[:, :, g0:]
    svals = np.abs(np.take_along_axis(kev[p], perm, axis=-1)[:, g0:])
    sK = np.maximum(nK[p], 1e-300)
    noiseD = rounding_noise(Dm[p], others, svals, sK, nD[p])
    damped = st.has_damping[p]
    if np.any(damped):
        ds = np.nonzero(damped)[0]
        _, margin, _ = _noise_and_null(Dm[p[ds]], V0[ds], others[ds], svals[ds], sK[ds],
                                       nD[p[ds]])
        st.note_margin(recs[ds], margin)
    V0T = np.swapaxes(V0, -1, -2)
    GV = V0T @ Gm[p] @ V0
    noiseG = rounding_noise(Gm[p], others, svals, sK, nG[p])
    blocks_G = GV / np.maximum(noiseG, 1e-300)[:, None, None]
    blocks_D = (V0T @ Dm[p] @ V0) / np.maximum(noiseD, 1e-300)[:, None, None]
    useG, useD = nG[p] > 0, nD[p] > 0
    semi_damped = np.zeros(len(recs), dtype=bool)
    for ug, ud in {(bool(a), bool(b)) for a, b in zip(useG, useD, strict=True)}:
        grp = np.nonzero((useG == ug) & (useD == ud))[0]
        if not (ug or ud):
            continue
        stack = np.concatenate([x[grp] for x, u in ((blocks_G, ug), (blocks_D, ud)) if u], 1)
        smin = np.linalg.svd(stack, compute_uv=False)[:, -1] if g0 else np.full(len(grp),
                                                                                 np.inf)
        semi_damped[grp] = smin > NOISE_MARGIN
    sg = np.linalg.svd(GV, compute_uv=False)[:, -1] if g0 else np.full(len(recs), np.inf)
    semi_undamped = np.where(useG, (sg > NOISE_MARGIN * noiseG) & (m0 <= g0),
                             (m0 <= g0) & (g0 == 0))
    st.undamped_stable[p[~semi_undamped]] = False
    for j in range(g0):
        st.put(recs, j, 0j, False, 0, ~semi_damped)
    extra = m0 - g0
    if extra <= 0:
        return
    nd = np.nonzero(~semi_damped)[0]
    for j in range(g0, m0):  # a Jordan chain at zero that damping does not break: drift
        st.put(recs[nd], j, 0j, False, 0, True)
    sd = np.nonzero(semi_damped)[0]
    if not len(sd):
        return
    S = V0T[sd] @ (Gm[p[sd]] + Dm[p[sd]]) @ V0[sd]
    ev = -np.linalg.eigvals(S)
    ev = np.take_along_axis(ev, np.argsort(np.abs(ev), axis=-1), axis=-1)[:, :extra]
    for j in range(ev.shape[-1]):
        e = ev[:, j]
        zero = np.abs(e) == 0
        st.put(recs[sd], g0 + j, np.where(zero, 0j, e), ~zero, 0, zero)
    for j in range(g0 + ev.shape[-1], m0):
        st.put(recs[sd], j, 0j, False, 0, True)


def _strongly_stable(undamped_stable: bool, zero_present: bool, krein_modes,
                     res0: np.ndarray) -> bool | None:
    """No zero eigenvalue, and no repeated frequency with modes of both Krein signatures."""
    if not undamped_stable:
        return None
    strongly = not zero_present
    signs = [s for _, s in krein_modes]
    for idx in clusters(np.array([w for w, _ in krein_modes], dtype=complex),
                        np.array([max(res0.max(), 0.0)] * len(krein_modes))):
        if len({signs[i] for i in idx}) > 1:
            strongly = False
    return strongly


def _krein_margin(krein_modes) -> float | None:
    """Smallest relative gap between frequencies of opposite Krein signature."""
    pos = [w for w, s in krein_modes if s > 0]
    neg = [w for w, s in krein_modes if s < 0]
    if pos and neg:
        return min(abs(a - b) / max(a, b) for a in pos for b in neg)
    return None
