"""Parametric families of tethered antennas, and the systems shipped with the package.

One job: named, parametrized systems.  :func:`plate_antenna` builds the configuration the
paper studies (its Figure 1): a thin rectangular plate flying nadir-pointing, one end mass on
the nadir side (P1, +z) and one on the zenith side (P2, -z), each tied to the plate's corners.
:data:`PRESET_FAMILIES` names the families a ``[preset]`` table may use, and
:func:`preset_family` is the one check of a family name; :func:`preset_parameters`,
:func:`preset_table` and :func:`build_preset` serve system files, sweep files and sweeps over
preset parameters alike.  :func:`reference_systems` are the systems of sweeps/systems/.

Examples
--------
>>> s = plate_antenna(length=120.0, width=80.0)
>>> [round(x) for x in s.body.inertia_matrix.diagonal()]
[533333, 1200000, 1733333]
>>> len(s.tethers)
8
"""

from __future__ import annotations

import inspect
import math
import numbers
import textwrap
from collections.abc import Callable, Collection, Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import Any

from ..errors import ConfigError, ParameterError
from .system import MU_EARTH, Orbit, PointMass, RigidBody, Tether, TetheredSystem
from .toml import check_keys
from .values import (
    MAX_MAGNITUDE,
    describe,
    is_vector,
    name_string,
    nonnegative_number,
    positive_number,
    real_number,
)

__all__ = [
    "DEFAULT_FAMILY",
    "EXCLUSIVE_PARAMETERS",
    "PRESET_FAMILIES",
    "build_preset",
    "check_exclusive",
    "plate_antenna",
    "plate_inertia",
    "preset_family",
    "preset_parameters",
    "preset_table",
    "reference_systems",
    "write_reference_systems",
]


def plate_inertia(mass: float, length: float, width: float) -> tuple[float, float, float]:
    """Principal moments [kg m^2] of a thin uniform plate, length along axis 1, width along 2.

    Examples
    --------
    >>> plate_inertia(12.0, 2.0, 1.0)
    (1.0, 4.0, 5.0)
    """
    return (mass * width**2 / 12.0, mass * length**2 / 12.0, mass * (length**2 + width**2) / 12.0)


def _pair(name: str, value: Any, unit: str) -> tuple[float, float]:
    """One positive number for P1 and P2, or a pair (P1, P2), as two floats."""
    expected = f"a positive number [{unit}], or a pair [P1, P2] of them"
    if is_vector(value):
        if len(value) != 2:
            raise ParameterError(name, value, expected)
        return (positive_number(f"{name}[0]", value[0], unit),
                positive_number(f"{name}[1]", value[1], unit))
    if not isinstance(value, numbers.Real) or isinstance(value, bool):
        raise ParameterError(name, value, f"{expected}, not {describe(value)}")
    x = positive_number(name, value, unit)
    return x, x


def _optional(name: str, value: Any, unit: str, check=positive_number) -> float | None:
    return None if value is None else check(name, value, unit)


def _mass_tether_table(spec: Any) -> dict[str, Any]:
    """The ``mass_tether`` parameter: a table with length, stiffness or EA, damping."""
    if not isinstance(spec, Mapping):
        raise ParameterError("mass_tether", spec, "a table with 'length', 'stiffness' or 'EA', "
                             f"'damping', not {describe(spec)}")
    unknown = sorted(str(k) for k in spec if k not in ("length", "stiffness", "EA", "damping"))
    if unknown:
        raise ParameterError("mass_tether", unknown, "keys among length, stiffness, EA, damping")
    if ("stiffness" in spec) == ("EA" in spec):
        raise ParameterError("mass_tether", dict(spec), "exactly one of 'stiffness' [N/m] or "
                             "'EA' [N]")
    return dict(spec)


#: Preset parameters of which one overrides the other when both are given (the second wins:
#: ``EA`` over ``stiffness``, ``stand_off`` over ``tether_length``, ``altitude`` over
#: ``rate``); a [preset] table, or a sweep, gives at most one of each pair.
EXCLUSIVE_PARAMETERS = (("stiffness", "EA"), ("tether_length", "stand_off"),
                        ("rate", "altitude"))


#: :func:`plate_antenna`'s tether length [m] and stiffness [N/m] when none is given.
DEFAULT_TETHER_LENGTH = 300.0
DEFAULT_STIFFNESS = 2.0e4


