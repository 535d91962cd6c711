"""Tests of the theory's shared pieces: the spectral toolkit, the Mode type, the registry."""

import itertools
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import gyricstab as gs
from gyricstab.analysis.simulate import linear_modes
from gyricstab.theory.classify import classify_batch
from gyricstab.theory.gyric import GyricSystem
from gyricstab.theory.modes import MODE_FIELDS, Mode
from gyricstab.theory.spectral import (
    cluster_growth,
    damping_clear,
    first_order_growth,
    krein_energy,
    krein_matrix,
    mass_normalize,
    normalized_state_matrix,
    sort_order,
)
from gyricstab.theory.spectrum import analyse_stack
from gyricstab.theory.stability import StabilityWarning, assess
from gyricstab.theory.theorems import (
    REGISTRY,
    THEOREMS,
    Facts,
    theorem_for,
    theorem_index,
    theorem_verdict,
)

J = np.array([[0.0, 1.0], [-1.0, 0.0]])


# ---------------------------------------------------------------- the registry
def _table_before_the_registry(n_neg, n_zero, gz, dz, perv):
    """theorem_verdict as it was written before the registry (np.select over parallel lists)."""
    singular = n_zero > 0
    conds = [gz & dz, gz & (n_neg > 0), singular, n_neg == 0, n_neg % 2 == 1, dz, perv]
    names = ["lagrange_dirichlet", "chetaev_no_gyric", "eigenvalues", "kelvin_tait_chetaev",
             "thomson_tait_chetaev_odd_index", "gyroscopic_stabilization",
             "thomson_tait_chetaev_pervasive"]
    full = np.full(n_neg.shape, "")
    verdicts = [np.where(n_neg > 0, "unstable", np.where(singular, "drift", "stable")),
                np.full(n_neg.shape, "unstable"), full,
                np.where(perv, "asymptotically_stable", "stable"),
                np.full(n_neg.shape, "unstable"), full, np.full(n_neg.shape, "unstable")]
    return (np.select(conds, names, default="eigenvalues").astype(str),
            np.select(conds, verdicts, default="").astype(str))


def test_registry_is_the_theorem_table():
    assert list(THEOREMS) == [t.id for t in REGISTRY]
    assert THEOREMS == {t.id: t.statement for t in REGISTRY}
    assert REGISTRY[-1].id == "eigenvalues"
    grid = np.array(list(itertools.product(range(5), range(3), (False, True), (False, True),
                                           (False, True))), dtype=object).T
    n_neg, n_zero = grid[0].astype(int), grid[1].astype(int)
    gz, dz, perv = (grid[k].astype(bool) for k in (2, 3, 4))
    t, v = theorem_verdict(n_neg, n_zero, gz, dz, perv)
    t_ref, v_ref = _table_before_the_registry(n_neg, n_zero, gz, dz, perv)
    assert t.tolist() == t_ref.tolist() and v.tolist() == v_ref.tolist()
    # the batched precedence (classify_batch) is the scalar one (assess)
    index = theorem_index(Facts(n_neg, n_zero, gz, dz, perv))
    for k in range(len(n_neg)):
        f = Facts(int(n_neg[k]), int(n_zero[k]), bool(gz[k]), bool(dz[k]), bool(perv[k]))
        assert REGISTRY[index[k]] is theorem_for(f)


def test_every_entry_has_a_reason():
    modes = []
    for t in REGISTRY:
        f = Facts(2, 1, False, False, False)
        for verdict in ("asymptotically_stable", "stable", "drift", "unstable"):
            assert t.reason(f, verdict, modes).strip()


def test_batched_free_particle_cites_the_theorem_assess_cites():
    # one coordinate, K = G = D = 0: drift by Lagrange-Dirichlet in both
    z = np.zeros((1, 1, 1))
    out = classify_batch(z, z, z)
    r = assess(GyricSystem(np.eye(1), [[0.0]], [[0.0]], [[0.0]]))
    assert out["decided"].tolist() == [True]
    assert (out["verdict"][0], out["theorem"][0], out["pervasive"][0]) == (
        r.verdict, r.theorem, r.damping_pervasive) == ("drift", "lagrange_dirichlet", False)


