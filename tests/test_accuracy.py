"""The numerical honesty of the stability verdicts (issue 11, items 3 and 4).

* The pervasive-damping test's noise scale against 40 digits: on the shipped LEO designs and
  on stiff ones the double value of ``|Dm u|`` is within a few hundredths of one noise unit
  of the exact value for the same matrices, so one noise unit (``PERVASIVE_MARGIN``) is a
  safe threshold; a design built just above the scale is pervasive, one within the precision
  band is not but is flagged, one the damping misses exactly is neither.
* The theorem-vs-eigenvalue cross-check: no StabilityWarning on the shipped systems nor on
  LEO damping and altitude sweeps; a real disagreement warns and says what disagrees.
* Precision-limited verdicts are flagged (``precision_limited``, ``precision_note``), in
  assess and, with the same values, in classify_batch; ordinary systems are not.

The 40-digit reference solves the eigenproblem of the very double matrices assess is given
(mpmath), so it measures the double computation, not the model.
"""

from __future__ import annotations

import warnings

import mpmath as mp
import numpy as np
import pytest

import gyricstab as gs
from gyricstab.model.presets import reference_systems
from gyricstab.theory.classify import classify_batch
from gyricstab.theory.gyric import GyricSystem
from gyricstab.theory.spectral import (
    CROSS_CHECK_BAND,
    NOISE_MARGIN,
    PERVASIVE_MARGIN,
    PRECISION_BAND,
    axis_damping_margin,
    axis_pencil,
    cross_check_bounds,
    mass_normalize,
    normalized_state_matrix,
    null_split,
    rounding_noise,
)
from gyricstab.theory.stability import StabilityWarning, assess
from gyricstab.theory.theorems import disagreement, theorem_agrees

SHIPPED = {key: system for key, (_, system) in reference_systems().items()}


def normalized(model):
    g = model.to_gyric()
    nm = mass_normalize(g.mass, g.gyric, g.damping, g.stiffness)
    return nm.stiffness, nm.gyric, nm.damping


def mp_undamped_modes(Km, Gm, Dm, count=3, dps=40):
    """The ``count`` lowest undamped modes ``i w`` (w >= 0) of the double matrices taken as
    exact, at ``dps`` digits: ``(w, |Dm u| / |u|, first-order growth)`` each."""
    n = Km.shape[0]
    with mp.workdps(dps):
        E, ER = mp.eig(mp.matrix(normalized_state_matrix(Km, Gm).tolist()))
        D, G = mp.matrix(Dm.tolist()), mp.matrix(Gm.tolist())
        out = []
        for k in range(2 * n):
            if mp.im(E[k]) < 0:
                continue
            u = mp.matrix([ER[i, k] for i in range(n)])
            w = mp.im(E[k])
            uu = mp.re((u.H * u)[0])
            work = mp.re((u.H * D * u)[0])
            energy = mp.re((u.H * (2 * w * u - 1j * (G * u)))[0])
            growth = -w * work / energy if w > 0 else mp.mpf(0)
            out.append((float(w), float(mp.norm(D * u) / mp.sqrt(uu)), float(growth)))
    return sorted(out)[:count]


def double_action(Km, Gm, Dm, w):
    """assess's ``|Dm u|`` on the near-null vector of ``Q0(i w)`` and its rounding noise."""
    split = null_split(axis_pencil(Km, Gm, w), 1)
    scale = np.linalg.norm(Km, 2) + w * w + w * np.linalg.norm(Gm, 2)
    noise = rounding_noise(Dm.astype(complex), split.others, split.others_sv, scale)
    return float(np.linalg.norm(Dm @ split.basis[:, 0])), float(noise)


# -- the noise scale of the pervasive-damping test ------------------------------------------
LEO = {
    "leo-plate-120x80": SHIPPED["leo-plate-120x80"],
    "leo-antenna": SHIPPED["leo-antenna"],
    "LEO plate EA=1e7": gs.plate_antenna(length=120.0, width=80.0, altitude=500e3, EA=1e7,
                                         damping=5.0),
    "LEO plate k=3e6": gs.plate_antenna(length=120.0, width=80.0, altitude=500e3,
                                        stiffness=3e6),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(LEO))
