"""Benchmark: ``gyricstab.confirm`` with its defaults on every shipped system and on the
800 km design of issue 10.

    python benchmarks/confirm_bench.py [--repeat 3] [--timeout 120]

prints one row per system: wall time (best of ``--repeat``), the outcome, the modes, the
simulated orbits, right-hand-side evaluations, and the ratio to the 30 s goal.  Each system
runs in a child process with a time limit, so a run that does not finish is reported as
such, not waited for.

:func:`measure_confirm` is the public measuring function (``gyricstab bench`` can call it
per system); :func:`systems` lists what this script measures.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import platform
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GOAL_S = 30.0
#: The new user's design of issue 10 (150 m x 60 m, 2,000 kg plate, 500 kg end masses on
#: 200 m tethers of 2e4 N/m, 800 km).
DESIGN_800KM = dict(length=150.0, width=60.0, mass=2000.0, end_mass=500.0,
                    tether_length=200.0, stiffness=2e4, altitude=800e3)


def systems() -> dict:
    """``{name: TetheredSystem}``: sweeps/systems/*.toml and the 800 km design."""
    import gyricstab as gs

    out = {p.stem: gs.load_system(p) for p in sorted((ROOT / "sweeps" / "systems")
                                                     .glob("*.toml"))}
    out["800km-150x60 (issue 10)"] = gs.plate_antenna(**DESIGN_800KM)
    return out


def measure_confirm(system, repeat: int = 1, **kwargs) -> dict:
    """Time ``gyricstab.confirm(system, **kwargs)`` (defaults unless given).

    Parameters
    ----------
    system : TetheredSystem
    repeat : int
        Runs; the best wall time is reported.
    **kwargs
        Passed to :func:`gyricstab.confirm` (``progress`` is off).

    Returns
    -------
    dict
        ``seconds`` (best), ``outcome``, ``agree``, ``modes``, ``orbits`` (simulated, all
        modes), ``nfev`` (right-hand-side evaluations) and ``report`` (the last
        ConfirmReport).

    Examples
    --------
    >>> import gyricstab as gs
    >>> m = measure_confirm(gs.plate_antenna(length=120.0, width=80.0), periods=4)
    >>> m["outcome"], m["modes"], m["seconds"] > 0
    ('confirmed', 3, True)
    """
    import inspect

    import gyricstab as gs

    if "progress" in inspect.signature(gs.confirm).parameters:  # (older versions had none)
        kwargs.setdefault("progress", False)
    best, rep = float("inf"), None
    for _ in range(max(1, int(repeat))):
        t0 = time.perf_counter()
        rep = gs.confirm(system, **kwargs)
        best = min(best, time.perf_counter() - t0)
    outcome = getattr(rep, "outcome", None) or rep.verdict.split(":")[0].lower()
    return {"seconds": best, "outcome": outcome, "agree": rep.agree,
            "modes": len(rep.rows), "orbits": sum(r["span_orbits"] for r in rep.rows),
            "nfev": sum(res.nfev for res in rep.results), "report": rep}


def _child(name, repeat, queue):
    m = measure_confirm(systems()[name], repeat=repeat)
    m.pop("report")
    queue.put(m)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=1, help="runs per system (best kept)")
    parser.add_argument("--timeout", type=float, default=120.0,
                        help="seconds before a system's run is abandoned (default 120)")
    args = parser.parse_args(argv)
    print(f"confirm with its defaults; {platform.processor() or platform.machine()}, "
          f"{mp.cpu_count()} cores, Python {platform.python_version()}; goal {GOAL_S:g} s")
    print(f"{'system':<26} {'seconds':>8} {'/ goal':>7} {'outcome':<14} {'modes':>5} "
          f"{'orbits':>7} {'nfev':>8}")
    for name in systems():
        queue = mp.Queue()
        proc = mp.Process(target=_child, args=(name, args.repeat, queue))
        t0 = time.perf_counter()
        proc.start()
        proc.join(args.timeout)
        if proc.is_alive():
            proc.terminate()
            proc.join()
            print(f"{name:<26} {'>' + format(args.timeout, 'g'):>8} "
                  f"{'>' + format(args.timeout / GOAL_S, '.2g'):>7} did not finish")
            continue
        if queue.empty():
            print(f"{name:<26} failed after {time.perf_counter() - t0:.1f} s "
                  f"(exit {proc.exitcode})")
            continue
        m = queue.get()
        print(f"{name:<26} {m['seconds']:8.2f} {m['seconds'] / GOAL_S:7.3f} "
              f"{m['outcome']:<14} {m['modes']:>5} {m['orbits']:7.3g} {m['nfev']:>8}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
