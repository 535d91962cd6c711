"""Stability boundaries (gyricstab.analysis.boundary): critical values against independent
statements of them, mechanisms, bracketed and empty results, traced curves, counts.

* the 120 x 80 plate's critical tether length against a bisection on assess;
* the undamped 2-DOF gyroscopic stabilization boundary g^2 = (sqrt c1 + sqrt c2)^2;
* the rigid limit (very stiff tethers): the Lagrange boundaries k1 = k3 and k3 = 0, damped,
  and the DeBra-Delp curve (1 + 3 k1 + k1 k3)^2 = 16 k1 k3, undamped (damping destroys the
  region: then no crossing at all);
* a tether going slack against the geometry of the system without it.

The evaluation counts are deterministic (one evaluation: a model built and its spectra), so
the budgets of issue 13 are asserted: an isolated boundary point in at most 30, a traced
100-point boundary in at most 500.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gyricstab as gs
from gyricstab.analysis.boundary import (
    MECHANISMS,
    NO_EQUILIBRIUM,
    boundary_of,
    draw_boundary,
    nearest_crossings,
    parameter,
)
from gyricstab.errors import ParameterError

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "sweeps" / "systems"
J = np.array([[0.0, 1.0], [-1.0, 0.0]])


def plate():
    return gs.plate_antenna(length=120.0, width=80.0)


def verdict(system) -> str:
    return gs.assess(gs.linearize(system)).verdict


def bisect(is_left, lo, hi, rtol=1e-13):
    """The point where ``is_left`` turns from True to False, by bisection."""
    assert is_left(lo) and not is_left(hi)
    while hi - lo > rtol * abs(hi):
        mid = 0.5 * (lo + hi)
        if is_left(mid):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


# ---------------------------------------------------------------- the plate's critical length
def test_plate_critical_length_agrees_with_a_bisection_on_assess():
    s = plate()
    assert verdict(s.replace("tethers.length", 80.0)) == "unstable"
    assert verdict(s.replace("tethers.length", 150.0)) == "asymptotically_stable"
    res = gs.boundary(s, "tethers.length", (80.0, 150.0))
    (c,) = res.crossings
    ref = bisect(lambda L: verdict(s.replace("tethers.length", L)) == "unstable", 80.0, 150.0)
    assert abs(c.value - ref) <= 1e-8 * ref
    assert c.refined and c.status == "refined"
    lo, hi = c.bracket
    assert lo <= c.value <= hi and hi - lo <= 1e-8 * c.value
    assert lo <= ref + 1e-12 * ref and ref - 1e-12 * ref <= hi   # the bracket holds the step
    assert (c.mechanism, c.verdict_below, c.verdict_above) == (
        "divergence", "unstable", "asymptotically_stable")
    assert c.indicator == "stiffness_eigenvalue" and c.frequency == 0.0
    assert 90.15 < c.value < 90.17
    # the verdicts at the bracket's ends are the ones reported
    assert verdict(s.replace("tethers.length", lo)) == "unstable"
    assert verdict(s.replace("tethers.length", hi)) == "asymptotically_stable"
    assert res.evaluations <= 30 and res.evaluations == len(res.samples) + c.evaluations
    assert res.verdict is None and [v for _, v in res.samples][:2] == ["unstable"] * 2


def test_a_stiffness_eigenvalue_crossing_inside_the_unstable_region_is_no_crossing():
    # Between 80 and 81 m the stiffness index goes 2 -> 1 (unstable on both sides); between
    # 7.85 and 8.7 rad/s the first divergence (0 -> 1) is followed by two more (1 -> 2, ...)
    s = plate()
    lin80, lin81 = (gs.linearize(s.replace("tethers.length", L)) for L in (80.0, 81.0))
    assert gs.assess(lin80).inertia["stiffness"][2] == 2
    assert gs.assess(lin81).inertia["stiffness"][2] == 1
    res = gs.boundary(s, "tethers.length", (79.0, 90.0))
    assert res.crossings == () and res.verdict == "unstable"
    res = gs.boundary(s, "orbit.rate", (7.0, 8.7), samples=3)
    (c,) = res.crossings
    assert (c.mechanism, c.verdict_below, c.verdict_above) == (
        "divergence", "asymptotically_stable", "unstable")

    def smallest_stiffness(rate):  # kappa_min of K v = kappa M v, independently
        from scipy.linalg import eigh

        g = gs.linearize(s.replace("orbit.rate", rate)).to_gyric()
        return eigh(g.stiffness, g.mass, eigvals_only=True)[0]

    from scipy.optimize import brentq

    ref = brentq(smallest_stiffness, 7.85, 7.95, xtol=1e-14, rtol=1e-14)
    assert abs(c.value - ref) <= 1e-8 * ref
    assert res.evaluations <= 30


# ---------------------------------------------------------------- 2-DOF gyroscopic stabilization
@pytest.mark.parametrize("c1, c2", [(1.0, 4.0), (1.0, 2.0), (0.3, 5.0), (1e-3, 10.0)])
def test_two_dof_gyroscopic_stabilization_boundary(c1, c2):
    def family(g):
        return gs.GyricSystem(np.eye(2), g * J, np.zeros((2, 2)), np.diag([-c1, -c2]))

    g_star = math.sqrt(c1) + math.sqrt(c2)
    res = boundary_of(family, (0.3 * g_star, 3.0 * g_star), name="g", rtol=1e-12)
    (c,) = res.crossings
    assert abs(c.value - g_star) <= 1e-10 * g_star
    assert (c.mechanism, c.verdict_below, c.verdict_above) == (
        "krein_collision", "unstable", "stable")
    assert c.indicator == "discriminant"
    # the two modes meet at s^2 = -sqrt(c1 c2)
    assert c.frequency == pytest.approx((c1 * c2) ** 0.25, rel=1e-5)
    assert res.evaluations <= 30


def test_damping_makes_the_two_dof_system_unstable_throughout():
    def family(g):
        return gs.GyricSystem(np.eye(2), g * J, 0.01 * np.eye(2), np.diag([-1.0, -4.0]))

    res = boundary_of(family, (1.0, 9.0), name="g")
    assert res.crossings == () and res.verdict == "unstable"
    assert res.evaluations == len(res.samples) == 9
    assert "no crossing; unstable throughout" in str(res)


# ---------------------------------------------------------------- the rigid limit
@functools.lru_cache(None)
def _rigid_base(stiffness: float, damping: float):
    """A small plate with light end masses on stiff corner tethers, and the inertia its end
    masses add to the body's at equilibrium (which the body inertia does not change)."""
    s = gs.plate_antenna(length=20.0, width=16.0, mass=100.0, end_mass=10.0,
                         tether_length=16.0, stiffness=stiffness, damping=damping)
    eq = gs.equilibrium(s)
    return s, eq.system_inertia - s.body.inertia_matrix


