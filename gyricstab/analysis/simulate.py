"""Nonlinear simulation of the tethered antenna (Eq. 39): :func:`simulate`.

:func:`simulate` integrates the first-order equations ``Y' = f(t, Y)`` of
:mod:`gyricstab.core.dynamics` from the equilibrium plus a perturbation, with an
implicit (stiff) method and the analytic Jacobian of :class:`gyricstab.core.fastrhs.FastRHS`,
and returns a :class:`~gyricstab.analysis.simresult.SimulationResult`.

The state is ``Y = (w_R, p1', p2', theta, p1, p2)`` (see :mod:`gyricstab.core.dynamics`).  Results
are reported in the coordinates of the linear model, ``theta1 .. p2_z`` [rad, m] and their
rates ``theta1_dot .. p2_z_dot`` [rad/s, m/s].

Tilted equilibria
    Where the equilibrium has attitude offsets (:attr:`~gyricstab.Equilibrium.attitude`),
    the motion starts there, at rest in F_O; a perturbation (``initial``, ``mode``) is given
    in the coordinates of the linear model, relative to the equilibrium in the frame F_R'
    that is F_O there (:mod:`gyricstab.analysis.linearize`), and mapped exactly onto the
    state (:func:`gyricstab.core.eq54.absolute_state`).

Tension-only tethers
    Each tether is integrated as either *taut* (tension ``k (s - l) + d s'``) or *slack*
    (no force); a zero crossing of that tension is located by the solver's event detection
    and the integration restarts there with the tether switched, so slack/taut transitions
    are located to the root-finder's precision, not smeared over a step.
Expected stops
    The 1-2-3 Euler angles are singular at ``theta2 = +-90 deg``: the integration stops when
    ``|theta2|`` reaches ``euler_limit`` (default 89 deg).  It also stops after
    ``max_switches`` slack/taut transitions (chattering tethers), after ``max_evaluations``
    right-hand-side evaluations (a start far beyond small motion), or when the integrator
    fails.  A stop is not an exception: the result says so, as scipy's ``OdeResult`` does
    (``success`` False, ``status`` 1, 2, 3 or -1, a ``message`` naming the time), and holds the
    motion up to the stop.  Bad input raises :class:`~gyricstab.errors.ParameterError`.
Default absolute tolerance
    ``atol = rtol * scale`` per component, with scale ``w_c`` [rad/s] for w_R, ``w_c L``
    [m/s] for p_i', 1 [rad] for theta and ``L`` [m] for p_i, where ``L`` is the largest
    end-mass distance from the body at equilibrium.
Integrating the deviation
    A state of tethers hundreds of metres long stores each end-mass position to about
    3e-14 m; a stiff tether (k = 2e4 N/m) turns that into a tension noise of about
    6e-10 N, which a small attitude motion in a weak orbit (tension changes of 1e-5 N at
    800 km) cannot be resolved below: an ``rtol`` of 1e-10 then forces the step size down
    without end.  ``formulation="deviation"`` integrates ``x = Y - Y_eq`` instead and
    computes each tether's stretch as ``s - s_eq = (2 e_eq . xi + xi . xi) / (s + s_eq)``
    from the end mass's departure xi, so the motion is resolved relative to its own size;
    the outputs are the same quantities (``Y = Y_eq + x``).
Jacobi integral
    :func:`jacobi_integral` (of :func:`gyricstab.core.energy.jacobi_integral`): conserved by
    the undamped motion on a circular orbit, decreased by tether damping.

Examples
--------
>>> import gyricstab as gs
>>> from gyricstab.analysis.simulate import simulate
>>> res = simulate(gs.plate_antenna(length=120.0, width=80.0), orbits=0.5,
...                initial={"theta2": 1e-3}, samples_per_orbit=40)
>>> res.q.shape
(21, 9)
>>> bool(abs(res.state("theta2")).max() < 2e-3)
True
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..core import energy
from ..core.arrays import SystemArrays
from ..core.eq54 import STATE_NAMES, absolute_state
from ..core.fastrhs import FastRHS
from ..core.kinematics import coordinates_from_states, state_from_coordinates
from ..core.tethers import tether_forces
from ..errors import ParameterError
from ..model.system import require_system
from ..model.values import boolean, integer_in, real_number, relative_tolerance
from .equilibrium import equilibrium as solve_equilibrium
from .linearize import linearize
from .linmodes import linear_modes, mode_initial_state
from .simresult import SimulationResult

__all__ = ["MAX_EVALUATIONS", "MAX_EVALUATIONS_PER_ORBIT", "MAX_MODE_ATTITUDE", "MAX_SAMPLES",
           "DeviationModel", "jacobi_integral", "simulate", "span_rates"]

#: The most output samples a run may hold (``len(t_eval)``, or the span times
#: ``samples_per_orbit``): each is 47 numbers or more, so 10^6 samples are about 0.4 GB.
MAX_SAMPLES = 1_000_000

#: The default budget of right-hand-side evaluations (``max_evaluations``) is
#: ``MAX_EVALUATIONS + MAX_EVALUATIONS_PER_ORBIT * orbits``.  A small motion of the shipped
#: systems needs 3,000 to 5,000 an orbit (up to 30,000 with ``formulation="deviation"`` in
#: LEO), so an honest run stays far inside it, while a start far beyond small motion (a spin
#: at 10^6 w_c) stops with ``status`` 3 in minutes instead of running for hours.
MAX_EVALUATIONS = 1_000_000
MAX_EVALUATIONS_PER_ORBIT = 100_000

#: The largest ``amplitude`` [rad] along an attitude mode (for a drift, per radian of orbit):
#: a mode's shape means nothing far beyond small motion, and a start spinning at 10^6 times
#: the orbit rate integrated for ever.  An end-mass mode allows the largest end-mass
#: distance at equilibrium [m].  A large motion is given by ``initial``.
MAX_MODE_ATTITUDE = 1.0

_METHODS = ("Radau", "BDF", "LSODA", "RK45", "DOP853", "RK23")
_FORMULATIONS = ("absolute", "deviation")
_IMPLICIT = ("Radau", "BDF")

# SimulationResult.status codes (as in scipy's OdeResult, plus the chattering stop)
_REACHED_END, _STOP_EVENT, _TOO_MANY_SWITCHES, _SOLVER_FAILED = 0, 1, 2, -1
_OVER_BUDGET = 3


class _OverBudget(Exception):
    """Raised inside the right-hand side when the evaluation budget is spent."""

    def __init__(self, t: float):
        super().__init__(t)
        self.t = t


def jacobi_integral(system, Y: np.ndarray, tension_only: bool = True) -> np.ndarray:
    """The Jacobi integral [J] of states ``Y`` (..., 18) on the circular orbit of ``system``.

    ``J = T - w_o . H + V_g + U`` (see :mod:`gyricstab.core.energy`): conserved by the
    undamped motion on a circular orbit, non-increasing with tether damping.  Tethers count
    their strain energy only when stretched if ``tension_only``.

    Examples
    --------
    >>> import gyricstab as gs
    >>> from gyricstab.core.dynamics import EquationsOfMotion
    >>> s = gs.plate_antenna()
    >>> Y = EquationsOfMotion(s).equilibrium_state(gs.equilibrium(s))
    >>> float(jacobi_integral(s, Y)) < 0      # the equilibrium is a minimum-energy state
    True
    """
    return energy.jacobi_integral(SystemArrays.from_system(system), Y, tension_only)


def span_rates(system, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rate of change s' [m/s] of every tether's span at states ``Y`` (N, 18), and the
    tethers' damping coefficients d [N s/m], in the order of ``system.tethers``.

    A taut tether dissipates ``d s'^2`` [W]: the Jacobi integral decreases at the sum of
    these (:func:`jacobi_integral`).

    Examples
    --------
    >>> import numpy as np
    >>> import gyricstab as gs
    >>> from gyricstab.core.dynamics import EquationsOfMotion
    >>> s = gs.plate_antenna()
    >>> Y = EquationsOfMotion(s).equilibrium_state(gs.equilibrium(s))[None].copy()
    >>> Y[0, 5] = 0.1                                   # P1 moving at 0.1 m/s along 3
    >>> rates, d = span_rates(s, Y)
    >>> rates.shape, bool(np.all(rates[0, :4] > 0)), bool(np.all(rates[0, 4:] == 0))
    ((1, 8), True, True)
    """
    a = SystemArrays.from_system(system)
    Y = np.asarray(Y, dtype=float).reshape(-1, 18)
    p = Y[:, 12:18].reshape(-1, 2, 3)
    v = Y[:, 3:9].reshape(-1, 2, 3)
    cols = []
    for j, m in enumerate(a.tether_mass):
        x = p[:, m] - a.attach[j]
        cols.append((x * v[:, m]).sum(1) / np.linalg.norm(x, axis=1))
    d = [float(x) for x in a.d]
    if a.has_pp:
        x = p[:, 1] - p[:, 0]
        cols.append((x * (v[:, 1] - v[:, 0])).sum(1) / np.linalg.norm(x, axis=1))
        d.append(float(a.pp_d))
    rates = np.stack(cols, 1) if cols else np.zeros((len(Y), 0))
    order = list(a.order)
    out = np.empty_like(rates)
    out[:, order] = rates
    damp = np.empty(len(d))
    damp[order] = d
    return out, damp


