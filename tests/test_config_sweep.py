"""Sweep specification files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gyricstab.errors import ConfigError, ParameterError
from gyricstab.model.config import load_sweep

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