def test_batched_verdicts_agree_with_assess_on_textbook_stacks():
    Ks = [np.diag([1.0, 2.0]), np.diag([-1.0, 2.0]), np.diag([-1.0, -2.0]),
          np.diag([0.0, 2.0]), np.diag([1.0, 2.0])]
    Gs = [0.5 * J, 0.5 * J, 5.0 * J, 0.5 * J, 0.0 * J]
    Ds = [0.01 * np.eye(2), 0.01 * np.eye(2), np.zeros((2, 2)), np.diag([0.0, 0.1]),
          np.zeros((2, 2))]
    out = classify_batch(np.stack(Ks), np.stack(Gs), np.stack(Ds))
    for k in range(len(Ks)):
        with warnings.catch_warnings():
            warnings.simplefilter("error", StabilityWarning)
            r = assess(GyricSystem(np.eye(2), Gs[k], Ds[k], Ks[k]))
        if out["decided"][k]:
            assert (out["verdict"][k], out["theorem"][k]) == (r.verdict, r.theorem), k
            assert out["max_real"][k] == pytest.approx(r.max_real, abs=1e-12)
    assert out["decided"].sum() >= 4


# ---------------------------------------------------------------- spectral toolkit
def test_mass_normalization_batched_is_the_single_one():
    rng = np.random.default_rng(3)
    T = rng.normal(size=(6, 4, 4))
    M = T @ np.swapaxes(T, -1, -2) + 4 * np.eye(4)
    S = rng.normal(size=(6, 4, 4))
    K = S + np.swapaxes(S, -1, -2)
    G = S - np.swapaxes(S, -1, -2)
    D = S @ np.swapaxes(S, -1, -2)
    stack = mass_normalize(M, G, D, K)
    for k in range(6):
        one = mass_normalize(M[k], G[k], D[k], K[k])
        for a, b in zip(one, stack, strict=True):
            np.testing.assert_array_equal(a, b[k])
    Li = stack.inverse_factor
    np.testing.assert_allclose(Li @ M @ np.swapaxes(Li, -1, -2), np.broadcast_to(np.eye(4),
                               M.shape), atol=1e-13)
    assert np.array_equal(stack.gyric, -np.swapaxes(stack.gyric, -1, -2))
    assert np.array_equal(stack.stiffness, np.swapaxes(stack.stiffness, -1, -2))


def test_sort_order_on_the_upper_half_plane_is_the_sweeps_order():
    # the sweep and the simulator sort by (Im, Re); on Im >= 0 that is the one order
    rng = np.random.default_rng(5)
    w = np.round(rng.normal(size=40) + 1j * np.abs(rng.normal(size=40)), 1)
    assert sort_order(w).tolist() == np.lexsort((w.real, w.imag)).tolist()


def test_krein_energy_gives_the_signatures_assess_reports():
    # gyroscopically stabilized, weakly damped: the slow mode has negative signature
    K, G, D = np.diag([-1.0, -2.0]), 5.0 * J, 1e-4 * np.eye(2)
    r = assess(GyricSystem(np.eye(2), G, D, K))
    w, X = np.linalg.eig(normalized_state_matrix(K, G, D))
    up = w.imag > 0
    order = np.argsort(w.imag[up])
    u = X[:2, up][:, order].T
    signs = np.sign(krein_energy(u, np.stack([G, G]), w.imag[up][order])).astype(int)
    assert signs.tolist() == [m.krein for m in r.modes] == [-1, 1]
    # the matrix form on one eigenvector is the energy
    H = krein_matrix(u[0][:, None], G, w.imag[up][order][0])
    assert H[0, 0].real == pytest.approx(krein_energy(u[:1], G[None], w.imag[up][order][:1])[0])


