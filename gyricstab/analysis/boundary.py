"""Stability boundaries: the critical values of a parameter, where the verdict changes.

One job, the entry points: find, inside given bounds, the values of one parameter at which
the stability verdict of :func:`~gyricstab.assess` changes, refine each to ``rtol`` (1e-8
relative by default) on a continuous indicator, and say how it happens; and trace such a
boundary through a second parameter by continuation.

The pieces, one module each: the parameters (:mod:`~gyricstab.analysis.parameters`), the
evaluations and indicators (:mod:`~gyricstab.analysis.indicators`), the bracketing and
refinement of one crossing (:mod:`~gyricstab.analysis.crossings`), the continuation of a
curve (:mod:`~gyricstab.analysis.continuation`), the result
(:mod:`~gyricstab.analysis.boundaryresult`) and its drawing
(:mod:`~gyricstab.analysis.boundarydraw`); their public names are re-exported here.

How
---
The parameter's range is sampled (``samples`` points: a *scan*); between two samples whose
verdicts differ the crossing is bracketed and refined by Brent's method
(:func:`scipy.optimize.brentq`) on a continuous *indicator* chosen by the mechanism:

* **divergence** (a real eigenvalue through zero): the eigenvalue ``kappa`` of the total
  stiffness, ``K v = kappa M v``, that changes sign, *tracked by its eigenvector* (at every
  evaluation the eigenvector with the largest ``|v_ref^T M v|`` against the nearest
  evaluation's), not simply the smallest one;
* **flutter** (a complex pair through the imaginary axis, with damping): the largest real part
  of the spectrum;
* **krein_collision** (the undamped gyroscopic problem: two modes of opposite Krein signature
  meet on the imaginary axis and leave it): the discriminant ``Re (lambda_1 - lambda_2)^2`` of
  the colliding pair, ``-(w_1 - w_2)^2`` on the stable side, ``(2 sigma)^2`` on the unstable
  one; it is a symmetric function of the pair, so it stays accurate to rounding where the
  two eigenvalues themselves are only good to ``sqrt(eps)``;
* **equilibrium_lost** (a tether goes slack): the smallest tether tension of the equilibrium
  solved with the two-sided tension law (:func:`gyricstab.core.eq53.balance`), which goes
  negative where :func:`~gyricstab.equilibrium` refuses the system.

The indicator's root is accepted as a crossing when the verdicts at the two ends of its final
bracket differ (a stiffness eigenvalue can change sign inside an unstable region without
changing the verdict; the bracket is then split there and searched again), and when the
indicator is continuous there (at the final bracket it must have fallen to a small fraction
of its values at the bracket's ends); otherwise the bracket is halved a few times, and a
crossing that still cannot be refined is reported *bracketed*, with its bracket.

Evaluations
-----------
One *evaluation* is one model at one parameter value: the system built, its equilibrium and
Eq. 54 (:func:`~gyricstab.linearize`) and the eigenvalue solves of that model (the stiffness
pencil and the state matrix).  Results count them (``evaluations``); the verdicts
(:func:`~gyricstab.assess`) asked of evaluated models are counted apart (``assessments``).
Both counts are deterministic.

The crossings are only as complete as the scan: two crossings closer together than the
sample spacing, with the same verdict outside them, are not seen (raise ``samples``).

Examples
--------
>>> import gyricstab as gs
>>> res = gs.boundary(gs.plate_antenna(length=120.0, width=80.0), "tethers.length",
...                   (80.0, 150.0))
>>> (c,) = res.crossings
>>> round(c.value, 6), c.mechanism, c.mode, c.verdict_below, c.verdict_above
(90.159022, 'divergence', 'pitch', 'unstable', 'asymptotically_stable')
>>> c.refined, bool(c.relative_width <= 1e-8), res.evaluations
(True, True, 14)

"""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..errors import ParameterError
from ..model.spec import MAX_SCAN_SAMPLES
from ..model.system import TetheredSystem, require_system
from ..model.values import boolean, describe, integer_in, real_number, relative_tolerance
from .boundarydraw import draw_boundary
from .boundaryresult import BoundaryResult
from .continuation import CURVE_COLUMNS, trace
from .crossings import Crossing, Search, scan_brackets, scan_grid
from .indicators import MECHANISMS, NO_EQUILIBRIUM, Evaluator
from .parameters import Parameter, margin_parameters, parameter

