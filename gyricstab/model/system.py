"""The configuration of a tethered antenna: orbit, rigid body, end masses and tethers.

One job: the frozen dataclasses that describe a system, and their validation.  All classes
here hold plain floats and tuples, validated on construction: a bad value raises
:class:`~gyricstab.errors.ParameterError` naming the field and showing the value.
:meth:`TetheredSystem.get` and :meth:`TetheredSystem.replace` speak the parameter-path
language of :mod:`gyricstab.model.paths`, and :meth:`TetheredSystem.to_toml` writes the
file that :mod:`gyricstab.model.io` reads.

Units are SI (kg, m, s, N, rad).  Vectors and the inertia matrix are resolved in the body
frame F_R (axis 1 along-track, axis 2 negative orbit normal, axis 3 nadir at equilibrium).
Every number is checked by :mod:`gyricstab.model.values`: a real number (not a boolean, not a
string), finite, of magnitude at most :data:`~gyricstab.model.values.MAX_MAGNITUDE`; so are the
quantities derived on construction (a tether's k = EA / l, an orbit's mean motion).

Examples
--------
>>> from gyricstab.model.system import Orbit, RigidBody, PointMass, Tether, TetheredSystem
>>> system = TetheredSystem(
...     orbit=Orbit(rate=1.0),
...     body=RigidBody(mass=1000.0, inertia=((1e5, 0, 0), (0, 2e5, 0), (0, 0, 2.5e5))),
...     p1=PointMass(200.0, (0.0, 0.0, 300.0)),
...     p2=PointMass(200.0, (0.0, 0.0, -300.0)),
...     tethers=(Tether("body", "P1", length=299.0, stiffness=2e4, attach=(0.0, 0.0, 0.0)),
...              Tether("body", "P2", length=299.0, stiffness=2e4, attach=(0.0, 0.0, 0.0))),
... )
>>> system.total_mass
1400.0
>>> system.replace("tethers.stiffness", 3e4).tethers[1].k
30000.0
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ParameterError
from . import paths
from .tables import system_toml, write_system
from .values import (
    MAX_MAGNITUDE,
    describe,
    is_vector,
    name_string,
    nonnegative_number,
    positive_number,
    real_number,
    tether_name,
    vector3,
)

__all__ = [
    "MU_EARTH",
    "R_EARTH",
    "Orbit",
    "PointMass",
    "RigidBody",
    "Tether",
    "TetheredSystem",
    "require_system",
]

#: Earth's gravitational parameter [m^3/s^2] (EGM2008 / WGS-84 value).
MU_EARTH = 3.986004418e14
#: Earth's equatorial radius [m] (WGS-84).
R_EARTH = 6378137.0

_MASS_NAMES = ("P1", "P2")
_NODE_NAMES = ("body", *_MASS_NAMES)


@dataclass(frozen=True)
class Orbit:
    """The orbit of the system's mass centre.

    Give either the mean orbit rate ``rate`` (w_c [rad/s]) or the ``altitude`` [m] above a
    primary of radius ``radius`` [m] and gravitational parameter ``mu`` [m^3/s^2] (default:
    the Earth).  The linear model (Eq. 54) is for a circular orbit; ``eccentricity`` is used
    only by the nonlinear equations and the Floquet analysis, where ``rate`` is the mean
    motion and ``altitude`` the *perigee* altitude: the semi-major axis is
    ``a = (radius + altitude) / (1 - e)`` and the mean motion ``sqrt(mu / a^3)`` (so the
    periapsis, ``radius + altitude``, is held when only ``eccentricity`` changes).

    Examples
    --------
    >>> round(Orbit(altitude=500e3).mean_motion, 7)
    0.0011068
    >>> Orbit(rate=1.0).period == 2 * math.pi
    True
    >>> round(Orbit(altitude=500e3, eccentricity=0.1).semi_major_axis)   # [m]
    7642374
    """

    rate: float | None = None
    altitude: float | None = None
    mu: float = MU_EARTH
    radius: float = R_EARTH
    eccentricity: float = 0.0

    def __post_init__(self) -> None:
        if (self.rate is None) == (self.altitude is None):
            raise ParameterError(
                "rate, altitude", {"rate": self.rate, "altitude": self.altitude},
                "exactly one of 'rate' [rad/s] or 'altitude' [m]",
            )
        if self.rate is not None:
            object.__setattr__(self, "rate", positive_number("rate", self.rate, "rad/s"))
        else:
            object.__setattr__(self, "altitude",
                               nonnegative_number("altitude", self.altitude, "m"))
        object.__setattr__(self, "mu", positive_number("mu", self.mu, "m^3/s^2"))
        object.__setattr__(self, "radius", positive_number("radius", self.radius, "m"))
        e = real_number("eccentricity", self.eccentricity, "0 <= e < 1 (a closed orbit)")
        if not 0.0 <= e < 1.0:
            raise ParameterError("eccentricity", self.eccentricity, "0 <= e < 1 (a closed orbit)")
        object.__setattr__(self, "eccentricity", e)
        if self.altitude is not None:
            # the mean motion of tiny mu over a huge orbit underflows to 0 (no period)
            w = self.mean_motion
            if not (w > 0.0 and math.isfinite(2.0 * math.pi / w)):
                raise ParameterError(
                    "altitude", self.altitude, f"an orbit with a positive mean motion "
                    f"sqrt(mu / (radius + altitude)^3) (got {w!r} rad/s with mu = {self.mu!r})"
                )
        elif not math.isfinite(2.0 * math.pi / self.rate):
            raise ParameterError("rate", self.rate, "a rate whose period 2 pi / rate is finite")

    @property
    def mean_motion(self) -> float:
        """w_c [rad/s]: the orbit rate (mean motion of an eccentric orbit)."""
        if self.rate is not None:
            return self.rate
        a = self.semi_major_axis
        return math.sqrt(self.mu / a**3)

    @property
    def semi_major_axis(self) -> float | None:
        """``a = (radius + altitude) / (1 - e)`` [m] (the altitude is the perigee's); None
        for an orbit given by its rate."""
        if self.altitude is None:
            return None
        return (self.radius + self.altitude) / (1.0 - self.eccentricity)

    # The name used throughout the paper and the package.
    @property
    def w_c(self) -> float:
        """Alias of :attr:`mean_motion`."""
        return self.mean_motion

    @property
    def period(self) -> float:
        """Orbit period [s]."""
        return 2.0 * math.pi / self.mean_motion


def _inertia_matrix(field_: str, value: Any) -> tuple[tuple[float, ...], ...]:
    shape = "a 3x3 matrix (or 3 principal moments) [kg m^2]"
    if not is_vector(value):
        raise ParameterError(field_, value, f"{shape}, not {describe(value)}")
    rows = list(value)
    if len(rows) == 3 and not any(is_vector(r) for r in rows):  # 3 principal moments
        arr = np.diag([real_number(f"{field_}[{i}]", v, "a number [kg m^2]")
                       for i, v in enumerate(rows)])
    elif len(rows) == 3 and all(is_vector(r) and len(r) == 3 for r in rows):
        arr = np.array([[real_number(f"{field_}[{i}][{j}]", v, "a number [kg m^2]")
                         for j, v in enumerate(r)] for i, r in enumerate(rows)])
    else:
        raise ParameterError(field_, value, shape)
    scale = np.max(np.abs(arr))
    asym = np.max(np.abs(arr - arr.T))
    if asym > 1e-9 * scale:
        raise ParameterError(
            field_, arr.tolist(), f"a symmetric matrix (|I - I^T| = {asym:.3g} > 1e-9 |I|)"
        )
    arr = 0.5 * (arr + arr.T)
    moments = np.linalg.eigvalsh(arr)
    if moments[0] <= 0.0:
        raise ParameterError(
            field_, arr.tolist(), f"a positive-definite matrix (smallest principal moment "
            f"{moments[0]:.6g} kg m^2)"
        )
    # Triangle inequality of a real mass distribution: each moment <= sum of the other two.
    # A thin plate sits on the boundary (I3 = I1 + I2), and inputs are often rounded, so allow
    # a relative slack of 1e-6.
    excess = moments[2] - moments[0] - moments[1]
    if excess > 1e-6 * moments[2]:
        raise ParameterError(
            field_, arr.tolist(), f"principal moments obeying the triangle inequality "
            f"(I_max = {moments[2]:.6g} > I_a + I_b = {moments[0] + moments[1]:.6g})"
        )
    return tuple(tuple(float(x) for x in row) for row in arr)


@dataclass(frozen=True)
class RigidBody:
    """The antenna body R: its mass [kg] and centroidal inertia [kg m^2] in F_R.

    ``inertia`` is a 3x3 symmetric positive-definite matrix, or its three principal moments.

    Examples
    --------
    >>> RigidBody(1000.0, (1.0, 2.0, 3.0)).inertia_matrix.diagonal().tolist()
    [1.0, 2.0, 3.0]
    """

    mass: float
    inertia: tuple[tuple[float, ...], ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", positive_number("mass", self.mass, "kg"))
        object.__setattr__(self, "inertia", _inertia_matrix("inertia", self.inertia))

    @property
    def inertia_matrix(self) -> np.ndarray:
        """The centroidal inertia [kg m^2] as a 3x3 array."""
        return np.array(self.inertia)


@dataclass(frozen=True)
class PointMass:
    """A tethered end mass: its mass [kg] and a starting guess of its position [m, F_R].

    The position is only where the equilibrium search starts: the equilibrium position is
    solved for (:func:`gyricstab.analysis.equilibrium.equilibrium`).

    Examples
    --------
    >>> from gyricstab import PointMass
    >>> PointMass(200.0, (0, 0, 290))
    PointMass(mass=200.0, position=(0.0, 0.0, 290.0))
    >>> PointMass(-1.0, (0, 0, 290))
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: mass = -1.0: expected a positive number [kg]
    """

    mass: float
    position: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", positive_number("mass", self.mass, "kg"))
        object.__setattr__(self, "position", vector3("position", self.position))


@dataclass(frozen=True)
class Tether:
    """A massless, tension-only, viscoelastic tether.

    Parameters
    ----------
    start, end : {"body", "P1", "P2"}
        What it connects (TOML keys ``from`` and ``to``).  A body tether connects the body to
        one end mass; at most one tether connects P1 and P2.
    length : float
        Unstrained length l [m].
    stiffness : float, optional
        Longitudinal stiffness k [N/m].  Give exactly one of ``stiffness`` and ``EA``.
    EA : float, optional
        Axial rigidity [N]; then k = EA / l.
    damping : float
        Stretch-rate coefficient d [N s/m]; tension T = k (s - l) + d s' while >= 0.
    attach : 3 floats, optional
        Attachment point on the body [m, F_R]; required for (and only for) body tethers.
    name : str, optional
        A label used in tables; default ``"body-P1#0"`` style, numbered per end mass.

    Examples
    --------
    >>> from gyricstab import Tether
    >>> t = Tether("body", "P1", length=300.0, EA=6e6, damping=200.0, attach=(50.0, 50.0, 0.0))
    >>> t.k, t.is_body_tether, t.mass_index      # k = EA / l [N/m]; holds P1
    (20000.0, True, 0)
    """

    start: str
    end: str
    length: float
    stiffness: float | None = None
    EA: float | None = None
    damping: float = 0.0
    attach: tuple[float, float, float] | None = None
    name: str | None = None

    def __post_init__(self) -> None:
        for key in ("start", "end"):
            v = getattr(self, key)
            if not isinstance(v, str) or v not in _NODE_NAMES:
                raise ParameterError(
                    "from" if key == "start" else "to", v, "one of 'body', 'P1', 'P2'"
                )
        if self.start == self.end:
            raise ParameterError("to", self.end, f"a node other than 'from' ({self.start!r}): "
                                 "a tether cannot connect a node to itself")
        object.__setattr__(self, "length", positive_number("length", self.length, "m"))
        if (self.stiffness is None) == (self.EA is None):
            raise ParameterError(
                "stiffness", {"stiffness": self.stiffness, "EA": self.EA},
                "exactly one of 'stiffness' [N/m] or 'EA' [N]",
            )
        if self.stiffness is not None:
            object.__setattr__(self, "stiffness",
                               positive_number("stiffness", self.stiffness, "N/m"))
        else:
            object.__setattr__(self, "EA", positive_number("EA", self.EA, "N"))
            k = self.EA / self.length
            if not 0.0 < k <= MAX_MAGNITUDE:
                raise ParameterError(
                    "EA", self.EA, f"a stiffness k = EA / length in (0, {MAX_MAGNITUDE:g}] N/m "
                    f"(got {k!r} N/m with length = {self.length!r} m)"
                )
        object.__setattr__(self, "damping",
                           nonnegative_number("damping", self.damping, "N s/m"))
        if self.name is not None:
            object.__setattr__(self, "name", tether_name("name", self.name))
        if self.is_body_tether:
            if self.attach is None:
                raise ParameterError("attach", None, "a body attachment point [m, F_R] for a "
                                     "tether from the body")
            object.__setattr__(self, "attach", vector3("attach", self.attach))
        elif self.attach is not None:
            raise ParameterError("attach", self.attach, "no attachment point for the P1-P2 "
                                 "tether (it connects two point masses)")

    @property
    def is_body_tether(self) -> bool:
        """True for a body–end-mass tether, False for the P1–P2 tether."""
        return "body" in (self.start, self.end)

    @property
    def mass_index(self) -> int:
        """For a body tether, the end mass it holds (0 for P1, 1 for P2)."""
        other = self.end if self.start == "body" else self.start
        return _MASS_NAMES.index(other)

    @property
    def k(self) -> float:
        """Stiffness k [N/m] (EA / l when given as EA)."""
        return self.stiffness if self.stiffness is not None else self.EA / self.length


@dataclass(frozen=True)
class TetheredSystem:
    """The whole configuration: orbit, body, end masses P1 and P2, tethers.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> s = plate_antenna()
    >>> [t.name for t in s.tethers][:2]
    ['body-P1#0', 'body-P1#1']
    >>> s.replace("orbit.rate", 2.0).orbit.rate
    2.0
    """

    orbit: Orbit
    body: RigidBody
    p1: PointMass
    p2: PointMass
    tethers: tuple[Tether, ...] = field(default_factory=tuple)
    name: str = ""

    def __post_init__(self) -> None:
        for key, kind in (("orbit", Orbit), ("body", RigidBody), ("p1", PointMass),
                          ("p2", PointMass)):
            if not isinstance(getattr(self, key), kind):
                where = {"p1": "masses.P1", "p2": "masses.P2"}.get(key, key)
                raise ParameterError(where, getattr(self, key), f"a {kind.__name__}")
        if not is_vector(self.tethers):
            raise ParameterError("tethers", self.tethers,
                                 f"a list of Tether objects, not {describe(self.tethers)}")
        object.__setattr__(self, "name", name_string("name", self.name))
        tethers = tuple(self.tethers)
        object.__setattr__(self, "tethers", tethers)
        named = []
        count = {"P1": 0, "P2": 0, "P1-P2": 0}
        for i, t in enumerate(tethers):
            if not isinstance(t, Tether):
                raise ParameterError(f"tethers[{i}]", t, "a Tether")
            key = _MASS_NAMES[t.mass_index] if t.is_body_tether else "P1-P2"
            label = f"body-{key}#{count[key]}" if t.is_body_tether else "P1-P2"
            count[key] += 1
            if t.name is None:
                t = dataclasses.replace(t, name=label)
            if t.is_body_tether:
                guess = (self.p1, self.p2)[t.mass_index].position
                apart = max(abs(g - a) for g, a in zip(guess, t.attach, strict=True))
                if apart <= 1e-9 * (1.0 + max(abs(g) for g in guess)):
                    raise ParameterError(
                        f"tethers[{i}].attach", list(t.attach),
                        f"a point apart from {key}'s position {list(guess)} (a tether of zero "
                        "span has no direction)",
                    )
            named.append(t)
        if count["P1-P2"] > 1:
            raise ParameterError("tethers", count["P1-P2"], "at most one P1-P2 tether")
        names = [t.name for t in named]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ParameterError("tethers.name", sorted(dup), "unique tether names")
        object.__setattr__(self, "tethers", tuple(named))
        if max(abs(a - b) for a, b in zip(self.p1.position, self.p2.position, strict=True)) <= 1e-9:
            raise ParameterError("masses.P2.position", list(self.p2.position),
                                 "a point apart from P1's position")

    # -- derived quantities -------------------------------------------------------------
    @property
    def masses(self) -> dict[str, PointMass]:
        """The end masses by name."""
        return {"P1": self.p1, "P2": self.p2}

    @property
    def total_mass(self) -> float:
        """m_T = m_R + m_1 + m_2 [kg]."""
        return self.body.mass + self.p1.mass + self.p2.mass

    @property
    def reduced_masses(self) -> np.ndarray:
        """The 2x2 matrix mu_ij = m_i (delta_ij - m_j / m_T) [kg] of Eq. 7."""
        m = np.array([self.p1.mass, self.p2.mass])
        return np.diag(m) - np.outer(m, m) / self.total_mass

    @property
    def body_tethers(self) -> tuple[Tether, ...]:
        """The body–end-mass tethers, in order."""
        return tuple(t for t in self.tethers if t.is_body_tether)

    @property
    def mass_tether(self) -> Tether | None:
        """The P1–P2 tether, if any."""
        return next((t for t in self.tethers if not t.is_body_tether), None)

    def to_toml(self, path=None, header: str | None = None) -> str | None:
        """This system as TOML that :func:`gyricstab.load_system` reads back exactly: the
        text, or written to ``path``.

        ``header`` is written as comment lines at the top; a file is replaced atomically
        (:func:`gyricstab.model.tables.write_system`).

        Parameters
        ----------
        path : str or os.PathLike, optional
            The file to write: a new or existing file (not a directory) in an existing
            folder.
        header : str, optional

        Returns
        -------
        str or None
            The text when no ``path`` is given; else None (the file is written).

        Raises
        ------
        ParameterError
            ``path`` is not a file path, is a directory, is in a folder that does not
            exist, or cannot be written (the message names the path and says why).

        Examples
        --------
        >>> import tempfile, pathlib
        >>> from gyricstab.model.presets import plate_antenna
        >>> plate_antenna().to_toml().splitlines()[:4]
        ['name = "plate antenna"', '', '[orbit]', 'rate = 1']
        >>> path = pathlib.Path(tempfile.mkdtemp()) / "antenna.toml"
        >>> plate_antenna().to_toml(path)
        >>> path.read_text() == plate_antenna().to_toml()
        True
        """
        if path is None:
            return system_toml(self, header)
        import os

        from .files import check_path

        check_path(path)
        where = os.path.dirname(os.fspath(path)) or os.curdir
        if os.path.isdir(path):
            raise ParameterError("path", str(path), "a file to write, not a directory")
        if not os.path.isdir(where):
            raise ParameterError("path", str(path), f"a file in an existing folder "
                                 f"({where!r} is not a folder)")
        try:
            write_system(self, path, header=header)
        except OSError as err:
            raise ParameterError("path", str(path), f"a file the system can write "
                                 f"({err.strerror or err})") from None
        return None

    # -- parameter paths (the language is gyricstab.model.paths) --------------------------
    def get(self, path: str) -> Any:
        """The value at a parameter path such as ``"tethers[2].length"`` (see :meth:`replace`).

        For a path over the body tethers (``"tethers.stiffness"``) the values are returned as
        a list, one per body tether.  See :func:`gyricstab.model.paths.get_value`.

        Examples
        --------
        >>> from gyricstab.model.presets import plate_antenna
        >>> plate_antenna().get("tethers[body-P2#0].length")
        300.0
        """
        return paths.get_value(self, path)

    def replace(self, path: str, value: Any) -> TetheredSystem:
        """A copy with the parameter at ``path`` set to ``value``.

        Paths: ``orbit.rate``, ``orbit.altitude``, ``orbit.eccentricity``, ``body.mass``,
        ``body.inertia``, ``masses.P1.mass``, ``masses.P2.position``, ``tethers.stiffness``
        (the body tethers), ``tethers.EA``, ``tethers.length``, ``tethers.damping``,
        ``tethers[3].length`` (one, by index), ``tethers[body-P1#0].damping`` (by name),
        ``tether_P1P2.stiffness`` (the P1–P2 tether).  Setting ``stiffness`` on a tether given
        by ``EA`` (or the converse) switches it to the new kind.  See
        :mod:`gyricstab.model.paths`.

        Raises
        ------
        ParameterError
            For an unknown path, or a value outside the parameter's domain.

        Examples
        --------
        >>> from gyricstab.model.presets import plate_antenna
        >>> plate_antenna().replace("masses.P1.mass", 250.0).p1.mass
        250.0
        """
        return paths.replace_value(self, path, value)


def require_system(value: Any, name: str = "system") -> TetheredSystem:
    """``value`` if it is a :class:`TetheredSystem`; otherwise a :class:`ParameterError`
    saying what was given and how to get a system.

    Examples
    --------
    >>> require_system(None)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: system = None: expected a TetheredSystem (from ...)
    """
    if isinstance(value, TetheredSystem):
        return value
    shown = value if value is None or isinstance(value, (int, float, str)) else \
        f"<{type(value).__name__}>"
    raise ParameterError(name, shown, "a TetheredSystem (from gs.load_system(path) or "
                         "gs.plate_antenna(...))")