def plate_antenna(
    length: float = 100.0,
    width: float = 100.0,
    mass: float = 1000.0,
    end_mass: float | Sequence[float] = 200.0,
    tether_length: float | Sequence[float] | None = None,
    stand_off: float | Sequence[float] | None = None,
    stiffness: float | None = None,
    EA: float | None = None,
    damping: float = 200.0,
    attach_fraction: float = 1.0,
    aspect_ratio: float | None = None,
    mass_tether: dict | None = None,
    rate: float | None = None,
    altitude: float | None = None,
    mu: float | None = None,
    name: str = "plate antenna",
    pitch_ratio: float | None = None,
) -> TetheredSystem:
    """A rectangular plate antenna with an end mass on each side tied to its four corners.

    Parameters
    ----------
    length, width : float
        Along-track (axis 1) and cross-track (axis 2) size of the plate [m].
    mass : float
        Plate mass [kg]; the plate is thin and uniform (:func:`plate_inertia`).
    end_mass : float or (float, float)
        Masses of P1 (nadir side) and P2 (zenith side) [kg].
    tether_length : float or (float, float), optional
        Unstrained length of each corner tether of P1 and of P2 [m] (300 m when neither it
        nor ``stand_off`` is given).
    stand_off : float or (float, float), optional
        Instead of ``tether_length`` (not both): the distance from the plate at which P1 and
        P2 should rest [m]; the unstrained lengths are then designed so that they do
        (:func:`gyricstab.analysis.equilibrium.design_lengths`).
    stiffness, EA : float, optional
        Each tether's stiffness k [N/m], or its axial rigidity EA [N] (then k = EA / l);
        one, not both (2x10^4 N/m when neither is given).
    damping : float
        Each tether's damping coefficient [N s/m].
    attach_fraction : float
        Attachment points at ``(+-f L/2, +-f W/2, 0)``, ``0 < f <= 1``: 1 is the corners,
        smaller moves them toward the centre.
    aspect_ratio : float, optional
        Length / width at the same plate area ``length * width`` (overrides both).
    mass_tether : dict, optional
        A P1–P2 tether: keys ``stiffness`` or ``EA``, ``damping`` and (unless ``stand_off`` is
        given, when it is designed) ``length``.
    rate, altitude, mu : float
        The orbit: rate w_c [rad/s] (1 when neither is given: a normalized system), or
        altitude [m] over the Earth (``mu`` [m^3/s^2], the Earth's when not given; only with
        an altitude); not both.
    name : str
    pitch_ratio : float, optional
        The pitch inertia ratio ``k_p = (I1 - I3) / I2`` of the *system* inertia at
        equilibrium, ``0 < k_p < 1`` (the rigid limit's pitch frequency is
        ``sqrt(3 k_p) w_c``).  It replaces the plate's principal moments ``(B1, B2, B3)``
        by a rigid body's: ``B2`` (the plate's pitch moment) is kept, ``B3`` and ``B1`` are
        chosen so that the system has ``I3 = 0.6 (1 - k_p) I2`` and ``I1 = k_p I2 + I3``
        (the end masses' share found from the equilibrium, which the body's moments do not
        move), so ``k3 = (I2 - I1) / I3 = 2/3`` and ``k1 > k3``: the Lagrange region on a
        circular orbit, whatever ``k_p``.  For the rigid limit's (k_p, e) diagram
        (``preset.pitch_ratio`` in a sweep).  The end masses' share must leave the body
        positive moments (light end masses: a body that carries the inertia).

    Returns
    -------
    TetheredSystem

    Examples
    --------
    >>> import gyricstab as gs
    >>> plate = gs.plate_antenna(length=120.0, width=80.0)
    >>> plate.body.inertia_matrix.diagonal().round()
    array([ 533333., 1200000., 1733333.])
    >>> gs.plate_antenna(altitude=500e3, EA=1e5).orbit.mean_motion   # [rad/s]
    0.0011067...
    >>> gs.plate_antenna(stand_off=290.0).tethers[0].length   # designed for the stand-off [m]
    296.257...
    >>> rigid = gs.plate_antenna(end_mass=0.2, stand_off=50.0, stiffness=31.2, damping=0.0,
    ...                          pitch_ratio=0.25)         # light masses: a near-rigid body
    >>> I = gs.equilibrium(rigid).system_inertia.diagonal()
    >>> round(float((I[0] - I[2]) / I[1]), 12), round(float((I[1] - I[0]) / I[2]), 12)
    (0.25, 0.666666666667)
    """
    # every parameter's type and domain first, each by its own name
    length = positive_number("length", length, "m")
    width = positive_number("width", width, "m")
    mass = positive_number("mass", mass, "kg")
    m1, m2 = _pair("end_mass", end_mass, "kg")
    stiffness = _optional("stiffness", stiffness, "N/m")
    EA = _optional("EA", EA, "N")
    damping = nonnegative_number("damping", damping, "N s/m")
    attach_fraction = positive_number("attach_fraction", attach_fraction, "1")
    if attach_fraction > 1.0:  # beyond the plate's corners
        raise ParameterError("attach_fraction", attach_fraction, "0 < f <= 1 (1: the corners "
                             "of the plate; smaller: toward its centre)")
    aspect_ratio = _optional("aspect_ratio", aspect_ratio, "1")
    rate = _optional("rate", rate, "rad/s")
    altitude = _optional("altitude", altitude, "m", nonnegative_number)
    mu_given = mu is not None
    mu = positive_number("mu", MU_EARTH if mu is None else mu, "m^3/s^2")
    if mu_given and altitude is None:  # it would be ignored silently
        raise ParameterError("mu", mu, "no mu without an altitude (it sets the orbit rate "
                             "from the altitude): give altitude too, or leave mu out")
    name = name_string("name", name)
    if pitch_ratio is not None:
        pitch_ratio = real_number("pitch_ratio", pitch_ratio, "0 < k_p < 1")
        if not 0.0 < pitch_ratio < 1.0:
            raise ParameterError("pitch_ratio", pitch_ratio, "0 < k_p < 1")
    if tether_length is None and stand_off is None:
        tether_length = DEFAULT_TETHER_LENGTH
    lengths = None if tether_length is None else _pair("tether_length", tether_length, "m")
    if lengths is not None and stand_off is not None:  # one would be ignored silently
        raise ParameterError("stand_off", stand_off, "no stand_off when tether_length is "
                             "given: give one of tether_length and stand_off, not both")
    if stiffness is not None and EA is not None:  # one would be ignored silently
        raise ParameterError("EA", EA, f"no EA when stiffness = {stiffness!r} N/m is given: "
                             "give one of stiffness and EA, not both")
    if stiffness is None and EA is None:
        stiffness = DEFAULT_STIFFNESS
    if mass_tether is not None:
        mass_tether = _mass_tether_table(mass_tether)
    if aspect_ratio is not None:
        area = length * width
        length, width = math.sqrt(area * aspect_ratio), math.sqrt(area / aspect_ratio)
        if not all(0.0 < x <= MAX_MAGNITUDE for x in (length, width)):
            raise ParameterError("aspect_ratio", aspect_ratio, f"a ratio that gives a plate "
                                 f"length and width in (0, {MAX_MAGNITUDE:g}] m at the area "
                                 f"length * width = {area!r} m^2 (got {length!r} m x "
                                 f"{width!r} m)")
    ax, ay = attach_fraction * length / 2.0, attach_fraction * width / 2.0
    corners = [(sx * ax, sy * ay, 0.0) for sx in (1.0, -1.0) for sy in (1.0, -1.0)]
    r2 = ax * ax + ay * ay
    if stand_off is None:
        l1, l2 = lengths
        h1 = math.sqrt(l1 * l1 - r2) if l1 * l1 > r2 else l1
        h2 = math.sqrt(l2 * l2 - r2) if l2 * l2 > r2 else l2
    else:
        h1, h2 = _pair("stand_off", stand_off, "m")
        # provisional lengths: the design step below replaces them
        l1 = math.sqrt(h1 * h1 + r2)
        l2 = math.sqrt(h2 * h2 + r2)
    tethers = []
    for mass_name, l in (("P1", l1), ("P2", l2)):
        for corner in corners:
            try:
                tethers.append(Tether("body", mass_name, length=l, stiffness=stiffness, EA=EA,
                                      damping=damping, attach=corner))
            except ParameterError as err:  # a derived value (the length, k = EA / l)
                raise ParameterError(
                    f"tethers to {mass_name}", err.value, f"{err.expected} ({err.field} of a "
                    f"corner tether, from the parameters given)") from None
    if mass_tether is not None:
        spec = mass_tether
        ml = spec.get("length", h1 + h2 if stand_off is not None else None)
        if ml is None:
            raise ParameterError("mass_tether.length", None, "an unstrained length [m]")
        try:
            tethers.append(Tether("P1", "P2", length=ml, stiffness=spec.get("stiffness"),
                                  EA=spec.get("EA"), damping=spec.get("damping", 0.0)))
        except ParameterError as err:
            raise ParameterError(f"mass_tether.{err.field}", err.value, err.expected) from None
    if altitude is not None and rate is not None:  # one would be ignored silently
        raise ParameterError("altitude", altitude, f"no altitude when rate = {rate!r} rad/s "
                             "is given: give one of rate and altitude, not both")
    if altitude is None and rate is None:
        rate = 1.0
    orbit = Orbit(rate=rate) if altitude is None else Orbit(altitude=altitude, mu=mu)
    try:
        body = RigidBody(mass, plate_inertia(mass, length, width))
    except ParameterError as err:  # the inertia, derived from mass, length and width
        raise ParameterError("mass, length, width", (mass, length, width),
                             f"a plate whose inertia is {err.expected} ({err.field} = "
                             f"{err.value!r})") from None
    try:
        p1 = PointMass(m1, (0.0, 0.0, h1))
        p2 = PointMass(m2, (0.0, 0.0, -h2))
    except ParameterError as err:  # a starting position derived from the lengths
        raise ParameterError("tether_length", tether_length if stand_off is None else stand_off,
                             f"{err.expected} (the end masses' starting {err.field})") from None
    system = TetheredSystem(orbit=orbit, body=body, p1=p1, p2=p2, tethers=tuple(tethers),
                            name=name)
    if stand_off is not None:
        from ..core.eq53 import design_lengths

        system = design_lengths(system, (0.0, 0.0, h1), (0.0, 0.0, -h2))
    if pitch_ratio is not None:
        system = _with_pitch_ratio(system, pitch_ratio)
    return system


