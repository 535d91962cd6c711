"""The periodic motion on an eccentric orbit (gyricstab.analysis.periodic).

* Conventions: t = 0 at periapsis, the period of one orbit, the circular equilibrium at e = 0.
* The motion is periodic under the *array* equations of motion (core.dynamics), not only under
  the fast right-hand side that found it.
* The errors: eccentricity and periapsis named, a slack tether named with its true anomaly,
  no convergence with how far it got, a fold said plainly.
* A free coordinate (the square antenna's yaw) is pinned.
* The rigid limit: the amplitude law 2e / |3 k_p - 1|, the fold above k_p = 1/3 and the
  coexisting large-amplitude branch, against the planar pitch reference of floquet_systems.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest
from floquet_systems import (
    body_inertia_for,
    near_rigid,
    pitch_amplitude,
    pitch_periodic,
)
from scipy.integrate import solve_ivp
from systems import asymmetric_system

import gyricstab as gs
from gyricstab.analysis.periodic import (
    PeriodicMotion,
    periodic_branch,
    periodic_motion,
    state_scale,
)
from gyricstab.errors import ConvergenceError, ParameterError, SlackTetherError

PLATE = dict(length=120.0, width=80.0)


def _returns(motion: PeriodicMotion) -> float:
    """Scaled max |Y(T) - Y(0)| of one orbit of the array equations (EquationsOfMotion)."""
    eom = gs.EquationsOfMotion(motion.system)
    s = motion.scale
    sol = solve_ivp(eom, (0.0, motion.period), motion.initial_state, method="DOP853",
                    rtol=1e-12, atol=1e-12 * s)
    return float(np.abs((sol.y[:, -1] - motion.initial_state) / s).max())


# -- conventions ------------------------------------------------------------------------------
def test_circular_orbit_gives_the_equilibrium():
    plate = gs.plate_antenna(**PLATE)
    m = periodic_motion(plate)
    eq = gs.equilibrium(plate)
    Y_eq = gs.EquationsOfMotion(plate).equilibrium_state(eq)
    assert m.branch == (0.0,) and m.eccentricity == 0.0
    assert np.abs((m.initial_state - Y_eq) / m.scale).max() < 1e-10
    L = m.scale[12]
    assert max(m.amplitudes[c] for c in ("theta1", "theta2", "theta3")) < 1e-10
    assert max(m.amplitudes[c] for c in m.amplitudes if c.startswith("p")) < 1e-10 * L
    for name, (lo, hi) in m.tension_range.items():
        assert abs(lo - eq.tension(name)) < 1e-6 * eq.tension(name)
        assert abs(hi - eq.tension(name)) < 1e-6 * eq.tension(name)


def test_orbit_conventions_periapsis_and_period():
    plate = gs.plate_antenna(**PLATE)
    m = periodic_motion(plate, eccentricity=0.05)
    assert m.period == 2.0 * math.pi / plate.orbit.mean_motion == plate.orbit.period
    assert m.t[0] == 0.0 and m.true_anomaly[0] == 0.0          # t = 0 at periapsis
    half = len(m.t) // 2
    assert abs(m.true_anomaly[half] - math.pi) < 1e-12          # apoapsis half an orbit on
    # the orbit rate nu' is largest at periapsis: (1 + e)^2 / (1 - e^2)^1.5 w_c
    nu_dot0 = m.rhs.eom.orbit_state(0.0)[1]
    assert abs(nu_dot0 - (1.05**2 / (1 - 0.05**2) ** 1.5)) < 1e-14
    # the dense output repeats after one period
    assert np.abs((m.state_at([m.period])[:, 0] - m.initial_state) / m.scale).max() < 1e-9


def test_the_motion_repeats_under_the_array_equations():
    m = periodic_motion(gs.plate_antenna(**PLATE), eccentricity=0.1)
    assert m.residual < 1e-9
    assert _returns(m) < 1e-9
    # the reported tensions are those of the equations of motion at the samples
    eom = gs.EquationsOfMotion(m.system)
    k = len(m.t) // 3
    assert np.allclose(m.tensions[k], eom.tensions(m.Y[k]), rtol=1e-12, atol=0)
    # and the pitch oscillation is forced: amplitude grows with e, roll and yaw stay zero
    assert 0.1 < m.amplitudes["theta2"] < 0.15
    assert m.amplitudes["theta1"] < 1e-10 and m.amplitudes["theta3"] < 1e-10


# -- errors -----------------------------------------------------------------------------------
@pytest.mark.parametrize("e", [1.0, -0.1, 1.5, float("nan")])
def test_an_eccentricity_outside_0_1_is_refused(e):
    with pytest.raises(ParameterError) as info:
        periodic_motion(gs.plate_antenna(), eccentricity=e)
    assert info.value.field == "eccentricity"
    with pytest.raises(ParameterError, match=r"orbit\.eccentricity"):
        gs.plate_antenna().replace("orbit.eccentricity", 1.0)


def test_altitude_is_the_perigee_altitude_and_sets_the_period():
    """On an eccentric orbit ``orbit.altitude`` is the perigee altitude h: by hand,
    a = (R + h) / (1 - e) = 2000 m / 0.95, w_c = sqrt(mu / a^3) = 0.95^1.5 rad/s (mu = 8e9,
    R + h = 2000 m), and the motion's period (that of the monodromy) is 2 pi / w_c."""
    plate = gs.plate_antenna(**PLATE).replace("orbit.altitude", 1000.0)
    plate = plate.replace("orbit.radius", 1000.0).replace("orbit.mu", 8e9)
    assert plate.orbit.mean_motion == 1.0
    m = periodic_motion(plate, eccentricity=0.05)
    wc = 0.95 ** 1.5
    assert m.system.orbit.altitude == 1000.0 and m.system.orbit.eccentricity == 0.05
    assert abs(m.system.orbit.semi_major_axis - 2000.0 / 0.95) < 1e-12 * 2000.0
    assert abs(m.system.orbit.mean_motion / wc - 1.0) < 1e-14
    assert abs(m.period / (2.0 * math.pi / wc) - 1.0) < 1e-14
    # periapsis at t = 0, at R + h = 2000 m: the orbit rate there is sqrt(mu (1 + e) / r^3)
    nu_dot0 = m.rhs.eom.orbit_state(0.0)[1]
    assert abs(nu_dot0 / math.sqrt(8e9 * 1.05 / 2000.0**3) - 1.0) < 1e-13
    # the continuation held the mean motion: the same motion as on the normalized orbit
    same = periodic_motion(gs.plate_antenna(**PLATE, rate=wc), eccentricity=0.05)
    assert abs(m.amplitudes["theta2"] - same.amplitudes["theta2"]) < 1e-9
    r = gs.floquet(plate, eccentricity=0.05, motion=m)
    assert r.period == m.period and r.orbit_rate == m.system.orbit.mean_motion


