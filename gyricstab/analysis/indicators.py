"""The evaluations of a family of models, and the continuous indicators of a crossing.

One job: evaluate a model at one parameter value once (:class:`Evaluator`, a cache: the
system built, its equilibrium and Eq. 54, the stiffness pencil and the state matrix solved,
the verdict on request), and say, between two values whose verdicts differ, which continuous
functions of the parameter may change sign there (:func:`candidates`) and how the verdict
changes (:func:`mechanism_between`):

* :class:`StiffnessEigenvalue` (divergence): the eigenvalue ``kappa`` of ``K v = kappa M v``
  that changes sign, tracked by its eigenvector;
* :class:`MaxReal` (flutter, with damping): the largest real part of the spectrum;
* :class:`KreinDiscriminant` (Krein collision, undamped and gyroscopic): ``Re (l1 - l2)^2``
  of the colliding pair;
* :class:`MinTension` (equilibrium lost): the smallest tether tension by the two-sided law.

Examples
--------
>>> import numpy as np
>>> import gyricstab as gs
>>> J = np.array([[0.0, 1.0], [-1.0, 0.0]])
>>> ev = Evaluator(lambda g: gs.GyricSystem(np.eye(2), g * J, np.zeros((2, 2)),
...                                         np.diag([-1.0, -4.0])))
>>> ev.verdict(2.0), ev.verdict(4.0), ev.evaluations
('unstable', 'stable', 2)
>>> [type(i).__name__ for i in candidates(ev, 2.0, 4.0)]
['KreinDiscriminant']
>>> mechanism_between(ev, 2.0, 4.0)
'krein_collision'
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np

from ..core.arrays import SystemArrays
from ..core.eq53 import solve_equilibrium
from ..errors import ConvergenceError, EquilibriumError, MatrixError, SlackTetherError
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
    "MODEL_ERROR",
    "NO_EQUILIBRIUM",
    "Evaluator",
    "Indicator",
    "KreinDiscriminant",
    "MaxReal",
    "MinTension",
    "Point",
    "StiffnessEigenvalue",
    "Unrefinable",
    "candidates",
    "degenerate",
    "evaluate",
    "mechanism_between",
]

#: How a verdict can change at a crossing.
MECHANISMS = ("divergence", "flutter", "krein_collision", "equilibrium_lost")

#: The verdict of a parameter value where the model has no equilibrium.
NO_EQUILIBRIUM = "no_equilibrium"

#: The verdict of a parameter value whose equilibrium gives no valid model (the sweep's
#: ``error``: e.g. a mass matrix too ill-conditioned to be told positive definite).
MODEL_ERROR = "error"

_MATCH = 0.95  # eigenvector cosine that matches stiffness modes across a bracket


class Point:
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
    """The tensions (system order) of the equilibrium by the two-sided tension law, or None.

    The relative equilibrium (:func:`~gyricstab.core.eq53.solve_equilibrium`): at the nadir
    attitude for an aligned design, tilted for one without the symmetry, so that the
    smallest tension is continuous across the slack point either way."""
    arrays = SystemArrays.from_system(system)
    guess = np.array([system.p1.position, system.p2.position])
    sol = solve_equilibrium(arrays, guess)
    if not bool(np.all(sol.converged)):
        return None
    return arrays.in_system_order(np.asarray(sol.tensions))


def evaluate(value: float, obj) -> Point:
    """The :class:`Point` of what a family returned at ``value``."""
    if isinstance(obj, TetheredSystem):
        names = tuple(t.name for t in obj.tethers)
        try:
            lin = linearize(obj)
        except SlackTetherError as err:
            return Point(value, None, err, _slack_tensions(obj), names)
        except (EquilibriumError, ConvergenceError) as err:
            return Point(value, None, err, None, names)
        try:
            return Point(value, lin, None, lin.equilibrium.tensions, names)
        except MatrixError as err:  # Eq. 54 that is no valid gyric system: an error point
            return Point(value, None, err, lin.equilibrium.tensions, names)
    if isinstance(obj, GyricSystem) or hasattr(obj, "to_gyric"):
        tensions = getattr(getattr(obj, "equilibrium", None), "tensions", None)
        names = getattr(getattr(obj, "equilibrium", None), "tether_names", ())
        return Point(value, obj, None, tensions, names)
    raise TypeError(f"the family returned {type(obj).__name__}; expected a TetheredSystem, a "
                    "LinearizedSystem or a GyricSystem")


class Evaluator:
    """The family's points, evaluated once each (a cache keyed by the parameter value)."""

    def __init__(self, family: Callable[[float], object]):
        self.family = family
        self.points: dict[float, Point] = {}
        self.assessments = 0

    @property
    def evaluations(self) -> int:
        return len(self.points)

    def __call__(self, value: float) -> Point:
        value = float(value)
        pt = self.points.get(value)
        if pt is None:
            pt = evaluate(value, self.family(value))
            self.points[value] = pt
        return pt

    def verdict(self, value: float) -> str:
        pt = self(value)
        if pt.model is None:
            return NO_EQUILIBRIUM if isinstance(pt.error, EquilibriumError | ConvergenceError) \
                else MODEL_ERROR
        return pt.report(self).verdict


