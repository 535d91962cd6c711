"""Sweep input and output: the chunks' files, resuming, reading back, and where chunks run.

One job: move a sweep's chunks between the engine (:mod:`gyricstab.analysis.sweep`, which
evaluates them) and the outside world, in order:

* where they run: :func:`run_chunks` evaluates chunks in this process, in local processes or on
  a Dask cluster (:func:`dask_client`) and yields their results in chunk order, with a bounded
  number in flight; :func:`progress_bar` shows how far it got;
* where they go: :class:`SweepStream` locks the outputs (``<out>.lock``: a second sweep on
  the same output refuses), appends each chunk's rows to ``<out>.partial`` (and the modes
  table's to ``<modes>.partial``), created exclusively and never opened through a symbolic
  link; keeps the rows that left the batched path in ``<out>.partial.fallback``; and records
  after every chunk, in a sidecar ``<out>.partial.json`` written atomically, the format
  version, the sweep's fingerprint, the chunks done, per file its byte length, line count
  and SHA-256, and the mode tracker's state.  When the sweep is complete the files are
  renamed into place: an existing output is replaced only then, atomically.  A rerun of an
  interrupted sweep resumes only when every record matches (a tail beyond the last recorded
  chunk is cut off); on any mismatch it starts again from zero and says why;
* how they come back: :func:`read_sweep` reads a table written by a sweep, with its dtypes.

The files' names are made in one place (:class:`PartialFiles`), the decision to resume in one
(:meth:`SweepStream.open`).

Examples
--------
>>> import tempfile, pathlib
>>> import gyricstab as gs
>>> out = pathlib.Path(tempfile.mkdtemp()) / "rate.csv"
>>> df = gs.sweep(gs.plate_antenna(length=120.0, width=80.0), {"orbit.rate": [0.5, 2.0]},
...               path=out, progress=False)
>>> back = read_sweep(out)
>>> back.equals(df), sorted(p.name for p in out.parent.iterdir())
(True, ['rate.csv'])
"""

from __future__ import annotations

import base64
import contextlib
import hashlib
import io
import json
import logging
import os
import stat
import sys
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, shown, shown_path
from ..model.files import atomic_path, check_path, read_input
from .sweepschema import (
    COLUMNS,
    COUNT_COLUMNS,
    FLOAT_COLUMNS,
    FORMAT_VERSION,
    MODE_COLUMNS,
    MODE_FLOAT_COLUMNS,
    typed_modes,
    typed_points,
)

__all__ = [
    "SCHEDULER_TIMEOUT",
    "PartialFiles",
    "SweepStream",
    "SweepSummary",
    "count_table",
    "csv_text",
    "dask_client",
    "load_tracker_state",
    "progress_bar",
    "read_sweep",
    "run_chunks",
    "save_tracker_state",
]

_log = logging.getLogger("gyricstab.sweep")


# ------------------------------------------------------------------------------------------
# where chunks run
# ------------------------------------------------------------------------------------------
def run_chunks(fn: Callable[..., Any], shared: Any, chunks: Sequence[tuple[int, int]],
               *args: Any, workers: int = 1, client=None) -> Iterator[Any]:
    """``fn(shared, start, stop, *args)`` for every chunk, yielded in chunk order.

    Parameters
    ----------
    fn : callable
        A module-level function (it is pickled for the processes and the cluster).
    shared : object
        Its first argument, the same for every chunk (sent once to each Dask worker).
    chunks : sequence of (start, stop)
    workers : int
        Local processes; 1, or a single chunk, runs in this process.
    client : dask.distributed.Client, optional
        Run on this cluster instead (``workers`` is then not used).

    At most two chunks per worker are in flight, so memory stays bounded by the chunks, not by
    the sweep.

    Examples
    --------
    >>> def span(offset, start, stop):
    ...     return offset + stop - start
    >>> list(run_chunks(span, 100, [(0, 3), (3, 5)]))
    [103, 102]
    """
    if client is not None:
        yield from _on_dask(fn, shared, chunks, args, client)
    elif workers <= 1 or len(chunks) <= 1:
        for a, b in chunks:
            yield fn(shared, a, b, *args)
    else:
        yield from _in_processes(fn, shared, chunks, args, workers)