# --------------------------------------------------------------------------------------
# simulate()
# --------------------------------------------------------------------------------------
def simulate(
    system,
    duration: float | None = None,
    orbits: float | None = None,
    initial: dict | None = None,
    mode: int | None = None,
    amplitude: float | None = None,
    method: str = "Radau",
    rtol: float = 1e-9,
    atol=None,
    max_step: float | None = None,
    t_eval=None,
    samples_per_orbit: int = 200,
    tension_only: bool = True,
    jacobian: str = "analytic",
    euler_limit: float = math.radians(89.0),
    max_switches: int = 10000,
    max_evaluations: int | None = None,
    formulation: str = "absolute",
    progress=None,
) -> SimulationResult:
    """Integrate the nonlinear equations of motion (Eq. 39) from a perturbed equilibrium.

    Parameters
    ----------
    system : TetheredSystem
        Its orbit may be eccentric (t = 0 at periapsis); the starting state is then the
        circular-orbit equilibrium with the attitude rate it implies there.
    duration : float, optional
        Time span [s].  Give ``duration`` or ``orbits``.
    orbits : float, optional
        Time span in orbits (2 pi / w_c each).
    initial : dict, optional
        Perturbation by coordinate name: ``theta1 .. theta3`` [rad], ``p1_x .. p2_z`` [m]
        and the rates ``theta1_dot .. p2_z_dot`` [rad/s, m/s] (Euler-angle rates, end-mass
        rates seen in F_R).  Added to the equilibrium.  A mapping (name -> value); each
        value a finite real number of magnitude at most
        :data:`~gyricstab.model.values.MAX_MAGNITUDE`.
    mode, amplitude : int, float, optional
        Also start along the linear mode ``mode`` (index into the eigenvalues of
        :func:`gyricstab.analysis.linearize.linearize`, see
        :func:`~gyricstab.analysis.linmodes.linear_modes`): the real part of
        the eigenvector, scaled so that its dominant coordinate (an attitude angle for an
        attitude mode, else an end-mass coordinate) equals ``amplitude`` [rad or m].  For a
        drift (defective zero eigenvalue) the generalized eigenvector, scaled so that the
        dominant coordinate drifts by ``amplitude`` per radian of orbit.
    method : str
        A :func:`scipy.integrate.solve_ivp` method; ``"Radau"`` or ``"BDF"`` (implicit) for
        realistic (stiff) tethers.
    rtol : float
        Relative tolerance, in ``[4 eps, 1)`` (:data:`~gyricstab.model.values.MIN_RTOL`).
    atol : float or array (18,), optional
        Absolute tolerance on Y; by default ``rtol`` times the natural scale of each
        component (module notes).
    max_step : float, optional
        Largest step [s].
    t_eval : array, optional
        Output times [s]; else ``samples_per_orbit`` evenly spaced samples per orbit.
    samples_per_orbit : int
        Output samples per orbit without ``t_eval`` (an integer >= 1, not a boolean).
    tension_only : bool
        Tension-only tethers that go slack (default); ``False``: two-sided springs.  True
        or False only.
    jacobian : {"analytic", "fd"}
        The analytic Jacobian, or solve_ivp's finite differences (for comparisons).
    euler_limit : float
        Stop (``status`` 1) when ``|theta2|`` reaches it [rad]: ``0 < euler_limit < pi/2``
        (the 1-2-3 Euler angles are singular at ``theta2 = +-pi/2``).
    max_switches : int
        Most slack/taut transitions allowed (guards against chattering; more stop the
        integration with ``status`` 2): an integer >= 0.
    max_evaluations : int, optional
        Most right-hand-side evaluations (default :data:`MAX_EVALUATIONS` plus
        :data:`MAX_EVALUATIONS_PER_ORBIT` per orbit of the span); more stop the integration
        with ``status`` 3, so that a start far beyond small motion cannot run for hours.
    formulation : {"absolute", "deviation"}
        What the integrator carries: the state Y itself (default), or its departure
        ``x = Y - Y_eq`` from the equilibrium, with each tether's stretch computed from the
        departure (module notes).  With ``"deviation"``, ``rtol`` and ``atol`` apply to x:
        a small motion is then resolved relative to its own size, not to the equilibrium's
        (``atol`` defaults to ``rtol`` times the natural scales times the size of the
        starting perturbation in those scales).
    progress : callable, optional
        Called as ``progress(t)`` [s] as the integration advances (at most about 200 times
        a run), e.g. to update a progress bar.

    Returns
    -------
    SimulationResult
        With ``success``, ``status`` and ``message``: status 0 when it reached the end of
        the span; 1 when ``|theta2|`` reached ``euler_limit``; 2 after more than
        ``max_switches`` slack/taut transitions; 3 after ``max_evaluations`` evaluations;
        -1 when the integrator failed.  On a stop
        the result holds the motion up to it and the message says when.

    Raises
    ------
    ParameterError
        A bad argument (unknown coordinate name, non-positive duration, a start beyond
        the Euler-angle limit, ...); more than :data:`MAX_SAMPLES` output samples; times
        in ``t_eval`` that are not finite and increasing; a mode ``amplitude`` beyond small
        motion (:data:`MAX_MODE_ATTITUDE`).

    Examples
    --------
    >>> import gyricstab as gs
    >>> res = simulate(gs.plate_antenna(), orbits=0.25, initial={"theta1": 1e-3},
    ...                samples_per_orbit=20)
    >>> len(res.t), res.slack_intervals, res.success
    (6, {}, True)
    >>> tumble = simulate(gs.plate_antenna(), orbits=1.0, initial={"theta2_dot": 3.0})
    >>> tumble.success, tumble.status, bool(tumble.t[-1] < 0.1 * 2 * 3.1416)
    (False, 1, True)
    """
    system = require_system(system)
    duration = _checked_span(system, duration, orbits, method, jacobian, rtol,
                             samples_per_orbit, t_eval)
    tension_only = boolean("tension_only", tension_only)
    euler = real_number("euler_limit", euler_limit, "an angle 0 < euler_limit < pi/2 [rad]")
    if not 0.0 < euler < math.pi / 2:
        raise ParameterError("euler_limit", euler_limit, "an angle 0 < euler_limit < pi/2 "
                             "[rad] (the 1-2-3 Euler angles are singular at theta2 = +-pi/2)")
    euler_limit = euler
    integer_in("max_switches", max_switches, 0)
    if formulation not in _FORMULATIONS:
        raise ParameterError("formulation", formulation, "'absolute' or 'deviation'")
    if max_evaluations is not None:
        integer_in("max_evaluations", max_evaluations, 1, expected="a positive integer")
    if progress is not None and not callable(progress):
        raise ParameterError("progress", progress, "a callable progress(t) or None")
    n = system.orbit.mean_motion
    period = 2.0 * math.pi / n
    t_eval = _output_times(t_eval, duration, period, samples_per_orbit)  # before any work
    eq = solve_equilibrium(system)
    lin = linearize(system, eq) if mode is not None else None
    rhs = FastRHS(system, tension_only=tension_only)
    x0 = _perturbation_from(initial, mode, amplitude, system, lin, n)
    nu0 = rhs.orbit(0.0)[0]
    y0 = _initial_state(eq, x0, nu0, euler_limit)
    L = float(np.abs(eq.positions).max())
    if formulation == "deviation":
        reference = _initial_state(eq, np.zeros(18), nu0, euler_limit)
        model = DeviationModel(rhs, reference)
        start = y0 - reference
        start[9:12], start[3:9], start[12:18] = x0[0:3], x0[12:18], x0[3:9]  # exact
        if atol is None:
            size = float(np.max(np.abs(start) / _natural_scale(n, L)))
            if not size > 0:  # (the tolerance underflowed, and the step with it)
                raise ParameterError(
                    "formulation", formulation, "a start off the equilibrium (initial or "
                    "mode), or an explicit atol, with 'deviation': its default tolerance "
                    "scales with the starting perturbation, and there is none; the "
                    "'absolute' formulation simulates the equilibrium itself")
            atol = rtol * size * _natural_scale(n, L)
    else:
        model, start = rhs, y0
    options = {"rtol": rtol, "atol": _checked_atol(atol, rtol, n, L)}
    if max_step is not None:
        if not max_step > 0:
            raise ParameterError("max_step", max_step, "a positive time [s]")
        options["max_step"] = max_step
    tension_scale = float(np.max(np.abs(eq.tensions))) if eq.tensions.size else 0.0
    if max_evaluations is None:
        max_evaluations = MAX_EVALUATIONS + math.ceil(MAX_EVALUATIONS_PER_ORBIT * duration
                                                      / period)
    run = _integrate(model, start, duration, t_eval, method, jacobian, options, euler_limit,
                     max_switches, tension_scale, period, progress,
                     budget=rhs.nfev + int(max_evaluations))
    if formulation == "deviation":
        run.Y = run.Y + reference
    return _make_result(system, rhs, eq, x0, run, method)


