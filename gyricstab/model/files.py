"""Files the package writes: each one replaced atomically, never left half-written.

One job: :func:`atomic_path` gives a new temporary file beside the target, and renames it onto
the target (``os.replace``, atomic on POSIX and Windows) only when the writing block
completes; if the block raises, the temporary file is removed and the target is untouched.
:func:`atomic_write_text` writes a text that way.  The temporary file is created
exclusively (never an existing file or a planted symlink) and keeps the target's suffix, so
that writers choosing a format by suffix (matplotlib's ``savefig``) still do.

This is the lowest layer that writes files (system files); charts and sweep outputs use the
same helper.

Examples
--------
>>> import tempfile, pathlib
>>> target = pathlib.Path(tempfile.mkdtemp()) / "out.txt"
>>> atomic_write_text(target, "all of it\\n")
>>> target.read_text()
'all of it\\n'
>>> with atomic_path(target) as tmp:
...     _ = tmp.write_text("half")
...     raise ValueError("stopped half-way")
Traceback (most recent call last):
...
ValueError: stopped half-way
>>> target.read_text(), sorted(p.name for p in target.parent.iterdir())
('all of it\\n', ['out.txt'])
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_path", "atomic_write_text"]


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
