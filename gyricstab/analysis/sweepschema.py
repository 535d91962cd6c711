"""The sweep tables' schema: their columns, their dtypes, and how a chunk's columns start.

One job: say what a sweep's two tables are, for the engine that fills them
(:mod:`gyricstab.analysis.sweep`) and for the files that hold them
(:mod:`gyricstab.analysis.sweepio`).  The points table is the axis columns (one per axis: its
parameter path, or ``scale:<path>``) then :data:`COLUMNS`; the modes table is the axis columns
then :data:`MODE_COLUMNS`.  In a DataFrame the axis columns and the real-valued results are
``float``, the stiffness counts ``Int64`` (missing on error rows), ``damping_pervasive``
``boolean`` (missing where the verdict did not need it) and the text columns ``str`` (empty,
never missing).  In the CSV a missing value is an empty field.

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
    "FLOAT_COLUMNS",
    "FLOQUET_COLUMNS",
    "FORMAT_VERSION",
    "MODE_COLUMNS",
    "MODE_FLOAT_COLUMNS",
    "MODE_INT_COLUMNS",
    "TEXT_COLUMNS",
    "empty_columns",
    "empty_frame",
    "typed_modes",
    "typed_points",
]

#: The result columns after the axis columns, in order.
COLUMNS = (
    "verdict", "theorem", "max_real_rad_s", "max_real_per_wc", "min_damping_ratio",
    "stiffness_negative", "stiffness_zero", "damping_pervasive", "min_tension_N", "k1", "k3",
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
#: another version is not resumed).  2: the attitude columns.
FORMAT_VERSION = 2

#: Real-valued result columns (missing: NaN).
FLOAT_COLUMNS = ("max_real_rad_s", "max_real_per_wc", "min_damping_ratio", "min_tension_N",
                 "k1", "k3", *ATTITUDE_COLUMNS)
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


def typed_points(df, axis_columns: Sequence[str]):
    """Give a points table its dtypes (in place; returns it).

    ``df`` holds the axis columns and :data:`COLUMNS`, as built from
    :func:`empty_columns` arrays or as read from a CSV: a count of -1 (or missing) becomes
    ``<NA>``, ``damping_pervasive`` None/NaN becomes ``<NA>``.

    Examples
    --------
    >>> import pandas as pd
    >>> cols = empty_columns(1)
    >>> df = typed_points(pd.DataFrame({"body.mass": [1000], **cols}), ["body.mass"])
    >>> df["body.mass"].dtype, bool(df["stiffness_negative"].isna().all())
    (dtype('float64'), True)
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
