"""The one mode type of the package: :class:`Mode`, its labels, and building modes from
eigen-data.

A :class:`Mode` is a complex-conjugate pair (``frequency >= 0``) or a real eigenvalue of a
gyric system: its frequency, damping ratio, growth rate and where the growth rate comes from,
its Krein signature, the label of its dominant coordinate and the coordinates' kinetic-energy
participation.  Optional fields carry what other views of a mode need: its position in a
spectrum (``index``), its eigenvector (``vector``), the share of its attitude coordinates
(``attitude_fraction``) and, for a drift, the eigenvector ``v`` of the Jordan chain
(``drift_vector``), so that the simulator's modes and the sweep's per-point modes can be
expressed with the same type.

* **Participation** of coordinate ``i`` in mode ``u``: its share of the mode's kinetic energy,
  ``Re(conj(u_i) (M u)_i) / (u^H M u)`` (:func:`participation`; the shares add up to 1;
  energy units, so angles and metres compare fairly).
* **Label** (:func:`coordinate_label`): the dominant coordinate's name, ``theta1`` -> roll,
  ``theta2`` -> pitch, ``theta3`` -> yaw, ``p1_x`` -> ``P1 along-track``, ``p1_y`` ->
  ``P1 cross-track``, ``p1_z`` -> ``P1 axial``, the same for ``p2``; other names unchanged.
  The oscillating modes of one spectrum get distinct labels (:func:`mode_labels`): each
  coordinate names at most one of them, chosen to maximize the total participation.

Examples
--------
>>> import numpy as np
>>> from gyricstab.theory.modes import build_modes
>>> w = np.array([-0.1 + 2j, -0.1 - 2j])
>>> U = np.array([[1.0, 1.0]], dtype=complex)
>>> (m,) = build_modes(w, U, np.eye(1), ("theta3",))
>>> m.label, m.frequency, round(m.damping_ratio, 6)
('yaw', 2.0, 0.049938)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "MODE_FIELDS",
    "Mode",
    "build_modes",
    "coordinate_label",
    "damping_ratio",
    "log_decrement",
    "mode_labels",
    "participation",
    "to_jsonable",
]

_LABELS = {"theta1": "roll", "theta2": "pitch", "theta3": "yaw"}
_AXES = {"x": "along-track", "y": "cross-track", "z": "axial"}


def coordinate_label(name: str) -> str:
    """Human label of a coordinate name.

    Examples
    --------
    >>> [coordinate_label(c) for c in ("theta3", "p1_x", "p2_z", "spin")]
    ['yaw', 'P1 along-track', 'P2 axial', 'spin']
    """
    if name in _LABELS:
        return _LABELS[name]
    if len(name) == 4 and name[0] == "p" and name[1] in "12" and name[2] == "_" \
            and name[3] in _AXES:
        return f"P{name[1]} {_AXES[name[3]]}"
    return name


def mode_labels(participation, coordinates: Sequence[str], oscillating=None) -> list[str]:
    """Labels of a spectrum's modes, no two oscillating modes alike.

    Each mode is named by its dominant coordinate (:func:`coordinate_label`), except that
    among the oscillating modes each coordinate names at most one: the labels are the
    assignment of coordinates to modes with the largest total participation
    (:func:`scipy.optimize.linear_sum_assignment`).  Two end masses moving together share
    a mode's energy almost equally, and the largest share alone would call both modes of the
    pair "P2 cross-track" and none "P1 cross-track".  Non-oscillating modes (real
    eigenvalues: an overdamped pair, a drift's Jordan chain) keep their dominant coordinate,
    since a coordinate can have several of them.

    Parameters
    ----------
    participation : array (k, n)
        Each mode's participation of each coordinate (:func:`participation`).
    coordinates : sequence of str
        The ``n`` coordinate names.
    oscillating : array (k,) of bool, optional
        Which modes oscillate (default: all).

    Returns
    -------
    list of str

    Examples
    --------
    >>> P = np.array([[0.1, 0.45, 0.45], [0.0, 0.49, 0.51], [0.9, 0.05, 0.05]])
    >>> mode_labels(P, ("theta2", "p1_y", "p2_y"))
    ['P1 cross-track', 'P2 cross-track', 'pitch']
    >>> mode_labels(P, ("theta2", "p1_y", "p2_y"), oscillating=[False, True, True])
    ['P1 cross-track', 'P2 cross-track', 'pitch']
    >>> mode_labels(P[:2], ("theta2", "p1_y", "p2_y"), oscillating=[False, False])
    ['P1 cross-track', 'P2 cross-track']
    """
    from scipy.optimize import linear_sum_assignment

    P = np.asarray(participation, dtype=float).reshape(-1, len(coordinates))
    best = np.argmax(P, axis=1) if len(P) else np.zeros(0, int)
    chosen = best.copy()
    osc = np.ones(len(P), bool) if oscillating is None else np.asarray(oscillating, bool)
    rows = np.flatnonzero(osc)
    if len(rows):
        r, c = linear_sum_assignment(-np.nan_to_num(P[rows]))
        chosen[rows[r]] = c  # more oscillating modes than coordinates: the rest keep theirs
    return [coordinate_label(coordinates[int(k)]) for k in chosen]


def to_jsonable(x):
    """A JSON-safe copy: dicts, lists, plain floats; complex as ``[re, im]``; non-finite as None.

    Examples
    --------
    >>> to_jsonable({"w": 1 + 2j, "z": float("nan"), "v": np.arange(2)})
    {'w': [1.0, 2.0], 'z': None, 'v': [0, 1]}
    """
    if isinstance(x, dict):
        return {str(k): to_jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [to_jsonable(v) for v in x.tolist()]
    if isinstance(x, (complex, np.complexfloating)):
        return [to_jsonable(float(np.real(x))), to_jsonable(float(np.imag(x)))]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    return x


def damping_ratio(eigenvalue: complex) -> float:
    """``zeta = -Re / |lambda|`` of one eigenvalue (nan for zero).

    Examples
    --------
    >>> damping_ratio(-3 + 4j), damping_ratio(0j)
    (0.6, nan)
    """
    lam = complex(eigenvalue)
    absl = abs(lam)
    return -lam.real / absl + 0.0 if absl > 0 else float("nan")


def log_decrement(zeta: float) -> float:
    """Logarithmic decrement ``2 pi zeta / sqrt(1 - zeta^2)`` (inf for ``|zeta| >= 1``).

    Examples
    --------
    >>> round(log_decrement(0.1), 6), log_decrement(1.0)
    (0.631484, inf)
    """
    if math.isnan(zeta) or abs(zeta) >= 1:
        return float("inf") if not math.isnan(zeta) else float("nan")
    return 2 * math.pi * zeta / math.sqrt(1 - zeta * zeta)


def participation(vector, mass) -> np.ndarray:
    """Kinetic-energy shares ``Re(conj(u_i) (M u)_i) / (u^H M u)`` of the coordinates in ``u``.

    Zeros when ``u^H M u <= 0``.

    Examples
    --------
    >>> participation(np.array([1.0, 1.0j]), np.diag([3.0, 1.0])).tolist()
    [0.75, 0.25]
    """
    u = np.asarray(vector)
    Mu = np.asarray(mass) @ u
    ke = float(np.real(np.vdot(u, Mu)))
    return np.real(np.conj(u) * Mu) / ke if ke > 0 else np.zeros(len(u))


@dataclass(frozen=True)
class Mode:
    """One mode: a complex-conjugate pair (``frequency >= 0``) or a real eigenvalue.

    Attributes
    ----------
    eigenvalue : complex
        ``growth_rate + i frequency`` [rad/s] (the growth rate as reported, see below).
    frequency : float
        Imaginary part [rad/s], ``>= 0``.
    natural_frequency : float
        ``|eigenvalue|`` [rad/s].
    damping_ratio : float
        ``-Re / |lambda|`` (nan for a zero eigenvalue).
    log_decrement : float
        ``2 pi zeta / sqrt(1 - zeta^2)`` (inf for ``|zeta| >= 1``).
    growth_rate : float
        Real part used for the verdict [rad/s]: the dense one where resolved, otherwise the
        first-order perturbation value, or exactly 0 where the structure keeps the mode on the
        imaginary axis.
    growth_rate_dense : float
        Real part from the dense eigensolver [rad/s].
    growth_rate_perturbation : float or None
        First-order perturbation estimate from the undamped problem [rad/s].
    resolution : float
        Resolution of the dense eigenvalue [rad/s].
    growth_source : str
        ``"dense"``, ``"perturbation"``, ``"structure"`` or ``"unresolved"``.
    perturbation_agrees : bool or None
        Where both values resolve: ``|dense - perturbation| <= resolution + 0.1 |perturbation|``.
    on_axis : bool
        The eigenvalue stays on the imaginary axis (growth rate exactly 0).
    defective : bool
        On the axis and defective (Jordan block): polynomial drift.
    krein : int or None
        Krein signature (+1/-1) of the undamped mode it continues (None for zero or
        off-axis undamped eigenvalues).
    label : str
        Label of the dominant coordinate (by kinetic-energy participation).
    participation : dict
        Coordinate name -> kinetic-energy share.
    frequency_wc, growth_rate_wc : float or None
        The same divided by the orbit rate ``w_c`` (when known).
    index : int or None
        Position of the eigenvalue in the spectrum it was taken from (optional).
    vector : numpy.ndarray or None
        The eigenvector (optional; for a drift the generalized eigenvector ``w``, ``A w = v``).
    attitude_fraction : float or None
        Share of the mode's kinetic-energy norm in the attitude coordinates (optional).
    drift_vector : numpy.ndarray or None
        For a drift (defective zero eigenvalue) the eigenvector ``v`` of its Jordan chain.

    ``to_dict`` and :meth:`gyricstab.theory.stability.StabilityReport.to_pandas` show the
    optional fields only where they are set (to_pandas never: they are per-view extras).

    Examples
    --------
    >>> import gyricstab as gs
    >>> report = gs.assess(gs.linearize(gs.plate_antenna(length=120.0, width=80.0)))
    >>> yaw = report.modes[0]
    >>> yaw.label, round(yaw.frequency_wc, 4), yaw.growth_source, yaw.krein, yaw.defective
    ('yaw', 0.6176, 'dense', 1, False)
    >>> bool(yaw.growth_rate < 0), bool(0 < yaw.damping_ratio < 1e-5)
    (True, True)
    >>> yaw.is_drift, yaw.index is None
    (False, True)
    """

    eigenvalue: complex
    frequency: float
    natural_frequency: float
    damping_ratio: float
    log_decrement: float
    growth_rate: float
    growth_rate_dense: float
    growth_rate_perturbation: float | None
    resolution: float
    growth_source: str
    perturbation_agrees: bool | None
    on_axis: bool
    defective: bool
    krein: int | None
    label: str
    participation: dict = field(default_factory=dict)
    frequency_wc: float | None = None
    growth_rate_wc: float | None = None
    index: int | None = field(default=None, repr=False)
    vector: np.ndarray | None = field(default=None, repr=False, compare=False)
    attitude_fraction: float | None = field(default=None, repr=False)
    drift_vector: np.ndarray | None = field(default=None, repr=False, compare=False)

    @classmethod
    def from_eigenvalue(cls, eigenvalue, label: str, *, orbit_rate: float | None = None,
                        **fields) -> Mode:
        """A mode known by its (dense) eigenvalue and label; ``fields`` set or override the rest.

        The derived fields follow the eigenvalue (``frequency = Im``, ``growth_rate =
        growth_rate_dense = Re``, ``growth_source = "dense"``, ``defective`` when a
        ``drift_vector`` is given); the others take their neutral values (no perturbation
        estimate, resolution nan, Krein signature None).  This is how the simulator's modes
        (``index``, ``vector``, ``attitude_fraction``, ``drift_vector``) and the sweep's
        per-point modes (``krein``, ``vector``) are expressed as :class:`Mode`.

        Examples
        --------
        >>> m = Mode.from_eigenvalue(-0.01 + 1j, "yaw", orbit_rate=0.5, index=3,
        ...                          attitude_fraction=0.9)
        >>> m.frequency, m.frequency_wc, m.growth_source, m.index, m.is_attitude, m.is_drift
        (1.0, 2.0, 'dense', 3, True, False)
        """
        lam = complex(eigenvalue)
        zeta = damping_ratio(lam)
        base = dict(
            eigenvalue=lam, frequency=lam.imag, natural_frequency=abs(lam), damping_ratio=zeta,
            log_decrement=log_decrement(zeta), growth_rate=lam.real, growth_rate_dense=lam.real,
            growth_rate_perturbation=None, resolution=float("nan"), growth_source="dense",
            perturbation_agrees=None, on_axis=False,
            defective=fields.get("drift_vector") is not None, krein=None, label=label,
            frequency_wc=lam.imag / orbit_rate if orbit_rate else None,
            growth_rate_wc=lam.real / orbit_rate if orbit_rate else None,
        )
        base.update(fields)
        return cls(**base)

    @property
    def is_attitude(self) -> bool:
        """Whether the attitude coordinates carry most of the mode (``attitude_fraction > 0.5``)."""
        return self.attitude_fraction is not None and self.attitude_fraction > 0.5

    @property
    def is_drift(self) -> bool:
        """A defective zero eigenvalue with its Jordan chain (``drift_vector`` set)."""
        return self.drift_vector is not None

    def to_dict(self) -> dict:
        """JSON-safe dict (complex as ``[re, im]``, non-finite floats as None)."""
        out = {k: getattr(self, k) for k in MODE_FIELDS}
        out.update({k: getattr(self, k) for k in _OPTIONAL_FIELDS if getattr(self, k) is not None})
        return to_jsonable(out)


_OPTIONAL_FIELDS = ("index", "vector", "attitude_fraction", "drift_vector")

MODE_FIELDS = tuple(k for k in Mode.__dataclass_fields__ if k not in _OPTIONAL_FIELDS)
"""The fields every :class:`Mode` reports (its optional per-view fields excluded)."""


def build_modes(eigenvalues, vectors, mass, coordinates: Sequence[str], *, growth=None,
                resolution=None, growth_source=None, perturbation=None, agrees=None,
                on_axis=None, defective=None, krein=None,
                orbit_rate: float | None = None) -> list[Mode]:
    """One :class:`Mode` per eigenvalue with ``Im >= 0``, sorted by frequency, growth rate.

    Parameters
    ----------
    eigenvalues : array (N,) complex
        Dense eigenvalues of the state matrix.
    vectors : array (n, N) complex
        The coordinate part ``u_j`` of each eigenvector (in the original coordinates).
    mass : array (n, n)
        ``M``, for the participation and the label.
    coordinates : sequence of str
        The ``n`` coordinate names.
    growth : array (N,), optional
        The real parts to report (default: the dense ones).
    resolution, growth_source, perturbation, agrees, on_axis, defective, krein : sequences (N,)
        Per eigenvalue, as the :class:`Mode` fields of the same meaning (defaults: nan,
        ``"dense"``, None, None, False, False, None).
    orbit_rate : float, optional
        Adds ``frequency_wc`` and ``growth_rate_wc``.

    Returns
    -------
    list of Mode

    Examples
    --------
    >>> w = np.array([-1.0 + 0j, -0.5 + 1j, -0.5 - 1j])
    >>> U = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]], dtype=complex)
    >>> [(m.label, m.frequency) for m in build_modes(w, U, np.eye(2), ("theta1", "theta2"))]
    [('roll', 0.0), ('pitch', 1.0)]
    """
    w = np.asarray(eigenvalues)
    U = np.asarray(vectors)
    M = np.asarray(mass)
    N = len(w)
    growth = w.real if growth is None else np.asarray(growth)
    final = growth + 1j * w.imag

    def pick(seq, j, default):
        return default if seq is None else seq[j]

    keep = [j for j in range(N) if w[j].imag >= 0]
    parts = np.array([participation(U[:, j], M) for j in keep]).reshape(len(keep), -1)
    names = dict(zip(keep, mode_labels(parts, coordinates, [w[j].imag > 0 for j in keep]),
                     strict=True))
    modes = []
    for j in range(N):
        if w[j].imag < 0:
            continue
        lamf = complex(final[j])
        zeta = damping_ratio(lamf)
        part = participation(U[:, j], M)
        pert = pick(perturbation, j, None)
        modes.append(Mode(
            eigenvalue=lamf, frequency=float(w[j].imag), natural_frequency=abs(lamf),
            damping_ratio=zeta, log_decrement=log_decrement(zeta),
            growth_rate=float(growth[j]), growth_rate_dense=float(w[j].real),
            growth_rate_perturbation=None if pert is None else float(pert),
            resolution=float(pick(resolution, j, float("nan"))),
            growth_source=pick(growth_source, j, "dense"),
            perturbation_agrees=pick(agrees, j, None),
            on_axis=bool(pick(on_axis, j, False)), defective=bool(pick(defective, j, False)),
            krein=pick(krein, j, None),
            label=names[j],
            participation={c: float(p) for c, p in zip(coordinates, part, strict=True)},
            frequency_wc=float(w[j].imag) / orbit_rate if orbit_rate else None,
            growth_rate_wc=float(growth[j]) / orbit_rate if orbit_rate else None,
        ))
    modes.sort(key=lambda m: (m.frequency, m.growth_rate))
    return modes
