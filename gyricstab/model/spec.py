"""Sweep specifications: a sweep file read into frozen objects (schema: docs/sweeps.md).

One job: what a sweep is asked to do.  A sweep file names a system (a system file, or a
``[preset]`` table), its axes (:class:`Axis`: a parameter path and its values), how they
combine (``grid`` or ``zip``) and its outputs; :func:`load_sweep` checks all of it and returns
a :class:`SweepSpec`.  Doing the sweep is :mod:`gyricstab.analysis.sweep`.

Chart kinds are named here (:data:`CHART_KINDS`) so that a bad ``chart_kind`` is an error
when the file is read, before any work; the charts themselves are drawn in the analysis layer
(:mod:`gyricstab.analysis.plotting`), whose kinds are tested to be these.

A sweep file is untrusted input, and so are the files it names to write.  Its ``[output]``
paths stay inside the spec's own folder (:attr:`SweepSpec.folder`; sub-folders such as
``results/`` may be created there), are never one of its inputs (:attr:`SweepSpec.inputs`: the
spec itself, its system file), never an existing directory, and are all different; all of it
is checked when the file is read, before any work.  A path the user types on the command line
may go anywhere: :func:`check_outputs` without a folder checks the rest of the rules for it.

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
import numbers
import os
import stat
import unicodedata
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath, PureWindowsPath
from types import MappingProxyType
from typing import Any

import numpy as np

from ..errors import ConfigError, GyricstabError, ParameterError, shown, shown_path
from .files import check_path
from .io import load_system_or_preset
from .paths import get_value, parse_path
from .presets import build_preset, check_exclusive, preset_parameters, preset_table
from .status import STATUSES
from .system import TetheredSystem
from .toml import check_keys, read_toml
from .values import describe, integer_in, is_vector, name_string, relative_tolerance

__all__ = [
    "CHART_KINDS",
    "CHART_SUFFIXES",
    "MAX_AXIS_VALUES",
    "MAX_CHUNK_SIZE",
    "MAX_DESCRIPTION_LENGTH",
    "MAX_SCAN_SAMPLES",
    "STATUSES",
    "Axis",
    "BoundarySpec",
    "SweepSpec",
    "axis_from_dict",
    "boundary_from_dict",
    "check_outputs",
    "load_sweep",
]

#: The chart kinds a sweep file may ask for (``chart_kind``, ``more_charts``).
CHART_KINDS = ("map", "loci", "k1k3", "eigenvalues")
#: The file suffixes a chart may have (the format is chosen by the suffix).
CHART_SUFFIXES = (".png", ".svg", ".pdf", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff",
                  ".webp")
#: The most values one axis may have (an axis holds its values as a tuple of floats).
MAX_AXIS_VALUES = 1_000_000
#: The most values a boundary scan may sample (``samples``: a ``[boundary]`` table's, and
#: :func:`gyricstab.boundary`'s).
MAX_SCAN_SAMPLES = 10_000
#: The largest ``chunk_size`` (points per chunk, the unit of work held in memory at once).
MAX_CHUNK_SIZE = 1 << 20
#: The longest description [characters].
MAX_DESCRIPTION_LENGTH = 1000

_SWEEP_KEYS = {"name", "description", "system", "preset", "mode", "axes", "output", "chunk_size",
               "boundary"}
_AXIS_KEYS = {"path", "values", "linspace", "logspace", "scale"}
_OUTPUT_KEYS = {"csv", "chart", "modes", "chart_kind", "x", "y", "more_charts", "boundary"}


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
        where = f"axes[{path}].values"
        if not is_vector(values):  # a string is not a list of its characters
            raise ParameterError(where, values, f"a list of numbers, not {describe(values)}")
        if len(values) > MAX_AXIS_VALUES:
            raise ParameterError(where, f"{len(values)} values",
                                 f"at most {MAX_AXIS_VALUES} values on one axis")
        vals = []
        for v in values:
            if isinstance(v, np.ndarray) and v.ndim == 0:
                v = v[()]
            if isinstance(v, bool | np.bool_) or not isinstance(v, numbers.Real):
                # true is not 1.0, "300" is not 300.0: nothing is converted silently
                raise ParameterError(where, v, f"numbers, not {describe(v)}")
            try:
                x = float(v)
            except OverflowError:
                x = math.inf
            if not math.isfinite(x):
                raise ParameterError(where, v, "finite numbers")
            vals.append(x)
        if not vals:
            raise ParameterError(where, list(values), "at least one value")
        object.__setattr__(self, "values", tuple(vals))
        for key in ("scale", "log"):
            flag = getattr(self, key)
            if not isinstance(flag, bool | np.bool_ | int) or flag not in (0, 1):
                raise ParameterError(f"axes[{path}].{key}", flag, "true or false")
            object.__setattr__(self, key, bool(flag))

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
    if not isinstance(path, str) or not path:
        raise ConfigError(f"{where}.path = {shown(path)}: expected a parameter path such as "
                          "'orbit.rate'")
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
            raise ConfigError(f"{where}.values = {shown(raw)}: expected a list of numbers")
        return Axis(path, raw, scale=scale)
    if not (isinstance(raw, list) and len(raw) == 3):
        raise ConfigError(f"{where}.{kind} = {shown(raw)}: expected [first, last, count]")
    first, last, num = raw
    if not isinstance(num, int) or isinstance(num, bool) or num < 1:
        raise ParameterError(f"{where}.{kind}[2]", num, "a positive integer count")
    if num > MAX_AXIS_VALUES:
        raise ParameterError(f"{where}.{kind}[2]", num,
                             f"a count of at most {MAX_AXIS_VALUES} values on one axis")
    for v in (first, last):
        if not isinstance(v, int | float) or isinstance(v, bool) or not _finite(v):
            raise ParameterError(f"{where}.{kind}", raw, "finite numbers [first, last, count]")
    if num == 1 and first != last:  # the last value would be dropped silently
        raise ParameterError(f"{where}.{kind}[2]", num, f"a count of at least 2 from {first!r} "
                             f"to {last!r} (a count of 1 gives the first value alone)")
    first, last = float(first), float(last)  # an int beyond int64 is an object to numpy
    with np.errstate(all="ignore"):  # an overflowing step gives inf: refused by Axis
        if kind == "linspace":
            return Axis(path, np.linspace(first, last, num).tolist(), scale=scale)
        if not (first > 0 and last > 0):
            raise ParameterError(f"{where}.logspace", raw, "positive first and last values")
        return Axis(path, np.geomspace(first, last, num).tolist(), scale=scale, log=num > 1)


def _finite(v: int | float) -> bool:
    try:
        return math.isfinite(v)
    except OverflowError:  # an integer beyond the float range
        return False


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
        ``csv``, ``chart``, ``modes``, ``boundary`` (paths resolved against the sweep file's
        folder),
        ``chart_kind``, ``x``, ``y``, ``more_charts`` (a tuple of (kind, path)).  The paths
        were checked by :func:`check_outputs` when the file was read.
    chunk_size : int or None
    source : Path
        The sweep file.
    inputs : tuple of Path
        The files the spec reads (the spec itself, its system file): never an output.
    boundary : BoundarySpec or None
        The ``[boundary]`` table: the stability boundary to trace beside the sweep.

    Examples
    --------
    >>> spec = SweepSpec("s", "", {"family": "plate_antenna"}, [Axis("orbit.rate", [1.0])],
    ...                  "grid", {"chart_kind": "loci"}, None, Path("s.toml"))
    >>> spec
    SweepSpec('s', axes=['orbit.rate'], mode='grid')
    >>> spec.output["chart_kind"], spec.axes
    ('loci', (Axis('orbit.rate', [1.0], scale=False, log=False),))
    >>> spec.shape, spec.size, spec.folder
    ((1,), 1, PosixPath('.'))
    """

    name: str
    description: str
    system: TetheredSystem | Mapping[str, Any]
    axes: tuple[Axis, ...]
    mode: str
    output: Mapping[str, Any]
    chunk_size: int | None
    source: Path
    inputs: tuple[Path, ...] = field(default=())
    boundary: BoundarySpec | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "axes", tuple(self.axes))
        if self.boundary is not None and not isinstance(self.boundary, BoundarySpec):
            raise ParameterError("boundary", self.boundary, "a BoundarySpec or None")
        object.__setattr__(self, "source", Path(self.source))
        object.__setattr__(self, "inputs", tuple(Path(p) for p in self.inputs))
        if not self.axes or not all(isinstance(a, Axis) for a in self.axes):
            raise ParameterError("axes", self.axes, "at least one Axis")
        if self.mode not in ("grid", "zip"):
            raise ParameterError("mode", self.mode, "'grid' or 'zip'")
        if self.mode == "zip" and len({len(a) for a in self.axes}) > 1:
            raise ParameterError("mode", self.mode, "axes of equal lengths to zip (got "
                                 + ", ".join(f"{a.path}: {len(a)}" for a in self.axes) + ")")
        if isinstance(self.system, Mapping):
            object.__setattr__(self, "system", MappingProxyType(dict(self.system)))
        output = dict(self.output)
        if "more_charts" in output:
            output["more_charts"] = tuple(tuple(c) for c in output["more_charts"])
        object.__setattr__(self, "output", MappingProxyType(output))

    @property
    def folder(self) -> Path:
        """The spec's own folder: where its outputs are resolved, and stay."""
        return self.source.parent

    @property
    def shape(self) -> tuple[int, ...]:
        """The points' shape: one length per axis for a grid, ``(n,)`` for zipped axes."""
        if self.mode == "zip":
            return (len(self.axes[0]),)
        return tuple(len(a) for a in self.axes)

    @property
    def size(self) -> int:
        """The number of points (a Python int: exact however large the grid), so that a
        sweep can refuse, before any work, a grid that would not fit in memory."""
        return math.prod(self.shape)

    @property
    def charts(self) -> tuple[tuple[str, Path], ...]:
        """Every chart the spec asks for, as (kind, path): ``chart`` first, with
        ``chart_kind``, then ``more_charts``."""
        first = ((self.output["chart_kind"], self.output["chart"]),) \
            if "chart" in self.output else ()
        return first + tuple(self.output.get("more_charts", ()))

    def __hash__(self) -> int:
        return hash((self.name, self.axes, self.mode, self.source))

    def __reduce__(self):
        # read-only mappings do not pickle: rebuild from plain ones
        system = dict(self.system) if isinstance(self.system, Mapping) else self.system
        return (SweepSpec, (self.name, self.description, system, self.axes, self.mode,
                            dict(self.output), self.chunk_size, self.source, self.inputs,
                            self.boundary))

    def __repr__(self) -> str:
        return f"SweepSpec({self.name!r}, axes={[a.column for a in self.axes]}, mode={self.mode!r})"


