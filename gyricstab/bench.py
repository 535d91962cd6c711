"""Benchmarks (not tests): ``gyricstab bench`` prints timings and ratios.

:func:`bench_sweep` measures, in one process, the per-point time of a sweep against bare
``numpy.linalg.eigvals`` on as many 18x18 matrices, and the speed-up of 2 worker processes
over 1 on a sweep of at least 20,000 points.
"""

from __future__ import annotations

import time

__all__ = ["add_cli", "bench_all", "bench_simulate", "bench_sweep"]


def bench_sweep(points: int = 20_000, chunk_size: int = 1024,
                system: str = "reference-antenna", verbose: bool = True) -> dict:
    """Sweep cost against bare eigenvalues, and the 2-worker speed-up.

    The sweep is orbit rate (0.3 .. 3 w_c) x tether stiffness (3e3 .. 3e4 N/m) of the
    shipped system ``system`` (``sweeps/systems/<system>.toml``; by default the reference
    antenna, whose every point drifts in yaw).  The baseline is bare
    ``numpy.linalg.eigvals`` on the very 18x18 state matrices the sweep builds (recorded in
    an untimed run), in chunks of the same size, in the same process.  Every timing is the
    best of two, after a small warm-up sweep.

    Returns
    -------
    dict
        ``per_point_sweep_s``, ``per_point_eigvals_s``, ``ratio`` (target <= 1.5),
        ``speedup_2_workers`` (target >= 1.7), ``points``, ``not_batched`` (points that went
        through :func:`gyricstab.assess` one by one: ``df.attrs["fallback_rows"]`` of the
        sweep).
    """
    import importlib
    from pathlib import Path

    import numpy as np

    from .model.io import load_system
    from .model.presets import reference_systems

    # gyricstab.analysis.sweep is the function; the module it lives in:
    sweep_mod = importlib.import_module("gyricstab.analysis.sweep")
    path = Path(__file__).resolve().parents[1] / "sweeps" / "systems" / f"{system}.toml"
    base = load_system(path) if path.exists() else reference_systems()[system][1]
    n1 = int(np.ceil(np.sqrt(points)))
    n2 = int(np.ceil(points / n1))
    axes = {"orbit.rate": np.geomspace(0.3, 3.0, n1),
            "tethers.stiffness": np.geomspace(3e3, 3e4, n2)}
    total = n1 * n2
    calls = {"n": 0}

    def timed(workers: int) -> float:
        # best of two, after a warm-up: imports, first-call costs and a cold cache are not
        # what a long sweep pays per point
        best = float("inf")
        for _ in range(2):
            t0 = time.perf_counter()
            df = sweep_mod.sweep(base, axes, workers=workers, chunk_size=chunk_size,
                                 progress=False)
            best = min(best, time.perf_counter() - t0)
        calls["n"] = len(df.attrs["fallback_rows"])
        return best

    small = {k: v[:4] for k, v in axes.items()}
    sweep_mod.sweep(base, small, workers=1, chunk_size=chunk_size, progress=False)  # warm-up
    t_sweep = timed(1)
    # the baseline: bare eigvals on the very state matrices the sweep built, recorded in a
    # second (untimed) run, in chunks of the same size
    from .theory import classify

    stacks = []

    real_classify = classify.classify_batch

    def recording(Km, Gm, Dm, *args, **kwargs):
        A = np.zeros((Km.shape[0], 18, 18))
        A[:, :9, 9:] = np.eye(9)
        A[:, 9:, :9] = -Km
        A[:, 9:, 9:] = -(Gm + Dm)
        stacks.append(A)
        return real_classify(Km, Gm, Dm, *args, **kwargs)

    classify.classify_batch = recording
    try:
        sweep_mod.sweep(base, axes, workers=1, chunk_size=chunk_size, progress=False)
    finally:
        classify.classify_batch = real_classify
    t_eig = float("inf")
    for _ in range(2):
        t0 = time.perf_counter()
        for A in stacks:
            np.linalg.eigvals(A)
        t_eig = min(t_eig, time.perf_counter() - t0)
    t_two = timed(2)
    out = {"points": total, "per_point_sweep_s": t_sweep / total,
           "per_point_eigvals_s": t_eig / total, "ratio": t_sweep / t_eig,
           "speedup_2_workers": t_sweep / t_two, "not_batched": calls["n"]}
    if verbose:
        print(f"sweep of {total} points ({system}, orbit rate x tether stiffness; "
              f"{calls['n']} points through assess one by one)")
        print(f"  per point: sweep {out['per_point_sweep_s'] * 1e6:.1f} us, bare eigvals "
              f"{out['per_point_eigvals_s'] * 1e6:.1f} us: ratio {out['ratio']:.2f} "
              "(target <= 1.5)")
        print(f"  2 workers vs 1: speed-up {out['speedup_2_workers']:.2f} (target >= 1.7)")
    return out


def bench_all() -> dict:
    """Every benchmark there is: the sweep's, and ``bench_simulate`` when it exists."""
    results = {"sweep": bench_sweep()}
    fn = globals().get("bench_simulate")
    if fn is not None:
        results["simulate"] = fn()
    return results


def add_cli(sub) -> None:
    """Register ``gyricstab bench``."""
    p = sub.add_parser("bench", help="benchmarks: sweep cost vs bare eigenvalues, speed-ups",
                       description="Run the benchmarks and print timings and ratios.")
    p.set_defaults(func=lambda args: (bench_all(), 0)[1])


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
    """
    from .analysis.simulate import simulate
    from .model.presets import plate_antenna

    system = plate_antenna(altitude=500e3, EA=1e5, damping=50.0)
    kick = {"theta1": 1e-3, "theta2": 1e-3}
    simulate(system, orbits=0.01, initial=kick)  # warm-up: imports and first-call costs
    out = {"orbits": orbits}
    for jac in ("analytic", "fd"):
        t0 = time.perf_counter()
        res = simulate(system, orbits=orbits, initial=kick, jacobian=jac, method="Radau")
        out[f"{jac}_s_per_orbit"] = (time.perf_counter() - t0) / orbits
        out[f"nfev_{jac}"] = res.nfev
    out["ratio"] = out["fd_s_per_orbit"] / out["analytic_s_per_orbit"]
    if verbose:
        print(f"simulate: LEO antenna (w_c = {system.orbit.mean_motion:.4g} rad/s), Radau, "
              f"rtol 1e-9, {orbits:g} orbit(s)")
        print(f"  per orbit: analytic Jacobian {out['analytic_s_per_orbit']:.3g} s "
              f"({out['nfev_analytic']} f evals), finite differences "
              f"{out['fd_s_per_orbit']:.3g} s ({out['nfev_fd']} f evals): ratio "
              f"{out['ratio']:.3g}")
    return out
