"""The scalar parameters of a system that boundaries and margins move.

One job: turn a parameter path (:mod:`gyricstab.model.paths`) or one of the derived names
(``P1-tethers.length``, ``body.I3``, ...) into a :class:`Parameter` (its name, its design
value, and ``value -> system``), and list the parameters :func:`~gyricstab.margins`
examines by default.

Examples
--------
>>> from gyricstab.model.presets import plate_antenna
>>> p = parameter(plate_antenna(), "tethers.length", relative=True)
>>> p.name, p.value, p.relative
('tethers.length', 1.0, True)
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field

from ..errors import ParameterError
from ..model import paths
from ..model.system import TetheredSystem

__all__ = ["Parameter", "margin_parameters", "parameter"]


@dataclass(frozen=True)
class Parameter:
    """One scalar parameter of a system: its name, its design value, and how to set it.

    Made by :func:`parameter` (from a parameter path or one of the derived names) or by
    hand, for any parametrization ``value -> system``.

    Attributes
    ----------
    name : str
        The column name of the parameter in tables.
    value : float
        Its value in the design (1.0 for a factor; nan when the design has none, e.g.
        ``orbit.rate`` of an orbit given by its altitude).
    build : callable
        ``build(v)`` returns the system (or a model) with the parameter set to ``v``.
    relative : bool
        ``v`` is a factor on the design's own value(s) (tether groups, ``relative=True``).
    base : float or None
        For a factor, the design's common value when it is one number (critical values are
        then also given as ``factor * base``), else None.
    unit : str

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> p = Parameter("end masses", 200.0,
    ...               lambda v: plate_antenna(length=120.0, width=80.0, end_mass=v), unit="kg")
    >>> p.build(250.0).p1.mass
    250.0
    """

    name: str
    value: float
    build: Callable[[float], object] = field(repr=False, compare=False)
    relative: bool = False
    base: float | None = None
    unit: str = ""

    def physical(self, v: float) -> float:
        """The parameter's own value at ``v`` (``v * base`` for a factor; nan if unknown).

        Examples
        --------
        >>> Parameter("k", 1.0, lambda v: v, relative=True, base=2e4).physical(1.5)
        30000.0
        """
        if not self.relative:
            return float(v)
        return float(v) * self.base if self.base is not None else float("nan")


_GROUP_RE = re.compile(r"^(P1|P2)-tethers\.(length|stiffness|k|EA|damping)$")
_INERTIA_RE = re.compile(r"^body\.I([123])$")
_UNITS = {"length": "m", "stiffness": "N/m", "k": "N/m", "EA": "N", "damping": "N s/m",
          "rate": "rad/s", "altitude": "m", "mass": "kg", "mu": "m^3/s^2", "radius": "m"}


def _number(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def parameter(system: TetheredSystem, name, relative: bool = False) -> Parameter:
    """The :class:`Parameter` ``name`` of ``system``.

    ``name`` is a scalar parameter path of :mod:`gyricstab.model.paths` (``orbit.rate``,
    ``masses.P1.mass``, ``tethers[2].length``, ``tethers.stiffness`` (every tether), ...), or
    one of the derived names

    * ``P1-tethers.<field>``, ``P2-tethers.<field>``: the body tethers holding P1 (P2), with
      ``<field>`` one of ``length``, ``stiffness``, ``EA``, ``damping``;
    * ``body.I1``, ``body.I2``, ``body.I3``: a diagonal entry of the body's inertia in F_R.

    A :class:`Parameter` is returned as it is.

    Parameters
    ----------
    system : TetheredSystem
    name : str or Parameter
    relative : bool
        The value is a factor on the design's value(s) (each tether of a selection keeps its
        own value times the factor).  Without it, a selection of tethers whose values differ
        is an error (one value would replace them all).

    Raises
    ------
    ParameterError
        An unknown path (its field is ``path``), a parameter that is not one number (an
        attachment point, a position, the inertia matrix, the name), or a selection with
        different values without ``relative``.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> s = plate_antenna(tether_length=(300.0, 250.0))
    >>> p = parameter(s, "P2-tethers.length")
    >>> p.value, p.unit, p.build(260.0).tethers[4].length
    (250.0, 'm', 260.0)
    >>> q = parameter(s, "tethers.length", relative=True)
    >>> q.value, [t.length for t in q.build(1.1).tethers][::4]
    (1.0, [330.0..., 275.0...])
    >>> parameter(s, "tethers.attach")
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: tethers.attach = [...]: expected a numeric parameter ...
    """
    if isinstance(name, Parameter):
        return name
    if not isinstance(name, str):
        raise ParameterError("path", name, "a parameter path such as 'orbit.rate'")
    m = _GROUP_RE.match(name)
    if m:
        mass, fld = m.group(1), m.group(2)
        idx = tuple(i for i, t in enumerate(system.tethers)
                    if t.is_body_tether and t.mass_index == (0 if mass == "P1" else 1))
        if not idx:
            raise ParameterError(name, None, f"a system with body tethers holding {mass}")
        base = [paths.get_value(system, f"tethers[{i}].{fld}") for i in idx]
        return _selection(system, name, idx, "stiffness" if fld == "k" else fld, base,
                          relative)
    m = _INERTIA_RE.match(name)
    if m:
        k = int(m.group(1)) - 1
        inertia = system.body.inertia_matrix

        def build_inertia(v, _k=k, _base=inertia):
            new = _base.copy()
            new[_k, _k] = _base[_k, _k] * v if relative else v
            return paths.replace_value(system, "body.inertia", new.tolist())

        base = float(inertia[k, k])
        return Parameter(name, 1.0 if relative else base, build_inertia, relative,
                         base if relative else None, "kg m^2")
    p = paths.parse_path(system, name)  # an unknown path raises here
    base = paths.get_value(system, name)
    unit = _UNITS.get(p.field, "")
    if p.selection:
        return _selection(system, name, p.tethers, p.field, base, relative)
    if base is not None and not _number(base):
        raise ParameterError(name, base, "a numeric parameter (one number)")
    if relative:
        if base is None:
            raise ParameterError(name, None, "a base value to scale (relative=True)")
        return Parameter(name, 1.0, lambda v: paths.scale_value(system, name, v), True,
                         float(base), unit)
    return Parameter(name, float("nan") if base is None else float(base),
                     lambda v: paths.replace_value(system, name, float(v)), False, None, unit)


def _selection(system, name, idx, fld, base, relative) -> Parameter:
    if fld not in paths.TETHER_FIELDS or fld == "attach":
        raise ParameterError(name, base, "a numeric parameter (length, stiffness, EA or "
                             "damping of the tethers)")
    unit = _UNITS.get(fld, "")
    numeric = [b for b in base if b is not None]
    if any(not _number(b) for b in numeric):
        raise ParameterError(name, base, "a numeric parameter (length, stiffness, EA or "
                             "damping of the tethers)")
    uniform = len(numeric) == len(base) and len(set(numeric)) == 1
    if relative:
        if len(numeric) != len(base):
            raise ParameterError(name, base, "a base value of every tether to scale")
        return Parameter(
            name, 1.0,
            lambda v: paths.replace_tethers(system, idx, fld, [b * v for b in base]),
            True, float(numeric[0]) if uniform else None, unit)
    if not uniform and numeric:
        raise ParameterError(name, base, "one common value of the selected tethers (or "
                             "relative=True, to scale each tether's own value)")
    value = float(numeric[0]) if uniform else float("nan")
    return Parameter(name, value,
                     lambda v: paths.replace_tethers(system, idx, fld, [float(v)] * len(idx)),
                     False, None, unit)


def margin_parameters(system: TetheredSystem) -> list[Parameter]:
    """The parameters :func:`~gyricstab.margins` examines by default, as factors.

    Each tether group's ``stiffness``, ``length`` and ``damping`` (``P1-tethers``,
    ``P2-tethers``, and ``tether_P1P2`` when there is one; damping only where it is not
    zero), the end masses, the body's principal moments ``body.I1..3`` and the orbit
    (``orbit.rate``, or ``orbit.altitude`` when the orbit is given by it); every one
    ``relative`` (a factor on the design's value, 1 at the design).

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> [p.name for p in margin_parameters(plate_antenna())][:4]
    ['P1-tethers.stiffness', 'P1-tethers.length', 'P1-tethers.damping', 'P2-tethers.stiffness']
    >>> [p.name for p in margin_parameters(plate_antenna())][6:]
    ['masses.P1.mass', 'masses.P2.mass', 'body.I1', 'body.I2', 'body.I3', 'orbit.rate']
    """
    names = []
    for group in ("P1-tethers", "P2-tethers", "tether_P1P2"):
        if group == "tether_P1P2":
            held = [system.mass_tether] if system.mass_tether is not None else []
        else:
            held = [t for t in system.tethers
                    if t.is_body_tether and group[:2] == f"P{t.mass_index + 1}"]
        if not held:
            continue
        names += [f"{group}.stiffness", f"{group}.length"]
        if any(t.damping for t in held):
            names.append(f"{group}.damping")
    names += ["masses.P1.mass", "masses.P2.mass", "body.I1", "body.I2", "body.I3"]
    names.append("orbit.rate" if system.orbit.rate is not None else "orbit.altitude")
    return [parameter(system, n, relative=True) for n in names]
