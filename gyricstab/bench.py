"""Benchmarks (not tests): ``gyricstab bench`` prints timings and ratios.

One job: time the hot paths, through public functions only, and say what was measured on
which machine.  :func:`bench_table` runs every benchmark and returns its rows;
:func:`format_table` prints them (text or markdown); :func:`write_markdown` puts the markdown
into a page between the markers ``<!-- bench:begin -->`` and ``<!-- bench:end -->``, leaving
the rest of the page as it is.

What is measured, in one run (ratios are of times measured in the same process):

* **sweeps** (:func:`bench_sweep_case`), over every shipped system
  (:func:`gyricstab.model.presets.reference_systems`) and its typical sweeps, the sweep files
  ``sweeps/*.toml`` and the sweeps a user runs (:func:`sweep_cases`): the cost per point of
  :func:`gyricstab.sweep` (``workers=1``), the same for the batched classifier alone
  (:func:`gyricstab.theory.classify.classify_batch`), both against bare
  ``numpy.linalg.eigvals`` on the very state matrices of the same points
  (:func:`gyricstab.analysis.sweep.chunk_state_matrices`), and the points that left the
  batched path (``df.attrs["fallback_rows"]``);
* :func:`gyricstab.assess` and :func:`gyricstab.confirm` (defaults, capped) per system;
* the simulator with its analytic Jacobian against ``solve_ivp``'s finite differences;
* one Floquet point and one stability-boundary search (their evaluation counts);
* with ``--workers``: 2 worker processes against 1 on a 20,000-point sweep.

Timings of one process are CPU times (``time.process_time``: a process the shared machine
preempts is not charged for the wait), the best of several runs after a warm-up run; the
worker speed-up is wall time (the median of five runs, and the spread).  BLAS threads are
pinned to one: :func:`main` runs the benchmark in a child process whose environment sets
``OMP_NUM_THREADS`` and the like to 1 (threadpoolctl as well, when it is installed).
"""

from __future__ import annotations

import argparse
import gc
import os
import statistics
import subprocess
import sys
import time
import warnings
from collections.abc import Mapping
from datetime import UTC
from pathlib import Path
from typing import NamedTuple

__all__ = [
    "SweepCase",
    "bench_all",
    "bench_assess",
    "bench_boundary",
    "bench_confirm",
    "bench_floquet",
    "bench_simulate",
    "bench_sweep",
    "bench_sweep_case",
    "bench_table",
    "bench_workers",
    "format_table",
    "machine",
    "main",
    "sweep_cases",
    "write_markdown",
]

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- bench:begin -->", "<!-- bench:end -->"
_BLAS_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
              "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")
#: The new user's design of issue 10 (150 m x 60 m, 2,000 kg plate, 500 kg end masses on
#: 200 m tethers of 2e4 N/m, 800 km): confirm must finish on it too.
DESIGN_800KM = dict(length=150.0, width=60.0, mass=2000.0, end_mass=500.0,
                    tether_length=200.0, stiffness=2e4, altitude=800e3)


class SweepCase(NamedTuple):
    """One benchmarked sweep: the system's name, the sweep's, and what :func:`gyricstab.sweep`
    takes."""

    system: str
    sweep: str
    base: object
    axes: object
    mode: str = "grid"


