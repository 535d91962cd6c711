"""Fuzz tests: mutated system files and sweep specs never escape as anything but a
GyricstabError (issue 14).

Mutations change types (a number for a string, a string for a number, a boolean, a list, a
table, a date), values (0, -0, subnormals, 1e308, NaN, inf, huge integers), structure (keys
removed, unknown keys, tables duplicated or replaced) and encodings (bytes flipped, inserted,
cut; UTF-16, a BOM, NUL bytes). The functions fuzzed are the ones a file or a user reaches
first: ``load_system``, ``system_from_dict``, ``load_sweep``, the dataclass constructors and
``plate_antenna``. Whatever they return is valid (a spec that loads writes only inside its
folder and never over an input); whatever they raise is a GyricstabError.

Hypothesis runs derandomized (the same examples every run, a failure reproducible at once)
and prints the ``@reproduce_failure`` blob of a failing example; set
``GYRICSTAB_FUZZ=explore`` to draw new random examples instead (then the seed is printed),
and ``GYRICSTAB_FUZZ_EXAMPLES`` to change how many.
"""

from __future__ import annotations

import copy
import datetime
import math
import os
import random
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gyricstab as gs
from gyricstab.errors import GyricstabError
from gyricstab.model.io import load_system, system_from_dict, system_to_dict
from gyricstab.model.presets import plate_antenna, preset_parameters
from gyricstab.model.spec import load_sweep
from gyricstab.model.toml import dumps_toml

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = int(os.environ.get("GYRICSTAB_FUZZ_EXAMPLES", "250"))
settings.register_profile(
    "gyricstab-ci", max_examples=EXAMPLES, derandomize=True, print_blob=True, deadline=None,
    database=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                          HealthCheck.function_scoped_fixture])
settings.register_profile(
    "gyricstab-explore", max_examples=EXAMPLES, derandomize=False, print_blob=True,
    deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                          HealthCheck.function_scoped_fixture])
FUZZ = settings.get_profile("gyricstab-explore" if os.environ.get("GYRICSTAB_FUZZ") == "explore"
                            else "gyricstab-ci")

# -- values a TOML file (or a careless caller) may hold -------------------------------------
SPECIAL_FLOATS = [0.0, -0.0, 5e-324, 1e-308, 1e-300, 1e30, 1e31, 1e154, 1e308, -1e308,
                  math.inf, -math.inf, math.nan, 1.0, -1.0, 300.0]
scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.sampled_from([0, 1, -1, 10**400, -(10**400)]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(SPECIAL_FLOATS),
    st.text(max_size=12),
    st.sampled_from(["", "300", "1e308", "nan", "body", "P1", "P2", "tethers[0]", "x\ny",
                     "\x00", "\u202e", "3", "-1", "²"]),
    st.dates(min_value=datetime.date(1900, 1, 1), max_value=datetime.date(2100, 1, 1)),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(st.sampled_from(["a", "mass", "x", "length"]),
                                            inner, max_size=3)),
    max_leaves=8,
)


def _leaves(node, path=()):
    """Every (path, value) in nested tables and lists."""
    yield path, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _leaves(v, (*path, i))


def _get(node, path):
    for k in path:
        node = node[k]
    return node


@st.composite
def mutated(draw, base):
    """``base`` (nested tables) with 1 to 3 mutations at random places."""
    d = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        places = [p for p, _ in _leaves(d) if p]
        if not places:
            break
        path = draw(st.sampled_from(places))
        parent, key = _get(d, path[:-1]), path[-1]
        action = draw(st.sampled_from(["value", "value", "value", "delete", "unknown",
                                       "duplicate", "scale"]))
        if action == "value":
            parent[key] = draw(values)
        elif action == "delete":
            del parent[key]
        elif action == "unknown" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["extra", "mas", "Mass", "EA", "stiffness",
                                         "altitude", "principal", "attach"]))] = draw(values)
        elif action == "duplicate" and isinstance(parent, list):
            parent.append(copy.deepcopy(parent[key]))
        elif action == "scale":
            old = parent[key]
            if isinstance(old, float) or (isinstance(old, int) and not isinstance(old, bool)
                                          and abs(old) < 2**63):
                parent[key] = old * draw(st.sampled_from([0.0, -1.0, 1e-300, 1e300, 1e30]))
    return d


def _toml_text(d) -> str | None:
    """The TOML text of ``d``, or None when the emitter cannot write it (a date, a list
    mixing tables and values): those are fuzzed as tables directly."""
    try:
        return dumps_toml(d)
    except (TypeError, AttributeError):
        return None


