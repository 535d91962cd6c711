"""A sweep's files: links never followed, one sweep per output, verified resume, atomic
replacement, huge grids, a dead scheduler, a full disk, a killed Dask worker (issue 14)."""

from __future__ import annotations

import concurrent.futures
import importlib
import json
import logging
import os
import shutil
import signal
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from filelock import FileLock

import gyricstab as gs
from gyricstab import cli
from gyricstab.analysis.sweep import MAX_FRAME_POINTS, sweep
from gyricstab.analysis.sweepio import SweepSummary
from gyricstab.analysis.sweepschema import FORMAT_VERSION
from gyricstab.errors import ConfigError, GyricstabError
from gyricstab.model.spec import Axis

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "sweeps" / "systems"
sweep_mod = importlib.import_module("gyricstab.analysis.sweep")

SYSTEM = gs.plate_antenna(length=120.0, width=80.0)
# 9 points in 5 chunks of 2
AXES = {"orbit.rate": [0.3, 1.0, 3.0], "tethers.stiffness": [3e3, 3e4, 1e5]}
KW = dict(workers=1, chunk_size=2, progress=False)


def _run(d: Path, name="out", axes=AXES, **kw):
    out, modes = d / f"{name}.csv", d / f"{name}-modes.csv"
    return sweep(SYSTEM, axes, path=out, modes_path=modes, **KW, **kw), out, modes


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run: its frame and the bytes of its two tables."""
    d = tmp_path_factory.mktemp("ref")
    df, out, modes = _run(d)
    return df, out.read_bytes(), modes.read_bytes()


def _interrupt(monkeypatch, d: Path, after: int = 3, axes=AXES) -> None:
    """A run killed (KeyboardInterrupt) after ``after`` chunks are written."""
    real = sweep_mod.evaluate_chunk
    calls = {"n": 0}

    def dying(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] > after:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(sweep_mod, "evaluate_chunk", dying)
    with pytest.raises(KeyboardInterrupt):
        _run(d, axes=axes)
    monkeypatch.setattr(sweep_mod, "evaluate_chunk", real)
    meta = json.loads((d / "out.csv.partial.json").read_text())
    assert meta["chunks"] == after


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """The files of a run interrupted after 3 of its 5 chunks."""
    d = tmp_path_factory.mktemp("interrupted")
    with pytest.MonkeyPatch.context() as mp:
        _interrupt(mp, d)
    return d


def _copy_interrupted(src: Path, d: Path) -> None:
    for p in src.iterdir():
        shutil.copyfile(p, d / p.name)


def _no_work(monkeypatch):
    def fail(*args, **kwargs):
        raise AssertionError("a chunk was evaluated")

    monkeypatch.setattr(sweep_mod, "evaluate_chunk", fail)


# -- 1. partial files: never through a link, created exclusively ---------------------------
@pytest.mark.parametrize("planted", ["out.csv.partial", "out-modes.csv.partial",
                                     "out.csv.partial.fallback", "out.csv.partial.json",
                                     "out.csv", "out-modes.csv"])
def test_a_planted_symlink_is_never_followed(tmp_path, reference, capsys, planted):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (tmp_path / planted).symlink_to(victim)
    _, out, modes = _run(tmp_path)
    assert victim.read_text() == "precious\n"  # neither truncated nor written through
    assert out.read_bytes() == reference[1] and modes.read_bytes() == reference[2]
    assert not out.is_symlink() and not modes.is_symlink()  # the link itself was replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out-modes.csv", "out.csv",
                                                          "victim.txt"]
    if planted.endswith(".partial"):  # a link where a partial run would be: said
        assert "restarting" in capsys.readouterr().err


def test_a_symlinked_partial_with_a_sidecar_is_replaced_not_followed(tmp_path, reference,
                                                                     monkeypatch, capsys):
    _interrupt(monkeypatch, tmp_path)
    partial = tmp_path / "out.csv.partial"
    victim = tmp_path / "victim.csv"
    victim.write_bytes(partial.read_bytes() + b"precious\n")  # as long as the sidecar says
    partial.unlink()
    partial.symlink_to(victim)
    _run(tmp_path)
    assert victim.read_bytes().endswith(b"precious\n")
    assert "restarting" in capsys.readouterr().err
    assert (tmp_path / "out.csv").read_bytes() == reference[1]


def test_a_planted_symlink_as_the_lock_refuses_and_leaves_its_target(tmp_path, monkeypatch):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (tmp_path / "out.csv.lock").symlink_to(victim)
    _no_work(monkeypatch)
    with pytest.raises(ConfigError, match="cannot lock the output"):
        _run(tmp_path)
    assert victim.read_text() == "precious\n"
    assert not (tmp_path / "out.csv.partial").exists()


# -- 2. one sweep per output ----------------------------------------------------------------
def test_a_second_sweep_on_one_output_refuses(tmp_path, monkeypatch):
    out = tmp_path / "out.csv"
    _no_work(monkeypatch)
    with FileLock(str(tmp_path / "out.csv.lock"), timeout=0):  # a sweep is writing it
        with pytest.raises(ConfigError) as err:
            _run(tmp_path)
        assert str(out) in str(err.value) and "another sweep is writing" in str(err.value)
        # nothing touched: the running sweep's files are its own
        assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv.lock"]
    # the modes table is locked too
    with FileLock(str(tmp_path / "out-modes.csv.lock"), timeout=0):
        with pytest.raises(ConfigError, match=r"out-modes\.csv: another sweep"):
            _run(tmp_path)


def test_a_second_sweep_from_the_command_line_is_exit_2(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(f'system = "{SYSTEMS / "plate-120x80.toml"}"\n'
                    '[[axes]]\npath = "orbit.rate"\nvalues = [0.5, 2.0]\n')
    out = tmp_path / "o.csv"
    # another process holds the lock
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, filelock, time\n"
         "with filelock.FileLock(sys.argv[1], timeout=0):\n"
         "    print('held', flush=True); time.sleep(60)\n", str(tmp_path / "o.csv.lock")],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        code = cli.main(["sweep", str(spec), "-o", str(out), "--quiet", "--workers", "1"])
    finally:
        holder.kill()
        holder.wait()
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert f"{out}: another sweep is writing this output" in err
    assert not out.exists() and not (tmp_path / "o.csv.partial").exists()
    # once it is gone, the sweep runs
    assert cli.main(["sweep", str(spec), "-o", str(out), "--quiet", "--workers", "1"]) == 0
    assert len(pd.read_csv(out)) == 2 and not (tmp_path / "o.csv.lock").exists()


# -- 3. a verified resume -------------------------------------------------------------------
def _edit_sidecar(d: Path, edit) -> None:
    p = d / "out.csv.partial.json"
    meta = json.loads(p.read_text())
    edit(meta)
    p.write_text(json.dumps(meta))


def _flip_byte(path: Path, at: int) -> None:
    b = bytearray(path.read_bytes())
    b[at] = ord("7") if b[at] != ord("7") else ord("8")
    path.write_bytes(bytes(b))


def _nul_pad(path: Path, n: int) -> None:
    b = path.read_bytes()
    path.write_bytes(b[:-n] + b"\0" * n)  # same length, its end NULs


TAMPERS = {
    "chunks+5": (lambda d: _edit_sidecar(d, lambda m: m.update(chunks=m["chunks"] + 5)),
                 "chunks"),
    "chunks-1": (lambda d: _edit_sidecar(d, lambda m: m.update(chunks=m["chunks"] - 1)),
                 "chunks"),
    "truncated": (lambda d: (d / "out.csv.partial").write_bytes(
        (d / "out.csv.partial").read_bytes()[:-30]), "shorter than its sidecar says"),
    "nul-padded": (lambda d: _nul_pad(d / "out.csv.partial", 30), "checksum"),
    "byte-flipped": (lambda d: _flip_byte(d / "out.csv.partial", 200), "checksum"),
    "modes-flipped": (lambda d: _flip_byte(d / "out-modes.csv.partial", 300), "checksum"),
    "modes-missing": (lambda d: (d / "out-modes.csv.partial").unlink(), "missing"),
    "fallback-edited": (lambda d: (d / "out.csv.partial.fallback").write_text("\n\n0\n"),
                        "checksum"),
    "schema-version": (lambda d: _edit_sidecar(
        d, lambda m: m.update(format_version=FORMAT_VERSION - 1)), "format version"),
    "sidecar-garbage": (lambda d: (d / "out.csv.partial.json").write_bytes(b"\xff{"),
                        "unreadable"),
    "sidecar-nested": (lambda d: (d / "out.csv.partial.json").write_bytes(
        b"[" * 100_000 + b"]" * 100_000), "unreadable (RecursionError)"),
    "sidecar-missing": (lambda d: (d / "out.csv.partial.json").unlink(), "no sidecar"),
    "sidecar-lines": (lambda d: _edit_sidecar(
        d, lambda m: m["tables"]["points"].update(lines=m["tables"]["points"]["lines"] + 2)),
        "lines"),
    "tracker-gone": (lambda d: _edit_sidecar(d, lambda m: m.update(tracker=None)),
                     "malformed"),
}


@pytest.mark.parametrize("tamper", list(TAMPERS))
def test_a_tampered_partial_run_restarts_and_says_why(tmp_path, reference, interrupted,
                                                      capsys, tamper):
    _copy_interrupted(interrupted, tmp_path)
    edit, reason = TAMPERS[tamper]
    edit(tmp_path)
    df, out, modes = _run(tmp_path)
    err = capsys.readouterr().err
    assert "restarting" in err and reason in err and "resuming" not in err
    assert err.count("\n") == 1
    assert out.read_bytes() == reference[1] and modes.read_bytes() == reference[2]
    pd.testing.assert_frame_equal(df, reference[0], check_exact=True)
    assert df.attrs["fallback_rows"] == reference[0].attrs["fallback_rows"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out-modes.csv", "out.csv"]


@pytest.mark.parametrize("name", ["out.csv.partial.json", "out.csv.partial"])
def test_a_directory_in_place_of_a_partial_file_is_refused_and_the_run_kept(
        tmp_path, interrupted, name):
    _copy_interrupted(interrupted, tmp_path)
    kept = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    target = tmp_path / name
    kept.pop(name)
    target.unlink()
    target.mkdir()
    with pytest.raises(ConfigError, match=f"{name}: a directory where the sweep keeps its "
                                          "partial run"):
        _run(tmp_path)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == kept


def test_a_tail_beyond_the_last_recorded_chunk_is_cut_and_the_run_resumes(
        tmp_path, reference, interrupted, capsys):
    # killed between writing a chunk's rows and recording them: the rows are there, the
    # sidecar does not count them
    _copy_interrupted(interrupted, tmp_path)
    with open(tmp_path / "out.csv.partial", "ab") as fh:
        fh.write(b"0.3,1e6,half a row")
    with open(tmp_path / "out-modes.csv.partial", "ab") as fh:
        fh.write(b"\0" * 100)
    capsys.readouterr()
    df, out, modes = _run(tmp_path)
    err = capsys.readouterr().err
    assert "resuming" in err and "6 of 9 points already done" in err
    assert out.read_bytes() == reference[1] and modes.read_bytes() == reference[2]
    assert df.attrs["fallback_rows"] == reference[0].attrs["fallback_rows"]
    # a frame read back after a resume has the attrs of one kept in memory
    assert df.attrs == reference[0].attrs and df.attrs["system"] is not None


def test_a_changed_spec_restarts_and_says_so(tmp_path, interrupted, capsys):
    _copy_interrupted(interrupted, tmp_path)
    changed = {**AXES, "orbit.rate": [0.3, 1.0, 2.0]}
    df, out, modes = _run(tmp_path, axes=changed)
    err = capsys.readouterr().err
    assert "restarting" in err and "the sweep changed" in err
    _, fout, fmodes = _run(tmp_path, name="fresh", axes=changed)
    assert out.read_bytes() == fout.read_bytes() and modes.read_bytes() == fmodes.read_bytes()
    assert df["orbit.rate"].unique().tolist() == [0.3, 1.0, 2.0]


def test_the_sidecar_records_what_resume_verifies(tmp_path, monkeypatch):
    import hashlib

    _interrupt(monkeypatch, tmp_path, after=2)
    meta = json.loads((tmp_path / "out.csv.partial.json").read_text())
    assert meta["format_version"] == FORMAT_VERSION and meta["chunks"] == 2
    plan = sweep_mod.sweep_plan(SYSTEM, AXES)
    assert meta["fingerprint"] == plan.fingerprint(2, True)
    for key, name in (("points", "out.csv.partial"), ("modes", "out-modes.csv.partial"),
                      ("fallback", "out.csv.partial.fallback")):
        data = (tmp_path / name).read_bytes()
        assert meta["tables"][key] == {"bytes": len(data), "lines": data.count(b"\n"),
                                       "sha256": hashlib.sha256(data).hexdigest()}
    assert meta["tables"]["points"]["lines"] == 1 + 4  # a header and 2 chunks of 2 rows
    assert meta["tables"]["fallback"]["lines"] == 2
    assert isinstance(meta["tracker"], str)
    # the lock is released by the interrupted run, the partial files are kept
    assert not (tmp_path / "out.csv.lock").exists()


# -- 4. an existing output is replaced only by an atomic rename after a complete run --------
def test_an_existing_output_is_replaced_only_when_the_run_completes(tmp_path, reference,
                                                                    monkeypatch, caplog):
    out, modes = tmp_path / "out.csv", tmp_path / "out-modes.csv"
    out.write_text("old table\n")
    modes.write_text("old modes\n")
    _interrupt(monkeypatch, tmp_path)
    assert out.read_text() == "old table\n" and modes.read_text() == "old modes\n"
    inode = (tmp_path / "out.csv.partial").stat().st_ino
    with caplog.at_level(logging.INFO, logger="gyricstab.sweep"):
        summary = sweep(SYSTEM, AXES, path=out, modes_path=modes, return_frame=False, **KW)
    assert out.read_bytes() == reference[1] and modes.read_bytes() == reference[2]
    assert out.stat().st_ino == inode  # the partial file itself, renamed into place
    assert summary.replaced == (out, modes)
    # the counts of a resumed run cover the chunks done before the interruption too
    assert summary.verdicts == reference[0]["verdict"].value_counts().to_dict()
    assert summary.statuses == reference[0]["status"].value_counts().to_dict()
    assert [r.getMessage() for r in caplog.records] == [
        f"replaced {out} with the complete sweep (atomic rename)",
        f"replaced {modes} with the complete sweep (atomic rename)"]


def test_the_command_line_says_it_replaced_an_output(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(f'system = "{SYSTEMS / "plate-120x80.toml"}"\n'
                    '[[axes]]\npath = "orbit.rate"\nvalues = [0.5, 2.0]\n')
    out = tmp_path / "o.csv"
    args = ["sweep", str(spec), "-o", str(out), "--workers", "1"]
    assert cli.main(args) == 0
    assert "replaced" not in capsys.readouterr().out
    first = out.read_bytes()
    assert cli.main(args) == 0
    assert f"(replaced {out} by an atomic rename, after the run completed)" in \
        capsys.readouterr().out
    assert out.read_bytes() == first


# -- 5. huge grids, return_frame=False, a directory as the output ---------------------------
def test_a_frame_too_large_is_refused_before_any_work(monkeypatch):
    def no_values(*args, **kwargs):
        raise AssertionError("the values were looked at")

    _no_work(monkeypatch)
    monkeypatch.setattr(sweep_mod, "_check_values", no_values)
    axes = [Axis("orbit.rate", np.linspace(0.5, 2.0, 10_000)),
            Axis("tethers.stiffness", np.linspace(1e4, 2e4, 1_000))]
    with pytest.raises(ConfigError) as err:
        sweep(SYSTEM, axes, progress=False)
    msg = str(err.value)
    assert "10,000,000 points" in msg and "about 3.3 GiB" in msg and "350 B a point" in msg
    assert "path=" in msg and "return_frame=False" in msg and "read_sweep" in msg
    # beyond 2^63 the count is exact (np.prod of these shapes wraps around to a wrong number)
    shape = (100_000,) * 4
    assert int(np.prod(shape)) != 10**20
    big = [Axis(p, np.linspace(1.0, 2.0, n)) for p, n in
           zip(("orbit.rate", "tethers.stiffness", "tethers.damping", "body.mass"), shape,
               strict=True)]
    with pytest.raises(ConfigError, match="100,000,000,000,000,000,000 points"):
        sweep(SYSTEM, big, progress=False)
    with pytest.raises(ConfigError, match="100,000,000,000,000,000,000 points"):
        sweep(SYSTEM, big, path="x.csv", return_frame=False, progress=False)
    assert sweep_mod.sweep_plan(SYSTEM, big, check_values=False).n_points == 10**20


def test_at_the_frame_limit_the_size_is_not_refused(monkeypatch):
    class Reached(Exception):
        pass

    def stop(plan):
        raise Reached(plan.n_points)

    monkeypatch.setattr(sweep_mod, "_check_values", stop)  # the step after the size check
    axes = [Axis("orbit.rate", np.linspace(0.5, 2.0, 4000)),
            Axis("tethers.stiffness", np.linspace(1e4, 2e4, 1000))]
    with pytest.raises(Reached, match=str(MAX_FRAME_POINTS)):
        sweep(SYSTEM, axes, progress=False)


def test_return_frame_false_streams_and_returns_a_summary(tmp_path, reference):
    out = tmp_path / "s.csv"
    summary = sweep(SYSTEM, AXES, path=out, return_frame=False, **KW)
    df = reference[0]
    assert isinstance(summary, SweepSummary)
    assert summary.n_points == 9 and summary.path == out and summary.modes_path is None
    assert summary.verdicts == df["verdict"].value_counts().to_dict()
    assert summary.statuses == df["status"].value_counts().to_dict()
    assert summary.fallback_rows == df.attrs["fallback_rows"]
    assert summary.replaced == ()
    assert out.read_bytes() == reference[1]
    pd.testing.assert_frame_equal(gs.read_sweep(out), df, check_exact=True)
    with pytest.raises(GyricstabError, match="return_frame = False: expected True, or a path"):
        sweep(SYSTEM, AXES, return_frame=False, **KW)


def test_return_frame_false_keeps_no_frame(tmp_path, monkeypatch):
    kept = []
    real_concat = pd.concat
    monkeypatch.setattr(pd, "concat", lambda *a, **k: kept.append(a) or real_concat(*a, **k))
    summary = sweep(SYSTEM, AXES, path=tmp_path / "s.csv", return_frame=False, **KW)
    assert kept == [] and summary.n_points == 9


def test_bad_output_paths_are_refused_before_any_work(tmp_path, monkeypatch):
    _no_work(monkeypatch)
    (tmp_path / "dir.csv").mkdir()
    with pytest.raises(ConfigError, match=r"^path = .*dir\.csv: is a directory"):
        sweep(SYSTEM, AXES, path=tmp_path / "dir.csv", **KW)
    with pytest.raises(ConfigError, match=r"^modes_path = .*dir\.csv: is a directory"):
        sweep(SYSTEM, AXES, path=tmp_path / "a.csv", modes_path=tmp_path / "dir.csv", **KW)
    with pytest.raises(ConfigError, match="the same file as path"):
        sweep(SYSTEM, AXES, path=tmp_path / "a.csv", modes_path=tmp_path / "sub/../a.csv",
              **KW)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.csv"]
    system_file = tmp_path / "system.toml"
    system_file.write_bytes((SYSTEMS / "plate-120x80.toml").read_bytes())
    for kw in ({"path": system_file}, {"path": tmp_path / "a.csv", "modes_path": system_file}):
        with pytest.raises(ConfigError, match="is the system file the sweep reads"):
            sweep(str(system_file), {"orbit.rate": [1.0]}, progress=False, **kw)
    assert system_file.read_bytes() == (SYSTEMS / "plate-120x80.toml").read_bytes()


# -- 6. a dead scheduler --------------------------------------------------------------------
@pytest.mark.slow
def test_a_dead_scheduler_is_a_clear_error_not_a_hang(tmp_path):
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        job = pool.submit(sweep, SYSTEM, AXES, scheduler=address, path=tmp_path / "o.csv",
                          progress=False)
        with pytest.raises(ConfigError) as err:
            job.result(timeout=60)  # a guard against a hang; dask_client gives up in 5 s
    assert f"scheduler = '{address}': no Dask scheduler answered within 5 s" in str(err.value)
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ConfigError, match="scheduler = 'no such:::'"):
        sweep(SYSTEM, AXES, scheduler="no such:::", progress=False)


# -- 7. a full disk -------------------------------------------------------------------------
def _limited(limit: int):
    def preexec():
        import resource

        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write beyond it fails (EFBIG)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return preexec


@pytest.mark.slow
def test_a_full_disk_is_a_clear_error_and_the_partial_resumes(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(f'system = "{SYSTEMS / "plate-120x80.toml"}"\n'
                    '[[axes]]\npath = "orbit.rate"\nvalues = [0.3, 0.6, 1.0, 2.0, 3.0]\n'
                    '[[axes]]\npath = "tethers.stiffness"\nvalues = [3e3, 3e4, 1e5, 1e6]\n')
    out, modes = tmp_path / "o.csv", tmp_path / "o-modes.csv"
    cmd = [sys.executable, "-m", "gyricstab", "sweep", str(spec), "-o", str(out), "--modes",
           str(modes), "--chunk-size", "2", "--workers", "1", "--quiet"]
    env = {**os.environ, "CI": "1", "PYTHONDONTWRITEBYTECODE": "1"}
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tmp_path,
                       preexec_fn=_limited(9000), timeout=300)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert "cannot write: File too large" in r.stderr and "run the same sweep again" in r.stderr
    assert not out.exists()
    meta = json.loads((tmp_path / "o.csv.partial.json").read_text())
    assert 1 <= meta["chunks"] < 10
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tmp_path,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert "resuming" in r.stderr and f"{2 * meta['chunks']} of 20 points" in r.stderr
    fresh, fmodes = tmp_path / "f.csv", tmp_path / "f-modes.csv"
    assert cli.main([*cmd[3:5], "-o", str(fresh), "--modes", str(fmodes), *cmd[9:]]) == 0
    assert out.read_bytes() == fresh.read_bytes() and modes.read_bytes() == fmodes.read_bytes()


# -- 8. a Dask worker killed mid-run --------------------------------------------------------
class _KillOnce:
    """A chunk function that kills its worker process the first time it meets chunk
    ``at`` (a marker file says it has), then evaluates chunks as the sweep does."""

    def __init__(self, marker: str, at: int):
        self.marker, self.at = marker, at
        self.__name__ = "kill_once"

    def __call__(self, plan, start, stop, *args):
        from gyricstab.analysis.sweep import _evaluate_rows  # what the workers run

        if start == self.at:
            try:
                os.close(os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
            except FileExistsError:
                pass
            else:
                os.kill(os.getpid(), signal.SIGKILL)
        return _evaluate_rows(plan, start, stop, *args)


@pytest.mark.slow
def test_a_dask_worker_killed_mid_run_gives_the_serial_result(tmp_path, reference,
                                                              monkeypatch):
    import cloudpickle
    from dask.distributed import Client, LocalCluster

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers lack tests/
    marker = tmp_path / "killed"
    monkeypatch.setattr(sweep_mod, "_evaluate_rows", _KillOnce(str(marker), at=6))
    try:
        with LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                          dashboard_address=None, silence_logs=logging.CRITICAL) as cluster, \
                Client(cluster) as client:
            pids = set(client.run(os.getpid).values())
            df = sweep(SYSTEM, AXES, client=client, path=tmp_path / "o.csv",
                       modes_path=tmp_path / "o-modes.csv", chunk_size=2, progress=False)
            after = set(client.run(os.getpid).values())
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert marker.exists() and pids - after  # a worker died, a new one took its place
    pd.testing.assert_frame_equal(df, reference[0], check_exact=True)
    assert df.attrs["fallback_rows"] == reference[0].attrs["fallback_rows"]
    assert (tmp_path / "o.csv").read_bytes() == reference[1]
    assert (tmp_path / "o-modes.csv").read_bytes() == reference[2]
