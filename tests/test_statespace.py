"""State-space models (gyricstab.analysis.statespace): A and B against the nonlinear equations, the
python-control export, files, a first LQR design, and the ``export`` command."""

from __future__ import annotations

import re

import numpy as np
import pytest
import scipy.io
from scipy.optimize import linear_sum_assignment
from systems import asymmetric_system

import gyricstab as gs
from gyricstab.analysis.statespace import (
    INPUT_GROUPS,
    STATE_NAMES,
    input_matrix,
    save,
    to_control,
    to_statespace,
)
from gyricstab.cli import main
from gyricstab.core.dynamics import EquationsOfMotion
from gyricstab.core.kinematics import E2, skew
from gyricstab.errors import ParameterError

#: Step of the complex-step derivatives: far below any rounding, no cancellation.
H = 1e-20


@pytest.fixture(scope="module")
def asym():
    return gs.linearize(asymmetric_system(rate=1.3))


@pytest.fixture(scope="module")
def reference():
    return gs.linearize(gs.plate_antenna())


def x_to_Y(wc: float) -> np.ndarray:
    """T with dY = T x: x = (dtheta, dp, dtheta', dp'), Y = (w_R, p', theta, p);
    dw_R = dtheta' - w_c e2^x dtheta, the other parts identity."""
    T = np.zeros((18, 18))
    T[0:3, 9:12] = np.eye(3)
    T[0:3, 0:3] = -wc * skew(E2)
    T[3:9, 12:18] = np.eye(6)
    T[9:12, 0:3] = np.eye(3)
    T[12:18, 3:9] = np.eye(6)
    return T


def complex_step_AB(lin) -> tuple[np.ndarray, np.ndarray]:
    """A and B of x' = T^-1 f(Y0 + T x, u), by complex step on the nonlinear equations."""
    system = lin.system
    eom = EquationsOfMotion(system)
    Y0 = eom.equilibrium_state(lin.equilibrium).astype(complex)
    T = x_to_Y(lin.orbit_rate)
    T_inv = np.linalg.inv(T)
    A = np.empty((18, 18))
    for j in range(18):
        A[:, j] = (T_inv @ eom(0.0, Y0 + 1j * H * T[:, j], np.zeros(9))).imag / H
    B = np.empty((18, 9))
    for j in range(9):
        du = np.zeros(9, dtype=complex)
        du[j] = 1j * H
        B[:, j] = (T_inv @ eom(0.0, Y0, du)).imag / H
    return A, B


def assert_matches(X, X_ref, rtol):
    """Every entry within rtol of the largest entry of its row *and* of its column of X_ref
    (the rows and columns carry different units); an all-zero row must be zero."""
    err = np.abs(X - X_ref)
    ref = np.abs(X_ref)
    row = ref.max(axis=1, keepdims=True)
    col = ref.max(axis=0, keepdims=True)
    assert np.all(err[row[:, 0] == 0] == 0)
    scale = np.minimum(np.where(row > 0, row, np.inf), col)
    worst = float(np.max(err / scale))
    assert worst <= rtol, f"relative error {worst:.3e} > {rtol:.1e}"
    return worst


def test_A_and_B_match_complex_step_of_the_nonlinear_equations(asym):
    A_cs, B_cs = complex_step_AB(asym)
    model = to_statespace(asym)
    assert assert_matches(model.A, A_cs, 1e-7) < 1e-12  # measured: ~3e-15
    assert assert_matches(model.B, B_cs, 1e-7) < 1e-12
    # The nonlinear equations are in equilibrium at Y0, so the expansion point is right.
    eom = EquationsOfMotion(asym.system)
    assert np.max(np.abs(eom(0.0, eom.equilibrium_state(asym.equilibrium)))) < 1e-9


