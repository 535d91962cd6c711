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

from dataclasses import dataclass, field

import numpy as np

from gyricstab.theory.spectral import (
    NOISE_MARGIN,
    ZERO_RTOL,
    axis_pencil,
    cluster_growth,
    clusters,
    eigenvalue_resolution,
    krein_matrix,
    normalized_state_matrix,
    null_split,
    quadratic_pencil,
    restricted_null,
    rounding_noise,
)

__all__ = ["Estimate", "UndampedAnalysis", "analyse_undamped"]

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
class _Scan:
    """The problem and what the scan of its clusters has found so far."""

    Km: np.ndarray
    Gm: np.ndarray
    Dm: np.ndarray
    zero_basis: np.ndarray
    zero_others: np.ndarray
    zero_evals: np.ndarray
    has_damping: bool
    norms: tuple[float, float, float]  # ||Km||_2, ||Gm||_2, ||Dm||_2
    estimates: list = field(default_factory=list)
    margins: list = field(default_factory=list)
    krein_modes: list = field(default_factory=list)  # (w, sign)
    pervasive: bool = True
    undamped_stable: bool = True
    zero_present: bool = False

    def damping_margin(self, V, others, svals, scale) -> np.ndarray:
        """Check the damping on ``span V``: note the margin; returns the null coefficients."""
        noise = float(rounding_noise(self.Dm, others, svals, scale))
        Wnull, marg = restricted_null(self.Dm, V, noise)
        self.margins.append(marg)
        if marg <= NOISE_MARGIN:
            self.pervasive = False
        return Wnull


