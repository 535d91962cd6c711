"""The ``[boundary]`` table of sweep files: read and refused at load time, traced by
``gyricstab boundary SPEC.toml`` and by ``gyricstab sweep``, against ``gs.boundary``.

* the shipped rate x stiffness spec traces the critical tether stiffness through the map's
  orbit rates; the divergence is static and its matrices scale with ``w_c^2`` (the tether
  stiffness with ``k``), so ``k* / w_c^2`` is one constant along the curve: an independent
  check of every traced point;
* the CSV the command writes agrees with isolated ``gs.boundary`` searches to 1e-8;
* a bad table is refused when the file is read, the message naming the field.
"""

from __future__ import annotations

import pickle
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import gyricstab as gs
from gyricstab.cli import main
from gyricstab.errors import ConfigError, ParameterError
from gyricstab.model.spec import BoundarySpec, load_sweep

ROOT = Path(__file__).resolve().parents[1]
SWEEPS = ROOT / "sweeps"
PLATE = SWEEPS / "systems" / "plate-120x80.toml"

BASE = """
system = "plate.toml"
[[axes]]
path = "orbit.rate"
linspace = [0.5, 2.0, 3]
[[axes]]
path = "tethers.length"
linspace = [80.0, 150.0, 3]
"""
TABLE = """
[boundary]
path = "tethers.length"
bounds = [80.0, 150.0]
along = "orbit.rate"
"""


def write_spec(folder: Path, text: str) -> Path:
    shutil.copy(PLATE, folder / "plate.toml")
    spec = folder / "s.toml"
    spec.write_text(text)
    return spec


def isolated(system, path, bounds, **changes):
    for p, v in changes.items():
        system = system.replace(p.replace("__", "."), v)
    (c,) = [c for c in gs.boundary(system, path, bounds).crossings if c.refined]
    return c


# ---------------------------------------------------------------- reading the table
def test_shipped_rate_stiffness_spec_traces_through_its_map_rates():
    spec = load_sweep(SWEEPS / "rate-stiffness.toml")
    b = spec.boundary
    assert isinstance(b, BoundarySpec)
    assert (b.path, b.bounds, b.along, b.relative) == ("tethers.stiffness", (100.0, 1e6),
                                                       "orbit.rate", False)
    rate_axis = spec.axes[0]
    assert rate_axis.path == "orbit.rate" and len(rate_axis) == 31 and len(spec.axes[1]) == 33
    assert b.values == rate_axis.values and b.log
    assert spec.output["boundary"] == SWEEPS / "results" / "rate-stiffness-boundary.csv"


def test_table_with_its_own_values_and_options(tmp_path):
    spec = load_sweep(write_spec(tmp_path, BASE + """
[boundary]
path = "P1-tethers.length"
bounds = [0.5, 1.5]
relative = true
along = "masses.P1.mass"
logspace = [100.0, 400.0, 3]
samples = 5
rtol = 1e-10
overlay = false
"""))
    b = spec.boundary
    assert b.along == "masses.P1.mass" and b.log and b.relative and not b.overlay
    np.testing.assert_allclose(b.values, [100.0, 200.0, 400.0], rtol=1e-15)
    assert (b.samples, b.rtol) == (5, 1e-10)


