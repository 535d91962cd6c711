"""Linear against nonlinear: :func:`confirm` and its :class:`ConfirmReport`.

:func:`confirm` starts the nonlinear simulation (:func:`gyricstab.analysis.simulate.simulate`)
along each mode of the linear model (Eq. 54; :func:`gyricstab.analysis.linmodes.linear_modes`),
fits the frequency and growth rate of the response (or the rate of a drift) and compares them
with the linear eigenvalue.  The fit starts from the data (zero crossings and the envelope),
not from the linear model.

Examples
--------
>>> from gyricstab.model.presets import plate_antenna
>>> rep = confirm(plate_antenna(length=120.0, width=80.0), periods=4)
>>> rep.verdict.split(":")[0], [r["agree"] for r in rep.rows]
('CONFIRMED', [True, True, True])
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError, SimulationError
from ..theory.stability import assess
from .linearize import linearize
from .linmodes import linear_modes
from .simulate import simulate

__all__ = ["ConfirmReport", "confirm"]


def _fit_oscillation(t, Y, real: bool):
    """Fit ``y_k = e^(s t) (A_k cos w t + B_k sin w t) + C_k`` (or ``A_k e^(s t) + C_k``)
    jointly to the columns of Y; return (s, w) [rad/s] and the relative rms residual.

    The starting guess comes from the data (zero crossings and the envelope of the dominant
    column), not from the linear model.
    """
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
    from scipy.optimize import least_squares

    best = None
    for g in guesses:
        sol = least_squares(residual, g, x_scale=np.full(g.shape, 1.0 / (t[-1] - t[0])),
                            xtol=1e-14, ftol=1e-14, gtol=1e-14)
        if best is None or sol.cost < best.cost:
            best = sol
    rel = math.sqrt(2.0 * best.cost / Y.size) / math.sqrt(np.mean(Y**2))
    s = float(best.x[0])
    w = 0.0 if real else abs(float(best.x[1]))
    return s, w, rel


@dataclass
class ConfirmReport:
    """Linear eigenvalues against the nonlinear simulation, mode by mode (:func:`confirm`).

    Attributes
    ----------
    rows : list of dict
        One per mode: ``mode, label, linear_freq, linear_real, nonlinear_freq,
        nonlinear_real, freq_rel_diff, real_rel_diff, linear_drift, nonlinear_drift,
        drift_rel_diff, fit_residual, agree`` (rates in rad/s; the ``*_per_wc`` columns of
        :meth:`to_pandas` divide them by w_c).
    orbit_rate : float
        w_c [rad/s].
    amplitude : float
    linear_verdict : str
        The verdict of :func:`gyricstab.assess` on the linear model
        (``"asymptotically_stable"``, ``"stable"``, ``"drift"`` or ``"unstable"``).

    Examples
    --------
    >>> import gyricstab as gs
    >>> rep = gs.confirm(gs.plate_antenna(length=120.0, width=80.0), periods=4)
    >>> rep.agree, rep.linear_verdict
    (True, 'asymptotically_stable')
    >>> rep.to_pandas()[["label", "agree"]].values.tolist()
    [['yaw', True], ['pitch', True], ['roll', True]]
    >>> rep.verdict.split(":")[0]
    'CONFIRMED'
    """

    rows: list
    orbit_rate: float
    amplitude: float
    linear_verdict: str
    system_name: str = ""
    results: list = field(default_factory=list, repr=False)

    @property
    def agree(self) -> bool:
        """Whether every resolved mode agrees (and at least one was resolved)."""
        done = [r for r in self.rows if r["resolved"]]
        return bool(done) and all(r["agree"] for r in done)

    @property
    def verdict(self) -> str:
        """One line: does the nonlinear model confirm the linear verdict?"""
        if not self.rows:
            return "nothing to confirm: no mode selected"
        osc = [r for r in self.rows if not math.isnan(r["freq_rel_diff"])]
        rate = [r for r in self.rows if not math.isnan(r["real_rel_diff"])]
        parts = []
        if osc:
            parts.append(f"largest frequency difference "
                         f"{100 * max(r['freq_rel_diff'] for r in osc):.3g} %")
        if rate:
            parts.append(f"largest real-part difference "
                         f"{100 * max(r['real_rel_diff'] for r in rate):.3g} %")
        drift = [r for r in self.rows if not math.isnan(r["drift_rel_diff"])]
        if drift:
            parts.append(f"drift rate within "
                         f"{100 * max(r['drift_rel_diff'] for r in drift):.3g} %")
        detail = ", ".join(parts)
        skipped = [r for r in self.rows if not r["resolved"]]
        if skipped:
            detail += (f"; {len(skipped)} mode(s) not resolved: swamped by a faster-growing "
                       "mode within a period")
        if self.agree:
            done = len(self.rows) - len(skipped)
            return (f"CONFIRMED: the nonlinear simulation agrees with the linear model on "
                    f"{'all ' if not skipped else ''}{done} mode(s) ({detail}); "
                    f"linear verdict: {self.linear_verdict}")
        bad = ", ".join(f"{r['mode']} ({r['label']})" for r in self.rows
                        if r["resolved"] and not r["agree"]) or "none resolved"
        return (f"NOT CONFIRMED: mode(s) {bad} differ ({detail}); linear verdict: "
                f"{self.linear_verdict}")

    def to_pandas(self):
        """The table as a DataFrame (rates in rad/s and in units of w_c)."""
        import pandas as pd

        df = pd.DataFrame(self.rows)
        for col in ("linear_freq", "linear_real", "nonlinear_freq", "nonlinear_real"):
            df[f"{col}_per_wc"] = df[col] / self.orbit_rate
        return df

    def __str__(self) -> str:
        n = self.orbit_rate
        head = (f"{'mode':>4}  {'label':<10} {'lin freq':>10} {'lin real':>11} "
                f"{'nl freq':>10} {'nl real':>11} {'d freq':>8} {'d real':>8}  agree")
        lines = [f"linear vs nonlinear ({self.system_name}; rates in units of w_c = "
                 f"{n:.6g} rad/s; amplitude {self.amplitude:g})", head]

        def pct(x):
            return "    -   " if math.isnan(x) else f"{100 * x:7.3g}%"

        for r in self.rows:
            if not r["resolved"]:
                lines.append(
                    f"{r['mode']:>4}  {r['label']:<10} {r['linear_freq'] / n:>10.6g} "
                    f"{r['linear_real'] / n:>11.4e}   not resolved within "
                    f"{r['span_orbits']:.3g} orbits (a faster-growing mode takes over)")
                continue
            if not math.isnan(r["linear_drift"]):
                lines.append(
                    f"{r['mode']:>4}  {r['label']:<10} drift {r['linear_drift'] / n:>10.5g}"
                    f"{'':>7}-> {r['nonlinear_drift'] / n:>10.5g} (rad per rad of orbit)"
                    f"{'':>3}{pct(r['drift_rel_diff'])}  {_yes(r['agree'])}")
                continue
            lines.append(
                f"{r['mode']:>4}  {r['label']:<10} {r['linear_freq'] / n:>10.6g} "
                f"{r['linear_real'] / n:>11.4e} {r['nonlinear_freq'] / n:>10.6g} "
                f"{r['nonlinear_real'] / n:>11.4e} {pct(r['freq_rel_diff'])} "
                f"{pct(r['real_rel_diff'])}  {_yes(r['agree'])}")
        lines.append("(d freq = |nl - lin| / lin freq; d real = |nl - lin| / max(|lin real|, "
                     "1e-3 |lambda|))")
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
    rtol: float = 1e-10,
    method: str = "Radau",
) -> ConfirmReport:
    """Start the nonlinear simulation along each linear mode and compare its response.

    For each mode (one of each complex-conjugate pair) the simulation starts along the
    mode with the given amplitude (see :func:`simulate`), and the departure from equilibrium
    is fitted: a damped sinusoid ``e^(s t)(A cos w t + B sin w t) + C`` for a complex
    eigenvalue, an exponential ``A e^(s t) + C`` for a real one, a straight line for a drift
    (defective zero eigenvalue; the linear model predicts the drift rate).

    Parameters
    ----------
    system : TetheredSystem
    amplitude : float
        Starting size of the mode's dominant coordinate [rad for attitude modes, m else].
    orbits : float, optional
        Simulated span per mode; by default ``periods`` periods of an oscillation, or until
        a growing mode has grown ``growth``-fold (a decaying one decayed 1000-fold), or one
        orbit for a drift.
    modes : {"attitude", "all"}
        The attitude modes only, or every mode.
    periods, growth : float
        See ``orbits``.
    freq_tol, rate_tol : float
        Agreement: frequencies within ``freq_tol`` relative; real parts (and drift rates)
        within ``rate_tol`` relative, or within ``1e-3 |lambda|`` when the real part is
        smaller than that (a real part that small is not resolved by a fit over a few
        periods).
    rtol : float
        Integration tolerance.
    method : str

    Returns
    -------
    ConfirmReport

    Raises
    ------
    ParameterError
        A bad argument.
    SimulationError
        A simulation stopped before the end of its span (see
        :attr:`SimulationResult.status <gyricstab.analysis.simresult.SimulationResult>`);
        the message names the mode, the partial motion is the error's ``result``.

    Examples
    --------
    >>> import gyricstab as gs
    >>> rep = confirm(gs.plate_antenna(length=120.0, width=80.0), periods=4)
    >>> [r["label"] for r in rep.rows]
    ['yaw', 'pitch', 'roll']
    >>> rep.agree
    True
    """
    if modes not in ("attitude", "all"):
        raise ParameterError("modes", modes, "'attitude' or 'all'")
    if not (isinstance(amplitude, int | float) and amplitude > 0):
        raise ParameterError("amplitude", amplitude, "a positive number")
    n = system.orbit.mean_motion
    period = 2.0 * math.pi / n
    lin = linearize(system)
    all_modes = linear_modes(system, lin)
    s_max = float(np.array([m.eigenvalue for m in all_modes]).real.max())
    rows, results = [], []
    for m in _modes_to_confirm(all_modes, modes, n):
        T = _span(m, orbits, period, periods, growth, s_max, amplitude, n)
        w_lin = abs(m.eigenvalue.imag)
        per_period = 2.0 * math.pi / w_lin if w_lin > 0 else T
        samples = int(max(400, 40 * T / per_period))
        res = simulate(system, duration=T, mode=m.index, amplitude=amplitude, rtol=rtol,
                       method=method, t_eval=np.linspace(0.0, T, samples))
        if not res.success:  # a fit of part of the response would compare nothing
            err = SimulationError(f"mode {m.index} ({m.label}): {res.message}")
            err.result = res
            raise err
        results.append(res)
        rows.append(_compare(m, res, T, period, amplitude, n, freq_tol, rate_tol))
    return ConfirmReport(rows=rows, orbit_rate=n, amplitude=amplitude,
                         linear_verdict=assess(lin).verdict,
                         system_name=system.name, results=results)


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


def _span(m, orbits, period: float, periods: float, growth: float, s_max: float,
          amplitude: float, n: float) -> float:
    """The simulated span [s] for mode m (see :func:`confirm`'s ``orbits``)."""
    s_lin, w_lin = m.eigenvalue.real, abs(m.eigenvalue.imag)
    if orbits is not None:
        T = float(orbits) * period
    elif m.is_drift or abs(m.eigenvalue) < 1e-7 * n:
        T = period
    else:
        spans = []
        if w_lin > 0:
            spans.append(periods * 2.0 * math.pi / w_lin)
        if s_lin > 0:
            spans.append(math.log(growth) / s_lin)
        elif s_lin < 0:
            spans.append(math.log(1e3) / -s_lin)
        T = min(spans)
    # a faster-growing (or slower-decaying) mode, excited at second order in the
    # amplitude, must stay below 1 % of this one: e^((s_max - s) T) amplitude <= 0.01
    gap = s_max - s_lin
    if orbits is None and gap > 1e-9 * n and amplitude < 0.01:
        T = min(T, math.log(0.01 / amplitude) / gap)
    return T


def _compare(m, res, T: float, period: float, amplitude: float, n: float, freq_tol: float,
             rate_tol: float) -> dict:
    """One row of the report: mode m's linear prediction against the fit of ``res``."""
    nan = float("nan")
    s_lin, w_lin = m.eigenvalue.real, abs(m.eigenvalue.imag)
    size = abs(m.eigenvalue)
    zero = size < 1e-7 * n
    d = res.perturbation()
    cols = slice(0, 3) if m.is_attitude else slice(3, 9)
    row = {"mode": m.index, "label": m.label, "linear_freq": w_lin, "linear_real": s_lin,
           "nonlinear_freq": nan, "nonlinear_real": nan, "freq_rel_diff": nan,
           "real_rel_diff": nan, "linear_drift": nan, "nonlinear_drift": nan,
           "drift_rel_diff": nan, "fit_residual": nan, "span_orbits": T / period,
           "resolved": True}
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
    elif w_lin > 1e-7 * n and T * w_lin < 2.0 * math.pi:
        # less than one period before a faster-growing mode swamps it: not resolvable
        row["resolved"] = False
        row["agree"] = None
    else:
        s_nl, w_nl, resid = _fit_oscillation(res.t, d[:, cols], real=(w_lin < 1e-7 * n))
        floor = 1e-3 * size
        row.update(nonlinear_freq=w_nl, nonlinear_real=s_nl, fit_residual=resid)
        row["freq_rel_diff"] = abs(w_nl - w_lin) / w_lin if w_lin > 0 else nan
        row["real_rel_diff"] = abs(s_nl - s_lin) / max(abs(s_lin), floor)
        ok_f = w_lin == 0.0 or row["freq_rel_diff"] <= freq_tol
        row["agree"] = bool(ok_f and row["real_rel_diff"] <= rate_tol)
    return row