def load_sweep(path: str | Path) -> SweepSpec:
    """Read a sweep file (schema: docs/sweeps.md).

    Everything that can be checked without evaluating a point is checked here, before any
    work: the keys and their types, the axes (numbers, not booleans or strings), a preset's
    parameters (the base system is built once), zipped axes of equal lengths, the chart's
    axes, and the outputs (:func:`check_outputs`: inside the spec's folder, not an input,
    not a directory, all different).

    Raises
    ------
    ConfigError
        Unreadable file, unknown or missing key, an axis without values, a value of the
        wrong kind, an output that breaks a rule of :func:`check_outputs`.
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
    >>> _ = (d / "bad.toml").write_text('''
    ... system = "../etc/antenna.toml"
    ... [[axes]]
    ... path = "orbit.rate"
    ... values = [1.0]
    ... [output]
    ... csv = "../../elsewhere.csv"
    ... ''')
    >>> load_sweep(d / "bad.toml")
    Traceback (most recent call last):
    ...
    gyricstab.errors.ConfigError: .../bad.toml [output].csv = '../../elsewhere.csv': expected ...
    """
    path = Path(check_path(path))
    data = read_toml(path)
    src = shown_path(path)
    check_keys(data, _SWEEP_KEYS, src, required={"axes"})
    if ("system" in data) == ("preset" in data):
        raise ConfigError(f"{src}: give exactly one of 'system' (a system file) or [preset]")
    name = _text(data, "name", path.stem, src)
    description = _text(data, "description", "", src)
    mode = data.get("mode", "grid")
    if mode not in ("grid", "zip"):
        raise ConfigError(f"{src}: mode = {shown(mode)}: expected 'grid' or 'zip'")
    axes_t = data["axes"]
    if not isinstance(axes_t, list) or not axes_t:
        raise ConfigError(f"{src}: axes: expected at least one [[axes]] table")
    axes = [axis_from_dict(t, f"{src} [[axes]] #{i}") for i, t in enumerate(axes_t)]
    if mode == "zip" and len({len(a) for a in axes}) > 1:
        raise ConfigError(f"{src}: mode = 'zip': the axes must have equal lengths (got "
                          + ", ".join(f"{a.path}: {len(a)}" for a in axes) + ")")
    chunk = data.get("chunk_size")
    if chunk is not None and (not isinstance(chunk, int) or isinstance(chunk, bool)
                              or not 1 <= chunk <= MAX_CHUNK_SIZE):
        raise ParameterError(f"{src}: chunk_size", chunk,
                             f"a positive integer of at most {MAX_CHUNK_SIZE}")
    inputs = [path]
    if "system" in data:
        ref = data["system"]
        if not isinstance(ref, str) or not ref or "\0" in ref:
            raise ConfigError(f"{src}: system = {shown(ref)}: expected the path of a system file")
        sys_path = (path.parent / ref) if not Path(ref).is_absolute() else Path(ref)
        inputs.append(sys_path)
    # the outputs first: they need only the paths of the inputs, and are cheap to check
    output = _output(data.get("output", {}), path, src, axes, inputs)
    if "boundary" in output and "boundary" not in data:
        raise ConfigError(f"{src} [output].boundary: expected a [boundary] table to trace "
                          "(path, bounds; see docs/boundaries.md)")
    if "system" in data:
        system: Any = load_system_or_preset(sys_path)
        where = f"{shown_path(sys_path)} [preset]"
    else:
        system = preset_table(data["preset"], f"{src} [preset]")
        where = f"{src} [preset]"
    if isinstance(system, Mapping):
        # a sweep's preset axes set preset parameters too: one of a pair that overrides the
        # other, set on an axis, would be ignored at every point
        axis_params = {a.path.split(".", 1)[1] for a in axes if a.path.startswith("preset.")}
        check_exclusive(set(system) | axis_params, f"{where} and the axes")
        try:  # the base system, built once: a bad parameter is an error before any work
            build_preset(system, "preset")
        except GyricstabError as err:
            raise type(err)(*_prefixed(err, where)) from None
    bnd = (boundary_from_dict(data["boundary"], f"{src} [boundary]", axes, system)
           if "boundary" in data else None)
    return SweepSpec(
        name=name, description=description, system=system, axes=axes, mode=mode,
        output=output, chunk_size=chunk, source=path, inputs=tuple(inputs), boundary=bnd,
    )