def _with_pitch_ratio(system: TetheredSystem, kp: float) -> TetheredSystem:
    """The body's principal moments set for the system's pitch ratio ``kp`` (plate_antenna's
    ``pitch_ratio``): the end masses' share of the system inertia from the equilibrium
    (nadir-aligned: the body's moments do not move it)."""
    import numpy as np

    from ..core.arrays import SystemArrays
    from ..core.eq53 import solve_equilibrium

    sol = solve_equilibrium(SystemArrays.from_system(system),
                            np.array([system.p1.position, system.p2.position]))
    if not (bool(sol.converged) and bool(sol.taut)):
        raise ParameterError("pitch_ratio", kp, "a design with a taut equilibrium, at which "
                             "the inertia ratio is set (this one has none)")
    B = np.diag(system.body.inertia_matrix)
    share = np.diagonal(sol.inertia_O) - B
    I2 = B[1] + share[1]
    I3 = 0.6 * (1.0 - kp) * I2
    I1 = kp * I2 + I3
    try:
        body = RigidBody(system.body.mass, (float(I1 - share[0]), float(B[1]),
                                            float(I3 - share[2])))
    except ParameterError as err:
        raise ParameterError(
            "pitch_ratio", kp, f"a ratio the body's moments can give with these end masses "
            f"(their share of I1, I2, I3 is {share[0]:.4g}, {share[1]:.4g}, {share[2]:.4g} "
            f"kg m^2 against the plate's B2 = {B[1]:.4g}; the body would need {err.field} "
            f"{err.expected}): lighten the end masses or enlarge the plate") from None
    return system.replace("body.inertia", body.inertia)


