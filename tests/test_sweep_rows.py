"""What a sweep row says: its status (ok, no_equilibrium, precision_limited, error), one row
per failing point, the e-folding time in orbits, the frame's attrs and dtypes (issues 11,
14, 15)."""

from __future__ import annotations

import importlib
import math
import warnings
from pathlib import Path

import mpmath as mp
import numpy as np
import pandas as pd
import pytest

import gyricstab as gs
from gyricstab import cli
from gyricstab.analysis.sweep import (
    COLUMNS,
    PRECISION_RTOL,
    point_system,
    sweep,
    sweep_plan,
    sweep_summary,
)
from gyricstab.analysis.sweepschema import DTYPES, FORMAT_VERSION, UNITS
from gyricstab.errors import (
    ConvergenceError,
    EquilibriumError,
    OffSideError,
    ParameterError,
    SlackTetherError,
)
from gyricstab.model.spec import Axis, load_sweep
from gyricstab.model.status import STATUSES
from gyricstab.theory.stability import StabilityWarning

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "sweeps" / "systems"
sweep_mod = importlib.import_module("gyricstab.analysis.sweep")
PLATE = gs.plate_antenna(length=120.0, width=80.0)
EPS = np.finfo(float).eps


# -- no_equilibrium and error -------------------------------------------------------------
@pytest.fixture(scope="module")
def rate_stiffness():
    spec = load_sweep(ROOT / "sweeps" / "rate-stiffness.toml")
    return spec, sweep(spec.system, spec.axes, spec.mode, workers=1, progress=False)


def test_slack_tethers_of_the_shipped_spec_are_no_equilibrium_rows(rate_stiffness):
    """The shipped rate-stiffness map: every point whose equilibrium gs.equilibrium refuses
    (checked point by point) with a SlackTetherError, or with an OffSideError (soft tethers
    at a high rate: the only equilibrium found holds both end masses on one side), is a
    no_equilibrium row with the core's message, the slack ones naming the slack tethers;
    every other point has a verdict; none is an error."""
    spec, df = rate_stiffness
    plan = sweep_plan(spec.system, spec.axes, spec.mode)
    vals = plan.values(0, plan.n_points)
    refused = []
    for v in vals:
        try:
            gs.equilibrium(point_system(plan, v))
            refused.append(None)
        except (SlackTetherError, OffSideError) as err:
            refused.append(f"{type(err).__name__}: {' '.join(str(err).split())}")
    ne = df["status"] == "no_equilibrium"
    assert ne.tolist() == [m is not None for m in refused]
    assert 0 < ne.sum() < len(df)
    assert df["message"][ne].tolist() == [m for m in refused if m is not None]
    slack = df["message"].str.startswith("SlackTetherError", na=False)
    off = df["message"].str.startswith("OffSideError", na=False)
    assert (slack | off)[ne].all() and off.any()
    assert df["message"][slack].str.contains("body-P1#0 (T = -", regex=False).all()
    assert (df["verdict"][ne] == "no_equilibrium").all()
    assert df["max_real_rad_s"][ne].isna().all() and df["efold_orbits"][ne].isna().all()
    assert set(df["status"]) == {"ok", "no_equilibrium"}
    assert set(df["verdict"][~ne]) == {"asymptotically_stable", "unstable"}


def test_cli_summary_counts_verdicts_and_statuses_apart(rate_stiffness, tmp_path, capsys):
    _, df = rate_stiffness
    assert cli.main(["sweep", str(ROOT / "sweeps" / "rate-stiffness.toml"),
                     "-o", str(tmp_path / "rs.csv"), "--charts", str(tmp_path)]) == 0
    line = capsys.readouterr().out.splitlines()[0]
    n = df["verdict"].value_counts()
    assert line == (f"rate-stiffness: 1023 points (asymptotically_stable "
                    f"{n['asymptotically_stable']}, unstable {n['unstable']}; "
                    f"no equilibrium {n['no_equilibrium']})")
    assert "error" not in line


def test_summary_orders_verdicts_then_statuses():
    df = pd.DataFrame({"verdict": ["drift", "error", "stable", "unstable", "folded", "stable"],
                       "status": ["precision_limited", "error", "ok", "ok", "folded", "ok"]})
    assert sweep_summary(df) == ("stable 2, drift 1, unstable 1; precision limited 1, "
                                 "folded 1, error 1")


