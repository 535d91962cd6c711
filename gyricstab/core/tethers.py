"""The tethers: their tension law, the forces they exert, and their stiffness and damping.

One job.  A tether of stiffness k, unstrained length l and damping coefficient d whose span
(from the point it is fixed at to the end mass it holds) is the vector ``x`` of length
``s = |x|`` carries the tension

    T = k (s - l) + d s',    s' = x . x' / s        (Eqs. 24–27)

(:func:`tether_tension`, the one place the law is written), and pulls the mass towards the
other end with the force ``-T x / s``; a tension-only tether exerts nothing where the law
gives ``T < 0``.  :func:`tether_forces` sums these on P1 and P2; :func:`tether_stiffness` and
:func:`tether_damping` are their derivatives at rest, the tether blocks of Eq. 47 (with the
paper's misprint corrected, docs/errata.md).

Everything is batched over leading dimensions and passes complex arguments through (for
complex-step differentiation).

Examples
--------
>>> import numpy as np
>>> from gyricstab.core.arrays import SystemArrays
>>> from gyricstab.model.presets import plate_antenna
>>> a = SystemArrays.from_system(plate_antenna())
>>> p = np.array([[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]])
>>> forces, tensions = tether_forces(a, p)
>>> tensions.round(1)[:2]                  # k (s - l) with s = |(50, 50, 300)| [N]
array([164414., 164414.])
>>> forces.round(1)                        # [N, F_R]: the masses are pulled in
array([[      0. ,       0. , -640115.4],
       [      0. ,       0. ,  640115.4]])
"""

from __future__ import annotations

import math

import numpy as np

from .arrays import SystemArrays
from .kinematics import dot

__all__ = [
    "tension",
    "tether_damping",
    "tether_forces",
    "tether_stiffness",
    "tether_tension",
    "unstrained_length",
]


def tether_tension(x, k, length, d=None, x_rate=None, tension_only: bool = False):
    """The tension law ``T = k (s - l) + d s'`` of a tether with span ``x`` (Eqs. 24–27).

    Parameters
    ----------
    x : array (..., 3)
        The span: from the point the tether is fixed at to the end mass it holds [m].
    k, length : array_like (...)
        Stiffness [N/m] and unstrained length [m].
    d : array_like (...), optional
        Damping coefficient [N s/m]; used with ``x_rate``.
    x_rate : array (..., 3), optional
        The rate of the span [m/s]; ``s' = x . x_rate / s``.  Without it, no damping term.
    tension_only : bool
        Zero where the law gives a negative tension (a slack tether cannot push).  The sign
        is taken on the real part, so that complex-step derivatives pass through.

    Returns
    -------
    tension : array (...)
        [N].
    s : array (...)
        The span's length ``|x|`` [m] (the force on the mass is ``-tension x / s``).

    Examples
    --------
    >>> import numpy as np
    >>> x = np.array([0.0, 3.0, 4.0])                 # s = 5 m
    >>> T, s = tether_tension(x, k=100.0, length=4.5, d=10.0, x_rate=np.array([0, 0, 1.0]))
    >>> float(T), float(s)                             # 100 * 0.5 + 10 * 4 / 5
    (58.0, 5.0)
    >>> float(tether_tension(x, 100.0, 6.0, tension_only=True)[0])   # slack
    0.0
    """
    s = np.sqrt(dot(x, x))
    tension = k * (s - length)
    if x_rate is not None:
        tension = tension + d * dot(x, x_rate) / s
    if tension_only:
        tension = np.where(np.real(tension) > 0.0, tension, 0.0)
    return tension, s


