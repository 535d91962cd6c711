"""Parameter sweeps: stability maps as tidy tables, evaluated in batches.

One job: the sweep engine.  A sweep is a base system (a
:class:`~gyricstab.model.system.TetheredSystem`, or the parameters of the ``plate_antenna``
preset) and axes (:class:`~gyricstab.model.spec.Axis`: a parameter path and its values),
combined as a full grid (the first axis varies slowest) or zipped: its plan
(:func:`sweep_plan`).  Every point becomes one row of :data:`COLUMNS` with a status
(:mod:`gyricstab.model.status`): a point without an admissible equilibrium (a slack tether)
is ``no_equilibrium``, one whose evaluation fails (a solve that does not converge, any
fault) ``error``, each with the reason; a verdict at the limit of double precision is
``precision_limited`` (:func:`evaluate_chunk`).  :func:`sweep` runs a plan chunk by chunk
(:func:`evaluate_chunk`) through :mod:`gyricstab.analysis.sweepio`, which runs the chunks (in
this process, local processes or Dask) and streams their rows to CSV.

How a chunk of points is evaluated (no per-point Python work on the common path):

1. the arrays of the chunk (:class:`~gyricstab.core.dynamics.SystemArrays` with a batch dimension)
   are set by array operations from the base system, or for the ``plate_antenna`` preset's
   parameters by its own formulas over the chunk (bitwise the systems it builds; only a
   ``stand_off`` or ``pitch_ratio`` preset, a point outside the formulas' safe range and a
   preset axis beside other axes build one system per point);
2. :func:`~gyricstab.core.eq53.solve_equilibrium` solves every equilibrium at once: the
   fast nadir solve where the point is aligned and its tensions resolved, the relative
   (tilted, stretch-resolved) solve for the others (asymmetric designs, stiff tethers);
   the tensions give the slack-tether check.  Points that differ only in their tethers'
   damping share one solve (:func:`_static_groups`: neither the balance nor M, G, K, C, g
   hold the damping; each point gets its own D, the same bits);
3. :func:`~gyricstab.core.eq54.eq54_relative` builds Eq. 54 (about a tilted equilibrium in
   coordinates relative to it; :func:`~gyricstab.core.eq54.eq54_matrices` itself for an
   aligned one, to the bit as before); the matrices are mass-normalized
   (``L^-1 K L^-T`` with ``M = L L^T``, as :func:`gyricstab.assess` does) and
   :func:`gyricstab.inertia` counts the signs of ``K + C + g``;
4. the eigenvalues of the whole stack are computed at once, block by block where the
   coordinates decouple exactly (:func:`gyricstab.theory.spectral.block_eig`, as assess
   computes them), with the resolution ``10 eps ||A|| kappa_j`` where it is needed (the rule
   of :func:`gyricstab.theory.spectral.eigenvalue_resolution`);
5. :func:`gyricstab.theory.classify.classify_batch` gives verdict and theorem from the
   theorem registry's batched rules: real parts far from zero decide at once; near-axis real
   parts get their exact resolution and first-order growth rates from the undamped modes,
   pervasiveness per weakly damped mode and drift (a free coordinate the damping misses) are
   tested as :func:`gyricstab.assess` tests them, and what that screen cannot separate (close
   clusters) goes through assess's own analysis, batched.  Every point with an equilibrium is
   decided in the batch, with every column equal to ``gs.assess``'s.  The batched solve is
   ``gs.equilibrium``'s own (its iteration limit too), so a point without an equilibrium is
   decided there as well, with ``gs.equilibrium``'s error (slack tethers:
   ``no_equilibrium``; no convergence: ``error``); only a point whose solve ends in
   non-finite numbers is evaluated one by one (``df.attrs["fallback_rows"]``).

``damping_pervasive`` is empty only on rows whose verdict did not need it (an odd negative
index of ``K + C + g``: unstable whatever the damping).

Eq. 54 holds on a circular orbit: a sweep with an ``orbit.eccentricity`` axis, or on an
eccentric base system, evaluates its chunks by the Floquet analysis instead
(:mod:`gyricstab.analysis.sweepfloquet`: the same columns, filled from
:func:`gyricstab.floquet`, with ``floquet_verdict`` and ``max_multiplier_modulus``).

Examples
--------
>>> import gyricstab as gs
>>> from gyricstab.analysis.sweep import sweep
>>> df = sweep(gs.plate_antenna(length=120.0, width=80.0),
...            {"orbit.rate": [0.5, 1.0], "tethers.stiffness": [1e4, 2e4]}, progress=False)
>>> df[["orbit.rate", "tethers.stiffness", "verdict"]].values.tolist()
[[0.5, 10000.0, 'asymptotically_stable'], [0.5, 20000.0, 'asymptotically_stable'], \
[1.0, 10000.0, 'asymptotically_stable'], [1.0, 20000.0, 'asymptotically_stable']]
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import re
import sys
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..core.arrays import SystemArrays, inertia_ratios
from ..core.eq53 import (
    EQUILIBRIUM_ITER,
    convergence_error,
    off_side_error,
    slack_tether_error,
    solve_equilibrium,
    start_within_attachments,
    taut_start,
)
from ..core.eq54 import COORDINATES, eq54_damping, eq54_matrices, eq54_relative
from ..errors import (
    ConfigError,
    EquilibriumError,
    GyricstabError,
    ParameterError,
    PathMeaningWarning,
    shown_path,
)
from ..model.paths import body_tethers_note, parse_path
from ..model.presets import preset_parameters
from ..model.spec import Axis
from ..model.status import (
    ERROR,
    NO_EQUILIBRIUM,
    OK,
    PRECISION_LIMITED,
    STATUSES,
    VERDICT_STATUSES,
)
from ..model.system import R_EARTH, TetheredSystem
from ..model.values import MAX_MAGNITUDE, boolean
from ..theory.classify import classify_batch
from ..theory.modes import mode_labels
from ..theory.spectral import (
    ZERO_RTOL,
    block_eig,
    block_eigh,
    congruence,
    krein_energy,
    mass_normalize,
    normalized_state_matrix,
)
from ..theory.stability import StabilityWarning, assess
from .linearize import NEGLIGIBLE_BODY, linearize
from .periodic import check_eccentricity
from .sweepfloquet import evaluate_floquet_chunk, is_eccentric
from .sweepio import (
    SweepStream,
    SweepSummary,
    count_table,
    dask_client,
    progress_bar,
    read_sweep,
    run_chunks,
)
from .sweepschema import (
    ATTITUDE_COLUMNS,
    COLUMNS,
    FORMAT_VERSION,
    MODE_COLUMNS,
    empty_columns,
    empty_frame,
    points_frame,
    table_attrs,
    typed_points,
)

__all__ = [
    "COLUMNS",
    "DEFAULT_CHUNK_SIZE",
    "FRAME_BYTES_PER_POINT",
    "MAX_FRAME_POINTS",
    "MODE_COLUMNS",
    "PRECISION_RTOL",
    "Axis",
    "SweepPlan",
    "chunk_state_matrices",
    "efold_orbits",
    "evaluate_chunk",
    "point_system",
    "summary_line",
    "sweep",
    "sweep_plan",
    "sweep_summary",
]

#: Points per chunk (the unit of work, of streaming and of resuming).
DEFAULT_CHUNK_SIZE = 1024

#: A point is ``precision_limited`` where the attitude-scale quantities (rates and stiffnesses
#: of order ``w_c``, ``w_c^2``) are resolved no better than this, relative: the damping rates
#: of the state matrix so far above ``w_c`` that ``eps (||Dm||_2 / w_c)^2`` exceeds it, or a
#: zero stiffness count with the inertia's zero tolerance above ``PRECISION_RTOL w_c^2``.
PRECISION_RTOL = 1e-3

_EPS = np.finfo(float).eps

#: the batched solve is gs.equilibrium's own (its iteration limit too): a point it does not
#: solve, or solves to slack tethers, gets gs.equilibrium's error without a second solve
_BATCH_ITER = EQUILIBRIUM_ITER
_TETHER_ATTRS = {"length": "length", "stiffness": "stiffness", "k": "stiffness", "EA": "EA",
                 "damping": "damping"}
_FAST_SIMPLE = {"orbit.rate", "orbit.altitude", "orbit.eccentricity", "body.mass",
                "masses.P1.mass", "masses.P2.mass"}


# ------------------------------------------------------------------------------------------
# the plan: base system, axes, points
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepPlan:
    """A validated sweep: its base system, axes, and how points are numbered.

    Made by :func:`sweep_plan`.  Point ``i`` (0-based, in row order) has the axis values
    ``values(i, i + 1)[0]``; :func:`point_system` builds its system.

    Attributes
    ----------
    system : TetheredSystem
        The base system (built from the preset when there is one).
    preset : tuple or None
        The preset parameters, sorted ``(name, value)`` pairs, or None.
    axes : tuple of Axis
    mode : {"grid", "zip"}
    shape : tuple of int
        The grid's shape (one entry for a zip).
    n_points : int
    fast : bool
        Whether the chunk arrays are set by array operations from the base system (else one
        system is built per point).
    tether_sel : tuple
        Per axis: the internal tether indices it sets, or None.

    Examples
    --------
    >>> import gyricstab as gs
    >>> plan = sweep_plan(gs.plate_antenna(), {"orbit.rate": [0.5, 1.0, 2.0],
    ...                                        "body.mass": [500.0, 1000.0]})
    >>> plan.shape, plan.n_points, plan.columns
    ((3, 2), 6, ['orbit.rate', 'body.mass'])
    >>> plan.values(3, 5).tolist()
    [[1.0, 1000.0], [2.0, 500.0]]
    """

    system: TetheredSystem
    preset: tuple | None
    axes: tuple[Axis, ...]
    mode: str
    shape: tuple[int, ...]
    n_points: int
    fast: bool
    tether_sel: tuple

    @property
    def columns(self) -> list[str]:
        """The axis columns of the tables, in axis order."""
        return [a.column for a in self.axes]

    def values(self, start: int, stop: int) -> np.ndarray:
        """Axis values of points start..stop-1, shape (n, n_axes)."""
        idx = np.arange(start, stop)
        if self.mode == "grid":
            sub = np.unravel_index(idx, self.shape)
        else:
            sub = [idx] * len(self.axes)
        return np.stack([np.asarray(a.values)[s] for a, s in zip(self.axes, sub, strict=True)],
                        -1).reshape(len(idx), len(self.axes))

    def fingerprint(self, chunk_size: int, modes: bool) -> str:
        """What a partial run must match to be resumed (the plan, the chunking, the
        tables, the files' format version)."""
        text = repr((FORMAT_VERSION, self.system, self.preset, self.axes, self.mode,
                     chunk_size, modes))
        return hashlib.sha256(text.encode()).hexdigest()


def sweep_plan(system, axes, mode: str = "grid", *, check_values: bool = True) -> SweepPlan:
    """Validate a sweep and return its plan (used by :func:`sweep`; exposed for tools).

    ``system`` is a TetheredSystem, a dict of ``plate_antenna`` parameters (optionally with
    ``family``), or the path of a system TOML file.  Every axis value is checked on the base
    system here (unless ``check_values`` is False), so that a bad value is an error before
    any work starts.  ``n_points`` is an exact integer, however large the grid.

    Raises
    ------
    ConfigError, ParameterError
        Unknown path, empty axis, a value outside its domain (an eccentricity outside
        [0, 1)), zipped axes of unequal length.

    Examples
    --------
    >>> import gyricstab as gs
    >>> plan = sweep_plan({"length": 120.0, "width": 80.0}, {"preset.end_mass": [50.0, 80.0]})
    >>> plan.n_points, plan.preset
    (2, (('length', 120.0), ('width', 80.0)))
    >>> sweep_plan(gs.plate_antenna(), {"orbit.eccentricity": [0.0, 1.3]})
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: orbit.eccentricity = 1.3: expected 0 <= e < 1 ...
    """
    base, preset = _base_system(system)
    _require_circular(base)
    axes = _axes(axes)
    _check_axes(axes, mode, preset)
    _note_body_tethers(base, axes)
    shape = tuple(len(a) for a in axes) if mode == "grid" else (len(axes[0]),)
    order = SystemArrays.from_system(base).order
    sel = tuple(_tether_selection(base, a.path, order) for a in axes)
    _check_tether_axes(base, axes, sel)
    fast = preset is None or not any(a.path.startswith("preset.") for a in axes)
    if any(s is None and not a.path.startswith("preset.") and a.path not in _FAST_SIMPLE
           for a, s in zip(axes, sel, strict=True)):
        fast = False
    plan = SweepPlan(system=base, preset=preset, axes=axes, mode=mode, shape=shape,
                     n_points=math.prod(shape), fast=fast, tether_sel=sel)
    if check_values:
        _check_values(plan)
    return plan


def _base_system(system) -> tuple[TetheredSystem, tuple | None]:
    """The base system and the sorted preset parameters (None without a preset)."""
    if isinstance(system, str | os.PathLike):
        from ..model.io import load_system
        from ..model.toml import read_toml

        raw = read_toml(system)
        if "preset" in raw:
            system = dict(raw["preset"], **({"name": raw["name"]} if "name" in raw else {}))
        else:
            system = load_system(system)
    if isinstance(system, Mapping):
        params = {k: v for k, v in system.items() if k != "family"}
        if system.get("family", "plate_antenna") != "plate_antenna":
            raise ConfigError(f"preset family {system['family']!r}: expected 'plate_antenna'")
        known = set(preset_parameters())
        for k in params:
            if k not in known:
                raise ConfigError(f"preset parameter {k!r}: expected one of {sorted(known)}")
        preset = tuple(sorted(params.items(), key=lambda kv: kv[0]))
        return _build_preset(dict(preset), "preset"), preset
    if isinstance(system, TetheredSystem):
        return system, None
    raise ParameterError("system", type(system).__name__,
                         "a TetheredSystem, preset parameters (dict) or a system file path")


def _require_circular(system: TetheredSystem) -> None:
    # an eccentric orbit goes through the Floquet analysis (sweepfloquet): only its domain
    check_eccentricity(system)


def _axes(axes) -> tuple[Axis, ...]:
    if isinstance(axes, Mapping):
        axes = [a if isinstance(a, Axis) else Axis(p, np.atleast_1d(a).tolist())
                for p, a in axes.items()]
    axes = tuple(axes)
    if not axes:
        raise ConfigError("axes: expected at least one axis")
    for a in axes:
        if not isinstance(a, Axis):
            raise ParameterError("axes", a, "Axis objects or a mapping path -> values")
    return axes


def _check_axes(axes: tuple[Axis, ...], mode: str, preset) -> None:
    paths = [a.path for a in axes]
    dup = sorted({p for p in paths if paths.count(p) > 1})
    if dup:
        raise ConfigError(f"axes: path(s) {dup} given more than once")
    if "orbit.rate" in paths and "orbit.altitude" in paths:
        raise ConfigError("axes: orbit.rate and orbit.altitude both given; sweep one of them")
    if mode not in ("grid", "zip"):
        raise ConfigError(f"mode = {mode!r}: expected 'grid' or 'zip'")
    if mode == "zip" and len({len(a) for a in axes}) > 1:
        raise ConfigError("mode = 'zip': the axes must have equal lengths (got "
                          + ", ".join(f"{a.path}: {len(a)}" for a in axes) + ")")
    for a in axes:
        if a.path.startswith("preset."):
            if preset is None:
                raise ConfigError(f"axes: {a.path!r} needs a preset system ([preset] or a dict "
                                  "of plate_antenna parameters), not a spelled-out system")
            name = a.path.split(".", 1)[1]
            numeric = sorted(set(preset_parameters()) - {"name", "mass_tether"})
            if name not in numeric:
                raise ParameterError(a.path, None,
                                     f"a numeric plate_antenna parameter (one of {numeric})")


def _check_tether_axes(base: TetheredSystem, axes: tuple[Axis, ...], sel) -> None:
    """No two axes set one quantity of one tether: the same field through two selections
    (``tethers.length``, ``tethers[P1].length``), or its stiffness as ``stiffness`` or ``k``
    and as ``EA`` (k = EA / l): the later would override the earlier, whose column would
    then label rows it did not make."""
    family = {"k": "stiffness", "EA": "stiffness"}
    seen: list = []
    for a, s in zip(axes, sel, strict=True):
        if s is None:
            continue
        field = parse_path(base, a.path).field
        what = family.get(field, field)
        for path, other_what, other in seen:
            if what == other_what and set(s) & set(other):
                raise ConfigError(f"axes: {path} and {a.path} both set the "
                                  f"{'stiffness (k = EA / l)' if what == 'stiffness' else what}"
                                  " of the same tethers: sweep one of them")
        seen.append((a.path, what, s))


def _check_values(plan: SweepPlan) -> None:
    """Every axis value on the base system: a bad value is a spec error, before any work."""
    n = len(plan.axes)
    safe = _fast_safe_values(plan) if plan.fast else _preset_safe_values(plan)
    for i, a in enumerate(plan.axes):
        for k, v in enumerate(a.values):
            if safe is not None and safe[i][k]:
                continue  # plate_antenna surely builds it (and its orbit is circular)
            try:
                s = point_system(plan, [v if j == i else None for j in range(n)])
            except ParameterError as err:
                raise ParameterError(a.column, v, f"{err.expected} ({err.field})") from None
            except GyricstabError:
                continue  # a point failure (e.g. a designed length), reported as a row
            _require_circular(s)


def _note_body_tethers(system: TetheredSystem, axes: tuple[Axis, ...]) -> None:
    # tethers.<field> left out the P1-P2 tether in 0.2.0: a spec written before says so once
    for a in axes:
        note = body_tethers_note(system, a.path)
        if note is not None:
            warnings.warn(note, PathMeaningWarning, stacklevel=3)


def _tether_selection(system, path: str, order) -> tuple | None:
    """Internal tether indices a tether path sets (None when not a tether path)."""
    m = re.match(r"^(tethers(?:\[[^\]]+\])?|tether_P1P2)\.(\w+)$", path)
    if not m or m.group(2) not in _TETHER_ATTRS:
        return None
    inv = {sys_i: k for k, sys_i in enumerate(order)}
    return tuple(sorted(inv[i] for i in parse_path(system, path).tethers))


def _build_preset(params: dict, where: str) -> TetheredSystem:
    from ..model.presets import plate_antenna

    try:
        return plate_antenna(**params)
    except ParameterError as err:
        raise ParameterError(f"{where}.{err.field}", err.value, err.expected) from None


def point_system(plan: SweepPlan, values) -> TetheredSystem:
    """The system at one point (``values`` per axis; ``None`` keeps the base value).

    This is what the batched path computes without building systems; the fallback, the error
    messages and the tests use it.

    Examples
    --------
    >>> import gyricstab as gs
    >>> plan = sweep_plan(gs.plate_antenna(), {"orbit.rate": [0.5, 2.0]})
    >>> point_system(plan, [2.0]).orbit.mean_motion
    2.0
    """
    if plan.preset is not None:
        params = dict(plan.preset)
        defaults = preset_parameters()
        changed = False
        for a, v in zip(plan.axes, values, strict=True):
            if v is None or not a.path.startswith("preset."):
                continue
            name = a.path.split(".", 1)[1]
            if a.scale:
                base = params.get(name, defaults[name])
                if not isinstance(base, int | float) or isinstance(base, bool):
                    raise ParameterError(a.path, base, "a numeric base value to scale")
                v = base * v
            params[name] = float(v)
            changed = True
        system = _build_preset(params, "preset") if changed else plan.system
    else:
        system = plan.system
    for a, v in zip(plan.axes, values, strict=True):
        if v is None or a.path.startswith("preset."):
            continue
        system = _apply(system, a, float(v))
    return system


def _apply(system: TetheredSystem, axis: Axis, v: float) -> TetheredSystem:
    if not axis.scale:
        return system.replace(axis.path, v)
    base = system.get(axis.path)
    if isinstance(base, list):  # every tether: scale each one's own value
        attr = axis.path.split(".", 1)[1]
        for i, b in enumerate(base):
            if b is None:
                raise ParameterError(f"tethers[{i}].{attr}", None, "a base value to scale")
            system = system.replace(f"tethers[{i}].{attr}", b * v)
        return system
    if base is None or not isinstance(base, int | float):
        raise ParameterError(axis.path, base, "a numeric base value to scale")
    return system.replace(axis.path, base * v)


# ------------------------------------------------------------------------------------------
# a chunk's arrays
# ------------------------------------------------------------------------------------------
class _Batch(NamedTuple):
    """The points of a chunk that go into the batched path."""

    arrays: SystemArrays  # batch dimension: the points ``ok``
    guess: np.ndarray  # (len(ok), 2, 3) starting positions
    ok: np.ndarray  # their positions in the chunk


class _PointSystems:
    """The systems of a chunk's points, built on demand and kept (``system_at(i)``)."""

    def __init__(self, plan: SweepPlan, vals: np.ndarray):
        self.plan, self.vals, self.built = plan, vals, {}

    def __call__(self, i: int) -> TetheredSystem:
        if i not in self.built:
            self.built[i] = point_system(self.plan, self.vals[i])
        return self.built[i]


def _batch(plan: SweepPlan, vals: np.ndarray, cols: dict, system_at: _PointSystems):
    """The chunk's batch: set from the base system by array operations (fast plans), or
    stacked from one system per point; a point whose system cannot be built is an error row
    (in ``cols``).  None when no point is left."""
    if plan.fast:
        arrays, guess = _fast_arrays(plan, vals)
        return _Batch(arrays, guess, np.arange(vals.shape[0]))
    preset = _preset_arrays(plan, vals) if _preset_batched(plan) else None
    if preset is not None and preset[2].all():
        return _Batch(preset[0], preset[1], np.arange(vals.shape[0]))
    good, items, guesses = [], [], []
    for i in (range(vals.shape[0]) if preset is None else np.flatnonzero(~preset[2])):
        try:
            s = system_at(i)
        except GyricstabError as err:
            _error(cols, i, err)
            continue
        good.append(i)
        items.append(SystemArrays.from_system(s))
        guesses.append([s.p1.position, s.p2.position])
    if preset is not None:  # the points the array formulas took, then the ones built
        done = np.flatnonzero(preset[2])
        arrays = preset[0].take(done)
        if good:
            arrays = _concat(arrays, SystemArrays.stack(items))
            guesses = np.concatenate([preset[1][done], np.array(guesses, dtype=float)])
        else:
            guesses = preset[1][done]
        return _Batch(arrays, guesses, np.concatenate([done, np.array(good, dtype=int)]))
    if not good:
        return None
    return _Batch(SystemArrays.stack(items), np.array(guesses, dtype=float),
                  np.array(good, dtype=int))


#: the per-point fields of SystemArrays (its batch dimension first)
_ARRAY_FIELDS = ("body_mass", "body_inertia", "masses", "attach", "length", "k", "d",
                 "pp_length", "pp_k", "pp_d", "rate", "eccentricity")
#: those that the equilibrium and Eq. 54 but its D depend on (not the damping)
_STATIC_FIELDS = tuple(f for f in _ARRAY_FIELDS if f not in ("d", "pp_d"))


def _concat(a: SystemArrays, b: SystemArrays) -> SystemArrays:
    """Two batches of one tether structure, one after the other."""
    return dataclasses.replace(a, **{f: np.concatenate([getattr(a, f), getattr(b, f)])
                                     for f in _ARRAY_FIELDS})


#: plate_antenna parameters that the preset's array formulas (:func:`_preset_arrays`) take;
#: stand_off and pitch_ratio need a solve per point (the system is built instead)
_PRESET_ARRAYS = frozenset({"length", "width", "mass", "end_mass", "tether_length",
                            "stiffness", "EA", "damping", "attach_fraction", "aspect_ratio",
                            "rate", "altitude", "mu", "name", "mass_tether"})


def _preset_batched(plan: SweepPlan) -> bool:
    """Whether a preset sweep's arrays are made by :func:`_preset_arrays` (every axis a
    preset parameter it takes, the base preset too, and no combination plate_antenna
    refuses outright)."""
    if plan.preset is None:
        return False
    params = {k: v for k, v in plan.preset if v is not None}
    defaults = preset_parameters()
    names = set(params)
    for a in plan.axes:
        name = a.path.split(".", 1)[1] if a.path.startswith("preset.") else None
        if name is None or name not in _PRESET_ARRAYS:
            return False
        base = params.get(name, defaults[name])
        if a.scale and (not isinstance(base, int | float) or isinstance(base, bool)):
            return False  # the per-point build says why
        names.add(name)
    if not names <= _PRESET_ARRAYS or {"rate", "altitude"} <= names \
            or {"stiffness", "EA"} <= names or ("mu" in names and "altitude" not in names):
        return False
    struct = SystemArrays.from_system(plan.system)
    return (params.get("tether_length", defaults["tether_length"]) is not None
            and struct.tether_mass.tolist() == [0, 0, 0, 0, 1, 1, 1, 1])


def _fast_safe_values(plan: SweepPlan) -> list:
    """Per axis of a fast plan, which of its values ``system.replace`` surely accepts on the
    base system: a finite number in the field's domain (and for a tether given by EA, a
    stiffness EA / length in range), on a tether, orbit-rate or mass path.  Those need no
    system built to be checked; the others are built (their error, if any).  Eccentricity
    and altitude values are always built."""
    s = plan.system
    tethers = [s.tethers[i] for i in SystemArrays.from_system(s).order]
    out = []
    for a, sel in zip(plan.axes, plan.tether_sel, strict=True):
        v = np.asarray(a.values, dtype=float)
        safe = np.zeros(len(v), dtype=bool)
        with np.errstate(all="ignore"):
            if sel is not None:
                attr = _TETHER_ATTRS[a.path.rsplit(".", 1)[1]]
                safe[:] = True
                for t in (tethers[i] for i in sel):
                    base = {"length": t.length, "stiffness": t.k, "EA": t.EA,
                            "damping": t.damping}[attr]
                    if a.scale and base is None:
                        safe[:] = False
                        break
                    x = base * v if a.scale else v
                    ok = np.isfinite(x) & (np.abs(x) <= MAX_MAGNITUDE)
                    ok &= (x >= 0.0) if attr == "damping" else (x > 0.0)
                    if attr == "EA" or (attr == "length" and t.EA is not None):
                        k = x / t.length if attr == "EA" else t.EA / x
                        ok &= (k > 0.0) & (k <= MAX_MAGNITUDE)
                    safe &= ok
            elif a.path in ("orbit.rate", "body.mass", "masses.P1.mass", "masses.P2.mass"):
                base = s.get(a.path) if a.scale else 1.0
                if not a.scale or isinstance(base, int | float):
                    x = base * v if a.scale else v
                    safe = np.isfinite(x) & (x > 0.0) & (x <= MAX_MAGNITUDE)
                    if a.path == "orbit.rate":
                        safe &= np.isfinite(2.0 * np.pi / x) & (s.orbit.rate is not None)
        out.append(safe)
    return out


#: preset parameters that may be 0 (plate_antenna's non-negative ones); the others are > 0
_PRESET_NONNEGATIVE = frozenset({"damping", "altitude"})


def _preset_safe_values(plan: SweepPlan) -> list | None:
    """Per axis of a preset sweep that :func:`_preset_arrays` takes, which of its values
    plate_antenna surely accepts with the other axes at their base values (the value a
    finite number in its domain, every derived number in the formulas' safe range): those
    need no system built to be checked.  None for other plans."""
    if not _preset_batched(plan):
        return None
    params = {k: v for k, v in plan.preset if v is not None}
    defaults = preset_parameters()
    out = []
    for a in plan.axes:
        one = dataclasses.replace(plan, axes=(a,), shape=(len(a),), n_points=len(a),
                                  mode="grid", tether_sel=(None,))
        v = np.asarray(a.values, dtype=float)
        name = a.path.split(".", 1)[1]
        x = float(params.get(name, defaults[name])) * v if a.scale else v
        with np.errstate(all="ignore"):
            low = (x >= 0.0) if name in _PRESET_NONNEGATIVE else (x > 0.0)
            sane = np.isfinite(x) & low & (np.abs(x) <= MAX_MAGNITUDE)
        out.append(sane & _preset_arrays(one, v[:, None])[2])
    return out


def _preset_arrays(plan: SweepPlan, vals: np.ndarray):
    """A preset sweep's arrays by plate_antenna's own formulas, as arrays over the chunk:
    ``(arrays, guess, good)``.  ``good`` marks the points whose every derived number is
    safely inside what plate_antenna and the model accept (finite, positive, at most
    MAX_MAGNITUDE, apart); the others are built one by one (their system, or their error).
    The numbers are those of the system built per point, to the bit (the same IEEE
    operations in the same order; tests/test_sweep.py)."""
    n = vals.shape[0]
    params = {k: v for k, v in plan.preset if v is not None}
    defaults = preset_parameters()
    given = {}
    for j, a in enumerate(plan.axes):
        name = a.path.split(".", 1)[1]
        v = vals[:, j].astype(float)
        given[name] = float(params.get(name, defaults[name])) * v if a.scale else v

    def value(name):
        if name in given:
            return given[name]
        return params.get(name, None if name in ("rate", "aspect_ratio", "EA") else
                          defaults[name])

    def scalar(name):
        x = value(name)
        return None if x is None else np.array(np.broadcast_to(np.asarray(x, float), (n,)))

    def pair(name):
        x = value(name)
        if isinstance(x, np.ndarray | int | float):
            x = scalar(name)
            return x, x
        return np.full(n, float(x[0])), np.full(n, float(x[1]))

    length, width, mass = scalar("length"), scalar("width"), scalar("mass")
    m1, m2 = pair("end_mass")
    l1, l2 = pair("tether_length")
    EA, damping = scalar("EA"), scalar("damping")
    stiffness = None if EA is not None else scalar("stiffness")
    f, ar = scalar("attach_fraction"), scalar("aspect_ratio")
    with np.errstate(all="ignore"):
        if ar is not None:
            area = length * width
            length, width = np.sqrt(area * ar), np.sqrt(area / ar)
        ax, ay = f * length / 2.0, f * width / 2.0
        r2 = ax * ax + ay * ay
        h1 = np.where(l1 * l1 > r2, np.sqrt(l1 * l1 - r2), l1)
        h2 = np.where(l2 * l2 > r2, np.sqrt(l2 * l2 - r2), l2)
        k1, k2 = (stiffness, stiffness) if EA is None else (EA / l1, EA / l2)
        L2, W2 = length * length, width * width
        inertia = np.stack([mass * W2 / 12.0, mass * L2 / 12.0, mass * (L2 + W2) / 12.0], -1)
        altitude = scalar("altitude")
        if altitude is None:
            rate = scalar("rate") if value("rate") is not None else np.ones(n)
        else:  # Orbit.mean_motion, point by point (pow as the model computes it)
            mu = scalar("mu")
            rate = np.array([math.sqrt(m / ((R_EARTH + h) / (1.0 - 0.0)) ** 3)
                             for m, h in zip(mu.tolist(), altitude.tolist(), strict=True)])

        def inside(x):
            return np.isfinite(x) & (x > 0.0) & (x <= MAX_MAGNITUDE)

        good = (inside(length) & inside(width) & inside(ax) & inside(ay) & (f <= 1.0)
                & inside(h1)
                & inside(h2) & inside(k1) & inside(k2) & np.all(inside(inertia), -1)
                & inside(rate) & inside(2.0 * np.pi / rate)
                & (h1 > 1e-6 * (1.0 + h1)) & (h2 > 1e-6 * (1.0 + h2))
                & (inertia[:, 2] - inertia[:, 0] - inertia[:, 1] <= 1e-7 * inertia[:, 2]))
    base = SystemArrays.from_system(plan.system)
    corners = np.stack([np.stack([sx * ax, sy * ay, np.zeros(n)], -1)
                        for sx in (1.0, -1.0) for sy in (1.0, -1.0)], 1)  # (n, 4, 3)
    two = np.ones((n, 4))
    arrays = dataclasses.replace(
        base, body_mass=mass, body_inertia=inertia[:, :, None] * np.eye(3),
        masses=np.stack([m1, m2], -1), attach=np.concatenate([corners, corners], 1),
        length=np.concatenate([two * l1[:, None], two * l2[:, None]], 1),
        k=np.concatenate([two * k1[:, None], two * k2[:, None]], 1),
        d=two.repeat(2, 1) * damping[:, None],
        pp_length=np.full(n, float(base.pp_length)), pp_k=np.full(n, float(base.pp_k)),
        pp_d=np.full(n, float(base.pp_d)), rate=rate, eccentricity=np.zeros(n))
    guess = np.zeros((n, 2, 3))
    guess[:, 0, 2], guess[:, 1, 2] = h1, -h2
    return arrays, guess, good


def _fast_arrays(plan: SweepPlan, vals: np.ndarray) -> tuple[SystemArrays, np.ndarray]:
    """Arrays of a chunk set by array operations from the base system (fast path)."""
    s = plan.system
    base = SystemArrays.from_system(s)
    n = vals.shape[0]
    tethers = [s.tethers[i] for i in base.order]  # internal order: body tethers, then P1-P2
    L = np.tile(np.array([t.length for t in tethers], dtype=float), (n, 1))
    K = np.tile(np.array([t.k for t in tethers], dtype=float), (n, 1))
    D = np.tile(np.array([t.damping for t in tethers], dtype=float), (n, 1))
    EA = np.tile(np.array([t.EA if t.EA is not None else np.nan for t in tethers]), (n, 1))
    rate = np.full(n, float(base.rate))
    ecc = np.full(n, float(base.eccentricity))
    body_mass = np.full(n, float(base.body_mass))
    masses = np.tile(base.masses, (n, 1))
    o = s.orbit
    for j, (a, sel) in enumerate(zip(plan.axes, plan.tether_sel, strict=True)):
        v = vals[:, j]
        p = a.path
        if sel is not None:
            attr = _TETHER_ATTRS[p.rsplit(".", 1)[1]]
            cols = list(sel)
            if attr == "length":
                L[:, cols] = (L[:, cols] * v[:, None]) if a.scale else v[:, None]
            elif attr == "stiffness":
                kk = np.where(np.isnan(EA[:, cols]), K[:, cols], EA[:, cols] / L[:, cols])
                K[:, cols] = (kk * v[:, None]) if a.scale else v[:, None]
                EA[:, cols] = np.nan
            elif attr == "EA":
                EA[:, cols] = (EA[:, cols] * v[:, None]) if a.scale else v[:, None]
            else:
                D[:, cols] = (D[:, cols] * v[:, None]) if a.scale else v[:, None]
        elif p == "orbit.rate":
            rate = rate * v if a.scale else v.copy()
        elif p == "orbit.altitude":
            h = o.altitude * v if a.scale else v
            rate = np.sqrt(o.mu / (o.radius + h) ** 3)
        elif p == "orbit.eccentricity":  # only 0 gets here (sweep_plan)
            ecc = ecc * v if a.scale else v.copy()
        elif p == "body.mass":
            body_mass = body_mass * v if a.scale else v.copy()
        elif p in ("masses.P1.mass", "masses.P2.mass"):
            i = int(p[8]) - 1
            masses[:, i] = masses[:, i] * v if a.scale else v
    K = np.where(np.isnan(EA), K, EA / L)
    nb = base.tether_mass.shape[0]  # the body tethers; a P1-P2 tether is column nb
    arrays = SystemArrays(
        body_mass=body_mass, body_inertia=np.broadcast_to(base.body_inertia, (n, 3, 3)),
        masses=masses, tether_mass=base.tether_mass,
        attach=np.broadcast_to(base.attach, (n, *base.attach.shape)),
        length=L[:, :nb], k=K[:, :nb], d=D[:, :nb], has_pp=base.has_pp,
        pp_length=L[:, nb] if base.has_pp else np.broadcast_to(base.pp_length, (n,)),
        pp_k=K[:, nb] if base.has_pp else np.broadcast_to(base.pp_k, (n,)),
        pp_d=D[:, nb] if base.has_pp else np.broadcast_to(base.pp_d, (n,)),
        rate=rate, eccentricity=ecc, order=base.order, names=base.names,
    )
    guess = np.broadcast_to(np.array([s.p1.position, s.p2.position]), (n, 2, 3))
    return arrays, guess


# ------------------------------------------------------------------------------------------
# batched evaluation of one chunk
# ------------------------------------------------------------------------------------------
class _Equilibria(NamedTuple):
    p: np.ndarray  # (m, 2, 3) positions
    min_tension: np.ndarray  # (m,)
    inertia: np.ndarray  # (m, 3, 3) system inertia in F_O (diagonal: the principal moments)
    fine: np.ndarray  # (m,) converged, taut, finite: go on batched
    attitude: np.ndarray  # (m, 3) the attitude offsets [rad]
    tensions: np.ndarray  # (m, n_tethers) internal order
    resolved: np.ndarray  # (m,) tensions from the resolved stretch (not the plain solve)
    slack: np.ndarray  # (m,) converged to finite positions with a tension <= 0
    stalled: np.ndarray  # (m,) not converged
    off_side: np.ndarray  # (m,) converged, taut, with an end mass off its design side
    solution: Any  # the RelativeEquilibrium (for the messages)


def _equilibria(batch: _Batch) -> _Equilibria:
    """The batch's equilibria and the checks that keep a point on the batched path."""
    arrays = batch.arrays
    with np.errstate(all="ignore"):
        sol = solve_equilibrium(arrays, batch.guess, max_iter=_BATCH_ITER)
    tens = sol.tensions
    min_t = tens.min(-1) if tens.shape[-1] else np.full(len(batch.ok), np.nan)
    finite = (np.all(np.isfinite(sol.p), (-2, -1)) & np.all(np.isfinite(sol.attitude), -1)
              & np.all(np.isfinite(tens), -1))
    fine = sol.converged & (min_t > 0) & finite
    # the solve is the one gs.equilibrium makes: a converged slack point is its
    # SlackTetherError, one that did not converge its ConvergenceError, one off its design
    # side its OffSideError, without a re-solve
    slack = sol.converged & finite & ~(min_t > 0) & (tens.shape[-1] > 0)
    off_side = fine & ~sol.on_side
    return _Equilibria(sol.p, min_t, sol.inertia_O, fine & sol.on_side, sol.attitude, tens,
                       sol.method != "nadir", slack, ~sol.converged, off_side, sol)


class _Normalized(NamedTuple):
    Li: np.ndarray  # L^-1, M = L L^T
    Gm: np.ndarray
    Dm: np.ndarray
    Km: np.ndarray  # L^-1 (K + C + g) L^-T
    D: np.ndarray  # the damping itself (the decay rates of modes it barely reaches)
    stiffness_eigen: tuple | None = None  # block_eigh(Km), where points share Km


def _eq54_of(arrays: SystemArrays, eq: _Equilibria, sub: np.ndarray, damping_only=False):
    """Eq. 54 of the points ``sub`` of the batch (``arrays`` theirs): the nadir-aligned ones
    by :func:`eq54_matrices` (as before, to the bit), the others about their attitude in
    relative coordinates, the elastic block from the resolved tensions.  With
    ``damping_only``, D alone (:func:`eq54_damping`, the same bits)."""
    p, resolved = eq.p[sub], eq.resolved[sub]
    if damping_only:
        return eq54_damping(arrays, p, np.where(resolved[:, None], eq.attitude[sub], 0.0))
    if not resolved.any():
        return eq54_matrices(arrays, p)
    mats = None
    for part in (np.flatnonzero(~resolved), np.flatnonzero(resolved)):
        if not len(part):
            continue
        a = arrays.take(part)
        if resolved[part[0]]:
            m = eq54_relative(a, eq.attitude[sub][part], p[part], eq.tensions[sub][part])
        else:
            m = eq54_matrices(a, p[part])
        if mats is None:
            mats = {k: np.zeros((len(sub), *v.shape[1:])) for k, v in m.items()}
        for k, v in m.items():
            mats[k][part] = v
    return mats


def _normalized(arrays: SystemArrays, eq: _Equilibria, sub: np.ndarray,
                same: tuple | None = None) -> _Normalized:
    """Eq. 54 of the points ``sub`` of the batch, mass-normalized.

    ``same`` = ``(first, inverse)`` over ``sub``: points that differ in their damping only
    (:func:`_static_groups`) share M, G, K + C + g and ``L^-1`` (made once, from the first
    of each group); each gets its own D (the same bits as without the grouping)."""
    if same is None:
        mats = _eq54_of(arrays, eq, sub)
    else:
        first, inverse = same
        mats = _eq54_of(arrays.take(first), eq, sub[first])
    M = 0.5 * (mats["mass"] + np.swapaxes(mats["mass"], -1, -2))
    G = 0.5 * (mats["gyric"] - np.swapaxes(mats["gyric"], -1, -2))
    D = 0.5 * (mats["damping"] + np.swapaxes(mats["damping"], -1, -2))
    Ks = mats["elastic"] + mats["centrifugal"] + mats["gravity"]
    Ks = 0.5 * (Ks + np.swapaxes(Ks, -1, -2))
    if same is None:
        return _Normalized(*mass_normalize(M, G, D, Ks), D)
    Li, Gm, _, Km = mass_normalize(M, G, D, Ks)  # (the first members' D is not used)
    kev, kvec = block_eigh(Km)
    Li, Gm, Km = Li[inverse], Gm[inverse], Km[inverse]
    D = _eq54_of(arrays, eq, sub, damping_only=True)
    D = 0.5 * (D + np.swapaxes(D, -1, -2))
    return _Normalized(Li, Gm, congruence(Li, D), Km, D, (kev[inverse], kvec[inverse]))


def _static_groups(batch: _Batch) -> tuple[np.ndarray, np.ndarray] | None:
    """The batch's members that differ only in their tethers' damping, which neither the
    equilibrium nor any matrix of Eq. 54 but D depends on: ``(first, inverse)`` (the first
    member of each group, each member's group), or None when the groups would save little
    (more than half as many as members).  The members are compared bit for bit."""
    a, n = batch.arrays, len(batch.ok)
    if n < 2:
        return None
    parts = [np.asarray(batch.guess, dtype=float).reshape(n, -1)]
    for f in _STATIC_FIELDS:
        x = np.asarray(getattr(a, f), dtype=float)
        parts.append(np.broadcast_to(x, (n, *x.shape[1:])).reshape(n, -1))
    key = np.ascontiguousarray(np.concatenate(parts, 1))
    rows = key.view(np.dtype((np.void, key.shape[1] * key.itemsize))).ravel()  # the bits
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    if len(first) > n // 2:
        return None
    return first, inverse.ravel()


def _expand(eq: _Equilibria, inverse: np.ndarray) -> _Equilibria:
    """The equilibria of groups' first members given to every member (``inverse``)."""
    sol = eq.solution
    sol = dataclasses.replace(sol, **{f.name: np.asarray(getattr(sol, f.name))[inverse]
                                      for f in dataclasses.fields(sol)})
    return _Equilibria(*(np.asarray(x)[inverse] for x in eq[:-1]), sol)


class _Batched(NamedTuple):
    """Steps 1-3 of a chunk (see the module's notes)."""

    batch: _Batch
    eq: _Equilibria
    sub: np.ndarray  # positions in the batch of the points that reach the classifier
    arrays: SystemArrays | None  # their arrays (None when there are none)
    normalized: _Normalized | None  # their mass-normalized Eq. 54


def _batched_points(plan: SweepPlan, vals: np.ndarray, cols: dict, system_at):
    """Steps 1-3 for a chunk's points; None when no point of the chunk has arrays."""
    batch = _batch(plan, vals, cols, system_at)
    if batch is None:
        return None
    # only a damping axis makes points that differ in their damping alone
    has_damping_axis = any(a.path.rsplit(".", 1)[-1] == "damping" for a in plan.axes)
    groups = _static_groups(batch) if has_damping_axis else None
    if groups is None:
        eq = _equilibria(batch)
    else:  # a damping axis: one equilibrium per group, the same bits for every member
        first, inverse = groups
        eq = _expand(_equilibria(_Batch(batch.arrays.take(first), batch.guess[first],
                                        batch.ok[first])), inverse)
    sub = np.nonzero(eq.fine)[0]
    if not len(sub):
        return _Batched(batch, eq, sub, None, None)
    arrays = batch.arrays.take(sub)
    same = None
    if groups is not None:  # the groups among the points that reach the classifier
        _, at, within = np.unique(groups[1][sub], return_index=True, return_inverse=True)
        same = (at, within.ravel())
    return _Batched(batch, eq, sub, arrays, _normalized(arrays, eq, sub, same))


def evaluate_chunk(plan: SweepPlan, start: int, stop: int, modes: bool = False) -> dict:
    """Evaluate points ``start .. stop-1`` of a plan: the row columns (and mode data).

    Returns a dict ``{"columns": {name: array}, "modes": list or None, "fallback": list}``;
    ``fallback`` lists the points (positions in the chunk) that went one by one through
    :func:`gyricstab.linearize` and :func:`gyricstab.assess` instead of the batched path.
    Deterministic (the same points give the same numbers whatever else is in the chunk).

    Each row gets a status (:mod:`gyricstab.model.status`): ``ok``; ``precision_limited``
    (a verdict whose numbers are at the limit of double precision: :data:`PRECISION_RTOL`,
    the classifier's or assess's own flag where they give one, or a NaN damping ratio);
    ``no_equilibrium`` (an :class:`~gyricstab.errors.EquilibriumError`: a slack tether, no
    admissible equilibrium); ``error`` (any other failure).  Without a verdict the
    ``verdict`` column holds the status.  An exception anywhere in the batched evaluation
    sends the whole chunk point by point, where a failing point is one row.

    Examples
    --------
    >>> import gyricstab as gs
    >>> plan = sweep_plan(gs.plate_antenna(length=120.0, width=80.0),
    ...                   {"tethers.stiffness": [2e4, 100.0]})
    >>> res = evaluate_chunk(plan, 0, 2)
    >>> res["columns"]["status"].tolist(), res["fallback"]     # the slack one: in the batch
    (['ok', 'no_equilibrium'], [])
    """
    if is_eccentric(plan):  # no Eq. 54: the Floquet analysis, point by point
        return evaluate_floquet_chunk(plan, start, stop, modes, point_system)
    vals = plan.values(start, stop)
    n = vals.shape[0]
    system_at = _PointSystems(plan, vals)
    try:
        cols, todo, mode_data = _batched_chunk(plan, vals, system_at, modes)
    except Exception:  # one extreme point must not abort the chunk
        # the chunk point by point: a point that fails there is one error row
        cols, todo = empty_columns(n), np.ones(n, dtype=bool)
        mode_data = [None] * n if modes else None
    fallback = [int(i) for i in np.nonzero(todo)[0]]
    for i in fallback:
        d = _fallback(cols, i, system_at)
        if modes and mode_data[i] is None:
            mode_data[i] = d
    return {"columns": cols, "modes": mode_data, "fallback": fallback}


def _evaluate_rows(plan: SweepPlan, start: int, stop: int, modes: bool = False) -> dict:
    """:func:`evaluate_chunk`, its columns made into the chunk's typed frame (``"frame"``)
    where the chunk is evaluated: a worker process builds its own rows, the parent only
    joins them (on two cores its time is taken from the workers)."""
    res = evaluate_chunk(plan, start, stop, modes)
    res["frame"] = _frame(plan, start, stop, res.pop("columns"))
    return res


def _batched_chunk(plan: SweepPlan, vals: np.ndarray, system_at, modes: bool):
    """Steps 1-5 for a chunk: its columns, the points left to the one-by-one fallback and
    the mode data of the batched points."""
    n = vals.shape[0]
    cols = empty_columns(n)
    todo = np.zeros(n, dtype=bool)  # -> per-point fallback
    mode_data: list | None = [None] * n if modes else None
    found = _batched_points(plan, vals, cols, system_at)
    if found is not None:
        batch, eq, sub, arrays, nm = found
        _equilibrium_errors(cols, batch, eq)
        # the others (converged to non-finite numbers) through equilibrium() one by one
        todo[batch.ok[~eq.fine & ~eq.slack & ~eq.stalled & ~eq.off_side]] = True
        if nm is not None:
            idx = batch.ok[sub]
            rate = arrays.rate
            decided = _classify(cols, idx, nm, rate, eq.min_tension[sub], eq.inertia[sub],
                                eq.attitude[sub])
            todo[idx[~decided]] = True
            # a body negligible beside the end masses: assess judges its mass matrix
            body = np.broadcast_to(arrays.body_mass, (len(idx),))
            ends = np.broadcast_to(arrays.masses, (len(idx), 2)).sum(-1)
            todo[idx[body <= NEGLIGIBLE_BODY * ends]] = True
            if modes:
                w, X = block_eig(normalized_state_matrix(nm.Km, nm.Gm, nm.Dm))  # as assess
                for i, d in zip(idx, _mode_data(w, X, nm.Li, nm.Gm, rate), strict=True):
                    mode_data[i] = d
    return cols, todo, mode_data


def _equilibrium_errors(cols: dict, batch: _Batch, eq: _Equilibria) -> None:
    """The rows of the batch's points without an equilibrium: the error that
    :func:`gyricstab.equilibrium` raises for the point (the same solve, its numbers): a
    SlackTetherError (``no_equilibrium``) where it converged to slack tethers, a
    ConvergenceError (``error``) where it did not converge, an OffSideError
    (``no_equilibrium``) where it converged with an end mass off its design side."""
    arrays, sol = batch.arrays, eq.solution
    at = np.flatnonzero(eq.slack)
    if len(at):
        names = arrays.in_system_order(np.array(arrays.names, dtype=object)).tolist()
        attach = np.broadcast_to(arrays.attach, (len(batch.ok), *arrays.attach.shape[-2:]))
        for j, t in zip(at, arrays.in_system_order(eq.tensions[at]), strict=True):
            note = start_within_attachments(batch.guess[j], attach[j], arrays.tether_mass)
            _error(cols, int(batch.ok[j]), slack_tether_error(names, t, note))
    for j in np.flatnonzero(eq.stalled):
        _error(cols, int(batch.ok[j]), convergence_error(
            sol.iterations[j], sol.residual_force[j], sol.p[j], sol.attitude[j]))
    off = np.flatnonzero(eq.off_side)
    if len(off):  # judged from the start the solve took (the user's, moved out if slack)
        start = taut_start(arrays, np.broadcast_to(batch.guess, (len(batch.ok), 2, 3)))
        for j in off:
            _error(cols, int(batch.ok[j]), off_side_error(sol.p[j], start[j], sol.attitude[j],
                                                          given=batch.guess[j]))


def _classify(cols: dict, idx: np.ndarray, nm: _Normalized, rate: np.ndarray,
              min_t: np.ndarray, inertia: np.ndarray, attitude: np.ndarray) -> np.ndarray:
    """The batched verdicts of points ``idx`` of the chunk, written into ``cols`` where
    decided; returns the decided mask.  ``inertia`` is the system inertia in F_O (its
    diagonal gives k1, k3), ``attitude`` the attitude offsets [rad]."""
    fast = classify_batch(nm.Km, nm.Gm, nm.Dm, stiffness_eigen=nm.stiffness_eigen,
                          physical=(nm.Li, nm.D))
    k1, k3 = inertia_ratios(inertia)
    d = fast["decided"]
    at = idx[d]
    cols["verdict"][at] = fast["verdict"][d]
    cols["theorem"][at] = fast["theorem"][d]
    cols["max_real_rad_s"][at] = fast["max_real"][d]
    cols["max_real_per_wc"][at] = fast["max_real"][d] / rate[d]
    cols["efold_orbits"][at] = efold_orbits(cols["max_real_per_wc"][at])
    cols["min_damping_ratio"][at] = fast["min_damping_ratio"][d]
    cols["stiffness_negative"][at] = fast["n_neg"][d]
    cols["stiffness_zero"][at] = fast["n_zero"][d]
    cols["damping_pervasive"][at] = fast["pervasive"][d]
    cols["min_tension_N"][at] = min_t[d]
    cols["k1"][at] = k1[d]
    cols["k3"][at] = k3[d]
    deg = np.degrees(attitude[d]) + 0.0
    for j, c in enumerate(ATTITUDE_COLUMNS):
        cols[c][at] = deg[:, j]
    cols["status"][at] = OK
    notes = _scale_notes(nm.Dm[d], nm.Km[d], rate[d], fast["n_zero"][d])
    if "precision_limited" in fast:  # the classifier's own flag (theory, issue 11 item 4)
        theirs = np.asarray(fast["precision_limited"], dtype=bool)[d]
        said = np.asarray(fast.get("precision_note", np.full(len(d), "", dtype=object)))[d]
        for k in np.flatnonzero(theirs):
            notes[k] = _join(notes[k], str(said[k]))
    # only the rows with something to say: a note, or a number that is not finite
    with np.errstate(invalid="ignore"):
        odd = ~np.isfinite(fast["max_real"][d]) | np.isnan(fast["min_damping_ratio"][d])
    for k in np.flatnonzero(odd | np.array([bool(x) for x in notes], dtype=bool)):
        _precision(cols, int(at[k]), notes[k])
    return d


def chunk_state_matrices(plan: SweepPlan, start: int, stop: int) -> np.ndarray:
    """The mass-normalized state matrices ``[[0, I], [-Km, -(Gm + Dm)]]`` that the batched
    classifier sees for points ``start .. stop-1`` (those whose batched equilibrium holds;
    the others have none), in point order.

    The benchmark times bare eigenvalues on them; they are built by the very steps of
    :func:`evaluate_chunk`.

    Examples
    --------
    >>> import gyricstab as gs
    >>> plan = sweep_plan(gs.plate_antenna(length=120.0, width=80.0),
    ...                   {"tethers.stiffness": [2e4, 100.0, 3e4]})
    >>> chunk_state_matrices(plan, 0, 3).shape      # the slack point has no equilibrium
    (2, 18, 18)
    """
    vals = plan.values(start, stop)
    found = _batched_points(plan, vals, empty_columns(vals.shape[0]), _PointSystems(plan, vals))
    if found is None or found.normalized is None:
        return np.zeros((0, 18, 18))
    nm = found.normalized
    return normalized_state_matrix(nm.Km, nm.Gm, nm.Dm)


def efold_orbits(max_real_per_wc) -> np.ndarray:
    """The slowest e-folding time in orbits, ``1 / (-max Re lambda) / T`` with the orbit
    period ``T = 2 pi / w_c``: ``-1 / (2 pi max_real_per_wc)``.

    ``inf`` where the largest real part is not negative (stable, drift, unstable: the slowest
    motion never decays); NaN where it is (no verdict).

    Examples
    --------
    >>> efold_orbits([-1 / (2 * np.pi), -1e-3, 0.0, 0.2, np.nan]).round(3).tolist()
    [1.0, 159.155, inf, inf, nan]
    """
    x = np.asarray(max_real_per_wc, dtype=float)
    with np.errstate(divide="ignore"):
        return np.where(np.isnan(x), np.nan, np.where(x < 0, -1.0 / (2 * np.pi * x), np.inf))


def _scale_notes(Dm, Km, rate, n_zero) -> list[str]:
    """Per point: why its attitude-scale quantities are resolved no better than
    :data:`PRECISION_RTOL` (``""`` where they are), from its mass-normalized damping and
    stiffness (stacks) and orbit rate.

    Damping rates far above ``w_c`` (``||Dm||_2``, the largest) make the state matrix badly
    scaled: its attitude eigenvalues' real parts come out ``eps (||Dm||_2 / w_c)^2`` off,
    relative (checked against 30-digit eigenvalues on the 120 x 80 plate: tests/test_sweep_rows.py).
    A stiffness eigenvalue counted as zero under a tolerance (``ZERO_RTOL n eps
    max|eig Km|``, that of :func:`gyricstab.inertia`) above ``PRECISION_RTOL w_c^2`` may be
    an attitude stiffness rather than a zero."""
    Dm, Km = np.asarray(Dm, dtype=float), np.asarray(Km, dtype=float)
    rate = np.asarray(rate, dtype=float)
    n = Km.shape[-1]
    n_zero = np.asarray(n_zero)
    with np.errstate(all="ignore"):
        # the Frobenius norms bound the largest eigenvalue moduli from above (1 % spare for
        # their rounding): the eigenvalues only where a note may be due
        d = 1.01 * np.linalg.norm(Dm, axis=(-2, -1)) / rate
        tol = 1.01 * ZERO_RTOL * n * _EPS * np.linalg.norm(Km, axis=(-2, -1)) / rate ** 2
        maybe = np.flatnonzero(~(_EPS * d ** 2 <= PRECISION_RTOL)
                               | ((n_zero > 0) & ~(tol <= PRECISION_RTOL)))
        if len(maybe):
            d[maybe] = np.abs(np.linalg.eigvalsh(Dm[maybe])).max(-1) / rate[maybe]
            tol[maybe] = (ZERO_RTOL * n * _EPS * np.abs(np.linalg.eigvalsh(Km[maybe])).max(-1)
                          / rate[maybe] ** 2)
    out = [""] * len(d)
    for j in np.flatnonzero(~(_EPS * d ** 2 <= PRECISION_RTOL)
                            | ((n_zero > 0) & ~(tol <= PRECISION_RTOL))):
        dj, tj, zj = d[j], tol[j], n_zero[j]
        notes = []
        if not _EPS * dj ** 2 <= PRECISION_RTOL:
            notes.append(f"damping rates up to {dj:.3g} w_c: the attitude eigenvalues' real "
                         f"parts are resolved to ~{_EPS * dj ** 2:.1g} relative only "
                         "(eps (||Dm|| / w_c)^2)")
        if zj > 0 and not tj <= PRECISION_RTOL:
            notes.append(f"{int(zj)} stiffness eigenvalue(s) counted as zero under a "
                         f"tolerance of {tj:.3g} w_c^2 (stiffnesses up to "
                         f"{tj / (ZERO_RTOL * n * _EPS):.3g} w_c^2): they may be attitude "
                         "stiffnesses")
        out[j] = "; ".join(notes)
    return out


def _join(*notes: str) -> str:
    return "; ".join(x for x in notes if x)


def _precision(cols, i: int, note: str = "") -> None:
    """Mark row ``i`` (one with a verdict) ``precision_limited`` where ``note`` says why or
    its numbers are not finite; the note goes first in its message."""
    if not math.isfinite(cols["max_real_rad_s"][i]):
        note = _join(note, f"max real part {cols['max_real_rad_s'][i]}")
    if math.isnan(cols["min_damping_ratio"][i]):
        note = _join(note, "min damping ratio undefined (NaN)")
    if note:
        cols["status"][i] = PRECISION_LIMITED
        cols["message"][i] = _join("precision limited: " + note, cols["message"][i])


def _error(cols, i: int, err: Exception) -> None:
    """Row ``i`` without a verdict: ``no_equilibrium`` for an
    :class:`~gyricstab.errors.EquilibriumError` (a slack tether, no admissible equilibrium),
    else ``error``; the verdict column holds the status, the message the error."""
    status = NO_EQUILIBRIUM if isinstance(err, EquilibriumError) else ERROR
    cols["verdict"][i] = status
    cols["status"][i] = status
    cols["message"][i] = f"{type(err).__name__}: {' '.join(str(err).split())}"


def _fallback(cols, i: int, system_at):
    """One point through gs.linearize + gs.assess (the ambiguous and the failing points).

    Any exception is this point's row (``no_equilibrium`` or ``error``), never the sweep's
    end.  Returns the point's mode data (None where there is none)."""
    try:
        system = system_at(i)
        with np.errstate(all="ignore"):  # an extreme point's overflow is its row, not noise
            lin = linearize(system)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", StabilityWarning)
            r = assess(lin)
        nm = mass_normalize(lin.mass, lin.gyric, lin.damping, lin.stiffness)
    except Exception as err:  # a point's failure is its row
        _error(cols, i, err)
        return None
    zetas = [m.damping_ratio for m in r.modes if not math.isnan(m.damping_ratio)]
    cols["verdict"][i] = r.verdict
    cols["theorem"][i] = r.theorem
    cols["max_real_rad_s"][i] = r.max_real
    cols["max_real_per_wc"][i] = r.max_real / lin.orbit_rate
    cols["efold_orbits"][i] = float(efold_orbits(cols["max_real_per_wc"][i]))
    cols["min_damping_ratio"][i] = min(zetas) if zetas else np.nan
    cols["stiffness_negative"][i] = r.inertia["stiffness"][2]
    cols["stiffness_zero"][i] = r.inertia["stiffness"][1]
    cols["damping_pervasive"][i] = bool(r.damping_pervasive)
    cols["min_tension_N"][i] = lin.equilibrium.min_tension
    cols["k1"][i] = r.k1
    cols["k3"][i] = r.k3
    for c, v in zip(ATTITUDE_COLUMNS, lin.equilibrium.attitude_deg + 0.0, strict=True):
        cols[c][i] = float(v)
    cols["status"][i] = OK
    msgs = [" ".join(str(c.message).split()) for c in caught
            if issubclass(c.category, StabilityWarning)]
    cols["message"][i] = "; ".join(msgs)
    note = _scale_notes(nm.damping[None], nm.stiffness[None], [lin.orbit_rate],
                        [r.inertia["stiffness"][1]])[0]
    if getattr(r, "precision_limited", False):  # assess's own flag (theory, issue 11 item 4)
        note = _join(note, str(getattr(r, "precision_note", "")) or "flagged by assess")
    _precision(cols, i, note)
    try:
        w, X = block_eig(normalized_state_matrix(nm.stiffness, nm.gyric, nm.damping)[None])
        return _mode_data(w, X, nm.inverse_factor[None], nm.gyric[None],
                          np.array([lin.orbit_rate]))[0]
    except Exception:  # the row stands without its modes
        return None


# ------------------------------------------------------------------------------------------
# mode data and branch tracking (modes table)
# ------------------------------------------------------------------------------------------
def _mode_data(w, X, Li, Gm, rate) -> list:
    """Per point: (frequency, growth, zeta, label, krein, mass-normalized shapes, w_c)."""
    out = []
    L = np.linalg.inv(Li)
    for j in range(w.shape[0]):
        keep = np.nonzero(w[j].imag >= 0)[0]
        lam = w[j, keep]
        order = np.lexsort((lam.real, lam.imag))
        keep, lam = keep[order], lam[order]
        Y = X[j, :9, keep]  # (k, 9): mass-normalized coordinates y = L^T u
        U = Y @ Li[j]  # rows u^T = y^T L^-1, i.e. u = L^-T y
        Mu = Y @ L[j].T  # M u = L y
        ke = np.real(np.sum(np.conj(U) * Mu, -1))
        part = np.real(np.conj(U) * Mu) / np.where(ke > 0, ke, 1.0)[:, None]
        labels = mode_labels(part, COORDINATES, lam.imag > 0)  # distinct (issue 15)
        om = lam.imag
        energy = krein_energy(Y, Gm[j], om)
        krein = np.where(om > 0, np.sign(energy), 0).astype(int)
        absl = np.abs(lam)
        with np.errstate(all="ignore"):
            zeta = np.where(absl > 0, -lam.real / absl, np.nan)
        norm = np.linalg.norm(Y, axis=-1, keepdims=True)
        out.append((om.copy(), lam.real.copy(), zeta, labels, krein,
                    Y / np.where(norm > 0, norm, 1.0), float(rate[j])))
    return out


class _Tracker:
    """Assigns branch ids by MAC with the neighbouring point (previous point on the same
    line of the grid's last axis; the first point of a line against the first of the last)."""

    def __init__(self, shape: tuple[int, ...], mode: str):
        self.line = shape[-1] if mode == "grid" else 0
        self.prev = None  # (shapes, ids)
        self.line_first = None
        self.next_id = 0

    def state(self) -> dict:
        return {"prev": self.prev, "line_first": self.line_first, "next_id": self.next_id}

    def restore(self, st: dict) -> None:
        self.prev, self.line_first, self.next_id = st["prev"], st["line_first"], st["next_id"]

    def assign(self, point: int, Y: np.ndarray | None) -> np.ndarray:
        from scipy.optimize import linear_sum_assignment

        if Y is None:
            return np.zeros(0, dtype=int)
        starts_line = self.line and point % self.line == 0
        ref = self.line_first if starts_line else self.prev
        ids = np.full(Y.shape[0], -1, dtype=int)
        if ref is not None and len(ref[1]) and len(Y):
            mac = np.abs(np.conj(Y) @ ref[0].T) ** 2
            r, c = linear_sum_assignment(-mac)
            for a, b in zip(r, c, strict=True):
                if mac[a, b] >= 0.5:
                    ids[a] = ref[1][b]
        for a in np.nonzero(ids < 0)[0]:
            ids[a] = self.next_id
            self.next_id += 1
        self.prev = (Y, ids)
        if starts_line or self.line_first is None:
            self.line_first = (Y, ids)
        return ids


# ------------------------------------------------------------------------------------------
# a chunk's tables
# ------------------------------------------------------------------------------------------
def _frame(plan: SweepPlan, start: int, stop: int, cols: dict):
    vals = plan.values(start, stop)
    return points_frame({c: vals[:, j] for j, c in enumerate(plan.columns)}, cols,
                        plan.system.name, plan.system.orbit.mean_motion)


def _mode_frame(plan: SweepPlan, start: int, stop: int, mdata: list, tracker: _Tracker):
    import pandas as pd

    vals = plan.values(start, stop)
    rows: dict[str, list] = {c: [] for c in (*plan.columns, *MODE_COLUMNS)}
    for k, d in enumerate(mdata):
        point = start + k
        ids = tracker.assign(point, None if d is None else d[5])
        if d is None:
            continue
        om, gr, zeta, labels, krein, _, rate = d
        for m in range(len(om)):
            for j, c in enumerate(plan.columns):
                rows[c].append(vals[k, j])
            rows["point"].append(point)
            rows["mode"].append(m)
            rows["branch"].append(int(ids[m]))
            rows["frequency_rad_s"].append(float(om[m]))
            rows["frequency_per_wc"].append(float(om[m]) / rate)
            rows["growth_rate_rad_s"].append(float(gr[m]))
            rows["damping_ratio"].append(float(zeta[m]))
            rows["label"].append(labels[m])
            rows["krein"].append(int(krein[m]))
    return pd.DataFrame(rows)


# ------------------------------------------------------------------------------------------
# the public entry point: plan -> executor -> stream
# ------------------------------------------------------------------------------------------
def sweep(system, axes, mode: str = "grid", *, workers: int | None = None, client=None,
          scheduler: str | None = None, path=None, modes_path=None,
          chunk_size: int = DEFAULT_CHUNK_SIZE, progress: bool | None = None,
          return_frame: bool = True, modes: bool = False):
    """Sweep parameters of a system: one row per point (:data:`COLUMNS`).

    Parameters
    ----------
    system : TetheredSystem, dict or path
        The base system; a dict of ``plate_antenna`` parameters (needed for ``preset.*``
        axes); or a system TOML file.  On an eccentric orbit (or with an
        ``orbit.eccentricity`` axis) the points go through :func:`gyricstab.floquet`.
    axes : mapping path -> values, or sequence of Axis
        In order; the first axis varies slowest in a grid.  ``Axis(..., scale=True)``
        multiplies the base value (column ``scale:<path>``).
    mode : {"grid", "zip"}
    workers : int, optional
        Local processes (default: every core).  1 runs in this process.  A sweep of one
        chunk always runs here.
    client : dask.distributed.Client, optional
        Run the chunks on this Dask cluster.
    scheduler : str, optional
        Address of a Dask scheduler to connect to (instead of ``client``); one that does not
        answer within :data:`~gyricstab.analysis.sweepio.SCHEDULER_TIMEOUT` seconds is an
        error, before any work.
    path : str or Path, optional
        Stream the rows to this CSV (via ``<path>.partial``, renamed when complete: an
        existing file is replaced only then, atomically).  Running the same sweep again
        after an interruption resumes where it stopped, once the partial files are verified
        against their sidecar (else it starts again from zero and says why on stderr).  Two
        sweeps on one output at the same time: the second refuses (a lock, ``<path>.lock``).
        :func:`gyricstab.read_sweep` reads it back.
    modes_path : str or Path, optional
        Also write the modes table (:data:`MODE_COLUMNS`, branches tracked by MAC); needs
        ``path``.
    chunk_size : int
        Points per chunk: the unit of work, of streaming and of resuming.  The results do not
        depend on it.
    progress : bool, optional
        Progress bar on stderr; default: only on a terminal and not under ``CI``.
    return_frame : bool
        False (needs ``path``): keep no rows in memory beyond the chunks in flight, and
        return a :class:`~gyricstab.analysis.sweepio.SweepSummary` instead of the frame (the
        counts of each verdict and status, the fallback rows); read the table back with
        :func:`gyricstab.read_sweep`.  The way to run a grid of more than
        :data:`MAX_FRAME_POINTS` points.
    modes : bool
        True: also return the modes table (:data:`MODE_COLUMNS`) in memory, as
        ``(points, modes)``.  With ``path``, give ``modes_path`` too (a resumed sweep reads
        the modes of its earlier chunks back from there).

    Returns
    -------
    pandas.DataFrame, (pandas.DataFrame, pandas.DataFrame) or SweepSummary
        Axis columns then :data:`COLUMNS`, one row per point, in point order.
        ``df.attrs["fallback_rows"]`` (a tuple of int, ascending) gives the row positions
        (0-based, in point order; ``df.iloc`` positions of the returned frame) of the points
        that left the batched path and were evaluated one by one by :func:`gyricstab.linearize`
        and :func:`gyricstab.assess`: the points the batch could not decide, and those whose
        batched equilibrium failed (which may end as error rows).  Every other ``ok`` row was
        decided by the batched path.  It is not written to the CSV; a resumed run reports the
        rows of the chunks done before the interruption too.  With ``return_frame=False``,
        the summary.

    Raises
    ------
    ConfigError, ParameterError
        Before any work starts: a bad sweep (unknown path, empty axis, bad value, an
        eccentricity outside [0, 1)); ``path`` or ``modes_path`` a directory, or one file
        for both; a frame of more than :data:`MAX_FRAME_POINTS` points to return; another
        sweep writing the same output; a Dask scheduler that does not answer.  During the
        sweep: an output that cannot be written (a full disk): the chunks written are kept
        for a resume.

    Examples
    --------
    >>> import gyricstab as gs
    >>> df = sweep({"length": 120.0, "width": 80.0},
    ...            {"preset.stiffness": [2e4, 100.0]}, progress=False)
    >>> df["verdict"].tolist(), df["status"].tolist()
    (['asymptotically_stable', 'no_equilibrium'], ['ok', 'no_equilibrium'])
    >>> df["message"][1][:17]
    'SlackTetherError:'

    Streamed, without the frame:

    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "k.csv"
    >>> s = sweep({"length": 120.0, "width": 80.0}, {"preset.stiffness": [2e4, 3e4]},
    ...           path=out, return_frame=False, progress=False)
    >>> s.n_points, s.statuses, len(gs.read_sweep(out))
    (2, {'ok': 2}, 2)
    """
    plan = sweep_plan(system, axes, mode, check_values=False)
    inputs = [system] if isinstance(system, str | os.PathLike) else []
    workers = _check_run(plan, chunk_size, path, modes_path, workers, return_frame, inputs)
    boolean("modes", modes)
    if modes and not return_frame:
        raise ParameterError("modes", modes, "False with return_frame=False (the modes table "
                             "is then streamed to modes_path)")
    if modes and path is not None and modes_path is None:
        raise ParameterError("modes_path", None, "a path for the modes table beside path, "
                             "with modes=True")
    _check_values(plan)  # after the size: a huge grid is refused without a look at its values
    want_modes = modes_path is not None or modes
    mframes: list = []
    own_client = None
    if scheduler is not None and client is None:
        own_client = client = dask_client(scheduler)  # before any file: a dead one fails here
    bounds = _Chunks(plan.n_points, chunk_size)
    tracker = _Tracker(plan.shape, plan.mode)
    stream, done = None, 0
    frames: list = []
    fallback_rows: list[int] = []
    counts: dict = {"verdict": {}, "status": {}}  # of the rows streamed without a frame
    try:
        if path is not None:
            stream = SweepStream(Path(path), modes_path,
                                 plan.fingerprint(chunk_size, want_modes),
                                 chunk_size=chunk_size, n_points=plan.n_points)
            done = _resume(stream, tracker, chunk_size, plan.n_points)
        # kept only for a frame to return that is not read back from the file
        keep = return_frame and (stream is None or not done)
        bar = progress_bar(plan.n_points, min(done * chunk_size, plan.n_points), progress)
        try:
            results = run_chunks(_evaluate_rows, plan, bounds.after(done), want_modes,
                                 workers=workers, client=client)
            for k, res in enumerate(results):
                a, b = bounds[done + k]
                frame = res["frame"]
                mframe = _mode_frame(plan, a, b, res["modes"], tracker) if want_modes else None
                fallback = [a + i for i in res["fallback"]]
                fallback_rows.extend(fallback)
                if stream is not None:
                    stream.append(frame, mframe, header=(done + k == 0),
                                  tracker_state=tracker.state() if want_modes else None,
                                  fallback=fallback)
                if keep:
                    frames.append(frame)
                    if modes:
                        mframes.append(mframe)
                elif not return_frame:
                    for c in counts:
                        for v, m in frame[c].value_counts(sort=False).items():
                            counts[c][v] = counts[c].get(v, 0) + int(m)
                bar.update(b - a)
        finally:
            bar.close()
        df = _result(plan, stream, done, frames, fallback_rows, return_frame, counts)
        if not modes:
            return df
        return df, _modes_result(stream, done, mframes)
    finally:
        if stream is not None:
            stream.close()
        if own_client is not None:
            own_client.close()


def _modes_result(stream, done: int, mframes: list):
    """The modes table returned with ``modes=True``: the chunks' tables, or (after a
    resume) the modes file read back."""
    import pandas as pd

    if stream is not None and done:
        return read_sweep(stream.files.modes_path)
    if not mframes:
        return pd.DataFrame(columns=list(MODE_COLUMNS))
    return pd.concat(mframes, ignore_index=True)


def sweep_summary(df) -> str:
    """The counts of a points table in one line: the verdicts (of the rows that have one),
    then the statuses other than ``ok``, in the order of
    :data:`gyricstab.model.status.STATUSES` (what ``gyricstab sweep`` prints).

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"verdict": ["unstable", "no_equilibrium", "asymptotically_stable",
    ...                                "asymptotically_stable"],
    ...                    "status": ["ok", "no_equilibrium", "precision_limited", "ok"]})
    >>> sweep_summary(df)
    'asymptotically_stable 2, unstable 1; no equilibrium 1, precision limited 1'
    """
    judged = df["verdict"][df["status"].isin(VERDICT_STATUSES)].value_counts()
    return summary_line(judged.to_dict(), df["status"].value_counts().to_dict())


def summary_line(verdicts: dict, statuses: dict) -> str:
    """:func:`sweep_summary` from counts (``SweepSummary.verdicts``, ``.statuses``): the
    verdict words, then the statuses other than ``ok``.

    Examples
    --------
    >>> summary_line({"unstable": 1, "no_equilibrium": 2}, {"ok": 1, "no_equilibrium": 2})
    'unstable 1; no equilibrium 2'
    """
    order = ("asymptotically_stable", "stable", "drift", "unstable")
    # a row without a verdict carries its status in the verdict column: not a verdict
    verdicts = {v: n for v, n in verdicts.items() if v not in STATUSES}
    names = [v for v in order if v in verdicts] + sorted(set(verdicts) - set(order))
    words = ", ".join(f"{v} {int(verdicts[v])}" for v in names)
    said = ", ".join(f"{st.replace('_', ' ')} {int(statuses[st])}"
                     for st in [*STATUSES, *sorted(set(statuses) - set(STATUSES))]
                     if st != OK and st in statuses)
    return "; ".join(x for x in (words, said) if x)


#: The largest frame :func:`sweep` returns [points]: at about :data:`FRAME_BYTES_PER_POINT`
#: a row, some 1.3 GiB.  A larger grid streams to a file (``path=``, ``return_frame=False``).
MAX_FRAME_POINTS = 4_000_000
#: The memory a returned frame takes per point [bytes], measured (benchmarks/memory_bench.py).
FRAME_BYTES_PER_POINT = 350
#: The largest sweep at all [points]: the points are numbered by 64-bit integers.
MAX_POINTS = 2**63 - 1


class _Chunks:
    """The chunks' ``(start, stop)`` bounds, made when asked (a huge sweep has millions)."""

    def __init__(self, n: int, size: int, first: int = 0):
        self.n, self.size, self.first = n, size, first

    def __len__(self) -> int:
        return max(-(-self.n // self.size) - self.first, 0)

    def __getitem__(self, k: int) -> tuple[int, int]:
        a = (self.first + k) * self.size
        return a, min(a + self.size, self.n)

    def __iter__(self):
        return (self[k] for k in range(len(self)))

    def after(self, done: int) -> _Chunks:
        return _Chunks(self.n, self.size, self.first + done)


def _check_run(plan: SweepPlan, chunk_size, path, modes_path, workers, return_frame,
               inputs=()) -> int:
    """Validate the run options before any work; returns the number of workers."""
    if not (isinstance(chunk_size, int) and not isinstance(chunk_size, bool)
            and chunk_size > 0):
        raise ParameterError("chunk_size", chunk_size, "a positive integer")
    if modes_path is not None and path is None:
        raise ParameterError("modes_path", str(modes_path), "also a path for the point table")
    boolean("return_frame", return_frame)
    for name, p in (("path", path), ("modes_path", modes_path)):
        if p is not None and Path(p).is_dir():
            raise ConfigError(f"{name} = {shown_path(p)}: is a directory, expected a CSV file "
                              "to write")
    if path is not None and modes_path is not None and _same_file(path, modes_path):
        raise ConfigError(f"modes_path = {shown_path(modes_path)}: the same file as path; "
                          "expected another file for the modes table")
    for name, p in (("path", path), ("modes_path", modes_path)):
        for i in inputs:
            if p is not None and _same_file(p, i):
                raise ConfigError(f"{name} = {shown_path(p)}: is the system file the sweep "
                                  "reads; an output never overwrites an input")
    n = plan.n_points
    if n > MAX_POINTS:
        raise ConfigError(f"the sweep has {n:,} points: more than {MAX_POINTS:,}, the most "
                          "that can be numbered")
    if return_frame and n > MAX_FRAME_POINTS:
        gib = n * FRAME_BYTES_PER_POINT / 2**30
        raise ConfigError(
            f"the sweep has {n:,} points: its frame would take about {gib:,.1f} GiB "
            f"({FRAME_BYTES_PER_POINT} B a point; at most {MAX_FRAME_POINTS:,} points are "
            "returned as a frame); stream it to a file instead: sweep(..., path='out.csv', "
            "return_frame=False), then gs.read_sweep('out.csv') or pandas.read_csv(..., "
            "chunksize=...) to read it")
    if not return_frame and path is None:
        raise ParameterError("return_frame", False, "True, or a path to stream the rows to")
    if workers is None:
        workers = os.cpu_count() or 1
    if not (isinstance(workers, int) and not isinstance(workers, bool) and workers >= 1):
        raise ParameterError("workers", workers, "a positive integer")
    return workers


def _same_file(a, b) -> bool:
    a, b = Path(a), Path(b)
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return os.path.abspath(a) == os.path.abspath(b)


def _resume(stream: SweepStream, tracker: _Tracker, chunk_size: int, n_points: int) -> int:
    """Open the stream (it takes the output's lock); on a resume restore the tracker and
    say so, on a partial run that cannot be resumed say why it starts again (one line on
    stderr).  Returns the chunks already done."""
    done = stream.open()
    if done:
        if stream.tracker_state is not None:
            tracker.restore(stream.tracker_state)
        have = min(done * chunk_size, n_points)
        print(f"gyricstab sweep: resuming {shown_path(stream.partial)}: {have} of {n_points} "
              "points already done", file=sys.stderr)
    elif stream.restarted is not None:
        print(f"gyricstab sweep: restarting {shown_path(stream.partial)} from zero: "
              f"{stream.restarted}", file=sys.stderr)
    return done


def _result(plan: SweepPlan, stream, done: int, frames: list, fallback_rows: list[int],
            return_frame: bool = True, counts: dict | None = None):
    """The returned frame: the chunks' frames, or (after a resume) the file read back; or,
    without a frame, the summary (its counts those of the rows streamed, or after a resume
    the file's, counted in blocks)."""
    import pandas as pd

    replaced: tuple = ()
    if stream is not None:
        replaced = stream.finish()
        fallback_rows = stream.fallback_rows
    if not return_frame:
        if done or counts is None:
            counts = count_table(stream.path)
        return SweepSummary(path=stream.path, modes_path=stream.files.modes_path,
                            n_points=plan.n_points, verdicts=counts["verdict"],
                            statuses=counts["status"],
                            fallback_rows=tuple(sorted(fallback_rows)), replaced=replaced)
    if stream is not None and done:
        df = read_sweep(stream.path)
    elif not frames:
        df = typed_points(empty_frame(plan.columns, COLUMNS), plan.columns)
    else:
        df = pd.concat(frames, ignore_index=True)
    # the same attrs whether the frame was kept, read back after a resume, or empty
    df.attrs.update(table_attrs(plan.columns, plan.system.name, plan.system.orbit.mean_motion))
    df.attrs["fallback_rows"] = tuple(sorted(fallback_rows))
    return df