def _natural_scale(n: float, L: float) -> np.ndarray:
    """The natural size of each state component: w_c, w_c L, 1 rad, L (module notes)."""
    return np.concatenate([[n] * 3, [n * L] * 6, [1.0] * 3, [L] * 6])


class DeviationModel:
    """``x' = f(t, Y_eq + x)`` on the departure ``x = Y - Y_eq``, with each taut tether's
    tension computed from the departure (see the module notes), and its Jacobian.

    It offers what the integration loop calls on :class:`~gyricstab.core.fastrhs.FastRHS`
    (``f``, ``jac``, ``tensions``, ``tension_event``, ``n_tethers``, ``tension_only``), on x.

    Parameters
    ----------
    rhs : FastRHS
    reference : ndarray (18,)
        The state Y_eq the departure is measured from.

    Examples
    --------
    >>> import numpy as np
    >>> import gyricstab as gs
    >>> from gyricstab.core.fastrhs import FastRHS
    >>> s = gs.plate_antenna(altitude=800e3)
    >>> rhs = FastRHS(s)
    >>> Yeq = rhs.eom.equilibrium_state(gs.equilibrium(s))
    >>> dev = DeviationModel(rhs, Yeq)
    >>> x = np.zeros(18)
    >>> x[14] = 1e-9                                  # P1 1 nm further from the plate
    >>> pull = dev.f(0.0, x)[5] - dev.f(0.0, 0.0 * x)[5]   # its acceleration along 3
    >>> exact = -(4 * 2e4 / 200.0) * 1e-9 * (1 + 200 / 1000)   # 4 tethers, k = 2e4 N/m
    >>> bool(abs(pull / exact - 1) < 0.1)
    True
    """

    def __init__(self, rhs: FastRHS, reference: np.ndarray):
        self.rhs = rhs
        self.reference = np.asarray(reference, dtype=float)
        self.tension_only = rhs.tension_only
        self.n_tethers = rhs.n_tethers
        self.arrays = a = rhs.arrays
        ref = self.reference.tolist()
        self._body = []
        for m, att, k in zip(a.tether_mass, a.attach, a.k, strict=True):
            o = 12 + 3 * int(m)
            e = [ref[o + i] - float(att[i]) for i in range(3)]
            self._body.append((int(m), o, e, math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2),
                               float(k), [float(x) for x in att]))
        self._pp = None
        if a.has_pp:
            e = [ref[15 + i] - ref[12 + i] for i in range(3)]
            self._pp = (e, math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2), float(a.pp_k))
        self._IRi = np.linalg.inv(a.body_inertia).tolist()
        mi = np.linalg.inv(a.reduced_masses)
        self._mi = (float(mi[0, 0]), float(mi[0, 1]), float(mi[1, 1]))

    @property
    def nfev(self) -> int:
        return self.rhs.nfev

    def state(self, x) -> np.ndarray:
        """The state ``Y = Y_eq + x``."""
        return self.reference + x

    def f(self, t: float, x, active=None) -> np.ndarray:
        """``x' = f(t, Y_eq + x)`` with the tensions from the departure."""
        Y = self.reference + x
        out = self.rhs.f(t, Y, active)
        if active is None:
            active = [T > 0.0 or not self.tension_only for T in self.rhs.tensions(Y)]
        xs = x.tolist()
        Ys = Y.tolist()
        F = [0.0] * 6  # force corrections on P1, P2 [N]
        for j, (m, o, e0, s0, k, att) in enumerate(self._body):
            xi = xs[o:o + 3]
            e = [Ys[o + i] - att[i] for i in range(3)]
            if not active[j]:
                continue
            s = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
            ds = (2.0 * (e0[0] * xi[0] + e0[1] * xi[1] + e0[2] * xi[2])
                  + xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]) / (s + s0)
            g = k * ((s0 - s) + ds) / s  # the tension the rounded span s missed, over s
            for i in range(3):
                F[3 * m + i] -= g * e[i]
        if self._pp is not None and active[self.n_tethers - 1]:
            e0, s0, k = self._pp
            xi = [xs[15 + i] - xs[12 + i] for i in range(3)]
            e = [Ys[15 + i] - Ys[12 + i] for i in range(3)]
            s = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
            ds = (2.0 * (e0[0] * xi[0] + e0[1] * xi[1] + e0[2] * xi[2])
                  + xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]) / (s + s0)
            g = k * ((s0 - s) + ds) / s
            for i in range(3):
                F[i] += g * e[i]
                F[3 + i] -= g * e[i]
        if any(F):
            out[0:9] += self._solve_forces(Ys, F)
        return out

    __call__ = f

    def _solve_forces(self, Y, F) -> np.ndarray:
        """The accelerations (w', p1'', p2'') that forces F on P1, P2 add (Eq. 30a)."""
        x1, x2, x3, z1, z2, z3 = Y[12:18]
        r11, r12, r13, r21, r22, r23 = F
        q1 = -(x2 * r13 - x3 * r12) - (z2 * r23 - z3 * r22)
        q2 = -(x3 * r11 - x1 * r13) - (z3 * r21 - z1 * r23)
        q3 = -(x1 * r12 - x2 * r11) - (z1 * r22 - z2 * r21)
        Ri = self._IRi
        wd1 = Ri[0][0] * q1 + Ri[0][1] * q2 + Ri[0][2] * q3
        wd2 = Ri[1][0] * q1 + Ri[1][1] * q2 + Ri[1][2] * q3
        wd3 = Ri[2][0] * q1 + Ri[2][1] * q2 + Ri[2][2] * q3
        n11, n12, n22 = self._mi
        return np.array([
            wd1, wd2, wd3,
            n11 * r11 + n12 * r21 + (x2 * wd3 - x3 * wd2),
            n11 * r12 + n12 * r22 + (x3 * wd1 - x1 * wd3),
            n11 * r13 + n12 * r23 + (x1 * wd2 - x2 * wd1),
            n12 * r11 + n22 * r21 + (z2 * wd3 - z3 * wd2),
            n12 * r12 + n22 * r22 + (z3 * wd1 - z1 * wd3),
            n12 * r13 + n22 * r23 + (z1 * wd2 - z2 * wd1),
        ])

    def jac(self, t: float, x, active=None) -> np.ndarray:
        """The Jacobian (that of :meth:`FastRHS.jac` at ``Y_eq + x``)."""
        return self.rhs.jac(t, self.reference + x, active)

    def tensions(self, x) -> list[float]:
        """Each tether's smooth tension [N] at ``Y_eq + x`` (internal order)."""
        return self.rhs.tensions(self.reference + np.asarray(x))

    def tension_event(self, j: int):
        """The event function of tether j on x."""
        ev = self.rhs.tension_event(j)
        ref = self.reference

        def dev_event(t, x):
            return ev(t, ref + x)

        return dev_event