def test_first_order_growth_single_mode_and_cluster_agree():
    # one oscillator m = 2, d = 0.4, k = 8 in normalized coordinates: -d / (2 m) = -0.1
    Km, Dm = np.array([[4.0]]), np.array([[0.2]])
    fo = first_order_growth(np.array([[1.0 + 0j]]), np.zeros((1, 1, 1)), Dm[None],
                            np.array([2.0]))
    g, s = cluster_growth(np.eye(1, dtype=complex), Dm,
                          krein_matrix(np.eye(1, dtype=complex), np.zeros((1, 1)), 2.0), 2.0)
    assert fo.growth[0] == pytest.approx(-0.1) and g[0] == pytest.approx(-0.1) and s == [1]
    lam = np.linalg.eigvals(normalized_state_matrix(Km, np.zeros((1, 1)), Dm))
    assert lam.real[0] == pytest.approx(-0.1, rel=1e-12)


def test_damping_clear_is_the_pervasiveness_assess_finds():
    K = np.diag([1.0, 4.0])
    for d, pervasive in ((np.diag([1e-12, 1e-12]), True), (np.diag([1e-12, 0.0]), False)):
        r = assess(GyricSystem(np.eye(2), np.zeros((2, 2)), d, K))
        assert r.damping_pervasive is pervasive
        u = np.eye(2)
        act = np.linalg.norm(d @ u, axis=0)
        clear = damping_clear(np.stack([K, K]), np.zeros((2, 2, 2)), np.stack([d, d]),
                              np.array([1.0, 2.0]), act)
        assert bool(np.all(clear)) is pervasive


# ---------------------------------------------------------------- one Mode type
def test_report_modes_keep_their_fields():
    r = assess(GyricSystem(np.eye(2), 0.5 * J, 0.01 * np.eye(2), np.diag([1.0, 2.0])))
    d = r.modes[0].to_dict()
    assert list(d) == list(MODE_FIELDS)
    assert list(r.to_pandas().columns) == [k for k in MODE_FIELDS if k != "participation"]


def test_simulator_modes_expressed_as_mode():
    system = gs.plate_antenna()
    lin = gs.linearize(system)
    for lm in linear_modes(system, lin):
        m = Mode.from_eigenvalue(lm.eigenvalue, lm.label, index=lm.index, vector=lm.vector,
                                 attitude_fraction=lm.attitude_fraction,
                                 drift_vector=lm.drift_vector, orbit_rate=lin.orbit_rate)
        assert (m.index, m.eigenvalue, m.label) == (lm.index, lm.eigenvalue, lm.label)
        assert (m.is_attitude, m.is_drift, m.defective) == (lm.is_attitude, lm.is_drift,
                                                            lm.is_drift)
        d = m.to_dict()
        assert d["index"] == lm.index and ("drift_vector" in d) == lm.is_drift
        assert len(d["vector"]) == 18


# ---------------------------------------------------------------- the batch decides as assess
SYSTEMS = Path(__file__).resolve().parents[1] / "sweeps" / "systems"


def _stack(systems):
    """Mass-normalized stacks of gs.linearize's matrices (as the sweep normalizes them)."""
    lins = [gs.linearize(s) for s in systems]
    M, G, D, K = (np.stack([getattr(lin, a) for lin in lins])
                  for a in ("mass", "gyric", "damping", "stiffness"))
    _, Gm, Dm, Km = mass_normalize(M, G, D, K)
    return lins, Km, Gm, Dm


