"""Single values: the checks every number, vector and name of a system goes through.

One job: turn what a user gave (a TOML value, a Python object) into a plain float, tuple or
string, or raise a :class:`~gyricstab.errors.ParameterError` naming the field, showing the value
and saying what was expected.  Nothing is converted silently: a boolean is not a number
(``rate = true`` is not 1 rad/s), a string is not a number (``mass = "1000"``) and not a vector
(``attach = "300"`` is not ``(3, 0, 0)``), and a name is a string.

Numbers are finite and of magnitude at most :data:`MAX_MAGNITUDE` in SI units, the documented
range of a system (docs/configuration.md): far beyond any antenna, and small enough that the
products the equations form (tensions k (s - l), tidal forces w_c^2 m r, inertias m r^2, the
stiffness entries w_c^2 I) stay finite in double precision.  A value of the 1e308 class would
overflow there; it is refused here, naming its field, instead.

Examples
--------
>>> real_number("mass", 1000)
1000.0
>>> real_number("rate", True)
Traceback (most recent call last):
...
gyricstab.errors.ParameterError: rate = True: expected a real number, not a boolean
>>> positive_number("mass", "1000", "kg")
Traceback (most recent call last):
...
gyricstab.errors.ParameterError: mass = '1000': expected a positive number [kg], not a string
>>> vector3("attach", "300")
Traceback (most recent call last):
...
gyricstab.errors.ParameterError: attach = '300': expected a list of 3 numbers [m], not a string
>>> real_number("length", 1e308)
Traceback (most recent call last):
...
gyricstab.errors.ParameterError: length = 1e+308: expected a real number of magnitude at most 1e+30
"""

from __future__ import annotations

import datetime
import math
import numbers
import re
import unicodedata
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import ParameterError

__all__ = [
    "MAX_MAGNITUDE",
    "MAX_NAME_LENGTH",
    "MIN_RTOL",
    "boolean",
    "describe",
    "integer_in",
    "is_vector",
    "name_string",
    "nonnegative_number",
    "positive_number",
    "real_number",
    "relative_tolerance",
    "tether_name",
    "vector3",
]

#: The largest magnitude of a number in a system [SI units]: the documented finite range.
MAX_MAGNITUDE = 1e30
#: The smallest relative tolerance of a solve, ``4 eps``: below it a step cannot be told
#: from rounding (``rtol = 1e-300`` ended a simulation in NaN states).
MIN_RTOL = 4 * 2.0**-52
#: The longest name (of a system, of a tether) [characters].
MAX_NAME_LENGTH = 256

_INTEGER_RE = re.compile(r"-?[0-9]+")


def describe(value: Any) -> str:
    """What kind of value ``value`` is, in the words of a TOML file (for messages).

    Examples
    --------
    >>> describe(True), describe("x"), describe({}), describe([1]), describe(None)
    ('a boolean', 'a string', 'a table', 'a list', 'nothing (None)')
    """
    if isinstance(value, bool | np.bool_):
        return "a boolean"
    if isinstance(value, str | bytes):
        return "a string"
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, list | tuple | np.ndarray):
        return "a list"
    if value is None:
        return "nothing (None)"
    if isinstance(value, datetime.date | datetime.time):
        return "a date or time"
    if isinstance(value, complex | np.complexfloating):
        return "a complex number"
    if isinstance(value, numbers.Real):
        return "a number"
    return f"a {type(value).__name__}"


