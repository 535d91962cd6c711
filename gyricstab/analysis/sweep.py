"""Parameter sweeps: stability maps as tidy tables, evaluated in batches, in parallel.

A sweep is a base system (a :class:`~gyricstab.model.system.TetheredSystem`, or the parameters of
the ``plate_antenna`` preset) and axes (:class:`~gyricstab.model.spec.Axis`: a parameter path and
its values), combined as a full grid (the first axis varies slowest) or zipped.  Every point
becomes one row of :data:`COLUMNS`; a point that fails (no equilibrium, a slack tether, a
solve that does not converge) becomes a row with ``status = "error"`` and the reason.

How a chunk of points is evaluated (no per-point Python work on the common path):

1. the arrays of the chunk (:class:`~gyricstab.core.dynamics.SystemArrays` with a batch dimension)
   are set by array operations from the base system (preset parameters need one
   ``plate_antenna`` call per point);
2. :func:`~gyricstab.analysis.equilibrium.solve_positions` solves every equilibrium at once;
   tensions and the system inertia give the slack-tether and principal-axes checks;
3. :func:`~gyricstab.analysis.linearize.eq54_matrices` builds Eq. 54; the matrices are
   mass-normalized
   (``L^-1 K L^-T`` with ``M = L L^T``, as :func:`gyricstab.assess` does) and
   :func:`gyricstab.inertia` counts the signs of ``K + C + g``;
4. the eigenvalues, eigenvectors and their resolution ``10 eps ||A|| kappa_j`` of the whole
   stack are computed at once (the rule of
   :func:`gyricstab.theory.spectral.eigenvalue_resolution`);
5. :data:`gyricstab.theory.theorems.REGISTRY` gives the theorem.  A point is decided here
   only when the answer cannot depend on what the cheap path does not compute: every real
   part at least ``SEPARATION`` resolutions left of zero with ``K + C + g > 0``
   (Kelvin–Tait–Chetaev, asymptotically stable; the damping is then necessarily pervasive),
   or a real part that many resolutions right of zero where the theorem's verdict does not
   depend on pervasiveness (unstable).  Every other point -- a singular stiffness (the square
   plate's yaw drift), real parts within resolution of zero (the low-orbit antenna's 1e-12
   damping ratios), an even index with damping -- is handed to :func:`gyricstab.assess`,
   so the verdicts agree with ``gs.assess`` point by point.

``damping_pervasive`` is empty on unstable rows decided by the cheap path (the verdict did not
need it).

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
import inspect
import json
import math
import os
import sys
import warnings
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.arrays import SystemArrays, system_inertia
from ..core.tethers import tether_forces
from ..errors import ConfigError, GyricstabError, ParameterError
from ..model.spec import Axis
from ..model.system import TetheredSystem

__all__ = [
    "COLUMNS",
    "DEFAULT_CHUNK_SIZE",
    "MODE_COLUMNS",
    "SEPARATION",
    "Axis",
    "add_cli",
    "evaluate_chunk",
    "point_system",
    "sweep",
    "sweep_plan",
]

#: The result columns after the axis columns, in order.
COLUMNS = (
    "verdict", "theorem", "max_real_rad_s", "max_real_per_wc", "min_damping_ratio",
    "stiffness_negative", "stiffness_zero", "damping_pervasive", "min_tension_N", "k1", "k3",
    "status", "message",
)
#: Columns of the modes table after the axis columns.
MODE_COLUMNS = (
    "point", "mode", "branch", "frequency_rad_s", "frequency_per_wc", "growth_rate_rad_s",
    "damping_ratio", "label", "krein",
)
#: Points per chunk (the unit of work, of streaming and of resuming).
DEFAULT_CHUNK_SIZE = 1024
#: A real part decides on the cheap path only beyond this many eigenvalue resolutions.
SEPARATION = 10.0

_EPS = np.finfo(float).eps
_FORMAT_VERSION = 1
_BATCH_ITER = 30
_TETHER_ATTRS = {"length": "length", "stiffness": "stiffness", "k": "stiffness", "EA": "EA",
                 "damping": "damping"}
_FAST_SIMPLE = {"orbit.rate", "orbit.altitude", "orbit.eccentricity", "body.mass",
                "masses.P1.mass", "masses.P2.mass"}


# ------------------------------------------------------------------------------------------
# the plan: base system, axes, points
# ------------------------------------------------------------------------------------------
def _preset_defaults() -> dict[str, Any]:
    from ..model.presets import plate_antenna

    return {k: p.default for k, p in inspect.signature(plate_antenna).parameters.items()}


@dataclass(frozen=True)
class _Plan:
    system: TetheredSystem  # the base system (built from the preset when there is one)
    preset: tuple | None  # sorted preset parameters (key, value) or None
    axes: tuple[Axis, ...]
    mode: str
    shape: tuple[int, ...]
    n_points: int
    fast: bool
    tether_sel: tuple  # per axis: internal tether indices (or None)

    @property
    def columns(self) -> list[str]:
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
        text = repr((_FORMAT_VERSION, self.system, self.preset, self.axes, self.mode,
                     chunk_size, modes))
        return hashlib.sha256(text.encode()).hexdigest()


def sweep_plan(system, axes, mode: str = "grid"):
    """Validate a sweep and return its plan (used by :func:`sweep`; exposed for tools).

    ``system`` is a TetheredSystem, a dict of ``plate_antenna`` parameters (optionally with
    ``family``), or the path of a system TOML file.  Every axis value is checked on the base
    system here, so that a bad value is an error before any work starts.

    Raises
    ------
    ConfigError, ParameterError
        Unknown path, empty axis, a value outside its domain, zipped axes of unequal length.
    """
    preset = None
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
        known = set(_preset_defaults())
        for k in params:
            if k not in known:
                raise ConfigError(f"preset parameter {k!r}: expected one of {sorted(known)}")
        preset = tuple(sorted(params.items(), key=lambda kv: kv[0]))
        base = _build_preset(dict(preset), "preset")
    elif isinstance(system, TetheredSystem):
        base = system
    else:
        raise ParameterError("system", type(system).__name__,
                             "a TetheredSystem, preset parameters (dict) or a system file path")
    if isinstance(axes, Mapping):
        axes = [a if isinstance(a, Axis) else Axis(p, np.atleast_1d(a).tolist())
                for p, a in axes.items()]
    axes = tuple(axes)
    if not axes:
        raise ConfigError("axes: expected at least one axis")
    for a in axes:
        if not isinstance(a, Axis):
            raise ParameterError("axes", a, "Axis objects or a mapping path -> values")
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
            numeric = sorted(set(_preset_defaults()) - {"name", "mass_tether"})
            if name not in numeric:
                raise ParameterError(a.path, None,
                                     f"a numeric plate_antenna parameter (one of {numeric})")
    shape = tuple(len(a) for a in axes) if mode == "grid" else (len(axes[0]),)
    n_points = int(np.prod(shape))
    order = SystemArrays.from_system(base).order
    sel = []
    fast = preset is None or not any(a.path.startswith("preset.") for a in axes)
    for a in axes:
        s = _tether_selection(base, a.path, order)
        sel.append(s)
        if a.path.startswith("preset."):
            continue
        if s is None and a.path not in _FAST_SIMPLE:
            fast = False
    plan = _Plan(system=base, preset=preset, axes=axes, mode=mode, shape=shape,
                 n_points=n_points, fast=fast, tether_sel=tuple(sel))
    # every value on the base system: a bad value is a spec error, before any work
    for i, a in enumerate(axes):
        for v in a.values:
            vals = [v if j == i else None for j in range(len(axes))]
            try:
                point_system(plan, vals)
            except ParameterError as err:
                raise ParameterError(a.column, v, f"{err.expected} ({err.field})") from None
            except GyricstabError:
                pass  # a point failure (e.g. a designed length), reported as a row
    return plan


def _tether_selection(system, path: str, order) -> tuple | None:
    """Internal tether indices a tether path sets (None when not a tether path)."""
    import re

    m = re.match(r"^(tethers(?:\[[^\]]+\])?|tether_P1P2)\.(\w+)$", path)
    if not m or m.group(2) not in _TETHER_ATTRS:
        return None
    _, _, index = _parse(system, path)
    inv = {sys_i: k for k, sys_i in enumerate(order)}
    if index is None:
        return tuple(range(len(order)))
    return (inv[index],)


def _parse(system, path):
    from ..model.paths import parse_path

    p = parse_path(system, path)
    return p.target, p.field, (None if p.selection or p.tethers is None else p.tethers[0])


def _build_preset(params: dict, where: str) -> TetheredSystem:
    from ..model.presets import plate_antenna

    try:
        return plate_antenna(**params)
    except ParameterError as err:
        raise ParameterError(f"{where}.{err.field}", err.value, err.expected) from None


def point_system(plan: _Plan, values) -> TetheredSystem:
    """The system at one point (``values`` per axis; ``None`` keeps the base value).

    This is what the batched path computes without building systems; the fallback, the error
    messages and the tests use it.
    """
    if plan.preset is not None:
        params = dict(plan.preset)
        defaults = _preset_defaults()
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
# batched evaluation of one chunk
# ------------------------------------------------------------------------------------------
def _batch_arrays(plan: _Plan, vals: np.ndarray) -> tuple[SystemArrays, np.ndarray]:
    """Arrays of a chunk set by array operations from the base system (fast path)."""
    s = plan.system
    base = SystemArrays.from_system(s)
    n = vals.shape[0]
    order = base.order
    tethers = [s.tethers[i] for i in order]
    nt = len(tethers)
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
        elif p == "orbit.eccentricity":
            ecc = ecc * v if a.scale else v.copy()
        elif p == "body.mass":
            body_mass = body_mass * v if a.scale else v.copy()
        elif p in ("masses.P1.mass", "masses.P2.mass"):
            i = int(p[8]) - 1
            masses[:, i] = masses[:, i] * v if a.scale else v
    K = np.where(np.isnan(EA), K, EA / L)
    nb = base.tether_mass.shape[0]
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
    assert nt == nb + int(base.has_pp)
    guess = np.broadcast_to(np.array([s.p1.position, s.p2.position]), (n, 2, 3))
    return arrays, guess


def _empty_columns(n: int) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for c in COLUMNS:
        if c in ("verdict", "theorem", "status", "message"):
            out[c] = np.full(n, "", dtype=object)
        elif c == "damping_pervasive":
            out[c] = np.full(n, None, dtype=object)
        elif c in ("stiffness_negative", "stiffness_zero"):
            out[c] = np.full(n, -1, dtype=np.int64)
        else:
            out[c] = np.full(n, np.nan)
    return out


def evaluate_chunk(plan: _Plan, start: int, stop: int, modes: bool = False) -> dict:
    """Evaluate points ``start .. stop-1`` of a plan: the row columns (and mode data).

    Returns a dict ``{"columns": {name: array}, "modes": list or None, "fallback": list}``;
    ``fallback`` lists the points (positions in the chunk) that went one by one through
    :func:`gyricstab.linearize` and :func:`gyricstab.assess` instead of the batched path.
    Deterministic (the same points give the same numbers whatever else is in the chunk).
    """
    from ..theory.classify import classify_batch
    from ..theory.spectral import mass_normalize

    vals = plan.values(start, stop)
    n = vals.shape[0]
    cols = _empty_columns(n)
    todo = np.zeros(n, dtype=bool)  # -> per-point fallback
    built: dict[int, TetheredSystem] = {}
    if plan.fast:
        arrays, guess = _batch_arrays(plan, vals)
        ok = np.arange(n)
    else:
        good, items, guesses = [], [], []
        for i in range(n):
            try:
                s = point_system(plan, vals[i])
            except GyricstabError as err:
                _error(cols, i, err)
                continue
            built[i] = s
            good.append(i)
            items.append(SystemArrays.from_system(s))
            guesses.append([s.p1.position, s.p2.position])
        ok = np.array(good, dtype=int)
        if not len(ok):
            return {"columns": cols, "modes": [None] * n if modes else None, "fallback": []}
        arrays = SystemArrays.stack(items)
        guess = np.array(guesses, dtype=float)
    mode_data: list = [None] * n if modes else None

    def system_at(i: int) -> TetheredSystem:
        if i not in built:
            built[i] = point_system(plan, vals[i])
        return built[i]

    from ..core.eq53 import solve_positions
    from ..core.eq54 import eq54_matrices

    with np.errstate(all="ignore"):
        # points slower than _BATCH_ITER go to equilibrium() one by one (same answer, and
        # the batch does not wait for them)
        p, _, _, conv = solve_positions(arrays, guess, max_iter=_BATCH_ITER)
        _, tens = tether_forces(arrays, p, None, tension_only=False)
        I = system_inertia(arrays, p)
    diag = np.abs(np.diagonal(I, axis1=-2, axis2=-1))
    off = np.abs(I[..., [0, 0, 1], [1, 2, 2]]).max(-1)
    min_t = tens.min(-1) if tens.shape[-1] else np.full(len(ok), np.nan)
    fine = conv & (min_t > 0) & (off <= 1e-9 * diag.max(-1)) & np.all(np.isfinite(p), (-2, -1))
    for j in np.nonzero(~fine)[0]:
        todo[ok[j]] = True  # equilibrium() gives the core's own message (or succeeds)
    sub = np.nonzero(fine)[0]
    if len(sub):
        idx = ok[sub]
        arr = arrays.take(sub)
        ps = p[sub]
        mats = eq54_matrices(arr, ps)
        M = 0.5 * (mats["mass"] + np.swapaxes(mats["mass"], -1, -2))
        G = 0.5 * (mats["gyric"] - np.swapaxes(mats["gyric"], -1, -2))
        D = 0.5 * (mats["damping"] + np.swapaxes(mats["damping"], -1, -2))
        Ks = mats["elastic"] + mats["centrifugal"] + mats["gravity"]
        Ks = 0.5 * (Ks + np.swapaxes(Ks, -1, -2))
        Li, Gm, Dm, Km = mass_normalize(M, G, D, Ks)
        fast = classify_batch(Km, Gm, Dm, separation=SEPARATION)
        rate = arr.rate
        dI = np.diagonal(I[sub], axis1=-2, axis2=-1)
        k1 = (dI[:, 1] - dI[:, 2]) / dI[:, 0]
        k3 = (dI[:, 1] - dI[:, 0]) / dI[:, 2]
        dec = fast["decided"]
        todo[idx[~dec]] = True
        at, d = idx[dec], dec
        cols["verdict"][at] = fast["verdict"][d]
        cols["theorem"][at] = fast["theorem"][d]
        cols["max_real_rad_s"][at] = fast["max_real"][d]
        cols["max_real_per_wc"][at] = fast["max_real"][d] / rate[d]
        cols["min_damping_ratio"][at] = fast["min_damping_ratio"][d]
        cols["stiffness_negative"][at] = fast["n_neg"][d]
        cols["stiffness_zero"][at] = fast["n_zero"][d]
        cols["damping_pervasive"][at] = fast["pervasive"][d]
        cols["min_tension_N"][at] = min_t[sub[d]]
        cols["k1"][at] = k1[d]
        cols["k3"][at] = k3[d]
        cols["status"][at] = "ok"
        if modes:
            m = len(sub)
            A = np.zeros((m, 18, 18))
            A[:, :9, 9:] = np.eye(9)
            A[:, 9:, :9] = -Km
            A[:, 9:, 9:] = -(Gm + Dm)
            w, X = np.linalg.eig(A)
            mdat = _mode_data(w, X, Li, Gm, rate)
            for jj, i in enumerate(idx):
                mode_data[i] = mdat[jj]
    fallback = [int(i) for i in np.nonzero(todo)[0]]
    for i in fallback:
        _fallback(cols, i, system_at)
    return {"columns": cols, "modes": mode_data, "fallback": fallback}


def _error(cols, i: int, err: Exception) -> None:
    cols["verdict"][i] = "error"
    cols["status"][i] = "error"
    cols["message"][i] = f"{type(err).__name__}: {' '.join(str(err).split())}"


def _fallback(cols, i: int, system_at) -> None:
    """One point through gs.linearize + gs.assess (the ambiguous and the failing points)."""
    from ..theory.stability import StabilityWarning, assess
    from .linearize import linearize

    try:
        system = system_at(i)
        lin = linearize(system)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", StabilityWarning)
            r = assess(lin)
    except GyricstabError as err:
        _error(cols, i, err)
        return
    except np.linalg.LinAlgError as err:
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
    cols["status"][i] = "ok"
    msgs = [" ".join(str(c.message).split()) for c in caught
            if issubclass(c.category, StabilityWarning)]
    cols["message"][i] = "; ".join(msgs)


def _mode_data(w, X, Li, Gm, rate) -> list:
    """Per point: (frequency, growth, zeta, label, krein, mass-normalized shapes)."""
    from ..core.eq54 import COORDINATES
    from ..theory.modes import coordinate_label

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
        energy = np.real(np.einsum("ki,ki->k", np.conj(Y), 2 * om[:, None] * Y
                                   - 1j * (Y @ Gm[j].T)))
        krein = np.where(om > 0, np.sign(energy), 0).astype(int)
        absl = np.abs(lam)
        with np.errstate(all="ignore"):
            zeta = np.where(absl > 0, -lam.real / absl, np.nan)
        norm = np.linalg.norm(Y, axis=-1, keepdims=True)
        out.append((om.copy(), lam.real.copy(), zeta, labels, krein,
                    Y / np.where(norm > 0, norm, 1.0), float(rate[j])))
    return out


# ------------------------------------------------------------------------------------------
# branch tracking (modes table)
# ------------------------------------------------------------------------------------------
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
# tables, files
# ------------------------------------------------------------------------------------------
def _frame(plan: _Plan, start: int, stop: int, cols: dict):
    import pandas as pd

    vals = plan.values(start, stop)
    data: dict[str, Any] = {c: vals[:, j] for j, c in enumerate(plan.columns)}
    for c in COLUMNS:
        data[c] = cols[c]
    df = pd.DataFrame(data)
    return _typed(df, plan.columns)


def _typed(df, axis_columns):
    import pandas as pd

    for c in axis_columns:
        df[c] = df[c].astype(float)
    for c in ("max_real_rad_s", "max_real_per_wc", "min_damping_ratio", "min_tension_N", "k1",
              "k3"):
        df[c] = df[c].astype(float)
    for c in ("stiffness_negative", "stiffness_zero"):
        s = pd.Series(df[c], dtype="Int64")
        df[c] = s.mask(s < 0)
    df["damping_pervasive"] = pd.array(df["damping_pervasive"].astype(object), dtype="boolean")
    for c in ("verdict", "theorem", "status", "message"):
        df[c] = df[c].fillna("").astype(str)
    return df


def _mode_frame(plan: _Plan, start: int, stop: int, mdata: list, tracker: _Tracker):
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


class _Stream:
    """A CSV written chunk by chunk to ``<path>.partial`` and renamed when complete.

    ``<path>.partial.json`` records after every chunk how many chunks are in and the byte
    length of each file, so a rerun of an interrupted sweep truncates to the last complete
    chunk and goes on from there.  ``<path>.partial.fallback`` keeps, one line per chunk, the
    rows that left the batched path (``df.attrs["fallback_rows"]`` of a resumed run).
    """

    def __init__(self, path: Path, modes_path: Path | None, fingerprint: str):
        self.path = Path(path)
        self.modes_path = Path(modes_path) if modes_path is not None else None
        self.partial = self.path.with_name(self.path.name + ".partial")
        self.mpartial = (self.modes_path.with_name(self.modes_path.name + ".partial")
                         if self.modes_path else None)
        self.meta = self.path.with_name(self.path.name + ".partial.json")
        self.fpartial = self.path.with_name(self.path.name + ".partial.fallback")
        self.fingerprint = fingerprint
        self.chunks_done = 0
        self.tracker_state = None
        self.fallback_rows: list[int] = []

    def open(self) -> int:
        """Resume if a matching partial run exists; returns the number of chunks done."""
        try:
            meta = json.loads(self.meta.read_text())
        except (OSError, ValueError):
            meta = None
        if (meta and meta.get("fingerprint") == self.fingerprint and self.partial.exists()
                and (self.mpartial is None or self.mpartial.exists())
                and self.fpartial.exists() and "fallback_bytes" in meta):
            with open(self.partial, "r+b") as fh:
                fh.truncate(meta["bytes"])
            with open(self.fpartial, "r+b") as fh:
                fh.truncate(meta["fallback_bytes"])
            self.fallback_rows = [int(x) for x in self.fpartial.read_text().split()]
            if self.mpartial is not None:
                with open(self.mpartial, "r+b") as fh:
                    fh.truncate(meta["modes_bytes"])
                st = self.meta.with_suffix(".npz")
                if st.exists():
                    self.tracker_state = _load_state(st)
            self.chunks_done = int(meta["chunks"])
            return self.chunks_done
        self.path.parent.mkdir(parents=True, exist_ok=True)
        for f in (self.partial, self.mpartial, self.fpartial):
            if f is not None:
                f.parent.mkdir(parents=True, exist_ok=True)
                f.write_bytes(b"")
        self.chunks_done = 0
        self._write_meta()
        return 0

    def append(self, frame, mframe, header: bool, tracker_state=None,
               fallback: tuple[int, ...] = ()) -> None:
        self.fallback_rows.extend(fallback)
        texts = [(f, df.to_csv(index=False, header=header, lineterminator="\n"))
                 for f, df in ((self.partial, frame), (self.mpartial, mframe)) if f is not None]
        texts.append((self.fpartial, " ".join(str(i) for i in fallback) + "\n"))
        for f, text in texts:
            with open(f, "a", encoding="utf-8", newline="") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
        self.chunks_done += 1
        if tracker_state is not None:
            _save_state(self.meta.with_suffix(".npz"), tracker_state)
        self._write_meta()

    def _write_meta(self) -> None:
        meta = {"fingerprint": self.fingerprint, "chunks": self.chunks_done,
                "bytes": self.partial.stat().st_size if self.partial.exists() else 0,
                "modes_bytes": (self.mpartial.stat().st_size
                                if self.mpartial is not None and self.mpartial.exists() else 0),
                "fallback_bytes": self.fpartial.stat().st_size if self.fpartial.exists() else 0}
        tmp = self.meta.with_name(self.meta.name + ".tmp")
        tmp.write_text(json.dumps(meta))
        os.replace(tmp, self.meta)

    def finish(self) -> None:
        os.replace(self.partial, self.path)
        if self.mpartial is not None:
            os.replace(self.mpartial, self.modes_path)
        for f in (self.meta, self.meta.with_suffix(".npz"), self.fpartial):
            if f.exists():
                f.unlink()


def _save_state(path: Path, st: dict) -> None:
    arrays = {"next_id": np.array(st["next_id"])}
    for key in ("prev", "line_first"):
        if st[key] is not None:
            arrays[f"{key}_Y"], arrays[f"{key}_ids"] = st[key]
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, **arrays)
    os.replace(tmp, path)


def _load_state(path: Path) -> dict:
    with np.load(path) as z:
        st = {"next_id": int(z["next_id"])}
        for key in ("prev", "line_first"):
            st[key] = (z[f"{key}_Y"], z[f"{key}_ids"]) if f"{key}_Y" in z else None
    return st


def _read_csv(path, axis_columns):
    import pandas as pd

    df = pd.read_csv(path, keep_default_na=False, na_values={
        c: [""] for c in (*axis_columns, "max_real_rad_s", "max_real_per_wc",
                          "min_damping_ratio", "min_tension_N", "k1", "k3",
                          "stiffness_negative", "stiffness_zero", "damping_pervasive")})
    df["damping_pervasive"] = df["damping_pervasive"].map(
        lambda v: None if (v is None or (isinstance(v, float) and math.isnan(v)))
        else (v if isinstance(v, bool) else str(v) == "True"))
    df["stiffness_negative"] = df["stiffness_negative"].fillna(-1)
    df["stiffness_zero"] = df["stiffness_zero"].fillna(-1)
    return _typed(df, axis_columns)


# ------------------------------------------------------------------------------------------
# executors
# ------------------------------------------------------------------------------------------
def _ordered(plan, chunks: list[tuple[int, int]], modes: bool, workers: int, client):
    """Results of the chunks, in order, with a bounded number in flight."""
    if client is not None:
        remote = client.scatter(plan, broadcast=True)
        window = max(2 * len(client.scheduler_info().get("workers", {})), 2)
        pending: deque = deque()
        it = iter(chunks)
        for c in it:
            pending.append(client.submit(evaluate_chunk, remote, c[0], c[1], modes, pure=False))
            if len(pending) >= window:
                break
        while pending:
            yield pending.popleft().result()
            nxt = next(it, None)
            if nxt is not None:
                pending.append(client.submit(evaluate_chunk, remote, nxt[0], nxt[1], modes,
                                             pure=False))
        return
    if workers <= 1 or len(chunks) <= 1:
        for a, b in chunks:
            yield evaluate_chunk(plan, a, b, modes)
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    # fork where the platform has it: a script without a __main__ guard keeps working
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        pending = deque()
        it = iter(chunks)
        for c in it:
            pending.append(pool.submit(evaluate_chunk, plan, c[0], c[1], modes))
            if len(pending) >= 2 * workers:
                break
        while pending:
            yield pending.popleft().result()
            nxt = next(it, None)
            if nxt is not None:
                pending.append(pool.submit(evaluate_chunk, plan, nxt[0], nxt[1], modes))


def _progress_enabled(progress) -> bool:
    if progress is not None:
        return bool(progress)
    if os.environ.get("CI"):
        return False
    return sys.stderr.isatty()


# ------------------------------------------------------------------------------------------
# the public entry point
# ------------------------------------------------------------------------------------------
def sweep(system, axes, mode: str = "grid", *, workers: int | None = None, client=None,
          scheduler: str | None = None, path=None, modes_path=None,
          chunk_size: int = DEFAULT_CHUNK_SIZE, progress: bool | None = None):
    """Sweep parameters of a system: one row per point (:data:`COLUMNS`).

    Parameters
    ----------
    system : TetheredSystem, dict or path
        The base system; a dict of ``plate_antenna`` parameters (needed for ``preset.*``
        axes); or a system TOML file.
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
    import pandas as pd

    plan = sweep_plan(system, axes, mode)
    if not (isinstance(chunk_size, int) and chunk_size > 0):
        raise ParameterError("chunk_size", chunk_size, "a positive integer")
    if modes_path is not None and path is None:
        raise ParameterError("modes_path", str(modes_path), "also a path for the point table")
    if workers is None:
        workers = os.cpu_count() or 1
    if not (isinstance(workers, int) and workers >= 1):
        raise ParameterError("workers", workers, "a positive integer")
    own_client = None
    if scheduler is not None and client is None:
        try:
            from dask.distributed import Client
        except ImportError:  # pragma: no cover
            raise ConfigError("scheduler: dask.distributed is not installed "
                              "(pip install 'gyricstab[dask]')") from None
        own_client = client = Client(scheduler)
    want_modes = modes_path is not None
    bounds = [(a, min(a + chunk_size, plan.n_points))
              for a in range(0, plan.n_points, chunk_size)]
    stream = None
    done = 0
    tracker = _Tracker(plan.shape, plan.mode)
    if path is not None:
        stream = _Stream(Path(path), modes_path, plan.fingerprint(chunk_size, want_modes))
        done = stream.open()
        if done:
            if stream.tracker_state is not None:
                tracker.restore(stream.tracker_state)
            if True:  # always say so (one line on stderr)
                have = min(done * chunk_size, plan.n_points)
                print(f"gyricstab sweep: resuming {stream.partial}: {have} of {plan.n_points} "
                      "points already done", file=sys.stderr)
    frames = []
    fallback_rows: list[int] = []
    from tqdm import tqdm

    bar = tqdm(total=plan.n_points, initial=min(done * chunk_size, plan.n_points),
               unit="pt", disable=not _progress_enabled(progress), file=sys.stderr,
               desc="sweep")
    try:
        for k, res in enumerate(_ordered(plan, bounds[done:], want_modes, workers, client)):
            a, b = bounds[done + k]
            frame = _frame(plan, a, b, res["columns"])
            mframe = _mode_frame(plan, a, b, res["modes"], tracker) if want_modes else None
            fallback = [a + i for i in res["fallback"]]
            fallback_rows.extend(fallback)
            if stream is not None:
                stream.append(frame, mframe, header=(done + k == 0),
                              tracker_state=tracker.state() if want_modes else None,
                              fallback=fallback)
            if stream is None or not done:
                frames.append(frame)
            bar.update(b - a)
    finally:
        bar.close()
        if own_client is not None:
            own_client.close()
    if stream is not None:
        stream.finish()
        fallback_rows = stream.fallback_rows
    if stream is not None and done:
        df = _read_csv(stream.path, plan.columns)
    elif not frames:
        df = _typed(pd.DataFrame({c: [] for c in (*plan.columns, *COLUMNS)}), plan.columns)
    else:
        df = pd.concat(frames, ignore_index=True)
    df.attrs["fallback_rows"] = tuple(sorted(fallback_rows))
    return df


