"""Hostile and careless system files, from the command line (issue 14, "Bad system files").

Each case of the issue is run through ``gyricstab analyze``: the promise is one line on stderr
naming the field (or the file), exit status 2, no traceback and no warning line. Every case
runs in-process through :func:`gyricstab.cli.main` (with every warning an error, so that a
numpy RuntimeWarning fails the test); a sample also runs as a real ``python -m gyricstab``
subprocess, where a traceback or a warning would reach the terminal.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import gyricstab as gs
from gyricstab.cli import main
from gyricstab.model.io import system_to_dict
from gyricstab.model.presets import plate_antenna, preset_parameters
from gyricstab.model.toml import dumps_toml

ROOT = Path(__file__).resolve().parents[1]


def system_text(**changes) -> str:
    """The TOML of the 120 m x 80 m plate, with changes: {"body.mass": "1000"} or, for a
    tether, {"tethers[0].attach": "300"}."""
    d = system_to_dict(plate_antenna(length=120.0, width=80.0, name="plate"))
    for path, value in changes.items():
        *keys, last = re.findall(r"[^.\[\]]+", path)
        node = d
        for k in keys:
            node = node[int(k)] if k.isdigit() else node[k]
        node[last] = value
    return dumps_toml(d)


def run_inprocess(capsys, path) -> tuple[int, str]:
    """``gyricstab analyze path`` in this process; every warning is an error here."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code = main(["analyze", str(path)])
    return code, capsys.readouterr().err


def run_subprocess(path, timeout: float = 60.0) -> tuple[int, str]:
    r = subprocess.run([sys.executable, "-m", "gyricstab", "analyze", str(path)],
                       capture_output=True, text=True, timeout=timeout,
                       env={**os.environ, "PYTHONWARNINGS": "default"})
    return r.returncode, r.stderr


def assert_one_line_exit_2(code: int, err: str, words: str) -> None:
    assert code == 2, err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert err.startswith("gyricstab analyze: error: "), err
    assert "Traceback" not in err and "Warning" not in err, err
    assert re.search(words, err), (words, err)


# (file content, what the one line must say); bytes are written as they are
CASES = {
    # wrong types were accepted (exit 0) or iterated as a vector
    "rate-true": (system_text(**{"orbit.rate": True}),
                  r"orbit\.rate = True: expected a positive number \[rad/s\], not a boolean"),
    "mass-string": (system_text(**{"body.mass": "1000"}),
                    r"body\.mass = '1000': expected a positive number \[kg\], not a string"),
    "length-string": (system_text(**{"tethers[0].length": "300"}),
                      r"tethers\[0\]\.length = '300': expected .*not a string"),
    "damping-true": (system_text(**{"tethers[2].damping": True}),
                     r"tethers\[2\]\.damping = True: expected .*not a boolean"),
    "attach-string": (system_text(**{"tethers[0].attach": "300"}),
                      r"tethers\[0\]\.attach = '300': expected a list of 3 numbers \[m\], "
                      r"not a string"),
    # internal errors (exit 1) before
    "tether-name-int": (system_text(**{"tethers[0].name": 5}),
                        r"tethers\[0\]\.name = 5: expected a string, not a number"),
    "not-utf8": (b'name = "x"\n\xff\xfe\x00[orbit]\n', r"not valid TOML: not UTF-8 text"),
    "binary": (bytes(range(256)) * 4, r"not valid TOML"),
    "deep": ("x = " + "[" * 100_000 + "]" * 100_000 + "\n", r"nested too deeply"),
    # 1e308-class values: numpy RuntimeWarnings, then exit 1, before
    "length-1e308": (system_text(**{"tethers[0].length": 1e308}),
                     r"tethers\[0\]\.length = 1e\+308: expected a positive number \[m\] of "
                     r"magnitude at most 1e\+30"),
    "rate-1e308": (system_text(**{"orbit.rate": 1e308}), r"orbit\.rate = 1e\+308"),
    "inertia-1e308": (system_text(**{"body.inertia": [1e308, 1e308, 1e308]}),
                      r"body\.inertia\[0\] = 1e\+308"),
    "position-1e308": (system_text(**{"masses.P1.position": [0, 0, 1e308]}),
                       r"masses\.P1\.position\[2\] = 1e\+308"),
    "attach-1e308": (system_text(**{"tethers[1].attach": [1e308, 0, 0]}),
                     r"tethers\[1\]\.attach\[0\] = 1e\+308"),
    "stiffness-1e308": (system_text(**{"tethers[3].stiffness": 1e308}),
                        r"tethers\[3\]\.stiffness = 1e\+308"),
    "damping-1e308": (system_text(**{"tethers[3].damping": 1e308}),
                      r"tethers\[3\]\.damping = 1e\+308"),
    "huge-integer": (system_text(**{"body.mass": 10**400}), r"body\.mass = 1000000.*characters"),
    "preset-mass-tether": ('[preset]\nfamily = "plate_antenna"\nmass_tether = "x"\n',
                           r"preset\.mass_tether = 'x': expected a table"),
}
SAMPLE = ["rate-true", "attach-string", "tether-name-int", "length-1e308", "not-utf8",
          "preset-mass-tether"]