def test_pervasive_noise_scale_against_40_digits(name):
    """The attitude modes' ``|Dm u|`` in double against 40 digits, in units of the rounding
    noise the test uses: within 0.05 (reached 0.014, the square plate's free yaw, whose exact
    action is 0; 0.003 elsewhere), twenty times below the threshold PERVASIVE_MARGIN = 1.  The
    first-order growth rates agree to 1e-6 relative (reached 2.7e-7, the stiff plate's pitch;
    1.8e-9 for the pitch at -1.9e-15 w_c): the same in double and at 40 digits."""
    s = LEO[name]
    lin = gs.linearize(s)
    Km, Gm, Dm = normalized(lin)
    wc = lin.orbit_rate
    report = assess(lin)
    for w, action_mp, growth_mp in mp_undamped_modes(Km, Gm, Dm):
        action, noise = double_action(Km, Gm, Dm, w)
        assert abs(action - action_mp) <= 0.05 * noise, (w / wc, action, action_mp, noise)
        if w > 1e-3 * wc:  # the mode's first-order growth, as assess reports it
            mode = min(report.modes, key=lambda m: abs(m.frequency - w))
            assert mode.growth_source == "perturbation"
            assert mode.growth_rate == pytest.approx(growth_mp, rel=1e-6)
    if name == "LEO plate EA=1e7":  # the case: pitch at -1.9e-15 w_c, pervasive
        pitch = next(m for m in report.modes if m.label == "pitch")
        assert -3e-15 < pitch.growth_rate / wc < -1e-15
        assert report.damping_pervasive and report.verdict == "asymptotically_stable"
        assert not report.precision_limited


def weak_mode_design(t):
    """Two soft modes (w = 1 and 1.7) and one stiff one (1e4), a gyric coupling of the soft
    ones; the damping acts on the stiff coordinate and, through ``t``, on the soft ones: the
    soft modes' damping action is ``~ 2 t`` (t = 0: the damping misses them exactly)."""
    K = np.diag([1.0, 1.7**2, 1e8])
    G = 0.3 * np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    d = np.array([t, t, 1.0])
    return GyricSystem(np.eye(3), G, 2.0 * np.outer(d, d), K)


@pytest.mark.parametrize(("t", "pervasive", "limited"), [
    (1.33e-14, True, False),  # margin ~3.0: pervasive (the old threshold, 10, said not)
    (2.7e-15, False, True),   # margin ~0.6: within the precision band, flagged
    (0.0, False, False),     # the damping misses the soft modes exactly
])
def test_weak_damping_just_above_and_below_the_scale(t, pervasive, limited):
    """Against 40 digits: the soft modes' action is ``t``-proportional and the double value
    agrees with it to 0.01 noise (reached 0); above one noise unit the damping is
    pervasive (asymptotically stable), in the band (0.3, 1] it is not certified (stable,
    flagged), and with t = 0 the exact action is 0 (reached 0 at 40 digits)."""
    sysg = weak_mode_design(t)
    r = assess(sysg)
    Km, Gm, Dm = normalized(sysg)
    for w, action_mp, _ in mp_undamped_modes(Km, Gm, Dm, count=2):
        action, noise = double_action(Km, Gm, Dm, w)
        assert abs(action - action_mp) <= 0.01 * noise
        if t == 0:
            assert action_mp == 0.0
    assert r.damping_pervasive is pervasive
    assert r.precision_limited is limited
    assert r.verdict == ("asymptotically_stable" if pervasive else "stable")
    if t == 1.33e-14:
        assert PERVASIVE_MARGIN < r.pervasive_margin < NOISE_MARGIN
    elif t:
        assert PRECISION_BAND * PERVASIVE_MARGIN < r.pervasive_margin <= PERVASIVE_MARGIN
        assert "not certified pervasive" in r.precision_note
    else:
        assert r.pervasive_margin < 1e-3 and r.precision_note == ""
    # the batch gives the same verdict, pervasiveness and flag
    out = classify_batch(Km[None], Gm[None], Dm[None])
    assert (out["verdict"][0], out["pervasive"][0]) == (r.verdict, r.damping_pervasive)
    assert (out["precision_limited"][0], out["precision_note"][0]) == (r.precision_limited,
                                                                     r.precision_note)


