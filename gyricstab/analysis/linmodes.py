"""The modes of the linear model (Eq. 54) as the simulator uses them: labels, drifts and
starting states along a mode.

:func:`linear_modes` lists the eigenvalues of the state matrix with their eigenvectors, a
label (``"roll"``, ``"pitch"``, ``"yaw"`` or the dominant end-mass coordinate such as
``"p1_x"``) and, for a defective zero eigenvalue, the Jordan chain of the drift;
:func:`mode_initial_state` turns one into an initial perturbation for
:func:`gyricstab.analysis.simulate.simulate` and :func:`gyricstab.analysis.confirm.confirm`.
Each is a :class:`gyricstab.Mode` (the type the stability reports and sweeps use) with its
``index``, ``vector``, ``attitude_fraction`` and, for a drift, ``drift_vector`` set.

Examples
--------
>>> from gyricstab.model.presets import plate_antenna
>>> modes = linear_modes(plate_antenna(length=120.0, width=80.0))
>>> [m.label for m in modes if m.is_attitude and m.eigenvalue.imag > 0]
['yaw', 'pitch', 'roll']
"""

from __future__ import annotations

import numpy as np

from ..core.eq54 import COORDINATES
from ..theory.modes import Mode
from ..theory.spectral import sort_order
from .linearize import linearize

__all__ = ["linear_modes", "mode_initial_state", "refined_eigenvalue"]

_AXES = ("roll", "pitch", "yaw")


def linear_modes(system, lin=None, zero_tol: float = 1e-7) -> list[Mode]:
    """Every eigenvalue of the linear model of ``system`` as a :class:`~gyricstab.Mode`.

    Both eigenvalues of a complex-conjugate pair are listed (the one with ``Im < 0`` has a
    negative ``frequency``), in the package's one eigenvalue order
    (:func:`~gyricstab.theory.spectral.sort_order`, the order of
    :meth:`gyricstab.LinearizedSystem.eigenvalues`).  Beside the eigenvalue each mode has:

    ``index``
        Its position in that order.
    ``vector``
        The eigenvector (18,) on x = (dq, dq'), dq = (theta [rad], p1 [m], p2 [m]).  For a
        zero eigenvalue without a second eigenvector (a drift) it is the generalized
        eigenvector ``w`` with ``A w = v`` (``v`` in ``drift_vector``): the linear motion from
        ``x0 = w`` is ``x(t) = w + t v``.
    ``attitude_fraction``
        Share of the mode's kinetic-energy norm in the attitude coordinates (0..1);
        ``is_attitude`` when above one half.
    ``label``
        ``"roll"``, ``"pitch"``, ``"yaw"`` (dominant attitude angle) or ``"p1_x"`` ... (the
        dominant end-mass coordinate of a tether mode), with ``" drift"`` for a defective
        zero eigenvalue.

    Parameters
    ----------
    system : TetheredSystem
    lin : LinearizedSystem, optional
        Its linearization (computed when omitted).
    zero_tol : float
        An eigenvalue with ``|lambda| < zero_tol * w_c`` counts as zero; if zero has fewer
        eigenvectors than its multiplicity the mode is a drift (``is_drift``).

    Returns
    -------
    list of Mode

    Examples
    --------
    >>> import gyricstab as gs
    >>> modes = linear_modes(gs.plate_antenna())
    >>> sorted({m.label for m in modes if m.is_attitude})
    ['pitch', 'roll', 'yaw', 'yaw drift']
    """
    if lin is None:
        lin = linearize(system)
    A = lin.state_matrix()
    lam, vec = np.linalg.eig(A)
    order = sort_order(lam)
    lam, vec = lam[order], vec[:, order]
    n = system.orbit.mean_motion
    M = lin.mass
    weight_att = M[0:3, 0:3]
    weight_p = M[3:9, 3:9]
    zero = np.flatnonzero(np.abs(lam) < zero_tol * n)
    drift = {}
    if zero.size:
        # null space of A and a Jordan chain on it
        _, sv, Vh = np.linalg.svd(A)
        null = Vh[sv < 1e-9 * sv.max()].conj().T
        if null.shape[1] < zero.size:
            for col in range(null.shape[1]):
                v = null[:, col]
                w, *_ = np.linalg.lstsq(A, v, rcond=None)
                if np.linalg.norm(A @ w - v) < 1e-6 * np.linalg.norm(v):
                    drift[col] = (v, w)
    modes = []
    drift_items = list(drift.values())
    for k, (value, v) in enumerate(zip(lam, vec.T, strict=True)):
        dv = None
        if k in zero and drift_items:
            dv, v = drift_items.pop(0)
            value = 0.0 + 0.0j
        dq = v[0:9] if dv is None else dv[0:9]
        # a kinetic-energy-like norm: |lambda|^2 dq^H M dq, split by block
        ea = float(np.real(dq[0:3].conj() @ weight_att @ dq[0:3]))
        ep = float(np.real(dq[3:9].conj() @ weight_p @ dq[3:9]))
        frac = ea / (ea + ep) if ea + ep > 0 else 0.0
        if frac > 0.5:
            scaled = np.abs(dq[0:3]) * np.sqrt(np.diag(weight_att))
            label = _AXES[int(np.argmax(scaled))]
        else:
            label = COORDINATES[3 + int(np.argmax(np.abs(dq[3:9])))]
        if dv is not None:
            label += " drift"
        modes.append(Mode.from_eigenvalue(value, label, orbit_rate=n, index=k, vector=v,
                                          attitude_fraction=frac, drift_vector=dv))
    return modes