def _prefixed(err: GyricstabError, where: str) -> tuple:
    """The arguments of ``err``'s class naming the file ``where`` it came from."""
    if isinstance(err, ParameterError):
        return (f"{where}: {err.field}", err.value, err.expected)
    return (f"{where}: {err}",)


def _text(data: Mapping[str, Any], key: str, default: str, src: str) -> str:
    value = data.get(key, default)
    if key == "name":
        return name_string(f"{src}: name", value)
    if not isinstance(value, str):
        raise ParameterError(f"{src}: {key}", value, f"a string, not {describe(value)}")
    if len(value) > MAX_DESCRIPTION_LENGTH or any(
            unicodedata.category(c).startswith("C") for c in value):
        raise ParameterError(f"{src}: {key}", value, f"one line of at most "
                             f"{MAX_DESCRIPTION_LENGTH} printable characters")
    return value


def _output(out_t: Any, path: Path, src: str, axes: list[Axis],
            inputs: list[Path]) -> dict[str, Any]:
    """The ``[output]`` table, checked, with its file paths resolved against the spec's folder."""
    where = f"{src} [output]"
    check_keys(out_t, _OUTPUT_KEYS, where)
    output: dict[str, Any] = {}
    files: dict[str, Path] = {}
    for key in ("csv", "chart", "modes", "boundary"):
        if key in out_t:
            files[key] = _relative_path(out_t[key], path.parent, f"{where}.{key}")
            output[key] = files[key]
    kind = out_t.get("chart_kind", "map" if len(axes) >= 2 else "loci")
    _check_chart_kind(kind, f"{where}.chart_kind")
    output["chart_kind"] = kind
    columns = [a.column for a in axes]
    for key in ("x", "y"):
        if key in out_t:
            value = out_t[key]
            if not isinstance(value, str) or value not in columns:
                raise ConfigError(f"{where}.{key} = {shown(value)}: expected an axis column, "
                                  f"one of {columns}")
            output[key] = value
    more = out_t.get("more_charts", [])
    if not isinstance(more, list):
        raise ConfigError(f"{where}.more_charts: expected an array of "
                          "{ kind = ..., path = ... } tables")
    charts: list[tuple[str, Path]] = []
    for i, c in enumerate(more):
        at = f"{where}.more_charts[{i}]"
        check_keys(c, {"kind", "path"}, at, required={"kind", "path"})
        _check_chart_kind(c["kind"], f"{at}.kind")
        target = _relative_path(c["path"], path.parent, f"{at}.path")
        files[f"more_charts[{i}].path"] = target
        charts.append((c["kind"], target))
    output["more_charts"] = charts
    kinds = [(f"{where}.chart_kind", kind)] if "chart" in files else []
    kinds += [(f"{where}.more_charts[{i}].kind", k) for i, (k, _) in enumerate(charts)]
    for at, k in kinds:  # a map needs two axes (found after all the work, before)
        if k == "map" and len(axes) < 2 and "y" not in output:
            raise ConfigError(f"{at} = 'map': a stability map needs two axes; the sweep has "
                              f"{len(axes)} ({columns}): choose 'loci' or 'eigenvalues'")
    check_outputs({f"{where}.{k}": p for k, p in files.items()}, inputs, folder=path.parent)
    return output