def test_the_comparison_detects_a_B_without_the_centroid_moment(asym):
    """The check above must be able to fail: drop the moment c_i x F_i / m_i of the end-mass
    forces (or their reaction on the centroid) and B no longer matches."""
    _, B_cs = complex_step_AB(asym)
    Bq = input_matrix(asym)
    no_moment = Bq.copy()
    no_moment[0:3, 3:9] = 0.0
    no_reaction = Bq.copy()
    no_reaction[3:9, 3:9] = np.eye(6)
    for Bq_wrong in (no_moment, no_reaction):
        B_wrong = np.vstack([np.zeros((9, 9)), asym.mass_inverse() @ Bq_wrong])
        with pytest.raises(AssertionError):
            assert_matches(B_wrong, B_cs, 1e-3)


def test_a_force_on_an_end_mass_does_not_spin_the_body_instantly(asym):
    """Physics of B: a point force on P_i reaches R only through the tethers, so at the
    instant it is applied it accelerates no body rotation (theta'' row), while the couple
    does: tau_i / I_R for a diagonal body inertia."""
    model = to_statespace(asym)
    theta_dd = model.B[9:12]
    assert np.max(np.abs(theta_dd[:, 3:9])) < 1e-14 * np.max(np.abs(model.B))
    I_R = asym.system.body.inertia_matrix
    np.testing.assert_allclose(theta_dd[:, 0:3], np.linalg.inv(I_R), rtol=1e-12, atol=0)


def match(a, b):
    """Pair two sets of eigenvalues by the assignment of least total distance."""
    r, c = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    return a[r], b[c]


def test_control_statespace_has_the_names_and_the_poles(asym):
    sys = to_control(asym, name="asym")
    assert sys.name == "asym"
    assert sys.state_labels == list(STATE_NAMES)
    assert sys.state_labels[:3] == ["theta1", "theta2", "theta3"]
    assert sys.state_labels[9] == "theta1_dot" and sys.state_labels[-1] == "p2_z_dot"
    assert sys.input_labels == [n for g in INPUT_GROUPS.values() for n in g]
    assert sys.input_labels[:4] == ["tau1", "tau2", "tau3", "F1_x"]
    assert sys.output_labels == list(asym.coordinates)
    assert (sys.nstates, sys.ninputs, sys.noutputs) == (18, 9, 9)
    lam = asym.eigenvalues()
    poles = np.asarray(sys.poles())
    a, b = match(poles, lam)
    scale = np.max(np.abs(lam))
    assert np.max(np.abs(a - b)) <= 1e-9 * scale
    # ... and the match is not vacuous: the system has 18 distinct, non-zero poles.
    assert np.min(np.abs(lam)) > 1e-3 * scale
    assert to_control(asym).name == asym.system.name


def test_orbit_time_poles_are_eigenvalues_over_wc(asym):
    wc = asym.orbit_rate
    assert wc == pytest.approx(1.3)
    sys = to_control(asym, time_unit="orbit")
    lam = asym.eigenvalues() / wc
    a, b = match(np.asarray(sys.poles()), lam)
    assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(lam))
    si = to_statespace(asym)
    orbit = to_statespace(asym, time_unit="orbit")
    np.testing.assert_array_equal(orbit.A, si.A / wc)
    np.testing.assert_array_equal(orbit.B, si.B / wc)
    assert orbit.time_unit == "orbit" and orbit.orbit_rate == wc


def test_input_and_output_selection(asym):
    full = to_statespace(asym)
    part = to_statespace(asym, inputs=("force_P2", "torque"), outputs=["theta3", "p1_x_dot"])
    assert part.input_names == ("F2_x", "F2_y", "F2_z", "tau1", "tau2", "tau3")
    np.testing.assert_array_equal(part.B, full.B[:, [6, 7, 8, 0, 1, 2]])
    assert part.output_names == ("theta3", "p1_x_dot")
    x = np.arange(18.0)
    np.testing.assert_array_equal(part.C @ x, [2.0, 12.0])
    assert part.D.shape == (2, 6) and not part.D.any()
    assert to_statespace(asym, outputs="states").C.shape == (18, 18)
    with pytest.raises(ValueError, match="read-only"):
        full.A[0, 0] = 1.0


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"inputs": ("torque", "force_P3")}, "inputs = 'force_P3'"),
        ({"inputs": ("torque", "torque")}, "inputs"),
        ({"inputs": ()}, "inputs"),
        ({"outputs": ["theta4"]}, "outputs = 'theta4'"),
        ({"outputs": ["theta1", "theta1"]}, "outputs"),
        ({"time_unit": "min"}, "time_unit = 'min'"),
    ],
)
def test_bad_selection_is_a_parameter_error(asym, kwargs, field):
    with pytest.raises(ParameterError, match=re.escape(field)):
        to_statespace(asym, **kwargs)


