"""TOML files: reading one into tables, checking a table's keys, writing tables as text.

One job: the TOML format, for system files (:mod:`gyricstab.model.io`) and sweep files
(:mod:`gyricstab.model.spec`) alike.  :func:`read_toml` is where every TOML file the package
reads is parsed (read within the bounds of :func:`~gyricstab.model.files.read_input`); an
unreadable file, text that is not UTF-8 or not valid TOML is a
:class:`~gyricstab.errors.ConfigError` naming the file.  :func:`check_keys` rejects an unknown
key (a typo, with a suggestion) or a missing required one.  :func:`dumps_toml` is a small
emitter for what our files hold (tables, arrays of tables, scalars and inline arrays), with
floats written by ``repr`` so that they read back bit for bit.

Examples
--------
>>> text = dumps_toml({"name": "a", "orbit": {"rate": 0.1}, "tethers": [{"length": 3.0}]})
>>> print(text)
name = "a"
<BLANKLINE>
[orbit]
rate = 0.1
<BLANKLINE>
[[tethers]]
length = 3.0
<BLANKLINE>
>>> check_keys({"rate": 1.0, "rat": 2.0}, {"rate", "altitude"}, "[orbit]")
Traceback (most recent call last):
...
gyricstab.errors.ConfigError: [orbit]: unknown key 'rat' (did you mean 'rate'?); expected ...
"""

from __future__ import annotations

import difflib
import json
import tomllib
from collections.abc import Collection
from pathlib import Path
from typing import Any

from ..errors import ConfigError, shown, shown_path
from .files import read_input

__all__ = ["check_keys", "dumps_toml", "read_toml"]


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file into its tables.

    Raises
    ------
    ConfigError
        The file cannot be read (:func:`~gyricstab.model.files.read_input`: no such file, a
        directory, not a regular file, too large), is not UTF-8 text, or is not valid TOML
        (the message names the file).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "a.toml"
    >>> _ = path.write_text('[orbit]\\nrate = 1.0\\n')
    >>> read_toml(path)
    {'orbit': {'rate': 1.0}}
    >>> read_toml(path.parent / "absent.toml")
    Traceback (most recent call last):
    ...
    gyricstab.errors.ConfigError: .../absent.toml: no such file
    """
    path = Path(path)
    data = read_input(path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(f"{shown_path(path)}: not valid TOML: not UTF-8 text (byte "
                          f"{err.start} is {data[err.start:err.start + 1]!r})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{shown_path(path)}: not valid TOML: {err}") from None
    except RecursionError:
        raise ConfigError(f"{shown_path(path)}: not valid TOML: nested too deeply") from None


def check_keys(
    table: Any, allowed: Collection[str], where: str, required: Collection[str] = frozenset()
) -> None:
    """Check that ``table`` is a table whose keys are among ``allowed`` and include ``required``.

    ``where`` names the table in the message (``"[orbit]"``, ``"spec.toml [output]"``).

    Raises
    ------
    ConfigError
        Not a table; an unknown key (with the closest allowed key, if any); a missing
        required key.

    Examples
    --------
    >>> check_keys({"mass": 1.0}, {"mass", "position"}, "[masses.P1]", required={"position"})
    Traceback (most recent call last):
    ...
    gyricstab.errors.ConfigError: [masses.P1]: missing required key 'position'
    """
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: expected a table, got {type(table).__name__} "
                          f"{shown(table)}")
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), sorted(allowed), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(
                f"{where}: unknown key {shown(key)}{hint}; expected one of {sorted(allowed)}"
            )
    for key in sorted(required):
        if key not in table:
            raise ConfigError(f"{where}: missing required key {key!r}")


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a JSON string is a valid TOML basic string
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")  # pragma: no cover


def dumps_toml(data: dict[str, Any]) -> str:
    """TOML text of nested tables, arrays of tables and inline arrays (what our files hold).

    Floats are written with ``repr``, so they read back bit for bit.

    Examples
    --------
    >>> import tomllib
    >>> data = {"body": {"mass": 1000.0, "inertia": [[1 / 3, 0, 0], [0, 1, 0], [0, 0, 2]]}}
    >>> tomllib.loads(dumps_toml(data)) == data
    True
    """
    lines: list[str] = []

    def table(d: dict[str, Any], name: str | None, array: bool = False) -> None:
        scalars = {k: v for k, v in d.items() if not isinstance(v, dict)
                   and not (isinstance(v, list) and v and isinstance(v[0], dict))}
        only_tables = not scalars and all(isinstance(v, dict) for v in d.values())
        if name is not None and not only_tables:
            lines.append("")
            lines.append(f"[[{name}]]" if array else f"[{name}]")
        for k, v in scalars.items():
            lines.append(f"{k} = {_toml_value(v)}")
        for k, v in d.items():
            sub = k if name is None else f"{name}.{k}"
            if isinstance(v, dict):
                table(v, sub)
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                for item in v:
                    table(item, sub, array=True)

    table(data, None)
    return "\n".join(lines).lstrip("\n") + "\n"