def _assert_as_assess(lins, out, cheap=True):
    """Every column of classify_batch equals assess at every point: verdict, theorem, max
    real part (to 1e-6 |lambda| plus the resolution), min damping ratio (1e-6 relative),
    pervasiveness (None only on unstable rows), counts; every point decided in the batch
    (and, with cheap, by its screen, not the batched analysis)."""
    assert out["decided"].all()
    if cheap:
        assert not out["analysed"].any()
    for i, lin in enumerate(lins):
        with warnings.catch_warnings():
            warnings.simplefilter("error", StabilityWarning)
            r = assess(lin)
        where = (i, r.verdict, r.theorem)
        assert (out["verdict"][i], out["theorem"][i]) == (r.verdict, r.theorem), where
        lam = max(abs(m.eigenvalue) for m in r.modes)
        res = max(m.resolution for m in r.modes)
        assert abs(out["max_real"][i] - r.max_real) <= 1e-6 * lam + res, where
        zetas = [m.damping_ratio for m in r.modes if not math.isnan(m.damping_ratio)]
        assert out["min_damping_ratio"][i] == pytest.approx(min(zetas), rel=1e-6, abs=0), where
        if out["pervasive"][i] is None:
            assert r.verdict == "unstable", where
        else:
            assert out["pervasive"][i] is r.damping_pervasive, where
        assert (out["n_neg"][i], out["n_zero"][i]) == r.inertia["stiffness"][::-1][:2], where


def _grid(base, a, av, b, bv):
    return [base.replace(a, x).replace(b, y) for x in av for y in bv]


def test_batch_decides_the_even_index_by_its_pervasiveness_test():
    # the light-mass plate: K has two negative eigenvalues, the damping is pervasive
    # (Thomson-Tait-Chetaev): every point went one by one through assess before
    base = gs.load_system(SYSTEMS / "light-masses.toml")
    lins, Km, Gm, Dm = _stack(_grid(base, "orbit.rate", np.geomspace(0.3, 3.0, 4),
                                    "tethers.stiffness", np.geomspace(3e2, 3e5, 5)))
    out = classify_batch(Km, Gm, Dm)
    assert set(out["theorem"]) == {"thomson_tait_chetaev_pervasive"}
    _assert_as_assess(lins, out)


def test_batch_takes_the_first_order_estimates_where_the_real_parts_are_unresolved(
        monkeypatch):
    # low Earth orbit: attitude damping ratios ~1e-12, below the eigenvalues' resolution;
    # some real parts lie within RESOLUTION_BAND of their resolution: for those points the
    # batch computes the resolution as assess does (eig and the inverse of its vectors)
    import gyricstab.theory.classify as classify_mod

    calls = []
    real = classify_mod.eigenvalue_resolution
    monkeypatch.setattr(classify_mod, "eigenvalue_resolution",
                        lambda A: calls.append(len(A)) or real(A))
    base = gs.load_system(SYSTEMS / "leo-plate-120x80.toml")
    lins, Km, Gm, Dm = _stack(_grid(base, "orbit.altitude", np.linspace(300e3, 2000e3, 12),
                                    "tethers.EA", np.geomspace(1e3, 1e7, 10)))
    out = classify_batch(Km, Gm, Dm)
    assert sum(calls) > 0
    assert set(out["verdict"]) == {"asymptotically_stable"}
    _assert_as_assess(lins, out)
    reports = [assess(lin) for lin in lins]
    assert any(m.growth_source == "perturbation" for r in reports for m in r.modes)


def test_batch_decides_drift_with_unresolved_attitude_modes():
    # the LEO antenna: free yaw (a Jordan block the damping does not break) and attitude
    # modes below resolution
    base = gs.load_system(SYSTEMS / "leo-antenna.toml")
    lins, Km, Gm, Dm = _stack(_grid(base, "orbit.altitude", np.linspace(300e3, 2000e3, 5),
                                    "tethers.damping", np.geomspace(0.5, 5e3, 4)))
    out = classify_batch(Km, Gm, Dm)
    assert set(out["verdict"]) == {"drift"}
    _assert_as_assess(lins, out)


