"""Sweeps on eccentric orbits: every point through gs.floquet, in the sweep's own columns,
CSV, resume and executors (gyricstab.analysis.sweepfloquet)."""

from __future__ import annotations

import importlib
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from floquet_systems import near_rigid
from systems import asymmetric_system

import gyricstab as gs
from gyricstab import cli
from gyricstab.analysis.sweep import evaluate_chunk, sweep, sweep_plan
from gyricstab.analysis.sweepschema import COLUMNS, FLOQUET_COLUMNS
from gyricstab.errors import ParameterError
from gyricstab.model.spec import Axis

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "sweeps" / "systems"
PLATE = dict(length=120.0, width=80.0)
sweep_mod = importlib.import_module("gyricstab.analysis.sweep")


def test_an_eccentricity_sweep_is_gs_floquet_point_by_point():
    """The rows (continued in e along the axis, from the previous point's motion) equal a
    fresh gs.floquet at each point: the verdict, and the largest modulus within the
    accuracy both claim."""
    plate = gs.plate_antenna(**PLATE)
    es = [0.0, 0.02, 0.05]  # 0.05: two continuation steps from the previous point
    df = sweep(plate, {"orbit.eccentricity": es}, workers=1, progress=False)
    assert list(df.columns) == ["orbit.eccentricity", *COLUMNS]
    assert set(FLOQUET_COLUMNS) <= set(df.columns)
    for e, row in zip(es, df.itertuples(index=False), strict=True):
        r = gs.floquet(plate, eccentricity=e)
        assert row.status == "ok" and row.theorem == "floquet"
        assert row.verdict == row.floquet_verdict == r.verdict == "asymptotically_stable"
        k = int(np.argmax(np.abs(r.multipliers)))
        assert abs(row.max_multiplier_modulus - r.max_multiplier_modulus) <= 2 * r.accuracy[k]
        growth = math.log(r.max_multiplier_modulus) / r.period
        assert abs(row.max_real_rad_s - growth) <= 2 * r.accuracy[k] / r.period
        assert row.min_tension_N == pytest.approx(r.motion.tensions.min(), rel=1e-9)
        pitch = np.degrees(r.motion.q[:, 1].mean())
        assert row.attitude_pitch_deg == pytest.approx(pitch, abs=1e-6)
    # the pitch oscillation and its tension swing grow with e
    assert df["min_tension_N"].is_monotonic_decreasing


def test_at_zero_eccentricity_the_rows_are_the_circular_sweeps():
    """An e = 0 axis value goes through the Floquet analysis too: same verdicts as the
    circular sweep (Eq. 54), max Re of the exponents = max Re lambda, the same k1, k3; the
    slack point is a no_equilibrium row naming the slack tether."""
    axes = {"tethers.stiffness": [2e4, 100.0, 3e4]}
    plate = gs.plate_antenna(**PLATE)
    ref = sweep(plate, axes, workers=1, progress=False)
    df = sweep(plate, {"orbit.eccentricity": [0.0], **axes}, workers=1, progress=False)
    ok = ref["status"] == "ok"
    assert ok.tolist() == [True, False, True]
    assert df["verdict"][ok].tolist() == ref["verdict"][ok].tolist()
    T = 2 * math.pi / plate.orbit.mean_motion
    assert np.allclose(df["max_real_rad_s"][ok], ref["max_real_rad_s"][ok], rtol=0,
                       atol=1e-9 / T)
    assert np.allclose(df[["k1", "k3"]][ok], ref[["k1", "k3"]][ok], rtol=1e-9, atol=0)
    assert np.all(df["floquet_verdict"][ok] == df["verdict"][ok])
    slack = df.iloc[1]
    assert (slack["status"], slack["verdict"], slack["floquet_verdict"]) == (
        "no_equilibrium", "no_equilibrium", "")
    assert slack["message"].startswith("SlackTetherError:")
    assert math.isnan(slack["max_multiplier_modulus"])
    # a circular sweep's rows carry no Floquet values
    assert (ref["floquet_verdict"] == "").all() and ref["max_multiplier_modulus"].isna().all()


def test_the_square_antennas_drift_at_zero_eccentricity():
    ref = sweep(gs.plate_antenna(), {"orbit.rate": [1.0]}, workers=1, progress=False)
    df = sweep(gs.plate_antenna(), {"orbit.eccentricity": [0.0]}, workers=1, progress=False)
    assert df["verdict"][0] == ref["verdict"][0] == "drift"
    assert "pinned theta3" in df["message"][0]


