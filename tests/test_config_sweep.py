"""Sweep specification files."""

from __future__ import annotations

import copy
import dataclasses
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gyricstab.errors import ConfigError, ParameterError
from gyricstab.model import presets
from gyricstab.model.presets import plate_antenna
from gyricstab.model.spec import Axis, axis_from_dict, check_outputs, load_sweep

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", ["rate-stiffness", "aspect-tether", "endmass-attach",
                                  "damping-loci", "leo-altitude"])
def test_shipped_specs_load(name):
    spec = load_sweep(ROOT / "sweeps" / f"{name}.toml")
    assert spec.name == name
    assert spec.output["csv"].name == f"{name}.csv"
    assert all(len(a) > 1 for a in spec.axes)


def test_axis_forms(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('mode = "zip"\n[preset]\nlength = 120.0\n'
                 '[[axes]]\npath = "preset.aspect_ratio"\nlinspace = [0.5, 2.0, 4]\n'
                 '[[axes]]\npath = "tethers.stiffness"\nlogspace = [1e3, 1e6, 4]\nscale = true\n')
    spec = load_sweep(p)
    assert spec.mode == "zip" and spec.system == {"family": "plate_antenna", "length": 120.0}
    assert spec.axes[0].values == (0.5, 1.0, 1.5, 2.0)
    assert np.allclose(spec.axes[1].values, [1e3, 1e4, 1e5, 1e6])
    assert spec.axes[1].log and spec.axes[1].scale and spec.axes[1].column.startswith("scale:")


@pytest.mark.parametrize("text, err, needle", [
    ('[preset]\n[[axes]]\npath = "orbit.rate"\n', ConfigError, "exactly one of 'values'"),
    ('[preset]\nlenght = 1.0\n[[axes]]\npath = "orbit.rate"\nvalues=[1.0]\n', ConfigError,
     "unknown key 'lenght'"),
    ('[preset]\n[[axes]]\npath = "orbit.rate"\nlogspace = [0.0, 1.0, 3]\n', ParameterError,
     "logspace"),
    ('[preset]\nmode = "cross"\n[[axes]]\npath = "orbit.rate"\nvalues=[1.0]\n', ConfigError,
     "unknown key 'mode'"),
    ('mode = "cross"\n[preset]\n[[axes]]\npath = "orbit.rate"\nvalues=[1.0]\n', ConfigError,
     "mode = 'cross'"),
    ('[[axes]]\npath = "orbit.rate"\nvalues=[1.0]\n', ConfigError, "exactly one of 'system'"),
])
def test_bad_specs(tmp_path, text, err, needle):
    p = tmp_path / "s.toml"
    p.write_text(text)
    with pytest.raises(err, match=needle):
        load_sweep(p)


def test_axis_is_frozen_and_compares_by_value():
    a = Axis("orbit.rate", [1, 2.5], log=1)
    assert a.values == (1.0, 2.5) and a.log is True and a.scale is False
    assert a == Axis("orbit.rate", np.array([1.0, 2.5]), log=True)
    assert hash(a) == hash(("orbit.rate", (1.0, 2.5), False, True))
    assert a != Axis("orbit.rate", [1.0, 2.5]) and len({a, Axis("orbit.rate", (1, 2.5), False,
                                                              True)}) == 1
    assert pickle.loads(pickle.dumps(a)) == a
    assert repr(a) == "Axis('orbit.rate', [1.0, 2.5], scale=False, log=True)"  # resume keys
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.values = (3.0,)
    with pytest.raises(ParameterError, match=r"^axes\[orbit\.rate\]\.values = nan: expected fin"):
        Axis("orbit.rate", [1.0, float("nan")])
    with pytest.raises(ParameterError, match=r"^axes\.path = 3: expected a parameter path"):
        Axis(3, [1.0])


def test_sweep_spec_is_frozen(tmp_path):
    spec = load_sweep(ROOT / "sweeps" / "aspect-tether.toml")
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.mode = "zip"
    with pytest.raises(TypeError):
        spec.output["csv"] = tmp_path / "elsewhere.csv"
    with pytest.raises(TypeError):
        spec.system["length"] = 1.0  # preset parameters: read-only too
    again = load_sweep(ROOT / "sweeps" / "aspect-tether.toml")
    assert spec == again and hash(spec) == hash(again)
    assert pickle.loads(pickle.dumps(spec)) == spec == copy.deepcopy(spec)
    assert isinstance(spec.axes, tuple) and isinstance(spec.output["more_charts"], tuple)


def test_spec_system_file_and_preset_forms(tmp_path):
    plate_antenna(name="").to_toml(tmp_path / "sys.toml")
    (tmp_path / "p.toml").write_text('name = "pp"\n[preset]\nfamily = "plate_antenna"\n'
                                     'length = 90.0\n')
    axis = '[[axes]]\npath = "orbit.rate"\nvalues = [1.0]\n'
    (tmp_path / "a.toml").write_text('system = "sys.toml"\n' + axis)
    (tmp_path / "b.toml").write_text('system = "p.toml"\n' + axis)
    a, b = load_sweep(tmp_path / "a.toml"), load_sweep(tmp_path / "b.toml")
    assert a.system == plate_antenna(name="sys")  # named after its file
    assert b.system == {"family": "plate_antenna", "length": 90.0, "name": "pp"}


def test_spec_preset_family_is_the_one_check(tmp_path, monkeypatch):
    p = tmp_path / "s.toml"
    p.write_text('[preset]\nfamily = "dumbbell"\n[[axes]]\npath = "orbit.rate"\nvalues=[1.0]\n')
    with pytest.raises(ConfigError, match=r"\[preset\]: unknown family 'dumbbell'; expected 'pl"):
        load_sweep(p)
    monkeypatch.setattr(presets, "PRESET_FAMILIES",
                        {**presets.PRESET_FAMILIES, "dumbbell": lambda name="": None})
    assert load_sweep(p).system == {"family": "dumbbell"}


# -- issue 14: a spec's outputs, its values, what it says before any work ------------------
AXIS = '[[axes]]\npath = "orbit.rate"\nvalues = [0.5, 1.0]\n'


@pytest.fixture
def folder(tmp_path):
    """A spec folder with a system file: tmp/sweeps/{systems/sys.toml}, and tmp/elsewhere/."""
    sweeps = tmp_path / "sweeps"
    (sweeps / "systems").mkdir(parents=True)
    (tmp_path / "elsewhere").mkdir()
    plate_antenna().to_toml(sweeps / "systems" / "sys.toml")
    return sweeps


def write_spec(folder, output="", head='system = "systems/sys.toml"\n', axes=AXIS, name="s"):
    path = folder / f"{name}.toml"
    path.write_text(head + axes + ("[output]\n" + output if output else ""))
    return path


@pytest.mark.parametrize("output", [
    'csv = "../out.csv"',
    'csv = "results/../../out.csv"',
    'modes = "/tmp/modes.csv"',
    'chart = "../elsewhere/chart.png"',
    'chart = "~/chart.png"',
    'chart = "C:\\\\charts\\\\x.png"',
    'more_charts = [{ kind = "k1k3", path = "../../k1k3.png" }]',
])
def test_spec_outputs_stay_inside_the_spec_folder(folder, output):
    """A spec wrote anywhere: ../ and absolute paths, creating folders on the way."""
    spec = write_spec(folder, output + "\n")
    key = output.split(" ", 1)[0]
    with pytest.raises(ConfigError, match=rf"\[output\]\.{key}.* = .*: expected a (path ins|"
                                          r"path relative)"):
        load_sweep(spec)
    assert sorted(p.name for p in folder.parent.iterdir()) == ["elsewhere", "sweeps"]


def test_spec_outputs_inside_its_folder_are_fine_and_nothing_is_created(folder):
    spec = load_sweep(write_spec(folder, 'csv = "results/deep/s.csv"\nchart = "s.svg"\n'
                                         'modes = "./results/s-modes.csv"\n'))
    assert spec.output["csv"] == folder / "results" / "deep" / "s.csv"
    assert spec.output["modes"] == folder / "results" / "s-modes.csv"
    assert not (folder / "results").exists()  # folders are the sweep's to create, at work
    assert spec.folder == folder and spec.inputs == (folder / "s.toml",
                                                     folder / "systems" / "sys.toml")
    assert spec.charts == (("loci", folder / "s.svg"),)


def test_a_symlink_does_not_lead_an_output_out_of_the_folder(folder):
    (folder / "results").symlink_to(folder.parent / "elsewhere")
    with pytest.raises(ConfigError, match=r"\[output\]\.csv = 'results/s\.csv': expected a "
                                          r"path inside the spec's folder .*elsewhere/s\.csv"):
        load_sweep(write_spec(folder, 'csv = "results/s.csv"\n'))
    (folder / "out.csv").symlink_to(folder.parent / "elsewhere" / "victim.csv")
    with pytest.raises(ConfigError, match="inside the spec's folder"):
        load_sweep(write_spec(folder, 'csv = "out.csv"\n'))


@pytest.mark.parametrize(("output", "words"), [
    ('csv = "s.toml"', r"\[output\]\.csv = .*s\.toml: expected a file that is not an input "
                       r"\(it is .*s\.toml, which the command reads\)"),
    ('modes = "systems/sys.toml"', r"\.modes = .*sys\.toml: expected a file that is not an in"),
    ('csv = "./systems/../s.toml"', "not an input"),
    ('csv = "hard-link.csv"', r"not an input \(it is .*sys\.toml"),
])
def test_outputs_are_never_inputs(folder, output, words):
    """Outputs overwrote without warning, the spec itself and its system file included."""
    os.link(folder / "systems" / "sys.toml", folder / "hard-link.csv")
    before = (folder / "systems" / "sys.toml").read_bytes()
    with pytest.raises(ConfigError, match=words):
        load_sweep(write_spec(folder, output + "\n"))
    assert (folder / "systems" / "sys.toml").read_bytes() == before


@pytest.mark.parametrize(("output", "words"), [
    ('csv = "systems"', r"\.csv = .*systems: expected a file, not an existing directory"),
    ('csv = "systems/sys.toml/x.csv"', r"expected a path whose folders are folders"),
    ('csv = "a.csv"\nmodes = "a.csv"', r"\.modes = .*a\.csv: expected another file than .*"
                                       r"\.csv \(two outputs in one file\)"),
    ('csv = "a.csv"\nchart = "a.png"\nmore_charts = [{ kind = "k1k3", path = "a.png" }]',
     r"more_charts\[0\]\.path = .*a\.png: expected another file than .*\.chart"),
    ('chart = "a.csv"', r"\.chart = .*a\.csv: expected a chart file ending in one of \.png"),
    ('chrat = "a.png"', r"unknown key 'chrat' \(did you mean 'chart'\?\)"),
    ('csv = 3', r"\.csv = 3: expected a file path \(a string\), not a number"),
    ('more_charts = [{ kind = "k1k3", path = 3 }]', r"path = 3: expected a file path"),
    ('x = "orbit.rat"', r"\.x = 'orbit\.rat': expected an axis column, one of \['orbit\.rate'"),
    (f'csv = "{"a" * 300}.csv"', r"\.csv = .*expected a path the system can use \(File name t"),
    (f'csv = "{"a/" * 3000}x.csv"', r"characters\): expected a path the system can use"),
    ('chart = "a.png"\nchart_kind = "map"', r"chart_kind = 'map': a stability map needs two"),
])
def test_bad_outputs_are_refused_at_load_before_any_work(folder, output, words):
    with pytest.raises(ConfigError, match=words):
        load_sweep(write_spec(folder, output + "\n"))


def test_check_outputs_for_paths_typed_on_the_command_line(folder):
    """The command line's paths may go anywhere (no folder), the other rules hold."""
    spec = load_sweep(write_spec(folder))
    far = folder.parent / "elsewhere"
    check_outputs({"-o": far / "x.csv", "--chart": far / "x.png"}, spec.inputs)
    with pytest.raises(ConfigError, match=r"^--modes = .*x\.csv: expected another file than -o"):
        check_outputs({"-o": far / "x.csv", "--modes": far / "x.csv"}, spec.inputs)
    with pytest.raises(ConfigError, match=r"^-o = .*sys\.toml: expected a file that is not an"):
        check_outputs({"-o": folder / "systems" / "sys.toml"}, spec.inputs)
    with pytest.raises(ConfigError, match=r"^-o = .*elsewhere: expected a file, not an exist"):
        check_outputs({"-o": far}, spec.inputs)


@pytest.mark.parametrize(("axes", "err", "words"), [
    ('[[axes]]\npath = "orbit.rate"\nvalues = [true, 1.0]\n', ParameterError,
     r"axes\[orbit\.rate\]\.values = True: expected numbers, not a boolean"),
    ('[[axes]]\npath = "orbit.rate"\nvalues = ["1.0"]\n', ParameterError,
     r"axes\[orbit\.rate\]\.values = '1\.0': expected numbers, not a string"),
    ('[[axes]]\npath = "orbit.rate"\nvalues = [[1.0]]\n', ParameterError, "not a list"),
    ('[[axes]]\npath = "orbit.rate"\nvalues = "1.0"\n', ConfigError, "expected a list of num"),
    ('[[axes]]\npath = 3\nvalues = [1.0]\n', ConfigError, r"path = 3: expected a parameter"),
    ('[[axes]]\npath = "orbit.rate"\nlinspace = [0.1, 1.0, 1000000000000]\n', ParameterError,
     r"linspace\[2\] = 1000000000000: expected a count of at most 1000000 values"),
    ('[[axes]]\npath = "orbit.rate"\nvalues = [0.5]\n[[axes]]\npath = "tethers.length"\n'
     'values = [1.0, 2.0]\n', ConfigError, r"mode = 'zip': the axes must have equal lengths"),
])
def test_axis_values_are_numbers(folder, axes, err, words):
    head = 'system = "systems/sys.toml"\n' + ('mode = "zip"\n' if "zip" in words else "")
    with pytest.raises(err, match=words):
        load_sweep(write_spec(folder, head=head, axes=axes))


def test_axis_refuses_strings_and_booleans_in_python():
    with pytest.raises(ParameterError, match=r"^axes\[orbit\.rate\]\.values = '123': expected a"
                                             r" list of numbers, not a string"):
        Axis("orbit.rate", "123")  # was (1.0, 2.0, 3.0)
    with pytest.raises(ParameterError, match=r"values = True: expected numbers, not a boolean"):
        Axis("orbit.rate", [True])
    with pytest.raises(ParameterError, match=r"values = np\.True_|values = True"):
        Axis("orbit.rate", np.array([True, False]))
    with pytest.raises(ParameterError, match=r"^axes\[orbit\.rate\]\.scale = 'yes': expected tr"):
        Axis("orbit.rate", [1.0], scale="yes")  # was bool('yes')
    assert Axis("orbit.rate", np.array([1, 2])).values == (1.0, 2.0)


def test_spec_says_its_size_before_any_work(folder):
    """A 10^12-point grid: the point count (exact, a Python int) is on the spec, so that the
    sweep can refuse before any work what would not fit in memory."""
    axes = "".join(f'[[axes]]\npath = "{p}"\nlinspace = [1.0, 2.0, 1000]\n'
                   for p in ("orbit.rate", "tethers.length", "tethers.damping", "body.mass"))
    spec = load_sweep(write_spec(folder, axes=axes))
    assert spec.shape == (1000,) * 4 and spec.size == 10**12 and isinstance(spec.size, int)
    zipped = load_sweep(write_spec(folder, head='system = "systems/sys.toml"\nmode = "zip"\n',
                                   axes=axes))
    assert zipped.shape == (1000,) and zipped.size == 1000


@pytest.mark.parametrize(("head", "err", "words"), [
    ('[preset]\nmass_tether = "x"\n', ParameterError,
     r"s\.toml \[preset\]: preset\.mass_tether = 'x': expected a table"),
    ('[preset]\nlength = true\n', ParameterError, r"preset\.length = True: .*not a boolean"),
    ('[preset]\nstiffness = 1e4\nEA = 1e5\n', ConfigError,
     r"give one of 'stiffness' and 'EA', not both"),
    ('[preset]\ntether_length = 300.0\nstand_off = 290.0\n', ConfigError, "tether_length"),
    ('name = 5\n[preset]\n', ParameterError, r"s\.toml: name = 5: expected a string"),
    ('description = ["x"]\n[preset]\n', ParameterError, r"description = \['x'\]: expected a s"),
    ('description = "two\\nlines"\n[preset]\n', ParameterError, "one line of at most"),
    ('chunk_size = 1000000000000\n[preset]\n', ParameterError, r"chunk_size = 1000000000000"),
])
def test_spec_values_are_checked_at_load(folder, head, err, words):
    with pytest.raises(err, match=words):
        load_sweep(write_spec(folder, head=head))


def test_an_axis_that_another_parameter_would_override_is_refused(folder):
    """[preset] EA with a preset.stiffness axis: EA wins, the axis would do nothing."""
    axes = '[[axes]]\npath = "preset.stiffness"\nvalues = [1e4, 2e4]\n'
    with pytest.raises(ConfigError, match=r"\[preset\] and the axes: give one of 'stiffness'"):
        load_sweep(write_spec(folder, head="[preset]\nEA = 1e5\n", axes=axes))
    assert load_sweep(write_spec(folder, head="[preset]\n", axes=axes)).size == 2


def test_sweep_cli_refuses_a_bad_output_before_any_work(folder):
    spec = write_spec(folder, 'csv = "../../escaped.csv"\n')
    r = subprocess.run([sys.executable, "-m", "gyricstab", "sweep", str(spec)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "[output].csv = '../../escaped.csv': expected a path inside" in r.stderr
    assert "Traceback" not in r.stderr
    assert sorted(p.name for p in folder.iterdir()) == ["s.toml", "systems"]


def test_shipped_specs_write_inside_their_folder():
    """The shipped specs wrote their charts to ../docs/img; now under sweeps/results/ (the
    documentation's charts need a command-line destination: see docs/reliability.md)."""
    for path in sorted((ROOT / "sweeps").glob("*.toml")):
        spec = load_sweep(path)
        for target in [spec.output["csv"], *(p for _, p in spec.charts)]:
            assert target.parent == ROOT / "sweeps" / "results", (path.name, target)


def test_axis_bounds_beyond_floats_are_errors_not_overflows():
    """Found by the fuzz tests: a 400-digit integer bound raised OverflowError, a 2**64 one
    TypeError, and a linspace whose step overflows gave numpy RuntimeWarnings."""
    with pytest.raises(ParameterError, match=r"logspace = \[1000.*characters\): expected fin"):
        axis_from_dict({"path": "orbit.rate", "logspace": [10**400, 10.0, 3]}, "[[axes]] #0")
    with np.errstate(all="raise"), pytest.raises(ParameterError, match="finite numbers"):
        axis_from_dict({"path": "orbit.rate", "linspace": [-1.7e308, 1.7e308, 5]}, "a")
    # an integer beyond int64 (but within floats) was an object array: TypeError in log10
    assert axis_from_dict({"path": "orbit.rate", "logspace": [2**64, 1.0, 3]}, "a").values[0] \
        == float(2**64)


@pytest.mark.parametrize("flags", [["-o", "s.toml"], ["-o", "out.csv", "--modes", "out.csv"],
                                   ["-o", "systems"], ["--charts", "systems/sys.toml"]],
                         ids=["the-spec", "modes-is-csv", "a-directory", "charts-a-file"])
def test_sweep_command_line_outputs_are_checked_too(folder, capsys, monkeypatch, flags):
    """A path typed on the command line may go anywhere, but not over an input, into a
    directory, or into the file of another output (before: -o s.toml overwrote the spec and
    exited 0; --modes equal to -o, like -o <a directory>, was an internal error, exit 1, after
    the work)."""
    from gyricstab.cli import main

    spec = write_spec(folder)
    inputs = {p: p.read_bytes() for p in (spec, folder / "systems" / "sys.toml")}
    monkeypatch.chdir(folder)
    code = main(["sweep", "s.toml", "--quiet", "--workers", "1", *flags])
    err = capsys.readouterr().err
    assert {p: p.read_bytes() for p in inputs} == inputs
    assert code == 2 and err.count("\n") == 1, err


@pytest.mark.parametrize("axes, words", [
    ({"tethers.stiffness": [1e4, 2e4], "tethers.EA": [1e6]},
     "tethers.stiffness and tethers.EA both set the stiffness (k = EA / l)"),
    ({"tethers.k": [1e4], "tethers.stiffness": [2e4]}, "tethers.k and tethers.stiffness"),
    ({"tethers.length": [300.0], "tethers[0].length": [310.0]},
     "tethers.length and tethers[0].length both set the length"),
    ({"orbit.rate": [1.0], "orbit.altitude": [5e5]}, "orbit.rate and orbit.altitude"),
])
def test_two_axes_that_set_one_quantity_are_refused(axes, words):
    """The later axis would override the earlier, whose column would label rows it did not
    make (the stiffness column of a stiffness x EA grid was ignored: its rows identical)."""
    from gyricstab.analysis.sweep import sweep_plan

    with pytest.raises(ConfigError, match=words.replace("(", r"\(").replace(")", r"\)")
                       .replace("[", r"\[").replace("]", r"\]")):
        sweep_plan(plate_antenna(), axes)


def test_axes_on_different_quantities_or_tethers_are_fine():
    from gyricstab.analysis.sweep import sweep_plan

    assert sweep_plan(plate_antenna(), {"tethers.length": [300.0, 310.0],
                                        "tethers.stiffness": [1e4]}).n_points == 2
    assert sweep_plan(plate_antenna(), {"tethers[body-P1#0].stiffness": [1e4],
                                        "tethers[body-P2#0].EA": [1e6, 2e6]}).n_points == 2


@pytest.mark.parametrize("kwargs, words", [
    ({"stiffness": 5e4, "EA": 1e5}, "EA = 100000.0: expected no EA when stiffness = 50000.0"),
    ({"tether_length": 50.0, "stand_off": 290.0},
     "stand_off = 290.0: expected no stand_off when tether_length is given"),
    ({"mu": 1.0}, "mu = 1.0: expected no mu without an altitude"),
    ({"attach_fraction": 2.0}, "attach_fraction = 2.0: expected 0 < f <= 1"),
])
def test_plate_antenna_refuses_a_parameter_that_another_would_override(kwargs, words):
    """One of each pair was dropped without a word (EA won over stiffness, stand_off over
    tether_length, mu without an altitude did nothing), and an attach fraction of 2 put the
    tethers beyond the plate's corners."""
    with pytest.raises(ParameterError, match=words.replace("(", r"\(")):
        plate_antenna(**kwargs)


def test_plate_antenna_defaults_stand_when_one_of_a_pair_is_given():
    assert plate_antenna().tethers[0].stiffness == 2e4
    assert plate_antenna(EA=6e6).tethers[0].k == pytest.approx(6e6 / 300.0)
    assert plate_antenna(stand_off=290.0).p1.position[2] == pytest.approx(290.0)
    leo = plate_antenna(altitude=5e5, mu=3.986004418e14)
    assert leo.orbit.mean_motion == pytest.approx(1.1067e-3, rel=1e-4)


@pytest.mark.parametrize("base, axes, words", [
    ({"stiffness": 1e4}, {"preset.EA": [1e5, 1e6]}, "no EA when stiffness"),
    ({}, {"preset.attach_fraction": [0.5, 2.0]}, "0 < f <= 1"),
    ({}, {"preset.mu": [3.9e14]}, "no mu without an altitude"),
])
def test_a_preset_sweep_refuses_what_plate_antenna_refuses_before_any_work(base, axes, words):
    """The batched preset arrays must not take a combination plate_antenna refuses: the
    values are checked on a built system, so the spec is refused, not run."""
    from gyricstab.analysis.sweep import sweep_plan

    with pytest.raises(ParameterError, match=words):
        sweep_plan({"length": 120.0, "width": 80.0, **base}, axes)


def test_a_spaced_axis_of_one_value_between_two_ends_is_refused():
    """linspace = [0.5, 2, 1] gave [0.5]: the last value dropped without a word."""
    with pytest.raises(ParameterError, match=r"linspace\[2\] = 1: expected a count of at least "
                                             r"2 from 0.5 to 2"):
        axis_from_dict({"path": "orbit.rate", "linspace": [0.5, 2, 1]}, "axes[0]")
    assert axis_from_dict({"path": "orbit.rate", "linspace": [0.5, 0.5, 1]},
                          "axes[0]").values == (0.5,)


def test_an_orbit_with_both_rate_and_altitude_names_them_once():
    from gyricstab.model.io import system_from_dict
    from gyricstab.model.tables import system_to_dict

    data = system_to_dict(plate_antenna())
    with pytest.raises(ParameterError, match=r"^orbit\.rate, altitude = \{'rate': 1\.0, "):
        system_from_dict({**data, "orbit": {"rate": 1.0, "altitude": 5e5}})