def tension(k: float, length: float, damping: float, x1: float, x2: float, x3: float,
            v1: float, v2: float, v3: float) -> tuple[float, float]:
    """The same law on Python floats, for one tether: the simulator's per-step path.

    :func:`tether_tension` on scalars costs microseconds of numpy overhead per call; this form
    is what :class:`~gyricstab.core.fastrhs.FastRHS` calls a few times per right-hand side.
    The tests hold the two to the last bits.

    The caller decides what a negative ``T`` means (a slack tether exerts no force).

    Parameters
    ----------
    k, length, damping : float
        Stiffness [N/m], unstrained length l [m] and damping d [N s/m].
    x1, x2, x3 : float
        Span vector x from one end of the tether to the other [m]; ``s = |x|``.
    v1, v2, v3 : float
        Its rate x' [m/s]; ``s' = x . x' / s``.

    Returns
    -------
    (T, s) : (float, float)
        Tension [N] (negative when the law would push) and span [m].

    Examples
    --------
    >>> tension(1000.0, 4.0, 10.0, 3.0, 0.0, 4.0, 0.0, 0.0, 0.5)   # 1 m stretched, s' = 0.4
    (1004.0, 5.0)
    """
    s = math.sqrt(x1 * x1 + x2 * x2 + x3 * x3)
    return k * (s - length) + damping * (x1 * v1 + x2 * v2 + x3 * v3) / s, s


