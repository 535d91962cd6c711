"""The theorem registry: one entry per stability theorem, in order of precedence.

Each :class:`Theorem` of :data:`REGISTRY` carries everything about one theorem of the
Thomson–Tait–Chetaev family (Hughes, *Spacecraft Attitude Dynamics*, Appendix A; Zajac;
Walker 1991):

* ``id`` and ``statement`` (:data:`THEOREMS` maps one to the other);
* ``applies``: its hypothesis on the :class:`Facts` (inertia counts of ``K``, which of ``G``,
  ``D`` vanish, pervasiveness), written with ``&``, ``|`` and ``~`` so that it holds for one
  system (Python or NumPy scalars) and for arrays of them alike;
* ``verdict``: its decision for one system (``""``: the eigenvalues decide);
* ``reason``: the sentence :func:`gyricstab.theory.stability.assess` reports;
* ``batched``: its rule for :func:`gyricstab.theory.classify.classify_batch`, which knows the
  inertia counts but not the pervasiveness of each point, and only what the dense spectrum
  shows clearly (:class:`BatchFacts`): where the theorem and the spectrum together decide,
  as :class:`Outcome` masks.

The first entry whose hypothesis holds decides (:func:`theorem_for`, :func:`theorem_verdict`);
the last, ``eigenvalues``, always applies.  **Adding a theorem** means adding one entry to
:data:`REGISTRY` at its place of precedence: both ``assess`` and ``classify_batch`` iterate
the registry.

**The cross-check** of a theorem's verdict against the eigenvalues' (:func:`theorem_agrees`,
:func:`disagreement`) finds a disagreement only where no uncertain sign of the spectrum
(:func:`gyricstab.theory.spectral.cross_check_bounds`) reconciles the two, and says which
part disagrees: the verdict, or the number of roots with ``Re > 0``.

Examples
--------
>>> [t.id for t in REGISTRY][:3]
['lagrange_dirichlet', 'chetaev_no_gyric', 'kelvin_tait_chetaev']
>>> theorem_for(Facts(n_neg=1, n_zero=0, gyric_zero=False, damping_zero=False,
...                   pervasive=True)).id
'thomson_tait_chetaev_odd_index'
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from gyricstab.theory.spectral import CROSS_CHECK_BAND

__all__ = [
    "REGISTRY",
    "THEOREMS",
    "VERDICTS",
    "BatchFacts",
    "Facts",
    "Outcome",
    "Theorem",
    "disagreement",
    "eigenvalue_reason",
    "theorem_agrees",
    "theorem_by_id",
    "theorem_for",
    "theorem_index",
    "theorem_verdict",
]

VERDICTS = ("asymptotically_stable", "stable", "drift", "unstable")
"""The possible verdicts, from best to worst."""


@dataclass(frozen=True)
class Facts:
    """What the theorems look at, for one system (scalars) or a stack (arrays).

    Attributes
    ----------
    n_neg, n_zero : int or array of int
        Negative and zero eigenvalue counts of ``K``.
    gyric_zero, damping_zero : bool or array of bool
        ``G`` (resp. ``D``) is exactly zero.
    pervasive : bool or array of bool
        The damping is pervasive.

    Examples
    --------
    >>> Facts(n_neg=2, n_zero=0, gyric_zero=False, damping_zero=True, pervasive=False).n_neg
    2
    """

    n_neg: Any
    n_zero: Any
    gyric_zero: Any
    damping_zero: Any
    pervasive: Any


@dataclass(frozen=True)
class BatchFacts(Facts):
    """:class:`Facts` of a stack, and what the dense spectrum of each point shows
    (``pervasive``: where the batch established that the damping is pervasive).

    Attributes
    ----------
    resolved : array of bool
        Every eigenvalue's real part is resolved or replaced by a first-order estimate.
    growing : array of bool
        Some growth rate (after the estimates) is > 0.
    free : array of bool
        One free coordinate: ``K`` has one zero eigenvalue and ``D`` vanishes on it, so the
        double zero eigenvalue is a Jordan block (drift).
    finite : array of bool
        Every eigenvalue is finite.
    missed : array of bool
        The damping surely misses a mode on the imaginary axis (it stays there, growth 0):
        the damping is not pervasive.

    Examples
    --------
    >>> f = BatchFacts(np.array([0]), np.array([0]), np.array([False]), np.array([False]),
    ...                np.array([True]), np.array([True]), np.array([False]),
    ...                np.array([False]), np.array([True]), np.array([False]))
    >>> bool(f.resolved[0])
    True
    """

    resolved: Any = None
    growing: Any = None
    free: Any = None
    finite: Any = None
    missed: Any = None


@dataclass(frozen=True)
class Outcome:
    """Where a theorem's batched rule decides, and what.

    Attributes
    ----------
    mask : array of bool
        The points decided.
    verdict : str
    pervasive : bool or None
        The pervasiveness reported there (None: not known).
    undamped : bool
        Every eigenvalue is exactly on the imaginary axis there (no damping at all): the
        growth rates are set to 0.

    Examples
    --------
    >>> Outcome(np.array([True, False]), "unstable").pervasive is None
    True
    """

    mask: Any
    verdict: str
    pervasive: bool | None = None
    undamped: bool = False


@dataclass(frozen=True)
class Theorem:
    """One entry of :data:`REGISTRY`.

    Attributes
    ----------
    id : str
    statement : str
    applies : callable (Facts) -> bool or array of bool
        The hypothesis (precedence aside: an entry is asked only where no earlier one applies).
    verdict : callable (Facts) -> str
        The decision for one system; ``""`` where the eigenvalues decide.
    reason : callable (Facts, verdict, modes) -> str
        What :func:`gyricstab.theory.stability.assess` says.
    batched : callable (BatchFacts) -> sequence of Outcome
        Where :func:`gyricstab.theory.classify.classify_batch` may decide by this theorem.
        The masks must be disjoint.
    unstable_roots : callable (Facts) -> int, optional
        How many eigenvalues with ``Re > 0`` the theorem predicts; ``assess`` finds the
        theorem and the eigenvalues inconsistent when they show another number.

    Examples
    --------
    >>> ktc = REGISTRY[2]
    >>> ktc.verdict(Facts(0, 0, False, False, pervasive=True))
    'asymptotically_stable'
    """

    id: str
    statement: str
    applies: Callable[[Facts], Any]
    verdict: Callable[[Facts], str]
    reason: Callable[[Facts, str, Sequence], str]
    batched: Callable[[BatchFacts], Sequence[Outcome]]
    unstable_roots: Callable[[Facts], int] | None = None


# --------------------------------------------------------------------------------------
# the eigenvalues' own reasons (used by more than one entry)
# --------------------------------------------------------------------------------------
def eigenvalue_reason(verdict: str, modes: Sequence) -> str:
    """Why the eigenvalues give ``verdict`` (the drifting modes named by their labels).

    Examples
    --------
    >>> eigenvalue_reason("unstable", [])
    'an eigenvalue has Re > 0.'
    """
    drift = [m.label for m in modes if m.defective]
    return {
        "asymptotically_stable": "every eigenvalue has Re < 0.",
        "stable": "no eigenvalue has Re > 0 and those on the imaginary axis are semisimple.",
        "drift": "an eigenvalue on the imaginary axis is defective (Jordan block: polynomial "
                 f"drift) in {', '.join(dict.fromkeys(drift)) or 'a mode'}.",
        "unstable": "an eigenvalue has Re > 0.",
    }[verdict]


def _growing_unstable(f: BatchFacts) -> list[Outcome]:
    """A theorem that says "unstable", or leaves it to the eigenvalues: a resolved growing
    mode decides."""
    return [Outcome(f.resolved & f.growing, "unstable")]


def _energy_bounded(f: BatchFacts) -> list[Outcome]:
    """No damping at all and K > 0: energy ``(q'^T M q' + q^T K q) / 2`` is conserved, so
    every motion stays bounded and every real part is zero."""
    return [Outcome(f.damping_zero & f.finite & (f.n_neg == 0) & (f.n_zero == 0), "stable",
                    pervasive=False, undamped=True)]


# --------------------------------------------------------------------------------------
# the entries
# --------------------------------------------------------------------------------------
def _ld_verdict(f: Facts) -> str:
    return "unstable" if f.n_neg > 0 else "drift" if f.n_zero > 0 else "stable"


def _ld_reason(f: Facts, verdict: str, modes) -> str:
    if verdict == "stable":
        return "G = 0, D = 0, K > 0: stable (Lagrange–Dirichlet)."
    if verdict == "drift":
        return ("G = 0, D = 0, K >= 0 singular: the zero stiffness direction gives a double "
                "zero eigenvalue with one eigenvector (Jordan block): steady drift.")
    return f"G = 0, D = 0, K has {f.n_neg} negative eigenvalue(s): unstable."


def _ld_batched(f: BatchFacts) -> list[Outcome]:
    growing = f.resolved & f.growing & (f.n_neg > 0)
    drift = f.resolved & f.free & (f.n_neg == 0) & ~f.growing
    return [*_energy_bounded(f), Outcome(growing, "unstable"),
            Outcome(drift, "drift", pervasive=False)]


def _ktc_reason(f: Facts, verdict: str, modes) -> str:
    return ("K > 0: stable for every G and D >= 0 (Kelvin–Tait–Chetaev); the damping is "
            + ("pervasive, hence asymptotically stable." if f.pervasive else
               "not pervasive, so an undamped mode remains: stable, not decaying."))


def _ktc_batched(f: BatchFacts) -> list[Outcome]:
    # every mode decays: the damping is pervasive (Kelvin–Tait–Chetaev); a mode the damping
    # misses stays on the axis: not pervasive, stable
    damped = f.resolved & ~f.damping_zero & ~f.growing
    return [Outcome(damped & ~f.missed, "asymptotically_stable", pervasive=True),
            Outcome(damped & f.missed, "stable", pervasive=False), *_energy_bounded(f)]


def _gs_reason(f: Facts, verdict: str, modes) -> str:
    return (f"K has {f.n_neg} (even) negative eigenvalues and D = 0: gyroscopic "
            f"stabilization is possible; from the eigenvalues: {eigenvalue_reason(verdict, modes)}")


def _eigenvalues_reason(f: Facts, verdict: str, modes) -> str:
    why = []
    if f.n_zero:
        why.append(f"K is singular ({f.n_zero} zero eigenvalue(s))")
    if not f.pervasive and not f.damping_zero:
        why.append("the damping is not pervasive")
    if not why:
        why.append("no theorem applies")
    return (f"The theorems do not decide ({'; '.join(why)}); from the eigenvalues: "
            f"{eigenvalue_reason(verdict, modes)}")


def _eigenvalues_batched(f: BatchFacts) -> list[Outcome]:
    # one free coordinate (its Jordan chain exists as D vanishes on it, whatever the rest of
    # K) and the rest decays: drift.  Without damping (and G != 0) and K >= 0 the energy
    # bounds every motion but the free coordinate's: drift too, every real part zero.
    undamped = f.free & (f.n_neg == 0) & f.damping_zero & ~f.gyric_zero & f.finite
    decaying = f.free & f.resolved & ~f.growing & ~undamped & ~f.missed
    growing = f.resolved & f.growing & ~undamped
    # a growing mode decides; the damping is not pervasive where it misses a mode
    return [Outcome(undamped, "drift", pervasive=False, undamped=True),
            Outcome(decaying, "drift", pervasive=False),
            Outcome(growing & ~f.missed, "unstable"),
            Outcome(growing & f.missed, "unstable", pervasive=False)]


def _pervasive_unstable(f: BatchFacts) -> list[Outcome]:
    """Even index and pervasive damping: a resolved growing mode decides, where the batch
    found the damping pervasive."""
    return [Outcome(f.resolved & f.growing & f.pervasive, "unstable", pervasive=True)]


REGISTRY: tuple[Theorem, ...] = (
    Theorem(
        "lagrange_dirichlet",
        "G = 0 and D = 0 (Lagrange–Dirichlet): stable iff K > 0; a singular K >= 0 drifts "
        "(Jordan block at zero), a negative eigenvalue diverges",
        applies=lambda f: f.gyric_zero & f.damping_zero,
        verdict=_ld_verdict,
        reason=_ld_reason,
        batched=_ld_batched,
    ),
    Theorem(
        "chetaev_no_gyric",
        "G = 0 and K has a negative eigenvalue: det(s^2 M + s D + K) changes sign on the "
        "positive real axis, so a real root s > 0 exists for any D >= 0",
        applies=lambda f: f.gyric_zero & (f.n_neg > 0),
        verdict=lambda f: "unstable",
        reason=lambda f, verdict, modes: (
            f"G = 0 and K has {f.n_neg} negative eigenvalue(s): a real root s > 0 exists "
            "for any damping D >= 0: unstable."),
        batched=_growing_unstable,
    ),
    Theorem(
        "kelvin_tait_chetaev",
        "K > 0 (Kelvin–Tait–Chetaev): stable for every G and D >= 0, asymptotically stable "
        "when the damping is pervasive",
        applies=lambda f: (f.n_zero == 0) & (f.n_neg == 0),
        verdict=lambda f: "asymptotically_stable" if f.pervasive else "stable",
        reason=_ktc_reason,
        batched=_ktc_batched,
    ),
    Theorem(
        "thomson_tait_chetaev_odd_index",
        "K has an odd number of negative eigenvalues (Thomson–Tait–Chetaev): unstable for "
        "every G and D",
        applies=lambda f: (f.n_zero == 0) & (f.n_neg % 2 == 1),
        verdict=lambda f: "unstable",
        reason=lambda f, verdict, modes: (
            f"K has {f.n_neg} (odd) negative eigenvalue(s): unstable for every G and D "
            "(Thomson–Tait–Chetaev)."),
        batched=_growing_unstable,
    ),
    Theorem(
        "gyroscopic_stabilization",
        "K has an even, non-zero number of negative eigenvalues and D = 0: gyroscopic "
        "stabilization is possible; the eigenvalues decide (all on the imaginary axis and "
        "semisimple)",
        applies=lambda f: (f.n_zero == 0) & f.damping_zero,
        verdict=lambda f: "",
        reason=_gs_reason,
        batched=_growing_unstable,
    ),
    Theorem(
        "thomson_tait_chetaev_pervasive",
        "K has an even, non-zero number of negative eigenvalues and the damping is "
        "pervasive: gyroscopic stabilization is destroyed, exactly that many roots have "
        "Re > 0",
        applies=lambda f: (f.n_zero == 0) & f.pervasive,
        verdict=lambda f: "unstable",
        reason=lambda f, verdict, modes: (
            f"K has {f.n_neg} (even) negative eigenvalues and the damping is pervasive: "
            f"gyroscopic stabilization is destroyed, {f.n_neg} roots have Re > 0."),
        batched=_pervasive_unstable,
        unstable_roots=lambda f: f.n_neg,
    ),
    Theorem(
        "eigenvalues",
        "the theorems do not decide (singular K, or damping that is not pervasive): the "
        "eigenvalues and their structure decide",
        applies=lambda f: True,
        verdict=lambda f: "",
        reason=_eigenvalues_reason,
        batched=_eigenvalues_batched,
    ),
)
"""The theorems in order of precedence: the first whose hypothesis holds decides."""

THEOREMS = {t.id: t.statement for t in REGISTRY}
"""Identifier -> statement of each decision rule :func:`gyricstab.assess` may cite."""

_BY_ID = {t.id: t for t in REGISTRY}


def theorem_for(facts: Facts) -> Theorem:
    """The registry entry that decides one system (the first that applies).

    Examples
    --------
    >>> theorem_for(Facts(n_neg=0, n_zero=1, gyric_zero=False, damping_zero=False,
    ...                   pervasive=True)).id
    'eigenvalues'
    """
    for t in REGISTRY:
        if t.applies(facts):
            return t
    raise AssertionError("the last entry of REGISTRY applies to every system")  # pragma: no cover


def theorem_index(facts: Facts) -> np.ndarray:
    """Index in :data:`REGISTRY` of the deciding entry, for arrays of facts (broadcast).

    Examples
    --------
    >>> theorem_index(Facts(np.array([0, 1]), 0, False, False, True)).tolist()
    [2, 3]
    """
    shape = np.broadcast(*(np.asarray(getattr(facts, k)) for k in
                           ("n_neg", "n_zero", "gyric_zero", "damping_zero", "pervasive"))).shape
    index = np.full(shape, len(REGISTRY) - 1)
    left = np.ones(shape, dtype=bool)
    for i, t in enumerate(REGISTRY[:-1]):
        hit = left & np.asarray(t.applies(facts), dtype=bool)
        index[hit] = i
        left &= ~hit
    return index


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
    theorem = np.empty(n_neg.shape, dtype=object)
    verdict = np.empty(n_neg.shape, dtype=object)
    for i in np.ndindex(n_neg.shape):
        f = Facts(int(n_neg[i]), int(n_zero[i]), bool(gz[i]), bool(dz[i]), bool(perv[i]))
        t = theorem_for(f)
        theorem[i], verdict[i] = t.id, t.verdict(f)
    return theorem.astype(str), verdict.astype(str)


def theorem_by_id(identifier: str) -> Theorem:
    """The registry entry of a theorem identifier.

    Examples
    --------
    >>> theorem_by_id("kelvin_tait_chetaev").statement[:5]
    'K > 0'
    """
    return _BY_ID[identifier]


def theorem_agrees(verdict: str, roots, verdicts, n_sure, n_possible) -> np.ndarray:
    """Whether a theorem's verdict (and root count) is reconciled by the spectrum, for stacks.

    ``verdicts`` are the eigenvalue verdicts the uncertain signs allow
    (:attr:`gyricstab.theory.spectral.CrossCheck.verdicts`); ``roots`` the number of
    eigenvalues with ``Re > 0`` the theorem predicts (None: it predicts no number), which must
    lie in ``[n_sure, n_possible]``.  Only a disagreement no uncertain sign removes is one.

    Examples
    --------
    >>> v = (np.array(["unstable"]), np.array(["unstable"]), np.array(["unstable"]))
    >>> theorem_agrees("unstable", 2, v, np.array([2]), np.array([3])).tolist()
    [True]
    >>> theorem_agrees("unstable", 2, v, np.array([3]), np.array([3])).tolist()
    [False]
    """
    ok = np.zeros(np.shape(n_sure), dtype=bool)
    for allowed in verdicts:
        ok |= np.asarray(allowed) == verdict
    if roots is not None:
        ok &= (np.asarray(n_sure) <= roots) & (roots <= np.asarray(n_possible))
    return ok


def disagreement(theorem: str, verdict: str, roots, eigenvalue_verdict: str, n_sure: int,
                 n_possible: int, verdict_allowed: bool = False) -> str:
    """What :func:`gyricstab.theory.stability.assess` says when the theorem and the
    eigenvalues disagree beyond resolution (:func:`theorem_agrees` False).

    ``verdict_allowed``: some choice of the uncertain signs gives the theorem's verdict (so
    the root count is what disagrees).

    Examples
    --------
    >>> disagreement("thomson_tait_chetaev_pervasive", "unstable", 2, "unstable", 3, 3)[:78]
    "theorem 'thomson_tait_chetaev_pervasive' predicts exactly 2 eigenvalue(s) with"
    >>> disagreement("kelvin_tait_chetaev", "stable", None, "unstable", 1, 1)[:80]
    "theorem 'kelvin_tait_chetaev' gives 'stable' but the eigenvalues give 'unstable'"
    """
    band = f"{CROSS_CHECK_BAND:g} times their resolution"
    if eigenvalue_verdict != verdict and not verdict_allowed:
        return (f"theorem {theorem!r} gives {verdict!r} but the eigenvalues give "
                f"{eigenvalue_verdict!r} ({n_sure} eigenvalue(s) with Re > 0 beyond {band}, "
                f"at most {n_possible})")
    return (f"theorem {theorem!r} predicts exactly {roots} eigenvalue(s) with Re > 0 but the "
            f"eigenvalues show {n_sure} beyond {band} (at most {n_possible} within it)")
