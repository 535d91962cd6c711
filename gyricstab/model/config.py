"""Sweep specifications (schema: docs/sweeps.md)."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

from ..errors import ConfigError, ParameterError
from .io import load_system_or_preset
from .presets import preset_table
from .toml import check_keys as _check_keys
from .toml import read_toml

__all__ = []


# -- sweep specifications ---------------------------------------------------------------------
# A sweep file names a system (a system file, or a [preset] table), its axes and its outputs;
# the schema is documented in docs/sweeps.md.

_SWEEP_KEYS = {"name", "description", "system", "preset", "mode", "axes", "output", "chunk_size"}
_AXIS_KEYS = {"path", "values", "linspace", "logspace", "scale"}
_OUTPUT_KEYS = {"csv", "chart", "modes", "chart_kind", "x", "y", "more_charts"}
CHART_KINDS = ("map", "loci", "k1k3", "eigenvalues")


class Axis:
    """One sweep axis: a parameter path and its values.

    Parameters
    ----------
    path : str
        A parameter path (``orbit.rate``, ``tethers[3].length``, ``preset.aspect_ratio``, ...).
    values : sequence of float
        The values, in order (at least one, finite).
    scale : bool
        The values multiply the base value of the parameter instead of replacing it.
    log : bool
        The values are geometrically spaced (charts draw the axis logarithmically).

    Examples
    --------
    >>> a = Axis("tethers.stiffness", [0.5, 1.0, 2.0], scale=True)
    >>> a.column, len(a)
    ('scale:tethers.stiffness', 3)
    >>> Axis("orbit.rate", [])
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: axes[orbit.rate].values = []: expected at least one value
    """

    __slots__ = ("log", "path", "scale", "values")

    def __init__(self, path: str, values, scale: bool = False, log: bool = False):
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
        self.path = path
        self.values = tuple(vals)
        self.scale = bool(scale)
        self.log = bool(log)

    @property
    def column(self) -> str:
        """The CSV column: the path, or ``scale:<path>`` in scale mode."""
        return f"scale:{self.path}" if self.scale else self.path

    def __len__(self) -> int:
        return len(self.values)

    def __eq__(self, other) -> bool:
        return isinstance(other, Axis) and (self.path, self.values, self.scale, self.log) == (
            other.path, other.values, other.scale, other.log)

    def __hash__(self) -> int:
        return hash((self.path, self.values, self.scale, self.log))

    def __repr__(self) -> str:
        return f"Axis({self.path!r}, {list(self.values)!r}, scale={self.scale}, log={self.log})"


def axis_from_dict(t: Any, where: str) -> Axis:
    """An :class:`Axis` from its TOML table (``path`` and one of ``values``, ``linspace``,
    ``logspace``; ``linspace``/``logspace`` are ``[first, last, count]``, ``logspace`` with the
    values themselves, not their exponents)."""
    import numpy as np

    _check_keys(t, _AXIS_KEYS, where, required={"path"})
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


class SweepSpec:
    """A parsed sweep file: the system (or preset parameters), the axes, the outputs.

    Attributes
    ----------
    name, description : str
    system : TetheredSystem or dict
        The base system, or the preset's parameters (a dict with ``family``) when the axes
        reach preset parameters.
    axes : tuple of Axis
    mode : {"grid", "zip"}
    output : dict
        ``csv``, ``chart``, ``modes`` (paths resolved against the sweep file's folder),
        ``chart_kind``, ``x``, ``y``, ``more_charts`` (list of (kind, path)).
    chunk_size : int or None
    source : Path
    """

    def __init__(self, name, description, system, axes, mode, output, chunk_size, source):
        self.name = name
        self.description = description
        self.system = system
        self.axes = tuple(axes)
        self.mode = mode
        self.output = output
        self.chunk_size = chunk_size
        self.source = source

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
    _check_keys(data, _SWEEP_KEYS, src, required={"axes"})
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
    out_t = data.get("output", {})
    _check_keys(out_t, _OUTPUT_KEYS, f"{src} [output]")
    output: dict[str, Any] = {}
    for key in ("csv", "chart", "modes"):
        if key in out_t:
            if not isinstance(out_t[key], str):
                raise ConfigError(f"{src} [output].{key} = {out_t[key]!r}: expected a file path")
            output[key] = Path(os.path.normpath(path.parent / out_t[key]))
    kind = out_t.get("chart_kind", "map" if len(axes) >= 2 else "loci")
    if kind not in CHART_KINDS:
        raise ConfigError(f"{src} [output].chart_kind = {kind!r}: expected one of "
                          f"{list(CHART_KINDS)}")
    output["chart_kind"] = kind
    for key in ("x", "y"):
        if key in out_t:
            output[key] = str(out_t[key])
    more = out_t.get("more_charts", [])
    if not isinstance(more, list):
        raise ConfigError(f"{src} [output].more_charts: expected an array of "
                          "{ kind = ..., path = ... } tables")
    output["more_charts"] = []
    for i, c in enumerate(more):
        where = f"{src} [output].more_charts[{i}]"
        _check_keys(c, {"kind", "path"}, where, required={"kind", "path"})
        if c["kind"] not in CHART_KINDS:
            raise ConfigError(f"{where}.kind = {c['kind']!r}: expected one of "
                              f"{list(CHART_KINDS)}")
        output["more_charts"].append(
            (c["kind"], Path(os.path.normpath(path.parent / str(c["path"])))))
    chunk = data.get("chunk_size")
    if chunk is not None and (not isinstance(chunk, int) or isinstance(chunk, bool) or chunk < 1):
        raise ParameterError(f"{src}: chunk_size", chunk, "a positive integer")
    return SweepSpec(
        name=str(data.get("name", path.stem)), description=str(data.get("description", "")),
        system=system, axes=axes, mode=mode, output=output, chunk_size=chunk, source=path,
    )


__all__ += ["CHART_KINDS", "Axis", "SweepSpec", "axis_from_dict", "load_sweep"]
