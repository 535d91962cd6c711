"""The linearized equations of motion, Eq. 54, of one system at its equilibrium.

    M0 dq'' + (G + D) dq' + (K + C + g) dq = 0,    dq = (dtheta, dp1, dp2)

One job: :func:`linearize` checks that Eq. 54 applies (a circular orbit), solves the
equilibrium and wraps the matrices of :func:`gyricstab.core.eq54.eq54_relative` into a
:class:`LinearizedSystem`, the object the theory, the state-space export and the reports
work on.

**The coordinates.**  They are relative to the equilibrium, in the body-fixed frame F_R'
that coincides with the orbital frame F_O there: ``dtheta`` are the 1-2-3 Euler angles of
F_R' relative to F_O (roll, pitch, yaw about the along-track, orbit-normal and nadir axes),
``dp_i`` the end-mass displacements in F_R' components.  For a nadir-aligned equilibrium
(attitude zero) F_R' is F_R and these are the paper's coordinates.  About a tilted
equilibrium (attitude theta0) F_R' is F_R turned by ``C_RO(theta0)^T``, and the matrices are
Eq. 54 of the system described in F_R' (:func:`~gyricstab.core.eq54.rotated_arrays`): the
exact linearization, with the symmetry the theorems need, where a linearization in the
absolute angles would not have it.  :meth:`LinearizedSystem.to_absolute` gives the map.

Examples
--------
>>> import numpy as np
>>> import gyricstab as gs
>>> lin = gs.linearize(gs.plate_antenna(length=120.0, width=80.0))
>>> lin.mass.shape
(9, 9)
>>> bool(np.allclose(lin.gyric, -lin.gyric.T))
True
>>> bool(np.max(lin.eigenvalues().real) < 0)
True
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.arrays import SystemArrays
from ..core.eq54 import (
    COORDINATES,
    eq54_relative,
    mass_inverse,
    relative_to_absolute,
    rotate_positions,
    rotated_arrays,
    state_matrix,
)
from ..core.kinematics import dcm_123
from ..errors import MatrixError, ParameterError
from ..model.system import require_system
from .equilibrium import Equilibrium, equilibrium

__all__ = ["LinearizedSystem", "linearize"]


#: A body mass at most this fraction of the end masses' is named as the cause where the mass
#: matrix fails its definiteness test (the reduced masses are then singular to rounding).
NEGLIGIBLE_BODY = 1e-9

@dataclass(frozen=True)
class LinearizedSystem:
    """Eq. 54 of one system at its equilibrium.

    Attributes
    ----------
    mass, gyric, damping, elastic, centrifugal, gravity : ndarray (9, 9)
        M0, G, D, K, C and g, in SI units on dq = (dtheta [rad], dp1 [m], dp2 [m]), the
        coordinates relative to the equilibrium in the frame :attr:`frame` (F_R' : F_O at
        the equilibrium; F_R itself when the equilibrium attitude is zero).
    equilibrium : Equilibrium
    coordinates : tuple of str
        ``theta1``, ``theta2``, ``theta3``, ``p1_x`` to ``p2_z``: ``theta1..3`` are the
        1-2-3 Euler angles of F_R' relative to F_O (roll, pitch, yaw about the orbital
        axes), ``p*`` the end-mass displacements in F_R' components.

    Examples
    --------
    >>> import numpy as np
    >>> import gyricstab as gs
    >>> lin = gs.linearize(gs.plate_antenna())
    >>> lin.coordinates[:3], lin.stiffness.shape, lin.state_matrix().shape
    (('theta1', 'theta2', 'theta3'), (9, 9), (18, 18))
    >>> bool(np.allclose(lin.stiffness, lin.elastic + lin.centrifugal + lin.gravity))
    True
    >>> gs.assess(lin).verdict           # the square plate: free yaw
    'drift'
    """

    mass: np.ndarray
    gyric: np.ndarray
    damping: np.ndarray
    elastic: np.ndarray
    centrifugal: np.ndarray
    gravity: np.ndarray
    equilibrium: Equilibrium
    coordinates: tuple[str, ...] = field(default=COORDINATES)

    def __repr__(self) -> str:
        return (f"LinearizedSystem({self.system.name!r}, 9 coordinates, w_c = "
                f"{self.orbit_rate:.6g} rad/s; matrices .mass .gyric .damping .elastic "
                ".centrifugal .gravity)")

    @property
    def system(self):
        """The TetheredSystem linearized."""
        return self.equilibrium.system

    @property
    def stiffness(self) -> np.ndarray:
        """The total stiffness K + C + g."""
        return self.elastic + self.centrifugal + self.gravity

    @property
    def orbit_rate(self) -> float:
        """w_c [rad/s]."""
        return self.system.orbit.mean_motion

    @property
    def attitude(self) -> np.ndarray:
        """The equilibrium attitude theta0 [rad] (1-2-3 Euler angles of F_R relative to F_O)."""
        return np.asarray(self.equilibrium.attitude, dtype=float)

    @property
    def frame(self) -> str:
        """The frame the coordinates are resolved in: ``"F_R"`` (the equilibrium attitude is
        zero: F_R' = F_R) or ``"F_R'"`` (the body-fixed frame equal to F_O at the tilted
        equilibrium, ``x' = C_RO(theta0)^T x``)."""
        return "F_R'" if np.any(self.attitude != 0.0) else "F_R"

    @property
    def rotation(self) -> np.ndarray:
        """``C0 = C_RO(theta0)`` (3 x 3): F_R' components to F_R components, ``x = C0 x'``."""
        return dcm_123(self.attitude)

    @property
    def system_inertia(self) -> np.ndarray:
        """The system's centroidal inertia at equilibrium in the coordinates' frame [kg m^2]
        (F_R', i.e. F_O: diagonal, the principal moments about the orbital axes)."""
        eq = self.equilibrium
        if eq.orbital_inertia is None:
            return eq.system_inertia
        return eq.orbital_inertia

    def rotated_positions(self) -> np.ndarray:
        """The equilibrium positions in the coordinates' frame, ``p' = C0^T p`` (2, 3) [m]."""
        return rotate_positions(self.attitude, self.equilibrium.positions)

    def to_absolute(self) -> tuple[np.ndarray, np.ndarray]:
        """``(T, R)``: ``dq_abs = T dq`` and ``res_abs = R res`` (9 x 9 each), see
        :func:`gyricstab.core.eq54.relative_to_absolute`.

        ``dq_abs`` are the absolute coordinates of the nonlinear equations (Euler angles of
        F_R relative to F_O, positions in F_R); the identity for a nadir-aligned equilibrium.
        """
        return relative_to_absolute(self.attitude)

    def mass_inverse(self) -> np.ndarray:
        """M0^-1, computed through the structure of M0 (see
        :func:`gyricstab.core.eq54.mass_inverse`)."""
        arrays = SystemArrays.from_system(self.system)
        if self.frame == "F_R":
            return mass_inverse(arrays, self.equilibrium.positions)
        return mass_inverse(rotated_arrays(arrays, self.attitude), self.rotated_positions())

    def state_matrix(self) -> np.ndarray:
        """A = [[0, 1], [-M0^-1 (K + C + g), -M0^-1 (G + D)]] on x = (dq, dq') (18 x 18)."""
        return state_matrix(self.stiffness, self.gyric + self.damping,
                            mass_inverse=self.mass_inverse())

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the state matrix [rad/s], in the package's one order
        (:func:`~gyricstab.theory.spectral.sort_order`: ``|Im|``, then ``Re``, then ``Im > 0``)."""
        from ..theory.spectral import block_eig, sorted_eigenvalues

        return sorted_eigenvalues(block_eig(self.state_matrix(), vectors=False))

    def to_gyric(self):
        """The generic :class:`~gyricstab.theory.gyric.GyricSystem` (M0, G, D, K + C + g)."""
        from ..theory.gyric import GyricSystem

        # Symmetrize what is symmetric in exact arithmetic, so that validation measures
        # physics, not rounding.
        sym = lambda a: 0.5 * (a + a.T)  # noqa: E731
        try:
            return GyricSystem(
                sym(self.mass), 0.5 * (self.gyric - self.gyric.T), sym(self.damping),
                sym(self.stiffness), coordinates=self.coordinates,
                name=self.system.name or None,
            )
        except MatrixError as err:
            body, ends = self.system.body.mass, self.system.p1.mass + self.system.p2.mass
            if str(err).startswith("mass:") and body <= NEGLIGIBLE_BODY * ends:
                # the reduced masses are singular to rounding: name the cause
                raise ParameterError(
                    "body.mass", body,
                    f"a body mass not negligible beside the end masses ({ends:.6g} kg): at "
                    f"{body / ends:.3g} of them the mass matrix of Eq. 54 is singular to "
                    "rounding") from err
            raise

    def to_statespace(self, inputs=("torque", "force_P1", "force_P2"), outputs="coordinates",
                      time_unit="s"):
        """The state-space model (A, B, C, D), see :func:`gyricstab.to_statespace`."""
        from .statespace import to_statespace

        return to_statespace(self, inputs, outputs, time_unit)

    def to_control(self, inputs=("torque", "force_P1", "force_P2"), outputs="coordinates",
                   time_unit="s", name=None):
        """A ``control.StateSpace``, see :func:`gyricstab.analysis.statespace.to_control`.

        Its outputs are the 9 coordinates ``theta1 .. p2_z`` by default; a state-feedback
        loop (``control.feedback(plant, K)``, K of m x 18) needs ``outputs="states"``.
        Inputs ``tau1 .. tau3`` [N m], ``F1_x .. F2_z`` [N], in F_R.
        """
        from .statespace import to_control

        return to_control(self, inputs, outputs, time_unit, name)

    def save(self, path, inputs=("torque", "force_P1", "force_P2"), outputs="coordinates",
             time_unit="s"):
        """Write the state-space model to .npz or .mat (see :func:`~gyricstab.to_statespace`)."""
        from .statespace import save

        return save(self, path, inputs, outputs, time_unit)

    def matrices(self) -> dict[str, np.ndarray]:
        """The six matrices by their names."""
        return {k: getattr(self, k) for k in ("mass", "gyric", "damping", "elastic",
                                               "centrifugal", "gravity")}


def _named(system) -> str:
    name = getattr(system, "name", "")
    return f"system {name!r}" if name else "an unnamed system"


def linearize(system, eq: Equilibrium | None = None) -> LinearizedSystem:
    """Eq. 54 of ``system`` at its equilibrium (solved unless ``eq`` is given).

    Parameters
    ----------
    system : TetheredSystem
        Its orbit must be circular: Eq. 54 is the linearization about a steady motion, which
        an eccentric orbit does not have (:func:`~gyricstab.simulate` integrates the
        nonlinear equations on one).
    eq : Equilibrium, optional
        A previously solved equilibrium of the same system.

    Returns
    -------
    LinearizedSystem

    Raises
    ------
    ParameterError
        ``orbit.eccentricity`` is not 0; ``eq`` is not this system's equilibrium.
    EquilibriumError, ConvergenceError
        From :func:`~gyricstab.equilibrium`.

    Examples
    --------
    >>> import gyricstab as gs
    >>> lin = gs.linearize(gs.plate_antenna())
    >>> round(float(lin.mass[0, 0]))   # I1 of the system [kg m^2]
    35379470
    >>> body = [[6e5, 0.0, 2e4], [0.0, 1.2e6, 0.0], [2e4, 0.0, 1.7e6]]   # a tilted one
    >>> lin = gs.linearize(gs.plate_antenna().replace("body.inertia", body))
    >>> lin.frame, float(lin.mass[0, 2]), bool(max(lin.eigenvalues().real) < 0)
    ("F_R'", 0.0, True)
    """
    system = require_system(system)
    e = system.orbit.eccentricity
    if e != 0.0:
        raise ParameterError("orbit.eccentricity", e, "0 (Eq. 54 holds on a circular orbit; use "
                             "simulate for eccentric orbits)")
    if eq is None:
        eq = equilibrium(system)
    elif not isinstance(eq, Equilibrium):
        raise ParameterError("eq", type(eq).__name__, "an Equilibrium from gs.equilibrium(system)")
    elif eq.system is not system and eq.system != system:
        # another design's positions would give matrices of no system at all
        raise ParameterError("eq", f"the equilibrium of a different design, "
                             f"{_named(eq.system)}",
                             f"the equilibrium of this system, {_named(system)} (from "
                             "gs.equilibrium(system)), or None to solve it")
    arrays = SystemArrays.from_system(system)
    tensions = None
    if getattr(eq, "tensions_resolved", False):  # the stiff-tether case: T/s from T
        tensions = np.asarray(eq.tensions)[list(arrays.order)]
    mats = eq54_relative(arrays, getattr(eq, "attitude", np.zeros(3)), eq.positions, tensions)
    return LinearizedSystem(equilibrium=eq, **mats)
