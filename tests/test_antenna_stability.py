"""The theorems applied to the antenna: verdicts of the paper's configurations, in normalized
units and in low Earth orbit, cross-checked with eigenvalues."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import gyricstab as gs

ROOT = pathlib.Path(__file__).parents[1]
LEO = dict(altitude=500e3, EA=1e5, stiffness=None, damping=5.0)


@pytest.mark.parametrize("orbit", [{}, LEO], ids=["normalized", "LEO"])
def test_square_reference_antenna_drifts_in_yaw(orbit):
    report = gs.assess(gs.linearize(gs.plate_antenna(**orbit)))
    assert report.verdict == "drift"
    assert report.consistent
    # I1 = I2: k3 = 0, no yaw stiffness: K + C + g is singular (one zero eigenvalue)
    assert report.k3 == pytest.approx(0.0, abs=1e-12)
    assert report.inertia["stiffness"][1] == 1
    drifting = [m for m in report.modes if m.defective]
    assert drifting and all(m.label == "yaw" for m in drifting)
    # the drifting yaw stays on the axis (growth rate exactly 0 by structure: a Jordan block,
    # not a small real part), every other mode decays; so the largest growth rate is 0
    assert all(m.growth_rate == 0.0 and m.on_axis for m in drifting)
    assert all(m.growth_rate < 0.0 for m in report.modes if not m.defective)
    assert report.max_real == 0.0


@pytest.mark.parametrize("orbit", [{}, LEO], ids=["normalized", "LEO"])
def test_120_by_80_plate_is_asymptotically_stable(orbit):
    lin = gs.linearize(gs.plate_antenna(length=120.0, width=80.0, **orbit))
    report = gs.assess(lin)
    assert report.verdict == "asymptotically_stable"
    assert report.theorem == "kelvin_tait_chetaev"
    assert report.damping_pervasive and report.consistent
    assert report.inertia["stiffness"] == (9, 0, 0)
    assert report.max_real < 0.0
    # Lagrange region of the rigid-equivalent body: k1 > k3 > 0
    assert report.k1 > report.k3 > 0


def test_leo_attitude_damping_is_below_dense_resolution_and_found_by_perturbation():
    lin = gs.linearize(gs.plate_antenna(length=120.0, width=80.0, **LEO))
    report = gs.assess(lin)
    attitude = [m for m in report.modes if m.label in ("roll", "pitch", "yaw")]
    assert len(attitude) == 3
    for m in attitude:
        assert m.growth_source == "perturbation"
        assert m.growth_rate < 0.0
        # decaying: a positive damping ratio, ~1e-12 (measured 4.5e-13 .. 1.1e-11)
        assert 0.0 < m.damping_ratio < 1e-10
        assert m.damping_ratio == pytest.approx(-m.growth_rate / m.natural_frequency,
                                                rel=1e-12)
        assert abs(m.growth_rate) < m.resolution  # the dense solver could not have told


def test_perturbation_growth_rates_match_dense_where_dense_resolves():
    """Normalized plate (w_c = 1): the attitude real parts ~1e-5..1e-4 are well above the
    dense solver's resolution, and first-order perturbation matches them."""
    report = gs.assess(gs.linearize(gs.plate_antenna(length=120.0, width=80.0)))
    attitude = [m for m in report.modes if m.label in ("roll", "pitch", "yaw")]
    for m in attitude:
        assert abs(m.growth_rate_dense) > 100 * m.resolution
        # first order in D: the relative error is O(zeta) ~ 1e-4 here
        assert m.growth_rate_perturbation == pytest.approx(m.growth_rate_dense, rel=2e-2)


def test_light_end_masses_are_unstable_and_the_eigenvalues_agree():
    lin = gs.linearize(gs.load_system(ROOT / "sweeps" / "systems" / "light-masses.toml"))
    report = gs.assess(lin)
    assert report.verdict == "unstable"
    lam = lin.eigenvalues()
    assert report.max_real == pytest.approx(lam.real.max(), rel=1e-9)
    # k1 < 0 < k3: outside both stable regions
    assert report.k1 < 0 < report.k3


def test_verdicts_across_shipped_systems_agree_with_eigenvalues():
    for stem in ("reference-antenna", "plate-120x80", "leo-antenna", "leo-plate-120x80",
                 "light-masses", "with-mass-tether"):
        lin = gs.linearize(gs.load_system(ROOT / "sweeps" / "systems" / f"{stem}.toml"))
        report = gs.assess(lin)
        assert report.consistent, stem
        lam = lin.eigenvalues()
        res = 1e3 * np.finfo(float).eps * np.linalg.norm(lin.state_matrix())
        if report.verdict == "unstable":
            assert lam.real.max() > res, stem
        else:
            assert lam.real.max() < res, stem


def test_free_yaw_does_not_hide_the_damping_of_pitch_and_roll_in_leo():
    """The defective yaw eigenvalue's resolution is ~sqrt(eps)||A||, not kappa * eps||A||
    with kappa ~ 1e16: otherwise its cluster would swallow the attitude modes and their
    (real, ~1e-14 rad/s) damping would be reported as 'unresolved' zero."""
    report = gs.assess(gs.linearize(gs.plate_antenna(**LEO)))
    pitch_roll = [m for m in report.modes if m.label in ("pitch", "roll")]
    assert len(pitch_roll) == 2
    for m in pitch_roll:
        assert m.growth_source == "perturbation"
        assert m.growth_rate < 0.0