def _in_order(submit: Callable[[tuple[int, int]], Any], chunks: Iterable[tuple[int, int]],
              window: int) -> Iterator[Any]:
    """Results of ``submit(chunk)`` futures in order, at most ``window`` in flight."""
    pending: deque = deque()
    it = iter(chunks)
    for c in it:
        pending.append(submit(c))
        if len(pending) >= window:
            break
    while pending:
        yield pending.popleft().result()
        nxt = next(it, None)
        if nxt is not None:
            pending.append(submit(nxt))


def _in_processes(fn, shared, chunks, args, workers: int) -> Iterator[Any]:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    # fork where the platform has it: a script without a __main__ guard keeps working
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        yield from _in_order(lambda c: pool.submit(fn, shared, c[0], c[1], *args), chunks,
                             2 * workers)


def _on_dask(fn, shared, chunks, args, client) -> Iterator[Any]:
    remote = client.scatter(shared, broadcast=True)
    window = max(2 * len(client.scheduler_info().get("workers", {})), 2)
    yield from _in_order(lambda c: client.submit(fn, remote, c[0], c[1], *args, pure=False),
                         chunks, window)


#: How long :func:`dask_client` waits for a scheduler to answer [s].
SCHEDULER_TIMEOUT = 5.0


def dask_client(scheduler: str, timeout: float = SCHEDULER_TIMEOUT):
    """A ``dask.distributed.Client`` connected to the scheduler at ``scheduler`` (the caller
    closes it).

    Raises
    ------
    ConfigError
        dask.distributed is not installed; the address is not one; no scheduler answered
        within ``timeout`` seconds (:data:`SCHEDULER_TIMEOUT`: a dead address fails, it does
        not hang).

    Examples
    --------
    >>> from dask.distributed import LocalCluster
    >>> with LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster:
    ...     client = dask_client(cluster.scheduler_address)
    ...     n = len(client.scheduler_info()["workers"])
    ...     client.close()
    >>> n
    1
    """
    try:
        from dask.distributed import Client
    except ImportError:  # pragma: no cover
        raise ConfigError("scheduler: dask.distributed is not installed "
                          "(pip install 'gyricstab[dask]')") from None
    if not isinstance(scheduler, str):
        raise ConfigError(f"scheduler = {shown(scheduler)}: expected the address of a Dask "
                          "scheduler, a string such as 'tcp://host:8786'")
    try:
        return Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as err:
        raise ConfigError(f"scheduler = {shown(scheduler)}: no Dask scheduler answered within "
                          f"{timeout:g} s ({' '.join(str(err).split())})") from None


def progress_bar(total: int, initial: int, progress: bool | None, desc: str = "sweep"):
    """A tqdm progress bar on stderr, in points.

    ``progress`` None shows it only on a terminal and not under ``CI``.

    Examples
    --------
    >>> bar = progress_bar(10, 4, progress=False)     # 4 of 10 points already done
    >>> bar.total, bar.disable
    (10, True)
    >>> bar.close()
    """
    from tqdm import tqdm

    if progress is None:
        enabled = not os.environ.get("CI") and sys.stderr.isatty()
    else:
        enabled = bool(progress)
    return tqdm(total=total, initial=initial, unit="pt", disable=not enabled, file=sys.stderr,
                desc=desc)


# ------------------------------------------------------------------------------------------
# where chunks go
# ------------------------------------------------------------------------------------------
def csv_text(frame, header: bool) -> str:
    """A table's rows as they are written to a sweep CSV (``\\n`` line ends, no index; a
    missing value is an empty field).

    Examples
    --------
    >>> import pandas as pd
    >>> csv_text(pd.DataFrame({"a": [1.5, float("nan")], "b": ["x", ""]}), header=True)
    'a,b\\n1.5,x\\n,\\n'
    """
    return frame.to_csv(index=False, header=header, lineterminator="\n")