@pytest.mark.parametrize("table, error, field", [
    ('[boundary]\npath = "tethers.length"\n', ConfigError, "bounds"),
    (TABLE + "colour = 1\n", ConfigError, "colour"),
    (TABLE.replace("[80.0, 150.0]", "[150.0, 80.0]"), ParameterError, "[boundary].bounds"),
    (TABLE.replace("[80.0, 150.0]", "[80.0]"), ConfigError, "[boundary].bounds"),
    (TABLE.replace("[80.0, 150.0]", '[80.0, "150"]'), ParameterError, "[boundary].bounds"),
    (TABLE.replace('path = "tethers.length"', 'path = "tethers.lenght"'), ParameterError,
     "[boundary].path"),
    (TABLE.replace('along = "orbit.rate"', 'along = "tethers.stiffness"'), ConfigError,
     "[boundary].along"),
    (TABLE.replace('along = "orbit.rate"', 'along = "tethers.length"'), ParameterError,
     "[boundary].along"),
    (TABLE.replace('along = "orbit.rate"', 'along = "orbit.rate"\nvalues = [1.0, true]'),
     ParameterError, "[boundary].values"),
    (TABLE.replace('along = "orbit.rate"', "values = [1.0]"), ConfigError, "[boundary].values"),
    (TABLE.replace('along = "orbit.rate"', 'along = "orbit.rate"\nlinspace = [1, 2, 3]\n'
                   "values = [1.0]"), ConfigError, "exactly one of"),
    (TABLE + "samples = 1\n", ParameterError, "[boundary].samples"),
    (TABLE + "rtol = 0.0\n", ParameterError, "[boundary].rtol"),
    (TABLE + 'relative = "yes"\n', ConfigError, "[boundary].relative"),
    (TABLE + "overlay = 1\n", ConfigError, "[boundary].overlay"),
    (TABLE.replace('path = "tethers.length"', 'path = "preset.width"'), ParameterError,
     "[boundary].path"),
])
def test_bad_tables_are_refused_at_load_naming_the_field(tmp_path, table, error, field):
    spec = write_spec(tmp_path, BASE + table)
    with pytest.raises(error) as info:
        load_sweep(spec)
    assert field in str(info.value)


@pytest.mark.parametrize("output, message", [
    ('boundary = "b.csv"', "expected a [boundary] table"),
    ('boundary = "../b.csv"', "inside the spec's folder"),
    ('csv = "x.csv"\nboundary = "x.csv"', "two outputs in one file"),
    ('boundary = "plate.toml"', "not an input"),
])
def test_boundary_output_follows_the_output_rules(tmp_path, output, message):
    table = "" if message.startswith("expected a [b") else TABLE
    spec = write_spec(tmp_path, BASE + table + "[output]\n" + output + "\n")
    with pytest.raises(ConfigError, match=message.replace("[", r"\[")):
        load_sweep(spec)


def test_spec_round_trips_unchanged(tmp_path):
    with_table = load_sweep(write_spec(tmp_path, BASE + TABLE))
    assert pickle.loads(pickle.dumps(with_table)) == with_table
    assert pickle.loads(pickle.dumps(with_table)).boundary == with_table.boundary
    for path in SWEEPS.glob("*.toml"):  # the other shipped specs: no table, as before
        spec = load_sweep(path)
        assert (spec.boundary is not None) == (path.name == "rate-stiffness.toml")
        assert pickle.loads(pickle.dumps(spec)) == spec
    a, b = load_sweep(SWEEPS / "rate-stiffness.toml"), load_sweep(SWEEPS / "rate-stiffness.toml")
    assert a == b and a.boundary == b.boundary


# ---------------------------------------------------------------- the command line
def test_cli_boundary_spec_csv_agrees_with_gs_boundary(tmp_path, capsys):
    spec = write_spec(tmp_path, BASE + TABLE.replace(
        'along = "orbit.rate"', 'along = "orbit.rate"\nlinspace = [0.5, 2.0, 7]')
        + '[output]\nboundary = "results/b.csv"\n')
    assert main(["boundary", str(spec)]) == 0
    out = capsys.readouterr().out
    assert "7 refined points" in out and "wrote" in out
    df = pd.read_csv(tmp_path / "results" / "b.csv")
    assert list(df.columns[:2]) == ["orbit.rate", "tethers.length"] and len(df) == 7
    plate = gs.load_system(PLATE)
    for i in (0, 3, 6):
        u = df["orbit.rate"].iloc[i]
        c = isolated(plate, "tethers.length", (80.0, 150.0), orbit__rate=u)
        assert abs(df["tethers.length"].iloc[i] - c.value) <= 1e-8 * c.value
    # -o writes elsewhere; the same table
    other = tmp_path / "other.csv"
    assert main(["boundary", str(spec), "-o", str(other)]) == 0
    pd.testing.assert_frame_equal(pd.read_csv(other), df)


