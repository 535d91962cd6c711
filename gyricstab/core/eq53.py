"""The equilibrium kernels of Eq. 53, batched: force balance, Newton solve, attitude check.

One job: the numbers of the nadir-pointing equilibrium.  At equilibrium F_R is parallel to
F_O (theta = 0), the centroid is on a circular orbit of rate w_c, and the end masses sit at
constant positions p_i.  Eq. 53 has three partitions:

* attitude: the system's centroidal inertia must be diagonal in F_R
  (:func:`principal_axes_aligned`), else the torque :func:`residual_torque`
  ``w_c^2 (-4 I23, 3 I13, I12)`` is left unbalanced;
* end mass i: the tether forces balance the tidal and centrifugal forces,
  ``T_i(p) = w_c^2 diag(0, 1, -3) c_i(p)`` with ``c_i = sum_j mu_ij p_j``
  (:func:`balance`, solved for p by :func:`solve_positions`: Newton's method with the
  analytic Jacobian ``-(K + w_c^2 diag(0, 1, -3) (x) mu)``, :func:`balance_jacobian`).

The inverse (design) problem, the unstrained lengths that put the masses where wanted, is
:func:`design_tensions` (arrays) and :func:`design_lengths` (a system).  The validating layer
with the :class:`~gyricstab.analysis.equilibrium.Equilibrium` result is
:mod:`gyricstab.analysis.equilibrium`.

Examples
--------
>>> import numpy as np
>>> from gyricstab.core.arrays import SystemArrays, system_inertia
>>> from gyricstab.model.presets import plate_antenna
>>> a = SystemArrays.stack([SystemArrays.from_system(plate_antenna(rate=r))
...                         for r in (0.5, 1.0, 2.0)])
>>> guess = np.array([[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]])
>>> p, residual, iterations, converged = solve_positions(a, guess)
>>> p[:, 0, 2].round(3), converged
(array([292.127, 293.88 , 301.087]), array([ True,  True,  True]))
>>> principal_axes_aligned(system_inertia(a, p))
array([ True,  True,  True])
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from ..errors import (
    ConvergenceError,
    EquilibriumError,
    OffSideError,
    ParameterError,
    SlackTetherError,
)
from .arrays import SystemArrays, system_inertia
from .eq54 import rotate_positions
from .exact import dd_add
from .kinematics import cross, dcm_123, dot, euler_123_from_dcm, euler_rate_matrix
from .tethers import per_mass_sum, rest_tensions, tether_forces, tether_stiffness, unstrained_length

__all__ = [
    "ALIGNED_ATOL",
    "ANGLE_NAMES",
    "ATTITUDE_ROWS",
    "AXIS_NAMES",
    "DEGENERATE_RTOL",
    "EQUILIBRIUM_ITER",
    "FAR_START",
    "FAST_ITER",
    "LAGRANGE",
    "PRINCIPAL_RTOL",
    "SIDE_RTOL",
    "TENSION_RTOL",
    "TIDAL",
    "RelativeEquilibrium",
    "assignment_of",
    "assignment_stability",
    "attitude_conditioning",
    "balance",
    "balance_jacobian",
    "convergence_error",
    "design_lengths",
    "design_tensions",
    "half_turns",
    "newton_step",
    "off_side_error",
    "on_design_side",
    "principal_axes_aligned",
    "principal_guess",
    "relative_equilibrium_jacobian",
    "relative_equilibrium_residual",
    "residual_torque",
    "slack_tether_error",
    "solve_equilibrium",
    "solve_positions",
    "solve_relative_equilibrium",
    "start_within_attachments",
    "taut_start",
    "tidal_stiffness",
]

#: A start with every tether of an end mass stretched beyond this many times its length is
#: brought in to where they are just taut (:func:`taut_start`).
FAR_START = 10.0

#: ``diag(0, 1, -3)``: the tether force end mass i needs is ``w_c^2 TIDAL * c_i`` [N].
TIDAL = np.array([0.0, 1.0, -3.0])

#: Largest product of inertia, relative to the largest moment, that counts as zero.
PRINCIPAL_RTOL = 1e-9

#: An end mass nearer than this fraction of its starting distance to the plane through the
#: mass centre perpendicular to its starting position is on that plane (:func:`on_design_side`).
SIDE_RTOL = 1e-6


def balance(arrays: SystemArrays, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Force imbalance ``r(p) = T(p) - w_c^2 diag(0, 1, -3) c(p)`` on each end mass.

    Parameters
    ----------
    arrays : SystemArrays
        One system or a batch.
    p : array (..., 2, 3)
        End-mass positions [m, F_R].

    Returns
    -------
    r : array (..., 2, 3)
        [N]; zero at an equilibrium.
    tensions : array (..., n_tethers)
        The tensions [N] by the smooth (two-sided) law: a slack tether shows up negative.

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna())
    >>> p, *_ = solve_positions(a, np.array([[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]]))
    >>> r, tensions = balance(a, p)
    >>> bool(np.abs(r).max() < 1e-9 * tensions.max())
    True
    """
    forces, tensions = tether_forces(arrays, p, None, tension_only=False)
    mu = arrays.reduced_masses
    # c_i = mu_i1 p_1 + mu_i2 p_2, written out (numpy's small einsum: the same sums)
    c = mu[..., :, 0, None] * p[..., None, 0, :] + mu[..., :, 1, None] * p[..., None, 1, :]
    w2 = (arrays.rate**2)[..., None, None]
    return forces - w2 * TIDAL * c, tensions


def tidal_stiffness(arrays: SystemArrays) -> np.ndarray:
    """``w_c^2 diag(0, 1, -3) (x) mu`` (..., 6, 6): the constant part of the balance Jacobian.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> S = tidal_stiffness(SystemArrays.from_system(plate_antenna()))
    >>> S.shape, round(float(S[2, 2]), 6)          # -3 w_c^2 mu_11 [N/m]
    ((6, 6), -514.285714)
    """
    mu = arrays.reduced_masses
    w2 = (arrays.rate**2)[..., None, None]
    return w2 * np.einsum("...ij,kl->...ikjl", mu, np.diag(TIDAL)).reshape(*mu.shape[:-2], 6, 6)


def balance_jacobian(arrays: SystemArrays, p: np.ndarray, tidal=None) -> np.ndarray:
    """``d r / d p = -(K(p) + w_c^2 diag(0, 1, -3) (x) mu)`` (..., 6, 6), analytic.

    Parameters
    ----------
    arrays : SystemArrays
    p : array (..., 2, 3)
    tidal : array (..., 6, 6), optional
        :func:`tidal_stiffness` of ``arrays``, if already at hand (it does not depend on p).

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna())
    >>> p = np.array([[1.0, 2.0, 300.0], [0.0, -1.0, -290.0]])
    >>> h = 1e-30 * np.eye(6).reshape(6, 2, 3)      # complex step along each coordinate
    >>> numeric = np.stack([balance(a, p + 1j * e)[0].imag.ravel() / 1e-30 for e in h], 1)
    >>> J = balance_jacobian(a, p)
    >>> bool(np.abs(J - numeric).max() < 1e-12 * np.abs(J).max())
    True
    """
    if tidal is None:
        tidal = tidal_stiffness(arrays)
    return -tether_stiffness(arrays, p) - tidal


