"""The one-orbit-periodic relative motion on an eccentric orbit: :func:`periodic_motion`.

On an orbit of eccentricity e > 0 the orbit rate nu' and the gravity gradient mu / R^3 vary
around the orbit, so the fixed nadir-pointing equilibrium of Eq. 53 does not exist: the
antenna has a periodic relative motion instead, of period one orbit.  This module finds it by
shooting on the nonlinear equations of motion (Eq. 39, :class:`~gyricstab.core.fastrhs.FastRHS`)
and reports it as a :class:`PeriodicMotion`; :func:`gyricstab.analysis.floquet.floquet` decides
its stability.

Orbit conventions
    ``t = 0`` at periapsis (true anomaly nu = 0); the period of the motion is the orbit's,
    ``T = 2 pi / orbit.mean_motion``.  ``orbit.rate`` is the mean motion w_c.
    ``orbit.altitude`` is the *perigee* altitude ``h``: the semi-major axis is
    ``a = (R + h) / (1 - e)`` (``R = orbit.radius``), the mean motion ``sqrt(mu / a^3)`` and the
    period ``T = 2 pi sqrt(a^3 / mu)``; the periapsis ``R + h`` clears the primary by
    construction.  An orbit given by its rate alone is normalized: the primary is not
    consulted.  The continuation in e (below) holds the target's mean motion: its circular
    orbit is :func:`circular_counterpart`, not the circular orbit at the perigee altitude.
Shooting
    The unknown is the state ``Y0 = Y(0)`` at periapsis; the residual of the period map is
    ``R(Y0) = Y(T; Y0) - Y0``.  Newton's method solves ``R = 0`` with the Jacobian
    ``M - 1``, ``M`` the monodromy of the variational equations ``Phi' = J(t) Phi`` along the
    current iterate (the analytic Jacobian of FastRHS, sampled at equispaced times and
    represented by its trigonometric interpolant, propagated by a sixth-order Magnus
    integrator: :mod:`gyricstab.core.variational`).  The states are scaled (w_c for the
    angular velocity, ``w_c L`` for the end-mass rates, 1 rad, ``L`` m; ``L`` the largest
    end-mass distance at equilibrium) and the iteration stops when the scaled residual is
    below ``tol``.  The nonlinear flow is integrated with DOP853 at ``rtol`` (an explicit
    method: along the periodic motion the fast tether modes are not excited, and nothing is
    damped that should not be).
Continuation
    The motion is continued in e from the circular equilibrium (where ``M = expm(J T)``
    exactly): a step straight to the target first, halved when Newton fails, the next
    predicted by the secant through the last two solutions.  The e-values solved are the
    motion's ``branch``.  A real Floquet multiplier crossing +1 between two of them changes
    the sign of ``det(M - 1)``: the branch has folded or branched there, and the motion says
    so (``folds``).  Where the continuation cannot go on (the step in e falls below
    ``min_step``) near such a point, the error says the branch folds; otherwise it says how
    far it got.  ``start=`` begins from another motion instead (another branch, or the same
    design's motion at another parameter value: :func:`periodic_branch` continues one in
    any parameter path).
Free coordinates
    A design with a free coordinate (the square reference antenna's yaw: I1 = I2, no yaw
    stiffness) has a singular ``M - 1`` already on the circular orbit.  That coordinate is
    *pinned* (held at its value at t = 0, removed from the unknowns), and the matching
    degenerate equation (the left null vector of ``M - 1`` at e = 0) is dropped; what the
    motion then fails to repeat after one orbit is reported as its ``drift``.
Tethers
    During the iteration every tether follows the two-sided law (smooth); on the converged
    motion each tension ``k (s - l) + d s'`` must stay positive all the way round: a tether
    that would slacken is a :class:`~gyricstab.errors.SlackTetherError` naming it and the
    true anomaly where it slackens.

Examples
--------
>>> import gyricstab as gs
>>> plate = gs.plate_antenna(length=120.0, width=80.0)
>>> motion = periodic_motion(plate, eccentricity=0.01)
>>> motion.branch, motion.residual < 1e-10
((0.0, 0.01), True)
>>> round(motion.amplitudes["theta2"], 4)          # the forced pitch oscillation [rad]
0.0116
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from ..core.eq54 import COORDINATES, STATE_NAMES
from ..core.fastrhs import FastRHS
from ..core.kinematics import coordinates_from_states
from ..core.variational import TrigInterpolant, balancing, magnus_monodromy
from ..errors import ConvergenceError, ParameterError, SlackTetherError
from ..model.system import require_system
from ..model.values import real_number
from .equilibrium import equilibrium as solve_equilibrium
from .simresult import motion_columns

__all__ = [
    "RADAU_RTOL",
    "Y_NAMES",
    "PeriodicMotion",
    "check_eccentricity",
    "circular_counterpart",
    "fast_turns",
    "jacobian_samples",
    "periodic_branch",
    "periodic_motion",
    "state_scale",
]

#: Names of the 18 components of the state ``Y = (w_R, p1', p2', theta, p1, p2)``.
Y_NAMES: tuple[str, ...] = (
    "w1", "w2", "w3", *(f"{c}_dot" for c in COORDINATES[3:9]), *COORDINATES[0:3],
    *COORDINATES[3:9],
)

#: Radau's default relative tolerance for one orbit of the flow.  Tighter is not more accurate
#: on stiff tethers: their tensions' rounding (k times an ulp of the stretch) is noise the
#: error control then chases: at 1e-10 a random LEO design with tether modes 8,000 times
#: faster than the orbit took 1.7 million right-hand sides an orbit (12 minutes for one
#: Floquet point), at 1e-9 some 5,600 (2 s), with the same multipliers to 6e-11.
RADAU_RTOL = 1e-9

_NEWTON_SAMPLES = 64      # Jacobian samples per orbit for Newton's monodromy
_NEWTON_STEPS = 64        # Magnus steps per orbit for Newton's monodromy
_OUTPUT_SAMPLES = 256     # samples of the converged motion per orbit
_FREE_RTOL = 1e-8         # a singular value of M - 1 below this (relative) at e = 0: free
_STIFF_TURNS = 200.0      # fast-mode turns an orbit above which the flow is integrated by Radau
_INTEGRATORS = ("auto", "DOP853", "Radau")
_NOISE_FLOOR = 100.0      # a residual below this many tol that stops falling is converged
_MAX_GROWTH = 1e4         # a circular equilibrium more unstable than this an orbit: refused
_MAX_FIRST_STEP = 0.1     # the first continuation step in e at most


# --------------------------------------------------------------------------------------
# checks and scales
# --------------------------------------------------------------------------------------
def check_eccentricity(system, eccentricity=None):
    """The system on the orbit of eccentricity ``eccentricity`` (default: its own), checked.

    Raises :class:`~gyricstab.errors.ParameterError` naming the field for an eccentricity
    outside [0, 1).  (An orbit given by ``orbit.altitude`` has its periapsis at that
    altitude, outside the primary: :class:`~gyricstab.Orbit`.)

    Examples
    --------
    >>> import gyricstab as gs
    >>> check_eccentricity(gs.plate_antenna(), 0.2).orbit.eccentricity
    0.2
    >>> check_eccentricity(gs.plate_antenna(), 1.0)
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: eccentricity = 1.0: expected 0 <= e < 1 (a closed orbit)
    >>> leo = check_eccentricity(gs.plate_antenna(altitude=500e3), 0.1)
    >>> round(leo.orbit.semi_major_axis * (1 - 0.1) - leo.orbit.radius)   # perigee altitude
    500000
    """
    if eccentricity is not None:
        e = real_number("eccentricity", eccentricity, "a number 0 <= e < 1")  # no "0.1"
        if not (math.isfinite(e) and 0.0 <= e < 1.0):
            raise ParameterError("eccentricity", eccentricity, "0 <= e < 1 (a closed orbit)")
        if e != system.orbit.eccentricity:
            system = system.replace("orbit.eccentricity", e)
    return system


def circular_counterpart(system):
    """The system on the circular orbit of the same mean motion (where the continuation in
    e starts): ``orbit.eccentricity = 0``, and an orbit given by its (perigee) altitude
    given instead by its mean motion, which setting e = 0 would otherwise change.

    Examples
    --------
    >>> import gyricstab as gs
    >>> leo = gs.plate_antenna(altitude=500e3).replace("orbit.eccentricity", 0.1)
    >>> c = circular_counterpart(leo)
    >>> c.orbit.eccentricity, c.orbit.mean_motion == leo.orbit.mean_motion
    (0.0, True)
    """
    if system.orbit.eccentricity == 0.0:
        return system
    if system.orbit.altitude is not None:
        system = system.replace("orbit.rate", system.orbit.mean_motion)
    return system.replace("orbit.eccentricity", 0.0)


def _held(system):
    """``system`` with an altitude-given orbit given by its mean motion instead (the
    continuation varies e at that mean motion)."""
    if system.orbit.altitude is None or system.orbit.eccentricity == 0.0:
        return system
    return system.replace("orbit.rate", system.orbit.mean_motion)


def state_scale(system, eq=None) -> np.ndarray:
    """The natural scale (18,) of each component of ``Y``: w_c, w_c L, 1 rad, L.

    ``L`` is the largest end-mass distance from the body at equilibrium [m].

    Examples
    --------
    >>> import gyricstab as gs
    >>> state_scale(gs.plate_antenna())[[0, 3, 9, 12]].round(3).tolist()
    [1.0, 293.88, 1.0, 293.88]
    """
    eq = solve_equilibrium(system) if eq is None else eq
    n = system.orbit.mean_motion
    L = float(np.abs(eq.positions).max())
    return np.concatenate([[n] * 3, [n * L] * 6, [1.0] * 3, [L] * 6])


def jacobian_samples(rhs: FastRHS, state_at, period: float, samples: int, active=None,
                     t0: float = 0.0) -> np.ndarray:
    """The analytic Jacobian ``J(t_k, Y(t_k))`` (K, 18, 18) at ``t_k = t0 + k T / K``.

    ``state_at(times)`` gives the states (18, m) along the motion (e.g. a dense output);
    ``active`` is the tether pattern held (all taut by default).

    Examples
    --------
    >>> import numpy as np
    >>> import gyricstab as gs
    >>> from gyricstab.core.fastrhs import FastRHS
    >>> plate = gs.plate_antenna(length=120.0, width=80.0)
    >>> rhs = FastRHS(plate)
    >>> Y0 = rhs.eom.equilibrium_state(gs.equilibrium(plate))
    >>> J = jacobian_samples(rhs, lambda t: np.repeat(Y0[:, None], len(t), 1), 2 * np.pi, 4)
    >>> J.shape, bool(np.allclose(J[0], J[3]))          # at rest on a circular orbit
    ((4, 18, 18), True)
    """
    active = (True,) * rhs.n_tethers if active is None else tuple(active)
    times = t0 + np.arange(samples) * (period / samples)
    Ys = np.asarray(state_at(times)).reshape(18, samples)
    return np.array([rhs.jac(t, Ys[:, k], active) for k, t in enumerate(times)])


# --------------------------------------------------------------------------------------
# the result
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PeriodicMotion:
    """A one-orbit-periodic relative motion, found by :func:`periodic_motion`.

    Attributes
    ----------
    system : TetheredSystem
        The system, on the orbit of the motion.
    eccentricity : float
    period : float
        ``T = 2 pi / w_c`` [s] (t = 0 at periapsis).
    initial_state : ndarray (18,)
        ``Y(0)`` at periapsis (see :mod:`gyricstab.core.dynamics` for the state).
    t : ndarray (N,)
        Sample times over one period [s], ``t[k] = k T / N``.
    true_anomaly : ndarray (N,)
        nu at those times [rad].
    Y : ndarray (N, 18)
        States at the samples.
    q, qdot : ndarray (N, 9)
        Coordinates ``theta1 .. p2_z`` [rad, m] and their rates.
    tensions : ndarray (N, n_tethers)
        Tether tensions [N], in the order of ``system.tethers``.
    tether_names : tuple of str
    amplitudes : dict
        Coordinate name -> half its range over the orbit [rad or m].
    ranges : dict
        Coordinate name -> (min, max) over the orbit.
    tension_range : dict
        Tether name -> (min, max) of its tension over the orbit [N].
    residual : float
        Scaled residual ``max |R_i| / scale_i`` of the period map at the solution (over the
        equations solved).
    iterations : int
        Newton iterations, all continuation steps together.
    branch : tuple of float
        The eccentricities solved on the way, from the start to this motion.
    start : str
        Where the branch starts: ``"circular equilibrium"`` or ``"given motion"``.
    folds : tuple of float
        Eccentricities (midpoints of the continuation step) where ``det(M - 1)`` changed
        sign along the branch: a real multiplier crossed +1 (a fold or a branch point).
    pinned : tuple of str
        Coordinates held at their t = 0 value (free coordinates), if any.
    drift : ndarray (18,)
        Change over one orbit of ``(q, q')`` (the names of
        :data:`~gyricstab.core.eq54.STATE_NAMES`) that the motion does not repeat: zero
        unless a coordinate is pinned, and then what the pinned design drifts by per orbit.
    scale : ndarray (18,)
        The state scale (:func:`state_scale`).
    integrator : str
        How one orbit was integrated (``"DOP853"`` or ``"Radau"``) ...
    rtol : float
        ... and at which relative tolerance.
    newton_steps : int
        Magnus steps per orbit of Newton's monodromy.
    newton_monodromies : tuple of ndarray
        The (scaled, approximate) monodromy Newton used last at each branch point, for
        following the modes from the circular orbit (a motion started from another one
        begins with that one's).
    rhs : FastRHS
    solution : scipy OdeSolution
        Dense output of the converged motion over ``[0, T]``.

    Examples
    --------
    >>> import gyricstab as gs
    >>> m = gs.periodic_motion(gs.plate_antenna(length=120.0, width=80.0), eccentricity=0.01)
    >>> m.q.shape, m.pinned, m.drifting
    ((256, 9), (), False)
    >>> lo, hi = m.tension_range["body-P1#0"]
    >>> bool(0 < lo < hi)
    True
    >>> bool(abs(m.state_at([m.period])[:, 0] - m.initial_state).max() < 1e-8)
    True
    """

    system: object
    eccentricity: float
    period: float
    initial_state: np.ndarray
    t: np.ndarray
    true_anomaly: np.ndarray
    Y: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    tensions: np.ndarray
    tether_names: tuple
    amplitudes: dict
    ranges: dict
    tension_range: dict
    residual: float
    iterations: int
    branch: tuple
    start: str
    folds: tuple
    pinned: tuple
    drift: np.ndarray
    scale: np.ndarray
    integrator: str
    rtol: float
    newton_steps: int
    newton_monodromies: tuple = field(repr=False, compare=False)
    rhs: object = field(repr=False, compare=False)
    solution: object = field(repr=False, compare=False)

    @property
    def drifting(self) -> bool:
        """Whether the pinned design fails to repeat after one orbit (beyond 1e3 ``tol``)."""
        return bool(self.pinned) and bool(np.abs(self.drift).max() > 0.0)

    def state_at(self, t) -> np.ndarray:
        """States ``Y`` (18, m) at times ``t`` (m,) [s], periodic beyond ``[0, T]``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        tt = np.mod(t, self.period)
        # keep t = T itself on the last point of the integration, not on t = 0
        tt = np.where((tt == 0.0) & (t > 0.0), self.period, tt)
        return np.asarray(self.solution(tt)).reshape(18, -1)

    def to_pandas(self):
        """One row per sample: ``time_s``, ``true_anomaly_deg``, the coordinates, their
        rates and ``tension_<tether>`` (pandas imported here)."""
        import pandas as pd

        data = {"time_s": self.t, "true_anomaly_deg": np.degrees(self.true_anomaly),
                **motion_columns(self.q, self.qdot, self.tether_names, self.tensions)}
        return pd.DataFrame(data)

    def plot(self, ax=None):
        """The attitude angles [deg] against true anomaly over one orbit; returns the Axes.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import gyricstab as gs
        >>> m = gs.periodic_motion(gs.plate_antenna(length=120.0, width=80.0), eccentricity=0.01)
        >>> m.plot().get_xlabel()
        'true anomaly [deg]'
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7.5, 4.0), layout="constrained")
        nu = np.degrees(np.unwrap(self.true_anomaly))
        for k, label in enumerate(("roll theta1", "pitch theta2", "yaw theta3")):
            ax.plot(nu, np.degrees(self.q[:, k]), label=label)
        ax.set_xlabel("true anomaly [deg]")
        ax.set_ylabel("angle [deg]")
        ax.set_title(f"periodic motion, e = {self.eccentricity:g}", fontsize="medium")
        ax.legend(fontsize=9)
        ax.grid(True, alpha=0.3)
        return ax

    def __str__(self) -> str:
        name = getattr(self.system, "name", "") or "system"
        lines = [
            f"periodic motion of {name} on an orbit of e = {self.eccentricity:g} "
            f"(period {self.period:.6g} s, t = 0 at periapsis)",
            f"branch: from the {self.start}, e = "
            + ", ".join(f"{e:g}" for e in self.branch)
            + f" ({self.iterations} Newton iterations, residual {self.residual:.2e})",
        ]
        if self.folds:
            lines.append("det(M - 1) changed sign near e = "
                         + ", ".join(f"{e:.4g}" for e in self.folds)
                         + ": a multiplier crossed +1 there (fold or branch point)")
        if self.pinned:
            lines.append(f"pinned (free) coordinates: {', '.join(self.pinned)}; drift per "
                         f"orbit: {_drift_text(self.drift)}")
        lines.append("amplitude over the orbit (half range):")
        for name in COORDINATES:
            unit = "rad" if name.startswith("theta") else "m"
            lo, hi = self.ranges[name]
            lines.append(f"  {name:<7s} {self.amplitudes[name]:12.5g} {unit:<3s}  "
                         f"[{lo:.6g}, {hi:.6g}]")
        lines.append("tension range [N]:")
        for name, (lo, hi) in self.tension_range.items():
            lines.append(f"  {name:<12s} {lo:12.6g} .. {hi:.6g}")
        return "\n".join(lines)


def _drift_text(drift: np.ndarray) -> str:
    big = [(STATE_NAMES[k], v) for k, v in enumerate(drift) if v != 0.0]
    if not big:
        return "none (the pinned motion repeats)"
    big.sort(key=lambda kv: -abs(kv[1]))
    return ", ".join(f"{k} {v:+.3g}" for k, v in big[:3])


# --------------------------------------------------------------------------------------
# shooting on one orbit
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Numerics:
    """How one orbit is integrated: the flow's method and tolerance, Newton's Magnus steps."""

    integrator: str
    rtol: float
    steps: int


def _numerics(integrator: str, rtol, J0: np.ndarray, period: float) -> _Numerics:
    """``integrator="auto"``: DOP853, unless the fastest modes turn more than
    ``_STIFF_TURNS`` times an orbit *and* are damped by more than e^-7 an orbit (then Radau
    with the analytic Jacobian: what is excited of them dies out, and the slow periodic
    motion is what is left to follow; undamped fast modes would hold Radau to their period
    at several times DOP853's cost).  Newton's Magnus steps grow with the turns (sixth order
    converges once a step spans a few of them)."""
    if integrator not in _INTEGRATORS:
        raise ParameterError("integrator", integrator, f"one of {', '.join(_INTEGRATORS)}")
    lam = np.linalg.eigvals(J0)
    turns = float(np.abs(lam).max() * period / (2.0 * math.pi))
    fast = np.abs(lam) > 0.5 * np.abs(lam).max()
    if integrator == "auto":
        damped = bool(np.all(lam[fast].real * period < -7.0))
        integrator = "Radau" if turns > _STIFF_TURNS and damped else "DOP853"
    if rtol is None:
        rtol = 1e-11 if integrator == "DOP853" else RADAU_RTOL
    elif not (isinstance(rtol, int | float) and 0 < rtol < 1e-3):
        raise ParameterError("rtol", rtol, "a relative tolerance in (0, 1e-3)")
    steps = max(_NEWTON_STEPS, 2 ** math.ceil(math.log2(max(turns, 1.0) / 8.0)))
    return _Numerics(integrator, float(rtol), int(steps))


def fast_turns(J, period: float) -> float:
    """How many times the fastest mode of ``J`` (its spectral radius) turns in one period.

    Examples
    --------
    >>> import numpy as np
    >>> round(fast_turns(np.array([[0.0, 1.0], [-400.0, 0.0]]), 2 * np.pi), 6)
    20.0
    """
    return float(np.abs(np.linalg.eigvals(J)).max() * period / (2.0 * math.pi))


class _Orbit:
    """The period map of one system on one orbit, in scaled states ``u = Y / scale``."""

    def __init__(self, system, scale: np.ndarray, numerics: _Numerics):
        self.system = system
        self.rhs = FastRHS(system)
        self.active = (True,) * self.rhs.n_tethers
        self.period = 2.0 * math.pi / system.orbit.mean_motion
        self.scale = scale
        self.numerics = numerics

    def flow(self, u: np.ndarray):
        """(residual R(u) scaled, dense solution) of one orbit from ``u``."""
        from scipy.integrate import solve_ivp

        Y0 = u * self.scale
        if not np.all(np.isfinite(Y0)):  # a Newton step that overflowed: a failed trial
            return None, None
        act = self.active
        num = self.numerics
        extra = {}
        if num.integrator == "Radau":
            extra["jac"] = lambda t, y: self.rhs.jac(t, y, act)
        sol = solve_ivp(lambda t, y: self.rhs.f(t, y, act), (0.0, self.period), Y0,
                        method=num.integrator, rtol=num.rtol, atol=num.rtol * self.scale,
                        dense_output=True, **extra)
        if sol.status != 0 or not np.all(np.isfinite(sol.y[:, -1])):
            return None, None
        return (sol.y[:, -1] - Y0) / self.scale, sol.sol

    def monodromy(self, dense) -> np.ndarray:
        """The scaled monodromy along the motion ``dense`` (approximate: for Newton)."""
        J = jacobian_samples(self.rhs, dense, self.period, _NEWTON_SAMPLES, self.active)
        s = self.scale
        Js = J * (s[None, None, :] / s[None, :, None])
        d = balancing(Js[0])
        interp = TrigInterpolant(Js * (d[None, None, :] / d[None, :, None]), self.period)
        MB = magnus_monodromy(interp, self.period, self.numerics.steps, order=6).matrix
        return MB * (d[:, None] / d[None, :])


@dataclass
class _Setup:
    """What the Newton iteration needs besides the orbit: pinning and its projections."""

    free: np.ndarray          # indices of the unknowns solved for
    rows: np.ndarray          # (18 - g, 18): the equations kept
    pinned: tuple             # names of the pinned coordinates


def _pinning(M0s: np.ndarray) -> _Setup:
    """Free coordinates from ``M - 1`` at e = 0 (scaled): pin them, drop their equations."""
    A = M0s - np.eye(18)
    U, sv, Vh = np.linalg.svd(A)
    g = int(np.sum(sv < _FREE_RTOL * max(1.0, sv[0])))
    if g == 0:
        return _Setup(np.arange(18), np.eye(18), ())
    null = Vh[-g:].T  # (18, g)
    # pin coordinates (positions/angles, components 9..17) that the null space moves most
    from scipy.linalg import qr

    _, _, piv = qr(null[9:18].T, pivoting=True)
    pin = sorted(9 + int(k) for k in piv[:g])
    free = np.array([k for k in range(18) if k not in pin])
    rows = U[:, : 18 - g].T
    names = tuple(COORDINATES[_Y_TO_Q[k]] for k in pin)
    return _Setup(free, rows, names)


# Y component k (9..17) -> coordinate index in q = (theta, p1, p2)
_Y_TO_Q = {9 + i: i for i in range(9)}


@dataclass
class _Newton:
    """Outcome of one Newton solve."""

    ok: bool
    u: np.ndarray
    residual: float
    first_residual: float
    iterations: int
    M: np.ndarray | None
    dense: object
    R: np.ndarray | None
    why: str = ""


def _newton(orb: _Orbit, u0: np.ndarray, M: np.ndarray | None, setup: _Setup, tol: float,
            max_iter: int) -> _Newton:
    """Newton on ``rows @ R(u) = 0`` over ``u[free]``, the Jacobian refreshed when slow."""
    R, dense = orb.flow(u0)
    if R is None:
        return _Newton(False, u0, math.inf, math.inf, 0, M, None, None,
                       "the integration of the first iterate failed")
    u = u0.copy()
    res = float(np.abs(setup.rows @ R).max())
    first = res
    if M is None:
        M = orb.monodromy(dense)
    it = 0
    while res > tol:
        if it >= max_iter:
            return _Newton(False, u, res, first, it, M, dense, R,
                           f"{max_iter} iterations reached")
        A = setup.rows @ (M - np.eye(18))[:, setup.free]
        try:
            du = np.linalg.solve(A, -(setup.rows @ R))
        except np.linalg.LinAlgError:
            return _Newton(False, u, res, first, it, M, dense, R,
                           "the shooting Jacobian M - 1 is singular")
        it += 1
        step, accepted = 1.0, False
        # the full step; on the first iteration (from the predictor) a short backtracking
        # line search too; later, a step that does not halve the residual means the
        # iterate is outside Newton's basin: a shorter continuation step is cheaper
        for attempt in range(3 if it == 1 else 1):
            trial = u.copy()
            trial[setup.free] += step * du
            Rt, dt = orb.flow(trial)
            if Rt is not None:
                rt = float(np.abs(setup.rows @ Rt).max())
                if rt < (res if it == 1 else 0.5 * res) or (it > 1 and rt < res
                                                             and rt <= _NOISE_FLOOR * tol):
                    accepted = True
                    break
            if attempt == 0 and res <= _NOISE_FLOOR * tol:
                break  # at the integration's noise floor: nothing left to gain
            step *= 0.5
        if not accepted:
            if res <= _NOISE_FLOOR * tol:
                break  # converged to the noise floor of the integration
            return _Newton(False, u, res, first, it, M, dense, R,
                           "the residual stopped decreasing")
        ratio = rt / res
        u, R, dense, res = trial, Rt, dt, rt
        if ratio > 0.5 and res <= _NOISE_FLOOR * tol:
            break  # the noise floor of the integration: accept
        if ratio > 1e-3 and res > tol:
            M = orb.monodromy(dense)
    return _Newton(True, u, res, first, it, M, dense, R)


# --------------------------------------------------------------------------------------
# periodic_motion
# --------------------------------------------------------------------------------------
def periodic_motion(system, eccentricity: float | None = None, *, start=None,
                    tol: float = 1e-10, integrator: str = "auto", rtol: float | None = None,
                    max_iter: int = 12, min_step: float = 1e-4) -> PeriodicMotion:
    """The one-orbit-periodic relative motion of ``system`` on an eccentric orbit.

    Found by shooting (Newton on the period map with the variational equations and the
    analytic Jacobian), continued in e from the circular equilibrium; see the module notes
    for the method, the orbit conventions, pinning and the tethers.

    Parameters
    ----------
    system : TetheredSystem
    eccentricity : float, optional
        The orbit's eccentricity (default: ``system.orbit.eccentricity``); ``0 <= e < 1``.
    start : PeriodicMotion, optional
        Begin from this motion instead of the circular equilibrium: Newton from its initial
        state, continued in e from its eccentricity when the two systems differ only
        there.  For another branch, or a branch continued in a parameter
        (:func:`periodic_branch`).
    tol : float
        Convergence: scaled residual of the period map (module notes).
    integrator : {"auto", "DOP853", "Radau"}
        How one orbit of the nonlinear equations is integrated: ``"auto"`` takes DOP853
        unless the fastest tether mode turns more than 200 times an orbit (Radau with the
        analytic Jacobian then: the periodic motion itself is slow).
    rtol : float, optional
        Relative tolerance of that integration (default 1e-11 for DOP853,
        :data:`RADAU_RTOL` for Radau).
    max_iter : int
        Newton iterations per continuation step.
    min_step : float
        Smallest continuation step in e before giving up.

    Returns
    -------
    PeriodicMotion

    Raises
    ------
    ParameterError
        ``eccentricity`` outside [0, 1), or a periapsis inside the primary (the field is
        named).
    ConvergenceError
        Newton did not converge: the message says at which e, how far the residual fell,
        how far the continuation got, and whether the branch folds there.  The last motion
        reached (or None) is the error's ``reached`` attribute.
    SlackTetherError
        A tether slackens somewhere on the converged motion: the message names it and the
        true anomaly.
    EquilibriumError
        From the circular equilibrium the continuation starts at.

    Examples
    --------
    >>> import gyricstab as gs
    >>> m = periodic_motion(gs.plate_antenna(length=120.0, width=80.0), eccentricity=0.05)
    >>> m.branch, round(m.amplitudes["theta2"], 4), round(m.amplitudes["theta1"], 12)
    ((0.0, 0.05), 0.0587, 0.0)

    The square reference antenna (I1 = I2) has no yaw stiffness: yaw is pinned.

    >>> square = periodic_motion(gs.plate_antenna(), eccentricity=0.05)
    >>> square.pinned
    ('theta3',)
    """
    system = require_system(system)
    original = check_eccentricity(system, eccentricity)
    target = _held(original)
    if not (isinstance(tol, int | float) and tol > 0):
        raise ParameterError("tol", tol, "a positive number")
    if start is not None and not isinstance(start, PeriodicMotion):
        raise ParameterError("start", type(start).__name__, "a PeriodicMotion")
    design = _held(start.system) if start is not None else target
    circular = circular_counterpart(design)
    eq = solve_equilibrium(circular)
    scale = state_scale(circular, eq) if start is None else start.scale
    rhs0 = FastRHS(circular)
    Y_eq = rhs0.eom.equilibrium_state(eq)
    J0 = rhs0.jac(0.0, Y_eq, (True,) * rhs0.n_tethers)
    period0 = 2.0 * math.pi / circular.orbit.mean_motion
    from scipy.linalg import expm

    M0 = expm(period0 * J0 * (scale[None, :] / scale[:, None]))
    # the modes are followed from the circular orbit through every Newton monodromy: a
    # motion continued from another keeps that one's chain
    prefix = () if start is None else tuple(start.newton_monodromies[:-1])
    ctx = _Context(target, _pinning(M0), scale,
                   _numerics(integrator, rtol, J0, period0), float(tol),
                   int(max_iter), float(min_step),
                   "circular equilibrium" if start is None else "given motion", prefix)
    growth = float(np.abs(np.linalg.eigvals(M0)).max())
    if growth > _MAX_GROWTH and target.orbit.eccentricity > 0.0:
        err = ConvergenceError(
            f"no periodic motion sought at e = {target.orbit.eccentricity:g}: the circular "
            f"equilibrium it would be continued from is strongly unstable (a departure grows "
            f"{growth:.3g} times an orbit), and one shooting interval over the whole orbit "
            f"cannot follow a motion that unstable beyond e ~ {0.1 / growth:.1g} (multiple "
            "shooting is not implemented); the design is unstable on the circular orbit "
            "already (gs.assess)")
        err.reached, err.eccentricity, err.fold = None, 0.0, None
        raise err
    if start is None:
        motion = _continue(ctx, 0.0, Y_eq / scale, M0)
    else:
        M = start.newton_monodromies[-1] if start.newton_monodromies else M0
        same_design = start.system.replace("orbit.eccentricity",
                                           original.orbit.eccentricity) == original
        if same_design:  # continue in e from the motion's eccentricity
            motion = _continue(ctx, start.eccentricity, start.initial_state / scale, M)
        else:
            motion = _continue(ctx, target.orbit.eccentricity, start.initial_state / scale, M,
                               first_is_start=False)
    return motion if target is original else dataclasses.replace(motion, system=original)


@dataclass(frozen=True)
class _Context:
    """What the continuation holds fixed."""

    target: object
    setup: _Setup
    scale: np.ndarray
    numerics: _Numerics
    tol: float
    max_iter: int
    min_step: float
    start_name: str
    prefix: tuple = ()


def _continue(ctx: _Context, e_start: float, u_start, M_start,
              first_is_start: bool = True) -> PeriodicMotion:
    """Natural-parameter continuation in e from (e_start, u_start) to the target's e.

    ``first_is_start=False``: a single Newton solve at the target from ``u_start`` (a motion
    of another design)."""
    target, setup = ctx.target, ctx.setup
    e_target = target.orbit.eccentricity
    # branch points: (e, u, M scaled, sign of det of the reduced Jacobian)
    branch = []
    if first_is_start:
        branch.append((e_start, u_start, M_start, _det_sign(M_start, setup)))
    e_now, u_now, M_now = e_start, u_start, M_start
    # a first step of at most MAX_FIRST_STEP: one trial at a very eccentric target (a fast
    # periapsis passage, costly to integrate) before any nearer point costs minutes
    step = min(e_target - e_start, _MAX_FIRST_STEP) if first_is_start else e_target - e_start
    iterations = 0
    last = None
    while True:
        if first_is_start and e_target == e_start and last is None and branch:
            e_try = e_target  # the start itself, solved on its own orbit
        else:
            e_try = e_target if e_now + step >= e_target - 1e-15 else e_now + step
        if len(branch) >= 2 and e_try != branch[-1][0]:  # secant predictor
            (e1, u1, *_), (e2, u2, *_) = branch[-2], branch[-1]
            u_pred = u2 + (u2 - u1) * (e_try - e2) / (e2 - e1)
        else:
            u_pred = u_now
        sys_try = target if e_try == e_target else target.replace("orbit.eccentricity", e_try)
        orb = _Orbit(sys_try, ctx.scale, ctx.numerics)
        out = _newton(orb, u_pred, M_now, setup, ctx.tol, ctx.max_iter)
        iterations += out.iterations
        if out.ok:
            last = (orb, out)
            point = (e_try, out.u, out.M, _det_sign(out.M, setup))
            if branch and branch[-1][0] == e_try:
                branch[-1] = point
            else:
                branch.append(point)
            e_now, u_now, M_now = e_try, out.u, out.M
            if e_try == e_target:
                break
            # a tether that slackens on the way slackens at the target too: say so now
            t = np.arange(_OUTPUT_SAMPLES) * (orb.period / _OUTPUT_SAMPLES)
            tens = np.array([orb.rhs.tensions(y) for y in np.asarray(out.dense(t)).T])
            _check_slack(orb, out.dense, t, tens, orb.system, e_target)
            if out.iterations <= 3:
                step *= 2.0
            continue
        step *= 0.5
        # a fold projected before this failed attempt, the step already small beside it:
        # halving on to min_step would only spend Newton iterations finding the same
        e_fold = _fold_projection(branch) if first_is_start and len(branch) >= 2 else None
        near_fold = e_fold is not None and e_fold < e_try and e_try - e_now <= 0.05 * e_fold
        if near_fold or abs(step) < ctx.min_step or not first_is_start or e_try == e_now:
            raise _failure(ctx, e_try, e_now, branch, out, iterations, last, first_is_start)
    orb, out = last
    return _make_motion(orb, out, branch, setup, ctx.start_name, iterations, prefix=ctx.prefix)


def _det_sign(M, setup) -> float:
    if M is None:
        return 0.0
    A = setup.rows @ (M - np.eye(18))[:, setup.free]
    sign, _ = np.linalg.slogdet(A)
    return float(sign)


def _folds(branch) -> tuple:
    out = []
    for (e1, _, _, s1), (e2, _, _, s2) in itertools.pairwise(branch):
        if s1 and s2 and s1 != s2:
            out.append(0.5 * (e1 + e2))
    return tuple(out)


def _failure(ctx: _Context, e_try, e_now, branch, out: _Newton, iterations, last,
             first_is_start) -> ConvergenceError:
    setup, start_name = ctx.setup, ctx.start_name
    reached = None
    if last is not None:
        reached = _make_motion(last[0], last[1], branch, setup, start_name, iterations,
                               check_slack=False, prefix=ctx.prefix)
    got = (f"the scaled residual of the period map went from {out.first_residual:.3g} to "
           f"{out.residual:.3g} in {out.iterations} Newton iterations ({out.why})")
    where = (f"continued from the {start_name} at e = {branch[0][0]:g}" if branch
             else f"started from the {start_name}")
    text = (f"no periodic motion found at e = {e_try:.6g}: {got}; {where}, the branch "
            f"reached e = {e_now:.6g}")
    if first_is_start:
        text += f" ({len(branch)} points) before the step in e fell below min_step"
    folds = _folds(branch)
    fold_at = _fold_estimate(branch, setup, e_try) if first_is_start else None
    if folds:
        text += (f" (det(M - 1) changed sign on the way, near e = "
                 f"{', '.join(f'{f:.4g}' for f in folds)}: a real multiplier crossed +1 "
                 "there, a branch point the continuation passed)")
    if fold_at is not None:
        text += (". The branch folds there: two Floquet multipliers close in on +1 like the "
                 f"square root of the distance to e = {fold_at:.4g} (extrapolated), where "
                 "the periodic motion of this branch ceases to exist; another may exist "
                 "(start from one with start=, or follow a parameter with periodic_branch)")
        err = ConvergenceError(text)
        err.reached, err.eccentricity, err.fold = reached, e_now, fold_at
        return err
    growth = max((float(np.abs(np.linalg.eigvals(M)).max()) for _, _, M, _ in branch[:1]
                  if M is not None), default=1.0)
    if growth > 1e3:
        text += (f"; the motion it continues is strongly unstable (a departure grows "
                 f"{growth:.3g} times an orbit), which one shooting interval over the whole "
                 "orbit cannot follow far (multiple shooting is not implemented)")
    else:
        text += "; try a smaller eccentricity first, or a tighter rtol"
    err = ConvergenceError(text)
    err.reached, err.eccentricity, err.fold = reached, e_now, None
    return err


def _fold_estimate(branch, setup, e_failed: float) -> float | None:
    """Where the branch folds, if the continuation stalled at one: the extrapolation of
    :func:`_fold_projection`, if it lies within a few more steps of the last spacing."""
    e_fold = _fold_projection(branch)
    if e_fold is None:
        return None
    e1, e2 = branch[-2][0], branch[-1][0]
    reach = 4.0 * max(e2 - e1, e_failed - e2)
    return e_fold if e_fold < e2 + reach else None


def _fold_projection(branch) -> float | None:
    """The eccentricity where two Floquet multipliers would meet at +1, extrapolated.

    Near a fold two multipliers meet at +1, and their distance to +1 goes like the square
    root of the distance to the fold: the square of that distance, followed from the
    second-last to the last branch point (multipliers matched by proximity) and
    extrapolated linearly, vanishes at the fold.  None when no multiplier closes in."""
    from scipy.optimize import linear_sum_assignment

    pts = [(e, np.linalg.eigvals(M)) for e, _, M, _ in branch if M is not None]
    if len(pts) < 2:
        return None
    (e1, w1), (e2, w2) = pts[-2], pts[-1]
    if e2 == e1:
        return None
    r, c = linear_sum_assignment(np.abs(w1[:, None] - w2[None, :]))
    d1 = np.abs(w1[r] - 1.0) ** 2
    d2 = np.abs(w2[c] - 1.0) ** 2
    closing = d2 < d1
    if not closing.any():
        return None
    with np.errstate(divide="ignore"):
        e_fold = np.where(closing, e2 + d2 * (e2 - e1) / np.maximum(d1 - d2, 1e-300), np.inf)
    return float(e_fold.min())


def _make_motion(orb: _Orbit, out: _Newton, branch, setup: _Setup, start_name: str,
                 iterations: int, check_slack: bool = True, prefix: tuple = ()) -> PeriodicMotion:
    system = orb.system
    rhs = orb.rhs
    T = orb.period
    N = _OUTPUT_SAMPLES
    t = np.arange(N) * (T / N)
    Y = np.asarray(out.dense(t)).T  # (N, 18)
    nu = np.array([rhs.eom.orbit_state(ti)[0] for ti in t])
    nu_dot = np.array([rhs.eom.orbit_state(ti)[1] for ti in t])
    q, qdot = coordinates_from_states(Y, nu_dot)
    a = rhs.arrays
    tens_internal = np.array([rhs.tensions(y) for y in Y])  # (N, n_t) smooth law
    if check_slack:
        _check_slack(orb, out.dense, t, tens_internal, system)
    order = list(a.order)
    tens = np.empty_like(tens_internal)
    tens[:, order] = tens_internal
    names = tuple(tt.name for tt in system.tethers)
    ranges, amplitudes = {}, {}
    for k, name in enumerate(COORDINATES):
        lo, hi = _extreme(q[:, k], -1), _extreme(q[:, k], +1)
        ranges[name] = (lo, hi)
        amplitudes[name] = 0.5 * (hi - lo)
    tension_range = {name: (_extreme(tens[:, k], -1), _extreme(tens[:, k], +1))
                     for k, name in enumerate(names)}
    Y0 = out.u * orb.scale
    drift = np.zeros(18)
    if setup.pinned and out.R is not None:
        YT = Y0 + out.R * orb.scale
        nu_dot0 = rhs.eom.orbit_state(0.0)[1]
        qa, qda = coordinates_from_states(np.stack([Y0, YT]), np.array([nu_dot0, nu_dot0]))
        change = np.concatenate([qa[1] - qa[0], qda[1] - qda[0]])
        noise = 1e3 * max(out.residual, 1e-300)
        xscale = np.concatenate([[1.0] * 3, [orb.scale[12]] * 6, [orb.scale[0]] * 3,
                                 [orb.scale[3]] * 6])
        drift = np.where(np.abs(change) / xscale > noise, change, 0.0)
    return PeriodicMotion(
        system=system, eccentricity=system.orbit.eccentricity, period=T, initial_state=Y0,
        t=t, true_anomaly=nu, Y=Y, q=q, qdot=qdot, tensions=tens, tether_names=names,
        amplitudes=amplitudes, ranges=ranges, tension_range=tension_range,
        residual=float(out.residual), iterations=int(iterations),
        branch=tuple(float(b[0]) for b in branch), start=start_name, folds=_folds(branch),
        pinned=setup.pinned, drift=drift, scale=orb.scale,
        integrator=orb.numerics.integrator, rtol=orb.numerics.rtol,
        newton_steps=orb.numerics.steps,
        newton_monodromies=prefix + tuple(b[2] for b in branch if b[2] is not None),
        rhs=rhs, solution=out.dense,
    )


def _extreme(x: np.ndarray, sign: int) -> float:
    """The max (sign +1) or min (-1) of a periodic sampled signal, refined by a parabola."""
    y = sign * x
    k = int(np.argmax(y))
    n = len(y)
    a, b, c = y[(k - 1) % n], y[k], y[(k + 1) % n]
    den = a - 2.0 * b + c
    peak = b - 0.125 * (c - a) ** 2 / den if den < 0 else b
    return float(sign * peak)


def _check_slack(orb: _Orbit, dense, t: np.ndarray, tens: np.ndarray, system,
                 e_target: float | None = None) -> None:
    """A SlackTetherError if any smooth tension falls to zero on the motion."""
    if tens.size == 0 or tens.min() > 0.0:
        return
    from scipy.optimize import brentq

    rhs = orb.rhs
    names = rhs.arrays.names
    found = []
    for j in range(tens.shape[1]):
        bad = np.flatnonzero(tens[:, j] <= 0.0)
        if not bad.size:
            continue
        k = int(bad[0])
        if k == 0:
            ts = 0.0
        else:
            ev = rhs.tension_event(j)
            ts = brentq(lambda s, ev=ev: ev(s, np.asarray(dense(s)).ravel()), t[k - 1], t[k],
                        xtol=1e-12 * orb.period)
        nu = rhs.eom.orbit_state(ts)[0] % (2.0 * math.pi)
        found.append((ts, names[j], float(tens[:, j].min()), math.degrees(nu)))
    found.sort()
    ts, name, tmin, nu_deg = found[0]
    others = "".join(f"; {n} too, at {d:.2f} deg" for _, n, _, d in found[1:4])
    if len(found) > 4:
        others += f" (and {len(found) - 4} more)"
    on_the_way = ("" if e_target is None or e_target == system.orbit.eccentricity
                  else f" (on the way to e = {e_target:g})")
    raise SlackTetherError(
        f"tether {name} goes slack at true anomaly {nu_deg:.2f} deg (t = {ts:.6g} s,"
        f" {ts / orb.period:.4f} of the orbit) on the periodic motion at e = "
        f"{system.orbit.eccentricity:g}{on_the_way}: its tension k (s - l) + d s' falls to "
        f"{tmin:.4g} N{others}; the tension-only tethers cannot hold this motion (lower the "
        "eccentricity, stiffen or pre-tension the tethers)"
    )


def periodic_branch(system, path: str, values, start: PeriodicMotion | None = None,
                    **options) -> list[PeriodicMotion]:
    """Continue a periodic motion in a parameter: one motion per value of ``path``.

    The first motion is :func:`periodic_motion` of ``system.replace(path, values[0])`` (from
    ``start`` when given); each next one starts from the previous, and where Newton does not
    converge the step in the parameter is halved (up to four times; numeric values, or
    tuples of them such as ``body.inertia``).  Use it to reach another branch, e.g. the
    large-amplitude motion that coexists with a folded one.

    Parameters
    ----------
    system : TetheredSystem
    path : str
        A parameter path (``"orbit.eccentricity"``, ``"body.inertia"``, ...).
    values : sequence
    start : PeriodicMotion, optional
    **options
        Passed to :func:`periodic_motion` (``tol``, ``rtol``, ...).

    Returns
    -------
    list of PeriodicMotion

    Examples
    --------
    >>> import gyricstab as gs
    >>> plate = gs.plate_antenna(length=120.0, width=80.0).replace("orbit.eccentricity", 0.02)
    >>> ms = periodic_branch(plate, "tethers.stiffness", [2e4, 2.2e4])
    >>> [m.start for m in ms]
    ['circular equilibrium', 'given motion']
    """
    out = []
    previous = None
    for v in values:
        m = _branch_step(system, path, previous, v, start, options, depth=0)
        out.append(m)
        start, previous = m, v
    return out


def _branch_step(system, path, v0, v1, start, options, depth: int) -> PeriodicMotion:
    """The motion at ``path = v1`` from ``start`` (at ``v0``), halving the step in the
    parameter (numeric values, or tuples of them) when Newton does not converge."""
    s = system.replace(path, v1)
    try:
        return periodic_motion(s, start=start, **options) if start is not None \
            else periodic_motion(s, **options)
    except ConvergenceError:
        mid = _midpoint(v0, v1) if start is not None and depth < 4 else None
        if mid is None:
            raise
        half = _branch_step(system, path, v0, mid, start, options, depth + 1)
        return _branch_step(system, path, mid, v1, half, options, depth + 1)


def _midpoint(a, b):
    """The midpoint of two parameter values (numbers, or equally nested tuples of them)."""
    if isinstance(a, int | float) and isinstance(b, int | float):
        return 0.5 * (a + b)
    if isinstance(a, tuple | list) and isinstance(b, tuple | list) and len(a) == len(b):
        parts = [_midpoint(x, y) for x, y in zip(a, b, strict=True)]
        return None if any(p is None for p in parts) else tuple(parts)
    return None
