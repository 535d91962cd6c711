"""Parameter sweeps: stability maps as tidy tables, evaluated in batches.

One job: the sweep engine.  A sweep is a base system (a
:class:`~gyricstab.model.system.TetheredSystem`, or the parameters of the ``plate_antenna``
preset) and axes (:class:`~gyricstab.model.spec.Axis`: a parameter path and its values),
combined as a full grid (the first axis varies slowest) or zipped: its plan
(:func:`sweep_plan`).  Every point becomes one row of :data:`COLUMNS`; a point that fails (no
equilibrium, a slack tether, a solve that does not converge) becomes a row with
``status = "error"`` and the reason.  :func:`sweep` runs a plan chunk by chunk
(:func:`evaluate_chunk`) through :mod:`gyricstab.analysis.sweepio`, which runs the chunks (in
this process, local processes or Dask) and streams their rows to CSV.

How a chunk of points is evaluated (no per-point Python work on the common path):

1. the arrays of the chunk (:class:`~gyricstab.core.dynamics.SystemArrays` with a batch dimension)
   are set by array operations from the base system (preset parameters need one
   ``plate_antenna`` call per point);
2. :func:`~gyricstab.core.eq53.solve_equilibrium` solves every equilibrium at once: the
   fast nadir solve where the point is aligned and its tensions resolved, the relative
   (tilted, stretch-resolved) solve for the others (asymmetric designs, stiff tethers);
   the tensions give the slack-tether check;
3. :func:`~gyricstab.core.eq54.eq54_relative` builds Eq. 54 (about a tilted equilibrium in
   coordinates relative to it; :func:`~gyricstab.core.eq54.eq54_matrices` itself for an
   aligned one, to the bit as before); the matrices are mass-normalized
   (``L^-1 K L^-T`` with ``M = L L^T``, as :func:`gyricstab.assess` does) and
   :func:`gyricstab.inertia` counts the signs of ``K + C + g``;
4. the eigenvalues, eigenvectors and their resolution ``10 eps ||A|| kappa_j`` of the whole
   stack are computed at once (the rule of
   :func:`gyricstab.theory.stability.eigenvalue_resolution`);
5. :func:`gyricstab.theory.classify.classify_batch` gives verdict and theorem from the
   theorem registry's batched rules: real parts far from zero decide at once; near-axis real
   parts get their exact resolution and first-order growth rates from the undamped modes,
   pervasiveness per weakly damped mode and drift (a free coordinate the damping misses) are
   tested as :func:`gyricstab.assess` tests them, and what that screen cannot separate (close
   clusters) goes through assess's own analysis, batched.  Every point with an equilibrium is
   decided in the batch, with every column equal to ``gs.assess``'s; only a point whose
   batched equilibrium fails is evaluated one by one (``df.attrs["fallback_rows"]``).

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
from ..core.eq53 import solve_equilibrium
from ..core.eq54 import COORDINATES, eq54_matrices, eq54_relative
from ..errors import ConfigError, GyricstabError, ParameterError
from ..model.paths import parse_path
from ..model.presets import preset_parameters
from ..model.spec import Axis
from ..model.system import TetheredSystem
from ..theory.classify import classify_batch
from ..theory.modes import coordinate_label
from ..theory.spectral import krein_energy, mass_normalize, normalized_state_matrix
from ..theory.stability import StabilityWarning, assess
from .linearize import linearize
from .periodic import check_eccentricity
from .sweepfloquet import evaluate_floquet_chunk, is_eccentric
from .sweepio import SweepStream, dask_client, progress_bar, read_sweep, run_chunks
from .sweepschema import (
    ATTITUDE_COLUMNS,
    COLUMNS,
    FORMAT_VERSION,
    MODE_COLUMNS,
    empty_columns,
    empty_frame,
    typed_points,
)

__all__ = [
    "COLUMNS",
    "DEFAULT_CHUNK_SIZE",
    "MODE_COLUMNS",
    "Axis",
    "SweepPlan",
    "chunk_state_matrices",
    "evaluate_chunk",
    "point_system",
    "sweep",
    "sweep_plan",
]

#: Points per chunk (the unit of work, of streaming and of resuming).
DEFAULT_CHUNK_SIZE = 1024

_BATCH_ITER = 30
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


def sweep_plan(system, axes, mode: str = "grid") -> SweepPlan:
    """Validate a sweep and return its plan (used by :func:`sweep`; exposed for tools).

    ``system`` is a TetheredSystem, a dict of ``plate_antenna`` parameters (optionally with
    ``family``), or the path of a system TOML file.  Every axis value is checked on the base
    system here, so that a bad value is an error before any work starts.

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
    shape = tuple(len(a) for a in axes) if mode == "grid" else (len(axes[0]),)
    order = SystemArrays.from_system(base).order
    sel = tuple(_tether_selection(base, a.path, order) for a in axes)
    fast = preset is None or not any(a.path.startswith("preset.") for a in axes)
    if any(s is None and not a.path.startswith("preset.") and a.path not in _FAST_SIMPLE
           for a, s in zip(axes, sel, strict=True)):
        fast = False
    plan = SweepPlan(system=base, preset=preset, axes=axes, mode=mode, shape=shape,
                     n_points=int(np.prod(shape)), fast=fast, tether_sel=sel)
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