@pytest.mark.parametrize("time_unit", ["s", "orbit"])
def test_npz_round_trip(asym, tmp_path, time_unit):
    model = to_statespace(asym, time_unit=time_unit)
    path = save(asym, tmp_path / "m.npz", time_unit=time_unit)
    with np.load(path) as f:  # no pickles needed
        for k in "ABCD":
            np.testing.assert_array_equal(f[k], getattr(model, k))
        assert tuple(f["state_names"]) == STATE_NAMES
        assert tuple(f["input_names"]) == model.input_names
        assert tuple(f["output_names"]) == model.output_names
        assert float(f["w_c"]) == asym.orbit_rate
        assert str(f["time_unit"]) == time_unit


def test_mat_round_trip(asym, tmp_path):
    model = asym.to_statespace(inputs=("torque", "force_P1"))
    path = asym.save(tmp_path / "m.mat", inputs=("torque", "force_P1"))
    f = scipy.io.loadmat(path)
    for k in "ABCD":
        np.testing.assert_array_equal(f[k], getattr(model, k))
    names = lambda cell: tuple(str(c[0]) for c in cell.ravel())  # noqa: E731
    assert names(f["state_names"]) == STATE_NAMES
    assert names(f["input_names"]) == model.input_names
    assert names(f["output_names"]) == model.output_names
    assert f["w_c"].item() == asym.orbit_rate
    assert str(f["time_unit"][0]) == "s"


def test_save_rejects_other_suffixes(asym, tmp_path):
    bad = tmp_path / "model.csv"
    with pytest.raises(ParameterError, match=re.escape(str(bad))):
        save(asym, bad)
    assert not bad.exists()
    with pytest.raises(ParameterError, match="writable"):
        save(asym, tmp_path / "no-such-dir" / "m.npz")


def test_lqr_attitude_control_of_the_drifting_reference_antenna(reference):
    """The reference antenna drifts in yaw (a double eigenvalue at 0); torque feedback
    designed by LQR on the exported model makes every closed-loop eigenvalue decay."""
    import control

    open_loop = reference.eigenvalues()
    assert np.max(open_loop.real) > -1e-12  # not asymptotically stable: the yaw pair at 0

    sys = reference.to_control(inputs="torque")
    attitude = [sys.find_state(n) for n in ("theta1", "theta2", "theta3", "theta1_dot",
                                             "theta2_dot", "theta3_dot")]
    Q = np.zeros((18, 18))
    Q[attitude, attitude] = 1.0  # rad^2, (rad/s)^2
    R = np.eye(3) / 1.0e5**2  # a torque of 1e5 N m costs as much as 1 rad
    K, _, _ = control.lqr(sys, Q, R)
    closed = np.linalg.eigvals(sys.A - sys.B @ K)
    assert np.max(closed.real) < 0
    # Clearly, not marginally: every closed-loop mode decays 10x faster than the slowest
    # decaying open-loop mode (an attitude mode with Re = -9.3e-6 rad/s); measured -1.7e-3.
    slowest_open = np.max(open_loop.real[np.abs(open_loop) > 1e-6])
    assert np.max(closed.real) < 10.0 * slowest_open


