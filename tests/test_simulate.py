"""Tests of gyricstab.analysis.simulate and gyricstab.analysis.confirm: the simulation's physics
(linear frequencies and growth rates, drift, slack tethers, eccentric orbits), its expected
stops (the Euler guard, chattering tethers, a failing integrator) reported on the result,
the result objects, confirm's verdicts, and the `simulate` and `confirm` commands.  The fast
right-hand side and its Jacobian are tested in test_fastrhs.py."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import gyricstab as gs
from gyricstab.analysis.confirm import (
    CONFIRMED,
    NOT_CONFIRMED,
    NOT_RESOLVED,
    OUTCOMES,
    confirm,
)
from gyricstab.analysis.linmodes import linear_modes, refined_eigenvalue
from gyricstab.analysis.simulate import jacobi_integral, simulate, span_rates
from gyricstab.cli import main
from gyricstab.core.fastrhs import FastRHS
from gyricstab.errors import ParameterError, SimulationError

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "sweeps" / "systems"
STABLE = dict(length=120.0, width=80.0)
# the new user's design of issue 10: 800 km, tether modes 14,000 times faster than the orbit
DESIGN_800KM = dict(length=150.0, width=60.0, mass=2000.0, end_mass=500.0, tether_length=200.0,
                    stiffness=2e4, altitude=800e3)
UNSTABLE = dict(length=120.0, width=80.0, end_mass=2.0, tether_length=75.0)


def test_stable_attitude_frequencies_agree_with_linear():
    rep = confirm(gs.plate_antenna(**STABLE), periods=6)
    assert [r["label"] for r in rep.rows] == ["yaw", "pitch", "roll"]
    for r in rep.rows:
        # reached: 3e-9 relative in frequency, real parts to 0.2 %
        assert r["freq_rel_diff"] < 0.01
        assert abs(r["nonlinear_real"] - r["linear_real"]) < 0.02 * abs(r["linear_real"])
        assert r["nonlinear_real"] < 0
    assert rep.agree and rep.verdict.startswith("CONFIRMED")
    assert "linear verdict: asymptotically_stable" in rep.verdict
    df = rep.to_pandas()
    assert {"linear_freq_per_wc", "nonlinear_real_per_wc", "agree"} <= set(df.columns)
    assert "pitch" in str(rep)


def _peak_decay_rate(t, y):
    """Decay rate [1/s] of the envelope of y(t), from its successive maxima (each refined
    by a parabola through the three samples around it): independent of confirm's fit."""
    i = np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:])) + 1
    a, b, c = y[i - 1], y[i], y[i + 1]
    shift = 0.5 * (a - c) / (a - 2 * b + c)
    peaks = b - 0.25 * (a - c) * shift
    times = t[i] + shift * (t[1] - t[0])
    assert len(peaks) >= 8
    return np.polyfit(times, np.log(peaks), 1)[0]


def test_confirm_fails_when_only_the_decay_rate_differs():
    """A genuine disagreement in the real part alone.  With tether damping 2000 N s/m the
    pitch mode of the 120 x 80 plate has zeta ~ 1e-3; started at 0.15 rad it decays ~4.6 %
    faster than the linear model says (an amplitude-dependent damping: measured 0.5 %, 2.1 %,
    4.6 % at 0.05, 0.1, 0.15 rad, quadratic in the amplitude), while every frequency still
    agrees to 0.6 %.  confirm() must say NOT CONFIRMED, and because of the real parts."""
    rep = confirm(gs.plate_antenna(**STABLE, damping=2000.0), amplitude=0.15, rtol=1e-8)
    assert [r["label"] for r in rep.rows] == ["yaw", "pitch", "roll"]
    for r in rep.rows:
        assert r["freq_rel_diff"] <= 0.01  # no frequency disagrees
    pitch, roll = rep.rows[1], rep.rows[2]
    assert pitch["resolved"]
    # at 0.15 rad roll's fit leaves 6 % unexplained and its real part moves with the span
    # (fit -1.9e-4, energy -7.1e-5): not resolved, and so not counted either way
    assert roll["fit_residual"] > 0.03 and not roll["resolved"] and roll["agree"] is None
    assert pitch["fit_residual"] < 0.01  # the fit describes the motion (measured 0.2 %)
    assert pitch["nonlinear_real"] < pitch["linear_real"] < 0
    assert pitch["real_rel_diff"] > 0.025  # measured 3.3 %, beyond rate_tol = 2 %
    assert pitch["agree"] is False
    # the simulated pitch angle's own peaks say the same, without confirm's fit
    res = rep.results[1]
    measured = _peak_decay_rate(res.t, res.perturbation()[:, 1])
    assert measured < 1.025 * pitch["linear_real"]  # faster decay; measured 4.6 %
    assert not rep.agree and rep.outcome == NOT_CONFIRMED
    assert rep.verdict.startswith("NOT CONFIRMED") and f"{pitch['mode']} (pitch)" in rep.verdict


