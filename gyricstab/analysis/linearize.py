"""The linearized equations of motion, Eq. 54, at the nadir-pointing equilibrium.

    M0 dq'' + (G + D) dq' + (K + C + g) dq = 0,    dq = (dtheta, dp1, dp2)

Each matrix is assembled from the closed-form expressions of the paper (Eqs. 42–54) with its
misprints corrected (docs/errata.md): the tether blocks of Eq. 47 without the spurious factor
2, and the rate terms of Eqs. 48–49 multiplying dtheta'.  The tests check every matrix against
a complex-step linearization of :mod:`gyricstab.core.dynamics`.

:func:`eq54_matrices` works on a whole batch of systems at once (the sweeps use it);
:func:`linearize` wraps one system into a :class:`LinearizedSystem`.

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

from ..core.arrays import SystemArrays, system_inertia
from ..core.kinematics import E2, E3, skew
from ..core.tethers import tether_damping, tether_stiffness
from .equilibrium import Equilibrium, equilibrium

__all__ = [
    "COORDINATES",
    "LinearizedSystem",
    "eq54_matrices",
    "linearize",
    "mass_inverse",
    "state_matrix",
]

#: Names of the 9 generalized coordinates dq, in order [rad, rad, rad, m x 6].
COORDINATES = (
    "theta1", "theta2", "theta3", "p1_x", "p1_y", "p1_z", "p2_x", "p2_y", "p2_z",
)

_E2X = skew(E2)
_E3X = skew(E3)
_EYE = np.eye(3)


def _blocks(a11, a1i, ai1, aij) -> np.ndarray:
    """Assemble a (..., 9, 9) matrix from its attitude/end-mass blocks.

    a11 (..., 3, 3); a1i, ai1 (..., 2, 3, 3) over i; aij (..., 2, 2, 3, 3).
    """
    shape = a11.shape[:-2]
    out = np.zeros((*shape, 9, 9), dtype=np.result_type(a11, a1i, ai1, aij))
    out[..., 0:3, 0:3] = a11
    for i in range(2):
        r = slice(3 + 3 * i, 6 + 3 * i)
        out[..., 0:3, r] = a1i[..., i, :, :]
        out[..., r, 0:3] = ai1[..., i, :, :]
        for j in range(2):
            out[..., r, 3 + 3 * j : 6 + 3 * j] = aij[..., i, j, :, :]
    return out


def eq54_matrices(arrays: SystemArrays, p: np.ndarray) -> dict[str, np.ndarray]:
    """The six matrices of Eq. 54 at end-mass positions ``p`` (..., 2, 3), batched.

    Returns a dict with keys ``mass, gyric, damping, elastic, centrifugal, gravity`` (M0, G,
    D, K, C, g), each of shape (..., 9, 9).  Here w_c is ``arrays.rate``; the end-mass
    positions should be an equilibrium (then C and g are symmetric and G skew).
    """
    w = arrays.rate[..., None, None]
    w4 = arrays.rate[..., None, None, None]
    mu = arrays.reduced_masses
    I = system_inertia(arrays, p)
    c = np.einsum("...ij,...jk->...ik", mu, p)  # (..., 2, 3)
    cx = skew(c)  # (..., 2, 3, 3)
    mu_blk = mu[..., :, :, None, None]  # (..., 2, 2, 1, 1)

    # M0: Eq. 52
    mass = _blocks(I, cx, -cx, mu_blk * _EYE)

    # G: Eq. 54
    Ie2 = I @ E2
    g11 = w * (skew(Ie2) - I @ _E2X - _E2X @ I)
    c2 = c[..., 1][..., None, None]  # e2^T c_i
    g1i = 2.0 * w4 * (c2 * _EYE - E2[:, None] * c[..., None, :])
    e2x_c = np.einsum("kl,...il->...ik", _E2X, c)  # e2^x c_i
    gi1 = w4 * (_E2X @ cx + cx @ _E2X + skew(e2x_c))
    gij = -2.0 * w4[..., None] * mu_blk * _E2X
    gyric = _blocks(g11, g1i, gi1, gij)

    # C: Eq. 54 (centrifugal)
    w2 = w**2
    w2_4 = w4**2
    c11 = -w2 * ((skew(Ie2) - _E2X @ I) @ _E2X)
    c1i = -w2_4 * (e2x_c[..., :, None] * E2[None, :] + c2 * _E2X)
    ci1 = -w2_4 * ((_E2X @ cx + skew(e2x_c)) @ _E2X)
    cij = w2_4[..., None] * mu_blk * (_E2X @ _E2X)
    centrifugal = _blocks(c11, c1i, ci1, cij)

    # g: Eq. 54 (gravity gradient)
    Ie3 = I @ E3
    c3 = c[..., 2][..., None, None]  # e3^T c_i
    e3x_c = np.einsum("kl,...il->...ik", _E3X, c)
    q11 = 3.0 * w2 * ((skew(Ie3) - _E3X @ I) @ _E3X)
    q1i = 3.0 * w2_4 * (e3x_c[..., :, None] * E3[None, :] + c3 * _E3X)
    qi1 = -3.0 * w2_4 * ((E3[:, None] * c[..., None, :] + c3 * _EYE) @ _E3X)
    qij = w2_4[..., None] * mu_blk * (_EYE - 3.0 * np.outer(E3, E3))
    gravity = _blocks(q11, q1i, qi1, qij)

    zeros = np.zeros((*I.shape[:-2], 9, 9))
    elastic = zeros.copy()
    elastic[..., 3:, 3:] = tether_stiffness(arrays, p)
    damping = zeros
    damping[..., 3:, 3:] = tether_damping(arrays, p)
    return {
        "mass": mass, "gyric": gyric, "damping": damping, "elastic": elastic,
        "centrifugal": centrifugal, "gravity": gravity,
    }


def mass_inverse(arrays: SystemArrays, p: np.ndarray) -> np.ndarray:
    """M0^-1 (..., 9, 9) from the factorization M0 = S^T blockdiag(I_R, mu (x) 1) S.

    As accurate as I_R and mu are conditioned, however small I_R is against the system
    inertia (then M0 itself is badly conditioned: its attitude Schur complement is I_R).
    """
    shape = p.shape[:-2]
    S_inv = np.broadcast_to(np.eye(9), (*shape, 9, 9)).copy()
    px = skew(p)  # (..., 2, 3, 3)
    S_inv[..., 3:6, 0:3] = px[..., 0, :, :]
    S_inv[..., 6:9, 0:3] = px[..., 1, :, :]
    B_inv = np.zeros((*shape, 9, 9))
    B_inv[..., 0:3, 0:3] = np.linalg.inv(arrays.body_inertia)
    mu_inv = np.linalg.inv(arrays.reduced_masses)
    B_inv[..., 3:9, 3:9] = np.einsum("...ij,kl->...ikjl", mu_inv, _EYE).reshape(*shape, 6, 6)
    return S_inv @ B_inv @ np.swapaxes(S_inv, -1, -2)


def state_matrix(matrices: dict[str, np.ndarray], m_inv: np.ndarray) -> np.ndarray:
    """First-order state matrix A (..., 18, 18) on x = (dq, dq') from the Eq. 54 matrices."""
    stiff = matrices["elastic"] + matrices["centrifugal"] + matrices["gravity"]
    rate = matrices["gyric"] + matrices["damping"]
    shape = stiff.shape[:-2]
    A = np.zeros((*shape, 18, 18))
    A[..., 0:9, 9:18] = np.eye(9)
    A[..., 9:18, 0:9] = -m_inv @ stiff
    A[..., 9:18, 9:18] = -m_inv @ rate
    return A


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
        """M0^-1, computed through the structure of M0 (see :func:`mass_inverse`)."""
        arrays = SystemArrays.from_system(self.system)
        return mass_inverse(arrays, self.equilibrium.positions)

    def state_matrix(self) -> np.ndarray:
        """A = [[0, 1], [-M0^-1 (K + C + g), -M0^-1 (G + D)]] on x = (dq, dq') (18 x 18)."""
        mats = {k: getattr(self, k) for k in ("gyric", "damping", "elastic", "centrifugal",
                                               "gravity")}
        return state_matrix(mats, self.mass_inverse())

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the state matrix [rad/s], sorted by imaginary then real part."""
        lam = np.linalg.eigvals(self.state_matrix())
        return lam[np.lexsort((lam.real, lam.imag))]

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
    eq : Equilibrium, optional
        A previously solved equilibrium of the same system.

    Returns
    -------
    LinearizedSystem

    Examples
    --------
    >>> import gyricstab as gs
    >>> lin = gs.linearize(gs.plate_antenna())
    >>> round(float(lin.mass[0, 0]))   # I1 of the system [kg m^2]
    35379470
    """
    if eq is None:
        eq = equilibrium(system)
    arrays = SystemArrays.from_system(system)
    mats = eq54_matrices(arrays, eq.positions)
    return LinearizedSystem(equilibrium=eq, **mats)
