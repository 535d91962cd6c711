"""Parametric families of tethered antennas.

:func:`plate_antenna` builds the configuration the paper studies (its Figure 1): a thin
rectangular plate flying nadir-pointing, one end mass on the nadir side (P1, +z) and one on
the zenith side (P2, -z), each tied to the plate's corners.

Examples
--------
>>> s = plate_antenna(length=120.0, width=80.0)
>>> [round(x) for x in s.body.inertia_matrix.diagonal()]
[533333, 1200000, 1733333]
>>> len(s.tethers)
8
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..errors import ParameterError
from .system import MU_EARTH, Orbit, PointMass, RigidBody, Tether, TetheredSystem

__all__ = ["plate_antenna", "plate_inertia"]


def plate_inertia(mass: float, length: float, width: float) -> tuple[float, float, float]:
    """Principal moments [kg m^2] of a thin uniform plate, length along axis 1, width along 2.

    Examples
    --------
    >>> plate_inertia(12.0, 2.0, 1.0)
    (1.0, 4.0, 5.0)
    """
    return (mass * width**2 / 12.0, mass * length**2 / 12.0, mass * (length**2 + width**2) / 12.0)


def _pair(name: str, value) -> tuple[float, float]:
    if isinstance(value, Sequence) and not isinstance(value, str):
        if len(value) != 2:
            raise ParameterError(name, value, "one number, or a pair (P1, P2)")
        return float(value[0]), float(value[1])
    return float(value), float(value)


def plate_antenna(
    length: float = 100.0,
    width: float = 100.0,
    mass: float = 1000.0,
    end_mass: float | Sequence[float] = 200.0,
    tether_length: float | Sequence[float] | None = 300.0,
    stand_off: float | Sequence[float] | None = None,
    stiffness: float | None = 2.0e4,
    EA: float | None = None,
    damping: float = 200.0,
    attach_fraction: float = 1.0,
    aspect_ratio: float | None = None,
    mass_tether: dict | None = None,
    rate: float | None = 1.0,
    altitude: float | None = None,
    mu: float = MU_EARTH,
    name: str = "plate antenna",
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
        Unstrained length of each corner tether of P1 and of P2 [m].
    stand_off : float or (float, float), optional
        Instead of ``tether_length``: the distance from the plate at which P1 and P2 should
        rest [m]; the unstrained lengths are then designed so that they do
        (:func:`gyricstab.analysis.equilibrium.design_lengths`).
    stiffness, EA : float
        Each tether's stiffness k [N/m], or its axial rigidity EA [N] (then k = EA / l).
        Give one; ``EA`` wins when both are given.
    damping : float
        Each tether's damping coefficient [N s/m].
    attach_fraction : float
        Attachment points at ``(+-f L/2, +-f W/2, 0)``: 1 is the corners, smaller moves them
        toward the centre.
    aspect_ratio : float, optional
        Length / width at the same plate area ``length * width`` (overrides both).
    mass_tether : dict, optional
        A P1–P2 tether: keys ``stiffness`` or ``EA``, ``damping`` and (unless ``stand_off`` is
        given, when it is designed) ``length``.
    rate, altitude, mu : float
        The orbit: rate w_c [rad/s], or altitude [m] over the Earth (``mu`` [m^3/s^2]).
    name : str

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
    """
    if aspect_ratio is not None:
        if not aspect_ratio > 0:
            raise ParameterError("aspect_ratio", aspect_ratio, "a positive number")
        area = length * width
        length, width = math.sqrt(area * aspect_ratio), math.sqrt(area / aspect_ratio)
    for key, val in (("length", length), ("width", width), ("attach_fraction", attach_fraction)):
        if not (isinstance(val, int | float) and math.isfinite(val) and val > 0):
            raise ParameterError(key, val, "a positive number")
    m1, m2 = _pair("end_mass", end_mass)
    if EA is not None:
        stiffness = None
    ax, ay = attach_fraction * length / 2.0, attach_fraction * width / 2.0
    corners = [(sx * ax, sy * ay, 0.0) for sx in (1.0, -1.0) for sy in (1.0, -1.0)]
    r2 = ax * ax + ay * ay
    if stand_off is None:
        if tether_length is None:
            raise ParameterError("tether_length", None, "a tether length or a stand_off [m]")
        l1, l2 = _pair("tether_length", tether_length)
        h1 = math.sqrt(l1 * l1 - r2) if l1 * l1 > r2 else l1
        h2 = math.sqrt(l2 * l2 - r2) if l2 * l2 > r2 else l2
    else:
        h1, h2 = _pair("stand_off", stand_off)
        for key, h in (("stand_off", h1), ("stand_off", h2)):
            if not h > 0:
                raise ParameterError(key, stand_off, "a positive distance [m]")
        # provisional lengths: the design step below replaces them
        l1 = math.sqrt(h1 * h1 + r2)
        l2 = math.sqrt(h2 * h2 + r2)
    tethers = []
    for mass_name, l in (("P1", l1), ("P2", l2)):
        for corner in corners:
            tethers.append(Tether("body", mass_name, length=l, stiffness=stiffness, EA=EA,
                                  damping=damping, attach=corner))
    if mass_tether is not None:
        spec = dict(mass_tether)
        unknown = set(spec) - {"length", "stiffness", "EA", "damping"}
        if unknown:
            raise ParameterError("mass_tether", sorted(unknown),
                                 "keys among length, stiffness, EA, damping")
        ml = spec.get("length", h1 + h2 if stand_off is not None else None)
        if ml is None:
            raise ParameterError("mass_tether.length", None, "an unstrained length [m]")
        tethers.append(Tether("P1", "P2", length=ml, stiffness=spec.get("stiffness"),
                              EA=spec.get("EA"), damping=spec.get("damping", 0.0)))
    orbit = Orbit(rate=rate) if altitude is None else Orbit(altitude=altitude, mu=mu)
    if altitude is None and rate is None:
        raise ParameterError("rate", None, "an orbit rate [rad/s] or an altitude [m]")
    system = TetheredSystem(
        orbit=orbit,
        body=RigidBody(mass, plate_inertia(mass, length, width)),
        p1=PointMass(m1, (0.0, 0.0, h1)),
        p2=PointMass(m2, (0.0, 0.0, -h2)),
        tethers=tuple(tethers),
        name=name,
    )
    if stand_off is not None:
        from ..core.eq53 import design_lengths

        system = design_lengths(system, (0.0, 0.0, h1), (0.0, 0.0, -h2))
    return system


def _reference_systems() -> dict[str, tuple[str, TetheredSystem]]:
    """The systems shipped in sweeps/systems/, by file stem: (description, system)."""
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


def write_reference_systems(directory) -> list:
    """Write the shipped system files into ``directory``; returns the paths written."""
    from pathlib import Path

    out = []
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    for stem, (text, system) in _reference_systems().items():
        path = directory / f"{stem}.toml"
        import textwrap

        header = "\n".join(textwrap.wrap(text, 88)) + (
            "\n\nGenerated by `python -m gyricstab.presets sweeps/systems`; SI units, vectors"
            "\nin the body frame F_R (1 along-track, 2 negative orbit normal, 3 nadir)."
        )
        system.to_toml(path, header=header)
        out.append(path)
    return out