def test_unstable_growth_rate_agrees_with_linear():
    system = gs.plate_antenna(**UNSTABLE)
    lam = gs.linearize(system).eigenvalues()
    assert lam.real.max() > 1.0  # unstable, two real positive eigenvalues (roll, pitch)
    rep = confirm(system)
    growing = [r for r in rep.rows if r["linear_real"] > 0]
    assert len(growing) == 2
    for r in growing:
        assert r["nonlinear_real"] > 0
        # reached 8e-6 relative
        assert abs(r["nonlinear_real"] - r["linear_real"]) <= 0.02 * r["linear_real"]
    assert rep.agree and "unstable" in rep.linear_verdict


def test_confirm_says_not_confirmed_where_the_models_differ():
    # 0.4 rad is far outside the linear range: the libration frequencies fall by 3-4 %
    rep = confirm(gs.plate_antenna(**STABLE), amplitude=0.4, periods=4)
    assert not rep.agree and rep.verdict.startswith("NOT CONFIRMED")
    assert rep.outcome == NOT_CONFIRMED
    assert all(r["agree"] is False for r in rep.rows)  # the frequencies decide
    # reached: 4.1 %, 4.0 %, 2.8 % (yaw, pitch, roll)
    assert all(r["freq_rel_diff"] > 0.02 for r in rep.rows)
    assert "NO" in str(rep)


def test_confirm_holds_the_real_parts_to_rate_tol():
    # Over 4 periods the real parts are resolved to 7e-6, 1.1e-4, 9e-6 of their size (yaw,
    # pitch, roll): a tolerance below that cannot be met, whatever the frequencies say.  That
    # is "not resolved", never "agree" (the old rule called a difference below the
    # resolution a disagreement); a tolerance above it confirms.
    system = gs.plate_antenna(**STABLE)
    rep = confirm(system, periods=4, rate_tol=1e-6)
    assert all(r["freq_rel_diff"] < 1e-7 for r in rep.rows)
    assert all(r["real_resolution"] > 1e-6 * abs(r["linear_real"]) for r in rep.rows)
    assert not any(r["agree"] for r in rep.rows) and not any(r["resolved"] for r in rep.rows)
    assert rep.outcome == NOT_RESOLVED and not rep.agree
    assert rep.verdict.startswith("NOT RESOLVED") and "2 (pitch) in 2.4 orbits" in rep.verdict
    loose = confirm(system, periods=4, rate_tol=1e-3)
    assert loose.agree and all(r["resolved"] for r in loose.rows)


def test_confirm_resolves_leo_real_parts_relative_to_their_own_size():
    """The LEO antenna's pitch: linear real part -1.9e-11 w_c, the fit of the motion
    -2.8e-7 w_c (the old rule called that 'agree').  The fit cannot resolve it (its decay over
    6 orbits is 1e-9, the integration knows the amplitude to ~1e-5): alone it says 'not
    resolved'.  The energy balance resolves it and agrees with the pencil of Eq. 54 to 1e-5
    of its size, where the state matrix's eig is 2e-3 off (eig resolves 8e-9 w_c)."""
    system = gs.load_system(SYSTEMS / "leo-antenna.toml")
    n = system.orbit.mean_motion
    fit_only = confirm(system, energy=False)
    pitch = next(r for r in fit_only.rows if r["label"] == "pitch")
    assert abs(pitch["nonlinear_real"] / pitch["linear_real"]) > 100
    assert pitch["real_method"] == "fit" and not pitch["resolved"] and pitch["agree"] is None
    assert pitch["real_resolution"] > 5 * abs(pitch["nonlinear_real"])  # reached 9.7
    assert fit_only.outcome == NOT_RESOLVED and not fit_only.agree
    assert f"{pitch['mode']} (pitch) in 5.92 orbits" in fit_only.verdict
    assert "not resolved in 5.92 orbits" in str(fit_only)
    rep = confirm(system)
    pitch = next(r for r in rep.rows if r["label"] == "pitch")
    assert pitch["real_method"] == "energy" and pitch["resolved"] and pitch["agree"]
    assert pitch["linear_real"] == pytest.approx(-1.9115e-11 * n, rel=1e-4)
    assert abs(pitch["nonlinear_real"] / pitch["linear_real"] - 1) < 1e-4  # reached 1.5e-6
    assert pitch["real_resolution"] < 1e-3 * abs(pitch["linear_real"])
    assert abs(pitch["linear_real_eig"] / pitch["linear_real"] - 1) > 1e-3  # eig: 2e-3 off
    assert rep.outcome == CONFIRMED


