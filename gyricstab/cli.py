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

from . import __version__
from .errors import GyricstabError, ParameterError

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
    out += ["", str(report)]
    print("\n".join(out))
    return 0


def _vec(v, fmt: str = ".6f") -> str:
    return "(" + ", ".join(format(float(x), fmt) for x in v) + ")"


# -- simulate, confirm ----------------------------------------------------------------------
def _add_simulate_and_confirm(sub) -> None:
    p = sub.add_parser("simulate", help="nonlinear simulation from a perturbed equilibrium",
                       description="Integrate the nonlinear equations of motion (Eq. 39) of "
                       "SYSTEM.toml from its equilibrium plus a perturbation.")
    p.add_argument("system", metavar="SYSTEM.toml")
    p.add_argument("--orbits", type=float, default=5.0, help="time span [orbits] (default 5)")
    p.add_argument("--perturb", action="append", metavar="NAME=VALUE",
                   help="perturbation of a coordinate (theta1 [rad], p1_x [m], ...) or rate "
                   "(theta1_dot [rad/s], ...); repeat for several")
    p.add_argument("--method", default="Radau", help="solve_ivp method (default Radau)")
    p.add_argument("--rtol", type=float, default=1e-9, help="relative tolerance")
    p.add_argument("--samples", type=int, default=200, help="output samples per orbit")
    p.add_argument("-o", "--output", metavar="sim.csv", help="write the time history as CSV")
    p.add_argument("--chart", metavar="sim.png", help="save the chart")
    p.set_defaults(func=_run_simulate)
    c = sub.add_parser("confirm", help="linear eigenvalues against the nonlinear simulation",
                       description="Start the nonlinear simulation along each attitude mode "
                       "of SYSTEM.toml and compare the fitted frequency and growth rate with "
                       "the linear eigenvalue (exit 1 if they disagree).")
    c.add_argument("system", metavar="SYSTEM.toml")
    c.add_argument("--amplitude", type=float, default=1e-4, help="mode amplitude [rad]")
    c.add_argument("--orbits", type=float, default=None, help="span per mode [orbits]")
    c.add_argument("--modes", choices=("attitude", "all"), default="attitude")
    c.set_defaults(func=_run_confirm)


def _parse_perturb(items) -> dict:
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep:
            raise ParameterError("--perturb", item, "NAME=VALUE, e.g. theta1=0.01")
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

    system = load_system(args.system)
    res = simulate(system, orbits=args.orbits, initial=_parse_perturb(args.perturb),
                   method=args.method, rtol=args.rtol, samples_per_orbit=args.samples)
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
    if args.output:
        res.to_csv(args.output)
        print(f"  wrote {args.output}")
    if args.chart and len(res.t):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(10.0, 8.0), layout="constrained")
        res.plot(fig=fig)
        fig.savefig(args.chart, dpi=120)
        plt.close(fig)
        print(f"  wrote {args.chart}")
    if not res.success:
        print(f"gyricstab {args.command}: stopped: {res.message}", file=sys.stderr)
        return 2
    return 0


def _run_confirm(args) -> int:
    from .analysis.confirm import confirm
    from .model.io import load_system

    system = load_system(args.system)
    rep = confirm(system, amplitude=args.amplitude, orbits=args.orbits, modes=args.modes)
    print(rep)
    return 0 if rep.agree else 1


# -- export ---------------------------------------------------------------------------------
def _add_export(sub) -> None:
    """Register ``gyricstab export SYSTEM.toml -o MODEL.npz|MODEL.mat [--time-unit s|orbit]``."""
    from .analysis.statespace import TIME_UNITS

    p = sub.add_parser(
        "export",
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
                   help="'s' (default): time in seconds; 'orbit': time w_c t (A, B divided by "
                   "w_c; states and inputs stay SI)")
    p.set_defaults(func=_run_export)


def _run_export(args) -> int:
    from .analysis.linearize import linearize
    from .analysis.statespace import check_model_path, to_statespace
    from .model.io import load_system

    check_model_path(args.output)  # before the (slower) equilibrium solve
    lin = linearize(load_system(args.system))
    model = to_statespace(lin, time_unit=args.time_unit)
    path = model.save(args.output)
    unit = "s" if model.time_unit == "s" else "orbit (nu = w_c t)"
    print(f"wrote {path}: {model.nstates} states, {model.ninputs} inputs "
          f"({', '.join(model.input_names)}), {model.noutputs} outputs "
          f"({', '.join(model.output_names)}); time unit {unit}, w_c = {model.orbit_rate:.6g} "
          "rad/s")
    return 0


# -- floquet --------------------------------------------------------------------------------
def _add_floquet(sub) -> None:
    """Register ``gyricstab floquet SYSTEM.toml [--eccentricity E] [--json]``."""
    p = sub.add_parser(
        "floquet",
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
    p.add_argument("--json", action="store_true", help="print one JSON document instead")
    p.set_defaults(func=_run_floquet)


def _run_floquet(args) -> int:
    from .analysis.floquet import floquet
    from .core.eq54 import STATE_NAMES
    from .model.io import load_system

    system = load_system(args.system)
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
        print(json.dumps(doc, indent=2))
        return 0
    print(f"{motion}\n\n{report}")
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
    _add_export(sub)
    # The other subcommands (simulate, confirm, sweep, plot, bench) register here, one
    # function each, from the module that still holds their command-line glue.
    for register in _registrars():
        register(sub)
    return parser


def _registrars():
    import importlib

    found = []
    for entry in (
        _add_simulate_and_confirm,
        _add_floquet,
        ("gyricstab.analysis.sweep", "add_cli"),
        ("gyricstab.bench", "add_cli"),
    ):
        if callable(entry):  # registered here, in cli.py
            found.append(entry)
            continue
        module, name = entry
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