def test_a_slack_tether_is_named_with_its_true_anomaly():
    system = asymmetric_system()
    with pytest.raises(SlackTetherError) as info:
        periodic_motion(system, eccentricity=0.08)
    text = str(info.value)
    found = re.match(r"tether (\S+) goes slack at true anomaly ([0-9.]+) deg \(t = ([0-9.e+-]+) s",
                     text)
    assert found, text
    name, nu_deg, t = found.group(1), float(found.group(2)), float(found.group(3))
    assert name in [tt.name for tt in system.tethers]
    assert "e = 0.08" in text
    # the true anomaly quoted is Kepler's at the time quoted
    eom = gs.EquationsOfMotion(system.replace("orbit.eccentricity", 0.08))
    assert abs(math.degrees(eom.orbit_state(t)[0] % (2 * math.pi)) - nu_deg) < 0.01
    # at e = 0.05 the same design holds, its slackest tether above zero
    m = periodic_motion(system, eccentricity=0.05)
    assert 0.0 < min(lo for lo, _ in m.tension_range.values()) < 0.3 * \
        min(gs.equilibrium(system).tensions)


def test_no_convergence_says_how_far_it_got():
    with pytest.raises(ConvergenceError) as info:
        periodic_motion(gs.plate_antenna(**PLATE), eccentricity=0.3, max_iter=1,
                        min_step=0.2)
    text = str(info.value)
    assert "no periodic motion found at e = " in text
    assert re.search(r"went from [0-9.e+-]+ to [0-9.e+-]+ in \d+ Newton iterations", text)
    assert "the branch reached e = " in text
    assert info.value.eccentricity < 0.3


# -- free coordinates -------------------------------------------------------------------------
def test_the_square_antennas_free_yaw_is_pinned():
    square = gs.plate_antenna()   # I1 = I2: no yaw stiffness, M - 1 singular already at e = 0
    m = periodic_motion(square, eccentricity=0.05)
    assert m.pinned == ("theta3",)
    assert m.residual < 1e-9
    assert not m.drifting and np.all(m.drift == 0.0)   # the in-plane motion repeats
    assert m.amplitudes["theta3"] < 1e-10
    assert _returns(m) < 1e-9
    assert "pinned (free) coordinates: theta3" in str(m)


# -- the rigid limit ---------------------------------------------------------------------------
@pytest.mark.parametrize("kp", [0.2, 0.6, 0.9])
def test_rigid_pitch_amplitude_law(kp):
    e = 0.002
    m = periodic_motion(near_rigid(kp), eccentricity=e)
    amplitude = m.amplitudes["theta2"]
    reference = pitch_amplitude(kp, e, pitch_periodic(kp, e))
    assert abs(amplitude / reference - 1.0) < 1e-3          # the nonlinear planar pitch
    assert abs(amplitude / (2 * e / abs(3 * kp - 1)) - 1.0) < 2 * e / abs(3 * kp - 1) + 4 * e
    # theta2 = 2 e sin(nu) / (1 - 3 k_p): lagging the local vertical below the resonance
    # (theta2 is about -o2, the negative orbit normal), leading it above
    quarter = len(m.t) // 4                                 # near nu = 90 deg
    assert np.sign(m.q[quarter, 1]) == np.sign(1 - 3 * kp)