def mode_initial_state(mode: Mode, amplitude: float, rate: float) -> np.ndarray:
    """A real initial perturbation ``x0 = (dq, dq')`` (18,) along a linear mode.

    The real part of the eigenvector, scaled so that its dominant coordinate (an attitude
    angle for an attitude mode, else an end-mass coordinate) equals ``amplitude`` [rad or m];
    for a drift, the generalized eigenvector scaled so that the dominant coordinate drifts by
    ``amplitude`` per radian of orbit (``rate`` is w_c [rad/s]).

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> pitch = [m for m in linear_modes(plate_antenna()) if m.label == "pitch"][-1]
    >>> x0 = mode_initial_state(pitch, 1e-3, 1.0)
    >>> round(abs(float(x0[1])), 12)              # theta2 dominates the pitch mode
    0.001
    """
    v = mode.drift_vector if mode.is_drift else mode.vector
    part = slice(0, 3) if mode.is_attitude else slice(3, 9)
    k = part.start + int(np.argmax(np.abs(v[part])))
    if mode.is_drift:
        # x(t) = s (w + t v): the dominant coordinate drifts by `amplitude` per radian of orbit
        return np.real(amplitude * rate / v[k] * mode.vector)
    alpha = amplitude / v[k]
    return np.real(alpha * v)


def _pencil_root(M, C, K, v, near: complex) -> complex:
    """The root nearest ``near`` of the scalar quadratic ``v^H (s^2 M + s C + K) v = 0``."""
    vh = v.conj()
    m, c, k = vh @ M @ v, vh @ C @ v, vh @ K @ v
    disc = np.sqrt(c * c - 4.0 * m * k + 0j)
    roots = ((-c + disc) / (2.0 * m), (-c - disc) / (2.0 * m))
    return complex(min(roots, key=lambda z: abs(z - near)))


def refined_eigenvalue(lin, mode: Mode) -> tuple[complex, float]:
    """The eigenvalue of ``mode`` from the quadratic pencil of Eq. 54, and its uncertainty.

    ``numpy.linalg.eig`` of the 18 x 18 state matrix gives each eigenvalue to about
    ``eps ||A|| kappa``: with tether modes thousands of times faster than the orbit that is
    1e-8 w_c or more, above the real part of a weakly damped attitude mode (1e-11 w_c in LEO).
    The eigenvector is good to far better than that, and the pencil's scalar form
    ``v^H (s^2 M + s (G + D) + K) v = 0`` then gives the real part to the accuracy of v: its
    damping term ``v^H D v`` is computed directly, not as a small difference of large
    numbers.  One step of inverse iteration on the pencil refines v; the change of the
    root's real part is returned as its uncertainty.

    Parameters
    ----------
    lin : LinearizedSystem
    mode : Mode
        From :func:`linear_modes` (a non-drift mode).

    Returns
    -------
    (value, uncertainty) : (complex, float)
        The refined eigenvalue [rad/s] and the uncertainty of its real part [rad/s].

    Examples
    --------
    >>> import gyricstab as gs
    >>> s = gs.plate_antenna(length=120.0, width=80.0)
    >>> lin = gs.linearize(s)
    >>> pitch = next(m for m in linear_modes(s, lin) if m.label == "pitch"
    ...              and m.frequency > 0)
    >>> lam, err = refined_eigenvalue(lin, pitch)
    >>> bool(abs(lam - pitch.eigenvalue) < 1e-9), bool(err < 1e-9 * abs(lam.real))
    (True, True)
    """
    M, C, K = lin.mass, lin.gyric + lin.damping, lin.stiffness
    v = np.asarray(mode.vector[0:9], dtype=complex)
    v = v / np.linalg.norm(v)
    lam0 = _pencil_root(M, C, K, v, complex(mode.eigenvalue))
    try:
        Q = lam0 * lam0 * M + lam0 * C + K
        w = np.linalg.solve(Q, M @ v)
    except np.linalg.LinAlgError:  # the shift is an eigenvalue to the last bit
        return lam0, 0.0
    if not np.all(np.isfinite(w)) or not np.linalg.norm(w) > 0:
        return lam0, 0.0
    lam1 = _pencil_root(M, C, K, w / np.linalg.norm(w), lam0)
    return lam1, abs(lam1.real - lam0.real)