def newton_step(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``-J^-1 r`` for a stack; where some J is singular, the minimum-norm step for all.

    Parameters
    ----------
    J : array (..., n, n)
    r : array (..., n, 1)

    Examples
    --------
    >>> import numpy as np
    >>> newton_step(np.diag([2.0, 4.0]), np.array([[2.0], [2.0]])).ravel()
    array([-1. , -0.5])
    >>> newton_step(np.diag([2.0, 0.0]), np.array([[2.0], [2.0]])).ravel()   # singular
    array([-1., -0.])
    """
    try:
        with np.errstate(all="ignore"):
            step = np.linalg.solve(J, -r)
        if np.all(np.isfinite(step)):
            return step
    except np.linalg.LinAlgError:
        pass
    return -np.linalg.pinv(J, rcond=1e-12) @ r


def _damped_step(a: SystemArrays, q: np.ndarray, r: np.ndarray, tidal: np.ndarray):
    """One Newton step of :func:`solve_positions` with its backtracking line search
    (:func:`_backtrack`): the first step length that does not increase the force imbalance
    |r| (or 1e-9).

    Returns the full step, the trial positions, their imbalance, its norm and the lengths.
    """
    rnorm = np.sqrt(np.sum(r**2, axis=(-2, -1)))
    J = balance_jacobian(a, q, tidal)
    step = newton_step(J, r.reshape(-1, 6, 1)).reshape(-1, 2, 3)

    def evaluate(rows, t):
        trial = q[rows] + t[:, None, None] * step[rows]
        r_trial, _ = balance(a if isinstance(rows, slice) else a.take(rows), trial)
        n_trial = np.sqrt(np.sum(r_trial**2, axis=(-2, -1)))
        ok = ((n_trial <= rnorm[rows]) | (t < 1e-9)) & np.isfinite(n_trial)
        return [trial, r_trial, n_trial], ok

    (trial, r_trial, n_trial), t = _backtrack(evaluate, len(q))
    return step, trial, r_trial, n_trial, t


def _backtrack(evaluate, n: int, tries: int = 40, per_round: int = 4):
    """The backtracking line search of both equilibrium solves, batched: for each of ``n``
    members the first of the lengths ``t = 1, 1/2, 1/4, ...`` (at most ``tries``) that
    ``evaluate(rows, t)`` accepts.  ``evaluate`` returns its trial values (arrays over the
    rows, or dicts of them) and the acceptance mask; ``rows`` is ``slice(None)`` for every
    member, else an index array.

    Every member is evaluated at the full step; those that reject it get their next
    ``per_round`` lengths evaluated together in one batch, round after round, so a member that
    backtracks far costs a few calls, not one a halving.  Each candidate is the same
    arithmetic as alone, and the length taken is the first acceptable one in order, so the
    result is the one a halving at a time would give.  Where no length is accepted, ``t`` is
    half the last one tried (and the trial is at the last one), as it would be then.

    Returns the trial values and ``t``."""
    t = np.ones(n)
    trial, ok = evaluate(slice(None), t)
    back = np.flatnonzero(~ok)  # the members whose step is not yet accepted
    done = 1
    while len(back) and done < tries:
        k = min(per_round, tries - done)
        lengths = t[back][:, None] * 0.5 ** np.arange(1, k + 1)  # exact: powers of two
        cand, ok = evaluate(np.repeat(back, k), lengths.ravel())
        ok = ok.reshape(-1, k)
        hit = ok.any(1)
        pick = np.where(hit, np.argmax(ok, 1), k - 1)  # the first accepted, else the last
        at = np.arange(len(back)) * k + pick
        for mine, theirs in zip(trial, cand, strict=True):
            if isinstance(mine, dict):
                for name, value in theirs.items():
                    mine[name][back] = value[at]
            else:
                mine[back] = theirs[at]
        t[back] = lengths[np.arange(len(back)), pick]
        done += k
        back = back[~hit]
    t[back] *= 0.5  # no length accepted: as after the last halving
    return trial, t


def solve_positions(
    arrays: SystemArrays, guess: np.ndarray, max_iter: int = 100, rtol: float = 1e-13
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Solve the end-mass partitions of Eq. 53 for p, for a whole batch at once.

    Newton's method with the analytic Jacobian and a backtracking line search on the force
    imbalance; a singular direction (an end mass with no restoring tether along it) is left
    at its starting value (pseudo-inverse step).  Members that have converged drop out of
    the iteration.

    Parameters
    ----------
    arrays : SystemArrays
        One system or a batch.
    guess : array (..., 2, 3)
        Starting positions [m] (broadcast to the batch).
    max_iter : int
    rtol : float
        Convergence when the Newton step (or the next one, as quadratic convergence
        predicts it) is below ``rtol`` times the size of p.

    Returns
    -------
    p : array (..., 2, 3)
    residual : array (...)
        Largest force imbalance [N].
    iterations : array (...) of int
    converged : array (...) of bool

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna())
    >>> p, residual, iterations, converged = solve_positions(a, [[0, 0, 300.0], [0, 0, -300.0]])
    >>> p.round(4).tolist(), bool(converged)
    ([[0.0, 0.0, 293.8798], [0.0, 0.0, -293.8798]], True)
    """
    p = np.array(np.broadcast_to(guess, (*arrays.rate.shape, 2, 3)), dtype=float)
    batch = p.shape[:-2]
    n = int(np.prod(batch)) if batch else 1
    pf = p.reshape(n, 2, 3)
    af = arrays if batch == (n,) else arrays.flatten()
    iterations = np.zeros(n, dtype=int)
    converged = np.zeros(n, dtype=bool)
    rf, _ = balance(af, pf)
    prev_step = np.full(n, np.inf)
    tidal = tidal_stiffness(af)
    live = np.arange(n)  # the members still iterating: converged ones drop out
    with np.errstate(all="ignore"):  # a diverging member overflows: it is caught below
        for _ in range(max_iter):
            if not len(live):
                break
            a, q, r = af.take(live), pf[live], rf[live]
            step, trial, r_trial, n_trial, t = _damped_step(a, q, r, tidal[live])
            pf[live], rf[live] = trial, r_trial
            iterations[live] += 1
            step_norm = np.sqrt(np.sum(step**2, axis=(-2, -1)))  # the full Newton step
            tol = rtol * (np.sqrt(np.sum(trial**2, axis=(-2, -1))) + 1.0)
            # Converged when this step, or the next one as quadratic convergence predicts it
            # (step^3 / previous step^2, once the steps shrink fast), is below tolerance.
            prev = prev_step[live]
            quadratic = (t == 1.0) & np.isfinite(prev) & (step_norm < 1e-2 * prev)
            predicted = np.where(quadratic, step_norm**3 / np.where(quadratic, prev, 1.0) ** 2,
                                 np.inf)
            done = ((step_norm <= tol) | (predicted <= tol)) & np.isfinite(n_trial)
            prev_step[live] = step_norm
            converged[live[done]] = True
            # a member whose iterate overflowed has diverged: it leaves, not converged
            diverged = ~np.isfinite(n_trial) | ~np.isfinite(step_norm)
            live = live[~(done | diverged)]
    p = pf.reshape(p.shape)
    r = rf.reshape(p.shape)
    iterations = iterations.reshape(batch)
    converged = converged.reshape(batch)
    return p, np.max(np.abs(r), axis=(-2, -1)), iterations, converged


def residual_torque(inertia: np.ndarray, rate) -> np.ndarray:
    """The torque ``w_c^2 (-4 I23, 3 I13, I12)`` [N m] left unbalanced at theta = 0.

    With F_R held parallel to F_O on a circular orbit of rate ``w_c``, the gravity-gradient
    torque ``3 w_c^2 e3 x (I e3)`` and the gyroscopic term ``-w x (I w)`` at ``w = -w_c e2``
    add up to this; it vanishes exactly when the centroidal inertia is diagonal in F_R (the
    attitude partition of Eq. 53).

    Parameters
    ----------
    inertia : array (..., 3, 3)
        The system's centroidal inertia in F_R [kg m^2].
    rate : array_like (...)
        The orbit rate w_c [rad/s].

    Returns
    -------
    numpy.ndarray (..., 3)
        [N m, F_R].

    Examples
    --------
    >>> import numpy as np
    >>> I = np.array([[9e5, 10.0, 20.0], [10.0, 9e5, 30.0], [20.0, 30.0, 1.7e6]])
    >>> residual_torque(I, 2.0)            # 4 (-4 * 30, 3 * 20, 10)
    array([-480.,  240.,   40.])
    >>> residual_torque(np.stack([I, np.diag([1.0, 2.0, 3.0])]), [1.0, 1.0])
    array([[-120.,   60.,   10.],
           [  -0.,    0.,    0.]])
    """
    inertia = np.asarray(inertia)
    w2 = np.asarray(rate, dtype=float) ** 2
    return w2[..., None] * np.stack(
        [-4.0 * inertia[..., 1, 2], 3.0 * inertia[..., 0, 2], inertia[..., 0, 1]], -1
    )


def principal_axes_aligned(inertia: np.ndarray, rtol: float = PRINCIPAL_RTOL) -> np.ndarray:
    """Whether F_R is a principal frame of ``inertia``: every product of inertia within
    ``rtol`` of the largest moment (the attitude partition of Eq. 53).

    Parameters
    ----------
    inertia : array (..., 3, 3)
        [kg m^2].
    rtol : float

    Returns
    -------
    numpy.ndarray (...) of bool

    Examples
    --------
    >>> import numpy as np
    >>> bool(principal_axes_aligned(np.diag([1.0, 2.0, 3.0])))
    True
    >>> I = np.array([[9e5, 0.0, 2e4], [0.0, 9e5, 0.0], [2e4, 0.0, 1.7e6]])
    >>> principal_axes_aligned(np.stack([I, np.diag([1.0, 2.0, 3.0])]))
    array([False,  True])
    """
    inertia = np.asarray(inertia)
    off = np.abs(inertia[..., [0, 0, 1], [1, 2, 2]]).max(-1)
    diag = np.abs(np.diagonal(inertia, axis1=-2, axis2=-1)).max(-1)
    return off <= rtol * diag


def design_tensions(arrays: SystemArrays, p: np.ndarray):
    """The tensions that hold the end masses at ``p`` in equilibrium (Eq. 53, inverted).

    The tether force each mass needs is fixed by Eq. 53; the tensions are its least-squares
    decomposition along the tether directions at ``p``, of minimum norm where more tethers
    than needed hold a mass.

    Parameters
    ----------
    arrays : SystemArrays
        One system (no batch).
    p : array (2, 3)
        The wanted end-mass positions [m, F_R].

    Returns
    -------
    tensions : ndarray (n_tethers,)
        [N], in the system's tether order (``arrays.order``).
    spans : ndarray (n_tethers,)
        The tethers' lengths at ``p`` [m], same order (zero: an attachment at the wanted
        position; the tensions are then NaN).
    miss : float
        The force imbalance those tensions leave [N] (zero when the tethers can hold the
        masses there).
    need : float
        The largest force component the tethers must supply [N] (the scale of ``miss``).

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna())
    >>> tensions, spans, miss, need = design_tensions(a, [[0, 0, 280.0], [0, 0, -280.0]])
    >>> tensions.round(1)[:2], spans.round(3)[:2], bool(miss < 1e-9 * need)
    (array([43318.6, 43318.6]), array([288.791, 288.791]), True)
    """
    p = np.asarray(p, dtype=float)
    c = arrays.reduced_masses @ p
    need = float(arrays.rate) ** 2 * TIDAL * c  # (2, 3) tether force each mass needs
    n_body = arrays.tether_mass.shape[0]
    cols = [np.zeros(6)] * arrays.n_tethers
    spans = np.zeros(arrays.n_tethers)
    for j, sys_i in enumerate(arrays.order):  # columns in the system's tether order
        col = np.zeros((2, 3))
        if j < n_body:
            i = int(arrays.tether_mass[j])
            s_vec = p[i] - arrays.attach[j]
            s = float(np.sqrt(s_vec @ s_vec))
            with np.errstate(all="ignore"):
                col[i] = -s_vec / s
        else:
            s_vec = p[1] - p[0]
            s = float(np.sqrt(s_vec @ s_vec))
            with np.errstate(all="ignore"):
                col[0], col[1] = s_vec / s, -s_vec / s
        cols[sys_i] = col.ravel()
        spans[sys_i] = s
    scale = float(np.max(np.abs(need)))
    if np.any(spans == 0.0):
        return np.full(arrays.n_tethers, np.nan), spans, float("nan"), scale
    A = np.array(cols).T.reshape(6, len(cols))
    tension, *_ = np.linalg.lstsq(A, need.ravel(), rcond=None)
    miss = float(np.max(np.abs(A @ tension - need.ravel()))) if cols else scale
    return tension, spans, miss, scale


def design_lengths(system, p1, p2):
    """The system with unstrained lengths chosen so that the masses rest at ``p1``, ``p2``.

    The kernel of :func:`gyricstab.analysis.equilibrium.design_lengths` (which checks its
    arguments first): the tensions of :func:`design_tensions`, and for each tether the
    length :func:`~gyricstab.core.tethers.unstrained_length` that gives it that tension at
    its span.  The starting guesses of the returned system are the wanted positions.

    Parameters
    ----------
    system : TetheredSystem
    p1, p2 : array_like (3,)
        The wanted positions [m, F_R] (not validated here).

    Returns
    -------
    TetheredSystem

    Raises
    ------
    ParameterError
        An attachment point at a wanted position, or a length that would be <= 0.
    EquilibriumError
        The tethers cannot balance the masses at those positions (the force is outside the
        span of the tether directions).
    SlackTetherError
        A tension would be <= 0 (the tether would have to push); the message names it.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> s = design_lengths(plate_antenna(), (0, 0, 280.0), (0, 0, -280.0))
    >>> round(s.tethers[0].length, 6), s.p1.position
    (286.624652, (0.0, 0.0, 280.0))
    """
    p = np.array([np.asarray(p1, dtype=float), np.asarray(p2, dtype=float)])
    arrays = SystemArrays.from_system(system)
    tension, spans, miss, need = design_tensions(arrays, p)
    for t, s in zip(system.tethers, spans, strict=True):
        if s == 0.0 and t.is_body_tether:
            i = t.mass_index
            raise ParameterError(f"tethers[{t.name}].attach", list(t.attach),
                                 f"a point apart from the wanted position of P{i + 1}")
    if np.any(spans == 0.0):  # the P1-P2 tether, with P1 and P2 wanted at one point
        raise ParameterError("p2", p[1].tolist(), "a position apart from p1 (a P1-P2 tether "
                             "joins them)")
    if miss > 1e-9 * max(need, 1e-300):
        raise EquilibriumError(
            f"no tensions in the tethers can hold the masses at p1 = {p[0].tolist()}, "
            f"p2 = {p[1].tolist()} m: a force imbalance of {miss:.4g} N remains (add tethers "
            "or move the wanted positions)"
        )
    new = []
    for t, T, s in zip(system.tethers, tension, spans, strict=True):
        if T <= 0.0:
            raise SlackTetherError(
                f"tether {t.name} would need tension {T:.4g} N <= 0 to hold the masses at the "
                "wanted positions (a tether cannot push)"
            )
        length = unstrained_length(s, T, t.stiffness, t.EA)
        if length <= 0.0:
            raise ParameterError(f"tethers[{t.name}].length", length,
                                 "a positive unstrained length: the tether is too soft for "
                                 f"the tension {T:.4g} N it must carry")
        new.append(dataclasses.replace(t, length=float(length)))
    return dataclasses.replace(
        system,
        tethers=tuple(new),
        p1=dataclasses.replace(system.p1, position=tuple(p[0].tolist())),
        p2=dataclasses.replace(system.p2, position=tuple(p[1].tolist())),
    )


# ==========================================================================================
# Relative equilibria at any attitude (tilted), with the stretch resolved (stiff tethers)
# ==========================================================================================
#: ``(k, l)`` of the attitude rows: row j is the product ``o_k . I . o_l`` of axis j
#: (``I'23, I'13, I'12``), the one whose torque is about orbital axis j.
ATTITUDE_ROWS = ((1, 2), (0, 2), (0, 1))

#: The Lagrange assignment as ranks of the principal moments (0 the smallest) about
#: (along-track, orbit-normal, nadir): the largest about the orbit normal, the smallest about
#: nadir.
LAGRANGE = (1, 2, 0)

#: Relative accuracy the tensions of :func:`solve_equilibrium` are held to.
TENSION_RTOL = 1e-8

#: Relative gap of two principal moments at or below which they count as equal (a family of
#: equilibria; one Euler angle is pinned).
DEGENERATE_RTOL = 1e-10

#: Largest attitude offset [rad], as estimated from the products of inertia at theta = 0,
#: that the nadir solve reports as zero (the attitude offsets "zero to rounding").
ALIGNED_ATOL = 1e-12

#: Newton iterations the fast (nadir, double) solve of :func:`solve_equilibrium` gets.
FAST_ITER = 30

#: Newton iterations per stage that :func:`gyricstab.equilibrium` (and a sweep's batched
#: solve, the same solve) allows by default.
EQUILIBRIUM_ITER = 100

#: The names of the Euler angles and of the orbital axes they turn about (index 0, 1, 2).
ANGLE_NAMES = ("roll theta1", "pitch theta2", "yaw theta3")
AXIS_NAMES = ("along-track", "orbit-normal", "nadir")

_EPS = np.finfo(float).eps
_PERMS = np.array(list(itertools.permutations(range(3))))
_SIGNS = np.array([s for s in itertools.product((1.0, -1.0), repeat=3) if np.prod(s) > 0])


def _pieces(arrays: SystemArrays, theta, p_hi, p_lo=None) -> dict:
    """Everything the residual and the Jacobian share, at attitude theta and positions p."""
    C = dcm_123(theta)  # columns o_k: the orbital axes in F_R
    p = p_hi if p_lo is None else p_hi + p_lo
    c = np.einsum("...ij,...jk->...ik", arrays.reduced_masses, p)
    inertia = system_inertia(arrays, p)
    tension, x, s = rest_tensions(arrays, p_hi, p_lo)
    each = (tension / s)[..., None] * x  # |force| along each span
    nb = arrays.tether_mass.shape[0]
    forces = -per_mass_sum(arrays, each[..., :nb, :])
    if arrays.has_pp:
        f1 = each[..., nb, :]  # pulls P1 towards P2
        forces = forces + np.stack([f1, -f1], -2)
    o2, o3 = C[..., None, :, 1], C[..., None, :, 2]
    w2 = (np.asarray(arrays.rate) ** 2)[..., None, None]
    tidal = o2 * dot(o2, c)[..., None] - 3.0 * o3 * dot(o3, c)[..., None]
    # C^T I C; at theta = 0 exactly (the nadir-resolved solve) C = 1, and it is I itself
    # (a copy: the line search writes the two entries of its members one after the other)
    inertia_O = (np.einsum("...ki,...kl,...lj->...ij", C, inertia, C) if np.any(theta)
                 else inertia.copy())
    r_att = np.stack([inertia_O[..., k, l] for k, l in ATTITUDE_ROWS], -1)
    return {"C": C, "p": p, "c": c, "inertia": inertia, "inertia_O": inertia_O,
            "tension": tension, "x": x, "s": s, "r_force": forces - w2 * tidal,
            "r_att": r_att}


def relative_equilibrium_residual(arrays: SystemArrays, theta, p_hi, p_lo=None):
    """The nine equations of a relative equilibrium at attitude ``theta`` (Eq. 53 generalized).

    At rest relative to F_O (constant ``theta`` and ``p_i``, ``w_R = -w_c o2``, circular
    orbit) Eq. 30a reduces to

    * attitude: ``3 w_c^2 o3 x (I o3) - w_c^2 o2 x (I o2) = 0``, which resolved in F_O is
      :func:`residual_torque` of the system inertia in F_O, ``I' = C^T I C``
      (``C = C_RO(theta)``): the three products ``I'23, I'13, I'12`` must vanish;
    * end mass i: ``T_i(p) - w_c^2 (o2 o2^T - 3 o3 o3^T) c_i = 0`` with ``o_k = C e_k`` the
      orbital axes in F_R (at ``theta = 0`` this is :func:`balance`).

    Parameters
    ----------
    arrays : SystemArrays
    theta : array (..., 3)
        1-2-3 Euler angles of F_R relative to F_O [rad].
    p_hi, p_lo : array (..., 2, 3)
        End-mass positions ``p_hi + p_lo`` [m, F_R] (``p_lo`` optional, see
        :func:`~gyricstab.core.tethers.tether_spans`).

    Returns
    -------
    r_att : array (..., 3)
        ``(I'23, I'13, I'12)`` [kg m^2].
    r_force : array (..., 2, 3)
        Force imbalance on each end mass [N, F_R].
    tensions : array (..., n_tethers)
        [N], internal order, on the resolved stretch (two-sided law).

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna())
    >>> p, *_ = solve_positions(a, [[0, 0, 300.0], [0, 0, -300.0]])
    >>> r_att, r_force, T = relative_equilibrium_residual(a, np.zeros(3), p)
    >>> bool(np.abs(r_att).max() == 0.0), bool(np.abs(r_force).max() < 1e-9 * T.max())
    (True, True)
    >>> r_att, _, _ = relative_equilibrium_residual(a, np.array([0.1, 0.0, 0.0]), p)
    >>> bool(abs(r_att[0]) > 1e5)          # a roll offset: o2 . I . o3 = 0
    True
    """
    pc = _pieces(arrays, theta, p_hi, p_lo)
    return pc["r_att"], pc["r_force"], pc["tension"]


def relative_equilibrium_jacobian(arrays: SystemArrays, theta, p, pieces=None) -> np.ndarray:
    """Analytic Jacobian (..., 9, 9) of :func:`relative_equilibrium_residual`.

    Rows ``(I'23, I'13, I'12, r_1, r_2)``, columns ``(theta1..3, p1, p2)``.  With
    ``dC = -[Pi dtheta]^x C`` (Eqs. 34–35) the orbital axes move as ``do_k = o_k x (Pi
    dtheta)``; ``dI = sum_m [2 (c_m . dp_m) 1 - c_m dp_m^T - dp_m c_m^T]``; the tethers'
    stiffness is :func:`~gyricstab.core.tethers.tether_stiffness` built from the tensions.
    So

    * ``d(o_k^T I o_l)/dtheta = do_k^T I o_l + o_k^T I do_l``,
      ``d(o_k^T I o_l)/dp_m = -[(c_m . o_l) o_k + (c_m . o_k) o_l]^T``;
    * ``dr_i/dp = -K - w_c^2 mu (x) F``, ``dr_i/dtheta = -w_c^2 dF c_i`` with
      ``F = o2 o2^T - 3 o3 o3^T`` and ``dF c = do2 (o2.c) + o2 (do2.c) - 3 [do3 (o3.c) +
      o3 (do3.c)]``.

    At ``theta = 0`` the force block is :func:`balance_jacobian`.

    Parameters
    ----------
    arrays : SystemArrays
    theta : array (..., 3)
    p : array (..., 2, 3)
    pieces : dict, optional
        Internal: the shared pieces of the residual at the same point.

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna(length=120.0, width=80.0))
    >>> th, p = np.array([0.02, -0.01, 0.3]), np.array([[1.0, 2.0, 290.0], [0.0, -1.0, -285.0]])
    >>> J = relative_equilibrium_jacobian(a, th, p)
    >>> x0, h = np.concatenate([th, p.ravel()]), 1e-30
    >>> cols = []
    >>> for j in range(9):
    ...     x = x0.astype(complex)
    ...     x[j] += 1j * h
    ...     ra, rf, _ = relative_equilibrium_residual(a, x[:3], x[3:].reshape(2, 3))
    ...     cols.append(np.concatenate([ra, rf.ravel()]).imag / h)
    >>> err = np.abs(J - np.array(cols).T) / np.abs(J).max(1, keepdims=True)
    >>> bool(err.max() < 1e-12)
    True
    """
    pc = pieces if pieces is not None else _pieces(arrays, theta, p)
    C, c, inertia = pc["C"], pc["c"], pc["inertia"]
    shape = C.shape[:-2]
    Pi = euler_rate_matrix(theta)
    o = np.swapaxes(C, -1, -2)  # o[..., k, :] = o_k
    dO = cross(o[..., :, None, :], np.swapaxes(Pi, -1, -2)[..., None, :, :])  # [k, j]: do_k/dth_j
    # I o_k; at theta = 0 exactly the axes are e_k and I o_k is column k of I
    Io = (np.einsum("...ab,...kb->...ka", inertia, o) if np.any(theta)
          else np.swapaxes(inertia, -1, -2))
    J = np.zeros((*shape, 9, 9), dtype=np.result_type(C, inertia, float))
    for row, (k, l) in enumerate(ATTITUDE_ROWS):
        J[..., row, 0:3] = (dot(dO[..., k, :, :], Io[..., l, None, :])
                            + dot(dO[..., l, :, :], Io[..., k, None, :]))
        for m in range(2):
            ok_c = dot(o[..., k, :], c[..., m, :])[..., None]
            ol_c = dot(o[..., l, :], c[..., m, :])[..., None]
            J[..., row, 3 + 3 * m:6 + 3 * m] = -(ol_c * o[..., k, :] + ok_c * o[..., l, :])
    w2 = np.asarray(arrays.rate) ** 2
    mu = arrays.reduced_masses
    K = tether_stiffness(arrays, pc["p"], pc["tension"])
    o2, o3 = o[..., 1, :], o[..., 2, :]
    F = o2[..., :, None] * o2[..., None, :] - 3.0 * o3[..., :, None] * o3[..., None, :]
    tidal = w2[..., None, None, None, None] * mu[..., :, :, None, None] * F[..., None, None, :, :]
    J[..., 3:9, 3:9] = -K - np.swapaxes(tidal, -3, -2).reshape(*shape, 6, 6)
    d2, d3 = dO[..., 1, :, :], dO[..., 2, :, :]
    for i in range(2):
        ci = c[..., i, :]
        o2c = dot(o2, ci)[..., None, None]
        o3c = dot(o3, ci)[..., None, None]
        dFc = (d2 * o2c + o2[..., None, :] * dot(d2, ci[..., None, :])[..., None]
               - 3.0 * (d3 * o3c + o3[..., None, :] * dot(d3, ci[..., None, :])[..., None]))
        J[..., 3 + 3 * i:6 + 3 * i, 0:3] = -w2[..., None, None] * np.swapaxes(dFc, -1, -2)
    return J


# -- the principal-axis assignment ----------------------------------------------------------
def assignment_of(moments_O: np.ndarray) -> np.ndarray:
    """Ranks (0 = smallest) of the moments about (along-track, orbit-normal, nadir).

    Parameters
    ----------
    moments_O : array (..., 3)
        The diagonal of the system inertia in F_O at an equilibrium [kg m^2].

    Returns
    -------
    numpy.ndarray (..., 3) of int
        E.g. ``(1, 2, 0)`` (:data:`LAGRANGE`): the middle moment about along-track, the
        largest about the orbit normal, the smallest about nadir.

    Examples
    --------
    >>> assignment_of([3.5e7, 3.6e7, 1.7e6])
    array([1, 2, 0])
    """
    m = np.asarray(moments_O, dtype=float)
    return np.argsort(np.argsort(m, axis=-1, kind="stable"), axis=-1, kind="stable")


def principal_guess(inertia: np.ndarray, assignment=None) -> tuple[np.ndarray, np.ndarray]:
    """The attitude that puts the principal axes of ``inertia`` (F_R) on the orbital axes.

    Parameters
    ----------
    inertia : array (..., 3, 3)
        System inertia in F_R [kg m^2] (e.g. at the nadir force balance).
    assignment : 3 ints, optional
        The ranks of the principal moments wanted about (along-track, orbit-normal, nadir)
        (:func:`assignment_of`).  By default the assignment *continued from the design*:
        the permutation that keeps each body axis nearest its own orbital axis (largest
        ``sum_k |v_pi(k) . e_k|``, ``v_r`` the principal axis of rank r).

    Returns
    -------
    theta : array (..., 3)
        1-2-3 Euler angles [rad]: of the four attitudes with that assignment (related by
        half-turns about the orbital axes), the one of least rotation.
    ranks : array (..., 3) of int
        The assignment taken.

    Examples
    --------
    >>> import numpy as np
    >>> c, s = np.cos(0.3), np.sin(0.3)
    >>> R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    >>> theta, ranks = principal_guess(R @ np.diag([2.0, 3.0, 1.0]) @ R.T)
    >>> theta.round(12), ranks
    (array([ 0. ,  0. , -0.3]), array([1, 2, 0]))
    """
    lam, V = np.linalg.eigh(inertia)  # V[..., :, r]: axis of the moment of rank r, F_R
    shape = lam.shape[:-1]
    if assignment is None:
        score = np.abs(V[..., np.arange(3)[None, :], _PERMS]).sum(-1)  # (..., 6)
        perm = _PERMS[np.argmax(score, -1)]
    else:
        perm = np.broadcast_to(np.asarray(assignment, dtype=int), (*shape, 3))
    cols = np.take_along_axis(V, perm[..., None, :], -1)  # column k: the axis put on o_k
    cols = cols * np.where(np.linalg.det(cols) < 0, -1.0, 1.0)[..., None, None]
    cand = cols[..., None, :, :] * _SIGNS[:, None, :]  # the 4 sign choices of det +1
    best = np.argmax(np.trace(cand, axis1=-2, axis2=-1), -1)  # least rotation: largest trace
    Cb = np.take_along_axis(cand, best[..., None, None, None], -3)[..., 0, :, :]
    return euler_123_from_dcm(Cb), perm


def half_turns(theta0: np.ndarray) -> np.ndarray:
    """The four attitudes (..., 4, 3) related to ``theta0`` by half-turns about o1, o2, o3.

    A half-turn of the whole deformed system about an orbital axis maps a relative equilibrium
    to another one with the same end-mass positions in F_R (``diag(0, 1, -3)`` and the three
    products of inertia in F_O are invariant under it): ``C_RO -> C_RO H``.

    Examples
    --------
    >>> import numpy as np
    >>> np.degrees(half_turns(np.zeros(3))).round(6) + 0.0
    array([[  0.,   0.,   0.],
           [180.,   0.,   0.],
           [180.,   0., 180.],
           [  0.,   0., 180.]])
    """
    C = dcm_123(theta0)
    H = np.array([np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]),
                  np.diag([-1.0, -1.0, 1.0])])
    return euler_123_from_dcm(C[..., None, :, :] @ H)