@dataclass(frozen=True)
class PartialFiles:
    """The files of a sweep in progress, named from its outputs.

    Attributes
    ----------
    path, modes_path : Path
        The final points table and modes table (``modes_path`` None: no modes table).
    partial, modes_partial : Path
        ``<path>.partial`` and ``<modes_path>.partial``: the rows so far.
    sidecar : Path
        ``<path>.partial.json``: what the partial files hold (format version, fingerprint,
        chunks done, and per file its byte length, line count and SHA-256), and the mode
        tracker's state after the last chunk.
    fallback : Path
        ``<path>.partial.fallback``: one line per chunk, the rows that left the batched path.
    locks : tuple of Path
        ``<path>.lock`` (and ``<modes_path>.lock``): held while the sweep runs.

    Examples
    --------
    >>> f = PartialFiles.of("out/a.csv", "out/a-modes.csv")
    >>> f.partial.name, f.sidecar.name, f.fallback.name, [p.name for p in f.locks]
    ('a.csv.partial', 'a.csv.partial.json', 'a.csv.partial.fallback', \
['a.csv.lock', 'a-modes.csv.lock'])
    """

    path: Path
    modes_path: Path | None
    partial: Path
    modes_partial: Path | None
    sidecar: Path
    fallback: Path
    locks: tuple[Path, ...]

    @classmethod
    def of(cls, path, modes_path=None) -> PartialFiles:
        """The files of a sweep writing ``path`` (and ``modes_path``)."""
        path = Path(path)
        modes_path = Path(modes_path) if modes_path is not None else None
        return cls(path=path, modes_path=modes_path, partial=_beside(path, ".partial"),
                   modes_partial=_beside(modes_path, ".partial") if modes_path else None,
                   sidecar=_beside(path, ".partial.json"),
                   fallback=_beside(path, ".partial.fallback"),
                   locks=tuple(_beside(p, ".lock") for p in (path, modes_path) if p))

    def tables(self) -> tuple[tuple[str, Path], ...]:
        """``(key, file)`` of the partial files that receive rows (and the fallback rows), in
        writing order; the key names the file in the sidecar."""
        return tuple((k, f) for k, f in (("points", self.partial),
                                         ("modes", self.modes_partial),
                                         ("fallback", self.fallback)) if f is not None)


def _beside(path: Path, ext: str) -> Path:
    return path.with_name(path.name + ext)


_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)
#: The largest sidecar read back [bytes] (a few kB in practice).
_MAX_SIDECAR = 4 * 2**20


def _write_all(fd: int, data: bytes, path: Path) -> None:
    """Write all of ``data`` (``os.write`` may write less, e.g. at a file-size limit)."""
    view = memoryview(data)
    try:
        while view:
            view = view[os.write(fd, view):]
    except OSError as err:
        raise ConfigError(f"{shown_path(path)}: cannot write: {err.strerror or err} (the "
                          "chunks written so far are kept: run the same sweep again to "
                          "resume)") from None


class _Table:
    """One partial file, open for appending, with its running length, lines and SHA-256."""

    def __init__(self, key: str, path: Path, fd: int, size: int = 0, lines: int = 0,
                 digest=None):
        self.key, self.path, self.fd = key, path, fd
        self.size, self.lines = size, lines
        self.digest = digest if digest is not None else hashlib.sha256()

    def write(self, data: bytes) -> None:
        _write_all(self.fd, data, self.path)
        self.digest.update(data)
        self.size += len(data)
        self.lines += data.count(b"\n")

    def record(self) -> dict:
        return {"bytes": self.size, "lines": self.lines, "sha256": self.digest.hexdigest()}

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


def _create(path: Path) -> int:
    """A new, empty file opened for appending: created exclusively, never through a link.

    An old file there (a stale partial, or a planted symbolic link) is removed first:
    ``unlink`` removes a link, never its target.  If a file appears between the two, the
    sweep refuses rather than write through it.
    """
    name = shown_path(path)
    try:
        if os.path.lexists(path):
            if path.is_dir() and not path.is_symlink():
                raise ConfigError(f"{name}: is a directory, expected a sweep's partial file")
            os.unlink(path)
        return os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_EXCL | _NOFOLLOW
                       | _CLOEXEC, 0o666)
    except FileExistsError:
        raise ConfigError(f"{name}: a file appeared there while the sweep created it; "
                          "refusing to write through it") from None
    except OSError as err:
        raise ConfigError(f"{name}: cannot create: {err.strerror or err}") from None