def test_axis_damping_margin_is_assess_margin_on_a_single_mode():
    """The batch's exact check of a mode the damping may miss is assess's margin there."""
    for t in (1.33e-14, 2.7e-15):
        sysg = weak_mode_design(t)
        Km, Gm, Dm = normalized(sysg)
        w0 = np.linalg.eigvals(normalized_state_matrix(Km, Gm))
        w = np.sort(w0[w0.imag > 0].imag)[:2]
        m = axis_damping_margin(np.stack([Km] * 2), np.stack([Gm] * 2), np.stack([Dm] * 2), w)
        assert min(m) == pytest.approx(assess(sysg).pervasive_margin, rel=1e-6)


# -- the cross-check -------------------------------------------------------------------------
def _leo_sweep_points():
    out = []
    for key in ("leo-plate-120x80", "leo-antenna"):
        base = SHIPPED[key]
        for d in np.geomspace(1e-3, 1e4, 8):
            for alt in (300e3, 1000e3, 2000e3):
                out.append(base.replace("tethers.damping", d).replace("orbit.altitude", alt))
    base = SHIPPED["leo-plate-120x80"]
    for alt in np.linspace(300e3, 2000e3, 4):
        for ea in np.geomspace(1e3, 1e7, 4):
            out.append(base.replace("orbit.altitude", alt).replace("tethers.EA", ea))
    return out


def test_no_stability_warning_on_shipped_systems_and_leo_sweeps():
    """Every shipped system, and 64 points of LEO damping x altitude and altitude x EA
    sweeps: assess raises no StabilityWarning (warnings are errors here), every report is
    consistent, and none of them is precision-limited."""
    systems = list(SHIPPED.values()) + _leo_sweep_points()
    with warnings.catch_warnings():
        warnings.simplefilter("error", StabilityWarning)
        reports = [assess(gs.linearize(s)) for s in systems]
    assert len(reports) == 6 + 64
    assert all(r.consistent for r in reports)
    assert not any(r.precision_limited for r in reports)
    verdicts = {r.verdict for r in reports}
    assert verdicts == {"asymptotically_stable", "drift", "unstable"}


def test_a_real_disagreement_warns_and_says_what_disagrees():
    """A zero tolerance the user set too wide: K's eigenvalue -1e-6 counts as zero, so
    Lagrange-Dirichlet says drift; the eigenvalue +1e-3 (resolved by far) says unstable."""
    sysg = GyricSystem(np.eye(2), np.zeros((2, 2)), np.zeros((2, 2)), np.diag([1.0, -1e-6]))
    with pytest.warns(StabilityWarning, match="gives 'drift' but the eigenvalues give "
                                              "'unstable'"):
        r = assess(sysg, rtol=1e12)
    assert not r.consistent and r.verdict == "drift" and r.eigenvalue_verdict == "unstable"
    with warnings.catch_warnings():  # the default tolerance: consistent
        warnings.simplefilter("error", StabilityWarning)
        assert assess(sysg).verdict == "unstable"


def test_uncertain_signs_reconcile_and_the_message_names_the_counts():
    """A dense real part within CROSS_CHECK_BAND resolutions has an uncertain sign: a theorem
    predicting 2 unstable roots agrees with 2 sure and 1 uncertain, not with 3 sure; the
    message then names the counts, never the same verdict twice."""
    res = np.full((1, 4), 1e-15)
    w = np.array([[1e-3 + 1j, 1e-3 - 1j, 5e-15 + 2j, 5e-15 - 2j]])
    g = w.real.copy()
    dense = np.ones((1, 4), bool)
    cc = cross_check_bounds(w, res, g, dense, np.zeros((1, 4), bool), np.zeros((1, 4), bool))
    assert (cc.n_sure.tolist(), cc.n_possible.tolist()) == ([2], [4])
    assert theorem_agrees("unstable", 2, cc.verdicts, cc.n_sure, cc.n_possible).tolist() == [True]
    w2 = w.copy()
    w2[0, 2:] = 1e-12 + np.array([2j, -2j])  # now beyond the band: 4 sure roots
    cc2 = cross_check_bounds(w2, res, w2.real, dense, np.zeros((1, 4), bool),
                             np.zeros((1, 4), bool))
    assert 1e-12 > CROSS_CHECK_BAND * 1e-15
    assert theorem_agrees("unstable", 2, cc2.verdicts, cc2.n_sure, cc2.n_possible).tolist() == [
        False]
    msg = disagreement("thomson_tait_chetaev_pervasive", "unstable", 2, "unstable",
                       int(cc2.n_sure[0]), int(cc2.n_possible[0]), True)
    assert "predicts exactly 2" in msg and "show 4" in msg
    assert "gives 'unstable' but the eigenvalues give 'unstable'" not in msg