def _check_values(plan: SweepPlan) -> None:
    """Every axis value on the base system: a bad value is a spec error, before any work."""
    n = len(plan.axes)
    for i, a in enumerate(plan.axes):
        for v in a.values:
            try:
                s = point_system(plan, [v if j == i else None for j in range(n)])
            except ParameterError as err:
                raise ParameterError(a.column, v, f"{err.expected} ({err.field})") from None
            except GyricstabError:
                continue  # a point failure (e.g. a designed length), reported as a row
            _require_circular(s)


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
    good, items, guesses = [], [], []
    for i in range(vals.shape[0]):
        try:
            s = system_at(i)
        except GyricstabError as err:
            _error(cols, i, err)
            continue
        good.append(i)
        items.append(SystemArrays.from_system(s))
        guesses.append([s.p1.position, s.p2.position])
    if not good:
        return None
    return _Batch(SystemArrays.stack(items), np.array(guesses, dtype=float),
                  np.array(good, dtype=int))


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


def _equilibria(batch: _Batch) -> _Equilibria:
    """The batch's equilibria and the checks that keep a point on the batched path."""
    arrays = batch.arrays
    with np.errstate(all="ignore"):
        # points slower than _BATCH_ITER go to equilibrium() one by one (same answer, and
        # the batch does not wait for them)
        sol = solve_equilibrium(arrays, batch.guess, max_iter=_BATCH_ITER)
    tens = sol.tensions
    min_t = tens.min(-1) if tens.shape[-1] else np.full(len(batch.ok), np.nan)
    fine = (sol.converged & (min_t > 0) & np.all(np.isfinite(sol.p), (-2, -1))
            & np.all(np.isfinite(sol.attitude), -1))
    return _Equilibria(sol.p, min_t, sol.inertia_O, fine, sol.attitude, tens,
                       sol.method != "nadir")


class _Normalized(NamedTuple):
    Li: np.ndarray  # L^-1, M = L L^T
    Gm: np.ndarray
    Dm: np.ndarray
    Km: np.ndarray  # L^-1 (K + C + g) L^-T


