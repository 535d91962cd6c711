"""Continuation: a boundary curve traced through a second parameter.

One job: at each value of the second parameter, predict each branch's critical value from
its last points (a quadratic through the last three), correct it with the indicator's slope
(Newton, secant steps, a probe beyond the estimate to close the bracket; Brent's method if
that does not converge), and search again by a scan where a branch is lost; the curve is a
DataFrame (:data:`CURVE_COLUMNS`).

Examples
--------
>>> _predict([(0.0, 1.0), (1.0, 2.0), (2.0, 5.0)], 3.0)      # u^2 + 1 through the points
10.0
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

from .crossings import CONTINUITY, Crossing, Root, Search, scan_brackets, scan_grid
from .indicators import Evaluator, Indicator, Unrefinable, mechanism_between

__all__ = ["CURVE_COLUMNS", "trace"]

#: The columns of a traced boundary (:func:`~gyricstab.boundary` with ``along``), after the
#: two parameter columns.
CURVE_COLUMNS = ("branch", "status", "mechanism", "mode", "frequency", "verdict_below",
                 "verdict_above", "lo", "hi", "evaluations")


@dataclass
class _Branch:
    """One traced boundary curve: its indicator (with what it tracks) and its points."""

    id: int
    ind: Indicator
    slope: float
    history: list = field(default_factory=list)  # (along value, critical value)
    slopes: list = field(default_factory=list)  # (along value, df/dp there)

    def add(self, u: float, root: Root, ind: Indicator) -> None:
        """A new point of the curve, the indicator's slope there, and what it tracks."""
        self.history.append((u, root.value))
        self.ind = ind.carried([root.lo, root.hi])
        slope = root.slope()
        if math.isfinite(slope) and slope:
            self.slope = slope
            self.slopes.append((u, slope))

    def predicted_slope(self, u: float) -> float:
        """``df/dp`` at ``u``, extrapolated from the last slopes (same sign as the last)."""
        if len(self.slopes) < 2:
            return self.slope
        s = _predict(self.slopes, u)
        return s if s * self.slope > 0 else self.slope


def _predict(history, u: float) -> float:
    """The curve's value at ``u`` extrapolated from its last (up to three) points."""
    pts = history[-3:]
    if len(pts) == 1:
        return pts[0][1]
    us = [q for q, _ in pts]
    if len(set(us)) < len(us):
        return pts[-1][1]
    total = 0.0
    for i, (ui, pi) in enumerate(pts):  # Lagrange through the last points
        w = 1.0
        for j, (uj, _) in enumerate(pts):
            if j != i:
                w *= (u - uj) / (ui - uj)
        total += w * pi
    return total


def _correct(ev: Evaluator, ind: Indicator, x0: float, slope: float, lo: float, hi: float,
             rtol: float, atol: float, maxit: int = 8) -> Root | None:
    """The root of ``ind`` near the prediction ``x0``: Newton with the predicted slope, secant
    steps, and a probe half a tolerance beyond the estimate to close the bracket; Brent's
    method on the bracket if that does not converge in ``maxit`` steps."""
    seen: dict[float, float] = {}

    def f(x):
        v = ind(ev(x))
        if not math.isfinite(v):
            raise Unrefinable
        seen[x] = v
        return v

    def bracket():
        xs = sorted(seen)
        best = None
        for p, q in itertools.pairwise(xs):
            if seen[p] * seen[q] <= 0 and (best is None or q - p < best[1] - best[0]):
                best = (p, q)
        return best

    def tol(x):
        return atol + rtol * abs(x)

    try:
        x = min(max(float(x0), lo), hi)
        fx = f(x)
        prev = None
        for _ in range(maxit):
            br = bracket()
            if br is not None and br[1] - br[0] <= tol(0.5 * (br[0] + br[1])):
                break
            if prev is not None and seen[prev] != fx:
                r = x - fx * (x - prev) / (fx - seen[prev])
            elif slope and math.isfinite(slope):
                r = x - fx / slope
            else:
                return None
            if br is not None and not br[0] < r < br[1]:
                r = 0.5 * (br[0] + br[1])
            if abs(r - x) <= 0.4 * tol(r):  # converged: probe beyond it to close a bracket
                direction = math.copysign(1.0, r - x) if r != x else -math.copysign(
                    1.0, fx * (slope if math.isfinite(slope) and slope else 1.0))
                r = r + direction * 0.55 * tol(r)
            r = min(max(r, lo), hi)
            if r in seen:
                if br is None:
                    return None
                r = 0.5 * (br[0] + br[1])
            prev, x = x, r
            fx = f(x)
        br = bracket()
        if br is None:
            return None
        if br[1] - br[0] > tol(0.5 * (br[0] + br[1])):
            from scipy.optimize import brentq

            brentq(f, br[0], br[1], xtol=atol, rtol=rtol, maxiter=200)
            br = bracket()
    except Unrefinable:
        return None
    a, b = br
    if seen[a] == 0.0 or seen[b] == 0.0:
        root = a if seen[a] == 0.0 else b
    else:
        root = a - seen[a] * (b - a) / (seen[b] - seen[a])
    # continuous: the values at the bracket are what the slope gives across it, or small
    # against the values seen farther out (a jump across the bracket is neither)
    end = max(abs(seen[a]), abs(seen[b]))
    scale = max(abs(v) for v in seen.values())
    if not ((math.isfinite(slope) and end <= 1e3 * abs(slope) * (b - a))
            or (len(seen) > 2 and end <= CONTINUITY * scale)):
        return None
    return Root(float(root), a, b, seen[a], seen[b], seen)


