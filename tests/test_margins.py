"""Margins and sensitivities (gyricstab.analysis.margins, gyricstab.analysis.sensitivity).

* every sensitivity d lambda / dp (and d zeta / dp) of the least damped modes against central
  differences of the eigenvalues (extrapolated to zero step by Ridders' method from a step of
  1e-2), to 1e-6 relative, on a symmetric design (the 120 x 80 plate) and an asymmetric one
  (unequal end masses, lengths, stiffnesses, dampings and attachment rectangles, a P1-P2
  tether, a thick body) that stays principal when its parameters move (an asymmetric design
  whose products of inertia change with its parameters is refused by the equilibrium today,
  and has no derivative to check);
* the equilibrium's implicit derivative and the matrices' derivatives against differences;
* the margins against the boundaries found directly.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import gyricstab as gs
from gyricstab.analysis.boundary import margin_parameters, parameter
from gyricstab.analysis.sensitivity import MATRIX_NAMES, matrix_derivatives, sensitivities
from gyricstab.errors import ParameterError
from gyricstab.model.paths import replace_tethers

H = 1e-2  # the differences' first step on the factor (Ridders: H, H/2, ... H/16)


def plate():
    return gs.plate_antenna(length=120.0, width=80.0)


def asymmetric():
    s = gs.plate_antenna(length=120.0, width=80.0, end_mass=(150.0, 260.0),
                         tether_length=(280.0, 320.0),
                         mass_tether={"stiffness": 6e3, "damping": 30.0, "length": 583.0})
    s = parameter(s, "P2-tethers.stiffness").build(3.1e4)
    s = parameter(s, "P1-tethers.damping").build(90.0)
    p2 = [i for i, t in enumerate(s.tethers) if t.is_body_tether and t.mass_index == 1]
    s = replace_tethers(s, p2, "attach", [(sx * 35.0, sy * 20.0, 0.0)
                                          for sx in (1.0, -1.0) for sy in (1.0, -1.0)])
    return s.replace("body.inertia", [6e5, 1.3e6, 1.8e6])


DESIGNS = {"symmetric": plate, "asymmetric": asymmetric}


def eigenvalues_at(par, s):
    return np.linalg.eigvals(gs.linearize(par.build(s)).state_matrix())


def differences(par, lam, h=H, levels=5):
    """d lambda / ds and d zeta / ds at s = 1 by central differences extrapolated to zero step
    (Ridders' method: steps h, h/2, ..., the tableau entry of smallest estimated error)."""
    def central(step):
        plus, minus = (eigenvalues_at(par, 1.0 + sg * step) for sg in (1.0, -1.0))
        lp = plus[np.argmin(np.abs(plus - lam))]
        lm = minus[np.argmin(np.abs(minus - lam))]
        return np.array([(lp - lm) / (2.0 * step), (zeta(lp) - zeta(lm)) / (2.0 * step)])

    table = [[central(h / 2**i)] for i in range(levels)]
    best, err = table[0][0], np.full(2, np.inf)
    for i in range(1, levels):
        for j in range(1, i + 1):
            f = 4.0**j
            table[i].append((f * table[i][j - 1] - table[i - 1][j - 1]) / (f - 1.0))
            e = np.maximum(np.abs(table[i][j] - table[i][j - 1]),
                           np.abs(table[i][j] - table[i - 1][j - 1]))
            better = e < err
            best = np.where(better, table[i][j], best)
            err = np.where(better, e, err)
    return complex(best[0]), float(best[1].real)


def zeta(lam):
    return -lam.real / abs(lam)


def valid_both_ways(par, h=H):
    try:
        par.build(1.0 + h)
        par.build(1.0 - h)
    except ParameterError:
        return False
    return True


def test_the_asymmetric_design_is_asymmetric_and_principal():
    s = asymmetric()
    eq = gs.equilibrium(s)
    assert eq.p1[2] != -eq.p2[2] and s.mass_tether is not None
    assert len({t.k for t in s.tethers}) == 3 and len({t.damping for t in s.tethers}) == 3
    for par in margin_parameters(s):  # each parameter keeps the equilibrium principal
        for f in (1.0 - H, 1.0 + H):     # (over the differences' steps)
            gs.equilibrium(par.build(f))
    assert gs.assess(gs.linearize(s)).verdict == "asymptotically_stable"


@pytest.mark.parametrize("design", sorted(DESIGNS))
def test_every_sensitivity_matches_central_differences(design):
    s = DESIGNS[design]()
    params = [p for p in margin_parameters(s) if valid_both_ways(p)]
    if design == "asymmetric":
        assert len(params) == len(margin_parameters(s)) == 15
    checked = 0
    for par in params:
        for sens in sensitivities(s, par, modes=4):
            lam = sens.eigenvalue
            d, dz = differences(par, lam)
            assert abs(d - sens.derivative) <= 1e-6 * abs(sens.derivative) + 1e-12 * abs(lam), (
                par.name, sens.mode, sens.derivative, d)
            assert sens.relative == sens.derivative  # a factor: s = 1
            assert abs(dz - sens.d_damping_ratio) <= 1e-6 * abs(sens.d_damping_ratio) + 1e-12, (
                par.name, sens.mode, sens.d_damping_ratio, dz)
            checked += 1
    assert checked >= 4 * len(params)


def test_sensitivity_in_the_parameters_own_units():
    s = plate()
    par = parameter(s, "orbit.rate")               # a value, not a factor
    (sens,) = sensitivities(s, par, modes=1)
    d, _ = differences(par, sens.eigenvalue)     # steps of 1e-2 rad/s at w_c = 1 rad/s
    assert abs(d - sens.derivative) <= 1e-6 * abs(sens.derivative)
    rel = parameter(s, "orbit.rate", relative=True)
    (srel,) = sensitivities(s, rel, modes=1)
    assert srel.derivative == pytest.approx(par.value * sens.derivative, rel=1e-9)


@pytest.mark.parametrize("design", sorted(DESIGNS))
def test_equilibrium_and_matrix_derivatives_match_differences(design):
    s = DESIGNS[design]()
    for name in ("P1-tethers.length", "masses.P2.mass", "orbit.rate"):
        par = parameter(s, name, relative=True)
        d = matrix_derivatives(s, par)
        h = 1e-5
        plus, minus = (gs.linearize(par.build(1.0 + sg * h)) for sg in (1.0, -1.0))
        dp = (plus.equilibrium.positions - minus.equilibrium.positions) / (2 * h)
        scale = np.abs(dp).max()
        assert scale > 0
        np.testing.assert_allclose(d["positions"], dp, rtol=0, atol=1e-7 * scale)
        for m in MATRIX_NAMES:
            dm = (getattr(plus, m) - getattr(minus, m)) / (2 * h)
            scale = max(np.abs(dm).max(), np.abs(getattr(plus, m)).max() * 1e-9)
            np.testing.assert_allclose(d[m], dm, rtol=0, atol=1e-6 * scale, err_msg=(name, m))


def test_the_equilibriums_dependence_is_included():
    # the orbit rate moves the masses out; without that, d(mass)/d(rate) would be zero
    s = plate()
    d = matrix_derivatives(s, parameter(s, "orbit.rate"))
    assert np.abs(d["positions"]).max() > 1.0
    assert np.abs(d["mass"]).max() > 1e-3 * np.abs(d["linearized"].mass).max()


# ---------------------------------------------------------------- margins
def test_margins_agree_with_the_boundaries():
    s = plate()
    rep = gs.margins(s, ["tethers.length", "orbit.rate", "body.I1"], modes=2)
    length, rate, i1 = rep.margins
    (c,) = gs.boundary(s, "tethers.length", (80.0, 150.0)).crossings
    assert length.below.value * 300.0 == pytest.approx(c.value, rel=1e-8)
    assert length.critical_below == pytest.approx(c.value, rel=1e-8)
    assert length.relative_below == pytest.approx(c.value / 300.0 - 1.0, rel=1e-7)
    assert length.above is None and length.below.mechanism == "divergence"
    (cr,) = gs.boundary(s, "orbit.rate", (5.0, 10.0)).crossings
    assert rate.above.value == pytest.approx(cr.value, rel=1e-8) and rate.below is None
    assert (rate.above.verdict_below, rate.above.verdict_above) == (
        "asymptotically_stable", "unstable")
    # I1 raised to I2 (k3 = 0): 1.2e6 / 533333.3 = 2.25, exactly
    assert i1.above.value == pytest.approx(2.25, rel=1e-8) and i1.above.mode == "yaw"
    assert i1.below is None and "valid only up to" in i1.note
    assert rep.verdict == "asymptotically_stable"
    assert rep.evaluations == sum(m.evaluations for m in rep.margins)
    assert len(rep.sensitivities) == 3 * 2 and {x.mode for x in rep.sensitivities} == {
        "roll", "yaw"}


def test_margins_of_an_unstable_design_are_the_way_to_stability():
    s = plate().replace("tethers.length", 85.0)
    rep = gs.margins(s, ["tethers.length"], modes=0)
    (m,) = rep.margins
    assert rep.verdict == "unstable" and rep.sensitivities == ()
    assert m.above.value * 85.0 == pytest.approx(90.15902183, rel=1e-8)
    assert (m.above.verdict_below, m.above.verdict_above) == ("unstable",
                                                              "asymptotically_stable")


def test_margins_report_str_table_json_and_tornado():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = plate()
    rep = gs.margins(s)
    names = [m.parameter for m in rep.margins]
    assert names == [p.name for p in margin_parameters(s)]
    text = str(rep)
    assert text.startswith("margins of 'plate antenna' (asymptotically_stable)")
    assert re.search(r"orbit\.rate +1 rad/s +none \(<= x0\.1\) +x7\.90377 \(\+690\.4 %, "
                     r"divergence, roll\)", text)
    df = rep.to_pandas()
    assert list(df["parameter"]) == names
    row = df.set_index("parameter").loc["body.I1"]
    assert row["above_factor"] == pytest.approx(2.25) and row["above_mechanism"] == "divergence"
    assert row["above_value"] == pytest.approx(1.2e6)
    sens = rep.to_pandas("sensitivities")
    assert len(sens) == 3 * len(names) and set(sens["mode"]) == {"roll", "yaw", "pitch"}
    doc = json.loads(json.dumps(rep.to_dict()))
    assert doc["margins"][-1]["above"]["mechanism"] == "divergence"
    ax = rep.plot()
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert set(labels) == set(names)
    assert labels[-1] == "body.I1"          # the nearest crossing (x2.25) on top
    plt.close("all")
    with pytest.raises(ValueError, match="table"):
        rep.to_pandas("nothing")


def test_margins_errors():
    with pytest.raises(ParameterError, match=re.escape("orbit.nothing")):
        gs.margins(plate(), ["orbit.nothing"])
    with pytest.raises(ParameterError, match="a base value of every tether to scale"):
        gs.margins(plate(), ["tethers.EA"])
    with pytest.raises(gs.errors.SlackTetherError):  # tethers too soft to hold the masses
        gs.margins(gs.load_system("sweeps/systems/plate-120x80.toml").replace(
            "tethers.stiffness", 100.0))


# ---------------------------------------------------------------- about a tilted equilibrium
def tilted():
    """An asymmetric design whose equilibrium is tilted (tests/systems.py, seed 1: products of
    inertia, unequal masses, scattered attachments; attitude -0.30, 1.53, -7.28 deg)."""
    from systems import random_design

    return random_design(1)


def test_the_tilted_design_is_tilted_and_its_attitude_moves_with_the_parameters():
    s = tilted()
    eq = gs.equilibrium(s)
    assert np.degrees(np.abs(eq.attitude)).max() > 5.0 and eq.method == "tilted"
    assert gs.assess(gs.linearize(s)).verdict == "asymptotically_stable"
    # the attitude's derivative is part of the equilibrium's: against differences
    for name in ("P2-tethers.length", "masses.P1.mass", "orbit.rate"):
        par = parameter(s, name, relative=True)
        d = matrix_derivatives(s, par)
        h = 1e-5
        plus, minus = (gs.equilibrium(par.build(1.0 + sg * h)) for sg in (1.0, -1.0))
        dth = (plus.attitude - minus.attitude) / (2 * h)
        dp = (plus.positions - minus.positions) / (2 * h)
        assert np.abs(dth).max() > 1e-4, name           # the tilt does move
        np.testing.assert_allclose(d["attitude"], dth, rtol=0, atol=1e-6 * np.abs(dth).max())
        np.testing.assert_allclose(d["positions"], dp, rtol=0, atol=1e-6 * np.abs(dp).max())


@pytest.mark.slow
def test_every_sensitivity_about_a_tilted_equilibrium_matches_central_differences():
    """As on the principal designs, to 1e-6 relative; about the tilted state the lightest
    mode (yaw, zeta ~ 2e-6) has its real part resolved by the dense eigenvalue solver only to
    ~eps |A|, which steps of 1e-2 amplify past 1e-6 of d zeta, so the differences start from
    4e-2 (Ridders' extrapolation, six levels, removes the truncation).  Without the
    attitude's own derivative (the nadir-only implicit differentiation this replaced) the
    errors were 10-90 %."""
    s = tilted()
    params = []
    for par in margin_parameters(s):
        try:  # the thin body's I1..I3 cannot move (triangle inequality): no differences
            for f in (0.96, 1.04):
                gs.equilibrium(par.build(f))
        except (ParameterError, gs.errors.EquilibriumError):
            continue
        params.append(par)
    assert len(params) == len(margin_parameters(s)) - 3 == 9
    checked = 0
    for par in params:
        for sens in sensitivities(s, par, modes=4):
            lam = sens.eigenvalue
            d, dz = differences(par, lam, h=0.04, levels=6)
            assert abs(d - sens.derivative) <= 1e-6 * abs(sens.derivative) + 1e-12 * abs(lam), (
                par.name, sens.mode, sens.derivative, d)
            assert abs(dz - sens.d_damping_ratio) <= 1e-6 * abs(sens.d_damping_ratio) + 1e-12, (
                par.name, sens.mode, sens.d_damping_ratio, dz)
            checked += 1
    assert checked == 4 * len(params)


def tilted_verdict(par, f):
    try:
        return gs.assess(gs.linearize(par.build(f))).verdict
    except gs.errors.EquilibriumError:
        return "no_equilibrium"


@pytest.mark.slow
def test_margins_about_a_tilted_equilibrium_agree_with_bisection():
    s = tilted()
    names = ["P2-tethers.length", "orbit.rate", "body.I1"]
    rep = gs.margins(s, names, modes=0)
    assert rep.verdict == "asymptotically_stable"
    found = 0
    for m in rep.margins:
        par = parameter(s, m.parameter, relative=True)
        for c in (m.below, m.above):
            if c is None:
                continue
            # bisection on the verdict alone, to 1e-13 relative, from 1e-3 around the
            # crossing (the design's verdict on its side, another beyond)
            inside, outside = (c.value * (1 + 1e-3), c.value * (1 - 1e-3)) if c is m.below \
                else (c.value * (1 - 1e-3), c.value * (1 + 1e-3))
            assert tilted_verdict(par, inside) == rep.verdict
            assert tilted_verdict(par, outside) != rep.verdict
            good, bad = inside, outside
            while abs(bad - good) > 1e-13 * abs(bad):
                mid = 0.5 * (good + bad)
                if tilted_verdict(par, mid) == rep.verdict:
                    good = mid
                else:
                    bad = mid
            lo, hi = sorted((good, bad))
            x = 0.5 * (lo + hi)
            if c.refined:
                assert abs(c.value - x) <= 1e-8 * x, (m.parameter, c.value, x)
                assert c.mechanism == "equilibrium_lost" and c.mode.startswith("tether ")
                found += 1
            else:  # the divergence where I1 meets I2: the equilibrium jumps (bracketed)
                assert c.bracket[0] <= x <= c.bracket[1], (m.parameter, c.bracket, x)
    assert found == 4
