"""The nadir-pointing equilibrium of Eq. 53 of one system, and the inverse (design) problem.

One job: the validating layer over the kernels of :mod:`gyricstab.core.eq53`.
:func:`equilibrium` solves the end-mass partitions of Eq. 53 for p, checks that every tether
is taut and that the attitude partition holds (the system's centroidal inertia diagonal in
F_R), and returns an :class:`Equilibrium`; each failure is an error that says what to change.
:func:`design_lengths` solves the inverse problem: the unstrained lengths that put the masses
where wanted.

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

from dataclasses import dataclass

import numpy as np

from ..core import eq53
from ..core.arrays import SystemArrays, system_inertia
from ..core.eq53 import balance, principal_axes_aligned, residual_torque, solve_positions
from ..errors import ConvergenceError, EquilibriumError, ParameterError, SlackTetherError

__all__ = ["Equilibrium", "design_lengths", "equilibrium"]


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


def equilibrium(system, max_iter: int = 100) -> Equilibrium:
    """Solve Eq. 53 for the end-mass positions of ``system`` and check the attitude partition.

    Parameters
    ----------
    system : TetheredSystem
        The configuration; ``masses.P1.position`` and ``masses.P2.position`` are the starting
        guess.  The orbit is taken as circular with rate ``orbit.mean_motion``: on an
        eccentric orbit (``orbit.eccentricity > 0``), where no such equilibrium exists (the
        orbit rate and the gravity gradient vary along the orbit), this is the equilibrium of
        the circular orbit of the same mean motion, which :func:`~gyricstab.simulate` takes
        as its starting state at periapsis (t = 0).  Eq. 54 does not hold there:
        :func:`~gyricstab.linearize` refuses such an orbit.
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
    _, tens = balance(arrays, p)
    if not bool(converged):
        raise ConvergenceError(
            f"equilibrium search did not converge in {int(iterations)} Newton iterations: "
            f"force imbalance {float(residual):.3g} N at p1 = {np.round(p[0], 6).tolist()} m, "
            f"p2 = {np.round(p[1], 6).tolist()} m; try a starting position nearer the "
            "expected one (masses.P1.position, masses.P2.position)"
        )
    tensions = arrays.in_system_order(tens)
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
    torque = residual_torque(inertia, arrays.rate)
    if not principal_axes_aligned(inertia):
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
    system are the wanted positions.  The arguments are checked here; the work is
    :func:`gyricstab.core.eq53.design_lengths`.

    Parameters
    ----------
    system : TetheredSystem
    p1, p2 : array_like (3,)
        The wanted end-mass positions [m, F_R].

    Returns
    -------
    TetheredSystem

    Raises
    ------
    ParameterError
        ``p1`` or ``p2`` is not 3 finite numbers, an attachment point is at a wanted
        position, or a length would be <= 0.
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
    return eq53.design_lengths(system, _vec(p1, "p1"), _vec(p2, "p2"))


def _vec(v, name: str) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ParameterError(name, v, "3 finite numbers [m, F_R]")
    return a