def analyse_undamped(Km, Gm, Dm, zero_basis, zero_others, zero_evals,
                     has_damping: bool) -> UndampedAnalysis:
    """Structure of the undamped problem and first-order estimates for the damped one.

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
    norms = tuple(np.linalg.norm(x, 2) for x in (Km, Gm, Dm))
    scan = _Scan(Km, Gm, Dm, zero_basis, zero_others, zero_evals, has_damping, norms,
                 pervasive=has_damping)
    w0, _, res0 = eigenvalue_resolution(normalized_state_matrix(Km, Gm))
    for idx in clusters(w0, res0):
        lam = w0[idx]
        on_axis = bool(np.all(np.abs(lam.real) <= res0[idx]))
        if not on_axis:
            scan.undamped_stable = False
        if bool(np.any(np.abs(lam) <= res0[idx])) and zero_basis.shape[1] > 0:
            scan.zero_present = True
            _zero_cluster(scan, len(idx))
        elif not (complex(np.mean(lam)).imag < 0 and on_axis):  # not a mirror image
            _cluster(scan, lam, res0[idx], on_axis)
    return UndampedAnalysis(
        estimates=scan.estimates, pervasive=scan.pervasive,
        margin=min(scan.margins) if scan.margins else 0.0,
        strongly=_strongly_stable(scan, res0), krein_margin=_krein_margin(scan.krein_modes),
        undamped_stable=scan.undamped_stable)


def _zero_cluster(scan: _Scan, m0: int) -> None:
    """The cluster at zero (singular ``K``): its null space, semisimplicity, estimates."""
    Gm, Dm = scan.Gm, scan.Dm
    nK, nG, nD = scan.norms
    V0 = scan.zero_basis
    g0 = V0.shape[1]
    sK = max(nK, 1e-300)
    svals = np.abs(scan.zero_evals)
    if scan.has_damping:
        scan.damping_margin(V0, scan.zero_others, svals, sK)
    # semisimplicity of the zero eigenvalue: no c with Gv c = 0 and Dv c = 0
    blocks = []
    for X, nx in ((Gm, nG), (Dm, nD)):
        if nx > 0:
            noiseX = float(rounding_noise(X, scan.zero_others, svals, sK))
            blocks.append((V0.T @ X @ V0) / max(noiseX, 1e-300))
    if blocks:
        smin = np.linalg.svd(np.vstack(blocks), compute_uv=False)[-1] if g0 else np.inf
        semisimple_damped = smin > NOISE_MARGIN
    else:
        semisimple_damped = False
    if nG > 0:
        noiseG = float(rounding_noise(Gm, scan.zero_others, svals, sK))
        sg = np.linalg.svd(V0.T @ Gm @ V0, compute_uv=False)[-1] if g0 else np.inf
        semisimple_undamped = sg > NOISE_MARGIN * noiseG and m0 <= g0
    else:
        semisimple_undamped = m0 <= g0 and g0 == 0
    if not semisimple_undamped:
        scan.undamped_stable = False
    for _ in range(g0):
        scan.estimates.append(Estimate(0j, "structure", None, not semisimple_damped))
    extra = m0 - g0
    if extra <= 0:
        return
    if not semisimple_damped:
        # a Jordan chain at zero that damping does not break: drift
        scan.estimates.extend(Estimate(0j, "structure", None, True) for _ in range(extra))
        return
    S = V0.T @ (Gm + Dm) @ V0
    ev = -np.linalg.eigvals(S) if g0 else np.zeros(0, dtype=complex)
    ev = ev[np.argsort(np.abs(ev))][:extra]
    for e in ev:
        if abs(e) == 0:
            scan.estimates.append(Estimate(0j, "structure", None, True))
        else:
            scan.estimates.append(Estimate(complex(e), "perturbation", None, False))
    scan.estimates.extend(Estimate(0j, "structure", None, True)
                          for _ in range(extra - len(ev)))


def _cluster(scan: _Scan, lam: np.ndarray, res: np.ndarray, on_axis: bool) -> None:
    """A cluster away from zero: its eigenspace, the damping on it, and (on the axis) its
    Krein signatures and first-order estimates."""
    Km, Gm = scan.Km, scan.Gm
    nK, nG, _ = scan.norms
    n = Km.shape[0]
    m = len(lam)
    c = complex(np.mean(lam))
    spread = float(np.max(np.abs(lam - c)) + np.max(res))
    scaleQ = nK + abs(c) ** 2 + abs(c) * nG
    if on_axis:
        w = c.imag
        Q = axis_pencil(Km, Gm, w)
        Q = 0.5 * (Q + Q.conj().T)
        dQ = 2 * w + nG
    else:
        Q = quadratic_pencil(Km, Gm, c)
        dQ = 2 * abs(c) + nG
    tolQ = 10.0 * spread * dQ + ZERO_RTOL * n * _EPS * scaleQ
    split = null_split(Q, m)
    V = split.basis
    g = int(np.sum(split.basis_sv <= tolQ))
    if g < m:
        V = V[:, m - g:]
    Wnull = np.zeros((V.shape[1], 0), dtype=complex)
    if scan.has_damping:
        Wnull = scan.damping_margin(V, split.others, split.others_sv, scaleQ)
    if on_axis:
        _axis_modes(scan, V, Wnull, w, m, g, spread, dQ)


def _axis_modes(scan: _Scan, V, Wnull, w: float, m: int, g: int, spread: float,
                dQ: float) -> None:
    """An on-axis cluster at ``i w``: semisimple?  Krein signs; where the damping moves it."""
    n = scan.Km.shape[0]
    H = krein_matrix(V, scan.Gm, w)
    hev = np.linalg.eigh(H)[0]
    tolH = 10.0 * (ZERO_RTOL * n * _EPS * dQ + spread * 2.0)
    if not (g == m and bool(np.all(np.abs(hev) > tolH))):  # not semisimple
        scan.undamped_stable = False
        scan.estimates.extend(Estimate(complex(0.0, w), "structure", None, True)
                              for _ in range(m))
        return
    scan.krein_modes.extend((w, int(sgn)) for sgn in np.sign(hev))
    if not scan.has_damping:
        scan.estimates.extend(Estimate(complex(0.0, w), "structure", int(sgn), False)
                              for sgn in np.sign(hev))
        return
    k0 = Wnull.shape[1]
    if k0:
        # modes on which D vanishes stay on the axis; semisimple iff H restricted is regular
        Hw = Wnull.conj().T @ H @ Wnull
        hw = np.linalg.eigvalsh(0.5 * (Hw + Hw.conj().T))
        defect = not bool(np.all(np.abs(hw) > tolH))
        scan.estimates.extend(Estimate(complex(0.0, w), "structure", int(sgn) or None, defect)
                              for sgn in np.sign(hw))
    if m - k0 > 0:
        growth, signs = cluster_growth(V, scan.Dm, H, w)
        scan.estimates.extend(Estimate(complex(gr, w), "perturbation", sig, False)
                              for gr, sig in zip(growth[k0:], signs[k0:], strict=True))


def _strongly_stable(scan: _Scan, res0: np.ndarray) -> bool | None:
    """No zero eigenvalue, and no repeated frequency with modes of both Krein signatures."""
    if not scan.undamped_stable:
        return None
    strongly = not scan.zero_present
    signs = [s for _, s in scan.krein_modes]
    for idx in clusters(np.array([w for w, _ in scan.krein_modes], dtype=complex),
                        np.array([max(res0.max(), 0.0)] * len(scan.krein_modes))):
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
