"""One crossing: bracketed by a scan, refined by a root-finder on a continuous indicator.

One job: between two values whose verdicts differ, find every crossing (:class:`Search`):
Brent's method (:func:`scipy.optimize.brentq`) on each candidate indicator of
:mod:`~gyricstab.analysis.indicators`, the root accepted when the verdicts at the ends of its
final bracket differ and the indicator is continuous there, the bracket split where a root is
no crossing, halved where no indicator refines it, and reported *bracketed* (with its
bracket) where it still cannot be refined.  :class:`Crossing` is the result.

Examples
--------
>>> import numpy as np
>>> import gyricstab as gs
>>> from gyricstab.analysis.indicators import Evaluator
>>> J = np.array([[0.0, 1.0], [-1.0, 0.0]])
>>> ev = Evaluator(lambda g: gs.GyricSystem(np.eye(2), g * J, np.zeros((2, 2)),
...                                         np.diag([-1.0, -4.0])))
>>> (c,) = Search(ev, 1e-12, 1e-15).locate(2.0, 4.0)
>>> round(c.value, 12), c.mechanism, c.refined
(3.0, 'krein_collision', True)
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from .indicators import (
    NO_EQUILIBRIUM,
    Evaluator,
    Indicator,
    Unrefinable,
    candidates,
    degenerate,
    mechanism_between,
)

__all__ = ["CONTINUITY", "Crossing", "Root", "Search", "scan_brackets", "scan_grid"]

CONTINUITY = 1e-2  # |f| at the final bracket, relative to its ends, for a continuous f
_MAX_SPLITS = 4  # bracket halvings before a crossing is reported bracketed
_MAX_DEPTH = 16  # nested searches of one scan bracket


@dataclass(frozen=True)
class Crossing:
    """One critical value of a parameter: where the verdict changes.

    Attributes
    ----------
    value : float
        The critical value (for a bracketed crossing, the middle of its bracket).
    bracket : (float, float)
        ``lo < hi`` around it: the last values evaluated on either side (for a refined
        crossing ``hi - lo <= rtol |value|``, up to the absolute floor).
    refined : bool
        True when found by the root-finder on a continuous indicator; False: bracketed only.
    mechanism : str or None
        One of :data:`MECHANISMS` (None when a bracketed crossing cannot be told).
    verdict_below, verdict_above : str
        The verdicts at ``lo`` and ``hi`` (:data:`NO_EQUILIBRIUM` where there is none).
    mode : str
        The mode involved: its label (the dominant coordinate of the tracked stiffness
        eigenvector, or of the growing mode), or ``tether <name>`` for a slack tether.
    frequency : float
        Frequency of the mode at the crossing [rad/s] (0 for a divergence or a slack tether).
    indicator : str
        ``stiffness_eigenvalue``, ``max_real``, ``discriminant``, ``min_tension`` or ``""``.
    evaluations : int
        Evaluations spent on this crossing (after the scan).
    note : str
        Why a crossing is only bracketed.

    Examples
    --------
    >>> c = Crossing(90.16, (90.15, 90.17), False, "divergence", "unstable",
    ...              "asymptotically_stable", "roll", 0.0, "", 3, "indicator not continuous")
    >>> c.status, round(c.relative_width, 6)
    ('bracketed', 0.000222)
    """

    value: float
    bracket: tuple[float, float]
    refined: bool
    mechanism: str | None
    verdict_below: str
    verdict_above: str
    mode: str
    frequency: float
    indicator: str
    evaluations: int
    note: str = ""

    @property
    def status(self) -> str:
        """``"refined"`` or ``"bracketed"``."""
        return "refined" if self.refined else "bracketed"

    @property
    def relative_width(self) -> float:
        """``(hi - lo) / |value|`` (inf for a crossing at 0)."""
        lo, hi = self.bracket
        return (hi - lo) / abs(self.value) if self.value else float("inf")

    @property
    def destabilizing(self) -> bool:
        """Whether the verdict above is ``unstable`` (or no equilibrium) and below is not."""
        bad = ("unstable", NO_EQUILIBRIUM)
        return self.verdict_above in bad and self.verdict_below not in bad

    def to_dict(self) -> dict:
        """JSON-safe dict."""
        return {"value": self.value, "lo": self.bracket[0], "hi": self.bracket[1],
                "status": self.status, "mechanism": self.mechanism,
                "verdict_below": self.verdict_below, "verdict_above": self.verdict_above,
                "mode": self.mode, "frequency": self.frequency, "indicator": self.indicator,
                "evaluations": self.evaluations, "note": self.note}


@dataclass
class Root:
    value: float
    lo: float
    hi: float
    f_lo: float
    f_hi: float
    seen: dict = field(default_factory=dict)
    continuous: bool = True

    def slope(self) -> float:
        """``df/dp`` at the root: the secant to the farthest point seen within 1e-3 relative
        (less rounding than the final bracket's, little truncation), else the bracket's."""
        span = 1e-3 * max(abs(self.value), self.hi - self.lo)
        far = [x for x in self.seen if x not in (self.lo, self.hi)
               and 10.0 * (self.hi - self.lo) < abs(x - self.value) <= span]
        if far:
            x = max(far, key=lambda x: abs(x - self.value))
            near = self.lo if abs(x - self.lo) > abs(x - self.hi) else self.hi
            return (self.seen[x] - self.seen[near]) / (x - near)
        if self.hi > self.lo:
            return (self.f_hi - self.f_lo) / (self.hi - self.lo)
        return float("nan")


class _Jump(Exception):
    """The indicator changes sign by a jump: the bracket shrinks, its values do not."""


def _tightest(seen: dict, sa: float) -> tuple[float, float] | None:
    """The closest pair of values seen with the indicator's two signs, in order."""
    xs = sorted(seen)
    best = None
    for p, q in itertools.pairwise(xs):
        if (math.copysign(1.0, seen[p]) == sa) != (math.copysign(1.0, seen[q]) == sa):
            if best is None or q - p < best[1] - best[0]:
                best = (p, q)
    return best


def _solve(ev: Evaluator, ind: Indicator, a: float, b: float, rtol: float,
           atol: float) -> Root | None:
    """Brent's method on ``ind`` over ``[a, b]``; None without a sign change.

    A sign change by a jump (the bracket down to 1e-3 of its width and the indicator still
    at a tenth of its end values) stops the search early: the result then has
    ``continuous = False`` and the bracket reached."""
    from scipy.optimize import brentq

    seen: dict[float, float] = {}
    state = {}

    def f(x):
        v = ind(ev(x))
        if not math.isfinite(v):
            raise Unrefinable
        seen[float(x)] = v
        if state and len(seen) >= 6:
            br = _tightest(seen, state["sa"])
            if br is not None and br[1] - br[0] <= 1e-3 * (b - a) and min(
                    abs(seen[br[0]]), abs(seen[br[1]])) > 0.1 * state["scale"]:
                raise _Jump
        return v

    try:
        fa, fb = f(a), f(b)
        if fa * fb > 0:
            return None
        if fa == 0.0 or fb == 0.0:
            x = a if fa == 0.0 else b
            return Root(x, x, x, 0.0, 0.0, seen)
        state.update(sa=math.copysign(1.0, fa), scale=min(abs(fa), abs(fb)))
        x = brentq(f, a, b, xtol=atol, rtol=rtol, maxiter=200)
    except Unrefinable:
        return None
    except _Jump:
        lo, hi = _tightest(seen, state["sa"])
        return Root(0.5 * (lo + hi), lo, hi, seen[lo], seen[hi], seen, continuous=False)
    sa = math.copysign(1.0, fa)
    left = [p for p, v in seen.items() if p <= x and math.copysign(1.0, v) == sa]
    right = [p for p, v in seen.items() if p >= x and math.copysign(1.0, v) != sa]
    if not left or not right:
        return None
    lo, hi = max(left), min(right)
    jump = max(abs(seen[lo]), abs(seen[hi])) > CONTINUITY * max(abs(fa), abs(fb))
    return Root(float(x), lo, hi, seen[lo], seen[hi], seen, continuous=not jump)


class Search:
    """The crossings of one evaluator's family between bracket ends (recursive)."""

    def __init__(self, ev: Evaluator, rtol: float, atol: float):
        self.ev, self.rtol, self.atol = ev, rtol, atol
        self.found: list[tuple[Crossing, Indicator, Root]] = []

    def locate(self, a: float, b: float, depth: int = 0, splits: int = 0) -> list[Crossing]:
        """The crossings between ``a`` and ``b`` (verdicts differing at the two)."""
        ev = self.ev
        va, vb = ev.verdict(a), ev.verdict(b)
        if va == vb:
            return []
        start = ev.evaluations
        if depth > _MAX_DEPTH:
            return self.unrefined(a, b, depth, _MAX_SPLITS, start)
        for ind in candidates(ev, a, b):
            root = _solve(ev, ind, a, b, self.rtol, self.atol)
            if root is None:
                continue
            if not root.continuous:  # a jump: bracketed, at the bracket the search reached
                lo_v, hi_v = ev.verdict(root.lo), ev.verdict(root.hi)
                if lo_v == hi_v:
                    continue
                c = Crossing(root.value, (root.lo, root.hi), False,
                             mechanism_between(ev, root.lo, root.hi), lo_v, hi_v, "", float("nan"),
                             ind.name, ev.evaluations - start,
                             f"the {ind.name.replace('_', ' ')} jumps across the bracket")
                left = self.locate(a, root.lo, depth + 1, splits) if root.lo > a else []
                right = self.locate(root.hi, b, depth + 1, splits) if root.hi < b else []
                return [*left, c, *right]
            lo_x, lo_v = self.settle(root, root.lo, a)
            hi_x, hi_v = self.settle(root, root.hi, b)
            if lo_v == hi_v and root.lo == root.hi:
                continue
            mid = []
            if lo_v != hi_v:
                label, freq = ind.mode(ev(root.hi if hi_v == "unstable" else root.lo), ev)
                c = Crossing(root.value, (root.lo, root.hi), True,
                             mechanism_between(ev, root.lo, root.hi) or ind.mechanism, lo_v, hi_v,
                             label, freq, ind.name, ev.evaluations - start)
                mid = [c]
                self.found.append((c, ind, root))
            # what the root leaves unexplained on either side (a root that is no crossing
            # splits the bracket: the verdict change is on one side of it)
            left = self.locate(a, lo_x, depth + 1, splits) if lo_x > a else []
            right = self.locate(hi_x, b, depth + 1, splits) if hi_x < b else []
            return left + mid + right
        return self.unrefined(a, b, depth, splits, start)

    def settle(self, root: Root, x: float, limit: float) -> tuple[float, str]:
        """The verdict beside a root, outside the band where the eigenvalues do not resolve
        it: a bracket end within ``rtol`` of the root can read ``drift`` (next to a Krein
        collision the colliding pair is closer than its resolution), a singular stiffness, or
        ``stable`` for a damped system (the crossing mode's decay rate below resolution); then
        points 100, 10^4, ... times as far out are tried, up to ``limit``."""
        ev = self.ev
        v = ev.verdict(x)
        if not degenerate(ev, x):
            return x, v
        side = math.copysign(1.0, limit - root.value)
        # first the points the root-finder evaluated on that side, nearest first
        for y in sorted((y for y in root.seen if side * (y - x) > 0
                         and side * (limit - y) >= 0), key=lambda y: abs(y - x)):
            if not degenerate(ev, y):
                return y, ev.verdict(y)
        d = 100.0 * max(abs(x - root.value), self.atol)
        while degenerate(ev, x) and d < abs(limit - root.value):
            x = root.value + side * d
            v = ev.verdict(x)
            d *= 100.0
        return x, v

    def unrefined(self, a: float, b: float, depth: int, splits: int,
                  start: int) -> list[Crossing]:
        """No indicator refines the change: halve the bracket, or report it bracketed."""
        ev = self.ev
        va, vb = ev.verdict(a), ev.verdict(b)
        if splits < _MAX_SPLITS:
            m = _middle(a, b)
            if a < m < b:
                return (self.locate(a, m, depth + 1, splits + 1)
                        + self.locate(m, b, depth + 1, splits + 1))
        mech = mechanism_between(ev, a, b)
        pa = ev(a)
        err = pa.error or ev(b).error
        if mech == "equilibrium_lost":
            note = f"no equilibrium at one end ({type(err).__name__})"
        elif err is not None:
            note = f"no valid model at one end ({type(err).__name__}: {err})"
        else:
            note = "no continuous indicator changes sign across the bracket"
        return [Crossing(_middle(a, b), (a, b), False, mech, va, vb, "", float("nan"), "",
                         ev.evaluations - start, note)]


def scan_brackets(ev: Evaluator, grid, verdicts) -> list[tuple[float, float]]:
    """Consecutive samples whose verdicts differ; a sample that falls on a crossing (its
    verdict degenerate, its two neighbours' different) joins its neighbours' brackets."""
    out = []
    i = 0
    n = len(grid)
    while i < n - 1:
        if (i + 2 < n and verdicts[i] != verdicts[i + 2] and degenerate(ev, grid[i + 1])
                and not degenerate(ev, grid[i]) and not degenerate(ev, grid[i + 2])):
            out.append((float(grid[i]), float(grid[i + 2])))
            i += 2
            continue
        if verdicts[i] != verdicts[i + 1]:
            out.append((float(grid[i]), float(grid[i + 1])))
        i += 1
    return out




def _middle(a: float, b: float) -> float:
    return 0.5 * (a + b)


def scan_grid(lo: float, hi: float, samples: int, spacing: str) -> np.ndarray:
    if spacing == "auto":
        spacing = "log" if lo > 0 and hi / lo >= 10.0 else "linear"
    if spacing == "log":
        if not lo > 0:
            raise ParameterError("spacing", spacing, "'linear' for bounds that are not positive")
        return np.geomspace(lo, hi, samples)
    if spacing != "linear":
        raise ParameterError("spacing", spacing, "'auto', 'linear' or 'log'")
    return np.linspace(lo, hi, samples)
