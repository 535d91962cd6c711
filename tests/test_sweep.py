"""Sweeps: verdicts against gs.assess, executors, resume, error rows, the CLI."""

from __future__ import annotations

import importlib
import math
import os
import re
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from systems import asymmetric_system, random_design

import gyricstab as gs
from gyricstab import cli
from gyricstab.analysis.sweep import (
    COLUMNS,
    MODE_COLUMNS,
    chunk_state_matrices,
    point_system,
    sweep,
    sweep_plan,
)
from gyricstab.errors import GyricstabError, ParameterError, SlackTetherError
from gyricstab.model.spec import Axis
from gyricstab.theory.spectral import sorted_eigenvalues
from gyricstab.theory.stability import StabilityWarning, assess

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "sweeps" / "systems"
sweep_mod = importlib.import_module("gyricstab.analysis.sweep")


def _assess_all(system, axes, mode):
    plan = sweep_plan(system, axes, mode)
    vals = plan.values(0, plan.n_points)
    out = []
    for v in vals:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                r = assess(gs.linearize(point_system(plan, v)))
            out.append((r.verdict, r.theorem, r.max_real))
        except GyricstabError as err:  # a slack tether: no equilibrium
            out.append(("no_equilibrium" if isinstance(err, gs.errors.EquilibriumError)
                        else "error", "", np.nan))
    return out


CASES = [
    ("plate-120x80", {"orbit.rate": np.geomspace(0.2, 8, 4),
                      "tethers.stiffness": np.geomspace(3e2, 1e6, 4)}, "grid"),
    ("reference-antenna", {"orbit.rate": [0.5, 2.0], "tethers[3].length": [250.0, 400.0]},
     "grid"),
    ("light-masses", {"body.mass": [100.0, 1000.0, 5000.0],
                      "masses.P1.mass": [1.0, 50.0, 500.0]}, "zip"),
    ("with-mass-tether", {"tether_P1P2.stiffness": [1e2, 1e6],
                          "tethers.damping": [0.0, 10.0, 1e3]}, "grid"),
    ("leo-plate-120x80", {"orbit.altitude": [300e3, 800e3], "tethers.EA": [1e4, 1e6]},
     "zip"),
    ({"length": 120.0, "width": 80.0}, {"preset.aspect_ratio": [0.5, 1.0, 2.0],
                                        "preset.stand_off": [60.0, 300.0]}, "grid"),
    ("plate-120x80", [Axis("tethers.stiffness", [0.01, 1.0, 100.0], scale=True),
                      Axis("masses.P2.mass", [10.0, 200.0])], "grid"),
    ({"length": 100.0, "width": 100.0}, [Axis("preset.end_mass", [0.5, 5.0], scale=True),
                                         Axis("orbit.rate", [0.5, 2.0])], "zip"),
    # undamped: stable by Kelvin-Tait-Chetaev (120 x 80), drift (square), batched too
    ({"length": 120.0, "width": 80.0, "damping": 0.0},
     {"orbit.rate": [0.5, 2.0], "preset.stiffness": [3e3, 3e4]}, "grid"),
    ({"length": 100.0, "width": 100.0, "damping": 0.0},
     {"orbit.rate": [0.5, 2.0], "preset.stiffness": [3e3, 3e4]}, "grid"),
]


@pytest.mark.parametrize("base, axes, mode", CASES)
def test_verdicts_agree_with_assess(base, axes, mode):
    system = gs.load_system(SYSTEMS / f"{base}.toml") if isinstance(base, str) else base
    df = sweep(system, axes, mode, workers=1, progress=False)
    ref = _assess_all(system, axes, mode)
    assert len(df) == len(ref)
    for i, (v, th, mr) in enumerate(ref):
        assert df["verdict"][i] == v, (i, df.iloc[i].to_dict())
        if v not in ("error", "no_equilibrium"):
            assert df["theorem"][i] == th
            assert df["status"][i] == "ok"
            assert df["max_real_rad_s"][i] == pytest.approx(mr, rel=1e-6, abs=1e-12 * abs(mr)
                                                            + 1e-300)


