"""The command line's options (issue 15): defaults in every --help, --json on every command
that prints a report, --quiet and a progress indicator on every long command."""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import ClassVar

import pytest

from gyricstab.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
SYSTEM = str(ROOT / "sweeps" / "systems" / "plate-120x80.toml")


def subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def help_of(sub: argparse.ArgumentParser, action) -> str:
    return " ".join(sub._get_formatter()._expand_help(action).split())


@pytest.mark.parametrize("command", sorted(subcommands()))
def test_every_help_states_every_default(command):
    """Each option that has a default says it in --help, and says the value it has (a
    hand-written "(default 200)" that went stale would fail here)."""
    sub = subcommands()[command]
    checked = 0
    for action in sub._actions:
        if (not action.option_strings or action.default in (None, False, argparse.SUPPRESS)
                or isinstance(action, argparse._HelpAction)):
            continue
        text = help_of(sub, action)
        found = re.search(r"default:? ([^\s),;]+)", text)
        assert found, f"{command} {action.option_strings[0]}: {text!r}"
        said = found.group(1)
        if isinstance(action.default, int | float):
            assert float(said) == float(action.default), (command, action.dest, said)
        else:
            assert said.strip("'") == str(action.default), (command, action.dest, said)
        checked += 1
    assert checked >= {"simulate": 4, "confirm": 5, "boundary": 2, "margins": 2}.get(command, 0)