def _write(tmp_path, name, content) -> Path:
    path = tmp_path / f"{name}.toml"
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    return path


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_system_file_is_one_line_exit_2(tmp_path, capsys, name):
    content, words = CASES[name]
    code, err = run_inprocess(capsys, _write(tmp_path, name, content))
    assert_one_line_exit_2(code, err, words)


@pytest.mark.parametrize("name", SAMPLE)
def test_bad_system_file_from_a_real_command_line(tmp_path, name):
    content, words = CASES[name]
    assert_one_line_exit_2(*run_subprocess(_write(tmp_path, name, content)), words)


# every preset parameter, given a value of the wrong type in a [preset] file
WRONG = {"length": '"100"', "width": "true", "mass": "[1000.0]", "end_mass": '"200"',
         "tether_length": '[300.0, "x"]', "stand_off": "true", "stiffness": '"2e4"',
         "EA": "false", "damping": '"200"', "attach_fraction": "[1.0]", "aspect_ratio": '"2"',
         "mass_tether": '"x"', "rate": "true", "altitude": '"500e3"', "mu": "[1.0]",
         "name": "5", "pitch_ratio": '"0.2"'}


def test_every_preset_parameter_of_the_wrong_type_is_exit_2(tmp_path, capsys):
    """A preset field of the wrong type (mass_tether = "x") was an internal error."""
    assert set(WRONG) == set(preset_parameters())
    for key, value in WRONG.items():
        path = tmp_path / f"{key}.toml"
        if key == "name":
            path.write_text(f'name = {value}\n[preset]\nfamily = "plate_antenna"\n')
        else:
            path.write_text(f'[preset]\nfamily = "plate_antenna"\n{key} = {value}\n')
        code, err = run_inprocess(capsys, path)
        assert_one_line_exit_2(code, err, rf"(preset\.)?{key}(\[\d\])? = ")


def test_special_files_are_refused_not_read(tmp_path, capsys):
    """A named pipe hung for ever, /dev/zero was read without limit; a symlink loop and an
    over-long name were internal errors."""
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    assert_one_line_exit_2(*run_subprocess(fifo, timeout=30), r"not a regular file \(a named p")
    code, err = run_inprocess(capsys, "/dev/zero")
    assert_one_line_exit_2(code, err, r"/dev/zero: not a regular file \(a character device\)")
    loop = tmp_path / "loop.toml"
    loop.symlink_to(loop)
    code, err = run_inprocess(capsys, loop)
    assert_one_line_exit_2(code, err, r"loop\.toml: cannot open: Too many levels of symbolic")
    code, err = run_inprocess(capsys, tmp_path / ("x" * 300 + ".toml"))
    assert_one_line_exit_2(code, err, r"cannot open: File name too long")
    code, err = run_inprocess(capsys, tmp_path)
    assert_one_line_exit_2(code, err, r"is a directory, expected a TOML file")


def test_a_file_name_with_a_newline_stays_one_line(tmp_path, capsys):
    """Messages that name the file show a name with control characters as a repr."""
    path = tmp_path / "two\nlines\x1b[2J.toml"
    path.write_bytes(b"\xff")
    code, err = run_inprocess(capsys, path)
    assert_one_line_exit_2(code, err, r"two\\nlines\\x1b\[2J\.toml': not valid TOML")
    code, err = run_inprocess(capsys, tmp_path / "absent\n.toml")
    assert_one_line_exit_2(code, err, r"absent\\n\.toml': no such file")


def test_the_shipped_systems_still_analyze(capsys):
    for path in sorted((ROOT / "sweeps" / "systems").glob("*.toml")):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert main(["analyze", str(path)]) == 0, path
    capsys.readouterr()


def test_a_diverging_equilibrium_is_one_line_exit_2(tmp_path, capsys):
    """The equilibrium Newton iteration diverged to overflow on this in-range system
    (RuntimeWarnings, then exit 1): the diverging iterate leaves the solve, and the answer
    is the physics, tethers too soft to hold the end masses."""
    path = tmp_path / "diverging.toml"
    path.write_text('[preset]\nfamily = "plate_antenna"\nmass = 1.681825615195344e-25\n'
                    "end_mass = [20200304.535257615, 14024910.979946451]\n"
                    "stiffness = 1.0441716047497557e-06\nrate = 16708.639037859677\n")
    code, err = run_inprocess(capsys, path)
    assert_one_line_exit_2(code, err, "would be slack at equilibrium")


@pytest.mark.parametrize("call, field", [
    (lambda s: gs.assess(s), "model"),
    (lambda s: gs.to_control(s), "lin"),
    (lambda s: gs.to_statespace(s), "lin"),
    (lambda s: gs.assess("K"), "model"),
    (lambda s: gs.equilibrium(None), "system"),
    (lambda s: gs.linearize(s.orbit), "system"),
    (lambda s: gs.simulate(None, orbits=1.0), "system"),
    (lambda s: gs.confirm(None), "system"),
])
def test_a_wrong_object_is_a_clear_error_naming_what_to_call(call, field):
    """A TetheredSystem where a linear model is expected (or None, or an Orbit where a system
    is) is a ParameterError naming the argument and saying what to pass, not an
    AttributeError from deep inside."""
    s = gs.plate_antenna()
    with pytest.raises(gs.errors.ParameterError) as err:
        call(s)
    assert err.value.field == field
    assert "gs.linearize" in str(err.value) or "TetheredSystem" in str(err.value)