# -- the starting state -------------------------------------------------------------------
def _checked_span(system, duration, orbits, method, jacobian, rtol, samples_per_orbit,
                  t_eval):
    """The time span [s], after checking the arguments that do not need the equilibrium."""
    if method not in _METHODS:
        raise ParameterError("method", method, f"one of {', '.join(_METHODS)}")
    if jacobian not in ("analytic", "fd"):
        raise ParameterError("jacobian", jacobian, "'analytic' or 'fd'")
    relative_tolerance("rtol", rtol)
    period = 2.0 * math.pi / system.orbit.mean_motion
    if (duration is None) == (orbits is None):
        raise ParameterError("duration", {"duration": duration, "orbits": orbits},
                             "exactly one of 'duration' [s] or 'orbits'")
    if orbits is not None:
        if not (isinstance(orbits, int | float) and math.isfinite(orbits) and orbits > 0):
            raise ParameterError("orbits", orbits, "a positive number of orbits")
        duration = float(orbits) * period
    if not (isinstance(duration, int | float) and math.isfinite(duration) and duration > 0):
        raise ParameterError("duration", duration, "a positive time span [s]")
    samples_per_orbit = integer_in("samples_per_orbit", samples_per_orbit, 1,
                                   expected="a positive integer")
    count = duration / period * samples_per_orbit + 1
    if t_eval is None and count > MAX_SAMPLES:  # refused before any work, not a MemoryError
        name, value = ("orbits", orbits) if orbits is not None else ("duration", duration)
        raise ParameterError(
            name, value, f"a span of at most {MAX_SAMPLES} output samples (this one at "
            f"samples_per_orbit = {samples_per_orbit} is {count:.4g}): a shorter span, "
            "fewer samples_per_orbit, or explicit t_eval")
    return float(duration)


