"""TOML files <-> :class:`~gyricstab.system.TetheredSystem`.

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
>>> from gyricstab.presets import plate_antenna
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

from .errors import ConfigError, ParameterError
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
        return _from_preset(data["preset"], data.get("name"), source)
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


def _from_preset(table: Any, name: str | None, source: str) -> TetheredSystem:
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
    >>> s = load_system("sweeps/systems/reference-antenna.toml")  # doctest: +SKIP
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