def assignment_stability(moments_O: np.ndarray, rtol: float = DEGENERATE_RTOL) -> np.ndarray:
    """The rigid-body gravity-gradient verdict of an assignment of principal moments.

    ``k1 = (I2 - I3) / I1``, ``k3 = (I2 - I1) / I3`` with I1, I2, I3 about (along-track,
    orbit-normal, nadir) (Hughes, *Spacecraft Attitude Dynamics*, sec. 9.3): pitch needs
    ``k1 > k3``, roll-yaw ``k1 k3 > 0`` and ``1 + 3 k1 + k1 k3 > 4 sqrt(k1 k3)``.

    Parameters
    ----------
    moments_O : array (..., 3)
        Principal moments about (along-track, orbit-normal, nadir) [kg m^2].
    rtol : float
        Two moments within ``rtol`` of the largest count as equal.

    Returns
    -------
    numpy.ndarray (...) of str
        ``"lagrange"`` (``k1 > k3 > 0``: the largest moment about the orbit normal, the
        smallest about nadir), ``"debra-delp"`` (``k3 < k1 < 0`` with the roll-yaw
        conditions: stable only gyroscopically, and lost to any pervasive damping by the
        Kelvin–Tait–Chetaev theorem), ``"unstable-pitch"``, ``"unstable-roll-yaw"``, or
        ``"marginal"``: two moments are equal (on a boundary of the regions; e.g. a square
        plate, ``I1 = I2``: k3 = 0, yaw neutral).

    Examples
    --------
    >>> assignment_stability([[2.0, 3.0, 1.5], [3.0, 2.0, 1.5], [1.0, 3.0, 2.0],
    ...                       [3.0, 3.0, 1.5]])
    array(['lagrange', 'unstable-roll-yaw', 'unstable-pitch', 'marginal'], dtype='<U17')
    """
    m = np.asarray(moments_O, dtype=float)
    I1, I2, I3 = m[..., 0], m[..., 1], m[..., 2]
    k1, k3 = (I2 - I3) / I1, (I2 - I1) / I3
    prod = k1 * k3
    with np.errstate(invalid="ignore"):
        roll_yaw = (prod > 0) & (1.0 + 3.0 * k1 + prod > 4.0 * np.sqrt(np.abs(prod)))
    out = np.where(~(k1 > k3), "unstable-pitch",
                   np.where(~roll_yaw, "unstable-roll-yaw",
                            np.where(k3 > 0, "lagrange", "debra-delp")))
    top = np.abs(m).max(-1)
    equal = ((np.abs(I1 - I2) <= rtol * top) | (np.abs(I2 - I3) <= rtol * top)
             | (np.abs(I1 - I3) <= rtol * top))
    return np.asarray(np.where(equal, "marginal", out), dtype="<U17")