def test_a_real_failure_is_an_error_row_and_the_sweep_goes_on():
    """An extreme combination of in-range preset values (reliability.md: the Newton iteration
    diverges and LAPACK's SVD fails) is one row without a verdict; the points beside it are
    evaluated (here: slack tethers)."""
    base = {"mass": 1.681825615195344e-25, "end_mass": (20200304.535257615, 14024910.979946451),
            "stiffness": 1.0441716047497557e-06}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and no RuntimeWarning on the way
        df = sweep(base, {"preset.rate": [1.0, 16708.639037859677, 2.0]}, workers=1,
                   progress=False)
    assert df["status"][[0, 2]].tolist() == ["no_equilibrium"] * 2
    assert df["status"][1] in ("error", "no_equilibrium")  # error until the core says why
    assert df["verdict"][1] == df["status"][1] and df["message"][1]


def test_batched_equilibrium_failures_are_gs_equilibriums_errors(monkeypatch):
    """The batched solve is gs.equilibrium's own, its iteration limit included, so a point it
    does not solve is decided there, with no second solve one by one: a ConvergenceError
    (an error row) where it does not converge, here with the limit lowered to 2 iterations
    on both sides, a SlackTetherError (no_equilibrium) where it converges to slack
    tethers; each with gs.equilibrium's message for that point."""
    axes = {"orbit.rate": [0.5, 2.0], "tethers.stiffness": [100.0, 3e3, 3e4]}
    plan = sweep_plan(PLATE, axes)
    for limit, status in ((2, "error"), (sweep_mod._BATCH_ITER, "no_equilibrium")):
        monkeypatch.setattr(sweep_mod, "_BATCH_ITER", limit)
        df = sweep(PLATE, axes, workers=1, progress=False)
        assert df.attrs["fallback_rows"] == ()
        assert df["status"].tolist() == ["ok"] * 3 + [status] + ["ok"] * 2
        with pytest.raises(EquilibriumError if status == "no_equilibrium"
                           else ConvergenceError) as err:
            gs.equilibrium(point_system(plan, [2.0, 100.0]), max_iter=limit)
        assert df["message"][3] == f"{type(err.value).__name__}: " \
                                   f"{' '.join(str(err.value).split())}"
        assert df["verdict"][3] == status


def test_an_injected_failure_in_the_batch_is_one_error_row(monkeypatch):
    """Any exception inside the batched evaluation sends the chunk point by point; the point
    that fails there is one error row (type and message), every other row equals the clean
    batched run."""
    axes = {"orbit.rate": [0.5, 1.0, 2.0], "tethers.stiffness": [100.0, 3e3, 3e4]}
    clean = sweep(PLATE, axes, workers=1, progress=False)

    def broken(*args, **kwargs):
        raise np.linalg.LinAlgError("Eigenvalues did not converge")

    real_assess = sweep_mod.assess

    def failing_at_one_point(lin, *args, **kwargs):
        if lin.orbit_rate == 1.0 and lin.system.tethers[0].k == 3e3:
            raise np.linalg.LinAlgError("SVD did not converge (injected)")
        return real_assess(lin, *args, **kwargs)

    monkeypatch.setattr(sweep_mod, "classify_batch", broken)
    monkeypatch.setattr(sweep_mod, "assess", failing_at_one_point)
    df = sweep(PLATE, axes, workers=1, progress=False, chunk_size=6)
    assert df.attrs["fallback_rows"] == tuple(range(9))
    bad = 4  # (1.0, 3e3)
    assert (df["status"][bad], df["verdict"][bad]) == ("error", "error")
    assert df["message"][bad] == "LinAlgError: SVD did not converge (injected)"
    assert df.loc[bad, ["max_real_rad_s", "efold_orbits", "stiffness_zero"]].isna().all()
    rest = [i for i in range(9) if i != bad]
    _assert_rows_equal(df.iloc[rest], clean.iloc[rest])
    assert (clean["status"] == "ok").sum() == 7  # two slack rows among the rest