@pytest.mark.parametrize("name", ["plate-120x80", "leo-plate-120x80", "light-masses",
                                  "800 km design"])
def test_confirm_confirms_realistic_designs_with_its_defaults(name):
    system = (gs.plate_antenna(**DESIGN_800KM) if name == "800 km design" else
              gs.load_system(SYSTEMS / f"{name}.toml"))
    rep = confirm(system)
    assert rep.outcome == CONFIRMED and rep.agree, str(rep)
    assert rep.verdict.startswith("CONFIRMED")
    for r in rep.rows:
        assert r["resolved"] and r["agree"] is True
        if not math.isnan(r["linear_drift"]):
            continue
        # each real part to 2 % of its own size, resolved to 2 % of it
        assert r["real_resolution"] <= 0.02 * abs(r["linear_real"])
        assert abs(r["nonlinear_real"] - r["linear_real"]) <= (
            0.02 * abs(r["linear_real"]) + r["real_resolution"])
    if name == "light-masses":
        # yaw (-1.8e-9 w_c) beside roll and pitch growing at 1.7 w_c: they are removed from the
        # motion every 1.3 s, 5e-5 of it at most, so it is followed for 10 periods
        yaw = rep.rows[-1]
        assert yaw["label"] == "yaw" and 0 < yaw["removed"] < 1e-3
        assert yaw["span_orbits"] > 10 and rep.results[-1].meta["segments"] > 10


def test_confirm_outcome_is_machine_readable():
    assert OUTCOMES == ("confirmed", "not_confirmed", "not_resolved")
    good = confirm(gs.plate_antenna(**STABLE), periods=4)
    assert good.outcome == CONFIRMED and good.agree is True
    assert good.to_pandas()["resolved"].tolist() == [True, True, True]
    bad = confirm(gs.plate_antenna(**STABLE), amplitude=0.4, periods=4)
    assert bad.outcome == NOT_CONFIRMED and bad.agree is False
    for rep in (good, bad):
        assert rep.outcome in OUTCOMES
        assert rep.verdict.startswith(rep.outcome.replace("_", " ").upper() + ":")


def test_refined_eigenvalue_matches_eig_where_eig_resolves_it():
    system = gs.plate_antenna(**STABLE)
    lin = gs.linearize(system)
    for m in linear_modes(system, lin):
        if m.is_drift:
            continue
        lam, err = refined_eigenvalue(lin, m)
        assert abs(lam - m.eigenvalue) < 1e-9 * max(abs(m.eigenvalue), 1.0)
        assert err <= 1e-6 * max(abs(lam.real), 1e-12)


def test_energy_balance_of_the_damped_motion():
    """dJ/dt = -sum d s'^2: the identity the energy measurement of confirm rests on."""
    system = gs.plate_antenna(**STABLE, damping=2000.0)
    res = simulate(system, orbits=2.0, initial={"theta2": 0.01, "theta1": 0.01},
                   samples_per_orbit=2000, rtol=1e-10)
    rates, d = span_rates(system, res.Y)
    power = (d * rates**2).sum(1)
    dissipated = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1])
                                                  * np.diff(res.t))])
    lost = res.jacobi[0] - res.jacobi
    assert lost[-1] > 0
    assert np.abs(lost - dissipated).max() <= 1e-3 * lost[-1]


