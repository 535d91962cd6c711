"""The ``gyricstab`` command line.

Every subcommand is registered in :func:`build_parser`; a bad input becomes one line on
stderr and exit status 2 (no traceback), an interrupted run exits 130.  ``--debug`` (before
the subcommand) shows the traceback of an unexpected error.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from . import __version__
from .errors import ConfigError, GyricstabError

__all__ = ["build_parser", "main"]


# -- analyze --------------------------------------------------------------------------------
def _add_analyze(sub) -> None:
    p = sub.add_parser(
        "analyze",
        help="equilibrium, Eq. 54, stability verdict and modes of one system",
        description="Solve the equilibrium of SYSTEM.toml, build its linear model (Eq. 54), "
        "and print the tensions, the stability verdict with its reasons, and the modes.",
    )
    p.add_argument("system", metavar="SYSTEM.toml", help="system file (docs/configuration.md)")
    p.add_argument("--json", action="store_true", help="print one JSON document instead")
    p.set_defaults(func=_run_analyze)


def _run_analyze(args) -> int:
    from .analysis.linearize import linearize
    from .model.config import load_system

    system = load_system(args.system)
    lin = linearize(system)
    report = _assess_or_none(lin)
    eq = lin.equilibrium
    wc = lin.orbit_rate
    if args.json:
        doc = {
            "system": system.name,
            "orbit_rate_rad_s": wc,
            "equilibrium": eq.to_dict(),
            "eigenvalues_rad_s": [[float(z.real), float(z.imag)] for z in lin.eigenvalues()],
        }
        if report is not None:
            doc["stability"] = report.to_dict()
        print(json.dumps(doc, indent=2))
        return 0
    out = [f"system: {system.name}   (orbit rate w_c = {wc:.6g} rad/s, "
           f"period {system.orbit.period:.6g} s)", "", "equilibrium (Eq. 53):"]
    out.append(f"  p1 = {_vec(eq.p1)} m   p2 = {_vec(eq.p2)} m   "
               f"({eq.iterations} Newton iterations, force residual {eq.residual:.2e} N)")
    I = eq.system_inertia
    out.append(f"  system inertia diag = {_vec(I.diagonal(), '.6g')} kg m^2")
    out.append("  tensions:")
    for name, t in zip(eq.tether_names, eq.tensions, strict=True):
        out.append(f"    {name:<12s} {t:14.6g} N")
    if report is not None:
        out += ["", str(report)]
    else:
        out += ["", "eigenvalues of the state matrix (rad/s; and / w_c):"]
        for z in lin.eigenvalues():
            if z.imag >= 0:
                out.append(f"  {z.real:+.6e} {z.imag:+.6e}j    ({z.real / wc:+.4e} "
                           f"{z.imag / wc:+.4e}j)")
    print("\n".join(out))
    return 0


def _assess_or_none(lin):
    try:
        from .theory.stability import assess
    except ImportError:  # pragma: no cover - stability module not installed yet
        return None
    return assess(lin)


def _vec(v, fmt: str = ".6f") -> str:
    return "(" + ", ".join(format(float(x), fmt) for x in v) + ")"


# -- sweep, plot ----------------------------------------------------------------------------
def _add_sweep(sub) -> None:
    from .analysis.plotting import CHARTS

    p = sub.add_parser(
        "sweep", help="run a sweep file into a CSV (and a chart, and a modes table)",
        description="Evaluate every point of SPEC.toml (docs/sweeps.md): one CSV row per point "
        "with the verdict, the theorem, the largest real part, the inertia of K + C + g, the "
        "tensions and k1, k3. An interrupted run resumes when run again. Several specs run "
        "one after the other (`gyricstab sweep sweeps/*.toml` redraws every chart of the "
        "documentation); -o, --chart and --modes then do not apply.")
    p.add_argument("spec", metavar="SPEC.toml", nargs="+")
    p.add_argument("-o", "--output", help="CSV to write (default: the spec's [output].csv)")
    p.add_argument("--chart", help="PNG to draw (default: the spec's [output].chart)")
    p.add_argument("--modes", help="modes CSV (default: the spec's [output].modes)")
    p.add_argument("--workers", type=int, default=None,
                   help="local processes (default: every core)")
    p.add_argument("--scheduler", help="address of a Dask scheduler to run on")
    p.add_argument("--chunk-size", type=int, default=None, help="points per chunk")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    p.set_defaults(func=_run_sweep)

    q = sub.add_parser("plot", help="draw a chart from a sweep CSV",
                       description="Redraw a chart from the CSV of `gyricstab sweep`.")
    q.add_argument("csv", metavar="out.csv")
    q.add_argument("--x", required=True, help="axis column for the horizontal axis")
    q.add_argument("--y", help="axis column for the vertical axis (stability map)")
    q.add_argument("--kind", choices=tuple(CHARTS), default=None,
                   help="chart (default: map with --y, else loci from --modes)")
    q.add_argument("--modes", help="modes CSV (loci and eigenvalue charts)")
    q.add_argument("-o", "--output", required=True, help="PNG to write")
    q.add_argument("--logx", action="store_true")
    q.add_argument("--logy", action="store_true")
    q.set_defaults(func=_run_plot)


def _run_sweep(args) -> int:
    specs = list(args.spec)
    if len(specs) > 1:
        for flag in ("output", "chart", "modes"):
            if getattr(args, flag):
                raise ConfigError(f"--{flag} names one file: give one SPEC.toml with it "
                                  f"(got {len(specs)})")
    for path in specs:
        _run_one_sweep(args, path)
    return 0


def _run_one_sweep(args, spec_path) -> None:
    from .analysis.plotting import needs_modes, save_chart
    from .analysis.sweep import DEFAULT_CHUNK_SIZE, sweep
    from .model.config import load_sweep

    spec = load_sweep(spec_path)
    out = Path(args.output) if args.output else spec.output.get("csv")
    if out is None:
        raise ConfigError(f"{spec_path}: no output CSV: give -o out.csv or [output].csv")
    chart = Path(args.chart) if args.chart else spec.output.get("chart")
    modes = Path(args.modes) if args.modes else spec.output.get("modes")
    kind = spec.output.get("chart_kind", "map")
    more = [] if args.chart else list(spec.output.get("more_charts", []))
    kinds = ([kind] if chart is not None else []) + [k for k, _ in more]
    if modes is None and any(needs_modes(k) for k in kinds):
        modes = out.with_name(out.stem + "-modes.csv")
    df = sweep(spec.system, spec.axes, spec.mode, workers=args.workers,
               scheduler=args.scheduler, path=out, modes_path=modes,
               chunk_size=args.chunk_size or spec.chunk_size or DEFAULT_CHUNK_SIZE,
               progress=False if args.quiet else None)
    if chart is not None:
        for k, target in [(kind, chart), *more]:
            save_chart(df, spec.axes, k, target, modes=modes, x=spec.output.get("x"),
                       y=spec.output.get("y"), title=spec.description or spec.name)
    if not args.quiet:
        counts = df["verdict"].value_counts()
        summary = ", ".join(f"{v} {int(counts[v])}" for v in
                            ("asymptotically_stable", "stable", "drift", "unstable", "error")
                            if v in counts)
        print(f"{spec.name}: {len(df)} points ({summary})")
        charts = ([chart] if chart else []) + [t for _, t in more]
        print(f"wrote {out}" + (f", {modes}" if modes else "")
              + "".join(f", {c}" for c in charts))


def _run_plot(args) -> int:
    from .analysis.plotting import needs_modes, save_chart
    from .analysis.sweep import COLUMNS
    from .analysis.sweepio import read_sweep
    from .model.config import Axis

    path = Path(args.csv)
    if not path.exists():
        raise ConfigError(f"{path}: no such file")
    df = read_sweep(path)
    for c in (args.x, args.y):
        if c is not None and c not in df.columns:
            raise ConfigError(f"{path}: no column {c!r}; axis columns: "
                              f"{[c for c in df.columns if c not in COLUMNS]}")
    kind = args.kind or ("map" if args.y else "loci")
    axes = [Axis(args.x.removeprefix("scale:"), sorted(set(df[args.x])),
                 scale=args.x.startswith("scale:"), log=args.logx)]
    if args.y:
        axes.append(Axis(args.y.removeprefix("scale:"), sorted(set(df[args.y])),
                         scale=args.y.startswith("scale:"), log=args.logy))
    if needs_modes(kind) and not args.modes:
        beside = path.with_name(path.stem + "-modes.csv")  # where `gyricstab sweep` puts it
        if not beside.exists():
            raise ConfigError(f"--kind {kind}: draws the modes table: give --modes MODES.csv "
                              f"(gyricstab sweep writes one with --modes, or beside the CSV "
                              f"for 1-D sweeps), or --y COLUMN for a map")
        args.modes = str(beside)
    save_chart(df, axes, kind, Path(args.output), modes=args.modes, x=args.x, y=args.y)
    print(f"wrote {args.output}")
    return 0


# -- bench ----------------------------------------------------------------------------------
def _add_bench(sub) -> None:
    p = sub.add_parser("bench", help="benchmarks: sweep cost vs bare eigenvalues, speed-ups",
                       description="Run the benchmarks and print timings and ratios.")
    p.set_defaults(func=_run_bench)


def _run_bench(args) -> int:
    from .bench import bench_all

    bench_all()
    return 0


# -- the parser ---------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``gyricstab`` (also used to generate the CLI reference)."""
    parser = argparse.ArgumentParser(
        prog="gyricstab",
        description="Attitude-stability analysis of tether-stabilized orbiting antennas "
        "(stationary damped gyric systems, Eq. 54).",
    )
    parser.add_argument("--version", action="version", version=f"gyricstab {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an unexpected error")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_analyze(sub)
    # Further subcommands register here, one function each: export, simulate and confirm
    # from the modules that still hold their command-line glue; then sweep, plot and bench,
    # whose glue is in this module (the order is that of `gyricstab --help`).
    for register in _registrars():
        register(sub)
    _add_sweep(sub)  # sweep and plot
    _add_bench(sub)
    return parser


def _registrars():
    import importlib

    found = []
    for module, name in (
        ("gyricstab.analysis.statespace", "add_cli"),
        ("gyricstab.analysis.simulate", "add_cli"),
    ):
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as err:
            if err.name != module:
                raise
            continue
        fn = getattr(mod, name, None)
        if fn is not None:
            found.append(fn)
    return found


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except GyricstabError as err:
        print(f"gyricstab {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"gyricstab {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `gyricstab analyze x.toml | head`
        return 0
    except Exception as err:  # an unexpected failure: one line unless --debug
        if args.debug:
            raise
        print(f"gyricstab {args.command}: internal error: {type(err).__name__}: {err} "
              "(run with --debug for the traceback, and please report it)", file=sys.stderr)
        return 1
