"""TOML files <-> :class:`~gyricstab.model.system.TetheredSystem`.

The schema is documented in docs/configuration.md.  Every key is checked: an unknown key
(a typo) or a missing required one is a :class:`~gyricstab.errors.ConfigError` that names
it and its table, and a bad value is a :class:`~gyricstab.errors.ParameterError` naming the
field by its path (``tethers[2].length``).

A system file either spells the system out (``[orbit]``, ``[body]``, ``[masses.P1]``,
``[masses.P2]``, ``[[tethers]]``) or names a preset with its parameters (``[preset]`` with
``family = "plate_antenna"``).

Examples
--------
>>> import tempfile, pathlib
>>> from gyricstab.model.presets import plate_antenna
>>> path = pathlib.Path(tempfile.mkdtemp()) / "antenna.toml"
>>> plate_antenna().to_toml(path)
>>> load_system(path) == plate_antenna()
True
"""

from __future__ import annotations

import difflib
import json
import math
import os
import tomllib
from pathlib import Path
from typing import Any

from ..errors import ConfigError, ParameterError
from .system import Orbit, PointMass, RigidBody, Tether, TetheredSystem

__all__ = [
    "dumps_toml",
    "load_system",
    "read_toml",
    "system_from_dict",
    "system_to_dict",
    "write_system",
]

_TOP_KEYS = {"name", "orbit", "body", "masses", "tethers", "preset"}
_ORBIT_KEYS = {"rate", "altitude", "mu", "radius", "eccentricity"}
_BODY_KEYS = {"mass", "inertia", "principal"}
_MASS_KEYS = {"mass", "position"}
_TETHER_KEYS = {"from", "to", "attach", "length", "stiffness", "EA", "damping", "name"}


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file, turning I/O and syntax errors into :class:`ConfigError`."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a directory, expected a TOML file") from None
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{path}: not valid TOML: {err}") from None