STRING_KEYS = {"name", "from", "to", "family", "description", "system", "path", "mode",
               "csv", "chart", "modes", "chart_kind", "x", "y", "kind"}
BOOL_KEYS = {"scale"}


def _not_converted(node, key=None) -> list:
    """The leaves of ``node`` that an accepted file must not hold: a boolean where no
    boolean is meant, a string where no string is meant, a date (nothing is a date). An
    accepted system or spec with one of them took it silently (True as 1.0, "300" as 300)."""
    if isinstance(node, dict):
        return [bad for k, v in node.items() for bad in _not_converted(v, k)]
    if isinstance(node, list | tuple):
        return [bad for v in node for bad in _not_converted(v, key)]
    if isinstance(node, bool | np.bool_):
        return [] if key in BOOL_KEYS else [(key, node)]
    if isinstance(node, str | bytes):
        return [] if key in STRING_KEYS else [(key, node)]
    if isinstance(node, datetime.date | datetime.time):
        return [(key, node)]
    return []


def _only_gyricstab_errors(fn, *args, **kwargs):
    """Call ``fn``; a GyricstabError is the expected failure, any other exception (or a
    warning) fails the test. Returns the result, or None."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return fn(*args, **kwargs)
        except GyricstabError as err:
            assert str(err) and "\n" not in str(err), repr(str(err))
            return None


BASES = {
    "plate": system_to_dict(plate_antenna(length=120.0, width=80.0, name="plate")),
    "mass-tether": system_to_dict(plate_antenna(stand_off=290.0, name="with P1-P2",
                                                mass_tether={"stiffness": 1e4,
                                                             "damping": 1.0})),
    "leo": system_to_dict(plate_antenna(altitude=500e3, EA=1e5, stiffness=None,
                                        name="leo")),
}


# -- system files ---------------------------------------------------------------------------
@FUZZ
@given(data=st.data(), base=st.sampled_from(sorted(BASES)))
def test_mutated_system_tables_raise_only_gyricstab_errors(data, base):
    d = data.draw(mutated(BASES[base]))
    system = _only_gyricstab_errors(system_from_dict, d)
    if system is not None:
        assert isinstance(system, gs.TetheredSystem)
        assert not _not_converted(d), _not_converted(d)
        # a system that is accepted writes a file that reads back as the same system
        assert system_from_dict(system_to_dict(system)) == system


@FUZZ
@given(data=st.data(), base=st.sampled_from(sorted(BASES)))
def test_mutated_system_files_raise_only_gyricstab_errors(tmp_path_factory, data, base):
    d = data.draw(mutated(BASES[base]))
    text = _toml_text(d)
    if text is None:
        return
    path = tmp_path_factory.mktemp("sys") / "s.toml"
    path.write_text(text, encoding="utf-8")
    if _only_gyricstab_errors(load_system, path) is not None:
        assert not _not_converted(d), _not_converted(d)


@st.composite
def corrupted(draw, text: str) -> bytes:
    """The bytes of ``text`` with encoding-level damage."""
    raw = text.encode("utf-8")
    kind = draw(st.sampled_from(["flip", "insert", "cut", "truncate", "utf16", "bom", "nul",
                                 "crlf", "dup-line"]))
    i = draw(st.integers(0, len(raw) - 1))
    if kind == "flip":
        return raw[:i] + bytes([raw[i] ^ draw(st.integers(1, 255))]) + raw[i + 1:]
    if kind == "insert":
        return raw[:i] + draw(st.binary(min_size=1, max_size=8)) + raw[i:]
    if kind == "cut":
        return raw[:i] + raw[i + draw(st.integers(1, 40)):]
    if kind == "truncate":
        return raw[:i]
    if kind == "utf16":
        return text.encode("utf-16")
    if kind == "bom":
        return b"\xef\xbb\xbf" + raw
    if kind == "nul":
        return raw[:i] + b"\x00" + raw[i:]
    if kind == "crlf":
        return raw.replace(b"\n", b"\r\n")
    lines = raw.split(b"\n")
    j = i % len(lines)
    return b"\n".join([*lines[:j], lines[j], *lines[j:]])


@FUZZ
@given(data=st.data(), base=st.sampled_from(sorted(BASES)))
def test_corrupted_system_files_raise_only_gyricstab_errors(tmp_path_factory, data, base):
    raw = data.draw(corrupted(dumps_toml(BASES[base])))
    path = tmp_path_factory.mktemp("enc") / "s.toml"
    path.write_bytes(raw)
    _only_gyricstab_errors(load_system, path)


# -- the Python constructors and the preset -------------------------------------------------
anything = st.one_of(values, st.none(), st.just(np.array([1.0, 2.0, 3.0])),
                     st.just(np.array([True, False, True])), st.just(np.array(["a", "b", "c"])),
                     st.just(np.float64(2.0)), st.just(np.array(5.0)), st.just(1 + 2j),
                     st.just(object()), st.just({1, 2, 3}), st.just(b"300"))


@FUZZ
@given(st.data())
def test_constructors_raise_only_gyricstab_errors(data):
    s = plate_antenna()
    which = data.draw(st.sampled_from(["orbit", "body", "mass", "tether", "system"]))
    if which == "orbit":
        kw = data.draw(st.fixed_dictionaries({}, optional={
            k: anything for k in ("rate", "altitude", "mu", "radius", "eccentricity")}))
        if _only_gyricstab_errors(gs.Orbit, **kw) is not None:
            assert not _not_converted(kw), kw
    elif which == "body":
        args = (data.draw(anything), data.draw(anything))
        if _only_gyricstab_errors(gs.RigidBody, *args) is not None:
            assert not _not_converted(list(args)), args
    elif which == "mass":
        args = (data.draw(anything), data.draw(anything))
        if _only_gyricstab_errors(gs.PointMass, *args) is not None:
            assert not _not_converted(list(args)), args
    elif which == "tether":
        kw = {"start": "body", "end": "P1", "length": 300.0, "stiffness": 2e4,
              "attach": (50.0, 50.0, 0.0)}
        for key in data.draw(st.lists(st.sampled_from(
                ["start", "end", "length", "stiffness", "EA", "damping", "attach", "name"]),
                min_size=1, max_size=3)):
            kw[key] = data.draw(anything)
        if _only_gyricstab_errors(gs.Tether, **kw) is not None:
            assert not _not_converted({k: v for k, v in kw.items()
                                       if k not in ("start", "end")}), kw
    else:
        kw = {"orbit": s.orbit, "body": s.body, "p1": s.p1, "p2": s.p2, "tethers": s.tethers,
              "name": s.name}
        key = data.draw(st.sampled_from(sorted(kw)))
        kw[key] = data.draw(st.one_of(anything, st.just(s.tethers[:1]),
                                      st.just((*s.tethers, s.tethers[0]))))
        _only_gyricstab_errors(gs.TetheredSystem, **kw)


PRESET_VALUES = {
    "end_mass": st.one_of(anything, st.lists(st.floats(1e-3, 1e4), min_size=1, max_size=3)),
    "tether_length": st.one_of(anything, st.floats(1.0, 1e4)),
    "stand_off": st.one_of(anything, st.floats(1.0, 1e4)),
    "mass_tether": st.one_of(anything, st.dictionaries(
        st.sampled_from(["length", "stiffness", "EA", "damping", "x"]), anything, max_size=3)),
}


@FUZZ
@given(st.data())
def test_plate_antenna_raises_only_gyricstab_errors(data):
    names = [k for k in preset_parameters() if k != "name"] + ["name"]
    kw = {}
    for key in data.draw(st.lists(st.sampled_from(names), min_size=1, max_size=4,
                                  unique=True)):
        kw[key] = data.draw(PRESET_VALUES.get(key, st.one_of(anything, st.floats(1e-3, 1e6))))
    system = _only_gyricstab_errors(plate_antenna, **kw)
    assert system is None or isinstance(system, gs.TetheredSystem)
    if system is not None:
        assert not _not_converted(kw), kw


# -- sweep specs ----------------------------------------------------------------------------
SPEC_BASES = {
    "system-file": {
        "name": "s", "description": "fuzzed", "system": "systems/sys.toml", "mode": "grid",
        "axes": [{"path": "orbit.rate", "logspace": [0.1, 10.0, 3]},
                 {"path": "tethers.stiffness", "values": [1e3, 1e4]}],
        "output": {"csv": "results/s.csv", "chart": "results/s.png", "x": "orbit.rate",
                   "more_charts": [{"kind": "k1k3", "path": "results/k.png"}]},
    },
    "preset": {
        "mode": "zip", "chunk_size": 16,
        "preset": {"family": "plate_antenna", "length": 120.0, "width": 80.0},
        "axes": [{"path": "preset.aspect_ratio", "linspace": [0.5, 2.0, 4]},
                 {"path": "preset.tether_length", "values": [100.0, 200.0, 300.0, 400.0],
                  "scale": False}],
        "output": {"csv": "s.csv", "modes": "s-modes.csv", "chart_kind": "map"},
    },
}
OUTPUT_PATHS = st.sampled_from(["../x.csv", "/tmp/x.csv", "~/x.csv", "results/../../x.csv",
                                "s.toml", "systems/sys.toml", "systems", ".", "", "results/s.csv",
                                "link/x.csv", "x.png", "results/s.png", "a\x00b.csv",
                                "a" * 300 + ".csv", "a/" * 3000 + "x.csv"])


@st.composite
def mutated_spec(draw, base):
    d = draw(mutated(base))
    out = d.get("output")
    if isinstance(out, dict) and draw(st.booleans()):  # aim at the output rules
        out[draw(st.sampled_from(["csv", "chart", "modes"]))] = draw(OUTPUT_PATHS)
    return d


@pytest.fixture(scope="module")
def spec_folder(tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzzspec")
    folder = root / "sweeps"
    (folder / "systems").mkdir(parents=True)
    (root / "outside").mkdir()
    (folder / "link").symlink_to(root / "outside")
    plate_antenna(length=120.0, width=80.0).to_toml(folder / "systems" / "sys.toml")
    return folder


@FUZZ
@given(data=st.data(), base=st.sampled_from(sorted(SPEC_BASES)))
def test_mutated_sweep_specs_raise_only_gyricstab_errors(spec_folder, data, base):
    d = data.draw(mutated_spec(SPEC_BASES[base]))
    text = _toml_text(d)
    if text is None:
        return
    path = spec_folder / "s.toml"
    path.write_text(text, encoding="utf-8")
    before = sorted(p.name for p in spec_folder.parent.rglob("*"))
    spec = _only_gyricstab_errors(load_sweep, path)
    # reading a spec writes nothing, anywhere
    assert sorted(p.name for p in spec_folder.parent.rglob("*")) == before
    if spec is None:
        return
    assert not _not_converted(d), _not_converted(d)
    # a spec that loads writes only inside its folder, never over an input, one file each
    root = os.path.realpath(spec_folder)
    outputs = [spec.output[k] for k in ("csv", "modes") if k in spec.output]
    outputs += [p for _, p in spec.charts]
    for target in outputs:
        real = os.path.realpath(target)
        assert os.path.commonpath([root, real]) == root, target
        assert real not in {os.path.realpath(p) for p in spec.inputs}, target
        assert not os.path.isdir(real), target
    assert len({os.path.realpath(p) for p in outputs}) == len(outputs)
    assert spec.size == math.prod(spec.shape) >= 1


@FUZZ
@given(data=st.data(), base=st.sampled_from(sorted(SPEC_BASES)))
def test_corrupted_sweep_specs_raise_only_gyricstab_errors(spec_folder, data, base):
    raw = data.draw(corrupted(dumps_toml(SPEC_BASES[base])))
    path = spec_folder / "c.toml"
    path.write_bytes(raw)
    _only_gyricstab_errors(load_sweep, path)


# -- a sample through the command line ------------------------------------------------------
def test_a_sample_of_mutated_files_through_the_command_line(tmp_path):
    """A few files with a field of the wrong type, through a real ``python -m gyricstab
    analyze``: one line on stderr, exit 2, no traceback (the seed is in the file names)."""
    rng = random.Random(14)
    wrong = ["300", True, [1.0, 2.0], {"x": 1.0}, "1e308", 10**400, math.nan]
    numeric = [p for p, v in _leaves(BASES["plate"]) if isinstance(v, int | float)
               and not isinstance(v, bool)]
    for i in range(4):
        d = copy.deepcopy(BASES["plate"])
        path = rng.choice(numeric)
        value = rng.choice(wrong)
        _get(d, path[:-1])[path[-1]] = value
        f = tmp_path / f"seed14-case{i}.toml"
        f.write_text(dumps_toml(d), encoding="utf-8")
        r = subprocess.run([sys.executable, "-m", "gyricstab", "analyze", str(f)],
                           capture_output=True, text=True, timeout=60)
        where = f"{f.name}: {path} = {value!r}"
        assert r.returncode == 2, (where, r.stderr)
        assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, (where, r.stderr)
        assert r.stderr.startswith("gyricstab analyze: error: "), (where, r.stderr)
