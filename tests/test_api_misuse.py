"""Python API misuse (issue 14): each a GyricstabError naming the argument, before any work."""

from __future__ import annotations

import importlib
import math
import warnings

import numpy as np
import pytest

import gyricstab as gs
from gyricstab.analysis import simulate as simulate_module
from gyricstab.errors import GyricstabError, MatrixError, ParameterError


@pytest.fixture(scope="module")
def plate():
    return gs.plate_antenna()


def refused(call, field: str, words: str) -> ParameterError:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ParameterError) as err:
            call()
    assert err.value.field == field, str(err.value)
    assert words in str(err.value), str(err.value)
    return err.value


def test_a_span_beyond_the_sample_limit_is_refused_before_any_work(plate, monkeypatch):
    """orbits=1e9 was a numpy MemoryError ("1.46 TiB") after the equilibrium; now refused
    first, saying the limit and the count."""
    def no_work(*args, **kwargs):
        raise AssertionError("the equilibrium was solved before the span was refused")

    monkeypatch.setattr(simulate_module, "solve_equilibrium", no_work)
    err = refused(lambda: gs.simulate(plate, orbits=1e9), "orbits",
                  f"at most {simulate_module.MAX_SAMPLES} output samples")
    assert "2e+11" in str(err)          # 1e9 orbits x 200 samples per orbit
    refused(lambda: gs.simulate(plate, duration=1e12), "duration", "output samples")
    refused(lambda: gs.simulate(plate, orbits=2.0, t_eval=np.linspace(0, 1, 10**6 + 1)),
            "t_eval", "at most 1000000")
    # at the limit: 5000 orbits at 200 samples is 10^6 + 1 samples (refused); 4999 orbits
    # passes the check and goes on to the work (here the stand-in that stops it)
    refused(lambda: gs.simulate(plate, orbits=5000), "orbits", "1e+06")
    with pytest.raises(AssertionError, match="the equilibrium was solved"):
        gs.simulate(plate, orbits=4999)


@pytest.mark.parametrize("t_eval", [[0.0, math.nan, 1.0], [0.0, 1.0, 1.0], [1.0, 0.5],
                                    [0.0, math.inf]])
def test_t_eval_must_be_finite_and_increasing(plate, t_eval):
    """A NaN was an IndexError from inside the integrator; a repeated time was accepted."""
    refused(lambda: gs.simulate(plate, orbits=0.5, t_eval=t_eval), "t_eval",
            "finite, increasing times")


def test_a_mode_amplitude_beyond_small_motion_is_refused(plate):
    """mode=0 (the yaw drift), amplitude=1e6 started a spin at 10^6 w_c that ran for ever;
    the refusal names the mode and says to give a large start by `initial`."""
    err = refused(lambda: gs.simulate(plate, orbits=0.1, mode=0, amplitude=1e6),
                  "amplitude", "at most 1 rad per radian of orbit (a drift) along mode 0")
    assert "initial" in str(err)
    # an end-mass mode allows up to the largest end-mass distance at equilibrium
    modes = gs.analysis.linmodes.linear_modes(plate)
    k = next(i for i, m in enumerate(modes) if not m.is_attitude)
    far = float(np.abs(gs.equilibrium(plate).positions).max())
    refused(lambda: gs.simulate(plate, orbits=0.1, mode=k, amplitude=1.01 * far),
            "amplitude", f"at most {far:.6g} m")
    for bad in (math.nan, -1.0, True):
        refused(lambda bad=bad: gs.simulate(plate, orbits=0.1, mode=2, amplitude=bad),
                "amplitude", "a positive number")


def test_a_small_mode_amplitude_still_runs(plate):
    """The limit does not touch a genuine small motion: pitch at 1e-3 rad, the pitch angle
    starts at the amplitude."""
    pitch = next(i for i, m in enumerate(gs.analysis.linmodes.linear_modes(plate))
                 if m.label == "pitch")
    res = gs.simulate(plate, orbits=0.05, mode=pitch, amplitude=1e-3, samples_per_orbit=20)
    assert res.success
    assert abs(abs(res.state("theta2")[0]) - 1e-3) < 1e-12