def _balance_models(systems):
    """Eq. 54 of plate designs whose corner tethers are shorter than their reach, at the
    model's own balance: for three of them that has both end masses at the plate's centre,
    which gs.equilibrium refuses (OffSideError); as matrices it is a gyric system like any
    other, one whose damping misses a mode (the fourth's masses hang 28 m off the plate on
    tethers the tidal force stretches past their reach)."""
    from gyricstab.core.arrays import SystemArrays
    from gyricstab.core.eq53 import on_design_side, solve_positions
    from gyricstab.core.eq54 import eq54_matrices
    from gyricstab.errors import OffSideError

    models, centre = [], 0
    for s in systems:
        a = SystemArrays.from_system(s)
        guess = np.array([s.p1.position, s.p2.position])
        p, _, _, ok = solve_positions(a, guess)
        assert ok
        if not on_design_side(p, guess):
            centre += 1
            with pytest.raises(OffSideError):
                gs.equilibrium(s)
        m = eq54_matrices(a, p)
        models.append(GyricSystem(m["mass"], m["gyric"], m["damping"],
                                  m["elastic"] + m["centrifugal"] + m["gravity"]))
    M, G, D, K = (np.stack([getattr(g, x) for g in models])
                  for x in ("mass", "gyric", "damping", "stiffness"))
    _, Gm, Dm, Km = mass_normalize(M, G, D, K)
    assert centre == 3
    return models, Km, Gm, Dm


def test_batch_finds_a_mode_the_damping_misses():
    # end masses at the plate's centre on in-plane tethers: an even index, and a yaw mode no
    # tether damps (by symmetry): the damping is not pervasive, the eigenvalues decide
    systems = [gs.plate_antenna(length=120.0, width=80.0, stiffness=k, tether_length=t)
               for k in (1000.0, 1873.817422860383) for t in (50.0, 65.8990314606501)]
    lins, Km, Gm, Dm = _balance_models(systems)
    out = classify_batch(Km, Gm, Dm)
    assert out["theorem"].tolist().count("eigenvalues") >= 3
    assert [out["pervasive"][i] for i in range(len(lins))
            if out["theorem"][i] == "eigenvalues"] == [False] * (out["theorem"] ==
                                                                 "eigenvalues").sum()
    _assert_as_assess(lins, out)


def test_batch_decides_heavy_damping_and_the_plate_variants():
    systems = [gs.plate_antenna(length=120.0, width=80.0, damping=d, rate=r)
               for d in np.geomspace(1e2, 1e5, 4) for r in (0.3, 1.0, 3.0)]
    systems += [gs.plate_antenna(length=120.0, width=80.0, end_mass=m, attach_fraction=f)
                for m in (1.0, 50.0, 2000.0) for f in (0.05, 0.5, 1.0)]
    lins, Km, Gm, Dm = _stack(systems)
    _assert_as_assess(lins, classify_batch(Km, Gm, Dm))


def test_batched_analysis_decides_a_degenerate_pair_as_assess():
    # two identical weakly damped oscillators coupled by nothing: a double eigenvalue, the
    # degenerate form of the first-order estimate (assess's cluster), left by the screen
    # to the batched analysis of assess, which decides it in the batch
    K = np.diag([4.0, 4.0, 9.0])
    D = 1e-17 * np.array([[1.0, 0.5, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 1.0]])
    G = np.zeros((3, 3))
    out = classify_batch(K[None], G[None], D[None])
    r = assess(GyricSystem(np.eye(3), G, D, K))
    assert out["decided"][0] and out["analysed"][0]
    assert (out["verdict"][0], out["theorem"][0]) == (r.verdict, r.theorem)
    assert out["max_real"][0] == r.max_real
    assert {m.growth_source for m in r.modes} == {"perturbation"}
    # the damping splits the pair along its eigenvectors (1, +-1): -d_pm / 2
    assert sorted(m.growth_rate for m in r.modes[:2]) == pytest.approx([-0.75e-17, -0.25e-17])