def _perturbation_from(initial, mode, amplitude, system, lin, rate) -> np.ndarray:
    """The perturbation x0 = (dq, dq') (18,): along ``mode``, plus ``initial`` by name."""
    x0 = np.zeros(18)
    if mode is not None:
        modes = linear_modes(system, lin)
        if not isinstance(mode, int | np.integer) or not 0 <= mode < len(modes):
            raise ParameterError("mode", mode, f"an index 0..{len(modes) - 1} into the "
                                 "linear eigenvalues")
        if not (isinstance(amplitude, int | float | np.floating)
                and not isinstance(amplitude, bool) and math.isfinite(amplitude)
                and amplitude > 0):
            raise ParameterError("amplitude", amplitude, "a positive number [rad or m] with "
                                 "'mode'")
        _check_small(modes[mode], mode, float(amplitude), lin)
        x0 += mode_initial_state(modes[mode], float(amplitude), rate)
    if initial is not None:
        try:
            pairs = dict(initial) if not isinstance(initial, str | bytes) else None
        except (TypeError, ValueError):
            pairs = None
        if pairs is None:
            raise ParameterError("initial", initial, "a mapping of coordinate names to "
                                 "numbers, e.g. {'theta1': 0.01}")
        for name, value in pairs.items():
            if name not in STATE_NAMES:
                raise ParameterError(f"initial[{name!r}]", value,
                                     f"a coordinate name among {', '.join(STATE_NAMES)}")
            val = real_number(f"initial[{name!r}]", value, "a number [rad, m, rad/s or m/s]")
            x0[STATE_NAMES.index(name)] += val
    return x0


