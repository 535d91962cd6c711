"""Stability margins of one design: how far each parameter is from a critical value, and
how the least damped modes move with it.

One job: :func:`margins` answers "how far is my design from instability, and what moves it
there?" for one system.  Per parameter (each tether group's stiffness, length and damping,
the end masses, the body's principal moments, the orbit rate or altitude:
:func:`~gyricstab.analysis.parameters.margin_parameters`, or the ones asked for) it finds the
nearest critical values below and above the design, as factors on the design's value
(:func:`~gyricstab.analysis.boundary.nearest_crossings`: a geometric scan outward to
``1/span`` and ``span``, then the refinement of :mod:`gyricstab.analysis.boundary`), with
the mechanism and the mode; and the sensitivities ``d lambda / d ln p`` and
``d zeta / d ln p`` of the least damped modes, the equilibrium's own dependence on the
parameter included (:mod:`gyricstab.analysis.sensitivity`).

Examples
--------
>>> import gyricstab as gs
>>> rep = gs.margins(gs.plate_antenna(length=120.0, width=80.0), ["tethers.length"])
>>> m = rep.margins[0]
>>> round(m.below.value, 6), m.below.mechanism, m.above is None
(0.30053..., 'divergence', True)
>>> round(m.relative_below, 4), round(m.critical_below, 4)      # -70 %, at 90.16 m
(-0.6995, 90.159)
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..model.system import require_system
from ..model.values import integer_in
from ..theory.stability import assess
from .boundary import nearest_crossings
from .crossings import Crossing
from .linearize import linearize
from .parameters import Parameter, margin_parameters, parameter
from .sensitivity import Sensitivity, least_damped, sensitivities

__all__ = ["MAX_SPAN", "Margin", "MarginsReport", "margins"]

#: The widest search (``span``): each side to a millionth and a million times the design.
#: Far beyond any design margin, and with the design's values within the documented range
#: (:data:`~gyricstab.model.values.MAX_MAGNITUDE`) the searched values stay finite; a span of
#: 1e300 went beyond that range and reported a wrong edge of validity.
MAX_SPAN = 1e6


@dataclass(frozen=True)
class Margin:
    """The nearest critical values of one parameter, below and above the design.

    Attributes
    ----------
    parameter : str
    base : float or None
        The design's value when it is one number (the critical values are then
        ``factor * base``).
    unit : str
    below, above : Crossing or None
        The nearest crossing on each side (its ``value`` a factor on the design's value), or
        None when there is none in the range searched.
    searched : (float, float)
        The factors searched (narrower than ``(1/span, span)`` where the parameter's valid
        range ends first).
    note : str
        Where a side's search stopped early, and why.
    evaluations : int

    Examples
    --------
    >>> m = Margin("tethers.length", 300.0, "m", None, None, (0.1, 10.0), "", 17)
    >>> m.relative_below, m.nearest
    (None, None)
    """

    parameter: str
    base: float | None
    unit: str
    below: Crossing | None
    above: Crossing | None
    searched: tuple[float, float]
    note: str
    evaluations: int

    @property
    def relative_below(self) -> float | None:
        """``factor - 1`` of the crossing below (negative), or None."""
        return None if self.below is None else self.below.value - 1.0

    @property
    def relative_above(self) -> float | None:
        """``factor - 1`` of the crossing above (positive), or None."""
        return None if self.above is None else self.above.value - 1.0

    @property
    def critical_below(self) -> float | None:
        """The parameter's own critical value below (None without crossing or base)."""
        return None if self.below is None or self.base is None else self.below.value * self.base

    @property
    def critical_above(self) -> float | None:
        """The parameter's own critical value above (None without crossing or base)."""
        return None if self.above is None or self.base is None else self.above.value * self.base

    @property
    def nearest(self) -> float | None:
        """The smaller ``|ln factor|`` of the two crossings (None when neither is found)."""
        sides = [abs(math.log(c.value)) for c in (self.below, self.above)
                 if c is not None and c.value > 0]
        return min(sides) if sides else None


@dataclass(frozen=True)
class MarginsReport:
    """Result of :func:`margins`.

    Attributes
    ----------
    system : str
        The design's name.
    verdict : str
        The design's verdict.
    margins : tuple of Margin
        One per parameter, in the order asked.
    sensitivities : tuple of Sensitivity
        Per parameter and least damped mode: ``derivative`` is ``d lambda / d s`` for the
        factor ``s`` on the parameter, i.e. ``p d lambda / dp``.
    modes : tuple of Mode
        The least damped modes of the design.
    span : float
    evaluations : int
        Models evaluated by the searches (see :mod:`gyricstab.analysis.boundary`).
    assessments : int

    Examples
    --------
    >>> import gyricstab as gs
    >>> rep = gs.margins(gs.plate_antenna(length=120.0, width=80.0), ["orbit.rate"],
    ...                  modes=1)
    >>> print(rep)
    margins of 'plate antenna' (asymptotically_stable), factors searched 1/10 .. 10:
      parameter   design   below           above
      orbit.rate  1 rad/s  none (<= x0.1)  x7.90377 (+690.4 %, divergence, roll)
    sensitivities of the least damped modes (per 100 % change of the parameter: d/d ln p):
      parameter   mode  lambda [rad/s]           d lambda                 d zeta
      orbit.rate  roll  -7.4958e-06+1.9742e+00j  -3.0392e-05+1.9743e+00j  +1.1598e-05
    (24 evaluations, 19 assessments)
    >>> rep.to_pandas()[["parameter", "above_factor", "above_mechanism"]].values.tolist()
    [['orbit.rate', 7.90377..., 'divergence']]
    """

    system: str
    verdict: str
    margins: tuple[Margin, ...]
    sensitivities: tuple[Sensitivity, ...]
    modes: tuple
    span: float
    evaluations: int
    assessments: int

    def __str__(self) -> str:
        lines = [f"margins of {self.system!r} ({self.verdict}), factors searched "
                 f"1/{self.span:g} .. {self.span:g}:"]
        rows = [("parameter", "design", "below", "above")]
        for m in self.margins:
            design = "x1" if m.base is None else f"{m.base:.6g} {m.unit}".strip()
            rows.append((m.parameter, design, _side(m.below, m.searched[0], "<="),
                         _side(m.above, m.searched[1], ">=")))
        widths = [max(len(r[i]) for r in rows) for i in range(3)]
        for r in rows:
            lines.append("  " + "  ".join(c.ljust(w) for c, w in zip(r[:3], widths,
                                                                     strict=True)) + "  " + r[3])
        notes = [f"  {m.parameter}: {m.note}" for m in self.margins if m.note]
        if notes:
            lines += ["notes:", *notes]
        if self.sensitivities:
            lines.append("sensitivities of the least damped modes (per 100 % change of the "
                         "parameter: d/d ln p):")
            head = ("parameter", "mode", "lambda [rad/s]", "d lambda", "d zeta")
            srows = [head]
            for s in self.sensitivities:
                srows.append((s.parameter, s.mode, _cx(s.eigenvalue), _cx(s.relative),
                              f"{s.d_damping_ratio:+.4e}"))
            widths = [max(len(r[i]) for r in srows) for i in range(5)]
            for r in srows:
                lines.append("  " + "  ".join(c.ljust(w) for c, w in zip(r, widths,
                                                                         strict=True)).rstrip())
        lines.append(f"({self.evaluations} evaluations, {self.assessments} assessments)")
        return "\n".join(lines)

    def to_pandas(self, table: str = "margins"):
        """``"margins"``: one row a parameter; ``"sensitivities"``: one row a parameter and
        mode.  pandas is imported here."""
        import pandas as pd

        if table == "sensitivities":
            rows = [{"parameter": s.parameter, "mode": s.mode, "eigenvalue": s.eigenvalue,
                     "dlambda_dlnp": s.relative, "dgrowth_dlnp": s.relative.real,
                     "dfrequency_dlnp": s.relative.imag, "damping_ratio": s.damping_ratio,
                     "dzeta_dlnp": s.d_damping_ratio, "separation": s.separation}
                    for s in self.sensitivities]
            return pd.DataFrame(rows)
        if table != "margins":
            raise ValueError(f"table = {table!r}: expected 'margins' or 'sensitivities'")
        rows = []
        for m in self.margins:
            row = {"parameter": m.parameter, "base": m.base, "unit": m.unit}
            for side, c in (("below", m.below), ("above", m.above)):
                row[f"{side}_factor"] = c.value if c else np.nan
                row[f"{side}_value"] = (c.value * m.base if c and m.base is not None
                                        else np.nan)
                row[f"{side}_relative"] = c.value - 1.0 if c else np.nan
                row[f"{side}_mechanism"] = c.mechanism if c else None
                row[f"{side}_mode"] = c.mode if c else None
                row[f"{side}_status"] = c.status if c else None
                row[f"{side}_verdict"] = ((c.verdict_below if side == "below"
                                           else c.verdict_above) if c else None)
            row["searched_lo"], row["searched_hi"] = m.searched
            row["note"] = m.note
            row["evaluations"] = m.evaluations
            rows.append(row)
        return pd.DataFrame(rows)

    def to_dict(self) -> dict:
        """JSON-safe dict."""
        from ..theory.modes import to_jsonable

        return to_jsonable({
            "system": self.system, "verdict": self.verdict, "span": self.span,
            "evaluations": self.evaluations, "assessments": self.assessments,
            "margins": [{"parameter": m.parameter, "base": m.base, "unit": m.unit,
                         "below": m.below.to_dict() if m.below else None,
                         "above": m.above.to_dict() if m.above else None,
                         "searched": list(m.searched), "note": m.note,
                         "evaluations": m.evaluations} for m in self.margins],
            "sensitivities": [s.to_dict() for s in self.sensitivities],
            "modes": [mo.to_dict() for mo in self.modes],
        })

    def plot(self, ax=None):
        """A tornado chart of the margins: per parameter a bar from the design (factor 1) to
        the nearest critical factor on each side (log axis), coloured by mechanism; a grey
        bar to the end of the range searched where there is none.  The parameter nearest a
        crossing is on top.  Returns the Axes.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import gyricstab as gs
        >>> rep = gs.margins(gs.plate_antenna(length=120.0, width=80.0),
        ...                  ["tethers.length", "orbit.rate"], modes=1)
        >>> ax = rep.plot()
        >>> [t.get_text() for t in ax.get_yticklabels()]
        ['orbit.rate', 'tethers.length']
        """
        import matplotlib.pyplot as plt
        from matplotlib.patches import Patch

        if ax is None:
            _, ax = plt.subplots(figsize=(7.5, 0.45 * len(self.margins) + 1.5),
                                 layout="constrained")
        colors = {"divergence": "#D55E00", "flutter": "#E69F00", "krein_collision": "#0072B2",
                  "equilibrium_lost": "#CC79A7", None: "#636363"}  # Okabe-Ito
        order = sorted(self.margins, key=lambda m: -(m.nearest if m.nearest is not None
                                                    else np.inf))
        used = set()
        for y, m in enumerate(order):
            for c, limit in ((m.below, m.searched[0]), (m.above, m.searched[1])):
                if c is not None:
                    x, color = c.value, colors.get(c.mechanism, colors[None])
                    used.add(c.mechanism)
                    hatch = None if c.refined else "//"
                else:
                    x, color, hatch = limit, "#e0e0e0", None
                left, width = min(1.0, x), abs(x - 1.0)
                ax.barh(y, width, left=left, height=0.6, color=color, hatch=hatch,
                        edgecolor="k" if c is not None else "none", linewidth=0.5)
                if c is not None:
                    ax.annotate(f"x{c.value:.4g}", (x, y), fontsize=8, va="center",
                                ha="right" if x < 1 else "left",
                                xytext=(-3 if x < 1 else 3, 0), textcoords="offset points")
        ax.set_xscale("log")
        ax.axvline(1.0, color="k", lw=1.0)
        ax.set_yticks(range(len(order)), [m.parameter for m in order])
        ax.set_xlabel("critical value / design value")
        ax.set_title(f"{self.system}: {self.verdict}", fontsize="medium")
        handles = [Patch(facecolor=colors.get(k, colors[None]), edgecolor="k", label=str(k))
                   for k in colors if k in used]
        handles.append(Patch(facecolor="#e0e0e0", label="none in the range searched"))
        ax.legend(handles=handles, fontsize=9, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  frameon=False)
        return ax


def _side(c: Crossing | None, limit: float, rel: str) -> str:
    if c is None:
        return f"none ({rel} x{limit:.4g})"
    pct = 100.0 * (c.value - 1.0)
    where = f"x{c.value:.6g}" if c.refined else f"x[{c.bracket[0]:.4g}, {c.bracket[1]:.4g}]"
    mode = f", {c.mode}" if c.mode else ""
    return f"{where} ({pct:+.1f} %, {c.mechanism or 'mechanism unknown'}{mode})"


def _cx(z: complex) -> str:
    return f"{z.real:+.4e}{z.imag:+.4e}j"


def margins(system, paths=None, *, span: float = 10.0, samples: int = 8, modes: int = 3,
            rtol: float = 1e-8) -> MarginsReport:
    """How far each parameter of a design is from a critical value, and which way.

    Parameters
    ----------
    system : TetheredSystem
        The design (it must have an equilibrium).
    paths : str, Parameter, or sequence of them, optional
        The parameters: paths of :mod:`gyricstab.model.paths` or derived names of
        :func:`~gyricstab.analysis.parameters.parameter` (``P1-tethers.stiffness``,
        ``body.I2``, ...), each as a factor on the design's value(s); a single path is one
        parameter.  Default: :func:`~gyricstab.analysis.parameters.margin_parameters`.
    span : float
        Each side is searched to ``1/span`` and ``span`` times the design's value:
        ``1 < span <= MAX_SPAN`` (:data:`MAX_SPAN`, 1e6).
    samples : int
        Scan steps per side (2 to 10000).
    modes : int
        How many of the least damped modes get sensitivities: an integer >= 0 (0: none).
    rtol : float
        Of the critical values, in ``[4 eps, 1)``.

    Returns
    -------
    MarginsReport

    Raises
    ------
    ParameterError
        An unknown path, or a parameter that cannot be scaled.
    EquilibriumError, ConvergenceError
        The design has no equilibrium.

    Examples
    --------
    >>> import gyricstab as gs
    >>> rep = gs.margins(gs.plate_antenna(length=120.0, width=80.0), ["body.I1"], modes=1)
    >>> m = rep.margins[0]
    >>> m.above.value, m.above.mechanism, m.above.mode       # I1 up to I2: k3 = 0
    (2.25, 'divergence', 'yaw')
    >>> m.below is None, m.note    # a thin plate: I3 = I1 + I2 already
    (True, 'valid only up to 0.999997 below (body.inertia: expected principal moments obeying
    the triangle inequality)')
    >>> s = rep.sensitivities[0]
    >>> s.mode, bool(s.relative.imag < 0)    # more roll inertia, a slower roll mode
    ('roll', True)
    """
    system = require_system(system)
    # NaN fails the comparison too; an int beyond the float range is too large
    if (isinstance(span, bool | np.bool_) or not isinstance(span, numbers.Real)
            or not 1.0 < min(span, 2 * MAX_SPAN) <= MAX_SPAN):
        raise ParameterError("span", span, f"a number 1 < span <= {MAX_SPAN:g}")
    modes = integer_in("modes", modes, 0, expected="an integer >= 0 (0: no sensitivities)")
    if isinstance(paths, str | Parameter):
        paths = [paths]
    elif paths is not None:
        try:
            paths = list(paths)
        except TypeError:
            raise ParameterError("paths", paths, "a parameter path, or a list of them") from None
    params = (margin_parameters(system) if paths is None
              else [parameter(system, p, relative=True) for p in paths])
    lin = linearize(system)
    report = assess(lin)
    chosen = least_damped(report, modes) if modes else []
    out, sens = [], []
    evaluations = assessments = 0
    for par in params:
        below, above = nearest_crossings(par.build, 1.0, span, name=par.name,
                                         samples=samples, rtol=rtol)
        evaluations += below.evaluations + above.evaluations
        assessments += above.assessments
        notes = "; ".join(n for n in (below.note, above.note) if n)
        out.append(Margin(par.name, par.base, par.unit,
                          below.crossings[0] if below.crossings else None,
                          above.crossings[0] if above.crossings else None,
                          (below.bounds[0], above.bounds[1]), notes,
                          below.evaluations + above.evaluations))
        if chosen:
            sens += sensitivities(system, par, modes=chosen, lin=lin, report=report)
    return MarginsReport(system.name, report.verdict, tuple(out), tuple(sens), tuple(chosen),
                         float(span), evaluations, assessments)
