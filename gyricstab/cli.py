"""The ``gyricstab`` command line.

Every subcommand is registered in :func:`build_parser`; a bad input becomes one line on
stderr and exit status 2 (no traceback), an interrupted run exits 130.  ``--debug`` (before
the subcommand) shows the traceback of an unexpected error.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

from . import __version__
from .errors import ConfigError, GyricstabError, ParameterError

__all__ = ["build_parser", "main"]


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's default in its help, unless the help already says it, or there is
    none to say (None, a flag's False)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if ("default" in text or action.default in (None, False, argparse.SUPPRESS)
                or not action.option_strings):
            return text
        return text + " (default: %(default)s)"


class _RawHelp(_Help, argparse.RawDescriptionHelpFormatter):
    """:class:`_Help`, with the description and epilog kept as typed."""


def _add_quiet(p, what: str = "elapsed-time indicator") -> None:
    p.add_argument("-q", "--quiet", action="store_true",
                   help=f"nothing on stderr but errors: no {what} (else shown on a terminal "
                   "when the run takes over 2 s)")


def _add_json(p) -> None:
    p.add_argument("--json", action="store_true",
                   help="print one JSON document on stdout instead of the report")


def _print_json(doc) -> None:
    from .theory.modes import to_jsonable

    print(json.dumps(to_jsonable(doc), indent=2, allow_nan=False))


class _Working:
    """An elapsed-time indicator on stderr (tqdm, shown after 2 s on a terminal) for a
    command whose computation reports no progress of its own; a no-op when ``show`` is
    false."""

    def __init__(self, show: bool, what: str):
        self.show, self.what, self.bar, self.thread = show, what, None, None

    def __enter__(self):
        if self.show:
            import threading

            from tqdm.auto import tqdm

            self.bar = tqdm(desc=self.what, total=None, delay=2.0, file=sys.stderr,
                            leave=False, bar_format="{desc}: {elapsed} elapsed")
            self.stop = threading.Event()

            def tick():
                while not self.stop.wait(0.5):
                    self.bar.refresh()

            self.thread = threading.Thread(target=tick, daemon=True)
            self.thread.start()
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.stop.set()
            self.thread.join()
            self.bar.close()
        return False


def _check_written(inputs, outputs: dict) -> None:
    """The files a command is to write, checked before any work
    (:func:`gyricstab.model.spec.check_outputs`: not an input, not a directory, a chart's
    suffix, no two one file); their folders are made."""
    from .model.spec import check_outputs

    outputs = {what: Path(path) for what, path in outputs.items() if path}
    check_outputs(outputs, inputs)
    for path in outputs.values():
        path.parent.mkdir(parents=True, exist_ok=True)


def _show_progress(args) -> bool:
    return not getattr(args, "quiet", False) and sys.stderr.isatty()


# -- analyze --------------------------------------------------------------------------------
def _add_analyze(sub) -> None:
    p = sub.add_parser(
        "analyze", formatter_class=_Help,
        help="equilibrium, Eq. 54, stability verdict and modes of one system",
        description="Solve the equilibrium of SYSTEM.toml, build its linear model (Eq. 54), "
        "and print the tensions, the stability verdict with its reasons, and the modes.",
    )
    p.add_argument("system", metavar="SYSTEM.toml", help="system file (docs/configuration.md)")
    _add_json(p)
    p.set_defaults(func=_run_analyze)


def _run_analyze(args) -> int:
    import numpy as np

    from .analysis.linearize import linearize
    from .model.io import load_system
    from .theory.stability import assess

    system = load_system(args.system)
    lin = linearize(system)
    report = assess(lin)
    eq = lin.equilibrium
    wc = lin.orbit_rate
    if args.json:
        doc = {
            "system": system.name,
            "orbit_rate_rad_s": wc,
            "equilibrium": eq.to_dict(),
            "eigenvalues_rad_s": [[float(z.real), float(z.imag)] for z in lin.eigenvalues()],
            "stability": report.to_dict(),
        }
        _print_json(doc)
        return 0
    out = [f"system: {system.name}   (orbit rate w_c = {wc:.6g} rad/s, "
           f"period {system.orbit.period:.6g} s)", "", "equilibrium (Eq. 53):"]
    out.append(f"  p1 = {_vec(eq.p1)} m   p2 = {_vec(eq.p2)} m   "
               f"({eq.iterations} Newton iterations, force residual {eq.residual:.2e} N)")
    out.append(f"  attitude (roll, pitch, yaw: 1-2-3 Euler angles of F_R relative to F_O) = "
               f"{_vec(eq.attitude_deg + 0.0, '.6g')} deg"
               + ("" if eq.tilted else "   (nadir-aligned)"))
    out.append(f"  principal moments about along-track, orbit-normal, nadir = "
               f"{_vec(eq.principal_moments, '.6g')} kg m^2")
    rep = eq.assignment_report()
    out.append(f"  principal-axis assignment {eq.assignment} (continued from the design): "
               f"{rep['region']} as a rigid body")
    if rep["message"]:
        out.append(f"    {rep['message']}")
    if eq.pinned is not None:
        out.append(f"  two principal moments coincide: {eq.pinned} held at 0; neutral "
                   f"direction dtheta = {_vec(np.round(eq.neutral[:3], 12) + 0.0, '.3g')}, "
                   f"|dp| = {np.abs(eq.neutral[3:]).max():.3g} m per rad")
    if lin.frame != "F_R":
        out.append("  Eq. 54 coordinates: relative to the equilibrium, in F_R' (= F_O there)")
    I = eq.system_inertia
    out.append(f"  system inertia diag = {_vec(I.diagonal(), '.6g')} kg m^2")
    out.append("  tensions:")
    for name, t in zip(eq.tether_names, eq.tensions, strict=True):
        out.append(f"    {name:<12s} {t:14.6g} N")
    out += ["", str(report)]
    print("\n".join(out))
    return 0


def _vec(v, fmt: str = ".6f") -> str:
    return "(" + ", ".join(format(float(x), fmt) for x in v) + ")"


# -- simulate, confirm ----------------------------------------------------------------------
def _add_simulate_and_confirm(sub) -> None:
    p = sub.add_parser("simulate", help="nonlinear simulation from a perturbed equilibrium",
                       formatter_class=_Help,
                       description="Integrate the nonlinear equations of motion (Eq. 39) of "
                       "SYSTEM.toml from its equilibrium plus a perturbation.")
    p.add_argument("system", metavar="SYSTEM.toml")
    p.add_argument("--orbits", type=float, default=5.0, help="time span [orbits] (default 5)")
    p.add_argument("--perturb", action="append", metavar="NAME=VALUE",
                   help="perturbation of a coordinate (theta1 [rad], p1_x [m], ...) or rate "
                   "(theta1_dot [rad/s], ...); repeat for several")
    p.add_argument("--method", default="Radau", help="solve_ivp method (default Radau)")
    p.add_argument("--rtol", type=float, default=1e-9,
                   help="relative tolerance (default 1e-9)")
    p.add_argument("--samples", type=int, default=200,
                   help="output samples per orbit (default 200)")
    p.add_argument("-o", "--output", metavar="sim.csv", help="write the time history as CSV")
    p.add_argument("--chart", metavar="sim.png", help="save the chart")
    _add_quiet(p, "progress bar")
    _add_json(p)
    p.set_defaults(func=_run_simulate)
    c = sub.add_parser(
        "confirm", help="linear eigenvalues against the nonlinear simulation",
        formatter_class=_RawHelp,
        description="Start the nonlinear simulation along each attitude mode of SYSTEM.toml "
        "and compare the measured frequency and growth rate with the linear eigenvalue.\n"
        "A real part is compared relative to its own size where the simulated span resolves "
        "it\n(from the fit of the motion or from its energy balance); else the mode is 'not "
        "resolved'.",
        epilog="exit status: 0 confirmed, 1 not confirmed (a mode disagrees), 3 not resolved "
        "(none\ndisagrees, some could not be resolved), 2 bad input or a stopped simulation.")
    c.add_argument("system", metavar="SYSTEM.toml")
    c.add_argument("--amplitude", type=float, default=1e-4,
                   help="mode amplitude [rad] (default 1e-4)")
    c.add_argument("--orbits", type=float, default=None,
                   help="span per mode [orbits] (default: 10 periods of the mode, or until a "
                   "growing mode grew 100-fold)")
    c.add_argument("--modes", choices=("attitude", "all"), default="attitude",
                   help="which modes (default attitude)")
    c.add_argument("--freq-tol", type=float, default=0.01,
                   help="relative frequency tolerance (default 0.01)")
    c.add_argument("--rate-tol", type=float, default=0.02,
                   help="real-part tolerance, relative to its own size (default 0.02)")
    c.add_argument("--rtol", type=float, default=1e-9,
                   help="integration tolerance (default 1e-9)")
    _add_quiet(c, "progress bar")
    _add_json(c)
    c.set_defaults(func=_run_confirm)


def _parse_perturb(items) -> dict:
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep:
            raise ParameterError("--perturb", item, "NAME=VALUE, e.g. theta1=0.01")
        if name.strip() in out:  # the last would win silently
            raise ParameterError("--perturb", item, f"each coordinate once ({name.strip()} "
                                 f"= {out[name.strip()]!r} given before)")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise ParameterError(f"--perturb {name.strip()}", value, "a number") from None
    return out


def _run_simulate(args) -> int:
    """Simulate; a stop before the end (Euler guard, chattering, solver failure) prints its
    message as one line on stderr and exits 2, after writing what was computed."""
    import numpy as np

    from .analysis.simulate import simulate
    from .model.io import load_system

    _check_written([args.system], {"-o": args.output, "--chart": args.chart})
    system = load_system(args.system)
    initial = _parse_perturb(args.perturb)
    period = system.orbit.period
    with _OrbitBar(not args.quiet and sys.stderr.isatty(), args.orbits) as bar:
        res = simulate(system, orbits=args.orbits, initial=initial, method=args.method,
                       rtol=args.rtol, samples_per_orbit=args.samples,
                       progress=None if bar is None else
                       (lambda t: bar.update(round(t / period, 3) - bar.n)))
    written = _write_simulation(res, args)
    if args.json:
        _print_json({**res.summary(), "wrote": written})
        if not res.success:
            print(f"gyricstab {args.command}: stopped: {res.message}", file=sys.stderr)
        return 0 if res.success else 2
    if len(res.t):
        print(f"{system.name}: {res.orbits[-1]:.4g} orbits in {res.wall_time:.3g} s "
              f"({res.nfev} f evals, {res.method})")
        peak = np.degrees(np.abs(res.euler).max(0))
        print(f"  peak |theta1|, |theta2|, |theta3| = {peak[0]:.4g}, {peak[1]:.4g}, "
              f"{peak[2]:.4g} deg; smallest tension {res.tensions.min():.4g} N")
    for name, spans in res.slack_intervals.items():
        text = ", ".join(f"{a / system.orbit.period:.4g}-"
                         f"{'end' if b is None else f'{b / system.orbit.period:.4g}'}"
                         for a, b in spans)
        print(f"  {name} slack (orbits): {text}")
    for path in written:
        print(f"  wrote {path}")
    if not res.success:
        print(f"gyricstab {args.command}: stopped: {res.message}", file=sys.stderr)
        return 2
    return 0


def _write_simulation(res, args) -> list[str]:
    """Write the CSV and the chart asked for; the paths written."""
    written = []
    if args.output:
        res.to_csv(args.output)
        written.append(args.output)
    if args.chart and len(res.t):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(10.0, 10.0), layout="constrained")
        res.plot(fig=fig)
        fig.savefig(args.chart, dpi=120)
        plt.close(fig)
        written.append(args.chart)
    return written


class _OrbitBar:
    """A tqdm bar over simulated orbits on stderr (shown after 2 s), or None."""

    def __init__(self, show: bool, total: float):
        self.show, self.total, self.bar = show, total, None

    def __enter__(self):
        if self.show:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=self.total, unit="orbit", delay=2.0, file=sys.stderr,
                            leave=False)
        return self.bar

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.close()
        return False


#: Exit status of ``gyricstab confirm`` by :attr:`ConfirmReport.outcome`.
CONFIRM_EXIT = {"confirmed": 0, "not_confirmed": 1, "not_resolved": 3}


def _run_confirm(args) -> int:
    """Confirm; the exit status says the outcome (:data:`CONFIRM_EXIT`)."""
    from .analysis.confirm import confirm
    from .model.io import load_system

    system = load_system(args.system)
    rep = confirm(system, amplitude=args.amplitude, orbits=args.orbits, modes=args.modes,
                  freq_tol=args.freq_tol, rate_tol=args.rate_tol, rtol=args.rtol,
                  progress=False if args.quiet else None)
    if args.json:
        _print_json(rep.to_dict())
    else:
        print(rep)
    return CONFIRM_EXIT[rep.outcome]


# -- export ---------------------------------------------------------------------------------
def _add_export(sub) -> None:
    """Register ``gyricstab export SYSTEM.toml -o MODEL.npz|MODEL.mat [--time-unit s|orbit]``."""
    from .analysis.statespace import TIME_UNITS

    p = sub.add_parser(
        "export", formatter_class=_Help,
        help="write the state-space model (A, B, C, D with names) to .npz or .mat",
        description="Solve the equilibrium of SYSTEM.toml, linearize it (Eq. 54) and write "
        "the state-space model x' = A x + B u, y = C x (18 states, inputs: body torque and "
        "forces on P1 and P2 in F_R, outputs: the 9 coordinates) with its signal names and "
        "w_c. The format follows the suffix of -o: .npz (NumPy) or .mat (MATLAB).",
    )
    p.add_argument("system", metavar="SYSTEM.toml", help="system file (docs/configuration.md)")
    p.add_argument("-o", "--output", required=True, metavar="MODEL.npz|MODEL.mat",
                   help="file to write (.npz or .mat)")
    p.add_argument("--time-unit", choices=TIME_UNITS, default="s",
                   help="'s': time in seconds; 'orbit': time w_c t (A, B divided by "
                   "w_c; states and inputs stay SI) (default: s)")
    _add_json(p)
    p.set_defaults(func=_run_export)


def _run_export(args) -> int:
    from .analysis.linearize import linearize
    from .analysis.statespace import check_model_path, to_statespace
    from .model.io import load_system

    check_model_path(args.output)  # before the (slower) equilibrium solve
    lin = linearize(load_system(args.system))
    model = to_statespace(lin, time_unit=args.time_unit)
    path = model.save(args.output)
    if args.json:
        _print_json({"wrote": str(path), "states": list(model.state_names),
                     "inputs": list(model.input_names), "outputs": list(model.output_names),
                     "time_unit": model.time_unit, "orbit_rate_rad_s": model.orbit_rate,
                     "state_frame": model.state_frame})
        return 0
    unit = "s" if model.time_unit == "s" else "orbit (nu = w_c t)"
    print(f"wrote {path}: {model.nstates} states, {model.ninputs} inputs "
          f"({', '.join(model.input_names)}), {model.noutputs} outputs "
          f"({', '.join(model.output_names)}); time unit {unit}, w_c = {model.orbit_rate:.6g} "
          "rad/s")
# -- sweep, plot ----------------------------------------------------------------------------
def _add_sweep(sub) -> None:
    from .analysis.plotting import CHARTS

    p = sub.add_parser(
        "sweep", formatter_class=_Help,
        help="run a sweep file into a CSV (and a chart, and a modes table)",
        description="Evaluate every point of SPEC.toml (docs/sweeps.md): one CSV row per point "
        "with the verdict, the theorem, the largest real part, the inertia of K + C + g, the "
        "tensions and k1, k3. An interrupted run resumes when run again. Several specs run "
        "one after the other; -o, --chart and --modes then do not apply. "
        "`gyricstab sweep sweeps/*.toml --charts docs/img` redraws every chart of the "
        "documentation. Paths typed here may go anywhere; a spec's own outputs stay in its "
        "folder. No output may be an input.")
    p.add_argument("spec", metavar="SPEC.toml", nargs="+")
    p.add_argument("-o", "--output", help="CSV to write (default: the spec's [output].csv)")
    p.add_argument("--chart", help="PNG to draw (default: the spec's [output].chart)")
    p.add_argument("--modes", help="modes CSV (default: the spec's [output].modes)")
    p.add_argument("--charts", metavar="DIR",
                   help="draw every chart of the spec(s) into DIR, under the file names the "
                   "specs give (default: where each spec's [output] puts them)")
    p.add_argument("--workers", type=int, default=None,
                   help="local processes (default: every core)")
    p.add_argument("--scheduler", help="address of a Dask scheduler to run on")
    p.add_argument("--chunk-size", type=int, default=None,
                   help="points per chunk (default: the spec's chunk_size, else "
                   f"{_default_chunk_size()})")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress bar, no summary (the bar is shown on a terminal when "
                   "the run takes over 2 s)")
    _add_slow_orbits(p)
    p.set_defaults(func=_run_sweep)

    q = sub.add_parser("plot", help="draw a chart from a sweep CSV", formatter_class=_Help,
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
    _add_slow_orbits(q)
    q.set_defaults(func=_run_plot)


def _default_chunk_size() -> int:
    from .analysis.sweep import DEFAULT_CHUNK_SIZE

    return DEFAULT_CHUNK_SIZE


def _orbits_or_zero(text: str) -> float:
    """A finite number of orbits >= 0 (argparse type)."""
    import math

    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a finite number of orbits >= 0")
    return value


def _add_slow_orbits(p) -> None:
    from .analysis.plotting import SLOW_ORBITS

    p.add_argument("--slow-orbits", type=_orbits_or_zero, default=SLOW_ORBITS, metavar="N",
                   help="maps shade apart the asymptotically stable points damped slower "
                   f"than N orbits (e-folding time; 0: no shade; default: {SLOW_ORBITS:g})")


def _run_sweep(args) -> int:
    specs = list(args.spec)
    if args.charts:
        charts = Path(args.charts)
        if charts.exists() and not charts.is_dir():
            raise ConfigError(f"--charts {charts}: expected a folder to draw the charts in, "
                              "not a file")
        charts.mkdir(parents=True, exist_ok=True)
    if len(specs) > 1:
        for flag in ("output", "chart", "modes"):
            if getattr(args, flag):
                raise ConfigError(f"--{flag} names one file: give one SPEC.toml with it "
                                  f"(got {len(specs)})")
    # every spec read and its outputs checked before any runs, then all of them together: no
    # spec writes over another's input, no two write one file
    from .model.spec import check_outputs

    jobs = [_prepare_sweep(args, path) for path in specs]
    if len(jobs) > 1:
        check_outputs({f"{path} {what}": target for path, job in zip(specs, jobs, strict=True)
                       for what, target in job[1].items()},
                      [i for job in jobs for i in job[0].inputs])
    for job in jobs:
        _run_one_sweep(args, *job)
    return 0


def _prepare_sweep(args, spec_path) -> tuple:
    """A spec read, its outputs checked: ``(spec, outputs, out, chart, modes, kind, more)``."""
    from .analysis.plotting import needs_modes
    from .model.spec import check_outputs, load_sweep

    spec = load_sweep(spec_path)
    out = Path(args.output) if args.output else spec.output.get("csv")
    if out is None:
        raise ConfigError(f"{spec_path}: no output CSV: give -o out.csv or [output].csv")
    chart = Path(args.chart) if args.chart else spec.output.get("chart")
    modes = Path(args.modes) if args.modes else spec.output.get("modes")
    kind = spec.output.get("chart_kind", "map")
    more = [] if args.chart else list(spec.output.get("more_charts", []))
    if args.charts:  # a typed folder: the specs' chart file names, there
        chart = Path(args.charts) / Path(chart).name if chart is not None else None
        more = [(k, Path(args.charts) / Path(target).name) for k, target in more]
    kinds = ([kind] if chart is not None else []) + [k for k, _ in more]
    if modes is None and any(needs_modes(k) for k in kinds):
        modes = out.with_name(out.stem + "-modes.csv")
    # Typed paths may go anywhere (the spec's own outputs were held to its folder when it was
    # read), but no output may be an input or a directory, and no two may be one file.
    outputs = {"-o" if args.output else "[output].csv": out,
               "--modes" if args.modes else "modes table": modes,
               "--chart" if args.chart else "[output].chart": chart,
               **{f"more_charts[{i}]": target for i, (_, target) in enumerate(more)},
               "[output].boundary": spec.output.get("boundary")}
    outputs = {name: path for name, path in outputs.items() if path is not None}
    check_outputs(outputs, spec.inputs)
    return spec, outputs, out, chart, modes, kind, more


def _run_one_sweep(args, spec, outputs, out, chart, modes, kind, more) -> None:
    from .analysis.plotting import save_chart
    from .analysis.sweep import DEFAULT_CHUNK_SIZE, summary_line, sweep
    from .analysis.sweepio import read_sweep

    # streamed: O(chunk) rows in memory; the frame is read back only for the charts
    summary = sweep(spec.system, spec.axes, spec.mode, workers=args.workers,
                    scheduler=args.scheduler, path=out, modes_path=modes,
                    chunk_size=args.chunk_size if args.chunk_size is not None
                    else spec.chunk_size or DEFAULT_CHUNK_SIZE,
                    progress=False if args.quiet else None, return_frame=False)
    overlay = _sweep_boundary(spec)  # the [boundary] table's curve: CSV, and over the maps
    if chart is not None:
        df = read_sweep(out)
        for k, target in [(kind, chart), *more]:
            save_chart(df, spec.axes, k, target, modes=modes, x=spec.output.get("x"),
                       y=spec.output.get("y"), title=spec.description or spec.name,
                       slow_orbits=args.slow_orbits or None,
                       **(overlay if k == "map" else {}))
    if not args.quiet:
        counts = summary_line(summary.verdicts, summary.statuses)
        print(f"{spec.name}: {summary.n_points} points ({counts})")
        charts = ([chart] if chart else []) + [t for _, t in more]
        charts += [spec.output["boundary"]] if "boundary" in spec.output else []
        print(f"wrote {out}" + (f", {modes}" if modes else "")
              + "".join(f", {c}" for c in charts)
              + ("" if not summary.replaced else " (replaced "
                 + ", ".join(str(p) for p in summary.replaced)
                 + " by an atomic rename, after the run completed)"))


def _run_plot(args) -> int:
    from .analysis.plotting import needs_modes, save_chart
    from .analysis.sweep import COLUMNS
    from .analysis.sweepio import read_sweep
    from .model.spec import Axis

    path = Path(args.csv)
    if not path.exists():
        raise ConfigError(f"{path}: no such file")
    _check_written([path] + ([args.modes] if args.modes else []), {"-o chart": args.output})
    df = read_sweep(path)
    if "verdict" not in df.columns:
        raise ConfigError(f"{path}: a modes table; plot draws the points table (the CSV of "
                          "gyricstab sweep -o), with a modes table as --modes")
    for c, log in ((args.x, args.logx), (args.y, args.logy)):
        if c is not None and c not in df.columns:
            raise ConfigError(f"{path}: no column {c!r}; axis columns: "
                              f"{[c for c in df.columns if c not in COLUMNS]}")
        if c is not None and log and not (df[c] > 0).all():
            raise ConfigError(f"{path}: column {c!r} has values <= 0 ({df[c].min():g}): "
                              "expected positive values for a log axis")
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
    modes = None
    if args.modes:
        modes = read_sweep(args.modes)
        if "branch" not in modes.columns:
            raise ConfigError(f"--modes {args.modes}: a points table, not a modes table (the "
                              "modes CSV of gyricstab sweep --modes)")
    save_chart(df, axes, kind, Path(args.output), modes=modes, x=args.x, y=args.y,
               slow_orbits=args.slow_orbits or None)
    print(f"wrote {args.output}")
    return 0


# -- bench ----------------------------------------------------------------------------------
def _add_bench(sub) -> None:
    p = sub.add_parser("bench", formatter_class=_Help,
                       help="benchmarks: sweep cost vs bare eigenvalues, speed-ups",
                       description="Run the benchmarks and print timings and ratios.")
    from .bench import add_arguments

    add_arguments(p)
    p.set_defaults(func=_run_bench)


def _run_bench(args) -> int:
    from .bench import run

    return run(args)


# -- margins, boundary -----------------------------------------------------------------------
def _add_margins_and_boundary(sub) -> None:
    """Register ``gyricstab margins`` and ``gyricstab boundary``."""
    p = sub.add_parser(
        "margins", formatter_class=_Help,
        help="nearest critical values of each parameter, and eigenvalue sensitivities",
        description="For the design SYSTEM.toml: per parameter (each tether group's stiffness, "
        "length and damping, the end masses, the body's principal moments, the orbit) the "
        "nearest values below and above the design where the stability verdict changes (as "
        "factors on the design's value, with the mechanism and the mode), and d lambda / d ln p "
        "and d zeta / d ln p of the least damped modes.",
    )
    p.add_argument("system", metavar="SYSTEM.toml", help="system file (docs/configuration.md)")
    p.add_argument("--path", action="append", metavar="P", dest="paths",
                   help="a parameter to examine (a path such as tethers.stiffness, or "
                   "P1-tethers.length, body.I2); repeat for several (default: all)")
    p.add_argument("--span", type=float, default=10.0,
                   help="search each side to 1/SPAN and SPAN times the design (default 10)")
    p.add_argument("--modes", type=int, default=3,
                   help="least damped modes with sensitivities (default 3)")
    _add_json(p)
    _add_quiet(p)
    p.add_argument("--chart", metavar="margins.png", help="save the tornado chart")
    p.set_defaults(func=_run_margins)
    b = sub.add_parser(
        "boundary", formatter_class=_Help,
        help="critical values of one parameter, or the boundary curve through a second",
        description="The values of parameter P of SYSTEM.toml between LO and HI where the "
        "stability verdict changes, each refined to 1e-8 relative, with the verdicts on both "
        "sides, the mechanism (divergence, flutter, krein_collision, equilibrium_lost) and the "
        "mode. With --along, the boundary curve traced through a second parameter. Without "
        "--path, FILE is a sweep file whose [boundary] table says what to trace "
        "(docs/boundaries.md); the CSV goes to -o or its [output].boundary.",
    )
    b.add_argument("system", metavar="FILE",
                   help="SYSTEM.toml (docs/configuration.md) with --path and --bounds, or "
                   "SPEC.toml with a [boundary] table")
    b.add_argument("--path", metavar="P",
                   help="the parameter (e.g. tethers.length, orbit.rate, P2-tethers.stiffness)")
    b.add_argument("--bounds", nargs=2, type=float, metavar=("LO", "HI"))
    b.add_argument("--relative", action="store_true",
                   help="LO and HI are factors on the design's value(s) of P")
    b.add_argument("--along", nargs=4, metavar=("P2", "V1", "V2", "N"),
                   help="trace the boundary through N values of P2 from V1 to V2")
    b.add_argument("--log", action="store_true", help="geometric spacing of the --along values")
    b.add_argument("--samples", type=int, default=9, help="values scanned (default 9)")
    b.add_argument("--rtol", type=float, default=1e-8, help="relative tolerance (default 1e-8)")
    b.add_argument("-o", "--output", metavar="out.csv",
                   help="write the crossings (or the traced curve) as CSV")
    _add_json(b)
    _add_quiet(b)
    b.set_defaults(func=_run_boundary)


def _run_margins(args) -> int:
    from .analysis.margins import margins
    from .model.io import load_system

    _check_written([args.system], {"--chart": args.chart})
    system = load_system(args.system)
    with _Working(_show_progress(args), "margins"):
        rep = margins(system, args.paths, span=args.span, modes=args.modes)
    if args.json:
        _print_json(rep.to_dict())
    else:
        print(rep)
    if args.chart:
        _save_figure(rep.plot, args.chart)
        if not args.json:
            print(f"wrote {args.chart}")
    return 0


def _along_values(along, log: bool) -> tuple[str, list[float]]:
    import numpy as np

    name, v1, v2, n = along
    try:
        first, last = float(v1), float(v2)
    except ValueError:
        raise ParameterError("--along", along[1:3], "two numbers V1 V2") from None
    if not n.isdigit() or int(n) < 1:
        raise ParameterError("--along N", n, "a positive integer")
    if log and not (first > 0 and last > 0):
        raise ParameterError("--along", [first, last], "positive V1, V2 with --log")
    space = np.geomspace if log else np.linspace
    return name, space(first, last, int(n)).tolist()


def _run_boundary(args) -> int:
    from .analysis.boundary import boundary
    from .model.files import atomic_write_text
    from .model.io import load_system

    if args.path is None:
        return _run_spec_boundary(args)
    if args.bounds is None:
        raise ConfigError("--path needs --bounds LO HI (or give a SPEC.toml with a "
                          "[boundary] table and no --path)")
    _check_written([args.system], {"-o": args.output})
    _require_kind(args.system, "system")
    system = load_system(args.system)
    along = None if args.along is None else _along_values(args.along, args.log)
    with _Working(_show_progress(args), "boundary"):
        res = boundary(system, args.path, tuple(args.bounds), along=along,
                       relative=args.relative, samples=args.samples, rtol=args.rtol)
    table = _show_boundary(args, res, args.path, along)
    if args.output:
        atomic_write_text(args.output, table.to_csv(index=False))
        if not args.json:
            print(f"wrote {args.output}")
    return 0


def _run_spec_boundary(args) -> int:
    from .analysis.boundaryspec import spec_boundary
    from .model.files import atomic_write_text
    from .model.spec import check_outputs, load_sweep

    extra = [f for f in ("bounds", "along") if getattr(args, f) is not None]
    extra += [f"--{f}" for f in ("relative", "log") if getattr(args, f)]
    if extra:
        raise ConfigError(f"{args.system}: {', '.join(extra)} apply with --path; a sweep "
                          "file's [boundary] table says what to trace")
    _require_kind(args.system, "sweep")
    spec = load_sweep(args.system)
    b = spec.boundary
    if b is None:
        raise ConfigError(f"{args.system}: no [boundary] table (path, bounds, along; see "
                          "docs/boundaries.md), and no --path")
    out = Path(args.output) if args.output else spec.output.get("boundary")
    if out is not None:
        check_outputs({"-o" if args.output else "[output].boundary": out}, spec.inputs)
    with _Working(_show_progress(args), "boundary"):
        res = spec_boundary(spec)
    along = (b.along, b.values) if b.along is not None else None
    table = _show_boundary(args, res, b.path, along)
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out, table.to_csv(index=False))
        if not args.json:
            print(f"wrote {out}")
    return 0


def _require_kind(path, kind: str) -> None:
    """``boundary`` reads a system file with --path, a sweep file without: say which the
    other kind needs (its keys would read as unknown ones)."""
    from .model.toml import read_toml

    try:
        keys = set(read_toml(path))
    except (GyricstabError, ValueError):
        return  # the loader says what is wrong with it
    if kind == "sweep" and not {"axes", "boundary"} & keys and {"orbit", "body", "preset"} & keys:
        raise ConfigError(f"{path}: a system file: give --path P --bounds LO HI (or a sweep "
                          "file with a [boundary] table and no --path)")
    if kind == "system" and {"axes", "boundary"} & keys:
        raise ConfigError(f"{path}: a sweep file: its [boundary] table is traced without "
                          "--path and --bounds (or give a system file with them)")


def _show_boundary(args, res, path, along):
    """Print a boundary result (or its JSON); returns its table."""
    if along is None:
        table = res.to_pandas()
        if args.json:
            _print_json(res.to_dict())
        else:
            print(res)
    else:
        table = res
        if args.json:
            from .theory.modes import to_jsonable

            doc = {"attrs": to_jsonable(dict(res.attrs)),
                   "rows": to_jsonable(res.to_dict(orient="records"))}
            _print_json(doc)
        else:
            ok = res[res["status"] == "refined"]
            print(f"{path} traced through {len(along[1])} values of {along[0]}: "
                  f"{len(ok)} refined points, {res.attrs['evaluations']} evaluations")
            print(res.to_string(index=False, max_rows=40))
    return table


def _sweep_boundary(spec) -> dict:
    """Trace a sweep file's [boundary] (writing its [output].boundary CSV); returns the keyword
    arguments that draw it over a map chart (none when the charts take no ``boundaries``)."""
    if spec.boundary is None:
        return {}
    import inspect

    from .analysis.boundaryspec import boundary_table, spec_boundary
    from .analysis.plotting import save_chart
    from .model.files import atomic_write_text

    res = spec_boundary(spec)
    out = spec.output.get("boundary")
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out, boundary_table(res).to_csv(index=False))
    drawable = hasattr(res, "columns") and spec.boundary.overlay
    if drawable and "boundaries" in inspect.signature(save_chart).parameters:
        return {"boundaries": [res]}
    return {}


def _save_figure(draw, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ax = draw()
    ax.figure.savefig(path, dpi=120)
    plt.close(ax.figure)




# -- floquet --------------------------------------------------------------------------------
def _add_floquet(sub) -> None:
    """Register ``gyricstab floquet SYSTEM.toml [--eccentricity E] [--json]``."""
    p = sub.add_parser(
        "floquet", formatter_class=_Help,
        help="periodic motion on an eccentric orbit and its Floquet stability",
        description="Find the one-orbit-periodic relative motion of SYSTEM.toml on its "
        "eccentric orbit (or on one of eccentricity E) by shooting, continued from the "
        "circular equilibrium, and print its amplitudes and tension ranges, the Floquet "
        "multipliers of its monodromy, the verdict and the accuracy checks "
        "(docs/floquet.md).",
    )
    p.add_argument("system", metavar="SYSTEM.toml", help="system file (docs/configuration.md)")
    p.add_argument("--eccentricity", type=float, default=None, metavar="E",
                   help="orbit eccentricity, 0 <= E < 1 (default: the file's "
                   "orbit.eccentricity)")
    _add_json(p)
    _add_quiet(p)
    p.set_defaults(func=_run_floquet)


def _run_floquet(args) -> int:
    from .analysis.floquet import floquet
    from .core.eq54 import STATE_NAMES
    from .model.io import load_system

    system = load_system(args.system)
    with _Working(_show_progress(args), "floquet"):
        report = floquet(system, args.eccentricity)
    motion = report.motion
    if args.json:
        doc = report.to_dict()
        doc["periodic_motion"] = {
            "amplitudes": motion.amplitudes,
            "tension_range_N": {k: list(v) for k, v in motion.tension_range.items()},
            "residual": motion.residual, "iterations": motion.iterations,
            "drift": dict(zip(STATE_NAMES, motion.drift.tolist(), strict=True)),
        }
        _print_json(doc)
        return 0
    print(f"{motion}\n\n{report}")
    return 0


# -- the parser ---------------------------------------------------------------------------
#: A negative number as a value on the command line, in any float notation ("-1e-4", "-.5").
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line on stderr, exit status 2, like the
    other errors (argparse prints its usage first; ``--help`` still shows it)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse (before Python 3.13) takes "-1e-4" for an option, not a negative number
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``gyricstab`` (also used to generate the CLI reference)."""
    parser = _Parser(
        prog="gyricstab", formatter_class=_RawHelp,
        description="Attitude-stability analysis of tether-stabilized orbiting antennas "
        "(stationary damped gyric systems, Eq. 54).",
    )
    parser.add_argument("--version", action="version", version=f"gyricstab {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an unexpected error")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_analyze(sub)
    _add_export(sub)
    _add_simulate_and_confirm(sub)
    _add_floquet(sub)
    _add_sweep(sub)  # sweep and plot
    _add_margins_and_boundary(sub)
    _add_bench(sub)
    return parser


def _one_line_warning(command: str):
    """A ``warnings.showwarning`` that prints a warning as one line, like the errors."""
    def show(message, category, filename, lineno, file=None, line=None):
        print(f"gyricstab {command}: warning: {message}", file=sys.stderr)
    return show


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _one_line_warning(args.command)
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
