"""Linear against nonlinear: :func:`confirm` and its :class:`ConfirmReport`.

:func:`confirm` starts the nonlinear simulation (:func:`gyricstab.analysis.simulate.simulate`)
along each mode of the linear model (Eq. 54; :func:`gyricstab.analysis.linmodes.linear_modes`),
measures the frequency and growth rate of the response (or the rate of a drift) and compares
them with the linear eigenvalue.  The fit starts from the data (zero crossings and the
envelope), not from the linear model.

The agreement rule
    A growth rate sigma is *measured* two ways, each with its resolution delta (the
    uncertainty of the measured value, [rad/s]):

    * The fit of the motion, ``e^(sigma t)(A cos w t + B sin w t) + C``, over a span T.  It
      sees the decay ``e^(sigma T)`` of the amplitude, which the integration and the fit
      know only to a relative error eps (the integrator's error relative to the motion:
      its tolerances are relative to the equilibrium's natural scales (:func:`simulate`),
      ``rtol`` of those is ``rtol / amplitude`` of the motion, and we allow ten times that
      for the global error): ``delta = eps / T``, at least three standard errors of the fit,
      and at least the change of sigma when the fit is repeated on the first half of the
      span (a fit whose real part moves with its span has not resolved it).  A real part is
      resolved this way only when ``|sigma| T >> eps / rate_tol``: a LEO attitude mode with
      ``sigma = 1e-11 w_c`` would need ``1e6`` orbits.
    * The energy balance (oscillating modes, circular orbit): the Jacobi integral J of the
      nonlinear motion decreases at the power the tethers dissipate, ``dJ/dt = -sum d s'^2``,
      so ``sigma = -<P> / (2 <J - J_eq>)``, the mean dissipated power over twice the mean
      energy of the motion.  Both are quantities of the motion itself, known to the
      integrator's *relative* accuracy, however small sigma: it resolves a damping ratio of
      1e-13 in a few periods.  ``<P>`` is that of the tether span rates at the mode's
      frequency (a fit of s'(t)), ``<J - J_eq>`` the mean of a fit of harmonics of w to
      ``J - J_eq``.  Its resolution: the difference of the two halves of the span, plus the
      parts of s' and of J that the fits leave unexplained.  A mode whose mean energy is
      not clearly non-zero (a gyric flutter, an indefinite energy) is not measured so.  It
      measures the decay of the energy: that is twice the amplitude's only while the energy
      is quadratic in the amplitude (a small motion); where the fit resolves sigma too, the
      two must agree.

    The measurement with the smaller resolution is the mode's ``nonlinear_real``; where both
    exist they must agree with each other (else the simulation contradicts its own
    dissipation: not confirmed).  The linear real part comes from the quadratic pencil of
    Eq. 54 (:func:`~gyricstab.analysis.linmodes.refined_eigenvalue`): the state matrix's
    ``eig`` resolves real parts only to ``~ eps ||A||``, 1e-8 w_c with stiff tethers in LEO,
    which is more than the real parts themselves.  With ``delta`` the sum of both
    resolutions and ``ref = max(|sigma_lin|, |sigma_nl|)``:

    * *disagree* when ``|sigma_nl - sigma_lin| > rate_tol |sigma_lin| + delta`` (or the
      frequencies differ by more than ``freq_tol``);
    * *agree* when not, and ``delta <= rate_tol ref`` (the real part is resolved);
    * otherwise *not resolved in N orbits*: consistent, but the simulated span cannot tell.

    A faster-growing mode that would swamp an oscillating mode within its span is removed
    from the motion at intervals short enough that it stays below 1e-2 of the motion
    (its linear components, through the left eigenvectors); the row says how much was
    removed (``removed``).

Outcomes
    :attr:`ConfirmReport.outcome` is :data:`CONFIRMED` (every mode agrees), :data:`NOT_CONFIRMED`
    (a mode disagrees) or :data:`NOT_RESOLVED` (none disagrees, some are not resolved);
    :attr:`ConfirmReport.agree` is ``outcome == CONFIRMED``.

Examples
--------
>>> from gyricstab.model.presets import plate_antenna
>>> rep = confirm(plate_antenna(length=120.0, width=80.0), periods=4)
>>> rep.outcome, [r["agree"] for r in rep.rows]
('confirmed', [True, True, True])
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field, replace

import numpy as np

from ..core.dynamics import EquationsOfMotion
from ..core.eq54 import STATE_NAMES
from ..errors import ParameterError, SimulationError
from ..model.system import require_system
from ..model.values import boolean, positive_number, real_number, relative_tolerance
from ..theory.modes import to_jsonable
from ..theory.stability import assess
from .linearize import linearize
from .linmodes import linear_modes, refined_eigenvalue
from .simulate import MAX_SAMPLES, jacobi_integral, simulate, span_rates

__all__ = ["CONFIRMED", "NOT_CONFIRMED", "NOT_RESOLVED", "OUTCOMES", "ConfirmReport",
           "confirm"]

#: Every resolved mode agrees with the linear model.
CONFIRMED = "confirmed"
#: At least one mode disagrees (beyond the tolerances and the resolution).
NOT_CONFIRMED = "not_confirmed"
#: No mode disagrees, but at least one could not be resolved in the simulated span.
NOT_RESOLVED = "not_resolved"
#: The possible values of :attr:`ConfirmReport.outcome`.
OUTCOMES = (CONFIRMED, NOT_CONFIRMED, NOT_RESOLVED)


def _fit_oscillation(t, Y, real: bool):
    """Fit ``y_k = e^(s t) (A_k cos w t + B_k sin w t) + C_k`` (or ``A_k e^(s t) + C_k``)
    jointly to the columns of Y; return s, w [rad/s], the relative rms residual and the
    standard error of s [rad/s].

    The starting guess comes from the data (zero crossings and the envelope of the dominant
    column), not from the linear model.
    """
    from scipy.optimize import least_squares

    t = np.asarray(t, dtype=float)
    scale = np.abs(Y).max()
    Y = Y / scale
    k = int(np.argmax(np.abs(Y).max(0)))
    y = Y[:, k] - Y[:, k].mean()
    q = len(t) // 4
    rms0 = math.sqrt(np.mean(y[:q] ** 2)) or 1e-300
    rms1 = math.sqrt(np.mean(y[-q:] ** 2)) or 1e-300
    s0 = math.log(rms1 / rms0) / (t[-q // 2] - t[q // 2])
    tau = t - t[0]

    def basis(params):
        s = params[0]
        e = np.exp(s * tau)
        if real:
            return np.stack([e, np.ones_like(tau)], 1)
        w = params[1]
        return np.stack([e * np.cos(w * tau), e * np.sin(w * tau), np.ones_like(tau)], 1)

    def residual(params):
        B = basis(params)
        coef, *_ = np.linalg.lstsq(B, Y, rcond=None)
        return (B @ coef - Y).ravel()

    if real:
        guesses = [np.array([s0])]
    else:
        sign = np.signbit(y)
        crossings = np.flatnonzero(sign[1:] != sign[:-1])
        if crossings.size >= 2:
            w0 = math.pi * (crossings.size - 1) / (t[crossings[-1]] - t[crossings[0]])
        else:
            w0 = math.pi / (t[-1] - t[0])
        guesses = [np.array([s0, w0 * f]) for f in (1.0, 0.97, 1.03)]
    best = None
    for g in guesses:
        sol = least_squares(residual, g, x_scale=np.full(g.shape, 1.0 / (t[-1] - t[0])),
                            xtol=1e-14, ftol=1e-14, gtol=1e-14)
        if best is None or sol.cost < best.cost:
            best = sol
    rel = math.sqrt(2.0 * best.cost / Y.size) / math.sqrt(np.mean(Y**2))
    # standard error of s: (J^T J)^-1 times the residual variance (variable projection)
    dof = max(Y.size - Y.shape[1] * (2 if real else 3) - best.x.size, 1)
    try:
        cov = np.linalg.inv(best.jac.T @ best.jac) * (2.0 * best.cost / dof)
        se = math.sqrt(max(float(cov[0, 0]), 0.0))
    except np.linalg.LinAlgError:
        se = math.inf
    s = float(best.x[0])
    w = 0.0 if real else abs(float(best.x[1]))
    return s, w, rel, se


def _energy_rate(t, energy, rates, damping, s: float, w: float):
    """sigma = -<P> / (2 <E>) from the energy of the motion and its tethers' span rates.

    ``energy`` (N,) is J - J_eq [J]; ``rates`` (N, n) the span rates s' [m/s]; ``damping``
    (n,) [N s/m].  The part of s' at the mode's frequency (envelope e^(s t)) gives the mean
    dissipated power, a fit of e^(2 s t) times harmonics 0..3 of w the mean energy.  Returns
    (sigma, relative unexplained part of s', relative unexplained part of E, mean energy over
    the amplitude of its ripple), or None where the motion has no energy to speak of.
    """
    tau = t - t[0]
    env = np.exp(s * tau)
    B = np.stack([env * np.cos(w * tau), env * np.sin(w * tau)], 1)
    coef, *_ = np.linalg.lstsq(B, rates, rcond=None)
    norm_s = np.linalg.norm(rates)
    rho_s = float(np.linalg.norm(B @ coef - rates) / norm_s) if norm_s > 0 else 0.0
    p0 = 0.5 * float(np.sum(damping * np.sum(coef**2, 0)))  # mean power at e^(2 s t) = 1
    env2 = np.exp(2.0 * s * tau)
    BE = np.stack([env2] + [env2 * f(k * w * tau) for k in (1, 2, 3)
                            for f in (np.cos, np.sin)], 1)
    ce, *_ = np.linalg.lstsq(BE, energy, rcond=None)
    norm_e = np.linalg.norm(energy)
    if not norm_e > 0:
        return None
    rho_e = float(np.linalg.norm(BE @ ce - energy) / norm_e)
    ripple = float(np.linalg.norm(ce[1:]))
    e0 = float(ce[0])
    if not abs(e0) > 0:
        return None
    return -p0 / (2.0 * e0), rho_s, rho_e, abs(e0) / max(ripple, 1e-300)


@dataclass
class ConfirmReport:
    """Linear eigenvalues against the nonlinear simulation, mode by mode (:func:`confirm`).

    Attributes
    ----------
    rows : list of dict
        One per mode: ``mode, label, linear_freq, linear_real, linear_real_eig,
        nonlinear_freq, nonlinear_real, real_resolution, real_method, resolved,
        freq_rel_diff, real_rel_diff, linear_drift, nonlinear_drift, drift_rel_diff,
        fit_residual, fit_real, energy_real, span_orbits, removed, agree``.  Rates in
        rad/s (the ``*_per_wc`` columns of :meth:`to_pandas` divide them by w_c).
        ``linear_real`` is the refined real part of Eq. 54 that is compared,
        ``linear_real_eig`` the state matrix's ``eig``; ``real_resolution`` the uncertainty
        of the comparison [rad/s] (both sides), ``real_method`` ``"fit"`` or ``"energy"``
        (module notes); ``resolved`` whether the real part was resolved; ``agree`` True,
        False, or None (not resolved, nothing contradicts the linear model); ``removed`` the
        largest share of faster-growing modes removed from the motion (0 if none).
    orbit_rate : float
        w_c [rad/s].
    amplitude : float
    linear_verdict : str
        The verdict of :func:`gyricstab.assess` on the linear model
        (``"asymptotically_stable"``, ``"stable"``, ``"drift"`` or ``"unstable"``).
    system_name : str
    results : list of SimulationResult
        The simulated motion of each row.

    Examples
    --------
    >>> import gyricstab as gs
    >>> from gyricstab.analysis.confirm import CONFIRMED
    >>> rep = gs.confirm(gs.plate_antenna(length=120.0, width=80.0), periods=4)
    >>> rep.outcome == CONFIRMED, rep.agree, rep.linear_verdict
    (True, True, 'asymptotically_stable')
    >>> rep.to_pandas()[["label", "resolved", "agree"]].values.tolist()
    [['yaw', True, True], ['pitch', True, True], ['roll', True, True]]
    """

    rows: list
    orbit_rate: float
    amplitude: float
    linear_verdict: str
    system_name: str = ""
    results: list = field(default_factory=list, repr=False)

    @property
    def outcome(self) -> str:
        """:data:`CONFIRMED`, :data:`NOT_CONFIRMED` or :data:`NOT_RESOLVED` (module notes)."""
        if any(r["agree"] is False for r in self.rows):
            return NOT_CONFIRMED
        if self.rows and all(r["agree"] is True for r in self.rows):
            return CONFIRMED
        return NOT_RESOLVED

    @property
    def agree(self) -> bool:
        """Whether the nonlinear simulation confirms the linear model on every mode."""
        return self.outcome == CONFIRMED

    @property
    def verdict(self) -> str:
        """One line: does the nonlinear model confirm the linear verdict?"""
        if not self.rows:
            return "NOT RESOLVED: nothing to confirm: no mode selected"
        parts = []
        osc = [r for r in self.rows if not math.isnan(r["freq_rel_diff"])]
        if osc:
            parts.append(f"largest frequency difference "
                         f"{100 * max(r['freq_rel_diff'] for r in osc):.3g} %")
        rate = [r for r in self.rows if r["resolved"] and not math.isnan(r["real_rel_diff"])]
        if rate:
            parts.append(f"largest resolved real-part difference "
                         f"{100 * max(r['real_rel_diff'] for r in rate):.3g} % of its own size")
        drift = [r for r in self.rows if not math.isnan(r["drift_rel_diff"])]
        if drift:
            parts.append(f"drift rate within "
                         f"{100 * max(r['drift_rel_diff'] for r in drift):.3g} %")
        open_ = [r for r in self.rows if r["agree"] is None]
        if open_:
            parts.append("not resolved: " + ", ".join(
                f"{r['mode']} ({r['label']}) in {r['span_orbits']:.3g} orbits" for r in open_))
        detail = "; ".join(parts)
        tail = f"linear verdict: {self.linear_verdict}"
        if self.outcome == CONFIRMED:
            return (f"CONFIRMED: the nonlinear simulation agrees with the linear model on all "
                    f"{len(self.rows)} mode(s) ({detail}); {tail}")
        if self.outcome == NOT_CONFIRMED:
            bad = ", ".join(f"{r['mode']} ({r['label']})" for r in self.rows
                            if r["agree"] is False)
            return f"NOT CONFIRMED: mode(s) {bad} differ ({detail}); {tail}"
        return (f"NOT RESOLVED: no mode contradicts the linear model, but {len(open_)} "
                f"of {len(self.rows)} could not be resolved ({detail}); {tail}")

    def to_dict(self) -> dict:
        """The report, JSON-ready: ``outcome`` (:data:`CONFIRMED`, ...), ``agree``, the
        one-line ``verdict``, the linear verdict, w_c, the amplitude and one dict a mode
        (the :attr:`rows`; NaN as None).

        Examples
        --------
        >>> import json
        >>> rep = ConfirmReport(rows=[], orbit_rate=1.0, amplitude=1e-4,
        ...                     linear_verdict="stable", system_name="x")
        >>> doc = json.loads(json.dumps(rep.to_dict()))
        >>> doc["outcome"], doc["agree"], doc["modes"]
        ('not_resolved', False, [])
        """
        return {
            "system": self.system_name, "outcome": self.outcome, "agree": self.agree,
            "verdict": self.verdict, "linear_verdict": self.linear_verdict,
            "orbit_rate_rad_s": float(self.orbit_rate), "amplitude": float(self.amplitude),
            "modes": to_jsonable([dict(r) for r in self.rows]),
        }

    def to_pandas(self):
        """The table as a DataFrame (rates in rad/s and in units of w_c)."""
        import pandas as pd

        df = pd.DataFrame(self.rows)
        for col in ("linear_freq", "linear_real", "nonlinear_freq", "nonlinear_real",
                    "real_resolution"):
            df[f"{col}_per_wc"] = df[col] / self.orbit_rate
        return df

    def __str__(self) -> str:
        n = self.orbit_rate
        head = (f"{'mode':>4}  {'label':<10} {'lin freq':>10} {'lin real':>11} "
                f"{'nl freq':>10} {'nl real':>11} {'+-':>9} {'d freq':>9} {'d real':>9}"
                f"  agree")
        lines = [f"linear vs nonlinear ({self.system_name}; rates in units of w_c = "
                 f"{n:.6g} rad/s; amplitude {self.amplitude:g})", head]

        def pct(x):
            return "     -   " if math.isnan(x) else f"{100 * x:8.3g}%"

        for r in self.rows:
            if not math.isnan(r["linear_drift"]):
                lines.append(
                    f"{r['mode']:>4}  {r['label']:<10} drift {r['linear_drift'] / n:>10.5g}"
                    f"{'':>7}-> {r['nonlinear_drift'] / n:>10.5g} (rad per rad of orbit)"
                    f"{'':>13}{pct(r['drift_rel_diff'])}  {_yes(r['agree'])}")
                continue
            if math.isnan(r["nonlinear_freq"]) and math.isnan(r["nonlinear_real"]):
                lines.append(
                    f"{r['mode']:>4}  {r['label']:<10} {r['linear_freq'] / n:>10.6g} "
                    f"{r['linear_real'] / n:>11.4e}   not resolved in "
                    f"{r['span_orbits']:.3g} orbits")
                continue
            agree = _yes(r["agree"])
            if r["agree"] is None:
                agree = f"not resolved in {r['span_orbits']:.3g} orbits"
            lines.append(
                f"{r['mode']:>4}  {r['label']:<10} {r['linear_freq'] / n:>10.6g} "
                f"{r['linear_real'] / n:>11.4e} {r['nonlinear_freq'] / n:>10.6g} "
                f"{r['nonlinear_real'] / n:>11.4e} {r['real_resolution'] / n:>9.2e} "
                f"{pct(r['freq_rel_diff'])} {pct(r['real_rel_diff'])}  {agree}"
                f"{' (' + r['real_method'] + ')' if r['real_method'] else ''}")
        lines.append("(d freq = |nl - lin| / lin freq; d real = |nl - lin| / |lin real|; +- = "
                     "resolution of the real parts; a real part is resolved when +- <= "
                     "rate_tol |real|)")
        lines.append(self.verdict)
        return "\n".join(lines)


def _yes(flag) -> str:
    return "-" if flag is None else ("yes" if flag else "NO")


def confirm(
    system,
    amplitude: float = 1e-4,
    orbits: float | None = None,
    modes: str = "attitude",
    periods: float = 10.0,
    growth: float = 100.0,
    freq_tol: float = 0.01,
    rate_tol: float = 0.02,
    rtol: float = 1e-9,
    method: str = "Radau",
    progress: bool | None = None,
    energy: bool = True,
) -> ConfirmReport:
    """Start the nonlinear simulation along each linear mode and compare its response.

    For each mode (one of each complex-conjugate pair) the simulation starts along the
    mode with the given amplitude (see :func:`simulate`), and the departure from equilibrium
    is fitted: a damped sinusoid ``e^(s t)(A cos w t + B sin w t) + C`` for a complex
    eigenvalue, an exponential ``A e^(s t) + C`` for a real one, a straight line for a drift
    (defective zero eigenvalue; the linear model predicts the drift rate).  The growth rate
    of an oscillating mode is also measured from its energy balance; the module notes give
    the agreement rule and the resolution of each measurement.

    Parameters
    ----------
    system : TetheredSystem
        On a circular orbit.
    amplitude : float
        Starting size of the mode's dominant coordinate [rad for attitude modes, m else]:
        a positive number.
    orbits : float, optional
        Simulated span per mode (a positive number); by default ``periods`` periods of an
        oscillation, or until a growing mode has grown ``growth``-fold (a decaying one
        decayed 1000-fold), or one orbit for a drift.  A mode's span is sampled 40 times a
        period (at least 400 samples), at most :data:`~gyricstab.analysis.simulate.MAX_SAMPLES`
        samples: a longer span is refused before any simulation.
    modes : {"attitude", "all"}
        The attitude modes only, or every mode.
    periods, growth : float
        See ``orbits``: ``periods`` a positive number, ``growth`` a factor > 1.
    freq_tol, rate_tol : float
        Agreement: frequencies within ``freq_tol`` relative; real parts (and drift rates)
        within ``rate_tol`` of their own size, resolved to that (module notes).  Positive
        finite numbers.
    rtol : float
        Integration tolerance (:func:`simulate`'s, with its default absolute tolerances), in
        ``[4 eps, 1)``.
    method : str
    progress : bool, optional
        Show a progress bar (tqdm, on stderr) when the run takes more than two seconds; by
        default only when stderr is a terminal.
    energy : bool
        Also measure the growth rate of an oscillating mode from its energy balance (module
        notes); ``False``: from the fit of the motion only.  True or False only.

    Returns
    -------
    ConfirmReport
        ``outcome`` :data:`CONFIRMED`, :data:`NOT_CONFIRMED` or :data:`NOT_RESOLVED`.

    Raises
    ------
    ParameterError
        A bad argument; a span of more than
        :data:`~gyricstab.analysis.simulate.MAX_SAMPLES` samples (before any simulation).
    SimulationError
        A simulation stopped before the end of its span (see
        :attr:`SimulationResult.status <gyricstab.analysis.simresult.SimulationResult>`);
        the message names the mode, the partial motion is the error's ``result``.

    Examples
    --------
    >>> import gyricstab as gs
    >>> rep = confirm(gs.plate_antenna(length=120.0, width=80.0), periods=4)
    >>> [r["label"] for r in rep.rows], rep.outcome
    (['yaw', 'pitch', 'roll'], 'confirmed')
    >>> [r["real_method"] for r in rep.rows]
    ['energy', 'energy', 'energy']
    """
    system = require_system(system)
    if modes not in ("attitude", "all"):
        raise ParameterError("modes", modes, "'attitude' or 'all'")
    positive_number("amplitude", amplitude, "rad or m")
    relative_tolerance("rtol", rtol)
    if orbits is not None:
        positive_number("orbits", orbits, "orbits")
    positive_number("periods", periods, "periods")
    if real_number("growth", growth, "a growth factor > 1") <= 1.0:
        raise ParameterError("growth", growth, "a growth factor > 1")
    positive_number("freq_tol", freq_tol, "-")
    positive_number("rate_tol", rate_tol, "-")
    boolean("energy", energy)
    energy = bool(energy)
    if progress is not None and not isinstance(progress, bool):
        raise ParameterError("progress", progress, "True, False or None")
    n = system.orbit.mean_motion
    period = 2.0 * math.pi / n
    lin = linearize(system)
    all_modes = linear_modes(system, lin)
    s_max = float(np.array([m.eigenvalue for m in all_modes]).real.max())
    chosen = _modes_to_confirm(all_modes, modes, n)
    plans = [_plan(m, all_modes, orbits, period, periods, growth, s_max, amplitude, n)
             for m in chosen]
    for m, plan in zip(chosen, plans, strict=True):
        _check_samples(m, plan, orbits, periods)
    ctx = _Context(system, lin, all_modes, amplitude, rtol, method, n, period, energy)
    rows, results = [], []
    with _progress_bar(progress, sum(p.span for p in plans) / period) as bar:
        done = 0.0
        for m, plan in zip(chosen, plans, strict=True):
            def tick(t, base=done):
                bar.update_to(base + t / period)

            res = ctx.run(m, plan, tick)
            done += plan.span / period
            bar.update_to(done)
            results.append(res)
            rows.append(_compare(m, res, plan, ctx, freq_tol, rate_tol))
    return ConfirmReport(rows=rows, orbit_rate=n, amplitude=amplitude,
                         linear_verdict=assess(lin).verdict,
                         system_name=system.name, results=results)


def _check_samples(m, plan, orbits, periods) -> None:
    """Refuse a planned span of more than MAX_SAMPLES samples (before any simulation: its
    output times alone would not fit in memory).  Without ``orbits`` only ``periods`` can
    ask for so many (a span set by ``growth`` is shorter than ``periods`` periods)."""
    if plan.samples <= MAX_SAMPLES:
        return
    name, value = ("orbits", orbits) if orbits is not None else ("periods", periods)
    raise ParameterError(name, value, f"a span of at most {MAX_SAMPLES} output samples (mode "
                         f"{m.index} ({m.label}) at 40 samples a period would need "
                         f"{plan.samples:.4g}): a shorter span")


class _Bar:
    """A tqdm bar in orbits (or nothing)."""

    def __init__(self, bar):
        self.bar = bar

    def update_to(self, x: float) -> None:
        if self.bar is not None:
            self.bar.n = min(round(x, 3), self.bar.total)
            self.bar.refresh()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.close()
        return False


def _progress_bar(progress, total: float) -> _Bar:
    show = sys.stderr.isatty() if progress is None else progress
    if not show:
        return _Bar(None)
    from tqdm.auto import tqdm

    return _Bar(tqdm(total=round(total, 3), unit="orbit", desc="confirm", delay=2.0,
                     file=sys.stderr, leave=False, bar_format="{l_bar}{bar}| "
                     "{n:.3g}/{total:.3g} orbits [{elapsed}<{remaining}]"))


def _modes_to_confirm(all_modes, modes: str, n: float) -> list:
    """One mode of each complex-conjugate pair (the attitude ones only, unless "all"), and
    of a drift's Jordan chain only the drift."""
    has_drift = any(m.is_drift for m in all_modes)
    chosen = []
    for m in all_modes:
        if m.eigenvalue.imag < 0 or (modes == "attitude" and not m.is_attitude):
            continue
        if abs(m.eigenvalue) < 1e-7 * n and not m.is_drift and has_drift:
            continue  # the other half of the drift's Jordan chain
        chosen.append(m)
    return chosen


@dataclass
class _Plan:
    """How one mode is simulated: its span [s], the samples, and the faster-growing modes to
    remove every ``segment`` seconds (none: one run)."""

    span: float
    samples: int
    remove: list
    segment: float


def _plan(m, all_modes, orbits, period: float, periods: float, growth: float, s_max: float,
          amplitude: float, n: float) -> _Plan:
    """The simulated span [s] for mode m (see :func:`confirm`'s ``orbits``) and how."""
    s_lin, w_lin = m.eigenvalue.real, abs(m.eigenvalue.imag)
    oscillating = w_lin > 1e-7 * n
    if orbits is not None:
        T = float(orbits) * period
    elif m.is_drift or abs(m.eigenvalue) < 1e-7 * n:
        T = period
    else:
        spans = []
        if oscillating:
            spans.append(periods * 2.0 * math.pi / w_lin)
        if s_lin > 0:
            spans.append(math.log(growth) / s_lin)
        elif s_lin < 0:
            spans.append(math.log(1e3) / -s_lin)
        T = min(spans)
    per_period = 2.0 * math.pi / w_lin if oscillating else T
    samples = int(max(400, 40 * T / per_period))
    # a faster-growing (or slower-decaying) mode, excited at second order in the
    # amplitude, must stay below 1 % of this one: e^((s_max - s) T) amplitude <= 0.01
    gap = s_max - s_lin
    remove, segment = [], T
    if gap > 1e-9 * n and amplitude < 0.01 and math.log(0.01 / amplitude) / gap < T:
        if oscillating:
            # remove them every ln(10) / gap: they grow at most 10-fold from O(amplitude^2)
            limit = math.log(0.01 / amplitude) / T
            remove = [k.index for k in all_modes if k.eigenvalue.real - s_lin > limit]
            segment = math.log(10.0) / gap
        elif orbits is None:
            T = math.log(0.01 / amplitude) / gap
    return _Plan(span=T, samples=samples, remove=remove, segment=segment)


@dataclass
class _Context:
    """What every mode's run shares."""

    system: object
    lin: object
    modes: list
    amplitude: float
    rtol: float
    method: str
    n: float
    period: float
    energy: bool = True

    def __post_init__(self):
        self.reference = EquationsOfMotion(self.system).equilibrium_state(
            self.lin.equilibrium)
        self.jacobi_eq = float(jacobi_integral(self.system, self.reference[None])[0])
        self.left = None

    def run(self, m, plan: _Plan, tick):
        """Simulate mode m as planned (one run, or runs between removals)."""
        t_eval = np.linspace(0.0, plan.span, plan.samples)
        if not plan.remove:
            res = simulate(self.system, duration=plan.span, mode=m.index,
                           amplitude=self.amplitude, rtol=self.rtol, method=self.method,
                           t_eval=t_eval, progress=tick)
            _check(res, m)
            res.meta["removed"] = 0.0
            return res
        return self._run_segments(m, plan, t_eval, tick)

    def _run_segments(self, m, plan: _Plan, t_eval, tick):
        """Runs of ``plan.segment`` seconds; between them the linear components of the modes
        in ``plan.remove`` leave the motion (through the left eigenvectors)."""
        V = np.stack([k.vector for k in self.modes], 1)  # the basis of linear_modes
        if self.left is None:
            self.left = np.linalg.inv(V)
        Vr, Wr = V[:, plan.remove], self.left[plan.remove]
        dt = t_eval[1] - t_eval[0]
        per = max(1, int(plan.segment / dt))
        parts, removed, x = [], 0.0, None
        i0, base = 0, 0.0
        while i0 < len(t_eval) - 1:
            i1 = min(i0 + per, len(t_eval) - 1)
            local = t_eval[i0:i1 + 1] - t_eval[i0]
            kw = (dict(mode=m.index, amplitude=self.amplitude) if x is None else
                  dict(initial=dict(zip(STATE_NAMES, x.tolist(), strict=True))))
            res = simulate(self.system, duration=float(local[-1]), rtol=self.rtol,
                           method=self.method, t_eval=local,
                           progress=lambda t, b=base: tick(b + t), **kw)
            _check(res, m)
            parts.append((t_eval[i0], res))
            x = res.perturbation()[-1]
            cut = np.real(Vr @ (Wr @ x))
            size = float(np.linalg.norm(x / self._scale()))
            if size > 0:
                removed = max(removed, float(np.linalg.norm(cut / self._scale())) / size)
            x = x - cut
            base = float(t_eval[i1])
            i0 = i1
        return _joined(parts, removed)

    def _scale(self) -> np.ndarray:
        L = float(np.abs(self.lin.equilibrium.positions).max())
        return np.concatenate([[1.0] * 3, [L] * 6, [self.n] * 3, [self.n * L] * 6])


def _check(res, m) -> None:
    if not res.success:  # a fit of part of the response would compare nothing
        err = SimulationError(f"mode {m.index} ({m.label}): {res.message}")
        err.result = res
        raise err


def _joined(parts, removed: float):
    """One SimulationResult from consecutive runs (each starting where the last ended)."""
    t0, first = parts[0]
    keep = [(t0, first, slice(None))] + [(ts, r, slice(1, None)) for ts, r in parts[1:]]

    def cat(attr):
        return np.concatenate([getattr(r, attr)[sl] for _, r, sl in keep])

    res = replace(
        first,
        t=np.concatenate([ts + r.t[sl] for ts, r, sl in keep]),
        Y=cat("Y"), q=cat("q"), qdot=cat("qdot"), tensions=cat("tensions"),
        jacobi=cat("jacobi"),
        slack_intervals={}, transitions=[],
        nfev=sum(r.nfev for _, r, _ in keep), njev=sum(r.njev for _, r, _ in keep),
        wall_time=sum(r.wall_time for _, r, _ in keep), meta={},
    )
    res.meta["removed"] = removed
    res.meta["segments"] = len(parts)
    return res


def _compare(m, res, plan: _Plan, ctx: _Context, freq_tol: float, rate_tol: float) -> dict:
    """One row of the report: mode m's linear prediction against the motion ``res``."""
    nan = float("nan")
    n, T, amplitude = ctx.n, plan.span, ctx.amplitude
    s_eig, w_lin = m.eigenvalue.real, abs(m.eigenvalue.imag)
    zero = abs(m.eigenvalue) < 1e-7 * n
    d = res.perturbation()
    cols = slice(0, 3) if m.is_attitude else slice(3, 9)
    row = {"mode": m.index, "label": m.label, "linear_freq": w_lin, "linear_real": s_eig,
           "linear_real_eig": s_eig, "nonlinear_freq": nan, "nonlinear_real": nan,
           "real_resolution": nan, "real_method": "", "resolved": True,
           "freq_rel_diff": nan, "real_rel_diff": nan, "linear_drift": nan,
           "nonlinear_drift": nan, "drift_rel_diff": nan, "fit_residual": nan,
           "fit_real": nan, "energy_real": nan, "span_orbits": T / ctx.period,
           "removed": float(res.meta.get("removed", 0.0)), "agree": None}
    if m.is_drift or zero:
        v = m.drift_vector if m.is_drift else m.vector
        k = cols.start + int(np.argmax(np.abs(v[cols])))
        y = d[:, k]
        # fit y = a + b t + c t^2: the drift rate b, and how straight it is
        tau = res.t / T
        coef = np.polynomial.polynomial.polyfit(tau, y, 2)
        predicted = amplitude * n if m.is_drift else 0.0
        measured = coef[1] / T
        curvature = abs(coef[2]) / max(abs(coef[1]), 1e-300)
        row.update(linear_drift=predicted, nonlinear_drift=measured, fit_residual=curvature)
        ref = abs(predicted) if predicted else amplitude * n
        row["drift_rel_diff"] = abs(measured - predicted) / ref
        row["agree"] = bool(row["drift_rel_diff"] <= rate_tol and curvature <= rate_tol)
        return row
    oscillating = w_lin > 1e-7 * n
    if oscillating and T * w_lin < 2.0 * math.pi:
        row["resolved"] = False  # less than a period: nothing to fit a frequency to
        return row
    lam, lin_err = refined_eigenvalue(ctx.lin, m)
    s_lin = lam.real
    lin_err = max(lin_err, 4.0 * np.finfo(float).eps * abs(s_lin))
    row["linear_real"] = s_lin
    s_fit, w_nl, resid, se = _fit_oscillation(res.t, d[:, cols], real=not oscillating)
    row.update(nonlinear_freq=w_nl, fit_residual=resid, fit_real=s_fit)
    # the fit's resolution: eps / T (the amplitude's relative error over the span), three
    # standard errors, and how far s moves when only the first half is fitted
    half = len(res.t) // 2 + 1
    s_half = _fit_oscillation(res.t[:half], d[:half, cols], real=not oscillating)[0]
    eps_int = 10.0 * ctx.rtol / amplitude  # global error: ten local tolerances
    candidates = [(max(eps_int / T, 3.0 * se, abs(s_fit - s_half)), s_fit, "fit")]
    if ctx.energy and oscillating and np.isfinite(res.jacobi).all():
        s_e = _energy_measure(res, ctx, s_fit, w_nl)
        if s_e is not None:
            candidates.append((s_e[1], s_e[0], "energy"))
            row["energy_real"] = s_e[0]
    delta_nl, s_nl, how = min(candidates)
    delta = delta_nl + lin_err
    row.update(nonlinear_real=s_nl, real_resolution=delta, real_method=how)
    row["freq_rel_diff"] = abs(w_nl - w_lin) / w_lin if oscillating else nan
    diff = abs(s_nl - s_lin)
    row["real_rel_diff"] = diff / abs(s_lin) if s_lin else (0.0 if diff == 0 else math.inf)
    ok_f = not oscillating or row["freq_rel_diff"] <= freq_tol
    consistent = True
    if len(candidates) == 2:  # the decay of the motion and its dissipation agree?
        (d1, s1, _), (d2, s2, _) = candidates
        consistent = abs(s1 - s2) <= d1 + d2 + rate_tol * max(abs(s1), abs(s2))
    ref = max(abs(s_lin), abs(s_nl))
    row["resolved"] = bool(delta <= rate_tol * ref)
    if not ok_f or not consistent or diff > rate_tol * abs(s_lin) + delta:
        row["agree"] = False
    elif row["resolved"]:
        row["agree"] = True
    return row


def _energy_measure(res, ctx: _Context, s: float, w: float):
    """(sigma, resolution) from the energy balance of ``res`` (module notes), or None."""
    energy = res.jacobi - ctx.jacobi_eq
    rates, damping = span_rates(ctx.system, res.Y)
    got = _energy_rate(res.t, energy, rates, damping, s, w)
    if got is None or got[3] < 2.0:  # the mean energy must stand out of its ripple
        return None
    sigma, rho_s, rho_e, _ = got
    # the two halves of the span (whole half-periods of the energy's ripple)
    half_period = math.pi / w
    k = int((res.t[-1] - res.t[0]) / half_period) // 2
    t_mid = res.t[0] + k * half_period
    pieces = []
    if k >= 1:
        for sel in (res.t <= t_mid + 1e-9 * half_period, res.t >= t_mid - 1e-9 * half_period):
            if sel.sum() < 20:
                break
            part = _energy_rate(res.t[sel], energy[sel], rates[sel], damping, s, w)
            if part is None:
                return None
            pieces.append(part[0])
    spread = abs(pieces[0] - pieces[1]) if len(pieces) == 2 else abs(sigma)
    return sigma, spread + abs(sigma) * (rho_s**2 + rho_e)
