"""The nadir-pointing equilibrium of Eq. 53, and the inverse (design) problem.

At equilibrium F_R is parallel to F_O (theta = 0), the centroid is on a circular orbit of rate
w_c, and the end masses sit at constant positions p_i^0.  Eq. 53 has three partitions:

* attitude: the system's centroidal inertia must be diagonal in F_R, else a residual torque
  ``w_c^2 (-4 I23, 3 I13, I12)`` acts;
* end mass i: the tether forces balance the tidal and centrifugal forces,
  ``T_i(p) = w_c^2 diag(0, 1, -3) c_i(p)`` with ``c_i = sum_j mu_ij p_j``.

:func:`equilibrium` solves the second for p by Newton's method with the analytic Jacobian
``-(K + w_c^2 diag(0, 1, -3) (x) mu)`` and then checks the first.  :func:`design_lengths`
solves the inverse problem: the unstrained lengths that put the masses where wanted.

Examples
--------
>>> from gyricstab.model.presets import plate_antenna
>>> eq = equilibrium(plate_antenna())
>>> [round(float(x), 3) for x in eq.p1]
[0.0, 0.0, 293.88]
>>> bool(eq.tensions.min() > 0)
True
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..core.arrays import SystemArrays, system_inertia
from ..core.tethers import tether_forces, tether_stiffness
from ..errors import ConvergenceError, EquilibriumError, ParameterError, SlackTetherError

__all__ = ["Equilibrium", "design_lengths", "equilibrium", "solve_positions"]

_TIDAL = np.array([0.0, 1.0, -3.0])  # w_c^2 diag(0, 1, -3) c_i: what the tethers must supply


@dataclass(frozen=True)
class Equilibrium:
    """A solved equilibrium (Eq. 53).

    Attributes
    ----------
    system : TetheredSystem
    p1, p2 : ndarray (3,)
        End-mass positions relative to the body mass centre [m, F_R].
    tensions : ndarray (n_tethers,)
        Tension of each tether [N], in the order of ``system.tethers``.
    tether_names : tuple of str
    system_inertia : ndarray (3, 3)
        Centroidal inertia of the whole system [kg m^2] (diagonal at an equilibrium).
    residual : float
        Largest force imbalance on an end mass [N] after the solve.
    attitude_torque : ndarray (3,)
        Residual gravity-gradient torque ``w_c^2 (-4 I23, 3 I13, I12)`` [N m].
    iterations : int
        Newton iterations used.

    Examples
    --------
    >>> import gyricstab as gs
    >>> eq = gs.equilibrium(gs.plate_antenna())
    >>> eq.p1.round(3), eq.p2.round(3)          # [m, F_R]
    (array([  0.  ,   0.  , 293.88]), array([   0.  ,    0.  , -293.88]))
    >>> round(eq.tension("body-P2#3"), 1), round(eq.min_tension, 1)   # [N]
    (45340.1, 45340.1)
    """

    system: object
    p1: np.ndarray
    p2: np.ndarray
    tensions: np.ndarray
    tether_names: tuple[str, ...]
    system_inertia: np.ndarray
    residual: float
    attitude_torque: np.ndarray
    iterations: int

    @property
    def positions(self) -> np.ndarray:
        """(2, 3) array of p1, p2 [m]."""
        return np.stack([self.p1, self.p2])

    @property
    def min_tension(self) -> float:
        """The smallest tether tension [N]."""
        return float(self.tensions.min()) if self.tensions.size else float("nan")

    def __repr__(self) -> str:
        return (f"Equilibrium({self.system.name!r}, p1={np.round(self.p1, 6).tolist()}, "
                f"p2={np.round(self.p2, 6).tolist()}, min tension {self.min_tension:.6g} N, "
                f"{self.iterations} iterations)")

    def tension(self, name: str) -> float:
        """Tension [N] of the tether called ``name``."""
        return float(self.tensions[self.tether_names.index(name)])

    def to_dict(self) -> dict:
        """JSON-safe summary."""
        return {
            "p1_m": self.p1.tolist(),
            "p2_m": self.p2.tolist(),
            "tensions_N": dict(zip(self.tether_names, self.tensions.tolist(), strict=True)),
            "system_inertia_kg_m2": self.system_inertia.tolist(),
            "residual_N": self.residual,
            "iterations": self.iterations,
        }


def _balance(arrays: SystemArrays, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Force imbalance r(p) on each end mass (..., 2, 3) and the tensions (smooth law)."""
    forces, tensions = tether_forces(arrays, p, None, tension_only=False)
    c = np.einsum("...ij,...jk->...ik", arrays.reduced_masses, p)
    w2 = (arrays.rate**2)[..., None, None]
    return forces - w2 * _TIDAL * c, tensions


