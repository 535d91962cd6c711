"""Benchmarks (not tests): ``gyricstab bench`` prints timings and ratios.

One job: time the hot paths, through public functions only.

:func:`bench_sweep` measures, in one process, the per-point time of a sweep against bare
``numpy.linalg.eigvals`` on as many 18x18 matrices, and the speed-up of 2 worker processes
over 1 on a sweep of at least 20,000 points.
"""

from __future__ import annotations

import time

__all__ = ["bench_all", "bench_simulate", "bench_sweep"]


def bench_sweep(points: int = 20_000, chunk_size: int = 1024,
                system: str = "reference-antenna", verbose: bool = True) -> dict:
    """Sweep cost against bare eigenvalues, and the 2-worker speed-up.

    The sweep is orbit rate (0.3 .. 3 w_c) x tether stiffness (3e3 .. 3e4 N/m) of the
    shipped system ``system`` (``sweeps/systems/<system>.toml``; by default the reference
    antenna, whose every point drifts in yaw).  The baseline is bare
    ``numpy.linalg.eigvals`` on the very 18x18 state matrices the sweep builds (made, untimed,
    by :func:`~gyricstab.analysis.sweep.chunk_state_matrices`), in chunks of the same size,
    in the same process.  Every timing is the best of two, after a small warm-up sweep.

    Returns
    -------
    dict
        ``per_point_sweep_s``, ``per_point_eigvals_s``, ``ratio`` (target <= 1.5),
        ``speedup_2_workers`` (target >= 1.7), ``points``, ``not_batched`` (points that went
        through :func:`gyricstab.assess` one by one: ``df.attrs["fallback_rows"]`` of the
        sweep).

    Examples
    --------
    >>> out = bench_sweep(points=16, verbose=False)     # one chunk: a few seconds
    >>> out["points"], out["not_batched"], out["ratio"] > 0
    (16, 0, True)
    """
    from pathlib import Path

    import numpy as np

    from .analysis.sweep import chunk_state_matrices, sweep, sweep_plan
    from .model.io import load_system

    path = Path(__file__).resolve().parents[1] / "sweeps" / "systems" / f"{system}.toml"
    base = load_system(path) if path.exists() else _reference_system(system)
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
            df = sweep(base, axes, workers=workers, chunk_size=chunk_size, progress=False)
            best = min(best, time.perf_counter() - t0)
        calls["n"] = len(df.attrs["fallback_rows"])
        return best

    small = {k: v[:4] for k, v in axes.items()}
    sweep(base, small, workers=1, chunk_size=chunk_size, progress=False)  # warm-up
    t_sweep = timed(1)
    # the baseline: bare eigvals on the very state matrices the sweep builds (made, untimed,
    # by the sweep's own steps), in chunks of the same size
    plan = sweep_plan(base, axes)
    stacks = [chunk_state_matrices(plan, a, min(a + chunk_size, plan.n_points))
              for a in range(0, plan.n_points, chunk_size)]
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
    """Every benchmark there is: the sweep's and the simulator's; prints them.

    Returns
    -------
    dict
        ``{"sweep": bench_sweep(), "simulate": bench_simulate()}``.
    """
    return {"sweep": bench_sweep(), "simulate": bench_simulate()}


def _reference_system(name: str):
    """A shipped system by name, where the package is installed without sweeps/systems."""
    from .model.presets import reference_systems

    return reference_systems()[name][1]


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