def _check_small(m, index: int, amplitude: float, lin) -> None:
    """Refuse an ``amplitude`` along mode ``m`` beyond small motion (:data:`MAX_MODE_ATTITUDE`,
    or the largest end-mass distance at equilibrium for an end-mass mode)."""
    per = " per radian of orbit (a drift)" if m.is_drift else ""
    if m.is_attitude:
        limit, unit = MAX_MODE_ATTITUDE, "rad"
    else:
        limit, unit = float(np.abs(lin.equilibrium.positions).max()), "m"
    if amplitude > limit:
        raise ParameterError("amplitude", amplitude,
                             f"at most {limit:.6g} {unit}{per} along mode {index} "
                             f"({m.label}): a linear mode's shape is a small motion; give a "
                             "large start by 'initial'")


def _initial_state(eq, x0: np.ndarray, nu_dot: float, euler_limit: float) -> np.ndarray:
    """The state Y(0) (18,): the equilibrium plus x0, the orbit rate at t = 0 being nu_dot
    (about a tilted equilibrium, x0 relative to it: :func:`~gyricstab.core.eq54.absolute_state`)."""
    attitude = np.asarray(getattr(eq, "attitude", np.zeros(3)), dtype=float)
    if attitude.any():
        Y = absolute_state(attitude, eq.positions, x0, nu_dot)
        theta2 = Y[10]
    else:
        q0 = np.concatenate([np.zeros(3), eq.p1, eq.p2]) + x0[0:9]
        theta2 = q0[1]
    if abs(theta2) >= euler_limit:
        raise ParameterError("initial['theta2']", theta2,
                             f"|theta2| < {math.degrees(euler_limit):.4g} deg (Euler limit)")
    return Y if attitude.any() else state_from_coordinates(q0, x0[9:18], nu_dot)


def _checked_atol(atol, rtol: float, n: float, L: float):
    """The absolute tolerance: the default per-component scale (module notes) or ``atol``."""
    if atol is None:
        return rtol * np.concatenate([[n] * 3, [n * L] * 6, [1.0] * 3, [L] * 6])
    atol = np.asarray(atol, dtype=float)
    if atol.shape not in ((), (18,)) or not np.all(atol > 0):
        raise ParameterError("atol", atol, "a positive number or 18 positive numbers")
    return atol