def rigid(k1: float, k3: float, stiffness: float = 1e6, damping: float = 0.0):
    """The system whose inertia at equilibrium has the gravity-gradient parameters
    ``k1 = (I2 - I3)/I1``, ``k3 = (I2 - I1)/I3`` (I2 = 1e6 kg m^2)."""
    s, added = _rigid_base(stiffness, damping)
    I2 = 1e6
    I1 = I2 * (1.0 - k3) / (1.0 - k1 * k3)
    I3 = I2 - k1 * I1
    return s.replace("body.inertia", (np.diag([I1, I2, I3]) - added).tolist())


def test_the_rigid_family_has_the_asked_k1_k3():
    rep = gs.assess(gs.linearize(rigid(0.5, 0.3, damping=100.0)))
    assert rep.k1 == pytest.approx(0.5, rel=1e-12) and rep.k3 == pytest.approx(0.3, rel=1e-12)
    assert rep.verdict == "asymptotically_stable"      # inside the Lagrange region


def test_rigid_limit_lagrange_pitch_boundary_k1_equals_k3():
    errors = []
    for k in (1e5, 1e6, 1e7):
        res = boundary_of(lambda k3, k=k: rigid(0.5, k3, stiffness=k, damping=100.0),
                          (0.3, 0.7), name="k3", rtol=1e-12)
        (c,) = res.crossings
        assert (c.mechanism, c.mode, c.verdict_below, c.verdict_above) == (
            "divergence", "pitch", "asymptotically_stable", "unstable")
        assert res.evaluations <= 30
        errors.append(abs(c.value - 0.5))
    # the tethered model approaches the rigid boundary like 1/k
    assert errors[2] < 1e-8
    assert 8.0 < errors[0] / errors[1] < 12.0 and 8.0 < errors[1] / errors[2] < 12.0


