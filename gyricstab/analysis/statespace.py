"""State-space models of the linearized antenna, and their export to python-control and files.

One job: from a :class:`~gyricstab.analysis.linearize.LinearizedSystem` to
``(A, B, C, D)`` with named signals, and from there to python-control, .npz or .mat (the
``gyricstab export`` command is in :mod:`gyricstab.cli`).

The first-order form of Eq. 54 with external inputs is

    x' = A x + B u,    y = C x + D u,    x = (dq, dq'),  dq = (dtheta, dp1, dp2)

with the 18 states named ``theta1 .. theta3, p1_x .. p2_z`` (the coordinates, [rad] and [m])
and ``theta1_dot .. p2_z_dot`` (their rates, [rad/s] and [m/s]).  The inputs are grouped:

=============  =====================================  ===============================
group          inputs                                 meaning
=============  =====================================  ===============================
``torque``     ``tau1, tau2, tau3``                   couple on the body R [N m, F_R]
``force_P1``   ``F1_x, F1_y, F1_z``                   force on end mass P1 [N, F_R]
``force_P2``   ``F2_x, F2_y, F2_z``                   force on end mass P2 [N, F_R]
=============  =====================================  ===============================

**Signal names.**  One style everywhere (states, inputs, outputs, and the columns of
:meth:`gyricstab.SimulationResult.to_pandas`): a symbol, then the body or axis index run
together for a body's three components (``theta1``, ``tau1``), or the end mass and
``_axis`` for a vector of an end mass (``p1_x``, ``F1_x``); a rate adds ``_dot``
(``theta1_dot``, ``p1_x_dot``).  (Before version 0.2 the couple was ``tau_1 .. tau_3``.)

**The default outputs** are the 9 coordinates ``theta1 .. p2_z`` (``C`` selects them, 9 x
18): what sensors measure.  A state-feedback gain ``u = -K x`` (from ``control.lqr``, say)
needs the 18 states as outputs: ``outputs="states"``, else ``control.feedback`` refuses the
sizes (see :func:`to_control`).

**The input matrix.**  ``B = [0; M0^-1 Bq]`` with ``Bq`` (9 x 9) the generalized force of
the inputs at the equilibrium (:func:`input_matrix`).  A force ``F_i`` on end mass i does
three things: it pulls P_i, it accelerates the system centroid (which the relative
coordinates p_j feel as ``-m_j / m_T (F_1 + F_2)``), and, applied at ``r + p_i`` from the
system centroid (``r = -sum_j m_j p_j / m_T`` is the body's position), it exerts the moment
``(r + p_i) x F_i = c_i x F_i / m_i`` with ``c_i = sum_j mu_ij p_j``.  So, with 3 x 3 blocks,

    Bq = [[1,  c_1^x / m_1,      c_2^x / m_2    ],
          [0,  1 - m_1 / m_T,    -m_1 / m_T     ],
          [0,  -m_2 / m_T,       1 - m_2 / m_T  ]]

which is the Jacobian of :meth:`gyricstab.core.dynamics.EquationsOfMotion.input_forces` at the
equilibrium; the tests check A and B against complex-step derivatives of the nonlinear
equations.

**Frames.**  The inputs and the outputs are resolved in the body frame F_R: a couple and
forces as body-mounted actuators apply them, and the coordinates (or states) as body-mounted
sensors see them, so each input and its output are power-conjugate (``tau . theta_dot`` and
``F_i . p_i_dot`` are powers).  The states are those of the
:class:`~gyricstab.analysis.linearize.LinearizedSystem`: relative to the equilibrium, in the
frame F_R' that coincides with F_O there.  For a nadir-aligned equilibrium (attitude zero)
F_R' = F_R and nothing is rotated.  About a tilted one (attitude theta0,
``C0 = C_RO(theta0)``), ``B = [0; M0^-1 Bq'(p') blockdiag(C0^T)]`` (the inputs turned into
F_R'; :func:`input_matrix`) and ``C = blockdiag(C0)`` selects (the outputs turned back into
F_R: ``theta1..3`` are then the F_R components of the small rotation from the equilibrium
attitude, ``p1_x..`` the F_R components of the displacements).
:attr:`StateSpaceModel.state_frame` says which.

**Orbit time.**  ``time_unit="orbit"`` measures time in radians of orbit, ``nu = w_c t``
(one orbit is ``2 pi``): ``dx/dnu = (A / w_c) x + (B / w_c) u``.  Only the time axis changes:
the states keep their SI units (rad, m, rad/s, m/s) and the inputs theirs (N m, N), so a gain
designed on the scaled model acts on the same x and u; the poles are the eigenvalues divided
by w_c, i.e. the attitude poles are O(1) instead of O(w_c) (about 1e-3 rad/s in low Earth
orbit), which suits solvers and plots whose defaults assume unit time scales.

Examples
--------
>>> import gyricstab as gs
>>> from gyricstab.analysis.statespace import to_statespace
>>> model = to_statespace(gs.linearize(gs.plate_antenna()), inputs=("torque",))
>>> model.A.shape, model.B.shape, model.C.shape, model.D.shape
((18, 18), (18, 3), (9, 18), (9, 3))
>>> model.input_names
('tau1', 'tau2', 'tau3')
>>> model.state_names[9]
'theta1_dot'
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..core.arrays import SystemArrays
from ..core.eq54 import COORDINATES, STATE_NAMES
from ..core.kinematics import skew
from ..errors import ParameterError
from ..model.system import TetheredSystem

if TYPE_CHECKING:  # pragma: no cover
    import control

    from .linearize import LinearizedSystem

__all__ = [
    "INPUT_GROUPS",
    "STATE_NAMES",
    "TIME_UNITS",
    "StateSpaceModel",
    "check_model_path",
    "input_matrix",
    "save",
    "to_control",
    "to_statespace",
]

#: Input groups and the names of their three inputs, in the order of ``u = (tau, F1, F2)``.
INPUT_GROUPS: dict[str, tuple[str, str, str]] = {
    "torque": ("tau1", "tau2", "tau3"),
    "force_P1": ("F1_x", "F1_y", "F1_z"),
    "force_P2": ("F2_x", "F2_y", "F2_z"),
}

#: Accepted values of ``time_unit``.
TIME_UNITS = ("s", "orbit")

_SUFFIXES = (".npz", ".mat")


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class StateSpaceModel:
    """A linear model ``x' = A x + B u, y = C x + D u`` with named signals.

    Built by :func:`to_statespace`; the arrays are read-only.

    Attributes
    ----------
    A, B, C, D : ndarray
        (n, n), (n, m), (p, n) and (p, m); n = 18 states.
    state_names, input_names, output_names : tuple of str
    time_unit : {"s", "orbit"}
        ``"s"``: time t in seconds.  ``"orbit"``: time ``nu = w_c t`` (A and B divided by
        w_c; the states and inputs keep their SI units, see the module notes).
    orbit_rate : float
        w_c [rad/s].
    name : str
        Name of the system (used as the python-control system name).
    state_frame : str
        The frame of the states: ``"F_R"`` (nadir-aligned equilibrium) or ``"F_R'"`` (a
        tilted one; see the module notes).  Inputs and outputs are in F_R either way.

    Examples
    --------
    >>> import gyricstab as gs
    >>> m = gs.to_statespace(gs.linearize(gs.plate_antenna()), inputs="torque")
    >>> m.A.shape, m.B.shape, m.C.shape
    ((18, 18), (18, 3), (9, 18))
    >>> m.input_names, m.state_names[-1], m.time_unit
    (('tau1', 'tau2', 'tau3'), 'p2_z_dot', 's')
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    time_unit: str
    orbit_rate: float
    name: str
    state_frame: str = "F_R"

    @property
    def nstates(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    @property
    def ninputs(self) -> int:
        """Number of inputs."""
        return self.B.shape[1]

    @property
    def noutputs(self) -> int:
        """Number of outputs."""
        return self.C.shape[0]

    def poles(self) -> np.ndarray:
        """Eigenvalues of A [rad/s; in units of w_c when ``time_unit="orbit"``]."""
        return np.linalg.eigvals(self.A)

    def to_control(self, name: str | None = None) -> control.StateSpace:
        """This model as a :class:`control.StateSpace` with the same signal names.

        Parameters
        ----------
        name : str, optional
            System name; default :attr:`name`.
        """
        import control  # lazily: the numerical core does not depend on python-control

        return control.ss(
            np.array(self.A), np.array(self.B), np.array(self.C), np.array(self.D),
            states=list(self.state_names), inputs=list(self.input_names),
            outputs=list(self.output_names), name=self.name if name is None else name,
        )

    def arrays(self) -> dict[str, np.ndarray]:
        """The content written by :meth:`save`: A, B, C, D, the names, w_c and the units."""
        return {
            "A": np.array(self.A), "B": np.array(self.B), "C": np.array(self.C),
            "D": np.array(self.D),
            "state_names": np.array(self.state_names, dtype=str),
            "input_names": np.array(self.input_names, dtype=str),
            "output_names": np.array(self.output_names, dtype=str),
            "w_c": np.array(self.orbit_rate), "time_unit": np.array(self.time_unit),
            "name": np.array(self.name),
        }

    def save(self, path: str | os.PathLike) -> Path:
        """Write the model to ``path``: ``.npz`` (NumPy) or ``.mat`` (MATLAB, scipy.io).

        Both hold ``A, B, C, D``, ``state_names, input_names, output_names`` (string arrays
        in ``.npz``; in ``.mat`` cell arrays of strings, 1 x n), ``w_c`` [rad/s],
        ``time_unit`` and ``name`` (strings).  Returns the path written.  :meth:`load`
        reads either back.

        In MATLAB, ``m = load("antenna.mat")`` gives ``m.input_names{4}`` = ``'F1_x'`` and
        ``ss(m.A, m.B, m.C, m.D, 'InputName', m.input_names, 'StateName', m.state_names)``.
        In Python, ``scipy.io.loadmat(path, simplify_cells=True)`` gives arrays of str and
        plain strings (without it, MATLAB's cells and char arrays come back as nested
        numpy arrays: ``f["input_names"][0, 3][0]``).

        Raises
        ------
        ParameterError
            The suffix is neither ``.npz`` nor ``.mat``, or the file cannot be written.

        Examples
        --------
        >>> import pathlib, tempfile
        >>> import numpy as np
        >>> import scipy.io
        >>> import gyricstab as gs
        >>> model = gs.to_statespace(gs.linearize(gs.plate_antenna()), inputs="torque")
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     path = model.save(pathlib.Path(tmp) / "antenna.mat")
        ...     f = scipy.io.loadmat(path, simplify_cells=True)
        ...     back = StateSpaceModel.load(path)
        >>> f["input_names"].tolist(), f["time_unit"], f["A"].shape
        (['tau1', 'tau2', 'tau3'], 's', (18, 18))
        >>> back.input_names, bool(np.array_equal(back.A, model.A)), back.time_unit
        (('tau1', 'tau2', 'tau3'), True, 's')
        """
        path = Path(path)
        suffix = check_model_path(path)
        data = self.arrays()
        try:
            if suffix == ".npz":
                with open(path, "wb") as fh:
                    np.savez(fh, **data)
            else:
                from scipy.io import savemat

                for key in ("state_names", "input_names", "output_names"):
                    data[key] = np.array(list(data[key]), dtype=object)  # cell arrays
                data["time_unit"] = self.time_unit
                data["name"] = self.name
                savemat(path, data, appendmat=False, do_compression=True)
        except OSError as err:
            raise ParameterError("path", str(path), f"a writable file ({err.strerror})") from err
        return path


    @classmethod
    def load(cls, path: str | os.PathLike) -> StateSpaceModel:
        """The model in a file written by :meth:`save` (``.npz`` or ``.mat``).

        Raises
        ------
        ParameterError
            The suffix is neither ``.npz`` nor ``.mat``, the file cannot be read, or it
            lacks one of the arrays :meth:`save` writes.
        """
        path = Path(path)
        suffix = check_model_path(path)
        keys = ("A", "B", "C", "D", "state_names", "input_names", "output_names", "w_c",
                "time_unit", "name")
        from scipy.io import loadmat
        from scipy.io.matlab import MatReadError

        try:
            if suffix == ".npz":
                with np.load(path, allow_pickle=False) as f:
                    data = {k: f[k] for k in keys if k in f}
            else:
                data = loadmat(path, simplify_cells=True)
        except (OSError, ValueError, MatReadError) as err:
            raise ParameterError("path", str(path), f"a model file written by save ({err})") \
                from None
        missing = [k for k in keys if k not in data]
        if missing:
            raise ParameterError("path", str(path), "a model file written by save (missing "
                                 + ", ".join(missing) + ")")

        def names(value) -> tuple[str, ...]:
            return tuple(str(x) for x in np.atleast_1d(np.asarray(value, dtype=object)))

        def matrix(key: str, rows: int, cols: int) -> np.ndarray:
            # a .mat file loses the empty dimensions of an empty matrix
            return _frozen(np.asarray(data[key], dtype=float).reshape(rows, cols))

        states, inputs, outputs = (names(data[k]) for k in
                                   ("state_names", "input_names", "output_names"))
        n, m, p = len(states), len(inputs), len(outputs)
        return cls(A=matrix("A", n, n), B=matrix("B", n, m), C=matrix("C", p, n),
                   D=matrix("D", p, m), state_names=states, input_names=inputs,
                   output_names=outputs, time_unit=str(data["time_unit"]),
                   orbit_rate=float(np.asarray(data["w_c"]).reshape(())), name=str(data["name"]))


def check_model_path(path: str | os.PathLike) -> str:
    """The format of a model file by its suffix: ``".npz"`` or ``".mat"``.

    Raises
    ------
    ParameterError
        Any other suffix (the message names the path).

    Examples
    --------
    >>> check_model_path("antenna.MAT")
    '.mat'
    >>> check_model_path("antenna.csv")
    Traceback (most recent call last):
    ...
    gyricstab.errors.ParameterError: path = 'antenna.csv': expected a file name ending in .npz \
(NumPy) or .mat (MATLAB)
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in _SUFFIXES:
        raise ParameterError(
            "path", str(path), "a file name ending in .npz (NumPy) or .mat (MATLAB)"
        )
    return suffix


def input_matrix(lin: LinearizedSystem) -> np.ndarray:
    """The generalized input matrix Bq (9 x 9) at the equilibrium of ``lin``.

    The generalized force of ``u = (tau, F1, F2)`` [N m, N, N; F_R] on the coordinates
    (theta, p1, p2) of ``lin`` is ``Bq @ u`` (see the module notes for its blocks; about a
    tilted equilibrium they are taken at ``p' = C0^T p`` and the inputs turned into F_R' by
    ``C0^T``).

    Examples
    --------
    >>> import numpy as np
    >>> import gyricstab as gs
    >>> Bq = input_matrix(gs.linearize(gs.plate_antenna()))
    >>> round(float(Bq[3, 3]), 6), round(float(Bq[3, 6]), 6)  # 1 - m_1/m_T, -m_1/m_T
    (0.857143, -0.142857)
    >>> bool(np.allclose(Bq[0:3, 0:3], np.eye(3)))  # the body couple acts on theta alone
    True
    """
    arrays = SystemArrays.from_system(lin.system)
    p = np.asarray(lin.rotated_positions(), dtype=float).reshape(2, 3)
    m = arrays.masses
    m_total = float(arrays.total_mass)
    c = arrays.reduced_masses @ p
    Bq = np.zeros((9, 9))
    Bq[0:3, 0:3] = np.eye(3)
    for i in range(2):
        cols = slice(3 + 3 * i, 6 + 3 * i)
        Bq[0:3, cols] = skew(c[i]) / m[i]
        for j in range(2):
            rows = slice(3 + 3 * j, 6 + 3 * j)
            Bq[rows, cols] = (float(i == j) - m[j] / m_total) * np.eye(3)
    if lin.frame != "F_R":
        Bq = Bq @ np.kron(np.eye(3), lin.rotation.T)  # inputs given in F_R
    return Bq


def _input_columns(inputs) -> tuple[list[int], tuple[str, ...]]:
    if isinstance(inputs, str):
        inputs = (inputs,)
    groups = list(inputs)
    if not groups:
        raise ParameterError("inputs", tuple(inputs), "at least one of " + _quoted(INPUT_GROUPS))
    cols: list[int] = []
    names: list[str] = []
    seen: set[str] = set()
    order = list(INPUT_GROUPS)
    for g in groups:
        if g not in INPUT_GROUPS:
            raise ParameterError("inputs", g, "one of " + _quoted(INPUT_GROUPS))
        if g in seen:
            raise ParameterError("inputs", tuple(groups), f"each group once ({g!r} repeats)")
        seen.add(g)
        k = order.index(g)
        cols += [3 * k, 3 * k + 1, 3 * k + 2]
        names += INPUT_GROUPS[g]
    return cols, tuple(names)


def _output_rows(outputs) -> tuple[list[int], tuple[str, ...]]:
    if isinstance(outputs, str):
        if outputs == "coordinates":
            return list(range(9)), COORDINATES
        if outputs == "states":
            return list(range(18)), STATE_NAMES
        outputs = (outputs,)
    names = tuple(outputs)
    if not names:
        raise ParameterError("outputs", names, "'coordinates', 'states' or state names")
    if len(set(names)) != len(names):
        raise ParameterError("outputs", names, "each state name once")
    for n in names:
        if n not in STATE_NAMES:
            raise ParameterError(
                "outputs", n, "'coordinates', 'states', or names among " + ", ".join(STATE_NAMES)
            )
    return [STATE_NAMES.index(n) for n in names], names


def _quoted(names) -> str:
    return ", ".join(repr(n) for n in names)


def to_statespace(
    lin: LinearizedSystem,
    inputs: str | Sequence[str] = ("torque", "force_P1", "force_P2"),
    outputs: str | Sequence[str] = "coordinates",
    time_unit: str = "s",
) -> StateSpaceModel:
    """The state-space model (A, B, C, D) of a linearized system.

    Parameters
    ----------
    lin : LinearizedSystem
    inputs : str or sequence of str
        Input groups, in the order wanted: any of ``"torque"``, ``"force_P1"``,
        ``"force_P2"`` (three inputs each, see the module notes).  Default all nine.
    outputs : "coordinates", "states" or sequence of str
        The 9 coordinates (default), all 18 states, or the named states (``"theta3"``,
        ``"p1_x_dot"``, ...).  C selects them (resolved in F_R, see the module notes);
        D = 0.
    time_unit : {"s", "orbit"}
        ``"s"``: time in seconds; ``"orbit"``: time ``nu = w_c t`` [rad of orbit], i.e.
        A / w_c and B / w_c on the same (SI) states and inputs.

    Returns
    -------
    StateSpaceModel

    Raises
    ------
    ParameterError
        An unknown or repeated input group or output name, or an unknown time unit.

    Examples
    --------
    >>> import numpy as np
    >>> import gyricstab as gs
    >>> lin = gs.linearize(gs.plate_antenna(length=120.0, width=80.0, rate=2.0))
    >>> m = to_statespace(lin, outputs=["theta3", "theta3_dot"], time_unit="orbit")
    >>> m.output_names, m.C.shape
    (('theta3', 'theta3_dot'), (2, 18))
    >>> s = np.sort_complex(m.poles())
    >>> bool(np.allclose(s, np.sort_complex(lin.eigenvalues() / 2.0), rtol=0, atol=1e-9))
    True
    """
    if not all(hasattr(lin, a) for a in ("state_matrix", "equilibrium", "orbit_rate")):
        shown = (f"<TetheredSystem {lin.name!r}>" if isinstance(lin, TetheredSystem)
                 else f"<{type(lin).__name__}>")
        raise ParameterError("lin", shown, "a LinearizedSystem: call gs.linearize(system) first")
    if time_unit not in TIME_UNITS:
        raise ParameterError("time_unit", time_unit, "'s' or 'orbit'")
    cols, input_names = _input_columns(inputs)
    rows, output_names = _output_rows(outputs)

    A = np.array(lin.state_matrix(), dtype=float)
    B = np.zeros((18, len(cols)))
    B[9:18] = lin.mass_inverse() @ input_matrix(lin)[:, cols]
    wc = float(lin.orbit_rate)
    if time_unit == "orbit":  # d/dnu = (1 / w_c) d/dt, same x and u
        A = A / wc
        B = B / wc
    C = np.eye(18)[rows]
    if lin.frame != "F_R":  # outputs in F_R, like the inputs
        C = np.kron(np.eye(6), lin.rotation)[rows]
    D = np.zeros((len(rows), len(cols)))
    name = lin.system.name or "gyricstab"
    return StateSpaceModel(
        A=_frozen(A), B=_frozen(B), C=_frozen(C), D=_frozen(D), state_names=STATE_NAMES,
        input_names=input_names, output_names=output_names, time_unit=time_unit,
        orbit_rate=wc, name=name, state_frame=lin.frame,
    )


def to_control(
    lin: LinearizedSystem,
    inputs: str | Sequence[str] = ("torque", "force_P1", "force_P2"),
    outputs: str | Sequence[str] = "coordinates",
    time_unit: str = "s",
    name: str | None = None,
) -> control.StateSpace:
    """The model of :func:`to_statespace` as a python-control :class:`control.StateSpace`.

    The states, inputs and outputs carry the names of :func:`to_statespace`; ``name``
    (default: the system's name) is the python-control system name.  python-control is
    imported only when this is called.

    The outputs are by default the **9 coordinates** ``theta1 .. p2_z`` (not the 18 states):
    for a state-feedback loop ``control.feedback(sys, K)`` with an (m x 18) gain K, ask for
    ``outputs="states"``.

    Examples
    --------
    >>> import numpy as np
    >>> import gyricstab as gs
    >>> lin = gs.linearize(gs.plate_antenna(length=120.0, width=80.0))
    >>> sys = to_control(lin, inputs="torque", name="plate")
    >>> sys.name, sys.input_labels, sys.output_labels[-1]
    ('plate', ['tau1', 'tau2', 'tau3'], 'p2_z')
    >>> bool(np.all(sys.poles().real < 0))
    True

    State feedback: the plant's outputs must be the states.

    >>> import control
    >>> lin = gs.linearize(gs.plate_antenna())          # its yaw drift is undamped
    >>> plant = to_control(lin, inputs="torque", outputs="states")
    >>> K, _, _ = control.lqr(plant, np.eye(18), np.eye(3))
    >>> closed = control.feedback(plant, K)
    >>> bool(max(plant.poles().real) > -1e-12), bool(max(closed.poles().real) < -1e-6)
    (True, True)
    """
    return to_statespace(lin, inputs, outputs, time_unit).to_control(name)


def save(
    lin: LinearizedSystem,
    path: str | os.PathLike,
    inputs: str | Sequence[str] = ("torque", "force_P1", "force_P2"),
    outputs: str | Sequence[str] = "coordinates",
    time_unit: str = "s",
) -> Path:
    """Write the state-space model of ``lin`` to ``path`` (``.npz`` or ``.mat``).

    See :meth:`StateSpaceModel.save` for the content.  The format follows the suffix; any
    other suffix is a :class:`~gyricstab.errors.ParameterError` naming the path.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> import gyricstab as gs
    >>> lin = gs.linearize(gs.plate_antenna())
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = save(lin, pathlib.Path(tmp) / "antenna.npz")
    ...     with np.load(out) as f:
    ...         print(f["A"].shape, f["input_names"][3], float(f["w_c"]))
    (18, 18) F1_x 1.0
    """
    check_model_path(path)
    return to_statespace(lin, inputs, outputs, time_unit).save(path)