def _reopen(key: str, path: Path, rec: dict) -> tuple[_Table | None, str | None]:
    """The partial file ``path`` verified against its sidecar record: ``(table, None)``, its
    tail beyond the record cut off (a chunk the sidecar never recorded), or ``(None,
    reason)``."""
    name = path.name
    try:
        fd = os.open(path, os.O_RDWR | os.O_APPEND | _NOFOLLOW | _CLOEXEC)
    except FileNotFoundError:
        return None, f"{name} is missing"
    except OSError as err:
        if os.path.islink(path):
            return None, f"{name} is a symbolic link, not a partial file (the link is " \
                         "removed, its target left untouched)"
        return None, f"{name} cannot be opened ({err.strerror or err})"
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise _Mismatch(f"{name} is not a regular file")
        want, lines_want, sha_want = int(rec["bytes"]), int(rec["lines"]), str(rec["sha256"])
        if st.st_size < want:
            raise _Mismatch(f"{name} is shorter than its sidecar says ({st.st_size} of "
                            f"{want} bytes)")
        digest, lines, pos = hashlib.sha256(), 0, 0
        while pos < want:
            block = os.pread(fd, min(1 << 20, want - pos), pos)
            if not block:
                break
            digest.update(block)
            lines += block.count(b"\n")
            pos += len(block)
        if digest.hexdigest() != sha_want:
            raise _Mismatch(f"{name}: its first {want} bytes do not match the checksum its "
                            "sidecar records")
        if lines != lines_want:
            raise _Mismatch(f"{name} holds {lines} lines, its sidecar says {lines_want}")
        if st.st_size > want:
            os.ftruncate(fd, want)
    except _Mismatch as why:
        os.close(fd)
        return None, str(why)
    except (OSError, KeyError, TypeError, ValueError) as err:
        os.close(fd)
        return None, f"{name} cannot be checked against its sidecar ({err})"
    return _Table(key, path, fd, want, lines, digest), None