def test_a_chunk_evaluated_point_by_point_keeps_its_modes(tmp_path, monkeypatch):
    """When the batch fails, the points evaluated one by one still give their modes: the
    modes table equals the clean run's (frequencies and damping ratios to 1e-9 / 1e-6)."""
    axes = {"orbit.rate": [0.5, 2.0], "tethers.stiffness": [100.0, 3e4]}
    sweep(PLATE, axes, workers=1, progress=False, path=tmp_path / "a.csv",
          modes_path=tmp_path / "am.csv")
    monkeypatch.setattr(sweep_mod, "classify_batch",
                        lambda *a, **k: (_ for _ in ()).throw(FloatingPointError("x")))
    df = sweep(PLATE, axes, workers=1, progress=False, path=tmp_path / "b.csv",
               modes_path=tmp_path / "bm.csv")
    assert df.attrs["fallback_rows"] == (0, 1, 2, 3)
    clean, fell = gs.read_sweep(tmp_path / "am.csv"), gs.read_sweep(tmp_path / "bm.csv")
    assert len(fell) == len(clean) > 0
    assert fell["point"].tolist() == clean["point"].tolist()
    np.testing.assert_allclose(fell["frequency_rad_s"], clean["frequency_rad_s"], rtol=1e-9,
                               atol=1e-12)
    np.testing.assert_allclose(fell["damping_ratio"], clean["damping_ratio"], rtol=1e-6)


def _assert_rows_equal(a, b):
    for c in a.columns:
        if c in ("max_real_rad_s", "max_real_per_wc", "efold_orbits", "min_damping_ratio"):
            np.testing.assert_allclose(a[c], b[c], rtol=1e-6, err_msg=c)
        elif a[c].dtype == float:
            np.testing.assert_allclose(a[c], b[c], rtol=1e-12, atol=1e-12, err_msg=c)
        else:
            assert a[c].astype(object).tolist() == b[c].astype(object).tolist(), c


# -- precision_limited --------------------------------------------------------------------
def test_huge_tether_damping_is_precision_limited_and_the_estimate_holds():
    """Issue 11 item 4: with tethers.damping = 1e10 N s/m the largest real part comes out
    -1.97e-6 rad/s where 30-digit eigenvalues give -3.68e-10: the row keeps its verdict but
    says precision_limited, naming the damping.  The estimate eps (||Dm||_2 / w_c)^2 of the
    relative error is checked against 30-digit eigenvalues: it bounds the error at 1e6 and
    1e8 (within a factor 3) and is reached at 1e8; it is far below PRECISION_RTOL at the
    shipped damping."""
    damping = [200.0, 1e6, 1e8, 1e10]
    df = sweep(PLATE, {"tethers.damping": damping}, workers=1, progress=False)
    assert df["status"].tolist() == ["ok", "ok", "precision_limited", "precision_limited"]
    assert (df["verdict"] == "asymptotically_stable").all()
    assert df["message"][3].startswith("precision limited: damping rates up to 2.64e+08 w_c")
    mp.mp.dps = 30
    for row in (1, 2):
        lin = gs.linearize(PLATE.replace("tethers.damping", damping[row]))
        ev = mp.eig(mp.matrix(lin.state_matrix().tolist()), left=False, right=False)
        exact = max(float(mp.re(e)) for e in ev)
        err = abs(df["max_real_rad_s"][row] - exact) / abs(exact)
        est = EPS * (_damping_norm(lin) / lin.orbit_rate) ** 2
        assert err < 3 * est, (row, err, est)  # a bound ...
        if row == 2:
            assert err > est / 3, (row, err, est)  # ... that is reached: 0.2 % at 1e8
    assert EPS * _damping_norm(gs.linearize(PLATE)) ** 2 < 1e-9 * PRECISION_RTOL


def _damping_norm(lin):
    """||L^-1 D L^-T||_2 with M = L L^T, computed here."""
    Li = np.linalg.inv(np.linalg.cholesky(lin.mass))
    return np.linalg.norm(Li @ lin.damping @ Li.T, 2)


def test_an_orbit_rate_far_below_the_tether_rates_is_precision_limited():
    """Issue 11 item 4: the 120 x 80 plate at w_c = 1e-6 rad/s 'drifts' because three
    stiffness eigenvalues fall under the zero tolerance; the row says so."""
    df = sweep(PLATE, {"orbit.rate": [1e-6, 1.0]}, workers=1, progress=False)
    assert df["verdict"][0] == "drift" and df["stiffness_zero"][0] == 3
    assert df["status"].tolist() == ["precision_limited", "ok"]
    assert "3 stiffness eigenvalue(s) counted as zero" in df["message"][0]


