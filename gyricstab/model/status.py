"""The status of a sweep point: one vocabulary for the CSV, the reports and the charts.

One job: name what became of a point, so that every layer that writes, reads, counts or draws
points uses the same words (docs/reliability.md).  The *status* says whether the point was
evaluated and how far its result can be trusted; the *verdict* (asymptotically_stable, stable,
drift, unstable) is the stability answer, given only where the status allows one.

========================  ==================================================================
status                    meaning
========================  ==================================================================
``ok``                    evaluated; the verdict holds at the precision the checks ask for
``no_equilibrium``        the configuration has no admissible equilibrium (a tether would be
                          slack, the equilibrium solve found none): physics, not a failure;
                          no verdict, the message says why
``precision_limited``     evaluated, with a verdict, but it rests on quantities at or below
                          the numerical resolution (real parts within resolution of zero,
                          stiffness eigenvalues under the zero tolerance); the message says
                          what limited the precision
``folded``                eccentric orbits: the periodic motion continued to this point has
                          folded (ceased to exist on the branch followed); no verdict
``error``                 the evaluation failed (a value outside its domain, a solver that
                          did not converge, an unexpected fault); no verdict, the message
                          says why
========================  ==================================================================

This module defines the words; the sweep engine assigns them (issue 14 leaves that to its
owner: today's rows say ``ok`` or ``error``).

Examples
--------
>>> list(STATUSES)
['ok', 'no_equilibrium', 'precision_limited', 'folded', 'error']
>>> has_verdict(OK), has_verdict(NO_EQUILIBRIUM)
(True, False)
>>> check_status("slack")
Traceback (most recent call last):
...
gyricstab.errors.ParameterError: status = 'slack': expected one of 'ok', 'no_equilibrium', ...
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from ..errors import ParameterError

__all__ = [
    "ERROR",
    "FOLDED",
    "NO_EQUILIBRIUM",
    "OK",
    "PRECISION_LIMITED",
    "STATUSES",
    "VERDICT_STATUSES",
    "check_status",
    "has_verdict",
]

#: Evaluated; the verdict holds.
OK = "ok"
#: No admissible equilibrium (a slack tether, no equilibrium found): no verdict.
NO_EQUILIBRIUM = "no_equilibrium"
#: Evaluated with a verdict that rests on quantities at the numerical resolution.
PRECISION_LIMITED = "precision_limited"
#: Eccentric orbits: the periodic motion followed has folded at this point: no verdict.
FOLDED = "folded"
#: The evaluation failed: no verdict.
ERROR = "error"

#: Every status, in the order reports list them, with its meaning.
STATUSES: Mapping[str, str] = MappingProxyType({
    OK: "evaluated; the verdict holds at the precision the checks ask for",
    NO_EQUILIBRIUM: "the configuration has no admissible equilibrium (a tether would be "
                    "slack, or the equilibrium solve found none); no verdict",
    PRECISION_LIMITED: "evaluated, but the verdict rests on quantities at or below the "
                       "numerical resolution; the message says what limited the precision",
    FOLDED: "the periodic motion followed (an eccentric orbit) has folded at this point; "
            "no verdict",
    ERROR: "the evaluation failed; no verdict, the message says why",
})
#: The statuses whose rows carry a verdict.
VERDICT_STATUSES = frozenset({OK, PRECISION_LIMITED})


def check_status(status: object) -> str:
    """``status`` if it is one of :data:`STATUSES` (for readers of a sweep's CSV).

    Raises
    ------
    ParameterError
        Any other value.

    Examples
    --------
    >>> check_status("precision_limited")
    'precision_limited'
    """
    if not isinstance(status, str) or status not in STATUSES:
        raise ParameterError("status", status,
                             "one of " + ", ".join(repr(s) for s in STATUSES))
    return status


def has_verdict(status: str) -> bool:
    """Whether a point of this status carries a stability verdict.

    Examples
    --------
    >>> [s for s in STATUSES if has_verdict(s)]
    ['ok', 'precision_limited']
    """
    return check_status(status) in VERDICT_STATUSES