def test_rigid_limit_lagrange_yaw_boundary_k3_zero():
    # exact for any stiffness: the tethers lead from the corners to the yaw axis and add no
    # yaw stiffness, so det K = 0 exactly where I1 = I2 (a sample falls on it: 0 is on the grid)
    for k in (1e5, 1e7):
        res = boundary_of(lambda k3, k=k: rigid(0.5, k3, stiffness=k, damping=100.0),
                          (-0.2, 0.2), name="k3")
        (c,) = res.crossings
        assert abs(c.value) < 1e-9
        assert (c.mechanism, c.mode, c.verdict_below, c.verdict_above) == (
            "divergence", "yaw", "unstable", "asymptotically_stable")
        assert res.evaluations <= 30


def debra_delp_k1(k3: float) -> float:
    """The DeBra-Delp boundary: the root near 0 of (1 + (3 + k3) k1)^2 = 16 k3 k1."""
    roots = np.roots([(3.0 + k3) ** 2, 2.0 * (3.0 + k3) - 16.0 * k3, 1.0])
    roots = roots[np.isreal(roots)].real
    return float(roots[(roots < 0) & (roots > -0.3)].max())


def test_rigid_limit_debra_delp_curve_traced_undamped():
    k3s = np.linspace(-0.9, -0.2, 100)
    df = boundary_of(lambda k1, k3: rigid(k1, k3), (-0.3, -0.002), name="k1",
                     along=("k3", k3s))
    assert len(df) == 100 and (df["status"] == "refined").all()
    assert (df["mechanism"] == "krein_collision").all()
    assert (df["verdict_below"] == "unstable").all() and (df["verdict_above"] == "stable").all()
    ref = np.array([debra_delp_k1(k3) for k3 in k3s])
    assert np.max(np.abs(df["k1"].to_numpy() - ref)) < 1e-7       # stiffness 1e6: O(1/k)
    assert df.attrs["evaluations"] <= 500
    assert df.attrs["evaluations"] == df["evaluations"].sum()
    # the first point costs a scan; the predictor makes the others cheap
    assert df["evaluations"].iloc[1:].mean() < 5.0


def test_rigid_limit_debra_delp_region_is_destroyed_by_damping():
    k3 = -0.5
    undamped = boundary_of(lambda k1: rigid(k1, k3), (-0.2, -0.005), name="k1")
    (c,) = undamped.crossings
    assert abs(c.value - debra_delp_k1(k3)) < 1e-7 and c.verdict_above == "stable"
    damped = boundary_of(lambda k1: rigid(k1, k3, damping=100.0), (-0.2, -0.005), name="k1")
    assert damped.crossings == () and damped.verdict == "unstable"


# ---------------------------------------------------------------- a tether goes slack
def test_a_tether_going_slack_is_equilibrium_lost_at_the_geometry_without_it():
    s = gs.load_system(SYSTEMS / "with-mass-tether.toml")
    pp = s.mass_tether
    res = gs.boundary(s, "tether_P1P2.length", (0.9 * pp.length, 1.1 * pp.length))
    shorter, longer = res.crossings
    assert (longer.mechanism, longer.mode, longer.verdict_below, longer.verdict_above) == (
        "equilibrium_lost", "tether P1-P2", "asymptotically_stable", NO_EQUILIBRIUM)
    assert longer.indicator == "min_tension" and longer.refined
    # the P1-P2 tether goes slack where its length is the masses' separation without it
    without = dataclasses.replace(s, tethers=tuple(t for t in s.tethers if t is not pp))
    eq = gs.equilibrium(without)
    gap = float(np.linalg.norm(eq.p1 - eq.p2))
    assert abs(longer.value - gap) <= 1e-8 * gap
    # shorter: it pulls the masses in until the body tethers go slack
    assert shorter.mechanism == "equilibrium_lost" and shorter.mode.startswith("tether body-P")
    assert shorter.verdict_below == NO_EQUILIBRIUM
    assert res.evaluations <= 30


