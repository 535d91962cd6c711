"""The charts' colours and words for verdicts and statuses (one place for every chart).

One job: the palette.  The sweep charts (:mod:`gyricstab.analysis.plotting`) and the reports'
``plot()`` methods (a boundary scan, ...) take their colours from here, so that a verdict has
one colour everywhere, and neither imports the other for it.

Examples
--------
>>> VERDICT_COLORS["unstable"], VERDICT_TEXT["no_equilibrium"]
('#D55E00', 'no equilibrium')
>>> len(OKABE_ITO)
8
"""

from __future__ import annotations

__all__ = ["OKABE_ITO", "VERDICT_COLORS", "VERDICT_TEXT"]

#: The Okabe-Ito colour-blind-safe palette (Okabe and Ito, "Color Universal Design", 2002).
OKABE_ITO = ("#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7",
             "#000000")

#: Colour of each region of a stability map (Okabe-Ito, plus greys for no verdict):
#: the verdicts, ``slow`` (asymptotically stable but damped slower than the chart's number of
#: orbits), and the statuses without a verdict.
VERDICT_COLORS = {
    "asymptotically_stable": "#009E73",
    "slow": "#56B4E9",
    "stable": "#F0E442",
    "drift": "#E69F00",
    "unstable": "#D55E00",
    "no_equilibrium": "#BBBBBB",
    "folded": "#CC79A7",
    "error": "#555555",
}
#: The legend text of each region (``{n}``: the slow-damping shade's number of orbits).
VERDICT_TEXT = {
    "asymptotically_stable": "asymptotically stable",
    "slow": "asymptotically stable,\ndamped slower than {n:g} orbits",
    "stable": "stable (an undamped mode)",
    "drift": "drift (Jordan block)",
    "unstable": "unstable",
    "no_equilibrium": "no equilibrium",
    "folded": "folded (no periodic motion)",
    "error": "error (evaluation failed)",
}