# -- Newton on the nine equations, batched ----------------------------------------------------
@dataclasses.dataclass
class _Iterate:
    """The unknowns of a batch, updated in place: attitude and positions ``p_hi + p_lo``."""

    theta: np.ndarray  # (n, 3)
    p_hi: np.ndarray  # (n, 2, 3)
    p_lo: np.ndarray  # (n, 2, 3)

    def copy(self) -> _Iterate:
        return _Iterate(self.theta.copy(), self.p_hi.copy(), self.p_lo.copy())

    def take(self, rows) -> _Iterate:
        return _Iterate(self.theta[rows], self.p_hi[rows], self.p_lo[rows])


def _scales(arrays: SystemArrays, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fixed scales of the equations: trace(I)/2 [kg m^2] and the tidal force 3 w^2 |c| [N]."""
    inertia = system_inertia(arrays, p)
    i_scale = np.trace(inertia, axis1=-2, axis2=-1) / 2.0
    c = np.einsum("...ij,...jk->...ik", arrays.reduced_masses, p)
    f_scale = 3.0 * np.asarray(arrays.rate) ** 2 * np.max(np.sqrt(dot(c, c)), -1)
    return i_scale, np.maximum(f_scale, np.finfo(float).tiny)


def _pinned_rows(pinned: np.ndarray) -> np.ndarray:
    """(n, 9): the rows replaced by ``theta_j - pin_j`` (a pinned angle)."""
    return np.concatenate([pinned, np.zeros((pinned.shape[0], 6), dtype=bool)], -1)


def _scaled(pc, theta, pinned, pin_value, i_scale, f_scale) -> np.ndarray:
    n = theta.shape[0]
    r = np.empty((n, 9))
    r[:, 0:3] = np.where(pinned, theta - pin_value, pc["r_att"] / i_scale[:, None])
    r[:, 3:9] = pc["r_force"].reshape(n, 6) / f_scale[:, None]
    return r


def _converged(arrays, pc, r, f_scale, ftol, atol) -> np.ndarray:
    """Force imbalance on each end mass <= ftol x its tension scale (the sum of |T| on it, or
    the tidal force if larger), and every (scaled) attitude row <= atol."""
    nb = arrays.tether_mass.shape[0]
    tsum = np.abs(pc["tension"][..., :nb]) @ arrays.one_hot.T  # (n, 2)
    if arrays.has_pp:
        tsum = tsum + np.abs(pc["tension"][..., nb:])
    scale = np.maximum(tsum, f_scale[:, None])
    rf = pc["r_force"]
    return ((np.sqrt(dot(rf, rf)) / scale).max(-1) <= ftol) & (np.abs(r[:, 0:3]).max(-1) <= atol)


def _inverse(J: np.ndarray) -> np.ndarray:
    """J^-1 for a stack; the pseudo-inverse where J is singular (a free direction stays)."""
    with np.errstate(all="ignore"):
        try:
            inv = np.linalg.inv(J)
            bad = ~np.all(np.isfinite(inv), (-2, -1))
        except np.linalg.LinAlgError:
            inv = np.empty_like(J)
            bad = np.ones(J.shape[0], dtype=bool)
    if bad.any():
        inv[bad] = np.linalg.pinv(J[bad], rcond=1e-13)
    return inv


def _take(pc: dict, keep) -> dict:
    return {k: v[keep] for k, v in pc.items()}


def _newton(arrays, it: _Iterate, pinned, pin_value, i_scale, f_scale, *, max_iter=60,
            ftol=1e-13, atol=1e-13, arc=False) -> tuple[np.ndarray, np.ndarray]:
    """Damped Newton on the scaled nine equations, in place on ``it``, batched.

    The step is ``-J^-1 r`` (the pseudo-inverse where J is singular or the step absurd: a
    free direction stays where it is); the line search backtracks on the natural level
    function ``|W J_k^-1 r(x_k + t dx)|`` (Deuflhard), which must fall by ``(1 - t/4)``, W
    weighting theta by the inertia radius.  (With stiff tethers a force-norm test rejects the
    full step again and again: a sideways move y stretches a tether by ``y^2 / 2s``, a large
    force that the next step removes by a tiny move.)  Positions are updated exactly
    (double-double).  Converged (:func:`_converged`) before each step, or at the rounding
    floor: a full step that no longer halves a residual already below 1e-10.  Members leave
    the batch as they converge, or when the line search fails.  Returns ``iterations,
    converged`` (n,).  ``arc``: the end masses on a single tether move on arcs
    (:func:`arc_correction`).
    """
    n = it.theta.shape[0]
    iterations = np.zeros(n, dtype=int)
    converged = np.zeros(n, dtype=bool)
    live = np.arange(n)
    a = arrays
    rad = np.sqrt(i_scale / arrays.total_mass)  # inertia radius [m]
    pc = _pieces(a, it.theta, it.p_hi, it.p_lo)
    r = _scaled(pc, it.theta, pinned, pin_value, i_scale, f_scale)
    stalled = np.zeros(n, dtype=bool)
    for k in range(max_iter + 1):
        done = _converged(a, pc, r, f_scale[live], ftol, atol) | stalled
        converged[live[done]] = True
        if done.any():
            keep = ~done
            live, a, pc, r = live[keep], a.take(keep), _take(pc, keep), r[keep]
        if not len(live) or k == max_iter:
            break
        th, ph, pl = it.theta[live], it.p_hi[live], it.p_lo[live]
        pin, pv = pinned[live], pin_value[live]
        isc, fsc = i_scale[live], f_scale[live]
        J = relative_equilibrium_jacobian(a, th, pc["p"], pc)
        J[:, 0:3, :] /= isc[:, None, None]
        J[:, 3:9, :] /= fsc[:, None, None]
        J = np.where(_pinned_rows(pin)[:, :, None], np.broadcast_to(np.eye(9), J.shape), J)
        Jinv = _inverse(J)
        step = -(Jinv @ r[..., None])[..., 0]
        size = np.abs(ph).max((-2, -1)) + 1.0
        bad = (np.abs(step[:, 0:3]).max(-1) > np.pi) | (np.abs(step[:, 3:9]).max(-1) > 10 * size)
        if bad.any():  # nearly singular: LU amplified a free direction; minimum-norm step
            Jinv[bad] = np.linalg.pinv(J[bad], rcond=1e-13)
            step[bad] = -(Jinv[bad] @ r[bad][..., None])[..., 0]
        wgt = np.concatenate([np.broadcast_to(rad[live][:, None], (len(live), 3)),
                              np.ones((len(live), 6))], -1)
        merit = np.sqrt(dot(wgt * step, wgt * step))
        th_t, ph_t, pl_t, pc_t, r_t, t = _line_search(
            a, (th, ph, pl), step, Jinv, wgt, merit, size, (pin, pv, isc, fsc), arc=arc)
        it.theta[live], it.p_hi[live], it.p_lo[live] = th_t, ph_t, pl_t
        iterations[live] += 1
        r_norm, r_prev = np.sqrt(dot(r_t, r_t)), np.sqrt(dot(r, r))
        pc, r = pc_t, r_t
        stalled = (r_norm > 0.5 * r_prev) & (t == 1.0) & (r_norm <= 1e-10)
        lost = t < 1e-9  # the line search failed: stop there, not converged
        if lost.any():
            keep = ~lost
            live, a, pc, r, stalled = live[keep], a.take(keep), _take(pc, keep), r[keep], \
                stalled[keep]
    return iterations, converged


def arc_correction(arrays: SystemArrays, p: np.ndarray, dp: np.ndarray) -> np.ndarray:
    """The second-order correction (n, 2, 3) that moves each end mass hanging on a single
    tether (no P1–P2 tether) along the arc about its attachment instead of the straight line
    ``p + dp``: to the direction of ``p + dp`` at the length ``s + u . dp`` that the linear
    step predicts.

    A Newton step is linear in the positions; where the attitude has to turn far (a tether
    attached at or near the body's mass centre leaves the body free to turn under its own
    gravity gradient while the end mass stays on the local vertical), the end mass must swing
    sideways in F_R by ``y``, and the straight step stretches a stiff tether by ``y^2 / 2s``:
    a force the line search cannot accept for a tidal load millions of times smaller, so
    Newton crawls.  On the arc the stretch is what the linearization said.  The correction is
    ``-(s + dp) |dp_perp|^2 / ((s' + |s + dp|) |s + dp|)`` with ``s' = s + u . dp`` (the
    difference of the two lengths without cancellation), zero for the other end masses.

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> import dataclasses
    >>> from gyricstab.model.system import Tether
    >>> one = dataclasses.replace(plate_antenna(), tethers=(
    ...     Tether("body", "P1", length=300.0, EA=1e5, attach=(0.0, 0.0, 0.0)),
    ...     Tether("body", "P2", length=300.0, EA=1e5, attach=(0.0, 0.0, 0.0))))
    >>> a = SystemArrays.from_system(one)
    >>> p = np.array([[[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]]])
    >>> dp = np.array([[[30.0, 0.0, 0.0], [0.0, 0.0, 0.0]]])
    >>> q = p + dp + arc_correction(a, p, dp)
    >>> float(np.linalg.norm(q[0, 0]))        # on the arc: the length is kept
    300.0
    """
    corr = np.zeros(np.broadcast_shapes(np.shape(p), np.shape(dp)))
    if arrays.has_pp:
        return corr
    n = corr.shape[0]
    attach = np.broadcast_to(arrays.attach, (n, *np.shape(arrays.attach)[-2:]))
    for i in range(2):
        mine = np.flatnonzero(np.asarray(arrays.tether_mass) == i)
        if len(mine) != 1:
            continue
        s = p[:, i, :] - attach[:, mine[0], :]
        d = dp[:, i, :]
        with np.errstate(all="ignore"):
            length = np.sqrt(dot(s, s))
            radial = dot(s, d) / length
            perp = d - (radial / length)[:, None] * s
            moved = s + d
            reach = np.sqrt(dot(moved, moved))
            c = -moved * (dot(perp, perp) / ((length + radial + reach) * reach))[:, None]
        fine = np.all(np.isfinite(c), -1) & (length + radial > 0)
        corr[:, i, :] = np.where(fine[:, None], c, 0.0)
    return corr


def _line_search(a, x, step, Jinv, wgt, merit, size, scaling, per_round=4, arc=False):
    """The line search of :func:`_newton` (:func:`_backtrack`): the first length whose
    natural level function ``|W J^-1 r(x + t dx)|`` falls by ``(1 - t/4)`` (or is at the
    rounding floor, or ``t < 1e-9``).  With ``arc``, each end mass on a single tether moves
    along the arc about its attachment (:func:`arc_correction`).  Returns the trial ``theta,
    p_hi, p_lo``, its pieces, its scaled residual and ``t``."""
    th, ph, pl = x
    pin, pv, isc, fsc = scaling

    def evaluate(rows, t):  # rows: an index array, or slice(None) for every member
        th_c = th[rows] + t[:, None] * step[rows, 0:3]
        a_c = a if isinstance(rows, slice) else a.take(rows)
        dp = t[:, None, None] * step[rows, 3:9].reshape(-1, 2, 3)
        if arc:
            dp = dp + arc_correction(a_c, ph[rows] + pl[rows], dp)
        ph_c, pl_c = dd_add(ph[rows], pl[rows], dp)
        pc_c = _pieces(a_c, th_c, ph_c, pl_c)
        r_c = _scaled(pc_c, th_c, pin[rows], pv[rows], isc[rows], fsc[rows])
        corr = wgt[rows] * (Jinv[rows] @ r_c[..., None])[..., 0]
        m_c = np.sqrt(dot(corr, corr))
        ok = (((m_c <= (1.0 - 0.25 * t) * merit[rows]) | (m_c <= 1e-14 * (size[rows] + 1.0))
               | (t < 1e-9)) & np.isfinite(m_c))
        return [th_c, ph_c, pl_c, pc_c, r_c], ok

    trial, t = _backtrack(evaluate, len(th), per_round=per_round)
    return (*trial, t)


def _robust_newton(arrays, it: _Iterate, pinned, pin_value, i_scale, f_scale, *, max_iter=60,
                   ftol=1e-13, atol=1e-13, budget=15, soft_strain=1e-2, ratio=100.0):
    """:func:`_newton` for ``budget`` iterations; then, where it failed, a continuation in the
    tether stiffness from the starting point.

    Stiff tethers make the force balance strongly nonlinear across the tethers (a sideways
    move y stretches a tether by ``y^2 / 2s``), so Newton's basin shrinks like
    ``sqrt(s (s - l))``.  A member that has not converged restarts with every stiffness
    scaled down to a strain of about ``soft_strain``, then stiffened by ``ratio`` per stage
    up to its own: each stage moves the masses by about the previous stretch, well inside
    the next one's basin.  Where that fails too and an end mass hangs on a single tether,
    Newton runs again with that end mass moving on arcs (:func:`arc_correction`), from the
    start and then from the body's own principal axes with the end masses on the local
    vertical (:func:`_vertical_start`); a result is taken where it converges with every
    tether taut.  A member solved before these last stages gets the same bits as without
    them.  Returns ``iterations, converged``.
    """
    start = it.copy()
    its, conv = _newton(arrays, it, pinned, pin_value, i_scale, f_scale,
                        max_iter=min(budget, max_iter), ftol=ftol, atol=atol)
    if conv.all() or max_iter <= budget:
        return its, conv
    bad = np.flatnonzero(~conv)
    a = arrays.take(bad)
    sub = _Iterate(start.theta[bad].copy(), start.p_hi[bad].copy(), start.p_lo[bad].copy())
    pin, pv, isc, fsc = pinned[bad], pin_value[bad], i_scale[bad], f_scale[bad]
    # the strain the tidal load would cause: 3 w^2 |c| / (sum of k on the mass x its length)
    k_sum = np.abs(a.k) @ a.one_hot.T if a.k.shape[-1] else np.zeros((len(bad), 2))
    if a.has_pp:
        k_sum = k_sum + np.abs(np.asarray(a.pp_k))[:, None]
    lmax = np.max(a.length, -1) if a.length.shape[-1] else np.asarray(a.pp_length)
    strain = fsc / np.maximum(k_sum.min(-1) * lmax, np.finfo(float).tiny)
    factor = np.minimum(1.0, strain / soft_strain)
    total = its[bad].copy()
    conv_s = np.zeros(len(bad), dtype=bool)
    # each member's own stages (factor, factor * ratio, ... up to 1, then its final one),
    # whatever the others': a member's solve does not depend on the batch it is in
    active = np.arange(len(bad))
    while len(active):
        final = factor[active] >= 1.0
        for part, last in ((active[final], True), (active[~final], False)):
            if not len(part):
                continue
            st = a.take(part)
            stage = dataclasses.replace(st, k=st.k * factor[part, None],
                                        pp_k=np.asarray(st.pp_k) * factor[part])
            one = _Iterate(sub.theta[part], sub.p_hi[part], sub.p_lo[part])
            it_s, c_s = _newton(stage, one, pin[part], pv[part], isc[part], fsc[part],
                                max_iter=max_iter - budget, ftol=ftol if last else 1e-9,
                                atol=atol if last else 1e-9)
            sub.theta[part], sub.p_hi[part], sub.p_lo[part] = one.theta, one.p_hi, one.p_lo
            total[part] += it_s
            conv_s[part] = c_s
        active = active[~final]
        factor[active] = np.minimum(1.0, factor[active] * ratio)
    # Last, where an end mass hangs on a single tether: Newton again with that end mass moving
    # on arcs, from the start and then from the body's own principal axes with the end masses
    # on the local vertical; taken where it converges with every tether taut
    first = _Iterate(start.theta[bad], start.p_hi[bad], start.p_lo[bad])
    for make in ((lambda: first, lambda: _vertical_start(a, first, pin))
                 if _single_tether(a) else ()):
        again = np.flatnonzero(~conv_s)
        if not len(again):
            break
        one, st = make().take(again), a.take(again)
        it_a, c_a = _newton(st, one, pin[again], pv[again], isc[again], fsc[again],
                            max_iter=max_iter, ftol=ftol, atol=atol, arc=True)
        tension = _pieces(st, one.theta, one.p_hi, one.p_lo)["tension"]
        take = c_a & (np.all(tension > 0, -1) if tension.shape[-1] else True)
        rows = again[take]
        sub.theta[rows], sub.p_hi[rows], sub.p_lo[rows] = \
            one.theta[take], one.p_hi[take], one.p_lo[take]
        total[again] += it_a
        conv_s[rows] = True
    it.theta[bad], it.p_hi[bad], it.p_lo[bad] = sub.theta, sub.p_hi, sub.p_lo
    its, conv = its.copy(), conv.copy()
    its[bad], conv[bad] = total, conv_s
    return its, conv


def _vertical_start(arrays: SystemArrays, it: _Iterate, pinned) -> _Iterate:
    """The attitude that puts the body's own principal axes on the orbital axes (the
    assignment continued from the design; pinned angles at 0), and each end mass on the local
    vertical at its distance along the nadir of ``it``: the equilibrium where the tethers do
    not torque the body (attached at its mass centre)."""
    theta, _ = principal_guess(np.broadcast_to(arrays.body_inertia, (len(it.theta), 3, 3)))
    theta = np.where(pinned, 0.0, theta)
    o3 = dcm_123(theta)[..., :, 2]  # the nadir axis in F_R
    along = (it.p_hi + it.p_lo) @ dcm_123(it.theta)[..., :, 2:3]  # (n, 2, 1)
    return _Iterate(theta, along * o3[:, None, :], np.zeros_like(it.p_lo))


def _single_tether(arrays: SystemArrays) -> bool:
    """Whether an end mass hangs on a single tether (and no P1–P2 tether joins them)."""
    counts = np.bincount(np.asarray(arrays.tether_mass, dtype=int), minlength=2)
    return not arrays.has_pp and bool(np.any(counts == 1))


# -- the solvers ------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class RelativeEquilibrium:
    """A batch of relative equilibria (leading dimensions as ``arrays.rate``).

    Attributes
    ----------
    attitude : array (..., 3)
        1-2-3 Euler angles theta0 of F_R relative to F_O [rad] (Eq. 34), ``theta2`` in
        [-pi/2, pi/2], the others in (-pi, pi].  Zero (exactly) for a nadir-aligned design.
    p : array (..., 2, 3)
        End-mass positions [m, F_R] (the doubles nearest ``p + p_lo``).
    p_lo : array (..., 2, 3)
        The positions' parts below one ulp of ``p`` [m]: zero from the plain double solve.
    tensions : array (..., n_tethers)
        [N], internal order (body tethers, then P1–P2), two-sided law (slack: negative).
    residual_force : array (...)
        Largest force-imbalance component on an end mass [N].
    residual_torque : array (..., 3)
        :func:`residual_torque` of the system inertia in F_O [N m, F_O].
    inertia, inertia_O : array (..., 3, 3)
        The system's centroidal inertia in F_R and in F_O (``C^T I C``: diagonal at a
        relative equilibrium) [kg m^2].
    assignment : array (..., 3) of int
        :func:`assignment_of` the moments about (along-track, orbit-normal, nadir).
    pinned : array (...) of int
        Where two principal moments coincide (relative gap <= :data:`DEGENERATE_RTOL`): the
        Euler angle held at 0 (0 roll, 1 pitch, 2 yaw: the angle about the orbital axis
        nearest the principal axis of the distinct moment); else -1.
    iterations : array (...) of int
        Newton iterations, every stage included.
    converged, taut : array (...) of bool
        Converged; every tension > 0.
    on_side : array (...) of bool
        Every end mass on the side of the mass centre it started on
        (:func:`on_design_side`; True where the solve did not converge: not judged).
    method : array (...) of str
        ``"nadir"`` (:func:`solve_positions`: aligned, tensions resolved in double),
        ``"nadir-resolved"`` (aligned; positions as double-doubles for a stiff tether's
        stretch, angles held at 0) or ``"tilted"`` (all nine unknowns).
    """

    attitude: np.ndarray
    p: np.ndarray
    p_lo: np.ndarray
    tensions: np.ndarray
    residual_force: np.ndarray
    residual_torque: np.ndarray
    inertia: np.ndarray
    inertia_O: np.ndarray
    assignment: np.ndarray
    pinned: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    taut: np.ndarray
    method: np.ndarray
    on_side: np.ndarray

    def take(self, idx) -> RelativeEquilibrium:
        """The members ``idx`` of a flat batch."""
        return RelativeEquilibrium(**{f.name: np.asarray(getattr(self, f.name))[idx]
                                      for f in dataclasses.fields(self)})


def _degenerate_pin(inertia: np.ndarray, rtol: float) -> tuple[np.ndarray, np.ndarray]:
    """(n,) the Euler angle to pin where two principal moments coincide, else -1: the angle
    about the orbital axis nearest the principal axis of the distinct moment (small tilt);
    and (n,) the smallest gap between principal moments, relative to the largest."""
    lam, V = np.linalg.eigh(inertia)
    top = np.maximum(np.abs(lam[:, 2]), np.finfo(float).tiny)
    gaps = np.diff(lam, axis=-1) / top[:, None]  # (n, 2): lam1 - lam0, lam2 - lam1
    degenerate = gaps.min(-1) <= rtol
    distinct = np.where(gaps[:, 0] <= gaps[:, 1], 2, 0)  # rank of the distinct moment
    v = V[np.arange(len(lam)), :, distinct]
    return np.where(degenerate, np.argmax(np.abs(v), -1), -1), gaps.min(-1)


def _degenerate_pin_aligned(inertia: np.ndarray, rtol: float) -> np.ndarray:
    """:func:`_degenerate_pin` of an aligned inertia (:func:`_aligned`), without eigh: its
    products are at most ALIGNED_ATOL of the moment gaps, so its principal moments are its
    diagonal and their axes F_R's."""
    d = np.diagonal(inertia, axis1=-2, axis2=-1)
    top = np.maximum(np.abs(d).max(-1), np.finfo(float).tiny)
    pair = np.abs(d[:, [1, 0, 0]] - d[:, [2, 2, 1]]) / top[:, None]  # (I2, I3), (I1, I3), ...
    k = np.argmin(pair, -1)  # the axis *not* in the closest pair: the distinct moment's
    return np.where(pair[np.arange(len(d)), k] <= rtol, k, -1)


def _aligned(inertia: np.ndarray) -> np.ndarray:
    """(n,) F_R is the equilibrium attitude to :data:`ALIGNED_ATOL`: each product of inertia
    within ALIGNED_ATOL of the gap between its two moments (the small-angle offset
    ``I_ij / (I_ii - I_jj)``), and within :data:`PRINCIPAL_RTOL` of the largest moment."""
    off = np.abs(inertia[..., [0, 0, 1], [1, 2, 2]])
    d = np.diagonal(inertia, axis1=-2, axis2=-1)
    gap = np.abs(d[..., [0, 0, 1]] - d[..., [1, 2, 2]])
    return np.all(off <= ALIGNED_ATOL * gap, -1) & principal_axes_aligned(inertia)


def _finish(af, it: _Iterate, iterations, converged, pinned_idx, method) -> RelativeEquilibrium:
    pc = _pieces(af, it.theta, it.p_hi, it.p_lo)
    IO = pc["inertia_O"]
    T = pc["tension"]
    return RelativeEquilibrium(
        attitude=it.theta, p=it.p_hi, p_lo=it.p_lo, tensions=T,
        residual_force=np.abs(pc["r_force"]).max((-2, -1)),
        residual_torque=residual_torque(IO, af.rate), inertia=pc["inertia"], inertia_O=IO,
        assignment=assignment_of(np.diagonal(IO, axis1=-2, axis2=-1)), pinned=pinned_idx,
        iterations=iterations, converged=converged,
        taut=np.all(T > 0, -1) if T.shape[-1] else np.ones(len(T), dtype=bool),
        method=np.full(len(T), method, dtype="<U14"), on_side=np.ones(len(T), dtype=bool),
    )


def _reshape(sol: RelativeEquilibrium, batch: tuple) -> RelativeEquilibrium:
    def shp(x):
        x = np.asarray(x)
        return x.reshape(tuple(batch) + x.shape[1:])

    return RelativeEquilibrium(**{f.name: shp(getattr(sol, f.name))
                                  for f in dataclasses.fields(sol)})


def _flat(arrays: SystemArrays, guess) -> tuple[SystemArrays, np.ndarray, tuple]:
    batch = np.shape(arrays.rate)
    n = int(np.prod(batch)) if batch else 1
    p0 = np.array(np.broadcast_to(guess, (*batch, 2, 3)), dtype=float).reshape(n, 2, 3)
    af = arrays if batch == (n,) else arrays.flatten()
    return af, p0, batch


def solve_relative_equilibrium(
    arrays: SystemArrays, guess, *, nadir: bool = False, start: str = "principal",
    assignment=None, pin: str | int | None = "auto", degenerate_rtol: float = DEGENERATE_RTOL,
    balanced=False, max_iter: int = 60, ftol: float = 1e-13, atol: float = 1e-13,
) -> RelativeEquilibrium:
    """Solve for a relative equilibrium: the attitude and the end-mass positions, batched.

    Newton's method on the nine equations of :func:`relative_equilibrium_residual` with the
    analytic Jacobian (:func:`relative_equilibrium_jacobian`), the positions carried as
    double-doubles so that a stiff tether's stretch, hence its tension, is resolved at any
    strain; it stops on the force residual (``ftol`` of the tensions on each end mass) and
    the products of inertia (``atol`` of trace(I)/2), then takes one more step.  Where Newton
    fails within 15 iterations it restarts with a continuation in tether stiffness.

    Stages: (1) unless ``balanced``, a loose nadir force balance (angles at 0); (2) the
    degeneracy test: where two principal moments of the system inertia there coincide
    (relative gap <= ``degenerate_rtol``), the equilibria form a family and the Jacobian is
    singular: the Euler angle about the axis of the distinct moment is pinned at 0 and the
    product of inertia in the degenerate plane dropped; (3) the start: the attitude that puts
    the principal axes on the orbital axes with the assignment continued from the design
    (:func:`principal_guess`), or ``theta = 0``; (4) Newton, a polishing step, and the
    canonical angles.

    Parameters
    ----------
    arrays : SystemArrays
        One system or a batch.
    guess : array (..., 2, 3)
        Starting end-mass positions [m, F_R] (broadcast to the batch).
    nadir : bool
        Hold all three angles at 0 (an aligned design whose tensions need resolving).
    start : {"principal", "zero"}
        The starting attitude (ignored with ``nadir``).
    assignment : 3 ints, optional
        Another principal-axis assignment (ranks about along-track, orbit-normal, nadir,
        :func:`assignment_of`); implies ``start="principal"``.
    pin : "auto", int or None
        ``"auto"``: pin as in stage (2); an int: always pin that angle; None: never.
    degenerate_rtol : float
    balanced : bool or array (...) of bool
        ``guess`` already balances the end masses at ``theta = 0`` (skips stage 1).
    max_iter : int
    ftol, atol : float

    Returns
    -------
    RelativeEquilibrium

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> body = [[6e5, 0.0, 2e4], [0.0, 1.2e6, 0.0], [2e4, 0.0, 1.7e6]]   # a product I13
    >>> a = SystemArrays.from_system(plate_antenna().replace("body.inertia", body))
    >>> sol = solve_relative_equilibrium(a, [[0, 0, 300.0], [0, 0, -300.0]])
    >>> np.degrees(sol.attitude).round(4) + 0.0, bool(sol.converged), str(sol.method)
    (array([0.    , 0.0441, 0.    ]), True, 'tilted')
    >>> bool(np.abs(sol.residual_torque).max() < 1e-9)        # [N m]
    True
    """
    af, p0, batch = _flat(arrays, guess)
    n = len(p0)
    it = _Iterate(np.zeros((n, 3)), p0.copy(), np.zeros_like(p0))
    all_pinned = np.ones((n, 3), dtype=bool)
    zeros3 = np.zeros((n, 3))
    total = np.zeros(n, dtype=int)
    if not nadir:
        pre = ~np.broadcast_to(np.asarray(balanced, dtype=bool), batch).reshape(n)
        if pre.any():
            i_s, f_s = _scales(af, p0)
            sub = _Iterate(it.theta[pre], it.p_hi[pre], it.p_lo[pre])
            k, _ = _robust_newton(af.take(pre), sub, all_pinned[pre], zeros3[pre], i_s[pre],
                                  f_s[pre], max_iter=max_iter, ftol=1e-6, atol=np.inf)
            it.p_hi[pre], it.p_lo[pre] = sub.p_hi, sub.p_lo
            total[pre] += k
    i_scale, f_scale = _scales(af, it.p_hi)
    inertia = system_inertia(af, it.p_hi)
    degenerate, gap = _degenerate_pin(inertia, degenerate_rtol)
    if nadir:
        pinned = all_pinned
    else:
        if pin == "auto":
            pin_idx = degenerate
        else:
            pin_idx = np.full(n, -1 if pin is None else int(pin))
        pinned = pin_idx[:, None] == np.arange(3)[None, :]
        if start == "principal" or assignment is not None:
            theta, _ = principal_guess(inertia, assignment)
            if assignment is None:  # a family: start on its member at theta = 0
                theta = np.where((pin_idx >= 0)[:, None], 0.0, theta)
            it.theta = np.where(pinned, 0.0, theta)
        elif start != "zero":
            raise ParameterError("start", start, "'principal' or 'zero'")
    k, conv = _robust_newton(af, it, pinned, zeros3, i_scale, f_scale, max_iter=max_iter,
                             ftol=ftol, atol=atol)
    total += k
    # One more step where a small principal-moment gap amplifies the attitude tolerance
    # (atol / gap above 1e-10 rad): the angles then sit at rounding there too.
    polish = np.flatnonzero((gap < 1e-3) & conv) if max_iter > 1 else np.zeros(0, dtype=int)
    if len(polish):
        sub = _Iterate(it.theta[polish], it.p_hi[polish], it.p_lo[polish])
        k, _ = _newton(af.take(polish), sub, pinned[polish], zeros3[polish], i_scale[polish],
                       f_scale[polish], max_iter=1, ftol=0.0, atol=0.0)
        it.theta[polish], it.p_hi[polish], it.p_lo[polish] = sub.theta, sub.p_hi, sub.p_lo
        total[polish] += k
    it.theta = euler_123_from_dcm(dcm_123(it.theta))
    sol = _finish(af, it, total, conv, degenerate, "nadir-resolved" if nadir else "tilted")
    return _reshape(sol, batch)


def _tensions_resolved(arrays, p, r, tensions, rtol: float) -> np.ndarray:
    """(n,) whether the double solve of :func:`solve_positions` holds every tension to
    :data:`TENSION_RTOL`.

    A tension ``k (s - l)`` evaluated at double positions p is off by ``k`` times the error
    of its stretch, which has two parts:

    * rounding: p is the double nearest the solution (``eps/2`` of each component), and
      ``s = |p - a|`` formed in double is good to about ``1.75 eps s``; with
      ``s <= |p| + |a|`` both together are below ``4 eps (|p| + |a|)`` (worst case);
    * the solve: Newton stops when the step (or the next one, by quadratic convergence) is
      below ``rtol (|p| + 1)``, and is then that close.

    So the relative error is at most ``(4 eps (|p| + |a|) + rtol (|p| + 1)) / (s - l)``; where
    that bound is below TENSION_RTOL / 10 (a strain above about 1e-4) the tension is resolved.
    Elsewhere the solve's part is measured instead of bounded: one Newton correction
    ``dp = -J^-1 r(p)`` at the solution (the remaining error, to second order), whose axial
    part ``u . dp`` is the stretch's error; the tension is resolved when
    ``(|u . dp| + 4 eps (|p| + |a|)) / (s - l) <= TENSION_RTOL / 2`` (a factor 2 for the
    first-order estimate).  The rounding part alone then sets the threshold: a strain of at
    least ``8 eps (|p| + |a|) / (s TENSION_RTOL)``, about 2e-7 (``|a| << |p| ~ s``); below it,
    double positions cannot hold a tension to 1e-8 however well they are solved.
    """
    n = len(p)
    nb = arrays.tether_mass.shape[0]
    k = np.broadcast_to(arrays.k, (n, nb))
    if arrays.has_pp:
        k = np.concatenate([k, np.broadcast_to(arrays.pp_k, (n,))[:, None]], -1)
    if not k.shape[-1]:
        return np.ones(n, dtype=bool)
    with np.errstate(all="ignore"):
        stretch = np.where(k > 0, tensions / np.where(k > 0, k, 1.0), np.inf)
        size_p = np.abs(p).max((-2, -1))
        size_a = (np.abs(arrays.attach).max((-2, -1)) if nb else np.zeros(n))
        floor = 4.0 * _EPS * (size_p + size_a)
        pnorm = np.sqrt(np.sum(p**2, axis=(-2, -1)))
        bound = (floor + rtol * (pnorm + 1.0)) / stretch.min(-1)
    ok = bound <= TENSION_RTOL / 10.0
    check = np.flatnonzero(~ok & (stretch.min(-1) > 0))
    if len(check):
        a = arrays.take(check)
        q = p[check]
        dp = newton_step(balance_jacobian(a, q), r[check].reshape(-1, 6, 1)).reshape(-1, 2, 3)
        x = q[:, a.tether_mass, :] - a.attach
        moves = dp[:, a.tether_mass, :]
        if a.has_pp:
            x = np.concatenate([x, (q[:, 1] - q[:, 0])[:, None]], 1)
            moves = np.concatenate([moves, (dp[:, 1] - dp[:, 0])[:, None]], 1)
        with np.errstate(all="ignore"):
            ds = np.abs(dot(x, moves)) / np.sqrt(dot(x, x))
            est = ((ds + floor[check, None]) / stretch[check]).max(-1)
        ok[check] = est <= TENSION_RTOL / 2.0
    return ok


def solve_equilibrium(arrays: SystemArrays, guess, max_iter: int = EQUILIBRIUM_ITER,
                      rtol: float = 1e-13) -> RelativeEquilibrium:
    """The relative equilibrium of every member of a batch: the fast solve where it suffices.

    First :func:`solve_positions` (the end-mass partitions of Eq. 53 at ``theta = 0``, in
    double) for the whole batch.  Its result stands where the design is aligned (each
    product of inertia at most :data:`ALIGNED_ATOL` of its moment gap: the attitude offset is
    zero to rounding) and the double positions hold every tension to :data:`TENSION_RTOL`
    (:func:`_tensions_resolved`); a slack aligned member stands too (the slack is the
    answer).  The other members go to :func:`solve_relative_equilibrium`, started from the
    double solve where it converged: with the angles held at 0 (``"nadir-resolved"``) where
    the design is aligned, with all nine unknowns (``"tilted"``) where it is not.  So an
    aligned design in a sweep pays for nothing but the checks.

    A member that converged with an end mass on or behind the plane through the mass centre
    opposite its starting position (:func:`on_design_side`: soft tethers at a high orbit
    rate let Newton's first steps swing it across, to the mirror image or beyond) is solved
    once more from its starting direction at the distance found; where that lands on the
    design's side it is taken, else ``on_side`` stays False (:func:`off_side_error`).

    Parameters
    ----------
    arrays : SystemArrays
        One system or a batch.
    guess : array (..., 2, 3)
        Starting end-mass positions [m, F_R].
    max_iter : int
        Newton iterations allowed per stage (the fast solve: at most :data:`FAST_ITER`).
    rtol : float
        The step tolerance of :func:`solve_positions`.

    Returns
    -------
    RelativeEquilibrium

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.stack([SystemArrays.from_system(s) for s in (
    ...     plate_antenna(), plate_antenna(altitude=500e3, EA=3e8))])
    >>> sol = solve_equilibrium(a, [[0, 0, 300.0], [0, 0, -300.0]])
    >>> sol.method.tolist(), sol.attitude.tolist()[1]
    (['nadir', 'nadir-resolved'], [0.0, 0.0, 0.0])
    >>> float(sol.tensions[1, 0] / (1e6 * 300.0))       # the stiff tether's strain
    1.8...e-10
    """
    af, p0, batch = _flat(arrays, guess)
    p0 = taut_start(af, p0)
    sol = _solve_flat(af, p0, max_iter, rtol)
    return _reshape(_design_side(af, p0, sol, max_iter, rtol), batch)


def taut_start(arrays: SystemArrays, guess) -> np.ndarray:
    """The starting positions with each end mass whose body tethers are all slack there, or
    all stretched beyond :data:`FAR_START` times their lengths, moved along its starting
    direction to where the last of them is just taut.

    A start inside the tethers' reach (a rough guess near the body, or inside it) has every
    tether of that end mass pushing in the two-sided law the solve uses, and Newton then
    finds the balance of pushing tethers: a slack equilibrium for want of a start (one far
    out, at 1e30 m, ends there too).  The direction, the side the end mass hangs on, is the
    user's; only the distance moves, to ``max_t d_t`` with ``|d_t g^ - a_t| = l_t`` (a
    tether that cannot reach the line is left out).  Any other start is kept as it is.

    Parameters
    ----------
    arrays : SystemArrays
        A flat batch (or one system).
    guess : array (n, 2, 3) or (2, 3)
        Starting end-mass positions [m, F_R].

    Returns
    -------
    numpy.ndarray, the shape of ``guess``

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna(length=120.0, width=80.0))
    >>> taut_start(a, [[0, 0, 20.0], [0, 0, -300.0]]).round(3).tolist()   # 300 m tethers
    [[0.0, 0.0, 291.204], [0.0, 0.0, -300.0]]
    """
    g = np.array(guess, dtype=float)
    flat = g.reshape(-1, 2, 3)
    n = len(flat)
    attach = np.broadcast_to(arrays.attach, (n, *np.shape(arrays.attach)[-2:]))
    length = np.broadcast_to(arrays.length, (n, np.shape(arrays.length)[-1]))
    for i in range(2):
        mine = np.flatnonzero(np.asarray(arrays.tether_mass) == i)
        if not len(mine):
            continue
        gi = flat[:, i, :]
        dist = np.sqrt(np.sum(gi * gi, -1))
        a, lt = attach[:, mine, :], length[:, mine]
        span = np.sqrt(np.sum((gi[:, None, :] - a) ** 2, -1))
        slack = (np.all(span < lt * (1.0 - 1e-9), -1)
                 | np.all(span > FAR_START * lt, -1)) & (dist > 0)
        if not slack.any():
            continue
        u = gi[slack] / dist[slack, None]
        au = np.einsum("kj,ktj->kt", u, a[slack])
        disc = au * au - np.sum(a[slack] ** 2, -1) + lt[slack] ** 2
        with np.errstate(invalid="ignore"):
            d = np.where(disc >= 0, au + np.sqrt(np.maximum(disc, 0.0)), -np.inf).max(-1)
        ok = np.isfinite(d) & (d > 0)
        rows = np.flatnonzero(slack)[ok]
        flat[rows, i, :] = u[ok] * d[ok, None]
    return flat.reshape(g.shape)


def _solve_flat(af: SystemArrays, p0: np.ndarray, max_iter: int, rtol: float):
    """:func:`solve_equilibrium` of a flat batch from ``p0``, before the design-side check."""
    n = len(p0)
    # (the fast solve gets at most FAST_ITER iterations: a member it has not solved by then
    # is handed to the more robust relative solve, with its stiffness continuation)
    p, _, iterations, conv = solve_positions(af, p0, max_iter=min(max_iter, FAST_ITER),
                                             rtol=rtol)
    with np.errstate(all="ignore"):
        r, tens = balance(af, p)
        inertia = system_inertia(af, p)
    finite = np.all(np.isfinite(p), (-2, -1)) & np.all(np.isfinite(tens), -1)
    solved = conv & finite
    aligned = solved & _aligned(np.where(finite[:, None, None], inertia, 0.0))
    taut = np.all(tens > 0, -1) if tens.shape[-1] else np.ones(n, dtype=bool)
    fast = aligned.copy()
    maybe = np.flatnonzero(aligned & taut)
    if len(maybe):
        fast[maybe] = _tensions_resolved(af.take(maybe), p[maybe], r[maybe], tens[maybe], rtol)
    pinned = np.full(n, -1)
    if aligned.any():
        pinned[aligned] = _degenerate_pin_aligned(inertia[aligned], DEGENERATE_RTOL)
    sol = RelativeEquilibrium(
        attitude=np.zeros((n, 3)), p=p, p_lo=np.zeros_like(p), tensions=tens,
        residual_force=np.abs(r).max((-2, -1)), residual_torque=residual_torque(inertia, af.rate),
        inertia=inertia, inertia_O=inertia,
        assignment=assignment_of(np.diagonal(inertia, axis1=-2, axis2=-1)), pinned=pinned,
        iterations=iterations, converged=conv, taut=taut,
        method=np.full(n, "nadir", dtype="<U14"), on_side=np.ones(n, dtype=bool),
    )
    if fast.all():
        return sol
    fields = {f.name: np.array(getattr(sol, f.name)) for f in dataclasses.fields(sol)}
    for members, nadir in ((np.flatnonzero(~fast & aligned), True),
                           (np.flatnonzero(~fast & ~aligned), False)):
        if not len(members):
            continue
        start = np.where(solved[members][:, None, None], p[members], p0[members])
        part = solve_relative_equilibrium(af.take(members), start, nadir=nadir,
                                          balanced=solved[members], max_iter=min(max_iter, 60))
        for name in fields:
            value = getattr(part, name)
            fields[name][members] = value + iterations[members] if name == "iterations" \
                else value
    return RelativeEquilibrium(**fields)


def on_design_side(p, guess, attitude=None) -> np.ndarray:
    """Every end mass on the side of the mass centre it started on, clear of the plane
    through the mass centre perpendicular to its starting position ``g_i``: ``p'_i . g_i >
    SIDE_RTOL |g_i|^2`` (an end mass pulled into the body sits on that plane to rounding),
    for each end mass that does not start at the mass centre itself.  ``p'_i`` is the
    position in the orbital axes (``C^T p_i`` at the attitude), where the starting positions
    are given (at theta = 0): a tilted equilibrium turns the body, not the side the end
    masses hang on.

    Parameters
    ----------
    p, guess : array_like (..., 2, 3)
        End-mass positions [m, F_R] and their starting positions [m].
    attitude : array_like (..., 3), optional
        The equilibrium's 1-2-3 Euler angles [rad] (zero when omitted).

    Returns
    -------
    numpy.ndarray (...) of bool

    Examples
    --------
    >>> g = [[0, 0, 300.0], [0, 0, -300.0]]
    >>> bool(on_design_side([[0, 0, 290.0], [0, 0, -280.0]], g))
    True
    >>> bool(on_design_side([[0, 0, -5533.0], [0, 0, 5533.0]], g))       # swung across
    False
    >>> bool(on_design_side(np.full((2, 3), 1e-29), g))                   # in the body
    False
    >>> half_turn = [[0, 0, -300.0], [0, 0, 300.0]]        # the body turned over, pitch pi
    >>> bool(on_design_side(half_turn, g, [0.0, np.pi, 0.0]))
    True
    >>> both_below = [[0, 0, -100.0], [0, 0, -300.0]]       # P1 started below: both there
    >>> bool(on_design_side([[0, 0, -292.9], [0, 0, -292.9]], both_below))   # one point
    False

    The two end masses must also end apart, more than ``SIDE_RTOL`` of the farther start
    (:func:`_masses_apart`): two end masses started on one side on the same tethers'
    geometry balance at one point, which is no configuration of two end masses.
    """
    return np.all(_masses_on_side(p, guess, attitude), -1) & _masses_apart(p, guess)


def _masses_apart(p, guess) -> np.ndarray:
    """(...) whether the end masses end apart: ``|p_1 - p_2| > SIDE_RTOL max_i |g_i|``."""
    p, g = np.asarray(p, dtype=float), np.asarray(guess, dtype=float)
    d = p[..., 0, :] - p[..., 1, :]
    scale = np.max(np.sum(g * g, -1), -1)
    with np.errstate(invalid="ignore"):
        return np.sum(d * d, -1) > SIDE_RTOL**2 * scale


def _masses_on_side(p, guess, attitude) -> np.ndarray:
    """:func:`on_design_side` for each end mass (..., 2)."""
    p, g = _in_orbital_axes(p, attitude), np.asarray(guess, dtype=float)
    gg = np.sum(g * g, -1)
    with np.errstate(invalid="ignore"):
        return (gg == 0) | (np.sum(p * g, -1) > SIDE_RTOL * gg)


def _in_orbital_axes(p, attitude) -> np.ndarray:
    """End-mass positions (..., 2, 3) in F_R resolved in the orbital axes, ``C^T p``."""
    p = np.asarray(p, dtype=float)
    if attitude is None or not np.any(attitude):
        return p
    return rotate_positions(np.asarray(attitude, dtype=float), p)


def _design_side(af, p0, sol: RelativeEquilibrium, max_iter: int, rtol: float):
    """The flat ``sol`` with its converged members that left their design side solved once
    more, from their starting directions at the distances found (the mirror image of a
    symmetric design's swing lands on the design's side in one step), and ``on_side``."""
    off = sol.converged & ~on_design_side(sol.p, p0, sol.attitude)
    if not off.any():
        return sol
    # only a member that swung out beyond its start gets a new start (the others, pulled
    # in, would start where they did)
    reach = np.sqrt(np.sum(sol.p**2, -1))
    gnorm = np.sqrt(np.sum(p0 * p0, -1))
    members = np.flatnonzero(off & np.any(reach > gnorm, -1))
    if not len(members):
        return dataclasses.replace(sol, on_side=~off)
    g = p0[members]
    gn = gnorm[members][..., None]
    dist = np.maximum(reach[members][..., None], gn)
    with np.errstate(all="ignore"):
        start = np.where(gn > 0, g / np.where(gn > 0, gn, 1.0) * dist, g)
        again = _solve_flat(af.take(members), start, max_iter, rtol)
    better = again.converged & on_design_side(again.p, g, again.attitude)
    fields = {f.name: np.array(getattr(sol, f.name)) for f in dataclasses.fields(sol)}
    taken = members[better]
    for name in fields:
        value = np.asarray(getattr(again, name))[better]
        fields[name][taken] = value + sol.iterations[taken] if name == "iterations" else value
    fields["on_side"] = ~fields["converged"] | on_design_side(fields["p"], p0, fields["attitude"])
    return RelativeEquilibrium(**fields)


def off_side_error(p, guess, attitude=None, names=("P1", "P2"),
                   given=None) -> OffSideError | None:
    """The error of an equilibrium found with an end mass off its design side
    (:func:`on_design_side`), naming it and where it ended (in the orbital axes); None
    where both are on their sides.

    :func:`gyricstab.equilibrium` raises it; a sweep gives the same message for its point.
    ``guess`` is the start the solve took (:func:`taut_start`); ``given``, when given, the
    start the user gave, shown in the message.

    Examples
    --------
    >>> print(off_side_error(np.zeros((2, 3)), [[0, 0, 300.0], [0, 0, -300.0]]))
    no equilibrium found with the end masses on their design sides: P1 ends at [0, 0, 0] m \
(started at [0, 0, 300] m), P2 at [0, 0, 0] m (started at [0, 0, -300] m), on or behind \
the plane through the mass centre; tethers shorter than their reach from the attachments, \
or too soft for the tidal force at this orbit rate, take them there
    >>> off_side_error([[0, 0, 290.0], [0, 0, -280.0]], [[0, 0, 300.0], [0, 0, -300.0]]) is None
    True
    """
    bad = np.flatnonzero(~_masses_on_side(p, guess, attitude))
    apart = bool(_masses_apart(p, guess))
    if not len(bad) and apart:
        return None
    # (shown: the starts the user gave, where the solve took them moved out: taut_start)
    p, g = _in_orbital_axes(p, attitude), np.asarray(guess if given is None else given,
                                                        dtype=float)

    def vec(v):
        return "[" + ", ".join(f"{float(x):.6g}" for x in np.asarray(v) + 0.0) + "]"

    if not len(bad):
        return OffSideError(
            f"no equilibrium found with the end masses apart: both end at {vec(p[0])} m "
            f"(started at {vec(g[0])} and {vec(g[1])} m); end masses started on one side of "
            f"the body on the same tethers' geometry balance at one point: start "
            f"{names[0]} and {names[1]} on their own sides (masses.{names[0]}.position, "
            f"masses.{names[1]}.position)")

    where = ", ".join(f"{names[i]}{' ends' if k == 0 else ''} at {vec(p[i])} m (started at "
                      f"{vec(g[i])} m)" for k, i in enumerate(bad))
    return OffSideError(
        f"no equilibrium found with the end masses on their design sides: {where}, on or "
        "behind the plane through the mass centre; tethers shorter than their reach from the "
        "attachments, or too soft for the tidal force at this orbit rate, take them there")


def convergence_error(iterations, residual_force, p, attitude) -> ConvergenceError:
    """The error of an equilibrium solve that did not converge: how far it got.

    :func:`gyricstab.equilibrium` raises it; a sweep gives the same message for a point
    whose batched solve (the same solve) did not converge.

    Parameters
    ----------
    iterations : int
        Newton iterations made.
    residual_force : float
        The force imbalance reached [N].
    p : array_like (2, 3)
        The end-mass positions reached [m, F_R].
    attitude : array_like (3,)
        The attitude offsets reached [rad].

    Returns
    -------
    ConvergenceError

    Examples
    --------
    >>> print(convergence_error(100, 2.5, [[0, 0, 1.0], [0, 0, -1.0]], [0, 0, 0]))
    ... # doctest: +NORMALIZE_WHITESPACE
    equilibrium search did not converge in 100 Newton iterations: force imbalance 2.5 N at
    p1 = [0.0, 0.0, 1.0] m, p2 = [0.0, 0.0, -1.0] m, attitude [0.0, 0.0, 0.0] deg; try a
    starting position nearer the expected one (masses.P1.position, masses.P2.position)
    """
    p = np.asarray(p, dtype=float)
    return ConvergenceError(
        f"equilibrium search did not converge in {int(iterations)} Newton iterations: "
        f"force imbalance {float(residual_force):.3g} N at p1 = "
        f"{np.round(p[0], 6).tolist()} m, p2 = {np.round(p[1], 6).tolist()} m, attitude "
        f"{np.round(np.degrees(attitude), 6).tolist()} deg; try a starting position "
        "nearer the expected one (masses.P1.position, masses.P2.position)"
    )


def start_within_attachments(guess, attach, tether_mass, names=("P1", "P2")) -> str | None:
    """A note on an end mass started no farther along its starting direction than one of its
    tethers' attachments (inside the body, or at the mass centre), where the solve then finds
    the tethers slack for want of a start, not of a design; None when both start beyond.

    Examples
    --------
    >>> corners = [[50.0, 50.0, 0.0], [-50.0, -50.0, 0.0]]
    >>> print(start_within_attachments([[0, 0, -0.0], [0, 0, -300.0]], corners, [0, 1]))
    masses.P1.position [0, 0, 0] m starts within its tethers' attachments: start it beyond \
them, where it should hang
    >>> start_within_attachments([[0, 0, 300.0], [0, 0, -300.0]], corners, [0, 1]) is None
    True
    """
    guess, attach = np.asarray(guess, dtype=float), np.asarray(attach, dtype=float)
    out = []
    for i, name in enumerate(names):
        g = guess[i]
        mine = attach[np.asarray(tether_mass) == i]
        if len(mine) and np.any(mine @ g >= g @ g):
            shown = ", ".join(f"{float(x):.6g}" for x in g + 0.0)
            out.append(f"masses.{name}.position [{shown}] m starts within its tethers' "
                       "attachments: start it beyond them, where it should hang")
    return "; ".join(out) or None


def slack_tether_error(names, tensions, start_note: str | None = None) -> SlackTetherError | None:
    """The error of an equilibrium at which tethers would be slack (tension <= 0), naming
    them; None where every tether is taut.

    :func:`gyricstab.equilibrium` raises it; a sweep gives the same message for a point
    whose batched solve converged to slack tensions, without solving it again.

    Parameters
    ----------
    names : sequence of str
        The tether names, in the system's order.
    tensions : array_like (n_tethers,)
        Their tensions at the converged equilibrium [N], in the same order.

    start_note : str, optional
        :func:`start_within_attachments`: the start, not the design, is then the likelier
        cause, and the message says so first.

    Returns
    -------
    SlackTetherError or None

    Examples
    --------
    >>> print(slack_tether_error(["a", "b"], [3.0, -2.5]))
    tether(s) b (T = -2.5 N) would be slack at equilibrium: lengthen the other tethers, \
shorten these, or remove them
    >>> slack_tether_error(["a"], [1.0]) is None
    True
    """
    slack = [(n, float(x)) for n, x in zip(names, tensions, strict=True) if x <= 0.0]
    if not slack:
        return None
    which = ", ".join(f"{n} (T = {x:.4g} N)" for n, x in slack)
    if len(slack) == len(names):
        hint = ("every tether would have to push: they are too soft to hold the end "
                "masses against the tidal force (3 w_c^2 per unit reduced mass along "
                "nadir); stiffen them or lower the orbit rate")
    else:
        hint = "lengthen the other tethers, shorten these, or remove them"
    if start_note is not None:
        hint = f"{start_note} (else: {hint})"
    return SlackTetherError(f"tether(s) {which} would be slack at equilibrium: {hint}")


def attitude_conditioning(arrays: SystemArrays, attitude, p) -> tuple[np.ndarray, np.ndarray]:
    """How firmly the attitude is held at a relative equilibrium, and its neutral direction.

    The reduced attitude Jacobian ``S = J_aa - J_ap J_pp^+ J_pa`` of
    :func:`relative_equilibrium_jacobian` (the end masses re-balanced for each change of
    attitude), scaled by trace(I)/2: its singular values are the relative gaps between the
    deformed system's principal moments, and a zero marks a family of equilibria.  The right
    singular vector of the smallest is the neutral direction ``dtheta`` (sign: its largest
    entry positive), with the end masses following as ``dp = -J_pp^+ J_pa dtheta``.

    Parameters
    ----------
    arrays : SystemArrays
    attitude : array (..., 3)
        [rad].
    p : array (..., 2, 3)
        [m, F_R].

    Returns
    -------
    gaps : array (..., 3)
        The singular values of ``S / (trace(I)/2)``, descending.
    neutral : array (..., 9)
        ``(dtheta [rad], dp1, dp2 [m])`` per radian of the smallest.

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna())             # square: I1 = I2
    >>> p, *_ = solve_positions(a, [[0, 0, 300.0], [0, 0, -300.0]])
    >>> gaps, neutral = attitude_conditioning(a, np.zeros(3), p)
    >>> gaps.round(2) + 0.0, neutral.round(12) + 0.0                # yaw about nadir is free
    (array([0.72, 0.67, 0.  ]), array([0., 0., 1., 0., 0., 0., 0., 0., 0.]))
    """
    af, p0, batch = _flat(arrays, p)
    th = np.broadcast_to(attitude, (*batch, 3)).reshape(-1, 3)
    J = relative_equilibrium_jacobian(af, th, p0)
    i_scale, _ = _scales(af, p0)
    Jpp_inv = np.linalg.pinv(J[:, 3:9, 3:9], rcond=1e-13)
    S = J[:, 0:3, 0:3] - J[:, 0:3, 3:9] @ Jpp_inv @ J[:, 3:9, 0:3]
    _, sv, Vt = np.linalg.svd(S)
    dth = Vt[:, -1, :]
    big = np.take_along_axis(dth, np.argmax(np.abs(dth), -1)[:, None], -1)
    dth = dth * np.where(big < 0, -1.0, 1.0)
    dp = -(Jpp_inv @ J[:, 3:9, 0:3] @ dth[..., None])[..., 0]
    gaps = sv / i_scale[:, None]
    neutral = np.concatenate([dth, dp], -1)
    return gaps.reshape(*batch, 3), neutral.reshape(*batch, 9)
