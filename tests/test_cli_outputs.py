"""What the commands write, checked before any work (the hostile-input audit of
2026-12-15): no output over an input, into a directory or with a chart suffix that cannot be
drawn; no two specs of one run into one file, and every spec read before any runs; the
plot command given the wrong table; usage errors one line, exit status 2."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from gyricstab.cli import main

ROOT = Path(__file__).resolve().parents[1]
SYSTEM = ROOT / "sweeps" / "systems" / "plate-120x80.toml"
LOCI = ROOT / "sweeps" / "damping-loci.toml"


def _error(capsys, argv) -> str:
    """Run the command; it must refuse with one line on stderr and exit status 2."""
    try:
        status = main([str(a) for a in argv])
    except SystemExit as stop:  # a usage error, from argparse
        status = stop.code
    assert status == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


@pytest.fixture
def system(tmp_path) -> Path:
    path = tmp_path / "in.toml"
    shutil.copy(SYSTEM, path)
    return path


@pytest.mark.parametrize("argv", [
    ["simulate", "{in}", "--orbits", "0.01", "-o", "{in}"],
    ["boundary", "{in}", "--path", "tethers.length", "--bounds", "80", "150", "-o", "{in}"],
])
def test_an_output_over_the_input_is_refused_and_the_input_kept(capsys, system, argv):
    before = system.read_bytes()
    err = _error(capsys, [a.format(**{"in": system}) for a in argv])
    assert "expected a file that is not an input" in err
    assert system.read_bytes() == before


@pytest.mark.parametrize("argv, words", [
    (["simulate", "{in}", "--orbits", "0.01", "--chart", "x.xyz"], "--chart = x.xyz"),
    (["margins", "{in}", "--path", "orbit.rate", "--chart", "x.xyz"], "--chart = x.xyz"),
    (["simulate", "{in}", "--orbits", "0.01", "-o", "{dir}"], "not an existing directory"),
    (["boundary", "{in}", "--path", "tethers.length", "--bounds", "80", "150", "-o", "{dir}"],
     "not an existing directory"),
])
def test_an_output_that_cannot_be_written_is_refused_before_any_work(capsys, system, tmp_path,
                                                                     argv, words):
    (tmp_path / "d").mkdir()
    err = _error(capsys, [a.format(**{"in": system, "dir": tmp_path / "d"}) for a in argv])
    assert words in err


def test_an_output_in_a_new_folder_is_written_there(capsys, system, tmp_path):
    out = tmp_path / "new" / "deeper" / "sim.csv"
    assert main(["simulate", str(system), "--orbits", "0.01", "-o", str(out), "-q"]) == 0
    assert out.read_text().startswith("time_s,orbits,theta1,")


@pytest.fixture(scope="module")
def loci_tables(tmp_path_factory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("loci")
    out, modes = d / "loci.csv", d / "loci-modes.csv"
    assert main(["sweep", str(LOCI), "-o", str(out), "--modes", str(modes), "-q"]) == 0
    return out, modes


@pytest.mark.parametrize("which, extra, words", [
    ("points", ["-o", "m.xyz"], "-o chart = m.xyz: expected a chart file ending in"),
    ("points", ["-o", "m"], "-o chart = m: expected a chart file ending in"),
    ("points", ["--kind", "loci", "--modes", "{points}", "-o", "m.png"],
     "a points table, not a modes table"),
    ("modes", ["-o", "m.png"], "a modes table; plot draws the points table"),
])
def test_plot_refuses_the_wrong_table_or_chart_file(capsys, loci_tables, tmp_path, which,
                                                    extra, words):
    points, modes = loci_tables
    table = points if which == "points" else modes
    extra = [a.format(points=points) for a in extra]
    extra = [str(tmp_path / a) if a.startswith("m") else a for a in extra]
    err = _error(capsys, ["plot", table, "--x", "tethers.damping", *extra])
    assert words in err.replace(str(tmp_path) + "/", "")
    assert not list(tmp_path.iterdir())


def test_plot_refuses_a_log_axis_over_values_not_positive(capsys, loci_tables, tmp_path):
    import pandas as pd

    points, _ = loci_tables
    df = pd.read_csv(points)
    df.loc[0, "tethers.damping"] = 0.0
    shifted = tmp_path / "zero.csv"
    df.to_csv(shifted, index=False)
    err = _error(capsys, ["plot", shifted, "--x", "tethers.damping", "--y", "max_real_rad_s",
                          "--logx", "-o", tmp_path / "m.png"])
    assert "has values <= 0 (0): expected positive values for a log axis" in err


def _spec_copy(tmp_path: Path, name: str, csv: str) -> Path:
    text = LOCI.read_text().replace('"systems/', f'"{(ROOT / "sweeps" / "systems")}/')
    lines = [f'csv = "{csv}"' if line.startswith("csv") else line
             for line in text.splitlines()]
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


def test_two_specs_into_one_file_are_refused_before_either_runs(capsys, tmp_path):
    a = _spec_copy(tmp_path, "a.toml", "results/same.csv")
    b = _spec_copy(tmp_path, "b.toml", "results/same.csv")
    err = _error(capsys, ["sweep", a, b, "-q"])
    assert (f"b.toml [output].csv = {tmp_path / 'results' / 'same.csv'}: expected another file "
            f"than {a} [output].csv (two outputs in one file)") in err
    assert not (tmp_path / "results").exists()


def test_a_bad_second_spec_is_found_before_the_first_runs(capsys, tmp_path):
    a = _spec_copy(tmp_path, "a.toml", "results/a.csv")
    bad = tmp_path / "bad.toml"
    bad.write_text("not toml")
    err = _error(capsys, ["sweep", a, bad, "-q"])
    assert "bad.toml: not valid TOML" in err
    assert not (tmp_path / "results").exists()


@pytest.mark.parametrize("argv, words", [
    (["simulate", SYSTEM, "--orbits", "abc"], "argument --orbits: invalid float value: 'abc'"),
    (["plot", "x.csv", "--x", "a", "-o", "m.png", "--slow-orbits", "-5"],
     "'-5': expected a finite number of orbits >= 0"),
    (["sweep", LOCI, "-o", "{tmp}/x.csv", "--slow-orbits", "nan"],
     "'nan': expected a finite number of orbits"),
    (["sweep", LOCI, "-o", "{tmp}/x.csv", "--chunk-size", "0"],
     "chunk_size = 0: expected a positive integer"),
])
def test_a_usage_error_is_one_line_exit_2(capsys, tmp_path, argv, words):
    assert words in _error(capsys, [str(a).format(tmp=tmp_path) for a in argv])
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("argv, words", [
    (["boundary", SYSTEM], "a system file: give --path P --bounds LO HI"),
    (["boundary", ROOT / "sweeps" / "rate-stiffness.toml", "--path", "tethers.length",
      "--bounds", "1", "2"], "a sweep file: its [boundary] table is traced without --path"),
    (["simulate", SYSTEM, "--orbits", "0.01", "--perturb", "theta1=0.1", "--perturb",
      "theta1=0.2"], "expected each coordinate once (theta1 = 0.1 given before)"),
])
def test_the_wrong_kind_of_file_or_a_repeated_perturbation_is_named(capsys, argv, words):
    assert words in _error(capsys, argv)


@pytest.mark.parametrize("edit, words", [
    (lambda text: text[:-40], "has status '': expected one of"),
    (lambda text: text.replace(",asymptotically_stable,", ",banana,", 1),
     "row 1 has verdict 'banana': expected one of"),
])
def test_plot_refuses_a_table_cut_short_or_edited(capsys, loci_tables, tmp_path, edit, words):
    points, _ = loci_tables
    bad = tmp_path / "bad.csv"
    bad.write_text(edit(points.read_text()))
    err = _error(capsys, ["plot", bad, "--x", "tethers.damping", "-o", tmp_path / "m.png"])
    assert words in err and "(a file cut short or edited?)" in err
    assert not (tmp_path / "m.png").exists()
