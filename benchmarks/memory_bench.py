"""Memory of a sweep: streamed to a CSV it keeps O(chunk) rows, whatever its length.

Each measurement runs in a fresh process and reports that process's peak resident set size
(``resource.getrusage(RUSAGE_SELF).ru_maxrss``, the kernel's own high-water mark, so
nothing is sampled or extrapolated); on a Dask cluster, the same figure of every worker
process (``client.run``).  The grid is the reference antenna (``gs.plate_antenna()``),
``orbit.rate`` x ``tethers.damping``, chunks of 1024 points (the default).

    python benchmarks/memory_bench.py                     # 1e5, 1e6, 2e6 streamed; frames
    python benchmarks/memory_bench.py --points 1e5 1e7    # choose the streamed counts
    python benchmarks/memory_bench.py --dask 1e6          # also 2 Dask workers

Printed: points, wall time, peak RSS of the process [MiB], and for a returned frame its
own size per point (``DataFrame.memory_usage(deep=True)``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time


def _grid(n: int):
    import numpy as np

    rates = 1000 if n >= 10**6 else 100
    k = n // rates
    return {"orbit.rate": np.geomspace(0.5, 2.0, rates),
            "tethers.damping": np.geomspace(1.0, 1e3, k)}


def _peak_mib() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux


def _warm(system) -> None:
    from gyricstab.analysis.sweep import sweep

    sweep(system, {"orbit.rate": [1.0]}, workers=1, progress=False)


def child(n: int, kind: str, out: str) -> dict:
    """One measurement, in this (fresh) process."""
    import gyricstab as gs
    from gyricstab.analysis.sweep import sweep

    system = gs.plate_antenna()
    axes = _grid(n)
    # the base: the package, numpy, pandas, the plan and one chunk's arrays
    sweep(system, {"orbit.rate": [1.0]}, workers=1, progress=False)
    base = _peak_mib()
    t0 = time.perf_counter()
    res: dict = {"points": n, "kind": kind}
    if kind == "stream":
        s = sweep(system, axes, path=out, workers=1, progress=False, return_frame=False)
        res["rows"] = s.n_points
    elif kind == "frame":
        df = sweep(system, axes, workers=1, progress=False)
        res["frame_bytes_per_point"] = int(df.memory_usage(deep=True).sum()) / len(df)
    elif kind == "dask":
        from dask.distributed import Client, LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            client.run(_warm, system)
            worker_base = client.run(_peak_mib)
            s = sweep(system, axes, path=out, client=client, progress=False,
                      return_frame=False)
            res["rows"] = s.n_points
            res["worker_base_mib"] = sorted(worker_base.values())
            res["worker_peak_mib"] = sorted(client.run(_peak_mib).values())
    res["seconds"] = time.perf_counter() - t0
    res["base_mib"], res["peak_mib"] = base, _peak_mib()
    return res


def measure(n: int, kind: str) -> dict:
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "out.csv")
        r = subprocess.run([sys.executable, __file__, "--child", str(n), kind, out],
                           capture_output=True, text=True, check=True,
                           env={**os.environ, "OMP_NUM_THREADS": "1",
                                "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"})
        return json.loads(r.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--points", nargs="+", type=float, default=[1e5, 1e6, 2e6],
                   help="streamed sweeps, points")
    p.add_argument("--frames", nargs="*", type=float, default=[1e5, 2e5],
                   help="sweeps returning a frame, points")
    p.add_argument("--dask", nargs="*", type=float, default=[],
                   help="streamed sweeps on a 2-worker LocalCluster, points")
    p.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.child:
        print(json.dumps(child(int(float(a.child[0])), a.child[1], a.child[2])))
        return
    print(f"# {platform.node()}: {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, Python {platform.python_version()}")
    print("| sweep | points | seconds | us/point | base RSS [MiB] | peak RSS [MiB] | "
          "peak - base [MiB] | notes |")
    print("|---|---|---|---|---|---|---|---|")
    for kind, counts in (("stream", a.points), ("frame", a.frames), ("dask", a.dask)):
        for n in counts:
            r = measure(int(n), kind)
            note = ""
            if kind == "frame":
                note = f"frame {r['frame_bytes_per_point']:.0f} B/point"
            if kind == "dask":
                note = ("workers: base " + ", ".join(f"{v:.0f}" for v in r["worker_base_mib"])
                        + " MiB, peak " + ", ".join(f"{v:.0f}" for v in r["worker_peak_mib"])
                        + " MiB")
            print(f"| {kind} | {r['points']:,} | {r['seconds']:.1f} | "
                  f"{1e6 * r['seconds'] / r['points']:.0f} | {r['base_mib']:.0f} | "
                  f"{r['peak_mib']:.0f} | {r['peak_mib'] - r['base_mib']:.0f} | {note} |",
                  flush=True)


if __name__ == "__main__":
    main()
