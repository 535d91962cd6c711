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
from .errors import GyricstabError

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
    # Further subcommands register here, one function each (export, simulate, confirm, sweep,
    # plot, bench), in the module that owns the feature's command-line glue.
    for register in _registrars():
        register(sub)
    return parser


def _registrars():
    import importlib

    found = []
    for module, name in (
        ("gyricstab.analysis.statespace", "add_cli"),
        ("gyricstab.analysis.simulate", "add_cli"),
        ("gyricstab.analysis.sweep", "add_cli"),
        ("gyricstab.bench", "add_cli"),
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
