"""Validation of the system model and its TOML files: every bad input is a clear error."""

from __future__ import annotations

import datetime
import inspect
import math
import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

import gyricstab as gs
from gyricstab.errors import ConfigError, GyricstabError, ParameterError
from gyricstab.model import presets
from gyricstab.model.files import MAX_INPUT_BYTES, atomic_path
from gyricstab.model.io import (
    load_system,
    load_system_or_preset,
    system_from_dict,
    system_to_dict,
)
from gyricstab.model.paths import (
    ParameterPath,
    parse_path,
    replace_tethers,
    scale_value,
    select_tethers,
)
from gyricstab.model.presets import build_preset, plate_antenna, preset_parameters


def base_dict():
    return system_to_dict(plate_antenna())


def test_round_trip_is_exact(tmp_path):
    systems = [
        plate_antenna(),
        plate_antenna(altitude=500e3, EA=1e5, damping=5.0),
        plate_antenna(length=120.0, width=80.0, stand_off=(290.0, 250.0),
                      mass_tether={"stiffness": 1e4, "damping": 10.0}),
        plate_antenna(length=100.0 / 3.0, mass=math.pi),  # floats that need every digit
    ]
    for i, s in enumerate(systems):
        path = tmp_path / f"s{i}.toml"
        s.to_toml(path)
        assert load_system(path) == s


def test_write_system_replaces_the_file_atomically(tmp_path):
    path = tmp_path / "s.toml"
    victim = tmp_path / "victim"
    victim.write_text("keep")
    (tmp_path / "s.toml.partial").symlink_to(victim)  # a planted link is never followed
    plate_antenna().to_toml(path)
    assert victim.read_text() == "keep" and load_system(path) == plate_antenna()
    umask = os.umask(0o022)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask  # as an ordinary new file
    # a write that fails half-way leaves the old file whole and no temporary file behind
    with pytest.raises(RuntimeError, match="half-way"), atomic_path(path) as tmp:
        tmp.write_text("half")
        raise RuntimeError("half-way")
    assert load_system(path) == plate_antenna()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml", "s.toml.partial", "victim"]
    with pytest.raises(ParameterError, match="a file in an existing folder"):
        plate_antenna().to_toml(tmp_path / "absent" / "s.toml")


def test_shipped_reference_file_matches_its_preset():
    s = load_system(pathlib.Path(__file__).parents[1] / "sweeps/systems/reference-antenna.toml")
    assert s == plate_antenna(name="reference antenna")