# ------------------------------------------------------------------------------------------
# command line
# ------------------------------------------------------------------------------------------
def add_cli(sub) -> None:
    """Register ``gyricstab sweep`` and ``gyricstab plot``."""
    p = sub.add_parser(
        "sweep", help="run a sweep file into a CSV (and a chart, and a modes table)",
        description="Evaluate every point of SPEC.toml (docs/sweeps.md): one CSV row per point "
        "with the verdict, the theorem, the largest real part, the inertia of K + C + g, the "
        "tensions and k1, k3. An interrupted run resumes when run again. Several specs run "
        "one after the other (`gyricstab sweep sweeps/*.toml` redraws every chart of the "
        "documentation); -o, --chart and --modes then do not apply.")
    p.add_argument("spec", metavar="SPEC.toml", nargs="+")
    p.add_argument("-o", "--output", help="CSV to write (default: the spec's [output].csv)")
    p.add_argument("--chart", help="PNG to draw (default: the spec's [output].chart)")
    p.add_argument("--modes", help="modes CSV (default: the spec's [output].modes)")
    p.add_argument("--workers", type=int, default=None,
                   help="local processes (default: every core)")
    p.add_argument("--scheduler", help="address of a Dask scheduler to run on")
    p.add_argument("--chunk-size", type=int, default=None, help="points per chunk")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    p.set_defaults(func=_run_sweep)

    q = sub.add_parser("plot", help="draw a chart from a sweep CSV",
                       description="Redraw a chart from the CSV of `gyricstab sweep`.")
    q.add_argument("csv", metavar="out.csv")
    q.add_argument("--x", required=True, help="axis column for the horizontal axis")
    q.add_argument("--y", help="axis column for the vertical axis (stability map)")
    q.add_argument("--kind", choices=("map", "loci", "k1k3", "eigenvalues"), default=None,
                   help="chart (default: map with --y, else loci from --modes)")
    q.add_argument("--modes", help="modes CSV (loci and eigenvalue charts)")
    q.add_argument("-o", "--output", required=True, help="PNG to write")
    q.add_argument("--logx", action="store_true")
    q.add_argument("--logy", action="store_true")
    q.set_defaults(func=_run_plot)


