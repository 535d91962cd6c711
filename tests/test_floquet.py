"""Floquet stability of the periodic motion (gyricstab.analysis.floquet).

* At e = 0 the monodromy is exp(A T): the multipliers are exp(lambda T) of the Eq. 54
  eigenvalues (gs.linearize, an independent linearization) to 1e-9, labels and exponents
  included.
* The Magnus monodromy agrees with the independent reference (DOP853 on the combined system
  with the analytic Jacobian at every stage, no interpolation); its checks hold; an
  implicit integrator's numerical damping is caught by the checks and downgrades the verdict.
* The rigid limit: the tongues of planar pitch on an elliptic orbit at k_p = 1/12 (first-order
  edges 1/12 +- e/8) and 3/4 (width of order e^3), pitch decoupled from roll and yaw, the
  plate converging to the rigid values like 1/k.
* The nonlinear equations confirm the least stable exponent (growth per orbit, 2 %).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from floquet_systems import (
    inertia_ratio,
    near_rigid,
    pitch_multipliers,
    pitch_periodic,
    pitch_trace,
)
from scipy.optimize import brentq

import gyricstab as gs
from gyricstab.analysis.floquet import floquet_point
from gyricstab.analysis.linmodes import linear_modes
from gyricstab.analysis.periodic import periodic_motion
from gyricstab.cli import main
from gyricstab.core.eq54 import STATE_NAMES
from gyricstab.core.kinematics import coordinates_from_states

PLATE = dict(length=120.0, width=80.0)
IN_PLANE = [1, 3, 5, 6, 8, 10, 12, 14, 15, 17]      # w2, p_x', p_z', theta2, p_x, p_z
OUT_OF_PLANE = [0, 2, 4, 7, 9, 11, 13, 16]         # w1, w3, p_y', theta1, theta3, p_y


def _pitch(report):
    return np.array([mu for mu, lab in zip(report.multipliers, report.labels, strict=True)
                     if lab == "pitch"])


def _match(a, b):
    """max over a of the distance to the nearest of b."""
    return float(np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :]).min(axis=1).max())


# -- the circular orbit ------------------------------------------------------------------------
def test_circular_multipliers_are_exp_lambda_T():
    plate = gs.plate_antenna(**PLATE)
    r = gs.floquet(plate)
    T = plate.orbit.period
    modes = linear_modes(plate)
    exact = {}
    for m in modes:
        exact.setdefault(m.label, []).append(np.exp(m.eigenvalue * T))
    assert sorted(r.labels) == sorted(m.label for m in modes)
    for label in ("roll", "pitch", "yaw"):
        got = [mu for mu, lab in zip(r.multipliers, r.labels, strict=True) if lab == label]
        assert _match(got, exact[label]) < 1e-9, label
    # every modulus, and the exponents' imaginary parts continued from Eq. 54
    lam = gs.linearize(plate).eigenvalues()
    assert np.abs(np.sort(np.abs(r.multipliers)) - np.sort(np.abs(np.exp(lam * T)))).max() \
        < 1e-9
    assert _match(r.exponents, lam) < 1e-9
    assert r.verdict == gs.assess(gs.linearize(plate)).verdict == "asymptotically_stable"
    assert r.checks_passed


def test_circular_tilted_design_matches_eq54_about_its_tilted_state():
    from systems import random_design

    design = random_design(0)                   # tilted by about 1.2, 0.7, 0.3 deg
    assert np.degrees(np.abs(gs.equilibrium(design).attitude)).max() > 0.5
    r = gs.floquet(design)
    lin = gs.linearize(design)
    lam = lin.eigenvalues()
    T = design.orbit.period
    assert np.abs(np.sort(np.abs(r.multipliers)) - np.sort(np.abs(np.exp(lam * T)))).max() \
        < 1e-9
    assert _match(r.exponents, lam) < 1e-9
    assert r.verdict == gs.assess(lin).verdict and r.label_overlap > 0.99


def test_circular_square_antenna_drifts():
    square = gs.plate_antenna()
    r = gs.floquet(square)
    assert r.verdict == "drift" and "defective" in r.reason
    unit = np.abs(r.multipliers - 1.0) < 1e-5
    assert unit.sum() == 2 and np.all(r.multipliers[unit] == r.multipliers[unit][0])
    assert abs(r.multipliers[unit][0] - 1.0) < 1e-12          # the cluster's mean
    lam = gs.linearize(square).eigenvalues()
    T = square.orbit.period
    assert np.abs(np.sort(np.abs(r.multipliers)) - np.sort(np.abs(np.exp(lam * T)))).max() \
        < 1e-9
    assert {r.labels[k] for k in np.flatnonzero(unit)} <= {"yaw", "yaw drift"}


# -- accuracy and honesty ----------------------------------------------------------------------
@pytest.mark.slow
def test_magnus_agrees_with_the_combined_dop853_reference():
    plate = gs.plate_antenna(**PLATE)
    motion = periodic_motion(plate, eccentricity=0.1)
    magnus = gs.floquet(plate, motion=motion)
    reference = gs.floquet(plate, motion=motion, method="DOP853", rtol=1e-12)
    assert magnus.checks_passed
    assert magnus.checks["liouville"]["error"] < 1e-8
    assert magnus.checks["step_halving"]["error"] < 1e-9
    attitude = [k for k, lab in enumerate(magnus.labels) if lab in ("roll", "pitch", "yaw")]
    assert _match(magnus.multipliers[attitude], reference.multipliers) < 1e-9
    assert np.abs(np.sort(np.abs(magnus.multipliers))
                  - np.sort(np.abs(reference.multipliers))).max() < 1e-9
    assert magnus.verdict == reference.verdict == "asymptotically_stable"
    # the monodromy maps one orbit: Y(T) - Y*(T) = M (Y(0) - Y*(0)) for a small departure
    eom = gs.EquationsOfMotion(motion.system)
    from scipy.integrate import solve_ivp

    dY = 1e-6 * motion.scale * np.sin(np.arange(18.0))
    sol = solve_ivp(eom, (0.0, motion.period), motion.initial_state + dY, method="DOP853",
                    rtol=1e-12, atol=1e-14 * motion.scale)
    lin = magnus.monodromy @ dY
    assert np.abs((sol.y[:, -1] - motion.initial_state - lin) / motion.scale).max() < 5e-11


def test_numerical_damping_is_caught_by_the_checks():
    undamped = gs.plate_antenna(**PLATE, damping=0.0)
    motion = periodic_motion(undamped, eccentricity=0.05)
    honest = gs.floquet(undamped, motion=motion)
    assert honest.checks["reciprocal_pairs"]["passed"]
    assert honest.checks["reciprocal_pairs"]["error"] < 1e-9
    assert abs(honest.checks["liouville"]["error"]) < 1e-9     # det M = 1 (tr J integrates to 0)
    assert np.abs(np.abs(honest.multipliers) - 1.0).max() < 1e-9   # nothing dissipates
    assert honest.verdict == "stable"
    damped = gs.floquet(undamped, motion=motion, method="Radau", rtol=1e-4)
    # Radau's numerical damping pulls the fast tether modes inside the unit circle ...
    tether = np.array([lab not in ("roll", "pitch", "yaw") for lab in damped.labels])
    assert (1.0 - np.abs(damped.multipliers[tether])).max() > 1e-3
    # ... which the checks catch: their errors widen the band counted as the unit circle
    # past every fake decay, and the verdict says why
    assert not damped.checks["liouville"]["passed"]
    assert not damped.checks["reciprocal_pairs"]["passed"]
    assert np.all(damped.accuracy >= np.abs(1.0 - np.abs(damped.multipliers)))
    assert damped.verdict == "stable"
    assert "check failed" in damped.reason and "counted as the unit circle" in damped.reason
    assert not damped.checks_passed


def test_labels_follow_the_circular_modes():
    plate = gs.plate_antenna(**PLATE)
    r = gs.floquet(plate, eccentricity=0.1)
    lin = {m.label: m.frequency for m in linear_modes(plate) if m.frequency > 0}
    for mode in r.modes:
        if mode.frequency > 0 and mode.label in ("roll", "pitch", "yaw"):
            assert abs(mode.frequency - lin[mode.label]) < 0.05 * plate.orbit.mean_motion
            assert mode.is_attitude
    assert r.verdict == "asymptotically_stable" and r.checks_passed
    assert r.motion.branch == (0.0, 0.1)
    assert 0.85 < r.label_overlap <= 1.0          # no two modes mixed on the way


# -- the rigid limit ---------------------------------------------------------------------------
def test_reference_tongue_at_one_twelfth_has_first_order_edges():
    """The planar-pitch reference itself: edges 1/12 -+ e/8, the error O(e^2)."""
    errors = []
    for e in (0.01, 0.02):
        def f(k, e=e):
            return pitch_trace(k, e) + 2.0          # tr M = -2 on the edges (det M = 1)
        lo = brentq(f, 1 / 12 - e / 4, 1 / 12, xtol=1e-12)
        hi = brentq(f, 1 / 12, 1 / 12 + e / 4, xtol=1e-12)
        errors.append(max(abs(lo - (1 / 12 - e / 8)), abs(hi - (1 / 12 + e / 8))))
        assert errors[-1] < 0.12 * e / 8
    assert 3.0 < errors[1] / errors[0] < 5.0                   # second order in e


@pytest.mark.slow
@pytest.mark.parametrize("offset, unstable", [(0.0, True), (-0.0035, False), (0.0035, False)])
def test_rigid_limit_tongue_at_one_twelfth(offset, unstable):
    e = 0.02                          # edges 1/12 -+ 0.0025 (+ 2.5e-4 to second order)
    kp = 1 / 12 + offset
    system = near_rigid(kp)
    assert abs(inertia_ratio(system) - kp) < 1e-12
    r = gs.floquet(system, eccentricity=e)
    pitch = _pitch(r)
    reference = pitch_multipliers(kp, e, pitch_periodic(kp, e))
    assert _match(pitch, reference) < 5e-4
    if unstable:   # the period-doubling tongue: both on the negative real axis
        assert np.all(np.abs(pitch.imag) < 1e-12) and np.all(pitch.real < 0)
        assert np.abs(pitch).max() > 1.04 and r.verdict == "unstable"
    else:
        assert np.abs(np.abs(pitch) - 1.0).max() < 1e-9      # undamped: on the circle
    assert r.checks_passed


@pytest.mark.slow
def test_rigid_limit_tongue_at_three_quarters_is_third_order():
    def edges(e, center):
        k0 = brentq(lambda k: pitch_trace(k, e) + 2.0, center - 0.01, center, xtol=1e-13)
        k1 = brentq(lambda k: pitch_trace(k, e) + 2.0, center, center + 0.01, xtol=1e-13)
        return k0, k1

    lo5, hi5 = edges(0.05, 0.75436)
    lo10, hi10 = edges(0.1, 0.76738)
    assert 7.0 < (hi10 - lo10) / (hi5 - lo5) < 9.0              # width ~ e^3
    assert (hi10 - lo10) < 0.003                                 # against 0.025 at 1/12
    center = 0.5 * (lo10 + hi10)
    inside = gs.floquet(near_rigid(center), eccentricity=0.1)
    pitch = _pitch(inside)
    assert _match(pitch, pitch_multipliers(center, 0.1, pitch_periodic(center, 0.1))) < 1e-3
    assert np.abs(pitch).max() > 1.005 and np.all(pitch.real < 0)
    outside = gs.floquet(near_rigid(hi10 + 0.003), eccentricity=0.1)
    assert np.abs(np.abs(_pitch(outside)) - 1.0).max() < 1e-9


def test_pitch_decouples_from_roll_and_yaw():
    kp, e = 0.5, 0.05
    r = gs.floquet(near_rigid(kp), eccentricity=e)
    m = r.motion
    assert max(m.amplitudes[c] for c in ("theta1", "theta3", "p1_y", "p2_y")) < 1e-10
    M = r.monodromy / r.motion.scale[:, None] * r.motion.scale[None, :]
    assert np.abs(M[np.ix_(IN_PLANE, OUT_OF_PLANE)]).max() < 1e-10
    assert np.abs(M[np.ix_(OUT_OF_PLANE, IN_PLANE)]).max() < 1e-10
    reference = pitch_multipliers(kp, e, pitch_periodic(kp, e))
    assert _match(_pitch(r), reference) < 5e-4
    # the pitch multipliers are those of the in-plane block, the roll-yaw ones of the other
    inplane = np.linalg.eigvals(M[np.ix_(IN_PLANE, IN_PLANE)])
    outplane = np.linalg.eigvals(M[np.ix_(OUT_OF_PLANE, OUT_OF_PLANE)])
    assert _match(_pitch(r), inplane) < 1e-10
    rollyaw = [mu for mu, lab in zip(r.multipliers, r.labels, strict=True)
               if lab in ("roll", "yaw")]
    assert _match(rollyaw, outplane) < 1e-10


@pytest.mark.slow
def test_stiffening_the_plate_approaches_the_rigid_pitch_like_one_over_k():
    e = 0.01
    errors = []
    for k in (2e5, 2e6):
        plate = gs.plate_antenna(**PLATE, stiffness=k, damping=0.0)
        kp = inertia_ratio(plate)
        r = gs.floquet(plate, eccentricity=e)
        errors.append(_match(_pitch(r), pitch_multipliers(kp, e, pitch_periodic(kp, e))))
    assert errors[1] < 1e-3
    assert 8.0 < errors[0] / errors[1] < 12.0


# -- nonlinear confirmation --------------------------------------------------------------------
@pytest.mark.slow
def test_simulation_confirms_the_least_stable_exponent():
    kp, e = 1 / 12, 0.02
    system = near_rigid(kp).replace("orbit.eccentricity", e)
    r = gs.floquet(system)
    k = int(np.argmax(np.abs(r.multipliers)))
    mu = r.multipliers[k]
    assert r.labels[k] == "pitch" and abs(mu) > 1.04
    w, V = np.linalg.eig(r.monodromy)
    j = int(np.argmin(np.abs(w - mu)))
    v = np.real(V[:, j])
    left = np.linalg.inv(V)[j]
    m = r.motion
    Y0 = m.initial_state + 1e-5 / abs(v[10]) * v          # 1e-5 rad of pitch along the mode
    # gs.simulate starts from the circular equilibrium plus a perturbation of (q, q')
    nu_dot0 = m.rhs.eom.orbit_state(0.0)[1]
    q, qdot = coordinates_from_states(Y0[None], np.array([nu_dot0]))
    eq = gs.equilibrium(system)
    x0 = np.concatenate([q[0] - np.concatenate([np.zeros(3), eq.p1, eq.p2]), qdot[0]])
    orbits = 12
    res = gs.simulate(system, orbits=orbits, initial=dict(zip(STATE_NAMES, x0, strict=True)),
                      t_eval=np.arange(orbits + 1) * m.period, rtol=1e-11)
    assert res.success
    along = np.abs(left @ (res.Y - m.initial_state[None, :]).T)
    growth = np.polyfit(np.arange(orbits + 1), np.log(along), 1)[0]
    exponent = r.exponents[k].real * m.period                  # log|mu| per orbit
    assert abs(growth / exponent - 1.0) < 0.02


# -- views, sweep point, CLI --------------------------------------------------------------------
def test_report_views():
    import matplotlib

    matplotlib.use("Agg")
    r = gs.floquet(gs.plate_antenna(**PLATE), eccentricity=0.05)
    df = r.to_pandas()
    assert len(df) == 18 and set(df["label"]) == set(r.labels)
    assert np.allclose(df["modulus"], np.abs(r.multipliers))
    assert np.allclose(df["growth_per_orbit"], np.log(np.abs(r.multipliers)))
    text = str(r)
    assert text.splitlines()[1] == f"verdict: {r.verdict}" and "liouville" in text
    ax = r.plot()
    assert ax.get_xlabel() == "Re mu" and len(ax.lines) == 19
    doc = json.loads(json.dumps(r.to_dict()))
    assert doc["verdict"] == r.verdict and len(doc["multipliers"]) == 18
    assert abs(r.max_multiplier_modulus - np.abs(r.multipliers).max()) == 0.0
    assert r.monodromy.shape == (18, 18) and r.exponents_per_orbit.shape == (18,)
    assert np.allclose(r.exponents_per_orbit, r.exponents * r.period)


def test_floquet_point_rows():
    ok = floquet_point(gs.plate_antenna(**PLATE), eccentricity=0.02, keep_report=True)
    assert ok["floquet_status"] == "ok" and ok["floquet_verdict"] == "asymptotically_stable"
    assert 0.99 < ok["max_multiplier_modulus"] < 1.0 and ok["checks_passed"]
    # the next point of an axis, started from this one's motion
    nxt = floquet_point(gs.plate_antenna(**PLATE), eccentricity=0.03,
                        start=ok["report"].motion)
    assert nxt["floquet_status"] == "ok" and "report" not in nxt
    from systems import asymmetric_system

    slack = floquet_point(asymmetric_system(), eccentricity=0.08)
    assert slack["floquet_status"] == "slack" and slack["floquet_verdict"] == ""
    assert math.isnan(slack["max_multiplier_modulus"]) and "goes slack" in slack["floquet_message"]
    bad = floquet_point(gs.plate_antenna(), eccentricity=1.5)
    assert bad["floquet_status"] == "error" and "eccentricity" in bad["floquet_message"]


@pytest.mark.slow
def test_the_floquet_page_runs(tmp_path, monkeypatch):
    """Every python block of docs/floquet.md runs, in order, in one namespace."""
    import matplotlib
    from test_docs import ROOT, python_blocks

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__floquet_page__"}
    blocks = python_blocks(ROOT / "docs" / "floquet.md")
    assert len(blocks) >= 4
    for code in blocks:
        exec(compile(code, "floquet.md", "exec"), namespace)
    assert namespace["report"].verdict == "asymptotically_stable"
    assert namespace["square"].motion.pinned == ("theta3",)
    assert (tmp_path / "floquet-multipliers.png").exists()


def test_cli_floquet(tmp_path, capsys):
    path = tmp_path / "plate.toml"
    gs.plate_antenna(**PLATE).to_toml(path)
    assert main(["floquet", str(path), "--eccentricity", "0.05", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["verdict"] == "asymptotically_stable" and doc["eccentricity"] == 0.05
    assert main(["floquet", str(path), "--eccentricity", "0.05"]) == 0
    out = capsys.readouterr().out
    assert "verdict: asymptotically_stable" in out and "periodic motion" in out
    assert main(["floquet", str(path), "--eccentricity", "1.2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "eccentricity = 1.2" in err[0]


def _stiff(name):
    from pathlib import Path

    return gs.load_system(Path(__file__).parent / "data" / f"stiff_leo_{name}.toml")


@pytest.mark.slow
def test_a_stiff_tether_flow_is_integrated_where_its_rounding_allows(monkeypatch):
    """tests/data/stiff_leo_unstable.toml (random, asymmetric, LEO in SI): tether modes 8,000
    times faster than the orbit. Radau at rtol 1e-10 chased the tensions' rounding noise
    (1.7 million right-hand sides an orbit, six minutes for one Floquet point); the flow is
    now integrated at RADAU_RTOL = 1e-9 (some 5,600). Every flow is capped here at 2e5
    evaluations, so the old default fails fast."""
    import scipy.integrate

    from gyricstab.analysis import periodic

    system = _stiff("unstable")
    real = scipy.integrate.solve_ivp
    counts = []

    def capped(fun, span, y0, **kw):
        calls = [0]

        def f(t, y):
            calls[0] += 1
            if calls[0] > 200_000:
                raise RuntimeError("the flow chases rounding noise")
            return fun(t, y)

        sol = real(f, span, y0, **kw)
        counts.append((kw.get("method"), kw.get("rtol"), calls[0]))
        return sol

    monkeypatch.setattr(scipy.integrate, "solve_ivp", capped)
    motion = periodic_motion(system, eccentricity=1e-4)
    assert motion.integrator == "Radau" and motion.rtol == periodic.RADAU_RTOL == 1e-9
    assert counts and max(c[2] for c in counts) < 50_000
    report = gs.floquet(system, eccentricity=1e-4, motion=motion)
    # as on the circular orbit (exp(lambda T) of its pitch divergence, 68.33205670)
    circular = gs.assess(gs.linearize(system))
    T = 2 * math.pi / system.orbit.mean_motion
    assert report.verdict == "unstable" and circular.verdict == "unstable"
    assert np.max(np.abs(report.multipliers)) == pytest.approx(
        math.exp(circular.max_real * T), rel=1e-5)


@pytest.mark.slow
def test_a_multiplier_within_the_motions_residual_of_the_circle_is_on_it():
    """tests/data/stiff_leo_weakly_damped.toml: asymptotically stable on the circular orbit,
    its slowest mode damped by 8e-16. At e = 1e-4 the largest multiplier came out 1 + 3e-12
    at rtol 1e-10 and 1 + 2.7e-10 at 1e-9: it moves with the periodic motion's accuracy
    (scaled residual 4.6e-9), which its accuracy now includes, so the verdict is "stable" (on
    the circle to its accuracy), not "unstable"."""
    system = _stiff("weakly_damped")
    assert gs.assess(gs.linearize(system)).verdict == "asymptotically_stable"
    motion = periodic_motion(system, eccentricity=1e-4)
    report = gs.floquet(system, eccentricity=1e-4, motion=motion)
    top = np.max(np.abs(report.multipliers))
    assert 1.0 < top < 1.0 + motion.residual
    assert report.verdict == "stable"