def test_an_equilibrium_lost_by_a_jump_is_reported_bracketed():
    """Soft tethers of the 120 x 80 plate: below ~150 N/m every tether would have to push
    (slack), above it the masses hang kilometres out. The minimum tension jumps across the
    bracket, so the loss is bracketed, not refined, with the reason."""
    s = gs.load_system(SYSTEMS / "plate-120x80.toml")
    res = gs.boundary(s, "tethers.stiffness", (100.0, 300.0))
    (c,) = res.crossings
    assert not c.refined and c.status == "bracketed" and c.mechanism == "equilibrium_lost"
    lo, hi = c.bracket
    assert lo < hi and (hi - lo) < 1e-3 * hi
    with pytest.raises(gs.errors.SlackTetherError):
        gs.equilibrium(s.replace("tethers.stiffness", lo))
    assert verdict(s.replace("tethers.stiffness", hi)) == c.verdict_above == "unstable"
    assert c.verdict_below == NO_EQUILIBRIUM and "jumps" in c.note
    assert "bracketed" in str(res) and res.evaluations <= 30


def test_lengthened_tethers_hang_taut_from_a_start_inside_their_reach():
    """The light-mass plate's end masses start 20.6 m out, where its 75 m corner tethers are
    just taut. Lengthened to 80-150 m they were all slack at that start, and the solve found
    a balance of pushing tethers: a slack "equilibrium lost" at 90 m that is not there. The
    start is now moved out along its direction until the tethers are taut
    (core.eq53.taut_start): every length has its taut, unstable equilibrium."""
    s = gs.load_system(SYSTEMS / "light-masses.toml")
    res = gs.boundary(s, "tethers.length", (80.0, 150.0))
    assert res.crossings == () and "no crossing; unstable throughout" in str(res)
    eq = gs.equilibrium(s.replace("tethers.length", 90.0))
    assert eq.tensions.min() > 0 and 50.0 < eq.p1[2] < 60.0


# ---------------------------------------------------------------- traced curves
def test_traced_plate_boundary_100_points_within_500_evaluations():
    s = plate()
    ks = np.geomspace(5e3, 2e5, 100)
    df = gs.boundary(s, "tethers.length", (80.0, 150.0), along=("tethers.stiffness", ks))
    assert list(df.columns[:2]) == ["tethers.stiffness", "tethers.length"]
    assert len(df) == 100 and (df["status"] == "refined").all()
    assert (df["branch"] == 0).all() and (df["mechanism"] == "divergence").all()
    assert df.attrs["evaluations"] <= 500
    assert df.attrs["evaluations"] == df["evaluations"].sum()
    assert df.attrs["path"] == "tethers.length" and df.attrs["along"] == "tethers.stiffness"
    width = (df["hi"] - df["lo"]) / df["tethers.length"]
    assert (width <= 1e-8).all() and ((df["lo"] <= df["tethers.length"])
                                      & (df["tethers.length"] <= df["hi"])).all()
    for i in (0, 37, 99):  # each point is the isolated boundary at its stiffness
        one = gs.boundary(s.replace("tethers.stiffness", ks[i]), "tethers.length",
                          (80.0, 150.0))
        (c,) = one.crossings
        assert abs(c.value - df["tethers.length"].iloc[i]) <= 1e-8 * c.value


def test_traced_curve_csv_round_trip(tmp_path):
    import pandas as pd

    df = gs.boundary(plate(), "tethers.length", (80.0, 150.0),
                     along=("orbit.rate", np.linspace(0.5, 2.0, 5)))
    path = tmp_path / "b.csv"
    df.to_csv(path, index=False)
    back = pd.read_csv(path)
    assert list(back.columns) == list(df.columns)
    np.testing.assert_allclose(back["tethers.length"], df["tethers.length"], rtol=1e-15)
    # the critical length falls as the orbit rate grows
    assert np.all(np.diff(df["tethers.length"].to_numpy()) < 0)