def run_json(capsys, argv) -> tuple[int, dict, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, json.loads(out), err


def test_analyze_json(capsys):
    code, doc, err = run_json(capsys, ["analyze", SYSTEM, "--json"])
    assert code == 0 and err == ""
    assert doc["stability"]["verdict"] == "asymptotically_stable"
    assert len(doc["eigenvalues_rad_s"]) == 18


def test_export_json_lists_the_signals(capsys, tmp_path):
    from gyricstab.analysis.statespace import StateSpaceModel

    out = tmp_path / "m.npz"
    code, doc, err = run_json(capsys, ["export", SYSTEM, "-o", str(out), "--json"])
    assert code == 0 and err == ""
    assert doc["wrote"] == str(out) and doc["inputs"][:4] == ["tau1", "tau2", "tau3", "F1_x"]
    assert len(doc["states"]) == 18 and len(doc["outputs"]) == 9
    assert StateSpaceModel.load(out).output_names == tuple(doc["outputs"])


def test_simulate_json_is_the_summary(capsys, tmp_path):
    """The summary as JSON (nothing else on stdout: the CSV written is listed in it)."""
    csv = tmp_path / "sim.csv"
    code, doc, err = run_json(capsys, ["simulate", SYSTEM, "--orbits", "0.5", "--perturb",
                                       "theta1=1e-3", "-o", str(csv), "--json", "-q"])
    assert code == 0 and err == ""
    assert doc["success"] is True and doc["status"] == 0 and doc["orbits"] == 0.5
    import numpy as np
    import pandas as pd

    history = pd.read_csv(csv)
    for k in (1, 2, 3):                         # the peaks are those of the history
        peak = np.degrees(history[f"theta{k}"].abs().max())
        assert doc["peak_deg"][f"theta{k}"] == pytest.approx(peak, rel=1e-12)
    assert doc["peak_deg"]["theta1"] >= np.degrees(1e-3)     # it started there
    assert doc["min_tension_N"] == pytest.approx(
        history[[c for c in history if c.startswith("tension_")]].min().min(), rel=1e-12)
    assert doc["wrote"] == [str(csv)] and csv.exists()
    assert doc["samples"] == 101 and doc["slack_orbits"] == {}


def test_a_stopped_simulation_is_json_and_exit_2(capsys):
    code = main(["simulate", SYSTEM, "--orbits", "1", "--perturb", "theta2_dot=3", "--json",
                 "-q"])
    out, err = capsys.readouterr()
    doc = json.loads(out)
    assert code == 2 and doc["success"] is False and doc["status"] == 1
    assert err.count("\n") == 1 and "stopped: theta2 reached 89 deg" in err


def test_confirm_json_has_the_outcome(capsys):
    code, doc, err = run_json(capsys, ["confirm", SYSTEM, "--json", "-q"])
    assert err == ""
    assert doc["outcome"] == "confirmed" and doc["agree"] is True and code == 0
    assert [m["label"] for m in doc["modes"]] == ["yaw", "pitch", "roll"]
    assert doc["verdict"].startswith("CONFIRMED")


def test_margins_and_boundary_json(capsys):
    code, doc, err = run_json(capsys, ["margins", SYSTEM, "--path", "tethers.stiffness",
                                       "--json", "-q"])
    assert code == 0 and err == ""
    assert doc["verdict"] == "asymptotically_stable" and doc["margins"]
    code, doc, err = run_json(capsys, ["boundary", SYSTEM, "--path", "tethers.stiffness",
                                       "--bounds", "0.1", "10", "--relative", "--json", "-q"])
    assert code == 0 and err == ""
    assert doc["parameter"] == "tethers.stiffness" and doc["relative"] is True


@pytest.mark.slow
def test_floquet_json(capsys):
    code, doc, err = run_json(capsys, ["floquet", SYSTEM, "--eccentricity", "0.01", "--json",
                                       "-q"])
    assert code == 0 and err == ""
    assert doc["eccentricity"] == 0.01 and len(doc["multipliers"]) == 18


class FakeBar:
    """Stands in for tqdm: records that a bar was made (and whether enabled)."""

    made: ClassVar[list] = []

    def __init__(self, *args, **kwargs):
        self.kwargs, self.n, self.total = kwargs, 0, kwargs.get("total")
        self.disable = kwargs.get("disable", False)
        FakeBar.made.append(self)

    def update(self, n=1):
        self.n += n

    def refresh(self):
        pass

    def set_postfix_str(self, *args, **kwargs):
        pass

    def close(self):
        pass


@pytest.fixture
def terminal(monkeypatch, capsys):
    """tqdm is FakeBar; ``terminal.on()`` makes the (captured) stderr a terminal."""
    import tqdm
    import tqdm.auto

    monkeypatch.setattr(tqdm, "tqdm", FakeBar)
    monkeypatch.setattr(tqdm.auto, "tqdm", FakeBar)
    monkeypatch.delenv("CI", raising=False)
    FakeBar.made = []
    # stderr is only the capturing one inside the test: patched there
    FakeBar.on = staticmethod(lambda: monkeypatch.setattr(sys.stderr, "isatty", lambda: True))
    return FakeBar


def write_spec(tmp_path) -> Path:
    spec = tmp_path / "s.toml"
    spec.write_text(f'name = "s"\nsystem = "{SYSTEM}"\nmode = "grid"\n\n[[axes]]\n'
                    'path = "orbit.rate"\nvalues = [0.5, 1.0, 2.0]\n\n[output]\n'
                    'csv = "s.csv"\n')
    return spec


LONG = {
    "confirm": lambda tmp: ["confirm", SYSTEM, "--orbits", "1"],  # too short: exit 3
    "simulate": lambda tmp: ["simulate", SYSTEM, "--orbits", "0.2", "--samples", "20"],
    "margins": lambda tmp: ["margins", SYSTEM, "--path", "tethers.stiffness"],
    "boundary": lambda tmp: ["boundary", SYSTEM, "--path", "tethers.stiffness", "--bounds",
                             "0.5", "2", "--relative", "--samples", "3"],
    "sweep": lambda tmp: ["sweep", str(write_spec(tmp))],
}


@pytest.mark.parametrize("command", sorted(LONG))
def test_a_long_command_shows_progress_on_a_terminal_unless_quiet(command, terminal,
                                                                  capsys, tmp_path):
    """On a terminal a progress indicator is made on stderr (shown after 2 s); with -q none
    is, and nothing at all reaches stderr."""
    terminal.on()
    argv = LONG[command](tmp_path)
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == (3 if command == "confirm" else 0), err
    shown = [b for b in terminal.made if not b.disable]
    assert shown and all(b.kwargs.get("file") is sys.stderr for b in shown), command
    terminal.made = []
    assert main([*argv, "-q"]) == code
    out, err = capsys.readouterr()
    assert [b for b in terminal.made if not b.disable] == [] and err == ""
    # the report is still printed on stdout (sweep --quiet drops its summary too, by design)
    assert out if command != "sweep" else (out == "" and (tmp_path / "s.csv").exists())


def test_floquet_has_quiet_and_the_indicator(terminal, capsys, monkeypatch):
    """(floquet reports no progress of its own: an elapsed-time indicator; the solve is
    replaced here by a stand-in, the options are what is tested)."""
    import gyricstab.analysis.floquet as fl

    def fake(system, eccentricity=None):
        raise fl.ParameterError("eccentricity", eccentricity, "(stand-in)")

    monkeypatch.setattr(fl, "floquet", fake)
    terminal.on()
    assert main(["floquet", SYSTEM, "--eccentricity", "0.5"]) == 2
    assert [b.kwargs["desc"] for b in terminal.made] == ["floquet"]
    terminal.made = []
    assert main(["floquet", SYSTEM, "--eccentricity", "0.5", "-q"]) == 2
    assert terminal.made == []
    capsys.readouterr()


def test_the_presets_command_warns_nothing(tmp_path):
    """`python -m gyricstab.presets DIR` printed a RuntimeWarning about sys.modules (the
    module was imported by the package before it ran as __main__)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    run = subprocess.run([sys.executable, "-W", "error", "-m", "gyricstab.presets",
                          str(tmp_path)], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=120)
    assert run.returncode == 0 and run.stderr == ""
    written = sorted(p.name for p in tmp_path.glob("*.toml"))
    assert "reference-antenna.toml" in written and len(written) == len(run.stdout.split())


@pytest.mark.parametrize("value", ["-1e-4", "-2.5E+3", "-.5", "-3"])
def test_a_negative_number_in_any_notation_is_a_value_not_an_option(value, capsys):
    """argparse before Python 3.13 took "-1e-4" for an unknown option ("expected one
    argument"); the value now reaches the check that names the field."""
    assert main(["confirm", SYSTEM, "--amplitude", value, "-q"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"amplitude = {float(value):g}" in err
    assert "expected a positive number" in err


def test_an_option_after_an_option_is_still_a_missing_value(capsys):
    with pytest.raises(SystemExit) as stop:  # argparse's usage error, as before
        main(["confirm", SYSTEM, "--amplitude", "-q"])
    assert stop.value.code == 2
    assert "argument --amplitude: expected one argument" in capsys.readouterr().err