def test_deviation_formulation_follows_the_absolute_one():
    system = gs.plate_antenna(**STABLE)
    kw = dict(orbits=1.0, initial={"theta2": 1e-4, "theta1": 1e-4}, samples_per_orbit=50,
              rtol=1e-10)
    a = simulate(system, **kw)
    b = simulate(system, formulation="deviation", **kw)
    da, db = a.perturbation()[:, :3], b.perturbation()[:, :3]
    assert np.abs(da - db).max() <= 1e-6 * np.abs(da).max()
    with pytest.raises(ParameterError, match="formulation"):
        simulate(system, orbits=1.0, formulation="relative")


def test_square_antenna_drifts_in_yaw():
    system = gs.plate_antenna()
    modes = linear_modes(system)
    drift = [m for m in modes if m.is_drift]
    assert len(drift) == 1 and drift[0].label == "yaw drift"
    amp = 1e-4
    res = simulate(system, orbits=1.0, mode=drift[0].index, amplitude=amp, rtol=1e-10)
    yaw = res.state("theta3")
    t = res.t
    # secular: theta3 grows linearly at amp rad per radian of orbit (reached 1e-12 rel.)
    slope, offset = np.polyfit(t, yaw, 1)
    assert slope == pytest.approx(amp * system.orbit.mean_motion, rel=1e-3)
    assert abs(yaw[-1]) > 6.0 * amp
    assert np.abs(yaw - (slope * t + offset)).max() < 1e-3 * abs(yaw[-1])
    rep = confirm(system)
    row = next(r for r in rep.rows if r["label"] == "yaw drift")
    assert row["agree"] and row["drift_rel_diff"] < 0.02
    assert "drift" in rep.linear_verdict


def test_slack_tether_is_simulated_through_and_recorded():
    system = gs.plate_antenna(**STABLE, damping=0.0)
    res = simulate(system, orbits=0.1, initial={"p1_z_dot": -100.0, "theta1": 0.01},
                   samples_per_orbit=2000, rtol=1e-9)
    assert res.slack_intervals, "the kick towards the plate must slacken P1's tethers"
    assert {f"body-P1#{i}" for i in range(4)} <= set(res.slack_intervals)
    for name, spans in res.slack_intervals.items():
        col = res.tension(name)
        for t0, t1 in spans:
            assert t1 is not None and t1 > t0
            inside = (res.t > t0 + 1e-9) & (res.t < t1 - 1e-9)
            assert inside.any() and np.all(col[inside] == 0.0)
            # located: the smooth tension is zero at both ends (to the root finder)
        assert col.max() > 0.0
    kinds = [k for _, _, k in res.transitions]
    assert kinds.count("slack") == kinds.count("taut")
    # the undamped motion through slack and taut phases conserves the Jacobi integral
    J = res.jacobi
    assert np.abs(J - J[0]).max() <= 1e-6 * (J.max() - jacobi_integral(
        system, res.Y[0] - np.concatenate([np.zeros(3), res.Y[0, 3:9], np.zeros(9)])))


def test_eccentric_orbit():
    base = gs.plate_antenna(**STABLE)
    circ = simulate(base, orbits=1.0, initial={"theta2": 1e-3}, samples_per_orbit=50)
    near = gs.TetheredSystem(**{**base.__dict__, "orbit": gs.Orbit(rate=1.0,
                                                                  eccentricity=1e-9)})
    res0 = simulate(near, orbits=1.0, initial={"theta2": 1e-3}, samples_per_orbit=50)
    # e -> 0 reproduces the circular motion (through the Kepler-equation path)
    assert np.abs(res0.q - circ.q).max() < 1e-7
    assert np.isnan(res0.jacobi).all() and np.isfinite(circ.jacobi).all()
    e = 0.01
    ecc = gs.TetheredSystem(**{**base.__dict__, "orbit": gs.Orbit(rate=1.0, eccentricity=e)})
    res = simulate(ecc, orbits=6.0, samples_per_orbit=60)
    pitch = res.state("theta2")
    t = res.t
    # fit the orbit-rate forcing and the free pitch libration together
    wp = next(m.frequency for m in linear_modes(base) if m.label == "pitch" and m.frequency > 0)
    B = np.stack([np.sin(t), np.cos(t), np.sin(wp * t), np.cos(wp * t), np.ones_like(t)], 1)
    coef, *_ = np.linalg.lstsq(B, pitch, rcond=None)
    forced = math.hypot(coef[0], coef[1])
    # forced pitch of an undamped libration: 2 e w_c^2 / (w_p^2 - w_c^2)
    assert forced == pytest.approx(2 * e / (wp**2 - 1.0), rel=0.05)
    assert np.abs(res.state("theta1")).max() < 1e-10  # in-plane forcing only