def test_the_theorys_precision_flag_and_a_nan_damping_ratio_mark_the_row(monkeypatch):
    """classify_batch's "precision_limited" / "precision_note" (when the theory gives them)
    and a verdict with an undefined damping ratio make the row precision_limited."""
    real = sweep_mod.classify_batch

    def flagged(*args, **kwargs):
        out = real(*args, **kwargs)
        n = len(out["decided"])
        out["precision_limited"] = np.arange(n) == 0
        out["precision_note"] = np.array(["real part within resolution"] + [""] * (n - 1))
        out["min_damping_ratio"] = np.where(np.arange(n) == 2, np.nan,
                                            out["min_damping_ratio"])
        return out

    monkeypatch.setattr(sweep_mod, "classify_batch", flagged)
    df = sweep(PLATE, {"orbit.rate": [0.5, 1.0, 2.0]}, workers=1, progress=False)
    assert df["status"].tolist() == ["precision_limited", "ok", "precision_limited"]
    assert df["message"][0] == "precision limited: real part within resolution"
    assert df["message"][2] == "precision limited: min damping ratio undefined (NaN)"
    assert df["verdict"].tolist() == ["asymptotically_stable"] * 3


def test_assess_precision_flag_marks_a_fallback_row(monkeypatch):
    real = sweep_mod.assess

    class Flagged:
        def __init__(self, r):
            self._r = r
            self.precision_limited, self.precision_note = True, "K near singular"

        def __getattr__(self, name):
            return getattr(self._r, name)

    monkeypatch.setattr(sweep_mod, "classify_batch",
                        lambda *a, **k: (_ for _ in ()).throw(RuntimeError("x")))
    monkeypatch.setattr(sweep_mod, "assess", lambda lin: Flagged(real(lin)))
    df = sweep(PLATE, {"orbit.rate": [1.0]}, workers=1, progress=False)
    assert (df["status"][0], df["message"][0]) == ("precision_limited",
                                                   "precision limited: K near singular")


# -- e-folding time, attrs, dtypes --------------------------------------------------------
def test_efold_orbits_is_the_slowest_decay_in_orbit_periods(tmp_path):
    """efold_orbits = 1 / (-max Re) / (2 pi / w_c): finite for asymptotically stable rows,
    inf where nothing decays (the undamped stable and drifting rows), NaN without a
    verdict; through the CSV and back unchanged."""
    axes = {"orbit.rate": [0.5, 2.0], "tethers.stiffness": [100.0, 3e4]}
    df = pd.concat([sweep(s, axes, workers=1, progress=False, path=tmp_path / f"{k}.csv")
                    for k, s in enumerate((PLATE, PLATE.replace("tethers.damping", 0.0),
                                           gs.plate_antenna(damping=0.0)))],
                   ignore_index=True)
    ok = df["status"] == "ok"
    stable = ok & (df["verdict"] == "asymptotically_stable")
    period = 2 * np.pi / df["orbit.rate"]
    np.testing.assert_allclose(df["efold_orbits"][stable] * period[stable]
                               * -df["max_real_rad_s"][stable], 1.0, rtol=1e-12)
    assert set(df["verdict"][ok & ~stable]) == {"stable", "drift"}
    assert np.isinf(df["efold_orbits"][ok & ~stable]).all()
    assert df["efold_orbits"][~ok].isna().all() and (~ok).sum() > 0
    back = pd.concat([gs.read_sweep(tmp_path / f"{k}.csv") for k in range(3)],
                     ignore_index=True)
    pd.testing.assert_frame_equal(back, df, check_exact=True)


