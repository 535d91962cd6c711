"""The result of a nonlinear simulation: :class:`SimulationResult`.

The motion :func:`gyricstab.analysis.simulate.simulate` computed (states, coordinates,
tensions, slack intervals, the Jacobi integral), how the integration ended (``success``,
``status``, ``message``, as in scipy's ``OdeResult``), and its views: one state by name,
the departure from equilibrium, a DataFrame or CSV file, a chart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from .linearize import COORDINATES
from .statespace import STATE_NAMES

__all__ = ["SimulationResult", "motion_columns"]


@dataclass
class SimulationResult:
    """The motion computed by :func:`simulate`.

    Attributes
    ----------
    system : TetheredSystem
    t : ndarray (N,)
        Time [s] (t = 0 at periapsis on an eccentric orbit).
    Y : ndarray (N, 18)
        States ``(w_R, p1', p2', theta, p1, p2)`` (see :mod:`gyricstab.core.dynamics`).
    q, qdot : ndarray (N, 9)
        Coordinates ``theta1`` to ``p2_z`` [rad, m] and their rates [rad/s, m/s].
    tensions : ndarray (N, n_tethers)
        Tether tensions [N], in the order of ``system.tethers``.
    tether_names : tuple of str
    slack_intervals : dict
        For each tether that went slack, a list of ``(t_slack, t_taut)`` [s]; ``t_taut`` is
        ``None`` if it was still slack at the end.
    transitions : list of (float, str, str)
        Every located slack/taut switch: ``(t [s], tether, "slack" | "taut")``.
    jacobi : ndarray (N,)
        Jacobi integral [J] (NaN on an eccentric orbit, where it is not an integral).
    equilibrium : Equilibrium
    initial_perturbation : ndarray (18,)
        The perturbation (dq, dq') added to the equilibrium at t = 0.
    nfev, njev : int
        Right-hand-side and Jacobian evaluations.
    wall_time : float
        Seconds spent integrating.
    method : str
    meta : dict
        Free-form notes (empty unless a caller adds some).
    success : bool
        Whether the integration reached the end of the time span (``status == 0``).
    status : int
        How it ended, as in scipy's ``OdeResult``:

        * ``0``: it reached the end of the time span;
        * ``1``: a stop event: ``|theta2|`` reached the Euler-angle limit (the 1-2-3
          angles are singular at 90 deg);
        * ``2``: more slack/taut transitions than allowed (the tethers chatter);
        * ``3``: more right-hand-side evaluations than allowed (``max_evaluations``: a
          start far beyond small motion);
        * ``-1``: the integrator failed (e.g. its step size fell below its limit).

        On a stop (status != 0) the arrays hold the motion up to the stop (for status 3,
        up to the last tether switch, or the start).
    message : str
        What happened, with the time of a stop.

    Examples
    --------
    >>> import gyricstab as gs
    >>> res = gs.simulate(gs.plate_antenna(), orbits=0.25, initial={"theta2": 1e-3},
    ...                   samples_per_orbit=20)
    >>> res
    SimulationResult('plate antenna', 0.25 orbits, 6 samples, 0 slack interval(s), method=Radau)
    >>> res.success, res.status, res.message
    (True, 0, 'reached the end of the time span')
    >>> res.q.shape, res.perturbation().shape, float(res.state("theta2")[0])
    ((6, 9), (6, 18), 0.001)
    >>> res.to_pandas().columns[:3].tolist()
    ['time_s', 'orbits', 'theta1']

    A tumble stops at the Euler-angle limit, with the motion up to there:

    >>> tumble = gs.simulate(gs.plate_antenna(), orbits=1.0, initial={"theta2_dot": 3.0})
    >>> tumble.success, tumble.status
    (False, 1)
    >>> tumble.message.split(":")[0]
    'theta2 reached 89 deg at t = 0.5... s (0.09... orbits)'
    """

    system: object
    t: np.ndarray
    Y: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    tensions: np.ndarray
    tether_names: tuple[str, ...]
    slack_intervals: dict
    transitions: list
    jacobi: np.ndarray
    equilibrium: object
    initial_perturbation: np.ndarray
    nfev: int = 0
    njev: int = 0
    wall_time: float = 0.0
    method: str = "Radau"
    meta: dict = field(default_factory=dict)
    success: bool = True
    status: int = 0
    message: str = "reached the end of the time span"

    @property
    def orbit_rate(self) -> float:
        """w_c [rad/s]."""
        return self.system.orbit.mean_motion

    @property
    def orbits(self) -> np.ndarray:
        """Time in orbits (t w_c / 2 pi)."""
        return self.t * self.orbit_rate / (2.0 * math.pi)

    @property
    def euler(self) -> np.ndarray:
        """1-2-3 Euler angles theta1..3 of F_R relative to F_O [rad], (N, 3)."""
        return self.q[:, 0:3]

    def state(self, name: str) -> np.ndarray:
        """One coordinate or rate by its name (``"theta2"``, ``"p1_x_dot"``, ...).

        Positions are absolute (equilibrium included); see :meth:`perturbation`.
        """
        try:
            k = STATE_NAMES.index(name)
        except ValueError:
            raise ParameterError("name", name, f"one of {', '.join(STATE_NAMES)}") from None
        return self.q[:, k] if k < 9 else self.qdot[:, k - 9]

    def perturbation(self) -> np.ndarray:
        """(N, 18) departure (dq, dq') from the equilibrium, in the coordinates of the linear
        model (about a tilted equilibrium: relative to it, in the frame F_R' that is F_O
        there, :func:`gyricstab.core.eq54.relative_state`)."""
        attitude = np.asarray(getattr(self.equilibrium, "attitude", np.zeros(3)), dtype=float)
        if attitude.any():
            from ..core.eq54 import relative_state

            nu_dot = np.full(len(self.t), self.orbit_rate)
            if self.system.orbit.eccentricity != 0.0:
                from ..core.dynamics import EquationsOfMotion

                eom = EquationsOfMotion(self.system)
                nu_dot = np.array([eom.orbit_state(t)[1] for t in self.t])
            return relative_state(attitude, self.equilibrium.positions, self.Y, nu_dot)
        q0 = np.concatenate([np.zeros(3), self.equilibrium.p1, self.equilibrium.p2])
        return np.concatenate([self.q - q0, self.qdot], 1)

    def tension(self, name: str) -> np.ndarray:
        """Tension history [N] of the tether called ``name``."""
        try:
            return self.tensions[:, self.tether_names.index(name)]
        except ValueError:
            raise ParameterError("tether", name, f"one of {', '.join(self.tether_names)}") \
                from None

    def to_pandas(self):
        """The history as a DataFrame, one row per sample.

        Columns ``time_s``, ``orbits``, the coordinates ``theta1`` to ``p2_z``, their rates
        ``theta1_dot`` to ``p2_z_dot``, ``tension_<tether>`` for each tether and ``jacobi``
        (SI units: s, rad, m, rad/s, m/s, N, J).
        """
        import pandas as pd

        data = {"time_s": self.t, "orbits": self.orbits,
                **motion_columns(self.q, self.qdot, self.tether_names, self.tensions),
                "jacobi": self.jacobi}
        return pd.DataFrame(data)

    def summary(self) -> dict:
        """What ``gyricstab simulate`` reports, JSON-ready: span, cost, how it ended, the
        peak attitude angles, the smallest tension and the slack intervals (in orbits).

        Examples
        --------
        >>> import gyricstab as gs
        >>> res = gs.simulate(gs.plate_antenna(), orbits=0.25, initial={"theta1": 1e-3},
        ...                   samples_per_orbit=20)
        >>> s = res.summary()
        >>> s["success"], s["orbits"], round(s["peak_deg"]["theta1"], 4), s["slack_orbits"]
        (True, 0.25, 0.0573, {})
        """
        n = len(self.t)
        peak = np.degrees(np.abs(self.euler).max(0)) if n else np.full(3, math.nan)
        period = 2.0 * math.pi / self.orbit_rate

        def finite(x) -> float | None:
            x = float(x)
            return x if math.isfinite(x) else None

        return {
            "system": self.system.name,
            "orbits": finite(self.orbits[-1]) if n else 0.0,
            "samples": n,
            "method": self.method,
            "nfev": int(self.nfev),
            "wall_time_s": float(self.wall_time),
            "success": bool(self.success),
            "status": int(self.status),
            "message": self.message,
            "peak_deg": {f"theta{k + 1}": finite(peak[k]) for k in range(3)},
            "min_tension_N": finite(self.tensions.min()) if self.tensions.size else None,
            "slack_orbits": {name: [[a / period, None if b is None else b / period]
                                    for a, b in spans]
                             for name, spans in self.slack_intervals.items()},
        }

    def to_csv(self, path) -> None:
        """Write :meth:`to_pandas` to a CSV file."""
        self.to_pandas().to_csv(path, index=False)

    def plot(self, fig=None, ax=None):
        """Attitude angles, end-mass offsets and tensions against time in orbits.

        The six end-mass offsets and the tether tensions are drawn as stacked traces, each
        about its own baseline and named at it, so that traces which coincide (the
        symmetric motions of two end masses, the equal tensions of a symmetric design) stay
        apart: one scale per panel, the spacing in its axis label.  Tensions are drawn as
        their change from the first sample; the baseline label gives that first value.

        Parameters
        ----------
        fig : matplotlib Figure, optional
            Drawn into (three stacked axes are added) unless ``ax`` is given.
        ax : sequence of 3 Axes, optional

        Returns
        -------
        ndarray of Axes (3,)

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import gyricstab as gs
        >>> sim = gs.simulate(gs.plate_antenna(length=120.0, width=80.0), orbits=0.2,
        ...                   initial={"theta1": 1e-3})
        >>> from matplotlib.figure import Figure  # not pyplot: nothing left open
        >>> ax = sim.plot(fig=Figure(figsize=(10.0, 10.0), layout="constrained"))
        >>> [t.get_text() for t in ax[1].get_yticklabels()]
        ['p1_x', 'p1_y', 'p1_z', 'p2_x', 'p2_y', 'p2_z']
        >>> ticks = [t.get_text() for t in ax[2].get_yticklabels()]
        >>> len(ticks) == len(sim.tether_names), ticks[0].startswith("body-P1#0 (")
        (True, True)
        """
        if ax is None:
            if fig is None:
                import matplotlib.pyplot as plt

                fig = plt.figure(figsize=(10.0, 10.0), layout="constrained")
            ax = fig.subplots(3, 1, sharex=True, height_ratios=(1.0, 1.4, 1.6))
        ax = np.asarray(ax).ravel()
        x = self.orbits
        for k, name in enumerate(("theta1 (roll)", "theta2 (pitch)", "theta3 (yaw)")):
            ax[0].plot(x, np.degrees(self.q[:, k]), label=name, lw=1.4)
        ax[0].set_ylabel("attitude [deg]")
        d = self.perturbation()[:, 3:9]
        step = _stack(ax[1], x, d, list(COORDINATES[3:]))
        ax[1].set_ylabel(f"end-mass offset from equilibrium\n(traces {step:.3g} m apart)")
        T = np.asarray(self.tensions, dtype=float)
        if T.size:
            names = [f"{n} ({T[0, k]:.6g} N)" for k, n in enumerate(self.tether_names)]
            step = _stack(ax[2], x, T - T[:1], names)
            ax[2].set_ylabel(f"tension change from t = 0 [N]\n(traces {step:.3g} N apart)")
        else:
            ax[2].set_ylabel("tension [N]")
        ax[2].set_xlabel("time [orbits]")
        for a in ax:
            a.grid(True, alpha=0.3)
        ax[0].legend(fontsize="medium", loc="upper left", bbox_to_anchor=(1.01, 1.0),
                     borderaxespad=0.0, frameon=False)
        return ax

    def __repr__(self) -> str:
        nslack = sum(len(v) for v in self.slack_intervals.values())
        span = f"{self.orbits[-1]:.4g}" if len(self.t) else "0"
        stop = "" if self.success else f", stopped: status {self.status}"
        return (f"SimulationResult({self.system.name!r}, {span} orbits, "
                f"{len(self.t)} samples, {nslack} slack interval(s), method={self.method}{stop})")


def _stack(ax, x, Y, names) -> float:
    """Draw the columns of ``Y`` as traces stacked bottom-up, the first at the top, each
    about its own baseline named on the y axis; returns the spacing of the baselines."""
    import matplotlib

    Y = np.asarray(Y, dtype=float)
    spread = np.nanmax(np.abs(Y)) if Y.size and np.isfinite(Y).any() else 0.0
    step = 2.4 * spread if spread > 0 else 1.0
    colors = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    n = Y.shape[1]
    base = step * (n - 1 - np.arange(n))
    for k in range(n):
        ax.axhline(base[k], color="0.8", lw=0.6, zorder=0)
        ax.plot(x, base[k] + Y[:, k], lw=1.0, color=colors[k % len(colors)])
    ax.set_yticks(base, names)
    for k, t in enumerate(ax.get_yticklabels()):
        t.set_color(colors[k % len(colors)])
    ax.set_ylim(base[-1] - 0.6 * step, base[0] + 0.6 * step)
    return step


def motion_columns(q, qdot, tether_names, tensions) -> dict:
    """The columns of a motion's table: the coordinates, their rates ``<name>_dot`` and
    ``tension_<tether>``, from arrays of shape (samples, 9), (samples, 9), (samples, n).

    >>> import numpy as np
    >>> cols = motion_columns(np.zeros((2, 9)), np.ones((2, 9)), ["a"], np.full((2, 1), 5.0))
    >>> list(cols)[:2], list(cols)[9], cols["tension_a"].tolist()
    (['theta1', 'theta2'], 'theta1_dot', [5.0, 5.0])
    """
    data = {name: q[:, k] for k, name in enumerate(COORDINATES)}
    data.update({f"{name}_dot": qdot[:, k] for k, name in enumerate(COORDINATES)})
    data.update({f"tension_{name}": tensions[:, k] for k, name in enumerate(tether_names)})
    return data
