"""Files: input files read within bounds, output files replaced atomically.

One job: the file system, for the package's inputs and outputs.

* :func:`read_input` is where every input file (system and sweep TOML) is opened: a regular
  file only (a named pipe or a device such as /dev/zero would block or never end), at most
  :data:`MAX_INPUT_BYTES`; anything else, or a file the system cannot open (missing,
  permission, a symlink loop, a name too long), is a :class:`~gyricstab.errors.ConfigError`
  naming the file.
* :func:`atomic_path` gives a new temporary file beside the target, and renames it onto the
  target (``os.replace``, atomic on POSIX and Windows) only when the writing block completes;
  if the block raises, the temporary file is removed and the target is untouched.
  :func:`atomic_write_text` writes a text that way.  The temporary file is created
  exclusively (never an existing file or a planted symlink) and keeps the target's suffix, so
  that writers choosing a format by suffix (matplotlib's ``savefig``) still do.

This is the lowest layer that touches files; charts and sweep outputs use the same helpers.

Examples
--------
>>> import tempfile, pathlib
>>> target = pathlib.Path(tempfile.mkdtemp()) / "out.txt"
>>> atomic_write_text(target, "all of it\\n")
>>> read_input(target)
b'all of it\\n'
>>> with atomic_path(target) as tmp:
...     _ = tmp.write_text("half")
...     raise ValueError("stopped half-way")
Traceback (most recent call last):
...
ValueError: stopped half-way
>>> target.read_text(), sorted(p.name for p in target.parent.iterdir())
('all of it\\n', ['out.txt'])
>>> read_input("/dev/zero")
Traceback (most recent call last):
...
gyricstab.errors.ConfigError: /dev/zero: not a regular file (a character device)
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from collections.abc import Iterator
from pathlib import Path

from ..errors import ConfigError, ParameterError, shown_path

__all__ = ["MAX_INPUT_BYTES", "atomic_path", "atomic_write_text", "check_path", "read_input"]

#: The largest input file read [bytes]: far above any system or sweep file (a few kB), so
#: that a wrong path (a log, a data file) is refused rather than read and parsed at length.
MAX_INPUT_BYTES = 16 * 2**20

_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a named pipe"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


def check_path(path, name: str = "path"):
    """``path`` if it is a file path (``str`` or ``os.PathLike``); else a ParameterError.

    >>> check_path(3.5)
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: path = 3.5: expected a file path (str or os.PathLike)
    """
    if isinstance(path, str | os.PathLike) and str(path):
        return path
    raise ParameterError(name, path, "a file path (str or os.PathLike)")


def read_input(path: str | os.PathLike, limit: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of an input file: a regular file of at most ``limit`` bytes.

    The file is opened without blocking (a named pipe with no writer would wait for ever)
    and checked to be a regular file before anything is read; at most ``limit + 1`` bytes
    are read, whatever the file claims its size is.

    Raises
    ------
    ConfigError
        No such file; a directory (``is a directory, expected a TOML file``); not a regular
        file; larger than ``limit``; the system refuses to open or read it (the message
        gives its reason).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "big.toml").write_text("x" * 100)
    >>> len(read_input(d / "big.toml"))
    100
    >>> read_input(d / "big.toml", limit=10)
    Traceback (most recent call last):
    ...
    gyricstab.errors.ConfigError: .../big.toml: larger than 10 bytes: not a system or sweep file
    """
    path = Path(check_path(path))
    name = shown_path(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise ConfigError(f"{name}: no such file") from None
    except IsADirectoryError:
        raise ConfigError(f"{name}: is a directory, expected a TOML file") from None
    except OSError as err:
        raise ConfigError(f"{name}: cannot open: {err.strerror or err}") from None
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise ConfigError(f"{name}: is a directory, expected a TOML file")
        if not stat.S_ISREG(mode):
            kind = next((name for test, name in _KINDS if test(mode)), "a special file")
            raise ConfigError(f"{name}: not a regular file ({kind})")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as err:
        raise ConfigError(f"{name}: cannot read: {err.strerror or err}") from None
    finally:
        os.close(fd)
    if size > limit:
        raise ConfigError(f"{name}: larger than {limit} bytes: not a system or sweep file")
    return b"".join(chunks)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path to write ``path``'s new content to, renamed onto ``path`` at the end.

    The temporary file exists (empty) when the block starts, in the same folder as ``path``
    (so that the rename is atomic), named ``.<stem>.<random>.partial<suffix>``.  When the
    block completes, its content is flushed to disk and it replaces ``path``; when the block
    raises, it is removed.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write; its folder must exist.

    Yields
    ------
    pathlib.Path
        The temporary file.

    Examples
    --------
    >>> import tempfile, pathlib, json
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "meta.json"
    >>> with atomic_path(target) as tmp:
    ...     _ = tmp.write_text(json.dumps({"chunks": 3}))
    ...     target.exists()               # not yet: only a complete file replaces it
    False
    >>> json.loads(target.read_text())
    {'chunks': 3}
    """
    path = Path(path)
    tmp = _create_beside(path)
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDWR)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (:func:`atomic_path`), exactly as given.

    No newline translation: the file holds the characters of ``text`` in ``encoding``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "a.toml"
    >>> atomic_write_text(target, 'name = "a"\\n')
    >>> target.read_bytes()
    b'name = "a"\\n'
    """
    with atomic_path(path) as tmp, open(tmp, "w", encoding=encoding, newline="") as fh:
        fh.write(text)


def _create_beside(path: Path) -> Path:
    """A new, empty file beside ``path``, created exclusively (O_EXCL: no existing file, no
    symlink is followed)."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
    while True:
        tmp = path.with_name(f".{path.stem}.{secrets.token_hex(4)}.partial{path.suffix}")
        try:
            fd = os.open(tmp, flags, 0o666)
        except FileExistsError:  # pragma: no cover - a 32-bit random name already taken
            continue
        os.close(fd)
        return tmp