def test_batched_analysis_is_assess_to_the_bit():
    # the analysis behind assess, on a stack, is the one of each system alone
    base = gs.load_system(SYSTEMS / "reference-antenna.toml")
    lins, Km, Gm, Dm = _stack(_grid(base, "orbit.rate", [0.5, 2.0], "tethers.stiffness",
                                    [3e3, 3e5]))
    both = analyse_stack(Km, Gm, Dm)
    for i in range(len(lins)):
        one = analyse_stack(Km[i:i + 1], Gm[i:i + 1], Dm[i:i + 1])
        for f in ("eigenvalues", "resolution", "growth", "source", "perturbation", "krein",
                  "verdict", "theorem", "pervasive"):
            np.testing.assert_array_equal(getattr(both, f)[i], getattr(one, f)[0], err_msg=f)
        assert both.undamped.margin[i] == one.undamped.margin[0]


def test_batched_analysis_of_mixed_textbook_systems_is_each_alone():
    # singular K (clusters at zero), repeated eigenvalues (clusters of two), gyroscopic
    # stabilization and its loss (off-axis clusters), no damping, damping missing a mode:
    # stacked, the analysis decides each as it decides it alone (the verdicts, theorems,
    # pervasiveness and sources exactly; real parts to rounding, see docs/accuracy.md)
    rng = np.random.default_rng(11)
    Ks, Gs, Ds = [], [], []
    for _ in range(60):
        ev = rng.choice([-2.0, -1.0, 0.0, 1.0, 4.0], size=3)
        Q = np.linalg.qr(rng.normal(size=(3, 3)))[0] if rng.random() < 0.5 else np.eye(3)
        G = rng.normal(size=(3, 3)) * rng.choice([0.0, 0.5, 5.0])
        B = rng.normal(size=(3, int(rng.integers(0, 4)))) * rng.choice([0.0, 1e-3, 1.0])
        Ks.append(Q @ np.diag(ev) @ Q.T)
        Gs.append(G - G.T)
        Ds.append(B @ B.T)
    Km, Gm, Dm = (np.stack(x) for x in (Ks, Gs, Ds))
    both = analyse_stack(Km, Gm, Dm)
    assert len(set(both.theorem)) >= 4
    for i in range(len(Ks)):
        one = analyse_stack(Km[i:i + 1], Gm[i:i + 1], Dm[i:i + 1])
        for f in ("verdict", "theorem", "pervasive", "source", "on_axis", "defective"):
            np.testing.assert_array_equal(getattr(both, f)[i], getattr(one, f)[0], err_msg=f)
        np.testing.assert_allclose(both.growth[i], one.growth[0], rtol=1e-12, atol=1e-15)


# ---------------------------------------------------------------- decoupled blocks
def test_aligned_designs_split_in_plane_from_out_of_plane_and_tilted_ones_do_not():
    """The state matrix of an aligned symmetric design has exact zeros between the in-plane
    coordinates (pitch, end-mass x and z) and the out-of-plane ones (roll, yaw, end-mass y);
    a tilted design couples them all."""
    from systems import random_design

    from gyricstab.theory.spectral import coupled_blocks

    aligned = gs.linearize(gs.plate_antenna(length=120.0, width=80.0))
    names = aligned.coordinates
    blocks = coupled_blocks(aligned.state_matrix())
    # each block holds coordinates and their rates (state index i + 9)
    assert [sorted(b.tolist()) for b in blocks] == [
        sorted(b[b < 9].tolist() + (b[b < 9] + 9).tolist()) for b in blocks]
    assert {frozenset(names[i] for i in b if i < 9) for b in blocks} == {
        frozenset({"theta1", "theta3", "p1_y", "p2_y"}),
        frozenset({"theta2", "p1_x", "p1_z", "p2_x", "p2_z"})}
    tilted = gs.linearize(random_design(0))
    assert len(coupled_blocks(tilted.state_matrix())) == 1


