"""The parameter-path language: what a path such as ``tethers[2].length`` names in a system.

One job: turn a path into the parameter(s) it names (:func:`parse_path`), read them
(:func:`get_value`) and build a copy of the system with them set (:func:`replace_value`,
:func:`scale_value`, :func:`replace_tethers`).  ``TetheredSystem.get`` and
``TetheredSystem.replace`` delegate here, and sweeps use these functions to set their
axes.  An unknown path, or a value outside the parameter's domain, is a
:class:`~gyricstab.errors.ParameterError` whose field is the path (for a tether,
``tethers[i].<field>`` with the tether's index).

The paths:

* ``orbit.<field>``: ``rate``, ``altitude``, ``mu``, ``radius``, ``eccentricity`` (setting
  ``rate`` clears ``altitude`` and the converse);
* ``body.mass``, ``body.inertia``;
* ``masses.P1.mass``, ``masses.P2.position``, ... (``mass`` or ``position`` of P1 or P2);
* ``tethers.<field>``: the body tethers (:func:`select_tethers`; since 0.2.0 not the P1-P2
  tether, which ``tether_P1P2.<field>`` alone reaches); reading gives a list, one value per
  body tether;
* ``tethers[3].<field>``: one tether by index (a negative index counts from the end), or
  ``tethers[body-P1#0].<field>`` by name;
* ``tether_P1P2.<field>``: the P1-P2 tether;
* ``name``: the system's name.

A tether's fields are :data:`TETHER_FIELDS`: ``length``, ``stiffness`` (also ``k``; reading
gives k = EA / l for a tether given by EA), ``EA``, ``damping`` and ``attach`` (body tethers
only).  Setting ``stiffness`` on a tether given by ``EA`` (or the converse) switches it to the
new kind.

Examples
--------
>>> from gyricstab.model.presets import plate_antenna
>>> s = plate_antenna()
>>> p = parse_path(s, "tethers[body-P2#1].damping")
>>> p.target, p.field, p.tethers, p.selection
('tethers', 'damping', (5,), False)
>>> replace_value(s, "tethers.length", 310.0).tethers[7].length
310.0
>>> scale_value(s, "orbit.rate", 2.0).orbit.rate
2.0
>>> get_value(s, "tethers[9].length")
Traceback (most recent call last):
...
gyricstab.errors.ParameterError: tethers[9].length = 9: expected a tether index in 0..7
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..errors import ParameterError

if TYPE_CHECKING:
    from .system import TetheredSystem

__all__ = [
    "TETHER_FIELDS",
    "ParameterPath",
    "body_tethers_note",
    "get_value",
    "parse_path",
    "replace_tethers",
    "replace_value",
    "scale_value",
    "select_tethers",
]

#: The fields a tether path may name (``k`` is ``stiffness``).
TETHER_FIELDS = ("length", "stiffness", "EA", "damping", "attach", "k")

_MASS_NAMES = ("P1", "P2")
_INDEX_RE = re.compile(r"-?[0-9]+")
_TETHERS_RE = re.compile(r"^tethers(?:\[(?P<index>[^\]]+)\])?\.(?P<attr>\w+)$")


@dataclass(frozen=True)
class ParameterPath:
    """A parsed parameter path (see the module's table); made by :func:`parse_path`.

    Attributes
    ----------
    path : str
        The path as written.
    target : {"orbit", "body", "P1", "P2", "tethers", "name"}
        What holds the parameter.
    field : str
        The parameter's name in it, as written (``""`` for ``name``); not yet checked to exist
        (:func:`get_value` and :func:`replace_value` check it).
    tethers : tuple of int, or None
        For a tether path, the indices in ``system.tethers`` of the tethers it names; None for
        every other path.
    selection : bool
        True for ``tethers.<field>`` (a selection of tethers: reading gives a list), False for
        a path that names one parameter.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> parse_path(plate_antenna(), "masses.P1.mass")
    ParameterPath(path='masses.P1.mass', target='P1', field='mass', tethers=None, selection=False)
    """

    path: str
    target: str
    field: str
    tethers: tuple[int, ...] | None = None
    selection: bool = False


def select_tethers(system: TetheredSystem) -> tuple[int, ...]:
    """The tethers a ``tethers.<field>`` path names: the body tethers' indices in
    ``system.tethers``.

    The P1-P2 tether is not among them: it joins the two end masses, its length is of another
    order (the body tethers' spans end to end) and it is reached by ``tether_P1P2.<field>``
    alone.  Until 0.1 ``tethers.<field>`` set every tether, so that ``tethers.length`` gave the
    P1-P2 tether a body tether's length; :func:`body_tethers_note` says so where a path's
    meaning changed.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> s = plate_antenna(stand_off=290.0, mass_tether={"stiffness": 1e4})
    >>> len(s.tethers), select_tethers(s)      # 8 body tethers; the P1-P2 tether is index 8
    (9, (0, 1, 2, 3, 4, 5, 6, 7))
    """
    return tuple(i for i, t in enumerate(system.tethers) if t.is_body_tether)


def body_tethers_note(system: TetheredSystem, path: str) -> str | None:
    """What a ``tethers.<field>`` path no longer sets on ``system``, or None.

    A system with a P1-P2 tether is the one case where the meaning of ``tethers.<field>``
    changed in 0.2.0 (:func:`select_tethers`); the note says how to include that tether again.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> s = plate_antenna(stand_off=290.0, mass_tether={"stiffness": 1e4})
    >>> print(body_tethers_note(s, "tethers.stiffness"))
    tethers.stiffness sets the 8 body tethers only, not the P1-P2 tether (changed in 0.2.0:
    it used to set every tether); to vary the P1-P2 tether too, add an axis tether_P1P2.stiffness
    >>> body_tethers_note(plate_antenna(), "tethers.stiffness") is None
    True
    """
    m = _TETHERS_RE.match(path) if isinstance(path, str) else None
    if not m or m.group("index") is not None or system.mass_tether is None:
        return None
    attr = m.group("attr")
    n = len(select_tethers(system))
    return (f"{path} sets the {n} body tethers only, not the P1-P2 tether (changed in 0.2.0: "
            f"it used to set every tether); to vary the P1-P2 tether too, add an axis "
            f"tether_P1P2.{attr}")


def parse_path(system: TetheredSystem, path: str) -> ParameterPath:
    """Parse ``path`` against ``system``: which parameter(s) it names.

    The tether index or name is resolved against ``system`` (an index out of range, an
    unknown name or ``tether_P1P2`` on a system without one is an error); the field is not
    checked here.

    Raises
    ------
    ParameterError
        ``path`` is not a string, not of a known form, or names a tether the system lacks.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> p = parse_path(plate_antenna(), "tethers.stiffness")
    >>> p.target, p.field, p.selection, len(p.tethers)
    ('tethers', 'stiffness', True, 8)
    >>> parse_path(plate_antenna(), "tether_P1P2.k")
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: tether_P1P2.k = None: expected a system with a P1-P2 tether
    """
    if not isinstance(path, str):
        raise ParameterError("path", path, "a parameter path string such as 'orbit.rate'")
    m = _TETHERS_RE.match(path)
    if m:
        idx = m.group("index")
        attr = m.group("attr")
        if idx is None:
            return ParameterPath(path, "tethers", attr, select_tethers(system), selection=True)
        n = len(system.tethers)
        if _INDEX_RE.fullmatch(idx):  # ASCII digits: str.isdigit also takes '²'
            index = int(idx)
            if not -n <= index < n:
                raise ParameterError(path, index, f"a tether index in 0..{n - 1}")
            index %= n
        else:
            names = [t.name for t in system.tethers]
            if idx not in names:
                raise ParameterError(path, idx, f"a tether index or name (one of {names})")
            index = names.index(idx)
        return ParameterPath(path, "tethers", attr, (index,))
    if path.startswith("tether_P1P2."):
        t = system.mass_tether
        if t is None:
            raise ParameterError(path, None, "a system with a P1-P2 tether")
        return ParameterPath(path, "tethers", path.split(".", 1)[1], (system.tethers.index(t),))
    parts = path.split(".")
    if len(parts) == 2 and parts[0] in ("orbit", "body"):
        return ParameterPath(path, parts[0], parts[1])
    if len(parts) == 3 and parts[0] == "masses" and parts[1] in _MASS_NAMES:
        return ParameterPath(path, parts[1], parts[2])
    if path == "name":
        return ParameterPath(path, "name", "")
    raise ParameterError(
        "path", path, "a parameter path: orbit.<field>, body.mass, masses.P1.mass, "
        "tethers.<field>, tethers[i].<field>, tether_P1P2.<field>",
    )


def get_value(system: TetheredSystem, path: str) -> Any:
    """The value at a parameter path; for ``tethers.<field>`` a list, one value per tether.

    Raises
    ------
    ParameterError
        An unknown path or field.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> s = plate_antenna(EA=6e6)
    >>> get_value(s, "tethers[0].stiffness"), get_value(s, "tethers[0].EA")   # k = EA / l
    (20000.0, 6000000.0)
    >>> get_value(s, "body.mass"), get_value(s, "name")
    (1000.0, 'plate antenna')
    """
    p = parse_path(system, path)
    if p.target == "tethers":
        if p.field not in TETHER_FIELDS:
            raise ParameterError(path, None, f"a tether field ({', '.join(TETHER_FIELDS)})")
        vals = [_tether_get(system.tethers[i], p.field) for i in p.tethers]
        return vals if p.selection else vals[0]
    if p.target == "name":
        return system.name
    obj = getattr(system, p.target.lower())
    if p.field not in {f.name for f in dataclasses.fields(obj)}:
        raise ParameterError(path, None, f"a field of {p.target} ({_fields(type(obj))})")
    return getattr(obj, p.field)


def replace_value(system: TetheredSystem, path: str, value: Any) -> TetheredSystem:
    """A copy of ``system`` with the parameter(s) at ``path`` set to ``value``.

    For ``tethers.<field>`` every selected tether gets ``value``.  The copy is validated as
    any system is.

    Raises
    ------
    ParameterError
        An unknown path or field, or a value outside the parameter's domain; the field is the
        path, with the tether's index for a tether (``tethers[0].length``).

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> s = plate_antenna()
    >>> replace_value(s, "orbit.altitude", 500e3).orbit.rate is None
    True
    >>> replace_value(s, "tethers.length", -1.0)
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: tethers[0].length = -1.0: expected a positive number [m]
    """
    p = parse_path(system, path)
    if p.target == "tethers":
        if p.field not in TETHER_FIELDS:
            raise ParameterError(path, value, f"a tether field ({', '.join(TETHER_FIELDS)})")
        return replace_tethers(system, p.tethers, p.field, [value] * len(p.tethers))
    if p.target == "orbit":
        orbit_type = type(system.orbit)
        if p.field not in {f.name for f in dataclasses.fields(orbit_type)}:
            raise ParameterError(path, value, f"a field of orbit ({_fields(orbit_type)})")
        changes: dict[str, Any] = {p.field: value}
        if p.field == "rate":
            changes["altitude"] = None
        elif p.field == "altitude":
            changes["rate"] = None
        try:
            return dataclasses.replace(system, orbit=dataclasses.replace(system.orbit, **changes))
        except ParameterError as err:
            raise _prefixed(err, "orbit") from None
    if p.target == "body":
        if p.field not in ("mass", "inertia"):
            raise ParameterError(path, value, "body.mass or body.inertia")
        try:
            return dataclasses.replace(
                system, body=dataclasses.replace(system.body, **{p.field: value}))
        except ParameterError as err:
            raise _prefixed(err, "body") from None
    if p.target in _MASS_NAMES:
        if p.field not in ("mass", "position"):
            raise ParameterError(path, value, f"masses.{p.target}.mass or .position")
        key = p.target.lower()
        try:
            pm = dataclasses.replace(getattr(system, key), **{p.field: value})
        except ParameterError as err:
            raise _prefixed(err, f"masses.{p.target}") from None
        return dataclasses.replace(system, **{key: pm})
    # the only other target parse_path returns; the name is checked as any system's is
    return dataclasses.replace(system, name=value)


def scale_value(system: TetheredSystem, path: str, factor: float) -> TetheredSystem:
    """A copy of ``system`` with the numeric parameter(s) at ``path`` multiplied by ``factor``.

    For ``tethers.<field>`` each selected tether's own value is multiplied (a sweep's
    ``scale = true`` axis).

    Raises
    ------
    ParameterError
        As :func:`replace_value`; also when there is no numeric base value to scale (``EA`` of
        a tether given by its stiffness, ``orbit.altitude`` of an orbit given by its rate),
        and for a factor that is not a finite real number (``True`` is not 1).

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> s = plate_antenna(tether_length=(300.0, 200.0))
    >>> [t.length for t in scale_value(s, "tethers.length", 1.5).tethers][::4]
    [450.0, 300.0]
    >>> scale_value(s, "tethers.EA", 2.0)
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: tethers[0].EA = None: expected a base value to scale
    """
    if (isinstance(factor, bool) or not isinstance(factor, numbers.Real)
            or not math.isfinite(factor)):
        raise ParameterError(f"{path} (scale factor)", factor,
                             "a finite number to multiply by (not a boolean or a string)")
    p = parse_path(system, path)
    if p.selection:
        base = get_value(system, path)
        values = []
        for i, b in zip(p.tethers, base, strict=True):
            if b is None:
                raise ParameterError(f"tethers[{i}].{p.field}", None, "a base value to scale")
            if not isinstance(b, int | float):
                raise ParameterError(f"tethers[{i}].{p.field}", b, "a numeric base value to scale")
            values.append(b * factor)
        return replace_tethers(system, p.tethers, p.field, values)
    base = get_value(system, path)
    if base is None or not isinstance(base, int | float):
        raise ParameterError(path, base, "a numeric base value to scale")
    return replace_value(system, path, base * factor)


def replace_tethers(
    system: TetheredSystem, indices: Sequence[int], field: str, values: Sequence[Any]
) -> TetheredSystem:
    """A copy of ``system`` with ``field`` of the tethers at ``indices`` set to ``values``.

    ``indices`` are positions in ``system.tethers`` (as :attr:`ParameterPath.tethers`), with
    one value each.  The tethers are set in order, and the first bad value is the error.

    Raises
    ------
    ParameterError
        An unknown field, ``attach`` on the P1-P2 tether, a value outside its domain (the
        field is ``tethers[i].<field>``).

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> s = replace_tethers(plate_antenna(), [0, 4], "damping", [10.0, 20.0])
    >>> [t.damping for t in s.tethers][:5]
    [10.0, 200.0, 200.0, 200.0, 20.0]
    """
    if field not in TETHER_FIELDS:
        raise ParameterError(f"tethers.{field}", None,
                             f"a tether field ({', '.join(TETHER_FIELDS)})")
    if len(indices) != len(values):
        raise ParameterError(f"tethers.{field}", list(values),
                             f"one value per tether index ({len(indices)})")
    new = list(system.tethers)
    for i, v in zip(indices, values, strict=True):
        new[i] = _tether_set(new[i], field, v, f"tethers[{i}].{field}")
    return dataclasses.replace(system, tethers=tuple(new))


def _fields(cls: type) -> str:
    return ", ".join(f.name for f in dataclasses.fields(cls))


def _tether_get(t: Any, attr: str) -> Any:
    if attr == "stiffness":
        return t.k
    return getattr(t, attr)


def _tether_set(t: Any, attr: str, value: Any, field_: str) -> Any:
    if attr == "k":
        attr = "stiffness"
    if attr == "attach" and not t.is_body_tether:
        raise ParameterError(field_, value, "a body tether (the P1-P2 tether has no attachment)")
    changes: dict[str, Any] = {attr: value}
    if attr == "stiffness":
        changes["EA"] = None
    elif attr == "EA":
        changes["stiffness"] = None
    try:
        return dataclasses.replace(t, **changes)
    except ParameterError as err:
        raise ParameterError(field_, err.value, err.expected) from None


def _prefixed(err: ParameterError, prefix: str) -> ParameterError:
    return ParameterError(f"{prefix}.{err.field}", err.value, err.expected)