def test_euler_guard_stops_a_tumble():
    system = gs.plate_antenna(**STABLE)
    partial = simulate(system, orbits=2.0, initial={"theta2_dot": 3.0})
    assert not partial.success and partial.status == 1
    assert re.match(r"theta2 reached 89 deg at t = [0-9.]+ s", partial.message)
    assert 0 < partial.t[-1] < 2 * 2 * math.pi
    assert np.abs(partial.state("theta2")).max() < math.radians(89.0) + 1e-9
    assert np.abs(partial.state("theta2")).max() > math.radians(80.0)
    # the time in the message is the stop's, just after the last sample
    t_stop = float(re.search(r"at t = ([0-9.]+) s", partial.message).group(1))
    assert partial.t[-1] <= t_stop < partial.t[-1] + 2 * 2 * math.pi / 200
    assert "stopped: status 1" in repr(partial)


def test_chattering_tethers_stop_with_status_2():
    system = gs.plate_antenna(**STABLE, damping=0.0)
    kick = {"p1_z_dot": -100.0, "theta1": 0.01}
    full = simulate(system, orbits=0.1, initial=kick, samples_per_orbit=200)
    assert full.success and full.status == 0 and len(full.transitions) > 5
    res = simulate(system, orbits=0.1, initial=kick, samples_per_orbit=200, max_switches=5)
    assert not res.success and res.status == 2
    assert re.match(r"more than 5 slack/taut transitions by t = [0-9.]+ s .* the tethers "
                    "chatter", res.message)
    assert len(res.transitions) > 5
    # the motion up to the stop is the full run's
    assert 0 < len(res.t) < len(full.t)
    assert np.array_equal(res.Y, full.Y[:len(res.t)])


def test_integrator_failure_is_reported_with_status_minus_1(monkeypatch):
    fast_f = FastRHS.f

    def broken(self, t, y, active=None):  # a right-hand side that turns to NaN at t = 1 s
        out = fast_f(self, t, y, active)
        return out * np.nan if t > 1.0 else out

    monkeypatch.setattr(FastRHS, "f", broken)
    system = gs.plate_antenna(**STABLE)
    res = simulate(system, orbits=0.5, initial={"theta1": 1e-3})
    assert not res.success and res.status == -1
    assert res.message.startswith("the solver failed at t = ")
    assert 0 < res.t[-1] <= 1.0 and np.isfinite(res.Y).all()
    # confirm cannot fit part of a response: it raises, naming the mode, with the motion
    with pytest.raises(SimulationError, match=r"mode \d+ \(yaw\): the solver failed") as err:
        confirm(system, periods=4)
    assert err.value.result.status == -1


def test_simulate_command(tmp_path, capsys):
    path = str(tmp_path / "plate.toml")
    from gyricstab.model.io import write_system

    write_system(gs.plate_antenna(**STABLE), path)
    csv = tmp_path / "sim.csv"
    assert main(["simulate", path, "--orbits", "0.2", "--perturb", "theta1=1e-3",
                 "-o", str(csv)]) == 0
    out = capsys.readouterr()
    assert out.err == "" and "0.2 orbits in" in out.out and csv.is_file()
    # an expected stop: the summary and the file of what was computed, the message as one
    # line on stderr, exit status 2
    csv.unlink()
    assert main(["simulate", path, "--orbits", "2", "--perturb", "theta2_dot=3",
                 "-o", str(csv)]) == 2
    out = capsys.readouterr()
    assert re.fullmatch(r"gyricstab simulate: stopped: theta2 reached 89 deg at t = "
                        r"[0-9.]+ s \([0-9.]+ orbits\): [^\n]*\n", out.err)
    assert "peak |theta1|" in out.out and f"wrote {csv}" in out.out
    rows = csv.read_text().splitlines()
    assert rows[0].startswith("time_s,orbits,theta1") and 2 < len(rows) < 2 * 200
    # bad input stays an error
    assert main(["simulate", path, "--perturb", "theta9=1"]) == 2
    assert "error: initial['theta9']" in capsys.readouterr().err