def test_a_base_eccentric_system_and_its_statuses():
    """Any axis on an eccentric base system is a Floquet sweep; a tether that slackens on
    the periodic motion is a no_equilibrium row naming it."""
    base = asymmetric_system()
    df = sweep(base.replace("orbit.eccentricity", 0.02), {"orbit.eccentricity": [0.02, 0.08]},
               workers=1, progress=False)
    assert df["status"].tolist()[1] == "no_equilibrium"
    assert "goes slack" in df["message"][1] and df["verdict"][1] == "no_equilibrium"
    plan = sweep_plan(base.replace("orbit.eccentricity", 0.02), {"orbit.rate": [1.0]})
    res = evaluate_chunk(plan, 0, 1)
    assert res["columns"]["theorem"][0] == "floquet" and res["fallback"] == []


def test_an_eccentricity_outside_its_domain_is_refused_before_any_work(tmp_path, monkeypatch):
    def no_work(*args, **kwargs):
        raise AssertionError("a chunk was evaluated")

    monkeypatch.setattr(sweep_mod, "evaluate_floquet_chunk", no_work)
    plate = gs.plate_antenna(**PLATE)
    for system, axes, value in (
            (plate, {"orbit.eccentricity": [0.0, 1.0]}, 1.0),
            (plate.replace("orbit.eccentricity", 0.3),
             [Axis("orbit.eccentricity", [1.0, 4.0], scale=True)], 4.0)):
        with pytest.raises(ParameterError) as info:
            sweep(system, axes, workers=1, progress=False, path=tmp_path / "e.csv")
        assert info.value.value == value and "0 <= e < 1" in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_csv_resume_and_processes(tmp_path, monkeypatch):
    """The same CSV (read back equal), a resumed run equal to an uninterrupted one, and the
    chunks on two processes equal to one."""
    plate = gs.plate_antenna(**PLATE)
    axes = {"orbit.eccentricity": [0.01, 0.03]}
    one = sweep(plate, axes, workers=1, progress=False, chunk_size=1)
    path = tmp_path / "f.csv"
    calls = []
    real = sweep_mod.evaluate_floquet_chunk

    def interrupted(plan, start, stop, modes, point_system):
        calls.append(start)
        if start >= 1:
            raise KeyboardInterrupt
        return real(plan, start, stop, modes, point_system)

    monkeypatch.setattr(sweep_mod, "evaluate_floquet_chunk", interrupted)
    with pytest.raises(KeyboardInterrupt):
        sweep(plate, axes, workers=1, progress=False, chunk_size=1, path=path)
    assert calls == [0, 1] and not path.exists()
    monkeypatch.setattr(sweep_mod, "evaluate_floquet_chunk", real)
    resumed = sweep(plate, axes, workers=1, progress=False, chunk_size=1, path=path)
    pd.testing.assert_frame_equal(resumed, one, check_exact=True)
    pd.testing.assert_frame_equal(gs.read_sweep(path), one, check_exact=True)
    two = sweep(plate, axes, workers=2, progress=False, chunk_size=1)
    pd.testing.assert_frame_equal(two, one, check_exact=True)


@pytest.mark.slow
def test_a_folded_branch_is_a_folded_row():
    """Above k_p = 1/3 the small-amplitude branch folds (near e = 0.006 at k_p = 0.36,
    tests/test_periodic.py): continued along the e axis, the point past it is ``folded``."""
    df = sweep(near_rigid(0.36), {"orbit.eccentricity": [0.005, 0.01]}, workers=1,
               progress=False)
    assert df["status"].tolist() == ["ok", "folded"]
    assert df["verdict"][1] == "folded" and df["floquet_verdict"][1] == ""
    assert "folds" in df["message"][1]


