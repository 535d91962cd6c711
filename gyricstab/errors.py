"""Errors raised by gyricstab.

Every error a user can provoke is a subclass of :class:`GyricstabError`, and also of
:class:`ValueError` (bad input) or :class:`RuntimeError` (a computation that could not be
completed), so that ``except ValueError`` keeps working in user code.  The message names
the field, shows the value and says what was expected; the command-line interface prints it
as one line and exits with status 2.

Examples
--------
>>> from gyricstab.errors import ParameterError, GyricstabError
>>> err = ParameterError("body.mass", -1.0, "a positive number of kilograms")
>>> str(err)
'body.mass = -1.0: expected a positive number of kilograms'
>>> isinstance(err, GyricstabError) and isinstance(err, ValueError)
True
"""

from __future__ import annotations

import unicodedata

__all__ = [
    "MAX_SHOWN",
    "ConfigError",
    "ConvergenceError",
    "EquilibriumError",
    "GyricstabError",
    "MatrixError",
    "OffSideError",
    "ParameterError",
    "SimulationError",
    "SlackTetherError",
    "shown",
    "shown_path",
]

#: The longest a value is shown in a message [characters]; a longer one is cut (its length
#: said), so that a message stays one readable line whatever was given.
MAX_SHOWN = 200


def shown(value: object, limit: int = MAX_SHOWN) -> str:
    """``repr(value)`` for a message, cut to ``limit`` characters (saying how long it was).

    A ``repr`` is one line (a string's newlines are escaped), so the message is too.

    Examples
    --------
    >>> shown("x" * 1000, limit=20)
    "'xxxxxxxxxxxxxxxxx... (1002 characters)"
    >>> shown(3.5)
    '3.5'
    """
    text = repr(value)
    if len(text) <= limit:
        return text
    return f"{text[:max(limit - 2, 1)]}... ({len(text)} characters)"


def shown_path(path: object) -> str:
    """A file's path for a message: as it is, or quoted (``repr``) if it holds a control
    character (a newline, an escape sequence) that would break or colour the one line; cut
    beyond ``2 * MAX_SHOWN`` characters.

    Examples
    --------
    >>> shown_path("sweeps/a.toml"), shown_path("two\\nlines.toml")
    ('sweeps/a.toml', "'two\\\\nlines.toml'")
    """
    text = str(path)
    if any(unicodedata.category(c).startswith("C") for c in text):
        text = repr(text)
    if len(text) > 2 * MAX_SHOWN:  # an absurd path: its start and its length
        text = f"{text[:2 * MAX_SHOWN - 2]}... ({len(text)} characters)"
    return text


class GyricstabError(Exception):
    """Base class of every error gyricstab raises on purpose."""


class ParameterError(GyricstabError, ValueError):
    """A parameter has a value outside its domain.

    Parameters
    ----------
    field : str
        Dotted path of the parameter, e.g. ``"tethers[2].length"``.
    value : object
        The offending value (kept whole; the message shows it cut to :data:`MAX_SHOWN`
        characters).
    expected : str
        What was expected, in words.
    """

    def __init__(self, field: str, value: object, expected: str):
        self.field = field
        self.value = value
        self.expected = expected
        super().__init__(f"{field} = {shown(value)}: expected {expected}")


class ConfigError(GyricstabError, ValueError):
    """A configuration file (system or sweep TOML) is malformed: unknown/missing key, bad type."""


class MatrixError(GyricstabError, ValueError):
    """A matrix given to a gyric model lacks a required property (shape, symmetry, sign)."""


class EquilibriumError(GyricstabError, RuntimeError):
    """The configuration has no admissible equilibrium (or design, for ``design_lengths``)."""


class SlackTetherError(EquilibriumError):
    """A tether would be slack (tension <= 0) at the equilibrium."""


class OffSideError(EquilibriumError):
    """The only equilibrium found holds an end mass on or behind the plane through the mass
    centre, opposite the side it was designed on (e.g. pulled into the body by tethers
    shorter than their reach)."""


class ConvergenceError(GyricstabError, RuntimeError):
    """An iterative solve did not converge; the message says how far it got."""


class SimulationError(GyricstabError, RuntimeError):
    """A nonlinear simulation could not be completed (solver failure, Euler-angle singularity)."""


class GyricstabWarning(UserWarning):
    """Base class of the warnings gyricstab gives on purpose (the CLI prints each as one line)."""


class PathMeaningWarning(GyricstabWarning):
    """A parameter path whose meaning changed between versions (see CHANGELOG.md)."""
