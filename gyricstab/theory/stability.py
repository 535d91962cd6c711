"""Stability of a stationary damped gyric system: inertia tests, pervasive damping, the
theorems, and the modes.

For ``M q'' + (G + D) q' + K q = 0`` with ``M > 0``, ``G = -G^T``, ``D >= 0``, ``K = K^T``
(Thomson, Tait, Chetaev; Kelvin–Tait–Chetaev; see Hughes, *Spacecraft Attitude Dynamics*,
Appendix A; Zajac; Walker 1991) :func:`assess` returns a :class:`StabilityReport`: the verdict,
the theorem that decided it, and a cross-check against the eigenvalues.

Numerical conventions (documented here once, used throughout)
----------------------------------------------------------------
* **Mass normalization.**  All tests run on ``Km = L^-1 K L^-T``, ``Gm``, ``Dm`` likewise,
  with ``M = L L^T``.  By Sylvester's law the inertia of ``Km`` is that of ``K``, and ``Km``
  is in s^-2 for every coordinate (angles and metres no longer mix), so the tolerances below
  are unit-consistent.
* **Zero tolerance** (inertia): an eigenvalue counts as zero when
  ``|mu| <= ZERO_RTOL * n * eps * max|eig|`` (:func:`gyricstab.theory.spectral.zero_tolerance`,
  ``ZERO_RTOL = 100``).  ``G`` or ``D`` is treated as *absent* only when it is exactly zero:
  weak damping is still damping.
* **Eigenvalue resolution.**  The dense eigensolver resolves eigenvalue ``j`` of the state
  matrix ``A`` to ``res_j = RESOLUTION_SAFETY * eps * ||A||_F * kappa_j`` with
  ``kappa_j = ||x_j|| ||y_j|| / |y_j^H x_j|`` (right/left eigenvectors; ``RESOLUTION_SAFETY =
  10``).  A real part with ``|Re| <= res_j`` is noise.
* **Pervasive damping.**  No eigenvector ``u`` of the undamped problem (``D = 0``) has
  ``D u = 0``.  For every cluster of undamped eigenvalues (repeated ones included) the numerical
  eigenspace ``V`` of ``Q0(lambda) = lambda^2 I + lambda Gm + Km`` is computed and
  ``sigma_min(Dm V)`` compared with the rounding noise of ``Dm V``,
  ``noise = RESOLUTION_SAFETY * eps * (s_Q * sqrt(sum_j ||Dm v_j||^2 / s_j^2) + ||Dm||)``, with
  ``(s_j, v_j)`` the other singular pairs of ``Q0`` and ``s_Q = ||Km|| + |lambda|^2 +
  |lambda| ||Gm||`` (first-order subspace perturbation).  The test is proportional to ``D``
  itself: a damping ratio of 1e-12 is found pervasive as long as it does not vanish on a mode.
  The ratio ``sigma_min(Dm V) / noise`` over all clusters is reported as
  ``pervasive_margin``.  For ``lambda = 0`` (singular ``K``) ``V`` is the null space of ``K``;
  damping acting on it counts as pervasive there.
* **Growth rates of weakly damped modes.**  For a semisimple undamped eigenvalue ``i w`` with
  eigenspace ``V`` the pencil ``Q0(i w)`` is Hermitian, left eigenvectors are right ones, and
  first-order perturbation by ``D`` gives ``d lambda = -w mu`` with ``mu`` the eigenvalues of
  ``(V^H D V) c = mu (V^H (2 w I - i G) V) c`` (for one mode ``d lambda = -w u^H D u /
  u^H (2 w M - i G) u``; ``-d/(2m)`` for a single oscillator).  Where the dense real part is
  below ``res_j`` this value is reported (``growth_source = "perturbation"``).
* **Krein signature** of an undamped mode ``i w`` (``w > 0``): the sign of its energy
  ``u^H (w^2 M + K) u = w u^H (2 w M - i G) u``.  A mode of negative signature is destabilized
  by pervasive damping.  A stable undamped system is *strongly stable* when it has no zero
  eigenvalue and every (numerically) repeated frequency has modes of one signature only.
* **Participation** of coordinate ``i`` in mode ``u``: its share of the mode's kinetic energy,
  ``Re(conj(u_i) (M u)_i) / (u^H M u)`` (the shares add up to 1; energy units, so angles and
  metres compare fairly).  The label is the dominant coordinate's name (``theta1`` -> roll,
  ``theta2`` -> pitch, ``theta3`` -> yaw, ``p1_x`` -> ``P1 along-track``, ``p1_y`` ->
  ``P1 cross-track``, ``p1_z`` -> ``P1 axial``, the same for ``p2``; other names unchanged).

Examples
--------
>>> import numpy as np
>>> from gyricstab.theory.gyric import GyricSystem
>>> from gyricstab.theory.stability import assess
>>> J = np.array([[0.0, 1.0], [-1.0, 0.0]])
>>> r = assess(GyricSystem(np.eye(2), 5.0 * J, np.zeros((2, 2)), np.diag([-1.0, -2.0])))
>>> r.verdict, r.theorem, r.consistent
('stable', 'gyroscopic_stabilization', True)
>>> [m.krein for m in r.modes]
[-1, 1]
>>> r2 = assess(GyricSystem(np.eye(2), 5.0 * J, 0.01 * np.eye(2), np.diag([-1.0, -2.0])))
>>> r2.verdict, r2.theorem, r2.damping_pervasive
('unstable', 'thomson_tait_chetaev_pervasive', True)
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from gyricstab.theory.gyric import GyricSystem
from gyricstab.theory.spectral import ZERO_RTOL, zero_tolerance

__all__ = [
    "RESOLUTION_SAFETY",
    "THEOREMS",
    "VERDICTS",
    "Mode",
    "StabilityReport",
    "StabilityWarning",
    "assess",
    "classify_batch",
    "coordinate_label",
    "eigenvalue_resolution",
    "inertia",
    "is_positive_definite",
    "spectral_verdict",
    "theorem_verdict",
]

_EPS = np.finfo(float).eps

RESOLUTION_SAFETY = 10.0
"""Safety factor of the eigenvalue resolution ``eps * ||A||_F * kappa_j``."""

VERDICTS = ("asymptotically_stable", "stable", "drift", "unstable")
"""The possible verdicts, from best to worst."""

THEOREMS = {
    "lagrange_dirichlet": "G = 0 and D = 0 (Lagrange–Dirichlet): stable iff K > 0; a singular "
                          "K >= 0 drifts (Jordan block at zero), a negative eigenvalue diverges",
    "chetaev_no_gyric": "G = 0 and K has a negative eigenvalue: det(s^2 M + s D + K) changes "
                        "sign on the positive real axis, so a real root s > 0 exists for any "
                        "D >= 0",
    "kelvin_tait_chetaev": "K > 0 (Kelvin–Tait–Chetaev): stable for every G and D >= 0, "
                           "asymptotically stable when the damping is pervasive",
    "thomson_tait_chetaev_odd_index": "K has an odd number of negative eigenvalues "
                                      "(Thomson–Tait–Chetaev): unstable for every G and D",
    "thomson_tait_chetaev_pervasive": "K has an even, non-zero number of negative eigenvalues "
                                      "and the damping is pervasive: gyroscopic stabilization is "
                                      "destroyed, exactly that many roots have Re > 0",
    "gyroscopic_stabilization": "K has an even, non-zero number of negative eigenvalues and "
                                "D = 0: gyroscopic stabilization is possible; the eigenvalues "
                                "decide (all on the imaginary axis and semisimple)",
    "eigenvalues": "the theorems do not decide (singular K, or damping that is not pervasive): "
                   "the eigenvalues and their structure decide",
}
"""Identifier -> statement of each decision rule :func:`assess` may cite."""


class StabilityWarning(UserWarning):
    """The verdict of a theorem and that of the eigenvalues disagree beyond resolution.

    Examples
    --------
    >>> import warnings
    >>> import gyricstab as gs
    >>> lin = gs.linearize(gs.plate_antenna(length=120.0, width=80.0))
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("error", gs.StabilityWarning)  # a disagreement would raise
    ...     gs.assess(lin).consistent
    True
    """


# --------------------------------------------------------------------------------------
# stack kernels
# --------------------------------------------------------------------------------------
def inertia(matrices, rtol: float = ZERO_RTOL) -> np.ndarray:
    """Inertia ``(n_pos, n_zero, n_neg)`` of symmetric matrices, for stacks ``(..., n, n)``.

    An eigenvalue counts as zero when ``|mu| <= rtol * n * eps * max|eig|``
    (:func:`gyricstab.theory.spectral.zero_tolerance`).

    Examples
    --------
    >>> inertia(np.diag([2.0, 0.0, -1.0])).tolist()
    [1, 1, 1]
    >>> inertia(np.stack([np.eye(2), -np.eye(2), np.diag([1.0, 1e-17])])).tolist()
    [[2, 0, 0], [0, 0, 2], [1, 1, 0]]
    """
    S = np.asarray(matrices, dtype=float)
    ev = np.linalg.eigvalsh(S)
    tol = zero_tolerance(ev, rtol)[..., None]
    pos = np.sum(ev > tol, axis=-1)
    neg = np.sum(ev < -tol, axis=-1)
    return np.stack([pos, ev.shape[-1] - pos - neg, neg], axis=-1)


def is_positive_definite(matrices, rtol: float = ZERO_RTOL):
    """Fast positive-definiteness test by Cholesky, for one matrix or a stack.

    Factorizes ``S - tau I`` with ``tau = rtol * n * eps * ||S||_F`` (an upper bound of the
    inertia tolerance), so a matrix that is positive definite only by rounding is rejected.

    Returns
    -------
    bool or numpy.ndarray of bool

    Examples
    --------
    >>> is_positive_definite(np.diag([1.0, 2.0])), is_positive_definite(np.diag([1.0, 1e-17]))
    (True, False)
    >>> is_positive_definite(np.stack([np.eye(2), -np.eye(2)])).tolist()
    [True, False]
    """
    S = np.asarray(matrices, dtype=float)
    n = S.shape[-1]
    tau = rtol * n * _EPS * np.linalg.norm(S, axis=(-2, -1))
    shifted = S - tau[..., None, None] * np.eye(n)
    try:
        np.linalg.cholesky(shifted)
        ok = np.ones(S.shape[:-2], dtype=bool)
    except np.linalg.LinAlgError:
        flat = shifted.reshape(-1, n, n)
        ok = np.empty(flat.shape[0], dtype=bool)
        for i, s in enumerate(flat):
            try:
                np.linalg.cholesky(s)
                ok[i] = True
            except np.linalg.LinAlgError:
                ok[i] = False
        ok = ok.reshape(S.shape[:-2])
    return bool(ok) if ok.ndim == 0 else ok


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
    w, X = np.linalg.eig(A)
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
    return w, X, RESOLUTION_SAFETY * _EPS * normA * kappa


def _damping_clear(Km, Gm, Dm, om, du) -> np.ndarray:
    """Whether ``|D u| / |u|`` of near-axis modes stands clear of rounding, batched.

    The noise model of :func:`assess`'s pervasive-damping test: with the singular pairs
    ``(s_j, v_j)`` of the undamped pencil ``Q0(i w) = K - w^2 + i w G`` other than the
    smallest, ``noise = RESOLUTION_SAFETY eps (s_Q sqrt(sum_j |D v_j|^2 / s_j^2) + |D|)``;
    clear means more than 10 noises.
    """
    n = Km.shape[-1]
    Q = Km - (om**2)[:, None, None] * np.eye(n) + 1j * om[:, None, None] * Gm
    _, sv, vh = np.linalg.svd(Q)
    others = np.conj(np.swapaxes(vh, -1, -2))[..., :, :-1]  # drop the smallest pair
    s_oth = sv[..., :-1]
    nK = np.linalg.norm(Km, 2, axis=(-2, -1))
    nG = np.linalg.norm(Gm, 2, axis=(-2, -1))
    nD = np.linalg.norm(Dm, 2, axis=(-2, -1))
    sQ = nK + om**2 + om * nG
    s_oth = np.maximum(s_oth, _EPS * sQ[:, None])
    contrib = np.linalg.norm(Dm.astype(complex) @ others, axis=-2) / s_oth
    noise = RESOLUTION_SAFETY * _EPS * (sQ * np.linalg.norm(contrib, axis=-1) + nD)
    return du > 10.0 * noise


def classify_batch(Km, Gm, Dm, rtol: float = ZERO_RTOL, separation: float = 10.0,
                   max_near: int = 4) -> dict[str, np.ndarray]:
    """Verdicts of a stack of mass-normalized gyric systems, where they are clear-cut.

    The fast path of the sweeps.  It decides a point only where the answer cannot differ
    from :func:`assess`, and leaves every other point (``decided = False``) to it:

    * the dense eigenvalues of the state matrix (eigenvalues only);
    * eigenvalues farther from the imaginary axis than ``RESOLUTION_SAFETY * sqrt(eps) *
      ||A||_F`` (the largest resolution :func:`eigenvalue_resolution` ever assigns) are
      resolved whatever their condition number;
    * for each of the (at most ``max_near``) eigenvalues nearer the axis, one step of
      inverse iteration gives the right and left eigenvectors, hence the condition number
      and the resolution ``res_j``.  A real part beyond ``separation * res_j`` stands; below
      ``res_j / separation`` the first-order perturbation estimate
      ``-w u^H D u / u^H (2 w - i G) u`` is used
      when ``D`` clearly acts on the mode (``|D u|`` above ten times the rounding noise of
      :func:`assess`'s pervasive-damping test);
    * a single zero eigenvalue of ``K`` on which ``D`` vanishes (``v0^T D v0 = 0``) gives a
      double zero eigenvalue with a Jordan chain (a solution ``K x = -(G + D) v0`` exists
      exactly when ``v0^T D v0 = 0``): drift, the free yaw of a square antenna.

    Decided are: asymptotically stable with K > 0 (Kelvin–Tait–Chetaev, damping pervasive),
    unstable where the theorem does not hinge on pervasiveness, drift from one free
    coordinate, and, with no damping at all, stable for K > 0 (Kelvin–Tait–Chetaev) or drift
    for K >= 0 with one free coordinate (energy bounds everything but it).  Clusters of
    near-axis eigenvalues, marginal damping, even negative index with damping and anything
    the theorems and eigenvalues disagree on are left to :func:`assess`.

    Parameters
    ----------
    Km, Gm, Dm : array (N, n, n)
        ``L^-1 X L^-T`` of stiffness, gyric and damping matrices, ``M = L L^T``.
    rtol : float
        Zero tolerance factor of the inertia (as :func:`inertia`).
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
    N, n = Km.shape[0], Km.shape[-1]
    kev = np.linalg.eigvalsh(Km)
    ktol = zero_tolerance(kev, rtol)[:, None]
    n_neg = np.sum(kev < -ktol, -1)
    n_zero = np.sum(np.abs(kev) <= ktol, -1)
    gz = ~np.any(Gm != 0, axis=(-2, -1))
    dz = ~np.any(Dm != 0, axis=(-2, -1))
    A = np.zeros((N, 2 * n, 2 * n))
    A[:, :n, n:] = np.eye(n)
    A[:, n:, :n] = -Km
    A[:, n:, n:] = -(Gm + Dm)
    with np.errstate(all="ignore"):
        w = np.linalg.eigvals(A)
    normA = np.linalg.norm(A, axis=(-2, -1))
    cap = RESOLUTION_SAFETY * np.sqrt(_EPS) * normA
    growth = w.real.copy()
    undecided = ~np.all(np.isfinite(w), -1)
    normD = np.linalg.norm(Dm, axis=(-2, -1))  # Frobenius: a cheap bound on the 2-norm

    # a single free coordinate that damping does not touch: the double zero is a Jordan block
    one = np.nonzero(n_zero == 1)[0]
    free = np.zeros(N, dtype=bool)
    if len(one):  # the null vector v0, only where there is exactly one
        kev1, kvec1 = np.linalg.eigh(Km[one])
        v0 = kvec1[np.arange(len(one)), :, np.argmin(np.abs(kev1), -1)]
        d0 = np.einsum("ni,nij,nj->n", v0, Dm[one], v0)
        free[one] = d0 <= ZERO_RTOL * n * _EPS * normD[one]
    undecided |= (n_zero == 1) & ~free | (n_zero > 1)
    zero_pair = np.zeros(w.shape, dtype=bool)
    if np.any(free):
        two = np.argsort(np.abs(w), -1)[:, :2]
        rows = np.nonzero(free)[0]
        zero_pair[rows[:, None], two[rows]] = True
        growth[zero_pair] = 0.0

    near = (np.abs(w.real) <= cap[:, None]) & (w.imag >= 0) & ~zero_pair
    n_near = near.sum(-1)
    undecided |= n_near > max_near
    # inverse iteration on the near-axis eigenvalues (one solve for each side)
    rows, cols = np.nonzero(near & ~undecided[:, None])
    if len(rows):
        lam = w[rows, cols]
        # the nearest other eigenvalue (its conjugate apart): a cluster is left to assess
        gap = np.abs(w[rows] - lam[:, None])
        gap[np.arange(len(rows)), cols] = np.inf
        gap[np.abs(w[rows] - np.conj(lam)[:, None]) == 0] = np.inf
        gap = gap.min(-1)
        shift = lam + RESOLUTION_SAFETY * _EPS * normA[rows] * (1 + 1j)
        # (A - s) x = (0, r) and (A - s)^H y = (r, 0) reduce to the n x n quadratic pencil
        # Q(s) = K + s (G + D) + s^2: x = (x1, s x1) with Q x1 = -r, and
        # y = ((G + D)^T + conj(s)) y2, y2) with Q^H y2 = -r.
        C = Gm[rows] + Dm[rows]
        Q = Km[rows] + shift[:, None, None] * C + (shift**2)[:, None, None] * np.eye(n)
        rng = np.random.default_rng(12345)
        r = (rng.standard_normal(n) + 1j * rng.standard_normal(n))[None, :, None]
        r = np.broadcast_to(r, (len(rows), n, 1))
        with np.errstate(all="ignore"):
            try:
                x1 = np.linalg.solve(Q, -r)[..., 0]
                y2 = np.linalg.solve(np.conj(np.swapaxes(Q, -1, -2)), -r)[..., 0]
            except np.linalg.LinAlgError:
                x1 = y2 = np.full((len(rows), n), np.nan + 0j)
            x = np.concatenate([x1, shift[:, None] * x1], -1)
            y1 = np.einsum("kji,kj->ki", C, y2) + np.conj(shift)[:, None] * y2
            y = np.concatenate([y1, y2], -1)
            kappa = (np.linalg.norm(x, axis=-1) * np.linalg.norm(y, axis=-1)
                     / np.abs(np.sum(np.conj(y) * x, -1)))
            res = np.minimum(RESOLUTION_SAFETY * _EPS * normA[rows] * kappa, cap[rows])
            u = x[:, :n]
            om = lam.imag
            uDu = np.real(np.einsum("ki,kij,kj->k", np.conj(u), Dm[rows], u))
            uu = np.real(np.sum(np.conj(u) * u, -1))
            energy = np.real(np.einsum("ki,ki->k", np.conj(u),
                                       2 * om[:, None] * u - 1j * np.einsum("kij,kj->ki",
                                                                            Gm[rows], u)))
            est = -om * uDu / energy
        # inverse iteration mixes in other modes by ~res/gap: keep clear of clusters
        clustered = gap <= 1e3 * np.maximum(res, RESOLUTION_SAFETY * _EPS * normA[rows])
        resolved = np.abs(lam.real) > separation * res
        damped = np.zeros(len(rows), dtype=bool)
        weak = np.nonzero(~resolved & (om > 0) & (uDu > 0))[0]
        if len(weak):
            Du = np.linalg.norm(np.einsum("kij,kj->ki", Dm[rows[weak]], u[weak]), axis=-1)
            damped[weak] = _damping_clear(Km[rows[weak]], Gm[rows[weak]], Dm[rows[weak]],
                                          om[weak], Du / np.sqrt(uu[weak]))
        # the estimate applies to an oscillating mode on the axis whose dense real part is
        # clearly below resolution (assess makes the same choice); the band in between
        # (res / separation .. separation * res) is left to assess
        below = np.abs(lam.real) < res / separation
        usable = below & damped & (om > 0) & (np.abs(est) <= separation * res)
        bad = ~np.isfinite(kappa) | clustered | ~(resolved | usable)
        undecided[rows[bad]] = True
        pick = usable & ~bad
        growth[rows[pick], cols[pick]] = est[pick]
        # the conjugate partner gets the same growth rate
        partner = np.argmin(np.abs(w[rows] - np.conj(lam)[:, None]), -1)
        growth[rows[pick], partner[pick]] = est[pick]

    positive = np.any(growth > 0, -1)
    theorem, tverdict = theorem_verdict(n_neg, n_zero, gz, dz, ~dz)
    verdict = np.full(N, "", dtype=object)
    pervasive = np.full(N, None, dtype=object)
    hinge = (n_zero == 0) & ~gz & ~dz & (n_neg % 2 == 0) & (n_neg > 0)
    ok = ~undecided
    # K > 0, every mode decays: Kelvin–Tait–Chetaev with pervasive damping
    a = ok & (n_neg == 0) & (n_zero == 0) & ~dz & ~positive
    verdict[a], pervasive[a] = "asymptotically_stable", True
    # unstable where the theorem (if it applies) says so without needing pervasiveness
    b = ok & positive & ~hinge & ((tverdict == "") | (tverdict == "unstable"))
    verdict[b] = "unstable"
    # one free coordinate, the rest decays: drift; the theorems do not decide
    c = ok & free & (n_neg == 0) & ~positive
    verdict[c], pervasive[c] = "drift", False
    # no damping at all, K >= 0 with at most that one free coordinate: energy
    # (q'^T M q' + q^T K q) / 2 is conserved, so every motion stays bounded (Kelvin–Tait–
    # Chetaev) but for the free coordinate, which then drifts (its Jordan chain exists as
    # v0^T D v0 = 0); every real part is zero
    finite = np.all(np.isfinite(w), -1)
    e = dz & finite & (n_neg == 0) & (n_zero == 0)
    verdict[e], pervasive[e] = "stable", False
    f = dz & ~gz & finite & free & (n_neg == 0)
    verdict[f], pervasive[f] = "drift", False
    growth[e | f] = 0.0
    theorem = np.where(c | f, "eigenvalues", theorem)
    decided = a | b | c | e | f
    theorem = np.where(decided, theorem, "").astype(object)
    max_real = growth.max(-1)
    with np.errstate(all="ignore"):
        absw = np.abs(w)
        zeta = np.where((w.imag >= 0) & (absw > 0) & ~zero_pair, -growth / absw, np.nan)
        min_zeta = np.where(np.all(np.isnan(zeta), -1), np.nan,
                            np.nanmin(np.where(np.isnan(zeta), np.inf, zeta), -1))
    return {
        "decided": decided, "verdict": verdict, "theorem": theorem,
        "max_real": np.where(decided, max_real, np.nan),
        "min_damping_ratio": np.where(decided, min_zeta, np.nan), "pervasive": pervasive,
        "n_neg": n_neg, "n_zero": n_zero, "eigenvalues": w, "growth": growth,
    }


def theorem_verdict(n_neg, n_zero, gyric_zero, damping_zero, pervasive):
    """Which theorem applies, and its verdict, from inertia counts (arrays broadcast).

    Parameters
    ----------
    n_neg, n_zero : array_like of int
        Negative and zero eigenvalue counts of ``K``.
    gyric_zero, damping_zero : array_like of bool
        ``G`` (resp. ``D``) is exactly zero.
    pervasive : array_like of bool
        The damping is pervasive.

    Returns
    -------
    theorem, verdict : numpy.ndarray of str
        Keys of :data:`THEOREMS`; ``verdict`` is ``""`` where the eigenvalues must decide.

    Examples
    --------
    >>> t, v = theorem_verdict([0, 1, 2, 2], [0, 0, 0, 0], False, [False, False, True, False],
    ...                        [True, True, False, True])
    >>> t.tolist()
    ['kelvin_tait_chetaev', 'thomson_tait_chetaev_odd_index', 'gyroscopic_stabilization', \
'thomson_tait_chetaev_pervasive']
    >>> v.tolist()
    ['asymptotically_stable', 'unstable', '', 'unstable']
    """
    n_neg, n_zero, gz, dz, perv = np.broadcast_arrays(
        np.asarray(n_neg), np.asarray(n_zero), np.asarray(gyric_zero, dtype=bool),
        np.asarray(damping_zero, dtype=bool), np.asarray(pervasive, dtype=bool))
    singular = n_zero > 0
    conds = [
        gz & dz,
        gz & (n_neg > 0),
        singular,
        n_neg == 0,
        n_neg % 2 == 1,
        dz,
        perv,
    ]
    theorems = [
        "lagrange_dirichlet",
        "chetaev_no_gyric",
        "eigenvalues",
        "kelvin_tait_chetaev",
        "thomson_tait_chetaev_odd_index",
        "gyroscopic_stabilization",
        "thomson_tait_chetaev_pervasive",
    ]
    ld = np.where(n_neg > 0, "unstable", np.where(singular, "drift", "stable"))
    verdicts = [
        ld,
        np.full(n_neg.shape, "unstable"),
        np.full(n_neg.shape, ""),
        np.where(perv, "asymptotically_stable", "stable"),
        np.full(n_neg.shape, "unstable"),
        np.full(n_neg.shape, ""),
        np.full(n_neg.shape, "unstable"),
    ]
    theorem = np.select(conds, theorems, default="eigenvalues").astype(object).astype(str)
    verdict = np.select(conds, verdicts, default="").astype(object).astype(str)
    return theorem, verdict


def spectral_verdict(real_parts, resolution):
    """Coarse verdict from real parts alone, for stacks ``(..., N)``.

    ``"unstable"`` if some ``Re > res``, ``"asymptotically_stable"`` if every ``Re < -res``,
    else ``"marginal"`` (eigenvalues on the imaginary axis within resolution: the structure,
    which :func:`assess` examines, decides between ``stable`` and ``drift``).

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


_LABELS = {"theta1": "roll", "theta2": "pitch", "theta3": "yaw"}
_AXES = {"x": "along-track", "y": "cross-track", "z": "axial"}


def coordinate_label(name: str) -> str:
    """Human label of a coordinate name.

    Examples
    --------
    >>> [coordinate_label(c) for c in ("theta3", "p1_x", "p2_z", "spin")]
    ['yaw', 'P1 along-track', 'P2 axial', 'spin']
    """
    if name in _LABELS:
        return _LABELS[name]
    if len(name) == 4 and name[0] == "p" and name[1] in "12" and name[2] == "_" \
            and name[3] in _AXES:
        return f"P{name[1]} {_AXES[name[3]]}"
    return name


# --------------------------------------------------------------------------------------
# report objects
# --------------------------------------------------------------------------------------
def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [_jsonable(v) for v in x.tolist()]
    if isinstance(x, (complex, np.complexfloating)):
        return [_jsonable(float(np.real(x))), _jsonable(float(np.imag(x)))]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    return x


@dataclass(frozen=True)
class Mode:
    """One mode: a complex-conjugate pair (``frequency >= 0``) or a real eigenvalue.

    Attributes
    ----------
    eigenvalue : complex
        ``growth_rate + i frequency`` [rad/s] (the growth rate as reported, see below).
    frequency : float
        Imaginary part [rad/s], ``>= 0``.
    natural_frequency : float
        ``|eigenvalue|`` [rad/s].
    damping_ratio : float
        ``-Re / |lambda|`` (nan for a zero eigenvalue).
    log_decrement : float
        ``2 pi zeta / sqrt(1 - zeta^2)`` (inf for ``|zeta| >= 1``).
    growth_rate : float
        Real part used for the verdict [rad/s]: the dense one where resolved, otherwise the
        first-order perturbation value, or exactly 0 where the structure keeps the mode on the
        imaginary axis.
    growth_rate_dense : float
        Real part from the dense eigensolver [rad/s].
    growth_rate_perturbation : float or None
        First-order perturbation estimate from the undamped problem [rad/s].
    resolution : float
        Resolution of the dense eigenvalue [rad/s].
    growth_source : str
        ``"dense"``, ``"perturbation"``, ``"structure"`` or ``"unresolved"``.
    perturbation_agrees : bool or None
        Where both values resolve: ``|dense - perturbation| <= resolution + 0.1 |perturbation|``.
    on_axis : bool
        The eigenvalue stays on the imaginary axis (growth rate exactly 0).
    defective : bool
        On the axis and defective (Jordan block): polynomial drift.
    krein : int or None
        Krein signature (+1/-1) of the undamped mode it continues (None for zero or
        off-axis undamped eigenvalues).
    label : str
        Label of the dominant coordinate (by kinetic-energy participation).
    participation : dict
        Coordinate name -> kinetic-energy share.
    frequency_wc, growth_rate_wc : float or None
        The same divided by the orbit rate ``w_c`` (when known).

    Examples
    --------
    >>> import gyricstab as gs
    >>> report = gs.assess(gs.linearize(gs.plate_antenna(length=120.0, width=80.0)))
    >>> yaw = report.modes[0]
    >>> yaw.label, round(yaw.frequency_wc, 4), yaw.growth_source, yaw.krein, yaw.defective
    ('yaw', 0.6176, 'dense', 1, False)
    >>> bool(yaw.growth_rate < 0), bool(0 < yaw.damping_ratio < 1e-5)
    (True, True)
    """

    eigenvalue: complex
    frequency: float
    natural_frequency: float
    damping_ratio: float
    log_decrement: float
    growth_rate: float
    growth_rate_dense: float
    growth_rate_perturbation: float | None
    resolution: float
    growth_source: str
    perturbation_agrees: bool | None
    on_axis: bool
    defective: bool
    krein: int | None
    label: str
    participation: dict = field(default_factory=dict)
    frequency_wc: float | None = None
    growth_rate_wc: float | None = None

    def to_dict(self) -> dict:
        """JSON-safe dict (complex as ``[re, im]``, non-finite floats as None)."""
        return _jsonable({k: getattr(self, k) for k in self.__dataclass_fields__})


@dataclass(frozen=True)
class StabilityReport:
    """Result of :func:`assess`.

    Attributes
    ----------
    verdict : str
        One of :data:`VERDICTS`.
    theorem : str
        Key of :data:`THEOREMS`: the rule that decided.
    reason : str
        One or two sentences saying why.
    inertia : dict
        ``{"mass": (p, z, n), "stiffness": ..., "damping": ...}``.
    damping_pervasive : bool
    pervasive_margin : float
        ``min sigma_min(Dm V) / noise`` over the undamped eigenspaces (0 without damping).
    max_real : float
        Largest growth rate as reported per mode [rad/s].
    consistent : bool
        The theorem's verdict agrees with the eigenvalues' (always True when the eigenvalues
        decide).
    eigenvalue_verdict : str
        The verdict the eigenvalues alone give.
    theorem_verdict : str
        The theorem's verdict (``""`` when it does not decide).
    n_unstable : int
        Number of eigenvalues with growth rate > 0.
    strongly_stable : bool or None
        For a stable undamped problem: strongly stable (None if the undamped problem is not
        stable).
    krein_margin : float or None
        Smallest relative gap between undamped frequencies of opposite Krein signature.
    modes : list of Mode
        Sorted by frequency.
    eigenvalues : numpy.ndarray
        Dense eigenvalues of the state matrix [rad/s].
    coordinates : tuple of str
    orbit_rate, k1, k3 : float or None
        Orbit rate ``w_c`` [rad/s] and the rigid-body gravity-gradient parameters
        ``k1 = (I2 - I3)/I1``, ``k3 = (I2 - I1)/I3`` of the system inertia, when the model has
        them.

    Examples
    --------
    >>> import gyricstab as gs
    >>> report = gs.assess(gs.linearize(gs.plate_antenna()))    # the square antenna
    >>> report.verdict, report.theorem, report.inertia["stiffness"]
    ('drift', 'eigenvalues', (8, 1, 0))
    >>> report.k3, report.damping_pervasive
    (0.0, False)
    >>> report.to_pandas()["label"].tolist()[:4]
    ['yaw', 'yaw', 'pitch', 'roll']
    """

    verdict: str
    theorem: str
    reason: str
    inertia: dict
    damping_pervasive: bool
    pervasive_margin: float
    max_real: float
    consistent: bool
    eigenvalue_verdict: str
    theorem_verdict: str
    n_unstable: int
    strongly_stable: bool | None
    krein_margin: float | None
    modes: list
    eigenvalues: np.ndarray
    coordinates: tuple
    orbit_rate: float | None = None
    k1: float | None = None
    k3: float | None = None

    def to_dict(self) -> dict:
        """JSON-safe dict: plain floats, str, lists; complex numbers as ``[re, im]``."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "modes"}
        out["inertia"] = {k: list(v) for k, v in self.inertia.items()}
        out = _jsonable(out)
        out["modes"] = [m.to_dict() for m in self.modes]
        return out

    def plot(self, ax=None):
        """Damping ratio against frequency of the oscillating modes, coloured by label.

        Both axes logarithmic (frequencies in units of w_c when the orbit rate is known), so
        that damping ratios of 1e-12 and 1e-1 both show.  Modes that cannot be drawn there
        (not oscillating, not decaying: drift, unstable, undamped) are listed in the title.
        Returns the Axes.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import gyricstab as gs
        >>> ax = gs.assess(gs.linearize(gs.plate_antenna(length=120.0, width=80.0))).plot()
        >>> ax.get_xlabel(), ax.get_yscale()
        ('frequency / w_c', 'log')
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7.5, 4.5), layout="constrained")
        unit = self.orbit_rate or 1.0
        colors: dict[str, str] = {}
        other = []
        for m in self.modes:
            if m.frequency > 0 and m.damping_ratio > 0:
                new = m.label not in colors
                color = colors.setdefault(m.label, f"C{len(colors) % 10}")
                ax.plot(m.frequency / unit, m.damping_ratio, "o", color=color,
                        label=m.label if new else None)
            else:
                kind = ("growing" if m.growth_rate > 0 else "drift" if m.defective
                        else "undamped" if m.frequency > 0 else "static")
                other.append(f"{m.label} ({kind})")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("frequency / w_c" if self.orbit_rate else "frequency [rad/s]")
        ax.set_ylabel("damping ratio zeta")
        title = f"{self.verdict} ({self.theorem})"
        if other:
            title += "\nnot shown: " + ", ".join(sorted(set(other)))
        ax.set_title(title, fontsize="medium")
        if colors:
            ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.grid(True, which="both", alpha=0.3)
        return ax

    def to_pandas(self):
        """One row a mode (pandas is imported here, not by the module)."""
        import pandas as pd

        rows = []
        for m in self.modes:
            row = {k: getattr(m, k) for k in m.__dataclass_fields__ if k != "participation"}
            rows.append(row)
        return pd.DataFrame(rows, columns=[k for k in Mode.__dataclass_fields__
                                           if k != "participation"])

    def __str__(self) -> str:
        inert = "; ".join(f"{k} {v[0]} / {v[1]} / {v[2]}" for k, v in self.inertia.items())
        lines = [
            f"verdict: {self.verdict}  (theorem: {self.theorem})",
            f"reason: {self.reason}",
            f"inertia (positive / zero / negative eigenvalues): {inert}",
            f"damping pervasive: {self.damping_pervasive}   max Re: {self.max_real:.6g} rad/s"
            + (f" = {self.max_real / self.orbit_rate:.6g} w_c" if self.orbit_rate else ""),
        ]
        if not self.consistent:
            lines.append(f"WARNING: theorem says {self.theorem_verdict!r}, eigenvalues say "
                         f"{self.eigenvalue_verdict!r}")
        if self.strongly_stable is not None:
            lines.append(f"undamped problem strongly stable: {self.strongly_stable}")
        if self.k1 is not None:
            lines.append(f"rigid-equivalent k1 = {self.k1:.6g}, k3 = {self.k3:.6g}")
        wc = self.orbit_rate
        head = f"{'#':>3} {'freq [rad/s]':>13}" + (f" {'freq/w_c':>10}" if wc else "") + \
            f" {'Re [rad/s]':>12} {'zeta':>11} {'log dec':>10} {'src':>12} {'krein':>5}  label"
        lines.append(head)
        for i, m in enumerate(self.modes):
            kr = "" if m.krein is None else f"{m.krein:+d}"
            row = f"{i:>3} {m.frequency:>13.6g}"
            if wc:
                row += f" {m.frequency_wc:>10.5g}"
            row += (f" {m.growth_rate:>12.4e} {m.damping_ratio:>11.4e} {m.log_decrement:>10.3e}"
                    f" {m.growth_source:>12} {kr:>5}  {m.label}"
                    + (" (drift)" if m.defective else ""))
            lines.append(row)
        return "\n".join(lines)


# --------------------------------------------------------------------------------------
# the analysis
# --------------------------------------------------------------------------------------
def _clusters(w: np.ndarray, res: np.ndarray) -> list[np.ndarray]:
    """Single-linkage clusters: i ~ j when |w_i - w_j| <= res_i + res_j."""
    N = len(w)
    parent = list(range(N))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    d = np.abs(w[:, None] - w[None, :])
    close = d <= (res[:, None] + res[None, :])
    for i, j in zip(*np.nonzero(np.triu(close, 1)), strict=True):
        ri, rj = find(int(i)), find(int(j))
        if ri != rj:
            parent[ri] = rj
    groups: dict[int, list[int]] = {}
    for i in range(N):
        groups.setdefault(find(i), []).append(i)
    return [np.array(g) for g in groups.values()]


def _noise(X: np.ndarray, others: np.ndarray, svals: np.ndarray, scale: float) -> float:
    """Rounding noise of ``X V`` when ``V`` is a computed near-null space (first order)."""
    normX = np.linalg.norm(X, 2)
    if normX == 0:
        return 0.0
    s = np.maximum(svals, _EPS * max(scale, 1e-300))
    contrib = np.linalg.norm(X @ others, axis=0) / s if others.shape[1] else np.zeros(0)
    return RESOLUTION_SAFETY * _EPS * (scale * float(np.linalg.norm(contrib)) + normX)


def _null_split(Q: np.ndarray, m: int, tol: float):
    """Return (V, others, s_others, g): the m smallest right singular vectors of Q, the rest,
    and how many singular values are <= tol."""
    _, s, Vh = np.linalg.svd(Q)
    V_all = Vh.conj().T
    n = Q.shape[0]
    k = min(m, n)
    V = V_all[:, n - k:]
    g = int(np.sum(s[n - k:] <= tol))
    return V, V_all[:, : n - k], s[: n - k], g


def _restricted_null(X: np.ndarray, V: np.ndarray, noise: float):
    """Basis (within span V) of vectors c with ||X V c|| <= 10 noise; and sigma_min / noise."""
    if V.shape[1] == 0:
        return np.zeros((0, 0), dtype=complex), np.inf
    _, s, Wh = np.linalg.svd(X @ V)
    s_full = np.zeros(V.shape[1])
    s_full[: len(s)] = s
    thr = 10.0 * noise
    k = int(np.sum(s_full <= thr))
    W = Wh.conj().T
    basis = W[:, V.shape[1] - k:] if k else np.zeros((V.shape[1], 0), dtype=complex)
    margin = s_full[-1] / noise if noise > 0 else (np.inf if s_full[-1] > 0 else 0.0)
    return basis, margin


@dataclass
class _Estimate:
    lam: complex          # estimated damped eigenvalue
    kind: str             # "perturbation" | "structure"
    krein: int | None
    defective: bool


def _analyse_undamped(Km, Gm, Dm, zero_basis, zero_others, zero_evals, has_damping):
    """Structure of the undamped problem and first-order estimates for the damped one."""
    n = Km.shape[0]
    Z = np.zeros((n, n))
    A0 = np.block([[Z, np.eye(n)], [-Km, -Gm]])
    w0, _, res0 = eigenvalue_resolution(A0)
    nK, nG, nD = (np.linalg.norm(x, 2) for x in (Km, Gm, Dm))
    estimates: list[_Estimate] = []
    pervasive = has_damping
    margins: list[float] = []
    krein_modes: list[tuple[float, int]] = []
    undamped_stable = True
    zero_present = False

    for idx in _clusters(w0, res0):
        lam = w0[idx]
        c = complex(np.mean(lam))
        on_axis = bool(np.all(np.abs(lam.real) <= res0[idx]))
        straddles_zero = bool(np.any(np.abs(lam) <= res0[idx])) and zero_basis.shape[1] > 0
        if not on_axis:
            undamped_stable = False
        if straddles_zero:
            zero_present = True
            m0 = len(idx)
            V0 = zero_basis
            g0 = V0.shape[1]
            sK = max(nK, 1e-300)
            if has_damping:
                noiseD = _noise(Dm, zero_others, np.abs(zero_evals), sK)
                _, marg = _restricted_null(Dm, V0, noiseD)
                margins.append(marg)
                if marg <= 10.0:
                    pervasive = False
            # semisimplicity of the zero eigenvalue: no c with Gv c = 0 and Dv c = 0
            blocks = []
            for X, nx in ((Gm, nG), (Dm, nD)):
                if nx > 0:
                    noiseX = _noise(X, zero_others, np.abs(zero_evals), sK)
                    blocks.append((V0.T @ X @ V0) / max(noiseX, 1e-300))
            if blocks:
                smin = np.linalg.svd(np.vstack(blocks), compute_uv=False)[-1] if g0 else np.inf
                semisimple_damped = smin > 10.0
            else:
                semisimple_damped = False
            if nG > 0:
                noiseG = _noise(Gm, zero_others, np.abs(zero_evals), sK)
                Gv = V0.T @ Gm @ V0
                sg = np.linalg.svd(Gv, compute_uv=False)[-1] if g0 else np.inf
                semisimple_undamped = sg > 10.0 * noiseG and m0 <= g0
            else:
                semisimple_undamped = m0 <= g0 and g0 == 0
            if not semisimple_undamped:
                undamped_stable = False
            for _ in range(g0):
                estimates.append(_Estimate(0j, "structure", None, not semisimple_damped))
            extra = m0 - g0
            if extra > 0 and not semisimple_damped:
                # a Jordan chain at zero that damping does not break: drift
                for _ in range(extra):
                    estimates.append(_Estimate(0j, "structure", None, True))
            elif extra > 0:
                S = V0.T @ (Gm + Dm) @ V0
                ev = -np.linalg.eigvals(S) if g0 else np.zeros(0, dtype=complex)
                ev = ev[np.argsort(np.abs(ev))][:extra]
                for e in ev:
                    if abs(e) == 0:
                        estimates.append(_Estimate(0j, "structure", None, True))
                    else:
                        estimates.append(_Estimate(complex(e), "perturbation", None, False))
                for _ in range(extra - len(ev)):
                    estimates.append(_Estimate(0j, "structure", None, True))
            continue
        if c.imag < 0 and on_axis:
            continue  # mirror image of a cluster with Im > 0
        m = len(idx)
        spread = float(np.max(np.abs(lam - c)) + np.max(res0[idx]))
        scaleQ = nK + abs(c) ** 2 + abs(c) * nG
        if on_axis:
            w = c.imag
            Q = Km - w * w * np.eye(n) + 1j * w * Gm
            Q = 0.5 * (Q + Q.conj().T)
            dQ = 2 * w + nG
        else:
            Q = c * c * np.eye(n) + c * Gm + Km
            dQ = 2 * abs(c) + nG
        tolQ = 10.0 * spread * dQ + ZERO_RTOL * n * _EPS * scaleQ
        V, others, s_oth, g = _null_split(Q, m, tolQ)
        if g < m:
            V = V[:, m - g:]
        Wnull = np.zeros((V.shape[1], 0), dtype=complex)
        if has_damping:
            noiseD = _noise(Dm, others, s_oth, scaleQ)
            Wnull, marg = _restricted_null(Dm, V, noiseD)
            margins.append(marg)
            if marg <= 10.0:
                pervasive = False
        if not on_axis:
            continue
        # on the imaginary axis, w > 0
        H = V.conj().T @ (2 * w * V - 1j * (Gm @ V))
        H = 0.5 * (H + H.conj().T)
        hev, _hvec = np.linalg.eigh(H)
        tolH = 10.0 * (ZERO_RTOL * n * _EPS * dQ + spread * 2.0)
        semisimple = g == m and bool(np.all(np.abs(hev) > tolH))
        if not semisimple:
            undamped_stable = False
            for _ in range(m):
                estimates.append(_Estimate(complex(0.0, w), "structure", None, True))
            continue
        for sgn in np.sign(hev):
            krein_modes.append((w, int(sgn)))
        if not has_damping:
            for sgn in np.sign(hev):
                estimates.append(_Estimate(complex(0.0, w), "structure", int(sgn), False))
            continue
        Dv = V.conj().T @ Dm @ V
        Dv = 0.5 * (Dv + Dv.conj().T)
        k0 = Wnull.shape[1]
        if k0:
            # modes on which D vanishes stay on the axis; semisimple iff H restricted is regular
            Hw = Wnull.conj().T @ H @ Wnull
            hw = np.linalg.eigvalsh(0.5 * (Hw + Hw.conj().T))
            defect = not bool(np.all(np.abs(hw) > tolH))
            for sgn in np.sign(hw):
                estimates.append(_Estimate(complex(0.0, w), "structure", int(sgn) or None,
                                           defect))
        if m - k0 > 0:
            mu, C = sla.eig(Dv, H)
            order = np.argsort(np.abs(mu))
            for j in order[k0:]:
                cj = C[:, j]
                sig = int(np.sign(np.real(cj.conj() @ H @ cj)))
                estimates.append(_Estimate(complex(-w * float(np.real(mu[j])), w),
                                           "perturbation", sig, False))

    signs = [s for _, s in krein_modes]
    strongly = None
    if undamped_stable:
        strongly = not zero_present
        for idx in _clusters(np.array([w for w, _ in krein_modes], dtype=complex),
                             np.array([max(res0.max(), 0.0)] * len(krein_modes))):
            if len({signs[i] for i in idx}) > 1:
                strongly = False
    margin = None
    pos = [w for w, s in krein_modes if s > 0]
    neg = [w for w, s in krein_modes if s < 0]
    if pos and neg:
        margin = min(abs(a - b) / max(a, b) for a in pos for b in neg)
    return dict(estimates=estimates, pervasive=pervasive,
                margin=min(margins) if margins else 0.0, strongly=strongly,
                krein_margin=margin, undamped_stable=undamped_stable)


def _reason(theorem: str, verdict: str, nneg: int, nzero: int, pervasive: bool,
            damping_zero: bool, modes: list) -> str:
    if theorem == "kelvin_tait_chetaev":
        return ("K > 0: stable for every G and D >= 0 (Kelvin–Tait–Chetaev); the damping is "
                + ("pervasive, hence asymptotically stable." if pervasive else
                   "not pervasive, so an undamped mode remains: stable, not decaying."))
    if theorem == "lagrange_dirichlet":
        if verdict == "stable":
            return "G = 0, D = 0, K > 0: stable (Lagrange–Dirichlet)."
        if verdict == "drift":
            return ("G = 0, D = 0, K >= 0 singular: the zero stiffness direction gives a double "
                    "zero eigenvalue with one eigenvector (Jordan block): steady drift.")
        return f"G = 0, D = 0, K has {nneg} negative eigenvalue(s): unstable."
    if theorem == "chetaev_no_gyric":
        return (f"G = 0 and K has {nneg} negative eigenvalue(s): a real root s > 0 exists "
                "for any damping D >= 0: unstable.")
    if theorem == "thomson_tait_chetaev_odd_index":
        return (f"K has {nneg} (odd) negative eigenvalue(s): unstable for every G and D "
                "(Thomson–Tait–Chetaev).")
    if theorem == "thomson_tait_chetaev_pervasive":
        return (f"K has {nneg} (even) negative eigenvalues and the damping is pervasive: "
                f"gyroscopic stabilization is destroyed, {nneg} roots have Re > 0.")
    drift = [m.label for m in modes if m.defective]
    tail = {
        "asymptotically_stable": "every eigenvalue has Re < 0.",
        "stable": "no eigenvalue has Re > 0 and those on the imaginary axis are semisimple.",
        "drift": "an eigenvalue on the imaginary axis is defective (Jordan block: polynomial "
                 f"drift) in {', '.join(dict.fromkeys(drift)) or 'a mode'}.",
        "unstable": "an eigenvalue has Re > 0.",
    }[verdict]
    if theorem == "gyroscopic_stabilization":
        return (f"K has {nneg} (even) negative eigenvalues and D = 0: gyroscopic "
                f"stabilization is possible; from the eigenvalues: {tail}")
    why = []
    if nzero:
        why.append(f"K is singular ({nzero} zero eigenvalue(s))")
    if not pervasive and not damping_zero:
        why.append("the damping is not pervasive")
    if not why:
        why.append("no theorem applies")
    return f"The theorems do not decide ({'; '.join(why)}); from the eigenvalues: {tail}"


def assess(model, *, rtol: float = ZERO_RTOL) -> StabilityReport:
    """Stability verdict, reasons and modes of a gyric system.

    Parameters
    ----------
    model : GyricSystem or object with ``.to_gyric()``
        If it also has ``orbit_rate`` (w_c, rad/s) and ``system_inertia`` (3x3), the report
        adds frequencies in units of w_c and the rigid-body parameters k1, k3.
    rtol : float, optional
        Safety factor of the inertia zero tolerance (see the module notes).

    Returns
    -------
    StabilityReport

    Warns
    -----
    StabilityWarning
        When the theorem's verdict and the eigenvalues' disagree (``consistent = False``); the
        report then keeps the theorem's verdict and shows both.

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.theory.gyric import GyricSystem
    >>> r = assess(GyricSystem(np.eye(1), np.zeros((1, 1)), [[2e-12]], [[1e8]]))
    >>> r.verdict, r.theorem, r.modes[0].growth_source
    ('asymptotically_stable', 'kelvin_tait_chetaev', 'perturbation')
    >>> round(r.modes[0].growth_rate, 20), round(r.modes[0].frequency, 6)
    (-1e-12, 10000.0)
    """
    sysg = model if isinstance(model, GyricSystem) else model.to_gyric()
    if not isinstance(sysg, GyricSystem):
        raise TypeError(f"model.to_gyric() returned {type(sysg).__name__}, not GyricSystem")
    orbit_rate = getattr(model, "orbit_rate", None)
    orbit_rate = float(orbit_rate) if orbit_rate is not None else None
    sys_inertia = getattr(model, "system_inertia", None)
    n = sysg.n
    M, G, D, K = sysg.mass, sysg.gyric, sysg.damping, sysg.stiffness

    L = np.linalg.cholesky(M)
    Li = np.linalg.inv(L)

    def norm_(X):
        return Li @ X @ Li.T

    Km = norm_(K)
    Km = 0.5 * (Km + Km.T)
    Gm = norm_(G)
    Gm = 0.5 * (Gm - Gm.T)
    Dm = norm_(D)
    Dm = 0.5 * (Dm + Dm.T)

    kev, kvec = np.linalg.eigh(Km)
    ktol = zero_tolerance(kev, rtol)
    zero_mask = np.abs(kev) <= ktol
    inert = {
        "mass": tuple(int(x) for x in inertia(M, rtol)),
        "stiffness": (int(np.sum(kev > ktol)), int(np.sum(zero_mask)), int(np.sum(kev < -ktol))),
        "damping": tuple(int(x) for x in inertia(Dm, rtol)),
    }
    nneg, nzero = inert["stiffness"][2], inert["stiffness"][1]
    gyric_zero = not np.any(G)
    damping_zero = not np.any(D)

    und = _analyse_undamped(Km, Gm, Dm, kvec[:, zero_mask], kvec[:, ~zero_mask],
                            kev[~zero_mask], not damping_zero)
    pervasive = bool(und["pervasive"])

    # dense eigenvalues of the damped system
    Z = np.zeros((n, n))
    A = np.block([[Z, np.eye(n)], [-Km, -(Gm + Dm)]])
    w, X, res = eigenvalue_resolution(A)
    order = np.lexsort((-w.imag, w.real, np.abs(w.imag)))
    w, X, res = w[order], X[:, order], res[order]

    # match every dense eigenvalue to an estimate (each estimate and its conjugate once)
    ests = []
    for e in und["estimates"]:
        ests.append(e)
        if e.lam.imag > 0:
            ests.append(_Estimate(e.lam.conjugate(), e.kind, e.krein, e.defective))
    N = len(w)
    match = [None] * N
    if ests:
        E = np.array([e.lam for e in ests])
        dist = np.abs(w[:, None] - E[None, :])
        used = set()
        for flat in np.argsort(dist, axis=None):
            j, k = divmod(int(flat), len(ests))
            if match[j] is not None or k in used:
                continue
            allow = max(10.0 * res[j], 2.0 * abs(E[k].real), 1e-6 * abs(w[j]))
            if dist[j, k] <= allow:
                match[j] = k
                used.add(k)

    growth = np.empty(N)
    source, pert, agrees, on_axis, defective, krein = [], [], [], [], [], []
    for j in range(N):
        e = ests[match[j]] if match[j] is not None else None
        resolved = abs(w[j].real) > res[j]
        p = e.lam.real if (e is not None and e.kind == "perturbation") else None
        if resolved:
            growth[j] = w[j].real
            source.append("dense")
            ok = None
            if p is not None:
                ok = bool(abs(w[j].real - p) <= res[j] + 0.1 * abs(p))
            agrees.append(ok)
            on_axis.append(False)
            defective.append(False)
        elif e is not None:
            growth[j] = e.lam.real if e.kind == "perturbation" else 0.0
            source.append(e.kind)
            agrees.append(None)
            on_axis.append(growth[j] == 0.0)
            defective.append(bool(e.defective and growth[j] == 0.0))
        else:
            growth[j] = 0.0
            source.append("unresolved")
            agrees.append(None)
            on_axis.append(True)
            # structure at w_j: geometric vs algebraic multiplicity of the damped cluster
            cl = np.abs(w - w[j]) <= res + res[j]
            lam = complex(w[j].imag * 1j)
            Q = lam * lam * np.eye(n) + lam * (Gm + Dm) + Km
            s = np.linalg.svd(Q, compute_uv=False)
            scaleQ = np.linalg.norm(Km, 2) + abs(lam) ** 2 + abs(lam) * np.linalg.norm(Gm + Dm, 2)
            tol = 10.0 * res[cl].max() * (2 * abs(lam) + np.linalg.norm(Gm + Dm, 2)) \
                + ZERO_RTOL * n * _EPS * scaleQ
            defective.append(bool(np.sum(s <= tol) < np.sum(cl)))
        pert.append(p)
        krein.append(e.krein if e is not None else None)

    final = growth + 1j * w.imag
    if np.any(growth > 0):
        ev_verdict = "unstable"
    elif any(d for d, a in zip(defective, on_axis, strict=True) if a):
        ev_verdict = "drift"
    elif any(on_axis):
        ev_verdict = "stable"
    else:
        ev_verdict = "asymptotically_stable"
    n_unstable = int(np.sum(growth > 0))

    th, tv = theorem_verdict(nneg, nzero, gyric_zero, damping_zero, pervasive)
    theorem, th_verdict = str(th), str(tv)
    if th_verdict:
        consistent = th_verdict == ev_verdict
        if theorem == "thomson_tait_chetaev_pervasive" and n_unstable != nneg:
            consistent = False
        verdict = th_verdict
    else:
        consistent = True
        verdict = ev_verdict

    # modes: one row per conjugate pair (Im > 0) or real eigenvalue
    U = Li.T @ X[:n, :]
    modes = []
    for j in range(N):
        if w[j].imag < 0:
            continue
        lamf = complex(final[j])
        absl = abs(lamf)
        zeta = -lamf.real / absl + 0.0 if absl > 0 else float("nan")
        if math.isnan(zeta) or abs(zeta) >= 1:
            logdec = float("inf") if not math.isnan(zeta) else float("nan")
        else:
            logdec = 2 * math.pi * zeta / math.sqrt(1 - zeta * zeta)
        u = U[:, j]
        Mu = M @ u
        ke = float(np.real(np.vdot(u, Mu)))
        part = np.real(np.conj(u) * Mu) / ke if ke > 0 else np.zeros(n)
        parti = {c: float(p) for c, p in zip(sysg.coordinates, part, strict=True)}
        label = coordinate_label(sysg.coordinates[int(np.argmax(part))])
        modes.append(Mode(
            eigenvalue=lamf, frequency=float(w[j].imag), natural_frequency=absl,
            damping_ratio=zeta, log_decrement=logdec, growth_rate=float(growth[j]),
            growth_rate_dense=float(w[j].real),
            growth_rate_perturbation=None if pert[j] is None else float(pert[j]),
            resolution=float(res[j]), growth_source=source[j],
            perturbation_agrees=agrees[j], on_axis=bool(on_axis[j]),
            defective=bool(defective[j]), krein=krein[j], label=label, participation=parti,
            frequency_wc=float(w[j].imag) / orbit_rate if orbit_rate else None,
            growth_rate_wc=float(growth[j]) / orbit_rate if orbit_rate else None,
        ))
    modes.sort(key=lambda m: (m.frequency, m.growth_rate))

    k1 = k3 = None
    if sys_inertia is not None:
        I1, I2, I3 = np.diag(np.asarray(sys_inertia, dtype=float))
        k1, k3 = float((I2 - I3) / I1), float((I2 - I1) / I3)

    reason = _reason(theorem, verdict, nneg, nzero, pervasive, damping_zero, modes)
    if not consistent:
        msg = (f"theorem {theorem!r} gives {th_verdict!r} but the eigenvalues give "
               f"{ev_verdict!r} ({n_unstable} with Re > 0); check the matrices and the "
               "tolerances")
        reason += " INCONSISTENT: " + msg + "."
        warnings.warn(msg, StabilityWarning, stacklevel=2)

    return StabilityReport(
        verdict=verdict, theorem=theorem, reason=reason, inertia=inert,
        damping_pervasive=pervasive, pervasive_margin=float(und["margin"]),
        max_real=float(np.max(growth)), consistent=bool(consistent),
        eigenvalue_verdict=ev_verdict, theorem_verdict=th_verdict, n_unstable=n_unstable,
        strongly_stable=und["strongly"], krein_margin=und["krein_margin"], modes=modes,
        eigenvalues=w, coordinates=sysg.coordinates, orbit_rate=orbit_rate, k1=k1, k3=k3,
    )
