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

**Stiff tethers.**  At rest the law is ``T = k (s - l)``.  In low orbit a stiff tether's
strain ``(s - l) / l`` can be 1e-10; ``s`` formed in double carries an error of a few ulps
of itself, i.e. 1e-6 of the stretch.  :func:`tether_spans` forms the stretch exactly from
the positions (given as a double-double ``p_hi + p_lo``, :mod:`gyricstab.core.exact`), and
:func:`rest_tensions` is the law at rest on that stretch; :func:`tether_stiffness` given
the tensions builds the geometric part ``T / s`` from them rather than from ``1 - l/s``.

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
from .exact import two_prod, two_sum
from .kinematics import dot

__all__ = [
    "per_mass_sum",
    "rest_tensions",
    "tension",
    "tether_damping",
    "tether_forces",
    "tether_spans",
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
    forces = per_mass_sum(arrays, each)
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


def per_mass_sum(arrays: SystemArrays, each: np.ndarray) -> np.ndarray:
    """Per-tether values (..., n_body_tethers, m) summed onto their end masses, in tether
    order: (..., 2, m).  Tether forces (m = 3); the entries of the tethers' blocks.

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna())        # 4 tethers on each mass
    >>> per_mass_sum(a, np.ones((8, 3))).tolist()
    [[4.0, 4.0, 4.0], [4.0, 4.0, 4.0]]
    """
    out = np.zeros((*each.shape[:-2], 2, each.shape[-1]), dtype=each.dtype)
    for m in range(2):
        held = np.flatnonzero(arrays.tether_mass == m)
        if not len(held):
            continue
        total = each[..., held[0], :]
        for t in held[1:]:
            total = total + each[..., t, :]
        out[..., m, :] = total
    return out


def tether_spans(arrays: SystemArrays, p_hi: np.ndarray, p_lo: np.ndarray | None = None):
    """Every tether's span vector, span and stretch ``s - l``, the stretch resolved to rounding.

    Parameters
    ----------
    arrays : SystemArrays
    p_hi : array (..., 2, 3)
        End-mass positions [m, F_R]; complex values (complex step) take the plain formula
        ``|x| - l``.
    p_lo : array (..., 2, 3), optional
        Their parts below one ulp: the positions are the unevaluated sum ``p_hi + p_lo``
        (zero when omitted).

    Returns
    -------
    x : array (..., n_tethers, 3)
        The spans [m]: attachment to end mass (body tethers), P1 to P2 (the P1–P2 tether).
    s : array (..., n_tethers)
        Their lengths ``l + stretch`` [m].
    stretch : array (..., n_tethers)
        ``s - l`` [m], with a relative error of a few eps however small the strain.
    k, length : array (..., n_tethers)
        Stiffness [N/m] and unstrained length [m].

    All in the internal order (body tethers, then the P1–P2 tether).

    Notes
    -----
    ``x = p - a`` is formed exactly as ``x_hi + x_lo`` (:func:`~gyricstab.core.exact.two_sum`);
    then ``|x|^2 - l^2 = sum(x_hi^2) - l^2 + 2 x_hi . x_lo + |x_lo|^2``, with the squares split
    into exact products and the large terms added by a cascaded two-sum, so the cancellation
    between ``|x|^2`` and ``l^2`` loses nothing; finally ``s - l = (|x|^2 - l^2) / (s + l)``.
    A plain ``sqrt(x . x) - l`` has an error of about ``eps s``, i.e. ``eps / strain``
    relative.

    Examples
    --------
    >>> import dataclasses
    >>> from fractions import Fraction
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna())
    >>> p = np.array([[1.0, 2.0, 300.0], [0.0, 0.0, -300.0]])
    >>> span = float(np.sqrt(((p[0] - a.attach[0]) ** 2).sum()))
    >>> a = dataclasses.replace(a, length=np.full(8, span * (1.0 - 1e-12)))   # strain 1e-12
    >>> x, s, stretch, k, length = tether_spans(a, p)
    >>> l = float(length[0])                 # the exact stretch, from |x|^2 - l^2 in fractions
    >>> rho = sum((Fraction(float(p[0, i])) - Fraction(float(a.attach[0, i]))) ** 2
    ...           for i in range(3)) - Fraction(l) ** 2
    >>> exact = float(rho) / (span + l)
    >>> bool(abs(stretch[0] - exact) <= 4e-16 * exact)
    True
    >>> plain = float(np.sqrt(x[0] @ x[0])) - l                # formed in double
    >>> bool(abs(plain - exact) > 1e-6 * exact)
    True
    """
    p_hi = np.asarray(p_hi)
    idx = arrays.tether_mass
    x_hi = p_hi[..., idx, :]
    y_hi = np.broadcast_to(arrays.attach, x_hi.shape)
    k, length = np.asarray(arrays.k), np.asarray(arrays.length)
    lo = None if p_lo is None else np.asarray(p_lo)
    x_lo = None if lo is None else lo[..., idx, :]
    y_lo = None
    if arrays.has_pp:
        x_hi = np.concatenate([x_hi, p_hi[..., 1:2, :]], -2)
        y_hi = np.concatenate([y_hi, p_hi[..., 0:1, :]], -2)
        if lo is not None:
            x_lo = np.concatenate([x_lo, lo[..., 1:2, :]], -2)
            y_lo = np.concatenate([np.zeros_like(lo[..., idx, :]), lo[..., 0:1, :]], -2)
        k = np.concatenate([np.broadcast_to(k, (*np.shape(arrays.pp_k), k.shape[-1])),
                            np.asarray(arrays.pp_k)[..., None]], -1)
        length = np.concatenate([np.broadcast_to(length, k.shape[:-1] + length.shape[-1:]),
                                 np.asarray(arrays.pp_length)[..., None]], -1)
    if np.iscomplexobj(x_hi) or (x_lo is not None and np.iscomplexobj(x_lo)):
        x = x_hi - y_hi
        if x_lo is not None:
            x = x + (x_lo if y_lo is None else x_lo - y_lo)
        s = np.sqrt(dot(x, x))
        return x, s, s - length, k, length
    d_hi, d_lo = two_sum(x_hi, -y_hi)
    if x_lo is not None:
        d_lo = d_lo + (x_lo if y_lo is None else x_lo - y_lo)
    q_hi, q_lo = two_prod(d_hi, d_hi)
    l_hi, l_lo = two_prod(length, length)
    acc, comp = q_hi[..., 0], 0.0
    for term in (q_hi[..., 1], q_hi[..., 2], -l_hi):
        acc, err = two_sum(acc, term)
        comp = comp + err
    rho = acc + (comp + (q_lo.sum(-1) - l_lo) + 2.0 * dot(d_hi, d_lo) + dot(d_lo, d_lo))
    stretch = rho / (np.sqrt(dot(d_hi, d_hi)) + length)
    return d_hi + d_lo, length + stretch, stretch, k, length


def rest_tensions(arrays: SystemArrays, p_hi: np.ndarray, p_lo: np.ndarray | None = None):
    """The tension law at rest, ``T = k (s - l)``, on the stretch of :func:`tether_spans`.

    The smooth (two-sided) law: a slack tether shows up with a negative tension.

    Parameters
    ----------
    arrays : SystemArrays
    p_hi, p_lo : array (..., 2, 3)
        End-mass positions ``p_hi + p_lo`` [m, F_R] (``p_lo`` optional).

    Returns
    -------
    tensions : array (..., n_tethers)
        [N], internal order (body tethers, then P1–P2).
    x : array (..., n_tethers, 3)
        The spans [m].
    s : array (..., n_tethers)
        Their lengths [m].

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna())
    >>> p = np.array([[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]])
    >>> T, x, s = rest_tensions(a, p)
    >>> bool(np.allclose(T, tether_forces(a, p, tension_only=False)[1], rtol=1e-12, atol=0))
    True
    """
    x, s, stretch, k, _ = tether_spans(arrays, p_hi, p_lo)
    return k * stretch, x, s


def _outer_entries(s_vec: np.ndarray):
    """The span's length ``s`` and the six distinct entries ``u_i u_j`` (i <= j) of
    ``u u^T``, each a contiguous array over the batch and the tethers (scaling them there
    is several times faster than broadcasting over trailing 3 x 3 axes)."""
    s = np.sqrt(dot(s_vec, s_vec))
    u = [s_vec[..., i] / s for i in range(3)]
    return s, {(i, j): u[i] * u[j] for i in range(3) for j in range(i, 3)}


def _axial_entries(s_vec: np.ndarray, k, length) -> dict:
    """``k [(1 - l/s) 1 + (l/s) u u^T]`` for tether spans ``s_vec`` (..., 3), as its entries
    (i, j), i <= j: the diagonal ``((l/s) u_i^2 + (1 - l/s)) k``, the rest ``(l/s) u_i u_j k``."""
    s, uu = _outer_entries(s_vec)
    ratio = length / s
    gap = 1.0 - ratio
    k = np.asarray(k)
    return {(i, j): ((v * ratio + gap) if i == j else v * ratio) * k for (i, j), v in uu.items()}


def _tension_entries(s_vec: np.ndarray, k, tension) -> dict:
    """``(T/s)(1 - u u^T) + k u u^T`` for tether spans ``s_vec`` (..., 3) and tensions T, as
    its entries: the diagonal ``(1 - u_i^2)(T/s) + k u_i^2``, the rest
    ``(-u_i u_j)(T/s) + k u_i u_j``."""
    s, uu = _outer_entries(s_vec)
    geometric = np.asarray(tension) / s
    k = np.asarray(k)
    return {(i, j): ((1.0 - v) if i == j else -v) * geometric + v * k for (i, j), v in uu.items()}


def _damping_entries(s_vec: np.ndarray, d) -> dict:
    """``d u u^T`` for tether spans ``s_vec`` (..., 3), as its entries ``(x_i x_j / s^2) d``."""
    ss = dot(s_vec, s_vec)
    d = np.asarray(d)
    return {(i, j): s_vec[..., i] * s_vec[..., j] / ss * d for i in range(3) for j in range(i, 3)}


def _assemble(arrays: SystemArrays, body: dict, pp: dict | None) -> np.ndarray:
    """The symmetric 6x6 matrix over (p1, p2) from per-tether 3x3 blocks given by their
    entries (i, j), i <= j (arrays over the batch and the body tethers; over the batch for
    the P1–P2 tether): each body tether's block on its mass's diagonal (:func:`per_mass_sum`),
    the P1–P2 tether's as [[B, -B], [-B, B]]."""
    keys = list(body)
    on_mass = per_mass_sum(arrays, np.stack([body[key] for key in keys], -1))  # (..., 2, 6)
    if pp is not None:
        on_mass = on_mass + np.stack([pp[key] for key in keys], -1)[..., None, :]
    out = np.zeros((*on_mass.shape[:-2], 6, 6), dtype=on_mass.dtype)
    for m in range(2):
        for e, (i, j) in enumerate(keys):
            out[..., 3 * m + i, 3 * m + j] = out[..., 3 * m + j, 3 * m + i] = on_mass[..., m, e]
    if pp is not None:
        for (i, j), v in pp.items():
            out[..., i, 3 + j] = out[..., 3 + j, i] = -v
            out[..., j, 3 + i] = out[..., 3 + i, j] = -v
    return out


def tether_stiffness(arrays: SystemArrays, p: np.ndarray, tensions=None) -> np.ndarray:
    """Elastic stiffness of the tethers, ``-dT/dp`` (6x6 over (p1, p2)), at positions p.

    For each taut tether of stiffness k, unstrained length l, span s and direction u this is
    ``k [(1 - l/s) 1 + (l/s) u u^T]``: the same form for body tethers ([K_Ri]) and the P1–P2
    tether ([K_p]).  The paper's Eq. 47 prints [K_Ri] with a spurious factor 2 (see
    docs/errata.md).  The smooth (two-sided) law is used: at an equilibrium every tether is
    taut.

    Given the ``tensions``, the same matrix is built as ``(T/s)(1 - u u^T) + k u u^T``
    (``T = k (s - l)``): its geometric part ``T / s`` is then as accurate as the tensions,
    where ``1 - l/s`` formed in double is good to ``eps / strain`` only (a stiff tether in
    low orbit, strain 1e-10: 1e-6).

    Parameters
    ----------
    arrays : SystemArrays
    p : array (..., 2, 3)
        End-mass positions [m, F_R].
    tensions : array (..., n_tethers), optional
        The tensions at ``p`` [N], internal order (body tethers, then P1–P2), e.g. from
        :func:`rest_tensions` with the positions' low parts.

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
    >>> T, _, _ = rest_tensions(a, np.array([[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]]))
    >>> K_T = tether_stiffness(a, np.array([[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]]), T)
    >>> bool(np.allclose(K_T, K, rtol=1e-13, atol=0))
    True
    """
    if tensions is not None:  # (directions and spans need no more than double)
        T = np.asarray(tensions)
        nb = arrays.tether_mass.shape[0]
        body = _tension_entries(p[..., arrays.tether_mass, :] - arrays.attach, arrays.k,
                                T[..., :nb])
        pp = None
        if arrays.has_pp:
            pp = _tension_entries(p[..., 1, :] - p[..., 0, :], arrays.pp_k, T[..., nb])
        return _assemble(arrays, body, pp)
    body = _axial_entries(p[..., arrays.tether_mass, :] - arrays.attach, arrays.k, arrays.length)
    pp = None
    if arrays.has_pp:
        pp = _axial_entries(p[..., 1, :] - p[..., 0, :], arrays.pp_k, arrays.pp_length)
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
    body = _damping_entries(p[..., arrays.tether_mass, :] - arrays.attach, arrays.d)
    pp = _damping_entries(p[..., 1, :] - p[..., 0, :], arrays.pp_d) if arrays.has_pp else None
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