def _check_keys(table: Any, allowed: set[str], where: str, required: set[str] = frozenset()):
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: expected a table, got {type(table).__name__} {table!r}")
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(key, sorted(allowed), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(
                f"{where}: unknown key {key!r}{hint}; expected one of {sorted(allowed)}"
            )
    for key in sorted(required):
        if key not in table:
            raise ConfigError(f"{where}: missing required key {key!r}")


def _prefix(err: ParameterError, where: str) -> ParameterError:
    return ParameterError(f"{where}.{err.field}", err.value, err.expected)


def system_from_dict(data: dict[str, Any], source: str = "system") -> TetheredSystem:
    """Build a system from the parsed TOML tables (see docs/configuration.md)."""
    _check_keys(data, _TOP_KEYS, source)
    if "preset" in data:
        extra = set(data) - {"preset", "name"}
        if extra:
            raise ConfigError(f"{source}: a [preset] system takes no other tables "
                              f"(found {sorted(extra)})")
        return _from_preset(data["preset"], data.get("name"))
    _check_keys(data, _TOP_KEYS, source, required={"orbit", "body", "masses"})
    orbit_t = data["orbit"]
    _check_keys(orbit_t, _ORBIT_KEYS, "[orbit]")
    try:
        orbit = Orbit(**orbit_t)
    except ParameterError as err:
        raise _prefix(err, "orbit") from None
    body_t = data["body"]
    _check_keys(body_t, _BODY_KEYS, "[body]", required={"mass"})
    if ("inertia" in body_t) == ("principal" in body_t):
        raise ConfigError("[body]: give exactly one of 'inertia' (3x3) or 'principal' (3 moments)")
    try:
        body = RigidBody(body_t["mass"], body_t.get("inertia", body_t.get("principal")))
    except ParameterError as err:
        raise _prefix(err, "body") from None
    masses_t = data["masses"]
    _check_keys(masses_t, {"P1", "P2"}, "[masses]", required={"P1", "P2"})
    points = {}
    for name in ("P1", "P2"):
        t = masses_t[name]
        _check_keys(t, _MASS_KEYS, f"[masses.{name}]", required=_MASS_KEYS)
        try:
            points[name] = PointMass(t["mass"], t["position"])
        except ParameterError as err:
            raise _prefix(err, f"masses.{name}") from None
    tethers = []
    tether_list = data.get("tethers", [])
    if not isinstance(tether_list, list):
        raise ConfigError("tethers: expected an array of tables ([[tethers]])")
    for i, t in enumerate(tether_list):
        where = f"[[tethers]] #{i} (tethers[{i}])"
        _check_keys(t, _TETHER_KEYS, where, required={"from", "to", "length"})
        if ("stiffness" in t) == ("EA" in t):
            raise ConfigError(f"{where}: give exactly one of 'stiffness' [N/m] or 'EA' [N]")
        try:
            tethers.append(Tether(
                start=t["from"], end=t["to"], length=t["length"], stiffness=t.get("stiffness"),
                EA=t.get("EA"), damping=t.get("damping", 0.0), attach=t.get("attach"),
                name=t.get("name"),
            ))
        except ParameterError as err:
            raise _prefix(err, f"tethers[{i}]") from None
    try:
        return TetheredSystem(orbit=orbit, body=body, p1=points["P1"], p2=points["P2"],
                              tethers=tuple(tethers), name=str(data.get("name", "")))
    except ParameterError as err:
        raise err from None


def _from_preset(table: Any, name: str | None) -> TetheredSystem:
    from . import presets

    _check_keys(table, {"family", *_preset_parameters()}, "[preset]", required={"family"})
    params = dict(table)
    family = params.pop("family")
    if family != "plate_antenna":
        raise ConfigError(f"[preset]: unknown family {family!r}; expected 'plate_antenna'")
    if name is not None:
        params["name"] = name
    try:
        return presets.plate_antenna(**params)
    except ParameterError as err:
        raise _prefix(err, "preset") from None
    except TypeError as err:  # a value of the wrong kind
        raise ConfigError(f"[preset]: {err}") from None


def _preset_parameters() -> set[str]:
    import inspect

    from . import presets

    return set(inspect.signature(presets.plate_antenna).parameters)


def load_system(path: str | Path) -> TetheredSystem:
    """Read a system TOML file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    TetheredSystem

    Raises
    ------
    ConfigError
        Unreadable file, invalid TOML, an unknown or a missing key.
    ParameterError
        A value outside its domain (the message names the field by its path).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from gyricstab.model.presets import plate_antenna
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "my-antenna.toml"
    >>> plate_antenna(name="").to_toml(path)
    >>> load_system(path).name          # a file without a name is named after itself
    'my-antenna'
    """
    path = Path(path)
    system = system_from_dict(read_toml(path), source=str(path))
    if not system.name:
        import dataclasses

        system = dataclasses.replace(system, name=path.stem)
    return system


def _num(x: float) -> float | int:
    # Keep integers integral in the file for readability; floats keep every digit (repr).
    return int(x) if float(x).is_integer() and abs(x) < 2**53 else float(x)


def system_to_dict(system: TetheredSystem) -> dict[str, Any]:
    """The TOML tables of ``system`` (exact: reading them back gives an equal system)."""
    o = system.orbit
    orbit: dict[str, Any] = {}
    if o.rate is not None:
        orbit["rate"] = o.rate
    else:
        orbit.update(altitude=o.altitude, mu=o.mu, radius=o.radius)
    if o.eccentricity:
        orbit["eccentricity"] = o.eccentricity
    out: dict[str, Any] = {}
    if system.name:
        out["name"] = system.name
    out["orbit"] = orbit
    out["body"] = {"mass": system.body.mass, "inertia": [list(r) for r in system.body.inertia]}
    out["masses"] = {
        n: {"mass": m.mass, "position": list(m.position)} for n, m in system.masses.items()
    }
    tethers = []
    for t in system.tethers:
        d: dict[str, Any] = {"name": t.name, "from": t.start, "to": t.end}
        if t.attach is not None:
            d["attach"] = list(t.attach)
        d["length"] = t.length
        if t.stiffness is not None:
            d["stiffness"] = t.stiffness
        else:
            d["EA"] = t.EA
        d["damping"] = t.damping
        tethers.append(d)
    out["tethers"] = tethers
    return _clean(out)


def _clean(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, float) and math.isfinite(obj):
        return _num(obj)
    return obj


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a JSON string is a valid TOML basic string
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")  # pragma: no cover


def dumps_toml(data: dict[str, Any]) -> str:
    """TOML text of nested tables, arrays of tables and inline arrays (what our files hold).

    Floats are written with ``repr``, so they read back bit for bit.
    """
    lines: list[str] = []

    def table(d: dict[str, Any], name: str | None, array: bool = False) -> None:
        scalars = {k: v for k, v in d.items() if not isinstance(v, dict)
                   and not (isinstance(v, list) and v and isinstance(v[0], dict))}
        only_tables = not scalars and all(isinstance(v, dict) for v in d.values())
        if name is not None and not only_tables:
            lines.append("")
            lines.append(f"[[{name}]]" if array else f"[{name}]")
        for k, v in scalars.items():
            lines.append(f"{k} = {_toml_value(v)}")
        for k, v in d.items():
            sub = k if name is None else f"{name}.{k}"
            if isinstance(v, dict):
                table(v, sub)
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                for item in v:
                    table(item, sub, array=True)

    table(data, None)
    return "\n".join(lines).lstrip("\n") + "\n"


def write_system(system: TetheredSystem, path: str | Path, header: str | None = None) -> None:
    """Write ``system`` as TOML to ``path`` (atomically: a temporary file, then a rename)."""
    path = Path(path)
    text = dumps_toml(system_to_dict(system))
    if header:
        text = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines()) + text
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(text)
    os.replace(tmp, path)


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
        raw = read_toml(sys_path)
        if isinstance(raw, dict) and "preset" in raw:
            system: Any = _preset_table(raw["preset"], f"{sys_path} [preset]")
            if "name" in raw:
                system["name"] = raw["name"]
        else:
            system = load_system(sys_path)
    else:
        system = _preset_table(data["preset"], f"{src} [preset]")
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


def _preset_table(t: Any, where: str) -> dict[str, Any]:
    if not isinstance(t, dict):
        raise ConfigError(f"{where}: expected a table")
    params = dict(t)
    family = params.get("family", "plate_antenna")
    if family != "plate_antenna":
        raise ConfigError(f"{where}: unknown family {family!r}; expected 'plate_antenna'")
    allowed = _preset_parameters() | {"family"}
    _check_keys(params, allowed, where)
    params["family"] = family
    return params


__all__ += ["CHART_KINDS", "Axis", "SweepSpec", "axis_from_dict", "load_sweep"]