def _normalized(arrays: SystemArrays, eq: _Equilibria, sub: np.ndarray) -> _Normalized:
    """Eq. 54 of the points ``sub`` of the batch, mass-normalized: the nadir-aligned ones by
    :func:`eq54_matrices` (as before, to the bit), the others about their attitude in
    relative coordinates, the elastic block from the resolved tensions."""
    p, resolved = eq.p[sub], eq.resolved[sub]
    if not resolved.any():
        mats = eq54_matrices(arrays, p)
    else:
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
    M = 0.5 * (mats["mass"] + np.swapaxes(mats["mass"], -1, -2))
    G = 0.5 * (mats["gyric"] - np.swapaxes(mats["gyric"], -1, -2))
    D = 0.5 * (mats["damping"] + np.swapaxes(mats["damping"], -1, -2))
    Ks = mats["elastic"] + mats["centrifugal"] + mats["gravity"]
    Ks = 0.5 * (Ks + np.swapaxes(Ks, -1, -2))
    return _Normalized(*mass_normalize(M, G, D, Ks))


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
    eq = _equilibria(batch)
    sub = np.nonzero(eq.fine)[0]
    if not len(sub):
        return _Batched(batch, eq, sub, None, None)
    arrays = batch.arrays.take(sub)
    return _Batched(batch, eq, sub, arrays, _normalized(arrays, eq, sub))


def evaluate_chunk(plan: SweepPlan, start: int, stop: int, modes: bool = False) -> dict:
    """Evaluate points ``start .. stop-1`` of a plan: the row columns (and mode data).

    Returns a dict ``{"columns": {name: array}, "modes": list or None, "fallback": list}``;
    ``fallback`` lists the points (positions in the chunk) that went one by one through
    :func:`gyricstab.linearize` and :func:`gyricstab.assess` instead of the batched path.
    Deterministic (the same points give the same numbers whatever else is in the chunk).

    Examples
    --------
    >>> import gyricstab as gs
    >>> plan = sweep_plan(gs.plate_antenna(length=120.0, width=80.0),
    ...                   {"tethers.stiffness": [2e4, 100.0]})
    >>> res = evaluate_chunk(plan, 0, 2)
    >>> res["columns"]["status"].tolist(), res["fallback"]
    (['ok', 'error'], [1])
    """
    if is_eccentric(plan):  # no Eq. 54: the Floquet analysis, point by point
        return evaluate_floquet_chunk(plan, start, stop, modes, point_system)
    vals = plan.values(start, stop)
    n = vals.shape[0]
    cols = empty_columns(n)
    todo = np.zeros(n, dtype=bool)  # -> per-point fallback
    mode_data: list | None = [None] * n if modes else None
    system_at = _PointSystems(plan, vals)
    found = _batched_points(plan, vals, cols, system_at)
    if found is not None:
        batch, eq, sub, arrays, nm = found
        todo[batch.ok[~eq.fine]] = True  # equilibrium() gives the core's own message
        if nm is not None:
            idx = batch.ok[sub]
            rate = arrays.rate
            decided = _classify(cols, idx, nm, rate, eq.min_tension[sub], eq.inertia[sub],
                                eq.attitude[sub])
            todo[idx[~decided]] = True
            if modes:
                A = normalized_state_matrix(nm.Km, nm.Gm, nm.Dm)
                w, X = np.linalg.eig(A)
                for i, d in zip(idx, _mode_data(w, X, nm.Li, nm.Gm, rate), strict=True):
                    mode_data[i] = d
    fallback = [int(i) for i in np.nonzero(todo)[0]]
    for i in fallback:
        _fallback(cols, i, system_at)
    return {"columns": cols, "modes": mode_data, "fallback": fallback}


def _classify(cols: dict, idx: np.ndarray, nm: _Normalized, rate: np.ndarray,
              min_t: np.ndarray, inertia: np.ndarray, attitude: np.ndarray) -> np.ndarray:
    """The batched verdicts of points ``idx`` of the chunk, written into ``cols`` where
    decided; returns the decided mask.  ``inertia`` is the system inertia in F_O (its
    diagonal gives k1, k3), ``attitude`` the attitude offsets [rad]."""
    fast = classify_batch(nm.Km, nm.Gm, nm.Dm)
    k1, k3 = inertia_ratios(inertia)
    d = fast["decided"]
    at = idx[d]
    cols["verdict"][at] = fast["verdict"][d]
    cols["theorem"][at] = fast["theorem"][d]
    cols["max_real_rad_s"][at] = fast["max_real"][d]
    cols["max_real_per_wc"][at] = fast["max_real"][d] / rate[d]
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
    cols["status"][at] = "ok"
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