@pytest.mark.parametrize(("rtol", "words"), [
    (math.nan, "a finite number (not NaN or inf)"), (-1e-3, "a positive number [-]"),
    (0.0, "a positive number [-]"), (math.inf, "a finite number (not NaN or inf)"),
    (True, "a positive number [-], not a boolean"), ("1e-3", "a positive number [-], not a string"),
])
def test_assess_refuses_a_meaningless_rtol(plate, rtol, words):
    """rtol=nan reported an inertia (0, 0, 0) and still said "K > 0, asymptotically
    stable"; a negative rtol was accepted."""
    lin = gs.linearize(plate)
    refused(lambda: gs.assess(lin, rtol=rtol), "rtol", words)
    # the solvers' rtol is a relative tolerance (model.values.relative_tolerance)
    words = words if "finite" in words else "a relative tolerance in [4 eps, 1)"
    refused(lambda: gs.simulate(plate, orbits=0.1, rtol=rtol), "rtol", words)
    refused(lambda: gs.confirm(plate, orbits=0.1, rtol=rtol), "rtol", words)


def test_complex_matrices_are_refused_not_cut_to_their_real_part():
    """The imaginary part was dropped (with a ComplexWarning)."""
    eye = np.eye(2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(MatrixError, match=r"stiffness: complex entry \(1\+0\.5j\) at "
                           r"index \(1, 1\): expected a real matrix"):
            gs.GyricSystem(eye, np.zeros((2, 2)), np.zeros((2, 2)),
                           np.diag([1.0, 1.0 + 0.5j]))
        # a complex dtype holding real numbers is those numbers
        g = gs.GyricSystem(eye.astype(complex), np.zeros((2, 2)), np.zeros((2, 2)), 4 * eye)
    assert g.mass.dtype == float
    assert sorted(np.abs(g.eigenvalues().imag).round(12).tolist()) == [2.0, 2.0, 2.0, 2.0]


def test_linearize_refuses_another_systems_equilibrium(plate):
    """It built matrices of no system from another design's end-mass positions."""
    other = gs.plate_antenna(altitude=500e3)
    err = refused(lambda: gs.linearize(plate, gs.equilibrium(other)), "eq",
                  "the equilibrium of this system")
    assert "a different design" in str(err)
    refused(lambda: gs.linearize(plate, eq="eq"), "eq", "an Equilibrium")
    # an equal system (built twice) is the same design: its equilibrium is accepted
    lin = gs.linearize(plate, gs.equilibrium(gs.plate_antenna()))
    assert np.array_equal(lin.stiffness, gs.linearize(plate).stiffness)


def test_every_refusal_is_a_gyricstab_error_and_a_value_error(plate):
    with pytest.raises(GyricstabError) as err:
        gs.simulate(plate, orbits=1e9)
    assert isinstance(err.value, ValueError)


# -- issue 15: what a user of the Python API meets --------------------------------------------
def test_to_toml_returns_the_text_without_a_path(plate, tmp_path):
    """It needed a path; the text reads back to the same system, and equals the file."""
    text = plate.to_toml()
    assert isinstance(text, str) and text.startswith('name = "plate antenna"')
    path = tmp_path / "a.toml"
    path.write_text(text)
    assert gs.load_system(path) == plate
    assert plate.to_toml(tmp_path / "b.toml") is None
    assert (tmp_path / "b.toml").read_text() == text
    assert plate.to_toml(header="mine").startswith("# mine\nname = ")


def test_plate_antenna_refuses_both_rate_and_altitude():
    """The altitude won silently; neither given is still the normalized w_c = 1."""
    err = refused(lambda: gs.plate_antenna(rate=1e-3, altitude=500e3), "altitude",
                  "give one of rate and altitude, not both")
    assert "rate = 0.001" in str(err)
    assert gs.plate_antenna().orbit.mean_motion == 1.0
    assert gs.plate_antenna(rate=2.0).orbit.mean_motion == 2.0
    assert abs(gs.plate_antenna(altitude=500e3).orbit.mean_motion - 1.1067e-3) < 1e-7


SIGNAL = r"^(theta[123]|tau[123]|[pF][12]_[xyz])(_dot)?$"


def test_signal_names_are_in_one_style(plate):
    """tau_1 stood beside theta1 and p1_x; now tau1, and every signal of to_statespace,
    to_control and simulate's table matches the one pattern."""
    import re

    lin = gs.linearize(plate)
    model = gs.to_statespace(lin, outputs="states")
    names = model.state_names + model.input_names + model.output_names
    assert model.input_names[:4] == ("tau1", "tau2", "tau3", "F1_x")
    sys = gs.to_control(lin)
    names += tuple(sys.input_labels) + tuple(sys.output_labels) + tuple(sys.state_labels)
    res = gs.simulate(plate, orbits=0.05, initial={"theta1": 1e-4}, samples_per_orbit=20)
    cols = [c for c in res.to_pandas().columns
            if c not in ("time_s", "orbits", "jacobi") and not c.startswith("tension_")]
    names += tuple(cols)
    assert len(cols) == 18
    assert [n for n in names if not re.match(SIGNAL, n)] == []


def test_to_control_defaults_to_the_coordinates_and_feedback_needs_the_states(plate):
    """The default outputs are the 9 coordinates (documented); a state-feedback loop needs
    outputs="states": with them, an LQR gain damps the undamped yaw drift."""
    import control

    lin = gs.linearize(plate)
    sys = gs.to_control(lin, inputs="torque")
    assert sys.output_labels == list(gs.analysis.statespace.STATE_NAMES[:9])
    plant = gs.to_control(lin, inputs="torque", outputs="states")
    K, _, _ = control.lqr(plant, np.eye(18), np.eye(3))
    with pytest.raises(ValueError):
        control.feedback(sys, K)
    closed = control.feedback(plant, K)
    assert max(plant.poles().real) > -1e-12 > -1e-6 > max(closed.poles().real)


def test_a_mat_file_reads_back_with_plain_loadmat(plate, tmp_path):
    """Names a cell array of strings, time_unit a string: loadmat with its defaults, with
    simplify_cells, and StateSpaceModel.load all give the names and the matrices."""
    import scipy.io

    from gyricstab.analysis.statespace import StateSpaceModel

    model = gs.to_statespace(gs.linearize(plate), inputs=("force_P2", "torque"),
                             time_unit="orbit")
    path = model.save(tmp_path / "m.mat")
    raw = scipy.io.loadmat(path)
    assert raw["input_names"].shape == (1, 6)
    assert [str(c[0]) for c in raw["input_names"][0]] == list(model.input_names)
    assert str(raw["time_unit"][0]) == "orbit"
    simple = scipy.io.loadmat(path, simplify_cells=True)
    assert simple["time_unit"] == "orbit" and simple["name"] == "plate antenna"
    assert simple["state_names"].tolist() == list(model.state_names)
    assert np.array_equal(simple["B"], model.B)
    for suffix in (".mat", ".npz"):
        back = StateSpaceModel.load(model.save(tmp_path / f"m{suffix}"))
        assert back.input_names == ("F2_x", "F2_y", "F2_z", "tau1", "tau2", "tau3")
        assert back.time_unit == "orbit" and back.orbit_rate == 1.0
        assert all(np.array_equal(getattr(back, k), getattr(model, k)) for k in "ABCD")
    (tmp_path / "bad.mat").write_bytes(b"not a mat file")
    refused(lambda: StateSpaceModel.load(tmp_path / "bad.mat"), "path", "a model file")


def test_a_scaled_preset_rate_keeps_its_base_of_1(tmp_path, capsys):
    """rate's signature default is None now (to refuse it with altitude); a sweep that scales
    preset.rate still scales w_c = 1: each point is plate_antenna(rate=factor)."""
    import pandas as pd

    from gyricstab.cli import main

    spec = tmp_path / "s.toml"
    spec.write_text('name = "s"\nmode = "grid"\n[preset]\nfamily = "plate_antenna"\n'
                    '[[axes]]\npath = "preset.rate"\nscale = true\nvalues = [0.5, 2.0]\n'
                    '[output]\ncsv = "s.csv"\n')
    assert main(["sweep", str(spec), "-q"]) == 0
    df = pd.read_csv(tmp_path / "s.csv")
    for factor, tension in zip(df["scale:preset.rate"], df["min_tension_N"], strict=True):
        expected = gs.equilibrium(gs.plate_antenna(rate=factor)).tensions.min()
        assert tension == pytest.approx(expected, rel=1e-9)
    capsys.readouterr()


def test_a_runaway_start_stops_with_a_status_within_its_evaluation_budget(plate):
    """A start far beyond small motion given by `initial` (a spin at 1e6 w_c, which ran for
    hours) stops with status 3 once max_evaluations are spent: bounded by evaluations, not
    by a clock.  The motion up to the last completed segment is kept."""
    res = gs.simulate(plate, orbits=1.0, initial={"theta3_dot": 1e6}, max_evaluations=500)
    assert (res.success, res.status) == (False, 3)
    assert 500 <= res.nfev < 500 + 50      # a few more: the Jacobian and the result's own
    assert "stopped after 500 right-hand-side evaluations (max_evaluations)" in res.message
    assert len(res.t) >= 1 and res.t[0] == 0.0
    assert res.initial_perturbation[11] == 1e6       # theta3_dot, as given
    # an ordinary run is far inside the default budget (10^6 + 10^5 an orbit), and reaches
    # its end: 3,000 evaluations an orbit here
    ok = gs.simulate(plate, orbits=0.5, initial={"theta1": 1e-3}, samples_per_orbit=20)
    assert ok.success and ok.nfev < 0.05 * simulate_module.MAX_EVALUATIONS_PER_ORBIT
    for bad in (0, -5, 2.5, True):
        refused(lambda bad=bad: gs.simulate(plate, orbits=0.1, max_evaluations=bad),
                "max_evaluations", "a positive integer")


@pytest.mark.parametrize("call", [
    lambda: gs.margins(None),
    lambda: gs.boundary(None, "tethers.length", (80.0, 150.0)),
    lambda: gs.periodic_motion(None, eccentricity=0.05),
    lambda: gs.floquet(None, eccentricity=0.05),
], ids=["margins", "boundary", "periodic_motion", "floquet"])
def test_the_analyses_of_eccentric_orbits_and_margins_refuse_a_non_system(call):
    # they raised AttributeError on None ('NoneType' object has no attribute 'tethers')
    with pytest.raises(ParameterError, match=r"system = None: expected a TetheredSystem"):
        call()


def test_read_sweep_of_a_directory_says_so(tmp_path):
    with pytest.raises(gs.errors.ConfigError, match="a directory, not a sweep CSV"):
        gs.read_sweep(tmp_path)


_PUBLIC_FUNCTIONS = sorted(n for n in gs.__all__ if callable(getattr(gs, n))
                           and not isinstance(getattr(gs, n), type) and n != "bench")


@pytest.mark.parametrize("name", _PUBLIC_FUNCTIONS)
@pytest.mark.parametrize("arg", [None, "nope", 3.5, [], [[1.0, 2.0]], [[float("nan")]]],
                         ids=["None", "str", "float", "empty", "2x1", "nan"])
def test_a_public_function_given_nonsense_raises_only_a_gyricstab_error(name, arg):
    """Every gs.* function's first argument given something absurd: a GyricstabError naming
    it, never numpy's or the OS's own exception (load_system(None) was a TypeError,
    inertia(None) a LinAlgError, is_positive_definite(3.5) an IndexError)."""
    f = getattr(gs, name)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            f(arg)
    except GyricstabError:
        pass
    except TypeError as err:  # Python's own: the call lacks required arguments
        assert "required" in str(err) and "argument" in str(err), (name, arg, err)


# -- the audit of the analyses' arguments: each refused, naming the argument and its value ------
def refused_value(call, field: str, value, words: str) -> ParameterError:
    """``refused``, and the message shows the bad value."""
    from gyricstab.errors import shown

    err = refused(call, field, words)
    assert f"{field} = {shown(value)}: expected" in str(err), str(err)
    return err


def _no_work(*args, **kwargs):
    raise AssertionError("the work started before the argument was refused")


@pytest.mark.parametrize(("kwargs", "field", "value", "words"), [
    ({"rtol": 10.0}, "rtol", 10.0, "a relative tolerance in [4 eps, 1)"),
    ({"rtol": 1e-300}, "rtol", 1e-300, "a relative tolerance in [4 eps, 1)"),
    ({"initial": {"theta1_dot": 1e308}}, "initial['theta1_dot']", 1e308,
     "of magnitude at most 1e+30"),
    ({"initial": {"theta1": math.inf}}, "initial['theta1']", math.inf, "a finite number"),
    ({"initial": {"theta1": "0.1"}}, "initial['theta1']", "0.1", "not a string"),
    ({"initial": [0.1]}, "initial", [0.1], "a mapping of coordinate names to numbers"),
    ({"euler_limit": 4.0}, "euler_limit", 4.0, "0 < euler_limit < pi/2"),
    ({"euler_limit": 0.0}, "euler_limit", 0.0, "0 < euler_limit < pi/2"),
    ({"euler_limit": math.nan}, "euler_limit", math.nan, "a finite number"),
    ({"max_switches": -1}, "max_switches", -1, "an integer >= 0"),
    ({"max_switches": 2.5}, "max_switches", 2.5, "an integer >= 0"),
    ({"samples_per_orbit": True}, "samples_per_orbit", True, "a positive integer"),
    ({"tension_only": "no"}, "tension_only", "no", "True or False"),
], ids=lambda x: x if isinstance(x, str) else None)
def test_simulate_refuses_a_meaningless_argument(plate, kwargs, field, value, words):
    """rtol=10, euler_limit=4 (no Euler stop), max_switches=-1, samples_per_orbit=True (1)
    and tension_only="no" (True) were accepted; rtol=1e-300 ended in numpy's "array must
    not contain infs or NaNs", theta1_dot=1e308 overflowed, initial=[0.1] a TypeError."""
    refused_value(lambda: gs.simulate(plate, orbits=0.1, **kwargs), field, value, words)


def test_simulate_still_takes_its_valid_arguments(plate):
    res = gs.simulate(plate, orbits=0.05, initial={"theta1": np.float64(1e-4)},
                      samples_per_orbit=np.int64(20), euler_limit=1.5, max_switches=0,
                      tension_only=False, rtol=1e-8)
    assert res.success and len(res.t) == 2


@pytest.mark.parametrize(("kwargs", "field", "value", "words"), [
    ({"freq_tol": -0.01}, "freq_tol", -0.01, "a positive number"),
    ({"freq_tol": math.nan}, "freq_tol", math.nan, "a finite number"),
    ({"rate_tol": math.inf}, "rate_tol", math.inf, "a finite number"),
    ({"rate_tol": 0.0}, "rate_tol", 0.0, "a positive number"),
    ({"growth": -1.0}, "growth", -1.0, "a growth factor > 1"),
    ({"growth": 1.0}, "growth", 1.0, "a growth factor > 1"),
    ({"energy": "no"}, "energy", "no", "True or False"),
    ({"amplitude": math.inf}, "amplitude", math.inf, "a finite number"),
    ({"orbits": -1.0}, "orbits", -1.0, "a positive number"),
    ({"periods": 0}, "periods", 0, "a positive number"),
    ({"rtol": 10.0}, "rtol", 10.0, "a relative tolerance in [4 eps, 1)"),
], ids=lambda x: x if isinstance(x, str) else None)
def test_confirm_refuses_a_meaningless_argument_before_any_work(plate, monkeypatch, kwargs,
                                                                field, value, words):
    monkeypatch.setattr(importlib.import_module("gyricstab.analysis.confirm"), "linearize",
                        _no_work)
    refused_value(lambda: gs.confirm(plate, **kwargs), field, value, words)


@pytest.mark.parametrize(("kwargs", "field"), [({"orbits": 1e12}, "orbits"),
                                               ({"periods": 1e12, "modes": "all"}, "periods")])
def test_confirm_refuses_a_span_beyond_the_sample_limit_before_simulating(plate, monkeypatch,
                                                                          kwargs, field):
    """orbits=1e12 was a bare MemoryError (the output times of the span)."""
    monkeypatch.setattr(importlib.import_module("gyricstab.analysis.confirm"), "simulate",
                        _no_work)
    refused_value(lambda: gs.confirm(plate, **kwargs), field, kwargs[field],
                  f"a span of at most {simulate_module.MAX_SAMPLES} output samples")


@pytest.mark.parametrize(("kwargs", "field", "value", "words"), [
    ({"samples": 10**9}, "samples", 10**9, "an integer from 4 to 10000"),
    ({"samples": 64.0}, "samples", 64.0, "an integer from 4 to 10000"),
    ({"steps": 10**9}, "steps", 10**9, "an integer from 1 to 32768"),
    ({"accuracy": -1.0}, "accuracy", -1.0, "a positive number"),
    ({"accuracy": math.nan}, "accuracy", math.nan, "a finite number"),
    ({"rtol": 0.0}, "rtol", 0.0, "a relative tolerance in [4 eps, 1)"),
    ({"rtol": 2.0}, "rtol", 2.0, "a relative tolerance in [4 eps, 1)"),
    ({"eccentricity": "0.1"}, "eccentricity", "0.1", "a number 0 <= e < 1, not a string"),
    ({"eccentricity": True}, "eccentricity", True, "a number 0 <= e < 1, not a boolean"),
    ({"motion": "x"}, "motion", "x", "a PeriodicMotion"),
], ids=lambda x: x if isinstance(x, str) else None)
def test_floquet_refuses_a_meaningless_argument_before_any_work(plate, monkeypatch, kwargs,
                                                                field, value, words):
    """samples=10**9 ran for ever; accuracy=-1, rtol=0 and eccentricity="0.1" were
    accepted; motion="x" was an AttributeError."""
    monkeypatch.setattr(importlib.import_module("gyricstab.analysis.floquet"),
                        "periodic_motion", _no_work)
    eccentric = plate.replace("orbit.eccentricity", 0.05)
    refused_value(lambda: gs.floquet(eccentric, **kwargs), field, value, words)


@pytest.mark.parametrize(("kwargs", "field", "value", "words"), [
    ({"samples": 10**8}, "samples", 10**8, "an integer from 2 to 10000"),
    ({"samples": 1}, "samples", 1, "an integer from 2 to 10000"),
    ({"atol": -1.0}, "atol", -1.0, "a positive absolute tolerance"),
    ({"atol": 0.0}, "atol", 0.0, "a positive absolute tolerance"),
    ({"atol": math.nan}, "atol", math.nan, "a finite number"),
    ({"bounds": ("80", "150")}, "bounds of tethers.length", ("80", "150"),
     "two numbers (lo, hi), not a string"),
    ({"bounds": (True, 150.0)}, "bounds of tethers.length", (True, 150.0),
     "two numbers (lo, hi), not a boolean"),
    ({"bounds": "80"}, "bounds of tethers.length", "80", "two numbers (lo, hi)"),
    ({"relative": "yes"}, "relative", "yes", "True or False"),
], ids=lambda x: x if isinstance(x, str) else None)
def test_boundary_refuses_a_meaningless_argument_before_any_work(plate, monkeypatch, kwargs,
                                                                 field, value, words):
    """samples=10**8 ran for ever; atol=-1 was scipy's bare "xtol too small"; bounds
    ("80", "150") and relative="yes" were accepted."""
    module = importlib.import_module("gyricstab.analysis.boundary")
    monkeypatch.setattr(module, "Evaluator", _no_work)
    monkeypatch.setattr(module, "trace", _no_work)
    args = {"bounds": (80.0, 150.0), **kwargs}
    refused_value(lambda: gs.boundary(plate, "tethers.length", **args), field, value, words)


@pytest.mark.parametrize(("kwargs", "field", "value", "words"), [
    ({"span": 1e300}, "span", 1e300, "a number 1 < span <= 1e+06"),
    ({"span": math.inf}, "span", math.inf, "a number 1 < span <= 1e+06"),
    ({"span": 1.0}, "span", 1.0, "a number 1 < span <= 1e+06"),
    ({"modes": -1}, "modes", -1, "an integer >= 0"),
    ({"modes": 2.5}, "modes", 2.5, "an integer >= 0"),
    ({"modes": True}, "modes", True, "an integer >= 0"),
    ({"paths": 5}, "paths", 5, "a parameter path, or a list of them"),
], ids=lambda x: x if isinstance(x, str) else None)
def test_margins_refuses_a_meaningless_argument_before_any_work(plate, monkeypatch, kwargs,
                                                                field, value, words):
    """span=1e300 was accepted (values beyond the range: a wrong result), modes=-1 gave 8
    modes (a slice [:-1])."""
    monkeypatch.setattr(importlib.import_module("gyricstab.analysis.margins"), "linearize",
                        _no_work)
    args = {"paths": ["tethers.length"], **kwargs}
    refused_value(lambda: gs.margins(plate, **args), field, value, words)


def test_margins_takes_a_single_path_as_one_parameter(plate):
    """paths="orbit.rate" was read letter by letter ("path = 'o'")."""
    rep = gs.margins(plate, "orbit.rate", modes=0, samples=2)
    assert [m.parameter for m in rep.margins] == ["orbit.rate"]


@pytest.mark.parametrize("max_iter", [2.5, "10", -1, 0, True])
def test_equilibrium_refuses_a_max_iter_that_is_not_a_positive_integer(plate, max_iter):
    """2.5 and "10" were TypeErrors, -1 a ConvergenceError after "0 iterations"."""
    refused_value(lambda: gs.equilibrium(plate, max_iter=max_iter), "max_iter", max_iter,
                  "an integer >= 1")


def test_equilibrium_takes_a_numpy_integer_max_iter(plate):
    assert np.array_equal(gs.equilibrium(plate, max_iter=np.int64(50)).p1,
                          gs.equilibrium(plate).p1)


@pytest.mark.parametrize(("where", "words"), [
    ("", "a file to write, not a directory"),
    ("nodir/x.toml", "a file in an existing folder"),
    ("file.toml/x.toml", "a file in an existing folder"),
])
def test_to_toml_refuses_a_path_it_cannot_write(plate, tmp_path, where, words):
    """A directory was an IsADirectoryError, a missing folder a FileNotFoundError."""
    (tmp_path / "file.toml").write_text("")
    path = str(tmp_path / where) if where else str(tmp_path)
    refused_value(lambda: plate.to_toml(path), "path", path, words)


@pytest.mark.parametrize("e", ["0.1", True])
def test_periodic_motion_refuses_an_eccentricity_that_is_not_a_number(plate, e):
    refused(lambda: gs.periodic_motion(plate, e), "eccentricity", "a number 0 <= e < 1")


@pytest.mark.parametrize("name", ["   ", " "])
def test_a_tether_name_of_only_spaces_is_refused(name):
    from gyricstab.model.system import Tether

    refused(lambda: Tether("body", "P1", length=300.0, stiffness=1e4, damping=1.0,
                           attach=(0.0, 0.0, 0.0), name=name),
            "name", "a name with a visible character")


def test_a_deviation_run_from_the_equilibrium_itself_is_refused_not_a_nan_failure(plate):
    """Its default atol scales with the starting perturbation: with none it underflowed and
    Radau failed with numpy's "array must not contain infs or NaNs"."""
    refused(lambda: gs.simulate(plate, orbits=0.1, formulation="deviation"), "formulation",
            "a start off the equilibrium (initial or mode), or an explicit atol")
    run = gs.simulate(plate, orbits=0.01, formulation="deviation", initial={"theta1": 1e-6})
    assert run.success


@pytest.mark.parametrize("mass", [1e-30, 1e-12])
def test_a_negligible_body_mass_is_named_as_the_cause(mass):
    """A body of 1e-30 kg beside 400 kg of end masses makes Eq. 54's reduced masses singular to
    rounding: the error named the mass matrix, not the field (an independent review)."""
    system = gs.plate_antenna().replace("body.mass", mass)
    with pytest.raises(ParameterError, match=r"^body\.mass = 1e-(30|12): expected a body mass "
                                             r"not negligible beside the end masses \(400 kg\)"):
        gs.assess(gs.linearize(system))
    rows = gs.sweep(gs.plate_antenna(), {"body.mass": [mass, 1.0]}, workers=1, progress=False)
    assert rows["message"][0].startswith("ParameterError: body.mass = ")
    assert rows["status"].tolist() == ["error", "ok"]


def test_a_light_body_that_eq54_resolves_is_still_assessed():
    """1e-9 of the end masses (4e-7 kg): the mass matrix passes; the verdict says what
    precision limits."""
    report = gs.assess(gs.linearize(gs.plate_antenna().replace("body.mass", 4e-7)))
    assert report.verdict == "drift"