class _Mismatch(Exception):
    """A partial file that does not match its sidecar (internal: becomes a restart)."""


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep streamed to its file, returned by ``gs.sweep(..., return_frame=False)``.

    Attributes
    ----------
    path, modes_path : Path
        The tables written (``modes_path`` None: none).
    n_points : int
        Rows in the points table.
    verdicts, statuses : dict
        How many rows have each ``verdict`` and each ``status``.
    fallback_rows : tuple of int
        As ``df.attrs["fallback_rows"]`` of the frame.
    replaced : tuple of Path
        The outputs that existed before and were replaced, by an atomic rename, when the
        sweep completed.
    """

    path: Path
    modes_path: Path | None
    n_points: int
    verdicts: dict
    statuses: dict
    fallback_rows: tuple
    replaced: tuple


def count_table(path, columns=("verdict", "status")) -> dict:
    """How many rows of a sweep CSV have each value of ``columns``, read in blocks (bounded
    memory whatever the file's length).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "t.csv"
    >>> _ = p.write_text("verdict,status\\nstable,ok\\nerror,error\\nstable,ok\\n")
    >>> count_table(p)
    {'verdict': {'stable': 2, 'error': 1}, 'status': {'ok': 2, 'error': 1}}
    """
    import pandas as pd

    counts: dict = {c: {} for c in columns}
    for block in pd.read_csv(path, usecols=list(columns), keep_default_na=False, dtype=str,
                             chunksize=1 << 16):
        for c in columns:
            for v, n in block[c].value_counts(sort=False).items():
                counts[c][v] = counts[c].get(v, 0) + int(n)
    return counts


class SweepStream:
    """A sweep's tables written chunk by chunk, resumable, renamed into place when complete.

    While it is open it holds a lock on its outputs (``<path>.lock``, with ``filelock``): a
    second sweep on the same output refuses.  The partial files are created exclusively
    and never opened through a symbolic link.  After every chunk the sidecar records the
    format version, the fingerprint, the chunks done and, per partial file, its byte
    length, line count and SHA-256; a rerun resumes only when every one of them matches
    (else it starts again from zero and :attr:`restarted` says why).  An existing output is
    replaced only by the atomic rename of :meth:`finish`, after the last chunk.

    Parameters
    ----------
    path : str or Path
        The points table to write.
    modes_path : str or Path, optional
        The modes table to write too.
    fingerprint : str
        Identifies the sweep (its plan, chunk size and tables): a partial run is resumed only
        when its sidecar records the same.
    chunk_size, n_points : int, optional
        The sweep's chunking: when given, the points table's line count is checked against
        the chunks the sidecar says are done (a header and ``min(chunks * chunk_size,
        n_points)`` rows).

    Attributes
    ----------
    chunks_done : int
    restarted : str or None
        Why a partial run found there was not resumed (None: resumed, or nothing there).
    tracker_state : dict or None
        The mode tracker's state the resumed run had recorded.
    fallback_rows : list of int

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import pandas as pd
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "t.csv"
    >>> s = SweepStream(out, None, "fp")
    >>> s.open()
    0
    >>> s.append(pd.DataFrame({"x": [1.0]}), None, header=True, fallback=(0,))
    >>> s.close()                              # interrupted: one chunk is in
    >>> s = SweepStream(out, None, "fp")
    >>> s.open()
    1
    >>> s.append(pd.DataFrame({"x": [2.0]}), None, header=False)
    >>> s.finish()
    ()
    >>> out.read_text(), s.fallback_rows
    ('x\\n1.0\\n2.0\\n', [0])
    >>> sorted(p.name for p in out.parent.iterdir())
    ['t.csv']
    """

    def __init__(self, path, modes_path, fingerprint: str, *, chunk_size: int | None = None,
                 n_points: int | None = None):
        self.files = PartialFiles.of(path, modes_path)
        self.fingerprint = fingerprint
        self.chunk_size, self.n_points = chunk_size, n_points
        self.chunks_done = 0
        self.tracker_state: dict | None = None
        self.fallback_rows: list[int] = []
        self.restarted: str | None = None
        self._tables: list[_Table] = []
        self._locks: list = []

    @property
    def path(self) -> Path:
        """The points table this stream writes."""
        return self.files.path

    @property
    def partial(self) -> Path:
        """``<path>.partial``, the points table so far."""
        return self.files.partial

    def __enter__(self) -> SweepStream:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def open(self) -> int:
        """Lock the outputs, then resume a matching partial run or start afresh; returns the
        number of chunks already done.

        Raises
        ------
        ConfigError
            Another sweep holds the lock on an output; an output's folder cannot be made; a
            partial file cannot be created.
        """
        for p in (self.files.path, self.files.modes_path):
            if p is not None:
                try:
                    p.parent.mkdir(parents=True, exist_ok=True)
                except OSError as err:
                    raise ConfigError(f"{shown_path(p)}: cannot make its folder: "
                                      f"{err.strerror or err}") from None
        self._lock()
        try:
            meta, why = self._read_sidecar()
            if meta is not None:
                why = self._resume(meta)
            if meta is None or why is not None:
                self._start()
            self.restarted = why
        except BaseException:
            self.close()
            raise
        return self.chunks_done

    def _lock(self) -> None:
        from filelock import FileLock, Timeout

        for lock_path in self.files.locks:
            lock = FileLock(str(lock_path), timeout=0)
            try:
                lock.acquire()
            except Timeout:
                self.close()
                raise ConfigError(f"{shown_path(lock_path.with_suffix(''))}: another sweep is "
                                  f"writing this output (it holds {lock_path.name}); wait for "
                                  "it to finish, or write to another file") from None
            except OSError as err:
                self.close()
                raise ConfigError(f"{shown_path(lock_path)}: cannot lock the output: "
                                  f"{err.strerror or err}") from None
            self._locks.append((lock_path, lock))

    def _read_sidecar(self) -> tuple[dict | None, str | None]:
        """The sidecar, or (None, why it is not usable: None when there is no partial run)."""
        f = self.files
        for p in (f.sidecar, *(p for _, p in f.tables())):
            if os.path.isdir(p) and not os.path.islink(p):  # no file of a partial run
                raise ConfigError(f"{shown_path(p)}: a directory where the sweep keeps its "
                                  "partial run: remove or rename it, or write to another file")
        if not os.path.lexists(f.sidecar):
            present = [p.name for _, p in f.tables() if os.path.lexists(p)]
            return None, (f"{present[0]} has no sidecar {f.sidecar.name}" if present else None)
        try:
            meta = json.loads(read_input(f.sidecar, limit=_MAX_SIDECAR))
        except (ConfigError, ValueError, RecursionError) as err:  # (JSON nested too deep)
            why = type(err).__name__ if isinstance(err, RecursionError) else err
            return None, f"its sidecar {f.sidecar.name} is unreadable ({why})"
        if not isinstance(meta, dict):
            return None, f"its sidecar {f.sidecar.name} is not a table"
        return meta, None

    def _resume(self, meta: dict) -> str | None:
        """Reopen and verify every partial file; None when resumed, else why not."""
        f = self.files
        version = meta.get("format_version")
        if version != FORMAT_VERSION:
            return (f"the partial run is of format version {version!r}, this gyricstab "
                    f"writes version {FORMAT_VERSION}")
        if meta.get("fingerprint") != self.fingerprint:
            return "the sweep changed (its system, axes, mode, chunk size or tables differ " \
                   "from the partial run's)"
        try:
            chunks, records = int(meta["chunks"]), meta["tables"]
            if isinstance(meta["chunks"], bool) or chunks < 0 or not isinstance(records, dict):
                raise ValueError(meta["chunks"])
            why = self._check_counts(chunks, records)
            if why is not None:
                return why
            tracker = meta.get("tracker")
            state = None
            if f.modes_partial is not None and chunks:
                state = _tracker_from_text(tracker)
        except (KeyError, TypeError, ValueError, OSError) as err:
            return f"its sidecar {f.sidecar.name} is malformed ({type(err).__name__}: {err})"
        for key, p in f.tables():
            table, why = _reopen(key, p, records[key])
            if why is not None:
                return why
            self._tables.append(table)
        fb = next(t for t in self._tables if t.key == "fallback")
        text = os.pread(fb.fd, fb.size, 0).decode("ascii", "replace")
        try:
            self.fallback_rows = [int(x) for x in text.split()]
        except ValueError:
            return f"{f.fallback.name} holds something other than row numbers"
        self.tracker_state = state
        self.chunks_done = chunks
        return None

    def _check_counts(self, chunks: int, records: dict) -> str | None:
        """The sidecar's chunk count against the line counts it records."""
        for key, _ in self.files.tables():
            rec = records[key]
            if not all(isinstance(rec[k], int) and not isinstance(rec[k], bool)
                       for k in ("bytes", "lines")) or not isinstance(rec["sha256"], str):
                raise ValueError(f"tables.{key}")
        if records["fallback"]["lines"] != chunks:
            return (f"its sidecar says {chunks} chunks are done, but records "
                    f"{records['fallback']['lines']} chunks of fallback rows")
        if self.chunk_size is not None and self.n_points is not None:
            n_chunks = -(-self.n_points // self.chunk_size)
            if chunks > n_chunks:
                return f"its sidecar says {chunks} chunks are done, of {n_chunks}"
            rows = min(chunks * self.chunk_size, self.n_points)
            want = rows + 1 if chunks else 0
            if records["points"]["lines"] != want:
                return (f"its sidecar says {chunks} chunks ({rows} points) are done, but "
                        f"records {records['points']['lines']} lines of points")
        return None

    def _start(self) -> None:
        for t in self._tables:
            t.close()
        self._tables = [_Table(key, p, _create(p)) for key, p in self.files.tables()]
        self.chunks_done = 0
        self.fallback_rows = []
        self.tracker_state = None
        self._write_sidecar(None)

    def append(self, frame, mframe, header: bool, tracker_state: dict | None = None,
               fallback: Sequence[int] = ()) -> None:
        """Append one chunk: its rows, its modes rows, the rows of it that left the batched
        path (each file flushed to disk); then the sidecar, with the tracker's state.

        Raises
        ------
        ConfigError
            A file cannot be written (the disk is full, a file-size limit): the chunks
            written before are kept, and the same sweep run again resumes after them.
        """
        texts = {"points": csv_text(frame, header),
                 "modes": csv_text(mframe, header) if mframe is not None else "",
                 "fallback": " ".join(str(i) for i in fallback) + "\n"}
        for t in self._tables:
            t.write(texts[t.key].encode("utf-8"))
            os.fsync(t.fd)
        self.fallback_rows.extend(fallback)
        self.chunks_done += 1
        self._write_sidecar(tracker_state)

    def _write_sidecar(self, tracker_state: dict | None) -> None:
        meta = {"format_version": FORMAT_VERSION, "fingerprint": self.fingerprint,
                "chunks": self.chunks_done,
                "tables": {t.key: t.record() for t in self._tables},
                "tracker": _tracker_to_text(tracker_state)}
        try:
            with atomic_path(self.files.sidecar) as tmp:
                tmp.write_text(json.dumps(meta))
        except OSError as err:
            raise ConfigError(f"{shown_path(self.files.sidecar)}: cannot write: "
                              f"{err.strerror or err} (the chunks recorded before are kept: "
                              "run the same sweep again to resume)") from None

    def finish(self) -> tuple[Path, ...]:
        """Rename the complete tables into place (an existing output is replaced only here,
        atomically), remove the bookkeeping files and release the lock.  Returns the
        outputs that existed and were replaced."""
        f = self.files
        for t in self._tables:
            t.close()
        replaced = []
        for part, final in ((f.partial, f.path), (f.modes_partial, f.modes_path)):
            if part is not None:
                if os.path.lexists(final):
                    replaced.append(final)
                os.replace(part, final)
        for p in (f.sidecar, f.fallback):
            with contextlib.suppress(FileNotFoundError):
                p.unlink()
        for p in replaced:
            _log.info("replaced %s with the complete sweep (atomic rename)", p)
        self.close()
        return tuple(replaced)

    def close(self) -> None:
        """Close the files and release the lock, keeping the partial files (an interrupted
        run resumes from them)."""
        for t in self._tables:
            t.close()
        while self._locks:
            lock_path, lock = self._locks.pop()
            # removed while still held: whoever opens it next makes a new one
            with contextlib.suppress(OSError):
                lock_path.unlink()
            lock.release()


def _tracker_to_text(state: dict | None) -> str | None:
    if state is None:
        return None
    buf = io.BytesIO()
    _save_tracker(buf, state)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _tracker_from_text(text) -> dict:
    if not isinstance(text, str):
        raise ValueError("no tracker state")
    return load_tracker_state(io.BytesIO(base64.b64decode(text, validate=True)))


def _save_tracker(target, state: dict) -> None:
    arrays = {"next_id": np.array(state["next_id"])}
    for key in ("prev", "line_first"):
        if state[key] is not None:
            arrays[f"{key}_Y"], arrays[f"{key}_ids"] = state[key]
    np.savez(target, **arrays)


def save_tracker_state(path, state: dict) -> None:
    """Write a mode tracker's state (``prev`` and ``line_first``: None or (shapes, ids);
    ``next_id``) to an ``.npz`` file, atomically.  (A sweep keeps it in its sidecar.)

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import numpy as np
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "t.npz"
    >>> save_tracker_state(p, {"prev": (np.eye(2), np.array([0, 1])), "line_first": None,
    ...                        "next_id": 2})
    >>> st = load_tracker_state(p)
    >>> st["next_id"], st["line_first"], st["prev"][1].tolist()
    (2, None, [0, 1])
    """
    with atomic_path(path) as tmp:
        _save_tracker(tmp, state)


def load_tracker_state(path) -> dict:
    """Read what :func:`save_tracker_state` wrote (a path or a binary file object)."""
    with np.load(path, allow_pickle=False) as z:
        st: dict = {"next_id": int(z["next_id"])}
        for key in ("prev", "line_first"):
            st[key] = (z[f"{key}_Y"], z[f"{key}_ids"]) if f"{key}_Y" in z else None
    return st

# ------------------------------------------------------------------------------------------
# how they come back
# ------------------------------------------------------------------------------------------
def read_sweep(path):
    """Read a table written by a sweep, with the dtypes it had.

    Parameters
    ----------
    path : str or Path
        A points table (``gs.sweep(..., path=)``, ``gyricstab sweep``: the axis columns then
        :data:`~gyricstab.analysis.sweep.COLUMNS`) or a modes table (``modes_path=``,
        ``--modes``: the axis columns then :data:`~gyricstab.analysis.sweep.MODE_COLUMNS`),
        told apart by their columns.

    Returns
    -------
    pandas.DataFrame
        A points table as :func:`gyricstab.sweep` returned it: axis columns and real values
        ``float``, ``stiffness_negative`` and ``stiffness_zero`` ``Int64`` and
        ``damping_pervasive`` ``boolean`` (``<NA>`` where the sweep wrote none), the text
        columns ``str`` (``""`` where empty).  ``df.attrs["fallback_rows"]`` is not in the
        file, so not in the frame.  A modes table: ``point``, ``mode``, ``branch`` and
        ``krein`` ``int64``, the rest ``float``, ``label`` ``str``.

    Raises
    ------
    ConfigError
        No such file, or not a sweep table (the columns it lacks are named).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import gyricstab as gs
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "k.csv"
    >>> df = gs.sweep(gs.plate_antenna(length=120.0, width=80.0),
    ...               {"tethers.stiffness": [2e4, 100.0]}, path=out, progress=False)
    >>> back = gs.read_sweep(out)
    >>> back["status"].tolist(), back["stiffness_zero"].tolist()
    (['ok', 'no_equilibrium'], [0, <NA>])
    >>> back.equals(df)
    True
    """
    import pandas as pd

    path = Path(check_path(path))
    if not path.is_file():
        what = "a directory, not a sweep CSV" if path.is_dir() else "no such file"
        raise ConfigError(f"{path}: {what}")
    try:
        header = list(pd.read_csv(path, nrows=0).columns)
        if all(c in header for c in COLUMNS):
            table, typed = COLUMNS, typed_points
            missing_ok = (*FLOAT_COLUMNS, *COUNT_COLUMNS, "damping_pervasive")
        elif all(c in header for c in MODE_COLUMNS):
            table, typed = MODE_COLUMNS, typed_modes
            missing_ok = MODE_FLOAT_COLUMNS
        else:
            missing = [c for c in COLUMNS if c not in header]
            raise ConfigError(f"{path}: not a sweep table: no column(s) {missing}")
        axis_columns = [c for c in header if c not in table]
        # only an empty field is missing (a message may read "nan"), and only in the
        # columns that can be missing
        df = pd.read_csv(path, keep_default_na=False,
                         na_values={c: [""] for c in (*axis_columns, *missing_ok)})
        if table is COLUMNS:
            df["damping_pervasive"] = df["damping_pervasive"].map(_pervasive)
            for c in COUNT_COLUMNS:
                df[c] = df[c].fillna(-1)
        out = typed(df, axis_columns)
        if table is COLUMNS:
            _check_words(out, path)
        return out
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError,
            ValueError, TypeError) as err:
        if isinstance(err, ConfigError):
            raise
        raise ConfigError(f"{path}: not a sweep table ({type(err).__name__}: "
                          f"{' '.join(str(err).split())})") from None


def _check_words(df, path) -> None:
    """Every row's status and verdict one of the sweep's words: a row cut short (a file
    truncated mid-row reads its missing fields as empty) or edited is named, not drawn."""
    from ..model.status import STATUSES
    from ..theory.theorems import VERDICTS

    for column, words in (("status", STATUSES), ("verdict", (*VERDICTS, *STATUSES))):
        bad = np.flatnonzero(~df[column].astype(str).isin(words).to_numpy())
        if len(bad):
            raise ConfigError(f"{shown_path(path)}: row {int(bad[0]) + 1} has {column} "
                              f"{shown(df[column].iloc[bad[0]])}: expected one of "
                              f"{list(words)} (a file cut short or edited?)")


def _pervasive(v):
    if v is None or (isinstance(v, float) and np.isnan(v)):
        return None
    return v if isinstance(v, bool) else str(v) == "True"