def reference_systems() -> dict[str, tuple[str, TetheredSystem]]:
    """The systems shipped in sweeps/systems/, by file stem: (description, system).

    Examples
    --------
    >>> systems = reference_systems()
    >>> list(systems)[:2]
    ['reference-antenna', 'plate-120x80']
    >>> systems["plate-120x80"][1] == plate_antenna(length=120.0, width=80.0,
    ...                                           name="plate 120x80")
    True
    """
    leo = dict(altitude=500e3, EA=1.0e5, damping=5.0)
    return {
        "reference-antenna": (
            "The paper's configuration, normalized (w_c = 1 rad/s): a 100 m x 100 m, 1000 kg "
            "plate, 200 kg end masses on the nadir (P1) and zenith (P2) sides, 300 m tethers "
            "to the corners. I1 = I2, so it has no yaw stiffness: it drifts in yaw.",
            plate_antenna(name="reference antenna"),
        ),
        "plate-120x80": (
            "As the reference antenna but a 120 m along-track x 80 m cross-track plate: "
            "I2 > I1 > I3 (Lagrange region), asymptotically stable.",
            plate_antenna(length=120.0, width=80.0, name="plate 120x80"),
        ),
        "leo-antenna": (
            "The reference antenna in a 500 km circular low Earth orbit (w_c = 1.107e-3 "
            "rad/s), tethers of EA = 1e5 N and 5 N s/m damping. Drifts in yaw.",
            plate_antenna(**leo, name="LEO antenna"),
        ),
        "leo-plate-120x80": (
            "The 120 m x 80 m plate in the 500 km orbit: asymptotically stable, with attitude "
            "damping ratios of order 1e-12 (the tethers barely stretch in orbit).",
            plate_antenna(length=120.0, width=80.0, **leo, name="LEO plate 120x80"),
        ),
        "light-masses": (
            "The 120 m x 80 m plate with 2 kg end masses on 75 m tethers: the masses barely "
            "change the plate's inertia, the nadir axis has the largest moment: unstable.",
            plate_antenna(length=120.0, width=80.0, end_mass=2.0, tether_length=75.0,
                          stiffness=2.0e3, damping=5.0, name="light end masses"),
        ),
        "with-mass-tether": (
            "The 120 m x 80 m plate with a P1-P2 tether as well (lengths designed for a "
            "290 m stand-off on both sides).",
            plate_antenna(length=120.0, width=80.0, stand_off=290.0,
                          mass_tether={"stiffness": 1.0e4, "damping": 100.0},
                          name="plate with P1-P2 tether"),
        ),
    }