def test_preset_table(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text('[preset]\nfamily = "plate_antenna"\nlength = 120.0\nwidth = 80.0\n')
    assert load_system(path).body.inertia_matrix[1, 1] == pytest.approx(1000.0 * 120**2 / 12)


def test_preset_family_is_checked_once(tmp_path, monkeypatch):
    path = tmp_path / "p.toml"
    path.write_text('[preset]\nfamily = "dumbbell"\n')
    msg = "[preset]: unknown family 'dumbbell'; expected 'plate_antenna'"
    for read in (load_system, load_system_or_preset):
        with pytest.raises(ConfigError, match=re.escape(msg)):
            read(path)
    with pytest.raises(ConfigError, match=re.escape(msg)):
        build_preset({"family": "dumbbell"})
    # a second family, registered where the check reads: system files accept it
    small = plate_antenna(length=10.0, width=10.0)
    monkeypatch.setattr(presets, "PRESET_FAMILIES",
                        {**presets.PRESET_FAMILIES, "dumbbell": lambda name="": small})
    assert load_system(path) == small
    assert load_system_or_preset(path) == {"family": "dumbbell"}


def test_preset_parameters_and_build_preset():
    params = preset_parameters()
    assert list(params) == list(inspect.signature(plate_antenna).parameters)
    assert params["stiffness"] == 2.0e4 and params["mass_tether"] is None
    assert build_preset({"aspect_ratio": 1.5}) == plate_antenna(aspect_ratio=1.5)
    with pytest.raises(ParameterError, match=r"^grid\.stand_off = -1\.0"):
        build_preset({"stand_off": -1.0}, where="grid")
    with pytest.raises(ConfigError, match=r"^\[preset\]: .*unexpected keyword argument 'lenght'"):
        build_preset({"lenght": 1.0})


@pytest.mark.parametrize(
    ("mutate", "field"),
    [
        (lambda d: d["body"].__setitem__("mass", -1.0), "body.mass"),
        (lambda d: d["body"].__setitem__("mass", 0.0), "body.mass"),
        (lambda d: d["masses"]["P1"].__setitem__("mass", float("nan")), "masses.P1.mass"),
        (lambda d: d["orbit"].__setitem__("rate", float("inf")), "orbit.rate"),
        (lambda d: d["body"].__setitem__("inertia", [[1, 2, 0], [0, 1, 0], [0, 0, 1]]),
         "body.inertia"),
        (lambda d: d["body"].__setitem__("inertia", [[1, 0, 0], [0, -1, 0], [0, 0, 1]]),
         "body.inertia"),
        (lambda d: d["body"].__setitem__("inertia", [[1, 0, 0], [0, 1, 0], [0, 0, 3]]),
         "body.inertia"),
        (lambda d: d["tethers"][2].__setitem__("length", 0.0), "tethers[2].length"),
        (lambda d: d["tethers"][2].__setitem__("length", -5.0), "tethers[2].length"),
        (lambda d: d["tethers"][3].__setitem__("stiffness", 0.0), "tethers[3].stiffness"),
        (lambda d: d["tethers"][3].__setitem__("damping", -1.0), "tethers[3].damping"),
        (lambda d: d["tethers"][0].__setitem__("to", "body"), "tethers[0].to"),
        (lambda d: d["tethers"][0].__setitem__("attach", list(d["masses"]["P1"]["position"])),
         "tethers[0].attach"),
        (lambda d: d["masses"]["P2"].__setitem__("position", [0, 0, float("nan")]),
         "masses.P2.position[2]"),
        (lambda d: d["tethers"][1].__setitem__("attach", [1.0, 2.0]), "tethers[1].attach"),
    ],
)
def test_bad_values_name_the_field(mutate, field):
    d = base_dict()
    mutate(d)
    with pytest.raises(ParameterError) as info:
        system_from_dict(d)
    assert info.value.field == field
    assert str(info.value).startswith(field)
    assert isinstance(info.value, ValueError) and isinstance(info.value, GyricstabError)


def test_thin_plate_on_the_triangle_boundary_is_accepted():
    # The issue's own example rounds I3 = I1 + I2 up by 0.1 kg m^2.
    inertia = [[833333.3, 0, 0], [0, 833333.3, 0], [0, 0, 1666666.7]]
    body = gs.RigidBody(1000.0, inertia)
    assert np.array_equal(body.inertia_matrix, inertia)  # kept as given, not adjusted


@pytest.mark.parametrize(
    ("mutate", "words"),
    [
        (lambda d: d["tethers"][0].__setitem__("stifness", 1.0), "did you mean 'stiffness'"),
        (lambda d: d["body"].__setitem__("mas", 1.0), "unknown key 'mas'"),
        (lambda d: d.__setitem__("orbits", {}), "unknown key 'orbits'"),
        (lambda d: d["masses"]["P1"].pop("mass"), "missing required key 'mass'"),
        (lambda d: d.pop("body"), "missing required key 'body'"),
        (lambda d: d["tethers"][0].__setitem__("EA", 1e5), "exactly one of 'stiffness'"),
    ],
)
def test_bad_keys_are_errors_not_ignored(mutate, words):
    d = base_dict()
    mutate(d)
    with pytest.raises(ConfigError, match=words):
        system_from_dict(d)


def test_two_mass_tethers_rejected():
    d = base_dict()
    d["tethers"] += [{"from": "P1", "to": "P2", "length": 1.0, "stiffness": 1.0}] * 2
    with pytest.raises(ParameterError, match="at most one P1-P2"):
        system_from_dict(d)


def test_invalid_toml_and_missing_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[orbit\nrate = 1")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_system(bad)
    with pytest.raises(ConfigError, match="no such file"):
        load_system(tmp_path / "absent.toml")


def test_input_files_are_read_within_bounds(tmp_path):
    """Files that are not system files are a ConfigError naming the file, never a hang, an
    unbounded read or a traceback (the file-level checks of issue 14)."""
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    # a named pipe without a writer: refused at once (a subprocess, so that a regression
    # is a timeout here rather than a hung test run)
    code = ("import gyricstab as gs, sys\ntry:\n    gs.load_system(sys.argv[1])\n"
            "except gs.errors.ConfigError as e:\n    print(e)\n")
    r = subprocess.run([sys.executable, "-c", code, str(fifo)], capture_output=True,
                       text=True, timeout=60)
    assert r.stdout == f"{fifo}: not a regular file (a named pipe)\n", r.stderr
    with pytest.raises(ConfigError, match=r"^/dev/zero: not a regular file \(a character"):
        load_system("/dev/zero")
    big = tmp_path / "big.toml"
    with big.open("wb") as fh:
        fh.truncate(MAX_INPUT_BYTES + 1)  # sparse: no time to write
    with pytest.raises(ConfigError, match=f"larger than {MAX_INPUT_BYTES} bytes"):
        load_system(big)
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"name = 'x'\n\xff\xfe\x00")
    with pytest.raises(ConfigError, match=r"not valid TOML: not UTF-8 text \(byte 11 is"):
        load_system(binary)
    deep = tmp_path / "deep.toml"
    deep.write_text("x = " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(ConfigError, match="not valid TOML: nested too deeply"):
        load_system(deep)
    loop = tmp_path / "loop.toml"
    loop.symlink_to(loop)
    with pytest.raises(ConfigError, match=r"loop\.toml: cannot open: Too many levels"):
        load_system(loop)
    with pytest.raises(ConfigError, match="cannot open: File name too long"):
        load_system(tmp_path / ("x" * 300 + ".toml"))
    with pytest.raises(ConfigError, match="is a directory, expected a TOML file"):
        load_system(tmp_path)
    with pytest.raises(ConfigError, match=r"^.*absent\.toml: no such file$"):
        gs.load_sweep(tmp_path / "absent.toml")


def test_replace_paths():
    s = plate_antenna(mass_tether={"stiffness": 5e3, "damping": 1.0}, stand_off=290.0)
    assert s.replace("tethers[3].length", 123.0).tethers[3].length == 123.0
    assert s.replace("tethers[3].length", 123.0).tethers[2].length == s.tethers[2].length
    assert s.replace("tethers[body-P2#1].damping", 7.0).get("tethers[5].damping") == 7.0
    assert s.replace("tether_P1P2.stiffness", 9.0).mass_tether.k == 9.0
    assert s.replace("masses.P1.mass", 10.0).p1.mass == 10.0
    ea = s.replace("tethers.EA", 3e5)
    assert all(t.k == pytest.approx(3e5 / t.length) for t in ea.body_tethers)
    assert ea.mass_tether == s.mass_tether  # tethers.* leaves the P1-P2 tether alone
    assert s.replace("orbit.altitude", 4e5).orbit.rate is None
    assert s.get("name") == s.name and s.get("orbit.rate") == 1.0
    assert s.get("masses.P2.mass") == 200.0 and s.get("tethers[0].k") == s.tethers[0].k
    with pytest.raises(ParameterError, match="a field of body"):
        s.get("body.massx")
    with pytest.raises(ParameterError, match=r"tethers\.stiffnes"):
        s.replace("tethers.stiffnes", 1.0)
    with pytest.raises(ParameterError, match=r"tethers\[0\].length = -1.0"):
        s.replace("tethers.length", -1.0)
    with pytest.raises(ParameterError, match="path"):
        s.replace("orbit", 1.0)


def test_parse_path_names_the_tethers():
    s = plate_antenna(mass_tether={"stiffness": 5e3, "damping": 1.0}, stand_off=290.0)
    assert parse_path(s, "tethers[-1].k") == ParameterPath("tethers[-1].k", "tethers", "k", (8,))
    assert parse_path(s, "tether_P1P2.damping").tethers == (8,)
    assert parse_path(s, "tethers[body-P2#0].length").tethers == (4,)
    assert parse_path(s, "orbit.rate") == ParameterPath("orbit.rate", "orbit", "rate")
    assert parse_path(s, "masses.P2.mass").target == "P2"
    with pytest.raises(ParameterError, match=r"tethers\[9\]\.k = 9: expected a tether index"):
        parse_path(s, "tethers[9].k")
    with pytest.raises(ParameterError, match=r"path = 'preset\.length'"):
        parse_path(s, "preset.length")


def test_tethers_path_means_the_body_tethers_only():
    # Since 0.2.0 `tethers.<field>` names the body tethers; the P1-P2 tether is reached by
    # `tether_P1P2.<field>` alone (before, tethers.damping also set it).
    s = plate_antenna(mass_tether={"stiffness": 5e3, "damping": 1.0}, stand_off=290.0)
    p = parse_path(s, "tethers.damping")
    assert p.selection and p.tethers == select_tethers(s) == tuple(range(8))
    changed = s.replace("tethers.damping", 3.0)
    assert changed.mass_tether.damping == 1.0
    assert [t.damping for t in changed.body_tethers] == [3.0] * 8
    assert s.get("tethers.damping") == [200.0] * 8
    assert s.replace("tether_P1P2.damping", 3.0).mass_tether.damping == 3.0


def test_scale_value_scales_each_tether_by_its_own_value():
    s = plate_antenna(tether_length=(300.0, 200.0), mass_tether={"length": 500.0,
                                                                 "stiffness": 1e3})
    scaled = scale_value(s, "tethers.length", 2.0)
    assert [t.length for t in scaled.body_tethers] == [2.0 * t.length for t in s.body_tethers]
    assert scaled.mass_tether.length == 500.0  # the body tethers only
    assert scaled == replace_tethers(s, range(8), "length",
                                     [2 * t.length for t in s.body_tethers])
    # stiffness of a tether given by EA is k = EA / l; scaling sets k and drops EA
    ea = plate_antenna(EA=6e6)
    k = scale_value(ea, "tethers[2].stiffness", 0.5).tethers[2]
    assert (k.stiffness, k.EA) == (1e4, None)
    assert scale_value(s, "body.mass", 3.0).body.mass == 3000.0
    with pytest.raises(ParameterError, match=r"tethers\[0\]\.EA = None: expected a base"):
        scale_value(s, "tethers.EA", 2.0)
    with pytest.raises(ParameterError, match=r"orbit\.altitude = None: expected a numeric base"):
        scale_value(s, "orbit.altitude", 2.0)
    with pytest.raises(ParameterError, match=r"tethers\[0\]\.attach = \(.*numeric base"):
        scale_value(s, "tethers.attach", 2.0)
    for factor in (True, "2", math.nan):  # a factor is a number: True was 1, silently
        with pytest.raises(ParameterError, match=r"^body\.mass \(scale factor\) = .*: expected a"):
            scale_value(s, "body.mass", factor)


def test_replace_tethers_errors_name_the_tether():
    s = plate_antenna(mass_tether={"length": 500.0, "stiffness": 1e3})
    with pytest.raises(ParameterError, match=r"^tethers\[3\]\.length = -1\.0: expected a pos"):
        replace_tethers(s, [1, 3], "length", [10.0, -1.0])
    with pytest.raises(ParameterError, match=r"^tethers\[8\]\.attach = .*body tether"):
        replace_tethers(s, [8], "attach", [(1.0, 0.0, 0.0)])
    with pytest.raises(ParameterError, match=r"^tethers\.mass = None: expected a tether field"):
        replace_tethers(s, [0], "mass", [1.0])
    with pytest.raises(ParameterError, match="one value per tether index"):
        replace_tethers(s, [0, 1], "length", [1.0])


def test_cli_bad_file_is_one_line_exit_2(tmp_path):
    d = tmp_path / "x.toml"
    d.write_text('[orbit]\nrate = -1\n[body]\nmass = 1\nprincipal = [1,1,1]\n'
                 '[masses.P1]\nmass = 1\nposition = [0,0,1]\n'
                 '[masses.P2]\nmass = 1\nposition = [0,0,-1]\n')
    r = subprocess.run([sys.executable, "-m", "gyricstab", "analyze", str(d)],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "orbit.rate = -1" in r.stderr
    assert "Traceback" not in r.stderr


# -- issue 14: wrong types, extreme values, names -------------------------------------------
def _set(*keys_and_value):
    """A mutation of the system tables: _set("tethers", 0, "length", "300")."""
    *keys, key, value = keys_and_value

    def mutate(d):
        for k in keys:
            d = d[k]
        d[key] = value
    return mutate


@pytest.mark.parametrize(
    ("mutate", "field", "value", "words"),
    [
        (_set("orbit", "rate", True), "orbit.rate", True, "not a boolean"),
        (_set("body", "mass", "1000"), "body.mass", "1000", "not a string"),
        (_set("tethers", 0, "length", "300"), "tethers[0].length", "300", "not a string"),
        (_set("tethers", 0, "damping", True), "tethers[0].damping", True, "not a boolean"),
        (_set("tethers", 0, "stiffness", False), "tethers[0].stiffness", False, "not a boolean"),
        # a string is not iterated as a vector (it was (3, 0, 0) and a slack-tether error)
        (_set("tethers", 0, "attach", "300"), "tethers[0].attach", "300",
         "a list of 3 numbers [m], not a string"),
        (_set("masses", "P1", "position", "300"), "masses.P1.position", "300", "not a string"),
        (_set("masses", "P1", "position", {"x": 1, "y": 2, "z": 3}), "masses.P1.position",
         {"x": 1, "y": 2, "z": 3}, "not a table"),
        (_set("masses", "P2", "position", [0, 0, "-300"]), "masses.P2.position[2]", "-300",
         "a number [m], not a string"),
        (_set("tethers", 0, "attach", [True, 0, 0]), "tethers[0].attach[0]", True,
         "not a boolean"),
        (_set("body", "inertia", "abc"), "body.inertia", "abc", "not a string"),
        (_set("body", "inertia", [[True, 0, 0], [0, True, 0], [0, 0, True]]),
         "body.inertia[0][0]", True, "not a boolean"),
        (_set("body", "inertia", [["1e6", 0, 0], [0, 1e6, 0], [0, 0, 1e6]]),
         "body.inertia[0][0]", "1e6", "not a string"),
        (_set("orbit", "eccentricity", True), "orbit.eccentricity", True, "not a boolean"),
        (_set("masses", "P1", "mass", datetime.date(1979, 5, 27)), "masses.P1.mass",
         datetime.date(1979, 5, 27), "not a date or time"),  # TOML has dates
        # a tether name that is not a string was an internal error (exit 1)
        (_set("tethers", 0, "name", 5), "tethers[0].name", 5, "a string, not a number"),
        (_set("name", 5), "name", 5, "a string, not a number"),  # was str(5), silently
        (_set("tethers", 0, "from", ["body"]), "tethers[0].from", ["body"], "one of 'body'"),
    ],
)
def test_wrong_types_are_refused_naming_field_value_and_type(mutate, field, value, words):
    d = base_dict()
    mutate(d)
    with pytest.raises(ParameterError) as info:
        system_from_dict(d)
    assert info.value.field == field
    assert str(info.value).startswith(f"{field} = {value!r}: expected ")
    assert words in str(info.value)


def test_principal_is_three_moments():
    d = base_dict()
    d["body"].pop("inertia")
    d["body"]["principal"] = [[1e6, 0, 0], [0, 1e6, 0], [0, 0, 2e6]]
    with pytest.raises(ParameterError, match=r"^body\.principal = \[\[.*3 principal moments"):
        system_from_dict(d)
    d["body"]["principal"] = [1e6, "1e6", 2e6]
    with pytest.raises(ParameterError, match=r"^body\.principal\[1\] = '1e6': expected a num"):
        system_from_dict(d)
    d["body"]["principal"] = [1e6, 1e6, 2e6]
    assert system_from_dict(d).body.inertia_matrix[2, 2] == 2e6


NUMERIC_FIELDS = [
    (("orbit", "rate"), "orbit.rate"),
    (("body", "mass"), "body.mass"),
    (("masses", "P1", "mass"), "masses.P1.mass"),
    (("tethers", 0, "length"), "tethers[0].length"),
    (("tethers", 1, "stiffness"), "tethers[1].stiffness"),
    (("tethers", 2, "damping"), "tethers[2].damping"),
]


@pytest.mark.parametrize("value", [1e308, -1e308, 10**400, 1e31],
                         ids=["1e308", "-1e308", "10**400", "1e31"])
@pytest.mark.parametrize(("keys", "field"), NUMERIC_FIELDS)
def test_values_beyond_the_documented_range_are_refused(keys, field, value):
    """1e308-class values overflowed in the products of the equations (numpy RuntimeWarnings
    on stderr, then exit 1); now they are refused on construction, naming the field."""
    d = base_dict()
    _set(*keys, value)(d)
    with pytest.raises(ParameterError) as info:
        system_from_dict(d)
    assert info.value.field == field
    if value > 0:
        assert "of magnitude at most 1e+30" in str(info.value)


@pytest.mark.parametrize(("mutate", "field"), [
    (_set("body", "inertia", [1e308, 1e308, 1e308]), "body.inertia[0]"),
    (_set("masses", "P2", "position", [0, 0, -1e308]), "masses.P2.position[2]"),
    (_set("tethers", 3, "attach", [1e308, 0, 0]), "tethers[3].attach[0]"),
])
def test_vector_entries_beyond_the_range_name_their_index(mutate, field):
    d = base_dict()
    mutate(d)
    with pytest.raises(ParameterError, match=r"magnitude at most 1e\+30") as info:
        system_from_dict(d)
    assert info.value.field == field


def test_derived_quantities_stay_in_range():
    # k = EA / l overflowing (or underflowing to 0) names EA, with the length
    with pytest.raises(ParameterError, match=r"^EA = 1e\+30: expected a stiffness k = EA / l"):
        gs.Tether("P1", "P2", length=1e-300, EA=1e30)
    with pytest.raises(ParameterError, match=r"^EA = 1e-300: expected a stiffness .*got 0\.0"):
        gs.Tether("P1", "P2", length=1e30, EA=1e-300)
    # a mean motion that underflows to 0 (no period)
    with pytest.raises(ParameterError, match=r"^altitude = 1e\+30: expected an orbit with a p"):
        gs.Orbit(altitude=1e30, mu=1e-300)
    with pytest.raises(ParameterError, match=r"^rate = 1e-310: expected a rate whose period"):
        gs.Orbit(rate=1e-310)
    # the range's edge is in it
    assert gs.Tether("P1", "P2", length=1e30, stiffness=1e30).k == 1e30
    assert gs.Orbit(rate=1e30).rate == 1e30


def test_a_long_value_is_cut_in_the_message():
    d = base_dict()
    d["tethers"][0]["name"] = "x" * 100_000
    with pytest.raises(ParameterError) as info:
        system_from_dict(d)
    msg = str(info.value)
    assert msg.startswith("tethers[0].name = 'xxx") and "(100002 characters)" in msg
    assert len(msg) < 400 and "\n" not in msg and len(info.value.value) == 100_000


@pytest.mark.parametrize(("name", "words"), [
    ("two\nlines", "without control characters (found '\\n')"),
    ("rtl\u202eoverride", "without control characters"),
    ("", "a non-empty name"),
    ("a]b", "without '[' or ']'"),
    ("3", "not an integer"),
    ("-1", "not an integer"),
    ("n" * 300, "at most 256 characters"),
])
def test_tether_names_are_names_a_path_can_reach(name, words):
    d = base_dict()
    d["tethers"][0]["name"] = name
    with pytest.raises(ParameterError, match=re.escape(words)) as info:
        system_from_dict(d)
    assert info.value.field == "tethers[0].name"
    d["tethers"][0]["name"] = "front-left ²"  # any printable name that is not an index
    s = system_from_dict(d)
    assert s.get("tethers[front-left ²].length") == s.tethers[0].length
    with pytest.raises(ParameterError, match=r"tether index or name"):
        s.get("tethers[²].length")  # not an index: a name, and there is none (was int('²'))


def test_system_names_are_strings_without_control_characters():
    s = plate_antenna()
    with pytest.raises(ParameterError, match=r"^name = 5: expected a string, not a number"):
        s.replace("name", 5)  # was str(5), silently
    with pytest.raises(ParameterError, match=r"^name = 'a\\x1b\[2Jb': expected a name with"):
        s.replace("name", "a\x1b[2Jb")  # a terminal escape in every report
    assert s.replace("name", "plate 2").name == "plate 2"


def test_constructors_refuse_what_is_not_their_part():
    s = plate_antenna()
    for kw, field in (({"orbit": None}, "orbit"), ({"body": 1.0}, "body"),
                      ({"p1": (0, 0, 1)}, "masses.P1"), ({"tethers": None}, "tethers"),
                      ({"tethers": "tethers"}, "tethers")):
        with pytest.raises(ParameterError) as info:
            gs.TetheredSystem(**{"orbit": s.orbit, "body": s.body, "p1": s.p1, "p2": s.p2,
                                 "tethers": s.tethers, **kw})
        assert info.value.field.startswith(field)
    with pytest.raises(ParameterError, match=r"^from = array"):
        gs.Tether(np.array(["body", "P1"]), "P1", length=1.0, stiffness=1.0)


def test_every_preset_parameter_has_its_type_checked():
    """A preset parameter of the wrong type was an internal error (exit 1: float('x'),
    dict('x')) or was taken silently (True as 1); each is a ParameterError naming it."""
    bad = {"length": "100", "width": True, "mass": [1000.0], "end_mass": "200",
           "tether_length": [300.0, "x"], "stand_off": True, "stiffness": "2e4", "EA": False,
           "damping": "200", "attach_fraction": [1.0], "aspect_ratio": "2",
           "mass_tether": "x", "rate": True, "altitude": "500e3", "mu": [1.0], "name": 5,
           "pitch_ratio": "0.2"}
    assert set(bad) == set(preset_parameters())  # every parameter, including new ones
    for key, value in bad.items():
        with pytest.raises(ParameterError) as info:
            build_preset({key: value})
        assert info.value.field.startswith(f"preset.{key}"), (key, str(info.value))
        assert "not a" in str(info.value) or "pair" in str(info.value), str(info.value)
    with pytest.raises(ParameterError, match=r"^preset\.mass_tether = \['lenght'\]: expected"):
        build_preset({"mass_tether": {"lenght": 1.0, "stiffness": 1.0}})
    with pytest.raises(ParameterError, match=r"^preset\.mass_tether\.stiffness = 'x'"):
        build_preset({"mass_tether": {"length": 1.0, "stiffness": "x"}})
    with pytest.raises(ParameterError, match=r"^preset\.mass, length, width = \(1e\+30, "):
        build_preset({"mass": 1e30, "length": 1e30})  # the derived inertia, beyond the range
    # found by the fuzz tests: a parameter another one overrides is still checked
    with pytest.raises(ParameterError, match=r"^tether_length = False: expected a positive"):
        plate_antenna(tether_length=False, stand_off=290.0)


def test_preset_file_with_wrong_types_is_exit_2(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text('[preset]\nfamily = "plate_antenna"\nmass_tether = "x"\n')
    r = subprocess.run([sys.executable, "-m", "gyricstab", "analyze", str(path)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "preset.mass_tether = 'x': expected a table" in r.stderr