def tether_forces(
    arrays: SystemArrays,
    p: np.ndarray,
    pdot: np.ndarray | None = None,
    tension_only: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Resultant tether forces on P1 and P2 and every tether's tension (Eqs. 24–27).

    Parameters
    ----------
    arrays : SystemArrays
    p : array (..., 2, 3)
        End-mass positions relative to the body mass centre [m, F_R].
    pdot : array (..., 2, 3), optional
        Their rates seen in F_R [m/s] (the damping term); zero when omitted.
    tension_only : bool
        Apply the tension-only law (T = 0 where k (s - l) + d s' < 0).  The equilibrium
        search turns it off so that a slack tether shows up as a negative tension.

    Returns
    -------
    forces : array (..., 2, 3)
        T_1 and T_2 [N, F_R].
    tensions : array (..., n_tethers)
        Tension of each tether [N], in the internal order (body tethers, then P1–P2).

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna(tether_length=310.0))
    >>> p = np.array([[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]])
    >>> _, two_sided = tether_forces(a, p, tension_only=False)
    >>> _, slack = tether_forces(a, p)
    >>> float(two_sided[0].round(1)), float(slack[0])
    (-35586.0, 0.0)
    """
    idx = arrays.tether_mass
    pm = p[..., idx, :]  # (..., nb, 3)
    s_vec = pm - arrays.attach
    rate = None if pdot is None else pdot[..., idx, :]
    tension, s = tether_tension(s_vec, arrays.k, arrays.length, arrays.d, rate, tension_only)
    each = -(tension / s)[..., None] * s_vec  # force on the mass, towards the attachment
    forces = np.einsum("mt,...ti->...mi", arrays.one_hot, each)
    tensions = [tension]
    if arrays.has_pp:
        sp_vec = p[..., 1, :] - p[..., 0, :]
        sp_rate = None if pdot is None else pdot[..., 1, :] - pdot[..., 0, :]
        tp, sp = tether_tension(sp_vec, arrays.pp_k, arrays.pp_length, arrays.pp_d, sp_rate,
                                tension_only)
        f1 = (tp / sp)[..., None] * sp_vec  # pulls P1 towards P2
        forces = forces + np.stack([f1, -f1], -2)
        tensions.append(tp[..., None])
    return forces, np.concatenate(tensions, -1)


def _axial_block(s_vec: np.ndarray, k, length) -> np.ndarray:
    """``k [(1 - l/s) 1 + (l/s) u u^T]`` for tether spans ``s_vec`` (..., 3)."""
    s = np.sqrt(dot(s_vec, s_vec))
    u = s_vec / s[..., None]
    ratio = (length / s)[..., None, None]
    uu = u[..., :, None] * u[..., None, :]
    return np.asarray(k)[..., None, None] * ((1.0 - ratio) * np.eye(3) + ratio * uu)


def _damping_block(s_vec: np.ndarray, d) -> np.ndarray:
    """``d u u^T`` for tether spans ``s_vec`` (..., 3)."""
    uu = s_vec[..., :, None] * s_vec[..., None, :] / dot(s_vec, s_vec)[..., None, None]
    return np.asarray(d)[..., None, None] * uu


def _assemble(arrays: SystemArrays, body_blocks: np.ndarray, pp_block) -> np.ndarray:
    """The 6x6 matrix over (p1, p2) from per-tether 3x3 blocks: each body tether's on its
    mass's diagonal, the P1–P2 tether's as [[B, -B], [-B, B]]."""
    per_mass = np.einsum("mt,...tij->...mij", arrays.one_hot, body_blocks)
    out = np.zeros((*per_mass.shape[:-3], 6, 6), dtype=per_mass.dtype)
    out[..., 0:3, 0:3] = per_mass[..., 0, :, :]
    out[..., 3:6, 3:6] = per_mass[..., 1, :, :]
    if pp_block is not None:
        out[..., 0:3, 0:3] += pp_block
        out[..., 3:6, 3:6] += pp_block
        out[..., 0:3, 3:6] -= pp_block
        out[..., 3:6, 0:3] -= pp_block
    return out


def tether_stiffness(arrays: SystemArrays, p: np.ndarray) -> np.ndarray:
    """Elastic stiffness of the tethers, ``-dT/dp`` (6x6 over (p1, p2)), at positions p.

    For each taut tether of stiffness k, unstrained length l, span s and direction u this is
    ``k [(1 - l/s) 1 + (l/s) u u^T]``: the same form for body tethers ([K_Ri]) and the P1–P2
    tether ([K_p]).  The paper's Eq. 47 prints [K_Ri] with a spurious factor 2 (see
    docs/errata.md).  The smooth (two-sided) law is used: at an equilibrium every tether is
    taut.

    Parameters
    ----------
    arrays : SystemArrays
    p : array (..., 2, 3)
        End-mass positions [m, F_R].

    Returns
    -------
    numpy.ndarray (..., 6, 6)
        [N/m].

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna())
    >>> K = tether_stiffness(a, np.array([[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]]))
    >>> K.shape, bool(np.allclose(K, K.T))
    ((6, 6), True)
    """
    body = _axial_block(p[..., arrays.tether_mass, :] - arrays.attach, arrays.k, arrays.length)
    pp = None
    if arrays.has_pp:
        pp = _axial_block(p[..., 1, :] - p[..., 0, :], arrays.pp_k, arrays.pp_length)
    return _assemble(arrays, body, pp)


def tether_damping(arrays: SystemArrays, p: np.ndarray) -> np.ndarray:
    """Viscous damping of the tethers, ``-dT/dp'`` (6x6), at positions p: ``sum d u u^T``.

    The paper's Eq. 47 prints [D_Ri] with a spurious factor 2 (docs/errata.md).

    Parameters
    ----------
    arrays : SystemArrays
    p : array (..., 2, 3)
        End-mass positions [m, F_R].

    Returns
    -------
    numpy.ndarray (..., 6, 6)
        [N s/m].

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna(damping=10.0))
    >>> D = tether_damping(a, np.array([[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]]))
    >>> round(float(np.trace(D)), 9)            # each of the 8 tethers: d (u . u) = d
    80.0
    """
    body = _damping_block(p[..., arrays.tether_mass, :] - arrays.attach, arrays.d)
    pp = _damping_block(p[..., 1, :] - p[..., 0, :], arrays.pp_d) if arrays.has_pp else None
    return _assemble(arrays, body, pp)


def unstrained_length(span, tension, stiffness=None, EA=None):
    """The unstrained length that gives a tether ``tension`` at length ``span``: the tension
    law of :func:`tether_tension` at rest, inverted.

    ``l = s - T / k`` for a given stiffness k; ``l = EA s / (EA + T)`` for a given axial
    rigidity EA (then ``k = EA / l``).

    Parameters
    ----------
    span : array_like
        The tether's length s [m].
    tension : array_like
        The wanted tension T [N].
    stiffness : array_like, optional
        k [N/m]; give it or ``EA``.
    EA : array_like, optional
        Axial rigidity [N].

    Returns
    -------
    array_like
        l [m].

    Examples
    --------
    >>> float(unstrained_length(310.0, 2e5, stiffness=2e4))
    300.0
    >>> float(unstrained_length(300.0, 1e3, EA=1e5))     # 1e5 * 300 / 1.01e5
    297.029702970297
    """
    if stiffness is not None:
        return span - tension / stiffness
    return EA * span / (EA + tension)
