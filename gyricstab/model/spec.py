"""Sweep specifications: a sweep file read into frozen objects (schema: docs/sweeps.md).

One job: what a sweep is asked to do.  A sweep file names a system (a system file, or a
``[preset]`` table), its axes (:class:`Axis`: a parameter path and its values), how they
combine (``grid`` or ``zip``) and its outputs; :func:`load_sweep` checks all of it and returns
a :class:`SweepSpec`.  Doing the sweep is :mod:`gyricstab.analysis.sweep`.

Chart kinds are named here (:data:`CHART_KINDS`) so that a bad ``chart_kind`` is an error
when the file is read, before any work; the charts themselves are drawn in the analysis layer
(:mod:`gyricstab.analysis.plotting`), whose kinds are tested to be these.

Examples
--------
>>> a = Axis("orbit.rate", [0.5, 1.0, 2.0])
>>> a.column, len(a), a == Axis("orbit.rate", (0.5, 1, 2))
('orbit.rate', 3, True)
>>> a.values = (1.0,)
Traceback (most recent call last):
...
dataclasses.FrozenInstanceError: cannot assign to field 'values'
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ..errors import ConfigError, ParameterError
from .io import load_system_or_preset
from .presets import preset_table
from .system import TetheredSystem
from .toml import check_keys, read_toml

__all__ = ["CHART_KINDS", "Axis", "SweepSpec", "axis_from_dict", "load_sweep"]

#: The chart kinds a sweep file may ask for (``chart_kind``, ``more_charts``).
CHART_KINDS = ("map", "loci", "k1k3", "eigenvalues")

_SWEEP_KEYS = {"name", "description", "system", "preset", "mode", "axes", "output", "chunk_size"}
_AXIS_KEYS = {"path", "values", "linspace", "logspace", "scale"}
_OUTPUT_KEYS = {"csv", "chart", "modes", "chart_kind", "x", "y", "more_charts"}


@dataclass(frozen=True, slots=True, repr=False)
class Axis:
    """One sweep axis: a parameter path and its values.

    Parameters
    ----------
    path : str
        A parameter path (``orbit.rate``, ``tethers[3].length``, ``preset.aspect_ratio``, ...).
    values : sequence of float
        The values, in order (at least one, finite); kept as a tuple of floats.
    scale : bool
        The values multiply the base value of the parameter instead of replacing it.
    log : bool
        The values are geometrically spaced (charts draw the axis logarithmically).

    Axes are frozen and compare (and hash) by their four attributes.

    Examples
    --------
    >>> a = Axis("tethers.stiffness", [0.5, 1.0, 2.0], scale=True)
    >>> a.column, len(a)
    ('scale:tethers.stiffness', 3)
    >>> a
    Axis('tethers.stiffness', [0.5, 1.0, 2.0], scale=True, log=False)
    >>> Axis("orbit.rate", [])
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: axes[orbit.rate].values = []: expected at least one value
    """

    path: str
    values: tuple[float, ...]
    scale: bool = False
    log: bool = False

    def __post_init__(self) -> None:
        path, values = self.path, self.values
        if not isinstance(path, str) or not path:
            raise ParameterError("axes.path", path, "a parameter path such as 'orbit.rate'")
        try:
            vals = [float(v) for v in values]
        except (TypeError, ValueError):
            raise ParameterError(f"axes[{path}].values", values, "a list of numbers") from None
        if not vals:
            raise ParameterError(f"axes[{path}].values", list(values), "at least one value")
        for v in vals:
            if not math.isfinite(v):
                raise ParameterError(f"axes[{path}].values", v, "finite numbers")
        object.__setattr__(self, "values", tuple(vals))
        object.__setattr__(self, "scale", bool(self.scale))
        object.__setattr__(self, "log", bool(self.log))

    @property
    def column(self) -> str:
        """The CSV column: the path, or ``scale:<path>`` in scale mode."""
        return f"scale:{self.path}" if self.scale else self.path

    def __len__(self) -> int:
        return len(self.values)

    def __repr__(self) -> str:
        return f"Axis({self.path!r}, {list(self.values)!r}, scale={self.scale}, log={self.log})"


def axis_from_dict(t: Any, where: str) -> Axis:
    """An :class:`Axis` from its TOML table.

    The table has ``path`` and one of ``values`` (a list), ``linspace`` or ``logspace``
    (``[first, last, count]``; ``logspace`` with the values themselves, not their exponents),
    and optionally ``scale`` (true or false).  ``where`` names the table in messages.

    Raises
    ------
    ConfigError
        An unknown or missing key, none or several of the value forms, a value of the wrong
        kind.
    ParameterError
        A count that is not a positive integer, bounds that are not finite (or not positive,
        for ``logspace``), values that are not finite numbers.

    Examples
    --------
    >>> axis_from_dict({"path": "tethers.length", "linspace": [100.0, 300.0, 3]}, "[[axes]]")
    Axis('tethers.length', [100.0, 200.0, 300.0], scale=False, log=False)
    >>> axis_from_dict({"path": "orbit.rate", "logspace": [0.1, 10.0, 3]}, "[[axes]]").log
    True
    """
    check_keys(t, _AXIS_KEYS, where, required={"path"})
    path = t["path"]
    kinds = [k for k in ("values", "linspace", "logspace") if k in t]
    if len(kinds) != 1:
        raise ConfigError(f"{where} (path {path!r}): give exactly one of 'values', 'linspace', "
                          f"'logspace' (found {kinds or 'none'})")
    kind = kinds[0]
    raw = t[kind]
    scale = t.get("scale", False)
    if not isinstance(scale, bool):
        raise ConfigError(f"{where}.scale = {scale!r}: expected true or false")
    if kind == "values":
        if not isinstance(raw, list):
            raise ConfigError(f"{where}.values = {raw!r}: expected a list of numbers")
        return Axis(path, raw, scale=scale)
    if not (isinstance(raw, list) and len(raw) == 3):
        raise ConfigError(f"{where}.{kind} = {raw!r}: expected [first, last, count]")
    first, last, num = raw
    if not isinstance(num, int) or isinstance(num, bool) or num < 1:
        raise ParameterError(f"{where}.{kind}[2]", num, "a positive integer count")
    for v in (first, last):
        if not isinstance(v, int | float) or isinstance(v, bool) or not math.isfinite(v):
            raise ParameterError(f"{where}.{kind}", raw, "finite numbers [first, last, count]")
    if kind == "linspace":
        return Axis(path, np.linspace(first, last, num).tolist(), scale=scale)
    if not (first > 0 and last > 0):
        raise ParameterError(f"{where}.logspace", raw, "positive first and last values")
    return Axis(path, np.geomspace(first, last, num).tolist(), scale=scale, log=num > 1)


@dataclass(frozen=True, repr=False)
class SweepSpec:
    """A parsed sweep file: the system (or preset parameters), the axes, the outputs.

    Frozen: the attributes cannot be reassigned, and the mappings (``system`` when it is
    preset parameters, ``output``) are read-only.  Two specs compare equal when their
    attributes do.

    Attributes
    ----------
    name, description : str
    system : TetheredSystem or mapping
        The base system, or the preset's parameters (a mapping with ``family``) when the axes
        reach preset parameters.
    axes : tuple of Axis
    mode : {"grid", "zip"}
    output : mapping
        ``csv``, ``chart``, ``modes`` (paths resolved against the sweep file's folder),
        ``chart_kind``, ``x``, ``y``, ``more_charts`` (a tuple of (kind, path)).
    chunk_size : int or None
    source : Path

    Examples
    --------
    >>> spec = SweepSpec("s", "", {"family": "plate_antenna"}, [Axis("orbit.rate", [1.0])],
    ...                  "grid", {"chart_kind": "loci"}, None, Path("s.toml"))
    >>> spec
    SweepSpec('s', axes=['orbit.rate'], mode='grid')
    >>> spec.output["chart_kind"], spec.axes
    ('loci', (Axis('orbit.rate', [1.0], scale=False, log=False),))
    """

    name: str
    description: str
    system: TetheredSystem | Mapping[str, Any]
    axes: tuple[Axis, ...]
    mode: str
    output: Mapping[str, Any]
    chunk_size: int | None
    source: Path

    def __post_init__(self) -> None:
        object.__setattr__(self, "axes", tuple(self.axes))
        if isinstance(self.system, Mapping):
            object.__setattr__(self, "system", MappingProxyType(dict(self.system)))
        output = dict(self.output)
        if "more_charts" in output:
            output["more_charts"] = tuple(tuple(c) for c in output["more_charts"])
        object.__setattr__(self, "output", MappingProxyType(output))

    def __hash__(self) -> int:
        return hash((self.name, self.axes, self.mode, self.source))

    def __reduce__(self):
        # read-only mappings do not pickle: rebuild from plain ones
        system = dict(self.system) if isinstance(self.system, Mapping) else self.system
        return (SweepSpec, (self.name, self.description, system, self.axes, self.mode,
                            dict(self.output), self.chunk_size, self.source))

    def __repr__(self) -> str:
        return f"SweepSpec({self.name!r}, axes={[a.column for a in self.axes]}, mode={self.mode!r})"


def load_sweep(path: str | Path) -> SweepSpec:
    """Read a sweep file (schema: docs/sweeps.md).

    Raises
    ------
    ConfigError
        Unreadable file, unknown or missing key, an axis without values.
    ParameterError
        A value outside its domain (the message names the field).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "s.toml").write_text('''
    ... [preset]
    ... family = "plate_antenna"
    ... [[axes]]
    ... path = "orbit.rate"
    ... logspace = [0.1, 10.0, 3]
    ... ''')
    >>> spec = load_sweep(d / "s.toml")
    >>> spec.mode, [round(v, 6) for v in spec.axes[0].values], spec.axes[0].log
    ('grid', [0.1, 1.0, 10.0], True)
    """
    path = Path(path)
    data = read_toml(path)
    src = str(path)
    check_keys(data, _SWEEP_KEYS, src, required={"axes"})
    if ("system" in data) == ("preset" in data):
        raise ConfigError(f"{src}: give exactly one of 'system' (a system file) or [preset]")
    if "system" in data:
        ref = data["system"]
        if not isinstance(ref, str):
            raise ConfigError(f"{src}: system = {ref!r}: expected the path of a system file")
        sys_path = (path.parent / ref) if not Path(ref).is_absolute() else Path(ref)
        system: Any = load_system_or_preset(sys_path)
    else:
        system = preset_table(data["preset"], f"{src} [preset]")
    mode = data.get("mode", "grid")
    if mode not in ("grid", "zip"):
        raise ConfigError(f"{src}: mode = {mode!r}: expected 'grid' or 'zip'")
    axes_t = data["axes"]
    if not isinstance(axes_t, list) or not axes_t:
        raise ConfigError(f"{src}: axes: expected at least one [[axes]] table")
    axes = [axis_from_dict(t, f"{src} [[axes]] #{i}") for i, t in enumerate(axes_t)]
    output = _output(data.get("output", {}), path, src, n_axes=len(axes))
    chunk = data.get("chunk_size")
    if chunk is not None and (not isinstance(chunk, int) or isinstance(chunk, bool) or chunk < 1):
        raise ParameterError(f"{src}: chunk_size", chunk, "a positive integer")
    return SweepSpec(
        name=str(data.get("name", path.stem)), description=str(data.get("description", "")),
        system=system, axes=axes, mode=mode, output=output, chunk_size=chunk, source=path,
    )


def _output(out_t: Any, path: Path, src: str, n_axes: int) -> dict[str, Any]:
    """The ``[output]`` table, checked, with its file paths resolved against the spec's folder.

    (Where issue 14's checks of output paths belong: inside the spec's folder, not an input.)
    """
    check_keys(out_t, _OUTPUT_KEYS, f"{src} [output]")
    output: dict[str, Any] = {}
    for key in ("csv", "chart", "modes"):
        if key in out_t:
            if not isinstance(out_t[key], str):
                raise ConfigError(f"{src} [output].{key} = {out_t[key]!r}: expected a file path")
            output[key] = Path(os.path.normpath(path.parent / out_t[key]))
    kind = out_t.get("chart_kind", "map" if n_axes >= 2 else "loci")
    _check_chart_kind(kind, f"{src} [output].chart_kind")
    output["chart_kind"] = kind
    for key in ("x", "y"):
        if key in out_t:
            output[key] = str(out_t[key])
    more = out_t.get("more_charts", [])
    if not isinstance(more, list):
        raise ConfigError(f"{src} [output].more_charts: expected an array of "
                          "{ kind = ..., path = ... } tables")
    charts: list[tuple[str, Path]] = []
    for i, c in enumerate(more):
        where = f"{src} [output].more_charts[{i}]"
        check_keys(c, {"kind", "path"}, where, required={"kind", "path"})
        _check_chart_kind(c["kind"], f"{where}.kind")
        charts.append((c["kind"], Path(os.path.normpath(path.parent / str(c["path"])))))
    output["more_charts"] = charts
    return output


def _check_chart_kind(kind: Any, where: str) -> None:
    if not isinstance(kind, str) or kind not in CHART_KINDS:
        raise ConfigError(f"{where} = {kind!r}: expected one of {list(CHART_KINDS)}")
