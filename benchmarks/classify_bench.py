"""Benchmark (not a test): classify_batch against bare eigenvalues, and assess, per system.

For every shipped system (``sweeps/systems/*.toml``) and its typical sweeps, and for the
sweeps a user runs on the 120 m x 80 m plate (end mass x attachment, aspect ratio x tether
length, damping up to and past critical, stiffness x length), the script builds the
mass-normalized stacks ``(Km, Gm, Dm)`` of every point that has an equilibrium (from
``gs.linearize``, normalized by ``theory.spectral.mass_normalize`` as the sweep normalizes)
and prints, per stack:

* ``classify``: the cost per point of ``classify_batch`` on the stack, plus ``assess`` on the
  points it leaves undecided (what a sweep pays for its verdicts);
* ``eigvals``: bare ``numpy.linalg.eigvals`` on the same 18 x 18 state matrices;
* their ratio (the target is <= 1.5): of the best times, and the median and range of the
  ratios of pairs timed in alternation (the spread);
* ``undecided``: the fraction ``classify_batch`` leaves to ``assess`` (the sweep's fallback);
  ``analysed``: the fraction its screen handed to the batched analysis of assess;

and then ``assess`` per shipped system.  Every timing is CPU time (``time.process_time``: a
process the shared machine preempts is not charged for the wait), the best of ``--runs`` runs
after a warm-up run, with BLAS threads pinned to one (environment variables set before numpy
is imported; threadpoolctl as well when it is installed).  Compare ratios measured in one
run.

Run from the repository root::

    PYTHONPATH=. python benchmarks/classify_bench.py            # every stack
    PYTHONPATH=. python benchmarks/classify_bench.py --quick    # 10 x 10 grids, 3 runs

It only uses public names, so ``PYTHONPATH=<an older checkout>`` measures that one.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import gyricstab as gs  # noqa: E402
from gyricstab.errors import GyricstabError  # noqa: E402
from gyricstab.theory.classify import classify_batch  # noqa: E402
from gyricstab.theory.spectral import mass_normalize  # noqa: E402

try:  # pin BLAS threads where threadpoolctl is available
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
except ImportError:  # pragma: no cover - the environment variables above do it
    pass

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "sweeps" / "systems"
NAMES = ("reference-antenna", "plate-120x80", "leo-antenna", "leo-plate-120x80",
         "with-mass-tether", "light-masses")


def _grid(a, b, n, log=True):
    return np.geomspace(a, b, n) if log else np.linspace(a, b, n)


def shipped_sweeps(name: str, n1: int, n2: int) -> dict:
    """The typical sweeps of a shipped system: path -> values, two axes each."""
    if name.startswith("leo"):
        return {
            "altitude x damping": {"orbit.altitude": _grid(300e3, 2000e3, n1, False),
                                   "tethers.damping": _grid(0.5, 5e3, n2)},
            "altitude x EA": {"orbit.altitude": _grid(300e3, 2000e3, n1, False),
                              "tethers.EA": _grid(1e3, 1e7, n2)},
        }
    return {
        "rate x damping": {"orbit.rate": _grid(0.3, 3.0, n1),
                           "tethers.damping": _grid(2.0, 2e4, n2)},
        "rate x stiffness": {"orbit.rate": _grid(0.3, 3.0, n1),
                             "tethers.stiffness": _grid(3e2, 3e5, n2)},
    }


def user_sweeps(n1: int, n2: int) -> dict:
    """Sweeps a user runs on the plate: name -> list of systems."""
    out = {}
    out["plate: end mass x attachment"] = [
        gs.plate_antenna(length=120.0, width=80.0, end_mass=m, attach_fraction=f)
        for m in _grid(1.0, 2000.0, n1) for f in _grid(0.05, 1.0, n2, False)]
    out["plate: aspect ratio x tether length"] = [
        gs.plate_antenna(length=120.0, width=80.0, aspect_ratio=a, tether_length=t)
        for a in _grid(0.4, 2.5, n1, False) for t in _grid(20.0, 600.0, n2)]
    out["plate: stiffness x length"] = [
        gs.plate_antenna(length=120.0, width=80.0, stiffness=k, tether_length=t)
        for k in _grid(1e3, 1e6, n1) for t in _grid(50.0, 600.0, n2)]
    # the tether modes are critically damped near d = 2 sqrt(k m) ~ 4e3 N s/m
    out["plate: heavy damping to critical x rate"] = [
        gs.plate_antenna(length=120.0, width=80.0, damping=d, rate=r)
        for d in _grid(1e2, 1e5, n1) for r in _grid(0.3, 3.0, n2)]
    return out


def stack_of(systems) -> tuple:
    """(Km, Gm, Dm) of the points with an equilibrium, and their linearized systems."""
    lins = []
    for s in systems:
        try:
            lins.append(gs.linearize(s))
        except GyricstabError:
            continue
    M = np.stack([lin.mass for lin in lins])
    G = np.stack([lin.gyric for lin in lins])
    D = np.stack([lin.damping for lin in lins])
    K = np.stack([lin.stiffness for lin in lins])
    M = 0.5 * (M + np.swapaxes(M, -1, -2))
    G = 0.5 * (G - np.swapaxes(G, -1, -2))
    D = 0.5 * (D + np.swapaxes(D, -1, -2))
    K = 0.5 * (K + np.swapaxes(K, -1, -2))
    _, Gm, Dm, Km = mass_normalize(M, G, D, K)
    return (Km, Gm, Dm), lins


def _best(fn, runs: int) -> tuple[float, float]:
    """Best and median CPU time of ``fn`` over ``runs`` runs, after one warm-up run."""
    fn()
    times = []
    for _ in range(runs):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return min(times), statistics.median(times)


def _paired(f, g, runs: int) -> tuple[float, float, list]:
    """Best CPU times of ``f`` and ``g`` timed in alternation, and the ratios of each pair
    (the machine's load changes less within a pair than over the whole run)."""
    f()
    g()
    tf, tg = [], []
    for _ in range(runs):
        t0 = time.process_time()
        f()
        t1 = time.process_time()
        g()
        t2 = time.process_time()
        tf.append(t1 - t0)
        tg.append(t2 - t1)
    return min(tf), min(tg), sorted(a / b for a, b in zip(tf, tg, strict=True))


def bench_stack(label: str, stack, lins, runs: int) -> dict:
    Km, Gm, Dm = stack
    P, n = Km.shape[0], Km.shape[-1]
    A = np.zeros((P, 2 * n, 2 * n))
    A[:, :n, n:] = np.eye(n)
    A[:, n:, :n] = -Km
    A[:, n:, n:] = -(Gm + Dm)
    out = classify_batch(Km, Gm, Dm)
    undecided = np.nonzero(~out["decided"])[0]

    def verdicts():
        o = classify_batch(Km, Gm, Dm)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for i in np.nonzero(~o["decided"])[0]:
                try:
                    gs.assess(lins[i])
                except GyricstabError:  # as the sweep's fallback: an error row
                    pass

    t_cls, t_eig, ratios = _paired(verdicts, lambda: np.linalg.eigvals(A), runs)
    analysed = out.get("analysed", np.zeros(P, dtype=bool))
    row = {"stack": label, "points": P, "classify_us": t_cls / P * 1e6,
           "eigvals_us": t_eig / P * 1e6, "ratio": t_cls / t_eig,
           "ratio_median": statistics.median(ratios), "ratio_range": (ratios[0], ratios[-1]),
           "undecided": len(undecided) / P, "analysed": float(np.mean(analysed))}
    print(f"{label:44s} {P:5d} {row['classify_us']:8.1f} {row['eigvals_us']:7.1f} "
          f"{row['ratio']:6.2f} {row['ratio_median']:6.2f} {ratios[0]:5.2f}-{ratios[-1]:<5.2f}"
          f"{100 * row['undecided']:8.2f}% {100 * row['analysed']:7.2f}%", flush=True)
    return row


def bench_assess(runs: int) -> None:
    print(f"\n{'assess per shipped system (CPU)':32s} {'best ms':>8s} {'median ms':>10s}")
    for name in NAMES:
        lin = gs.linearize(gs.load_system(SYSTEMS / f"{name}.toml"))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            best, med = _best(lambda lin=lin: gs.assess(lin), 10 * runs)
        print(f"{name:32s} {best * 1e3:8.2f} {med * 1e3:10.2f}", flush=True)


def hermitian_form(Km, Gm, Dm):
    """The stretch of issue 10, measured: where ``Km = L L^T > 0``, the undamped state
    matrix is similar (by ``diag(L^T, I)``) to the real skew-symmetric ``S = [[0, L^T], [-L,
    -Gm]]``, and the damped one to ``S - E``, ``E = diag(0, Dm)``.  Returns the points with
    ``Km > 0``, the Hermitian ``H = i S`` (whose eigenvalues ``mu`` give ``i mu = eig S``)
    and ``E``."""
    n = Km.shape[-1]
    kev = np.linalg.eigvalsh(Km)
    pd = np.nonzero(kev[:, 0] > 1e-10 * np.abs(kev).max(-1))[0]  # clearly: Cholesky holds
    L = np.linalg.cholesky(Km[pd])
    S = np.zeros((len(pd), 2 * n, 2 * n))
    S[:, :n, n:] = np.swapaxes(L, -1, -2)
    S[:, n:, :n] = -L
    S[:, n:, n:] = -Gm[pd]
    E = np.zeros_like(S)
    E[:, n:, n:] = Dm[pd]
    return pd, 1j * S, E


def perturbed_eigenvalues(H, E, cluster_rtol=1e-6):
    """Eigenvalues of ``S - E`` (``S = -i H``) to first order in ``E``: ``i mu_j - v_j^H E
    v_j``, with the degenerate form (the eigenvalues of ``V^H E V`` over a cluster of
    ``mu`` within ``cluster_rtol``) where undamped eigenvalues nearly coincide."""
    mu, V = np.linalg.eigh(H)
    lam0 = 1j * mu
    EV = E @ V
    d = np.einsum("kij,kij->kj", np.conj(V), EV).real
    lam = lam0 - d
    # clusters: consecutive mu (sorted) closer than cluster_rtol |mu|
    close = np.diff(mu, axis=-1) <= cluster_rtol * np.maximum(np.abs(mu[:, 1:]), 1e-300)
    for k, j in zip(*np.nonzero(close), strict=True):
        idx = [j, j + 1]
        Vc = V[k][:, idx]
        Ec = np.conj(Vc.T) @ E[k] @ Vc
        lam[k, idx] = lam0[k, idx] - np.linalg.eigvals(Ec)
    return lam


def bench_hermitian(label: str, stack, runs: int) -> None:
    """Cost and accuracy of the Hermitian form against the dense eigenvalues of a stack."""
    Km, Gm, Dm = stack
    P, n = Km.shape[0], Km.shape[-1]
    pd, H, E = hermitian_form(Km, Gm, Dm)
    if not len(pd):
        print(f"{label:44s} {P:5d} no point with Km > 0", flush=True)
        return
    A = np.zeros((len(pd), 2 * n, 2 * n))
    A[:, :n, n:] = np.eye(n)
    A[:, n:, :n] = -Km[pd]
    A[:, n:, n:] = -(Gm[pd] + Dm[pd])
    t_eig, t_h, _ = _paired(lambda: np.linalg.eigvals(A), lambda: np.linalg.eigvalsh(H), runs)
    _, t_hv, _ = _paired(lambda: None, lambda: np.linalg.eigh(H), runs)
    _, t_full, _ = _paired(lambda: None, lambda: perturbed_eigenvalues(
        *hermitian_form(Km, Gm, Dm)[1:]), runs)
    w = np.linalg.eigvals(A)
    lam = perturbed_eigenvalues(H, E)
    # each dense eigenvalue against the nearest estimate: relative to |lambda|
    err = np.abs(w[:, :, None] - lam[:, None, :]).min(-1) / np.maximum(np.abs(w), 1e-300)
    worst = err.max(-1)
    ok = np.mean(worst <= 1e-6)
    print(f"{label:44s} {len(pd):5d}/{P:<5d} {t_h / t_eig:6.2f} {t_hv / t_eig:6.2f} "
          f"{t_full / t_eig:6.2f} {np.median(worst):9.2e} {worst.max():9.2e} "
          f"{100 * ok:7.2f}%", flush=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10 x 10 grids, 3 runs")
    ap.add_argument("--runs", type=int, default=None, help="timed runs per measurement")
    ap.add_argument("--no-user", action="store_true", help="only the shipped systems")
    ap.add_argument("--hermitian", action="store_true",
                    help="the stretch: cost and first-order accuracy of the Hermitian form")
    args = ap.parse_args(argv)
    n1, n2 = (10, 10) if args.quick else (30, 20)
    runs = args.runs or (3 if args.quick else 7)
    bench = bench_stack
    if args.hermitian:
        print("Hermitian form (Km > 0 points) against bare eigvals of the same points: "
              "eigvalsh / eigvals, eigh / eigvals, Cholesky + eigh + first-order damping / "
              "eigvals; the first-order eigenvalues' error relative to |lambda| (median and "
              "worst point), and the points where every eigenvalue is within 1e-6 |lambda|")
        print(f"{'stack':44s} {'pd/pts':>11s} {'evalsh':>6s} {'eigh':>6s} {'+pert':>6s} "
              f"{'median':>9s} {'worst':>9s} {'<=1e-6':>8s}")

        def bench(label, stack, lins, runs):
            return bench_hermitian(label, stack, runs)
    else:
        print(f"numpy {np.__version__}; BLAS threads pinned to 1; CPU time, best of {runs} "
              "runs after a warm-up; ratio = classify (with assess on what it leaves) / bare "
              "eigvals: of the bests, median and range of the pairs timed in alternation")
        print(f"{'stack':44s} {'pts':>5s} {'cls us':>8s} {'eig us':>7s} {'ratio':>6s} "
              f"{'med':>6s} {'range':^11s} {'undecided':>9s} {'analysed':>8s}")
    for name in NAMES:
        base = gs.load_system(SYSTEMS / f"{name}.toml")
        for sweep, axes in shipped_sweeps(name, n1, n2).items():
            (p1, v1), (p2, v2) = axes.items()
            systems = [base.replace(p1, a).replace(p2, b) for a in v1 for b in v2]
            stack, lins = stack_of(systems)
            bench(f"{name}: {sweep}", stack, lins, runs)
    if not args.no_user:
        for label, systems in user_sweeps(n1, n2).items():
            stack, lins = stack_of(systems)
            bench(label, stack, lins, runs)
    if not args.hermitian:
        bench_assess(runs)


if __name__ == "__main__":
    main()