def test_block_eig_is_the_spectrum_of_the_whole():
    """On permuted block-diagonal stacks: the eigenvalues of numpy.linalg.eig of the whole
    (to 1e-13 of the norm), eigenvectors that satisfy A X = X w and vanish off their block;
    one nonzero coupling entry, however small, keeps the whole together."""
    from gyricstab.theory.spectral import block_eig, coupled_blocks

    rng = np.random.default_rng(7)
    perm = rng.permutation(7)
    A = np.zeros((20, 7, 7))
    A[:, :3, :3] = rng.standard_normal((20, 3, 3))
    A[:, 3:, 3:] = rng.standard_normal((20, 4, 4))
    A = A[:, perm][:, :, perm]
    blocks = coupled_blocks(A)
    assert sorted(len(b) for b in blocks) == [3, 4]
    w, X = block_eig(A)
    ref = np.linalg.eigvals(A)
    for a, b in zip(w, ref, strict=True):
        d = np.abs(a[:, None] - b[None, :])
        assert d.min(-1).max() < 1e-13 * 10 and d.min(0).max() < 1e-13 * 10
    assert np.allclose(A @ X, X * w[:, None, :], atol=1e-12)
    for b, cols in zip(blocks, np.split(np.arange(7), np.cumsum([len(b) for b in blocks]))[:-1],
                       strict=True):
        off = np.setdiff1d(np.arange(7), b)
        assert np.all(X[:, off[:, None], cols] == 0)
    assert np.array_equal(block_eig(A, vectors=False), w)
    A[3, perm[0], perm[5]] = 1e-300                      # couples the two blocks
    assert len(coupled_blocks(A)) == 1


def test_the_near_axis_estimates_by_block_are_those_of_the_whole(monkeypatch):
    """classify_batch solves the near-axis modes' pencils on their own coordinate block where
    the design decouples (inverse iteration, the undamped modes, the pervasive-damping
    margin's solve). On weakly damped LEO and plate stacks it gives what the whole 9 x 9
    solves give: the same verdicts, theorems and pervasiveness, the largest real parts to
    1e-9 of themselves."""
    import gyricstab.theory.classify as classify_module
    from gyricstab.analysis import sweep as sweep_module
    from gyricstab.theory.spectral import coupled_blocks

    for system, axes in [
        (gs.plate_antenna(length=120.0, width=80.0, altitude=500e3, EA=1e5, damping=5.0),
         {"orbit.altitude": [300e3, 800e3, 1500e3], "tethers.damping": [0.5, 50.0, 5e3]}),
        (gs.plate_antenna(length=120.0, width=80.0),
         {"orbit.rate": [0.5, 1.0, 2.0], "tethers.damping": [0.2, 20.0, 2e3]}),
    ]:
        plan = sweep_module.sweep_plan(system, axes)
        vals = plan.values(0, plan.n_points)
        nm = sweep_module._batched_points(plan, vals, sweep_module.empty_columns(len(vals)),
                                          sweep_module._PointSystems(plan, vals)).normalized
        split = classify_batch(nm.Km, nm.Gm, nm.Dm)
        whole_groups = classify_module._coordinate_groups
        blocks = coupled_blocks(normalized_state_matrix(nm.Km, nm.Gm, nm.Dm))
        assert len(whole_groups(blocks, 9)[0]) == 2
        monkeypatch.setattr(classify_module, "_coordinate_groups", lambda blocks, n: (
            [np.arange(n)], np.zeros(2 * n, dtype=int)))
        whole = classify_batch(nm.Km, nm.Gm, nm.Dm)
        monkeypatch.undo()
        assert split["decided"].all() and not split["analysed"].any()
        for key in ("verdict", "theorem", "pervasive", "n_neg", "n_zero"):
            assert split[key].tolist() == whole[key].tolist(), key
        np.testing.assert_allclose(split["max_real"], whole["max_real"], rtol=1e-9, atol=0)