def _tidal_stiffness(arrays: SystemArrays) -> np.ndarray:
    """w_c^2 diag(0, 1, -3) (x) mu (..., 6, 6): the constant part of the Jacobian."""
    mu = arrays.reduced_masses
    w2 = (arrays.rate**2)[..., None, None]
    return w2 * np.einsum("...ij,kl->...ikjl", mu, np.diag(_TIDAL)).reshape(*mu.shape[:-2], 6, 6)


def _balance_jacobian(arrays: SystemArrays, p: np.ndarray, tidal=None) -> np.ndarray:
    if tidal is None:
        tidal = _tidal_stiffness(arrays)
    return -tether_stiffness(arrays, p) - tidal


def _newton_step(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """-J^-1 r for a stack; where some J is singular, the minimum-norm step for all."""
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
    at its starting value (pseudo-inverse step).

    Parameters
    ----------
    arrays : SystemArrays
        One system or a batch.
    guess : array (..., 2, 3)
        Starting positions [m].
    max_iter : int
    rtol : float
        Convergence when the Newton step is below ``rtol`` times the size of p.

    Returns
    -------
    p : array (..., 2, 3)
    residual : array (...)
        Largest force imbalance [N].
    iterations : array (...) of int
    converged : array (...) of bool
    """
    p = np.array(np.broadcast_to(guess, (*arrays.rate.shape, 2, 3)), dtype=float)
    batch = p.shape[:-2]
    n = int(np.prod(batch)) if batch else 1
    pf = p.reshape(n, 2, 3)
    af = arrays if batch == (n,) else arrays.flatten()
    iterations = np.zeros(n, dtype=int)
    converged = np.zeros(n, dtype=bool)
    rf, _ = _balance(af, pf)
    prev_step = np.full(n, np.inf)
    tidal = _tidal_stiffness(af)
    live = np.arange(n)  # the members still iterating: converged ones drop out
    for _ in range(max_iter):
        if not len(live):
            break
        a, q, r = af.take(live), pf[live], rf[live]
        rnorm = np.sqrt(np.sum(r**2, axis=(-2, -1)))
        J = _balance_jacobian(a, q, tidal[live])
        step = _newton_step(J, r.reshape(-1, 6, 1)).reshape(-1, 2, 3)
        t = np.ones(len(live))
        for _ in range(40):  # backtracking: the first step length that does not increase |r|
            trial = q + t[:, None, None] * step
            r_trial, _ = _balance(a, trial)
            n_trial = np.sqrt(np.sum(r_trial**2, axis=(-2, -1)))
            ok = ((n_trial <= rnorm) | (t < 1e-9)) & np.isfinite(n_trial)
            if ok.all():
                break
            t = np.where(ok, t, 0.5 * t)
        else:
            trial = q + t[:, None, None] * step
            r_trial, _ = _balance(a, trial)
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


def equilibrium(system, max_iter: int = 100) -> Equilibrium:
    """Solve Eq. 53 for the end-mass positions of ``system`` and check the attitude partition.

    Parameters
    ----------
    system : TetheredSystem
        The configuration; ``masses.P1.position`` and ``masses.P2.position`` are the starting
        guess.  The orbit is taken as circular with rate ``orbit.mean_motion``.
    max_iter : int
        Newton iterations allowed.

    Returns
    -------
    Equilibrium

    Raises
    ------
    ConvergenceError
        The Newton iteration did not converge (the message gives the residual reached).
    SlackTetherError
        A tether would be slack (tension <= 0) at equilibrium; the message names it.
    EquilibriumError
        The system's centroidal inertia is not diagonal in F_R (residual torque given).

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> eq = equilibrium(plate_antenna(tether_length=250.0))
    >>> eq.iterations < 20
    True
    """
    arrays = SystemArrays.from_system(system)
    guess = np.array([system.p1.position, system.p2.position])
    p, residual, iterations, converged = solve_positions(arrays, guess, max_iter=max_iter)
    _, tens = _balance(arrays, p)
    if not bool(converged):
        raise ConvergenceError(
            f"equilibrium search did not converge in {int(iterations)} Newton iterations: "
            f"force imbalance {float(residual):.3g} N at p1 = {np.round(p[0], 6).tolist()} m, "
            f"p2 = {np.round(p[1], 6).tolist()} m; try a starting position nearer the "
            "expected one (masses.P1.position, masses.P2.position)"
        )
    tensions = np.empty_like(tens)
    tensions[list(arrays.order)] = tens
    names = tuple(t.name for t in system.tethers)
    slack = [(n, float(x)) for n, x in zip(names, tensions, strict=True) if x <= 0.0]
    if slack:
        which = ", ".join(f"{n} (T = {x:.4g} N)" for n, x in slack)
        if len(slack) == len(names):
            hint = ("every tether would have to push: they are too soft to hold the end "
                    "masses against the tidal force (3 w_c^2 per unit reduced mass along "
                    "nadir); stiffen them or lower the orbit rate")
        else:
            hint = "lengthen the other tethers, shorten these, or remove them"
        raise SlackTetherError(f"tether(s) {which} would be slack at equilibrium: {hint}")
    inertia = system_inertia(arrays, p)
    w2 = float(arrays.rate) ** 2
    torque = w2 * np.array([-4.0 * inertia[1, 2], 3.0 * inertia[0, 2], inertia[0, 1]])
    off = np.abs(inertia[[0, 0, 1], [1, 2, 2]]).max()
    if off > 1e-9 * np.abs(np.diag(inertia)).max():
        raise EquilibriumError(
            "the system's centroidal inertia is not diagonal in F_R (I12, I13, I23 = "
            f"{inertia[0, 1]:.6g}, {inertia[0, 2]:.6g}, {inertia[1, 2]:.6g} kg m^2), so F_R "
            "cannot stay parallel to the orbital frame: the residual gravity-gradient torque "
            f"w_c^2 (-4 I23, 3 I13, I12) = {np.array2string(torque, precision=4)} N m. "
            "Align the body's inertia so that the system's principal axes are F_R."
        )
    return Equilibrium(
        system=system, p1=p[0].copy(), p2=p[1].copy(), tensions=tensions,
        tether_names=names, system_inertia=inertia, residual=float(residual),
        attitude_torque=torque, iterations=int(iterations),
    )


def design_lengths(system, p1, p2):
    """The system with unstrained lengths chosen so that the masses rest at ``p1``, ``p2``.

    The tether forces that balance each end mass at the wanted positions are fixed by Eq. 53;
    where more tethers than needed hold a mass, the minimum-norm distribution of tensions is
    taken.  Each length follows from its tension and stiffness: ``l = s - T / k`` for a given
    stiffness, ``l = EA s / (EA + T)`` for a given EA.  The starting guesses of the returned
    system are the wanted positions.

    Raises
    ------
    EquilibriumError
        The tethers cannot balance the masses at those positions (the force is outside the
        span of the tether directions).
    SlackTetherError
        A tension would be <= 0 (the tether would have to push); the message names it.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> s = design_lengths(plate_antenna(), [0, 0, 280.0], [0, 0, -280.0])
    >>> eq = equilibrium(s)
    >>> [round(float(x), 9) for x in eq.p1]
    [0.0, 0.0, 280.0]
    """
    p = np.array([_vec(p1, "p1"), _vec(p2, "p2")])
    arrays = SystemArrays.from_system(system)
    c = arrays.reduced_masses @ p
    need = float(arrays.rate) ** 2 * _TIDAL * c  # (2, 3) tether force each mass needs
    cols, spans = [], []
    for t in system.tethers:
        col = np.zeros((2, 3))
        if t.is_body_tether:
            i = t.mass_index
            s_vec = p[i] - np.array(t.attach)
            s = float(np.sqrt(s_vec @ s_vec))
            if s == 0.0:
                raise ParameterError(f"tethers[{t.name}].attach", list(t.attach),
                                     f"a point apart from the wanted position of P{i + 1}")
            col[i] = -s_vec / s
        else:
            s_vec = p[1] - p[0]
            s = float(np.sqrt(s_vec @ s_vec))
            col[0], col[1] = s_vec / s, -s_vec / s
        cols.append(col.ravel())
        spans.append(s)
    A = np.array(cols).T.reshape(6, len(cols))
    tension, *_ = np.linalg.lstsq(A, need.ravel(), rcond=None)
    miss = np.max(np.abs(A @ tension - need.ravel())) if cols else np.max(np.abs(need))
    if miss > 1e-9 * max(np.max(np.abs(need)), 1e-300):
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
        length = s - T / t.stiffness if t.stiffness is not None else t.EA * s / (t.EA + T)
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


def _vec(v, name: str) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ParameterError(name, v, "3 finite numbers [m, F_R]")
    return a