def write_reference_systems(directory: str | Path) -> list[Path]:
    """Write the shipped system files into ``directory``; returns the paths written.

    This is ``python -m gyricstab.presets sweeps/systems``, which the files' headers quote.

    Examples
    --------
    >>> import tempfile
    >>> paths = write_reference_systems(tempfile.mkdtemp())
    >>> [p.name for p in paths][:2]
    ['reference-antenna.toml', 'plate-120x80.toml']
    """
    out = []
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    for stem, (text, system) in reference_systems().items():
        path = directory / f"{stem}.toml"
        header = "\n".join(textwrap.wrap(text, 88)) + (
            "\n\nGenerated by `python -m gyricstab.presets sweeps/systems`; SI units, vectors"
            "\nin the body frame F_R (1 along-track, 2 negative orbit normal, 3 nadir)."
        )
        system.to_toml(path, header=header)
        out.append(path)
    return out


# -- preset families: what a [preset] table may name ------------------------------------------

#: The preset families by name: what ``family = "..."`` in a ``[preset]`` table may say.
PRESET_FAMILIES: Mapping[str, Callable[..., TetheredSystem]] = MappingProxyType(
    {"plate_antenna": plate_antenna}
)
#: The family of a sweep file's ``[preset]`` table that names none.
DEFAULT_FAMILY = "plate_antenna"


def preset_family(family: Any, where: str) -> Callable[..., TetheredSystem]:
    """The builder of a preset family: the one check of a family name.

    Parameters
    ----------
    family : object
        The name given (any value: a wrong one is the error).
    where : str
        Names the table in the message (``"[preset]"``, ``"spec.toml [preset]"``).

    Raises
    ------
    ConfigError
        ``family`` is not one of :data:`PRESET_FAMILIES`.

    Examples
    --------
    >>> preset_family("plate_antenna", "[preset]") is plate_antenna
    True
    >>> preset_family("dumbbell", "[preset]")
    Traceback (most recent call last):
    ...
    gyricstab.errors.ConfigError: [preset]: unknown family 'dumbbell'; expected 'plate_antenna'
    """
    if not isinstance(family, str) or family not in PRESET_FAMILIES:
        expected = " or ".join(repr(name) for name in PRESET_FAMILIES)
        raise ConfigError(f"{where}: unknown family {family!r}; expected {expected}")
    return PRESET_FAMILIES[family]


