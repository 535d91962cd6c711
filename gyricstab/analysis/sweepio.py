"""Sweep input and output: the chunks' files, resuming, reading back, and where chunks run.

One job: move a sweep's chunks between the engine (:mod:`gyricstab.analysis.sweep`, which
evaluates them) and the outside world, in order:

* where they run: :func:`run_chunks` evaluates chunks in this process, in local processes or on
  a Dask cluster (:func:`dask_client`) and yields their results in chunk order, with a bounded
  number in flight; :func:`progress_bar` shows how far it got;
* where they go: :class:`SweepStream` appends each chunk's rows to ``<out>.partial`` (and the
  modes table's to ``<modes>.partial``), records after every chunk in a sidecar
  ``<out>.partial.json`` how many chunks are in and the byte length of each file, keeps the
  rows that left the batched path in ``<out>.partial.fallback`` and the mode tracker's state
  in ``<out>.partial.npz``, and renames the files into place when the sweep is complete.  A
  rerun of an interrupted sweep (same fingerprint) truncates the files to the last complete
  chunk and goes on from there;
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

import json
import os
import sys
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..model.files import atomic_path
from .sweepschema import (
    COLUMNS,
    COUNT_COLUMNS,
    FLOAT_COLUMNS,
    MODE_COLUMNS,
    MODE_FLOAT_COLUMNS,
    typed_modes,
    typed_points,
)

__all__ = [
    "PartialFiles",
    "SweepStream",
    "csv_text",
    "dask_client",
    "load_tracker_state",
    "progress_bar",
    "read_sweep",
    "run_chunks",
    "save_tracker_state",
]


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


def dask_client(scheduler: str):
    """A ``dask.distributed.Client`` connected to the scheduler at ``scheduler`` (the caller
    closes it).

    Raises
    ------
    ConfigError
        dask.distributed is not installed.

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
    return Client(scheduler)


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
        ``<path>.partial.json``: fingerprint, chunks done, byte length of each file.
    fallback : Path
        ``<path>.partial.fallback``: one line per chunk, the rows that left the batched path.
    tracker : Path
        ``<path>.partial.npz``: the mode tracker's state after the last chunk.

    Examples
    --------
    >>> f = PartialFiles.of("out/a.csv", "out/a-modes.csv")
    >>> f.partial.name, f.sidecar.name, f.fallback.name, f.tracker.name
    ('a.csv.partial', 'a.csv.partial.json', 'a.csv.partial.fallback', 'a.csv.partial.npz')
    """

    path: Path
    modes_path: Path | None
    partial: Path
    modes_partial: Path | None
    sidecar: Path
    fallback: Path
    tracker: Path

    @classmethod
    def of(cls, path, modes_path=None) -> PartialFiles:
        """The files of a sweep writing ``path`` (and ``modes_path``)."""
        path = Path(path)
        modes_path = Path(modes_path) if modes_path is not None else None
        sidecar = _beside(path, ".partial.json")
        return cls(path=path, modes_path=modes_path, partial=_beside(path, ".partial"),
                   modes_partial=_beside(modes_path, ".partial") if modes_path else None,
                   sidecar=sidecar, fallback=_beside(path, ".partial.fallback"),
                   tracker=sidecar.with_suffix(".npz"))

    def tables(self) -> tuple[Path, ...]:
        """The partial files that receive rows (and the fallback rows), in writing order."""
        return tuple(f for f in (self.partial, self.modes_partial, self.fallback)
                     if f is not None)


def _beside(path: Path, ext: str) -> Path:
    return path.with_name(path.name + ext)


def _size(path: Path | None) -> int:
    return path.stat().st_size if path is not None and path.exists() else 0


class SweepStream:
    """A sweep's tables written chunk by chunk, resumable, renamed into place when complete.

    Parameters
    ----------
    path : str or Path
        The points table to write.
    modes_path : str or Path, optional
        The modes table to write too.
    fingerprint : str
        Identifies the sweep (its plan, chunk size and tables): a partial run is resumed only
        when its sidecar records the same.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import pandas as pd
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "t.csv"
    >>> s = SweepStream(out, None, "fp")
    >>> s.open()
    0
    >>> s.append(pd.DataFrame({"x": [1.0]}), None, header=True, fallback=(0,))
    >>> SweepStream(out, None, "fp").open()     # an interrupted run: one chunk is in
    1
    >>> s.append(pd.DataFrame({"x": [2.0]}), None, header=False)
    >>> s.finish()
    >>> out.read_text(), s.fallback_rows
    ('x\\n1.0\\n2.0\\n', [0])
    """

    def __init__(self, path, modes_path, fingerprint: str):
        self.files = PartialFiles.of(path, modes_path)
        self.fingerprint = fingerprint
        self.chunks_done = 0
        self.tracker_state: dict | None = None
        self.fallback_rows: list[int] = []

    @property
    def path(self) -> Path:
        """The points table this stream writes."""
        return self.files.path

    @property
    def partial(self) -> Path:
        """``<path>.partial``, the points table so far."""
        return self.files.partial

    def open(self) -> int:
        """Resume if a matching partial run exists, else start afresh; returns the number of
        chunks already done."""
        meta = self._read_sidecar()
        if self._resumable(meta):
            self._resume(meta)
        else:
            self._start()
        return self.chunks_done

    def _read_sidecar(self) -> dict | None:
        try:
            return json.loads(self.files.sidecar.read_text())
        except (OSError, ValueError):
            return None

    def _resumable(self, meta: dict | None) -> bool:
        f = self.files
        return bool(meta and meta.get("fingerprint") == self.fingerprint
                    and f.partial.exists()
                    and (f.modes_partial is None or f.modes_partial.exists())
                    and f.fallback.exists() and "fallback_bytes" in meta)

    def _resume(self, meta: dict) -> None:
        f = self.files
        _truncate(f.partial, meta["bytes"])
        _truncate(f.fallback, meta["fallback_bytes"])
        self.fallback_rows = [int(x) for x in f.fallback.read_text().split()]
        if f.modes_partial is not None:
            _truncate(f.modes_partial, meta["modes_bytes"])
            if f.tracker.exists():
                self.tracker_state = load_tracker_state(f.tracker)
        self.chunks_done = int(meta["chunks"])

    def _start(self) -> None:
        self.files.path.parent.mkdir(parents=True, exist_ok=True)
        for p in self.files.tables():
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(b"")
        self.chunks_done = 0
        self._write_sidecar()

    def append(self, frame, mframe, header: bool, tracker_state: dict | None = None,
               fallback: Sequence[int] = ()) -> None:
        """Append one chunk: its rows, its modes rows, the rows of it that left the batched
        path; then the tracker's state and the sidecar."""
        f = self.files
        self.fallback_rows.extend(fallback)
        texts = [(p, csv_text(df, header))
                 for p, df in ((f.partial, frame), (f.modes_partial, mframe)) if p is not None]
        texts.append((f.fallback, " ".join(str(i) for i in fallback) + "\n"))
        for p, text in texts:
            with open(p, "a", encoding="utf-8", newline="") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
        self.chunks_done += 1
        if tracker_state is not None:
            save_tracker_state(f.tracker, tracker_state)
        self._write_sidecar()

    def _write_sidecar(self) -> None:
        f = self.files
        meta = {"fingerprint": self.fingerprint, "chunks": self.chunks_done,
                "bytes": _size(f.partial), "modes_bytes": _size(f.modes_partial),
                "fallback_bytes": _size(f.fallback)}
        with atomic_path(f.sidecar) as tmp:
            tmp.write_text(json.dumps(meta))

    def finish(self) -> None:
        """Rename the complete tables into place and remove the bookkeeping files."""
        f = self.files
        os.replace(f.partial, f.path)
        if f.modes_partial is not None:
            os.replace(f.modes_partial, f.modes_path)
        for p in (f.sidecar, f.tracker, f.fallback):
            if p.exists():
                p.unlink()


def _truncate(path: Path, size: int) -> None:
    with open(path, "r+b") as fh:
        fh.truncate(size)


def save_tracker_state(path, state: dict) -> None:
    """Write a mode tracker's state (``prev`` and ``line_first``: None or (shapes, ids);
    ``next_id``) to an ``.npz`` file, atomically.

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
    arrays = {"next_id": np.array(state["next_id"])}
    for key in ("prev", "line_first"):
        if state[key] is not None:
            arrays[f"{key}_Y"], arrays[f"{key}_ids"] = state[key]
    with atomic_path(path) as tmp:
        np.savez(tmp, **arrays)


def load_tracker_state(path) -> dict:
    """Read what :func:`save_tracker_state` wrote."""
    with np.load(path) as z:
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

    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such file")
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
        return typed(df, axis_columns)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError,
            ValueError, TypeError) as err:
        if isinstance(err, ConfigError):
            raise
        raise ConfigError(f"{path}: not a sweep table ({type(err).__name__}: "
                          f"{' '.join(str(err).split())})") from None


def _pervasive(v):
    if v is None or (isinstance(v, float) and np.isnan(v)):
        return None
    return v if isinstance(v, bool) else str(v) == "True"