def real_number(field: str, value: Any, expected: str = "a real number") -> float:
    """``value`` as a float: a finite real number of magnitude at most :data:`MAX_MAGNITUDE`.

    An int, a float or a NumPy real scalar (or 0-d array) is a real number; a boolean, a
    string, a list, a complex number or anything else is not.

    Parameters
    ----------
    field : str
        The field's name or path, for the message.
    value : object
        What was given.
    expected : str
        What is expected, in words (``"a positive number [kg]"``); the message adds why the
        value is not.

    Raises
    ------
    ParameterError
        Not a real number (the message says what it is), not finite, or beyond the range.

    Examples
    --------
    >>> import numpy as np
    >>> real_number("x", np.float32(0.5)), real_number("x", np.array(2))
    (0.5, 2.0)
    >>> real_number("x", float("nan"))
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: x = nan: expected a finite number (not NaN or inf)
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise ParameterError(field, value, f"{expected}, not {describe(value)}")
    try:
        x = float(value)
    except (OverflowError, TypeError, ValueError):  # an int beyond the float range, ...
        raise ParameterError(field, value,
                             f"{expected} of magnitude at most {MAX_MAGNITUDE:g}") from None
    if not math.isfinite(x):
        raise ParameterError(field, value, "a finite number (not NaN or inf)")
    if abs(x) > MAX_MAGNITUDE:
        raise ParameterError(field, value, f"{expected} of magnitude at most {MAX_MAGNITUDE:g}")
    return x


def positive_number(field: str, value: Any, unit: str) -> float:
    """``value`` as a float: a real number > 0 (see :func:`real_number`), in ``unit``.

    Examples
    --------
    >>> positive_number("length", -5.0, "m")
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: length = -5.0: expected a positive number [m]
    """
    expected = f"a positive number [{unit}]"
    x = real_number(field, value, expected)
    if x <= 0.0:
        raise ParameterError(field, value, expected)
    return x


def nonnegative_number(field: str, value: Any, unit: str) -> float:
    """``value`` as a float: a real number >= 0 (see :func:`real_number`), in ``unit``.

    Examples
    --------
    >>> nonnegative_number("d", True, "N s/m")
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: d = True: expected a non-negative number [N s/m], not a boolean
    """
    expected = f"a non-negative number [{unit}]"
    x = real_number(field, value, expected)
    if x < 0.0:
        raise ParameterError(field, value, expected)
    return x


def boolean(field: str, value: Any) -> bool:
    """``value`` as a bool: True or False (a numpy one too), nothing that merely converts
    (``"no"`` is truthy); else a ParameterError naming ``field``.

    Examples
    --------
    >>> boolean("energy", "no")
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: energy = 'no': expected True or False
    """
    if not isinstance(value, bool | np.bool_):
        raise ParameterError(field, value, "True or False")
    return bool(value)


def integer_in(field: str, value: Any, lo: int, hi: int | None = None,
               expected: str | None = None) -> int:
    """``value`` as an int: an integer (a numpy one too, not a boolean) from ``lo`` to ``hi``
    (no upper end when None); else a ParameterError naming ``field`` (``expected``: its text,
    by default "an integer from lo to hi" or "an integer >= lo").

    Examples
    --------
    >>> integer_in("samples", 9, 2, 10_000)
    9
    >>> integer_in("max_iter", True, 1)
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: max_iter = True: expected an integer >= 1
    """
    if expected is None:
        expected = f"an integer >= {lo}" if hi is None else f"an integer from {lo} to {hi}"
    ok = (isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)
          and lo <= value and (hi is None or value <= hi))
    if not ok:
        raise ParameterError(field, value, expected)
    return int(value)


def relative_tolerance(field: str, value: Any) -> float:
    """``value`` as a float: a relative tolerance in ``[4 eps, 1)`` (:data:`MIN_RTOL`).

    Examples
    --------
    >>> relative_tolerance("rtol", 1e-9)
    1e-09
    >>> relative_tolerance("rtol", 10.0)
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: rtol = 10.0: expected a relative tolerance in [4 eps, 1)
    """
    expected = "a relative tolerance in [4 eps, 1)"
    x = real_number(field, value, expected)
    if not MIN_RTOL <= x < 1.0:
        raise ParameterError(field, value, expected)
    return x


def is_vector(value: Any) -> bool:
    """True for what may hold a vector's entries: a list, a tuple, a sequence, a 1-d or 2-d
    array; False for a string, bytes, a mapping (its keys), a set (no order), a scalar.

    Examples
    --------
    >>> is_vector([1, 2, 3]), is_vector("123"), is_vector({"x": 1}), is_vector({1, 2, 3})
    (True, False, False, False)
    """
    if isinstance(value, np.ndarray):
        return value.ndim >= 1
    return isinstance(value, Sequence) and not isinstance(value, str | bytes | bytearray)


def vector3(field: str, value: Any, unit: str = "m") -> tuple[float, float, float]:
    """``value`` as 3 floats: a list (or tuple, array) of 3 real numbers.

    Each entry is checked by :func:`real_number` with the field ``field[i]``.

    Examples
    --------
    >>> vector3("position", (0, 0, 300))
    (0.0, 0.0, 300.0)
    >>> vector3("position", [0, 0, "300"])
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: position[2] = '300': expected a number [m], not a string
    """
    expected = f"a list of 3 numbers [{unit}]"
    if not is_vector(value):
        raise ParameterError(field, value, f"{expected}, not {describe(value)}")
    seq = list(value)
    if len(seq) != 3:
        raise ParameterError(field, value, expected)
    return tuple(  # type: ignore[return-value]
        real_number(f"{field}[{i}]", v, f"a number [{unit}]") for i, v in enumerate(seq)
    )


def name_string(field: str, value: Any, allow_empty: bool = True) -> str:
    """``value`` as a name: a string of at most :data:`MAX_NAME_LENGTH` printable characters.

    Control and format characters (a newline, a tab, a right-to-left override) are refused: a
    name is printed in one-line messages, tables and chart titles.

    Examples
    --------
    >>> name_string("name", "plate 120x80")
    'plate 120x80'
    >>> name_string("tethers[0].name", 5)
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: tethers[0].name = 5: expected a string, not a number
    >>> try:
    ...     name_string("name", "two\\nlines")
    ... except ParameterError as err:
    ...     print(err)
    name = 'two\\nlines': expected a name without control characters (found '\\n')
    """
    if not isinstance(value, str):
        raise ParameterError(field, value, f"a string, not {describe(value)}")
    if not value and not allow_empty:
        raise ParameterError(field, value, "a non-empty name")
    if len(value) > MAX_NAME_LENGTH:
        raise ParameterError(field, value, f"a name of at most {MAX_NAME_LENGTH} characters "
                             f"(got {len(value)})")
    bad = next((c for c in value if unicodedata.category(c).startswith("C")), None)
    if bad is not None:
        raise ParameterError(field, value, f"a name without control characters (found {bad!r})")
    return value


def tether_name(field: str, value: Any) -> str:
    """``value`` as a tether's name: a non-empty :func:`name_string` that a parameter path can
    reach (``tethers[<name>].length``): no brackets, and not an integer (``tethers[3]`` is the
    tether at index 3).

    Examples
    --------
    >>> tether_name("name", "left-front")
    'left-front'
    >>> try:
    ...     tether_name("name", "3")
    ... except ParameterError as err:
    ...     print(err)
    name = '3': expected a name that is not an integer (tethers[3] is the tether at index 3)
    """
    name = name_string(field, value, allow_empty=False)
    if not name.strip():  # no path or table could tell it apart
        raise ParameterError(field, value, "a name with a visible character, not only spaces")
    if "[" in name or "]" in name:
        raise ParameterError(field, value, "a name without '[' or ']' (it is written in "
                             "parameter paths such as tethers[<name>].length)")
    if _INTEGER_RE.fullmatch(name):
        raise ParameterError(field, value, f"a name that is not an integer (tethers[{name}] is "
                             f"the tether at index {name})")
    return name