def _one_by_one(system):
    """Every result column of one point, from gs.linearize, gs.assess and gs.equilibrium.

    k1 and k3 are computed here from the equilibrium's principal moments about the orbital
    axes (the diagonal of the system inertia in F_O; in F_R itself for a nadir-aligned
    point), as StabilityReport defines them: k1 = (I2 - I3) / I1, k3 = (I2 - I1) / I3."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", StabilityWarning)
        lin = gs.linearize(system)
        r = assess(lin)
    eq = gs.equilibrium(system)
    I1, I2, I3 = eq.principal_moments
    zetas = [m.damping_ratio for m in r.modes if not math.isnan(m.damping_ratio)]
    return {
        "verdict": r.verdict, "theorem": r.theorem, "max_real_rad_s": r.max_real,
        "max_real_per_wc": r.max_real / system.orbit.mean_motion,
        "min_damping_ratio": min(zetas), "damping_pervasive": r.damping_pervasive,
        "stiffness_negative": r.inertia["stiffness"][2],
        "stiffness_zero": r.inertia["stiffness"][1], "min_tension_N": eq.min_tension,
        "k1": (I2 - I3) / I1, "k3": (I2 - I1) / I3, "report": r,
        "attitude_deg": eq.attitude_deg,
    }


#: Roll and yaw in the DeBra-Delp region (k1, k3 < 0: gyroscopically stabilized, one of the
#: two modes of negative Krein signature), pitch unstable (I3 > I1): an odd index, decided on
#: the batched path.
DEBRA_DELP_PITCH_UNSTABLE = gs.load_system(SYSTEMS / "light-masses.toml").replace(
    "body.inertia", [[1.0e6, 0, 0], [0, 0.9e6, 0], [0, 0, 1.02e6]])


#: Sweeps whose every point is decided by the batched path (checked by each test below).
BATCHED = [
    pytest.param(gs.plate_antenna(length=120.0, width=80.0),
                 {"orbit.rate": np.geomspace(0.3, 3.0, 4),
                  "tethers.stiffness": np.geomspace(3e3, 1e5, 3)}, id="plate-120x80"),
    pytest.param(gs.load_system(SYSTEMS / "reference-antenna.toml"),
                 {"orbit.rate": np.geomspace(0.3, 3.0, 3),
                  "tethers.stiffness": np.geomspace(3e3, 3e4, 3)}, id="reference-drift"),
    # the light-mass plate with I2 > I3 > I1: pitch alone unstable (odd index)
    pytest.param(gs.load_system(SYSTEMS / "light-masses.toml").replace(
        "body.inertia", [[533333.3, 0, 0], [0, 2.0e6, 0], [0, 0, 1733333.3]]),
        {"orbit.rate": [1.0, 2.0], "tethers.stiffness": [1e3, 2e3]}, id="odd-index"),
    pytest.param(DEBRA_DELP_PITCH_UNSTABLE, {"orbit.rate": [1.0, 2.0],
                                             "tethers.stiffness": [1e3, 2e3]}, id="debra-delp"),
    pytest.param(gs.load_system(SYSTEMS / "leo-plate-120x80.toml"),
                 {"orbit.altitude": [300e3, 800e3]}, id="leo-plate"),
    pytest.param(gs.plate_antenna(length=120.0, width=80.0, damping=0.0),
                 {"orbit.rate": [0.5, 2.0]}, id="undamped-stable"),
    pytest.param(gs.plate_antenna(damping=0.0), {"orbit.rate": [0.5, 2.0]},
                 id="undamped-drift"),
    # issue 11: asymmetric designs, whose equilibria are tilted at every point but the
    # nominal one (the asymmetric test system) or at all of them (a random design), and
    # stiff tethers in low orbit (strain down to 1e-10: the tensions resolved)
    pytest.param(asymmetric_system(), [Axis("tethers.stiffness", [0.6, 1.0, 1.5], scale=True),
                                       Axis("orbit.rate", [0.8, 1.0, 1.2])],
                 id="asymmetric-tilted"),
    pytest.param(random_design(4), [Axis("tethers.stiffness", [0.5, 1.0, 2.0], scale=True),
                                    Axis("orbit.rate", [1.0, 1.3])], id="random-tilted"),
    pytest.param(gs.plate_antenna(length=120.0, width=80.0, altitude=500e3, EA=1e5),
                 {"tethers.EA": [1e6, 1e7, 3e8]}, id="leo-stiff"),
]


@pytest.mark.parametrize(("system", "axes"), BATCHED)
def test_batched_rows_equal_assess_in_every_column(system, axes):
    """Every column of every row, against the one-by-one analysis of the same point; and
    every row was decided by the batched path (none went through the fallback to assess,
    which would make the comparison trivially true)."""
    df = sweep(system, axes, workers=1, progress=False)
    assert df.attrs["fallback_rows"] == ()
    plan = sweep_plan(system, axes)
    vals = plan.values(0, plan.n_points)
    assert len(df) == len(vals) > 0
    for i, v in enumerate(vals):
        row, ref = df.iloc[i], _one_by_one(point_system(plan, v))
        where = (i, row.to_dict())
        assert row["status"] == "ok" and row["message"] == "", where
        assert row["verdict"] == ref["verdict"], where
        assert row["theorem"] == ref["theorem"], where
        for c in ("max_real_rad_s", "max_real_per_wc", "min_damping_ratio"):
            assert row[c] == pytest.approx(ref[c], rel=1e-6, abs=1e-300), (c, where)
        for c in ("min_tension_N", "k1", "k3"):
            assert row[c] == pytest.approx(ref[c], rel=1e-12, abs=1e-300), (c, where)
        deg = [row[c] for c in ("attitude_roll_deg", "attitude_pitch_deg", "attitude_yaw_deg")]
        np.testing.assert_allclose(deg, ref["attitude_deg"], rtol=1e-9, atol=1e-12)
        assert row["stiffness_negative"] == ref["stiffness_negative"], where
        assert row["stiffness_zero"] == ref["stiffness_zero"], where
        if row["verdict"] == "unstable":
            # documented: empty on unstable rows decided on the batched path
            assert pd.isna(row["damping_pervasive"]), where
        else:
            assert row["damping_pervasive"] is not pd.NA, where
            assert bool(row["damping_pervasive"]) is ref["damping_pervasive"], where


def _first_point_undecided(monkeypatch):
    """The batched classifier leaves the first point it gets in each chunk undecided."""
    real = sweep_mod.classify_batch

    def first_undecided(*args, **kwargs):
        out = dict(real(*args, **kwargs))
        out["decided"] = np.array(out["decided"], dtype=bool)
        out["decided"][0] = False
        return out

    monkeypatch.setattr(sweep_mod, "classify_batch", first_undecided)


def test_fallback_rows_are_the_points_evaluated_one_by_one(monkeypatch):
    """df.attrs["fallback_rows"] names exactly the points _fallback evaluated (recorded here
    by the systems it was given), across chunks: here the first point the classifier gets in
    each chunk, which it is made to leave undecided; their rows equal the clean run's.  The
    soft tethers (3, 6: slack) are decided by the batched equilibrium itself, as
    no_equilibrium rows with gs.equilibrium's message; the weakly damped 1e6 N/m at
    w_c = 0.3 (it fell back once) is decided in the batch and equals assess."""
    plate = gs.plate_antenna(length=120.0, width=80.0)
    axes = {"orbit.rate": [0.3, 1.0, 3.0], "tethers.stiffness": [100.0, 3e3, 1e6]}
    clean = sweep(plate, axes, workers=1, chunk_size=4, progress=False)
    assert clean.attrs["fallback_rows"] == ()
    seen = []
    real = sweep_mod._fallback

    def recording(cols, i, system_at):
        s = system_at(i)
        seen.append((s.orbit.mean_motion, s.tethers[0].k))
        return real(cols, i, system_at)

    monkeypatch.setattr(sweep_mod, "_fallback", recording)
    _first_point_undecided(monkeypatch)
    df = sweep(plate, axes, workers=1, chunk_size=4, progress=False)
    rows = df.attrs["fallback_rows"]
    assert isinstance(rows, tuple) and all(isinstance(i, int) for i in rows)
    assert rows == (0, 4, 8)  # chunks (0-3), (4-7), (8); 3 and 6 have no equilibrium
    assert sorted(seen) == sorted(zip(df["orbit.rate"].iloc[list(rows)],
                                      df["tethers.stiffness"].iloc[list(rows)], strict=True))
    pd.testing.assert_frame_equal(df, clean, check_exact=False, rtol=1e-9)
    plan = sweep_plan(plate, axes)
    for i in (3, 6):
        assert df["status"][i] == "no_equilibrium"
        with pytest.raises(SlackTetherError) as err:
            gs.equilibrium(point_system(plan, plan.values(i, i + 1)[0]))
        assert df["message"][i] == f"SlackTetherError: {' '.join(str(err.value).split())}"
    assert df["verdict"][2] == _one_by_one(point_system(plan, [0.3, 1e6]))["verdict"]
    # the CSV schema does not change
    assert list(df.columns) == ["orbit.rate", "tethers.stiffness", *COLUMNS]


def test_fallback_rows_survive_an_interrupted_and_resumed_sweep(tmp_path, monkeypatch,
                                                                capsys):
    system = gs.plate_antenna(length=120.0, width=80.0)
    axes = {"orbit.rate": [0.3, 1.0, 3.0], "tethers.stiffness": [100.0, 3e3, 1e6]}
    _first_point_undecided(monkeypatch)
    fresh = sweep(system, axes, workers=1, chunk_size=2, progress=False,
                  path=tmp_path / "fresh.csv")
    assert fresh.attrs["fallback_rows"] == (0, 2, 4, 7, 8)  # 3 and 6: no equilibrium
    real = sweep_mod.evaluate_chunk
    calls = {"n": 0}

    def dying(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:  # chunks (0, 1), (2, 3) are written; (4, 5) is not
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(sweep_mod, "evaluate_chunk", dying)
    out = tmp_path / "out.csv"
    with pytest.raises(KeyboardInterrupt):
        sweep(system, axes, workers=1, chunk_size=2, progress=False, path=out)
    assert not out.exists()
    monkeypatch.setattr(sweep_mod, "evaluate_chunk", real)
    resumed = sweep(system, axes, workers=1, chunk_size=2, progress=False, path=out)
    assert "resuming" in capsys.readouterr().err
    assert resumed.attrs["fallback_rows"] == (0, 2, 4, 7, 8)
    assert out.read_text() == (tmp_path / "fresh.csv").read_text()
    # the resumed frame is read back from the file: the same frame, dtypes and all
    pd.testing.assert_frame_equal(resumed, fresh, check_exact=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fresh.csv", "out.csv"]


@pytest.mark.parametrize(("system", "axes", "krein"), [
    pytest.param(gs.plate_antenna(length=120.0, width=80.0),
                 {"orbit.rate": [0.5, 2.0], "tethers.stiffness": [3e3, 3e4]}, {1},
                 id="plate-120x80"),
    pytest.param(DEBRA_DELP_PITCH_UNSTABLE,
                 {"orbit.rate": [1.0, 2.0], "tethers.stiffness": [1e3, 2e3]}, {-1, 0, 1},
                 id="debra-delp"),
])
def test_modes_table_equals_the_modes_of_assess(tmp_path, system, axes, krein):
    """The modes table (frequency, growth rate, damping ratio, label, Krein signature) of
    batched points, mode by mode against StabilityReport.modes of the same point."""
    df = sweep(system, axes, workers=1, progress=False, path=tmp_path / "p.csv",
               modes_path=tmp_path / "m.csv")
    assert df.attrs["fallback_rows"] == ()
    table = pd.read_csv(tmp_path / "m.csv")
    plan = sweep_plan(system, axes)
    for point, v in enumerate(plan.values(0, plan.n_points)):
        rows = table[table["point"] == point]
        modes = _one_by_one(point_system(plan, v))["report"].modes
        assert len(rows) == len(modes) >= 9
        np.testing.assert_allclose(rows["frequency_rad_s"], [m.frequency for m in modes],
                                   rtol=1e-9, atol=1e-12)
        # a real eigenvalue has no Krein signature: None in the report, 0 in the table
        assert rows["krein"].tolist() == [0 if m.krein is None else m.krein for m in modes]
        assert [m.krein is None for m in modes] == [m.frequency == 0.0 for m in modes]
        np.testing.assert_allclose(rows["growth_rate_rad_s"],
                                   [m.growth_rate_dense for m in modes], rtol=1e-6)
        np.testing.assert_allclose(rows["damping_ratio"], [m.damping_ratio for m in modes],
                                   rtol=1e-6)
        # the end-mass modes of these symmetric systems move P1 and P2 equally, so which one
        # names the mode is rounding: compare the labels with P1 and P2 identified
        assert [re.sub("^P[12] ", "P ", x) for x in rows["label"]] == [
            re.sub("^P[12] ", "P ", m.label) for m in modes]
    assert set(table["krein"]) == krein


def test_columns_and_order():
    df = sweep(gs.plate_antenna(length=120.0, width=80.0),
               {"orbit.rate": [0.5, 1.0, 2.0], "body.mass": [500.0, 1000.0]}, progress=False)
    assert list(df.columns) == ["orbit.rate", "body.mass", *COLUMNS]
    assert df["orbit.rate"].tolist() == [0.5, 0.5, 1.0, 1.0, 2.0, 2.0]  # first axis slowest
    assert df["body.mass"].tolist() == [500.0, 1000.0] * 3
    ok = df[df.status == "ok"]
    assert (ok["max_real_per_wc"] * ok["orbit.rate"]).tolist() == pytest.approx(
        ok["max_real_rad_s"].tolist())
    assert (ok["min_tension_N"] > 0).all()


def test_error_points_are_rows():
    df = sweep(gs.plate_antenna(length=120.0, width=80.0),
               {"tethers.stiffness": [2e4, 100.0, 3e4]}, progress=False)
    assert df["status"].tolist() == ["ok", "no_equilibrium", "ok"]
    assert df["verdict"][1] == "no_equilibrium"
    assert df["message"][1].startswith("SlackTetherError: tether(s) body-P1#0")
    assert np.isnan(df["max_real_rad_s"][1])


def test_bad_values_raise_before_work():
    with pytest.raises(gs.errors.ParameterError, match=re.escape("tethers.stiffness = -1.0")):
        sweep(gs.plate_antenna(), {"tethers.stiffness": [1e4, -1.0]}, progress=False)
    with pytest.raises(gs.errors.ConfigError, match="equal lengths"):
        sweep(gs.plate_antenna(), {"orbit.rate": [1, 2], "body.mass": [1.0]},
              mode="zip")
    msg = re.escape("orbit.speed = 1.0: expected a field")
    with pytest.raises(gs.errors.ParameterError, match=msg):
        sweep(gs.plate_antenna(), {"orbit.speed": [1.0]})


def _grid():
    return {"orbit.rate": np.geomspace(0.3, 3, 6), "tethers.stiffness": np.geomspace(3e3, 1e6, 5)}


def test_serial_processes_dask_identical(tmp_path):
    from dask.distributed import Client, LocalCluster

    system = gs.load_system(SYSTEMS / "plate-120x80.toml")
    kw = dict(chunk_size=7, progress=False)
    sweep(system, _grid(), path=tmp_path / "a.csv", modes_path=tmp_path / "ma.csv",
          workers=1, **kw)
    sweep(system, _grid(), path=tmp_path / "b.csv", modes_path=tmp_path / "mb.csv",
          workers=2, **kw)
    with LocalCluster(n_workers=2, processes=False, threads_per_worker=1,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        sweep(system, _grid(), path=tmp_path / "c.csv", modes_path=tmp_path / "mc.csv",
              client=client, **kw)
    a, b, c = ((tmp_path / f"{n}.csv").read_text() for n in "abc")
    assert a == b == c
    ma, mb, mc = ((tmp_path / f"m{n}.csv").read_text() for n in "abc")
    assert ma == mb == mc
    assert a.count("\n") == 31
    # the chunk size does not change the numbers
    sweep(system, _grid(), path=tmp_path / "d.csv", workers=1, chunk_size=1000,
          progress=False)
    assert (tmp_path / "d.csv").read_text() == a


def test_modes_branches_tracked(tmp_path):
    system = gs.load_system(SYSTEMS / "plate-120x80.toml")
    d = tmp_path
    axes = {"tethers.damping": np.geomspace(1.0, 1e3, 12)}
    df = sweep(system, axes, path=d / "p.csv", modes_path=d / "m.csv", progress=False)
    assert df.attrs["fallback_rows"] == ()  # (a point through assess has no mode rows)
    m = pd.read_csv(d / "m.csv")
    assert set(m["point"]) == set(range(12))
    # every point has 9 oscillatory modes; each branch is one continuous curve
    assert m.groupby("point").size().tolist() == [9] * 12
    assert m["branch"].nunique() == 9
    f = m.pivot(index="point", columns="branch", values="frequency_per_wc").to_numpy()
    assert np.all(np.diff(f, axis=1) > 0)  # no crossing here: branch order = frequency order
    assert np.all(np.abs(np.diff(f, axis=0)) / f[1:] < 0.25)
    # the attitude branches keep their labels (the end-mass modes of this symmetric system
    # mix P1 and P2 equally, so their labels may swap)
    lab = m.pivot(index="point", columns="branch", values="label")
    assert [set(lab[b]) for b in lab.columns[:3]] == [{"yaw"}, {"pitch"}, {"roll"}]
    # the Krein signature of every mode, against assess at the same point
    plan = sweep_plan(system, axes)
    for point, v in enumerate(plan.values(0, plan.n_points)):
        report = assess(gs.linearize(point_system(plan, v)))
        rows = m[m["point"] == point].sort_values("frequency_rad_s")
        assert rows["krein"].tolist() == [mode.krein for mode in report.modes], point


SCRIPT = """
import sys, numpy as np, gyricstab as gs
from gyricstab.analysis.sweep import sweep
system = gs.load_system(sys.argv[1])
sweep(system, {{"orbit.rate": np.geomspace(0.3, 3, 12), "tethers.stiffness":
      np.geomspace(3e3, 1e6, 10)}}, path=sys.argv[2], modes_path=sys.argv[3],
      chunk_size=4, workers=1, progress=False)
