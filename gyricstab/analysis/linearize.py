"""The linearized equations of motion, Eq. 54, of one system at its equilibrium.

    M0 dq'' + (G + D) dq' + (K + C + g) dq = 0,    dq = (dtheta, dp1, dp2)

One job: :func:`linearize` checks that Eq. 54 applies (a circular orbit), solves the
equilibrium and wraps the matrices of :func:`gyricstab.core.eq54.eq54_matrices` into a
:class:`LinearizedSystem`, the object the theory, the state-space export and the reports
work on.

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
from ..core.eq54 import COORDINATES, eq54_matrices, mass_inverse, state_matrix
from ..errors import ParameterError
from .equilibrium import Equilibrium, equilibrium

__all__ = ["LinearizedSystem", "linearize"]


@dataclass(frozen=True)
class LinearizedSystem:
    """Eq. 54 of one system at its equilibrium.

    Attributes
    ----------
    mass, gyric, damping, elastic, centrifugal, gravity : ndarray (9, 9)
        M0, G, D, K, C and g, in SI units on dq = (dtheta [rad], dp1 [m], dp2 [m]).
    equilibrium : Equilibrium
    coordinates : tuple of str
        ``theta1``, ``theta2``, ``theta3``, ``p1_x`` to ``p2_z``.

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
    def system_inertia(self) -> np.ndarray:
        """The system's centroidal inertia at equilibrium [kg m^2]."""
        return self.equilibrium.system_inertia

    def mass_inverse(self) -> np.ndarray:
        """M0^-1, computed through the structure of M0 (see
        :func:`gyricstab.core.eq54.mass_inverse`)."""
        arrays = SystemArrays.from_system(self.system)
        return mass_inverse(arrays, self.equilibrium.positions)

    def state_matrix(self) -> np.ndarray:
        """A = [[0, 1], [-M0^-1 (K + C + g), -M0^-1 (G + D)]] on x = (dq, dq') (18 x 18)."""
        return state_matrix(self.stiffness, self.gyric + self.damping,
                            mass_inverse=self.mass_inverse())

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the state matrix [rad/s], in the package's one order
        (:func:`~gyricstab.theory.spectral.sort_order`: ``|Im|``, then ``Re``, then ``Im > 0``)."""
        from ..theory.spectral import sorted_eigenvalues

        return sorted_eigenvalues(np.linalg.eigvals(self.state_matrix()))

    def to_gyric(self):
        """The generic :class:`~gyricstab.theory.gyric.GyricSystem` (M0, G, D, K + C + g)."""
        from ..theory.gyric import GyricSystem

        # Symmetrize what is symmetric in exact arithmetic, so that validation measures
        # physics, not rounding.
        sym = lambda a: 0.5 * (a + a.T)  # noqa: E731
        return GyricSystem(
            sym(self.mass), 0.5 * (self.gyric - self.gyric.T), sym(self.damping),
            sym(self.stiffness), coordinates=self.coordinates, name=self.system.name or None,
        )

    def to_statespace(self, inputs=("torque", "force_P1", "force_P2"), outputs="coordinates",
                      time_unit="s"):
        """The state-space model (A, B, C, D), see :func:`gyricstab.to_statespace`."""
        from .statespace import to_statespace

        return to_statespace(self, inputs, outputs, time_unit)

    def to_control(self, inputs=("torque", "force_P1", "force_P2"), outputs="coordinates",
                   time_unit="s", name=None):
        """A ``control.StateSpace``, see :func:`gyricstab.analysis.statespace.to_control`."""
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
        ``orbit.eccentricity`` is not 0.
    EquilibriumError, ConvergenceError
        From :func:`~gyricstab.equilibrium`.

    Examples
    --------
    >>> import gyricstab as gs
    >>> lin = gs.linearize(gs.plate_antenna())
    >>> round(float(lin.mass[0, 0]))   # I1 of the system [kg m^2]
    35379470
    """
    e = system.orbit.eccentricity
    if e != 0.0:
        raise ParameterError("orbit.eccentricity", e, "0 (Eq. 54 holds on a circular orbit; use "
                             "simulate for eccentric orbits)")
    if eq is None:
        eq = equilibrium(system)
    arrays = SystemArrays.from_system(system)
    mats = eq54_matrices(arrays, eq.positions)
    return LinearizedSystem(equilibrium=eq, **mats)