def _relative_path(value: Any, folder: Path, where: str) -> Path:
    """An output path of a spec file: a relative path, resolved against the spec's folder."""
    if not isinstance(value, str):
        raise ConfigError(f"{where} = {shown(value)}: expected a file path (a string), not "
                          f"{describe(value)}")
    if not value or "\0" in value:
        raise ConfigError(f"{where} = {shown(value)}: expected a file path")
    if (PurePosixPath(value).is_absolute() or PureWindowsPath(value).anchor
            or value.startswith("~")):
        raise ConfigError(f"{where} = {shown(value)}: expected a path relative to the spec's "
                          f"folder ({shown_path(folder)}); a spec file writes only inside its "
                          "own folder (give the command line -o/--chart/--modes to write "
                          "elsewhere)")
    target = Path(os.path.normpath(folder / value))
    root, real = os.path.realpath(folder), os.path.realpath(target)
    if os.path.commonpath([root, real]) != root:
        raise ConfigError(f"{where} = {shown(value)}: expected a path inside the spec's folder "
                          f"{shown_path(folder)} (it resolves to {shown_path(real)}); a spec "
                          "file writes only inside its own folder (give the command line "
                          "-o/--chart/--modes to write elsewhere)")
    return target


def check_outputs(outputs: Mapping[str, str | os.PathLike], inputs=(),
                  folder: str | os.PathLike | None = None) -> None:
    """Check the files a sweep (or another command) is to write, before it does any work.

    The rules: every output is inside ``folder`` (when given: the spec's folder, for paths a
    spec file names; a path the user typed may go anywhere, so the command line passes
    None), symbolic links resolved; none is one of ``inputs`` (the spec, its system file),
    by path or as the same file (a hard link); none is an existing directory, or under an
    existing file; charts (keys naming ``chart`` or ``more_charts``) have a suffix of
    :data:`CHART_SUFFIXES`; no two outputs are the same file (``modes`` equal to ``csv``
    would interleave two tables in one file).

    Parameters
    ----------
    outputs : mapping
        What each output is (``"spec.toml [output].csv"``, ``"--modes"``: named in the
        message) -> its path.
    inputs : iterable of path-like
        The files read.
    folder : path-like, optional
        The folder the outputs must stay inside.

    Raises
    ------
    ConfigError
        The first rule broken, naming the output, its path and the rule.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> spec = d / "s.toml"
    >>> _ = spec.write_text("")
    >>> check_outputs({"csv": d / "results" / "s.csv", "chart": d / "s.png"}, [spec], d)
    >>> check_outputs({"-o": d / "out.csv", "--modes": d / "out.csv"}, [spec])
    Traceback (most recent call last):
    ...
    gyricstab.errors.ConfigError: --modes = .../out.csv: expected another file than -o (two ...
    >>> check_outputs({"csv": spec}, [spec])
    Traceback (most recent call last):
    ...
    gyricstab.errors.ConfigError: csv = .../s.toml: expected a file that is not an input ...
    """
    real_inputs = {}
    for p in inputs:
        real_inputs[os.path.realpath(p)] = Path(p)
    input_ids = {}
    for p in inputs:
        try:
            st = os.stat(p)
        except OSError:
            continue
        input_ids[(st.st_dev, st.st_ino)] = Path(p)
    root = os.path.realpath(folder) if folder is not None else None
    seen: dict[str, str] = {}
    for what, target in outputs.items():
        target = Path(target)
        real = os.path.realpath(target)
        at = f"{what} = {shown_path(target)}: expected"
        if root is not None and os.path.commonpath([root, real]) != root:
            raise ConfigError(f"{at} a path inside the spec's folder {shown_path(folder)} (it "
                              f"resolves to {shown_path(real)}); a spec file writes only "
                              "inside its own folder")
        hit = real_inputs.get(real)
        st = _stat(target, at)
        if hit is None and st is not None:
            hit = input_ids.get((st.st_dev, st.st_ino))
        if hit is not None:
            raise ConfigError(f"{at} a file that is not an input (it is {shown_path(hit)}, "
                              "which the command reads)")
        if st is not None and stat.S_ISDIR(st.st_mode):
            raise ConfigError(f"{at} a file, not an existing directory")
        if st is not None and not stat.S_ISREG(st.st_mode):
            raise ConfigError(f"{at} a regular file to replace, not a special file")
        for parent in Path(real).parents:
            pst = _stat(parent, at)
            if pst is not None:
                if not stat.S_ISDIR(pst.st_mode):
                    raise ConfigError(f"{at} a path whose folders are folders "
                                      f"({shown_path(parent)} is a file)")
                break
        # the field's name, not the spec's path before it (a folder may be called "charts")
        if "chart" in what.rsplit(" ", 1)[-1] and target.suffix.lower() not in CHART_SUFFIXES:
            raise ConfigError(f"{at} a chart file ending in one of {', '.join(CHART_SUFFIXES)}")
        if real in seen:
            raise ConfigError(f"{at} another file than {seen[real]} (two outputs in one file)")
        seen[real] = what


