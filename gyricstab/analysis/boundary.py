"""Stability boundaries: the critical values of a parameter, where the verdict changes.

One job: find, inside given bounds, the values of one parameter at which the stability
verdict of :func:`~gyricstab.assess` changes, refine each to ``rtol`` (1e-8 relative by
default) on a continuous indicator, and say how it happens; and trace such a boundary through
a second parameter by continuation.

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

import itertools
import math
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..core.arrays import SystemArrays
from ..core.eq53 import balance, solve_positions
from ..errors import ConvergenceError, EquilibriumError, ParameterError, SlackTetherError
from ..model import paths
from ..model.system import TetheredSystem
from ..theory.gyric import GyricSystem
from ..theory.modes import coordinate_label, participation
from ..theory.spectral import (
    eigenvalue_resolution,
    krein_energy,
    mass_normalize,
    normalized_state_matrix,
)
from ..theory.stability import StabilityWarning, assess
from .linearize import linearize

__all__ = [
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

#: How a verdict can change at a crossing.
MECHANISMS = ("divergence", "flutter", "krein_collision", "equilibrium_lost")

#: The verdict of a parameter value where the model has no equilibrium.
NO_EQUILIBRIUM = "no_equilibrium"

#: The columns of a traced boundary (:func:`boundary` with ``along``), after the two
#: parameter columns.
CURVE_COLUMNS = ("branch", "status", "mechanism", "mode", "frequency", "verdict_below",
                 "verdict_above", "lo", "hi", "evaluations")

_CONTINUITY = 1e-2  # |f| at the final bracket, relative to its ends, for a continuous f
_MAX_SPLITS = 4  # bracket halvings before a crossing is reported bracketed
_MAX_DEPTH = 16  # nested searches of one scan bracket
_MATCH = 0.95  # eigenvector cosine that matches stiffness modes across a bracket


# ---------------------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Parameter:
    """One scalar parameter of a system: its name, its design value, and how to set it.

    Made by :func:`parameter` (from a parameter path or one of the derived names) or by
    hand, for any parametrization ``value -> system``.

    Attributes
    ----------
    name : str
        The column name of the parameter in tables.
    value : float
        Its value in the design (1.0 for a factor; nan when the design has none, e.g.
        ``orbit.rate`` of an orbit given by its altitude).
    build : callable
        ``build(v)`` returns the system (or a model) with the parameter set to ``v``.
    relative : bool
        ``v`` is a factor on the design's own value(s) (tether groups, ``relative=True``).
    base : float or None
        For a factor, the design's common value when it is one number (critical values are
        then also given as ``factor * base``), else None.
    unit : str

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> p = Parameter("end masses", 200.0,
    ...               lambda v: plate_antenna(length=120.0, width=80.0, end_mass=v), unit="kg")
    >>> p.build(250.0).p1.mass
    250.0
    """

    name: str
    value: float
    build: Callable[[float], object] = field(repr=False, compare=False)
    relative: bool = False
    base: float | None = None
    unit: str = ""

    def physical(self, v: float) -> float:
        """The parameter's own value at ``v`` (``v * base`` for a factor; nan if unknown).

        Examples
        --------
        >>> Parameter("k", 1.0, lambda v: v, relative=True, base=2e4).physical(1.5)
        30000.0
        """
        if not self.relative:
            return float(v)
        return float(v) * self.base if self.base is not None else float("nan")


_GROUP_RE = re.compile(r"^(P1|P2)-tethers\.(length|stiffness|k|EA|damping)$")
_INERTIA_RE = re.compile(r"^body\.I([123])$")
_UNITS = {"length": "m", "stiffness": "N/m", "k": "N/m", "EA": "N", "damping": "N s/m",
          "rate": "rad/s", "altitude": "m", "mass": "kg", "mu": "m^3/s^2", "radius": "m"}


def _number(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def parameter(system: TetheredSystem, name, relative: bool = False) -> Parameter:
    """The :class:`Parameter` ``name`` of ``system``.

    ``name`` is a scalar parameter path of :mod:`gyricstab.model.paths` (``orbit.rate``,
    ``masses.P1.mass``, ``tethers[2].length``, ``tethers.stiffness`` (every tether), ...), or
    one of the derived names

    * ``P1-tethers.<field>``, ``P2-tethers.<field>``: the body tethers holding P1 (P2), with
      ``<field>`` one of ``length``, ``stiffness``, ``EA``, ``damping``;
    * ``body.I1``, ``body.I2``, ``body.I3``: a diagonal entry of the body's inertia in F_R.

    A :class:`Parameter` is returned as it is.

    Parameters
    ----------
    system : TetheredSystem
    name : str or Parameter
    relative : bool
        The value is a factor on the design's value(s) (each tether of a selection keeps its
        own value times the factor).  Without it, a selection of tethers whose values differ
        is an error (one value would replace them all).

    Raises
    ------
    ParameterError
        An unknown path (its field is ``path``), a parameter that is not one number (an
        attachment point, a position, the inertia matrix, the name), or a selection with
        different values without ``relative``.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> s = plate_antenna(tether_length=(300.0, 250.0))
    >>> p = parameter(s, "P2-tethers.length")
    >>> p.value, p.unit, p.build(260.0).tethers[4].length
    (250.0, 'm', 260.0)
    >>> q = parameter(s, "tethers.length", relative=True)
    >>> q.value, [t.length for t in q.build(1.1).tethers][::4]
    (1.0, [330.0..., 275.0...])
    >>> parameter(s, "tethers.attach")
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: tethers.attach = [...]: expected a numeric parameter ...
    """
    if isinstance(name, Parameter):
        return name
    if not isinstance(name, str):
        raise ParameterError("path", name, "a parameter path such as 'orbit.rate'")
    m = _GROUP_RE.match(name)
    if m:
        mass, fld = m.group(1), m.group(2)
        idx = tuple(i for i, t in enumerate(system.tethers)
                    if t.is_body_tether and t.mass_index == (0 if mass == "P1" else 1))
        if not idx:
            raise ParameterError(name, None, f"a system with body tethers holding {mass}")
        base = [paths.get_value(system, f"tethers[{i}].{fld}") for i in idx]
        return _selection(system, name, idx, "stiffness" if fld == "k" else fld, base,
                          relative)
    m = _INERTIA_RE.match(name)
    if m:
        k = int(m.group(1)) - 1
        inertia = system.body.inertia_matrix

        def build_inertia(v, _k=k, _base=inertia):
            new = _base.copy()
            new[_k, _k] = _base[_k, _k] * v if relative else v
            return paths.replace_value(system, "body.inertia", new.tolist())

        base = float(inertia[k, k])
        return Parameter(name, 1.0 if relative else base, build_inertia, relative,
                         base if relative else None, "kg m^2")
    p = paths.parse_path(system, name)  # an unknown path raises here
    base = paths.get_value(system, name)
    unit = _UNITS.get(p.field, "")
    if p.selection:
        return _selection(system, name, p.tethers, p.field, base, relative)
    if base is not None and not _number(base):
        raise ParameterError(name, base, "a numeric parameter (one number)")
    if relative:
        if base is None:
            raise ParameterError(name, None, "a base value to scale (relative=True)")
        return Parameter(name, 1.0, lambda v: paths.scale_value(system, name, v), True,
                         float(base), unit)
    return Parameter(name, float("nan") if base is None else float(base),
                     lambda v: paths.replace_value(system, name, float(v)), False, None, unit)


def _selection(system, name, idx, fld, base, relative) -> Parameter:
    if fld not in paths.TETHER_FIELDS or fld == "attach":
        raise ParameterError(name, base, "a numeric parameter (length, stiffness, EA or "
                             "damping of the tethers)")
    unit = _UNITS.get(fld, "")
    numeric = [b for b in base if b is not None]
    if any(not _number(b) for b in numeric):
        raise ParameterError(name, base, "a numeric parameter (length, stiffness, EA or "
                             "damping of the tethers)")
    uniform = len(numeric) == len(base) and len(set(numeric)) == 1
    if relative:
        if len(numeric) != len(base):
            raise ParameterError(name, base, "a base value of every tether to scale")
        return Parameter(
            name, 1.0,
            lambda v: paths.replace_tethers(system, idx, fld, [b * v for b in base]),
            True, float(numeric[0]) if uniform else None, unit)
    if not uniform and numeric:
        raise ParameterError(name, base, "one common value of the selected tethers (or "
                             "relative=True, to scale each tether's own value)")
    value = float(numeric[0]) if uniform else float("nan")
    return Parameter(name, value,
                     lambda v: paths.replace_tethers(system, idx, fld, [float(v)] * len(idx)),
                     False, None, unit)


def margin_parameters(system: TetheredSystem) -> list[Parameter]:
    """The parameters :func:`~gyricstab.margins` examines by default, as factors.

    Each tether group's ``stiffness``, ``length`` and ``damping`` (``P1-tethers``,
    ``P2-tethers``, and ``tether_P1P2`` when there is one; damping only where it is not
    zero), the end masses, the body's principal moments ``body.I1..3`` and the orbit
    (``orbit.rate``, or ``orbit.altitude`` when the orbit is given by it); every one
    ``relative`` (a factor on the design's value, 1 at the design).

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> [p.name for p in margin_parameters(plate_antenna())][:4]
    ['P1-tethers.stiffness', 'P1-tethers.length', 'P1-tethers.damping', 'P2-tethers.stiffness']
    >>> [p.name for p in margin_parameters(plate_antenna())][6:]
    ['masses.P1.mass', 'masses.P2.mass', 'body.I1', 'body.I2', 'body.I3', 'orbit.rate']
    """
    names = []
    for group in ("P1-tethers", "P2-tethers", "tether_P1P2"):
        if group == "tether_P1P2":
            held = [system.mass_tether] if system.mass_tether is not None else []
        else:
            held = [t for t in system.tethers
                    if t.is_body_tether and group[:2] == f"P{t.mass_index + 1}"]
        if not held:
            continue
        names += [f"{group}.stiffness", f"{group}.length"]
        if any(t.damping for t in held):
            names.append(f"{group}.damping")
    names += ["masses.P1.mass", "masses.P2.mass", "body.I1", "body.I2", "body.I3"]
    names.append("orbit.rate" if system.orbit.rate is not None else "orbit.altitude")
    return [parameter(system, n, relative=True) for n in names]


# ---------------------------------------------------------------------------------------
# one evaluation: a model at one parameter value, with its spectra
# ---------------------------------------------------------------------------------------
class _Point:
    """A model at one parameter value, its spectra and (on request) its verdict."""

    def __init__(self, value: float, model, error: Exception | None = None,
                 tensions=None, tether_names=()):
        self.value = value
        self.model = model
        self.error = error
        self.tensions = tensions
        self.tether_names = tuple(tether_names)
        self._report = None
        if model is None:
            return
        g = model if isinstance(model, GyricSystem) else model.to_gyric()
        self.gyric = g
        nm = mass_normalize(g.mass, g.gyric, g.damping, g.stiffness)
        self.Gm = nm.gyric
        kev, Y = np.linalg.eigh(nm.stiffness)
        self.kev = kev
        self.kvec = nm.inverse_factor.T @ Y  # K v = kappa M v, V^T M V = 1
        w, X, res = eigenvalue_resolution(normalized_state_matrix(nm.stiffness, nm.gyric,
                                                                  nm.damping))
        self.w, self.X, self.res = w, X, res
        self.undamped = not np.any(g.damping)
        self.gyroscopic = bool(np.any(g.gyric))

    @property
    def n(self) -> int:
        return self.gyric.n

    def report(self, counter):
        if self._report is None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", StabilityWarning)
                self._report = assess(self.model)
            counter.assessments += 1
        return self._report


def _slack_tensions(system: TetheredSystem):
    """The tensions (system order) of the equilibrium by the two-sided tension law, or None."""
    arrays = SystemArrays.from_system(system)
    guess = np.array([system.p1.position, system.p2.position])
    p, _, _, ok = solve_positions(arrays, guess)
    if not bool(ok):
        return None
    _, t = balance(arrays, p)
    return arrays.in_system_order(t)


def _evaluate(value: float, obj) -> _Point:
    """The :class:`_Point` of what a family returned at ``value``."""
    if isinstance(obj, TetheredSystem):
        names = tuple(t.name for t in obj.tethers)
        try:
            lin = linearize(obj)
        except SlackTetherError as err:
            return _Point(value, None, err, _slack_tensions(obj), names)
        except (EquilibriumError, ConvergenceError) as err:
            return _Point(value, None, err, None, names)
        return _Point(value, lin, None, lin.equilibrium.tensions, names)
    if isinstance(obj, GyricSystem) or hasattr(obj, "to_gyric"):
        tensions = getattr(getattr(obj, "equilibrium", None), "tensions", None)
        names = getattr(getattr(obj, "equilibrium", None), "tether_names", ())
        return _Point(value, obj, None, tensions, names)
    raise TypeError(f"the family returned {type(obj).__name__}; expected a TetheredSystem, a "
                    "LinearizedSystem or a GyricSystem")


class _Evaluator:
    """The family's points, evaluated once each (a cache keyed by the parameter value)."""

    def __init__(self, family: Callable[[float], object]):
        self.family = family
        self.points: dict[float, _Point] = {}
        self.assessments = 0

    @property
    def evaluations(self) -> int:
        return len(self.points)

    def __call__(self, value: float) -> _Point:
        value = float(value)
        pt = self.points.get(value)
        if pt is None:
            pt = _evaluate(value, self.family(value))
            self.points[value] = pt
        return pt

    def verdict(self, value: float) -> str:
        pt = self(value)
        return NO_EQUILIBRIUM if pt.model is None else pt.report(self).verdict


# ---------------------------------------------------------------------------------------
# indicators
# ---------------------------------------------------------------------------------------
class _Unrefinable(Exception):
    """The indicator has no value at a point (e.g. no equilibrium, no tensions)."""


class _Indicator:
    """A continuous function of the parameter whose sign change is the crossing.

    ``refs`` holds what was tracked at each evaluated value; a new value is matched against
    the nearest one.
    """

    name = ""
    mechanism = ""

    def __init__(self, refs: dict | None = None):
        self.refs: dict[float, object] = dict(refs or {})
        self.picked: dict[float, object] = {}

    def nearest(self, value: float):
        key = min(self.refs, key=lambda r: abs(r - value))
        return self.refs[key]

    def __call__(self, pt: _Point) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def carried(self, values) -> _Indicator:
        """A fresh indicator of the same kind, tracking from what was picked at ``values``."""
        new = type(self).__new__(type(self))
        new.__dict__.update(self.__dict__)
        new.refs = {v: self.refs[v] for v in values if v in self.refs}
        new.picked = {}
        return new

    def mode(self, pt: _Point, ev) -> tuple[str, float]:
        """Label and frequency [rad/s] of the mode involved, at ``pt``."""
        rep = pt.report(ev)
        m = max(rep.modes, key=lambda m: m.growth_rate)
        return m.label, float(m.frequency)


class _StiffnessEigenvalue(_Indicator):
    """``kappa`` of ``K v = kappa M v``, the eigenvector tracked by ``|v_ref^T M v|`` from the
    nearest evaluation; without references, the ``k``-th smallest (0-based), which is
    continuous however the eigenvalues reorder (the first bracket of a scan, where the
    eigenvectors at its two ends are too far apart to match)."""

    name = "stiffness_eigenvalue"
    mechanism = "divergence"

    def __init__(self, refs: dict | None = None, k: int = 0):
        super().__init__(refs)
        self.k = k

    def __call__(self, pt):
        if pt.model is None:
            raise _Unrefinable
        V = pt.kvec
        if self.refs:
            ref = self.nearest(pt.value)
            ov = ref @ pt.gyric.mass @ V
            j = int(np.argmax(np.abs(ov)))
        else:
            j, ov = self.k, np.ones(len(pt.kev))
        v = V[:, j] if ov[j] >= 0 else -V[:, j]
        self.picked[pt.value] = v
        if self.refs:
            self.refs[pt.value] = v
        return float(pt.kev[j])

    def carried(self, values):
        """Tracking by eigenvector from what was picked at ``values``."""
        new = super().carried([])
        new.refs = {v: self.picked.get(v, self.refs.get(v)) for v in values
                    if v in self.picked or v in self.refs}
        return new

    def mode(self, pt, ev):
        v = self.picked.get(pt.value)
        if v is None:
            self(pt)
            v = self.picked[pt.value]
        part = participation(v, pt.gyric.mass)
        return coordinate_label(pt.gyric.coordinates[int(np.argmax(part))]), 0.0


class _MaxReal(_Indicator):
    """The largest real part of the spectrum [rad/s]."""

    name = "max_real"
    mechanism = "flutter"

    def __call__(self, pt):
        if pt.model is None:
            raise _Unrefinable
        return float(np.max(pt.w.real))


class _KreinDiscriminant(_Indicator):
    """``Re (lambda_1 - lambda_2)^2`` of the pair colliding near ``i w_ref``."""

    name = "discriminant"
    mechanism = "krein_collision"

    def __call__(self, pt):
        if pt.model is None:
            raise _Unrefinable
        w_ref = self.nearest(pt.value)
        up = np.flatnonzero(pt.w.imag > 0)
        if len(up) < 2:
            raise _Unrefinable
        d = np.abs(pt.w[up] - 1j * w_ref)
        order = up[np.argsort(d)]
        j1 = int(order[0])
        rest = [int(j) for j in order[1:]]
        if pt.w[j1].real > pt.res[j1]:  # off the axis: its mirror -conj(lambda) is the pair
            target = -np.conj(pt.w[j1])
            j2 = min(rest, key=lambda j: abs(pt.w[j] - target))
        else:
            j2 = rest[0]
            if pt.w[j2].real <= pt.res[j2]:  # both on the axis: opposite Krein signatures
                s1 = self._krein(pt, j1)
                if self._krein(pt, j2) == s1:
                    opposite = [j for j in rest if pt.w[j].real <= pt.res[j]
                                and self._krein(pt, j) == -s1]
                    if opposite:
                        j2 = opposite[0]
        self.refs[pt.value] = 0.5 * float(pt.w[j1].imag + pt.w[j2].imag)
        self.picked[pt.value] = (j1, j2)
        return float(((pt.w[j1] - pt.w[j2]) ** 2).real)

    @staticmethod
    def _krein(pt, j) -> int:
        u = pt.X[: pt.n, j]
        return int(np.sign(krein_energy(u, pt.Gm, float(pt.w[j].imag))))

    def mode(self, pt, ev):
        rep = pt.report(ev)
        w_ref = self.refs.get(pt.value, self.nearest(pt.value))
        m = min(rep.modes, key=lambda m: abs(m.frequency - w_ref))
        return m.label, float(w_ref)


class _MinTension(_Indicator):
    """The smallest tether tension [N] (two-sided law beyond the slack point)."""

    name = "min_tension"
    mechanism = "equilibrium_lost"

    def __call__(self, pt):
        if pt.tensions is None:
            raise _Unrefinable
        j = int(np.argmin(pt.tensions))
        self.picked[pt.value] = j
        return float(pt.tensions[j])

    def mode(self, pt, ev):
        j = self.picked.get(pt.value)
        if j is None:
            j = int(np.argmin(pt.tensions))
        name = pt.tether_names[j] if pt.tether_names else f"tether {j}"
        return f"tether {name}", 0.0


def _candidates(ev: _Evaluator, a: float, b: float) -> list[_Indicator]:
    """The indicators that may explain a verdict change between ``a`` and ``b``, in order."""
    pa, pb = ev(a), ev(b)
    if pa.model is None or pb.model is None:
        if (pa.model is None) != (pb.model is None):
            bad = pa if pa.model is None else pb
            if isinstance(bad.error, SlackTetherError) and bad.tensions is not None:
                return [_MinTension()]
        return []
    out: list[_Indicator] = []
    # divergence: stiffness eigenvalues, matched across the bracket by their eigenvectors
    from scipy.optimize import linear_sum_assignment

    Mb = pb.gyric.mass
    scale = np.sqrt(np.einsum("ij,ik,kj->j", pa.kvec, Mb, pa.kvec))
    ov = np.abs(pa.kvec.T @ Mb @ pb.kvec) / scale[:, None]  # cosines in the metric of M_b
    rows, cols = linear_sum_assignment(-ov)
    for i, j in zip(rows, cols, strict=True):
        if pa.kev[i] * pb.kev[j] < 0 and ov[i, j] >= _MATCH:
            va = pa.kvec[:, i]
            vb = pb.kvec[:, j] if va @ Mb @ pb.kvec[:, j] >= 0 else -pb.kvec[:, j]
            out.append(_StiffnessEigenvalue({a: va, b: vb}))
    na, nb = int(np.sum(pa.kev < 0)), int(np.sum(pb.kev < 0))
    if na != nb:
        out.append(_StiffnessEigenvalue(k=min(na, nb)))
    unstable = [p for p in (pa, pb) if p.report(ev).verdict == "unstable"]
    if unstable:
        if not (pa.undamped and pb.undamped):
            out.append(_MaxReal())
        if pa.undamped and pb.undamped and (pa.gyroscopic or pb.gyroscopic):
            pu = unstable[0]
            j = int(np.argmax(pu.w.real))
            out.append(_KreinDiscriminant({pu.value: abs(float(pu.w[j].imag))}))
    return out


def _mechanism(ev: _Evaluator, a: float, b: float) -> str | None:
    """How the verdict changes between two (close) values: a slack tether (no equilibrium
    on one side), a stiffness eigenvalue through zero, or else a pair leaving the axis."""
    pa, pb = ev(a), ev(b)
    if pa.model is None or pb.model is None:
        return "equilibrium_lost"
    if int(np.sum(pa.kev < 0)) != int(np.sum(pb.kev < 0)):
        return "divergence"
    if "unstable" not in (pa.report(ev).verdict, pb.report(ev).verdict):
        return None
    return "krein_collision" if pa.undamped and pb.undamped else "flutter"


# ---------------------------------------------------------------------------------------
# crossings
# ---------------------------------------------------------------------------------------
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
class _Root:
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


def _solve(ev: _Evaluator, ind: _Indicator, a: float, b: float, rtol: float,
           atol: float) -> _Root | None:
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
            raise _Unrefinable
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
            return _Root(x, x, x, 0.0, 0.0, seen)
        state.update(sa=math.copysign(1.0, fa), scale=min(abs(fa), abs(fb)))
        x = brentq(f, a, b, xtol=atol, rtol=rtol, maxiter=200)
    except _Unrefinable:
        return None
    except _Jump:
        lo, hi = _tightest(seen, state["sa"])
        return _Root(0.5 * (lo + hi), lo, hi, seen[lo], seen[hi], seen, continuous=False)
    sa = math.copysign(1.0, fa)
    left = [p for p, v in seen.items() if p <= x and math.copysign(1.0, v) == sa]
    right = [p for p, v in seen.items() if p >= x and math.copysign(1.0, v) != sa]
    if not left or not right:
        return None
    lo, hi = max(left), min(right)
    jump = max(abs(seen[lo]), abs(seen[hi])) > _CONTINUITY * max(abs(fa), abs(fb))
    return _Root(float(x), lo, hi, seen[lo], seen[hi], seen, continuous=not jump)


class _Search:
    """The crossings of one evaluator's family between bracket ends (recursive)."""

    def __init__(self, ev: _Evaluator, rtol: float, atol: float):
        self.ev, self.rtol, self.atol = ev, rtol, atol
        self.found: list[tuple[Crossing, _Indicator, _Root]] = []

    def locate(self, a: float, b: float, depth: int = 0, splits: int = 0) -> list[Crossing]:
        """The crossings between ``a`` and ``b`` (verdicts differing at the two)."""
        ev = self.ev
        va, vb = ev.verdict(a), ev.verdict(b)
        if va == vb:
            return []
        start = ev.evaluations
        if depth > _MAX_DEPTH:
            return self.unrefined(a, b, depth, _MAX_SPLITS, start)
        for ind in _candidates(ev, a, b):
            root = _solve(ev, ind, a, b, self.rtol, self.atol)
            if root is None:
                continue
            if not root.continuous:  # a jump: bracketed, at the bracket the search reached
                lo_v, hi_v = ev.verdict(root.lo), ev.verdict(root.hi)
                if lo_v == hi_v:
                    continue
                c = Crossing(root.value, (root.lo, root.hi), False,
                             _mechanism(ev, root.lo, root.hi), lo_v, hi_v, "", float("nan"),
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
                             _mechanism(ev, root.lo, root.hi) or ind.mechanism, lo_v, hi_v,
                             label, freq, ind.name, ev.evaluations - start)
                mid = [c]
                self.found.append((c, ind, root))
            # what the root leaves unexplained on either side (a root that is no crossing
            # splits the bracket: the verdict change is on one side of it)
            left = self.locate(a, lo_x, depth + 1, splits) if lo_x > a else []
            right = self.locate(hi_x, b, depth + 1, splits) if hi_x < b else []
            return left + mid + right
        return self.unrefined(a, b, depth, splits, start)

    def settle(self, root: _Root, x: float, limit: float) -> tuple[float, str]:
        """The verdict beside a root, outside the band where the eigenvalues do not resolve
        it: a bracket end within ``rtol`` of the root can read ``drift`` (next to a Krein
        collision the colliding pair is closer than its resolution), a singular stiffness, or
        ``stable`` for a damped system (the crossing mode's decay rate below resolution); then
        points 100, 10^4, ... times as far out are tried, up to ``limit``."""
        ev = self.ev
        v = ev.verdict(x)
        if not _degenerate(ev, x):
            return x, v
        side = math.copysign(1.0, limit - root.value)
        # first the points the root-finder evaluated on that side, nearest first
        for y in sorted((y for y in root.seen if side * (y - x) > 0
                         and side * (limit - y) >= 0), key=lambda y: abs(y - x)):
            if not _degenerate(ev, y):
                return y, ev.verdict(y)
        d = 100.0 * max(abs(x - root.value), self.atol)
        while _degenerate(ev, x) and d < abs(limit - root.value):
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
        mech = _mechanism(ev, a, b)
        pa = ev(a)
        note = (f"no equilibrium at one end ({type(pa.error or ev(b).error).__name__})"
                if mech == "equilibrium_lost" else
                "no continuous indicator changes sign across the bracket")
        return [Crossing(_middle(a, b), (a, b), False, mech, va, vb, "", float("nan"), "",
                         ev.evaluations - start, note)]


def _brackets(ev: _Evaluator, grid, verdicts) -> list[tuple[float, float]]:
    """Consecutive samples whose verdicts differ; a sample that falls on a crossing (its
    verdict degenerate, its two neighbours' different) joins its neighbours' brackets."""
    out = []
    i = 0
    n = len(grid)
    while i < n - 1:
        if (i + 2 < n and verdicts[i] != verdicts[i + 2] and _degenerate(ev, grid[i + 1])
                and not _degenerate(ev, grid[i]) and not _degenerate(ev, grid[i + 2])):
            out.append((float(grid[i]), float(grid[i + 2])))
            i += 2
            continue
        if verdicts[i] != verdicts[i + 1]:
            out.append((float(grid[i]), float(grid[i + 1])))
        i += 1
    return out


def _degenerate(ev: _Evaluator, x: float) -> bool:
    """A verdict that the resolution of the eigenvalues, not the side, may have decided."""
    pt = ev(x)
    if pt.model is None:
        return False
    rep = pt.report(ev)
    return (rep.verdict == "drift" or rep.inertia["stiffness"][1] > 0
            or (rep.verdict == "stable" and not pt.undamped))


def _middle(a: float, b: float) -> float:
    return 0.5 * (a + b)


def _grid(lo: float, hi: float, samples: int, spacing: str) -> np.ndarray:
    if spacing == "auto":
        spacing = "log" if lo > 0 and hi / lo >= 10.0 else "linear"
    if spacing == "log":
        if not lo > 0:
            raise ParameterError("spacing", spacing, "'linear' for bounds that are not positive")
        return np.geomspace(lo, hi, samples)
    if spacing != "linear":
        raise ParameterError("spacing", spacing, "'auto', 'linear' or 'log'")
    return np.linspace(lo, hi, samples)


# ---------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BoundaryResult:
    """The critical values of one parameter inside bounds (:func:`boundary`).

    Attributes
    ----------
    parameter : str
    bounds : (float, float)
    crossings : tuple of Crossing
        In increasing order of value.
    samples : tuple of (float, str)
        The scan: each sampled value and its verdict.
    verdict : str or None
        The verdict throughout the bounds (as sampled) when there is no crossing, else None.
    evaluations : int
        Models evaluated in all (scan and refinement; see the module's notes).
    assessments : int
        Verdicts asked of them.
    rtol : float
    relative : bool
        The values are factors on the design's value(s).
    note : str
        Why a search stopped short of its bounds (:func:`nearest_crossings`).

    Examples
    --------
    >>> import gyricstab as gs
    >>> res = gs.boundary(gs.plate_antenna(length=120.0, width=80.0), "tethers.length",
    ...                   (100.0, 150.0), samples=3)
    >>> res.crossings, res.verdict, res.evaluations
    ((), 'asymptotically_stable', 3)
    >>> print(res)                                     # doctest: +NORMALIZE_WHITESPACE
    tethers.length in [100, 150]: no crossing; asymptotically_stable throughout
    (3 samples, 3 evaluations)
    """

    parameter: str
    bounds: tuple[float, float]
    crossings: tuple[Crossing, ...]
    samples: tuple[tuple[float, str], ...]
    verdict: str | None
    evaluations: int
    assessments: int
    rtol: float
    relative: bool = False
    note: str = ""

    def __str__(self) -> str:
        lo, hi = self.bounds
        head = f"{self.parameter} in [{lo:.6g}, {hi:.6g}]"
        tail = f"({len(self.samples)} samples, {self.evaluations} evaluations)"
        if self.note:
            tail += f"; {self.note}"
        if not self.crossings:
            return f"{head}: no crossing; {self.verdict} throughout {tail}"
        lines = [f"{head}: {len(self.crossings)} crossing(s) {tail}"]
        for c in self.crossings:
            where = (f"{c.value:.10g}" if c.refined
                     else f"in [{c.bracket[0]:.6g}, {c.bracket[1]:.6g}]")
            mode = f", mode {c.mode}" if c.mode else ""
            freq = (f" at {c.frequency:.6g} rad/s" if c.frequency and math.isfinite(c.frequency)
                    else "")
            lines.append(f"  {where}: {c.verdict_below} -> {c.verdict_above} "
                         f"({c.mechanism or 'mechanism unknown'}{mode}{freq}; {c.status}"
                         + (f", {c.note}" if c.note else "") + ")")
        return "\n".join(lines)

    def to_pandas(self):
        """One row a crossing (pandas is imported here)."""
        import pandas as pd

        cols = ["value", "lo", "hi", "status", "mechanism", "verdict_below", "verdict_above",
                "mode", "frequency", "indicator", "evaluations", "note"]
        return pd.DataFrame([c.to_dict() for c in self.crossings], columns=cols)

    def to_dict(self) -> dict:
        """JSON-safe dict."""
        from ..theory.modes import to_jsonable

        return to_jsonable({
            "parameter": self.parameter, "bounds": list(self.bounds),
            "relative": self.relative, "rtol": self.rtol, "verdict": self.verdict,
            "note": self.note,
            "evaluations": self.evaluations, "assessments": self.assessments,
            "samples": [[v, s] for v, s in self.samples],
            "crossings": [c.to_dict() for c in self.crossings],
        })

    def plot(self, ax=None):
        """The verdicts along the parameter (the scan), with the crossings marked.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import gyricstab as gs
        >>> res = gs.boundary(gs.plate_antenna(length=120.0, width=80.0), "tethers.length",
        ...                   (80.0, 150.0))
        >>> res.plot().get_xlabel()
        'tethers.length'
        """
        from .palette import VERDICT_COLORS

        if ax is None:
            import matplotlib.pyplot as plt

            _, ax = plt.subplots(figsize=(7.0, 2.2), layout="constrained")
        cuts = [self.bounds[0], *[c.value for c in self.crossings], self.bounds[1]]
        verdicts = [c.verdict_below for c in self.crossings]
        verdicts.append(self.crossings[-1].verdict_above if self.crossings else
                        (self.verdict or "error"))
        for (x0, x1), v in zip(itertools.pairwise(cuts), verdicts, strict=True):
            ax.axvspan(x0, x1, color=VERDICT_COLORS.get(v, VERDICT_COLORS["error"]), label=v)
        for c in self.crossings:
            ax.axvline(c.value, color="k", lw=1.0, ls="-" if c.refined else ":")
            ax.annotate(f"{c.value:.6g}\n{c.mechanism or '?'}", (c.value, 0.5),
                        xycoords=("data", "axes fraction"), fontsize=8, ha="center",
                        bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.85))
        xs = [v for v, _ in self.samples]
        ax.plot(xs, [0.1] * len(xs), "k|", ms=8)
        ax.set_xlim(*self.bounds)
        ax.set_yticks([])
        ax.set_xlabel(self.parameter)
        handles, labels = ax.get_legend_handles_labels()
        uniq = dict(zip(labels, handles, strict=True))
        ax.legend(uniq.values(), uniq.keys(), fontsize=9, loc="upper left",
                  bbox_to_anchor=(1.01, 1.0), frameon=False)
        return ax