def preset_parameters(family: str = DEFAULT_FAMILY) -> dict[str, Any]:
    """The parameters of a preset family, with their defaults, in signature order.

    Examples
    --------
    >>> params = preset_parameters()
    >>> list(params)[:3], params["tether_length"], params["rate"]
    (['length', 'width', 'mass'], 300.0, 1.0)
    """
    builder = preset_family(family, "preset")
    params = {k: p.default for k, p in inspect.signature(builder).parameters.items()}
    if builder is plate_antenna:  # None in the signature (to refuse a conflicting pair)
        params.update(rate=1.0, tether_length=DEFAULT_TETHER_LENGTH,  # the base to scale
                      stiffness=DEFAULT_STIFFNESS, mu=MU_EARTH)
    return params


def preset_table(table: Any, where: str) -> dict[str, Any]:
    """Check a sweep's ``[preset]`` table; returns a copy of its parameters with ``family``.

    ``family`` may be left out (:data:`DEFAULT_FAMILY`).  The family is checked first, then
    every key against the family's parameters; the values are checked when the system is
    built (:func:`build_preset`).

    Raises
    ------
    ConfigError
        Not a table, an unknown family, an unknown key, two parameters of which one would
        override the other (:func:`check_exclusive`).

    Examples
    --------
    >>> preset_table({"length": 120.0}, "s.toml [preset]")
    {'length': 120.0, 'family': 'plate_antenna'}
    >>> preset_table({"lenght": 120.0}, "[preset]")
    Traceback (most recent call last):
    ...
    gyricstab.errors.ConfigError: [preset]: unknown key 'lenght' (did you mean 'length'?); ...
    """
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: expected a table")
    params = dict(table)
    family = params.get("family", DEFAULT_FAMILY)
    preset_family(family, where)
    check_keys(params, set(preset_parameters(family)) | {"family"}, where)
    check_exclusive(params, where)
    params["family"] = family
    return params


def check_exclusive(given: Collection[str], where: str) -> None:
    """Refuse two parameters of which one would override the other (:data:`EXCLUSIVE_PARAMETERS`).

    ``given`` are the parameter names given (a table's keys, with a sweep's preset axes).

    Raises
    ------
    ConfigError
        Both of a pair are given: the one overridden would be ignored silently.

    Examples
    --------
    >>> check_exclusive({"stiffness": 2e4, "EA": 1e5}, "[preset]")
    Traceback (most recent call last):
    ...
    gyricstab.errors.ConfigError: [preset]: give one of 'stiffness' and 'EA', not both ('EA' ...
    """
    for first, second in EXCLUSIVE_PARAMETERS:
        if first in given and second in given:
            raise ConfigError(f"{where}: give one of {first!r} and {second!r}, not both "
                              f"({second!r} would override {first!r})")


def build_preset(params: Mapping[str, Any], where: str = "preset") -> TetheredSystem:
    """The system of preset parameters (with ``family``, or of :data:`DEFAULT_FAMILY`).

    Parameters
    ----------
    params : mapping
        The family's keyword arguments, and optionally ``family``.
    where : str
        Prefixes the field of a :class:`~gyricstab.errors.ParameterError`
        (``preset.length``), and names the table (``[preset]``) in a
        :class:`~gyricstab.errors.ConfigError`.

    Raises
    ------
    ConfigError
        An unknown family; a parameter the family does not take or a value of the wrong kind
        (the builder's TypeError).
    ParameterError
        A value outside its domain.

    Examples
    --------
    >>> build_preset({"family": "plate_antenna", "length": 120.0, "width": 80.0}).body.mass
    1000.0
    >>> build_preset({"length": -1.0})
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: preset.length = -1.0: expected a positive number [m]
    """
    params = dict(params)
    builder = preset_family(params.pop("family", DEFAULT_FAMILY), f"[{where}]")
    try:
        return builder(**params)
    except ParameterError as err:
        raise ParameterError(f"{where}.{err.field}", err.value, err.expected) from None
    except TypeError as err:  # a value of the wrong kind
        raise ConfigError(f"[{where}]: {err}") from None