def _run_sweep(args) -> int:
    specs = list(args.spec)
    if len(specs) > 1:
        for flag in ("output", "chart", "modes"):
            if getattr(args, flag):
                raise ConfigError(f"--{flag} names one file: give one SPEC.toml with it "
                                  f"(got {len(specs)})")
    for path in specs:
        _run_one_sweep(args, path)
    return 0


def _run_one_sweep(args, spec_path) -> None:
    from ..model.spec import load_sweep

    spec = load_sweep(spec_path)
    out = Path(args.output) if args.output else spec.output.get("csv")
    if out is None:
        raise ConfigError(f"{spec_path}: no output CSV: give -o out.csv or [output].csv")
    chart = Path(args.chart) if args.chart else spec.output.get("chart")
    modes = Path(args.modes) if args.modes else spec.output.get("modes")
    kind = spec.output.get("chart_kind", "map")
    more = [] if args.chart else list(spec.output.get("more_charts", []))
    kinds = ([kind] if chart is not None else []) + [k for k, _ in more]
    if modes is None and any(k in ("loci", "eigenvalues") for k in kinds):
        modes = out.with_name(out.stem + "-modes.csv")
    df = sweep(spec.system, spec.axes, spec.mode, workers=args.workers,
               scheduler=args.scheduler, path=out, modes_path=modes,
               chunk_size=args.chunk_size or spec.chunk_size or DEFAULT_CHUNK_SIZE,
               progress=False if args.quiet else None)
    if chart is not None:
        from . import plotting

        for k, target in [(kind, chart), *more]:
            plotting.save_chart(df, spec.axes, k, target, modes=modes,
                                x=spec.output.get("x"), y=spec.output.get("y"),
                                title=spec.description or spec.name)
    if not args.quiet:
        counts = df["verdict"].value_counts()
        summary = ", ".join(f"{v} {int(counts[v])}" for v in
                            ("asymptotically_stable", "stable", "drift", "unstable", "error")
                            if v in counts)
        print(f"{spec.name}: {len(df)} points ({summary})")
        charts = ([chart] if chart else []) + [t for _, t in more]
        print(f"wrote {out}" + (f", {modes}" if modes else "")
              + "".join(f", {c}" for c in charts))


