"""System files: TOML <-> :class:`~gyricstab.model.system.TetheredSystem`.

One job: the system-file schema (docs/configuration.md).  Every key is checked: an unknown
key (a typo) or a missing required one is a :class:`~gyricstab.errors.ConfigError` that names
it and its table, and a bad value is a :class:`~gyricstab.errors.ParameterError` naming the
field by its path (``tethers[2].length``).

A system file either spells the system out (``[orbit]``, ``[body]``, ``[masses.P1]``,
``[masses.P2]``, ``[[tethers]]``) or names a preset with its parameters (``[preset]`` with
``family = "plate_antenna"``).

Reading is :func:`load_system` (a file), :func:`load_system_or_preset` (a file, keeping a
preset's parameters) and :func:`system_from_dict` (parsed tables); writing
is :func:`write_system` and :func:`system_to_dict`, which live in
:mod:`gyricstab.model.tables` (below the dataclasses, which write themselves with them) and
are offered here too.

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

import dataclasses
from pathlib import Path
from typing import Any

from ..errors import ConfigError, ParameterError, shown_path
from .files import check_path
from .presets import build_preset, preset_parameters, preset_table
from .system import Orbit, PointMass, RigidBody, Tether, TetheredSystem
from .tables import system_to_dict, write_system
from .toml import check_keys, read_toml
from .values import is_vector, name_string

__all__ = [
    "load_system",
    "load_system_or_preset",
    "system_from_dict",
    "system_to_dict",
    "write_system",
]

_TOP_KEYS = {"name", "orbit", "body", "masses", "tethers", "preset"}
_ORBIT_KEYS = {"rate", "altitude", "mu", "radius", "eccentricity"}
_BODY_KEYS = {"mass", "inertia", "principal"}
_MASS_KEYS = {"mass", "position"}
_TETHER_KEYS = {"from", "to", "attach", "length", "stiffness", "EA", "damping", "name"}


def _prefix(err: ParameterError, where: str) -> ParameterError:
    return ParameterError(f"{where}.{err.field}", err.value, err.expected)


def system_from_dict(data: dict[str, Any], source: str = "system") -> TetheredSystem:
    """Build a system from the parsed TOML tables (see docs/configuration.md).

    ``source`` names the top-level table in messages (the file's path).

    Raises
    ------
    ConfigError
        An unknown or a missing key, a table of the wrong kind.
    ParameterError
        A value outside its domain (the field is named by its path).

    Examples
    --------
    >>> system_from_dict({"preset": {"family": "plate_antenna", "length": 120.0}}).body.mass
    1000.0
    >>> system_from_dict({"orbit": {"rate": 1.0}, "bodies": {}})
    Traceback (most recent call last):
    ...
    gyricstab.errors.ConfigError: system: unknown key 'bodies' (did you mean 'body'?); expected ...
    """
    check_keys(data, _TOP_KEYS, source)
    if "preset" in data:
        extra = set(data) - {"preset", "name"}
        if extra:
            raise ConfigError(f"{source}: a [preset] system takes no other tables "
                              f"(found {sorted(extra)})")
        return _from_preset(data["preset"], data.get("name"))
    check_keys(data, _TOP_KEYS, source, required={"orbit", "body", "masses"})
    orbit_t = data["orbit"]
    check_keys(orbit_t, _ORBIT_KEYS, "[orbit]")
    try:
        orbit = Orbit(**orbit_t)
    except ParameterError as err:
        raise _prefix(err, "orbit") from None
    body_t = data["body"]
    check_keys(body_t, _BODY_KEYS, "[body]", required={"mass"})
    if ("inertia" in body_t) == ("principal" in body_t):
        raise ConfigError("[body]: give exactly one of 'inertia' (3x3) or 'principal' (3 moments)")
    key = "inertia" if "inertia" in body_t else "principal"
    if key == "principal":
        # three moments, not a matrix (RigidBody takes either as its inertia)
        moments = body_t["principal"]
        if not is_vector(moments) or len(moments) != 3 or any(is_vector(m) for m in moments):
            raise ParameterError("body.principal", moments,
                                 "3 principal moments [kg m^2] (or give 'inertia', a 3x3 matrix)")
    try:
        body = RigidBody(body_t["mass"], body_t[key])
    except ParameterError as err:
        if err.field.startswith("inertia"):  # the key the file used
            err = ParameterError(key + err.field.removeprefix("inertia"), err.value,
                                 err.expected)
        raise _prefix(err, "body") from None
    masses_t = data["masses"]
    check_keys(masses_t, {"P1", "P2"}, "[masses]", required={"P1", "P2"})
    points = {}
    for name in ("P1", "P2"):
        t = masses_t[name]
        check_keys(t, _MASS_KEYS, f"[masses.{name}]", required=_MASS_KEYS)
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
        check_keys(t, _TETHER_KEYS, where, required={"from", "to", "length"})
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
    return TetheredSystem(orbit=orbit, body=body, p1=points["P1"], p2=points["P2"],
                          tethers=tuple(tethers), name=data.get("name", ""))


def _from_preset(table: Any, name: str | None) -> TetheredSystem:
    # a system file's [preset] names its family (a sweep file's may leave it out)
    check_keys(table, {"family", *preset_parameters()}, "[preset]", required={"family"})
    params = preset_table(table, "[preset]")
    if name is not None:
        params["name"] = name_string("name", name)
    return build_preset(params, "preset")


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
    path = Path(check_path(path))
    return _from_file_tables(read_toml(path), path)


def load_system_or_preset(path: str | Path) -> TetheredSystem | dict[str, Any]:
    """Read a system file, or, for a ``[preset]`` file, its preset parameters.

    A sweep over preset parameters (``preset.aspect_ratio``) needs the parameters rather than
    the system built from them.  They are checked as a sweep file's ``[preset]`` table is
    (:func:`~gyricstab.model.presets.preset_table`), and carry the file's ``name`` if it has
    one.

    Returns
    -------
    TetheredSystem, or dict
        The system of a spelled-out file; the parameters (with ``family``) of a preset file.

    Raises
    ------
    ConfigError, ParameterError
        As :func:`load_system`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "p.toml"
    >>> _ = path.write_text('name = "wide"\\n[preset]\\nfamily = "plate_antenna"\\nwidth = 80.0\\n')
    >>> load_system_or_preset(path)
    {'family': 'plate_antenna', 'width': 80.0, 'name': 'wide'}
    """
    path = Path(check_path(path))
    raw = read_toml(path)
    if "preset" in raw:
        params = preset_table(raw["preset"], f"{shown_path(path)} [preset]")
        if "name" in raw:
            params["name"] = name_string("name", raw["name"])
        return params
    return _from_file_tables(raw, path)


def _from_file_tables(raw: dict[str, Any], path: Path) -> TetheredSystem:
    system = system_from_dict(raw, source=shown_path(path))
    if not system.name:  # a file without a name is named after itself
        system = dataclasses.replace(system, name=path.stem)
    return system