__all__ = [
    "CURVE_COLUMNS",
    "MAX_SCAN_SAMPLES",
    "MECHANISMS",
    "NO_EQUILIBRIUM",
    "BoundaryResult",
    "Crossing",
    "Parameter",
    "boundary",
    "boundary_of",
    "draw_boundary",
    "margin_parameters",
    "nearest_crossings",
    "parameter",
]




def _number(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _check_bounds(bounds, name: str) -> tuple[float, float]:
    where = f"bounds of {name}"
    try:
        pair = list(bounds) if not isinstance(bounds, str | bytes) else None
    except TypeError:
        pair = None
    if pair is None or len(pair) != 2:
        raise ParameterError(where, bounds, "two numbers (lo, hi)")
    pair = [x[()] if isinstance(x, np.ndarray) and x.ndim == 0 else x for x in pair]
    bad = next((x for x in pair if isinstance(x, bool | np.bool_)
                or not isinstance(x, numbers.Real)), None)
    if bad is not None:
        raise ParameterError(where, bounds, f"two numbers (lo, hi), not {describe(bad)}")
    try:
        lo, hi = (float(x) for x in pair)
    except OverflowError:  # an int beyond the float range
        lo = hi = math.inf
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ParameterError(where, pair, "finite lo < hi")
    return lo, hi


def _check_atol(atol) -> float | None:
    if atol is None:
        return None
    expected = "a positive absolute tolerance (in the parameter's unit), or None"
    if real_number("atol", atol, expected) <= 0.0:
        raise ParameterError("atol", atol, expected)
    return float(atol)


def _check_family_at(build, v: float, name: str, what: str):
    try:
        return build(v)
    except ParameterError as err:
        raise ParameterError(name, v, f"{what} inside the valid range of {name} "
                             f"({err})") from None


def _scan_and_locate(ev: Evaluator, name: str, lo: float, hi: float, samples: int,
                     spacing: str, rtol: float, atol: float | None, relative: bool,
                     count=None) -> BoundaryResult:
    grid = scan_grid(lo, hi, samples, spacing)
    verdicts = [ev.verdict(x) for x in grid]
    search = Search(ev, rtol, atol if atol is not None else rtol * 1e-3 * (hi - lo))
    crossings: list[Crossing] = []
    for x0, x1 in scan_brackets(ev, grid, verdicts):
        crossings += search.locate(x0, x1)
    uniform = len(set(verdicts)) == 1
    return BoundaryResult(
        parameter=name, bounds=(lo, hi), crossings=tuple(crossings),
        samples=tuple((float(x), v) for x, v in zip(grid, verdicts, strict=True)),
        verdict=verdicts[0] if uniform and not crossings else None,
        evaluations=ev.evaluations if count is None else count(),
        assessments=ev.assessments, rtol=rtol, relative=relative)


def boundary_of(family, bounds, *, name: str = "p", along=None, samples: int = 9,
                rtol: float = 1e-8, atol: float | None = None, spacing: str = "auto",
                relative: bool = False):
    """The critical values of the parameter of a family of models, inside ``bounds``.

    The engine of :func:`boundary`, for any parametrization: ``family(value)`` returns a
    :class:`~gyricstab.TetheredSystem` (linearized here; a system without equilibrium is a
    point of :data:`NO_EQUILIBRIUM`), a :class:`~gyricstab.LinearizedSystem` or a
    :class:`~gyricstab.GyricSystem` (any M, G, D, K).

    Parameters
    ----------
    family : callable
        ``value -> model``; with ``along``, ``(value, along_value) -> model``.
    bounds : (float, float)
        ``lo < hi``.
    name : str
        The parameter's name (column of the results).
    along : (str, sequence of float), optional
        The second parameter's name and values: trace the boundary curve through them
        (see :func:`boundary`).
    samples : int
        Values scanned for verdict changes (an integer from 2 to :data:`MAX_SCAN_SAMPLES`;
        ``lo`` and ``hi`` included).
    rtol, atol : float
        The critical values are refined until their bracket is narrower than
        ``atol + rtol |value|`` (``atol`` defaults to ``1e-3 rtol (hi - lo)``, for a crossing
        at 0).  ``rtol`` in ``[4 eps, 1)``; ``atol`` a positive finite number or None.
    spacing : {"auto", "linear", "log"}
        Of the scan; ``auto``: geometric when ``0 < lo`` and ``hi / lo >= 10``.
    relative : bool
        The values are factors on a design's value (recorded in the result); True or False.

    Returns
    -------
    BoundaryResult, or pandas.DataFrame with ``along``

    Examples
    --------
    The undamped two-degree-of-freedom system ``q'' + g J q' + diag(-c1, -c2) q = 0`` is
    stable exactly when ``g >= sqrt(c1) + sqrt(c2)`` (gyroscopic stabilization), and loses
    it by a Krein collision:

    >>> import numpy as np
    >>> import gyricstab as gs
    >>> J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    >>> fam = lambda g: gs.GyricSystem(np.eye(2), g * J, np.zeros((2, 2)), np.diag([-1.0, -4.0]))
    >>> (c,) = boundary_of(fam, (1.0, 5.0), name="g", rtol=1e-12).crossings
    >>> round(c.value, 10), c.mechanism, c.verdict_below, c.verdict_above
    (3.0, 'krein_collision', 'unstable', 'stable')
    """
    if not callable(family):
        raise ParameterError("family", family, "a callable value -> model")
    lo, hi = _check_bounds(bounds, name)
    samples = _check_samples(samples)
    rtol = relative_tolerance("rtol", rtol)
    atol = _check_atol(atol)
    relative = boolean("relative", relative)
    if along is not None:
        name2, values = _check_along(along)
        df = trace(family, name, lo, hi, name2, values, samples, rtol, atol, spacing)
        df.attrs["relative"] = relative
        return df
    ev = Evaluator(family)
    return _scan_and_locate(ev, name, lo, hi, samples, spacing, rtol, atol, relative)


def _check_samples(samples) -> int:
    return integer_in("samples", samples, 2, MAX_SCAN_SAMPLES)


def _check_along(along) -> tuple[str, list[float]]:
    try:
        name2, values = along
        vals = [float(v) for v in values]
    except (TypeError, ValueError):
        raise ParameterError("along", along, "(path, values): a second parameter and its "
                             "values") from None
    if not vals or not all(math.isfinite(v) for v in vals):
        raise ParameterError("along", along, "(path, values) with finite values")
    return name2, vals


def boundary(system: TetheredSystem, path, bounds, *, along=None, relative: bool = False,
             samples: int = 9, rtol: float = 1e-8, atol: float | None = None,
             spacing: str = "auto"):
    """The critical values of one parameter of ``system`` inside ``bounds``.

    Scans ``samples`` values of the parameter, brackets every change of the stability verdict
    and refines it to ``rtol`` on a continuous indicator (see the module's notes): each
    crossing with the verdicts on both sides, the mechanism (:data:`MECHANISMS`) and the mode.
    No crossing is a result that says so, with the verdict throughout.

    With ``along = (path2, values)`` the boundary is traced through the second parameter by
    continuation: at each value of ``path2`` the critical value of ``path`` is predicted from
    the last points of the curve (a quadratic through the last three) and corrected by a
    Newton step with the indicator's slope, then closed by secant steps and a final probe on
    the far side of the estimate (usually three or four evaluations a point); a branch whose
    corrector fails is searched again by a scan at that value.

    Parameters
    ----------
    system : TetheredSystem
    path : str or Parameter
        A scalar parameter path (``orbit.rate``, ``tethers.stiffness``, ``tethers[2].length``,
        ``masses.P1.mass``, ...) or a derived name of :func:`parameter` (``P1-tethers.length``,
        ``body.I3``).
    bounds : (float, float)
        ``lo < hi``, both inside the parameter's valid range (numbers, not strings).
    along : (str, sequence of float), optional
        A second parameter (path or derived name) and its values.
    relative : bool
        ``bounds`` (not the ``along`` values) are factors on the design's value(s) of
        ``path``; True or False.
    samples, rtol, atol, spacing
        As :func:`boundary_of`.

    Returns
    -------
    BoundaryResult
        Without ``along``.
    pandas.DataFrame
        With ``along``: one row per value of ``path2`` and branch (columns ``path2``, ``path``
        and :data:`CURVE_COLUMNS`; ``path`` is nan where the branch has no crossing inside the
        bounds); ``df.attrs`` holds ``evaluations``, ``assessments``, ``path``, ``along``,
        ``bounds``, ``rtol``, ``relative``.  ``df.to_csv(f, index=False)`` writes it;
        :func:`draw_boundary` draws it.

    Raises
    ------
    ParameterError
        An unknown path, a parameter that is not one number, bounds (or ``along`` values)
        outside the parameter's valid range (the message names the parameter and the value).

    Examples
    --------
    >>> import numpy as np
    >>> import gyricstab as gs
    >>> plate = gs.plate_antenna(length=120.0, width=80.0)
    >>> print(gs.boundary(plate, "tethers.length", (80.0, 150.0)))
    tethers.length in [80, 150]: 1 crossing(s) (9 samples, 14 evaluations)
      90.15902183: unstable -> asymptotically_stable (divergence, mode pitch; refined)
    >>> df = gs.boundary(plate, "tethers.length", (80.0, 150.0),
    ...                  along=("orbit.rate", np.linspace(0.5, 2.0, 4)))
    >>> df[["orbit.rate", "tethers.length", "mechanism"]].round(4).values.tolist()
    [[0.5, 90.4549, 'divergence'], [1.0, 90.159, 'divergence'], [1.5, 89.6694, 'divergence'],
     [2.0, 88.9915, 'divergence']]
    >>> gs.boundary(plate, "tethers.length", (-1.0, 150.0))
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: tethers.length = -1.0: expected lo inside the valid range ...
    """
    system = require_system(system)
    relative = boolean("relative", relative)
    samples = _check_samples(samples)
    rtol = relative_tolerance("rtol", rtol)
    atol = _check_atol(atol)
    par = parameter(system, path, relative=relative)
    lo, hi = _check_bounds(bounds, par.name)
    _check_family_at(par.build, lo, par.name, "lo")
    _check_family_at(par.build, hi, par.name, "hi")
    if along is None:
        return boundary_of(par.build, (lo, hi), name=par.name, samples=samples, rtol=rtol,
                           atol=atol, spacing=spacing, relative=par.relative)
    if isinstance(path, Parameter):
        raise ParameterError("path", path.name, "a path or derived name with along (for a "
                             "parametrization of your own, use boundary_of)")
    name2, values = _check_along(along)
    par2 = parameter(system, name2)
    for v in (min(values), max(values)):
        _check_family_at(par2.build, v, par2.name, "an along value")

    def family(v, u):
        # the second parameter first, then the traced one on that system
        return parameter(par2.build(u), par.name, relative=relative).build(v)

    return boundary_of(family, (lo, hi), name=par.name, along=(par2.name, values),
                       samples=samples, rtol=rtol, atol=atol, spacing=spacing,
                       relative=par.relative)


def _valid_edge(family, good: float, bad: float, rtol: float = 1e-9) -> float:
    """The last value from ``good`` toward ``bad`` that the family accepts (bisection on
    building the system alone: no evaluation), within ``rtol``."""
    for _ in range(100):
        if abs(bad - good) <= rtol * max(abs(good), abs(bad)):
            break
        mid = 0.5 * (good + bad)
        try:
            family(mid)
        except ParameterError:
            bad = mid
        else:
            good = mid
    return good


def nearest_crossings(family, center: float = 1.0, span: float = 10.0, *, name: str = "p",
                      samples: int = 8, rtol: float = 1e-8, relative: bool = True):
    """The critical values of a family nearest ``center``, below and above it.

    From ``center`` outward, geometrically (``samples`` steps to ``center / span`` and to
    ``center * span``), each side is scanned until its verdict first changes; that bracket is
    refined as in :func:`boundary_of`, and its crossing nearest ``center`` kept.  A value the
    family refuses (:class:`~gyricstab.errors.ParameterError`: outside the parameter's valid
    range) ends that side's search, and its result says so (``note``).  ``center`` is
    evaluated once for both sides.  The search of :func:`~gyricstab.margins`.

    Parameters
    ----------
    family : callable
        ``value -> model`` (as :func:`boundary_of`).
    center : float
        The design's value (> 0); 1 for a factor.
    span : float
        The search reaches ``center / span`` and ``center * span`` (> 1).
    name, samples, rtol, relative
        As :func:`boundary_of` (``samples`` steps a side); ``relative`` marks the values as
        factors.

    Returns
    -------
    below, above : BoundaryResult
        ``bounds`` is the range searched; ``crossings`` holds the nearest crossing (or none).

    Examples
    --------
    >>> import gyricstab as gs
    >>> from gyricstab.analysis.boundary import parameter
    >>> plate = gs.plate_antenna(length=120.0, width=80.0)
    >>> p = parameter(plate, "tethers.length", relative=True)
    >>> below, above = nearest_crossings(p.build, name=p.name)
    >>> (c,) = below.crossings
    >>> round(c.value, 6), c.mechanism, above.crossings, above.verdict
    (0.30053..., 'divergence', (), 'asymptotically_stable')
    """
    if not (_number(center) and center > 0):
        raise ParameterError("center", center, "a positive value")
    if not (_number(span) and span > 1):
        raise ParameterError("span", span, "a number > 1")
    samples = _check_samples(samples)
    rtol = relative_tolerance("rtol", rtol)
    relative = boolean("relative", relative)
    ev = Evaluator(family)
    search = Search(ev, rtol, 0.0)
    v0 = ev.verdict(center)
    ratio = float(span) ** (1.0 / samples)
    out = []
    for direction in (-1, 1):
        start = ev.evaluations if out else 0  # the centre counts on the first side
        prev, vprev = float(center), v0
        scanned = [(prev, v0)]
        found: list[Crossing] = []
        note = ""
        for k in range(1, samples + 1):
            x = float(center) * ratio ** (direction * k)
            try:
                vx = ev.verdict(x)
            except ParameterError as err:
                edge = _valid_edge(family, prev, x)
                note = (f"valid only up to {edge:.6g} {'below' if direction < 0 else 'above'}"
                        f" ({err.field}: expected {err.expected.split(' (')[0]})")
                if edge == prev:
                    break
                x, vx = edge, ev.verdict(edge)
            scanned.append((x, vx))
            if vx != vprev:
                a, b = (x, prev) if direction < 0 else (prev, x)
                search.atol = rtol * 1e-3 * (b - a)
                cs = search.locate(a, b)
                if cs:
                    found = [max(cs, key=lambda c: c.value) if direction < 0
                             else min(cs, key=lambda c: c.value)]
                    break
            prev, vprev = x, vx
            if note:
                break
        scanned.sort()
        lo_b, hi_b = scanned[0][0], scanned[-1][0]
        verdicts = {v for _, v in scanned}
        out.append(BoundaryResult(
            parameter=name, bounds=(lo_b, hi_b), crossings=tuple(found),
            samples=tuple(scanned),
            verdict=verdicts.pop() if len(verdicts) == 1 and not found else None,
            evaluations=ev.evaluations - start, assessments=ev.assessments,
            rtol=float(rtol), relative=relative, note=note))
    return out[0], out[1]
