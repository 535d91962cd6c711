"""Sweep points on eccentric orbits: one chunk through the Floquet analysis.

One job: evaluate a chunk of a sweep whose points lie on eccentric orbits (an
``orbit.eccentricity`` axis, or any axis on an eccentric base system: :func:`is_eccentric`),
where Eq. 54 does not hold, by :func:`~gyricstab.analysis.floquet.floquet_point` point by
point, into the same columns as the circular sweep's (:data:`~gyricstab.analysis.sweepschema.
COLUMNS`), so that the CSV, resume and executors are those of
:func:`gyricstab.analysis.sweep.sweep`.

The columns of a Floquet row
    ``verdict`` and ``floquet_verdict``: the Floquet verdict (:func:`gyricstab.floquet`);
    ``theorem`` ``"floquet"``; ``max_multiplier_modulus``; ``max_real_rad_s`` the largest
    real part of the Floquet exponents, ``log max|mu| / T`` (``max_real_per_wc`` over w_c);
    ``min_tension_N`` the smallest tension over the orbit; ``k1``, ``k3`` of the circular
    equilibrium's inertia; the attitude columns the mean attitude over the orbit [deg];
    ``message`` the Floquet reason when the point is unstable (it names the mode), a check
    failed or a coordinate is pinned (else empty).  ``min_damping_ratio``, the stiffness
    counts and ``damping_pervasive`` belong to Eq. 54 and stay missing.
Status
    ``ok``; ``precision_limited`` where the verdict (unstable, or asymptotically stable)
    rests on a multiplier within 10 times its accuracy of the unit circle (the message says
    so); ``folded`` where the periodic motion followed has folded; ``no_equilibrium``
    where a tether slackens on the periodic motion, or the circular equilibrium it is
    continued from has none; ``error`` for any other failure (:mod:`gyricstab.model.status`).
    A row without a verdict has its status in ``verdict`` (as the circular sweep's error
    rows have ``error``) and an empty ``floquet_verdict``; ``message`` says why.
Continuation along the last axis
    Within a chunk, a point whose predecessor is on the same line of the grid's last axis
    (the next point of a zip) starts from the predecessor's periodic motion (``start=``): a
    continuation in e along an ``orbit.eccentricity`` axis, a single Newton solve from the
    neighbouring design otherwise.  It is faster than continuing every point from the
    circular orbit and stays on one branch; where it fails short of a fold the point is
    solved from the circular equilibrium instead.  Continuation restarts at each chunk, so
    a chunk size that is a multiple of the last axis's length keeps whole lines together;
    on a branch the numbers agree with a fresh :func:`gyricstab.floquet` to the Newton
    tolerance, not to the bit.
Modes table
    One row per Floquet exponent with a non-negative imaginary part (frequency ``Im rho``,
    growth rate ``Re rho``, the label continued from the circular modes, ``krein`` 0), its
    shape the monodromy's eigenvector on the state (18 components).

Examples
--------
>>> import gyricstab as gs
>>> from gyricstab.analysis.sweep import sweep
>>> df = sweep(gs.plate_antenna(length=120.0, width=80.0),
...            {"orbit.eccentricity": [0.0, 0.02]}, progress=False)
>>> df[["verdict", "floquet_verdict", "status"]].values.tolist()
[['asymptotically_stable', 'asymptotically_stable', 'ok'], \
['asymptotically_stable', 'asymptotically_stable', 'ok']]
>>> bool((df["max_multiplier_modulus"] < 1).all())
True
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..core.arrays import inertia_ratios
from ..errors import GyricstabError
from ..model.status import ERROR, FOLDED, NO_EQUILIBRIUM, OK, PRECISION_LIMITED
from ..theory.modes import coordinate_label
from .equilibrium import equilibrium
from .floquet import floquet_point
from .periodic import circular_counterpart
from .sweepschema import ATTITUDE_COLUMNS, empty_columns

__all__ = ["evaluate_floquet_chunk", "is_eccentric"]


def is_eccentric(plan) -> bool:
    """Whether a sweep plan goes through the Floquet analysis: its base system's orbit is
    eccentric, or it has an ``orbit.eccentricity`` axis (then every point does, e = 0
    included, so that one analysis draws the whole map).

    Examples
    --------
    >>> import gyricstab as gs
    >>> from gyricstab.analysis.sweep import sweep_plan
    >>> is_eccentric(sweep_plan(gs.plate_antenna(), {"orbit.eccentricity": [0.0, 0.1]}))
    True
    >>> is_eccentric(sweep_plan(gs.plate_antenna(), {"orbit.rate": [1.0, 2.0]}))
    False
    """
    return plan.system.orbit.eccentricity != 0.0 or any(
        a.path == "orbit.eccentricity" for a in plan.axes)


def _continues(plan, point: int) -> bool:
    """Whether point ``point`` follows point ``point - 1`` on a line of the last axis."""
    if point == 0:
        return False
    if plan.mode == "grid":
        return point % plan.shape[-1] != 0
    return True


def evaluate_floquet_chunk(plan, start: int, stop: int, modes: bool,
                           point_system: Callable) -> dict:
    """Evaluate points ``start .. stop-1`` of an eccentric plan (module notes).

    ``point_system(plan, values)`` builds a point's system
    (:func:`gyricstab.analysis.sweep.point_system`).  Returns the dict of
    :func:`gyricstab.analysis.sweep.evaluate_chunk`: ``{"columns": ..., "modes": list or
    None, "fallback": []}`` (no point leaves a batched path here).

    Examples
    --------
    >>> import gyricstab as gs
    >>> from gyricstab.analysis.sweep import point_system, sweep_plan
    >>> plan = sweep_plan(gs.plate_antenna(length=120.0, width=80.0),
    ...                   {"orbit.eccentricity": [0.01], "tethers.stiffness": [2e4, 100.0]})
    >>> res = evaluate_floquet_chunk(plan, 0, 2, False, point_system)
    >>> res["columns"]["status"].tolist(), res["columns"]["verdict"].tolist()
    (['ok', 'no_equilibrium'], ['asymptotically_stable', 'no_equilibrium'])
    """
    vals = plan.values(start, stop)
    n = vals.shape[0]
    cols = empty_columns(n)
    mode_data: list | None = [None] * n if modes else None
    previous = None  # the predecessor's FloquetReport, when it succeeded
    for i in range(n):
        point = start + i
        try:
            system = point_system(plan, vals[i])
        except GyricstabError as err:
            _failed(cols, i, ERROR, f"{type(err).__name__}: {err}")
            previous = None
            continue
        chained = previous is not None and i > 0 and _continues(plan, point)
        row = _point(system, previous.motion if chained else None)
        r = row.pop("report")
        if r is None:
            _failed(cols, i, _STATUS[row["floquet_status"]], row["floquet_message"])
        else:
            _fill(cols, i, row, r)
            if modes:
                mode_data[i] = _mode_data(r)
        previous = r
    return {"columns": cols, "modes": mode_data, "fallback": []}


# floquet_point's statuses -> the sweep's (gyricstab.model.status)
_STATUS = {"slack": NO_EQUILIBRIUM, "no_equilibrium": NO_EQUILIBRIUM, "folded": FOLDED,
           "no_periodic_motion": ERROR, "error": ERROR}


def _point(system, start):
    """floquet_point from ``start`` when given; again from the circular equilibrium when
    that fails short of a fold (or a slack tether, which no start changes)."""
    if start is not None:
        # a start far from the point's motion (e.g. across a slack boundary) may overflow
        # on the way to failing: that failure is retried below
        with np.errstate(all="ignore"):
            row = floquet_point(system, start=start, keep_report=True)
        if row["floquet_status"] != "no_periodic_motion":
            return row
    return floquet_point(system, keep_report=True)


def _failed(cols: dict, i: int, status: str, message: str) -> None:
    cols["status"][i] = status
    cols["verdict"][i] = status  # no verdict: the status, as the circular error rows
    cols["message"][i] = " ".join(str(message).split())


def _fill(cols: dict, i: int, row: dict, r) -> None:
    m = r.motion
    wc = r.orbit_rate
    growth = math.log(r.max_multiplier_modulus) / r.period
    cols["verdict"][i] = r.verdict
    cols["floquet_verdict"][i] = r.verdict
    cols["theorem"][i] = "floquet"
    cols["max_multiplier_modulus"][i] = r.max_multiplier_modulus
    cols["max_real_rad_s"][i] = growth
    cols["max_real_per_wc"][i] = growth / wc
    cols["min_tension_N"][i] = float(m.tensions.min()) if m.tensions.size else math.nan
    k1, k3 = inertia_ratios(np.diag(equilibrium(circular_counterpart(m.system))
                                    .principal_moments))
    cols["k1"][i], cols["k3"][i] = float(k1), float(k3)
    att = np.degrees(m.q[:, 0:3].mean(axis=0)) + 0.0
    for j, c in enumerate(ATTITUDE_COLUMNS):
        cols[c][i] = float(att[j])
    cols["status"][i] = _precision(r)
    notes = []
    if cols["status"][i] == PRECISION_LIMITED:
        notes.append(_PRECISION_NOTE)
    if not r.checks_passed or r.motion.pinned or r.verdict == "unstable":
        notes.append(r.reason)
    if r.motion.pinned:
        notes.append(f"pinned {row['pinned']}")
    cols["message"][i] = " ".join("; ".join(notes).split())


#: A verdict decided by a multiplier within this many times its accuracy of the unit
#: circle rests on the numerical resolution.
PRECISION_FACTOR = 10.0
_PRECISION_NOTE = (f"precision limited: the deciding multiplier is within "
                   f"{PRECISION_FACTOR:g} times its accuracy of the unit circle")


def _precision(r) -> str:
    """``precision_limited`` where an ``unstable`` or ``asymptotically_stable`` verdict
    rests on a multiplier within :data:`PRECISION_FACTOR` accuracies of the circle (e.g. an
    undamped design's 1e-11 growth an orbit, which the continued and the fresh branch
    decided differently), else ``ok``."""
    gap = np.abs(np.abs(r.multipliers) - 1.0)
    if r.verdict == "unstable":
        k = int(np.argmax(np.abs(r.multipliers)))
    elif r.verdict == "asymptotically_stable":
        k = int(np.argmin(gap))
    else:
        return OK
    return PRECISION_LIMITED if gap[k] <= PRECISION_FACTOR * r.accuracy[k] else OK


def _mode_data(r) -> tuple:
    """The modes-table data of one Floquet point (the tuple the circular sweep builds)."""
    keep = [k for k, mode in enumerate(r.modes) if mode.eigenvalue.imag >= 0]
    rho = r.exponents[keep]
    absl = np.abs(rho)
    with np.errstate(all="ignore"):
        zeta = np.where(absl > 0, -rho.real / absl, np.nan)
    shapes = np.array([r.modes[k].vector for k in keep])
    labels = [coordinate_label(r.labels[k]) for k in keep]  # as the circular sweep's
    return (rho.imag.copy(), rho.real.copy(), zeta, labels,
            np.zeros(len(keep), dtype=int), shapes, float(r.orbit_rate))
