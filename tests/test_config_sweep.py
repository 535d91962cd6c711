"""Sweep specification files."""

from __future__ import annotations

import copy
import dataclasses
import pickle
from pathlib import Path

import numpy as np
import pytest

from gyricstab.errors import ConfigError, ParameterError
from gyricstab.model import presets
from gyricstab.model.presets import plate_antenna
from gyricstab.model.spec import Axis, load_sweep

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
