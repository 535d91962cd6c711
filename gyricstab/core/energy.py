"""The Jacobi integral of the equations of motion on a circular orbit, on plain arrays.

On a circular orbit the motion relative to the orbital frame (rotating at the constant rate
w_c) conserves, without damping, ``J = T - w_o . H + V_g + U``: the kinetic energy T of the
motion about the centroid, minus the orbital angular velocity dotted with the centroidal
angular momentum H (Eq. 9), plus the first-order tidal potential
``V_g = (w_c^2 / 2) (3 o3 . I_R o3 + sum_ij mu_ij (p_i . p_j - 3 (o3 . p_i)(o3 . p_j)))``
(its gradients are exactly the tidal terms of Eqs. 30d-e), plus the strain energy
``k (s - l)^2 / 2`` of every taut tether.  Tether damping makes it decrease.  On an
eccentric orbit it is not an integral of the motion.

Examples
--------
>>> import numpy as np
>>> from gyricstab.core.arrays import SystemArrays
>>> from gyricstab.core.dynamics import EquationsOfMotion
>>> from gyricstab.analysis.equilibrium import equilibrium
>>> from gyricstab.model.presets import plate_antenna
>>> system = plate_antenna()
>>> Y0 = EquationsOfMotion(system).equilibrium_state(equilibrium(system))
>>> arrays = SystemArrays.from_system(system)
>>> kick = Y0 + np.r_[np.zeros(9), 1e-3, np.zeros(8)]       # 1 mrad of roll
>>> bool(jacobi_integral(arrays, kick) > jacobi_integral(arrays, Y0))
True
"""

from __future__ import annotations

import numpy as np

from .arrays import SystemArrays, system_inertia
from .kinematics import dcm_123

__all__ = ["jacobi_integral"]


def jacobi_integral(arrays: SystemArrays, Y: np.ndarray, tension_only: bool = True) -> np.ndarray:
    """The Jacobi integral [J] of states ``Y`` (..., 18) on the circular orbit of ``arrays``.

    Parameters
    ----------
    arrays : SystemArrays
        One system (no batch dimension); its orbit rate is taken as w_c.
    Y : array (..., 18)
        States ``(w_R, p1', p2', theta, p1, p2)`` (see :mod:`gyricstab.core.dynamics`).
    tension_only : bool
        Tethers count their strain energy only when stretched (default); ``False``: also
        when compressed (two-sided springs).

    Returns
    -------
    ndarray (...)

    Examples
    --------
    >>> from gyricstab.core.arrays import SystemArrays
    >>> from gyricstab.core.dynamics import EquationsOfMotion
    >>> from gyricstab.analysis.equilibrium import equilibrium
    >>> from gyricstab.model.presets import plate_antenna
    >>> system = plate_antenna()
    >>> Y0 = EquationsOfMotion(system).equilibrium_state(equilibrium(system))
    >>> float(jacobi_integral(SystemArrays.from_system(system), Y0)) < 0
    True
    """
    a = arrays
    Y = np.asarray(Y, dtype=float)
    n = float(a.rate)
    mu = a.reduced_masses
    w = Y[..., 0:3]
    pd = Y[..., 3:9].reshape(*Y.shape[:-1], 2, 3)
    p = Y[..., 12:18].reshape(*Y.shape[:-1], 2, 3)
    C = dcm_123(Y[..., 9:12])
    o2, o3 = C[..., :, 1], C[..., :, 2]
    v = pd + np.cross(w[..., None, :], p)  # inertial velocity of P_i relative to R, in F_R
    kinetic = 0.5 * np.einsum("...i,ij,...j->...", w, a.body_inertia, w) + 0.5 * np.einsum(
        "ij,...ik,...jk->...", mu, v, v
    )
    inertia = system_inertia(a, p)
    H = np.einsum("...ij,...j->...i", inertia, w) + np.einsum(
        "ij,...ijk->...k", mu, np.cross(p[..., :, None, :], pd[..., None, :, :])
    )
    # w_o = -w_c o2 (Eq. 31), so -w_o . H = w_c o2 . H
    rot = n * np.einsum("...i,...i->...", o2, H)
    op = np.einsum("...i,...ki->...k", o3, p)
    pp = np.einsum("...ki,...li->...kl", p, p)
    tidal = 0.5 * n * n * (
        3.0 * np.einsum("...i,ij,...j->...", o3, a.body_inertia, o3)
        + np.einsum("kl,...kl->...", mu, pp - 3.0 * op[..., :, None] * op[..., None, :])
    )
    x = p[..., a.tether_mass, :] - a.attach
    stretch = np.sqrt(np.sum(x * x, -1)) - a.length
    if tension_only:
        stretch = np.maximum(stretch, 0.0)
    strain = 0.5 * np.sum(a.k * stretch**2, -1)
    if a.has_pp:
        xp = p[..., 1, :] - p[..., 0, :]
        sp = np.sqrt(np.sum(xp * xp, -1)) - a.pp_length
        if tension_only:
            sp = np.maximum(sp, 0.0)
        strain = strain + 0.5 * a.pp_k * sp**2
    return kinetic + rot + tidal + strain