# -- precision-limited verdicts --------------------------------------------------------------
def precision_cases():
    plate = SHIPPED["plate-120x80"]
    return {
        "orbit rate 1e-6": plate.replace("orbit.rate", 1e-6),
        "damping 1e30": plate.replace("tethers.damping", 1e30),
    }


@pytest.mark.parametrize(("name", "phrase"), [
    ("orbit rate 1e-6", "stiffness eigenvalue(s) counted as zero lie above the eigensolver"),
    ("damping 1e30", "not resolved even in modulus"),
])
def test_precision_limited_verdicts_are_flagged(name, phrase):
    """The 120 x 80 plate with the orbit rate lowered to 1e-6 rad/s (k / (m w_c^2) ~ 1e14:
    two stiffness eigenvalues at 5e-15 and 7e-15 of the largest fall under the zero
    tolerance 2e-13, above the eigensolver's rounding 2e-15) and with the tether damping
    1e30 N s/m (||A|| ~ 1e28: the attitude modes are lost, 12 eigenvalues below their
    resolution in modulus): both flagged, and the batch flags them alike."""
    s = precision_cases()[name]
    lin = gs.linearize(s)
    r = assess(lin)
    assert r.precision_limited and phrase in r.precision_note
    assert f"PRECISION-LIMITED: {r.precision_note}" in str(r)
    assert r.to_dict()["precision_limited"] is True
    Km, Gm, Dm = normalized(lin)
    out = classify_batch(Km[None], Gm[None], Dm[None])
    assert out["decided"][0] and out["verdict"][0] == r.verdict
    assert out["precision_limited"][0] and out["precision_note"][0] == r.precision_note


def test_ordinary_systems_are_not_flagged_in_assess_nor_in_the_batch():
    """The shipped systems and a stack of them with the two precision-limited points: the
    batch's precision columns equal assess's point by point."""
    systems = list(SHIPPED.values()) + list(precision_cases().values())
    lins = [gs.linearize(s) for s in systems]
    mats = [normalized(lin) for lin in lins]
    Km, Gm, Dm = (np.stack([m[i] for m in mats]) for i in range(3))
    out = classify_batch(Km, Gm, Dm)
    reports = [assess(lin) for lin in lins]
    assert out["precision_limited"].tolist() == [r.precision_limited for r in reports]
    assert out["precision_note"].tolist() == [r.precision_note for r in reports]
    assert out["precision_limited"].tolist() == [False] * 6 + [True] * 2
    assert out["verdict"].tolist() == [r.verdict for r in reports]


def test_a_real_part_below_resolution_says_so_in_the_report():
    """LEO plate: the attitude modes' dense real parts are below their resolution; the
    report's modes say so (source 'perturbation', |dense Re| <= resolution) and give the
    first-order value, which 40 digits confirm (test above); the printed table marks it."""
    r = assess(gs.linearize(SHIPPED["leo-plate-120x80"]))
    attitude = [m for m in r.modes if m.label in ("roll", "pitch", "yaw")]
    assert len(attitude) == 3
    for m in attitude:
        assert m.growth_source == "perturbation"
        assert abs(m.growth_rate_dense) <= m.resolution
        assert abs(m.growth_rate) < m.resolution  # what is reported is below it, too
    tether = [m for m in r.modes if m.growth_source == "dense"]
    assert tether and all(abs(m.growth_rate) > m.resolution for m in tether)