def _stat(path: str | os.PathLike, at: str) -> os.stat_result | None:
    """The status of ``path``, None if it does not exist (or a folder on its way is a file)."""
    try:
        return os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as err:  # a name too long, a loop of links, no permission
        raise ConfigError(f"{at} a path the system can use ({err.strerror or err})") from None


def _check_chart_kind(kind: Any, where: str) -> None:
    if not isinstance(kind, str) or kind not in CHART_KINDS:
        raise ConfigError(f"{where} = {shown(kind)}: expected one of {list(CHART_KINDS)}")


# -- the [boundary] table -----------------------------------------------------------------
_BOUNDARY_KEYS = {"path", "bounds", "relative", "along", "values", "linspace", "logspace",
                  "samples", "rtol", "overlay"}
_DERIVED_PREFIXES = ("P1-tethers.", "P2-tethers.")
_DERIVED_NAMES = ("body.I1", "body.I2", "body.I3")


@dataclass(frozen=True, slots=True, repr=False)
class BoundarySpec:
    """The ``[boundary]`` table of a sweep file: a stability boundary to trace.

    Parameters
    ----------
    path : str
        The parameter whose critical values are found (a parameter path, a derived name such
        as ``P1-tethers.length`` or ``body.I3``, or ``preset.<name>``).
    bounds : (float, float)
        ``lo < hi``, where the critical values are sought.
    relative : bool
        ``bounds`` are factors on the design's value(s) of ``path``.
    along : str or None
        The second parameter through which the boundary is traced (None: the crossings of
        ``path`` in the base system alone).
    values : tuple of float
        The values of ``along`` (empty without it).
    log : bool
        The ``along`` values are geometrically spaced.
    samples : int
        Values scanned at the first point (and at each re-search), at least 2.
    rtol : float
        Relative tolerance of the critical values, in [4 eps, 1).
    overlay : bool
        Draw the curve over the sweep's stability map(s).

    Examples
    --------
    >>> b = BoundarySpec("tethers.length", (80.0, 150.0), along="orbit.rate",
    ...                  values=(0.5, 1.0))
    >>> b
    BoundarySpec('tethers.length', (80.0, 150.0), along='orbit.rate', 2 values)
    >>> BoundarySpec("tethers.length", (150.0, 80.0))
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: [boundary].bounds = (150.0, 80.0): expected ... lo < hi
    """

    path: str
    bounds: tuple[float, float]
    relative: bool = False
    along: str | None = None
    values: tuple[float, ...] = ()
    log: bool = False
    samples: int = 9
    rtol: float = 1e-8
    overlay: bool = True

    def __post_init__(self) -> None:
        where = "[boundary]"
        if not isinstance(self.path, str) or not self.path:
            raise ParameterError(f"{where}.path", self.path,
                                 "a parameter path such as 'tethers.length'")
        b = self.bounds
        if not (is_vector(b) and len(b) == 2 and all(
                isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_)
                and _finite(v) for v in b) and float(b[0]) < float(b[1])):
            raise ParameterError(f"{where}.bounds", b, "two finite numbers [lo, hi] with lo < hi")
        object.__setattr__(self, "bounds", (float(b[0]), float(b[1])))
        if self.along is not None:
            if not isinstance(self.along, str) or not self.along:
                raise ParameterError(f"{where}.along", self.along, "a parameter path")
            if self.along == self.path:
                raise ParameterError(f"{where}.along", self.along,
                                     f"another parameter than path ({self.path!r})")
            try:  # numbers, finite, at least one: as the values of an axis
                vals = Axis(self.along, self.values).values
            except ParameterError as err:
                raise ParameterError(f"{where}.values", err.value, err.expected) from None
            object.__setattr__(self, "values", vals)
        elif not is_vector(self.values) or len(self.values):
            raise ParameterError(f"{where}.values", self.values,
                                 "no values without along (the parameter they are of)")
        for key in ("relative", "log", "overlay"):
            if not isinstance(getattr(self, key), bool):
                raise ParameterError(f"{where}.{key}", getattr(self, key), "true or false")
        integer_in(f"{where}.samples", self.samples, 2, MAX_SCAN_SAMPLES)
        object.__setattr__(self, "rtol", relative_tolerance(f"{where}.rtol", self.rtol))

    def __repr__(self) -> str:
        along = f", along={self.along!r}, {len(self.values)} values" if self.along else ""
        return f"BoundarySpec({self.path!r}, {self.bounds}{along})"