def _check_bounds(bounds, name: str) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in bounds)
    except (TypeError, ValueError):
        raise ParameterError(f"bounds of {name}", bounds, "two numbers (lo, hi)") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ParameterError(f"bounds of {name}", list(bounds), "finite lo < hi")
    return lo, hi


def _check_family_at(build, v: float, name: str, what: str):
    try:
        return build(v)
    except ParameterError as err:
        raise ParameterError(name, v, f"{what} inside the valid range of {name} "
                             f"({err})") from None


def _scan_and_locate(ev: _Evaluator, name: str, lo: float, hi: float, samples: int,
                     spacing: str, rtol: float, atol: float | None, relative: bool,
                     count=None) -> BoundaryResult:
    grid = _grid(lo, hi, samples, spacing)
    verdicts = [ev.verdict(x) for x in grid]
    search = _Search(ev, rtol, atol if atol is not None else rtol * 1e-3 * (hi - lo))
    crossings: list[Crossing] = []
    for x0, x1 in _brackets(ev, grid, verdicts):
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
        Values scanned for verdict changes (at least 2; ``lo`` and ``hi`` included).
    rtol, atol : float
        The critical values are refined until their bracket is narrower than
        ``atol + rtol |value|`` (``atol`` defaults to ``1e-3 rtol (hi - lo)``, for a crossing
        at 0).
    spacing : {"auto", "linear", "log"}
        Of the scan; ``auto``: geometric when ``0 < lo`` and ``hi / lo >= 10``.
    relative : bool
        The values are factors on a design's value (recorded in the result).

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
    if not (isinstance(rtol, float | int) and 4 * np.finfo(float).eps <= rtol < 1):
        raise ParameterError("rtol", rtol, "a relative tolerance in [4 eps, 1)")
    if along is not None:
        name2, values = _check_along(along)
        df = _trace(family, name, lo, hi, name2, values, samples, float(rtol), atol, spacing)
        df.attrs["relative"] = bool(relative)
        return df
    ev = _Evaluator(family)
    return _scan_and_locate(ev, name, lo, hi, samples, spacing, float(rtol), atol,
                            bool(relative))