"""


@pytest.mark.slow
def test_interrupt_and_resume(tmp_path):
    system_file = str(SYSTEMS / "plate-120x80.toml")
    full, fm = tmp_path / "full.csv", tmp_path / "full-m.csv"
    out, om = tmp_path / "out.csv", tmp_path / "out-m.csv"
    script = tmp_path / "run.py"
    script.write_text(SCRIPT.format())
    py = sys.executable
    subprocess.run([py, str(script), system_file, str(full), str(fm)], check=True)
    proc = subprocess.Popen([py, str(script), system_file, str(out), str(om)])
    meta = out.with_name("out.csv.partial.json")
    deadline = time.time() + 60
    import json

    while time.time() < deadline:
        try:
            if json.loads(meta.read_text())["chunks"] >= 3:
                break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not out.exists(), "the final file must not appear before the sweep completes"
    done = json.loads(meta.read_text())["chunks"]
    assert 3 <= done < 30
    r = subprocess.run([py, str(script), system_file, str(out), str(om)], check=True,
                       capture_output=True, text=True)
    assert "resuming" in r.stderr
    assert out.read_text() == full.read_text()
    assert om.read_text() == fm.read_text()
    df = pd.read_csv(out)
    assert len(df) == 120 and not df.duplicated(["orbit.rate", "tethers.stiffness"]).any()
    assert not meta.exists()


def _spec(tmp_path, body: str) -> Path:
    p = tmp_path / "spec.toml"
    p.write_text(f'system = "{SYSTEMS / "plate-120x80.toml"}"\n' + body)
    return p


@pytest.mark.parametrize("body, needle", [
    ('[[axes]]\npath = "tethers.stifness"\nvalues = [1.0]\n', "tethers.stifness"),
    ('[[axes]]\npath = "orbit.rate"\nvalues = []\n', "axes[orbit.rate].values"),
    ('[[axes]]\npath = "orbit.rate"\nvalues = [1.0, -2.0]\n', "orbit.rate = -2.0"),
    ('[[axes]]\npath = "orbit.rate"\nlinspace = [1.0, 2.0]\n', "linspace"),
    ('[[axes]]\npath = "orbit.rate"\nvalues = [1.0]\nspacing = 2\n', "unknown key 'spacing'"),
    ('[[axes]]\npath = "orbit.eccentricity"\nvalues = [0.0, 0.3, 1.2]\n',
     "orbit.eccentricity = 1.2: expected 0 <= e < 1"),
])
def test_bad_spec_exits_2(tmp_path, capsys, body, needle):
    spec = _spec(tmp_path, body)
    code = cli.main(["sweep", str(spec), "-o", str(tmp_path / "o.csv"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert needle in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_cli_sweep_and_plot(tmp_path):
    spec = _spec(tmp_path, '[[axes]]\npath = "orbit.rate"\nlogspace = [0.3, 3.0, 4]\n'
                 '[[axes]]\npath = "tethers.stiffness"\nlogspace = [3e3, 1e5, 3]\n')
    out, png = tmp_path / "o.csv", tmp_path / "o.png"
    r = subprocess.run([sys.executable, "-m", "gyricstab", "sweep", str(spec), "-o", str(out),
                        "--chart", str(png), "--workers", "1"], capture_output=True,
                       text=True, cwd=ROOT, env={**os.environ, "CI": "1"})
    assert r.returncode == 0, r.stderr
    assert "12 points" in r.stdout and str(out) in r.stdout
    assert r.stderr == ""  # quiet in CI: no progress bar
    assert len(pd.read_csv(out)) == 12 and png.stat().st_size > 0
    png2 = tmp_path / "p.png"
    assert cli.main(["plot", str(out), "--x", "orbit.rate", "--y", "tethers.stiffness",
                     "-o", str(png2)]) == 0
    assert png2.exists()
    assert cli.main(["plot", str(out), "--x", "orbit.rat", "-o", str(png2)]) == 2


def test_cli_runs_several_specs_and_refuses_one_output_for_them(tmp_path, capsys):
    specs = []
    for i, rate in enumerate((0.5, 2.0)):
        p = tmp_path / f"s{i}.toml"
        p.write_text(f'system = "{SYSTEMS / "plate-120x80.toml"}"\n'
                     f'[[axes]]\npath = "orbit.rate"\nvalues = [{rate}]\n'
                     f'[output]\ncsv = "s{i}.csv"\n')
        specs.append(str(p))
    assert cli.main(["sweep", *specs, "--quiet"]) == 0
    for i, rate in enumerate((0.5, 2.0)):
        assert pd.read_csv(tmp_path / f"s{i}.csv")["orbit.rate"].tolist() == [rate]
    assert cli.main(["sweep", *specs, "-o", str(tmp_path / "x.csv")]) == 2
    assert "--output names one file" in capsys.readouterr().err


# -- eccentric orbits: tests/test_floquet_sweep.py (the Floquet sweep) --------------------


# -- reading a sweep back ----------------------------------------------------------------
def test_read_sweep_gives_back_the_frame(tmp_path):
    """read_sweep(path) is the frame the sweep returned: same values, same dtypes, missing
    values where they were (Int64 counts on error rows, boolean damping_pervasive on the
    unstable rows decided on the batched path); the modes table with integer columns."""
    system = gs.load_system(SYSTEMS / "plate-120x80.toml")
    axes = {"tethers.stiffness": [100.0, 177.82794100389228, 316.2277660168379, 3e3],
            "tethers.damping": [0.0, 10.0]}
    df = sweep(system, axes, workers=1, progress=False, path=tmp_path / "p.csv",
               modes_path=tmp_path / "m.csv")
    # slack (error) rows, unstable rows decided batched (pervasiveness not needed), stable
    # rows with and without pervasive damping: every kind of missing and present value
    assert df["status"].tolist().count("no_equilibrium") == 2
    assert df["stiffness_negative"].isna().sum() == 2
    assert set(df["damping_pervasive"].astype(object).map(repr)) == {"<NA>", "True", "False"}
    assert ((df["verdict"] == "unstable") & df["damping_pervasive"].isna()).any()
    back = gs.read_sweep(tmp_path / "p.csv")
    pd.testing.assert_frame_equal(back, df, check_exact=True)
    assert str(back["stiffness_zero"].dtype) == "Int64"
    assert str(back["damping_pervasive"].dtype) == "boolean"
    modes = gs.read_sweep(tmp_path / "m.csv")
    assert len(modes) >= 9
    assert list(modes.columns) == [*axes, *MODE_COLUMNS]
    assert modes["point"].dtype == modes["krein"].dtype == np.int64
    assert modes["label"].map(type).eq(str).all()
    pd.testing.assert_frame_equal(modes, pd.read_csv(tmp_path / "m.csv"), check_exact=True)


def test_read_sweep_refuses_what_is_not_a_sweep_table(tmp_path, capsys):
    bad = tmp_path / "x.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(gs.errors.ConfigError, match=r"x.csv: not a sweep table: no column"):
        gs.read_sweep(bad)
    with pytest.raises(gs.errors.ConfigError, match="no such file"):
        gs.read_sweep(tmp_path / "missing.csv")
    garbled = tmp_path / "g.csv"
    garbled.write_text("orbit.rate," + ",".join(COLUMNS) + "\n1.0,ok,,fast" + "," * 10 + "\n")
    with pytest.raises(gs.errors.ConfigError, match=r"g.csv: not a sweep table \(ValueError"):
        gs.read_sweep(garbled)
    assert cli.main(["plot", str(bad), "--x", "a", "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "not a sweep table" in err and err.count("\n") == 1


# -- the benchmark's matrices ------------------------------------------------------------
def test_chunk_state_matrices_are_those_of_the_points():
    """The state matrices the benchmark times are those of the points' linear models: their
    eigenvalues are gs.linearize(point).eigenvalues() (mass normalization is a similarity);
    a point without an equilibrium has none."""
    system = gs.plate_antenna(length=120.0, width=80.0)
    axes = {"orbit.rate": [0.5, 2.0], "tethers.stiffness": [100.0, 3e3, 3e4]}
    plan = sweep_plan(system, axes)
    A = chunk_state_matrices(plan, 0, plan.n_points)
    vals = plan.values(0, plan.n_points)
    solved = []
    for v in vals:
        try:
            solved.append(gs.linearize(point_system(plan, v)))
        except GyricstabError:
            pass
    assert 0 < len(solved) == A.shape[0] < len(vals)
    for a, lin in zip(A, solved, strict=True):
        lam = sorted_eigenvalues(np.linalg.eigvals(a))  # the order of eigenvalues()
        ref = lin.eigenvalues()
        np.testing.assert_allclose(lam, ref, rtol=0,
                                   atol=1e-9 * np.abs(ref).max())


@pytest.mark.parametrize(("base", "axes"), [
    pytest.param({"length": 120.0, "width": 80.0, "end_mass": [100.0, 300.0],
                  "tether_length": [50.0, 200.0],
                  "mass_tether": {"stiffness": 1e3, "length": 250.0}},
                 {"preset.aspect_ratio": [0.3, 1.0, 2.5], "preset.end_mass": [1.0, 500.0],
                  "preset.attach_fraction": [0.05, 1.0], "preset.damping": [0.0, 300.0]},
                 id="rate-P1P2"),
    pytest.param({"length": 120.0, "width": 80.0, "altitude": 5e5, "EA": 1e5},
                 {"preset.altitude": [3e5, 2e6], "preset.EA": [1e3, 1e7],
                  "preset.tether_length": [20.0, 600.0], "preset.mass": [10.0, 1e4]},
                 id="leo-EA"),
    pytest.param({"EA": 1e5},  # extremes: k = EA / l beyond range, slack, tiny stand-offs
                 {"preset.EA": [1e3, 1e29, 1e30], "preset.tether_length": [1e-3, 1.0, 300.0],
                  "preset.attach_fraction": [0.01, 0.5, 1.0]},
                 id="extremes"),
])
def test_preset_sweep_arrays_equal_the_systems_built_per_point(monkeypatch, base, axes):
    """A preset sweep's arrays come from plate_antenna's formulas over the chunk, not from a
    system built per point: every array and starting guess of each point is bitwise that of
    the system point_system builds, and the frame is exactly the one built point by point
    (the points outside the formulas' safe range, here k = EA / l beyond 1e30, are built and
    give their error row)."""
    from gyricstab.core.arrays import SystemArrays

    plan = sweep_plan(base, axes)
    vals = plan.values(0, plan.n_points)
    assert sweep_mod._preset_batched(plan)
    arrays, guess, good = sweep_mod._preset_arrays(plan, vals)
    assert good.sum() >= plan.n_points * 2 // 3
    for i in np.flatnonzero(good):
        s = point_system(plan, vals[i])
        ref = SystemArrays.from_system(s)
        for f in sweep_mod._ARRAY_FIELDS:
            assert np.array_equal(np.asarray(getattr(arrays, f))[i], getattr(ref, f)), (i, f)
        assert np.array_equal(guess[i], [s.p1.position, s.p2.position])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        batched = sweep(base, axes, workers=1, progress=False)
        monkeypatch.setattr(sweep_mod, "_preset_batched", lambda plan: False)
        built = sweep(base, axes, workers=1, progress=False)
    pd.testing.assert_frame_equal(batched, built, check_exact=True)
    assert batched.attrs["fallback_rows"] == built.attrs["fallback_rows"]
    if not good.all():  # the extremes: the 6 points of k = EA / l > 1e30 are error rows
        assert (~good).sum() == 6 and set(batched["status"][~good]) == {"error"}


@pytest.mark.parametrize(("base", "axes"), [
    ({"length": 120.0}, {"preset.damping": [1.0, -1.0]}),
    ({}, {"preset.mass": [1.0, 0.0]}),
    ({}, {"preset.aspect_ratio": [1.0, 1e40]}),
    ({"EA": 1e29}, {"preset.tether_length": [300.0, 1e-3]}),  # k = EA / l > 1e30
    ({}, {"preset.tether_length": [300.0, 1e31]}),
])
def test_preset_values_are_checked_as_before_without_a_build_each(monkeypatch, base, axes):
    """The preset values the array formulas surely accept are checked without building
    their system; a bad one still gives the very error the build gives."""
    with pytest.raises(ParameterError) as fast:
        sweep_plan(base, axes)
    safe = sweep_mod._preset_safe_values(sweep_plan(base, axes, check_values=False))
    assert safe is not None and safe[0].tolist()[0] and not safe[0].tolist()[-1]
    monkeypatch.setattr(sweep_mod, "_preset_safe_values", lambda plan: None)
    with pytest.raises(ParameterError) as built:
        sweep_plan(base, axes)
    assert str(fast.value) == str(built.value)


@pytest.mark.parametrize(("base", "axes"), [
    (gs.plate_antenna(length=120.0, width=80.0), {"tethers.damping": [1.0, -1.0]}),
    (gs.plate_antenna(EA=1e5), {"tethers.length": [300.0, 1e-30]}),  # k = EA / l > 1e30
    (gs.plate_antenna(), {"orbit.rate": [1.0, 1e-320]}),  # an infinite period
    (gs.plate_antenna(), [Axis("tethers.stiffness", [2.0, -1.0], scale=True)]),
    (gs.plate_antenna(), {"masses.P1.mass": [3.0, 0.0]}),
])
def test_fast_plan_values_are_checked_as_before_without_a_build_each(monkeypatch, base,
                                                                      axes):
    """The values of a fast plan that system.replace surely accepts are checked without a
    system built each; a bad one still gives the very error the build gives."""
    with pytest.raises(ParameterError) as fast:
        sweep_plan(base, axes)
    safe = sweep_mod._fast_safe_values(sweep_plan(base, axes, check_values=False))
    assert safe[0].tolist() == [True, False]
    monkeypatch.setattr(sweep_mod, "_fast_safe_values",
                        lambda plan: [np.zeros(len(a), dtype=bool) for a in plan.axes])
    with pytest.raises(ParameterError) as built:
        sweep_plan(base, axes)
    assert str(fast.value) == str(built.value)


@pytest.mark.filterwarnings("ignore::gyricstab.errors.PathMeaningWarning")
def test_points_that_differ_in_damping_share_one_equilibrium_bit_for_bit(monkeypatch):
    """A damping axis: one equilibrium and one M, G, K + C + g per group of points that
    differ in their damping only (the static balance has no damping in it), each point its
    own D.  The frame is the one computed point by point, to the bit; on a tilted
    (asymmetric) design and with a P1-P2 tether too."""
    import pandas as pd
    from systems import random_design

    from gyricstab.analysis import sweep as sweep_module

    solved = []
    real = sweep_module._equilibria

    def counting(batch):
        solved.append(len(batch.ok))
        return real(batch)

    cases = [
        (gs.load_system(SYSTEMS / "plate-120x80.toml"),
         {"orbit.rate": [0.5, 1.0, 2.0], "tethers.damping": [0.0, 5.0, 50.0, 5e3]}),
        (gs.load_system(SYSTEMS / "with-mass-tether.toml"),
         {"tether_P1P2.damping": [1.0, 10.0, 100.0], "tethers.stiffness": [1e2, 2e4]}),
        (random_design(3), {"tethers.damping": [1.0, 10.0, 100.0]}),
    ]
    for system, axes in cases:
        solved.clear()
        monkeypatch.setattr(sweep_module, "_equilibria", counting)
        grouped = sweep(system, axes, workers=1, progress=False)
        n_static = len(grouped) // len(next(v for k, v in axes.items() if "damping" in k))
        assert sum(solved) == n_static               # one solve per group
        monkeypatch.setattr(sweep_module, "_static_groups", lambda batch: None)
        alone = sweep(system, axes, workers=1, progress=False)
        monkeypatch.undo()
        pd.testing.assert_frame_equal(grouped, alone, check_exact=True)
        assert grouped.attrs["fallback_rows"] == alone.attrs["fallback_rows"] == ()


def test_the_grouping_compares_every_per_point_array():
    """The damping groups compare every per-point field of SystemArrays but the damping: a
    field added to SystemArrays must be added to the sweep's list, or points that differ in
    it would share an equilibrium."""
    import dataclasses

    from gyricstab.analysis import sweep as sweep_module
    from gyricstab.core.arrays import SystemArrays

    structural = {"tether_mass", "has_pp", "order", "names"}  # the same for the whole batch
    fields = {f.name for f in dataclasses.fields(SystemArrays)} - structural
    assert set(sweep_module._ARRAY_FIELDS) == fields
    assert set(sweep_module._STATIC_FIELDS) == fields - {"d", "pp_d"}
