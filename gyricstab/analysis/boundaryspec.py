"""The stability boundary a sweep file asks for (its ``[boundary]`` table).

One job: turn a :class:`~gyricstab.model.spec.SweepSpec` with a ``[boundary]`` table
(:class:`~gyricstab.model.spec.BoundarySpec`) into the call of :func:`~gyricstab.boundary`
(system paths) or :func:`~gyricstab.analysis.boundary.boundary_of` (``preset.<name>`` paths,
which build a new system from the preset's parameters), and its result into one table.

Examples
--------
>>> import gyricstab as gs
>>> from gyricstab.model.spec import BoundarySpec, SweepSpec, Axis
>>> spec = SweepSpec("s", "", gs.plate_antenna(length=120.0, width=80.0),
...                  [Axis("orbit.rate", [0.5, 2.0])], "grid", {}, None, "s.toml",
...                  boundary=BoundarySpec("tethers.length", (80.0, 150.0),
...                                        along="orbit.rate", values=(0.5, 2.0)))
>>> df = spec_boundary(spec)
>>> df[["orbit.rate", "tethers.length"]].round(4).values.tolist()
[[0.5, 90.4549], [2.0, 88.9915]]
"""

from __future__ import annotations

from collections.abc import Mapping

from ..errors import ParameterError
from ..model.presets import build_preset, preset_parameters
from ..model.spec import SweepSpec
from .boundary import boundary, boundary_of
from .parameters import parameter

__all__ = ["boundary_table", "spec_boundary"]


def spec_boundary(spec: SweepSpec):
    """The boundary of ``spec.boundary``: a traced curve (DataFrame) with ``along``, else a
    :class:`~gyricstab.analysis.boundaryresult.BoundaryResult`.

    Parameters
    ----------
    spec : SweepSpec
        With a ``[boundary]`` table.  Its base system is the spec's system (or the system
        of its preset parameters); the sweep's axes do not move it.

    Raises
    ------
    ParameterError
        No ``[boundary]`` table; bounds or ``along`` values outside a parameter's valid range
        (naming the parameter and the value).
    """
    b = spec.boundary
    if b is None:
        raise ParameterError("boundary", None, f"a [boundary] table in {spec.source}")
    along = (b.along, list(b.values)) if b.along is not None else None
    system = spec.system
    uses_preset = any(p is not None and p.startswith("preset.") for p in (b.path, b.along))
    if not uses_preset:
        base = build_preset(system, "preset") if isinstance(system, Mapping) else system
        return boundary(base, b.path, b.bounds, along=along, relative=b.relative,
                        samples=b.samples, rtol=b.rtol)
    params = dict(system) if isinstance(system, Mapping) else {}
    defaults = preset_parameters(params["family"]) if "family" in params else preset_parameters()

    def scale(name: str) -> float:
        key = name.split(".", 1)[1]
        return float(params.get(key, defaults[key])) if b.relative and name == b.path else 1.0

    factor = scale(b.path) if b.path.startswith("preset.") else 1.0

    def build(v, u=None):
        p = dict(params)
        for name, val in ((b.along, u), (b.path, v)):
            if name is not None and name.startswith("preset."):
                p[name.split(".", 1)[1]] = val * (factor if name == b.path else 1.0)
        s = build_preset(p, "preset")
        if b.along is not None and not b.along.startswith("preset."):
            s = parameter(s, b.along).build(u)
        if not b.path.startswith("preset."):
            s = parameter(s, b.path, relative=b.relative).build(v)
        return s

    u0 = b.values[0] if b.values else None
    for v, what in ((b.bounds[0], "lo"), (b.bounds[1], "hi")):
        try:
            build(v, u0)
        except ParameterError as err:
            raise ParameterError(b.path, v, f"{what} inside the valid range of {b.path} "
                                 f"({err})") from None
    if along is None:
        return boundary_of(build, b.bounds, name=b.path, samples=b.samples, rtol=b.rtol,
                           relative=b.relative)
    return boundary_of(build, b.bounds, name=b.path, along=along, samples=b.samples,
                       rtol=b.rtol, relative=b.relative)


def boundary_table(result):
    """The table of a boundary result: a traced curve as it is, or one row a crossing.

    Examples
    --------
    >>> import gyricstab as gs
    >>> res = gs.boundary(gs.plate_antenna(length=120.0, width=80.0), "tethers.length",
    ...                   (80.0, 150.0))
    >>> list(boundary_table(res).columns[:4])
    ['value', 'lo', 'hi', 'status']
    """
    return result if hasattr(result, "columns") else result.to_pandas()