def _run_plot(args) -> int:
    import pandas as pd

    from . import plotting

    path = Path(args.csv)
    if not path.exists():
        raise ConfigError(f"{path}: no such file")
    df = pd.read_csv(path)
    for c in (args.x, args.y):
        if c is not None and c not in df.columns:
            raise ConfigError(f"{path}: no column {c!r}; axis columns: "
                              f"{[c for c in df.columns if c not in COLUMNS]}")
    kind = args.kind or ("map" if args.y else "loci")
    axes = [Axis(args.x.removeprefix("scale:"), sorted(set(df[args.x])),
                 scale=args.x.startswith("scale:"), log=args.logx)]
    if args.y:
        axes.append(Axis(args.y.removeprefix("scale:"), sorted(set(df[args.y])),
                         scale=args.y.startswith("scale:"), log=args.logy))
    if kind in ("loci", "eigenvalues") and not args.modes:
        beside = path.with_name(path.stem + "-modes.csv")  # where `gyricstab sweep` puts it
        if not beside.exists():
            raise ConfigError(f"--kind {kind}: draws the modes table: give --modes MODES.csv "
                              f"(gyricstab sweep writes one with --modes, or beside the CSV "
                              f"for 1-D sweeps), or --y COLUMN for a map")
        args.modes = str(beside)
    plotting.save_chart(df, axes, kind, Path(args.output), modes=args.modes, x=args.x,
                        y=args.y)
    print(f"wrote {args.output}")
    return 0
