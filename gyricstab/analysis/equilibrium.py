"""The equilibrium of one system (Eq. 53, at any attitude), and the inverse (design) problem.

One job: the validating layer over the kernels of :mod:`gyricstab.core.eq53`.
:func:`equilibrium` solves for the relative equilibrium: the end-mass positions and, where
the system's centroidal inertia is not diagonal in F_R, the attitude offsets (the body tilts
until the deformed system's principal axes lie on the orbital axes); it checks that every
tether is taut and returns an :class:`Equilibrium`; each failure is an error that says what
to change.  :func:`design_lengths` solves the inverse problem: the unstrained lengths that
put the masses where wanted.

Examples
--------
>>> from gyricstab.model.presets import plate_antenna
>>> eq = equilibrium(plate_antenna())
>>> [round(float(x), 3) for x in eq.p1]
[0.0, 0.0, 293.88]
>>> bool(eq.tensions.min() > 0), eq.attitude.tolist()
(True, [0.0, 0.0, 0.0])
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core import eq53
from ..core.arrays import SystemArrays
from ..core.eq53 import (
    ANGLE_NAMES,
    AXIS_NAMES,
    EQUILIBRIUM_ITER,
    LAGRANGE,
    assignment_stability,
    attitude_conditioning,
    convergence_error,
    off_side_error,
    slack_tether_error,
    solve_equilibrium,
    start_within_attachments,
    taut_start,
)
from ..errors import ParameterError
from ..model.system import require_system
from ..model.values import integer_in

__all__ = ["Equilibrium", "assignment_report", "design_lengths", "equilibrium"]


@dataclass(frozen=True)
class Equilibrium:
    """A solved relative equilibrium (Eq. 53; the attitude offsets where the design needs them).

    Attributes
    ----------
    system : TetheredSystem
    p1, p2 : ndarray (3,)
        End-mass positions relative to the body mass centre [m, F_R].
    tensions : ndarray (n_tethers,)
        Tension of each tether [N], in the order of ``system.tethers``.
    tether_names : tuple of str
    system_inertia : ndarray (3, 3)
        Centroidal inertia of the whole system in F_R [kg m^2] (diagonal when the attitude
        is zero; see :attr:`orbital_inertia`).
    residual : float
        Largest force imbalance on an end mass [N] after the solve.
    attitude_torque : ndarray (3,)
        The gravity-gradient torque left, ``w_c^2 (-4 I'23, 3 I'13, I'12)`` of the inertia in
        F_O [N m, F_O]: zero to rounding at the equilibrium.
    iterations : int
        Newton iterations used.
    attitude : ndarray (3,)
        The attitude offsets: the 1-2-3 Euler angles of F_R relative to F_O at the
        equilibrium [rad] (Eq. 34; ``theta2`` in [-pi/2, pi/2], the others in (-pi, pi]).
        Exactly zero for a nadir-aligned design.  In degrees: :attr:`attitude_deg`.
    orbital_inertia : ndarray (3, 3)
        The system inertia in F_O, ``C^T I C`` [kg m^2]: diagonal, its diagonal the principal
        moments about (along-track, orbit-normal, nadir).
    assignment : tuple of 3 int
        Ranks (0 the smallest) of those moments: the principal-axis assignment taken, the one
        continued from the design (each body axis kept nearest its own orbital axis).
        ``(1, 2, 0)`` is the Lagrange one (:data:`~gyricstab.core.eq53.LAGRANGE`).
    pinned : str or None
        Where two principal moments coincide (a square plate, I1 = I2) the equilibria form a
        family: the Euler angle held at 0 to pick one, e.g. ``"yaw theta3"``.
    neutral : ndarray (9,) or None
        With ``pinned``: the neutral direction along the family, ``(dtheta [rad], dp1, dp2
        [m])`` per radian (for the square plate a turn of the whole system about nadir,
        ``(0, 0, 1, 0, ...)``).
    method : str
        How it was solved (:class:`~gyricstab.core.eq53.RelativeEquilibrium`): ``"nadir"``,
        ``"nadir-resolved"`` (a stiff tether's stretch resolved) or ``"tilted"``.
    tensions_resolved : bool
        The tensions come from the resolved stretch (then Eq. 54's elastic block is built
        from them, :func:`~gyricstab.linearize`).

    Examples
    --------
    >>> import gyricstab as gs
    >>> eq = gs.equilibrium(gs.plate_antenna())
    >>> eq.p1.round(3), eq.p2.round(3)          # [m, F_R]
    (array([  0.  ,   0.  , 293.88]), array([   0.  ,    0.  , -293.88]))
    >>> round(eq.tension("body-P2#3"), 1), round(eq.min_tension, 1)   # [N]
    (45340.1, 45340.1)
    >>> eq.assignment, eq.pinned, eq.neutral[:3]     # the square plate: I1 = I2
    ((1, 2, 0), 'yaw theta3', array([0., 0., 1.]))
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
    attitude: np.ndarray = field(default_factory=lambda: np.zeros(3))
    orbital_inertia: np.ndarray | None = None
    assignment: tuple[int, int, int] = LAGRANGE
    pinned: str | None = None
    neutral: np.ndarray | None = None
    method: str = "nadir"
    tensions_resolved: bool = False

    @property
    def positions(self) -> np.ndarray:
        """(2, 3) array of p1, p2 [m]."""
        return np.stack([self.p1, self.p2])

    @property
    def min_tension(self) -> float:
        """The smallest tether tension [N]."""
        return float(self.tensions.min()) if self.tensions.size else float("nan")

    @property
    def attitude_deg(self) -> np.ndarray:
        """:attr:`attitude` in degrees (roll, pitch, yaw)."""
        return np.degrees(self.attitude)

    @property
    def tilted(self) -> bool:
        """Whether the attitude offsets are not all zero."""
        return bool(np.any(self.attitude != 0.0))

    @property
    def principal_moments(self) -> np.ndarray:
        """The moments about (along-track, orbit-normal, nadir) [kg m^2]."""
        inertia = self.system_inertia if self.orbital_inertia is None else self.orbital_inertia
        return np.diagonal(inertia).copy()

    def assignment_report(self) -> dict:
        """:func:`assignment_report` of :attr:`principal_moments` (the one taken, and whether
        another assignment is the stable one)."""
        return assignment_report(self.principal_moments)

    def describe(self) -> str:
        """The attitude, the assignment, the pinned angle and the neutral direction, in words.

        Examples
        --------
        >>> import gyricstab as gs
        >>> print(gs.equilibrium(gs.plate_antenna(length=80.0, width=120.0)).describe())
        attitude offsets (1-2-3 Euler angles of F_R relative to F_O): roll 0, pitch 0, \
yaw 0 deg. Principal moments about along-track, orbit-normal, nadir: 3.567e+07, 3.5e+07, \
1.733e+06 kg m^2 (assignment (2, 1, 0), continued from the design: unstable-roll-yaw as a \
rigid body). The Lagrange assignment (1, 2, 0) (largest moment about the orbit normal, \
smallest about nadir) is the stable one, reached by a quarter-turn about nadir.
        """
        deg = self.attitude_deg + 0.0
        text = ("attitude offsets (1-2-3 Euler angles of F_R relative to F_O): "
                f"roll {deg[0]:.6g}, pitch {deg[1]:.6g}, yaw {deg[2]:.6g} deg. "
                "Principal moments about along-track, orbit-normal, nadir: "
                + ", ".join(f"{m:.4g}" for m in self.principal_moments) + " kg m^2 ")
        rep = self.assignment_report()
        text += (f"(assignment {self.assignment}, continued from the design: "
                 f"{rep['region']} as a rigid body).")
        if rep["message"]:
            text += " " + rep["message"] + "."
        if self.pinned is not None and self.neutral is not None:
            nu = np.round(self.neutral, 12) + 0.0
            dth = ", ".join(f"{v:.3g}" for v in nu[:3])
            text += (f" Two principal moments coincide, so the equilibria form a family: "
                     f"{self.pinned} is held at 0 to pick one (the product of inertia in the "
                     f"degenerate plane is dropped); the neutral direction is dtheta = ({dth})"
                     f" rad with |dp| = {np.abs(nu[3:]).max():.3g} m per rad.")
        return text

    def __repr__(self) -> str:
        deg = ", ".join(f"{v:.6g}" for v in self.attitude_deg + 0.0)
        return (f"Equilibrium({self.system.name!r}, p1={np.round(self.p1, 6).tolist()}, "
                f"p2={np.round(self.p2, 6).tolist()}, attitude=({deg}) deg, min tension "
                f"{self.min_tension:.6g} N, {self.iterations} iterations)")

    def tension(self, name: str) -> float:
        """Tension [N] of the tether called ``name``."""
        return float(self.tensions[self.tether_names.index(name)])

    def to_dict(self) -> dict:
        """JSON-safe summary (the attitude in rad and deg, the assignment, the pinned angle)."""
        return {
            "p1_m": self.p1.tolist(),
            "p2_m": self.p2.tolist(),
            "attitude_rad": self.attitude.tolist(),
            "attitude_deg": (self.attitude_deg + 0.0).tolist(),
            "tensions_N": dict(zip(self.tether_names, self.tensions.tolist(), strict=True)),
            "system_inertia_kg_m2": self.system_inertia.tolist(),
            "principal_moments_kg_m2": self.principal_moments.tolist(),
            "assignment": list(self.assignment),
            "assignment_region": self.assignment_report()["region"],
            "pinned": self.pinned,
            "neutral": None if self.neutral is None else self.neutral.tolist(),
            "method": self.method,
            "residual_N": self.residual,
            "iterations": self.iterations,
        }


def assignment_report(moments) -> dict:
    """The principal-axis assignment of ``moments`` and whether another one is the stable one.

    Parameters
    ----------
    moments : array_like (3,)
        The principal moments about (along-track, orbit-normal, nadir) [kg m^2].

    Returns
    -------
    dict
        ``taken`` (ranks, :func:`~gyricstab.core.eq53.assignment_of`), ``region`` (its
        rigid-body verdict, :func:`~gyricstab.core.eq53.assignment_stability`), ``table``
        (every assignment and its verdict), ``other_is_stable`` (another assignment, the
        Lagrange one, is the stable one) and ``message`` (which quarter-turn reaches it; for
        equal moments, that none does; empty when the one taken is the Lagrange one).  The
        verdict is that of a rigid body with these moments: Eq. 54 with the theorems
        (:func:`~gyricstab.assess`) is the real one.

    Examples
    --------
    >>> rep = assignment_report([3.0, 2.0, 1.5])
    >>> rep["taken"], rep["region"], rep["other_is_stable"]
    ((2, 1, 0), 'unstable-roll-yaw', True)
    >>> rep["message"]
    'The Lagrange assignment (1, 2, 0) (largest moment about the orbit normal, smallest about \
nadir) is the stable one, reached by a quarter-turn about nadir'
    """
    m = np.asarray(moments, dtype=float)
    ranks = tuple(int(x) for x in eq53.assignment_of(m))
    srt = np.sort(m)
    perms = [(0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)]
    table = {p: str(assignment_stability(srt[list(p)])) for p in perms}
    region = table[ranks]
    message = ""
    if region == "marginal":
        message = ("Two principal moments are equal: the assignment is on a boundary of the "
                   "rigid-body regions (a neutral direction), and no quarter-turn changes that")
    elif region != "lagrange":
        stay = [AXIS_NAMES[k] for k in range(3) if ranks[k] == LAGRANGE[k]]
        how = (f"a quarter-turn about {stay[0]}" if len(stay) == 1 else
               "two quarter-turns (a cyclic exchange of the three axes)")
        message = (f"The Lagrange assignment {LAGRANGE} (largest moment about the orbit "
                   f"normal, smallest about nadir) is the stable one, reached by {how}")
    return {"taken": ranks, "region": region, "table": table,
            "other_is_stable": region not in ("lagrange", "marginal"), "message": message}


def equilibrium(system, max_iter: int = EQUILIBRIUM_ITER) -> Equilibrium:
    """Solve for the relative equilibrium of ``system``: end-mass positions and attitude.

    Where the system's centroidal inertia is diagonal in F_R the equilibrium is the
    nadir-pointing one of Eq. 53 (attitude zero).  Otherwise the body tilts until the
    deformed system's principal axes lie on the orbital axes: the three attitude offsets are
    solved for beside the positions (:func:`gyricstab.core.eq53.solve_equilibrium`), with the
    principal-axis assignment continued from the design.  Where two principal moments
    coincide, one angle is held at 0 and the neutral direction reported.  Stiff tethers
    (strains down to 1e-10 and below) get tensions accurate to 1e-8.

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
        Newton iterations allowed (per stage): an integer >= 1.

    Returns
    -------
    Equilibrium

    Raises
    ------
    ParameterError
        ``max_iter`` not an integer >= 1.
    ConvergenceError
        The Newton iteration did not converge (the message gives the residual reached).
    SlackTetherError
        A tether would be slack (tension <= 0) at equilibrium; the message names it.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> eq = equilibrium(plate_antenna(tether_length=250.0))
    >>> eq.iterations < 20
    True
    >>> body = [[6e5, 0.0, 2e4], [0.0, 1.2e6, 0.0], [2e4, 0.0, 1.7e6]]   # a product I13
    >>> eq = equilibrium(plate_antenna().replace("body.inertia", body))
    >>> eq.attitude_deg.round(4) + 0.0, eq.method              # pitched by 0.044 deg
    (array([0.    , 0.0441, 0.    ]), 'tilted')
    """
    system = require_system(system)
    max_iter = integer_in("max_iter", max_iter, 1)
    arrays = SystemArrays.from_system(system)
    guess = np.array([system.p1.position, system.p2.position])
    sol = solve_equilibrium(arrays, guess, max_iter=max_iter)
    p = sol.p
    if not bool(sol.converged):
        raise convergence_error(sol.iterations, sol.residual_force, p, sol.attitude)
    tensions = arrays.in_system_order(sol.tensions)
    names = tuple(t.name for t in system.tethers)
    slack = slack_tether_error(names, tensions, start_within_attachments(
        guess, arrays.attach, arrays.tether_mass))
    if slack is not None:
        raise slack
    off = off_side_error(p, taut_start(arrays, guess), sol.attitude, given=guess)
    if off is not None:
        raise off
    pinned, neutral = None, None
    if int(sol.pinned) >= 0:
        pinned = ANGLE_NAMES[int(sol.pinned)]
        _, neutral = attitude_conditioning(arrays, sol.attitude, p)
    return Equilibrium(
        system=system, p1=p[0].copy(), p2=p[1].copy(), tensions=tensions,
        tether_names=names, system_inertia=sol.inertia, residual=float(sol.residual_force),
        attitude_torque=sol.residual_torque, iterations=int(sol.iterations),
        attitude=np.asarray(sol.attitude, dtype=float), orbital_inertia=sol.inertia_O,
        assignment=tuple(int(r) for r in sol.assignment), pinned=pinned, neutral=neutral,
        method=str(sol.method), tensions_resolved=str(sol.method) != "nadir",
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