def boundary_from_dict(t: Any, where: str, axes=(), system: Any = None) -> BoundarySpec:
    """A :class:`BoundarySpec` from its TOML table (schema: docs/boundaries.md).

    The table has ``path`` and ``bounds = [lo, hi]``, and optionally ``relative``,
    ``along`` (a second parameter; its values are those of the ``[[axes]]`` table with
    that path unless given here by one of ``values``, ``linspace``, ``logspace``, as in
    ``[[axes]]``), ``samples``, ``rtol`` and ``overlay``.  With ``system`` (the spec's base
    system, or its preset parameters) the paths are checked to exist.  ``where`` names the
    table in messages.

    Raises
    ------
    ConfigError
        Not a table, an unknown or missing key, a value of the wrong kind, several value
        forms, ``along`` without values (no such axis, or a ``scale`` axis).
    ParameterError
        A path that does not exist, bounds that are not two finite numbers ``lo < hi``, a
        bad ``samples`` or ``rtol`` (the field is named).

    Examples
    --------
    >>> axes = [Axis("orbit.rate", [0.5, 1.0, 2.0], log=True)]
    >>> b = boundary_from_dict({"path": "tethers.length", "bounds": [80.0, 150.0],
    ...                         "along": "orbit.rate"}, "[boundary]", axes)
    >>> b.values, b.log, b.samples
    ((0.5, 1.0, 2.0), True, 9)
    >>> boundary_from_dict({"path": "tethers.length", "bounds": [80.0, 150.0],
    ...                     "along": "tethers.stiffness"}, "[boundary]", axes)
    Traceback (most recent call last):
    ...
    gyricstab.errors.ConfigError: [boundary].along = 'tethers.stiffness': expected the path ...
    """
    check_keys(t, _BOUNDARY_KEYS, where, required={"path", "bounds"})
    for key in ("path", "along"):
        if key in t and (not isinstance(t[key], str) or not t[key]):
            raise ConfigError(f"{where}.{key} = {shown(t[key])}: expected a parameter path "
                              "such as 'tethers.length'")
    bounds = t["bounds"]
    if not (isinstance(bounds, list) and len(bounds) == 2):
        raise ConfigError(f"{where}.bounds = {shown(bounds)}: expected [lo, hi]")
    for key in ("relative", "overlay"):
        if key in t and not isinstance(t[key], bool):
            raise ConfigError(f"{where}.{key} = {shown(t[key])}: expected true or false")
    along = t.get("along")
    kinds = [k for k in ("values", "linspace", "logspace") if k in t]
    values: tuple[float, ...] = ()
    log = False
    if kinds and along is None:
        raise ConfigError(f"{where}.{kinds[0]}: expected along = '<path>' (the parameter "
                          "these values are of)")
    if along is not None:
        if kinds:
            try:
                ax = axis_from_dict({"path": along, **{k: t[k] for k in kinds}}, where)
            except ParameterError as err:  # named as the table's own key
                field = err.field if err.field.startswith(where) else f"{where}.{kinds[0]}"
                raise ParameterError(field, err.value, err.expected) from None
        else:
            match = [a for a in axes if a.path == along and not a.scale]
            if not match:
                raise ConfigError(
                    f"{where}.along = {shown(along)}: expected the path of an [[axes]] table "
                    f"(not a scale axis; axes: {[a.column for a in axes]}), or its values "
                    "here by values, linspace or logspace")
            ax = match[0]
        values, log = ax.values, ax.log
    try:
        spec = BoundarySpec(t["path"], tuple(bounds), t.get("relative", False), along, values,
                            log, t.get("samples", 9), t.get("rtol", 1e-8),
                            t.get("overlay", True))
    except ParameterError as err:
        raise ParameterError(err.field.replace("[boundary]", where, 1), err.value,
                             err.expected) from None
    if system is not None:
        for key in ("path", "along"):
            if getattr(spec, key) is not None:
                _check_boundary_path(system, getattr(spec, key), f"{where}.{key}")
    return spec


def _check_boundary_path(system: Any, name: str, where: str) -> None:
    """A path of the ``[boundary]`` table exists in the spec's system (or preset)."""
    if name.startswith("preset."):
        if not isinstance(system, Mapping):
            raise ParameterError(where, name, "a path of the system (the spec has no [preset])")
        family = system.get("family")
        known = preset_parameters(family) if family else preset_parameters()
        if name.split(".", 1)[1] not in known:
            raise ParameterError(where, name, f"preset.<name> with a name among {list(known)}")
        return
    if name.startswith(_DERIVED_PREFIXES) or name in _DERIVED_NAMES:
        return  # derived names: resolved (and checked) by the analysis at run time
    base = build_preset(system, "preset") if isinstance(system, Mapping) else system
    try:
        parse_path(base, name)
        get_value(base, name)  # a selection's field is checked here
    except ParameterError as err:
        raise ParameterError(where, name, f"a parameter path of the system ({err.expected})"
                             ) from None