def test_attrs_and_dtypes_of_the_frame_and_of_read_sweep(tmp_path):
    system = gs.load_system(SYSTEMS / "leo-plate-120x80.toml")
    df = sweep(system, {"tethers.stiffness": [10.0, 1e3, 1e5]}, workers=1, progress=False,
               path=tmp_path / "p.csv", chunk_size=2)
    assert df.attrs["system"] == system.name
    assert df.attrs["w_c"] == system.orbit.mean_motion
    assert df.attrs["format_version"] == FORMAT_VERSION
    assert df.attrs["units"] == {"tethers.stiffness": "N/m", **UNITS}
    assert {c: str(df[c].dtype) for c in COLUMNS} == DTYPES
    back = gs.read_sweep(tmp_path / "p.csv")
    pd.testing.assert_frame_equal(back, df, check_exact=True)
    assert {c: str(back[c].dtype) for c in COLUMNS} == DTYPES
    assert back.attrs["units"] == df.attrs["units"]
    assert back.attrs["format_version"] == FORMAT_VERSION
    # the CSV does not hold the system's name; its rows give the orbit rate
    assert back.attrs["system"] is None
    assert back.attrs["w_c"] == pytest.approx(system.orbit.mean_motion, rel=1e-14)
    over_rate = sweep(PLATE, {"orbit.rate": [0.5, 2.0]}, workers=1, progress=False,
                      path=tmp_path / "r.csv")
    assert over_rate.attrs["units"]["orbit.rate"] == "rad/s"
    assert gs.read_sweep(tmp_path / "r.csv").attrs["w_c"] is None  # one per row


# -- every column against assess, on every shipped system ---------------------------------
def _reference(system):
    """A row computed one point at a time: gs.linearize, gs.assess, gs.equilibrium, and the
    scale of the mass-normalized damping and stiffness, computed here."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", StabilityWarning)
            lin = gs.linearize(system)
            r = gs.assess(lin)
    except EquilibriumError as err:
        return {"status": "no_equilibrium", "message": f"{type(err).__name__}: "
                                                       f"{' '.join(str(err).split())}"}
    eq = lin.equilibrium
    Li = np.linalg.inv(np.linalg.cholesky(lin.mass))
    w_c = lin.orbit_rate
    scale = EPS * (np.linalg.norm(Li @ lin.damping @ Li.T, 2) / w_c) ** 2
    zeros = r.inertia["stiffness"][1]
    tol = 900 * EPS * np.abs(np.linalg.eigvalsh(Li @ lin.stiffness @ Li.T)).max() / w_c ** 2
    limited = scale > PRECISION_RTOL or (zeros > 0 and tol > PRECISION_RTOL)
    zetas = [m.damping_ratio for m in r.modes if not math.isnan(m.damping_ratio)]
    return {
        "status": "precision_limited" if limited else "ok", "verdict": r.verdict,
        "theorem": r.theorem, "max_real_rad_s": r.max_real,
        "max_real_per_wc": r.max_real / w_c,
        "efold_orbits": (w_c / (2 * np.pi * -r.max_real)) if r.max_real < 0 else np.inf,
        "min_damping_ratio": min(zetas), "stiffness_negative": r.inertia["stiffness"][2],
        "stiffness_zero": zeros, "damping_pervasive": r.damping_pervasive,
        "min_tension_N": eq.min_tension, "k1": r.k1, "k3": r.k3,
        "attitude": eq.attitude_deg,
    }


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(p.stem for p in SYSTEMS.glob("*.toml")))
def test_rows_equal_assess_on_random_points_of_every_shipped_system(name):
    """Random points (seeded) around each shipped system: every column of each row, status
    and e-folding time included, against the one-point analysis."""
    system = gs.load_system(SYSTEMS / f"{name}.toml")
    rng = np.random.default_rng(sum(map(ord, name)))
    n = 4
    orbit = "orbit.rate" if system.orbit.rate is not None else "orbit.altitude"
    # and a last point with tethers 1e4 times softer: slack on the normalized systems
    axes = [Axis("tethers.stiffness", [*(10 ** rng.uniform(-1.5, 1.5, n)), 1e-4], scale=True),
            Axis(orbit, [*(10 ** rng.uniform(-0.3, 0.3, n)), 1.0], scale=True),
            Axis("tethers.damping", [*(10 ** rng.uniform(-1, 1, n)), 1.0], scale=True)]
    n += 1
    df = sweep(system, axes, "zip", workers=1, progress=False)
    # the rows with a verdict come from the batched path, not from assess itself
    assert not set(df.attrs["fallback_rows"]) & set(np.flatnonzero(df["status"] == "ok"))
    plan = sweep_plan(system, axes, "zip")
    seen = set()
    for i, v in enumerate(plan.values(0, n)):
        row, ref = df.iloc[i], _reference(point_system(plan, v))
        where = (name, i, row.to_dict())
        seen.add(ref["status"])
        assert row["status"] == ref["status"], where
        if ref["status"] == "no_equilibrium":
            assert row["message"] == ref["message"] and row["verdict"] == "no_equilibrium"
            continue
        assert row["message"] == "", where
        for c in ("verdict", "theorem", "stiffness_negative", "stiffness_zero"):
            assert row[c] == ref[c], (c, where)
        for c in ("max_real_rad_s", "max_real_per_wc", "efold_orbits", "min_damping_ratio"):
            assert row[c] == pytest.approx(ref[c], rel=1e-6, abs=1e-300), (c, where)
        for c in ("min_tension_N", "k1", "k3"):
            assert row[c] == pytest.approx(ref[c], rel=1e-12, abs=1e-300), (c, where)
        np.testing.assert_allclose([row[c] for c in ("attitude_roll_deg", "attitude_pitch_deg",
                                                     "attitude_yaw_deg")],
                                   ref["attitude"], rtol=1e-9, atol=1e-12)
        if not pd.isna(row["damping_pervasive"]):
            assert bool(row["damping_pervasive"]) is ref["damping_pervasive"], where
        else:
            assert row["verdict"] == "unstable", where
    assert "ok" in seen and seen <= set(STATUSES) - {"error", "folded"}
    if system.orbit.rate is not None and system.mass_tether is None:
        # (tethers.* leaves the P1-P2 tether alone: with one, it still holds the masses)
        assert df["status"].iloc[-1] == "no_equilibrium"


def test_no_row_status_outside_the_vocabulary():
    """A sweep over an error, a slack point and verdicts uses the statuses' words only."""
    df = sweep(PLATE, {"tethers.stiffness": [100.0, 3e4], "tethers.damping": [0.0, 1e10]},
               workers=1, progress=False)
    assert set(df["status"]) == {"no_equilibrium", "ok", "precision_limited"}
    assert set(df["status"]) <= set(STATUSES)