def _check_samples(samples) -> int:
    if not isinstance(samples, int) or isinstance(samples, bool) or samples < 2:
        raise ParameterError("samples", samples, "an integer >= 2")
    return samples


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
        ``lo < hi``, both inside the parameter's valid range.
    along : (str, sequence of float), optional
        A second parameter (path or derived name) and its values.
    relative : bool
        ``bounds`` (not the ``along`` values) are factors on the design's value(s) of
        ``path``.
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
        As :func:`boundary_of`; ``relative`` marks the values as factors.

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
    ev = _Evaluator(family)
    search = _Search(ev, float(rtol), 0.0)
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


# ---------------------------------------------------------------------------------------
# continuation along a second parameter
# ---------------------------------------------------------------------------------------
@dataclass
class _Branch:
    """One traced boundary curve: its indicator (with what it tracks) and its points."""

    id: int
    ind: _Indicator
    slope: float
    history: list = field(default_factory=list)  # (along value, critical value)
    slopes: list = field(default_factory=list)  # (along value, df/dp there)

    def add(self, u: float, root: _Root, ind: _Indicator) -> None:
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


def _correct(ev: _Evaluator, ind: _Indicator, x0: float, slope: float, lo: float, hi: float,
             rtol: float, atol: float, maxit: int = 8) -> _Root | None:
    """The root of ``ind`` near the prediction ``x0``: Newton with the predicted slope, secant
    steps, and a probe half a tolerance beyond the estimate to close the bracket; Brent's
    method on the bracket if that does not converge in ``maxit`` steps."""
    seen: dict[float, float] = {}

    def f(x):
        v = ind(ev(x))
        if not math.isfinite(v):
            raise _Unrefinable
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
    except _Unrefinable:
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
            or (len(seen) > 2 and end <= _CONTINUITY * scale)):
        return None
    return _Root(float(root), a, b, seen[a], seen[b], seen)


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


