"""A system's TOML tables: the writing half of the system-file schema (docs/configuration.md).

One job: :func:`system_to_dict` gives the tables of a system, exactly (reading them back
gives an equal system), and :func:`write_system` writes them as a file.  The reading half,
with every check, is :mod:`gyricstab.model.io`, which also offers these two functions; they
live here, below :mod:`gyricstab.model.system`, so that
:meth:`~gyricstab.model.system.TetheredSystem.to_toml` can use them without an import cycle
(this module reads a system's attributes and needs none of its classes).

Examples
--------
>>> from gyricstab.model.presets import plate_antenna
>>> tables = system_to_dict(plate_antenna())
>>> tables["orbit"], tables["tethers"][0]["attach"]
({'rate': 1}, [50, 50, 0])
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING, Any

from .files import atomic_write_text
from .toml import dumps_toml

if TYPE_CHECKING:
    from .system import TetheredSystem

__all__ = ["system_to_dict", "system_toml", "write_system"]


def _num(x: float) -> float | int:
    # Keep integers integral in the file for readability; floats keep every digit (repr).
    return int(x) if float(x).is_integer() and abs(x) < 2**53 else float(x)


def system_to_dict(system: TetheredSystem) -> dict[str, Any]:
    """The TOML tables of ``system`` (exact: reading them back gives an equal system).

    Integral floats are written as integers, for readability.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> d = system_to_dict(plate_antenna(altitude=500e3, EA=1e5))
    >>> d["orbit"], d["tethers"][0]["EA"]
    ({'altitude': 500000, 'mu': 398600441800000, 'radius': 6378137}, 100000)
    """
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


def write_system(
    system: TetheredSystem, path: str | os.PathLike, header: str | None = None
) -> None:
    """Write ``system`` as TOML to ``path``.

    ``header`` is written as comment lines at the top.  The file is replaced atomically
    (:func:`~gyricstab.model.files.atomic_path`): a reader sees the old file or the new one.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from gyricstab.model.presets import plate_antenna
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "antenna.toml"
    >>> write_system(plate_antenna(), path, header="The reference antenna.")
    >>> path.read_text().splitlines()[:5]
    ['# The reference antenna.', 'name = "plate antenna"', '', '[orbit]', 'rate = 1']
    """
    atomic_write_text(path, system_toml(system, header))


def system_toml(system: TetheredSystem, header: str | None = None) -> str:
    """The TOML text :func:`write_system` writes (``header`` as comment lines at the top).

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> system_toml(plate_antenna(), header="A plate.").splitlines()[:2]
    ['# A plate.', 'name = "plate antenna"']
    """
    text = dumps_toml(system_to_dict(system))
    if header:
        text = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines()) + text
    return text
