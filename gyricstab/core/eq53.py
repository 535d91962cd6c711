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

import numpy as np

from ..errors import EquilibriumError, ParameterError, SlackTetherError
from .arrays import SystemArrays
from .tethers import tether_forces, tether_stiffness, unstrained_length

__all__ = [
    "PRINCIPAL_RTOL",
    "TIDAL",
    "balance",
    "balance_jacobian",
    "design_lengths",
    "design_tensions",
    "newton_step",
    "principal_axes_aligned",
    "residual_torque",
    "solve_positions",
    "tidal_stiffness",
]

#: ``diag(0, 1, -3)``: the tether force end mass i needs is ``w_c^2 TIDAL * c_i`` [N].
TIDAL = np.array([0.0, 1.0, -3.0])

#: Largest product of inertia, relative to the largest moment, that counts as zero.
PRINCIPAL_RTOL = 1e-9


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
    c = np.einsum("...ij,...jk->...ik", arrays.reduced_masses, p)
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
    for _ in range(max_iter):
        if not len(live):
            break
        a, q, r = af.take(live), pf[live], rf[live]
        rnorm = np.sqrt(np.sum(r**2, axis=(-2, -1)))
        J = balance_jacobian(a, q, tidal[live])
        step = newton_step(J, r.reshape(-1, 6, 1)).reshape(-1, 2, 3)
        t = np.ones(len(live))
        for _ in range(40):  # backtracking: the first step length that does not increase |r|
            trial = q + t[:, None, None] * step
            r_trial, _ = balance(a, trial)
            n_trial = np.sqrt(np.sum(r_trial**2, axis=(-2, -1)))
            ok = ((n_trial <= rnorm) | (t < 1e-9)) & np.isfinite(n_trial)
            if ok.all():
                break
            t = np.where(ok, t, 0.5 * t)
        else:
            trial = q + t[:, None, None] * step
            r_trial, _ = balance(a, trial)
            n_trial = np.sqrt(np.sum(r_trial**2, axis=(-2, -1)))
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
        live = live[~done]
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