def test_the_modes_table_in_memory_equals_the_one_written(tmp_path):
    # issue 15: the modes table without a file, the same as the file's
    axes = {"orbit.rate": [0.5, 1.0, 2.0], "tethers.damping": [50.0, 400.0]}
    df, modes = sweep(PLATE, axes, workers=1, progress=False, modes=True, chunk_size=4)
    sweep(PLATE, axes, workers=1, progress=False, path=tmp_path / "p.csv",
          modes_path=tmp_path / "m.csv", chunk_size=4)
    written = gs.read_sweep(tmp_path / "m.csv")
    pd.testing.assert_frame_equal(modes.reset_index(drop=True), written, check_dtype=False)
    assert len(modes) == 9 * len(df) and set(modes["point"]) == set(range(len(df)))
    with pytest.raises(ParameterError, match="modes_path"):
        sweep(PLATE, axes, progress=False, modes=True, path=tmp_path / "q.csv")


def test_points_frame_is_the_typed_table_of_the_same_columns():
    """The sweep's frames are made typed from the chunk's arrays (points_frame): the same
    table, dtypes and attrs as converting the raw columns with typed_points, on a chunk with
    verdicts, a slack-tether row (missing counts, pervasiveness and numbers) and notes."""
    from gyricstab.analysis.sweep import evaluate_chunk
    from gyricstab.analysis.sweepschema import points_frame, table_attrs, typed_points

    system = gs.plate_antenna(length=120.0, width=80.0)
    plan = sweep_plan(system, {"tethers.stiffness": [2e4, 100.0, 3e4],
                               "tethers.damping": [0.0, 1e10]})
    res = evaluate_chunk(plan, 0, plan.n_points)
    cols = res["columns"]
    assert set(cols["status"]) >= {"ok", "no_equilibrium", "precision_limited"}
    vals = plan.values(0, plan.n_points)
    axes = {c: vals[:, j] for j, c in enumerate(plan.columns)}
    got = points_frame(axes, cols, system.name, system.orbit.mean_motion)
    want = typed_points(pd.DataFrame({**axes, **cols}), plan.columns)
    want.attrs.update(table_attrs(plan.columns, system.name, system.orbit.mean_motion))
    pd.testing.assert_frame_equal(got, want)
    assert got.attrs == want.attrs
    assert got["damping_pervasive"].isna().sum() == 2 and got["stiffness_zero"].isna().sum() == 2
