"""Error-free transformations: sums and products of doubles kept exactly (double-double).

One job: the arithmetic that lets a stiff tether's stretch ``s - l`` be formed to a few
rounding errors of itself, however small the strain (:func:`gyricstab.core.tethers.tether_spans`),
and an end-mass position be carried as an unevaluated sum ``p_hi + p_lo`` of two doubles
(:func:`gyricstab.core.eq53.solve_relative_equilibrium`).

* :func:`two_sum` (Knuth): ``s + e = a + b`` exactly, ``s = fl(a + b)``;
* :func:`two_prod` (Dekker's splitting, no fused multiply-add needed): ``p + e = a b``
  exactly, ``p = fl(a b)``;
* :func:`dd_add`: a double-double plus a double, renormalized;
* :func:`dot2` (Ogita, Rump and Oishi's Dot2): a dot product as accurate as if formed in
  twice the precision, then rounded (a weakly damped mode's ``x^H D x``, whose terms cancel:
  :func:`gyricstab.theory.spectral.pencil_rayleigh`).

All are elementwise and batched (any array shapes that broadcast); they assume no overflow
and round-to-nearest arithmetic (IEEE 754 doubles, as numpy computes).

Examples
--------
>>> s, e = two_sum(1.0, 1e-17)          # 1e-17 is below half an ulp of 1: lost by fl(a + b)
>>> float(s), float(e)
(1.0, 1e-17)
>>> p, e = two_prod(1.0 + 2.0**-30, 1.0 + 2.0**-30)     # 1 + 2^-29 + 2^-60
>>> float(p) == 1.0 + 2.0**-29, float(e) == 2.0**-60
(True, True)
"""

from __future__ import annotations

import numpy as np

__all__ = ["dd_add", "dot2", "two_prod", "two_sum"]

_SPLIT = 134217729.0  # 2^27 + 1: Dekker's splitting constant for 53-bit doubles


def two_sum(a, b):
    """``(s, e)`` with ``s = fl(a + b)`` and ``s + e = a + b`` exactly (Knuth's TwoSum).

    Parameters
    ----------
    a, b : array_like
        Doubles (broadcast together).

    Returns
    -------
    s, e : numpy.ndarray
        The rounded sum and its rounding error.

    Examples
    --------
    >>> s, e = two_sum(0.1, 0.2)
    >>> float(s), float(e)
    (0.30000000000000004, -2.7755575615628914e-17)
    """
    a = np.asarray(a)
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def two_prod(a, b):
    """``(p, e)`` with ``p = fl(a b)`` and ``p + e = a b`` exactly (Dekker's TwoProduct).

    Parameters
    ----------
    a, b : array_like
        Doubles (broadcast together), of magnitude below about 1e300 (the splitting
        multiplies by 2^27 + 1).

    Returns
    -------
    p, e : numpy.ndarray
        The rounded product and its rounding error.

    Examples
    --------
    >>> from fractions import Fraction
    >>> p, e = two_prod(0.1, 0.1)
    >>> float(p), Fraction(float(p)) + Fraction(float(e)) == Fraction(0.1) ** 2
    (0.010000000000000002, True)
    """
    a = np.asarray(a)
    b = np.asarray(b)
    p = a * b
    ca = _SPLIT * a
    ah = ca - (ca - a)
    al = a - ah
    cb = _SPLIT * b
    bh = cb - (cb - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def dd_add(hi, lo, x):
    """The double-double ``hi + lo`` plus the double ``x``, renormalized (``|lo'| <= ulp(hi')/2``).

    Parameters
    ----------
    hi, lo : array_like
        The unevaluated sum ``hi + lo``.
    x : array_like
        What to add.

    Returns
    -------
    hi, lo : numpy.ndarray

    Examples
    --------
    >>> hi, lo = dd_add(300.0, 0.0, 1e-14)      # below half an ulp of 300 (2.8e-14)
    >>> float(hi), float(lo)
    (300.0, 1e-14)
    >>> for _ in range(2):                       # kept, until it reaches an ulp of hi
    ...     hi, lo = dd_add(hi, lo, 1e-14)
    >>> float(hi - 300.0), float(lo)            # 5.7e-14 - 2.7e-14 = 3e-14
    (5.684341886080802e-14, -2.6843418860808016e-14)
    """
    s, e = two_sum(hi, x)
    e = e + lo
    h = s + e
    return h, e - (h - s)


def dot2(a, b):
    """``sum(a * b, -1)`` as if formed in twice the working precision, then rounded (Dot2 of
    Ogita, Rump and Oishi: every product and sum kept exactly, their errors summed apart):
    relative error about ``eps + eps^2 cond``, where the plain sum loses ``eps cond``.

    Parameters
    ----------
    a, b : array_like (..., n)
        Broadcast together; summed over the last axis.

    Returns
    -------
    numpy.ndarray (...)

    Examples
    --------
    >>> a = np.array([1e16, 1.0, -1e16])
    >>> float(np.sum(a * np.ones(3))), float(dot2(a, np.ones(3)))
    (0.0, 1.0)
    """
    a, b = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    p, s = two_prod(a[..., 0], b[..., 0])
    for i in range(1, a.shape[-1]):
        h, r = two_prod(a[..., i], b[..., i])
        p, q = two_sum(p, h)
        s = s + (q + r)
    return p + s