# -- weakly damped modes next to heavily damped tethers ---------------------------------------
def mp_eigenvalues(Km, Gm, Dm, dps=40) -> np.ndarray:
    """The eigenvalues of the mass-normalized state matrix, the double matrices taken as
    exact, at ``dps`` digits."""
    with mp.workdps(dps):
        E = mp.eig(mp.matrix(normalized_state_matrix(Km, Gm, Dm).tolist()), left=False,
                   right=False)
        return np.array([complex(e) for e in E])


HEAVY = {  # heavily damped soft tethers in low orbit: the tether modes overdamped
    "EA 1e3, d 1e4, 2000 kg": dict(EA=1e3, damping=1e4, end_mass=2000.0),
    "EA 1e4, d 1e4": dict(EA=1e4, damping=1e4),
    "EA 1e4, d 3e3": dict(EA=1e4, damping=3e3),
    "EA 1e5, d 1e3 (first order holds)": dict(EA=1e5, damping=1e3),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(HEAVY))
def test_decay_rates_below_resolution_match_40_digits_where_the_tethers_are_heavily_damped(name):
    """The attitude modes' real parts are below the dense solver's resolution and were taken
    from first-order perturbation in the damping on the undamped modes, which fails where the
    tethers the attitude couples to are overdamped (the slowest decay 45 times too fast on
    the first design, unflagged; 1.44 and 1.04 times on the next two). Refined by the
    pencil's Rayleigh quotient on each mode's
    damped vector, every decay rate matches the 40-digit eigenvalues to 1e-6 of itself, in
    assess and in a sweep's batched rows."""
    system = gs.plate_antenna(length=120.0, width=80.0, altitude=500e3, **HEAVY[name])
    lin = gs.linearize(system)
    Km, Gm, Dm = normalized(lin)
    exact = mp_eigenvalues(Km, Gm, Dm)
    report = assess(lin)
    refined = 0
    for mode in report.modes:
        if mode.frequency <= 0:
            continue
        ref = exact[np.argmin(np.abs(exact - complex(mode.growth_rate, mode.frequency)))]
        if mode.growth_source == "perturbation":
            assert abs(mode.growth_rate - ref.real) <= 1e-6 * abs(ref.real), (mode, ref)
            refined += 1
        else:  # a dense real part, within its resolution
            assert mode.growth_source == "dense", mode
            assert abs(mode.growth_rate - ref.real) <= mode.resolution, (mode, ref)
    assert refined >= 1  # (the first design: its slowest, roll)
    df = gs.sweep(system, {"orbit.altitude": [500e3]}, workers=1, progress=False)
    assert df.attrs["fallback_rows"] == ()
    assert df["max_real_rad_s"][0] == pytest.approx(report.max_real, rel=1e-6)
    zeta = min(m.damping_ratio for m in report.modes)
    assert df["min_damping_ratio"][0] == pytest.approx(zeta, rel=1e-6)


def mp_physical_eigenvalues(model, dps=40) -> np.ndarray:
    """The eigenvalues of ``M q'' + (G + D) q' + K q = 0`` itself, the double M, G, D, K of
    the model taken as exact, at ``dps`` digits (no mass normalization in double)."""
    g = model.to_gyric()
    n = g.n
    with mp.workdps(dps):
        Mi = mp.inverse(mp.matrix(g.mass.tolist()))
        B = -Mi * mp.matrix(g.stiffness.tolist())
        C = -Mi * (mp.matrix(g.gyric.tolist()) + mp.matrix(g.damping.tolist()))
        A = mp.zeros(2 * n, 2 * n)
        for i in range(n):
            A[i, n + i] = 1
            for j in range(n):
                A[n + i, j], A[n + i, n + j] = B[i, j], C[i, j]
        return np.array([complex(e) for e in mp.eig(A, left=False, right=False)])