def _output_times(t_eval, duration: float, period: float, samples_per_orbit: int):
    if t_eval is None:
        count = max(2, math.ceil(duration / period * samples_per_orbit) + 1)
        return np.linspace(0.0, duration, count)
    try:
        t_eval = np.asarray(t_eval, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("t_eval", t_eval, "an array of times [s]") from None
    if t_eval.size > MAX_SAMPLES:
        raise ParameterError("t_eval", f"{t_eval.size} times",
                             f"at most {MAX_SAMPLES} output samples")
    if t_eval.ndim != 1 or t_eval.size == 0 or not np.all(np.isfinite(t_eval)) \
            or np.any(np.diff(t_eval) <= 0) or t_eval[0] < 0 or t_eval[-1] > duration:
        got = (t_eval.tolist() if t_eval.size <= 6 else
               f"{t_eval.size} times from {t_eval.flat[0]} to {t_eval.flat[-1]} s")
        raise ParameterError("t_eval", got, f"finite, increasing times within [0, {duration}] "
                             "s")
    return t_eval


# -- the integration, segment by segment --------------------------------------------------
@dataclass
class _Tethers:
    """Which tethers are taut (internal order), and the record of their switches."""

    names: tuple
    active: list
    slack_start: dict = field(init=False)
    slack_intervals: dict = field(default_factory=dict)
    transitions: list = field(default_factory=list)

    def __post_init__(self):
        self.slack_start = {self.names[j]: 0.0 for j, a in enumerate(self.active) if not a}

    def switch(self, j: int, t: float) -> None:
        name = self.names[j]
        self.active[j] = not self.active[j]
        if self.active[j]:
            self.slack_intervals.setdefault(name, []).append((self.slack_start.pop(name), t))
            self.transitions.append((t, name, "taut"))
        else:
            self.slack_start[name] = t
            self.transitions.append((t, name, "slack"))

    def close(self) -> None:
        """End the record: a tether still slack has ``None`` as its taut time."""
        for name, t0 in self.slack_start.items():
            self.slack_intervals.setdefault(name, []).append((t0, None))
        self.transitions.sort()


@dataclass
class _Run:
    """What the integration loop produced."""

    t: np.ndarray
    Y: np.ndarray
    tethers: _Tethers
    status: int
    message: str
    wall_time: float


def _events(rhs: FastRHS, euler_limit: float) -> list:
    """Terminal events: each tether's smooth tension (tension-only tethers), then the Euler
    guard ``cos(theta2) - cos(euler_limit)``, always last."""
    events = []
    if rhs.tension_only:
        for j in range(rhs.n_tethers):
            ev = rhs.tension_event(j)
            ev.terminal = True
            events.append(ev)
    cos_limit = math.cos(euler_limit)

    def euler_event(t, y):
        return math.cos(y[10]) - cos_limit

    euler_event.terminal = True
    euler_event.direction = -1.0
    events.append(euler_event)
    return events


def _integrate_segment(rhs, flags: tuple, t0: float, t1: float, y0, t_eval, events,
                       method: str, jacobian: str, options: dict, progress=None,
                       budget: float = math.inf):
    """solve_ivp from t0 to t1 with the tether pattern ``flags`` held; raises
    :class:`_OverBudget` once ``rhs.nfev`` reaches ``budget``."""
    step = (t1 - t0) / 200.0
    mark = [t0 + step]

    def fun(t, y):
        if rhs.nfev >= budget:
            raise _OverBudget(t)
        if progress is not None and t >= mark[0]:
            mark[0] = t + step
            progress(t)
        return rhs.f(t, y, flags)

    kwargs = dict(options)
    if jacobian == "analytic" and (method in _IMPLICIT or method == "LSODA"):
        kwargs["jac"] = lambda t, y: rhs.jac(t, y, flags)
    from scipy.integrate import solve_ivp  # imported here: keeps `import gyricstab` light

    seg_eval = t_eval[(t_eval >= t0) & (t_eval <= t1)]
    return solve_ivp(fun, (t0, t1), y0, method=method, t_eval=seg_eval, events=events,
                     **kwargs)


def _first_event(sol):
    """(t, Y, indices) of the earliest terminal event that ended a segment."""
    fired = [(te[-1], j) for j, te in enumerate(sol.t_events) if te.size]
    t_ev = min(te for te, _ in fired)
    y_ev = next(ye[-1] for (te, j), ye in
                zip(fired, [sol.y_events[j] for _, j in fired], strict=True) if te == t_ev)
    hits = [j for te, j in fired if te == t_ev]
    return t_ev, y_ev, hits


def _switching(rhs: FastRHS, t_ev: float, y_ev, hits: list, active: list, flags: tuple,
               tension_scale: float, period: float) -> list:
    """The tethers that switch at an event.

    The tethers whose event fired switch.  Another tether whose tension is within rounding
    of zero here (a mirror image crossing at the same instant) switches if its tension is
    moving the way its own event looks for: deciding on the bare sign of a rounding error
    lets two such tethers flip each other back and forth at the same instant forever, and
    ignoring them leaves one pushing until its event, which never fires because it starts on
    the far side of zero.
    """
    n_t = rhs.n_tethers
    T_ev = rhs.tensions(y_ev)
    noise = 1e-9 * (max(abs(x) for x in T_ev) + tension_scale)
    near = [j for j in range(n_t) if j not in hits and abs(T_ev[j]) <= noise]
    if near:
        # which way the tensions at zero are going: a central difference along f
        h = 1e-9 * period
        f_ev = rhs.f(t_ev, y_ev, flags)
        T_up = rhs.tensions(y_ev + h * f_ev)
        T_dn = rhs.tensions(y_ev - h * f_ev)
    switch = []
    for j in range(n_t):
        if j in hits:
            switch.append(j)
        elif j in near:  # crossing zero now, in the direction of its own event?
            rate = T_up[j] - T_dn[j]
            if (active[j] and rate < 0.0) or (not active[j] and rate > 0.0):
                switch.append(j)
        elif (T_ev[j] > 0.0) != active[j]:
            switch.append(j)
    return switch


def _integrate(rhs, y0, duration: float, t_eval, method: str, jacobian: str,
               options: dict, euler_limit: float, max_switches: int, tension_scale: float,
               period: float, progress=None, budget: float = math.inf) -> _Run:
    """Integrate segment by segment, switching tethers at their events, until the end of
    the span or a stop (Euler guard, chattering, solver failure)."""
    n_t = rhs.n_tethers
    if rhs.tension_only:
        active = [T > 0.0 for T in rhs.tensions(y0)]
    else:
        active = [True] * n_t
    tethers = _Tethers(rhs.arrays.names, active)
    events = _events(rhs, euler_limit)
    status, message = _REACHED_END, "reached the end of the time span"
    t_out, y_out = [], []
    t_now, y_now = 0.0, y0
    last_recorded = -math.inf
    rhs0 = rhs.nfev
    start = time.perf_counter()
    while True:
        for j in range(n_t if rhs.tension_only else 0):
            # a taut tether goes slack when its tension falls through zero, and back
            events[j].direction = -1.0 if tethers.active[j] else 1.0
        flags = tuple(tethers.active)
        try:
            sol = _integrate_segment(rhs, flags, t_now, duration, y_now, t_eval, events,
                                     method, jacobian, options, progress, budget)
        except _OverBudget as stop:  # the motion is kept up to the last completed segment
            status = _OVER_BUDGET
            message = (f"stopped after {int(budget - rhs0)} right-hand-side evaluations "
                       f"(max_evaluations) at t = {stop.t:.6g} s ({stop.t / period:.4g} "
                       f"orbits), the motion kept up to t = {t_now:.6g} s: is the start far "
                       "beyond small motion?")
            if last_recorded < t_now:  # at least the state the aborted segment started from
                t_out.append(np.array([t_now]))
                y_out.append(np.asarray(y_now, dtype=float)[None])
            break
        sol_t = np.asarray(sol.t, dtype=float).reshape(-1)
        sol_y = np.asarray(sol.y, dtype=float).reshape(18, -1)
        keep = sol_t > last_recorded
        t_out.append(sol_t[keep])
        y_out.append(sol_y[:, keep].T)
        if keep.any():
            last_recorded = float(sol_t[keep][-1])
        if sol.status == -1:
            t_fail = sol_t[-1] if sol_t.size else t_now
            status = _SOLVER_FAILED
            message = (f"the solver failed at t = {t_fail:.6g} s ({t_fail / period:.4g} "
                       f"orbits): {sol.message}")
            break
        if sol.status == 0:
            break
        t_ev, y_ev, hits = _first_event(sol)
        if len(events) - 1 in hits:
            status = _STOP_EVENT
            message = (f"theta2 reached {math.degrees(euler_limit):.4g} deg at t = "
                       f"{t_ev:.6g} s ({t_ev / period:.4g} orbits): the 1-2-3 Euler angles "
                       "are singular at theta2 = +-90 deg (the motion is no longer a small "
                       "libration)")
            break
        for j in _switching(rhs, t_ev, y_ev, hits, tethers.active, flags, tension_scale,
                            period):
            tethers.switch(j, t_ev)
        if len(tethers.transitions) > max_switches:
            status = _TOO_MANY_SWITCHES
            message = (f"more than {max_switches} slack/taut transitions by t = {t_ev:.6g} s "
                       f"({t_ev / period:.4g} orbits): the tethers chatter")
            break
        t_now, y_now = t_ev, y_ev
        if t_now >= duration:
            break
    wall = time.perf_counter() - start
    if progress is not None:
        progress(float(t_out[-1][-1]) if t_out and t_out[-1].size else t_now)
    tethers.close()
    t_all = np.concatenate(t_out) if t_out else np.zeros(0)
    Y_all = np.concatenate(y_out) if y_out else np.zeros((0, 18))
    return _Run(t_all, Y_all, tethers, status, message, wall)


# -- the result ---------------------------------------------------------------------------
def _make_result(system, rhs: FastRHS, eq, x0, run: _Run, method: str) -> SimulationResult:
    t, Y = run.t, run.Y
    a = rhs.arrays
    if float(a.eccentricity) == 0.0:
        nu_dot = np.full(t.shape, float(a.rate))
        jac_int = (energy.jacobi_integral(a, Y, rhs.tension_only) if len(t)
                   else np.zeros(0))
    else:
        nu_dot = np.array([rhs.eom.orbit_state(ti)[1] for ti in t])
        jac_int = np.full(t.shape, np.nan)
    q, qdot = (coordinates_from_states(Y, nu_dot) if len(t)
               else (np.zeros((0, 9)), np.zeros((0, 9))))
    _, ten = tether_forces(a, Y[:, 12:18].reshape(-1, 2, 3), Y[:, 3:9].reshape(-1, 2, 3),
                           rhs.tension_only)
    order = list(a.order)
    tens = np.empty_like(ten)
    tens[:, order] = ten
    names = tuple(tt.name for tt in system.tethers)
    # slack intervals in the system's tether order
    found = run.tethers.slack_intervals
    internal = [a.names[order.index(i)] for i in range(len(names))]
    slack = {name: found[name] for name in internal if name in found}
    return SimulationResult(
        system=system, t=t, Y=Y, q=q, qdot=qdot, tensions=tens, tether_names=names,
        slack_intervals=slack, transitions=run.tethers.transitions, jacobi=jac_int,
        equilibrium=eq, initial_perturbation=x0, nfev=rhs.nfev, njev=rhs.njev,
        wall_time=run.wall_time, method=method, success=run.status == _REACHED_END,
        status=run.status, message=run.message,
    )