def test_linearized_system_methods_forward(asym, tmp_path):
    """LinearizedSystem.to_statespace / to_control / save pass every argument on: each
    result is checked against the complex-step derivatives of the nonlinear equations."""
    A_cs, B_cs = complex_step_AB(asym)
    wc = asym.orbit_rate
    m = asym.to_statespace(inputs="force_P2", outputs="states", time_unit="orbit")
    assert m.time_unit == "orbit" and m.input_names == ("F2_x", "F2_y", "F2_z")
    assert m.output_names == STATE_NAMES
    assert_matches(m.A, A_cs / wc, 1e-10)
    # (a column block of B has rows that are zero but for rounding: compare to B's size)
    atol = 1e-12 * np.abs(B_cs).max()
    np.testing.assert_allclose(m.B, B_cs[:, 6:9] / wc, rtol=1e-9, atol=atol / wc)
    np.testing.assert_array_equal(m.C, np.eye(18))
    sys = asym.to_control(inputs="torque", outputs=["theta2"], name="x")
    assert sys.name == "x" and sys.input_labels == ["tau1", "tau2", "tau3"]
    assert sys.output_labels == ["theta2"]
    assert_matches(sys.A, A_cs, 1e-10)
    np.testing.assert_allclose(sys.B, B_cs[:, 0:3], rtol=1e-9, atol=atol)
    np.testing.assert_array_equal(sys.C, np.eye(18)[[1]])
    path = asym.save(tmp_path / "a.npz", inputs="force_P1", time_unit="orbit")
    assert path == tmp_path / "a.npz"
    with np.load(path) as f:
        assert str(f["time_unit"]) == "orbit"
        assert tuple(f["input_names"]) == ("F1_x", "F1_y", "F1_z")
        assert tuple(f["output_names"]) == asym.coordinates
        assert_matches(f["A"], A_cs / wc, 1e-10)
        np.testing.assert_allclose(f["B"], B_cs[:, 3:6] / wc, rtol=1e-9, atol=atol / wc)


def test_core_does_not_import_control():
    import subprocess
    import sys

    code = ("import sys, gyricstab, gyricstab.analysis.statespace, gyricstab.analysis.linearize; "
            "print('control' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


# -- command line ---------------------------------------------------------------------------
@pytest.fixture
def system_file(tmp_path):
    from gyricstab.model.io import write_system

    path = tmp_path / "antenna.toml"
    write_system(gs.plate_antenna(length=120.0, width=80.0, name="cli test antenna"), path)
    return path


@pytest.mark.parametrize(("suffix", "time_unit"), [(".npz", "s"), (".mat", "orbit")])
def test_export_cli_writes_the_model(system_file, tmp_path, capsys, suffix, time_unit):
    out = tmp_path / f"model{suffix}"
    assert main(["export", str(system_file), "-o", str(out), "--time-unit", time_unit]) == 0
    printed = capsys.readouterr().out.strip().splitlines()
    assert len(printed) == 1
    assert str(out) in printed[0] and "18 states, 9 inputs" in printed[0]
    lin = gs.linearize(gs.load_system(system_file))
    A = np.load(out)["A"] if suffix == ".npz" else scipy.io.loadmat(out)["A"]
    np.testing.assert_allclose(A, to_statespace(lin, time_unit=time_unit).A, rtol=1e-12,
                               atol=0)


def test_export_cli_bad_suffix_exits_2(system_file, tmp_path, capsys):
    out = tmp_path / "model.txt"
    assert main(["export", str(system_file), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "model.txt" in err[0] and ".npz" in err[0]
    assert not out.exists()


def test_export_cli_missing_system_exits_2(tmp_path, capsys):
    assert main(["export", str(tmp_path / "none.toml"), "-o", str(tmp_path / "m.npz")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


# -- eccentric orbits ---------------------------------------------------------------------------
def test_state_space_of_an_eccentric_orbit_is_refused_at_linearize():
    eccentric = gs.plate_antenna(length=120.0, width=80.0).replace("orbit.eccentricity", 0.3)
    for export in (to_statespace, to_control, gs.to_statespace, gs.to_control):
        with pytest.raises(ParameterError, match=r"orbit\.eccentricity = 0\.3: expected 0 "):
            export(gs.linearize(eccentric))


def test_export_cli_refuses_an_eccentric_orbit(tmp_path, capsys):
    from gyricstab.model.io import write_system

    path = tmp_path / "eccentric.toml"
    write_system(gs.plate_antenna().replace("orbit.eccentricity", 0.3), path)
    out = tmp_path / "m.npz"
    assert main(["export", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "orbit.eccentricity = 0.3" in err[0] and "circular" in err[0]
    assert not out.exists()
