"""The sweep tables' schema: their columns, their dtypes, and how a chunk's columns start.

One job: say what a sweep's two tables are, for the engine that fills them
(:mod:`gyricstab.analysis.sweep`) and for the files that hold them
(:mod:`gyricstab.analysis.sweepio`).  The points table is the axis columns (one per axis: its
parameter path, or ``scale:<path>``) then :data:`COLUMNS`; the modes table is the axis columns
then :data:`MODE_COLUMNS`.  In a DataFrame the axis columns and the real-valued results are
``float``, the stiffness counts ``Int64`` (missing on rows without a verdict),
``damping_pervasive`` ``boolean`` (missing where the verdict did not need it) and the text
columns ``str`` (empty, never missing): :data:`DTYPES`.  In the CSV a missing value is an
empty field.  A points table's ``attrs`` (:func:`table_attrs`) give the system's name, its
orbit rate, the unit of every column (:data:`UNITS`) and the :data:`FORMAT_VERSION`.

Examples
--------
>>> COLUMNS[:3]
('verdict', 'theorem', 'max_real_rad_s')
>>> df = typed_points(empty_frame(["orbit.rate"], COLUMNS), ["orbit.rate"])
>>> str(df["stiffness_zero"].dtype), str(df["damping_pervasive"].dtype), len(df)
('Int64', 'boolean', 0)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "ATTITUDE_COLUMNS",
    "COLUMNS",
    "COUNT_COLUMNS",
    "DTYPES",
    "FLOAT_COLUMNS",
    "FLOQUET_COLUMNS",
    "FORMAT_VERSION",
    "MODE_COLUMNS",
    "MODE_FLOAT_COLUMNS",
    "MODE_INT_COLUMNS",
    "TEXT_COLUMNS",
    "UNITS",
    "axis_unit",
    "empty_columns",
    "empty_frame",
    "points_frame",
    "table_attrs",
    "typed_modes",
    "typed_points",
]

#: The result columns after the axis columns, in order.
COLUMNS = (
    "verdict", "theorem", "max_real_rad_s", "max_real_per_wc", "efold_orbits",
    "min_damping_ratio", "stiffness_negative", "stiffness_zero", "damping_pervasive",
    "min_tension_N", "k1", "k3",
    "attitude_roll_deg", "attitude_pitch_deg", "attitude_yaw_deg", "status", "message",
)
#: The equilibrium's attitude offsets (:attr:`gyricstab.Equilibrium.attitude`, 1-2-3 Euler
#: angles of F_R relative to F_O) in degrees: zero for a nadir-aligned point.
ATTITUDE_COLUMNS = ("attitude_roll_deg", "attitude_pitch_deg", "attitude_yaw_deg")
#: Columns of the modes table after the axis columns.
MODE_COLUMNS = (
    "point", "mode", "branch", "frequency_rad_s", "frequency_per_wc", "growth_rate_rad_s",
    "damping_ratio", "label", "krein",
)
#: Version of the files' layout; part of the resume fingerprint (a partial run written in
#: another version is not resumed).  2: the attitude columns.  3: the ``efold_orbits``
#: column, and the statuses ``no_equilibrium`` and ``precision_limited``.
FORMAT_VERSION = 3

#: Real-valued result columns (missing: NaN).
FLOAT_COLUMNS = ("max_real_rad_s", "max_real_per_wc", "efold_orbits", "min_damping_ratio",
                 "min_tension_N", "k1", "k3", *ATTITUDE_COLUMNS)
#: Integer result columns that may be missing (``Int64``; -1 in a chunk's arrays).
COUNT_COLUMNS = ("stiffness_negative", "stiffness_zero")
#: Text columns (never missing: empty).
TEXT_COLUMNS = ("verdict", "theorem", "status", "message")

# -- eccentric orbits (gyricstab.analysis.sweepfloquet): the Floquet columns, after the
# -- others; empty (missing) on a circular sweep's rows.  Format 3: these columns.
#: The Floquet verdict and the largest multiplier modulus of a point on an eccentric orbit.
FLOQUET_COLUMNS = ("floquet_verdict", "max_multiplier_modulus")
COLUMNS = (*COLUMNS, *FLOQUET_COLUMNS)
FLOAT_COLUMNS = (*FLOAT_COLUMNS, "max_multiplier_modulus")
TEXT_COLUMNS = (*TEXT_COLUMNS, "floquet_verdict")
FORMAT_VERSION = 3
#: Real-valued columns of the modes table (missing: NaN), and its integer columns.
MODE_FLOAT_COLUMNS = ("frequency_rad_s", "frequency_per_wc", "growth_rate_rad_s",
                      "damping_ratio")
MODE_INT_COLUMNS = ("point", "mode", "branch", "krein")

#: The pandas dtype of each result column of a points table (the axis columns are
#: ``float``): what :func:`typed_points` gives and :func:`gyricstab.read_sweep` restores.
DTYPES = {c: ("str" if c in TEXT_COLUMNS else "Int64" if c in COUNT_COLUMNS
              else "boolean" if c == "damping_pervasive" else "float64") for c in COLUMNS}

#: The unit of each result column (``df.attrs["units"]``): SI, ``"w_c"`` for a rate in units
#: of the orbit rate, ``"orbits"`` for a time in orbit periods, ``"1"`` for a pure number,
#: ``""`` for text and counts.
UNITS = {
    "verdict": "", "theorem": "", "max_real_rad_s": "rad/s", "max_real_per_wc": "w_c",
    "efold_orbits": "orbits", "min_damping_ratio": "1", "stiffness_negative": "",
    "stiffness_zero": "", "damping_pervasive": "", "min_tension_N": "N", "k1": "1", "k3": "1",
    **{c: "deg" for c in ATTITUDE_COLUMNS}, "status": "", "message": "",
}

#: Units of the axis columns by the last part of their parameter path (a ``scale:`` axis is
#: a pure number; a path not listed here gets ``""``).
_AXIS_UNITS = {
    "rate": "rad/s", "mean_motion": "rad/s", "altitude": "m", "radius": "m", "mu": "m^3/s^2",
    "eccentricity": "1", "mass": "kg", "length": "m", "stiffness": "N/m", "k": "N/m",
    "EA": "N", "damping": "N s/m", "inertia": "kg m^2", "width": "m", "end_mass": "kg",
    "stand_off": "m", "aspect_ratio": "1", "attach_fraction": "1", "mass_tether": "kg",
    "tether_length": "m",
}


def empty_columns(n: int) -> dict[str, np.ndarray]:
    """The result columns of ``n`` points before evaluation, as arrays.

    Text is ``""``, real values NaN, the stiffness counts -1 and ``damping_pervasive`` None:
    the missing values that :func:`typed_points` turns into the table's.

    Examples
    --------
    >>> cols = empty_columns(2)
    >>> cols["verdict"].tolist(), cols["stiffness_zero"].tolist(), cols["damping_pervasive"][0]
    (['', ''], [-1, -1], None)
    """
    out: dict[str, np.ndarray] = {}
    for c in COLUMNS:
        if c in TEXT_COLUMNS:
            out[c] = np.full(n, "", dtype=object)
        elif c == "damping_pervasive":
            out[c] = np.full(n, None, dtype=object)
        elif c in COUNT_COLUMNS:
            out[c] = np.full(n, -1, dtype=np.int64)
        else:
            out[c] = np.full(n, np.nan)
    return out


def axis_unit(column: str) -> str:
    """The unit of an axis column (its parameter path, or ``scale:<path>``: a pure number).

    Examples
    --------
    >>> axis_unit("orbit.rate"), axis_unit("tethers[2].stiffness"), axis_unit("scale:body.mass")
    ('rad/s', 'N/m', '1')
    """
    if column.startswith("scale:"):
        return "1"
    return _AXIS_UNITS.get(column.rsplit(".", 1)[-1], "")


def table_attrs(axis_columns: Sequence[str], system: str | None = None,
                w_c: float | None = None) -> dict:
    """The ``attrs`` of a points table: ``system`` (the base system's name), ``w_c`` (its
    orbit rate [rad/s]; with an ``orbit.rate`` or ``orbit.altitude`` axis each row has its
    own, ``max_real_rad_s / max_real_per_wc``), ``units`` (column -> unit, :data:`UNITS`
    and :func:`axis_unit`) and ``format_version`` (:data:`FORMAT_VERSION`).

    Examples
    --------
    >>> a = table_attrs(["orbit.rate"], "plate", 1.0)
    >>> a["system"], a["w_c"], a["units"]["orbit.rate"], a["units"]["efold_orbits"]
    ('plate', 1.0, 'rad/s', 'orbits')
    >>> a["format_version"] == FORMAT_VERSION
    True
    """
    units = {c: axis_unit(c) for c in axis_columns}
    units.update(UNITS)
    return {"system": system, "w_c": None if w_c is None else float(w_c), "units": units,
            "format_version": FORMAT_VERSION}


def _rate_of_rows(df) -> float | None:
    """The orbit rate the rows were computed at, if it is one (``max_real_rad_s /
    max_real_per_wc`` on the rows that have both, to 1e-12); None when it varies or no row
    tells."""
    both = df[np.isfinite(df["max_real_per_wc"]) & (df["max_real_per_wc"] != 0)]
    if not len(both):
        return None
    r = (both["max_real_rad_s"] / both["max_real_per_wc"]).to_numpy(dtype=float)
    if not np.all(np.isfinite(r)) or np.ptp(r) > 1e-12 * np.abs(r).max():
        return None
    return float(np.median(r))


def typed_points(df, axis_columns: Sequence[str]):
    """Give a points table its dtypes (:data:`DTYPES`) and its ``attrs``
    (:func:`table_attrs`), in place; returns it.

    ``df`` holds the axis columns and :data:`COLUMNS`, as built from
    :func:`empty_columns` arrays or as read from a CSV: a count of -1 (or missing) becomes
    ``<NA>``, ``damping_pervasive`` None/NaN becomes ``<NA>``.  The ``system`` and ``w_c``
    already in ``df.attrs`` are kept; a table read from a CSV (which holds neither) gets
    ``system = None`` and the orbit rate of its rows when they have one.

    Examples
    --------
    >>> import pandas as pd
    >>> cols = empty_columns(1)
    >>> df = typed_points(pd.DataFrame({"body.mass": [1000], **cols}), ["body.mass"])
    >>> df["body.mass"].dtype, bool(df["stiffness_negative"].isna().all())
    (dtype('float64'), True)
    >>> df.attrs["units"]["body.mass"], df.attrs["format_version"] == FORMAT_VERSION
    ('kg', True)
    """
    import pandas as pd

    for c in axis_columns:
        df[c] = df[c].astype(float)
    for c in FLOAT_COLUMNS:
        df[c] = df[c].astype(float)
    for c in COUNT_COLUMNS:
        s = pd.Series(df[c], dtype="Int64")
        df[c] = s.mask(s < 0)
    df["damping_pervasive"] = pd.array(df["damping_pervasive"].astype(object), dtype="boolean")
    for c in TEXT_COLUMNS:
        df[c] = df[c].fillna("").astype(str)
    w_c = df.attrs.get("w_c", None)
    df.attrs.update(table_attrs(axis_columns, df.attrs.get("system"),
                                _rate_of_rows(df) if w_c is None else w_c))
    return df


def points_frame(axis_values: dict, columns: dict, system: str | None = None,
                 w_c: float | None = None):
    """A typed points table straight from a chunk's arrays: what
    ``typed_points(pd.DataFrame({**axis_values, **columns}), axis_values)`` gives (the same
    dtypes, values and ``attrs``), each column made once in its type instead of converted
    in place.

    Parameters
    ----------
    axis_values : dict of array
        The axis columns' values, in order.
    columns : dict of array
        :data:`COLUMNS` as :func:`empty_columns` makes them (and the sweep fills them).
    system, w_c
        The ``attrs`` (:func:`table_attrs`).

    Examples
    --------
    >>> import pandas as pd
    >>> cols = empty_columns(2)
    >>> cols["stiffness_zero"][0], cols["damping_pervasive"][1] = 1, True
    >>> df = points_frame({"body.mass": np.array([1.0, 2.0])}, cols)
    >>> df["stiffness_zero"].tolist(), df["damping_pervasive"].tolist()
    ([1, <NA>], [<NA>, True])
    >>> pd.testing.assert_frame_equal(df, typed_points(pd.DataFrame(
    ...     {"body.mass": [1.0, 2.0], **empty_columns(2) | {
    ...         "stiffness_zero": np.array([1, -1]),
    ...         "damping_pervasive": np.array([None, True], dtype=object)}}), ["body.mass"]))
    """
    import pandas as pd

    data: dict = {c: np.asarray(v, dtype=float) for c, v in axis_values.items()}
    for c in COLUMNS:
        v = columns[c]
        if c in TEXT_COLUMNS:
            text = pd.array(np.asarray(v, dtype=object), dtype="str")
            data[c] = text.fillna("") if text.isna().any() else text
        elif c in COUNT_COLUMNS:
            v = np.asarray(v, dtype=np.int64)
            data[c] = pd.arrays.IntegerArray(v, v < 0)
        elif c == "damping_pervasive":
            v = np.asarray(v, dtype=object)
            missing = pd.isna(v)
            data[c] = pd.arrays.BooleanArray(np.where(missing, False, v).astype(bool), missing)
        else:
            data[c] = np.asarray(v, dtype=float)
    df = pd.DataFrame(data, copy=False)
    df.attrs.update(table_attrs(list(axis_values), system,
                                _rate_of_rows(df) if w_c is None else w_c))
    return df


def typed_modes(df, axis_columns: Sequence[str]):
    """Give a modes table its dtypes (in place; returns it): axis columns and the rates
    ``float``, ``point``, ``mode``, ``branch``, ``krein`` ``int64``, ``label`` ``str``.

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"orbit.rate": [1], "point": [0], "mode": [0], "branch": [0],
    ...                    "frequency_rad_s": [0.5], "frequency_per_wc": [0.5],
    ...                    "growth_rate_rad_s": [-1e-3], "damping_ratio": [2e-3],
    ...                    "label": ["yaw"], "krein": [1]})
    >>> typed_modes(df, ["orbit.rate"])["orbit.rate"].dtype
    dtype('float64')
    """
    for c in (*axis_columns, *MODE_FLOAT_COLUMNS):
        df[c] = df[c].astype(float)
    for c in MODE_INT_COLUMNS:
        df[c] = df[c].astype(np.int64)
    df["label"] = df["label"].fillna("").astype(str)
    return df


def empty_frame(axis_columns: Sequence[str], columns: Sequence[str]):
    """A table with these columns and no rows (give it its dtypes with :func:`typed_points`
    or :func:`typed_modes`).

    Examples
    --------
    >>> list(empty_frame(["orbit.rate"], MODE_COLUMNS).columns)[:3]
    ['orbit.rate', 'point', 'mode']
    """
    import pandas as pd

    return pd.DataFrame({c: [] for c in (*axis_columns, *columns)})