def test_draw_boundary_on_a_given_axes_and_swapped():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    df = gs.boundary(plate(), "tethers.length", (80.0, 150.0),
                     along=("orbit.rate", np.linspace(0.5, 2.0, 5)))
    _, ax = plt.subplots()
    assert draw_boundary(df, ax) is ax
    (line,) = ax.lines
    np.testing.assert_array_equal(line.get_xdata(), df["orbit.rate"])
    np.testing.assert_array_equal(line.get_ydata(), df["tethers.length"])
    ax2 = draw_boundary(df, x="tethers.length", y="orbit.rate")
    np.testing.assert_array_equal(ax2.lines[0].get_xdata(), df["tethers.length"])
    assert ax2.get_xlabel() == "tethers.length"
    res = gs.boundary(plate(), "tethers.length", (80.0, 150.0))
    assert res.plot().get_xlabel() == "tethers.length"
    plt.close("all")


# ---------------------------------------------------------------- results and errors
def test_no_crossing_is_a_result_with_the_verdict_throughout():
    res = gs.boundary(plate(), "tethers.length", (100.0, 150.0), samples=5)
    assert res.crossings == () and res.verdict == "asymptotically_stable"
    assert res.evaluations == 5 and len(res.samples) == 5
    assert res.to_pandas().empty
    json.dumps(res.to_dict())


def test_result_tables_and_json():
    res = gs.boundary(plate(), "tethers.length", (80.0, 150.0))
    df = res.to_pandas()
    assert df.loc[0, "mechanism"] == "divergence" and df.loc[0, "status"] == "refined"
    doc = json.loads(json.dumps(res.to_dict()))
    assert doc["crossings"][0]["value"] == res.crossings[0].value
    assert doc["evaluations"] == res.evaluations
    assert set(MECHANISMS) == {"divergence", "flutter", "krein_collision", "equilibrium_lost"}


def test_errors_name_the_parameter():
    s = plate()
    with pytest.raises(ParameterError, match=re.escape("tethers.length = -1.0: expected lo")):
        gs.boundary(s, "tethers.length", (-1.0, 150.0))
    with pytest.raises(ParameterError, match=re.escape("tethers.foo")):
        gs.boundary(s, "tethers.foo", (1.0, 2.0))
    with pytest.raises(ParameterError, match="path"):
        gs.boundary(s, "nowhere.field", (1.0, 2.0))
    with pytest.raises(ParameterError, match=re.escape("tethers.attach")):
        gs.boundary(s, "tethers.attach", (1.0, 2.0))
    with pytest.raises(ParameterError, match=re.escape("bounds of orbit.rate")):
        gs.boundary(s, "orbit.rate", (2.0, 1.0))
    with pytest.raises(ParameterError, match=re.escape("masses.P1.mass = 0.0")):
        gs.boundary(s, "masses.P1.mass", (100.0, 200.0), along=("masses.P1.mass", [0.0]))
    with pytest.raises(ParameterError, match="samples"):
        gs.boundary(s, "orbit.rate", (1.0, 2.0), samples=1)
    mixed = gs.plate_antenna(tether_length=(300.0, 250.0))
    with pytest.raises(ParameterError, match="one common value"):
        gs.boundary(mixed, "tethers.length", (100.0, 400.0))
    # relative: a factor on each tether's own value
    res = gs.boundary(mixed, "tethers.length", (0.9, 1.1), relative=True, samples=3)
    assert res.relative and res.verdict is not None


def test_derived_parameters():
    s = gs.plate_antenna(tether_length=(300.0, 250.0))
    p = parameter(s, "P2-tethers.length")
    assert p.value == 250.0 and p.unit == "m" and not p.relative
    built = p.build(260.0)
    assert [t.length for t in built.tethers] == [300.0] * 4 + [260.0] * 4
    q = parameter(s, "body.I2", relative=True)
    assert q.base == s.body.inertia_matrix[1, 1]
    assert q.build(1.5).body.inertia_matrix[1, 1] == pytest.approx(1.5 * q.base)
    assert q.physical(1.5) == pytest.approx(1.5 * q.base)
    with pytest.raises(ParameterError, match=re.escape("P1-P2")):
        parameter(s, "tether_P1P2.length")