def test_cli_sweeps_an_eccentric_spec(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(f'system = "{SYSTEMS / "plate-120x80.toml"}"\n'
                    '[[axes]]\npath = "orbit.eccentricity"\nvalues = [0.0, 0.05]\n')
    out = tmp_path / "o.csv"
    assert cli.main(["sweep", str(spec), "-o", str(out), "--quiet", "--workers", "1"]) == 0
    df = pd.read_csv(out)
    assert df["floquet_verdict"].tolist() == ["asymptotically_stable"] * 2
    assert (df["max_multiplier_modulus"] < 1).all()


# -- the rigid limit's (k_p, e) diagram from a sweep file -----------------------------------
RIGID = dict(length=120.0, width=80.0, end_mass=0.2, stand_off=50.0, stiffness=31.2,
             damping=0.0)


@pytest.mark.parametrize("kp", [0.05, 1.0 / 3.0, 0.9])
def test_the_pitch_ratio_preset_parameter_sets_the_systems_kp(kp):
    """k_p = (I1 - I3) / I2 of the system inertia at equilibrium (not the body's), k3 = 2/3,
    and the rigid pitch frequency sqrt(3 k_p) w_c of Eq. 54 (the near-rigid body)."""
    system = gs.plate_antenna(**RIGID, pitch_ratio=kp)
    eq = gs.equilibrium(system)
    I1, I2, I3 = np.diag(eq.system_inertia)
    assert abs((I1 - I3) / I2 - kp) < 1e-12 and abs((I2 - I1) / I3 - 2.0 / 3.0) < 1e-12
    assert np.diag(system.body.inertia_matrix)[1] == 1000.0 * 120.0**2 / 12.0  # B2 kept
    r = gs.assess(gs.linearize(system))
    pitch = [m.frequency for m in r.modes if m.label == "pitch" and m.frequency > 0]
    assert abs(pitch[0] / math.sqrt(3.0 * kp) - 1.0) < 1e-3


def test_the_pitch_ratio_refuses_what_the_body_cannot_take():
    with pytest.raises(ParameterError, match=r"pitch_ratio = 1\.2: expected 0 < k_p < 1"):
        gs.plate_antenna(**RIGID, pitch_ratio=1.2)
    # the default 200 kg end masses carry most of I1: no positive body moment gives 0.1
    with pytest.raises(ParameterError, match="lighten the end masses"):
        gs.plate_antenna(pitch_ratio=0.1)


def test_the_shipped_kp_eccentricity_spec_is_a_floquet_sweep():
    from gyricstab.analysis.sweepfloquet import is_eccentric
    from gyricstab.model.spec import load_sweep

    spec = load_sweep(ROOT / "sweeps" / "kp-eccentricity.toml")
    plan = sweep_plan(dict(spec.system), spec.axes, spec.mode)
    assert is_eccentric(plan) and plan.shape == (19, 10)
    assert spec.chunk_size % plan.shape[-1] == 0      # whole lines of e per chunk
    assert plan.columns == ["preset.pitch_ratio", "orbit.eccentricity"]


def test_a_pitch_ratio_line_across_the_first_tongue_is_the_planar_reference():
    """At e = 0.1 the planar reference's tongue is 0.0760 < k_p < 0.1049 (first order:
    1/12 -+ e/8 = 0.0708, 0.0958): the sweep through preset.pitch_ratio is stable outside,
    unstable inside with the reference's largest pitch multiplier."""
    from floquet_systems import pitch_multipliers, pitch_periodic

    df = sweep({"family": "plate_antenna", **RIGID}, {"orbit.eccentricity": [0.1],
               "preset.pitch_ratio": [0.07, 0.09, 0.11]}, workers=1, progress=False)
    assert df["verdict"].tolist() == ["stable", "unstable", "stable"]
    assert df["message"][1].startswith("the pitch multiplier")
    ref = np.abs(pitch_multipliers(0.09, 0.1, pitch_periodic(0.09, 0.1))).max()
    assert abs(df["max_multiplier_modulus"][1] / ref - 1.0) < 1e-3
    assert (abs(df["max_multiplier_modulus"][[0, 2]] - 1.0) < 1e-9).all()


def test_the_modes_table_of_a_floquet_sweep(tmp_path):
    """One row per exponent with Im >= 0: at e = 0 the circular sweep's modes (attitude
    labels, frequencies, growth rates), and the branches followed by MAC into e = 0.05."""
    plate = gs.plate_antenna(**PLATE)
    sweep(plate, {"orbit.eccentricity": [0.0, 0.05]}, workers=1, progress=False,
          path=tmp_path / "p.csv", modes_path=tmp_path / "m.csv")
    sweep(plate, {"orbit.rate": [1.0]}, workers=1, progress=False,
          path=tmp_path / "c.csv", modes_path=tmp_path / "cm.csv")
    m, c = pd.read_csv(tmp_path / "m.csv"), pd.read_csv(tmp_path / "cm.csv")
    m0 = m[m["point"] == 0].sort_values("frequency_rad_s")
    c = c.sort_values("frequency_rad_s")
    assert len(m0) == len(c) == 9
    # the attitude labels agree; a tether mode's is the Floquet report's (gs.linear_modes'
    # labelling, continued), which may name the other end mass of a mixed pair
    assert m0["label"].tolist()[:3] == c["label"].tolist()[:3] == ["yaw", "pitch", "roll"]
    assert all(lab[:2] in ("P1", "P2") for lab in m0["label"].tolist()[3:])
    assert np.allclose(m0["frequency_rad_s"], c["frequency_rad_s"], rtol=1e-9, atol=0)
    assert np.allclose(m0["growth_rate_rad_s"], c["growth_rate_rad_s"], rtol=0, atol=1e-10)
    m1 = m[m["point"] == 1]
    assert sorted(m1["branch"]) == sorted(m0["branch"])       # every mode continued
    assert dict(zip(m1["branch"], m1["label"], strict=True)) == \
        dict(zip(m0["branch"], m0["label"], strict=True))