def test_confirm_command_exit_status(tmp_path, capsys):
    from gyricstab.cli import CONFIRM_EXIT, build_parser
    from gyricstab.model.io import write_system

    assert CONFIRM_EXIT == {CONFIRMED: 0, NOT_CONFIRMED: 1, NOT_RESOLVED: 3}
    path = str(tmp_path / "plate.toml")
    write_system(gs.plate_antenna(**STABLE), path)
    assert main(["confirm", path, "--quiet"]) == 0
    out = capsys.readouterr()
    assert out.out.splitlines()[-1].startswith("CONFIRMED") and out.err == ""
    assert main(["confirm", path, "-q", "--amplitude", "0.4", "--orbits", "2"]) == 1
    assert capsys.readouterr().out.splitlines()[-1].startswith("NOT CONFIRMED")
    assert main(["confirm", path, "-q", "--rate-tol", "1e-9"]) == 3
    assert capsys.readouterr().out.splitlines()[-1].startswith("NOT RESOLVED")
    helptext = build_parser()._subparsers._group_actions[0].choices["confirm"].format_help()
    assert "0 confirmed, 1 not confirmed" in helptext and "3 not resolved" in helptext


def test_bad_arguments():
    system = gs.plate_antenna()
    with pytest.raises(ParameterError, match="theta4"):
        simulate(system, orbits=1, initial={"theta4": 0.1})
    with pytest.raises(ParameterError, match="orbits"):
        simulate(system, orbits=-1.0)
    with pytest.raises(ParameterError, match="duration"):
        simulate(system, duration=0.0)
    with pytest.raises(ParameterError, match="duration"):
        simulate(system)
    with pytest.raises(ParameterError, match="mode"):
        simulate(system, orbits=1, mode=99, amplitude=1e-3)
    with pytest.raises(ParameterError, match="method"):
        simulate(system, orbits=1, method="Euler")


def test_initial_state_and_outputs(tmp_path):
    system = gs.plate_antenna(**STABLE)
    res = simulate(system, orbits=0.5, initial={"theta1": 2e-3, "p1_x": 0.5,
                                                 "theta3_dot": 1e-3, "p2_z_dot": 0.01},
                   samples_per_orbit=40)
    eq = res.equilibrium
    assert res.q[0, 0] == pytest.approx(2e-3, rel=1e-12)
    assert res.q[0, 3] == pytest.approx(eq.p1[0] + 0.5, rel=1e-12)
    assert res.qdot[0, 2] == pytest.approx(1e-3, rel=1e-10)
    assert res.qdot[0, 8] == pytest.approx(0.01, rel=1e-12)
    df = res.to_pandas()
    names = ["theta1", "theta2", "theta3", "p1_x", "p1_y", "p1_z", "p2_x", "p2_y", "p2_z"]
    assert list(df.columns[:2]) == ["time_s", "orbits"]
    assert list(df.columns[2:11]) == names
    assert list(df.columns[11:20]) == [f"{c}_dot" for c in names]
    assert [c for c in df.columns if c.startswith("tension_")] == [
        f"tension_{t.name}" for t in system.tethers]
    assert df.columns[-1] == "jacobi"
    assert df["orbits"].iloc[-1] == pytest.approx(0.5)
    path = tmp_path / "sim.csv"
    res.to_csv(path)
    assert path.read_text().splitlines()[0].startswith("time_s,orbits,theta1")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure()
    ax = res.plot(fig=fig)
    assert len(ax) == 3 and "[deg]" in ax[0].get_ylabel() and "[N]" in ax[2].get_ylabel()
    assert ax[2].get_xlabel() == "time [orbits]"
    plt.close(fig)


def test_mode_initial_condition_follows_the_linear_mode():
    system = gs.plate_antenna(**STABLE)
    lin = gs.linearize(system)
    mode = next(m for m in linear_modes(system, lin) if m.label == "pitch"
                and m.eigenvalue.imag > 0)
    res = simulate(system, duration=2.0, mode=mode.index, amplitude=1e-6, rtol=1e-11,
                   t_eval=np.linspace(0, 2.0, 21))
    from scipy.linalg import expm

    x0 = res.initial_perturbation
    assert abs(x0[1]) == pytest.approx(1e-6, rel=1e-12)
    A = lin.state_matrix()
    lin_x = np.array([expm(A * t) @ x0 for t in res.t])
    d = res.perturbation()
    # nonlinear = linear + O(amplitude^2): 1e-6 rad motion agrees to ~1e-6 relative
    assert np.abs(d[:, :3] - lin_x[:, :3]).max() <= 1e-4 * 1e-6
