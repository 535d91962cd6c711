"""Floquet stability of the periodic motion on an eccentric orbit: :func:`floquet`.

The periodic motion ``Y*(t)`` of :func:`~gyricstab.analysis.periodic.periodic_motion` has
period ``T`` (one orbit).  A small departure ``dY`` from it obeys the variational equations
``dY' = J(t) dY`` with ``J(t) = df/dY`` along ``Y*`` (``T``-periodic), so after one orbit
``dY(T) = M dY(0)``: ``M`` is the *monodromy* matrix (18 x 18) and its eigenvalues, the Floquet
*multipliers* ``mu``, say what one orbit does to each mode.  ``|mu| < 1`` for every multiplier:
the motion is asymptotically stable; ``|mu| > 1`` for one: unstable, the departure growing by
``|mu|`` an orbit; multipliers on the unit circle: stable to first order (``drift`` where the
unit multiplier +1 is defective, a secular drift).  The Floquet exponents ``rho = log(mu) / T``
are the eigenvalues' counterpart (rad/s); their real part is the growth rate, their imaginary
part is defined up to multiples of the orbit rate and is fixed here by continuation from the
circular orbit, where ``mu = exp(lambda T)`` with ``lambda`` the eigenvalues of Eq. 54.

How the monodromy is computed
    ``J`` is the analytic Jacobian of :class:`~gyricstab.core.fastrhs.FastRHS`, sampled at
    ``K`` equispaced times along the periodic motion and represented by its trigonometric
    interpolant (geometric convergence: ``K`` is doubled until the top third of the Fourier
    coefficients is below 1e-13 of the largest).  ``Phi' = J Phi`` is integrated by a
    sixth-order Magnus method (:func:`~gyricstab.core.variational.magnus_monodromy`): each
    step the exponential of a matrix, so a fast tether mode turning through 1e4 rad an orbit
    is propagated with neither an explicit method's step limit nor an implicit method's
    numerical damping.  The steps are doubled until two successive results agree: the
    difference, divided by 63 (sixth order), is each multiplier's *accuracy*.  ``method=
    "DOP853"`` integrates the combined system ``(Y, Phi)`` with the analytic Jacobian at every
    stage instead (no interpolation, no Magnus: the independent reference, several times
    slower); ``method="Radau"`` integrates ``Phi' = J Phi`` implicitly, to show what the checks
    catch.
Checks
    *Liouville*: ``det M = exp(int_0^T tr J dt)`` (the trace integrated by the trapezoidal rule
    on the samples, spectrally accurate), compared in ``log``.  *Reciprocal pairs*: an
    undamped system is Hamiltonian, its monodromy symplectic up to a change of coordinates,
    so its multipliers come in pairs ``mu, 1/mu``: ``log|mu|`` sorted must sum to zero in
    pairs.  A check that fails (beyond 1e-8) *widens the band* of moduli counted as the unit
    circle to its error: an integrator that damps an undamped mode moves the determinant by
    at least that damping, so no multiplier it pushed inside the circle can then pass for
    asymptotically stable; the verdict says so.

Examples
--------
>>> import gyricstab as gs
>>> report = floquet(gs.plate_antenna(length=120.0, width=80.0), eccentricity=0.05)
>>> report.verdict, report.checks_passed
('asymptotically_stable', True)
>>> [m.label for m in report.modes if m.is_attitude and m.frequency > 0]
['yaw', 'pitch', 'roll']
>>> bool(report.max_multiplier_modulus < 1)
True
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..core.kinematics import state_from_coordinates
from ..core.variational import TrigInterpolant, balancing, magnus_monodromy, variational_fun
from ..errors import (
    ConvergenceError,
    EquilibriumError,
    GyricstabError,
    ParameterError,
    SlackTetherError,
)
from ..model.system import require_system
from ..model.values import integer_in, positive_number, real_number, relative_tolerance
from ..theory.modes import Mode
from ..theory.spectral import eigenvalue_resolution, sort_order
from .linearize import linearize
from .linmodes import linear_modes
from .periodic import PeriodicMotion, circular_counterpart, jacobian_samples, periodic_motion

__all__ = ["CHECK_TOL", "JACOBIAN_RTOL", "MAX_JACOBIAN_SAMPLES", "MAX_MAGNUS_STEPS",
           "FloquetReport", "floquet", "floquet_point"]

#: A check passes when its error (in log units: relative error of a determinant or modulus)
#: is at most this.
CHECK_TOL = 1e-8

#: The relative accuracy assumed of each entry of the analytic Jacobian (FastRHS.jac is held
#: to a complex-step differentiation of the equations of motion to 4e-13).
JACOBIAN_RTOL = 4e-13

#: The most Jacobian samples per orbit (``samples``): ten times the 1024 the automatic
#: doubling stops at, as many as a sweep's ``[boundary]`` table scans (about 10 s).
MAX_JACOBIAN_SAMPLES = 10_000

#: The most Magnus steps per orbit (``steps``; the halving run takes twice as many): four
#: times the 8192 the automatic doubling stops at (about 30 s).
MAX_MAGNUS_STEPS = 32_768

_METHODS = ("magnus", "DOP853", "Radau")
_UNIT_CLUSTER = 1e-5     # multipliers this close to +1 are examined as one cluster
_FLOOR = 1e-12           # the narrowest band around the unit circle
_RESOLVED = 1e-8         # multipliers below this fraction of the largest: below rounding
_EPS = np.finfo(float).eps


@dataclass(frozen=True)
class FloquetReport:
    """The Floquet analysis of a periodic motion: :func:`floquet`.

    Attributes
    ----------
    system : TetheredSystem
    motion : PeriodicMotion
    eccentricity, period : float
        ``T`` [s].
    orbit_rate : float
        w_c [rad/s].
    verdict : str
        ``"asymptotically_stable"``, ``"stable"``, ``"unstable"`` or ``"drift"``.
    reason : str
    monodromy : ndarray (18, 18)
        ``M`` on the state ``Y`` (:mod:`gyricstab.core.dynamics`), from t = 0 (periapsis).
    multipliers : ndarray (18,) complex
        Eigenvalues of ``M``, in the order of the exponents (:func:`~gyricstab.theory.
        spectral.sort_order`); a defective unit cluster is reported at its mean.
    exponents : ndarray (18,) complex
        Floquet exponents ``log(mu) / T`` [rad/s], imaginary parts by continuation.
    exponents_per_orbit : ndarray (18,) complex
        ``log(mu)`` (``exponents * T``): growth per orbit and phase per orbit [rad].
    labels : tuple of str
        The circular mode each multiplier continues (``"roll"``, ``"pitch"``, ``"yaw"``,
        ``"p1_z"``, ...).
    modes : list of Mode
        One per multiplier: ``eigenvalue`` the exponent, ``vector`` the eigenvector of ``M``
        (on Y), ``resolution`` the modulus band [rad/s], ``growth_source`` ``"monodromy"``.
    accuracy : ndarray (18,)
        How well each ``|mu|`` is known: the largest of the step-halving estimate, the
        rounding resolution of the eigenvalue, what the Jacobian's own accuracy allows
        (:data:`JACOBIAN_RTOL` through the exponent's componentwise condition number), a
        failed check's error and, for an undamped system, the reciprocal-pairs error
        (its multipliers leave the circle only in pairs ``mu, 1/mu``: a departure below
        the pairs' mismatch is not resolved), at least 1e-12.  A multiplier with
        ``| |mu| - 1 | <=`` its accuracy counts as on the unit circle.
    max_multiplier_modulus : float
    checks : dict
        Name -> ``{"error": float, "tolerance": float, "passed": bool, "note": str}``:
        ``"liouville"``, ``"reciprocal_pairs"`` (undamped systems only), ``"step_halving"``,
        ``"interpolation"``.
    checks_passed : bool
    method : str
    samples, steps : int
        Jacobian samples and integration steps per orbit (steps: accepted steps for the
        solve_ivp methods).
    label_overlap : float
        The weakest eigenvector overlap ``|v_prev^H v|`` (unit vectors, scaled states) met
        while following the modes from the circular orbit along the branch: near 1 the
        labels are unambiguous; well below (say 0.5) two modes have mixed on the way.
    timings : dict
        ``"periodic_motion_s"``, ``"monodromy_s"`` (the Jacobian samples, the integration
        and the step-halving run), ``"total_s"`` (process time).

    Examples
    --------
    >>> import gyricstab as gs
    >>> r = gs.floquet(gs.plate_antenna(length=120.0, width=80.0), eccentricity=0.05)
    >>> r.monodromy.shape, len(r.multipliers), r.checks["liouville"]["passed"]
    ((18, 18), 18, True)
    >>> df = r.to_pandas()
    >>> df.columns[:4].tolist()
    ['label', 'multiplier_re', 'multiplier_im', 'modulus']
    """

    system: object
    motion: PeriodicMotion = field(repr=False)
    eccentricity: float
    period: float
    orbit_rate: float
    verdict: str
    reason: str
    monodromy: np.ndarray = field(repr=False)
    multipliers: np.ndarray
    exponents: np.ndarray
    exponents_per_orbit: np.ndarray
    labels: tuple
    modes: list = field(repr=False)
    accuracy: np.ndarray = field(repr=False)
    max_multiplier_modulus: float
    checks: dict
    checks_passed: bool
    method: str
    samples: int
    steps: int
    label_overlap: float
    timings: dict

    def to_pandas(self):
        """One row per multiplier (pandas imported here).

        Columns ``label``, ``multiplier_re``, ``multiplier_im``, ``modulus``,
        ``exponent_re_rad_s``, ``exponent_im_rad_s``, ``growth_per_orbit`` (``log|mu|``),
        ``phase_per_orbit_rad``, ``frequency_wc`` and ``accuracy``.
        """
        import pandas as pd

        mu, rho, rt = self.multipliers, self.exponents, self.exponents_per_orbit
        return pd.DataFrame({
            "label": list(self.labels),
            "multiplier_re": mu.real, "multiplier_im": mu.imag, "modulus": np.abs(mu),
            "exponent_re_rad_s": rho.real, "exponent_im_rad_s": rho.imag,
            "growth_per_orbit": rt.real, "phase_per_orbit_rad": rt.imag,
            "frequency_wc": rho.imag / self.orbit_rate, "accuracy": self.accuracy,
        })

    def plot(self, ax=None):
        """The multipliers in the complex plane against the unit circle; returns the Axes.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import gyricstab as gs
        >>> r = gs.floquet(gs.plate_antenna(length=120.0, width=80.0), eccentricity=0.05)
        >>> ax = r.plot()
        >>> ax.get_xlabel(), ax.get_aspect()
        ('Re mu', 1.0)
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(5.5, 5.5), layout="constrained")
        th = np.linspace(0.0, 2.0 * np.pi, 361)
        ax.plot(np.cos(th), np.sin(th), color="0.6", lw=1.0, zorder=1)
        colors: dict[str, str] = {}
        for mu, label in zip(self.multipliers, self.labels, strict=True):
            base = label.replace(" drift", "")
            kind = base if base in ("roll", "pitch", "yaw") else "tether"
            new = kind not in colors
            color = colors.setdefault(kind, f"C{len(colors) % 10}")
            ax.plot(mu.real, mu.imag, "o", ms=6, color=color, label=kind if new else None,
                    zorder=2)
        lim = max(1.15, 1.05 * self.max_multiplier_modulus)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("Re mu")
        ax.set_ylabel("Im mu")
        ax.set_title(f"Floquet multipliers, e = {self.eccentricity:g}: {self.verdict}\n"
                     f"max |mu| = {self.max_multiplier_modulus:.8f}", fontsize="medium")
        ax.legend(fontsize=9, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.grid(True, alpha=0.3)
        return ax

    def to_dict(self) -> dict:
        """JSON-safe summary (no arrays but the multipliers and exponents)."""
        from ..theory.modes import to_jsonable

        return to_jsonable({
            "system": getattr(self.system, "name", ""), "eccentricity": self.eccentricity,
            "period_s": self.period, "orbit_rate_rad_s": self.orbit_rate,
            "verdict": self.verdict, "reason": self.reason,
            "max_multiplier_modulus": self.max_multiplier_modulus,
            "multipliers": self.multipliers, "exponents_rad_s": self.exponents,
            "exponents_per_orbit": self.exponents_per_orbit, "labels": list(self.labels),
            "accuracy": self.accuracy, "checks": self.checks,
            "checks_passed": self.checks_passed, "method": self.method,
            "samples": self.samples, "steps": self.steps, "timings": self.timings,
            "label_overlap": self.label_overlap,
            "branch": list(self.motion.branch), "pinned": list(self.motion.pinned),
        })

    def __str__(self) -> str:
        name = getattr(self.system, "name", "") or "system"
        wc = self.orbit_rate
        lines = [
            f"Floquet analysis of {name}: e = {self.eccentricity:g}, period "
            f"{self.period:.6g} s (one orbit, t = 0 at periapsis)",
            f"verdict: {self.verdict}",
            f"reason: {self.reason}",
            f"max |multiplier| = {self.max_multiplier_modulus:.12g}",
            f"monodromy: {self.method}, {self.samples} Jacobian samples, {self.steps} steps; "
            f"branch e = {', '.join(f'{e:g}' for e in self.motion.branch)}"
            + (f"; pinned {', '.join(self.motion.pinned)}" if self.motion.pinned else ""),
            f"labels followed from the circular modes (weakest eigenvector overlap "
            f"{self.label_overlap:.3f})",
            "checks:",
        ]
        for key, c in self.checks.items():
            lines.append(f"  {key:<17s} error {c['error']:.2e} (tol {c['tolerance']:.0e}) "
                         f"{'passed' if c['passed'] else 'FAILED'}"
                         + (f"  {c['note']}" if c["note"] else ""))
        lines.append(f"{'#':>3} {'|mu|':>16} {'arg mu [deg]':>13} {'Re rho [rad/s]':>15} "
                     f"{'Im rho/w_c':>11} {'accuracy':>9}  label")
        for k, (mu, rho, lab) in enumerate(zip(self.multipliers, self.exponents, self.labels,
                                               strict=True)):
            lines.append(f"{k:>3} {abs(mu):>16.12f} {math.degrees(np.angle(mu)):>13.3f} "
                         f"{rho.real:>15.6e} {rho.imag / wc:>11.5f} {self.accuracy[k]:>9.1e}"
                         f"  {lab}")
        return "\n".join(lines)


# --------------------------------------------------------------------------------------
# floquet()
# --------------------------------------------------------------------------------------
def floquet(system, eccentricity: float | None = None, *, motion: PeriodicMotion | None = None,
            method: str = "magnus", samples: int | None = None, steps: int | None = None,
            accuracy: float = 1e-10, rtol: float = 1e-12, **periodic_options) -> FloquetReport:
    """Floquet multipliers, exponents, modes and verdict of the periodic motion of ``system``.

    Parameters
    ----------
    system : TetheredSystem
    eccentricity : float, optional
        The orbit's eccentricity, a number ``0 <= e < 1`` (default: the system's own).
    motion : PeriodicMotion, optional
        The periodic motion, if already found (else :func:`periodic_motion` finds it).
    method : {"magnus", "DOP853", "Radau"}
        How ``Phi' = J Phi`` is integrated (module notes).
    samples : int, optional
        Jacobian samples per orbit, 4 to :data:`MAX_JACOBIAN_SAMPLES` (default: doubled
        from 32 until the interpolant has converged, at most 1024).
    steps : int, optional
        Magnus steps per orbit, 1 to :data:`MAX_MAGNUS_STEPS` (default: doubled from 64
        until the step-halving estimate is below ``accuracy``, at most 8192).
    accuracy : float
        Target of the step-halving estimate of ``|mu|`` (magnus): a positive number.
    rtol : float
        Relative tolerance of the solve_ivp methods, in ``[4 eps, 1)``.
    **periodic_options
        Passed to :func:`periodic_motion` (``tol``, ``start``, ...).

    Returns
    -------
    FloquetReport

    Raises
    ------
    ParameterError
        A bad argument (checked before any work), or from :func:`periodic_motion`.
    ConvergenceError, SlackTetherError
        From :func:`periodic_motion`.

    Examples
    --------
    >>> import gyricstab as gs
    >>> r = floquet(gs.plate_antenna(length=120.0, width=80.0), eccentricity=0.02)
    >>> r.verdict, r.labels[:2]
    ('asymptotically_stable', ('yaw', 'yaw'))
    >>> round(float(abs(r.multipliers[0])), 6)      # the yaw mode's decay per orbit
    0.999964
    """
    system = require_system(system)
    if method not in _METHODS:
        raise ParameterError("method", method, f"one of {', '.join(_METHODS)}")
    if eccentricity is not None:
        real_number("eccentricity", eccentricity, "a number 0 <= e < 1")
    if motion is not None and not isinstance(motion, PeriodicMotion):
        raise ParameterError("motion", motion, "a PeriodicMotion (from gs.periodic_motion) "
                             "or None")
    _check_count("samples", samples, 4, MAX_JACOBIAN_SAMPLES)
    _check_count("steps", steps, 1, MAX_MAGNUS_STEPS)
    positive_number("accuracy", accuracy, "-")
    relative_tolerance("rtol", rtol)
    start = time.process_time()
    if motion is None:
        motion = periodic_motion(system, eccentricity, **periodic_options)
    elif eccentricity is not None and float(eccentricity) != motion.eccentricity:
        raise ParameterError("eccentricity", eccentricity,
                             f"the motion's own ({motion.eccentricity:g}) or None")
    t_motion = time.process_time() - start
    system = motion.system
    T = motion.period
    s = motion.scale
    rhs = motion.rhs
    active = (True,) * rhs.n_tethers
    t1 = time.process_time()
    interp, K, tail, d = _interpolant(motion, samples)
    if method == "magnus":
        MB, steps_used, halving = _magnus(interp, T, steps, accuracy,
                                          2 * motion.newton_steps)
    else:
        MB, steps_used = _solve_ivp_monodromy(motion, interp, d, method, rtol, active)
        halving = None
    t_mono = time.process_time() - t1
    integrated_trace = float(T * np.trace(interp.mean()))

    # everything spectral on the balanced monodromy MB = D^-1 M D (D = diag(d))
    w, XB, res_round = eigenvalue_resolution(MB)
    acc_step = np.zeros(18) if halving is None else _match_error(w, halving)
    checks = _checks(MB, w, integrated_trace, system, halving, acc_step, tail, K)
    band_checks = max([c["error"] for k, c in checks.items()
                       if k in ("liouville", "reciprocal_pairs") and not c["passed"]],
                      default=0.0)
    # undamped: a multiplier leaves the circle only with its reciprocal, so a departure
    # below the pairs' mismatch is not resolved (it was a spurious 1e-11 "instability")
    pairs = checks.get("reciprocal_pairs")
    if pairs is not None and math.isfinite(pairs["error"]):
        band_checks = max(band_checks, pairs["error"])
    acc_jac = _jacobian_accuracy(interp.mean(), w, XB, T)
    # and the motion's own: the Jacobian is taken along a motion that repeats only to its
    # scaled residual (at the noise floor of a stiff-tether flow, 1e-9), which moves the
    # multipliers by about as much
    accuracy_k = np.maximum.reduce([np.full(18, _FLOOR), res_round, acc_step, acc_jac,
                                    np.full(18, band_checks), np.full(18, motion.residual)])
    w, cluster, defective = _unit_cluster(MB, w)
    to_s = d / s  # balanced -> scaled coordinates (those of the Newton monodromies)
    Ms = MB * (to_s[:, None] / to_s[None, :])
    labels, rho, label_overlap = _continue_labels(motion, system, Ms, w, to_s[:, None] * XB, T)
    verdict, reason = _verdict(w, accuracy_k, cluster, defective, checks, labels, T)
    order = sort_order(rho)
    w, rho, XB = w[order], rho[order], XB[:, order]
    labels = tuple(labels[k] for k in order)
    accuracy_k = accuracy_k[order]
    cluster = cluster[order]
    n = system.orbit.mean_motion
    modes = []
    for k in range(18):
        xs = to_s * XB[:, k]  # scaled: attitude share comparable across units
        att = float(np.sum(np.abs(xs[0:3]) ** 2 + np.abs(xs[9:12]) ** 2)
                    / np.sum(np.abs(xs) ** 2))
        v = d * XB[:, k]
        modes.append(Mode.from_eigenvalue(
            rho[k], labels[k], orbit_rate=n, index=k, vector=v / np.linalg.norm(v),
            attitude_fraction=att,
            resolution=float(accuracy_k[k] / max(abs(w[k]), 1e-300) / T),
            growth_source="monodromy", on_axis=bool(abs(abs(w[k]) - 1.0) <= accuracy_k[k]),
            defective=bool(defective and cluster[k])))
    M = MB * (d[:, None] / d[None, :])
    total = time.process_time() - start
    return FloquetReport(
        system=system, motion=motion, eccentricity=motion.eccentricity, period=T,
        orbit_rate=n, verdict=verdict, reason=reason, monodromy=M, multipliers=w,
        exponents=rho, exponents_per_orbit=rho * T, labels=labels, modes=modes,
        accuracy=accuracy_k, max_multiplier_modulus=float(np.abs(w).max()), checks=checks,
        checks_passed=all(c["passed"] for c in checks.values()), method=method, samples=K,
        steps=int(steps_used), label_overlap=float(label_overlap),
        timings={"periodic_motion_s": t_motion, "monodromy_s": t_mono, "total_s": total},
    )


def _check_count(name: str, value, lo: int, hi: int) -> None:
    """None, or an integer from ``lo`` to ``hi`` (not a boolean)."""
    if value is None:
        return
    integer_in(name, value, lo, hi, f"an integer from {lo} to {hi}, or None")


def _interpolant(motion: PeriodicMotion, samples):
    """The balanced Jacobian's trigonometric interpolant, K doubled until converged, and
    the balancing: ``J_B = D^-1 S^-1 J S D`` with ``S`` the state scale, ``D`` balancing
    ``S^-1 J(0) S`` (:func:`~gyricstab.core.variational.balancing`)."""
    s = motion.scale
    K = 32 if samples is None else int(samples)
    if K < 4:
        raise ParameterError("samples", samples, "an integer >= 4")
    previous = math.inf
    J = None
    while True:
        if J is None or len(J) * 2 != K:
            J = jacobian_samples(motion.rhs, motion.state_at, motion.period, K)
        else:  # doubled: the old samples are the even ones, only the odd ones are new
            odd = jacobian_samples(motion.rhs, motion.state_at, motion.period, K // 2,
                                   t0=motion.period / K)
            J = np.stack([J, odd], axis=1).reshape(K, 18, 18)
        Js = J * (s[None, None, :] / s[None, :, None])
        d = balancing(Js[0]) * s
        interp = TrigInterpolant(J * (d[None, None, :] / d[None, :, None]), motion.period)
        tail = interp.tail()
        # converged, or down to the noise of the sampled motion (the tail stops falling)
        if samples is not None or tail < 1e-13 or tail > 0.3 * previous or K >= 1024:
            return interp, K, tail, d
        previous = tail
        K *= 2


def _magnus(interp, T, steps, accuracy, first):
    """Magnus-6 monodromy, steps doubled from ``first`` until two results agree to 63
    ``accuracy`` (on the resolved multipliers)."""
    N = first if steps is None else int(steps)
    if N < 1:
        raise ParameterError("steps", steps, "a positive integer")
    M1 = magnus_monodromy(interp, T, N, order=6).matrix
    while True:
        M2 = magnus_monodromy(interp, T, 2 * N, order=6).matrix
        w1 = np.linalg.eigvals(M1)
        w2 = np.linalg.eigvals(M2)
        err = _pair_distance(w2, w1) / 63.0
        if steps is not None or err.max() < accuracy or 2 * N >= 8192:
            return M2, 2 * N, (w1, w2)
        N *= 2
        M1 = M2


def _pair_distance(w_ref, w_other):
    """For each of w_ref, the distance to the nearest of w_other (an assignment)."""
    from scipy.optimize import linear_sum_assignment

    D = np.abs(w_ref[:, None] - w_other[None, :])
    r, c = linear_sum_assignment(D)
    out = np.empty(len(w_ref))
    out[r] = D[r, c]
    return out


def _match_error(w, halving):
    """Per multiplier, the step-halving estimate ``|mu_2N - mu_N| / 63``."""
    w1, w2 = halving
    err = _pair_distance(w2, w1) / 63.0
    # w is the eigen-decomposition of the same M2: same values, maybe another order
    return err[_pair_index(w, w2)]


def _pair_index(w, w_ref):
    from scipy.optimize import linear_sum_assignment

    D = np.abs(w[:, None] - w_ref[None, :])
    r, c = linear_sum_assignment(D)
    idx = np.empty(len(w), dtype=int)
    idx[r] = c
    return idx


def _jacobian_accuracy(J_mean, w, XB, T) -> np.ndarray:
    """What the Jacobian's own accuracy allows of each |mu|: ``|mu| T JACOBIAN_RTOL cc``.

    ``cc`` is the componentwise condition number ``|y|^T |J| |x| / |y^H x|`` of the
    eigenvalue of the period-mean Jacobian (balanced) whose eigenvector the multiplier's is
    closest to: the first-order change of that exponent when every entry of ``J`` moves by
    ``JACOBIAN_RTOL`` of itself.  A perturbation that breaks the Hamiltonian structure moves
    even a simple multiplier of an undamped mode off the unit circle by that much."""
    from scipy.optimize import linear_sum_assignment

    _, V = np.linalg.eig(J_mean)
    try:
        Yl = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        return np.zeros(len(w))
    with np.errstate(all="ignore"):
        cc = np.einsum("ki,ij,jk->k", np.abs(Yl), np.abs(J_mean), np.abs(V)) \
            / np.abs(np.einsum("ki,ik->k", Yl, V))
    cc = np.where(np.isfinite(cc), cc, 1.0 / math.sqrt(_EPS))
    O = np.abs(_normalized(XB).conj().T @ _normalized(V))
    r, c = linear_sum_assignment(-O)
    out = np.empty(len(w))
    out[r] = np.abs(w[r]) * T * JACOBIAN_RTOL * cc[c]
    return out


def _solve_ivp_monodromy(motion, interp, d, method, rtol, active):
    """The balanced monodromy by solve_ivp: DOP853 on the combined system with the exact
    Jacobian at every stage, or Radau on ``Phi' = J Phi`` with the interpolated one."""
    from scipy.integrate import solve_ivp

    T = motion.period
    rhs = motion.rhs
    if method == "DOP853":
        def f(t, y):
            return rhs.f(t, y * d, active) / d

        def jac(t, y):
            return rhs.jac(t, y * d, active) * (d[None, :] / d[:, None])

        z0 = np.concatenate([motion.initial_state / d, np.eye(18).ravel()])
        atol = np.concatenate([rtol * motion.scale / d, np.full(324, rtol)])
        sol = solve_ivp(variational_fun(f, jac), (0.0, T), z0, method="DOP853", rtol=rtol,
                        atol=atol)
        return sol.y[18:, -1].reshape(18, 18), len(sol.t) - 1

    def fun(t, z):
        return (interp(t)[0] @ z.reshape(18, 18)).ravel()

    def jac_lin(t, z):
        from scipy.sparse import identity, kron

        return kron(interp(t)[0], identity(18), format="csc")

    sol = solve_ivp(fun, (0.0, T), np.eye(18).ravel(), method="Radau", rtol=rtol, atol=rtol,
                    jac=jac_lin)
    return sol.y[:, -1].reshape(18, 18), len(sol.t) - 1


# --------------------------------------------------------------------------------------
# checks, the unit cluster, labels, the verdict
# --------------------------------------------------------------------------------------
def _undamped(system) -> bool:
    return all(t.damping == 0.0 for t in system.tethers)


def _check(error, tol, note=""):
    return {"error": float(error), "tolerance": float(tol), "passed": bool(error <= tol),
            "note": note}


def _checks(Ms, w, integrated_trace, system, halving, acc_step, tail, K) -> dict:
    """The checks (module notes).  Liouville needs every multiplier above rounding: a mode
    damped by more than ~1e-10 an orbit leaves ``det M`` below what the product of the
    exponentials can hold (then the check does not apply, and says so)."""
    absw = np.abs(w)
    checks = {}
    if absw.min() > 1e-10 * absw.max():
        sign, logdet = np.linalg.slogdet(Ms)
        lv = abs(logdet - integrated_trace) if sign > 0 else math.inf
        checks["liouville"] = _check(
            lv, CHECK_TOL, f"log det M = {logdet:.12g}, int tr J dt = {integrated_trace:.12g}")
    else:
        checks["liouville"] = {
            "error": math.nan, "tolerance": CHECK_TOL, "passed": True,
            "note": f"not applicable: int tr J dt = {integrated_trace:.6g}, the smallest "
                    f"multiplier {absw.min():.1e} is below rounding (the strongly damped "
                    "modes are inside the circle whatever their exact value)"}
    if _undamped(system):
        logs = np.sort(np.log(absw))
        err = float(np.max(np.abs(logs + logs[::-1])))
        checks["reciprocal_pairs"] = _check(err, CHECK_TOL,
                                            "max |log|mu_k| + log|mu_(19-k)||")
    if halving is not None:
        checks["step_halving"] = _check(float(acc_step.max()), CHECK_TOL,
                                        "max |mu_2N - mu_N| / 63")
    checks["interpolation"] = _check(tail, 1e-10, f"{K} samples; Fourier tail / largest")
    return checks


def _unit_cluster(Ms, w):
    """The multipliers within 1e-5 of +1: (w with a defective cluster set to its mean,
    cluster mask, defective).

    Defective means a Jordan block as far as the arithmetic can tell: the cluster's spread
    is below what rounding does to a Jordan block's eigenvalues (``10 sqrt(eps ||M||)``),
    and ``M - 1`` has fewer (numerically) null vectors than the cluster has members.  Two
    multipliers split by more than that are distinct, hence not defective, however close
    to 1 they are."""
    cluster = np.abs(w - 1.0) < _UNIT_CLUSTER
    m = int(cluster.sum())
    if m < 2:
        return w, cluster, False
    members = w[cluster]
    spread = float(np.abs(members[:, None] - members[None, :]).max())
    if spread > 10.0 * math.sqrt(_EPS * np.linalg.norm(Ms)):
        return w, cluster, False
    sv = np.linalg.svd(Ms - np.eye(18), compute_uv=False)
    geometric = int(np.sum(sv < 1e-9 * max(1.0, sv[0])))
    defective = geometric < m
    if defective:
        w = w.copy()
        w[cluster] = np.mean(w[cluster])
    return w, cluster, defective


def _circular_vectors(motion: PeriodicMotion, system):
    """Labels, eigenvalues and scaled Y-eigenvectors of the circular orbit's linear modes."""
    circular = circular_counterpart(system)
    lin = linearize(circular)
    modes = linear_modes(circular, lin)
    n = circular.orbit.mean_motion
    eq = lin.equilibrium
    q0 = np.concatenate([np.asarray(getattr(eq, "attitude", np.zeros(3)), dtype=float),
                         eq.p1, eq.p2])   # a tilted equilibrium keeps its attitude
    h = 1e-30
    Tx = np.empty((18, 18))
    for k in range(18):  # d Y / d x by complex step (state_from_coordinates is analytic)
        dx = np.zeros(18, dtype=complex)
        dx[k] = 1j * h
        Tx[:, k] = state_from_coordinates(q0 + dx[:9], dx[9:], n).imag / h
    s = motion.scale
    V = (Tx @ np.array([m.vector for m in modes]).T) / s[:, None]
    return [m.label for m in modes], np.array([m.eigenvalue for m in modes]), V


def _normalized(V):
    return V / np.linalg.norm(V, axis=0, keepdims=True)


def _assign(V_prev, V_new, resolved_prev, resolved_new):
    """Column j of V_new that continues column i of V_prev (max total |overlap|), a
    resolved multiplier (above 1e-8 of the largest) only ever continuing a resolved one:
    the eigenvectors of multipliers below rounding are noise, and could otherwise win an
    attitude mode's label."""
    from scipy.optimize import linear_sum_assignment

    O = np.abs(_normalized(V_prev).conj().T @ _normalized(V_new))
    mismatch = resolved_prev[:, None] != resolved_new[None, :]
    r, c = linear_sum_assignment(-O + 10.0 * mismatch)
    idx = np.empty(V_prev.shape[1], dtype=int)
    idx[r] = c
    overlap = np.empty(V_prev.shape[1])
    overlap[r] = O[r, c]
    return idx, overlap


def _continue_labels(motion, system, Ms, w, X, T):
    """Labels and exponents of the multipliers w (eigenvectors X, scaled) by continuation
    from the circular modes through the branch's monodromies."""
    labels, lam, V = _circular_vectors(motion, system)
    # the exponents' imaginary parts, carried along
    im = lam.imag.copy()
    weakest = 1.0
    # a drift's Jordan pair has one eigenvector between two, and a multiplier below rounding
    # (a strongly damped mode) has no eigenvector to speak of: their overlaps say nothing
    resolved = lam.real * T > math.log(_RESOLVED) + float(np.max(lam.real)) * T
    counted = (np.abs(lam) > 1e-7 * system.orbit.mean_motion) & resolved
    for Mb in (*motion.newton_monodromies, Ms):
        if Mb is Ms:
            wb, Vb = w, X
        else:
            wb, Vb = np.linalg.eig(Mb)
        resolved_b = np.abs(wb) > _RESOLVED * np.abs(wb).max()
        idx, overlap = _assign(V, Vb, resolved, resolved_b)
        resolved = resolved_b[idx]
        weakest = min(weakest, float(overlap[counted].min(initial=1.0)))
        wb, Vb = wb[idx], Vb[:, idx]
        arg = np.angle(wb)
        m = np.round((im * T - arg) / (2.0 * np.pi))
        im = (arg + 2.0 * np.pi * m) / T
        V = Vb
        if Mb is Ms:
            order = idx
    # back to the order of w
    labels_w = [""] * 18
    im_w = np.empty(18)
    for i, j in enumerate(order):
        labels_w[j] = labels[i]
        im_w[j] = im[i]
    with np.errstate(divide="ignore"):
        rho = np.log(np.abs(w)) / T + 1j * im_w
    return labels_w, rho, weakest


def _verdict(w, acc, cluster, defective, checks, labels, T):
    absw = np.abs(w)
    with np.errstate(divide="ignore"):
        logm = np.log(absw)
    outside = (absw > 1.0 + acc) & ~(cluster & defective)
    inside = absw < 1.0 - acc
    failed = [k for k in ("liouville", "reciprocal_pairs")
              if k in checks and not checks[k]["passed"]]
    why_failed = ""
    if failed:
        why_failed = (" The " + " and ".join(f"{k.replace('_', ' ')} check" for k in failed)
                      + " failed (error " + ", ".join(f"{checks[k]['error']:.2e}" for k in failed)
                      + "), so moduli within that of 1 are counted as the unit circle.")
    if outside.any():
        k = int(np.argmax(np.where(outside, logm, -np.inf)))
        return "unstable", (
            f"the {labels[k]} multiplier has |mu| = {abs(w[k]):.10g} > 1 (beyond its accuracy "
            f"{acc[k]:.1e}): a departure grows by that factor an orbit (growth rate "
            f"{logm[k] / T:.4e} rad/s)." + why_failed)
    if defective and cluster.any():
        names = sorted({labels[k].replace(" drift", "") for k in np.flatnonzero(cluster)})
        return "drift", (
            f"the unit multiplier +1 is defective ({int(cluster.sum())} multipliers within "
            f"{_UNIT_CLUSTER:g} of 1, fewer eigenvectors: {', '.join(names)}): a departure "
            "along it drifts secularly; every other multiplier is on or inside the unit "
            "circle." + why_failed)
    if inside.all():
        k = int(np.argmax(logm))
        return "asymptotically_stable", (
            f"every multiplier is inside the unit circle; the least damped, {labels[k]}, has "
            f"|mu| = {abs(w[k]):.10g} (decay {-logm[k]:.3e} an orbit, accuracy "
            f"{acc[k]:.1e})." + why_failed)
    on = np.flatnonzero(~inside)
    names = sorted({labels[k] for k in on})
    text = (f"{len(on)} multiplier(s) on the unit circle to their accuracy "
            f"({', '.join(names)}), none outside: stable to first order, not asymptotically.")
    return "stable", text + why_failed


# --------------------------------------------------------------------------------------
# one sweep point
# --------------------------------------------------------------------------------------
def floquet_point(system, eccentricity: float | None = None, *, keep_report: bool = False,
                  **options) -> dict:
    """One point of a Floquet sweep: the verdict, the largest multiplier modulus, a status.

    Never raises for the physics: a slack tether, a periodic motion that cannot be found or
    folds, or any other :class:`~gyricstab.errors.GyricstabError` becomes a row with
    ``verdict`` ``""``, ``max_multiplier_modulus`` NaN and the status and message saying why
    (what a sweep can store in its CSV).

    Parameters
    ----------
    system : TetheredSystem
    eccentricity : float, optional
        Default: the system's own.
    keep_report : bool
        Also return the :class:`FloquetReport` under ``"report"`` (None on failure), e.g. to
        start the next point of an axis from its motion (``start=report.motion``): faster
        than continuing from the circular orbit each time, and it stays on one branch.
    **options
        Passed to :func:`floquet` (and through it to
        :func:`~gyricstab.analysis.periodic.periodic_motion`: ``start``, ``tol``, ...).

    Returns
    -------
    dict
        ``floquet_verdict``, ``max_multiplier_modulus``, ``floquet_status`` (``"ok"``,
        ``"slack"``, ``"no_equilibrium"`` (the circular equilibrium the branch starts at has
        none), ``"no_periodic_motion"``, ``"folded"``, ``"error"``), ``floquet_message``
        (on a failure: the error's type, a colon and its message),
        ``checks_passed``, ``pinned`` (comma-separated) and ``floquet_time_s`` [s, process
        time].

    Examples
    --------
    >>> import gyricstab as gs
    >>> row = floquet_point(gs.plate_antenna(length=120.0, width=80.0), eccentricity=0.02)
    >>> row["floquet_verdict"], row["floquet_status"], row["max_multiplier_modulus"] < 1
    ('asymptotically_stable', 'ok', True)
    """
    t0 = time.process_time()
    out = {"floquet_verdict": "", "max_multiplier_modulus": math.nan, "floquet_status": "ok",
           "floquet_message": "", "checks_passed": False, "pinned": ""}
    r = None
    try:
        r = floquet(system, eccentricity, **options)
    except SlackTetherError as err:
        out.update(floquet_status="slack", floquet_message=_error_text(err))
    except EquilibriumError as err:
        out.update(floquet_status="no_equilibrium", floquet_message=_error_text(err))
    except ConvergenceError as err:
        folded = getattr(err, "fold", None) is not None
        out.update(floquet_status="folded" if folded else "no_periodic_motion",
                   floquet_message=_error_text(err))
    except (GyricstabError, np.linalg.LinAlgError) as err:
        out.update(floquet_status="error", floquet_message=_error_text(err))
    else:
        out.update(floquet_verdict=r.verdict, max_multiplier_modulus=r.max_multiplier_modulus,
                   floquet_message=r.reason, checks_passed=r.checks_passed,
                   pinned=",".join(r.motion.pinned))
    out["floquet_time_s"] = time.process_time() - t0
    if keep_report:
        out["report"] = r
    return out


def _error_text(err: Exception) -> str:
    return f"{type(err).__name__}: {' '.join(str(err).split())}"

