"""Stability of one stationary damped gyric system: :func:`assess` and its report.

For ``M q'' + (G + D) q' + K q = 0`` with ``M > 0``, ``G = -G^T``, ``D >= 0``, ``K = K^T``
(Thomson, Tait, Chetaev; Kelvin–Tait–Chetaev; see Hughes, *Spacecraft Attitude Dynamics*,
Appendix A; Zajac; Walker 1991) :func:`assess` returns a :class:`StabilityReport`: the verdict,
the theorem that decided it, and a cross-check against the eigenvalues.

How: the system is mass-normalized and its dense spectrum resolved with the conventions of
:mod:`gyricstab.theory.spectral`; the undamped problem's structure (eigenspaces, Krein
signatures, pervasiveness, first-order growth rates) comes from
:mod:`gyricstab.theory.undamped`; each dense eigenvalue is matched to its undamped estimate
and reported as a :class:`~gyricstab.theory.modes.Mode`; the theorem registry
(:mod:`gyricstab.theory.theorems`) gives the theorem, its verdict and its reason.  Where a
dense real part is below its resolution the first-order value is reported
(``growth_source = "perturbation"``), or exactly 0 where the structure keeps the eigenvalue
on the axis (``"structure"``).  ``G`` or ``D`` is treated as *absent* only when it is exactly
zero: weak damping is still damping.  Where double precision limited the verdict or its
numbers the report says what did (``precision_limited``, ``precision_note``; docs/accuracy.md).

Examples
--------
>>> import numpy as np
>>> from gyricstab.theory.gyric import GyricSystem, real_matrix
>>> from gyricstab.theory.stability import assess
>>> J = np.array([[0.0, 1.0], [-1.0, 0.0]])
>>> r = assess(GyricSystem(np.eye(2), 5.0 * J, np.zeros((2, 2)), np.diag([-1.0, -2.0])))
>>> r.verdict, r.theorem, r.consistent
('stable', 'gyroscopic_stabilization', True)
>>> [m.krein for m in r.modes]
[-1, 1]
>>> r2 = assess(GyricSystem(np.eye(2), 5.0 * J, 0.01 * np.eye(2), np.diag([-1.0, -2.0])))
>>> r2.verdict, r2.theorem, r2.damping_pervasive
('unstable', 'thomson_tait_chetaev_pervasive', True)
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from gyricstab.theory.gyric import GyricSystem, real_matrix
from gyricstab.theory.modes import MODE_FIELDS, build_modes, to_jsonable
from gyricstab.theory.spectral import (
    ZERO_RTOL,
    cross_check_bounds,
    inertia_counts,
    mass_normalize,
    spectrum_precision,
)
from gyricstab.theory.spectrum import SOURCES, analyse_stack
from gyricstab.theory.theorems import Facts, disagreement, theorem_by_id

from ..core.arrays import inertia_ratios
from ..errors import ParameterError
from ..model.system import TetheredSystem
from ..model.values import positive_number

__all__ = [
    "StabilityReport",
    "StabilityWarning",
    "assess",
    "inertia",
    "is_positive_definite",
]

_EPS = np.finfo(float).eps


class StabilityWarning(UserWarning):
    """The verdict of a theorem and that of the eigenvalues disagree beyond resolution.

    Examples
    --------
    >>> import warnings
    >>> import gyricstab as gs
    >>> lin = gs.linearize(gs.plate_antenna(length=120.0, width=80.0))
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("error", gs.StabilityWarning)  # a disagreement would raise
    ...     gs.assess(lin).consistent
    True
    """


def _check_rtol(rtol) -> None:
    positive_number("rtol", rtol, "-")  # a safety factor: nan passed every test


def inertia(matrices, rtol: float = ZERO_RTOL) -> np.ndarray:
    """Inertia ``(n_pos, n_zero, n_neg)`` of symmetric matrices, for stacks ``(..., n, n)``.

    An eigenvalue counts as zero when ``|mu| <= rtol * n * eps * max|eig|``
    (:func:`gyricstab.theory.spectral.zero_tolerance`).

    Examples
    --------
    >>> inertia(np.diag([2.0, 0.0, -1.0])).tolist()
    [1, 1, 1]
    >>> inertia(np.stack([np.eye(2), -np.eye(2), np.diag([1.0, 1e-17])])).tolist()
    [[2, 0, 0], [0, 0, 2], [1, 1, 0]]
    """
    _check_rtol(rtol)
    S = real_matrix("matrices", matrices, stack=True)
    return np.stack(inertia_counts(np.linalg.eigvalsh(S), rtol), axis=-1)


def is_positive_definite(matrices, rtol: float = ZERO_RTOL):
    """Fast positive-definiteness test by Cholesky, for one matrix or a stack.

    Factorizes ``S - tau I`` with ``tau = rtol * n * eps * ||S||_F`` (an upper bound of the
    inertia tolerance), so a matrix that is positive definite only by rounding is rejected.

    Returns
    -------
    bool or numpy.ndarray of bool

    Examples
    --------
    >>> is_positive_definite(np.diag([1.0, 2.0])), is_positive_definite(np.diag([1.0, 1e-17]))
    (True, False)
    >>> is_positive_definite(np.stack([np.eye(2), -np.eye(2)])).tolist()
    [True, False]
    """
    _check_rtol(rtol)
    S = real_matrix("matrices", matrices, stack=True)
    n = S.shape[-1]
    tau = rtol * n * _EPS * np.linalg.norm(S, axis=(-2, -1))
    shifted = S - tau[..., None, None] * np.eye(n)
    try:
        np.linalg.cholesky(shifted)
        ok = np.ones(S.shape[:-2], dtype=bool)
    except np.linalg.LinAlgError:
        flat = shifted.reshape(-1, n, n)
        ok = np.empty(flat.shape[0], dtype=bool)
        for i, s in enumerate(flat):
            try:
                np.linalg.cholesky(s)
                ok[i] = True
            except np.linalg.LinAlgError:
                ok[i] = False
        ok = ok.reshape(S.shape[:-2])
    return bool(ok) if ok.ndim == 0 else ok


@dataclass(frozen=True)
class StabilityReport:
    """Result of :func:`assess`.

    Attributes
    ----------
    verdict : str
        One of :data:`~gyricstab.theory.theorems.VERDICTS`.
    theorem : str
        Key of :data:`~gyricstab.theory.theorems.THEOREMS`: the rule that decided.
    reason : str
        One or two sentences saying why.
    inertia : dict
        ``{"mass": (p, z, n), "stiffness": ..., "damping": ...}``.
    damping_pervasive : bool
    pervasive_margin : float
        ``min sigma_min(Dm V) / noise`` over the undamped eigenspaces (0 without damping).
    max_real : float
        Largest growth rate as reported per mode [rad/s].
    consistent : bool
        The theorem's verdict agrees with the eigenvalues' (always True when the eigenvalues
        decide).
    eigenvalue_verdict : str
        The verdict the eigenvalues alone give.
    theorem_verdict : str
        The theorem's verdict (``""`` when it does not decide).
    n_unstable : int
        Number of eigenvalues with growth rate > 0.
    strongly_stable : bool or None
        For a stable undamped problem: strongly stable (None if the undamped problem is not
        stable).
    krein_margin : float or None
        Smallest relative gap between undamped frequencies of opposite Krein signature.
    modes : list of Mode
        Sorted by frequency.
    eigenvalues : numpy.ndarray
        Dense eigenvalues of the state matrix [rad/s].
    coordinates : tuple of str
    orbit_rate, k1, k3 : float or None
        Orbit rate ``w_c`` [rad/s] and the rigid-body gravity-gradient parameters
        ``k1 = (I2 - I3)/I1``, ``k3 = (I2 - I1)/I3`` of the system inertia, when the model has
        them.
    precision_limited : bool
        Double precision limited the verdict or its numbers (see ``precision_note``).
    precision_note : str
        What limited it (``""`` if nothing): stiffness eigenvalues counted as zero above the
        eigensolver's rounding, eigenvalues not resolved even in modulus, real parts below
        resolution with no estimate, a non-finite damping ratio, a pervasive margin within
        rounding noise (:func:`gyricstab.theory.spectral.precision_notes`).

    Examples
    --------
    >>> import gyricstab as gs
    >>> report = gs.assess(gs.linearize(gs.plate_antenna()))    # the square antenna
    >>> report.verdict, report.theorem, report.inertia["stiffness"]
    ('drift', 'eigenvalues', (8, 1, 0))
    >>> report.k3, report.damping_pervasive
    (0.0, False)
    >>> report.to_pandas()["label"].tolist()[:4]
    ['yaw', 'yaw', 'pitch', 'roll']
    """

    verdict: str
    theorem: str
    reason: str
    inertia: dict
    damping_pervasive: bool
    pervasive_margin: float
    max_real: float
    consistent: bool
    eigenvalue_verdict: str
    theorem_verdict: str
    n_unstable: int
    strongly_stable: bool | None
    krein_margin: float | None
    modes: list
    eigenvalues: np.ndarray
    coordinates: tuple
    orbit_rate: float | None = None
    k1: float | None = None
    k3: float | None = None
    precision_limited: bool = False
    precision_note: str = ""

    @property
    def efold_orbits(self) -> float | None:
        """The slowest e-folding time in orbit periods, ``1 / (-max Re) / (2 pi / w_c)``.

        How long the least damped motion takes to fall by a factor e: a verdict
        "asymptotically stable" with an e-folding time of 1e12 orbits holds mathematically
        and means nothing physically (docs/limits.md).  ``inf`` where the largest real part
        is not negative; None without an orbit rate.

        Examples
        --------
        >>> import gyricstab as gs
        >>> r = gs.assess(gs.linearize(gs.plate_antenna(length=120.0, width=80.0)))
        >>> bool(abs(r.efold_orbits * (2 * 3.141592653589793 / r.orbit_rate) * -r.max_real
        ...          - 1) < 1e-12)
        True
        """
        if not self.orbit_rate:
            return None
        if not self.max_real < 0:
            return float("inf")
        return float(self.orbit_rate / (2 * np.pi * -self.max_real))

    def to_dict(self) -> dict:
        """JSON-safe dict: plain floats, str, lists; complex numbers as ``[re, im]``."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "modes"}
        out["efold_orbits"] = self.efold_orbits
        out["inertia"] = {k: list(v) for k, v in self.inertia.items()}
        out = to_jsonable(out)
        out["modes"] = [m.to_dict() for m in self.modes]
        return out

    def plot(self, ax=None):
        """Damping ratio against frequency of the oscillating modes, coloured by label.

        Both axes logarithmic (frequencies in units of w_c when the orbit rate is known), so
        that damping ratios of 1e-12 and 1e-1 both show.  Modes that cannot be drawn there
        (not oscillating, not decaying: drift, unstable, undamped) are listed in the title.
        Returns the Axes.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import gyricstab as gs
        >>> ax = gs.assess(gs.linearize(gs.plate_antenna(length=120.0, width=80.0))).plot()
        >>> ax.get_xlabel(), ax.get_yscale()
        ('frequency / w_c', 'log')
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7.5, 4.5), layout="constrained")
        unit = self.orbit_rate or 1.0
        colors: dict[str, str] = {}
        other = []
        for m in self.modes:
            if m.frequency > 0 and m.damping_ratio > 0:
                new = m.label not in colors
                color = colors.setdefault(m.label, f"C{len(colors) % 10}")
                ax.plot(m.frequency / unit, m.damping_ratio, "o", color=color,
                        label=m.label if new else None)
            else:
                kind = ("growing" if m.growth_rate > 0 else "drift" if m.defective
                        else "undamped" if m.frequency > 0 else "static")
                other.append(f"{m.label} ({kind})")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("frequency / w_c" if self.orbit_rate else "frequency [rad/s]")
        ax.set_ylabel("damping ratio zeta")
        title = f"{self.verdict} ({self.theorem})"
        if other:
            title += "\nnot shown: " + ", ".join(sorted(set(other)))
        ax.set_title(title, fontsize="medium")
        if colors:
            ax.legend(fontsize=9, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.grid(True, which="both", alpha=0.3)
        return ax

    def to_pandas(self):
        """One row a mode (pandas is imported here, not by the module)."""
        import pandas as pd

        columns = [k for k in MODE_FIELDS if k != "participation"]
        rows = []
        for m in self.modes:
            rows.append({k: getattr(m, k) for k in columns})
        return pd.DataFrame(rows, columns=columns)

    def __str__(self) -> str:
        inert = "; ".join(f"{k} {v[0]} / {v[1]} / {v[2]}" for k, v in self.inertia.items())
        lines = [
            f"verdict: {self.verdict}  (theorem: {self.theorem})",
            f"reason: {self.reason}",
            f"inertia (positive / zero / negative eigenvalues): {inert}",
            f"damping pervasive: {self.damping_pervasive}   max Re: {self.max_real:.6g} rad/s"
            + (f" = {self.max_real / self.orbit_rate:.6g} w_c" if self.orbit_rate else ""),
        ]
        if self.efold_orbits is not None and self.max_real < 0:
            lines.append(f"slowest decay: e-folding time {self.efold_orbits:.3g} orbits")
        if not self.consistent:
            lines.append(f"WARNING: theorem says {self.theorem_verdict!r}, eigenvalues say "
                         f"{self.eigenvalue_verdict!r}")
        if self.precision_limited:
            lines.append(f"PRECISION-LIMITED: {self.precision_note}")
        if self.strongly_stable is not None:
            lines.append(f"undamped problem strongly stable: {self.strongly_stable}")
        if self.k1 is not None:
            lines.append(f"rigid-equivalent k1 = {self.k1:.6g}, k3 = {self.k3:.6g}")
        wc = self.orbit_rate
        head = f"{'#':>3} {'freq [rad/s]':>13}" + (f" {'freq/w_c':>10}" if wc else "") + \
            f" {'Re [rad/s]':>12} {'zeta':>11} {'log dec':>10} {'src':>12} {'krein':>5}  label"
        lines.append(head)
        for i, m in enumerate(self.modes):
            kr = "" if m.krein is None else f"{m.krein:+d}"
            row = f"{i:>3} {m.frequency:>13.6g}"
            if wc:
                row += f" {m.frequency_wc:>10.5g}"
            row += (f" {m.growth_rate:>12.4e} {m.damping_ratio:>11.4e} {m.log_decrement:>10.3e}"
                    f" {m.growth_source:>12} {kr:>5}  {m.label}"
                    + (" (drift)" if m.defective else ""))
            lines.append(row)
        return "\n".join(lines)


# --------------------------------------------------------------------------------------
# the analysis
# --------------------------------------------------------------------------------------
def assess(model, *, rtol: float = ZERO_RTOL) -> StabilityReport:
    """Stability verdict, reasons and modes of a gyric system.

    Parameters
    ----------
    model : GyricSystem or object with ``.to_gyric()``
        If it also has ``orbit_rate`` (w_c, rad/s) and ``system_inertia`` (3x3), the report
        adds frequencies in units of w_c and the rigid-body parameters k1, k3.
    rtol : float, optional
        Safety factor of the inertia zero tolerance (see :mod:`gyricstab.theory.spectral`).

    Returns
    -------
    StabilityReport

    Warns
    -----
    StabilityWarning
        When the theorem's verdict and the eigenvalues' disagree (``consistent = False``); the
        report then keeps the theorem's verdict and shows both.

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.theory.gyric import GyricSystem, real_matrix
    >>> r = assess(GyricSystem(np.eye(1), np.zeros((1, 1)), [[2e-12]], [[1e8]]))
    >>> r.verdict, r.theorem, r.modes[0].growth_source
    ('asymptotically_stable', 'kelvin_tait_chetaev', 'perturbation')
    >>> round(r.modes[0].growth_rate, 20), round(r.modes[0].frequency, 6)
    (-1e-12, 10000.0)
    """
    _check_rtol(rtol)
    sysg, orbit_rate, sys_inertia = _gyric_of(model)
    n = sysg.n
    nm = mass_normalize(sysg.mass, sysg.gyric, sysg.damping, sysg.stiffness)
    Km, Gm, Dm = nm.stiffness, nm.gyric, nm.damping
    damping_zero = not np.any(sysg.damping)
    s = analyse_stack(Km[None], Gm[None], Dm[None], rtol,
                      gyric_zero=np.array([not np.any(sysg.gyric)]),
                      damping_zero=np.array([damping_zero]),
                      physical=(nm.inverse_factor[None], sysg.damping[None]))
    inert = {
        "mass": tuple(int(x) for x in inertia(sysg.mass, rtol)),
        "stiffness": (int(s.n_pos[0]), int(s.n_zero[0]), int(s.n_neg[0])),
        "damping": tuple(int(x) for x in inertia(Dm, rtol)),
    }
    und = s.undamped.analysis(0)
    facts = Facts(n_neg=inert["stiffness"][2], n_zero=inert["stiffness"][1],
                  gyric_zero=bool(s.gyric_zero[0]), damping_zero=damping_zero,
                  pervasive=bool(und.pervasive))
    w, X, res, growth = s.eigenvalues[0], s.vectors[0], s.resolution[0], s.growth[0]
    if not np.any(w.imag):  # numpy.linalg.eig of this one matrix: real eigenvalues, vectors
        w, X = w.real, X.real
    ev_verdict = str(s.eigenvalue_verdict[0])
    n_unstable = int(s.n_unstable[0])
    theorem, th_verdict = str(s.theorem[0]), str(s.theorem_verdict[0])
    decides = theorem_by_id(theorem)
    consistent = bool(s.consistent[0])
    verdict = str(s.verdict[0])

    # modes: one row per conjugate pair (Im > 0) or real eigenvalue
    modes = build_modes(
        w, nm.inverse_factor.T @ X[:n, :], sysg.mass, sysg.coordinates, growth=growth,
        resolution=res, growth_source=[SOURCES[k] for k in s.source[0].tolist()],
        perturbation=[None if x != x else x for x in s.perturbation[0].tolist()],
        agrees=[None if a < 0 else bool(a) for a in s.agrees[0].tolist()],
        on_axis=s.on_axis[0], defective=s.defective[0],
        krein=[k or None for k in s.krein[0].tolist()], orbit_rate=orbit_rate)
    k1, k3 = _rigid_parameters(sys_inertia)

    reason = decides.reason(facts, verdict, modes)
    if not consistent:  # a disagreement beyond resolution (docs/accuracy.md): say how
        cc = cross_check_bounds(s.eigenvalues[0], res, growth, s.source[0] == 0,
                                s.on_axis[0], s.defective[0],
                                unresolved=s.source[0] == SOURCES.index("unresolved"))
        roots = None if decides.unstable_roots is None else decides.unstable_roots(facts)
        msg = disagreement(theorem, th_verdict, roots, ev_verdict, int(cc.n_sure[()]),
                           int(cc.n_possible[()]),
                           any(str(v) == th_verdict for v in cc.verdicts)) + (
            "; check the matrices and the tolerances")
        reason += " INCONSISTENT: " + msg + "."
        warnings.warn(msg, StabilityWarning, stacklevel=2)

    limited, note = spectrum_precision(
        s.stiffness_eigenvalues, rtol, s.eigenvalues, s.resolution, s.growth,
        s.source == SOURCES.index("structure"), s.source == SOURCES.index("unresolved"),
        [und.margin], [not damping_zero])
    return StabilityReport(
        verdict=verdict, theorem=theorem, reason=reason, inertia=inert,
        damping_pervasive=facts.pervasive, pervasive_margin=float(und.margin),
        max_real=float(np.max(growth)), consistent=bool(consistent),
        eigenvalue_verdict=ev_verdict, theorem_verdict=th_verdict, n_unstable=n_unstable,
        strongly_stable=und.strongly, krein_margin=und.krein_margin, modes=modes,
        eigenvalues=w, coordinates=sysg.coordinates, orbit_rate=orbit_rate, k1=k1, k3=k3,
        precision_limited=bool(limited[0]), precision_note=str(note[0]),
    )


def _gyric_of(model) -> tuple[GyricSystem, float | None, np.ndarray | None]:
    """The model's GyricSystem, orbit rate and system inertia (the last two if it has them)."""
    if isinstance(model, TetheredSystem):
        raise ParameterError("model", f"<TetheredSystem {model.name!r}>", "a linear model: "
                             "call gs.assess(gs.linearize(system))")
    if not isinstance(model, GyricSystem) and not callable(getattr(model, "to_gyric", None)):
        raise ParameterError("model", f"<{type(model).__name__}>", "a GyricSystem or a "
                             "LinearizedSystem (gs.linearize(system))")
    sysg = model if isinstance(model, GyricSystem) else model.to_gyric()
    if not isinstance(sysg, GyricSystem):
        raise TypeError(f"model.to_gyric() returned {type(sysg).__name__}, not GyricSystem")
    orbit_rate = getattr(model, "orbit_rate", None)
    orbit_rate = float(orbit_rate) if orbit_rate is not None else None
    return sysg, orbit_rate, getattr(model, "system_inertia", None)


def _rigid_parameters(sys_inertia) -> tuple[float | None, float | None]:
    """``k1``, ``k3`` of a diagonal system inertia (or None): :func:`inertia_ratios`."""
    if sys_inertia is None:
        return None, None
    k1, k3 = inertia_ratios(sys_inertia)
    return float(k1), float(k3)