def _curve_row(name, name2, u, c: Crossing | None, branch: int, evaluations: int) -> dict:
    if c is None:
        return {name2: u, name: float("nan"), "branch": branch, "status": "none",
                "mechanism": None, "mode": "", "frequency": float("nan"),
                "verdict_below": "", "verdict_above": "", "lo": float("nan"),
                "hi": float("nan"), "evaluations": evaluations}
    return {name2: u, name: c.value, "branch": branch, "status": c.status,
            "mechanism": c.mechanism, "mode": c.mode, "frequency": c.frequency,
            "verdict_below": c.verdict_below, "verdict_above": c.verdict_above,
            "lo": c.bracket[0], "hi": c.bracket[1], "evaluations": evaluations}


def trace(family2, name: str, lo: float, hi: float, name2: str, values, samples: int,
           rtol: float, atol: float | None, spacing: str):
    """The boundary curve(s) of ``family2(value, along_value)`` through ``values``."""
    import pandas as pd

    atol = atol if atol is not None else rtol * 1e-3 * (hi - lo)
    evaluators: list[Evaluator] = []
    rows: list[dict] = []
    branches: list[_Branch] = []
    next_id = 0

    def total() -> int:
        return sum(e.evaluations for e in evaluators)

    for u in values:
        ev = Evaluator(lambda v, _u=u: family2(v, _u))
        evaluators.append(ev)
        lost: list[_Branch] = []
        failed = 0  # evaluations of the correctors that failed: charged to the re-search
        for br in branches:
            start = total()
            pred = _predict(br.history, u)
            ind = br.ind.carried(list(br.ind.refs))
            root = _correct(ev, ind, pred, br.predicted_slope(u), lo, hi, rtol, atol)
            if root is not None:
                settler = Search(ev, rtol, atol)
                lo_v = settler.settle(root, root.lo, lo)[1]
                hi_v = settler.settle(root, root.hi, hi)[1]
                if lo_v != hi_v:
                    label, freq = ind.mode(ev(root.hi if hi_v == "unstable" else root.lo), ev)
                    c = Crossing(root.value, (root.lo, root.hi), True,
                                 mechanism_between(ev, root.lo, root.hi) or ind.mechanism, lo_v,
                                 hi_v, label, freq, ind.name, total() - start)
                    rows.append(_curve_row(name, name2, u, c, br.id, total() - start))
                    br.add(u, root, ind)
                    continue
            lost.append(br)
            failed += total() - start
        if branches and not lost:
            continue
        # (re)start: a scan at this value; each refined crossing continues the lost branch
        # nearest to it, or starts a new one
        start = total() - failed
        search = Search(ev, rtol, atol)
        res_rows = []
        grid = scan_grid(lo, hi, samples, spacing)
        verdicts = [ev.verdict(x) for x in grid]
        found: list[Crossing] = []
        for x0, x1 in scan_brackets(ev, grid, verdicts):
            found += search.locate(x0, x1)
        tracked = {id(c): (ind, root) for c, ind, root in search.found}
        claimed = {br.id for br in branches if br not in lost}
        done_here = [br.history[-1][1] for br in branches
                     if br not in lost and br.history and br.history[-1][0] == u]
        for c in found:
            if any(abs(c.value - v) <= 10.0 * (atol + rtol * abs(v)) for v in done_here):
                continue  # a branch continued at this value already has it
            bid = None
            if c.refined:
                near = [br for br in lost if br.id not in claimed]
                if near:
                    best = min(near, key=lambda br: abs(_predict(br.history, u) - c.value))
                    bid = best.id
                    claimed.add(bid)
                    ind, root = tracked[id(c)]
                    best.add(u, root, ind)
                else:
                    ind, root = tracked[id(c)]
                    bid = next_id
                    next_id += 1
                    fresh = _Branch(bid, ind, root.slope())
                    fresh.add(u, root, ind)
                    branches.append(fresh)
                    claimed.add(bid)
            res_rows.append((c, -1 if bid is None else bid))
        branches = [br for br in branches if br.id in claimed]
        spent = total() - start
        if not res_rows:
            rows.append(_curve_row(name, name2, u, None, -1, spent))
        for k, (c, bid) in enumerate(res_rows):
            rows.append(_curve_row(name, name2, u, c, bid, spent if k == 0 else 0))
    df = pd.DataFrame(rows, columns=[name2, name, *CURVE_COLUMNS])
    df.attrs.update({"path": name, "along": name2, "bounds": (lo, hi), "rtol": rtol,
                     "evaluations": total(),
                     "assessments": sum(e.assessments for e in evaluators)})
    return df