def _trace(family2, name: str, lo: float, hi: float, name2: str, values, samples: int,
           rtol: float, atol: float | None, spacing: str):
    """The boundary curve(s) of ``family2(value, along_value)`` through ``values``."""
    import pandas as pd

    atol = atol if atol is not None else rtol * 1e-3 * (hi - lo)
    evaluators: list[_Evaluator] = []
    rows: list[dict] = []
    branches: list[_Branch] = []
    next_id = 0

    def total() -> int:
        return sum(e.evaluations for e in evaluators)

    for u in values:
        ev = _Evaluator(lambda v, _u=u: family2(v, _u))
        evaluators.append(ev)
        lost: list[_Branch] = []
        for br in branches:
            start = total()
            pred = _predict(br.history, u)
            ind = br.ind.carried(list(br.ind.refs))
            root = _correct(ev, ind, pred, br.predicted_slope(u), lo, hi, rtol, atol)
            if root is not None:
                settler = _Search(ev, rtol, atol)
                lo_v = settler.settle(root, root.lo, lo)[1]
                hi_v = settler.settle(root, root.hi, hi)[1]
                if lo_v != hi_v:
                    label, freq = ind.mode(ev(root.hi if hi_v == "unstable" else root.lo), ev)
                    c = Crossing(root.value, (root.lo, root.hi), True,
                                 _mechanism(ev, root.lo, root.hi) or ind.mechanism, lo_v,
                                 hi_v, label, freq, ind.name, total() - start)
                    rows.append(_curve_row(name, name2, u, c, br.id, total() - start))
                    br.add(u, root, ind)
                    continue
            lost.append(br)
        if branches and not lost:
            continue
        # (re)start: a scan at this value; each refined crossing continues the lost branch
        # nearest to it, or starts a new one
        start = total()
        search = _Search(ev, rtol, atol)
        res_rows = []
        grid = _grid(lo, hi, samples, spacing)
        verdicts = [ev.verdict(x) for x in grid]
        found: list[Crossing] = []
        for x0, x1 in _brackets(ev, grid, verdicts):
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