@pytest.mark.slow
def test_a_pair_of_nearly_equal_modes_is_unresolved_where_the_doubles_contradict_the_theorem():
    """tests/data/near_cm_pair.toml: the cross-track modes of the two end masses nearly
    coincide (3.6e-6 of 2.2e-3 rad/s apart), so each keeps its first-order value, +1e-20
    rad/s: two more roots with Re > 0 than Thomson-Tait-Chetaev allows (a StabilityWarning).
    The model's double M, G, D, K themselves, at 40 digits, put those modes (and the yaw) at
    +4e-23 to +2e-21 rad/s: the doubles do not fix these rates, so no computation in double
    can. The damping form's bound on the mode's dense vector marks them unresolved, and the
    theorem and the eigenvalues agree."""
    from pathlib import Path

    system = gs.load_system(Path(__file__).parent / "data" / "near_cm_pair.toml")
    lin = gs.linearize(system)
    physical = mp_physical_eigenvalues(lin)
    with warnings.catch_warnings():
        warnings.simplefilter("error", StabilityWarning)
        report = assess(lin)
    assert report.consistent and report.precision_limited
    assert report.verdict == "unstable" and report.theorem == "thomson_tait_chetaev_pervasive"
    unresolved = [m for m in report.modes if m.growth_source == "unresolved"]
    assert sorted(m.label for m in unresolved) == ["P1 cross-track", "P2 cross-track", "yaw"]
    for mode in unresolved:
        assert mode.growth_rate == 0.0
        ref = physical[np.argmin(np.abs(physical - 1j * mode.frequency))]
        assert 0.0 < ref.real < 1e-18 * abs(ref)  # the doubles' own value: of the wrong sign
    assert sum(e.real > 0 for e in physical) == 2 + 2 * len(unresolved)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["one_tether_8484", "one_tether_7373", "near_cm_tethers",
                                  "cm_tethers_stable"])
def test_decay_rates_of_modes_the_damping_barely_reaches_are_those_of_the_model(name):
    """Random one-tether designs in low orbit (an independent review's), modes the damping
    barely reaches: |Re lambda| / ||Dm|| near 1e-16 to 1e-22.

    The decay rate is formed on the damping itself, ``z^T D z`` with ``z = L^-T x``, in twice
    the precision: on the mass-normalized Dm the congruence's rounding moved these rates by
    up to 11 % and, on the third design (one tether 10 % of the body's size from its mass
    centre), gave two of them the wrong sign, which assess reported as a disagreement with
    the theorem (INCONSISTENT); and a rate reported unresolved (0) made the eigenvalues read
    'stable' against Kelvin-Tait-Chetaev's 'asymptotically stable' (the fourth, K > 0): its
    sign is now uncertain in the cross-check. Each rate is now either within 1e-6 of the 40-digit
    eigenvalue of the model's own M, G, D, K, or reported unresolved (growth 0, the report
    precision-limited) where it lies within what the double form resolves -- and there the
    40-digit eigenvalues of the double Dm do move it by more than 1e-3: the doubles do not
    fix it. A sweep's row equals assess."""
    from pathlib import Path

    system = gs.load_system(Path(__file__).parent / "data" / f"{name}.toml")
    lin = gs.linearize(system)
    physical = mp_physical_eigenvalues(lin)
    on_dm = mp_eigenvalues(*normalized(lin))
    with warnings.catch_warnings():
        warnings.simplefilter("error", StabilityWarning)
        report = assess(lin)
    assert report.consistent
    resolved = unresolved = 0
    for mode in report.modes:
        if mode.frequency <= 0 or mode.growth_source == "dense":
            continue
        lam = complex(mode.growth_rate, mode.frequency)
        ref = physical[np.argmin(np.abs(physical - lam))]
        if mode.growth_source == "perturbation":
            assert abs(mode.growth_rate - ref.real) <= 1e-6 * abs(ref.real), (mode.label, ref)
            resolved += 1
        else:
            assert mode.growth_source == "unresolved" and mode.growth_rate == 0.0, mode
            other = on_dm[np.argmin(np.abs(on_dm - ref))]
            assert abs(other.real - ref.real) > 1e-3 * abs(ref.real), (mode.label, ref, other)
            unresolved += 1
    assert resolved + unresolved >= 4
    assert report.precision_limited is (unresolved > 0)
    assert (unresolved > 0) is (name != "one_tether_8484")
    df = gs.sweep(system, {"orbit.altitude": [system.orbit.altitude]}, workers=1,
                  progress=False)
    assert df["max_real_rad_s"][0] == pytest.approx(report.max_real, rel=1e-6)
    assert df["status"][0] == ("precision_limited" if report.precision_limited else "ok")