def test_nearest_crossings_stop_at_the_valid_range():
    s = plate()
    p = parameter(s, "body.I3", relative=True)    # a thin plate: I3 = I1 + I2 cannot grow
    below, above = nearest_crossings(p.build, name=p.name)
    assert above.bounds[1] == pytest.approx(1.0, abs=1e-6) and "valid only up to" in above.note
    I1, I2, I3 = s.body.inertia_matrix.diagonal()       # and not fall below I2 - I1
    assert below.bounds[0] == pytest.approx((I2 - I1) / I3, rel=1e-5)   # (its tolerance)


# ---------------------------------------------------------------- the command line
class _Run:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def _cli(*args):
    """``gyricstab ARGS`` in this process (the command line's own entry point)."""
    import contextlib
    import io

    from gyricstab.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return _Run(code, out.getvalue(), err.getvalue())


def test_the_subcommands_are_registered():
    r = subprocess.run([sys.executable, "-m", "gyricstab", "--help"], capture_output=True,
                       text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0 and "boundary" in r.stdout and "margins" in r.stdout


def test_cli_boundary_json_and_csv(tmp_path):
    out = tmp_path / "crossings.csv"
    r = _cli("boundary", str(SYSTEMS / "plate-120x80.toml"), "--path", "tethers.length",
             "--bounds", "80", "150", "--json", "-o", str(out))
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    (c,) = doc["crossings"]
    assert c["mechanism"] == "divergence" and 90.15 < c["value"] < 90.17
    assert out.read_text().splitlines()[0].startswith("value,lo,hi,status,mechanism")
    curve = tmp_path / "curve.csv"
    r = _cli("boundary", str(SYSTEMS / "plate-120x80.toml"), "--path", "tethers.length",
             "--bounds", "80", "150", "--along", "orbit.rate", "0.5", "2", "4", "-o",
             str(curve))
    assert r.returncode == 0, r.stderr
    assert "4 refined points" in r.stdout
    assert curve.read_text().splitlines()[0].startswith("orbit.rate,tethers.length,branch")
    r = _cli("boundary", str(SYSTEMS / "plate-120x80.toml"), "--path", "tethers.length",
             "--bounds", "-1", "150")
    assert r.returncode == 2 and "tethers.length = -1.0" in r.stderr


def test_cli_margins_json(tmp_path):
    chart = tmp_path / "m.png"
    r = _cli("margins", str(SYSTEMS / "plate-120x80.toml"), "--path", "orbit.rate",
             "--modes", "1", "--json", "--chart", str(chart))
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    (m,) = doc["margins"]
    assert m["parameter"] == "orbit.rate" and m["below"] is None
    assert m["above"]["mechanism"] == "divergence" and 7.9 < m["above"]["value"] < 7.91
    assert chart.stat().st_size > 0
    r = _cli("margins", str(SYSTEMS / "plate-120x80.toml"), "--path", "orbit.nothing")
    assert r.returncode == 2 and "orbit.nothing" in r.stderr


def test_points_next_to_the_slack_region_are_assessed_and_the_loss_bracketed():
    """Next to the slack region of the 120 x 80 plate (soft tethers, k < ~150 w_c^2) the end
    masses hang kilometres out: Eq. 54's mass matrix is badly scaled (moments of 1e9 kg m^2
    beside 200 kg) but positive definite, judged on its unit-diagonal form, so those values
    are unstable designs, not errors (they were refused as "not positive definite" by a test
    that mixed the units). The loss of equilibrium is bracketed with its reason (the tension
    jumps: not refined), and the divergence beyond is refined as everywhere."""
    s = gs.load_system(SYSTEMS / "plate-120x80.toml")
    res = gs.boundary(s, "tethers.stiffness", (100.0, 1e6))
    refined = [c for c in res.crossings if c.refined]
    assert [c.mechanism for c in refined] == ["divergence"]
    assert refined[0].verdict_above == "asymptotically_stable"
    lost = [c for c in res.crossings if c.mechanism == "equilibrium_lost"]
    assert len(lost) == 1 and not lost[0].refined
    assert (lost[0].verdict_below, lost[0].verdict_above) == ("no_equilibrium", "unstable")
    near = gs.linearize(s.replace("tethers.stiffness", lost[0].bracket[1]))
    assert np.abs(near.equilibrium.positions).max() > 4000.0  # [m]
    assert gs.assess(near).verdict == "unstable"
    assert res.evaluations <= 40