def draw_boundary(curve, ax=None, *, x: str | None = None, y: str | None = None,
                  color: str = "k", label: str | None = "boundary"):
    """Draw a traced boundary (the DataFrame of :func:`boundary` with ``along``) on ``ax``.

    Each branch is a line; refined points are joined, bracketed ones drawn as vertical bars
    over their bracket.  The default axes are the curve's own: ``x`` the second parameter
    (``attrs["along"]``), ``y`` the traced one (``attrs["path"]``); a stability map drawn with
    the two the other way round passes ``x`` and ``y`` to match.

    Parameters
    ----------
    curve : pandas.DataFrame
    ax : matplotlib Axes, optional
        New Axes when None.
    x, y : str, optional
        Columns for the horizontal and vertical axes.
    color : str
    label : str or None
        Legend label of the first branch.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> import gyricstab as gs
    >>> df = gs.boundary(gs.plate_antenna(length=120.0, width=80.0), "tethers.length",
    ...                  (80.0, 150.0), along=("orbit.rate", np.linspace(0.5, 2.0, 4)))
    >>> ax = draw_boundary(df)
    >>> ax.get_xlabel(), ax.get_ylabel(), len(ax.lines)
    ('orbit.rate', 'tethers.length', 1)
    """
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7.0, 5.0), layout="constrained")
    x = x or curve.attrs.get("along")
    y = y or curve.attrs.get("path")
    path = curve.attrs.get("path")
    first = True
    for _, grp in curve.groupby("branch", sort=True):
        ok = grp[grp["status"] == "refined"]
        ax.plot(ok[x], ok[y], "-", color=color, lw=1.5, label=label if first else None)
        first = False
        br = grp[grp["status"] == "bracketed"]
        for _, row in br.iterrows():
            if x == path:
                ax.plot([row["lo"], row["hi"]], [row[y]] * 2, "-", color=color, lw=3)
            else:
                ax.plot([row[x]] * 2, [row["lo"], row["hi"]], "-", color=color, lw=3)
    if not ax.get_xlabel():
        ax.set_xlabel(x)
    if not ax.get_ylabel():
        ax.set_ylabel(y)
    return ax
