"""The result of a search for the critical values of one parameter.

One job: :class:`BoundaryResult` (the crossings inside bounds, the scan, the counts of
evaluations), with ``str()``, ``to_pandas()``, ``to_dict()`` and ``plot()``.

Examples
--------
>>> r = BoundaryResult("p", (0.0, 1.0), (), ((0.0, "stable"), (1.0, "stable")), "stable",
...                    2, 2, 1e-8)
>>> print(r)
p in [0, 1]: no crossing; stable throughout (2 samples, 2 evaluations)
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from .crossings import Crossing

__all__ = ["BoundaryResult"]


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