# ---------------------------------------------------------------------------------------
# indicators
# ---------------------------------------------------------------------------------------
class Unrefinable(Exception):
    """The indicator has no value at a point (e.g. no equilibrium, no tensions)."""


class Indicator:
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

    def __call__(self, pt: Point) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def carried(self, values) -> Indicator:
        """A fresh indicator of the same kind, tracking from what was picked at ``values``."""
        new = type(self).__new__(type(self))
        new.__dict__.update(self.__dict__)
        new.refs = {v: self.refs[v] for v in values if v in self.refs}
        new.picked = {}
        return new

    def mode(self, pt: Point, ev) -> tuple[str, float]:
        """Label and frequency [rad/s] of the mode involved, at ``pt``."""
        rep = pt.report(ev)
        m = max(rep.modes, key=lambda m: m.growth_rate)
        return m.label, float(m.frequency)


class StiffnessEigenvalue(Indicator):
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
            raise Unrefinable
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


class MaxReal(Indicator):
    """The largest real part of the spectrum [rad/s]."""

    name = "max_real"
    mechanism = "flutter"

    def __call__(self, pt):
        if pt.model is None:
            raise Unrefinable
        return float(np.max(pt.w.real))


class KreinDiscriminant(Indicator):
    """``Re (lambda_1 - lambda_2)^2`` of the pair colliding near ``i w_ref``."""

    name = "discriminant"
    mechanism = "krein_collision"

    def __call__(self, pt):
        if pt.model is None:
            raise Unrefinable
        w_ref = self.nearest(pt.value)
        up = np.flatnonzero(pt.w.imag > 0)
        if len(up) < 2:
            raise Unrefinable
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


class MinTension(Indicator):
    """The smallest tether tension [N] (two-sided law beyond the slack point)."""

    name = "min_tension"
    mechanism = "equilibrium_lost"

    def __call__(self, pt):
        if pt.tensions is None:
            raise Unrefinable
        j = int(np.argmin(pt.tensions))
        self.picked[pt.value] = j
        return float(pt.tensions[j])

    def mode(self, pt, ev):
        j = self.picked.get(pt.value)
        if j is None:
            j = int(np.argmin(pt.tensions))
        name = pt.tether_names[j] if pt.tether_names else f"tether {j}"
        return f"tether {name}", 0.0


def candidates(ev: Evaluator, a: float, b: float) -> list[Indicator]:
    """The indicators that may explain a verdict change between ``a`` and ``b``, in order."""
    pa, pb = ev(a), ev(b)
    if pa.model is None or pb.model is None:
        if (pa.model is None) != (pb.model is None):
            bad = pa if pa.model is None else pb
            if isinstance(bad.error, SlackTetherError) and bad.tensions is not None:
                return [MinTension()]
        return []
    out: list[Indicator] = []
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
            out.append(StiffnessEigenvalue({a: va, b: vb}))
    na, nb = int(np.sum(pa.kev < 0)), int(np.sum(pb.kev < 0))
    if na != nb:
        out.append(StiffnessEigenvalue(k=min(na, nb)))
    unstable = [p for p in (pa, pb) if p.report(ev).verdict == "unstable"]
    if unstable:
        if not (pa.undamped and pb.undamped):
            out.append(MaxReal())
        if pa.undamped and pb.undamped and (pa.gyroscopic or pb.gyroscopic):
            pu = unstable[0]
            j = int(np.argmax(pu.w.real))
            out.append(KreinDiscriminant({pu.value: abs(float(pu.w[j].imag))}))
    return out


def mechanism_between(ev: Evaluator, a: float, b: float) -> str | None:
    """How the verdict changes between two (close) values: a slack tether (no equilibrium
    on one side), a stiffness eigenvalue through zero, or else a pair leaving the axis."""
    pa, pb = ev(a), ev(b)
    if pa.model is None or pb.model is None:
        lost = [p for p in (pa, pb) if p.model is None]
        if all(isinstance(p.error, EquilibriumError | ConvergenceError) for p in lost):
            return "equilibrium_lost"
        return None  # no valid model on one side: the mechanism cannot be told
    if int(np.sum(pa.kev < 0)) != int(np.sum(pb.kev < 0)):
        return "divergence"
    if "unstable" not in (pa.report(ev).verdict, pb.report(ev).verdict):
        return None
    return "krein_collision" if pa.undamped and pb.undamped else "flutter"



def degenerate(ev: Evaluator, x: float) -> bool:
    """A verdict that the resolution of the eigenvalues, not the side, may have decided."""
    pt = ev(x)
    if pt.model is None:
        return False
    rep = pt.report(ev)
    return (rep.verdict == "drift" or rep.inertia["stiffness"][1] > 0
            or (rep.verdict == "stable" and not pt.undamped))