def _error(cols, i: int, err: Exception) -> None:
    cols["verdict"][i] = "error"
    cols["status"][i] = "error"
    cols["message"][i] = f"{type(err).__name__}: {' '.join(str(err).split())}"


def _fallback(cols, i: int, system_at) -> None:
    """One point through gs.linearize + gs.assess (the ambiguous and the failing points)."""
    try:
        system = system_at(i)
        lin = linearize(system)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", StabilityWarning)
            r = assess(lin)
    except (GyricstabError, np.linalg.LinAlgError) as err:
        _error(cols, i, err)
        return
    zetas = [m.damping_ratio for m in r.modes if not math.isnan(m.damping_ratio)]
    cols["verdict"][i] = r.verdict
    cols["theorem"][i] = r.theorem
    cols["max_real_rad_s"][i] = r.max_real
    cols["max_real_per_wc"][i] = r.max_real / lin.orbit_rate
    cols["min_damping_ratio"][i] = min(zetas) if zetas else np.nan
    cols["stiffness_negative"][i] = r.inertia["stiffness"][2]
    cols["stiffness_zero"][i] = r.inertia["stiffness"][1]
    cols["damping_pervasive"][i] = bool(r.damping_pervasive)
    cols["min_tension_N"][i] = lin.equilibrium.min_tension
    cols["k1"][i] = r.k1
    cols["k3"][i] = r.k3
    for c, v in zip(ATTITUDE_COLUMNS, lin.equilibrium.attitude_deg + 0.0, strict=True):
        cols[c][i] = float(v)
    cols["status"][i] = "ok"
    msgs = [" ".join(str(c.message).split()) for c in caught
            if issubclass(c.category, StabilityWarning)]
    cols["message"][i] = "; ".join(msgs)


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
        labels = [coordinate_label(COORDINATES[int(k)]) for k in np.argmax(part, -1)]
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
    import pandas as pd

    vals = plan.values(start, stop)
    data: dict[str, Any] = {c: vals[:, j] for j, c in enumerate(plan.columns)}
    for c in COLUMNS:
        data[c] = cols[c]
    return typed_points(pd.DataFrame(data), plan.columns)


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
          chunk_size: int = DEFAULT_CHUNK_SIZE, progress: bool | None = None):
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
        Address of a Dask scheduler to connect to (instead of ``client``).
    path : str or Path, optional
        Stream the rows to this CSV (via ``<path>.partial``, renamed when complete).  Running
        the same sweep again after an interruption resumes where it stopped.
        :func:`gyricstab.read_sweep` reads it back.
    modes_path : str or Path, optional
        Also write the modes table (:data:`MODE_COLUMNS`, branches tracked by MAC); needs
        ``path``.
    chunk_size : int
        Points per chunk: the unit of work, of streaming and of resuming.  The results do not
        depend on it.
    progress : bool, optional
        Progress bar on stderr; default: only on a terminal and not under ``CI``.

    Returns
    -------
    pandas.DataFrame
        Axis columns then :data:`COLUMNS`, one row per point, in point order.
        ``df.attrs["fallback_rows"]`` (a tuple of int, ascending) gives the row positions
        (0-based, in point order; ``df.iloc`` positions of the returned frame) of the points
        that left the batched path and were evaluated one by one by :func:`gyricstab.linearize`
        and :func:`gyricstab.assess`: the points the batch could not decide, and those whose
        batched equilibrium failed (which may end as error rows).  Every other ``ok`` row was
        decided by the batched path.  It is not written to the CSV; a resumed run reports the
        rows of the chunks done before the interruption too.

    Raises
    ------
    ConfigError, ParameterError
        A bad sweep (unknown path, empty axis, bad value): before any work starts.

    Examples
    --------
    >>> import gyricstab as gs
    >>> df = sweep({"length": 120.0, "width": 80.0},
    ...            {"preset.stiffness": [2e4, 100.0]}, progress=False)
    >>> df["verdict"].tolist(), df["status"].tolist()
    (['asymptotically_stable', 'error'], ['ok', 'error'])
    >>> df["message"][1][:17]
    'SlackTetherError:'
    """
    plan = sweep_plan(system, axes, mode)
    workers = _check_run(chunk_size, path, modes_path, workers)
    own_client = None
    if scheduler is not None and client is None:
        own_client = client = dask_client(scheduler)
    want_modes = modes_path is not None
    bounds = [(a, min(a + chunk_size, plan.n_points))
              for a in range(0, plan.n_points, chunk_size)]
    tracker = _Tracker(plan.shape, plan.mode)
    stream, done = None, 0
    if path is not None:
        stream = SweepStream(Path(path), modes_path, plan.fingerprint(chunk_size, want_modes))
        done = _resume(stream, tracker, chunk_size, plan.n_points)
    frames: list = []
    fallback_rows: list[int] = []
    keep = stream is None or not done  # else the frame is read back from the file
    bar = progress_bar(plan.n_points, min(done * chunk_size, plan.n_points), progress)
    try:
        results = run_chunks(evaluate_chunk, plan, bounds[done:], want_modes,
                             workers=workers, client=client)
        for k, res in enumerate(results):
            a, b = bounds[done + k]
            frame = _frame(plan, a, b, res["columns"])
            mframe = _mode_frame(plan, a, b, res["modes"], tracker) if want_modes else None
            fallback = [a + i for i in res["fallback"]]
            fallback_rows.extend(fallback)
            if stream is not None:
                stream.append(frame, mframe, header=(done + k == 0),
                              tracker_state=tracker.state() if want_modes else None,
                              fallback=fallback)
            if keep:
                frames.append(frame)
            bar.update(b - a)
    finally:
        bar.close()
        if own_client is not None:
            own_client.close()
    return _result(plan, stream, done, frames, fallback_rows)


def _check_run(chunk_size, path, modes_path, workers) -> int:
    """Validate the run options; returns the number of workers."""
    if not (isinstance(chunk_size, int) and chunk_size > 0):
        raise ParameterError("chunk_size", chunk_size, "a positive integer")
    if modes_path is not None and path is None:
        raise ParameterError("modes_path", str(modes_path), "also a path for the point table")
    if workers is None:
        workers = os.cpu_count() or 1
    if not (isinstance(workers, int) and workers >= 1):
        raise ParameterError("workers", workers, "a positive integer")
    return workers


def _resume(stream: SweepStream, tracker: _Tracker, chunk_size: int, n_points: int) -> int:
    """Open the stream; on a resume restore the tracker and say so (one line on stderr).
    Returns the chunks already done."""
    done = stream.open()
    if done:
        if stream.tracker_state is not None:
            tracker.restore(stream.tracker_state)
        have = min(done * chunk_size, n_points)
        print(f"gyricstab sweep: resuming {stream.partial}: {have} of {n_points} points "
              "already done", file=sys.stderr)
    return done


def _result(plan: SweepPlan, stream, done: int, frames: list, fallback_rows: list[int]):
    """The returned frame: the chunks' frames, or (after a resume) the file read back."""
    import pandas as pd

    if stream is not None:
        stream.finish()
        fallback_rows = stream.fallback_rows
    if stream is not None and done:
        df = read_sweep(stream.path)
    elif not frames:
        df = typed_points(empty_frame(plan.columns, COLUMNS), plan.columns)
    else:
        df = pd.concat(frames, ignore_index=True)
    df.attrs["fallback_rows"] = tuple(sorted(fallback_rows))
    return df