def test_cli_boundary_of_the_shipped_spec_scales_with_the_rate_squared(tmp_path, capsys):
    folder = tmp_path / "sweeps"
    shutil.copytree(SWEEPS, folder)
    assert main(["boundary", str(folder / "rate-stiffness.toml")]) == 0
    df = pd.read_csv(folder / "results" / "rate-stiffness-boundary.csv")
    ok = df[df["status"] == "refined"]
    assert len(ok) >= 19 and (ok["mechanism"] == "divergence").all()
    # the rates below ~0.6 rad/s have their critical stiffness under the bounds' 100 N/m
    assert (df.loc[df["status"] == "none", "orbit.rate"] < ok["orbit.rate"].min()).all()
    ratio = ok["tethers.stiffness"] / ok["orbit.rate"] ** 2
    assert ratio.max() - ratio.min() <= 2e-8 * ratio.mean()
    plate = gs.load_system(PLATE)
    c = isolated(plate, "tethers.stiffness", (100.0, 1e6), orbit__rate=10.0)
    last = ok["tethers.stiffness"].iloc[-1]
    assert ok["orbit.rate"].iloc[-1] == 10.0 and abs(last - c.value) <= 1e-8 * c.value
    # the count of evaluations: every one charged to a row, well under a 31 x 33 grid's 1023
    printed = int(re.search(r"(\d+) evaluations", capsys.readouterr().out).group(1))
    assert df["evaluations"].sum() == printed <= 300


def test_cli_boundary_spec_without_table_or_with_system_flags_is_an_error(tmp_path, capsys):
    spec = write_spec(tmp_path, BASE)
    assert main(["boundary", str(spec)]) == 2
    assert "no [boundary] table" in capsys.readouterr().err
    spec = write_spec(tmp_path, BASE + TABLE)
    assert main(["boundary", str(spec), "--bounds", "1", "2"]) == 2
    assert "apply with --path" in capsys.readouterr().err


def test_sweep_with_a_boundary_table_writes_it_and_hands_it_to_the_chart(tmp_path,
                                                                        monkeypatch, capsys):
    import gyricstab.analysis.plotting as plotting

    seen = []

    def save_chart(df, axes, kind, path, modes=None, x=None, y=None, title=None,
                   boundaries=None, slow_orbits=None):
        seen.append((kind, boundaries))
        return Path(path)

    monkeypatch.setattr(plotting, "save_chart", save_chart)
    spec = write_spec(tmp_path, BASE + TABLE + '[output]\ncsv = "p.csv"\nchart = "m.png"\n'
                      'boundary = "b.csv"\n')
    assert main(["sweep", str(spec), "--workers", "1", "--quiet"]) == 0
    df = pd.read_csv(tmp_path / "b.csv")
    ((kind, boundaries),) = seen
    assert kind == "map" and len(boundaries) == 1
    np.testing.assert_allclose(boundaries[0]["tethers.length"], df["tethers.length"],
                               rtol=1e-15)
    plate = gs.load_system(PLATE)
    c = isolated(plate, "tethers.length", (80.0, 150.0), orbit__rate=2.0)
    assert abs(df["tethers.length"].iloc[-1] - c.value) <= 1e-8 * c.value


def test_preset_path_is_traced_through_the_preset(tmp_path):
    """``preset.tether_length`` rebuilds the plate from its parameters: the same critical
    length as ``tethers.length`` of the built system."""
    from gyricstab.analysis.boundaryspec import spec_boundary

    folder = tmp_path
    (folder / "s.toml").write_text("""
[preset]
length = 120.0
width = 80.0
[[axes]]
path = "preset.rate"
values = [0.5, 1.0]
[boundary]
path = "preset.tether_length"
bounds = [80.0, 150.0]
along = "preset.rate"
""")
    df = spec_boundary(load_sweep(folder / "s.toml"))
    for i, rate in enumerate((0.5, 1.0)):
        c = isolated(gs.plate_antenna(length=120.0, width=80.0, rate=rate), "tethers.length",
                     (80.0, 150.0))
        assert abs(df["preset.tether_length"].iloc[i] - c.value) <= 1e-8 * c.value