def _pin_blas() -> None:
    """One BLAS thread in this process (threadpoolctl, when installed)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # the environment of the child process does it (main)
        return
    threadpool_limits(1)


def _pinned() -> bool:
    return all(os.environ.get(v) == "1" for v in _BLAS_VARS[:3])


def sweep_cases(n: int = 24, specs: bool = True) -> list[SweepCase]:
    """The benchmarked sweeps: ``n x n`` grids of the typical sweeps of every shipped system,
    the sweep files ``sweeps/*.toml`` (at their own sizes, when the package sits in its
    repository) and two more a user runs on the 120 m x 80 m plate.

    The shipped systems normalized to ``w_c = 1`` get orbit rate (0.3 .. 3) x tether damping
    (2 .. 2e4 N s/m) and x tether stiffness (300 .. 3e5 N/m); the low-Earth-orbit ones
    altitude (300 .. 2000 km) x damping (0.5 .. 5e3 N s/m) and x EA (1e3 .. 1e7 N).  The
    plate also gets stiffness (1e3 .. 1e6 N/m) x tether length (50 .. 600 m) and heavy
    damping (1e2 .. 1e5 N s/m, past the critical ~4e3 of its tether modes) x orbit rate.

    Examples
    --------
    >>> cases = sweep_cases(n=2, specs=False)
    >>> len(cases), cases[0].system, cases[0].sweep
    (14, 'reference-antenna', 'rate x damping')
    """
    import numpy as np

    from .model.presets import reference_systems
    from .model.spec import load_sweep

    cases = []
    systems = reference_systems()
    for name, (_, s) in systems.items():
        if s.orbit.altitude is not None:
            alt = np.linspace(300e3, 2000e3, n)
            cases += [SweepCase(name, "altitude x damping", s, {
                "orbit.altitude": alt, "tethers.damping": np.geomspace(0.5, 5e3, n)}),
                SweepCase(name, "altitude x EA", s, {
                    "orbit.altitude": alt, "tethers.EA": np.geomspace(1e3, 1e7, n)})]
        else:
            rate = np.geomspace(0.3, 3.0, n)
            cases += [SweepCase(name, "rate x damping", s, {
                "orbit.rate": rate, "tethers.damping": np.geomspace(2.0, 2e4, n)}),
                SweepCase(name, "rate x stiffness", s, {
                    "orbit.rate": rate, "tethers.stiffness": np.geomspace(3e2, 3e5, n)})]
    plate = systems["plate-120x80"][1]
    cases += [SweepCase("plate-120x80", "stiffness x length", plate, {
        "tethers.stiffness": np.geomspace(1e3, 1e6, n),
        "tethers.length": np.geomspace(50.0, 600.0, n)}),
        SweepCase("plate-120x80", "heavy damping to critical x rate", plate, {
            "tethers.damping": np.geomspace(1e2, 1e5, n),
            "orbit.rate": np.geomspace(0.3, 3.0, n)})]
    folder = ROOT / "sweeps"
    if specs and folder.is_dir():
        for path in sorted(folder.glob("*.toml")):
            spec = load_sweep(path)
            system = spec.system
            label = (f"{system['family']} (preset)" if isinstance(system, Mapping)
                     else str(system.name))
            axes = " x ".join(a.path.rsplit(".", 1)[-1] for a in spec.axes)
            cases.append(SweepCase(label, f"{path.name}: {axes}", system, spec.axes,
                                   spec.mode))
    return cases


def _split(A):
    """``Km, Gm, Dm`` of state matrices ``[[0, I], [-Km, -(Gm + Dm)]]`` (Gm the skew part)."""
    import numpy as np

    n = A.shape[-1] // 2
    K = -A[:, n:, :n]
    S = -A[:, n:, n:]
    St = np.swapaxes(S, -1, -2)
    return np.ascontiguousarray(K), 0.5 * (S - St), 0.5 * (S + St)


def bench_sweep_case(case: SweepCase, runs: int = 3, chunk_size: int = 1024) -> dict:
    """One sweep against bare eigenvalues of its own state matrices, in this process.

    Returns
    -------
    dict
        ``system``, ``sweep``, ``points``, ``with_equilibrium`` (points whose batched
        equilibrium holds: the state matrices timed), ``sweep_us`` (per point),
        ``eigvals_us`` (per state matrix), ``ratio`` (sweep / eigvals, total times),
        ``classify_ratio`` (the batched classifier alone / eigvals), ``fallback`` (points
        with an equilibrium that went through gs.assess one by one), ``fallback_fraction``
        (of the points with an equilibrium) and ``no_equilibrium`` (points without a batched
        equilibrium: no_equilibrium or error rows, decided by the batched solve itself).
        CPU times after a warm-up, the three timed in alternation: the best of ``runs``
        sweeps and of ``3 runs`` eigenvalue and classifier runs.

    Examples
    --------
    >>> import gyricstab as gs
    >>> case = SweepCase("plate", "rate", gs.plate_antenna(length=120.0, width=80.0),
    ...                  {"orbit.rate": [0.5, 1.0, 2.0]})
    >>> row = bench_sweep_case(case, runs=1)
    >>> row["points"], row["with_equilibrium"], row["fallback"], row["ratio"] > 0
    (3, 3, 0, True)
    """
    import numpy as np

    from .analysis.sweep import chunk_state_matrices, sweep, sweep_plan
    from .analysis.sweepfloquet import is_eccentric
    from .errors import PathMeaningWarning
    from .theory.classify import classify_batch

    with warnings.catch_warnings():  # the cases mean the body tethers: no note to print
        warnings.simplefilter("ignore", PathMeaningWarning)
        plan = sweep_plan(case.base, case.axes, case.mode)
    # an eccentric orbit's points are Floquet analyses, with no state matrix of Eq. 54 to
    # compare with: timed once, no ratio
    floquet = is_eccentric(plan)
    runs = 1 if floquet else runs
    stacks = [] if floquet else [
        chunk_state_matrices(plan, a, min(a + chunk_size, plan.n_points))
        for a in range(0, plan.n_points, chunk_size)]
    stacks = [A for A in stacks if len(A)]
    parts = [_split(A) for A in stacks]
    m = sum(len(A) for A in stacks)

    def run_sweep():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return sweep(case.base, case.axes, case.mode, workers=1, chunk_size=chunk_size,
                         progress=False)

    def run_eig():
        for A in stacks:
            np.linalg.eigvals(A)

    def run_classify():
        for p in parts:
            classify_batch(*p)

    df = run_sweep()  # warm-up: imports, first calls, caches
    run_eig()
    run_classify()
    ts, te, tc = [], [], []
    for _ in range(max(1, runs)):
        # the two short ones three times a round: a best of more samples, on a loaded machine
        for f, acc, reps in ((run_sweep, ts, 1), (run_eig, te, 3), (run_classify, tc, 3)):
            for _ in range(reps):
                t0 = time.process_time()
                f()
                acc.append(time.process_time() - t0)
    t_sw, t_eig, t_cls = min(ts), min(te), min(tc)
    # the fallback rows with a verdict: points with an equilibrium that left the batch (the
    # batched equilibrium decides the points without one itself, as gs.equilibrium would)
    from .model.status import VERDICT_STATUSES

    rows = list(df.attrs["fallback_rows"])
    fallback = int(np.isin(df["status"].to_numpy()[rows], list(VERDICT_STATUSES)).sum())
    no_eq = 0 if floquet else plan.n_points - m
    return {"system": case.system,
            "sweep": f"{case.sweep} (Floquet, one run)" if floquet else case.sweep,
            "points": plan.n_points, "with_equilibrium": m, "sweep_us": t_sw / plan.n_points * 1e6,
            "eigvals_us": t_eig / m * 1e6 if m else float("nan"),
            "ratio": t_sw / t_eig if m else float("nan"),
            "classify_ratio": t_cls / t_eig if m else float("nan"),
            "fallback": fallback, "fallback_fraction": fallback / max(m, 1),
            "no_equilibrium": no_eq}


def bench_sweep(points: int = 20_000, chunk_size: int = 1024,
                system: str = "reference-antenna", verbose: bool = True) -> dict:
    """The one large sweep of earlier versions: orbit rate (0.3 .. 3) x tether stiffness
    (3e3 .. 3e4 N/m) of a shipped system, about ``points`` points, against bare eigenvalues.

    Returns
    -------
    dict
        As :func:`bench_sweep_case`, plus ``per_point_sweep_s``, ``per_point_eigvals_s``,
        ``not_batched`` (the fallback count) for the callers of earlier versions.

    Examples
    --------
    >>> out = bench_sweep(points=16, verbose=False)     # one chunk: a few seconds
    >>> out["points"], out["not_batched"], out["ratio"] > 0
    (16, 0, True)
    """
    import numpy as np

    from .model.presets import reference_systems

    n1 = int(np.ceil(np.sqrt(points)))
    n2 = int(np.ceil(points / n1))
    axes = {"orbit.rate": np.geomspace(0.3, 3.0, n1),
            "tethers.stiffness": np.geomspace(3e3, 3e4, n2)}
    row = bench_sweep_case(SweepCase(system, "rate x stiffness",
                                     reference_systems()[system][1], axes),
                           runs=2, chunk_size=chunk_size)
    row.update(per_point_sweep_s=row["sweep_us"] * 1e-6,
               per_point_eigvals_s=row["eigvals_us"] * 1e-6, not_batched=row["fallback"])
    if verbose:
        print(f"sweep of {row['points']} points ({system}): {row['sweep_us']:.1f} us a point, "
              f"bare eigvals {row['eigvals_us']:.1f} us: ratio {row['ratio']:.2f} "
              f"({row['fallback']} points through assess)")
    return row


def _best_cpu(fn, runs: int) -> float:
    # the garbage of what ran before is collected first, not charged to fn (after the
    # sweeps, assess measured 1.5 to 1.7 times its own time without this)
    gc.collect()
    fn()
    best = float("inf")
    for _ in range(runs):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def bench_assess(runs: int = 20) -> list[dict]:
    """:func:`gyricstab.assess` per shipped system: ``{"system", "ms"}`` (CPU, best of
    ``runs`` after a warm-up).

    Examples
    --------
    >>> rows = bench_assess(runs=1)
    >>> [r["system"] for r in rows][:2], all(r["ms"] > 0 for r in rows)
    (['reference-antenna', 'plate-120x80'], True)
    """
    from .analysis.linearize import linearize
    from .model.presets import reference_systems
    from .theory.stability import assess

    rows = []
    for name, (_, s) in reference_systems().items():
        lin = linearize(s)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t = _best_cpu(lambda lin=lin: assess(lin), runs)
        rows.append({"system": name, "ms": t * 1e3})
    return rows


def _confirm_child(system, queue) -> None:
    from .analysis.confirm import confirm

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rep = confirm(system, progress=False)
    outcome = getattr(rep, "outcome", None) or str(rep.verdict).split(":")[0].lower()
    queue.put({"s": time.perf_counter() - t0, "outcome": str(outcome),
               "modes": len(rep.rows), "nfev": int(sum(r.nfev for r in rep.results))})


def bench_confirm(cap: float = 60.0) -> list[dict]:
    """:func:`gyricstab.confirm` with its defaults per shipped system and on the 800 km design
    of issue 10 (:data:`DESIGN_800KM`), each in a child process given ``cap`` seconds: wall
    time, outcome, modes, right-hand-side evaluations (``s`` is None where it did not
    finish).  No example here (seven simulations): ``gyricstab bench`` prints it."""
    import multiprocessing as mp

    from .model.presets import plate_antenna, reference_systems

    systems = {k: s for k, (_, s) in reference_systems().items()}
    systems["800 km 150x60 (issue 10)"] = plate_antenna(**DESIGN_800KM)
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    rows = []
    for name, s in systems.items():
        queue = ctx.Queue()
        proc = ctx.Process(target=_confirm_child, args=(s, queue))
        proc.start()
        try:
            got = queue.get(timeout=cap)
        except Exception:  # the queue's Empty: it did not finish in time
            got = {"s": None, "outcome": f"not finished in {cap:g} s", "modes": 0, "nfev": 0}
        if proc.is_alive():
            proc.terminate()
        proc.join()
        rows.append({"system": name, **got})
    return rows


def bench_simulate(orbits: float = 1.0, verbose: bool = True) -> dict:
    """Wall time per simulated orbit of the low-Earth-orbit antenna: analytic Jacobian
    against solve_ivp's default finite-difference Jacobian on the same problem.

    The system is ``plate_antenna(altitude=500e3, EA=1e5, damping=50.0)`` (w_c = 1.1e-3
    rad/s, tether axial modes about 2600 w_c: stiff), started with theta1 = theta2 = 1e-3
    rad, integrated by Radau at rtol 1e-9 with the default per-component atol.

    Returns
    -------
    dict
        ``analytic_s_per_orbit``, ``fd_s_per_orbit``, ``ratio`` (fd / analytic),
        ``nfev_analytic``, ``nfev_fd``, ``orbits``.

    Examples
    --------
    >>> out = bench_simulate(orbits=0.01, verbose=False)
    >>> out["nfev_fd"] > out["nfev_analytic"] > 0
    True
    """
    from .analysis.simulate import simulate
    from .model.presets import plate_antenna

    system = plate_antenna(altitude=500e3, EA=1e5, damping=50.0)
    kick = {"theta1": 1e-3, "theta2": 1e-3}
    simulate(system, orbits=0.01, initial=kick)  # warm-up: imports and first-call costs
    out = {"orbits": orbits}
    for jac in ("analytic", "fd"):
        t0 = time.process_time()
        res = simulate(system, orbits=orbits, initial=kick, jacobian=jac, method="Radau")
        out[f"{jac}_s_per_orbit"] = (time.process_time() - t0) / orbits
        out[f"nfev_{jac}"] = res.nfev
    out["ratio"] = out["fd_s_per_orbit"] / out["analytic_s_per_orbit"]
    if verbose:
        print(f"simulate: analytic {out['analytic_s_per_orbit']:.3g} s/orbit, finite "
              f"differences {out['fd_s_per_orbit']:.3g} s/orbit: ratio {out['ratio']:.3g}")
    return out


def bench_floquet(eccentricity: float = 0.02) -> dict:
    """One Floquet point of the 120 m x 80 m plate (:func:`gyricstab.floquet`, defaults):
    ``s`` (CPU), ``verdict``.

    Examples
    --------
    >>> bench_floquet()["verdict"]
    'asymptotically_stable'
    """
    from .analysis.floquet import floquet
    from .model.presets import plate_antenna

    plate = plate_antenna(length=120.0, width=80.0)
    t0 = time.process_time()
    r = floquet(plate, eccentricity=eccentricity)
    return {"s": time.process_time() - t0, "verdict": str(r.verdict),
            "eccentricity": eccentricity}


def bench_boundary() -> dict:
    """The stability boundary of the 120 m x 80 m plate in its tether length (80 .. 150 m):
    ``s`` (CPU), ``evaluations``, ``assessments``, ``crossings``.

    Examples
    --------
    >>> out = bench_boundary()
    >>> out["evaluations"], out["crossings"]
    (14, 1)
    """
    from .analysis.boundary import boundary
    from .model.presets import plate_antenna

    plate = plate_antenna(length=120.0, width=80.0)
    boundary(plate, "tethers.length", (80.0, 150.0))  # warm-up
    t0 = time.process_time()
    r = boundary(plate, "tethers.length", (80.0, 150.0))
    return {"s": time.process_time() - t0, "evaluations": int(r.evaluations),
            "assessments": int(r.assessments), "crossings": len(r.crossings)}


def bench_workers(points: int = 20_000, runs: int = 5, workers: int = 2,
                  chunk_size: int = 1024) -> dict:
    """``workers`` processes against one on a sweep of about ``points`` points of the
    reference antenna (orbit rate x tether stiffness): wall times, alternated, ``runs`` each.

    Returns
    -------
    dict
        ``t1_s``, ``tN_s`` (medians), ``speedup`` (of the medians), ``spread`` (the smallest
        and largest speed-up of the pairs), ``load`` (the load average before and after:
        the machine's other work shows there), ``points``, ``workers``; and the CPU times
        (medians), which the machine's load does not inflate: ``cpu1_s`` (one worker),
        ``cpu_parent_s`` and ``cpu_children_s`` (the ``workers`` run's parent and its worker
        processes), and ``ideal_speedup`` = ``workers * cpu1_s / (cpu_children_s +
        cpu_parent_s)``: the most an otherwise idle machine with ``workers`` cores could
        give (every core busy all the time, the parent's work included).
    """
    import numpy as np

    from .analysis.sweep import sweep
    from .model.presets import reference_systems

    base = reference_systems()["reference-antenna"][1]
    n1 = int(np.ceil(np.sqrt(points)))
    n2 = int(np.ceil(points / n1))
    axes = {"orbit.rate": np.geomspace(0.3, 3.0, n1),
            "tethers.stiffness": np.geomspace(3e3, 3e4, n2)}
    load0 = os.getloadavg()[0]
    sweep(base, {k: v[:8] for k, v in axes.items()}, workers=1, progress=False)  # warm-up
    t1, tn, cpu1, cpu_parent, cpu_children = [], [], [], [], []
    for _ in range(runs):
        for w, acc in ((1, t1), (workers, tn)):
            c0, p0 = _children_cpu(), time.process_time()
            t0 = time.perf_counter()
            sweep(base, axes, workers=w, chunk_size=chunk_size, progress=False)
            acc.append(time.perf_counter() - t0)
            (cpu1 if w == 1 else cpu_parent).append(time.process_time() - p0)
            if w != 1:  # the pool's processes are joined (reaped) when the sweep returns
                cpu_children.append(_children_cpu() - c0)
    pairs = sorted(a / b for a, b in zip(t1, tn, strict=True))
    med = statistics.median
    return {"points": n1 * n2, "workers": workers, "t1_s": med(t1), "tN_s": med(tn),
            "speedup": med(t1) / med(tn), "spread": (pairs[0], pairs[-1]),
            "load": (load0, os.getloadavg()[0]), "cpu1_s": med(cpu1),
            "cpu_parent_s": med(cpu_parent), "cpu_children_s": med(cpu_children),
            "ideal_speedup": med(cpu1) * workers / (med(cpu_children) + med(cpu_parent))}


def _children_cpu() -> float:
    """CPU time of this process's reaped children [s] (0 where the platform has none)."""
    try:
        import resource
    except ImportError:  # not on Windows
        return 0.0
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def machine() -> dict:
    """The machine: CPU model, cores, Python, numpy, scipy, BLAS, load average, date (UTC).

    Examples
    --------
    >>> import numpy
    >>> m = machine()
    >>> m["numpy"] == numpy.__version__, m["date"].endswith("UTC")
    (True, True)
    """
    import platform
    from datetime import datetime

    import numpy as np
    import scipy

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    blas = "unknown"
    try:
        cfg = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        blas = f"{cfg.get('name', '?')} {cfg.get('version', '')}".strip()
    except Exception:  # older numpy: no dicts
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "blas": blas,
            "blas_threads": "1 (" + ("threadpoolctl" if _has_threadpoolctl() else
                                     "environment") + ")",
            "load": os.getloadavg()[0],
            "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")}


def _has_threadpoolctl() -> bool:
    try:
        import threadpoolctl  # noqa: F401
    except ImportError:
        return False
    return True


def bench_table(quick: bool = False, full: bool = False, workers: bool = False,
                progress=print) -> dict:
    """Run the benchmarks: ``{"machine", "sweeps", "assess", "confirm", "simulate",
    "floquet", "boundary", "workers"}`` (``workers`` None unless asked for).

    ``quick``: 8 x 8 grids, no sweep files, one run, 0.05 orbit of simulation; ``full``:
    40 x 40 grids, five runs, and the worker speed-up; by default 24 x 24 grids, three
    runs, one orbit.
    """
    n, runs, orbits = (8, 1, 0.05) if quick else (40, 5, 1.0) if full else (24, 3, 1.0)
    out = {"machine": machine(), "quick": quick, "full": full, "grid": n, "runs": runs}
    rows = []
    for case in sweep_cases(n, specs=not quick):
        rows.append(bench_sweep_case(case, runs=runs))
        if progress:
            progress(_sweep_line(rows[-1]), file=sys.stderr, flush=True)
    out["sweeps"] = rows
    out["assess"] = bench_assess(5 if quick else 20)
    out["confirm"] = [] if quick else bench_confirm(60.0)
    out["simulate"] = bench_simulate(orbits=orbits, verbose=False)
    out["floquet"] = None if quick else bench_floquet()
    out["boundary"] = bench_boundary()
    out["workers"] = bench_workers() if (workers or full) else None
    return out


def _sweep_line(r: dict) -> str:
    return (f"{r['system'][:34]:34s} {r['sweep'][:40]:40s} {r['points']:6d} "
            f"{r['sweep_us']:8.1f} {r['eigvals_us']:7.1f} {r['ratio']:6.2f} "
            f"{r['classify_ratio']:6.2f} {r['fallback']:5d} {100 * r['fallback_fraction']:6.2f}%"
            f" {r['no_equilibrium']:5d}")


def format_table(out: dict, markdown: bool = False) -> str:
    """The benchmark's results as text (``markdown=False``) or a markdown section."""
    mc = out["machine"]
    lines = []
    if markdown:
        lines += [f"Generated by `gyricstab bench{' --full' if out['full'] else ''}"
                  f"{' --quick' if out['quick'] else ''}` on {mc['date']}.", "",
                  "| machine | |", "|---|---|",
                  f"| CPU | {mc['cpu']}, {mc['cores']} cores |",
                  f"| Python, NumPy, SciPy | {mc['python']}, {mc['numpy']}, {mc['scipy']} |",
                  f"| BLAS | {mc['blas']}, threads pinned to {mc['blas_threads']} |",
                  f"| load average at the start | {mc['load']:.2f} |", "",
                  f"Sweeps: {out['grid']} x {out['grid']} grids (the sweep files at their "
                  f"own sizes), CPU time, best of {out['runs']} after a warm-up; `ratio` is "
                  "the sweep's time over bare `numpy.linalg.eigvals` on the same state "
                  "matrices, `classify` that of the batched classifier alone; `fallback`: "
                  "points with an equilibrium that went through `gs.assess` one by one, and "
                  "their fraction of the points with an equilibrium; `no equilibrium`: "
                  "points whose batched equilibrium failed (slack tethers, no convergence: "
                  "rows without a verdict, decided in the batch); an eccentric sweep "
                  "(Floquet points, no Eq. 54 state matrix) has no ratio.",
                  "",
                  "| system | sweep | points | sweep µs/pt | eigvals µs | ratio | classify "
                  "| fallback | fraction | no equilibrium |",
                  "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for r in out["sweeps"]:
            lines.append(f"| {r['system']} | {r['sweep']} | {r['points']} | "
                         f"{r['sweep_us']:.1f} | {r['eigvals_us']:.1f} | {r['ratio']:.2f} | "
                         f"{r['classify_ratio']:.2f} | {r['fallback']} | "
                         f"{100 * r['fallback_fraction']:.2f} % | {r['no_equilibrium']} |")
        lines += ["", "| system | assess ms (CPU) | confirm s (wall) | confirm outcome |",
                  "|---|---:|---:|---|"]
    else:
        lines += [f"machine: {mc['cpu']}, {mc['cores']} cores; Python {mc['python']}, numpy "
                  f"{mc['numpy']}, scipy {mc['scipy']}, BLAS {mc['blas']} (threads "
                  f"{mc['blas_threads']}); load {mc['load']:.2f}; {mc['date']}",
                  f"sweeps: {out['grid']}x{out['grid']} grids, CPU time, best of "
                  f"{out['runs']}; ratio = sweep / bare eigvals of the same state matrices",
                  f"{'system':34s} {'sweep':40s} {'points':>6s} {'us/pt':>8s} {'eig us':>7s} "
                  f"{'ratio':>6s} {'class.':>6s} {'fallb':>5s} {'frac':>7s} {'no eq':>5s}"]
        lines += [_sweep_line(r) for r in out["sweeps"]]
        lines += ["", f"{'system':34s} {'assess ms':>10s} {'confirm s':>10s}  outcome"]
    conf = {r["system"]: r for r in out["confirm"]}
    names = [r["system"] for r in out["assess"]] + [k for k in conf
                                                    if k not in {r["system"] for r in
                                                                 out["assess"]}]
    ams = {r["system"]: r["ms"] for r in out["assess"]}
    for name in names:
        a = f"{ams[name]:.2f}" if name in ams else "-"
        c = conf.get(name)
        cs = "-" if c is None or c["s"] is None else f"{c['s']:.2f}"
        co = "-" if c is None else f"{c['outcome']} ({c['modes']} modes, {c['nfev']} f evals)"
        lines.append(f"| {name} | {a} | {cs} | {co} |" if markdown
                     else f"{name:34s} {a:>10s} {cs:>10s}  {co}")
    sim = out["simulate"]
    bullet = "- " if markdown else ""
    lines += ["", f"{bullet}simulate (LEO antenna, Radau, rtol 1e-9, {sim['orbits']:g} orbit, "
              "CPU): "
              f"analytic Jacobian {sim['analytic_s_per_orbit']:.3g} s/orbit "
              f"({sim['nfev_analytic']} f evals), solve_ivp's finite differences "
              f"{sim['fd_s_per_orbit']:.3g} s/orbit ({sim['nfev_fd']} f evals): ratio "
              f"{sim['ratio']:.3g}"]
    if out["floquet"]:
        f = out["floquet"]
        lines.append(f"{bullet}floquet (120 x 80 plate, e = {f['eccentricity']:g}): {f['s']:.2f} s "
                     f"CPU, {f['verdict']}")
    b = out["boundary"]
    lines.append(f"{bullet}boundary (120 x 80 plate, tethers.length in [80, 150]): "
                 f"{b['s'] * 1e3:.0f} ms CPU, {b['evaluations']} evaluations, "
                 f"{b['assessments']} assessments, "
                 f"{b['crossings']} crossing(s)")
    w = out["workers"]
    if w:
        lines.append(f"{bullet}{w['workers']} workers vs 1 on {w['points']} points (wall, "
                     "median of 5): "
                     f"1 worker {w['t1_s']:.2f} s, {w['workers']} workers {w['tN_s']:.2f} s: "
                     f"speed-up {w['speedup']:.2f} (pairs {w['spread'][0]:.2f}-"
                     f"{w['spread'][1]:.2f}; load average {w['load'][0]:.1f} before, "
                     f"{w['load'][1]:.1f} after); CPU: 1 worker {w['cpu1_s']:.2f} s, "
                     f"{w['workers']} workers {w['cpu_children_s']:.2f} s + parent "
                     f"{w['cpu_parent_s']:.2f} s: {w['ideal_speedup']:.2f} on idle cores")
    sep = "\n\n" if markdown else "\n"
    return sep.join(lines[:1]) + "\n" + "\n".join(lines[1:]) + "\n"


def write_markdown(path, text: str) -> None:
    """Put ``text`` into the page ``path`` between :data:`BEGIN` and :data:`END` (appended,
    with the markers, when the page has none); the rest of the page is kept as it is.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "perf.md"
    >>> _ = p.write_text("# Perf\\n\\n<!-- bench:begin -->\\nold\\n<!-- bench:end -->\\n\\n"
    ...                  "## Memory\\n\\nkept\\n")
    >>> write_markdown(p, "new\\n")
    >>> print(p.read_text())
    # Perf
    <BLANKLINE>
    <!-- bench:begin -->
    new
    <!-- bench:end -->
    <BLANKLINE>
    ## Memory
    <BLANKLINE>
    kept
    <BLANKLINE>
    """
    path = Path(path)
    page = path.read_text(encoding="utf-8") if path.exists() else ""
    block = f"{BEGIN}\n{text.rstrip()}\n{END}"
    if BEGIN in page and END in page:
        head, rest = page.split(BEGIN, 1)
        tail = rest.split(END, 1)[1]
        page = head + block + tail
    else:
        page = (page.rstrip() + "\n\n" if page else "") + block + "\n"
    path.write_text(page, encoding="utf-8")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``gyricstab bench``.

    Examples
    --------
    >>> p = argparse.ArgumentParser()
    >>> add_arguments(p)
    >>> a = p.parse_args(["--quick", "--markdown", "perf.md"])
    >>> a.quick, a.full, a.workers, a.markdown
    (True, False, False, 'perf.md')
    """
    parser.add_argument("--quick", action="store_true",
                        help="8 x 8 grids of the shipped systems only, one run, no confirm")
    parser.add_argument("--full", action="store_true",
                        help="40 x 40 grids, five runs, one simulated orbit, and --workers")
    parser.add_argument("--workers", action="store_true",
                        help="also 2 workers against 1 on a 20,000-point sweep (median of 5)")
    parser.add_argument("--markdown", metavar="PATH",
                        help="write the table, with the machine, into this page (between "
                             f"{BEGIN} and {END})")


def run(args) -> int:
    """``gyricstab bench``: in a child process with one BLAS thread unless already pinned."""
    argv = ([f"--{k}" for k in ("quick", "full", "workers") if getattr(args, k, False)]
            + (["--markdown", str(args.markdown)] if getattr(args, "markdown", None) else []))
    if not _pinned():
        env = dict(os.environ, **{v: "1" for v in _BLAS_VARS})
        return subprocess.call([sys.executable, "-m", "gyricstab.bench", *argv], env=env)
    _pin_blas()
    out = bench_table(quick=args.quick, full=args.full, workers=args.workers)
    print(format_table(out))
    if args.markdown:
        write_markdown(args.markdown, format_table(out, markdown=True))
        print(f"wrote {args.markdown}")
    return 0


def bench_all() -> dict:
    """Every benchmark at its default size (as ``gyricstab bench``), printed; returns
    :func:`bench_table`'s results."""
    out = bench_table()
    print(format_table(out))
    return out


def main(argv=None) -> int:
    """``python -m gyricstab.bench [--quick] [--full] [--workers] [--markdown PATH]``."""
    parser = argparse.ArgumentParser(prog="gyricstab bench", description=__doc__.split("\n")[0])
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