@pytest.mark.slow
def test_fold_above_one_third_and_the_coexisting_branch():
    kp = 0.36      # pitch at 1.039 w_c: the forced resonance bends the small branch back
    system = near_rigid(kp)
    small = periodic_motion(system, eccentricity=0.005)
    ref_small = pitch_amplitude(kp, 0.005, pitch_periodic(kp, 0.005))
    # (near the resonance the amplitude is 12 times as sensitive to k_p as far from it)
    assert abs(small.amplitudes["theta2"] / ref_small - 1.0) < 5e-3
    # the reference's small branch folds between e = 0.0055 and 0.0060
    with pytest.raises(ConvergenceError) as info:
        periodic_motion(system, eccentricity=0.01, min_step=2e-4)
    assert "folds" in str(info.value) and "ceases to exist" in str(info.value)
    assert 0.0052 < info.value.eccentricity < 0.0061
    assert 0.0058 < info.value.fold < 0.0063
    assert isinstance(info.value.reached, PeriodicMotion)
    # the large-amplitude branch: continued in k_p from below the resonance at e = 0.01
    kps = [0.30, 0.33, 0.36]
    base = near_rigid(0.30).replace("orbit.eccentricity", 0.01)
    branch = periodic_branch(base, "body.inertia", [body_inertia_for(k) for k in kps])
    large = branch[-1]
    guess = None
    for k in kps:      # the same branch of the reference, continued the same way
        guess = pitch_periodic(k, 0.01, guess)
    assert abs(large.amplitudes["theta2"] / pitch_amplitude(0.36, 0.01, guess) - 1.0) < 2e-3
    assert large.amplitudes["theta2"] > 0.45 and large.start == "given motion"
    # and at e = 0.005 both motions exist
    other = periodic_branch(base.replace("orbit.eccentricity", 0.005), "body.inertia",
                            [body_inertia_for(k) for k in kps])[-1]
    assert other.amplitudes["theta2"] > 2.5 * small.amplitudes["theta2"]


def test_periodic_branch_follows_a_parameter():
    plate = gs.plate_antenna(**PLATE).replace("orbit.eccentricity", 0.02)
    ms = periodic_branch(plate, "tethers.stiffness", [2e4, 2.5e4])
    assert [m.start for m in ms] == ["circular equilibrium", "given motion"]
    assert ms[1].system.tethers[0].k == 2.5e4 and ms[1].residual < 1e-9
    assert ms[1].iterations <= 4


def test_state_scale_and_views():
    plate = gs.plate_antenna(**PLATE)
    s = state_scale(plate)
    L = float(np.abs(gs.equilibrium(plate).positions).max())
    assert s.tolist() == [1.0] * 3 + [L] * 6 + [1.0] * 3 + [L] * 6
    m = periodic_motion(plate, eccentricity=0.02)
    df = m.to_pandas()
    assert len(df) == len(m.t) and "tension_body-P1#0" in df and "theta2_dot" in df
    assert df["true_anomaly_deg"].iloc[0] == 0.0
    text = str(m)
    assert "branch: from the circular equilibrium, e = 0, 0.02" in text
    assert "tension range [N]:" in text


def test_the_scalar_kepler_path_is_the_array_path():
    """The right-hand sides solve Kepler's equation one time at a time in plain floats:
    the same true anomaly as the array iteration, to rounding."""
    from gyricstab.core.kinematics import kepler_true_anomaly

    rng = np.random.default_rng(12)
    M = rng.uniform(-10.0, 40.0, 500)
    e = rng.uniform(0.0, 0.95, 500)
    one = np.array([kepler_true_anomaly(float(m), float(x)) for m, x in zip(M, e, strict=True)])
    arr = np.array([kepler_true_anomaly(np.array(m), float(x)) for m, x in zip(M, e,
                                                                                strict=True)])
    assert np.abs(one - arr).max() <= 4 * np.finfo(float).eps * np.pi
    # and it solves Kepler's equation: E from nu, then E - e sin E = M (mod 2 pi)
    E = 2.0 * np.arctan(np.sqrt((1 - e) / (1 + e)) * np.tan(one / 2))
    assert np.abs(np.angle(np.exp(1j * (E - e * np.sin(E) - M)))).max() < 1e-13


@pytest.mark.slow
def test_a_very_eccentric_target_is_a_clear_error_soon_and_without_warnings():
    # e = 0.99 on the 120 x 80 plate: the branch from the circular equilibrium folds near
    # e = 0.36. The continuation's first trial used to be the target itself (a periapsis
    # passage that took more than 5 minutes to integrate), and trial iterates overflowed in
    # the step exponentials with RuntimeWarnings (errors under this suite's filter).
    system = gs.plate_antenna(length=120.0, width=80.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ConvergenceError, match=r"branch reached e = 0\.3[0-9]+") as err:
            gs.periodic_motion(system, eccentricity=0.99)
    assert "folds" in str(err.value)
